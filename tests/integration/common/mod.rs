//! Shared helpers for the vehicle integration tests.
#![allow(dead_code)]

pub mod plot_fixture;
pub mod synthetic_trace;

use std::path::PathBuf;

use truckbench::vehicle::VehicleParams;
use truckbench::vehicle::validate::{Check, format_table};

pub fn vehicles_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("vehicles")
}

pub fn tractor() -> VehicleParams {
    VehicleParams::from_file(&vehicles_dir().join("tractor_4x2.json")).unwrap()
}

pub fn combination() -> VehicleParams {
    VehicleParams::from_file(&vehicles_dir().join("tractor_semitrailer.json")).unwrap()
}

/// Print the table (visible with --nocapture) and fail on any failed row.
pub fn assert_pass(checks: &[Check]) {
    println!("{}", format_table(checks));
    assert!(!checks.is_empty());
    for c in checks {
        assert!(c.pass, "{c:?}");
    }
}

/// The tractor-semitrailer on a flat 500 m plane, heading east from the origin at `speed_mps`.
pub fn combination_on_plane(speed_mps: f64) -> truckbench::vehicle::Plant {
    use truckbench::vehicle::{Plant, PlantConfig, StartPose};
    let start = StartPose::at_origin(speed_mps);
    let ground =
        truckbench::vehicle::validate::plane_ground(500.0, 0.0, nalgebra::Vector3::zeros())
            .unwrap();
    Plant::new(&combination(), ground, start, &PlantConfig::default()).unwrap()
}
