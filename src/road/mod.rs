//! Roads: the centreline the controllers track, the lanes they are scored in, and the
//! triangle mesh the wheels' rays hit. Everything downstream (plant, controllers, metrics)
//! reads the road through [`Road`].

mod centreline;
mod csv;
pub mod inspect;
pub mod lane_change;
pub mod mesh;
mod param;

pub use centreline::{Centreline, Node, PlanPoint, Projection, RoadPoint, wrap_angle};
pub use param::{Element, Geometry, Placement, RoadDescription};

use std::path::{Path, PathBuf};

use nalgebra::Point2;

/// Attribution that must travel with the I-84 files and anything made from them (roads.md §9).
pub const ODBL_ATTRIBUTION: &str = "Road geometry © OpenStreetMap contributors, available under the Open Database License (ODbL) 1.0; simplified extract by MileCheck (milecheck/milecheck.github.io).";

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
}

/// Where a road came from, so reports can carry the right attribution and labels.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Provenance {
    /// Licence attribution that must travel with results built from this road (ODbL for I-84).
    pub attribution: Option<String>,
    /// True for stand-ins that are not survey data (the I-5 file): label results "synthetic".
    pub synthetic: bool,
    /// Free text: source file, generator and its parameters.
    pub source: String,
}

/// A road: centreline plus cross-section and provenance.
#[derive(Debug, Clone)]
pub struct Road {
    pub name: String,
    pub centreline: Centreline,
    /// Lane width used for scoring and for the mesh; default 3.6 m (12 ft, roads.md §5).
    pub lane_width_m: f64,
    /// Lanes in the direction of travel; the centreline is the centre of the tracked lane.
    pub lane_count: usize,
    pub provenance: Provenance,
}

impl Road {
    pub const DEFAULT_LANE_WIDTH_M: f64 = 3.6;
    /// Two lanes each way on both I-84 and I-5 (roads.md §3.2).
    pub const DEFAULT_LANE_COUNT: usize = 2;

    /// Load a `.csv` (the shared roads layout, or plain `x,y[,z]` / `lat,lon[,z]`) or a `.json`
    /// parametric description. I-84 files (stem starting `i84`) get the ODbL attribution;
    /// the I-5 stand-in (stem containing `synthetic` or `i5_shasta`) is labelled synthetic.
    pub fn from_file(path: &Path) -> Result<Road, RoadError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| RoadError::Io {
            file: file.clone(),
            source,
        })?;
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
                let centreline = csv::load(&file, &text)?;
                let synthetic = stem.contains("synthetic") || stem.starts_with("i5_shasta");
                let name = if synthetic && !stem.contains("synthetic") {
                    format!("{stem} (synthetic)")
                } else {
                    stem.clone()
                };
                Ok(Road {
                    name,
                    centreline,
                    lane_width_m: Self::DEFAULT_LANE_WIDTH_M,
                    lane_count: Self::DEFAULT_LANE_COUNT,
                    provenance: Provenance {
                        attribution: stem
                            .starts_with("i84")
                            .then(|| ODBL_ATTRIBUTION.to_string()),
                        synthetic,
                        source: file,
                    },
                })
            }
            "json" => param::load(&file, &text),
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

/// Directory of the shipped roads (`roads/` in the crate).
pub fn shipped_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("roads")
}

/// Names of the shipped roads: the stems of `roads/*.csv` and `roads/*.json`, sorted.
pub fn shipped_names() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(shipped_dir())
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let p = e.path();
            let ext = p.extension()?.to_str()?;
            (ext == "csv" || ext == "json").then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    names.sort();
    names.dedup();
    names
}

/// A shipped road by name (`i84_cabbage_hill_wb`, `i5_shasta_lake`, `straight`, ...), from
/// `roads/<name>.csv` or `roads/<name>.json`. An unknown name lists the valid ones.
pub fn shipped(name: &str) -> Result<Road, RoadError> {
    let dir = shipped_dir();
    for ext in ["csv", "json"] {
        let p = dir.join(format!("{name}.{ext}"));
        if p.is_file() {
            return Road::from_file(&p);
        }
    }
    Err(RoadError::UnknownRoad {
        name: name.to_string(),
        valid: shipped_names(),
    })
}
