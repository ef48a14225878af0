//! Typed results: a schema-2 results file (written by the build before results were typed, the
//! `quick` suite) still reads and merges, its numbers land in the typed fields unchanged, and
//! the report rendered from it is the one that build rendered. Files older than schema 4 name
//! the heading their clothoid runs used, since the default changed.

use std::path::{Path, PathBuf};

use serde_json::Value;
use truckbench::control::{ClothoidConfig, ControllerConfig, HeadingSource, SingleTrackModel};
use truckbench::report::results::{READABLE_SCHEMA_VERSIONS, SCHEMA_VERSION, SuiteResults};
use truckbench::runner::merge_dirs;
use truckbench::vehicle::VehicleParams;

fn fixture_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/results_schema2")
}

fn fresh_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("truckbench_results_schema_{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn raw_fixture() -> Value {
    let text = std::fs::read_to_string(fixture_dir().join("results.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn schema_2_file_reads_into_typed_fields_with_the_same_numbers() {
    let raw = raw_fixture();
    assert_eq!(raw["schema_version"], 2);
    let typed = SuiteResults::read(&fixture_dir().join("results.json")).unwrap();
    assert_eq!(typed.runs.len(), 3);
    for (run, raw_run) in typed.runs.iter().zip(raw["runs"].as_array().unwrap()) {
        let m = run.metrics.as_ref().unwrap();
        assert_eq!(
            Some(m.cte_m.steer_axle.rms),
            raw_run["metrics"]["cte_m"]["steer_axle"]["rms"].as_f64(),
            "{}",
            run.name
        );
    }
    // Written back, the typed results are the schema-2 file but for the version and the
    // heading and correction lookahead its clothoid runs used, now written out.
    let mut written = serde_json::to_value(&typed).unwrap();
    let mut expected = raw;
    for run in expected["runs"].as_array_mut().unwrap() {
        let ctrl = run["config"]["controller"].as_object_mut().unwrap();
        assert_eq!(ctrl["type"], "clothoid");
        assert!(!ctrl.contains_key("heading"));
        ctrl.insert("heading".into(), "observed".into());
        ctrl.insert("correction_lookahead_factor".into(), 0.0.into());
        ctrl.insert("correction_lookahead_max_s".into(), 0.0.into());
        ctrl.insert("curvature_trim_filter_s".into(), 0.0.into());
        // Today's lag, written out; it does nothing with the trim off.
        ctrl.insert("curvature_trim_lag_s".into(), 0.2.into());
    }
    for v in [&mut written, &mut expected] {
        v.as_object_mut().unwrap().remove("schema_version");
    }
    assert_eq!(written, expected);
}

#[test]
fn merging_a_schema_2_shard_writes_the_current_schema_and_the_same_report() {
    let out = fresh_dir("merge");
    let (merged, gaps) = merge_dirs(&[fixture_dir()], &out).unwrap();
    assert!(gaps.is_empty());
    assert_eq!(merged.schema_version, SCHEMA_VERSION);
    let written = SuiteResults::read(&out.join("results.json")).unwrap();
    assert_eq!(written.schema_version, SCHEMA_VERSION);
    assert_eq!(written.runs, merged.runs);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let expected = std::fs::read_to_string(fixture_dir().join("report.md")).unwrap();
    assert_eq!(report, expected);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn unreadable_schema_version_is_refused_naming_the_versions_read() {
    let dir = fresh_dir("version");
    let mut raw = raw_fixture();
    raw["schema_version"] = 1.into();
    let path = dir.join("results.json");
    std::fs::write(&path, raw.to_string()).unwrap();
    let err = SuiteResults::read(&path).unwrap_err().to_string();
    assert!(
        err.contains("schema version 1") && err.contains(&format!("{READABLE_SCHEMA_VERSIONS:?}")),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn first_clothoid(raw: &Value, test: &str) -> ClothoidConfig {
    let dir = fresh_dir(test);
    let path = dir.join("results.json");
    std::fs::write(&path, raw.to_string()).unwrap();
    let typed = SuiteResults::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    match &typed.runs[0].config.controller {
        ControllerConfig::Clothoid(c) => c.clone(),
        other => panic!("fixture run is not clothoid: {other:?}"),
    }
}

#[test]
fn clothoid_run_without_heading_reads_as_observed_before_schema_4_and_as_the_default_after() {
    let mut raw = raw_fixture();
    raw["schema_version"] = 3.into();
    assert_eq!(
        first_clothoid(&raw, "heading3").heading,
        HeadingSource::Observed
    );
    raw["schema_version"] = 4.into();
    assert_eq!(
        first_clothoid(&raw, "heading4").heading,
        HeadingSource::SteadySideslip
    );
    assert_eq!(HeadingSource::default(), HeadingSource::SteadySideslip);
}

#[test]
fn clothoid_run_without_correction_lookahead_reads_as_the_factor_its_schema_ran_with() {
    let mut raw = raw_fixture();
    for (schema, factor) in [
        (3, 0.0),
        (4, 4.0),
        (5, 8.0),
        (6, 5.0),
        (7, 5.0),
        (SCHEMA_VERSION, 16.0),
    ] {
        raw["schema_version"] = schema.into();
        let c = first_clothoid(&raw, &format!("factor{schema}"));
        assert_eq!(c.correction_lookahead_factor, factor, "schema {schema}");
    }
    assert_eq!(ClothoidConfig::default().correction_lookahead_factor, 16.0);
    // Written out at its default too, so a change of default changes the config hash.
    let written = serde_json::to_value(ClothoidConfig::default()).unwrap();
    assert_eq!(written["correction_lookahead_factor"], 16.0);
    // Before schema 8 no clothoid run had the cap or the trim.
    raw["schema_version"] = 7.into();
    let c = first_clothoid(&raw, "trim7");
    assert_eq!(
        (c.correction_lookahead_max_s, c.curvature_trim_filter_s),
        (0.0, 0.0)
    );
    raw["schema_version"] = SCHEMA_VERSION.into();
    let c = first_clothoid(&raw, "trim8");
    assert_eq!(
        (c.correction_lookahead_max_s, c.curvature_trim_filter_s),
        (2.6, 0.75)
    );
}

/// Before schema 9 no LQR had the optimal preview: an LQR config of schema 8 without
/// `preview.horizon_s` ran without it, one of today's with the 2.5 s default.
#[test]
fn lqr_run_without_a_preview_horizon_reads_as_run_without_the_optimal_preview_before_schema_9() {
    let mut raw = raw_fixture();
    let model = SingleTrackModel::from_vehicle(
        &VehicleParams::from_file(
            format!("{}/vehicles/tractor_4x2.json", env!("CARGO_MANIFEST_DIR")).as_ref(),
        )
        .unwrap(),
    )
    .unwrap();
    raw["runs"][0]["config"]["controller"] =
        serde_json::json!({ "type": "lqr", "model": model, "preview": { "window_s": 0.5 } });
    for (schema, horizon_s) in [(8, 0.0), (SCHEMA_VERSION, 2.5)] {
        raw["schema_version"] = schema.into();
        let dir = fresh_dir(&format!("lqr_preview{schema}"));
        let path = dir.join("results.json");
        std::fs::write(&path, raw.to_string()).unwrap();
        let typed = SuiteResults::read(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        match &typed.runs[0].config.controller {
            ControllerConfig::Lqr(c) => {
                assert_eq!(c.preview.horizon_s, horizon_s, "schema {schema}")
            }
            other => panic!("not the LQR: {other:?}"),
        }
    }
}
