//! Recovery from real start errors and steady cornering without chatter, on the rapier plant
//! with the paper's controller (clothoid, vehicle LUT), over the full grid: both vehicles ×
//! 60/80/89 km/h × 0.5/1/2 m + 0.05 rad.

use std::sync::atomic::AtomicBool;

use truckbench::sim::{Prepared, RunOutput, Scenario, run};

/// The paper's controller: clothoid with all enhancements, steering through the vehicle's LUT.
fn paper_controller() -> serde_json::Value {
    serde_json::json!({ "type": "clothoid", "curvature_map": { "type": "lut" } })
}

fn drive(
    vehicle: &str,
    road: &str,
    kmh: f64,
    offset_m: f64,
    duration_s: f64,
    controller: serde_json::Value,
) -> RunOutput {
    let scenario: Scenario = serde_json::from_value(serde_json::json!({
        "name": format!("{vehicle}_{road}_{kmh}_{offset_m}"),
        "road": road,
        "vehicle": format!("vehicles/{vehicle}.json"),
        "lut": format!("vehicles/{vehicle}.lut.json"),
        "controller": controller,
        "speed": { "type": "constant", "kmh": kmh },
        "initial_offset_m": offset_m,
        "initial_heading_offset_rad": if offset_m > 0.0 { 0.05 } else { 0.0 },
        "duration_s": duration_s
    }))
    .unwrap();
    run(&Prepared::new(&scenario).unwrap(), &AtomicBool::new(false)).unwrap()
}

struct Recovery {
    overshoot_m: f64,
    settle_s: f64,
    diverged: bool,
}

/// From `offset_m` left of a straight, heading 0.05 rad further left: the overshoot to the
/// right and the time after which |CTE| at the tracking point stays < 0.05 m.
fn recover(vehicle: &str, kmh: f64, offset_m: f64, controller: serde_json::Value) -> Recovery {
    let out = drive(vehicle, "straight", kmh, offset_m, 16.0, controller);
    let s = &out.trace.samples;
    let r = Recovery {
        overshoot_m: s.iter().map(|x| -x.cte_tracking_m).fold(0.0, f64::max),
        settle_s: s
            .iter()
            .rposition(|x| x.cte_tracking_m.abs() >= 0.05)
            .map_or(0.0, |i| s[i].time_s),
        diverged: out.failures.iter().any(|f| f.contains("diverged"))
            || s.last().is_none_or(|x| x.time_s < 15.9),
    };
    println!(
        "{vehicle} {kmh} km/h, {offset_m} m + 0.05 rad: overshoot {:.3} m ({:.0} %), |CTE| < 0.05 m after {:.2} s",
        r.overshoot_m,
        100.0 * r.overshoot_m / offset_m,
        r.settle_s
    );
    r
}

/// The correction lookahead sizes the plan so the correction fits the lateral-acceleration
/// budget; the paper's rate control (with its lead filter) tightens it instead, and the clipped
/// command overshoots.
#[test]
fn correction_lookahead_keeps_a_two_metre_recovery_at_89_kmh_within_a_tenth_of_the_offset() {
    let mut paper_law = paper_controller();
    paper_law["correction_lookahead_factor"] = 0.0.into();
    paper_law["lead"] = serde_json::json!({ "enabled": true });
    let paper = recover("tractor_4x2", 89.0, 2.0, paper_law);
    let sized = recover("tractor_4x2", 89.0, 2.0, paper_controller());
    assert!(!sized.diverged);
    assert!(
        paper.overshoot_m > 1.0,
        "paper law: {} m",
        paper.overshoot_m
    );
    assert!(sized.overshoot_m < 0.2, "sized: {} m", sized.overshoot_m);
    assert!(
        sized.settle_s < paper.settle_s - 3.0,
        "{} s against {} s",
        sized.settle_s,
        paper.settle_s
    );
}

/// The bound over both vehicles × 60 / 80 / 89 km/h × 0.5 / 1 / 2 m + 0.05 rad (about
/// 5 s of release runs): no divergence, overshoot at most a fifth of the start offset, |CTE| at
/// the tracking point < 0.05 m within 8 s. The margins are thin: the semitrailer from 0.5 m at
/// 89 km/h overshoots 19.8 % and settles after 7.6 s. Most of those 0.5 m are the heading
/// error: 0.05 rad at 24.7 m/s carries the truck out to about 1.4 m before it turns back.
#[test]
fn every_start_error_settles_within_8_s_and_overshoots_at_most_a_fifth_of_the_offset() {
    for vehicle in ["tractor_semitrailer", "tractor_4x2"] {
        for kmh in [60.0, 80.0, 89.0] {
            for offset_m in [0.5, 1.0, 2.0] {
                let r = recover(vehicle, kmh, offset_m, paper_controller());
                let what = format!("{vehicle} {kmh} km/h {offset_m} m");
                assert!(!r.diverged, "{what} diverged");
                assert!(
                    r.overshoot_m <= 0.2 * offset_m,
                    "{what}: overshoot {} m",
                    r.overshoot_m
                );
                assert!(r.settle_s < 8.0, "{what}: settled after {} s", r.settle_s);
            }
        }
    }
}

/// Without the curvature trim the long correction lookahead damps a recovery's heading error
/// less: the half-metre start at 89 km/h overshoots a third of its offset (34 %, 9.7 s to
/// settle; with the trim 20 %, 7.6 s).
#[test]
fn curvature_trim_cuts_the_overshoot_and_settling_of_a_half_metre_start_at_89_kmh() {
    let mut untrimmed = paper_controller();
    untrimmed["curvature_trim_filter_s"] = 0.0.into();
    let off = recover("tractor_semitrailer", 89.0, 0.5, untrimmed);
    let on = recover("tractor_semitrailer", 89.0, 0.5, paper_controller());
    assert!(off.overshoot_m > 0.15, "trim off: {} m", off.overshoot_m);
    assert!(
        on.overshoot_m < 0.75 * off.overshoot_m,
        "{} m against {} m",
        on.overshoot_m,
        off.overshoot_m
    );
    assert!(
        on.settle_s < off.settle_s - 1.0,
        "{} s against {} s",
        on.settle_s,
        off.settle_s
    );
}

#[test]
fn circle_400m_at_80_kmh_holds_without_steer_rate_chatter() {
    for vehicle in ["tractor_semitrailer", "tractor_4x2"] {
        let out = drive(vehicle, "circle_r400", 80.0, 0.0, 40.0, paper_controller());
        let s = &out.trace.samples;
        assert!(out.failures.is_empty(), "{:?}", out.failures);
        // Entry transient: the 100 m run-in and the curve entry, about 8 s at 80 km/h. The
        // entry is a curvature step, which the steady-sideslip feed-forward meets with a
        // steering transient that may touch the rate limit (0.03 s for the semitrailer, 0.68 s
        // with the lead filter on); chatter is what stays once the truck is on the circle.
        let settled = |t: f64| t > 12.0;
        let rates: Vec<f64> = s
            .windows(2)
            .filter(|w| settled(w[1].time_s))
            .map(|w| (w[1].steer_cmd_rad - w[0].steer_cmd_rad) / (w[1].time_s - w[0].time_s))
            .collect();
        let rms = (rates.iter().map(|r| r * r).sum::<f64>() / rates.len() as f64).sqrt();
        let saturated_s = s
            .iter()
            .filter(|x| settled(x.time_s) && x.controller.rate_saturated)
            .count() as f64
            * 0.01;
        println!("{vehicle}: steer-rate RMS {rms:.4} rad/s, rate limit active {saturated_s:.2} s");
        assert!(rms < 0.01, "{vehicle}: steer-rate RMS {rms} rad/s");
        assert_eq!(
            saturated_s, 0.0,
            "{vehicle}: rate limit active {saturated_s} s"
        );
    }
}
