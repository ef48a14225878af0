//! What the viewer needs to show a run well, read back from a written recording: the cameras the
//! chase and top views look through, the tracking and lookahead points, short legend names (the
//! run named only where runs share a recording) and the view properties of the layout.
#![cfg(feature = "rerun")]

use crate::common;

use std::path::{Path, PathBuf};

use common::synthetic_trace as synth;
use truckbench::record::inspect::RecordingContents;
use truckbench::record::{Recorder, RerunMode};
use truckbench::road::Road;
use truckbench::road::mesh::{MeshOptions, RoadMesh};

const SAMPLES: usize = 600;

/// Records `runs` (synthetic traces) on `road` into `dir` and reads the file back.
fn record(dir: &Path, road: &Road, runs: &[&str]) -> RecordingContents {
    let mesh = RoadMesh::build(road, &MeshOptions::default()).unwrap();
    let mut rec = Recorder::open(&RerunMode::Save, dir, "views")
        .unwrap()
        .unwrap();
    rec.log_road(road, &mesh).unwrap();
    for run in runs {
        let trace = synth::trace(road, SAMPLES, true);
        rec.log_run(run, &trace, &synth::boxes(true), road).unwrap();
    }
    RecordingContents::read(&rec.finish().unwrap().unwrap()).unwrap()
}

fn tempdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("truckbench_views_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn static_rows(contents: &RecordingContents, entity: &str) -> usize {
    contents.rows(entity).map_or(0, |r| r.static_rows)
}

fn sim_time_rows(contents: &RecordingContents, entity: &str) -> usize {
    contents
        .rows(entity)
        .and_then(|r| r.timeline_rows.get("sim_time").copied())
        .unwrap_or(0)
}

#[test]
fn a_single_run_records_its_cameras_points_and_short_legend_names() {
    let dir = tempdir("single");
    // 300 m of a 400 m arc: a short road, so the top camera stands still over all of it.
    let contents = record(&dir, &synth::arc_road(400.0, 300.0), &["clothoid"]);

    // The chase camera rides on the tractor (static: no per-sample cost).
    let chase = "/runs/clothoid/tractor/chase_camera";
    assert!(static_rows(&contents, chase) > 0, "{chase} missing");
    assert_eq!(sim_time_rows(&contents, chase), 0);
    assert!(static_rows(&contents, "/runs/clothoid/top_view/camera") > 0);
    assert!(static_rows(&contents, "/runs/clothoid/top_view") > 0);
    assert_eq!(
        sim_time_rows(&contents, "/runs/clothoid/top_view"),
        0,
        "short road: fixed top camera"
    );

    for point in [
        "/runs/clothoid/tracking_point",
        "/runs/clothoid/lookahead_point",
    ] {
        assert!(sim_time_rows(&contents, point) > 0, "{point}");
        assert!(
            static_rows(&contents, point) > 0,
            "{point}: its colour, size and label"
        );
    }

    for (entity, name) in [
        ("/plots/cte_m/clothoid/steer_axle", "steer axle"),
        ("/plots/cte_m/clothoid/drive_axle", "drive axle"),
        ("/plots/cte_m/clothoid/hitch", "hitch"),
        ("/plots/cte_m/clothoid/trailer_axle", "trailer axle"),
        ("/plots/cte_m/clothoid/tracking_point", "tracking point"),
        ("/plots/steer_rad/clothoid/command", "command"),
    ] {
        assert_eq!(
            contents.series_name(entity).as_deref(),
            Some(name),
            "{entity}"
        );
    }

    // Both 3D views look through their cameras and draw the grid at road level; every plot
    // shows the whole run.
    let bp = contents.blueprint_entities();
    let count = |suffix: &str| bp.iter().filter(|e| e.ends_with(suffix)).count();
    assert_eq!(count("/EyeControls3D"), 2, "{bp:?}");
    assert_eq!(count("/LineGrid3D"), 2, "{bp:?}");
    assert_eq!(count("/TimeAxis"), 10, "{bp:?}");
    // Axle and hitch positions as points, yaw rates and wheel loads as series.
    for entity in [
        "/runs/clothoid/steer_axle",
        "/runs/clothoid/hitch",
        "/runs/clothoid/trailer_axle",
        "/plots/yaw_rate_radps/clothoid/trailer",
        "/plots/wheel_load_n/clothoid/axle0_left",
    ] {
        assert!(sim_time_rows(&contents, entity) > 0, "{entity}");
    }
    assert!(contents.rows("/road/legend").is_some());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn runs_sharing_a_recording_are_named_in_their_legends() {
    let dir = tempdir("shared");
    let contents = record(
        &dir,
        &synth::arc_road(400.0, 300.0),
        &["clothoid", "stanley"],
    );
    assert_eq!(
        contents
            .series_name("/plots/cte_m/clothoid/steer_axle")
            .as_deref(),
        Some("clothoid steer axle")
    );
    assert_eq!(
        contents
            .series_name("/plots/cte_m/stanley/hitch")
            .as_deref(),
        Some("stanley hitch")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn on_a_long_road_the_top_camera_follows_the_tractor_at_the_pose_rate() {
    let dir = tempdir("long");
    let contents = record(&dir, &synth::arc_road(1_000.0, 1_200.0), &["clothoid"]);
    assert_eq!(
        sim_time_rows(&contents, "/runs/clothoid/top_view"),
        sim_time_rows(&contents, "/runs/clothoid/tractor")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
