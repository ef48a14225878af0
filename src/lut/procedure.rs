//! The steady-state run procedure and the build grid (docs/design/controller.md §7.3), with their
//! defaults.

use serde::{Deserialize, Serialize};

use super::LutError;

use crate::units::G_MPS2;

/// How each constant-speed, constant-steer cell is run and judged. Stored in the table so a cell
/// can be rebuilt exactly; every default is from docs/design/controller.md §7.3 unless said
/// otherwise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Procedure {
    /// Straight running at the cell speed before the ramp (suspension settles, speed control
    /// locks on; the plant starts at speed); 2 s [ENG].
    pub settle_s: f64,
    /// Steer ramp from 0 to the cell's angle; 1 s (docs/design/controller.md §7.3 item 2).
    pub ramp_s: f64,
    /// Minimum hold after the ramp before steady state may be declared; 15 s
    /// (docs/design/controller.md §7.3).
    pub min_hold_s: f64,
    /// Window over which the yaw-rate change is measured; 2 s (docs/design/controller.md §7.3).
    pub steady_window_s: f64,
    /// Yaw-rate change allowed over the window (tractor and trailer); 0.1 °/s
    /// (docs/design/controller.md §7.3).
    pub steady_yaw_rate_change_radps: f64,
    /// Give up waiting for steady state this long after the ramp, flag the cell unconverged and
    /// log anyway; 60 s [ENG: 4× the minimum hold].
    pub timeout_s: f64,
    /// Log until the tractor has turned this far; 60° (docs/design/controller.md §7.3).
    pub log_arc_rad: f64,
    /// ... or for this long, whichever comes first: large radii would need minutes for 60°.
    /// 20 s [ENG: ≥ 55 m of path at 10 km/h; noise-free plant data fit a short arc well, and the
    /// r/|v_P| cross-check guards the result].
    pub log_max_s: f64,
    /// Path sampling interval; 0.01 s (≥ 10 Hz, docs/design/controller.md §7.3; the controller
    /// rate).
    pub sample_dt_s: f64,
    /// Reject a point's fit above this RMS radial residual; 0.02 m (docs/design/controller.md §7.3
    /// item 3).
    pub max_rms_residual_m: f64,
    /// Flag a point whose fit and r/|v_P| differ by more than this fraction; 0.01
    /// (docs/design/controller.md §7.3 item 3).
    pub max_crosscheck_rel: f64,
    /// Steady lateral acceleration envelope; 0.5 g (docs/design/controller.md §7.3, the paper's
    /// observed envelope).
    pub friction_limit_mps2: f64,
}

impl Default for Procedure {
    fn default() -> Self {
        Self {
            settle_s: 2.0,
            ramp_s: 1.0,
            min_hold_s: 15.0,
            steady_window_s: 2.0,
            steady_yaw_rate_change_radps: 0.1_f64.to_radians(),
            timeout_s: 60.0,
            log_arc_rad: 60_f64.to_radians(),
            log_max_s: 20.0,
            sample_dt_s: 0.01,
            max_rms_residual_m: 0.02,
            max_crosscheck_rel: 0.01,
            friction_limit_mps2: 0.5 * G_MPS2,
        }
    }
}

/// Default speeds: 10–100 km/h every 10, plus the paper's 75 and 89 km/h
/// (docs/design/controller.md §7.3).
pub const DEFAULT_SPEEDS_KMH: [f64; 12] = [
    10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 75.0, 80.0, 89.0, 90.0, 100.0,
];

/// Default road-wheel steer (positive side), denser near zero: the docs/design/controller.md §7.3
/// list 0.1–8° with 2.5° and 5° added (high-speed rows reach 0.5 g between 2° and 4°, so the
/// last trusted cell lands nearer the envelope) and extended to 12, 16, 20° for low speeds, where
/// 0.5 g is beyond 8°. 20° keeps the semitrailer's kinematic steady state well inside jack-knife
/// (R_hitch ≈ 9.6 m > L2 = 7 m).
pub const DEFAULT_STEER_DEG: [f64; 16] = [
    0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0, 16.0, 20.0,
];

/// The grid to run: speeds ascending; per speed, steers ascending until the first cell whose
/// measured steady lateral acceleration is beyond the friction envelope (run, flagged and never
/// inverted, so the table brackets the limit).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub speeds_mps: Vec<f64>,
    pub steer_rad: Vec<f64>,
}

impl Grid {
    /// Validate user grids (km/h and degrees, as typed on the command line): finite, positive,
    /// no repeats, steer within the vehicle's limit. The order given does not matter.
    pub fn new(
        speeds_kmh: &[f64],
        steer_deg: &[f64],
        max_steer_rad: f64,
    ) -> Result<Self, LutError> {
        let speeds_mps = checked_sorted("--speeds", speeds_kmh, "km/h", f64::INFINITY)?
            .into_iter()
            .map(|k| k / 3.6)
            .collect();
        let steer_rad = checked_sorted("--steer", steer_deg, "deg", max_steer_rad.to_degrees())?
            .into_iter()
            .map(f64::to_radians)
            .collect();
        Ok(Self {
            speeds_mps,
            steer_rad,
        })
    }
}

fn checked_sorted(flag: &str, values: &[f64], unit: &str, max: f64) -> Result<Vec<f64>, LutError> {
    let bad = |message: String| LutError::Grid {
        flag: flag.to_string(),
        message,
    };
    if values.is_empty() {
        return Err(bad("no values".into()));
    }
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() || v <= 0.0 {
            return Err(bad(format!(
                "value {} ({v} {unit}) must be positive and finite{}",
                i + 1,
                if flag == "--steer" {
                    "; give one side, the other follows by odd symmetry"
                } else {
                    ""
                }
            )));
        }
        if v > max {
            return Err(bad(format!(
                "value {} ({v} {unit}) exceeds the vehicle's steer limit {max:.3} {unit}",
                i + 1
            )));
        }
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(bad(format!("value {} {unit} is repeated", w[0])));
    }
    Ok(sorted)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_and_negative_speeds_are_rejected_naming_the_flag() {
        let e = Grid::new(&[10.0, 20.0, 10.0], &[1.0], 0.55).unwrap_err();
        assert!(
            e.to_string().contains("--speeds") && e.to_string().contains("repeated"),
            "{e}"
        );
        let e = Grid::new(&[10.0, -20.0], &[1.0], 0.55).unwrap_err();
        assert!(e.to_string().contains("value 2"), "{e}");
        let e = Grid::new(&[10.0], &[40.0], 0.55).unwrap_err();
        assert!(e.to_string().contains("steer limit"), "{e}");
    }
}
