//! `--shard auto` on a cluster, run locally with the scheduler's variables set: the Slurm array
//! and Kubernetes Indexed Job command lines of docs/cluster.md, one slice killed, `merge`
//! naming it, and the merge completing once that slice is rerun.

use crate::cli;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cli::{BIN, scratch, three_runs};

fn shard_auto(suite: &str, out: &Path, env: &[(&str, &str)]) -> Command {
    let mut cmd = Command::new(BIN);
    cmd.args(["suite", suite, "--shard", "auto", "--out"])
        .arg(out)
        .args(["--rerun", "off", "--no-progress"])
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .envs(env.iter().copied())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    cmd
}

fn merge(out: &Path) -> std::process::Output {
    let mut dirs: Vec<_> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("shard-")
        })
        .collect();
    dirs.sort();
    Command::new(BIN)
        .arg("merge")
        .args(&dirs)
        .arg("--out")
        .arg(out.join("merged"))
        .output()
        .unwrap()
}

#[test]
fn slurm_array_slices_merge_once_the_killed_slice_is_rerun() {
    let dir = scratch("cluster_slurm");
    let suite = three_runs(&dir);
    let out = dir.join("results");
    let slurm = |id: &'static str| {
        [
            ("SLURM_ARRAY_TASK_ID", id),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]
    };
    for id in ["0", "1"] {
        let o = shard_auto(&suite, &out, &slurm(id)).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // Slice 2 is killed (SIGKILL, as a node failure would) once it has started writing.
    let mut child = shard_auto(&suite, &out, &slurm("2")).spawn().unwrap();
    let results = out.join("shard-2-of-3/results.json");
    let start = Instant::now();
    while !results.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "slice 2 never started"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let o = merge(&out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    // Killed within milliseconds of its first write, long before its 7 s simulated run ends.
    assert!(stderr.contains("incomplete shard 2/3"), "{stderr}");

    let o = shard_auto(&suite, &out, &slurm("2")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = merge(&out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn an_indexed_job_slice_takes_its_index_and_names_a_missing_one() {
    let dir = scratch("cluster_k8s");
    let suite = three_runs(&dir);
    let out = dir.join("results");
    let o = shard_auto(
        &suite,
        &out,
        &[
            ("JOB_COMPLETION_INDEX", "1"),
            ("TRUCKBENCH_SHARD_COUNT", "3"),
        ],
    )
    .output()
    .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("shard-1-of-3/results.json").is_file());
    let o = merge(&out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("missing shard(s): 0/3, 2/3"), "{stderr}");
}

#[test]
fn shard_auto_without_a_scheduler_is_refused_naming_the_variables() {
    let dir = scratch("cluster_none");
    let suite = three_runs(&dir);
    let o = shard_auto(&suite, &dir.join("results"), &[])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("SLURM_ARRAY_TASK_ID") && stderr.contains("JOB_COMPLETION_INDEX"),
        "{stderr}"
    );
}
