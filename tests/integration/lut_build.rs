//! `lut build`: determinism across --jobs, and bad input (a clear error, no partial or temp file left).

use std::path::{Path, PathBuf};

use truckbench::lut::{BuildOptions, Procedure, build_table};

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("truckbench-lut-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn opts(vehicle: &Path, out: &Path, speeds_kmh: Vec<f64>) -> BuildOptions {
    BuildOptions {
        vehicle: vehicle.to_path_buf(),
        out: Some(out.to_path_buf()),
        speeds_kmh,
        steer_deg: vec![1.0],
        jobs: Some(1),
        progress: false,
        procedure: Procedure::default(),
    }
}

fn vehicle() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/tractor_4x2.json")
}

fn entries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn negative_or_repeated_speeds_are_rejected_before_anything_is_written() {
    let dir = scratch("grid");
    let out = dir.join("t.lut.json");
    let e = build_table(&opts(&vehicle(), &out, vec![10.0, -20.0]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--speeds") && e.contains("-20"), "{e}");
    let e = build_table(&opts(&vehicle(), &out, vec![30.0, 10.0, 30.0]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--speeds") && e.contains("repeated"), "{e}");
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_invalid_vehicle_file_is_rejected_naming_the_field() {
    let dir = scratch("vehicle");
    let text = std::fs::read_to_string(vehicle()).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        text.replacen("\"wheelbase_m\": 3.5", "\"wheelbase_m\": -3.5", 1),
    )
    .unwrap();
    let out = dir.join("bad.lut.json");
    let e = build_table(&opts(&bad, &out, vec![10.0]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.json") && e.contains("wheelbase_m"), "{e}");
    assert_eq!(entries(&dir), vec!["bad.json".to_string()]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unwritable_output_path_fails_up_front_and_leaves_nothing() {
    let dir = scratch("out");
    let missing = dir.join("no/such/dir/t.lut.json");
    let e = build_table(&opts(&vehicle(), &missing, vec![10.0]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no/such/dir/t.lut.json"), "{e}");
    // An existing directory as the output path.
    let e = build_table(&opts(&vehicle(), &dir, vec![10.0]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("directory"), "{e}");
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn results_do_not_depend_on_the_number_of_jobs() {
    let dir = scratch("jobs");
    // A short procedure keeps the test cheap; the comparison is bit-for-bit.
    let procedure = Procedure {
        min_hold_s: 4.0,
        log_max_s: 2.0,
        ..Procedure::default()
    };
    let mut tables = Vec::new();
    for jobs in [1, 2] {
        let out = dir.join(format!("j{jobs}.lut.json"));
        let mut o = opts(&vehicle(), &out, vec![40.0, 80.0]);
        o.steer_deg = vec![0.5, 1.0];
        o.jobs = Some(jobs);
        o.procedure = procedure.clone();
        build_table(&o).unwrap();
        let mut t = truckbench::lut::LutTable::load_for_vehicle(&out, &vehicle()).unwrap();
        // The command names the output file, and the content hash covers the command.
        t.command.clear();
        t.content_sha256 = None;
        tables.push(t);
    }
    assert_eq!(tables[0], tables[1]);
    assert_eq!(tables[0].rows.len(), 2);
    let mut names = entries(&dir);
    names.sort();
    assert_eq!(
        names,
        vec!["j1.lut.json".to_string(), "j2.lut.json".to_string()],
        "no temp files left"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
