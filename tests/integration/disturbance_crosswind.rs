//! Crosswind: the side force of the cross-flow formula at the centre of pressure, balanced by
//! the tyres in steady state; the 1 − cos gust shape; bad configs refused.

use crate::common;

use nalgebra::{Point3, UnitQuaternion, Vector3};
use truckbench::sim::disturbance::{CrosswindDisturbance, Disturbances, Gust};
use truckbench::vehicle::BodyState;

#[test]
fn steady_crosswind_side_force_and_yaw_moment_follow_the_cross_flow_formula() {
    let p = common::combination();
    let t = &p.tractor;
    // Heading east at 20 m/s; the wind blows 10 m/s towards north (from the right).
    let unit = BodyState {
        position: Point3::new(100.0, 5.0, 0.0),
        rotation: UnitQuaternion::identity(),
        linvel_mps: Vector3::new(20.0, 0.0, 0.0),
        angvel_radps: Vector3::zeros(),
    };
    let load = t.aero.side.load(
        &t.body,
        t.aero.air_density_kgpm3,
        &unit,
        Vector3::new(0.0, 10.0, 0.0),
    );
    // v_rel = (−20, 10) m/s; A = 6.0 m × 3.0 m; F_y = ½ρC_sA|v_rel|v_rel,y.
    let area = t.body.length_m * t.body.height_m;
    let expected = 0.5 * t.aero.air_density_kgpm3 * 1.0 * area * 500f64.sqrt() * 10.0;
    assert!(
        (load.force_world_n.y - expected).abs() < 1e-9 * expected,
        "{load:?} vs {expected}"
    );
    assert_eq!((load.force_world_n.x, load.force_world_n.z), (0.0, 0.0));
    // Centre of pressure mid-side: 1.6 m behind the steer axle, 2.0 m up, so the yaw moment
    // about the steer axle is x_cp·F_y.
    let cp = load.point_in_unit_m;
    assert!((cp.x - (t.body.front_m - 0.5 * t.body.length_m)).abs() < 1e-12);
    assert!((cp.z - (t.body.floor_height_m + 0.5 * t.body.height_m)).abs() < 1e-12);
    let yaw_moment = cp.x * load.force_world_n.y;
    assert!((yaw_moment - cp.x * expected).abs() < 1e-6, "{yaw_moment}");
}

#[test]
fn gust_is_one_minus_cosine_on_top_of_the_steady_wind() {
    let w = CrosswindDisturbance {
        speed_mps: 5.0,
        towards_rad: 0.0,
        gust: Some(Gust {
            peak_mps: 10.0,
            start_s: 2.0,
            duration_s: 4.0,
        }),
    };
    assert_eq!(w.speed_at(1.0), 5.0);
    assert!((w.speed_at(2.0) - 5.0).abs() < 1e-12);
    assert!((w.speed_at(3.0) - 10.0).abs() < 1e-12);
    assert!((w.speed_at(4.0) - 15.0).abs() < 1e-12);
    assert_eq!(w.speed_at(6.5), 5.0);
}

#[test]
fn tyres_balance_the_crosswind_force_and_yaw_moment_in_steady_state() {
    let params = common::combination();
    let mut plant = common::combination_on_plane(0.0);
    let wind = CrosswindDisturbance {
        speed_mps: 15.0,
        towards_rad: std::f64::consts::FRAC_PI_2,
        gust: None,
    };
    let mut last = None;
    for k in 0..6000 {
        if k % 10 == 0 {
            let state = plant.state();
            let (a, b) = wind.loads(&params, &state, plant.time_s());
            plant.set_external_loads(a, b);
            last = Some((state, a, b));
        }
        plant.step().unwrap();
    }
    let (state, a, b) = last.unwrap();
    let units = [
        (a.unwrap(), state.tractor),
        (b.unwrap(), state.trailer.unwrap()),
    ];
    let aero_y: f64 = units.iter().map(|(l, _)| l.force_world_n.y).sum();
    let origin = state.steer_axle;
    let aero_mz: f64 = units
        .iter()
        .map(|(l, body)| (body.to_world(l.point_in_unit_m).x - origin.x) * l.force_world_n.y)
        .sum();
    let s = plant.state();
    let tyre_y: f64 = s.wheels.iter().map(|w| w.force_lat_n).sum();
    let tyre_mz: f64 = s
        .wheels
        .iter()
        .map(|w| {
            let c = w.contact.unwrap();
            (c.x - origin.x) * w.force_lat_n - (c.y - origin.y) * w.force_long_n
        })
        .sum();
    println!("aero F_y {aero_y:.0} N, M_z {aero_mz:.0} N·m; tyres {tyre_y:.0} N, {tyre_mz:.0} N·m");
    assert!(aero_y > 3000.0, "{aero_y}");
    assert!(
        (tyre_y + aero_y).abs() < 0.02 * aero_y,
        "{tyre_y} vs {aero_y}"
    );
    assert!(
        (tyre_mz + aero_mz).abs() < 0.02 * aero_mz.abs(),
        "{tyre_mz} vs {aero_mz}"
    );
}

#[test]
fn bad_crosswind_configs_are_refused_naming_the_field() {
    for (d, field) in [
        (
            serde_json::json!({ "crosswind": { "speed_mps": -1.0, "towards_rad": 0.0 } }),
            "disturbances.crosswind.speed_mps",
        ),
        (
            serde_json::json!({ "crosswind": { "speed_mps": 5.0, "towards_rad": 0.0,
            "gust": { "peak_mps": 5.0, "start_s": 1.0, "duration_s": 0.0 } } }),
            "disturbances.crosswind.gust.duration_s",
        ),
    ] {
        let dist: Disturbances = serde_json::from_value(d.clone()).unwrap();
        let e = dist.validate().unwrap_err().to_string();
        assert!(e.contains(field), "{d}: {e}");
    }
}
