//! `road inspect`: the headline geometry of the two real-road files against docs/design/roads.md,
//! the JSON form, and the centreline export loading back as the same road.

use truckbench::road::{
    self, Road,
    inspect::{self, RoadSummary},
};

#[test]
fn cabbage_hill_wb_summary_matches_the_roads_design_doc() {
    let s = RoadSummary::of(&road::shipped("i84_cabbage_hill_wb").unwrap());
    print!("{s}");
    // docs/design/roads.md §3.1: 9,665 m; R_min 245–279 m over a 500× range of smoothing (253 m in
    // the file's 40 m moving average), on the horseshoe (690–1795 m or 2325–3330 m); 654° of
    // turning; docs/design/roads.md §3.2: main grade −5.39 %, e up to ±0.08, 516 m of descent.
    assert!((s.length_m - 9665.0).abs() < 0.01 * 9665.0);
    assert!(
        (240.0..=280.0).contains(&s.min_radius_m),
        "{}",
        s.min_radius_m
    );
    let st = s.min_radius_station_m;
    assert!(
        (690.0..=1795.0).contains(&st) || (2325.0..=3330.0).contains(&st),
        "{st}"
    );
    assert!(
        (s.total_turning_deg - 654.0).abs() < 0.05 * 654.0,
        "{}",
        s.total_turning_deg
    );
    assert!(
        (s.max_abs_grade - 0.0539).abs() < 0.001,
        "{}",
        s.max_abs_grade
    );
    assert!((s.max_abs_superelevation - 0.08).abs() < 1e-3);
    assert!(s.z_min_m.abs() < 0.01 && (s.z_max_m - 516.0).abs() < 0.01);
    assert!(s.attribution.unwrap_or_default().contains("OpenStreetMap"));
    assert_eq!(s.label, "real x/y (OpenStreetMap), synthetic profile");
}

#[test]
fn synthetic_shasta_summary_matches_its_design_table() {
    let s = RoadSummary::of(&road::shipped("i5_shasta_synthetic").unwrap());
    print!("{s}");
    // docs/design/roads.md §4: 4,280 m, R_min 650 m (curve 4), 149° of turning, e peak 0.068, 26 m
    // rise. Radius within 1 % (±6.5 m): κ at the rows is dψ/ds of the heading cubic, which
    // reproduces the file's exact clothoid κ to 1e-5 1/m (0.7 % of 1/650).
    assert!((s.length_m - 4280.0).abs() < 0.01 * 4280.0);
    assert!((s.min_radius_m - 650.0).abs() < 6.5, "{}", s.min_radius_m);
    // Curve 4's arc spans 1,280–1,680 m (600 + 650 + 200 + 180 start).
    assert!((1280.0..=1680.0).contains(&s.min_radius_station_m));
    assert!(
        (s.total_turning_deg - 149.0).abs() < 2.0,
        "{}",
        s.total_turning_deg
    );
    assert!((s.max_abs_superelevation - 0.068).abs() < 0.002);
    assert!(s.label.contains("synthetic") && s.attribution.is_none());
}

#[test]
fn straight_has_no_minimum_radius_and_json_says_null() {
    let text = inspect::inspect("straight", true, None).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v["min_radius_m"].is_null(), "{text}");
    assert_eq!(v["length_m"], 3000.0);
    assert_eq!(v["label"], "project test geometry");
    assert_eq!(v["provenance"]["licence"], "project");
}

#[test]
fn exported_centreline_loads_back_as_the_same_road() {
    let out = std::env::temp_dir().join("truckbench_road_inspect_export.csv");
    let text = inspect::inspect("i84_cabbage_hill_wb", false, Some(&out)).unwrap();
    assert!(text.contains("min radius") && text.contains("OpenStreetMap"));
    let a = road::shipped("i84_cabbage_hill_wb").unwrap();
    let b = Road::from_file(&out).unwrap();
    assert!((a.length_m() - b.length_m()).abs() < 1e-3);
    let mut worst = 0.0f64;
    for k in 0..2000 {
        let s = k as f64 * a.length_m() / 2000.0;
        let (p, q) = (a.eval(s), b.eval(s));
        worst = worst.max((p.position - q.position).norm());
    }
    println!("export round trip: worst position difference {worst:.2e} m");
    assert!(worst < 1e-3);
}

#[test]
fn unknown_name_and_missing_file_are_reported_as_such() {
    let err = inspect::inspect("no_such_road", false, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("unknown road `no_such_road`") && err.contains("i5_shasta_lake"));
    let err = inspect::inspect("/nonexistent/road.csv", false, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("/nonexistent/road.csv: cannot read"), "{err}");
}
