//! Roads: the centreline the controllers track, the lanes they are scored in, and the
//! triangle mesh the wheels' rays hit. Everything downstream (plant, controllers, metrics)
//! reads the road through [`Road`].

mod centreline;

pub use centreline::{Centreline, Node, Projection, RoadPoint, wrap_angle};

use nalgebra::Point2;

/// What went wrong reading or building a road, with where.
#[derive(Debug, thiserror::Error)]
pub enum RoadError {
    #[error("a road needs at least 3 points, got {count}")]
    TooFewPoints { count: usize },
    #[error("point {index}: a value is NaN or infinite")]
    NonFinite { index: usize },
    #[error("point {index}: station {s_m} m does not increase")]
    NonIncreasingStation { index: usize, s_m: f64 },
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

    pub fn length_m(&self) -> f64 {
        self.centreline.length_m()
    }

    pub fn eval(&self, s_m: f64) -> RoadPoint {
        self.centreline.eval(s_m)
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
