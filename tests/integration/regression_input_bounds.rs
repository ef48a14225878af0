//! Absurd sizes and spans are refused with the file and element named — no allocation abort,
//! no vague failure after physics started.

use crate::cli;

use cli::{run_args, scratch, truckbench, vehicle, write};

fn refused_road(test: &str, file: &str, text: &str, needles: &[&str]) {
    let dir = scratch(test);
    let road = write(&dir, file, text);
    let out = dir.join("out").display().to_string();
    let mut all = vec![road.as_str()];
    all.extend_from_slice(needles);
    truckbench(&run_args(&road, "80", &out)).assert_refused(test, &all);
}

#[test]
fn a_straight_of_1e12_m_is_refused_naming_the_element() {
    refused_road(
        "straight_1e12",
        "long.json",
        r#"{"name": "long", "geometry": {"type": "elements", "elements": [
            {"type": "straight", "length_m": 100}, {"type": "straight", "length_m": 1e12}]}}"#,
        &["geometry.elements", "element 1", "longest road"],
    );
}

#[test]
fn a_figure_eight_of_1e7_laps_is_refused_naming_laps() {
    refused_road(
        "laps_1e7",
        "laps.json",
        r#"{"name": "laps", "geometry": {"type": "figure_eight", "laps": 1e7}}"#,
        &["geometry.laps", "longest road"],
    );
}

#[test]
fn a_csv_with_1e9_m_spacing_is_refused_naming_the_line() {
    refused_road(
        "spacing_1e9",
        "sparse.csv",
        "x,y\n0,0\n1e9,0\n2e9,0\n3e9,0\n",
        &["line 3", "more than 1000 m"],
    );
}

#[test]
fn a_road_shorter_than_the_vehicle_is_refused_before_physics() {
    let dir = scratch("tiny_road");
    let road = write(
        &dir,
        "tiny.json",
        r#"{"name": "tiny", "geometry": {"type": "elements", "elements": [
            {"type": "straight", "length_m": 0.1}]}}"#,
    );
    let out = dir.join("out").display().to_string();
    truckbench(&run_args(&road, "80", &out)).assert_refused(
        "tiny road",
        &["road 'tiny' is 0.1 m long", "give a longer road"],
    );
}

fn refused_scenario(test: &str, field_json: &str, needles: &[&str]) {
    let dir = scratch(test);
    let suite = write(
        &dir,
        "suite.json",
        &format!(
            r#"{{ "name": "bounds", "scenarios": [ {{
                "name": "bad", "road": "straight", "vehicle": "{}",
                "controller": {{ "type": "pure_pursuit" }},
                "speed": {{ "type": "constant", "kmh": 80 }}, {field_json}
            }} ] }}"#,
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
    .assert_refused(test, needles);
}

#[test]
fn a_negative_duration_is_refused_naming_the_field() {
    refused_scenario(
        "duration_negative",
        r#""duration_s": -5"#,
        &["scenario 'bad'", "duration_s must be > 0 s"],
    );
}

#[test]
fn a_negative_end_station_is_refused_naming_the_field() {
    refused_scenario(
        "end_negative",
        r#""end_station_m": -100"#,
        &["scenario 'bad'", "end_station_m must be > 0 m"],
    );
}

#[test]
fn an_empty_suite_is_refused() {
    let dir = scratch("empty_suite");
    let suite = write(&dir, "empty.json", r#"{"name": "empty", "scenarios": []}"#);
    let out = dir.join("out").display().to_string();
    truckbench(&["suite", &suite, "--out", &out, "--no-progress"])
        .assert_refused("empty suite", &["suite 'empty' has no scenarios"]);
}

#[test]
fn zero_jobs_are_refused() {
    let dir = scratch("jobs_zero");
    let out = dir.join("out").display().to_string();
    truckbench(&[
        "suite",
        "quick",
        "--out",
        &out,
        "--jobs",
        "0",
        "--no-progress",
    ])
    .assert_refused("--jobs 0", &["--jobs 0"]);
}
