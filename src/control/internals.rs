//! What a controller exposes each step for logging and review.

use serde::Serialize;

/// Trajectory segment class of the road ahead (docs/design/controller.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentClass {
    Straight,
    Moderate,
    Tight,
}

/// Why a candidate lookahead was rejected.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum RejectReason {
    /// End tangent of the clothoid mismatches the path tangent by more than θ_tol.
    TangentMismatch { mismatch_rad: f64 },
    /// Fréchet distance exceeds the start offset by more than ε_F.
    Frechet { excess_m: f64 },
    /// Newton did not converge on this candidate.
    NoConvergence,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rejection {
    pub lookahead_m: f64,
    pub reason: RejectReason,
}

/// Per-step internals of a lateral controller; fields a controller does not have stay `None`/empty.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ControllerInternals {
    pub lookahead_m: Option<f64>,
    /// World x, y of the lookahead point.
    pub lookahead_point: Option<[f64; 2]>,
    /// The chosen plan (clothoid) sampled in world x, y.
    pub plan: Vec<[f64; 2]>,
    pub segment_class: Option<SegmentClass>,
    pub curvature_cmd_1pm: Option<f64>,
    /// Curvature added to the command for what the map misses (the clothoid's trim).
    pub curvature_trim_1pm: Option<f64>,
    /// Cross-track error the controller saw (+ when the path lies left of the tracking point).
    pub cte_m: Option<f64>,
    pub rejected: Vec<Rejection>,
    /// No candidate passed the checks; the minimum-cost one was used and this is flagged.
    pub no_survivor: bool,
    pub lut_saturated: bool,
    pub steer_saturated: bool,
    pub rate_saturated: bool,
    /// The optimiser's QP gave no solution this step (its status); the step fell back.
    pub solver_failure: Option<&'static str>,
}
