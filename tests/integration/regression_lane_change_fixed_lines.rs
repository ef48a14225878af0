//! Regression: lane changes were scored against a lane centred on the path, which moves across
//! the lane line with the manoeuvre, so every FHWA run "departed" while the truck was doing the
//! lane change asked of it. Lane-change roads now carry fixed lane lines, read at each corner's
//! own station.

use std::path::Path;

use truckbench::metrics::{LaneLines, lane_departures};
use truckbench::road::Road;
use truckbench::sim::{CornerOnPath, Trace, TraceSample};

fn shipped(name: &str) -> Road {
    Road::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("roads")
            .join(name),
    )
    .unwrap()
}

/// Station of the path point at manoeuvre x (the run-in is 200 m; the path is nearly straight).
fn station_at_x(road: &Road, x_m: f64) -> f64 {
    let x0 = road.centreline.eval(0.0).position.x;
    let mut s = x_m - x0;
    for _ in 0..5 {
        s += x_m - road.centreline.eval(s).position.x;
    }
    s
}

#[test]
fn fhwa_lane_change_opens_both_lanes_from_the_change_to_the_end_of_the_course() {
    let road = shipped("fhwa_lane_change.json");
    let w = road.lane_width_m;
    let lines = LaneLines::for_road(&road, None);
    let band = |x: f64| lines.band_at(station_at_x(&road, x));
    // Origin lane before the change.
    let b = band(50.0);
    assert!((b.right_m + 0.5 * w).abs() < 1e-6 && (b.left_m - 0.5 * w).abs() < 1e-6);
    // Mid-change: the path is 1.83 m left, both lanes open. The lines are straight, so along
    // the path's normal (heading ψ) they are 1/cos ψ farther than in y.
    let s = station_at_x(&road, 152.5);
    let cos = road.centreline.eval(s).heading_rad.cos();
    let b = lines.band_at(s);
    assert!((b.right_m + (1.83 + 0.5 * w) / cos).abs() < 1e-3, "{b:?}");
    assert!((b.left_m - (1.83 + 0.5 * w) / cos).abs() < 1e-3, "{b:?}");
    // Held in the target lane, still inside the course: the origin lane is still open.
    let b = band(300.0);
    assert!((b.right_m + 3.66 + 0.5 * w).abs() < 1e-6, "{b:?}");
    // After the course: only the target lane.
    let b = band(380.0);
    assert!((b.right_m + 0.5 * w).abs() < 1e-6 && (b.left_m - 0.5 * w).abs() < 1e-6);
}

#[test]
fn a_corner_is_scored_against_the_lines_at_its_own_station() {
    let road = shipped("fhwa_lane_change.json");
    let lines = LaneLines::for_road(&road, None);
    // A corner 2.5 m right of the path: inside while both lanes are open, out before the change.
    let sample = |corner_station_m: f64| TraceSample {
        body_corners: vec![
            [CornerOnPath {
                station_m: corner_station_m,
                lateral_m: -2.5,
            }; 4],
        ],
        ..Default::default()
    };
    let trace = |corner_station_m: f64| Trace {
        scenario: "fixed lines".into(),
        sample_dt_s: 0.01,
        samples: vec![sample(corner_station_m)],
        events: vec![],
    };
    let inside = station_at_x(&road, 160.0);
    let before = station_at_x(&road, 100.0);
    assert!(lane_departures(&trace(inside), &lines).is_empty());
    let d = lane_departures(&trace(before), &lines);
    assert_eq!(d.len(), 4);
    assert!(
        (d[0].edge_m + 0.5 * road.lane_width_m).abs() < 1e-6,
        "{d:?}"
    );
    // A lane-width override scores the path-centred lane again: out at both stations.
    let centred = LaneLines::for_road(&road, Some(road.lane_width_m));
    assert_eq!(lane_departures(&trace(inside), &centred).len(), 4);
}

#[test]
fn iso3888_is_scored_by_its_cone_lines_inside_the_gates() {
    let road = shipped("iso3888_1.json");
    let lines = LaneLines::for_road(&road, None);
    let b = 2.55;
    // Section 1 (0-15 m): width 1.1 b + 0.25, centred on the path.
    let band = lines.band_at(station_at_x(&road, 7.0));
    assert!(
        (band.left_m - band.right_m - (1.1 * b + 0.25)).abs() < 1e-6,
        "{band:?}"
    );
    // Section 3 (45-70 m): width 1.2 b + 0.25, right cone line 3.5 m left of the entry lane.
    let band = lines.band_at(station_at_x(&road, 57.0));
    assert!(
        (band.left_m - band.right_m - (1.2 * b + 0.25)).abs() < 1e-6,
        "{band:?}"
    );
    // A road without fixed lines (a CSV highway) keeps the lane centred on the path.
    let csv = shipped("i5_shasta_lake.csv");
    assert!(csv.corridor.is_none());
    let band = LaneLines::for_road(&csv, None).band_at(1000.0);
    assert!((band.left_m - 0.5 * csv.lane_width_m).abs() < 1e-12);
}
