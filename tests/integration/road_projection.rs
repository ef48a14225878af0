//! Projection of world points onto the centreline: accuracy, branch continuity, and
//! independence from where the road sits in the world.

use nalgebra::Point2;
use truckbench::road::{self, Centreline, Node, Road, RoadDescription};

fn from_json(json: &str) -> Road {
    serde_json::from_str::<RoadDescription>(json)
        .unwrap()
        .build("test")
        .unwrap()
}

/// Walk a point along `road` at `step_m` with a lateral offset that swings by ±`swing_m`,
/// feeding back the previous station like a controller would (seeded with `s0`: a global
/// acquisition on a multi-lap road may pick any lap), and assert every projection lands on
/// the true station and offset (no branch jump).
fn walk_without_branch_jump(road: &Road, s0: f64, s1: f64, step_m: f64, swing_m: f64) {
    let mut s_prev = Some(s0);
    let mut s = s0;
    while s <= s1 {
        let rp = road.eval(s);
        let off = swing_m * (s / 37.0).sin();
        let n = rp.left_normal();
        let p = Point2::new(rp.position.x + off * n.x, rp.position.y + off * n.y);
        let pr = road.project(p, rp.heading_rad, s_prev, 20.0);
        assert!((pr.s_m - s).abs() < 1e-3, "station {} at true {s}", pr.s_m);
        assert!(
            (pr.lateral_m - off).abs() < 1e-3,
            "offset {} vs {off} at {s}",
            pr.lateral_m
        );
        s_prev = Some(pr.s_m);
        s += step_m;
    }
}

#[test]
fn projection_onto_a_300m_circle_is_within_1mm_offset_and_1cm_station() {
    let road = from_json(
        r#"{"name":"c300","geometry":{"type":"elements","elements":[
            {"type":"arc","length_m":1800,"curvature_1pm":0.0033333333333333335}]}}"#,
    );
    let r = 300.0;
    let mut s_prev = None;
    let (mut worst_off, mut worst_s) = (0.0f64, 0.0f64);
    for k in 0..2000 {
        let s = 1.0 + k as f64 * 0.8933;
        let off = 3.0 * ((k as f64) * 0.61).sin();
        let th = s / r;
        // Left turn about (0, 300): + left is towards the centre.
        let p = Point2::new((r - off) * th.sin(), r - (r - off) * th.cos());
        let pr = road.project(p, th, s_prev, 20.0);
        worst_off = worst_off.max((pr.lateral_m - off).abs());
        worst_s = worst_s.max((pr.s_m - s).abs());
        s_prev = Some(pr.s_m);
    }
    println!("300 m circle: worst offset error {worst_off:.2e} m, station error {worst_s:.2e} m");
    assert!(worst_off < 1e-3 && worst_s < 1e-2);
}

#[test]
fn projection_follows_the_cabbage_hill_horseshoe_without_jumping_branches() {
    let road = road::shipped("i84_cabbage_hill_wb").unwrap();
    // The double hairpin: −174° then +158° (docs/design/roads.md §3.1), at 25 m/s × 10 ms steps.
    walk_without_branch_jump(&road, 600.0, 3400.0, 0.25, 3.0);
}

#[test]
fn translating_the_road_by_10km_gives_identical_projections() {
    let road = road::shipped("i84_cabbage_hill_wb").unwrap();
    let (dx, dy) = (10_000.0, -10_000.0);
    let moved: Vec<Node> = road
        .centreline
        .nodes()
        .iter()
        .map(|n| Node {
            x_m: n.x_m + dx,
            y_m: n.y_m + dy,
            ..*n
        })
        .collect();
    let moved = Road {
        centreline: Centreline::from_uniform_nodes(moved).unwrap(),
        ..road.clone()
    };
    let mut s_prev = None;
    let (mut worst_s, mut worst_h, mut worst_l) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..500 {
        let s = 3.0 + k as f64 * 19.1;
        let rp = road.eval(s);
        let off = 2.5 * (k as f64 * 0.3).cos();
        let n = rp.left_normal();
        let p = Point2::new(rp.position.x + off * n.x, rp.position.y + off * n.y);
        let a = road.project(p, rp.heading_rad + 0.01, s_prev, 30.0);
        let b = moved.project(
            Point2::new(p.x + dx, p.y + dy),
            rp.heading_rad + 0.01,
            s_prev,
            30.0,
        );
        worst_s = worst_s.max((a.s_m - b.s_m).abs());
        worst_l = worst_l.max((a.lateral_m - b.lateral_m).abs());
        worst_h = worst_h.max((a.heading_error_rad - b.heading_error_rad).abs());
        s_prev = Some(a.s_m);
    }
    println!(
        "10 km shift: station {worst_s:.1e} m, offset {worst_l:.1e} m, heading {worst_h:.1e} rad"
    );
    // The shifted node table itself carries rounding of ulp(10 km) ≈ 2e-12 m, i.e. ~4e-12 rad
    // of heading over a 0.5 m node step: that, not 1e-12, is the floor for the heading.
    assert!(worst_s < 1e-9 && worst_l < 1e-9 && worst_h < 1e-10);
}

#[test]
fn projection_never_jumps_branch_at_figure_eight_crossing() {
    let road = road::shipped("figure_eight").unwrap();
    // Two laps; the branches cross at the origin a quarter and three quarters into each lap,
    // at 90° (docs/design/roads.md §8), where the other branch is only the lateral offset away.
    let lap = road.length_m() / 2.0;
    for k in [0.25, 0.75, 1.25, 1.75] {
        let s_cross = k * lap;
        assert!(road.eval(s_cross).position.coords.xy().norm() < 1e-6);
        walk_without_branch_jump(&road, s_cross - 40.0, s_cross + 40.0, 0.1, 1.5);
    }
}
