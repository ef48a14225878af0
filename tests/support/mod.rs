//! Test support: analytic roads and kinematic plants for closed-loop controller tests.
#![allow(dead_code)]

pub mod kinematic;
pub mod roads;

use nalgebra::Point2;
use truckbench::control::Observation;
use truckbench::road::Road;

/// A vehicle at rest in yaw at `position` heading east at `speed_mps`, steer centred.
pub fn observation_heading_east(
    road: &Road,
    time_s: f64,
    position: Point2<f64>,
    speed_mps: f64,
) -> Observation<'_> {
    Observation {
        time_s,
        position,
        heading_rad: 0.0,
        body_heading_rad: 0.0,
        speed_mps,
        yaw_rate_radps: 0.0,
        steer_measured_rad: 0.0,
        articulation_rad: 0.0,
        road,
    }
}
