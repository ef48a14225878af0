//! Command-line paths resolve against the working directory (never a same-named file in the
//! checkout); names that become file names cannot leave `--out`.

use crate::cli;

use std::time::Duration;

use cli::{run_args, scratch, truckbench, truckbench_in, vehicle, write};

#[test]
fn a_relative_speed_csv_is_read_from_the_working_directory() {
    let dir = scratch("relative_speed");
    // Unrunnable on purpose, so the refusal shows which file was read without any physics.
    write(&dir, "speed.csv", "station_m,speed_kmh\n0,0\n");
    let veh = vehicle("tractor_4x2");
    let mut args = run_args("straight", "speed.csv", "out");
    args[4] = &veh;
    truckbench_in(&dir, &args, Duration::from_secs(120))
        .assert_refused("relative --speed", &["target speed 0.00 km/h"]);
}

#[test]
fn a_relative_vehicle_path_missing_in_the_working_directory_is_an_error() {
    let dir = scratch("relative_vehicle");
    // vehicles/tractor_4x2.json exists in the checkout, not here: it must not be picked up.
    let o = truckbench_in(
        &dir,
        &run_args("straight", "80", "out"),
        Duration::from_secs(120),
    );
    o.assert_refused("relative --vehicle", &["vehicles/tractor_4x2.json"]);
}

#[test]
fn a_missing_road_path_says_file_not_found_not_unknown_road() {
    let dir = scratch("missing_road");
    let out = dir.display().to_string();
    let o = truckbench(&run_args("no/such/road.csv", "80", &out));
    o.assert_refused(
        "missing road path",
        &["road file", "no/such/road.csv", "not found"],
    );
    assert!(!o.stderr.contains("unknown road"), "{}", o.stderr);
}

fn refused_suite(test: &str, suite_name: &str, scenario_name: &str, needle: &str) {
    let dir = scratch(test);
    let suite = write(
        &dir,
        "names.json",
        &format!(
            r#"{{ "name": "{suite_name}", "scenarios": [ {{
                "name": "{scenario_name}", "road": "straight", "vehicle": "{}",
                "controller": {{ "type": "pure_pursuit" }},
                "speed": {{ "type": "constant", "kmh": 80 }} }} ] }}"#,
            vehicle("tractor_4x2")
        ),
    );
    let out = dir.join("out").display().to_string();
    truckbench(&[
        "suite",
        &suite,
        "--out",
        &out,
        "--rerun",
        "off",
        "--no-progress",
    ])
    .assert_refused(test, &[needle]);
    assert!(!dir.join("x").exists() && !dir.parent().unwrap().join("x").exists());
}

#[test]
fn a_scenario_name_with_a_path_is_refused() {
    refused_suite("name_dotdot", "ok", "../../x", "scenario name '../../x'");
}

#[test]
fn an_absolute_suite_name_is_refused() {
    refused_suite("suite_abs", "/tmp/x", "ok", "suite name '/tmp/x'");
}

#[test]
fn relative_paths_in_a_suite_file_resolve_against_its_directory() {
    let dir = scratch("suite_relative");
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/tractor_4x2.json"),
        dir.join("mine.json"),
    )
    .unwrap();
    // Unrunnable speed, so the test stops at the refusal: the vehicle next to the suite was found.
    let suite = write(
        &dir,
        "suite.json",
        r#"{ "name": "rel", "scenarios": [ { "name": "r", "road": "straight",
            "vehicle": "mine.json", "controller": { "type": "pure_pursuit" },
            "speed": { "type": "constant", "kmh": 0.01 } } ] }"#,
    );
    truckbench(&[
        "suite",
        &suite,
        "--out",
        &dir.join("out").display().to_string(),
        "--no-progress",
    ])
    .assert_refused("suite-relative vehicle", &["target speed 0.01 km/h"]);
}
