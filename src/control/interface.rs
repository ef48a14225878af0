//! What every lateral controller shares: the observation it gets, the trait it implements, the
//! vehicle geometry and steering limits it is built with, and its errors.

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use super::ControllerInternals;
use crate::road::Road;
use crate::vehicle::Point;

/// Controller period T_s (docs/design/controller.md §0, [PUB] 100 Hz).
pub const CONTROL_PERIOD_S: f64 = 0.01;

/// Per-period gain of a first-order low-pass with time constant `tau_s` (1 at 0 s: no filter).
pub(crate) fn low_pass_gain(tau_s: f64) -> f64 {
    if tau_s > 0.0 {
        (CONTROL_PERIOD_S / tau_s).min(1.0)
    } else {
        1.0
    }
}

/// What went wrong building or running a controller, naming the field at fault.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    #[error("controller config: field `{field}`: {message}")]
    InvalidConfig { field: String, message: String },
    #[error("speed profile: {0}")]
    SpeedProfile(String),
    #[error("observation at t = {time_s} s: {message}")]
    BadObservation { time_s: f64, message: String },
    /// An external controller process failed: did not start, exited, hung or replied badly.
    #[error("external controller: {0}")]
    External(String),
}

pub(crate) fn invalid(field: &str, message: impl Into<String>) -> ControlError {
    ControlError::InvalidConfig {
        field: field.to_string(),
        message: message.into(),
    }
}

/// Geometry the controllers and the kinematic maps need, built from `VehicleParams` by the sim.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlGeometry {
    /// Steer axle to rear (drive) axle, L1 = 3.5 m for the paper's tractor [PUB].
    pub wheelbase_m: f64,
    /// Tractor body ahead of the steer axle (bumper), for rejecting off-vehicle tracking points.
    pub front_overhang_m: f64,
    /// Tractor body behind the rear axle, for rejecting off-vehicle tracking points.
    pub rear_overhang_m: f64,
    /// Fifth-wheel coupling behind the steer axle; `None` without a fifth wheel.
    pub hitch_behind_steer_axle_m: Option<f64>,
    /// Trailer CG behind the hitch; `None` without a trailer.
    pub trailer_cg_behind_hitch_m: Option<f64>,
    /// Trailer axle behind the hitch; `None` without a trailer.
    pub trailer_axle_behind_hitch_m: Option<f64>,
}

impl ControlGeometry {
    /// The paper's tractor alone: 3.5 m wheelbase [PUB], overhangs 1.5 m / 1.0 m [ENG].
    pub fn tractor(wheelbase_m: f64) -> Self {
        Self {
            wheelbase_m,
            front_overhang_m: 1.5,
            rear_overhang_m: 1.0,
            hitch_behind_steer_axle_m: Some(wheelbase_m - 0.3),
            trailer_cg_behind_hitch_m: None,
            trailer_axle_behind_hitch_m: None,
        }
    }

    /// Distance of a tracking point behind the steer axle along the tractor centreline, or
    /// `None` for a point on the trailer. Errors name the field when the point is not on the vehicle.
    pub fn point_behind_steer_axle_m(&self, point: &Point) -> Result<Option<f64>, ControlError> {
        match *point {
            Point::SteerAxle => Ok(Some(0.0)),
            Point::DriveAxle => Ok(Some(self.wheelbase_m)),
            Point::Centreline {
                behind_steer_axle_m: d,
            } => {
                let (lo, hi) = (
                    -self.front_overhang_m,
                    self.wheelbase_m + self.rear_overhang_m,
                );
                if !(d.is_finite() && (lo..=hi).contains(&d)) {
                    return Err(invalid(
                        "tracking_point.behind_steer_axle_m",
                        format!(
                            "{d} m is off the tractor (allowed {lo} … {hi} m behind the steer axle)"
                        ),
                    ));
                }
                Ok(Some(d))
            }
            Point::Hitch => self.hitch_behind_steer_axle_m.map(Some).ok_or_else(|| {
                invalid(
                    "tracking_point",
                    "hitch requested but the vehicle has no fifth wheel",
                )
            }),
            Point::TrailerCg | Point::TrailerAxle => {
                let on_trailer = match point {
                    Point::TrailerCg => self.trailer_cg_behind_hitch_m,
                    _ => self.trailer_axle_behind_hitch_m,
                };
                if on_trailer.is_none() || self.hitch_behind_steer_axle_m.is_none() {
                    return Err(invalid(
                        "tracking_point",
                        format!("{} requested but the vehicle has no trailer", point.name()),
                    ));
                }
                Ok(None)
            }
        }
    }
}

/// One controller input, every 10 ms. Pose is of the tracking point, world frame.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    pub time_s: f64,
    /// Tracking-point position, world x, y.
    pub position: Point2<f64>,
    /// Course of the tracking point's velocity (body heading below 2 m/s), rad from east, CCW.
    pub heading_rad: f64,
    /// Tractor body heading, rad from east, CCW.
    pub body_heading_rad: f64,
    /// Tractor forward speed.
    pub speed_mps: f64,
    pub yaw_rate_radps: f64,
    /// Measured road-wheel angle.
    pub steer_measured_rad: f64,
    pub articulation_rad: f64,
    /// The reference path.
    pub road: &'a Road,
}

impl Observation<'_> {
    /// Refuse a non-finite pose or speed (a diverging plant or a broken sensor model) before a
    /// controller localises with it; `heading_rad` is the heading the controller uses.
    pub(crate) fn check_pose(&self, heading_rad: f64) -> Result<(), ControlError> {
        if self.position.x.is_finite()
            && self.position.y.is_finite()
            && heading_rad.is_finite()
            && self.speed_mps.is_finite()
        {
            Ok(())
        } else {
            Err(ControlError::BadObservation {
                time_s: self.time_s,
                message: "non-finite pose or speed".into(),
            })
        }
    }
}

/// A lateral controller: observation in, road-wheel steer command out.
pub trait LateralController: Send {
    fn step(&mut self, obs: &Observation) -> Result<f64, ControlError>;
    fn internals(&self) -> &ControllerInternals;
    fn name(&self) -> &str;
}

/// Output saturations shared by every controller (docs/design/controller.md §9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SteerLimits {
    /// |δ| bound, rad; 0.55 rad from the CommonRoad truck set (docs/design/controller.md §9 [ENG]).
    pub max_steer_rad: f64,
    /// |δ̇| bound applied by the controller after the lead filter, rad/s; 0.35
    /// (docs/design/controller.md §9 [ENG]).
    pub max_steer_rate_radps: f64,
}

impl Default for SteerLimits {
    fn default() -> Self {
        Self {
            max_steer_rad: 0.55,
            max_steer_rate_radps: 0.35,
        }
    }
}

impl SteerLimits {
    pub(crate) fn validate(&self, prefix: &str) -> Result<(), ControlError> {
        positive(&format!("{prefix}.max_steer_rad"), self.max_steer_rad)?;
        positive(
            &format!("{prefix}.max_steer_rate_radps"),
            self.max_steer_rate_radps,
        )
    }
}

/// Applies [`SteerLimits`] with memory of the previous output.
#[derive(Debug, Clone)]
pub(crate) struct SteerSaturation {
    limits: SteerLimits,
    prev_rad: Option<f64>,
}

impl SteerSaturation {
    pub(crate) fn new(limits: SteerLimits) -> Self {
        Self {
            limits,
            prev_rad: None,
        }
    }

    /// Saturate angle then rate; the first call is rate-limited from the measured angle.
    /// Returns (δ, angle saturated, rate saturated).
    pub(crate) fn apply(
        &mut self,
        demand_rad: f64,
        measured_rad: f64,
        dt_s: f64,
    ) -> (f64, bool, bool) {
        let max = self.limits.max_steer_rad;
        let angle = demand_rad.clamp(-max, max);
        let prev = self.prev_rad.unwrap_or(measured_rad);
        let step = self.limits.max_steer_rate_radps * dt_s;
        let out = angle.clamp(prev - step, prev + step);
        self.prev_rad = Some(out);
        (out, angle != demand_rad, out != angle)
    }
}

/// Path position and heading at a station; beyond the road end the path continues straight
/// along the end tangent, so lookahead points never collapse onto the last node.
pub fn path_pose(road: &Road, s_m: f64) -> (Point2<f64>, f64) {
    let len = road.length_m();
    let rp = road.eval_plan(s_m);
    if s_m > len {
        (rp.position + rp.tangent() * (s_m - len), rp.heading_rad)
    } else {
        (rp.position, rp.heading_rad)
    }
}

/// A world vector in a frame with the given heading (x forward, y left).
pub(crate) fn to_local(v: nalgebra::Vector2<f64>, heading_rad: f64) -> nalgebra::Vector2<f64> {
    let (s, c) = heading_rad.sin_cos();
    nalgebra::Vector2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
}

pub(crate) fn positive(field: &str, v: f64) -> Result<(), ControlError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be positive and finite, got {v}"),
        ))
    }
}

pub(crate) fn non_negative(field: &str, v: f64) -> Result<(), ControlError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("must be ≥ 0 and finite, got {v}")))
    }
}
