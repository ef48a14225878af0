//! A long correction lookahead asks 2·a_corr/k of the position loop whatever the error
//! (0.37 m/s² at k = 16), less than a 20 m/s crosswind pushes a truck with: without the
//! curvature trim the controller held the wind only with a standing lateral error of 2.5–2.8 m
//! at 80 km/h. The trim learns the curvature the table misses from the yaw rate and puts it in
//! the command, so the truck drives on the path.

use std::sync::atomic::AtomicBool;

use crate::support;

use nalgebra::Point2;
use truckbench::control::{ClothoidConfig, ControlGeometry, ControllerConfig};
use truckbench::road::Road;
use truckbench::sim::{Prepared, Scenario, run};

/// Mean |CTE| at the tracking point over the last 10 s of 30 s on a straight at 80 km/h in a
/// steady 20 m/s crosswind from the right.
fn standing_error_m(vehicle: &str, trim_filter_s: f64) -> f64 {
    let scenario: Scenario = serde_json::from_value(serde_json::json!({
        "name": "crosswind_straight",
        "road": "straight",
        "vehicle": format!("vehicles/{vehicle}.json"),
        "lut": format!("vehicles/{vehicle}.lut.json"),
        "controller": {
            "type": "clothoid",
            "curvature_map": { "type": "lut" },
            "curvature_trim_filter_s": trim_filter_s
        },
        "speed": { "type": "constant", "kmh": 80 },
        "seed": 1,
        "duration_s": 30.0,
        "disturbances": { "crosswind": { "speed_mps": 20, "towards_rad": 1.5708 } }
    }))
    .unwrap();
    let out = run(&Prepared::new(&scenario).unwrap(), &AtomicBool::new(false)).unwrap();
    let late: Vec<f64> = out
        .trace
        .samples
        .iter()
        .filter(|s| s.time_s > 20.0)
        .map(|s| s.cte_tracking_m.abs())
        .collect();
    assert!(!late.is_empty(), "{vehicle}: the run ended early");
    late.iter().sum::<f64>() / late.len() as f64
}

#[test]
fn a_steady_crosswind_is_held_on_the_path_not_by_a_standing_error() {
    for vehicle in ["tractor_semitrailer", "tractor_4x2"] {
        let untrimmed = standing_error_m(vehicle, 0.0);
        let trimmed = standing_error_m(vehicle, ClothoidConfig::default().curvature_trim_filter_s);
        println!(
            "{vehicle}: standing error {untrimmed:.3} m without the trim, {trimmed:.4} m with it"
        );
        assert!(untrimmed > 1.0, "{vehicle}: {untrimmed} m without the trim");
        assert!(trimmed < 0.01, "{vehicle}: {trimmed} m with the trim");
    }
}

/// On fixed observations (no plant): the measured steer is straight ahead and the yaw rate says
/// the truck turns right at 0.001 1/m, so the table misses +0.001 1/m, and the trim settles
/// there at its filter's pace.
#[test]
fn curvature_trim_settles_on_what_the_table_misses() {
    const V_MPS: f64 = 80.0 / 3.6;
    let road: Road = support::roads::straight(2000.0);
    let mut c = ControllerConfig::Clothoid(ClothoidConfig::default())
        .build(&ControlGeometry::tractor(3.5), None)
        .unwrap();
    let mut trim_at = |k: usize| {
        let obs = support::observation_heading_east(
            &road,
            k as f64 * 0.01,
            Point2::new(100.0, 0.0),
            V_MPS,
        );
        let obs = truckbench::control::Observation {
            yaw_rate_radps: -0.001 * V_MPS,
            ..obs
        };
        c.step(&obs).unwrap();
        c.internals().curvature_trim_1pm.unwrap()
    };
    // 0.75 s filter behind a 0.2 s lag: 63 % after about 1 s, settled after 6 s.
    let early = trim_at(0);
    let settled = (1..=600).map(&mut trim_at).last().unwrap();
    assert!(early.abs() < 1e-4, "first step {early}");
    assert!((settled - 0.001).abs() < 1e-5, "after 6 s: {settled}");
}
