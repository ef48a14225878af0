//! `truckbench tune`: the protocol's rules, its objective, a coordinate descent that lands on
//! the lowest objective it evaluated and repeats bit for bit, and a shipped protocol whose
//! every shipped default lies on its grid (so the search can reproduce it).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use truckbench::tune::{Objective, Protocol, RunScore, TuneOptions, Tuning};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("truckbench_tune_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A one-scenario tuning suite (tractor, 0.3 m offset start on the straight at 80 km/h, 12 s)
/// and a protocol around `search`, written into `dir`.
fn write_protocol(dir: &Path, search: &str) -> PathBuf {
    let vehicle = root().join("vehicles/tractor_4x2.json");
    let suite = format!(
        r#"{{ "name": "tiny_tuning",
              "defaults": {{ "controller": {{ "type": "clothoid" }} }},
              "scenarios": [{{ "name": "offset", "road": "straight",
                              "vehicle": {vehicle:?},
                              "speed": {{ "type": "constant", "kmh": 80 }},
                              "initial_offset_m": 0.3, "duration_s": 12 }}],
              "report": {{ "run_plots": false }} }}"#
    );
    let suite_path = dir.join("tiny_tuning.json");
    std::fs::write(&suite_path, suite).unwrap();
    let protocol = format!(
        r#"{{ "suite": {suite_path:?},
              "objective": {{ "steer_rate_weight_m_per_radps": 1.0, "overshoot_weight": 1.0,
                             "failure_penalty_m": 10.0 }},
              "max_passes": 3,
              "searches": {{ "pp": {search} }} }}"#
    );
    let path = dir.join("protocol.json");
    std::fs::write(&path, protocol).unwrap();
    path
}

const PP_SEARCH: &str = r#"{ "controller": { "type": "pure_pursuit" },
    "parameters": [
        { "field": "lookahead_time_s", "values": [0.9, 1.5, 2.5], "start": 2.5 },
        { "field": "lookahead_m", "values": [6.0, 30.0], "start": 30.0 } ] }"#;

#[test]
fn tune_lands_on_the_lowest_objective_it_evaluated_and_repeats_bit_for_bit() {
    let dir = scratch("descent");
    let path = write_protocol(&dir, PP_SEARCH);
    let (protocol, origin) = Protocol::load(Some(&path)).unwrap();
    let tuning = Tuning::new(&protocol, &origin, "pp").unwrap();
    assert_eq!(tuning.runs_per_candidate, 1);
    // The fields' shipped defaults, as a scenario gets them.
    assert_eq!(tuning.shipped, vec![1.5, 6.0]);
    let run = |out: &str| {
        let opts = TuneOptions {
            out_dir: dir.join(out),
            jobs: 2,
            progress: false,
        };
        tuning.run(&opts, &AtomicBool::new(false), |_| {}).unwrap()
    };
    let first = run("a");
    let best = &first.candidates[first.best];
    for c in &first.candidates {
        assert!(
            best.objective <= c.objective,
            "{} has J {} below the result's {}",
            c.label,
            c.objective,
            best.objective
        );
        assert_eq!(c.runs.len(), 1);
        assert!(c.runs[0].sa_rms_m > 0.0, "{}: no CTE read", c.label);
    }
    // Coordinate descent never runs the full 3 × 2 grid twice over: each point once.
    let mut labels: Vec<&str> = first.candidates.iter().map(|c| c.label.as_str()).collect();
    labels.sort();
    labels.dedup();
    assert_eq!(labels.len(), first.candidates.len());
    assert!(dir.join("a/tune.json").is_file());
    assert!(dir.join("a/round-01/results.json").is_file());

    let second = run("b");
    assert_eq!(
        serde_json::to_string(&first).unwrap(),
        serde_json::to_string(&second).unwrap(),
        "a second search differs"
    );
    assert_eq!(first.matches_shipped(), first.tuned() == [1.5, 6.0]);
    let table = first.table();
    assert!(table.contains("(tuned)") && table.contains("shipped: lookahead_time_s = 1.5"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_shipped_search_checks_and_its_shipped_defaults_lie_on_its_grid() {
    let (protocol, origin) = Protocol::load(Some(&root().join("tuning.json"))).unwrap();
    for name in [
        "clothoid",
        "pure_pursuit",
        "adaptive_pure_pursuit",
        "stanley",
        "lqr",
        "mpc",
    ] {
        let tuning = Tuning::new(&protocol, &origin, name).unwrap();
        let search = &protocol.searches[name];
        for (p, shipped) in search.parameters.iter().zip(&tuning.shipped) {
            assert!(
                p.values.contains(shipped),
                "{name}: the shipped {} = {shipped} is not on its grid {:?}",
                p.field,
                p.values
            );
        }
    }
}

#[test]
fn the_objective_is_the_mean_per_run_with_a_penalty_per_failed_run() {
    let o = Objective {
        steer_rate_weight_m_per_radps: 2.0,
        overshoot_weight: 0.5,
        failure_penalty_m: 10.0,
    };
    let run = |sa, rate, os, failed| RunScore {
        scenario: "s".into(),
        sa_rms_m: sa,
        steer_rate_rms_radps: rate,
        overshoot_m: os,
        failed,
        why: None,
    };
    let j = o.of(&[run(0.1, 0.01, 0.2, false), run(0.3, 0.0, 0.0, true)]);
    assert!(
        (j - (0.1 + 0.02 + 0.1 + 0.3 + 10.0) / 2.0).abs() < 1e-12,
        "J = {j}"
    );
    assert_eq!(o.of(&[]), f64::INFINITY);
}

#[test]
fn protocol_errors_name_the_search_and_the_field() {
    let dir = scratch("errors");
    let cases = [
        (
            r#"{ "controller": { "type": "stanley" }, "parameters": [
                { "field": "k_per_s", "values": [1.0], "start": 1.0 },
                { "field": "k_yaw_s", "values": [1.0], "start": 1.0 },
                { "field": "k_s_mps", "values": [1.0], "start": 1.0 },
                { "field": "k_steer_damping", "values": [1.0], "start": 1.0 } ] }"#,
            "parameters: 4 given",
        ),
        (
            r#"{ "controller": { "type": "stanley" }, "parameters": [
                { "field": "k_per_s", "values": [1.0, 2.0], "start": 3.0 } ] }"#,
            "parameters[0] ('k_per_s'): start: 3 is not one of the values",
        ),
        (
            r#"{ "controller": { "type": "stanley" }, "parameters": [
                { "field": "k_per_s", "values": [1.0, 1.0], "start": 1.0 } ] }"#,
            "values: 1 appears twice",
        ),
        (
            r#"{ "controller": { "type": "stanley" }, "parameters": [
                { "field": "k_per_s", "values": [1.0], "start": 1.0, "step": 2 } ] }"#,
            "unknown field `step`",
        ),
    ];
    for (search, expected) in cases {
        let path = write_protocol(&dir, search);
        let err = Protocol::load(Some(&path)).unwrap_err().to_string();
        assert!(err.contains(expected), "expected '{expected}' in: {err}");
        assert!(err.contains("protocol.json"), "no file in: {err}");
    }
    // Fields the controller does not have, and values it refuses, fail before any physics runs.
    for (search, expected) in [
        (
            r#"{ "controller": { "type": "stanley" }, "parameters": [
                { "field": "k_p", "values": [1.0], "start": 1.0 } ] }"#,
            "k_p",
        ),
        (
            r#"{ "controller": { "type": "stanley" }, "parameters": [
                { "field": "k_per_s", "values": [1.0, -1.0], "start": 1.0 } ] }"#,
            "k_per_s",
        ),
    ] {
        let path = write_protocol(&dir, search);
        let (protocol, origin) = Protocol::load(Some(&path)).unwrap();
        let err = Tuning::new(&protocol, &origin, "pp")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            err.contains(expected) && err.contains("tuning pp"),
            "expected '{expected}' in: {err}"
        );
    }
    let path = write_protocol(&dir, PP_SEARCH);
    let (protocol, origin) = Protocol::load(Some(&path)).unwrap();
    let err = Tuning::new(&protocol, &origin, "nope")
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        err.contains("no search for controller 'nope'; searches: pp"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tune_refuses_an_unknown_controller_and_a_missing_protocol_naming_them() {
    crate::cli::truckbench(&["tune", "--controller", "nope"]).assert_refused(
        "unknown search",
        &["no search for controller 'nope'", "stanley", "tuning.json"],
    );
    let dir = scratch("cli");
    let missing = dir.join("absent.json");
    let missing = missing.to_str().unwrap();
    crate::cli::truckbench(&["tune", "--controller", "stanley", "--protocol", missing])
        .assert_refused("missing protocol", &["cannot read", "absent.json"]);
    let _ = std::fs::remove_dir_all(&dir);
}
