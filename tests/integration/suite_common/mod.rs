//! Shared helpers for the tests that drive the real `truckbench suite` binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use serde_json::Value;

/// The binary under test (built by cargo for integration tests).
pub const BIN: &str = env!("CARGO_BIN_EXE_truckbench");

/// A suite file under tests/data/.
pub fn suite_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A fresh, empty output directory for one test.
pub fn fresh_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("suite_tests")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `truckbench suite FILE --out DIR --jobs N` with recording and progress bars off.
pub fn suite_command(suite: &Path, out: &Path, jobs: usize) -> Command {
    let mut cmd = Command::new(BIN);
    cmd.arg("suite")
        .arg(suite)
        .arg("--out")
        .arg(out)
        .args([
            "--jobs",
            &jobs.to_string(),
            "--rerun",
            "off",
            "--no-progress",
        ])
        .stdin(Stdio::null());
    cmd
}

/// Run a suite to the end and return the process output.
pub fn run_suite(suite: &Path, out: &Path, jobs: usize) -> Output {
    let output = suite_command(suite, out, jobs).output().unwrap();
    println!(
        "{} (jobs {jobs}): {:?}\nstdout: {}\nstderr: {}",
        out.display(),
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

pub fn read_results(dir: &Path) -> Value {
    let path = dir.join("results.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The run named `name` in a parsed results.json.
pub fn run<'a>(results: &'a Value, name: &str) -> Option<&'a Value> {
    results["runs"]
        .as_array()?
        .iter()
        .find(|r| r["name"] == name)
}

/// RMS cross-track error of the steer axle of a run, if it has metrics.
pub fn steer_axle_rms_m(run: &Value) -> Option<f64> {
    run.pointer("/metrics/cte_m/steer_axle/rms")?.as_f64()
}
