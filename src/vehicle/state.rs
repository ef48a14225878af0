//! Plant read-out types: nalgebra, world frame, z up (docs/design/vehicle-physics.md §0).

use std::sync::Arc;

use nalgebra::{Point3, UnitQuaternion, Vector3};

/// Pose and velocity of one body. The body origin is the unit's reference point (tractor: steer-axle
/// centre at ground level; plate: kingpin; trailer: ground point below the kingpin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// World position of the body origin (world_from_body translation).
    pub position: Point3<f64>,
    /// world_from_body rotation.
    pub rotation: UnitQuaternion<f64>,
    /// World velocity of the body origin (not the CG) [m/s].
    pub linvel_mps: Vector3<f64>,
    /// World angular velocity [rad/s].
    pub angvel_radps: Vector3<f64>,
}

impl BodyState {
    /// World velocity of a world point moving with the body.
    pub fn velocity_at(&self, point: Point3<f64>) -> Vector3<f64> {
        self.linvel_mps + self.angvel_radps.cross(&(point - self.position))
    }

    /// Heading of the body x axis projected on the world xy plane [rad, CCW from east].
    pub fn yaw_rad(&self) -> f64 {
        let x = self.rotation * Vector3::x();
        x.y.atan2(x.x)
    }

    /// A body-frame point in world coordinates.
    pub fn to_world(&self, local: Vector3<f64>) -> Point3<f64> {
        self.position + self.rotation * local
    }
}

/// One wheel position (duals lumped into one equivalent wheel).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelState {
    /// `<axle>_<side>`: the axle's role in the vehicle file (`steer`, `drive`, `trailer`) and
    /// `left`/`right`, e.g. "steer_left", "trailer_right". Shared, so a read-out copies no text.
    pub name: Arc<str>,
    /// Contact point on the ground, `None` when the ray finds no ground within the travel.
    pub contact: Option<Point3<f64>>,
    /// Normal load [N].
    pub load_n: f64,
    /// Longitudinal slip (ωR − v_x)/max(|v_x|, v_low).
    pub slip_ratio: f64,
    /// atan(v_y/max(|v_x|, v_low)) in the contact frame (+ = patch sliding left) [rad].
    pub slip_angle_rad: f64,
    /// Contact-frame tyre force along the wheel heading [N].
    pub force_long_n: f64,
    /// Contact-frame lateral tyre force, + left [N].
    pub force_lat_n: f64,
    /// Suspension compression from the static ride height [m].
    pub compression_m: f64,
    /// Friction coefficient of the ground triangle under the wheel (friction zones, μ-split);
    /// 0 when airborne.
    pub friction_mu: f64,
}

/// Everything the sim, controllers and metrics read from the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleState {
    pub time_s: f64,
    pub tractor: BodyState,
    pub fifth_wheel: Option<BodyState>,
    pub trailer: Option<BodyState>,
    /// Steer-axle centre at ground level.
    pub steer_axle: Point3<f64>,
    /// Drive-axle centre at ground level.
    pub drive_axle: Point3<f64>,
    /// Kingpin (coupling point, at plate height).
    pub hitch: Option<Point3<f64>>,
    pub trailer_cg: Option<Point3<f64>>,
    /// Trailer-axle centre at ground level.
    pub trailer_axle: Option<Point3<f64>>,
    /// Γ = tractor yaw − trailer yaw about the plate normal [rad] (+ when turning left).
    pub articulation_rad: f64,
    /// Measured (actuator output) road-wheel angle [rad].
    pub steer_rad: f64,
    /// Hand-wheel angle = road-wheel angle × steering ratio [rad] (logging only).
    pub handwheel_rad: f64,
    /// Tractor forward speed at the steer axle [m/s].
    pub speed_mps: f64,
    /// Tractor yaw rate about its body z axis [rad/s].
    pub yaw_rate_radps: f64,
    /// Trailer yaw rate about its body z axis [rad/s].
    pub trailer_yaw_rate_radps: Option<f64>,
    /// dΓ/dt: plate minus trailer angular velocity about the plate normal [rad/s]; 0 without a
    /// trailer, like `articulation_rad`.
    pub articulation_rate_radps: f64,
    /// Body-frame lateral (y) kinematic acceleration of the tractor CG, from the CG velocity
    /// difference over the last step (gravity excluded) [m/s²].
    pub lat_accel_tractor_mps2: f64,
    /// Same for the trailer CG.
    pub lat_accel_trailer_mps2: Option<f64>,
    pub wheels: Vec<WheelState>,
}

impl VehicleState {
    /// A point on the tractor centreline, `behind_steer_axle_m` behind the steer axle, at ground level.
    pub fn tractor_centreline_point(&self, behind_steer_axle_m: f64) -> Point3<f64> {
        self.tractor
            .to_world(Vector3::new(-behind_steer_axle_m, 0.0, 0.0))
    }
}
