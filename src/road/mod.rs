//! Roads: the centreline the controllers track, the lanes they are scored in, and the
//! triangle mesh the wheels' rays hit. Everything downstream (plant, controllers, metrics)
//! reads the road through [`Road`].

mod centreline;
pub mod corridor;
mod csv;
pub mod inspect;
pub mod lane_change;
mod localiser;
pub mod mesh;
mod param;
pub mod provenance;

pub use centreline::{Centreline, Node, PlanPoint, Projection, RoadPoint, wrap_angle};
pub use localiser::{LOCALISATION_WINDOW_M, Localiser};
pub use param::{Element, Geometry, Placement, RoadDescription};
pub use provenance::{
    DataKind, Part, Parts, Provenance, ProvenanceRecord, Sidecar, USER_ROAD_LABEL,
};

use std::path::{Path, PathBuf};

use nalgebra::Point2;

/// What went wrong reading or building a road, with where.
#[derive(Debug, thiserror::Error)]
pub enum RoadError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: line {line}, column `{column}`: {message}")]
    Parse {
        file: String,
        line: usize,
        column: String,
        message: String,
    },
    #[error("{file}: a road needs at least 3 points, got {count}")]
    TooFewPoints { file: String, count: usize },
    #[error("{file}: line {line}, column `{column}`: value is NaN or infinite")]
    NonFinite {
        file: String,
        line: usize,
        column: String,
    },
    #[error("{file}: line {line}: station {s_m} m does not increase (previous {prev_s_m} m)")]
    NonIncreasingStation {
        file: String,
        line: usize,
        s_m: f64,
        prev_s_m: f64,
    },
    #[error("{file}: line {line}: point repeats the previous one")]
    DuplicatePoint { file: String, line: usize },
    #[error(
        "{file}: line {line}: {distance_m:.1} m from the previous point, more than 10× the median spacing {median_m:.2} m (gap in the data?)"
    )]
    Jump {
        file: String,
        line: usize,
        distance_m: f64,
        median_m: f64,
    },
    #[error("{file}: line {line}, column {column}: {message}")]
    Json {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("unknown road `{name}`; shipped roads: {}", valid.join(", "))]
    UnknownRoad { name: String, valid: Vec<String> },
    #[error("{0}")]
    Invalid(String),
    #[error("{0}")]
    Data(#[from] crate::data::DataError),
}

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

/// Directory of the shipped roads: `roads/` in the data directory ([`crate::data`]).
pub fn shipped_dir() -> Result<PathBuf, RoadError> {
    Ok(crate::data::root()?.join("roads"))
}

/// Names of the shipped roads: the stems of `roads/*.csv` and `roads/*.json`, sorted.
pub fn shipped_names() -> Result<Vec<String>, RoadError> {
    let mut names: Vec<String> = std::fs::read_dir(shipped_dir()?)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let p = e.path();
            let ext = p.extension()?.to_str()?;
            let wanted = (ext == "csv" || ext == "json") && !provenance::is_sidecar(&p);
            wanted.then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    names.sort();
    names.dedup();
    Ok(names)
}

/// A shipped road by name (`i84_cabbage_hill_wb`, `i5_shasta_lake`, `straight`, ...), from
/// `roads/<name>.csv` or `roads/<name>.json`. An unknown name lists the valid ones.
pub fn shipped(name: &str) -> Result<Road, RoadError> {
    Road::from_file(&shipped_path(name)?)
}

/// The file of a shipped road: `roads/<name>.csv` or `roads/<name>.json`. An unknown name lists
/// the valid ones.
pub fn shipped_path(name: &str) -> Result<PathBuf, RoadError> {
    let dir = shipped_dir()?;
    ["csv", "json"]
        .iter()
        .map(|ext| dir.join(format!("{name}.{ext}")))
        .find(|p| p.is_file())
        .ok_or_else(|| RoadError::UnknownRoad {
            name: name.to_string(),
            valid: shipped_names().unwrap_or_default(),
        })
}
