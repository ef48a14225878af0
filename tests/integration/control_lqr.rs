//! LQR with preview: discretisation, Riccati solution, stability, config errors, closed loop.

use crate::support;

use std::sync::atomic::AtomicBool;

use nalgebra::{DMatrix, DVector, Point2};
use support::kinematic::{Plant, run};
use support::roads;
use truckbench::control::{
    ControllerConfig, LqrConfig, SingleTrackModel, TrailerModel, expm, lqr_gain, preview_gains,
    solve_dare, zoh,
};
use truckbench::sim::{Prepared, Scenario};
use truckbench::vehicle::Point;
use truckbench::vehicle::VehicleParams;

fn model(vehicle: &str) -> SingleTrackModel {
    let path = format!("{}/vehicles/{vehicle}.json", env!("CARGO_MANIFEST_DIR"));
    SingleTrackModel::from_vehicle(&VehicleParams::from_file(path.as_ref()).unwrap()).unwrap()
}

fn config(vehicle: &str) -> LqrConfig {
    serde_json::from_value(serde_json::json!({ "model": model(vehicle) })).unwrap()
}

/// The semitrailer's config with the articulated model and the file's trailer.
fn articulated_config() -> LqrConfig {
    let path = format!(
        "{}/vehicles/tractor_semitrailer.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let p = VehicleParams::from_file(path.as_ref()).unwrap();
    serde_json::from_value(serde_json::json!({
        "model": SingleTrackModel::from_vehicle(&p).unwrap(),
        "articulated": true,
        "trailer": TrailerModel::from_vehicle(&p).unwrap().unwrap(),
    }))
    .unwrap()
}

#[test]
fn zoh_of_a_scalar_lag_matches_the_closed_form() {
    let (a, b, t) = (-3.0, 2.0, 0.01);
    let (ad, bd) = zoh(
        &DMatrix::from_element(1, 1, a),
        &DMatrix::from_element(1, 1, b),
        t,
    );
    let ad_exact = (a * t).exp();
    let bd_exact = b * ((a * t).exp() - 1.0) / a;
    assert!((ad[(0, 0)] - ad_exact).abs() < 1e-15, "{ad}");
    assert!((bd[(0, 0)] - bd_exact).abs() < 1e-15, "{bd}");
}

#[test]
fn zoh_of_a_double_integrator_and_expm_of_a_rotation_match_closed_forms() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let t = 0.01;
    let (ad, bd) = zoh(&a, &b, t);
    let ad_exact = DMatrix::from_row_slice(2, 2, &[1.0, t, 0.0, 1.0]);
    let bd_exact = DMatrix::from_row_slice(2, 1, &[t * t / 2.0, t]);
    assert!((ad - ad_exact).abs().max() < 1e-15);
    assert!((bd - bd_exact).abs().max() < 1e-15);
    // A norm large enough to need scaling and squaring.
    let w = 7.3;
    let e = expm(&DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]));
    let exact = DMatrix::from_row_slice(2, 2, &[w.cos(), w.sin(), -w.sin(), w.cos()]);
    assert!((e - exact).abs().max() < 1e-12);
}

/// Plain value iteration of the Riccati recursion from P = Q, independent of the doubling solver.
fn dare_by_iteration(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: f64) -> DMatrix<f64> {
    let mut p = q.clone();
    for _ in 0..200_000 {
        let k = lqr_gain(a, b, &p, r);
        let bt_p_a = b.transpose() * &p * a;
        let next = q + a.transpose() * &p * a - bt_p_a.transpose() * k.transpose();
        let change = (&next - &p).abs().max();
        p = next;
        if change <= 1e-12 * p.abs().max() {
            break;
        }
    }
    p
}

#[test]
fn gains_at_two_speeds_match_value_iteration_of_the_riccati_equation() {
    for (cfg, v) in [config("tractor_semitrailer"), articulated_config()]
        .into_iter()
        .flat_map(|c| [(c, 15.0), (c, 25.0)])
    {
        let d = cfg.design(v).unwrap();
        let p_iter = dare_by_iteration(&d.a, &d.b, &d.q, d.r);
        let k_iter = lqr_gain(&d.a, &d.b, &p_iter, d.r);
        let rel = (&d.k - &k_iter).abs().max() / k_iter.abs().max();
        println!(
            "v = {v} m/s: K = {:.5}, max relative gain difference {rel:.2e}",
            d.k.transpose()
        );
        assert!(
            rel < 1e-6,
            "v = {v}: doubling {} vs iteration {}",
            d.k,
            k_iter
        );
        // The solution satisfies the Riccati equation itself.
        let residual = solve_dare(&d.a, &d.b, &d.q, d.r).unwrap() - &d.p;
        assert!(residual.abs().max() <= 1e-9 * d.p.abs().max());
    }
}

#[test]
fn closed_loop_poles_at_80_kmh_are_inside_the_unit_circle() {
    for (vehicle, cfg) in [
        ("tractor_4x2", config("tractor_4x2")),
        ("tractor_semitrailer", config("tractor_semitrailer")),
        ("tractor_semitrailer, articulated", articulated_config()),
    ] {
        let d = cfg.design(80.0 / 3.6).unwrap();
        // The error states and δ (two more with the articulation), then the 50 ms delay chain.
        let nx = if cfg.articulated { 7 } else { 5 };
        assert_eq!(d.a.nrows(), nx + 5, "{vehicle}");
        let acl = &d.a - &d.b * d.k.transpose();
        let radius = acl
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        println!("{vehicle}: largest closed-loop pole radius {radius:.6}");
        assert!(radius < 1.0, "{vehicle}: pole radius {radius}");
    }
}

#[test]
fn bad_lqr_fields_are_errors_naming_the_field() {
    let base = serde_json::json!({ "type": "lqr", "model": model("tractor_4x2") });
    for (path, value, field) in [
        (
            &["model", "mass_kg"][..],
            serde_json::json!(-1.0),
            "model.mass_kg",
        ),
        (
            &["model", "steer_lag_s"][..],
            serde_json::json!(0.0),
            "model.steer_lag_s",
        ),
        (
            &["model", "cg_behind_steer_axle_m"][..],
            serde_json::json!(9.0),
            "model.cg_behind_steer_axle_m",
        ),
        (
            &["weights", "steer_rate_s2_per_rad2"][..],
            serde_json::json!(0.0),
            "weights.steer_rate_s2_per_rad2",
        ),
        (
            &["weights", "lateral_per_m2"][..],
            serde_json::json!(-2.0),
            "weights.lateral_per_m2",
        ),
        (
            &["schedule", "max_speed_mps"][..],
            serde_json::json!(1.0),
            "schedule.max_speed_mps",
        ),
        (
            &["preview", "window_s"][..],
            serde_json::json!(-0.1),
            "preview.window_s",
        ),
        (
            &["preview", "horizon_s"][..],
            serde_json::json!(-1.0),
            "preview.horizon_s",
        ),
        (
            &["preview", "horizon_s"][..],
            serde_json::json!(60.0),
            "preview.horizon_s",
        ),
    ] {
        let mut v = base.clone();
        let mut node = &mut v;
        for key in &path[..path.len() - 1] {
            if node.get(*key).is_none() {
                node[*key] = serde_json::json!({});
            }
            node = &mut node[*key];
        }
        node[path[path.len() - 1]] = value;
        let err = ControllerConfig::from_json(&v.to_string())
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{field}: {err}");
    }
    let mut no_trailer = base.clone();
    no_trailer["articulated"] = serde_json::json!(true);
    let err = ControllerConfig::from_json(&no_trailer.to_string())
        .unwrap_err()
        .to_string();
    assert!(err.contains("trailer"), "{err}");
    let missing = ControllerConfig::from_json(r#"{"type": "lqr"}"#)
        .unwrap_err()
        .to_string();
    assert!(missing.contains("model"), "{missing}");
    let mut unknown = base.clone();
    unknown["weights"] = serde_json::json!({"lateral": 1.0});
    let err = ControllerConfig::from_json(&unknown.to_string())
        .unwrap_err()
        .to_string();
    assert!(err.contains("lateral"), "{err}");
}

#[test]
fn a_model_of_another_wheelbase_is_refused_at_build() {
    let mut cfg = config("tractor_4x2");
    cfg.model.wheelbase_m += 1.0;
    cfg.model.cg_behind_steer_axle_m = 1.0;
    let plant = Plant::tractor(Point2::new(20.0, 0.0), 0.0, 25.0, 0.05);
    let err = ControllerConfig::Lqr(cfg)
        .build(&plant.geometry(), None)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("model.wheelbase_m"), "{err}");
}

/// On a straight road (on curves the kinematic plant has no tyre slip, so the dynamic model's
/// steady-state heading error does not apply to it: the rapier test below covers curves).
#[test]
fn lqr_settles_from_a_half_metre_offset_on_the_kinematic_plant() {
    let cfg = ControllerConfig::Lqr(config("tractor_4x2"));
    let road = roads::straight(1500.0);
    let mut plant = Plant::tractor(Point2::new(20.0, 0.0), 0.0, 25.0, 0.05);
    plant.rear.y += 0.5;
    let mut c = cfg.build(&plant.geometry(), None).unwrap();
    let log = run(c.as_mut(), cfg.tracking_point(), &mut plant, &road, 20.0);
    let after = |t: f64| {
        log.iter()
            .filter(|s| s.time_s > t)
            .map(|s| s.lateral_m.abs())
            .fold(0.0, f64::max)
    };
    let overshoot = log.iter().map(|s| -s.lateral_m).fold(0.0, f64::max);
    println!(
        "LQR from 0.5 m: max |e| after 6 s {:.4} m, overshoot {overshoot:.4} m",
        after(6.0)
    );
    assert!(after(6.0) < 0.02, "{} m", after(6.0));
    assert!(overshoot < 0.1, "overshoot {overshoot} m");
}

/// The tractor alone: the LQR does not model the trailer, whose inward offtracking on this
/// tight curve at 60 km/h takes the semitrailer's rear corner to the lane line (the paper roads,
/// with their wider curves, are held with both vehicles: README, "Baselines").
#[test]
fn lqr_holds_the_lane_on_the_rapier_plant() {
    let out = crate::common::half_circle_run(
        "tractor_4x2",
        serde_json::json!({ "type": "lqr", "model": model("tractor_4x2") }),
        0.0,
        false,
    );
    let worst = out
        .trace
        .samples
        .iter()
        .map(|s| s.cte_m.at(Point::SteerAxle).unwrap().abs())
        .fold(0.0, f64::max);
    println!("LQR, tractor, R 200 m at 60 km/h: max |steer-axle CTE| {worst:.3} m");
    assert!(out.failures.is_empty(), "{:?}", out.failures);
    assert!(worst < 0.3, "{worst} m");
}

#[test]
fn shipped_lqr_models_are_the_vehicle_files_models() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/suites/controllers.json");
    let suite: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut seen = 0;
    for scn in suite["scenarios"].as_array().unwrap() {
        let vehicle = scn["vehicle"].as_str().unwrap();
        let name = vehicle
            .trim_start_matches("vehicles/")
            .trim_end_matches(".json");
        for c in scn["sweep"]["values"].as_array().into_iter().flatten() {
            // Entries without a model get the vehicle file's at suite load.
            if c["type"] == "lqr" && !c["model"].is_null() {
                let shipped: SingleTrackModel = serde_json::from_value(c["model"].clone()).unwrap();
                assert_eq!(shipped, model(name), "{}: {vehicle}", scn["name"]);
                seen += 1;
            }
        }
    }
    assert_eq!(seen, 4, "one LQR run per paper road and vehicle");
}

/// The optimal preview against a batch solution that uses no Riccati recursion for the
/// trajectory: the command sequence U over 4 s minimising Σ zᵀQz + R·Δu² + z_Tᵀ·P·z_T on the
/// linear model, from the steady state (z̃ = 0), with the known disturbance −X·(κ_{k+1} − κ_k)
/// of a curvature ramp 0.5–1.5 s ahead. Its first move is the preview law's.
#[test]
fn optimal_preview_gains_give_the_batch_lq_optimum_for_a_curvature_ramp_ahead() {
    for cfg in [config("tractor_4x2"), articulated_config()] {
        preview_first_move_is_the_batch_optimum(&cfg);
    }
}

fn preview_first_move_is_the_batch_optimum(cfg: &LqrConfig) {
    let v = 80.0 / 3.6;
    let d = cfg.design(v).unwrap();
    let x_ss = cfg.steady_state_per_curvature(v).unwrap();
    let g = preview_gains(&d, &x_ss, cfg.preview_steps());
    assert_eq!(g.len(), 250);
    let kappa = |j: usize| 0.005 * ((j as f64 - 50.0) / 100.0).clamp(0.0, 1.0);
    let law: f64 = g
        .iter()
        .enumerate()
        .map(|(j, gj)| gj * (kappa(j + 1) - kappa(j)))
        .sum();

    let (n, t) = (d.a.nrows(), 400);
    // z_k = S_u·U + z_w,k, stacked for k = 1 … T.
    let mut s_u = DMatrix::<f64>::zeros(n * t, t);
    let mut z_w = DVector::<f64>::zeros(n * t);
    let (mut blk, mut zw) = (DMatrix::<f64>::zeros(n, t), DVector::<f64>::zeros(n));
    for k in 0..t {
        blk = &d.a * &blk;
        blk.column_mut(k).axpy(1.0, &d.b.column(0), 1.0);
        zw = &d.a * &zw - &x_ss * (kappa(k + 1) - kappa(k));
        s_u.view_mut((n * k, 0), (n, t)).copy_from(&blk);
        z_w.rows_mut(n * k, n).copy_from(&zw);
    }
    let mut q_bar = DMatrix::<f64>::zeros(n * t, n * t);
    for k in 0..t {
        let w = if k + 1 == t { &d.p } else { &d.q };
        q_bar.view_mut((n * k, n * k), (n, n)).copy_from(w);
    }
    let qs = &q_bar * &s_u;
    let h = s_u.transpose() * &qs + DMatrix::<f64>::identity(t, t) * d.r;
    let f = qs.transpose() * &z_w;
    let u = h.lu().solve(&(-f)).unwrap();
    println!("first move: preview law {law:.6e}, batch {:.6e}", u[0]);
    assert!(
        law.abs() > 1e-5,
        "the ramp asks nothing of the first move: {law}"
    );
    assert!(
        (u[0] - law).abs() < 1e-6 * law.abs().max(1e-9) + 1e-12,
        "{} against {law}",
        u[0]
    );
}

/// Without the optimal preview the LQR steers only from the curvature 0.15 s ahead and leaves
/// the tractor's FHWA lane change at 80 km/h by 0.45 m (the linear model's steady state, no
/// table); with it, it starts the change early and keeps 0.04 m inside.
#[test]
fn lqr_with_optimal_preview_holds_the_tractors_fhwa_lane_change_at_80_kmh() {
    let margin = |horizon_s: f64| {
        let scenario: Scenario = serde_json::from_value(serde_json::json!({
            "name": "fhwa_lqr",
            "road": "fhwa_lane_change",
            "vehicle": "vehicles/tractor_4x2.json",
            "controller": {
                "type": "lqr",
                "model": model("tractor_4x2"),
                "preview": { "horizon_s": horizon_s }
            },
            "speed": { "type": "constant", "kmh": 80 },
            "seed": 1
        }))
        .unwrap();
        let out = truckbench::sim::run(&Prepared::new(&scenario).unwrap(), &AtomicBool::new(false))
            .unwrap();
        let lane = out.metrics.unwrap().lane;
        let u = &lane.units["tractor"];
        (u.min_margin_m, u.max_beyond_edge_m)
    };
    let (with, without) = (margin(2.5), margin(0.0));
    println!("margin / beyond the line: with the preview {with:?}, without {without:?}");
    assert!(without.1 > 0.05, "without the preview: {without:?}");
    assert_eq!(with.1, 0.0, "with the preview: {with:?}");
    assert!(with.0 > 0.02, "with the preview: {with:?}");
}

/// The single-track model does not know the trailer: with its own steady state the LQR takes the
/// semitrailer's trailer 0.07 m over the line on the figure-eight at 40 km/h (0.11 m at the
/// weights before the articulated model); the articulated model keeps it 0.19 m inside.
#[test]
fn articulated_lqr_keeps_the_semitrailers_trailer_in_lane_on_the_figure_eight() {
    let margin = |cfg: LqrConfig| {
        let mut controller = serde_json::to_value(cfg).unwrap();
        controller["type"] = serde_json::json!("lqr");
        let scenario: Scenario = serde_json::from_value(serde_json::json!({
            "name": "figure_eight_lqr",
            "road": "figure_eight",
            "start_station_m": 165.0,
            "vehicle": "vehicles/tractor_semitrailer.json",
            "controller": controller,
            "speed": { "type": "constant", "kmh": 40 },
            "seed": 1
        }))
        .unwrap();
        let out = truckbench::sim::run(&Prepared::new(&scenario).unwrap(), &AtomicBool::new(false))
            .unwrap();
        let lane = out.metrics.unwrap().lane;
        let u = &lane.units["trailer"];
        (u.min_margin_m, u.max_beyond_edge_m)
    };
    let (with, without) = (
        margin(articulated_config()),
        margin(config("tractor_semitrailer")),
    );
    println!("trailer margin / beyond the line: articulated {with:?}, single-track {without:?}");
    assert!(without.1 > 0.05, "single-track: {without:?}");
    assert_eq!(with.1, 0.0, "articulated: {with:?}");
    assert!(with.0 > 0.1, "articulated: {with:?}");
}
