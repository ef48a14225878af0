//! Regression: rapier 0.36 integrates a multibody root about its body origin while its dynamics
//! take the root velocity as the CoM velocity. With the tractor's CoM 1.1 m behind its origin,
//! every read-out point velocity of the tractor-semitrailer was off by ω × (origin − CoM)
//! (0.13 m/s on a 20° circle) and the tyres saw slips the bodies did not have. The plant now puts
//! the tractor body's origin at its CoM; read-out velocities must match the points' own motion.

use crate::common;

use nalgebra::Point3;
use truckbench::vehicle::{BodyState, VehicleState};

#[test]
fn point_velocities_match_the_motion_of_the_points_on_a_tight_circle() {
    let mut plant = common::combination_on_plane(2.78);
    plant.set_steer_command(20f64.to_radians());
    plant.set_longitudinal(1500.0, 0.0);
    for _ in 0..20_000 {
        plant.step().unwrap();
    }
    let a = plant.state();
    plant.step().unwrap();
    let b = plant.state();
    let dt_s = 0.001;
    assert!(
        a.yaw_rate_radps.abs() > 0.1,
        "not turning: {}",
        a.yaw_rate_radps
    );
    type Pick = fn(&VehicleState) -> (Point3<f64>, BodyState);
    let points: [(&str, Pick); 4] = [
        ("steer axle", |s| (s.steer_axle, s.tractor)),
        ("drive axle", |s| (s.drive_axle, s.tractor)),
        ("hitch", |s| (s.hitch.unwrap(), s.fifth_wheel.unwrap())),
        ("trailer axle", |s| {
            (s.trailer_axle.unwrap(), s.trailer.unwrap())
        }),
    ];
    for (name, pick) in points {
        let ((pa, ba), (pb, bb)) = (pick(&a), pick(&b));
        let moved = (pb - pa) / dt_s;
        let read = 0.5 * (ba.velocity_at(pa) + bb.velocity_at(pb));
        let err = (moved - read).norm();
        assert!(
            err < 2e-3,
            "{name}: moved at {moved:?}, read {read:?} ({err:.4} m/s off)"
        );
    }
}
