//! Trace files: a finished run's per-sample trace as CSV or Parquet (`--trace`), written after
//! the run from one column list ([`columns`]), so the two formats cannot drift apart.

pub mod columns;
mod csv;
mod parquet;

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::sim::Trace;

pub use columns::{Cell, Column, Kind, markdown, wheel_names};

/// Directory under `--out` that holds the trace files.
pub const TRACES_DIR: &str = "traces";

/// What went wrong writing a trace, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("'{0}' is not a trace format: expected csv, parquet or off")]
    InvalidFormat(String),
    #[error("{path}: cannot write the trace: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: cannot encode the trace as Parquet: {message}")]
    Parquet { path: PathBuf, message: String },
}

/// `--trace`: the file format of every run's trace, or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TraceFormat {
    #[default]
    Off,
    Csv,
    Parquet,
}

impl FromStr for TraceFormat {
    type Err = ExportError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "off" => Ok(Self::Off),
            "csv" => Ok(Self::Csv),
            "parquet" => Ok(Self::Parquet),
            other => Err(ExportError::InvalidFormat(other.to_string())),
        }
    }
}

impl fmt::Display for TraceFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Off => "off",
            Self::Csv => "csv",
            Self::Parquet => "parquet",
        })
    }
}

impl TraceFormat {
    /// Path of a run's trace relative to the output directory (`traces/<run>.<ext>`); run names
    /// are checked to be single file names and are unique in a suite. `None` when off.
    pub fn relative_path(&self, run: &str) -> Option<PathBuf> {
        let ext = match self {
            Self::Off => return None,
            Self::Csv => "csv",
            Self::Parquet => "parquet",
        };
        Some(Path::new(TRACES_DIR).join(format!("{run}.{ext}")))
    }
}

/// Write `trace` to `path` in `format` (atomically: an existing file is replaced whole or not
/// at all). `Off` writes nothing.
pub fn write_trace(trace: &Trace, format: TraceFormat, path: &Path) -> Result<(), ExportError> {
    let cols = columns::columns(&wheel_names(&trace.samples));
    let bytes = match format {
        TraceFormat::Off => return Ok(()),
        TraceFormat::Csv => csv::encode(&cols, &trace.samples),
        TraceFormat::Parquet => {
            parquet::encode(&cols, &trace.samples).map_err(|message| ExportError::Parquet {
                path: path.to_path_buf(),
                message,
            })?
        }
    };
    let io = |(path, source)| ExportError::Io { path, source };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| io((dir.to_path_buf(), e)))?;
    }
    crate::fsutil::write_atomically(path, &bytes).map_err(io)
}
