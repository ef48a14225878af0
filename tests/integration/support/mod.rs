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

/// The tractor-semitrailer with the paper's controller at 60 km/h on a 180° curve of R = 200 m
/// (0.14 g, well inside dry asphalt's 0.85) under `disturbances`. Not the shipped 3-lap circle:
/// where a road overlaps itself a wheel's ray may hit either lap's triangles, so zones by
/// station would be ambiguous there.
pub fn half_circle_run(
    disturbances: serde_json::Value,
    duration_s: f64,
) -> truckbench::sim::RunOutput {
    let v = serde_json::json!({
        "name": "half_circle_r200",
        "road": concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/half_circle_r200.json"),
        "vehicle": "vehicles/tractor_semitrailer.json",
        "lut": "vehicles/tractor_semitrailer.lut.json",
        "controller": { "type": "clothoid", "curvature_map": { "type": "lut" } },
        "speed": { "type": "constant", "kmh": 60 },
        "duration_s": duration_s,
        "disturbances": disturbances
    });
    let scn: truckbench::sim::Scenario = serde_json::from_value(v).unwrap();
    truckbench::sim::run(
        &truckbench::sim::Prepared::new(&scn).unwrap(),
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap()
}
