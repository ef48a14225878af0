//! The heading the sim hands the controller: body heading plus the tracking point's low-passed
//! sideslip (docs/design/controller.md §1), so steady cornering carries no offset from the
//! sideslip.

use std::sync::atomic::AtomicBool;

use truckbench::sim::{Prepared, Scenario, run};

fn figure_eight(course_filter_s: f64) -> Scenario {
    serde_json::from_value(serde_json::json!({
        "name": "figure_eight_heading",
        "road": "figure_eight",
        "vehicle": "vehicles/tractor_semitrailer.json",
        "lut": "vehicles/tractor_semitrailer.lut.json",
        "controller": { "type": "clothoid", "curvature_map": { "type": "lut" } },
        "speed": { "type": "constant", "kmh": 40 },
        "end_station_m": 700,
        "course_filter_s": course_filter_s
    }))
    .unwrap()
}

fn steer_axle_rms_after(scenario: &Scenario, from_s: f64) -> f64 {
    let prep = Prepared::new(scenario).unwrap();
    let out = run(&prep, &AtomicBool::new(false)).unwrap();
    // The figure-eight start places the combination straight on the curve, so the trailer's
    // rear corner starts 0.83 m beyond the lane edge (a lane departure at t = 0, the verdict by
    // body corners); this test is about the heading, so only other failures count here.
    let other: Vec<&String> = out
        .failures
        .iter()
        .filter(|f| !f.contains("left its lane"))
        .collect();
    assert!(other.is_empty(), "{other:?}");
    let e: Vec<f64> = out
        .trace
        .samples
        .iter()
        .filter(|s| s.time_s > from_s)
        .map(|s| s.cte_steer_axle_m)
        .collect();
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

#[test]
fn steady_cornering_at_the_steer_axle_carries_no_sideslip_offset() {
    // Body heading alone (a filter so slow it never moves) leaves the steer axle ~0.1 m outside
    // the curve; the filtered course removes most of it.
    let body_only = steer_axle_rms_after(&figure_eight(1e9), 20.0);
    let filtered = steer_axle_rms_after(&figure_eight(3.0), 20.0);
    println!("SA RMS: body heading {body_only:.4} m, filtered course {filtered:.4} m");
    assert!(filtered < 0.5 * body_only, "{filtered} vs {body_only}");
    // 0.033 m with the plan from the measured pose; the 0.25 s latency compensation costs
    // accuracy here (0.062 m) while it stops the divergence at 80–89 km/h.
    assert!(filtered < 0.07, "{filtered}");
}

#[test]
fn negative_course_filter_is_rejected_with_the_field_name() {
    let e = Prepared::new(&figure_eight(-1.0))
        .err()
        .map(|e| e.to_string());
    assert!(
        e.as_deref().is_some_and(|m| m.contains("course_filter_s")),
        "{e:?}"
    );
}
