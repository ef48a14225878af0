//! The body corners of each unit, projected on the reference path every sample: lane verdicts
//! are taken by the body's edges, not by axle centres (a 2.55 m trailer is over the line of a
//! 3.6 m lane with its axle centre only 0.53 m off the path).

use nalgebra::Vector3;

use super::trace::CornerOnPath;
use crate::road::{Localiser, Road};
use crate::vehicle::params::BodyBox;
use crate::vehicle::{BodyState, VehicleParams, VehicleState};

/// Unit names in the order of [`super::TraceSample::body_corners`].
pub const UNITS: [&str; 2] = ["tractor", "trailer"];
/// Corner names in the order of each unit's entry in
/// [`super::TraceSample::body_corners`].
pub const CORNERS: [&str; 4] = ["front_left", "front_right", "rear_left", "rear_right"];

/// Ground-level footprint corners of a body box, in its body frame (x forward, y left).
fn corners_in_body(b: &BodyBox) -> [Vector3<f64>; 4] {
    let (front, rear, half) = (b.front_m, b.front_m - b.length_m, 0.5 * b.width_m);
    [
        Vector3::new(front, half, 0.0),
        Vector3::new(front, -half, 0.0),
        Vector3::new(rear, half, 0.0),
        Vector3::new(rear, -half, 0.0),
    ]
}

/// Projects each unit's four footprint corners, each with its own windowed projection.
pub(super) struct CornerProbe {
    units: Vec<([Vector3<f64>; 4], [Localiser; 4])>,
}

impl CornerProbe {
    pub(super) fn new(params: &VehicleParams, start_station_m: f64) -> Self {
        let trackers = || std::array::from_fn(|_| Localiser::starting_at(start_station_m));
        let mut units = vec![(corners_in_body(&params.tractor.body), trackers())];
        if let Some(t) = &params.trailer {
            units.push((corners_in_body(&t.body), trackers()));
        }
        Self { units }
    }

    /// Every corner on the reference path, units in [`UNITS`] order, corners in [`CORNERS`]
    /// order.
    pub(super) fn sample(&mut self, road: &Road, state: &VehicleState) -> Vec<[CornerOnPath; 4]> {
        let bodies: [Option<&BodyState>; 2] = [Some(&state.tractor), state.trailer.as_ref()];
        self.units
            .iter_mut()
            .zip(bodies)
            .filter_map(|((corners, trackers), body)| {
                let body = body?;
                let yaw = body.yaw_rad();
                Some(std::array::from_fn(|i| {
                    let p = body.to_world(corners[i]);
                    let on_path = trackers[i].locate(road, p.xy(), yaw);
                    CornerOnPath {
                        station_m: on_path.s_m,
                        lateral_m: on_path.lateral_m,
                    }
                }))
            })
            .collect()
    }
}
