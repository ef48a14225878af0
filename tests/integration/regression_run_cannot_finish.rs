//! A run that cannot reach its end station is refused before physics (speed ≈ 0, or faster
//! than the plant can go) or stopped by its time limit, naming time and station — never a hang.

use crate::cli;

use cli::{run_args, scratch, truckbench, vehicle, write};

#[test]
fn a_speed_near_zero_is_refused_before_any_physics() {
    let dir = scratch("speed_zero");
    let out = dir.display().to_string();
    cli::truckbench(&run_args("straight", "0.01", &out)).assert_refused(
        "--speed 0.01",
        &["target speed 0.01 km/h", "could not reach its end"],
    );
}

#[test]
fn a_speed_csv_of_zero_kmh_is_refused_naming_the_station() {
    let dir = scratch("speed_csv_zero");
    let csv = write(&dir, "stop.csv", "station_m,speed_kmh\n0,80\n100,0\n");
    let out = dir.display().to_string();
    truckbench(&run_args("straight", &csv, &out)).assert_refused(
        "speed CSV reaching 0 km/h",
        &[
            "at station",
            "could not reach its end",
            "must be ≥ 3.6 km/h",
        ],
    );
}

#[test]
fn a_speed_beyond_the_plant_is_refused_with_its_limit() {
    let dir = scratch("speed_1000");
    let out = dir.display().to_string();
    truckbench(&run_args("straight", "1000", &out)).assert_refused(
        "--speed 1000",
        &["target speed 1000.0 km/h", "above what the plant can drive"],
    );
}

#[test]
fn the_time_limit_fails_the_run_naming_time_and_station() {
    let dir = scratch("time_limit");
    let suite = write(
        &dir,
        "limit.json",
        &format!(
            r#"{{ "name": "limit", "scenarios": [ {{
                "name": "short_limit", "road": "straight", "vehicle": "{}",
                "controller": {{ "type": "pure_pursuit" }},
                "speed": {{ "type": "constant", "kmh": 80 }}, "time_limit_s": 1.0
            }} ], "report": {{ "run_plots": false }} }}"#,
            vehicle("tractor_4x2")
        ),
    );
    let out_dir = dir.join("out");
    let o = truckbench(&[
        "suite",
        &suite,
        "--out",
        &out_dir.display().to_string(),
        "--rerun",
        "off",
        "--no-progress",
    ]);
    o.assert_clean("time limit");
    assert_eq!(o.code, Some(2), "a failed run is exit 2: {o:?}");
    let res: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("results.json")).unwrap())
            .unwrap();
    let failures = res["runs"][0]["failures"].to_string();
    assert!(
        failures.contains("time limit 1.0 s reached at station"),
        "{failures}"
    );
    let events = res["runs"][0]["events"].as_array().unwrap();
    assert!(
        events.iter().any(|e| e["kind"]["kind"] == "no_progress"),
        "{events:?}"
    );
}
