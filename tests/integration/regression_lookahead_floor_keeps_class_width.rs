//! The preview-time floor on the lookahead (`min_lookahead_time_s`) used to raise both ends of
//! every class range to v·T, so at 80 km/h with 1.0 s every range collapsed to one value
//! (22.2 m) and classification and rate control had nothing left to choose. It now shifts the
//! range up by what its lower end lacks, keeping the class's width and the lookahead's place
//! inside it.

use crate::support;

use nalgebra::Point2;
use truckbench::control::{ClothoidConfig, ControlGeometry, ControllerConfig, LateralController};
use truckbench::road::Road;

const V_MPS: f64 = 80.0 / 3.6;

/// Lookahead chosen on the first step on a straight at 80 km/h, with the rate control off (the
/// lookahead sits at the class middle: 12 m in the straight class's 11–13 m).
fn lookahead_m(min_lookahead_time_s: f64) -> f64 {
    let road: Road = support::roads::straight(500.0);
    let mut cfg = ClothoidConfig::default();
    cfg.rate_control.enabled = false;
    cfg.candidates.offsets_m = vec![0.0];
    cfg.min_lookahead_time_s = min_lookahead_time_s;
    // The floor alone: the 0.05 m offset would otherwise raise the correction lookahead.
    cfg.correction_lookahead_factor = 0.0;
    let mut c: Box<dyn LateralController> = ControllerConfig::Clothoid(cfg)
        .build(&ControlGeometry::tractor(3.5), None)
        .unwrap();
    let obs = support::observation_heading_east(&road, 0.0, Point2::new(100.0, 0.05), V_MPS);
    c.step(&obs).unwrap();
    c.internals().lookahead_m.unwrap()
}

#[test]
fn a_floor_below_the_class_range_changes_nothing() {
    assert!((lookahead_m(0.0) - 12.0).abs() < 1e-9);
    assert!((lookahead_m(0.3) - 12.0).abs() < 1e-9, "v·T = 6.7 m < 11 m");
}

#[test]
fn a_floor_above_the_class_range_shifts_it_and_keeps_the_lookahead_mid_range() {
    // Range 11–13 m shifted to 22.2–24.2 m; the middle moves with it.
    let floor_m = 1.0 * V_MPS;
    let l = lookahead_m(1.0);
    assert!((l - (floor_m + 1.0)).abs() < 1e-9, "{l} m");
}
