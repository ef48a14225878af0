//! Baseline controllers (docs/design/controller.md §12): fixed and Autoware-style adaptive pure
//! pursuit at the rear axle, Stanley at the steer axle. Same localisation and output saturations as
//! the clothoid controller.

use serde::{Deserialize, Serialize};

use super::{
    CONTROL_PERIOD_S, ControlError, ControlGeometry, ControllerInternals, LateralController,
    Localiser, Observation, SteerLimits, SteerSaturation, invalid, non_negative, path_pose,
    positive, to_local,
};
use crate::road::Projection;

/// Fixed-lookahead pure pursuit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PurePursuitConfig {
    /// L_d, 12 m: middle of the straight range, deliberately fixed
    /// (docs/design/controller.md §12 [ENG]).
    pub lookahead_m: f64,
    pub limits: SteerLimits,
}

impl Default for PurePursuitConfig {
    fn default() -> Self {
        Self {
            lookahead_m: 12.0,
            limits: SteerLimits::default(),
        }
    }
}

impl PurePursuitConfig {
    pub fn validate(&self) -> Result<(), ControlError> {
        positive("lookahead_m", self.lookahead_m)?;
        self.limits.validate("limits")
    }
}

/// Autoware-style adaptive pure pursuit (`autoware_pure_pursuit` defaults,
/// docs/design/controller.md §12).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptivePurePursuitConfig {
    /// k_v, 2.4 s.
    pub k_v_s: f64,
    /// k_e, 3.6 (lookahead grows with CTE, Autoware's convention).
    pub k_e: f64,
    /// k_κ, 120 m².
    pub k_kappa_m2: f64,
    /// CTE above which the k_e term is added, 0.5 m.
    pub e_threshold_m: f64,
    /// L_min, 4.35 m.
    pub min_lookahead_m: f64,
    /// L_max, 15 m.
    pub max_lookahead_m: f64,
    pub limits: SteerLimits,
}

impl Default for AdaptivePurePursuitConfig {
    fn default() -> Self {
        Self {
            k_v_s: 2.4,
            k_e: 3.6,
            k_kappa_m2: 120.0,
            e_threshold_m: 0.5,
            min_lookahead_m: 4.35,
            max_lookahead_m: 15.0,
            limits: SteerLimits::default(),
        }
    }
}

impl AdaptivePurePursuitConfig {
    pub fn validate(&self) -> Result<(), ControlError> {
        non_negative("k_v_s", self.k_v_s)?;
        non_negative("k_e", self.k_e)?;
        non_negative("k_kappa_m2", self.k_kappa_m2)?;
        non_negative("e_threshold_m", self.e_threshold_m)?;
        positive("min_lookahead_m", self.min_lookahead_m)?;
        if !(self.max_lookahead_m.is_finite() && self.max_lookahead_m >= self.min_lookahead_m) {
            return Err(invalid(
                "max_lookahead_m",
                format!(
                    "empty range [{}, {}] m",
                    self.min_lookahead_m, self.max_lookahead_m
                ),
            ));
        }
        self.limits.validate("limits")
    }

    fn lookahead_m(&self, speed_mps: f64, path_curvature_1pm: f64, cte_m: f64) -> f64 {
        let e_term = if cte_m.abs() >= self.e_threshold_m {
            (self.k_e * cte_m).abs()
        } else {
            0.0
        };
        ((self.k_v_s * speed_mps).abs() - (self.k_kappa_m2 * path_curvature_1pm).abs() + e_term)
            .clamp(self.min_lookahead_m, self.max_lookahead_m)
    }
}

/// Stanley (Hoffmann et al. 2007) at the steer axle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StanleyConfig {
    /// k, 0.5 1/s (PythonRobotics `stanley_controller.py`); tune in 0.3–3
    /// (docs/design/controller.md §12).
    pub k_per_s: f64,
    /// k_s softening speed, 1 m/s (docs/design/controller.md §12 [ENG]).
    pub k_s_mps: f64,
    pub limits: SteerLimits,
}

impl Default for StanleyConfig {
    fn default() -> Self {
        Self {
            k_per_s: 0.5,
            k_s_mps: 1.0,
            limits: SteerLimits::default(),
        }
    }
}

impl StanleyConfig {
    pub fn validate(&self) -> Result<(), ControlError> {
        positive("k_per_s", self.k_per_s)?;
        positive("k_s_mps", self.k_s_mps)?;
        self.limits.validate("limits")
    }
}

/// Localisation, saturation and internals shared by the geometric baselines.
struct Core {
    localiser: Localiser,
    saturation: SteerSaturation,
    internals: ControllerInternals,
}

impl Core {
    fn new(limits: SteerLimits) -> Self {
        Self {
            localiser: Localiser::new(),
            saturation: SteerSaturation::new(limits),
            internals: ControllerInternals::default(),
        }
    }

    fn locate(&mut self, obs: &Observation, heading_rad: f64) -> Result<Projection, ControlError> {
        obs.check_pose(heading_rad)?;
        let pr = self.localiser.locate(obs.road, obs.position, heading_rad);
        self.internals.cte_m = Some(-pr.lateral_m);
        Ok(pr)
    }

    fn finish(&mut self, demand_rad: f64, obs: &Observation) -> f64 {
        let (out, s, r) =
            self.saturation
                .apply(demand_rad, obs.steer_measured_rad, CONTROL_PERIOD_S);
        self.internals.steer_saturated = s;
        self.internals.rate_saturated = r;
        out
    }
}

enum PursuitLaw {
    Fixed(PurePursuitConfig),
    Adaptive(AdaptivePurePursuitConfig),
}

/// Pure pursuit, fixed or adaptive lookahead: δ = atan(2·L·sin α / l_d) with l_d the distance
/// to the lookahead point.
pub struct PurePursuit {
    law: PursuitLaw,
    wheelbase_m: f64,
    core: Core,
}

impl PurePursuit {
    pub fn new(cfg: PurePursuitConfig, geom: &ControlGeometry) -> Self {
        Self {
            law: PursuitLaw::Fixed(cfg),
            wheelbase_m: geom.wheelbase_m,
            core: Core::new(cfg.limits),
        }
    }

    pub fn adaptive(cfg: AdaptivePurePursuitConfig, geom: &ControlGeometry) -> Self {
        Self {
            law: PursuitLaw::Adaptive(cfg),
            wheelbase_m: geom.wheelbase_m,
            core: Core::new(cfg.limits),
        }
    }
}

impl LateralController for PurePursuit {
    fn step(&mut self, obs: &Observation) -> Result<f64, ControlError> {
        let pr = self.core.locate(obs, obs.heading_rad)?;
        let l_d = match &self.law {
            PursuitLaw::Fixed(c) => c.lookahead_m,
            PursuitLaw::Adaptive(c) => c.lookahead_m(
                obs.speed_mps,
                obs.road.eval_plan(pr.s_m).curvature_1pm,
                pr.lateral_m,
            ),
        };
        let (target, _) = path_pose(obs.road, pr.s_m + l_d);
        let local = to_local(target - obs.position, obs.heading_rad);
        let dist = local.norm().max(1e-3);
        let sin_alpha = local.y / dist;
        let curvature = 2.0 * sin_alpha / dist;
        let it = &mut self.core.internals;
        it.lookahead_m = Some(l_d);
        it.lookahead_point = Some([target.x, target.y]);
        it.curvature_cmd_1pm = Some(curvature);
        Ok(self.core.finish((self.wheelbase_m * curvature).atan(), obs))
    }

    fn internals(&self) -> &ControllerInternals {
        &self.core.internals
    }

    fn name(&self) -> &str {
        match self.law {
            PursuitLaw::Fixed(_) => "pure_pursuit",
            PursuitLaw::Adaptive(_) => "adaptive_pure_pursuit",
        }
    }
}

/// Stanley: δ = ψ_e + atan(k·e/(k_s + v)), ψ_e from the body heading, e + when the path is left.
pub struct Stanley {
    cfg: StanleyConfig,
    core: Core,
}

impl Stanley {
    pub fn new(cfg: StanleyConfig, _geom: &ControlGeometry) -> Self {
        Self {
            cfg,
            core: Core::new(cfg.limits),
        }
    }
}

impl LateralController for Stanley {
    fn step(&mut self, obs: &Observation) -> Result<f64, ControlError> {
        let pr = self.core.locate(obs, obs.body_heading_rad)?;
        let e = -pr.lateral_m;
        let demand = pr.heading_error_rad
            + (self.cfg.k_per_s * e).atan2(self.cfg.k_s_mps + obs.speed_mps.abs());
        Ok(self.core.finish(demand, obs))
    }

    fn internals(&self) -> &ControllerInternals {
        &self.core.internals
    }

    fn name(&self) -> &str {
        "stanley"
    }
}
