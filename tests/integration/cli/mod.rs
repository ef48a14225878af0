//! Running the `truckbench` binary on hostile input: a timeout instead of a hang, and the
//! outcome (exit code, stderr) for assertions.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

pub const BIN: &str = env!("CARGO_BIN_EXE_truckbench");

/// What a run of the binary did.
#[derive(Debug)]
pub struct Outcome {
    /// None when killed by a signal.
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

impl Outcome {
    /// No Rust panic and no abort: a refusal or a finished run.
    pub fn assert_clean(&self, what: &str) {
        assert!(
            !self.stderr.contains("panicked") && !self.stderr.contains("RUST_BACKTRACE"),
            "{what}: panic\n{}",
            self.stderr
        );
        assert!(self.code.is_some(), "{what}: killed by a signal: {self:?}");
    }
    /// Exit 1 (refused) with every `needles` in stderr.
    pub fn assert_refused(&self, what: &str, needles: &[&str]) {
        self.assert_clean(what);
        assert_eq!(self.code, Some(1), "{what}: expected exit 1: {self:?}");
        for n in needles {
            assert!(
                self.stderr.contains(n),
                "{what}: stderr lacks {n:?}:\n{}",
                self.stderr
            );
        }
    }
}

/// Run `truckbench args…` in `cwd`, killed after `timeout` (a hang fails the test).
pub fn truckbench_in(cwd: &Path, args: &[&str], timeout: Duration) -> Outcome {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start truckbench");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            break;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let out = child.wait_with_output().expect("collect");
            panic!(
                "truckbench {args:?} hung (> {timeout:?}); stderr:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().expect("collect");
    Outcome {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// [`truckbench_in`] from the crate root with a 120 s timeout.
pub fn truckbench(args: &[&str]) -> Outcome {
    truckbench_in(
        Path::new(env!("CARGO_MANIFEST_DIR")),
        args,
        Duration::from_secs(120),
    )
}

/// A fresh, empty scratch directory for one test.
pub fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli_tests")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Write `text` to `dir/name` and return the path as a string.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write fixture");
    p.display().to_string()
}

/// Absolute path of a shipped vehicle file.
pub fn vehicle(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("vehicles")
        .join(format!("{name}.json"))
        .display()
        .to_string()
}

/// `truckbench run` on `road` with the tractor, recording and progress off, output in `out`.
pub fn run_args<'a>(road: &'a str, speed: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "run",
        "--road",
        road,
        "--vehicle",
        "vehicles/tractor_4x2.json",
        "--controller",
        "pure_pursuit",
        "--speed",
        speed,
        "--out",
        out,
        "--rerun",
        "off",
        "--no-progress",
    ]
}

/// A suite of three short straight runs `a`, `b`, `c` (about 7 s simulated each, just past the
/// 5 s settling window), written into `dir`; returns its path.
pub fn three_runs(dir: &Path) -> String {
    let one = |name: &str| {
        format!(
            r#"{{ "name": "{name}", "road": "straight", "vehicle": "{}",
                "controller": {{ "type": "pure_pursuit" }},
                "speed": {{ "type": "constant", "kmh": 80 }}, "end_station_m": 180 }}"#,
            vehicle("tractor_4x2")
        )
    };
    write(
        dir,
        "three.json",
        &format!(
            r#"{{ "name": "three", "scenarios": [{}, {}, {}], "report": {{ "run_plots": false }} }}"#,
            one("a"),
            one("b"),
            one("c")
        ),
    )
}
