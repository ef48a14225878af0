//! A scenario's `controllers` list runs it once per controller (`<scenario>_<label>`), before
//! its sweep; the robustness suite compares the clothoid controller with the baselines this way.

use std::path::Path;

use truckbench::control::{ControllerConfig, SingleTrackModel};
use truckbench::sim::Suite;

const VEHICLE: &str = "vehicles/tractor_4x2.json";

fn parse(scenarios: &str, defaults_controllers: &str) -> Result<Suite, String> {
    let text = format!(
        r#"{{
        "name": "list",
        "defaults": {{ "road": "straight", "vehicle": "{VEHICLE}",
                      "controller": {{ "type": "clothoid" }},
                      "controllers": {defaults_controllers},
                      "speed": {{ "type": "constant", "kmh": 60 }} }},
        "scenarios": {scenarios}
    }}"#
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    Suite::parse(&text, &root.join("list.json"), root).map_err(|e| e.to_string())
}

const THREE: &str = r#"[
    { "label": "clothoid", "controller": { "type": "clothoid" } },
    { "controller": { "type": "stanley" } },
    { "controller": { "type": "lqr" } }
]"#;

#[test]
fn a_controllers_list_runs_each_sweep_value_once_per_controller() {
    let suite = parse(
        r#"[{ "name": "lat", "controller": { "min_lookahead_time_s": 1.0 },
              "disturbances": { "sensing": {} },
              "sweep": { "field": "disturbances.sensing.latency_s", "values": [0.1, 0.2],
                         "name_suffix": "_{}s" } }]"#,
        THREE,
    )
    .unwrap();
    let runs: Vec<(&str, Option<&str>, &str)> = suite
        .scenarios
        .iter()
        .map(|s| (s.name.as_str(), s.label.as_deref(), s.controller.kind()))
        .collect();
    assert_eq!(
        runs,
        [
            ("lat_clothoid_0.1s", Some("clothoid"), "clothoid"),
            ("lat_clothoid_0.2s", Some("clothoid"), "clothoid"),
            ("lat_stanley_0.1s", Some("stanley"), "stanley"),
            ("lat_stanley_0.2s", Some("stanley"), "stanley"),
            ("lat_lqr_0.1s", Some("lqr"), "lqr"),
            ("lat_lqr_0.2s", Some("lqr"), "lqr"),
        ]
    );
    for s in &suite.scenarios {
        let level = s.sweep_point.as_ref().unwrap().index;
        assert!(s.name.ends_with(["_0.1s", "_0.2s"][level]), "{}", s.name);
    }
    // The scenario's tuning of its own controller type carries over; other types replace it.
    let ControllerConfig::Clothoid(c) = &suite.scenarios[0].controller else {
        panic!("not a clothoid");
    };
    assert_eq!(c.min_lookahead_time_s, 1.0);
    assert_eq!(
        suite.scenarios[2].controller,
        serde_json::from_str(r#"{"type": "stanley"}"#).unwrap()
    );
    // An LQR without a model gets the vehicle file's.
    let ControllerConfig::Lqr(l) = &suite.scenarios[4].controller else {
        panic!("not an lqr");
    };
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(VEHICLE);
    let params = truckbench::vehicle::VehicleParams::from_file(&file).unwrap();
    assert_eq!(l.model, SingleTrackModel::from_vehicle(&params).unwrap());
}

#[test]
fn a_scenario_list_replaces_the_defaults_and_null_switches_it_off() {
    let suite = parse(
        r#"[{ "name": "own", "controllers": [{ "controller": { "type": "pure_pursuit" } }] },
            { "name": "single", "controllers": null }]"#,
        THREE,
    )
    .unwrap();
    let names: Vec<&str> = suite.scenarios.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["own_pure_pursuit", "single"]);
    assert_eq!(suite.scenarios[1].label, None);
}

#[test]
fn bad_controllers_lists_are_refused_naming_the_field() {
    let one = r#"[{ "name": "s" }]"#;
    let cases = [
        ("[]", one, "controllers: the list is empty"),
        (
            r#"[{ "controller": { "type": "stanley" } }, { "controller": { "type": "stanley" } }]"#,
            one,
            "controllers[1].label: 'stanley' is controllers[0]'s too",
        ),
        (
            r#"[{ "controller": { "gain": 1.0 } }]"#,
            one,
            "controllers[0].controller: no \"type\"",
        ),
        (
            r#"[{ "lable": "x", "controller": { "type": "stanley" } }]"#,
            one,
            "controllers: unknown field `lable`",
        ),
        (
            r#"[{ "controller": { "type": "clothoid" } },
                { "controller": { "type": "stanley", "min_lookahead_time_s": 1.0 } }]"#,
            one,
            "('s_stanley'): controllers[1].controller: unknown field `min_lookahead_time_s`",
        ),
        (
            r#"[{ "controller": { "type": "lqr" } }]"#,
            r#"[{ "name": "s", "vehicle": "vehicles/no_such_truck.json" }]"#,
            "controllers[0].controller.model: absent, and the vehicle file's could not be made",
        ),
        (
            THREE,
            r#"[{ "name": "s", "sweep": { "field": "controller", "name_suffix": "_{}",
                  "values": [{ "type": "stanley" }] } }]"#,
            "controllers and a sweep over 'controller' both set the controller",
        ),
    ];
    for (list, scenarios, expected) in cases {
        let err = parse(scenarios, list).unwrap_err();
        assert!(err.contains(expected), "{list}: {err}");
    }
}

#[test]
fn the_robustness_suites_run_every_sweep_with_the_baselines_too() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let runs_per_label = |file: &str| {
        let path = root.join("suites").join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let suite = Suite::parse(&text, &path, root).unwrap();
        let mut counts = std::collections::BTreeMap::new();
        for s in &suite.scenarios {
            *counts
                .entry(s.label.clone().unwrap_or_default())
                .or_insert(0) += 1;
        }
        counts.into_iter().collect::<Vec<(String, usize)>>()
    };
    let per = |pairs: &[(&str, usize)]| -> Vec<(String, usize)> {
        pairs.iter().map(|(l, n)| (l.to_string(), *n)).collect()
    };
    assert_eq!(
        runs_per_label("robustness.json"),
        per(&[
            ("clothoid", 102),
            ("lqr", 102),
            ("mpc", 102),
            ("pure_pursuit", 102),
            ("stanley", 102)
        ])
    );
    // CI's subset: the baselines on the payload level only.
    assert_eq!(
        runs_per_label("robustness_quick.json"),
        per(&[("", 8), ("clothoid", 1), ("lqr", 1), ("stanley", 1)])
    );
}

/// An `lqr` or `mpc` left at its defaults in a scenario designs with the articulated model when
/// the vehicle has a trailer and regulates about the table's steady state when the scenario has
/// a table; a field the scenario gives is kept, and the run's config says what ran.
#[test]
fn a_scenario_model_based_controller_takes_the_articulated_model_and_the_table_from_its_vehicle() {
    use truckbench::control::SteadyStateSource::{self, Lut, Model};
    for kind in ["lqr", "mpc"] {
        let text = r#"{
            "name": "model_defaults",
            "defaults": { "road": "straight", "controller": { "type": "KIND" },
                          "speed": { "type": "constant", "kmh": 60 } },
            "scenarios": [
                { "name": "semi", "vehicle": "vehicles/tractor_semitrailer.json",
                  "lut": "vehicles/tractor_semitrailer.lut.json" },
                { "name": "semi_no_table", "vehicle": "vehicles/tractor_semitrailer.json" },
                { "name": "tractor", "vehicle": "vehicles/tractor_4x2.json",
                  "lut": "vehicles/tractor_4x2.lut.json" },
                { "name": "semi_single_track", "vehicle": "vehicles/tractor_semitrailer.json",
                  "lut": "vehicles/tractor_semitrailer.lut.json",
                  "controller": { "articulated": false, "steady_state": "model" } }
            ]
        }"#
        .replace("KIND", kind);
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let suite = Suite::parse(&text, &root.join("model_defaults.json"), root).unwrap();
        let got: Vec<(bool, bool, SteadyStateSource)> = suite
            .scenarios
            .iter()
            .map(|s| match &s.controller {
                ControllerConfig::Mpc(m) => (m.articulated, m.trailer.is_some(), m.steady_state),
                ControllerConfig::Lqr(m) => (m.articulated, m.trailer.is_some(), m.steady_state),
                other => panic!("{} is not model-based", other.kind()),
            })
            .collect();
        assert!(
            suite.scenarios.iter().all(|s| s.controller.kind() == kind),
            "{kind}"
        );
        assert_eq!(
            got,
            [
                (true, true, Lut),
                (true, true, Model),
                (false, false, Lut),
                (false, false, Model)
            ],
            "{kind}"
        );
    }
}

/// `suite baseline_limits`, which the README's "where the laws stop" reads, runs each grid on
/// the four lane-change runs of `suite controllers`, and its LQR points get the scenario
/// defaults the shipped LQR runs with (articulated with the semitrailer, the table's steady
/// state), so the grid measures the law that ships.
#[test]
fn the_baseline_limits_suite_runs_every_grid_point_on_both_lane_changes_and_vehicles() {
    use truckbench::control::SteadyStateSource;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("suites/baseline_limits.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let suite = Suite::parse(&text, &path, root).unwrap();
    let mut per_run = std::collections::BTreeMap::new();
    for s in &suite.scenarios {
        let semitrailer = s.vehicle.ends_with("tractor_semitrailer.json");
        let run = format!("{}_{}", s.road, if semitrailer { "B" } else { "A" });
        *per_run
            .entry((run, s.controller.kind().to_string()))
            .or_insert(0) += 1;
        if let ControllerConfig::Lqr(l) = &s.controller {
            assert_eq!(l.articulated, semitrailer, "{}", s.name);
            assert_eq!(l.steady_state, SteadyStateSource::Lut, "{}", s.name);
        }
    }
    let mut expected = std::collections::BTreeMap::new();
    for run in [
        "fhwa_lane_change_A",
        "fhwa_lane_change_B",
        "iso3888_1_A",
        "iso3888_1_B",
    ] {
        for (kind, n) in [("lqr", 125), ("pure_pursuit", 96), ("stanley", 144)] {
            expected.insert((run.to_string(), kind.to_string()), n);
        }
    }
    assert_eq!(per_run, expected);
}
