//! `results.json` is deterministic: the same suite run twice, and with `--jobs 1` vs `--jobs 2`,
//! gives byte-identical files once the `timing` section is removed (issue #6 acceptance); so do
//! seeded disturbances, run whole, in parallel or in shards.

use crate::suite_common;

use std::path::Path;

use serde_json::Value;
use suite_common::{fresh_dir, read_results, run_suite, suite_file};

/// The raw text of results.json before its `timing` key, and the parsed file without `timing`.
fn without_timing(dir: &Path) -> (String, Value) {
    let path = dir.join("results.json");
    let text = std::fs::read_to_string(&path).unwrap();
    // `timing` is the last field of the pretty-printed file, so everything before it is the
    // deterministic part, byte for byte.
    let key = "\n  \"timing\": {";
    assert_eq!(
        text.matches(key).count(),
        1,
        "{}: expected one top-level timing section",
        path.display()
    );
    let head = text[..text.find(key).unwrap()].to_string();
    let mut parsed = read_results(dir);
    let timing = parsed
        .as_object_mut()
        .unwrap()
        .remove("timing")
        .expect("results.json has a timing section");
    assert!(timing["total_wall_s"].as_f64().unwrap() > 0.0);
    (head, parsed)
}

#[test]
fn results_are_byte_identical_across_jobs_and_repeats_apart_from_timing() {
    let suite = suite_file("suite_tiny.json");
    let root = fresh_dir("determinism");
    let dirs: Vec<_> = [("jobs1", 1), ("jobs2", 2), ("jobs1_again", 1)]
        .iter()
        .map(|&(name, jobs)| {
            let dir = root.join(name);
            let out = run_suite(&suite, &dir, jobs);
            // One scenario of the tiny suite fails by design, so the exit code is 2.
            assert_eq!(out.status.code(), Some(2), "{name}");
            (dir, jobs)
        })
        .collect();

    let (ref_head, ref_value) = without_timing(&dirs[0].0);
    // The comparison sees real content: four runs, sorted by name, with metrics.
    let runs = ref_value["runs"].as_array().unwrap();
    let names: Vec<&str> = runs.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "circle_r100_B",
            "circle_r25_too_fast_A",
            "i84_slice_B",
            "straight_offset_A"
        ]
    );
    for r in runs {
        assert!(
            suite_common::steer_axle_rms_m(r).is_some_and(f64::is_finite),
            "{}: no steer-axle RMS",
            r["name"]
        );
    }
    let ref_report = std::fs::read(dirs[0].0.join("report.md")).unwrap();
    for (dir, jobs) in &dirs[1..] {
        let (head, value) = without_timing(dir);
        assert!(
            head == ref_head,
            "{}: results.json outside timing differs from {} (first differing line: {:?})",
            dir.display(),
            dirs[0].0.display(),
            head.lines().zip(ref_head.lines()).find(|(a, b)| a != b)
        );
        assert_eq!(value, ref_value, "{}", dir.display());
        // report.md is built from the deterministic part alone.
        assert!(
            std::fs::read(dir.join("report.md")).unwrap() == ref_report,
            "{}: report.md differs",
            dir.display()
        );
        // …while the timing section does record how the run was made.
        let timing = &read_results(dir)["timing"];
        assert_eq!(timing["jobs"].as_u64(), Some(*jobs as u64));
        assert_eq!(timing["runs"].as_object().unwrap().len(), 4);
    }
}

/// `--shard I/N` slices merged with `truckbench merge` give the whole run's results.
#[test]
fn sharded_and_merged_results_equal_the_whole_run() {
    let suite = suite_file("suite_tiny.json");
    let root = fresh_dir("shards");
    let whole = root.join("whole");
    assert_eq!(run_suite(&suite, &whole, 1).status.code(), Some(2));
    let shards = run_shards(&suite, &root);
    for (i, dir) in shards.iter().enumerate() {
        let part = read_results(dir);
        assert_eq!(part["shard"], format!("{i}/2").as_str());
        assert_eq!(
            part["runs"].as_array().unwrap().len(),
            2,
            "{i}/2 holds 2 of 4"
        );
    }
    let merged = root.join("merged");
    let out = merge(&shards, &merged);
    // The tiny suite's failing scenario makes the merge exit 2, like the suite itself.
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let (_, whole_value) = without_timing(&whole);
    let (_, merged_value) = without_timing(&merged);
    assert_eq!(merged_value, whole_value);
    assert!(
        std::fs::read(merged.join("report.md")).unwrap()
            == std::fs::read(whole.join("report.md")).unwrap(),
        "merged report.md differs from the whole run's"
    );
}

/// Seeded noise, a gust, a friction patch, payload, tyres and free play: the same seed gives the
/// same results with `--jobs 1`, `--jobs 2` and two merged shards, and another seed differs.
#[test]
fn disturbed_runs_repeat_across_jobs_and_shards_for_a_seed() {
    let suite = suite_file("suite_tiny_disturbed.json");
    let root = fresh_dir("determinism_disturbed");
    let (jobs1, jobs2) = (root.join("jobs1"), root.join("jobs2"));
    for (dir, jobs) in [(&jobs1, 1), (&jobs2, 2)] {
        let out = run_suite(&suite, dir, jobs);
        assert!(
            out.status.code().is_some_and(|c| c == 0 || c == 2),
            "{out:?}"
        );
    }
    let shards = run_shards(&suite, &root);
    let merged = root.join("merged");
    let out = merge(&shards, &merged);
    assert!(
        out.status.code().is_some_and(|c| c == 0 || c == 2),
        "{out:?}"
    );
    let (head1, value1) = without_timing(&jobs1);
    let (head2, _) = without_timing(&jobs2);
    assert!(head1 == head2, "--jobs 2 differs from --jobs 1");
    assert_eq!(without_timing(&merged).1, value1, "merged shards differ");
    let rms =
        |name: &str| suite_common::run(&value1, name).and_then(suite_common::steer_axle_rms_m);
    let (a, b) = (rms("noise_seed_1"), rms("noise_seed_2"));
    assert!(
        a.is_some() && b.is_some() && a != b,
        "seeds 1 and 2: {a:?} {b:?}"
    );
    assert_eq!(value1["runs"].as_array().unwrap().len(), 4);
}

/// Run `suite` as two shards under `root`; each must run (exit 0 or 2).
fn run_shards(suite: &Path, root: &Path) -> Vec<std::path::PathBuf> {
    (0..2)
        .map(|i| {
            let dir = root.join(format!("shard{i}"));
            let out = suite_common::suite_command(suite, &dir, 1)
                .args(["--shard", &format!("{i}/2")])
                .output()
                .unwrap();
            assert!(
                out.status.code().is_some_and(|c| c == 0 || c == 2),
                "{out:?}"
            );
            dir
        })
        .collect()
}

fn merge(shards: &[std::path::PathBuf], out: &Path) -> std::process::Output {
    std::process::Command::new(suite_common::BIN)
        .arg("merge")
        .args(shards)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}
