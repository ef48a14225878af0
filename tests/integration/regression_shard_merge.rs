//! Shards merge only when complete: a missing or killed shard makes `merge` exit 2 naming it,
//! results.json lists pending scenarios from its first write, SIGTERM stops like SIGINT, and
//! two processes cannot write the same output directory.

use crate::cli;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cli::{BIN, scratch, three_runs, truckbench};

fn shard(suite: &str, out: &Path, shard: &str) -> cli::Outcome {
    let o = truckbench(&[
        "suite",
        suite,
        "--out",
        &out.display().to_string(),
        "--shard",
        shard,
        "--rerun",
        "off",
        "--no-progress",
    ]);
    o.assert_clean(shard);
    assert_eq!(o.code, Some(0), "shard {shard}: {o:?}");
    o
}

fn merge(dirs: &[&Path], out: &Path) -> cli::Outcome {
    let mut args = vec!["merge".to_string()];
    args.extend(dirs.iter().map(|d| d.display().to_string()));
    args.extend(["--out".to_string(), out.display().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = truckbench(&args);
    o.assert_clean("merge");
    o
}

#[test]
fn a_merge_missing_a_shard_exits_2_naming_it_and_completes_once_it_is_given() {
    let dir = scratch("merge_missing");
    let suite = three_runs(&dir);
    let (s0, s1, s2) = (dir.join("s0"), dir.join("s1"), dir.join("s2"));
    shard(&suite, &s0, "0/3");
    shard(&suite, &s1, "1/3");
    let o = merge(&[&s0, &s1], &dir.join("merged"));
    assert_eq!(o.code, Some(2), "{o:?}");
    assert!(o.stderr.contains("missing shard(s): 2/3"), "{}", o.stderr);
    assert!(o.stderr.contains("without a result: c"), "{}", o.stderr);

    shard(&suite, &s2, "2/3");
    let o = merge(&[&s0, &s1, &s2], &dir.join("merged"));
    assert_eq!(o.code, Some(0), "{o:?}");
}

/// Start a long suite, wait until its first results.json is on disk, and return the child.
fn start_interrupt_suite(out: &Path) -> std::process::Child {
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/suite_interrupt.json");
    Command::new(BIN)
        .arg("suite")
        .arg(&suite)
        .arg("--out")
        .arg(out)
        .args(["--jobs", "1", "--rerun", "off", "--no-progress"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn read_results(dir: &Path) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).ok()?).ok()
}

fn wait_for(child: &mut std::process::Child, what: &str, ok: impl Fn() -> bool) {
    let start = Instant::now();
    while !ok() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("suite ended ({status}) before {what}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no {what} in 120 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_killed_shard_reads_as_incomplete_from_its_first_write() {
    let dir = scratch("killed_shard");
    let out = dir.join("killed");
    let mut child = start_interrupt_suite(&out);
    wait_for(&mut child, "the first results.json", || {
        read_results(&out).is_some()
    });
    child.kill().unwrap(); // SIGKILL: no chance to write anything more
    child.wait().unwrap();
    let res = read_results(&out).unwrap();
    let pending = res["not_finished"].as_array().unwrap();
    assert!(
        !pending.is_empty(),
        "the first write lists the pending scenarios: {res}"
    );
    assert_eq!(
        res["scenarios"],
        serde_json::json!(["a_short", "b_long", "c_after"])
    );
    let o = merge(&[&out], &dir.join("merged"));
    assert_eq!(o.code, Some(2), "{o:?}");
    assert!(o.stderr.contains("incomplete shard"), "{}", o.stderr);
}

#[cfg(unix)]
#[test]
fn sigterm_stops_the_suite_like_sigint_and_writes_the_report() {
    let dir = scratch("sigterm");
    let out = dir.join("out");
    let mut child = start_interrupt_suite(&out);
    wait_for(&mut child, "a_short's result", || {
        read_results(&out).is_some_and(|r| {
            r["runs"]
                .as_array()
                .is_some_and(|a| a.iter().any(|x| x["name"] == "a_short"))
        })
    });
    let sent = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("no stop within 60 s of SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(
        status.code(),
        Some(130),
        "interrupted, not killed: {status}"
    );
    assert!(out.join("report.md").is_file());
    let res = read_results(&out).unwrap();
    assert_eq!(
        res["not_finished"],
        serde_json::json!(["b_long", "c_after"])
    );
}

#[test]
fn a_second_process_on_the_same_out_dir_is_refused() {
    let dir = scratch("locked_out");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(out.join(".truckbench.lock"))
        .unwrap();
    lock.lock().unwrap();
    let suite = three_runs(&dir);
    truckbench(&[
        "suite",
        &suite,
        "--out",
        &out.display().to_string(),
        "--rerun",
        "off",
        "--no-progress",
    ])
    .assert_refused("same --out", &["in use by another truckbench process"]);
    assert!(!out.join("results.json").exists(), "nothing written");
}
