//! The time-step study's bookkeeping on a short run (the full study is `truckbench timestep`),
//! and the warning for a step above the accurate range.

use std::sync::atomic::AtomicBool;

use truckbench::timestep::{self, MAX_ACCURATE_DT_S};

#[test]
fn default_and_accurate_steps_do_not_warn_coarser_ones_do() {
    let default_dt = truckbench::vehicle::PlantConfig::default().dt_s;
    assert!(timestep::dt_warning(default_dt).is_none());
    assert!(timestep::dt_warning(MAX_ACCURATE_DT_S).is_none());
    let w = timestep::dt_warning(2.0 * MAX_ACCURATE_DT_S).expect("a warning");
    assert!(w.contains("ms"), "{w}");
}

#[test]
fn study_compares_every_figure_against_the_finest_step() {
    let mut scenarios = timestep::scenarios(true).unwrap();
    assert_eq!(scenarios.len(), 1, "quick = the FHWA lane change alone");
    scenarios[0].duration_s = Some(8.0);
    let dts = [0.000_5, 0.001];
    let mut reported = Vec::new();
    let report = timestep::study(
        &scenarios,
        &dts,
        2,
        true,
        &AtomicBool::new(false),
        |dt, _| reported.push(dt),
    )
    .unwrap();
    assert_eq!(reported, dts, "one progress call per step, in order");
    let labels: Vec<&str> = report.rows.iter().map(|r| r.quantity.as_str()).collect();
    for want in [
        "RMS CTE SA [m]",
        "RMS CTE TT [m]",
        "articulation peak [rad]",
        "a_y trailer peak [g]",
    ] {
        assert!(labels.contains(&want), "{want} missing from {labels:?}");
    }
    for r in &report.rows {
        assert_eq!(r.deltas[0], Some(0.0), "{r:?}");
        assert!(r.within[0], "{r:?}");
        assert!(r.values[1].is_some(), "{r:?}");
    }
    let table = report.table();
    assert!(table.contains("| 1 ms |"), "{table}");
    let all_within = report.rows.iter().all(|r| r.within[1]);
    assert_eq!(report.largest_accurate_dt_s == Some(0.001), all_within);
}
