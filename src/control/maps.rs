//! Curvature-to-steer maps f_P(v, κ) per tracking point (docs/design/controller.md §7). The
//! kinematic and understeer maps live here; the empirical LUT (src/lut) implements the same trait.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{ControlError, ControlGeometry, invalid};
use crate::vehicle::Point;

/// Result of a map lookup; `saturated` when the curvature is outside what the map covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteerLookup {
    pub steer_rad: f64,
    pub saturated: bool,
}

/// Steady-state relation between road-wheel angle and the path curvature of a tracking point.
pub trait CurvatureToSteer: Send + Sync {
    fn steer_for(&self, point: &Point, speed_mps: f64, curvature_1pm: f64) -> SteerLookup;
    fn curvature_for(&self, point: &Point, speed_mps: f64, steer_rad: f64) -> f64;
    /// Steady-state sideslip of the point on a path of this curvature: the angle from its body's
    /// x axis to its velocity, rad (+ left). None when the map has no data for it (a table built
    /// before sideslip was recorded).
    fn steady_sideslip_rad(&self, point: &Point, speed_mps: f64, curvature_1pm: f64)
    -> Option<f64>;
    /// [`Self::steer_for`] and [`Self::steady_sideslip_rad`] at each curvature of `curvatures_1pm`
    /// at one speed, into `out` (a table finds its cells once for all of them: the model-based
    /// controllers read the steady state at every previewed point each step).
    fn steady_for_each(
        &self,
        point: &Point,
        speed_mps: f64,
        curvatures_1pm: &[f64],
        out: &mut [(SteerLookup, Option<f64>)],
    ) {
        for (&k, o) in curvatures_1pm.iter().zip(out) {
            *o = (
                self.steer_for(point, speed_mps, k),
                self.steady_sideslip_rad(point, speed_mps, k),
            );
        }
    }
}

/// Which map the clothoid controller uses.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum CurvatureMapConfig {
    /// Low-speed kinematics (Ackermann, no slip) at the tracking point
    /// (docs/design/controller.md §7.1 option 1).
    #[default]
    Kinematic,
    /// Steady-state single track δ = δ_kin + K_us·v²·κ_rear (docs/design/controller.md §7.1
    /// option 2).
    Understeer {
        /// Understeer gradient K_us in s² (rad per (m/s²) of lateral acceleration); from the
        /// vehicle model (no published value; ≥ 0).
        understeer_gradient_s2: f64,
    },
    /// The empirical LUT passed to `ControllerConfig::build` (docs/design/controller.md §7.1 option
    /// 3 [PUB]).
    Lut,
}

/// Kinematic steady turning: every point of the tractor moves on a circle about the rear-axle
/// centre line, R_P² = R_rear² + q with q = (distance from the rear axle)². For the trailer CG,
/// q = c_h² − L_t² + (L_t − l_cg)² (hitch radius, then trailer-axle radius, then CG offset).
impl CurvatureMapConfig {
    pub(crate) fn is_kinematic(&self) -> bool {
        *self == Self::Kinematic
    }

    /// The map this config names; `lut` is the table the scenario supplied (refused when a
    /// `lut` map is asked for without one).
    pub fn build(
        &self,
        geom: &ControlGeometry,
        lut: Option<Arc<dyn CurvatureToSteer>>,
    ) -> Result<Arc<dyn CurvatureToSteer>, ControlError> {
        Ok(match *self {
            Self::Kinematic => Arc::new(KinematicMap::new(geom)),
            Self::Understeer {
                understeer_gradient_s2,
            } => Arc::new(UndersteerMap::new(geom, understeer_gradient_s2)?),
            Self::Lut => lut.ok_or_else(|| {
                invalid(
                    "curvature_map",
                    "`lut` requested but no LUT was supplied to build()",
                )
            })?,
        })
    }
}

#[derive(Debug, Clone)]
pub struct KinematicMap {
    wheelbase_m: f64,
    hitch_ahead_of_rear_m: Option<f64>,
    trailer: Option<(f64, f64)>,
}

impl KinematicMap {
    pub fn new(geom: &ControlGeometry) -> Self {
        Self {
            wheelbase_m: geom.wheelbase_m,
            hitch_ahead_of_rear_m: geom.hitch_behind_steer_axle_m.map(|h| geom.wheelbase_m - h),
            trailer: geom
                .trailer_axle_behind_hitch_m
                .zip(geom.trailer_cg_behind_hitch_m),
        }
    }

    /// q for a point (m²): d² on the tractor (d = [`Self::ahead_of_axle_m`]); for a trailer
    /// point, the hitch radius, then the trailer-axle radius, then d along the trailer.
    fn offset_sq_m2(&self, point: &Point) -> f64 {
        let d = self.ahead_of_axle_m(point);
        match *point {
            Point::TrailerCg | Point::TrailerAxle => {
                let ch = self.hitch_ahead_of_rear_m.unwrap_or(0.0);
                let lt = self.trailer.map_or(0.0, |(lt, _)| lt);
                ch * ch - lt * lt + d.powi(2)
            }
            _ => d.powi(2),
        }
    }

    /// Rear-axle curvature giving point curvature κ_P; saturated when unreachable kinematically.
    fn rear_curvature(&self, point: &Point, kappa_p: f64) -> (f64, bool) {
        let q = self.offset_sq_m2(point);
        // At the rear axle the map is the identity; exactly, so a rear-axle law through it
        // (pure pursuit) is bit-identical to atan(L·κ).
        if kappa_p == 0.0 || q == 0.0 {
            return (kappa_p, false);
        }
        let r2 = 1.0 / (kappa_p * kappa_p) - q;
        // Below R_rear = 0.1 m the steer angle is ≈ 90°: treat as unreachable.
        if r2 <= 0.01 {
            return (kappa_p.signum() * 10.0, true);
        }
        (kappa_p.signum() / r2.sqrt(), false)
    }

    /// Distance of the point ahead of its body's no-slip axle (the tractor's rear axle, or the
    /// trailer axle for a trailer point), m; unknown geometry falls back to the axle itself.
    fn ahead_of_axle_m(&self, point: &Point) -> f64 {
        let l = self.wheelbase_m;
        match *point {
            Point::SteerAxle => l,
            Point::DriveAxle => 0.0,
            Point::Centreline {
                behind_steer_axle_m,
            } => l - behind_steer_axle_m,
            Point::Hitch => self.hitch_ahead_of_rear_m.unwrap_or(0.0),
            Point::TrailerCg => self.trailer.map_or(0.0, |(lt, lcg)| lt - lcg),
            Point::TrailerAxle => 0.0,
        }
    }

    fn point_curvature(&self, point: &Point, kappa_rear: f64) -> f64 {
        let q = self.offset_sq_m2(point);
        if kappa_rear == 0.0 || q == 0.0 {
            return kappa_rear;
        }
        let r2 = 1.0 / (kappa_rear * kappa_rear) + q;
        if r2 <= 0.0 {
            return kappa_rear.signum() * 1e3;
        }
        kappa_rear.signum() / r2.sqrt()
    }
}

impl CurvatureToSteer for KinematicMap {
    fn steer_for(&self, point: &Point, _speed_mps: f64, curvature_1pm: f64) -> SteerLookup {
        let (kr, saturated) = self.rear_curvature(point, curvature_1pm);
        SteerLookup {
            steer_rad: (self.wheelbase_m * kr).atan(),
            saturated,
        }
    }

    fn curvature_for(&self, point: &Point, _speed_mps: f64, steer_rad: f64) -> f64 {
        self.point_curvature(point, steer_rad.tan() / self.wheelbase_m)
    }

    fn steady_sideslip_rad(
        &self,
        point: &Point,
        _speed_mps: f64,
        curvature_1pm: f64,
    ) -> Option<f64> {
        // sin β = d·κ_P: the velocity is normal to the radius from the turn centre, which lies
        // on the axle line.
        Some(
            (self.ahead_of_axle_m(point) * curvature_1pm)
                .clamp(-1.0, 1.0)
                .asin(),
        )
    }
}

/// Kinematic map plus the steady-state understeer term K_us·v²·κ_rear (openpilot's slip factor form).
#[derive(Debug, Clone)]
pub struct UndersteerMap {
    kinematic: KinematicMap,
    understeer_gradient_s2: f64,
}

impl UndersteerMap {
    pub fn new(geom: &ControlGeometry, understeer_gradient_s2: f64) -> Result<Self, ControlError> {
        if !(understeer_gradient_s2.is_finite() && understeer_gradient_s2 >= 0.0) {
            return Err(invalid(
                "curvature_map.understeer_gradient_s2",
                format!(
                    "must be ≥ 0 (oversteer is not supported by this map), got {understeer_gradient_s2}"
                ),
            ));
        }
        Ok(Self {
            kinematic: KinematicMap::new(geom),
            understeer_gradient_s2,
        })
    }
}

impl CurvatureToSteer for UndersteerMap {
    fn steer_for(&self, point: &Point, speed_mps: f64, curvature_1pm: f64) -> SteerLookup {
        let (kr, saturated) = self.kinematic.rear_curvature(point, curvature_1pm);
        let steer_rad = (self.kinematic.wheelbase_m * kr).atan()
            + self.understeer_gradient_s2 * speed_mps * speed_mps * kr;
        SteerLookup {
            steer_rad,
            saturated,
        }
    }

    fn curvature_for(&self, point: &Point, speed_mps: f64, steer_rad: f64) -> f64 {
        // Solve atan(L·k) + K·v²·k = δ for the rear-axle curvature k; g is monotone for K ≥ 0.
        let l = self.kinematic.wheelbase_m;
        let kv2 = self.understeer_gradient_s2 * speed_mps * speed_mps;
        let mut k = steer_rad / (l + kv2);
        for _ in 0..20 {
            let g = (l * k).atan() + kv2 * k - steer_rad;
            let dg = l / (1.0 + (l * k).powi(2)) + kv2;
            let step = g / dg;
            k -= step;
            if step.abs() < 1e-14 {
                break;
            }
        }
        self.kinematic.point_curvature(point, k)
    }

    /// The kinematic sideslip: the understeer gradient alone does not say how the slip divides
    /// between the axles.
    fn steady_sideslip_rad(
        &self,
        point: &Point,
        speed_mps: f64,
        curvature_1pm: f64,
    ) -> Option<f64> {
        self.kinematic
            .steady_sideslip_rad(point, speed_mps, curvature_1pm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinematic_sideslip_points_each_velocity_normal_to_the_turn_radius() {
        let map = KinematicMap::new(&ControlGeometry::tractor(3.5));
        let kappa = 0.02;
        let beta = |p: Point| map.steady_sideslip_rad(&p, 10.0, kappa).unwrap();
        assert_eq!(beta(Point::DriveAxle), 0.0);
        // Steer axle: R_steer = L / sin δ and κ_P = 1/R_steer, so sin β = L·κ_P.
        assert!((beta(Point::SteerAxle) - (3.5 * kappa).asin()).abs() < 1e-15);
        let mid = Point::Centreline {
            behind_steer_axle_m: 1.5,
        };
        assert!((beta(mid) - (2.0 * kappa).asin()).abs() < 1e-15);
        // Odd in κ; the hitch 0.3 m ahead of the rear axle.
        assert_eq!(
            map.steady_sideslip_rad(&mid, 10.0, -kappa),
            Some(-beta(mid))
        );
        assert!((beta(Point::Hitch) - (0.3 * kappa).asin()).abs() < 1e-15);
    }
}
