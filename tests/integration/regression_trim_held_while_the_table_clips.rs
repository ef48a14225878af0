//! When the commanded curvature is beyond the table's last steady cell the lookup clips, the
//! steer sent is the table's edge and the yaw rate trails a command the map never produced. The
//! curvature trim read that gap as a model miss and wound up: on the FHWA lane change at
//! 80 km/h the tractor's trim reached −0.0023 1/m (1.1 m/s² of lateral acceleration at that
//! speed) in the 0.6 s the lookup clipped, and the tractor left the target lane by 0.42 m at
//! the shipped defaults. The trim is now held after a clipped lookup, as after a step the
//! steering limits clipped.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crate::support;

use nalgebra::Point2;
use truckbench::control::{ClothoidConfig, ControlGeometry, ControllerConfig, CurvatureMapConfig};
use truckbench::lut::{LutMap, LutTable};
use truckbench::road::Road;
use truckbench::sim::{Prepared, Scenario, run};

fn tractor_table() -> Arc<LutMap> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles");
    let table = LutTable::load_for_vehicle(
        &dir.join("tractor_4x2.lut.json"),
        &dir.join("tractor_4x2.json"),
    )
    .unwrap();
    Arc::new(LutMap::new(&table))
}

/// On fixed observations (no plant) at 80 km/h: the truck points 0.4 rad right of a straight
/// path, so the plan asks for its largest curvature (0.006 1/m), and the yaw rate says the
/// table misses 0.004 1/m. Unheld, the trim would settle on the miss (as in
/// `regression_trim_holds_side_force.rs`), but command plus trim is beyond the tractor's table
/// at that speed well before: the trim must stop where the lookup starts to clip (0.0020 1/m).
#[test]
fn curvature_trim_is_held_while_the_table_clips_the_command() {
    const V_MPS: f64 = 80.0 / 3.6;
    let road: Road = support::roads::straight(2000.0);
    let cfg = ClothoidConfig {
        curvature_map: CurvatureMapConfig::Lut,
        ..ClothoidConfig::default()
    };
    let mut c = ControllerConfig::Clothoid(cfg)
        .build(&ControlGeometry::tractor(3.5), Some(tractor_table()))
        .unwrap();
    let mut clipped = 0;
    let mut trim = 0.0;
    for k in 0..600 {
        let obs = support::observation_heading_east(
            &road,
            k as f64 * 0.01,
            Point2::new(100.0, 0.0),
            V_MPS,
        );
        let obs = truckbench::control::Observation {
            heading_rad: -0.4,
            body_heading_rad: -0.4,
            yaw_rate_radps: -0.004 * V_MPS,
            ..obs
        };
        c.step(&obs).unwrap();
        let it = c.internals();
        clipped += usize::from(it.lut_saturated);
        trim = it.curvature_trim_1pm.unwrap();
    }
    assert!(clipped > 300, "the table clipped {clipped} of 600 lookups");
    assert!(
        (0.0015..0.0025).contains(&trim),
        "trim after 6 s: {trim} 1/m (the miss is 0.004 1/m)"
    );
}

/// The tractor at the shipped defaults (the table's steer, every enhancement) through the FHWA
/// lane change at 80 km/h: 2.8 m/s² of path lateral acceleration, where the lookup clips for
/// about 0.6 s at the end of the transition.
#[test]
fn tractor_at_shipped_defaults_holds_the_fhwa_lane_change_with_its_trim_held_while_clipped() {
    let scenario: Scenario = serde_json::from_value(serde_json::json!({
        "name": "fhwa_tractor",
        "road": "fhwa_lane_change",
        "vehicle": "vehicles/tractor_4x2.json",
        "lut": "vehicles/tractor_4x2.lut.json",
        "controller": { "type": "clothoid", "curvature_map": { "type": "lut" } },
        "speed": { "type": "constant", "kmh": 80 },
        "seed": 1
    }))
    .unwrap();
    let out = run(&Prepared::new(&scenario).unwrap(), &AtomicBool::new(false)).unwrap();
    let samples = &out.trace.samples;
    let clipped = samples
        .iter()
        .filter(|s| s.controller.lut_saturated)
        .count();
    // The hold acts on the step after a clipped lookup: over two clipped samples in a row the
    // trim does not move.
    let moved_while_clipped = samples
        .windows(2)
        .filter(|w| w[0].controller.lut_saturated && w[1].controller.lut_saturated)
        .filter(|w| w[0].controller.curvature_trim_1pm != w[1].controller.curvature_trim_1pm)
        .count();
    println!("{clipped} clipped samples; failures {:?}", out.failures);
    assert!(
        clipped > 0,
        "the lookup never clipped: the case no longer tests the hold"
    );
    assert_eq!(
        moved_while_clipped, 0,
        "the trim moved while the lookup clipped"
    );
    assert!(out.failures.is_empty(), "{:?}", out.failures);
}
