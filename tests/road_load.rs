//! Loading the shipped roads: lengths, provenance labels, name resolution.

use truckbench::road::{self, ODBL_ATTRIBUTION, RoadError};

#[test]
fn cabbage_hill_wb_loads_with_odbl_attribution_and_file_length() {
    let r = road::shipped("i84_cabbage_hill_wb").unwrap();
    assert!(
        (r.length_m() - 9665.0).abs() < 0.01 * 9665.0,
        "{}",
        r.length_m()
    );
    assert_eq!(r.provenance.attribution.as_deref(), Some(ODBL_ATTRIBUTION));
    assert!(!r.provenance.synthetic);
    assert_eq!(r.lane_width_m, 3.6);
    // The file starts at (0, 0) 516 m above the low end and descends to 0 (roads.md §3.2).
    let (a, b) = (r.eval(0.0), r.eval(r.length_m()));
    assert!(a.position.coords.xy().norm() < 1e-9);
    assert!((a.position.z - 516.0).abs() < 0.01 && b.position.z.abs() < 0.01);
}

#[test]
fn shasta_stand_in_is_labelled_synthetic() {
    let r = road::shipped("i5_shasta_lake").unwrap();
    assert!(r.provenance.synthetic);
    assert!(r.name.contains("synthetic"), "{}", r.name);
    assert!(r.provenance.attribution.is_none());
    assert!((r.length_m() - 4280.0).abs() < 0.01 * 4280.0);
}

#[test]
fn file_positions_are_interpolated_through_the_rows_with_file_headings() {
    // Every 5 m file row must be a node of the dense table (0.5 m grid), reproduced exactly.
    let text = std::fs::read_to_string(road::shipped_dir().join("i5_shasta_lake.csv")).unwrap();
    let r = road::shipped("i5_shasta_lake").unwrap();
    for line in text.lines().skip(1).step_by(37) {
        let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let p = r.eval(v[0]);
        assert!((p.position.x - v[1]).abs() < 1e-9 && (p.position.y - v[2]).abs() < 1e-9);
        assert!((p.heading_rad - v[3]).abs() < 1e-9);
        assert!((p.curvature_1pm - v[4]).abs() < 1e-9);
    }
}

#[test]
fn generated_tracks_have_their_designed_length_and_radius() {
    let straight = road::shipped("straight").unwrap();
    assert!((straight.length_m() - 3000.0).abs() < 1e-9);
    for radius in [25.0, 100.0, 200.0, 400.0] {
        let r = road::shipped(&format!("circle_r{radius}")).unwrap();
        let p = r.eval(r.length_m() - 10.0);
        assert!((p.curvature_1pm - 1.0 / radius).abs() < 1e-9);
        // After whole laps the arc closes on its own start at (100, 0).
        let end = r.eval(r.length_m());
        assert!(
            (end.position.x - 100.0).abs() < 1e-5 && end.position.y.abs() < 1e-5,
            "{end:?}"
        );
    }
}

#[test]
fn unknown_shipped_name_lists_the_valid_ones() {
    let err = road::shipped("cabbage").unwrap_err();
    assert!(matches!(err, RoadError::UnknownRoad { .. }));
    let msg = err.to_string();
    for name in [
        "i84_cabbage_hill_wb",
        "i5_shasta_lake",
        "straight",
        "circle_r25",
    ] {
        assert!(msg.contains(name), "{msg}");
    }
}
