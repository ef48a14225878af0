//! Speed profiles (constant, table, CSV, curvature cap) and the PI speed controller.

use crate::support;

use std::path::Path;

use truckbench::control::speed::{
    CurvatureCap, LongitudinalParams, SpeedControlConfig, SpeedController, SpeedProfile,
};
use truckbench::vehicle::params::PowertrainParams;

#[test]
fn curvature_cap_slows_before_a_hairpin_within_the_deceleration_limit() {
    // 900 m straight, 150 m of R = 100 m, straight again.
    let road = support::roads::straight_arc_straight(900.0, 100.0, 150.0, 500.0, true);
    let cap = CurvatureCap::default();
    let prof: SpeedProfile =
        serde_json::from_str(r#"{"type": "constant", "kmh": 89, "curvature_cap": {}}"#).unwrap();
    let sched = prof.schedule(&road, Path::new(".")).unwrap();
    let v_arc = (cap.lat_accel_max_mps2 * 100.0_f64).sqrt();
    for s in [905.0, 950.0, 1040.0] {
        assert!(
            sched.target_mps(s) <= v_arc + 1e-9,
            "target {} at {s} m",
            sched.target_mps(s)
        );
    }
    assert!((sched.target_mps(100.0) - 89.0 / 3.6).abs() < 1e-9);
    // Already slowing before the curve, and never faster than the deceleration limit allows.
    assert!(sched.target_mps(880.0) < 89.0 / 3.6 - 1.0);
    for w in sched.samples_mps().windows(2) {
        assert!(w[0] * w[0] - w[1] * w[1] <= 2.0 * cap.decel_max_mps2 * 1.0 + 1e-9);
    }
}

#[test]
fn table_and_csv_profiles_interpolate_over_station() {
    let road = support::roads::straight(1000.0);
    let dir = std::env::temp_dir().join(format!("truckbench_speed_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("speed.csv"), "station_m,speed_kmh\n0,36\n500,72\n").unwrap();
    let csv: SpeedProfile =
        serde_json::from_str(r#"{"type": "csv", "path": "speed.csv"}"#).unwrap();
    let table = SpeedProfile::Table {
        station_m: vec![0.0, 500.0],
        kmh: vec![36.0, 72.0],
        curvature_cap: None,
    };
    for prof in [csv, table] {
        let s = prof.schedule(&road, &dir).unwrap();
        assert!((s.target_mps(250.0) - 15.0).abs() < 1e-9);
        assert!((s.target_mps(900.0) - 20.0).abs() < 1e-9);
    }
    std::fs::write(dir.join("bad.csv"), "station_m,speed_kmh\n0,36\n500,fast\n").unwrap();
    let bad: SpeedProfile = serde_json::from_str(r#"{"type": "csv", "path": "bad.csv"}"#).unwrap();
    let e = bad.schedule(&road, &dir).unwrap_err().to_string();
    assert!(e.contains("bad.csv:3") && e.contains("speed_kmh"), "{e}");
    let e = SpeedProfile::Table {
        station_m: vec![0.0, 0.0],
        kmh: vec![1.0, 2.0],
        curvature_cap: None,
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("station_m[1]"), "{e}");
}

fn params() -> LongitudinalParams {
    LongitudinalParams {
        mass_kg: 20_000.0,
        drag_area_m2: 6.0,
        air_density_kgpm3: 1.2,
        rolling_resistance: 0.006,
        powertrain: PowertrainParams {
            max_power_w: 1e9,
            efficiency: 1.0,
            max_drive_force_n: 30_000.0,
        },
        max_brake_force_n: 150_000.0,
    }
}

/// The shipped tractor's powertrain on a 17 t combination: 8.2 kN at 89 km/h, far below the
/// 80 kN force cap, so at highway speed the power limit is the one that binds.
fn power_limited_params() -> LongitudinalParams {
    LongitudinalParams {
        mass_kg: 17_000.0,
        drag_area_m2: 6.0,
        air_density_kgpm3: 1.1,
        rolling_resistance: 0.007,
        powertrain: PowertrainParams {
            max_power_w: 225e3,
            efficiency: 0.9,
            max_drive_force_n: 80e3,
        },
        max_brake_force_n: 140_000.0,
    }
}

/// Point-mass truck on a grade with the same resistances the controller assumes; the drive
/// force is capped by the powertrain as the plant caps it.
fn simulate(
    ctrl: &mut SpeedController,
    target: impl Fn(f64) -> f64,
    grade: impl Fn(f64) -> f64,
    t_end: f64,
) -> Vec<(f64, f64, f64)> {
    simulate_from(ctrl, &params(), 20.0, target, grade, t_end)
}

fn simulate_from(
    ctrl: &mut SpeedController,
    p: &LongitudinalParams,
    v0_mps: f64,
    target: impl Fn(f64) -> f64,
    grade: impl Fn(f64) -> f64,
    t_end: f64,
) -> Vec<(f64, f64, f64)> {
    let (mut v, mut x, dt) = (v0_mps, 0.0, 0.01);
    let mut out = Vec::new();
    let mut t = 0.0;
    while t < t_end {
        let cmd = ctrl.step(target(t), 0.0, v, grade(x), dt);
        assert!(cmd.drive_force_n >= 0.0 && cmd.brake_force_n >= 0.0);
        assert!(cmd.drive_force_n == 0.0 || cmd.brake_force_n == 0.0);
        let load = ctrl.road_load_n(v, grade(x));
        let drive = cmd.drive_force_n.min(p.powertrain.drive_force_limit_n(v));
        let a = (drive - cmd.brake_force_n - load) / p.mass_kg;
        v += a * dt;
        x += v * dt;
        t += dt;
        out.push((t, v, target(t)));
    }
    out
}

#[test]
fn speed_controller_tracks_over_grade_changes() {
    let mut ctrl = SpeedController::new(SpeedControlConfig::default(), params()).unwrap();
    // 5 % downhill after 400 m, then 3 % uphill after 1200 m.
    let grade = |x: f64| {
        if x < 400.0 {
            0.0
        } else if x < 1200.0 {
            -0.05
        } else {
            0.03
        }
    };
    let log = simulate(&mut ctrl, |_| 22.0, grade, 120.0);
    let worst = log
        .iter()
        .filter(|s| s.0 > 10.0)
        .map(|s| (s.1 - s.2).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.3, "worst speed error {worst} m/s");
}

#[test]
fn anti_windup_limits_overshoot_after_drive_saturation() {
    let mut ctrl = SpeedController::new(SpeedControlConfig::default(), params()).unwrap();
    // 15 % uphill: 30 kN cannot hold 22 m/s, so drive saturates; then the hill ends.
    let grade = |x: f64| if x < 1000.0 { 0.15 } else { 0.0 };
    let log = simulate(&mut ctrl, |_| 22.0, grade, 200.0);
    assert!(
        log.iter().any(|s| s.1 < 21.0),
        "the climb never saturated the drive"
    );
    let peak = log.iter().map(|s| s.1).fold(0.0, f64::max);
    assert!(peak < 22.5, "overshoot to {peak} m/s after the climb");
}

#[test]
fn no_overshoot_when_the_power_limit_holds_the_truck_back() {
    // Regression: the controller knew only the force cap, so while the engine's power limit held
    // the truck below target its integrator wound up, and the speed overshot by 3-4 km/h after
    // every climb and every braking zone.
    let target = 89.0 / 3.6;
    let tolerance = 1.0 / 3.6;
    // A 4 % climb the engine cannot hold 89 km/h on, then level road.
    let climb = |x: f64| if x < 1500.0 { 0.04 } else { 0.0 };
    // A braking zone's target released: 70 -> 89 km/h on level road, power-limited all the way.
    let release = |_: f64| 0.0;
    for (what, v0, grade) in [
        ("climb", target, &climb as &dyn Fn(f64) -> f64),
        ("release", 70.0 / 3.6, &release),
    ] {
        let p = power_limited_params();
        let mut ctrl = SpeedController::new(SpeedControlConfig::default(), p).unwrap();
        let log = simulate_from(&mut ctrl, &p, v0, |_| target, grade, 300.0);
        let slowest = log.iter().map(|s| s.1).fold(f64::MAX, f64::min);
        assert!(
            slowest < target - 1.0,
            "{what}: the power limit never bound"
        );
        let peak = log.iter().map(|s| s.1).fold(0.0, f64::max);
        assert!(
            peak <= target + tolerance,
            "{what}: overshoot to {:.2} km/h against 89",
            peak * 3.6
        );
        let end = log.last().unwrap().1;
        assert!(
            (end - target).abs() < 0.1,
            "{what}: ends at {:.2} km/h",
            end * 3.6
        );
    }
}
