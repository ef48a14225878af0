//! The heading the sim hands the controller: body heading plus the tracking point's low-passed
//! sideslip (docs/design/controller.md §1), so steady cornering carries no offset from the
//! sideslip.

use std::sync::atomic::AtomicBool;

use truckbench::sim::{Prepared, RunOutput, Scenario, TraceSample, run};
use truckbench::vehicle::Point;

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

/// The figure-eight with the tracking point on the drive axle and the given controller heading.
fn figure_eight_drive_axle(heading: &str) -> Scenario {
    serde_json::from_value(serde_json::json!({
        "name": "figure_eight_drive_axle",
        "road": "figure_eight",
        "vehicle": "vehicles/tractor_semitrailer.json",
        "lut": "vehicles/tractor_semitrailer.lut.json",
        "start_station_m": 165.0,
        "controller": {
            "type": "clothoid",
            "curvature_map": { "type": "lut" },
            "heading": heading,
            "tracking_point": { "type": "centreline", "behind_steer_axle_m": 3.5 }
        },
        "speed": { "type": "constant", "kmh": 40 },
        "end_station_m": 700
    }))
    .unwrap()
}

fn tracked_rms_after(scenario: &Scenario, from_s: f64) -> f64 {
    let out = run(&Prepared::new(scenario).unwrap(), &AtomicBool::new(false)).unwrap();
    assert!(out.failures.is_empty(), "{:?}", out.failures);
    rms_after(&out, from_s, |s| s.cte_tracking_m)
}

fn rms_after(out: &RunOutput, from_s: f64, cte: impl Fn(&TraceSample) -> f64) -> f64 {
    let e: Vec<f64> = out
        .trace
        .samples
        .iter()
        .filter(|s| s.time_s > from_s)
        .map(cte)
        .collect();
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

#[test]
fn sideslip_feed_forward_removes_the_drive_axle_offset_on_alternating_curves() {
    // The lobes alternate faster than the 3 s course filter settles, so the observed heading
    // lags P's sideslip at every curvature change (0.079 m tracked RMS when measured); the
    // feed-forward from the table follows the path curvature at once (0.004 m).
    let observed = tracked_rms_after(&figure_eight_drive_axle("observed"), 5.0);
    let fed = tracked_rms_after(&figure_eight_drive_axle("steady_sideslip"), 5.0);
    println!("drive-axle tracked RMS: observed {observed:.4} m, steady sideslip {fed:.4} m");
    assert!(fed < 0.25 * observed, "{fed} vs {observed}");
    assert!(fed < 0.02, "{fed}");
}

#[test]
fn steady_sideslip_heading_refuses_a_table_without_sideslip() {
    let dir = std::env::temp_dir().join(format!("truckbench-heading-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string("vehicles/tractor_semitrailer.lut.json").unwrap();
    let mut table: serde_json::Value = serde_json::from_str(&text).unwrap();
    let obj = table.as_object_mut().unwrap();
    obj.remove("content_sha256");
    for row in obj["rows"].as_array_mut().unwrap() {
        for cell in row["cells"].as_array_mut().unwrap() {
            for p in cell["points"].as_array_mut().unwrap() {
                p.as_object_mut().unwrap().remove("sideslip_rad");
            }
        }
    }
    let old = dir.join("old.lut.json");
    std::fs::write(&old, serde_json::to_string(&table).unwrap()).unwrap();
    let mut scenario = figure_eight_drive_axle("steady_sideslip");
    scenario.lut = Some(old.display().to_string());
    let e = Prepared::new(&scenario).err().map(|e| e.to_string());
    assert!(
        e.as_deref()
            .is_some_and(|m| m.contains("heading") && m.contains("lut build")),
        "{e:?}"
    );
    // The observed heading needs no sideslip from the table.
    scenario.controller = figure_eight_drive_axle("observed").controller;
    let ok = Prepared::new(&scenario).map(|_| ());
    std::fs::remove_dir_all(&dir).ok();
    assert!(ok.is_ok(), "{:?}", ok.err().map(|e| e.to_string()));
}

/// Time the steering spends at its angle or rate limit on ISO 3888-1 at 35 km/h, with the
/// latency compensation and correction lookahead the share was measured with, no trim (the tuned ones,
/// 0.2 s and k = 8, are gentler: 0.62 s unlimited against 0.29 s at 0.25).
fn iso_saturated_s(sideslip_rate_share: f64) -> f64 {
    let scenario: Scenario = serde_json::from_value(serde_json::json!({
        "name": "iso_heading",
        "road": "iso3888_1",
        "vehicle": "vehicles/tractor_semitrailer.json",
        "lut": "vehicles/tractor_semitrailer.lut.json",
        "controller": {
            "type": "clothoid",
            "curvature_map": { "type": "lut" },
            "heading": "steady_sideslip",
            "sideslip_rate_share": sideslip_rate_share,
            "latency_compensation_s": 0.25,
            "correction_lookahead_factor": 4.0,
            "correction_lookahead_max_s": 0.0,
            "curvature_trim_filter_s": 0.0
        },
        "speed": { "type": "constant", "kmh": 35 }
    }))
    .unwrap();
    let out = run(&Prepared::new(&scenario).unwrap(), &AtomicBool::new(false)).unwrap();
    assert!(out.failures.is_empty(), "{:?}", out.failures);
    out.metrics.unwrap().steer_saturated_s
}

#[test]
fn sideslip_feed_forward_leaves_the_actuator_its_rate_on_quick_curvature_changes() {
    // The ISO path's quintic transitions change curvature faster than the steering can; fed
    // forward at once, the sideslip's heading jump held the rate limit 2.55 s (measured), at a
    // quarter of the steering's rate 0.41 s (the observed heading: 0.31 s).
    let unlimited = iso_saturated_s(1e9);
    let default = iso_saturated_s(0.25);
    println!("ISO 3888-1 saturated: unlimited {unlimited:.2} s, share 0.25 {default:.2} s");
    assert!(default < 0.3 * unlimited, "{default} vs {unlimited}");
    assert!(default < 0.6, "{default}");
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
    rms_after(&out, from_s, |s| s.cte_m.at(Point::SteerAxle).unwrap())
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
