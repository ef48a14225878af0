//! A suite keeps going past a failing scenario and survives an interrupt: finished scenarios
//! are always on disk with their metrics, and the exit code says what happened.

use crate::suite_common;

use suite_common::{fresh_dir, read_results, run, run_suite, steer_axle_rms_m, suite_file};

#[test]
fn failing_scenario_is_reported_with_its_event_and_the_others_complete() {
    let dir = fresh_dir("failing");
    let out = run_suite(&suite_file("suite_tiny.json"), &dir, 1);
    assert_eq!(out.status.code(), Some(2), "a failed scenario means exit 2");

    let res = read_results(&dir);
    let failed = run(&res, "circle_r25_too_fast_A").expect("the failing run is reported");
    assert_eq!(failed["status"], "failed");
    let failures: Vec<&str> = failed["failures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    // 70 km/h into a 25 m radius: the tractor slides out of its lane, then off the road mesh.
    assert!(
        failures.iter().any(|f| f.contains("left its lane")),
        "{failures:?}"
    );
    let events = failed["events"].as_array().unwrap();
    let divergence = events
        .iter()
        .find(|e| e["kind"]["kind"] == "divergence")
        .unwrap_or_else(|| panic!("no divergence event in {events:?}"));
    // The circle starts at station 100 m; the run ends where the vehicle left the road.
    let station = divergence["station_m"].as_f64().unwrap();
    assert!((100.0..300.0).contains(&station), "diverged at {station} m");

    // The scenarios after it in the file ran to the end and passed.
    for name in ["i84_slice_B", "straight_offset_A", "circle_r100_B"] {
        let r = run(&res, name).unwrap_or_else(|| panic!("{name} missing"));
        assert_eq!(r["status"], "passed", "{name}: {:?}", r["failures"]);
        let rms = steer_axle_rms_m(r).unwrap();
        assert!(rms.is_finite() && rms < 0.3, "{name}: RMS {rms}");
    }
    assert_eq!(res["not_finished"], serde_json::json!([]));
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("## Failed scenarios"), "{report}");
    assert!(!report.contains("Incomplete"), "{report}");
    assert!(
        report.contains("**circle_r25_too_fast_A**") && report.contains("left its lane"),
        "{report}"
    );
}

/// Send SIGINT while the second of three scenarios runs (`--jobs 1` runs them in file order).
#[cfg(unix)]
#[test]
fn interrupt_keeps_finished_scenarios_and_writes_the_report() {
    use std::time::{Duration, Instant};

    let dir = fresh_dir("interrupt");
    let results = dir.join("results.json");
    let mut child = suite_common::suite_command(&suite_file("suite_interrupt.json"), &dir, 1)
        .spawn()
        .unwrap();
    let start = Instant::now();
    // results.json is rewritten atomically after each scenario, so any read parses.
    loop {
        if results.exists() && run(&read_results(&dir), "a_short").is_some() {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("suite ended ({status}) before the interrupt was sent");
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "a_short did not finish within 60 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let signalled = Instant::now();
    let exit = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if signalled.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("the suite did not stop within 30 s of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    println!(
        "stopped {:.2} s after SIGINT: {exit}",
        signalled.elapsed().as_secs_f64()
    );
    // 130 = 128 + SIGINT: interrupted, results hold what finished.
    assert_eq!(exit.code(), Some(130));

    let res = read_results(&dir);
    let runs = res["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 1, "only a_short finished: {runs:?}");
    let short = &runs[0];
    assert_eq!(short["name"], "a_short");
    assert_eq!(short["status"], "passed");
    // 0.3 m initial offset pulled in: a real, finite, non-zero error.
    let rms = steer_axle_rms_m(short).unwrap();
    assert!(rms > 0.0 && rms < 0.3, "a_short RMS {rms}");
    assert!(
        run(&res, "b_long").is_none() && run(&res, "c_after").is_none(),
        "unfinished scenarios must not be reported as results"
    );
    // …and are listed as not finished, in results.json and at the top of report.md.
    assert_eq!(
        res["not_finished"],
        serde_json::json!(["b_long", "c_after"])
    );
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("| a_short |"), "{report}");
    assert!(
        report.contains("**Incomplete:** 2 scenario(s)") && report.contains("b_long, c_after"),
        "{report}"
    );
}
