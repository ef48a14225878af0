//! Loading the shipped roads: lengths, provenance labels, name resolution.

use truckbench::road::{self, RoadError};

#[test]
fn cabbage_hill_wb_loads_with_odbl_attribution_and_file_length() {
    let r = road::shipped("i84_cabbage_hill_wb").unwrap();
    assert!(
        (r.length_m() - 9665.0).abs() < 0.01 * 9665.0,
        "{}",
        r.length_m()
    );
    let attribution = r.provenance.attribution().unwrap_or_default();
    assert!(attribution.starts_with("Road geometry © OpenStreetMap contributors"));
    assert!(attribution.contains("ODbL"));
    assert_eq!(r.lane_width_m, 3.6);
    // The file starts at (0, 0) 516 m above the low end and descends to 0
    // (docs/design/roads.md §3.2).
    let (a, b) = (r.eval(0.0), r.eval(r.length_m()));
    assert!(a.position.coords.xy().norm() < 1e-9);
    assert!((a.position.z - 516.0).abs() < 0.01 && b.position.z.abs() < 0.01);
}

#[test]
fn shasta_stand_in_is_labelled_synthetic_by_its_metadata() {
    let r = road::shipped("i5_shasta_synthetic").unwrap();
    assert_eq!(r.provenance.label(), "synthetic stand-in, not survey data");
    assert!(r.provenance.attribution().is_none());
    assert!((r.length_m() - 4280.0).abs() < 0.01 * 4280.0);
}

#[test]
fn real_shasta_road_carries_the_caltrans_attribution() {
    let r = road::shipped("i5_shasta_lake").unwrap();
    assert_eq!(
        r.provenance.label(),
        "real x/y (Caltrans), placeholder profile"
    );
    assert_eq!(
        r.provenance.attribution(),
        Some(
            "Source: California Department of Transportation (Caltrans), State Highway Network lines and postmiles."
        )
    );
    assert!((r.length_m() - 9645.0).abs() < 10.0, "{}", r.length_m());
}

#[test]
fn file_rows_are_reproduced_with_exact_heading_and_position_within_the_rounding() {
    // Headings pass through every row; positions, integrated from them, stay within the
    // 0.01 m rounding of the rows' x, y; curvature is dψ/ds, the file's exact clothoid κ.
    let text =
        std::fs::read_to_string(road::shipped_dir().unwrap().join("i5_shasta_synthetic.csv"))
            .unwrap();
    let r = road::shipped("i5_shasta_synthetic").unwrap();
    let (mut worst_xy, mut worst_k) = (0.0f64, 0.0f64);
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let p = r.eval(v[0]);
        assert!((p.heading_rad - v[3]).abs() < 1e-9);
        worst_xy = worst_xy.max((p.position.x - v[1]).hypot(p.position.y - v[2]));
        worst_k = worst_k.max((p.curvature_1pm - v[4]).abs());
    }
    println!("Shasta rows: worst position miss {worst_xy:.4} m, curvature {worst_k:.1e} 1/m");
    assert!(worst_xy < 0.01 && worst_k < 2e-5);
}

#[test]
fn cabbage_hill_curvature_is_smooth_between_nodes() {
    // Rounded x, y must not leak into curvature: no spikes between the 0.5 m nodes.
    let r = road::shipped("i84_cabbage_hill_wb").unwrap();
    let (mut max_k, mut max_jump) = (0.0f64, 0.0f64);
    let mut prev = r.eval(0.0).curvature_1pm;
    for k in 1..=(r.length_m() / 0.05) as usize {
        let c = r.eval(k as f64 * 0.05).curvature_1pm;
        max_k = max_k.max(c.abs());
        max_jump = max_jump.max((c - prev).abs());
        prev = c;
    }
    println!("Cabbage Hill WB: max |κ| {max_k:.5} 1/m, max change per 5 cm {max_jump:.1e} 1/m");
    assert!(max_k < 1.0 / 240.0 && max_jump < 1e-5, "{max_k} {max_jump}");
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
        let miss_m = (end.position.x - 100.0).hypot(end.position.y);
        println!("circle R {radius} m: closure miss after 3 laps {miss_m:.1e} m");
        assert!(miss_m < 1e-5, "{end:?}");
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

/// Largest |curvature| and |y| of a flat road in the manoeuvre frame over x ∈ [x0, x1].
fn max_curvature_and_offset(r: &road::Road, x0: f64, x1: f64) -> (f64, f64) {
    let (mut k, mut y) = (0.0f64, 0.0f64);
    for i in 0..=(r.length_m() / 0.05) as usize {
        let p = r.eval(i as f64 * 0.05);
        if (x0..=x1).contains(&p.position.x) {
            k = k.max(p.curvature_1pm.abs());
            y = y.max(p.position.y.abs());
        }
    }
    (k, y)
}

#[test]
fn iso3888_course_has_chrono_offsets_and_the_derived_peak_curvatures() {
    let r = road::shipped("iso3888_1").unwrap();
    // x from −200 (run-in) to 210 (section 5 ends at 110, then 100 m run-out), b = 2.55 m.
    assert!(
        r.length_m() > 410.0 && r.length_m() < 412.0,
        "{}",
        r.length_m()
    );
    let start = r.eval(0.0).position;
    let end = r.eval(r.length_m()).position;
    assert!((start.x + 200.0).abs() < 1e-6 && (end.x - 210.0).abs() < 1e-3);
    // docs/design/roads.md §6: y_B = 5.155 m (section 3), y_C = 0.255 m (exit); κ_max 0.032 / 0.044
    // 1/m.
    let (k2, y_b) = max_curvature_and_offset(&r, 15.0, 45.0);
    let (k4, _) = max_curvature_and_offset(&r, 70.0, 95.0);
    assert!((y_b - 5.155).abs() < 1e-5, "{y_b}");
    assert!((end.y - 0.255).abs() < 1e-6, "{}", end.y);
    assert!(
        (k2 - 0.032).abs() < 0.002 && (k4 - 0.044).abs() < 0.002,
        "{k2} {k4}"
    );
    assert!(max_curvature_and_offset(&r, -200.0, 14.0).0 < 1e-9);
}

#[test]
fn fhwa_lane_change_shifts_12ft_with_the_derived_peak_curvature() {
    let r = road::shipped("fhwa_lane_change").unwrap();
    // x from −200 to 435 (335 m hold end + 100 m run-out); 3.66 m shift over 122–183 m.
    assert!(
        r.length_m() > 635.0 && r.length_m() < 635.5,
        "{}",
        r.length_m()
    );
    let (k, y) = max_curvature_and_offset(&r, -200.0, 435.0);
    assert!((y - 3.66).abs() < 1e-6, "{y}");
    // docs/design/roads.md §7: κ_max = 0.0057 1/m with the quintic transition.
    assert!((k - 0.0057).abs() < 0.0002, "{k}");
    let (k_before, k_after) = (
        max_curvature_and_offset(&r, -200.0, 121.0).0,
        max_curvature_and_offset(&r, 184.0, 435.0).0,
    );
    // One node step (0.5 m) from the transition ends the C2 interpolation blends in the
    // transition's curvature (~1e-5 1/m); beyond it the straights are straight.
    assert!(k_before < 1e-9 && k_after < 1e-9, "{k_before} {k_after}");
}

#[test]
fn plain_xy_circle_with_survey_noise_loads_with_its_radius() {
    // A 200 m radius quarter circle sampled every 3 m with ±5 mm of deterministic noise
    // (the shared files' 0.01 m rounding): the local fits must recover the radius and the
    // heading integration must stay on the fitted points (the loader refuses > 5 cm).
    // Measured: κ within 0.9 % at the rows but 7.3 % between them (the row headings of
    // neighbouring fits disagree with their curvatures); at ±2 cm it is 4 % and 29 %.
    let mut text = String::from("x,y\n");
    let n = (200.0 * std::f64::consts::FRAC_PI_2 / 3.0) as usize;
    for i in 0..=n {
        let th = i as f64 * 3.0 / 200.0;
        let (nx, ny) = (
            0.005 * (i as f64 * 2.7).sin(),
            0.005 * (i as f64 * 1.9).cos(),
        );
        text.push_str(&format!(
            "{},{}\n",
            200.0 * th.sin() + nx,
            200.0 - 200.0 * th.cos() + ny
        ));
    }
    let path = std::env::temp_dir().join("truckbench_road_load_plain_circle.csv");
    std::fs::write(&path, text).unwrap();
    let r = road::Road::from_file(&path).unwrap();
    // Away from the ends (where the fit window is one-sided), |κ| within 10 % of 1/200.
    let mut worst = 0.0f64;
    for k in 0..=100 {
        let s = 30.0 + k as f64 * (r.length_m() - 60.0) / 100.0;
        worst = worst.max((r.eval(s).curvature_1pm * 200.0 - 1.0).abs());
    }
    println!(
        "plain noisy circle: length {:.2} m, worst relative κ error {worst:.3}",
        r.length_m()
    );
    assert!(worst < 0.1, "{worst}");
    assert!((r.length_m() - 3.0 * n as f64).abs() < 1.0);
}
