//! Road provenance is data: labels and attribution come from the road's metadata (a CSV's
//! `<stem>.meta.json` sidecar, a JSON road's `provenance` block), travel with the data under any
//! name, and a road without metadata is labelled as a user road. Also: the shipped roads'
//! superelevation runoff, and `road inspect` on the real I-5 alignment.

use std::path::{Path, PathBuf};
use std::process::Command;

use truckbench::road::{self, DataKind, Road, USER_ROAD_LABEL};

const BIN: &str = env!("CARGO_BIN_EXE_truckbench");

fn fresh_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("truckbench_road_provenance_{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn shipped_file(name: &str) -> PathBuf {
    road::shipped_dir().unwrap().join(name)
}

fn load_err(path: &Path) -> String {
    Road::from_file(path).unwrap_err().to_string()
}

#[test]
fn inspect_json_of_the_real_shasta_road_gives_length_radius_and_provenance() {
    let out = Command::new(BIN)
        .args(["road", "inspect", "--json"])
        .arg(shipped_file("i5_shasta_lake.csv"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let length = v["length_m"].as_f64().unwrap();
    let r_min = v["min_radius_m"].as_f64().unwrap();
    println!("I-5 Shasta Lake: {length:.1} m, R_min {r_min:.1} m");
    assert!((length - 9645.0).abs() <= 10.0, "{length}");
    assert!((270.0..=290.0).contains(&r_min), "{r_min}");
    assert_eq!(v["label"], "real x/y (Caltrans), placeholder profile");
    let p = &v["provenance"];
    assert!(p["source"].as_str().unwrap().contains("Caltrans"));
    assert!(
        p["licence"]
            .as_str()
            .unwrap()
            .contains("no explicit open licence")
    );
    assert_eq!(p["parts"]["plan"]["kind"], "real");
    assert_eq!(p["parts"]["profile"]["kind"], "placeholder");
    assert_eq!(p["parts"]["superelevation"]["kind"], "synthetic");
    assert!(
        v["attribution"]
            .as_str()
            .unwrap()
            .starts_with("Source: California Department of Transportation (Caltrans)")
    );
}

#[test]
fn inspect_text_names_source_licence_parts_and_attribution() {
    let out = Command::new(BIN)
        .args(["road", "inspect", "i5_shasta_lake"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "i5_shasta_lake (real x/y (Caltrans), placeholder profile)",
        "licence ",
        "plan: real",
        "profile: placeholder",
        "Source: California Department of Transportation",
    ] {
        assert!(text.contains(needle), "missing `{needle}` in\n{text}");
    }
}

/// Largest |Δe/Δs| between the rows of a CSV road with a `superelevation` column.
fn max_superelevation_gradient(path: &Path) -> f64 {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (is, ie) = (col("s_m"), col("superelevation"));
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[is].parse().unwrap(), c[ie].parse().unwrap())
        })
        .collect();
    rows.windows(2)
        .map(|w| ((w[1].1 - w[0].1) / (w[1].0 - w[0].0)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn every_shipped_csv_road_has_a_superelevation_runoff() {
    let mut checked = 0;
    for entry in std::fs::read_dir(road::shipped_dir().unwrap()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("csv") {
            continue;
        }
        let g = max_superelevation_gradient(&path);
        println!("{}: max |de/ds| {g:.5} 1/m", path.display());
        // AASHTO's 0.50 % maximum relative gradient over a 3.6 m lane is 0.0014 1/m.
        assert!(g <= 0.0015, "{}: {g}", path.display());
        checked += 1;
    }
    assert!(checked >= 4, "only {checked} CSV roads found");
}

#[test]
fn every_shipped_road_declares_its_provenance() {
    for name in road::shipped_names().unwrap() {
        let r = road::shipped(&name).unwrap();
        let record = r
            .provenance
            .record
            .as_ref()
            .unwrap_or_else(|| panic!("{name} has no metadata"));
        println!("{name}: {} — {}", record.label, record.parts_line());
        assert_ne!(r.provenance.label(), USER_ROAD_LABEL);
    }
}

#[test]
fn real_roads_are_labelled_by_their_parts_not_their_names() {
    let i5 = road::shipped("i5_shasta_lake").unwrap();
    let parts = &i5.provenance.record.as_ref().unwrap().parts;
    assert_eq!(parts.plan.kind, DataKind::Real);
    assert_eq!(parts.profile.kind, DataKind::Placeholder);
    let synthetic = road::shipped("i5_shasta_synthetic").unwrap();
    let parts = &synthetic.provenance.record.as_ref().unwrap().parts;
    assert_eq!(parts.plan.kind, DataKind::Synthetic);
    assert!(!i5.provenance.label().contains("synthetic"));
}

#[test]
fn a_road_copied_to_a_new_name_keeps_its_labels() {
    let dir = fresh_dir("copy");
    // Alone: recognised by content against the shipped sidecars' pinned SHA-256.
    let alone = dir.join("my_mountain_road.csv");
    std::fs::copy(shipped_file("i5_shasta_lake.csv"), &alone).unwrap();
    let r = Road::from_file(&alone).unwrap();
    assert_eq!(r.name, "my_mountain_road");
    assert_eq!(
        r.provenance.label(),
        "real x/y (Caltrans), placeholder profile"
    );
    assert!(r.provenance.attribution().unwrap().contains("Caltrans"));
    // With its sidecar, renamed alongside.
    let paired = dir.join("descent.csv");
    std::fs::copy(shipped_file("i84_cabbage_hill_wb.csv"), &paired).unwrap();
    std::fs::copy(
        shipped_file("i84_cabbage_hill_wb.meta.json"),
        dir.join("descent.meta.json"),
    )
    .unwrap();
    let r = Road::from_file(&paired).unwrap();
    assert!(r.provenance.attribution().unwrap().contains("ODbL"));
    // A JSON road carries its block inside.
    let json = dir.join("lane_change_copy.json");
    std::fs::copy(shipped_file("fhwa_lane_change.json"), &json).unwrap();
    assert_eq!(
        Road::from_file(&json).unwrap().provenance.label(),
        "project test geometry"
    );
}

#[test]
fn a_road_without_metadata_is_labelled_a_user_road() {
    let dir = fresh_dir("user");
    let path = dir.join("i5_shasta_lake.csv");
    // An edited copy under a shipped road's own name still gets no labels from the name.
    let text = std::fs::read_to_string(shipped_file("i5_shasta_lake.csv")).unwrap();
    std::fs::write(&path, text.replace("-0.02000\n", "-0.02001\n")).unwrap();
    let r = Road::from_file(&path).unwrap();
    assert_eq!(r.provenance.label(), USER_ROAD_LABEL);
    assert!(r.provenance.attribution().is_none() && r.provenance.record.is_none());
    let out = Command::new(BIN)
        .args(["road", "inspect", "--json"])
        .arg(&path)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["label"], USER_ROAD_LABEL);
    assert!(v["provenance"].is_null());
}

/// A copy of the WB road with a sidecar whose JSON is `sidecar`.
fn road_with_sidecar(test: &str, sidecar: &str) -> PathBuf {
    let dir = fresh_dir(test);
    let path = dir.join("road.csv");
    std::fs::copy(shipped_file("i84_cabbage_hill_wb.csv"), &path).unwrap();
    std::fs::write(dir.join("road.meta.json"), sidecar).unwrap();
    path
}

const PARTS: &str = r#""parts": {"plan": {"kind": "real"}, "profile": {"kind": "synthetic"}, "superelevation": {"kind": "synthetic"}}"#;

#[test]
fn metadata_with_an_unknown_field_is_refused_naming_the_file() {
    let path = road_with_sidecar(
        "unknown_field",
        &format!(
            r#"{{"provenance": {{"label": "x", "source": "y", "licence": "project", "colour": "red", {PARTS}}}}}"#
        ),
    );
    let err = load_err(&path);
    assert!(
        err.contains("road.meta.json") && err.contains("unknown field `colour`"),
        "{err}"
    );
}

#[test]
fn metadata_without_attribution_for_a_licence_that_needs_one_is_refused() {
    let path = road_with_sidecar(
        "no_attribution",
        &format!(
            r#"{{"provenance": {{"label": "x", "source": "y", "licence": "ODbL-1.0", {PARTS}}}}}"#
        ),
    );
    let err = load_err(&path);
    assert!(
        err.contains("road.meta.json") && err.contains("attribution") && err.contains("ODbL-1.0"),
        "{err}"
    );
}

#[test]
fn a_file_edited_after_its_metadata_pinned_it_is_refused() {
    let sidecar = std::fs::read_to_string(shipped_file("i84_cabbage_hill_wb.meta.json")).unwrap();
    let path = road_with_sidecar("edited", &sidecar);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replacen("516.00", "516.01", 1)).unwrap();
    let err = load_err(&path);
    assert!(
        err.contains("road.csv") && err.contains("road.meta.json") && err.contains("SHA-256"),
        "{err}"
    );
}

#[test]
fn a_json_road_with_a_bad_provenance_block_is_refused() {
    let dir = fresh_dir("json_block");
    let path = dir.join("track.json");
    std::fs::write(
        &path,
        r#"{"name": "t", "provenance": {"label": "", "source": "me", "licence": "project",
            "parts": {"plan": {"kind": "synthetic"}, "profile": {"kind": "synthetic"},
                      "superelevation": {"kind": "guessed"}}},
            "geometry": {"type": "elements", "elements": [{"type": "straight", "length_m": 100}]}}"#,
    )
    .unwrap();
    let err = load_err(&path);
    assert!(
        err.contains("track.json") && err.contains("guessed"),
        "{err}"
    );
}

#[test]
fn a_sidecar_is_not_a_road() {
    let err = load_err(&shipped_file("i5_shasta_lake.meta.json"));
    assert!(
        err.contains("metadata") && err.contains("not a road"),
        "{err}"
    );
    assert!(
        !road::shipped_names()
            .unwrap()
            .iter()
            .any(|n| n.ends_with(".meta"))
    );
}
