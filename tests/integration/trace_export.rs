//! `--trace csv|parquet`: a run's trace file has the documented columns, one row per sample,
//! and the numbers of results.json; bad values are refused; the wheel loads it reports hold the
//! vehicle up.

use crate::cli;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use serde_json::Value;
use truckbench::export::{TraceFormat, columns, markdown, wheel_names};
use truckbench::record::RerunMode;
use truckbench::runner::{RunOptions, run_suite, single_run_suite};
use truckbench::sim::{Prepared, run};
use truckbench::units::G_MPS2;
use truckbench::vehicle::VehicleParams;

/// A 12 s run of the semitrailer on the ISO lane-change road, started 0.5 m off the path: past
/// the 5 s settling window, with a trailer (every column filled) and a non-zero CTE.
fn short_run(out: &Path, format: TraceFormat) -> Value {
    let mut suite = single_run_suite(
        "iso3888_1",
        "vehicles/tractor_semitrailer.json",
        "pure_pursuit",
        "60",
        None,
    )
    .unwrap();
    suite.scenarios[0].duration_s = Some(12.0);
    // Started off the path, so the steer axle's CTE is not zero on the straight approach.
    suite.scenarios[0].initial_offset_m = 0.5;
    suite.report.run_plots = false;
    let _ = std::fs::remove_dir_all(out);
    let opts = RunOptions {
        out_dir: out.to_path_buf(),
        jobs: 1,
        shard: None,
        rerun: RerunMode::Off,
        trace: format,
        progress: false,
    };
    run_suite(&suite, &opts, &AtomicBool::new(false)).unwrap();
    serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap()
}

fn tempdir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("truckbench_trace_{name}_{}", std::process::id()))
}

/// The trace file results.json lists for its only run, and that run.
fn listed_trace(out: &Path, results: &Value) -> (PathBuf, Value) {
    let run = results["runs"][0].clone();
    let file = run["trace_file"].as_str().expect("trace_file listed");
    (out.join(file), run)
}

fn documented_columns(wheels: &[&str]) -> Vec<String> {
    let names: Vec<std::sync::Arc<str>> = wheels.iter().map(|w| (*w).into()).collect();
    columns::columns(&names)
        .into_iter()
        .map(|c| c.name)
        .collect()
}

const SEMITRAILER_WHEELS: [&str; 6] = [
    "steer_left",
    "steer_right",
    "drive_left",
    "drive_right",
    "trailer_left",
    "trailer_right",
];

/// RMS of `values` at rows whose time is at or after the settling window, as the metrics take it.
fn settled_rms(time_s: &[f64], values: &[f64], settle_s: f64) -> f64 {
    let v: Vec<f64> = time_s
        .iter()
        .zip(values)
        .filter(|(t, _)| **t >= settle_s)
        .map(|(_, v)| *v)
        .collect();
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Rows are the 10 ms samples of the 12 s run, none missing or repeated: row k at k · 10 ms,
/// the last the first at or past 12 s (where the run stops).
fn assert_one_row_per_sample(time_s: &[f64]) {
    for (k, t) in time_s.iter().enumerate() {
        assert!((t - k as f64 * 0.01).abs() < 1e-9, "row {k}: {t} s");
    }
    let n = time_s.len();
    assert!(time_s[n - 1] >= 12.0 && time_s[n - 2] < 12.0, "{n} rows");
}

fn assert_rms_matches(run: &Value, time_s: &[f64], cte: &[f64]) {
    let settle_s = run["config"]["metrics"]["settle_s"].as_f64().unwrap();
    let want = run["metrics"]["cte_m"]["steer_axle"]["rms"]
        .as_f64()
        .unwrap();
    let got = settled_rms(time_s, cte, settle_s);
    assert!(want > 1e-3, "the offset start moves the steer axle: {want}");
    assert!((got - want).abs() <= 1e-12 * want, "{got} vs {want}");
}

#[test]
fn a_csv_trace_has_the_documented_columns_a_row_per_sample_and_the_results_rms() {
    let out = tempdir("csv");
    let results = short_run(&out, TraceFormat::Csv);
    let (path, run) = listed_trace(&out, &results);
    assert!(path.ends_with("traces/iso3888_1_tractor_semitrailer_pure_pursuit.csv"));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    assert_eq!(header, documented_columns(&SEMITRAILER_WHEELS));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let index = |name: &str| header.iter().position(|h| h == name).unwrap();
    let col = |name: &str| -> Vec<f64> {
        let k = index(name);
        rows.iter().map(|r| r[k].parse().unwrap()).collect()
    };
    assert_one_row_per_sample(&col("time_s"));
    assert_rms_matches(&run, &col("time_s"), &col("cte_steer_axle_m"));
    // Filled with a trailer; a flag column is true/false.
    assert!(col("yaw_rate_trailer_radps").iter().any(|v| *v != 0.0));
    // The first row is read before the first physics step: its tyre quantities are 0.
    let loads = col("wheel_trailer_left_load_n");
    assert_eq!(loads[0], 0.0);
    assert!(loads[1..].iter().all(|v| *v > 0.0));
    let k = index("controller_steer_saturated");
    assert!(rows.iter().all(|r| r[k] == "true" || r[k] == "false"));
    // No crosswind in this scenario: its columns are empty.
    let k = index("crosswind_side_force_tractor_n");
    assert!(rows.iter().all(|r| r[k].is_empty()));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_parquet_trace_has_the_documented_columns_a_row_per_sample_and_the_results_rms() {
    use arrow::array::{Array, Float64Array};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    let out = tempdir("parquet");
    let results = short_run(&out, TraceFormat::Parquet);
    let (path, run) = listed_trace(&out, &results);
    assert!(path.ends_with("traces/iso3888_1_tractor_semitrailer_pure_pursuit.parquet"));
    let file = std::fs::File::open(&path).unwrap();
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap();
    let batches: Vec<_> = reader.map(|b| b.unwrap()).collect();
    let schema = batches[0].schema();
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    assert_eq!(names, documented_columns(&SEMITRAILER_WHEELS));
    let col = |name: &str| -> Vec<f64> {
        batches
            .iter()
            .flat_map(|b| {
                let a = b.column_by_name(name).unwrap();
                let a = a.as_any().downcast_ref::<Float64Array>().unwrap();
                assert_eq!(a.null_count(), 0, "{name}");
                a.values().to_vec()
            })
            .collect()
    };
    let time_s = col("time_s");
    assert_one_row_per_sample(&time_s);
    assert_rms_matches(&run, &time_s, &col("cte_steer_axle_m"));
    let wind = batches[0]
        .column_by_name("crosswind_side_force_trailer_n")
        .unwrap();
    assert_eq!(wind.null_count(), wind.len(), "no crosswind: nulls");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_bad_trace_value_is_refused_naming_the_choices() {
    for cmd in [
        vec![
            "run",
            "--road",
            "straight",
            "--vehicle",
            "vehicles/tractor_4x2.json",
            "--trace",
            "xlsx",
        ],
        vec!["suite", "quick", "--trace", "xlsx"],
    ] {
        let out = cli::truckbench_in(Path::new("."), &cmd, Duration::from_secs(60));
        out.assert_clean("--trace xlsx");
        assert_ne!(out.code, Some(0), "{out:?}");
        assert!(
            out.stderr.contains("--trace")
                && out
                    .stderr
                    .contains("'xlsx' is not a trace format: expected csv, parquet or off"),
            "{}",
            out.stderr
        );
    }
}

/// On a level straight at constant speed nothing accelerates vertically, so the normal loads
/// carry the weight: Σ F_z = m g. What is left is the heave and pitch of the sprung bodies on
/// their suspension, driven by the speed controller's small force corrections; the tolerance is
/// the load of a 1 mm/s² residual vertical acceleration of the whole mass, 1e-4 g (16.8 N on the
/// 17.1 t semitrailer; measured worst 0.7 N), per sample after the settling window. The start transient (the bodies
/// settle from their static ride height) is excluded with the metrics' 5 s window.
#[test]
fn wheel_loads_sum_to_the_vehicle_weight_on_a_level_straight_at_constant_speed() {
    let mut suite = single_run_suite(
        "straight",
        "vehicles/tractor_semitrailer.json",
        "pure_pursuit",
        "60",
        None,
    )
    .unwrap();
    suite.scenarios[0].duration_s = Some(10.0);
    let prep = Prepared::new(&suite.scenarios[0]).unwrap();
    let out = run(&prep, &AtomicBool::new(false)).unwrap();
    let params = VehicleParams::from_file(Path::new("vehicles/tractor_semitrailer.json")).unwrap();
    let weight_n = params.total_mass_kg() * G_MPS2;
    let tolerance_n = 1e-4 * weight_n;
    let settled: Vec<_> = out
        .trace
        .samples
        .iter()
        .filter(|s| s.time_s >= 5.0)
        .collect();
    assert!(settled.len() > 400);
    let mut worst_n = 0.0_f64;
    for s in &settled {
        assert_eq!(s.wheels.len(), 6);
        let sum_n: f64 = s.wheels.iter().map(|w| w.load_n).sum();
        worst_n = worst_n.max((sum_n - weight_n).abs());
    }
    println!(
        "weight {weight_n:.1} N, worst |Σ F_z − m g| {worst_n:.3} N (tolerance {tolerance_n:.1} N)"
    );
    assert!(worst_n <= tolerance_n, "{worst_n} N > {tolerance_n} N");
    let names: Vec<String> = wheel_names(&out.trace.samples)
        .iter()
        .map(|n| n.to_string())
        .collect();
    assert_eq!(names, SEMITRAILER_WHEELS);
}

/// docs/trace-columns.md is generated from the column list; `TRUCKBENCH_BLESS=1` rewrites it.
#[test]
fn the_trace_columns_doc_is_generated_from_the_column_list() {
    let path = Path::new("docs/trace-columns.md");
    let want = markdown();
    if std::env::var_os("TRUCKBENCH_BLESS").is_some() {
        std::fs::write(path, &want).unwrap();
    }
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        have == want,
        "docs/trace-columns.md is stale: run TRUCKBENCH_BLESS=1 cargo test --release --test integration trace_export"
    );
}
