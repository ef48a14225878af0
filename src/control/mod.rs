//! Lateral controllers (clothoid with the paper's enhancements, pure pursuit, Stanley) and
//! longitudinal speed control. Every controller runs at the controller rate (10 ms), localises
//! with [`crate::road::Road::project`] in a window around its previous station, and returns a road-wheel
//! steer command that has passed the shared saturations (docs/design/controller.md §9).

mod articulated;
mod baselines;
mod classify;
mod clothoid;
mod clothoid_controller;
mod config;
mod external;
mod frechet;
mod interface;
mod internals;
mod lead;
mod lookahead;
mod lqr;
mod maps;
mod mpc;
pub mod speed;
mod steady;

pub use articulated::TrailerModel;
pub use baselines::{
    AdaptivePurePursuitConfig, PurePursuit, PurePursuitConfig, Stanley, StanleyConfig,
};
pub use classify::{
    ClassRanges, ClassificationConfig, CurvatureEstimator, OfflineClasses, SegmentClassifier,
};
pub use clothoid::{
    Clothoid, ClothoidSolution, R1_MAX_ITERATIONS, R1_MAX_TURN_RAD, R1_TOLERANCE_M, solve_g1,
    solve_r1,
};
pub use clothoid_controller::{
    CandidateConfig, ClothoidConfig, ClothoidController, ClothoidLimits, FallbackLookahead,
    FrechetConfig, HeadingSource, Kappa0Source, LeadConfig, PlanFit, RankingWeights,
    TangentialCheckConfig,
};
pub use config::ControllerConfig;
pub use external::{
    ExternalConfig, ExternalContext, ExternalController, PROTOCOL_VERSION, split_command_line,
};
pub use frechet::{DiscreteFrechet, discrete_frechet};
pub use interface::{
    CONTROL_PERIOD_S, ControlError, ControlGeometry, LateralController, Observation, SteerLimits,
    path_pose,
};
pub(crate) use interface::{
    SteerSaturation, invalid, low_pass_gain, non_negative, positive, to_local,
};
pub use internals::{ControllerInternals, RejectReason, Rejection, SegmentClass};
pub use lead::LeadFilter;
pub use lookahead::{LookaheadRateControl, RateControlConfig, RateStep};
pub use lqr::{
    Lqr, LqrConfig, LqrDesign, LqrWeights, PreviewConfig, SingleTrackModel, SpeedSchedule, expm,
    lqr_gain, preview_gains, solve_dare, zoh,
};
pub use maps::{CurvatureMapConfig, CurvatureToSteer, KinematicMap, SteerLookup, UndersteerMap};
pub use mpc::{Mpc, MpcConfig, MpcHorizon, MpcProblem, MpcQp, unconstrained_optimum};
pub use steady::{SteadyStateSource, TrailerWeights};
