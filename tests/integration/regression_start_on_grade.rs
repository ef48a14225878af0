//! Regression: the plant used to start level at the steer axle's height, so on Cabbage Hill's
//! 5 % descent the trailer axle, 10 m behind, started 0.5 m inside the road and the first step
//! diverged ("trailer_left: non-finite wheel spin or tyre force") for any start past 60 m. The
//! start pose now follows the road's grade and cross-slope.

use std::sync::atomic::AtomicBool;

use truckbench::sim::{Prepared, Scenario, run};

#[test]
fn tractor_semitrailer_starts_cleanly_mid_descent_on_cabbage_hill() {
    let scenario: Scenario = serde_json::from_value(serde_json::json!({
        "name": "start_mid_descent",
        "road": "i84_cabbage_hill_wb",
        "vehicle": "vehicles/tractor_semitrailer.json",
        "controller": { "type": "clothoid" },
        "speed": { "type": "constant", "kmh": 60 },
        "start_station_m": 1500,
        "end_station_m": 1600
    }))
    .unwrap();
    let prep = Prepared::new(&scenario).unwrap();
    let out = run(&prep, &AtomicBool::new(false)).unwrap();
    assert!(out.failures.is_empty(), "{:?}", out.failures);
    let first = &out.trace.samples[0];
    assert!(
        (first.station_m - 1500.0).abs() < 1.0,
        "started at {}",
        first.station_m
    );
}
