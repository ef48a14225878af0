//! The road a run is on: the reference path the controllers track, its cross-section (lanes,
//! fixed lane lines) and where the data came from.

use std::path::Path;

use nalgebra::Point2;

use super::{
    Centreline, PlanPoint, Projection, Provenance, RoadError, RoadPoint, corridor, csv, param,
    provenance, shipped_dir,
};

/// A road: centreline plus cross-section and provenance.
#[derive(Debug, Clone)]
pub struct Road {
    pub name: String,
    pub centreline: Centreline,
    /// Lane width used for scoring and for the mesh; default 3.6 m (12 ft,
    /// docs/design/roads.md §5.5).
    pub lane_width_m: f64,
    /// Lanes in the direction of travel; the centreline is the centre of the tracked lane.
    pub lane_count: usize,
    /// Fixed lane lines for a path that changes lane; `None`: one lane centred on the path.
    pub corridor: Option<corridor::LaneCorridor>,
    pub provenance: Provenance,
}

impl Road {
    pub const DEFAULT_LANE_WIDTH_M: f64 = 3.6;
    /// Two lanes each way on both I-84 and I-5 (docs/design/roads.md §3.2).
    pub const DEFAULT_LANE_COUNT: usize = 2;

    /// Load a `.csv` (the shared roads layout, or plain `x,y[,z]` / `lat,lon[,z]`) or a `.json`
    /// parametric description. Labels and attribution come from the road's metadata
    /// ([`provenance`]): a CSV's sidecar `<stem>.meta.json` (or a shipped road's sidecar whose
    /// pinned SHA-256 matches the file), a JSON description's `provenance` block. Never from the
    /// file name.
    pub fn from_file(path: &Path) -> Result<Road, RoadError> {
        let text = std::fs::read_to_string(path).map_err(|source| RoadError::Io {
            file: path.display().to_string(),
            source,
        })?;
        Self::from_text(path, &text)
    }

    /// [`Road::from_file`] on text already read from `path` (callers that hash the bytes they
    /// build from); `path` still picks the format, names the file in errors and locates the
    /// sidecar.
    pub fn from_text(path: &Path, text: &str) -> Result<Road, RoadError> {
        let file = path.display().to_string();
        if provenance::is_sidecar(path) {
            return Err(RoadError::Invalid(format!(
                "{file}: this is road metadata (a `{}` sidecar), not a road; load the road file beside it",
                provenance::SIDECAR_SUFFIX
            )));
        }
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "csv" => {
                let sidecar = provenance::for_csv(path, text.as_bytes(), &shipped_dir()?)?;
                let centreline = csv::load(&file, text)?;
                let (lane_width_m, lane_count) = sidecar.as_ref().map_or(
                    (Self::DEFAULT_LANE_WIDTH_M, Self::DEFAULT_LANE_COUNT),
                    |m| {
                        (
                            m.lane_width_m.unwrap_or(Self::DEFAULT_LANE_WIDTH_M),
                            m.lane_count.unwrap_or(Self::DEFAULT_LANE_COUNT),
                        )
                    },
                );
                if !(lane_width_m.is_finite() && lane_width_m > 0.0) || lane_count == 0 {
                    return Err(RoadError::Invalid(format!(
                        "{}: `lane_width_m` must be > 0 and `lane_count` ≥ 1, got {lane_width_m} and {lane_count}",
                        provenance::sidecar_path(path).display()
                    )));
                }
                Ok(Road {
                    name: stem,
                    centreline,
                    lane_width_m,
                    lane_count,
                    corridor: None,
                    provenance: Provenance {
                        file,
                        record: sidecar.map(|m| m.provenance),
                    },
                })
            }
            "json" => {
                let own = provenance::sidecar_path(path);
                if own.is_file() {
                    return Err(RoadError::Invalid(format!(
                        "{file}: a JSON road carries its metadata in its `provenance` block, but {} exists beside it; move its content into the description",
                        own.display()
                    )));
                }
                param::load(&file, text)
            }
            _ => Err(RoadError::Invalid(format!(
                "{file}: unknown road file type `.{ext}` (expected .csv or .json)"
            ))),
        }
    }

    pub fn length_m(&self) -> f64 {
        self.centreline.length_m()
    }

    pub fn eval(&self, s_m: f64) -> RoadPoint {
        self.centreline.eval(s_m)
    }

    /// Ground-plane geometry only: the controller's cheap evaluation.
    pub fn eval_plan(&self, s_m: f64) -> PlanPoint {
        self.centreline.eval_plan(s_m)
    }

    /// Ground-plane geometry and the superelevation, as [`Self::eval`] gives them, without the
    /// profile.
    pub fn eval_plan_banked(&self, s_m: f64) -> (PlanPoint, f64) {
        self.centreline.eval_plan_banked(s_m)
    }

    /// Project a world point; with `s_prev_m` the search is windowed (±`window_m`) around the
    /// previous station so hairpins and the figure-eight crossing never jump branches.
    pub fn project(
        &self,
        p: Point2<f64>,
        heading_rad: f64,
        s_prev_m: Option<f64>,
        window_m: f64,
    ) -> Projection {
        match s_prev_m {
            Some(s) => self.centreline.project_near(p, heading_rad, s, window_m),
            None => self.centreline.project_global(p, heading_rad),
        }
    }
}
