//! Longitudinal control: target speed along the route ([`SpeedProfile`] → [`SpeedSchedule`]) and
//! a PI speed controller with grade, rolling and drag feed-forward ([`SpeedController`]).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{ControlError, invalid, non_negative, positive};
use crate::road::Road;
use crate::vehicle::params::PowertrainParams;

use crate::units::{G_MPS2, KMH_PER_MPS};

const KMH_TO_MPS: f64 = 1.0 / KMH_PER_MPS;

/// Speed cap from path curvature: v ≤ √(a_y,max/|κ|) over a preview distance ahead, reached
/// with a bounded deceleration so the vehicle slows before hairpins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CurvatureCap {
    /// a_y,max, 1.5 m/s² [ENG]: keeps the I-84 hairpins (R ≈ 255 m) near 70 km/h, inside the paper's 0.5 g envelope.
    pub lat_accel_max_mps2: f64,
    /// The cap at s is the minimum over [s, s + preview_m], 50 m [ENG].
    pub preview_m: f64,
    /// Deceleration allowed to reach a lower cap, 0.5 m/s² [ENG] (engine brake plus light service braking).
    pub decel_max_mps2: f64,
}

impl Default for CurvatureCap {
    fn default() -> Self {
        Self {
            lat_accel_max_mps2: 1.5,
            preview_m: 50.0,
            decel_max_mps2: 0.5,
        }
    }
}

/// Target speed along the route. JSON: `{"type": "constant", "kmh": 75}`,
/// `{"type": "table", "station_m": [...], "kmh": [...]}`, `{"type": "csv", "path": "speed.csv"}`
/// (columns `station_m,speed_kmh`), each with an optional `curvature_cap`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpeedProfile {
    Constant {
        kmh: f64,
        #[serde(default)]
        curvature_cap: Option<CurvatureCap>,
    },
    /// Linear interpolation over station, held constant beyond the ends.
    Table {
        station_m: Vec<f64>,
        kmh: Vec<f64>,
        #[serde(default)]
        curvature_cap: Option<CurvatureCap>,
    },
    /// A table read from CSV; a relative path is resolved against the scenario's directory.
    Csv {
        path: PathBuf,
        #[serde(default)]
        curvature_cap: Option<CurvatureCap>,
    },
}

/// Target speed sampled along the road every [`SpeedSchedule::STEP_M`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedSchedule {
    speed_mps: Vec<f64>,
}

impl SpeedSchedule {
    pub const STEP_M: f64 = 1.0;

    pub fn target_mps(&self, s_m: f64) -> f64 {
        let u = (s_m / Self::STEP_M).max(0.0);
        let i = (u.floor() as usize).min(self.speed_mps.len() - 1);
        let j = (i + 1).min(self.speed_mps.len() - 1);
        let t = (u - i as f64).clamp(0.0, 1.0);
        self.speed_mps[i] + (self.speed_mps[j] - self.speed_mps[i]) * t
    }

    /// Target acceleration v·dv/ds at a station, for the feed-forward.
    pub fn target_accel_mps2(&self, s_m: f64) -> f64 {
        let (a, b) = (self.target_mps(s_m), self.target_mps(s_m + Self::STEP_M));
        (b * b - a * a) / (2.0 * Self::STEP_M)
    }

    pub fn samples_mps(&self) -> &[f64] {
        &self.speed_mps
    }
}

/// Read `station_m,speed_kmh` rows (header required); errors name file and line.
pub fn read_speed_csv(path: &Path) -> Result<(Vec<f64>, Vec<f64>), ControlError> {
    let err = |line: usize, msg: String| {
        ControlError::SpeedProfile(format!("{}:{line}: {msg}", path.display()))
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(0, format!("cannot read: {e}")))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .map(|(_, l)| l.split(',').map(str::trim).collect())
        .unwrap_or_default();
    if header != ["station_m", "speed_kmh"] {
        return Err(err(
            1,
            format!(
                "header must be `station_m,speed_kmh`, got `{}`",
                header.join(",")
            ),
        ));
    }
    let (mut st, mut kmh) = (Vec::new(), Vec::new());
    for (i, l) in lines {
        let cols: Vec<&str> = l.split(',').map(str::trim).collect();
        if cols.len() != 2 {
            return Err(err(
                i + 1,
                format!("expected 2 columns, got {}", cols.len()),
            ));
        }
        let num = |c: usize, name: &str| {
            cols[c].parse::<f64>().map_err(|_| {
                err(
                    i + 1,
                    format!("column {} ({name}): `{}` is not a number", c + 1, cols[c]),
                )
            })
        };
        st.push(num(0, "station_m")?);
        kmh.push(num(1, "speed_kmh")?);
    }
    Ok((st, kmh))
}

fn check_table(station_m: &[f64], kmh: &[f64], what: &str) -> Result<(), ControlError> {
    if station_m.is_empty() || station_m.len() != kmh.len() {
        return Err(ControlError::SpeedProfile(format!(
            "{what}: station_m ({}) and kmh ({}) need the same non-zero length",
            station_m.len(),
            kmh.len()
        )));
    }
    for (i, w) in station_m.windows(2).enumerate() {
        if !(w[1] > w[0]) {
            return Err(ControlError::SpeedProfile(format!(
                "{what}: station_m[{}] = {} does not increase",
                i + 1,
                w[1]
            )));
        }
    }
    if let Some((i, v)) = kmh
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
    {
        return Err(ControlError::SpeedProfile(format!(
            "{what}: kmh[{i}] = {v} must be ≥ 0 and finite"
        )));
    }
    Ok(())
}

fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|&v| v <= x);
    if i == 0 {
        return ys[0];
    }
    if i == xs.len() {
        return ys[xs.len() - 1];
    }
    let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    ys[i - 1] + (ys[i] - ys[i - 1]) * t
}

impl SpeedProfile {
    pub fn validate(&self) -> Result<(), ControlError> {
        let cap = match self {
            Self::Constant { kmh, curvature_cap } => {
                positive("speed.kmh", *kmh)?;
                curvature_cap
            }
            Self::Table {
                station_m,
                kmh,
                curvature_cap,
            } => {
                check_table(station_m, kmh, "speed table")?;
                curvature_cap
            }
            Self::Csv { curvature_cap, .. } => curvature_cap,
        };
        if let Some(c) = cap {
            positive(
                "speed.curvature_cap.lat_accel_max_mps2",
                c.lat_accel_max_mps2,
            )?;
            non_negative("speed.curvature_cap.preview_m", c.preview_m)?;
            positive("speed.curvature_cap.decel_max_mps2", c.decel_max_mps2)?;
        }
        Ok(())
    }

    /// Sample the target speed along `road` (base profile, then the curvature cap with its
    /// preview and deceleration limit). `base_dir` resolves a relative CSV path.
    pub fn schedule(&self, road: &Road, base_dir: &Path) -> Result<SpeedSchedule, ControlError> {
        self.validate()?;
        let n = (road.length_m() / SpeedSchedule::STEP_M).ceil() as usize + 1;
        let station = |i: usize| i as f64 * SpeedSchedule::STEP_M;
        let (mut v, cap): (Vec<f64>, _) = match self {
            Self::Constant { kmh, curvature_cap } => (vec![kmh * KMH_TO_MPS; n], curvature_cap),
            Self::Table {
                station_m,
                kmh,
                curvature_cap,
            } => (
                (0..n)
                    .map(|i| interp(station_m, kmh, station(i)) * KMH_TO_MPS)
                    .collect(),
                curvature_cap,
            ),
            Self::Csv {
                path,
                curvature_cap,
            } => {
                let full = if path.is_absolute() {
                    path.clone()
                } else {
                    base_dir.join(path)
                };
                let (st, kmh) = read_speed_csv(&full)?;
                check_table(&st, &kmh, &full.display().to_string())?;
                (
                    (0..n)
                        .map(|i| interp(&st, &kmh, station(i)) * KMH_TO_MPS)
                        .collect(),
                    curvature_cap,
                )
            }
        };
        if let Some(cap) = cap {
            let limit: Vec<f64> = (0..n)
                .map(|i| {
                    let k = road.eval(station(i)).curvature_1pm.abs();
                    if k > 1e-9 {
                        (cap.lat_accel_max_mps2 / k).sqrt()
                    } else {
                        f64::INFINITY
                    }
                })
                .collect();
            let preview = (cap.preview_m / SpeedSchedule::STEP_M).ceil() as usize;
            for (i, vi) in v.iter_mut().enumerate() {
                let hi = (i + preview).min(n - 1);
                *vi = limit[i..=hi].iter().fold(*vi, |m, &l| m.min(l));
            }
            for i in (0..n - 1).rev() {
                let reachable =
                    (v[i + 1] * v[i + 1] + 2.0 * cap.decel_max_mps2 * SpeedSchedule::STEP_M).sqrt();
                v[i] = v[i].min(reachable);
            }
        }
        Ok(SpeedSchedule { speed_mps: v })
    }
}

/// Longitudinal command at the wheels, both ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LongitudinalCommand {
    pub drive_force_n: f64,
    pub brake_force_n: f64,
}

/// Vehicle data for the feed-forward, filled by the sim from `VehicleParams`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LongitudinalParams {
    /// Total mass of the combination.
    pub mass_kg: f64,
    /// Drag area C_d·A.
    pub drag_area_m2: f64,
    pub air_density_kgpm3: f64,
    /// Rolling resistance coefficient f_r.
    pub rolling_resistance: f64,
    /// Engine power, driveline efficiency and force cap: the controller must know the drive
    /// force the plant can deliver at the current speed, or its integrator winds up while the
    /// power limit holds the truck back and the speed overshoots after every climb or braking
    /// zone (measured: 92.7 km/h against 89 on Cabbage Hill with a force-only limit).
    pub powertrain: PowertrainParams,
    pub max_brake_force_n: f64,
}

impl LongitudinalParams {
    /// Feed-forward data read off a vehicle file: whole-vehicle mass and drag, the steer tyres'
    /// rolling resistance, brakes up to μ·m·g with μ = 0.85 (the paper's asphalt, S-06).
    pub fn for_vehicle(p: &crate::vehicle::VehicleParams) -> Self {
        let t = &p.tractor;
        let mass_kg = p.total_mass_kg();
        Self {
            mass_kg,
            drag_area_m2: t.aero.cda_m2,
            air_density_kgpm3: t.aero.air_density_kgpm3,
            rolling_resistance: t.steer_axle.tyre.rolling_resistance,
            powertrain: t.powertrain,
            max_brake_force_n: 0.85 * mass_kg * G_MPS2,
        }
    }
}

/// PI gains (normalised by mass so one set fits tractor and combination).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedControlConfig {
    /// Proportional gain: m/s² per m/s of speed error, 0.5 1/s [ENG].
    pub kp_per_s: f64,
    /// Integral gain: m/s² per m of integrated error, 0.05 1/s² [ENG].
    pub ki_per_s2: f64,
    /// Grade, rolling-resistance, drag and target-acceleration feed-forward, on [ENG].
    pub feedforward: bool,
}

impl Default for SpeedControlConfig {
    fn default() -> Self {
        Self {
            kp_per_s: 0.5,
            ki_per_s2: 0.05,
            feedforward: true,
        }
    }
}

/// PI speed controller with feed-forward and conditional-integration anti-windup.
#[derive(Debug, Clone)]
pub struct SpeedController {
    cfg: SpeedControlConfig,
    params: LongitudinalParams,
    integral_m: f64,
}

impl SpeedController {
    pub fn new(cfg: SpeedControlConfig, params: LongitudinalParams) -> Result<Self, ControlError> {
        non_negative("speed_control.kp_per_s", cfg.kp_per_s)?;
        non_negative("speed_control.ki_per_s2", cfg.ki_per_s2)?;
        positive("vehicle.mass_kg", params.mass_kg)?;
        non_negative("vehicle.drag_area_m2", params.drag_area_m2)?;
        non_negative("vehicle.air_density_kgpm3", params.air_density_kgpm3)?;
        non_negative("vehicle.rolling_resistance", params.rolling_resistance)?;
        non_negative(
            "vehicle.powertrain.max_drive_force_n",
            params.powertrain.max_drive_force_n,
        )?;
        non_negative(
            "vehicle.powertrain.max_power_w",
            params.powertrain.max_power_w,
        )?;
        non_negative(
            "vehicle.powertrain.efficiency",
            params.powertrain.efficiency,
        )?;
        non_negative("vehicle.max_brake_force_n", params.max_brake_force_n)?;
        if cfg.kp_per_s == 0.0 && cfg.ki_per_s2 == 0.0 {
            return Err(invalid(
                "speed_control.kp_per_s",
                "both gains are zero: no feedback",
            ));
        }
        Ok(Self {
            cfg,
            params,
            integral_m: 0.0,
        })
    }

    /// Resistive force the feed-forward cancels at a speed on a grade (dz/ds).
    pub fn road_load_n(&self, speed_mps: f64, grade: f64) -> f64 {
        let p = &self.params;
        let (sin_g, cos_g) = (
            grade / (1.0 + grade * grade).sqrt(),
            1.0 / (1.0 + grade * grade).sqrt(),
        );
        let rolling = if speed_mps.abs() > 0.1 {
            p.rolling_resistance * p.mass_kg * G_MPS2 * cos_g
        } else {
            0.0
        };
        p.mass_kg * G_MPS2 * sin_g
            + rolling
            + 0.5 * p.air_density_kgpm3 * p.drag_area_m2 * speed_mps * speed_mps.abs()
    }

    pub fn step(
        &mut self,
        target_mps: f64,
        target_accel_mps2: f64,
        speed_mps: f64,
        grade: f64,
        dt_s: f64,
    ) -> LongitudinalCommand {
        let p = &self.params;
        let e = target_mps - speed_mps;
        // What the powertrain delivers at this speed (traction is the plant's business).
        let max_drive_n = p.powertrain.drive_force_limit_n(speed_mps);
        let ff = if self.cfg.feedforward {
            self.road_load_n(speed_mps, grade) + p.mass_kg * target_accel_mps2
        } else {
            0.0
        };
        let force = |i: f64| ff + p.mass_kg * (self.cfg.kp_per_s * e + self.cfg.ki_per_s2 * i);
        let trial = self.integral_m + e * dt_s;
        let f = force(trial);
        // Integrate only while the actuator is not saturated in the direction of the error.
        let saturated = (f > max_drive_n && e > 0.0) || (f < -p.max_brake_force_n && e < 0.0);
        if !saturated {
            self.integral_m = trial;
        }
        let f = force(self.integral_m);
        LongitudinalCommand {
            drive_force_n: f.clamp(0.0, max_drive_n),
            brake_force_n: (-f).clamp(0.0, p.max_brake_force_n),
        }
    }
}
