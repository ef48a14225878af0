//! The controller a scenario runs, as configuration: one variant per controller, checked and
//! built into a [`LateralController`].

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{
    AdaptivePurePursuitConfig, ClothoidConfig, ClothoidController, ControlError, ControlGeometry,
    CurvatureMapConfig, CurvatureToSteer, ExternalConfig, ExternalContext, ExternalController,
    LateralController, Lqr, LqrConfig, Mpc, MpcConfig, PurePursuit, PurePursuitConfig, Stanley,
    StanleyConfig, SteadyStateSource,
};
use crate::vehicle::Point;

/// Which controller a scenario runs, with its parameters. Unknown controller names and fields
/// are serde errors that name them; [`ControllerConfig::validate`] checks ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControllerConfig {
    Clothoid(ClothoidConfig),
    PurePursuit(PurePursuitConfig),
    AdaptivePurePursuit(AdaptivePurePursuitConfig),
    Stanley(StanleyConfig),
    /// A controller in another process (docs/external-controller.md).
    External(ExternalConfig),
    /// LQR with preview on the dynamic single-track error model.
    Lqr(LqrConfig),
    /// Linear MPC on the same model, with steer and steer-rate constraints.
    Mpc(MpcConfig),
}

impl ControllerConfig {
    /// Parse JSON (scenario files embed this), then validate ranges.
    pub fn from_json(text: &str) -> Result<Self, ControlError> {
        let cfg: Self = serde_json::from_str(text).map_err(|e| ControlError::InvalidConfig {
            field: format!("line {}, column {}", e.line(), e.column()),
            message: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Range checks; every error names the offending field.
    pub fn validate(&self) -> Result<(), ControlError> {
        match self {
            Self::Clothoid(c) => c.validate(),
            Self::PurePursuit(c) => c.validate(),
            Self::AdaptivePurePursuit(c) => c.validate(),
            Self::Stanley(c) => c.validate(),
            Self::External(c) => c.validate(),
            Self::Lqr(c) => c.validate(),
            Self::Mpc(c) => c.validate(),
        }
    }

    /// Build the controller. `map` is the curvature-to-steer LUT; it is used only when the
    /// config asks for `curvature_map: {"type": "lut"}` (otherwise the kinematic/understeer maps are built here).
    pub fn build(
        &self,
        geom: &ControlGeometry,
        map: Option<Arc<dyn CurvatureToSteer>>,
    ) -> Result<Box<dyn LateralController>, ControlError> {
        self.validate()?;
        geom.point_behind_steer_axle_m(&self.tracking_point())?;
        Ok(match self {
            Self::Clothoid(c) => Box::new(ClothoidController::new(c.clone(), geom, map)?),
            Self::PurePursuit(c) => Box::new(PurePursuit::new(*c, geom, map)?),
            Self::AdaptivePurePursuit(c) => Box::new(PurePursuit::adaptive(*c, geom, map)?),
            Self::Stanley(c) => Box::new(Stanley::new(*c, geom)),
            Self::External(c) => Box::new(ExternalController::new(c.clone(), geom)?),
            Self::Lqr(c) => Box::new(Lqr::new(*c, geom, map)?),
            Self::Mpc(c) => Box::new(Mpc::new(*c, geom, map)?),
        })
    }

    /// The point whose pose the sim must put in [`Observation`].
    pub fn tracking_point(&self) -> Point {
        match self {
            Self::Clothoid(c) => c.tracking_point,
            Self::PurePursuit(_) | Self::AdaptivePurePursuit(_) => Point::DriveAxle,
            Self::Stanley(_) => Point::SteerAxle,
            Self::External(c) => c.tracking_point,
            Self::Lqr(c) => c.tracking_point(),
            Self::Mpc(c) => c.tracking_point(),
        }
    }

    /// The controller type as written in config files.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Clothoid(_) => "clothoid",
            Self::PurePursuit(_) => "pure_pursuit",
            Self::AdaptivePurePursuit(_) => "adaptive_pure_pursuit",
            Self::Stanley(_) => "stanley",
            Self::External(_) => "external",
            Self::Lqr(_) => "lqr",
            Self::Mpc(_) => "mpc",
        }
    }

    /// Record where the config was read, for controllers with paths in it (an external
    /// controller's command resolves against `base_dir`) and for naming the run to them.
    pub fn bind(&mut self, scenario: &str, base_dir: &std::path::Path) {
        if let Self::External(c) = self {
            c.context = ExternalContext {
                scenario: scenario.to_string(),
                base_dir: base_dir.to_path_buf(),
            };
        }
    }

    /// The curvature-to-steer map the config names, for the controllers that use one.
    pub fn curvature_map(&self) -> Option<CurvatureMapConfig> {
        match self {
            Self::Clothoid(c) => Some(c.curvature_map),
            Self::PurePursuit(c) => Some(c.curvature_map),
            Self::AdaptivePurePursuit(c) => Some(c.curvature_map),
            // The LQR and the MPC read steady states, not a map, from the table: `lut` there
            // means the same.
            Self::Lqr(LqrConfig { steady_state, .. })
            | Self::Mpc(MpcConfig { steady_state, .. }) => {
                (*steady_state == SteadyStateSource::Lut).then_some(CurvatureMapConfig::Lut)
            }
            Self::Stanley(_) | Self::External(_) => None,
        }
    }

    /// Whether `build` needs a curvature-to-steer table.
    pub fn uses_lut(&self) -> bool {
        self.curvature_map() == Some(CurvatureMapConfig::Lut)
    }
}
