//! A suite builds each road when a run first needs it, once, shared by every scenario on it, so
//! memory does not grow with the scenarios still pending (every road and mesh used to be built
//! before any physics ran and kept for each scenario: about 3.6 MB per pending I-84 run). Bad
//! files still fail before any run; a road that cannot be built when its run starts fails that
//! run alone; an interrupt during the check runs nothing.

use crate::suite_common;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use serde_json::{Value, json};
use truckbench::record::RerunMode;
use truckbench::runner::{CheckedSuite, RunOptions, RunnerError, run_suite};
use truckbench::sim::Suite;

use suite_common::fresh_dir;

/// The checkout, the data directory of a test build.
fn crate_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Short tractor runs (50 m at 40 km/h) on the given roads, one scenario per road.
fn suite(roads: &[String]) -> Suite {
    let scenarios: Vec<Value> = roads
        .iter()
        .enumerate()
        .map(|(i, road)| json!({"name": format!("run{i:02}"), "road": road}))
        .collect();
    let text = json!({
        "name": "memory_flat",
        "defaults": {
            "controller": {"type": "pure_pursuit"},
            "vehicle": "vehicles/tractor_4x2.json",
            "speed": {"type": "constant", "kmh": 40},
            "end_station_m": 60,
            "metrics": {"settle_s": 1.0}
        },
        "scenarios": scenarios,
        "report": {"run_plots": false}
    });
    Suite::parse(
        &text.to_string(),
        Path::new("memory_flat.json"),
        crate_root(),
    )
    .unwrap()
}

fn options(out_dir: &Path) -> RunOptions {
    RunOptions {
        out_dir: out_dir.to_path_buf(),
        jobs: 2,
        shard: None,
        rerun: RerunMode::Off,
        trace: truckbench::export::TraceFormat::Off,
        progress: false,
    }
}

fn results(out_dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out_dir.join("results.json")).unwrap()).unwrap()
}

fn run_names(res: &Value) -> Vec<String> {
    res["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["name"].as_str().unwrap().to_string())
        .collect()
}

/// A copy of the shipped straight road under `dir`.
fn road_copy(dir: &Path) -> PathBuf {
    let path = dir.join("my_straight.json");
    std::fs::copy(crate_root().join("roads/straight.json"), &path).unwrap();
    path
}

#[test]
fn scenarios_on_one_road_share_one_build_however_they_name_it() {
    let dir = fresh_dir("shared");
    let copy = road_copy(&dir);
    // Six on the shipped straight (by name and by two paths to the same file), two on a copy.
    let mut roads: Vec<String> = vec!["straight".into(); 4];
    roads.push("roads/straight.json".into());
    roads.push(
        crate_root()
            .join("roads/../roads/straight.json")
            .display()
            .to_string(),
    );
    roads.extend([copy.display().to_string(), copy.display().to_string()]);
    let outcome = run_suite(&suite(&roads), &options(&dir), &AtomicBool::new(false)).unwrap();
    assert_eq!(outcome.results.runs.len(), 8);
    assert_eq!(outcome.failed_count(), 0, "{:?}", outcome.results.runs);
    assert_eq!(outcome.roads_built, 2, "one build per distinct road file");
}

#[test]
fn a_road_changed_after_the_check_fails_its_runs_alone_and_the_others_are_kept() {
    let dir = fresh_dir("changed");
    let copy = road_copy(&dir);
    let s = suite(&[
        "straight".into(),
        copy.display().to_string(),
        "straight".into(),
    ]);
    let never = AtomicBool::new(false);
    let checked = CheckedSuite::new(&s, None, &never).unwrap();
    let text = std::fs::read_to_string(&copy).unwrap();
    std::fs::write(&copy, text.replace("3000", "2000")).unwrap();
    let err = checked
        .run(&options(&dir), &never)
        .err()
        .expect("run01 cannot run");
    let msg = err.to_string();
    assert!(
        matches!(&err, RunnerError::Setup { scenario, .. } if scenario == "run01"),
        "{msg}"
    );
    assert!(
        msg.contains("my_straight.json") && msg.contains("changed after the suite was checked"),
        "{msg}"
    );
    let res = results(&dir);
    assert_eq!(run_names(&res), ["run00", "run02"]);
    assert_eq!(res["not_finished"], json!(["run01"]));
}

/// The error of a suite on `roads`, checking that it came before anything was written.
fn refused_up_front(dir: &Path, roads: &[String]) -> String {
    let out = dir.join("out");
    let err = run_suite(&suite(roads), &options(&out), &AtomicBool::new(false))
        .err()
        .expect("the suite is refused");
    assert!(!out.exists(), "nothing is written before the check passes");
    err.to_string()
}

#[test]
fn a_bad_road_file_fails_before_any_run_naming_the_file() {
    let dir = fresh_dir("bad_road");
    let bad = dir.join("broken.csv");
    std::fs::write(&bad, "x,y\n0,0\n1,0\n").unwrap();
    let err = refused_up_front(&dir, &["straight".into(), bad.display().to_string()]);
    assert!(err.contains("broken.csv"), "{err}");
}

#[test]
fn a_road_too_tight_to_mesh_fails_before_any_run() {
    let dir = fresh_dir("tight_road");
    let tight = dir.join("tight.json");
    let mut road: Value = serde_json::from_str(
        &std::fs::read_to_string(crate_root().join("roads/straight.json")).unwrap(),
    )
    .unwrap();
    // An 8 m radius: the mesh's inner edge, 10.2 m from the centreline, would fold.
    road["geometry"]["elements"] = json!([
        {"type": "straight", "length_m": 100},
        {"type": "arc", "length_m": 12.5, "curvature_1pm": 0.125},
        {"type": "straight", "length_m": 100}
    ]);
    std::fs::write(&tight, road.to_string()).unwrap();
    let err = refused_up_front(&dir, &[tight.display().to_string()]);
    assert!(
        err.contains("tight.json") && err.contains("too small for a mesh"),
        "{err}"
    );
}

#[test]
fn an_interrupt_during_set_up_runs_nothing_and_builds_no_road() {
    let dir = fresh_dir("interrupted");
    let s = suite(&vec!["straight".to_string(); 3]);
    let outcome = run_suite(&s, &options(&dir), &AtomicBool::new(true)).unwrap();
    assert!(outcome.interrupted);
    assert!(outcome.results.runs.is_empty());
    assert_eq!(outcome.roads_built, 0);
    assert_eq!(
        results(&dir)["not_finished"],
        json!(["run00", "run01", "run02"])
    );
}
