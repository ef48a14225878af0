//! Size budget: a 460 s run at 100 Hz (Cabbage Hill WB at 75 km/h) must record in < 100 MB.
#![cfg(feature = "rerun")]

use crate::common;

use common::synthetic_trace as synth;
use truckbench::record::inspect::RecordingContents;
use truckbench::record::{Recorder, RerunMode};
use truckbench::road::mesh::{MeshOptions, RoadMesh};

const SAMPLES_460_S: usize = 46_000;
const BUDGET_BYTES: u64 = 100 * 1024 * 1024;

#[test]
fn a_460_s_tractor_semitrailer_run_records_in_under_100_mb() {
    let road = synth::arc_road(
        1_000.0,
        SAMPLES_460_S as f64 * 0.01 * synth::SPEED_MPS + 100.0,
    );
    let mesh = RoadMesh::build(&road, &MeshOptions::default()).unwrap();
    let trace = synth::trace(&road, SAMPLES_460_S, true);
    let dir = std::env::temp_dir().join(format!("truckbench_record_size_{}", std::process::id()));
    let mut rec = Recorder::open(&RerunMode::Save, &dir, "cabbage_hill_sized")
        .unwrap()
        .unwrap();
    rec.log_road(&road, &mesh).unwrap();
    rec.log_run("clothoid", &trace, &synth::boxes(true), &road)
        .unwrap();
    let path = rec.finish().unwrap().unwrap();
    let bytes = std::fs::metadata(&path).unwrap().len();
    println!("46,000-sample recording: {:.1} MB", bytes as f64 / 1e6);
    assert!(bytes < BUDGET_BYTES, "{bytes} bytes");
    // Not empty either: every sample of the CTE series made it to disk.
    let contents = RecordingContents::read(&path).unwrap();
    assert_eq!(
        contents
            .scalars("/plots/cte_m/clothoid/steer_axle", "sim_time")
            .len(),
        SAMPLES_460_S
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
