//! The recorder of a build without the `rerun` feature: same API, so the runner compiles
//! unchanged; asking for a recording is an error, `off` is `Ok(None)`.

use std::convert::Infallible;
use std::path::{Path, PathBuf};

use super::{RecordError, RerunMode};
use crate::road::Road;
use crate::road::mesh::RoadMesh;
use crate::sim::{BodyBoxes, Trace};

/// Never constructed in this build.
pub struct Recorder {
    never: Infallible,
}

impl Recorder {
    pub fn open(
        mode: &RerunMode,
        _out_dir: &Path,
        _scenario: &str,
    ) -> Result<Option<Self>, RecordError> {
        match mode {
            RerunMode::Off => Ok(None),
            other => Err(RecordError::FeatureDisabled {
                mode: other.to_string(),
            }),
        }
    }

    pub fn path(&self) -> Option<&Path> {
        match self.never {}
    }

    pub fn log_road(&mut self, _road: &Road, _mesh: &RoadMesh) -> Result<(), RecordError> {
        match self.never {}
    }

    pub fn log_run(
        &mut self,
        _run_prefix: &str,
        _trace: &Trace,
        _boxes: &BodyBoxes,
        _road: &Road,
    ) -> Result<(), RecordError> {
        match self.never {}
    }

    pub fn finish(self) -> Result<Option<PathBuf>, RecordError> {
        match self.never {}
    }
}
