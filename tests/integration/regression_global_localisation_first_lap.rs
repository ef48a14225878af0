//! The first (global) localisation on a road that passes one place twice takes the first pass.
//! The figure-eight is two laps of one lemniscate: the nearest node used to be a coin toss
//! between the laps, so a clothoid controller tracking the hitch (or a point 3.2–3.4 m behind
//! the steer axle) localised on lap 2 from the start, met the road's end one lap early, planned
//! onto the tangent beyond it and left the road at the lobe tip (19 m beyond the lane edge).

use nalgebra::Point2;
use truckbench::road::shipped;

#[test]
fn global_projection_on_a_two_lap_road_lands_on_the_first_lap() {
    let road = shipped("figure_eight").unwrap();
    let lap_m = road.length_m() / 2.0;
    for k in 0..200 {
        let s = 5.0 + k as f64 * (lap_m - 10.0) / 200.0;
        let rp = road.eval_plan(s);
        // Off the path by up to 1.5 m either side, heading along it.
        let offset_m = 1.5 * ((k % 7) as f64 / 3.0 - 1.0);
        let p = rp.position + rp.left_normal() * offset_m;
        let p = Point2::new(p.x, p.y);
        let pr = road.project(p, rp.heading_rad, None, 20.0);
        assert!((pr.s_m - s).abs() < 0.05, "s {s}: projected to {}", pr.s_m);
        assert!(
            (pr.lateral_m - offset_m).abs() < 1e-3,
            "s {s}: {}",
            pr.lateral_m
        );
    }
}

#[test]
fn global_projection_at_the_crossing_takes_the_branch_of_the_heading() {
    let road = shipped("figure_eight").unwrap();
    let lap_m = road.length_m() / 2.0;
    // The lemniscate crosses itself a quarter and three quarters of a lap from the lobe tip.
    for s in [0.25 * lap_m, 0.75 * lap_m] {
        let rp = road.eval_plan(s);
        let p = Point2::new(rp.position.x, rp.position.y);
        let pr = road.project(p, rp.heading_rad, None, 20.0);
        assert!((pr.s_m - s).abs() < 0.05, "s {s}: projected to {}", pr.s_m);
    }
}
