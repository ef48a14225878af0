//! LQR with curvature feed-forward and preview: the model-based baseline a controls engineer
//! compares against first (Apollo's `lat_controller` has the same structure).
//!
//! Model: the dynamic single-track model in error coordinates of Rajamani, *Vehicle Dynamics and
//! Control* (2nd ed., 2012), section 2.5: states e_y (lateral offset of the CG, + left of the
//! path), ė_y, e_ψ = ψ − ψ_path and ė_ψ, built from the tractor's mass, yaw inertia, axle
//! positions and axle cornering stiffnesses at the static loads. Augmented with the steering
//! actuator's first-order lag (δ̇ = (u − δ)/τ) and its transport delay as a chain of past commands,
//! discretised by an exact zero-order hold at the 10 ms control period. The input is the command
//! change per step, so the cost weighs steer rate. Gains come from the discrete algebraic Riccati
//! equation, solved at start-up over a speed grid and interpolated linearly.
//!
//! Feed-forward (Rajamani sections 3.3–3.4): the steady-state steer δ_ss = (L + K·v²)·κ with the vehicle's
//! understeer gradient K, and the steady-state heading error e_ψ,ss = (−l_r + l_f·m·v²/(C_r·L))·κ
//! that the feedback must not fight.
//!
//! Preview (`preview.horizon_s`, default 2.5 s): the optimal preview control of the discrete LQ
//! problem with a known disturbance (Tomizuka, "Optimal continuous finite preview problem",
//! IEEE TAC 20(3), 1975, in its discrete form). In deviation coordinates about the steady state
//! of the curvature under the vehicle, z̃ = z − X·κ, a curvature change from κ_j to κ_{j+1} is
//! the known disturbance −X·(κ_{j+1} − κ_j), and the optimal command change adds
//! Σ_j g_j·(κ_{j+1} − κ_j) over the previewed steps, g_j = (R + BᵀPB)⁻¹·Bᵀ·(A_clᵀ)^j·P·X with
//! A_cl = A − B·K: the feedback gain K is the LQR's, unchanged. The MPC without active
//! constraints solves the same problem on its coarser prediction grid. With `horizon_s` 0, δ_ss
//! is taken instead from the path curvature averaged over a window centred `preview.time_s`
//! ahead (default: the actuator's lag plus delay).
//!
//! The trailer of a tractor-semitrailer is not modelled unless `articulated` is set (as for the
//! MPC): the tractor model with the cornering stiffnesses at the coupled static loads is used,
//! and the understeer gradient is the coupled vehicle's. With `articulated` the model is the
//! linear tractor-semitrailer model of [`super::articulated`], with the articulation Γ and its
//! rate (by difference over one control period) in the state and its stage weights
//! (`trailer_weights`); the steady state then has an articulation channel.
//!
//! The steady state is taken about as the MPC's (see [`super::steady`]): per channel (heading
//! error, steer, articulation) with the road's bank, from the linear model or, with
//! `steady_state: lut`, from the vehicle's measured table. The optimal preview then weighs each
//! channel's change ahead, Σ_c Σ_j g_{c,j}·(v_{c,j+1} − v_{c,j}) with the channel's basis vector
//! b_c in place of X; with the model's steady state and a flat road that is the sum above.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use std::sync::Arc;

use super::articulated::TrailerModel;
use super::baselines::Core;
use super::steady::{
    self, DesignModel, MAX_CHANNELS, SteadyScratch, SteadyStateSource, SteadyStates,
    TrailerWeights, is_false,
};
use super::{
    CONTROL_PERIOD_S, ControlError, ControlGeometry, ControllerInternals, CurvatureToSteer,
    LateralController, Observation, SteerLimits, invalid, non_negative, positive,
};
use crate::road::Projection;
use crate::vehicle::Point;
use crate::vehicle::{VehicleError, VehicleParams};

/// Linear single-track data of the tractor; `SingleTrackModel::from_vehicle` reads it off a
/// vehicle file (suite files carry the numbers it gives; a test pins them to the files).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SingleTrackModel {
    /// Tractor mass m, kg (the trailer is unmodelled).
    pub mass_kg: f64,
    /// Tractor yaw inertia I_z, kg·m².
    pub yaw_inertia_kgm2: f64,
    /// CG behind the steer axle, l_f, m.
    pub cg_behind_steer_axle_m: f64,
    /// Steer axle to drive axle, L = l_f + l_r, m.
    pub wheelbase_m: f64,
    /// Steer-axle cornering stiffness C_f at its static load (whole axle), N/rad.
    pub steer_cornering_n_per_rad: f64,
    /// Drive-axle cornering stiffness C_r at its static load (whole axle), N/rad.
    pub drive_cornering_n_per_rad: f64,
    /// Understeer gradient of the whole vehicle, K = (W_f/C_f − W_r/C_r)/g, rad/(m/s²).
    pub understeer_rad_per_mps2: f64,
    /// Steering actuator first-order lag τ, s.
    pub steer_lag_s: f64,
    /// Steering actuator transport delay, s; modelled as whole control periods (rounded).
    pub steer_delay_s: f64,
}

impl SingleTrackModel {
    /// The model of a vehicle file: tractor mass and I_zz, a1, L1, the tyre model's cornering
    /// stiffnesses at the coupled static loads, and the steering actuator's lag and delay.
    pub fn from_vehicle(p: &VehicleParams) -> Result<Self, VehicleError> {
        let lc = p.linear_constants()?;
        let t = &p.tractor;
        Ok(Self {
            mass_kg: t.mass_kg,
            yaw_inertia_kgm2: t.inertia_kgm2.zz,
            cg_behind_steer_axle_m: t.cg_x_m,
            wheelbase_m: t.wheelbase_m,
            steer_cornering_n_per_rad: lc.steer_cornering_n_per_rad,
            drive_cornering_n_per_rad: lc.drive_cornering_n_per_rad,
            understeer_rad_per_mps2: lc.understeer_rad_per_mps2,
            steer_lag_s: t.steering.lag_s,
            steer_delay_s: t.steering.delay_s,
        })
    }

    pub(super) fn validate(&self) -> Result<(), ControlError> {
        positive("model.mass_kg", self.mass_kg)?;
        positive("model.yaw_inertia_kgm2", self.yaw_inertia_kgm2)?;
        positive("model.wheelbase_m", self.wheelbase_m)?;
        positive("model.cg_behind_steer_axle_m", self.cg_behind_steer_axle_m)?;
        if self.cg_behind_steer_axle_m >= self.wheelbase_m {
            return Err(invalid(
                "model.cg_behind_steer_axle_m",
                format!(
                    "{} m is not between the axles (wheelbase {} m)",
                    self.cg_behind_steer_axle_m, self.wheelbase_m
                ),
            ));
        }
        positive(
            "model.steer_cornering_n_per_rad",
            self.steer_cornering_n_per_rad,
        )?;
        positive(
            "model.drive_cornering_n_per_rad",
            self.drive_cornering_n_per_rad,
        )?;
        if !self.understeer_rad_per_mps2.is_finite() {
            return Err(invalid("model.understeer_rad_per_mps2", "must be finite"));
        }
        positive("model.steer_lag_s", self.steer_lag_s)?;
        non_negative("model.steer_delay_s", self.steer_delay_s)?;
        if self.delay_steps() > MAX_DELAY_STEPS {
            return Err(invalid(
                "model.steer_delay_s",
                format!(
                    "{} s is more than {MAX_DELAY_STEPS} control periods",
                    self.steer_delay_s
                ),
            ));
        }
        Ok(())
    }

    pub(super) fn delay_steps(&self) -> usize {
        (self.steer_delay_s / CONTROL_PERIOD_S).round() as usize
    }

    /// Continuous-time (A, B) of [e_y, ė_y, e_ψ, ė_ψ, δ] with the steer command as input:
    /// Rajamani section 2.5 with axle stiffnesses (his 2C_f, 2C_r), plus the actuator lag.
    pub fn continuous(&self, speed_mps: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let (m, iz, v) = (self.mass_kg, self.yaw_inertia_kgm2, speed_mps);
        let (cf, cr) = (
            self.steer_cornering_n_per_rad,
            self.drive_cornering_n_per_rad,
        );
        let (lf, lr) = (
            self.cg_behind_steer_axle_m,
            self.wheelbase_m - self.cg_behind_steer_axle_m,
        );
        let mut a = DMatrix::zeros(5, 5);
        a[(0, 1)] = 1.0;
        a[(1, 1)] = -(cf + cr) / (m * v);
        a[(1, 2)] = (cf + cr) / m;
        a[(1, 3)] = (-cf * lf + cr * lr) / (m * v);
        a[(1, 4)] = cf / m;
        a[(2, 3)] = 1.0;
        a[(3, 1)] = -(cf * lf - cr * lr) / (iz * v);
        a[(3, 2)] = (cf * lf - cr * lr) / iz;
        a[(3, 3)] = -(cf * lf * lf + cr * lr * lr) / (iz * v);
        a[(3, 4)] = cf * lf / iz;
        a[(4, 4)] = -1.0 / self.steer_lag_s;
        let mut b = DMatrix::zeros(5, 1);
        b[(4, 0)] = 1.0 / self.steer_lag_s;
        (a, b)
    }

    /// Steady-state steer δ_ss and heading error e_ψ,ss on a path of curvature κ at speed v
    /// (Rajamani sections 3.3–3.4, with the vehicle's understeer gradient in δ_ss).
    pub(super) fn steady_state(&self, speed_mps: f64, curvature_1pm: f64) -> (f64, f64) {
        let v2 = speed_mps * speed_mps;
        let lf = self.cg_behind_steer_axle_m;
        let lr = self.wheelbase_m - lf;
        let steer = (self.wheelbase_m + self.understeer_rad_per_mps2 * v2) * curvature_1pm;
        let heading = (-lr
            + lf * self.mass_kg * v2 / (self.drive_cornering_n_per_rad * self.wheelbase_m))
            * curvature_1pm;
        (steer, heading)
    }
}

/// Delay chains longer than this (0.5 s) are refused: the model would be mostly delay.
const MAX_DELAY_STEPS: usize = 50;

/// Diagonal LQR weights per control step. Units make each term dimensionless. The LQR's
/// defaults: lateral, heading and steer-rate weights from the tuning protocol
/// (docs/tuning.md; 0.5 / 40 / 10 with the articulated model and the table's steady state a
/// scenario gives; 0.25 / 40 / 2.5 before them), the others engineering values [ENG]. The MPC
/// has its own ([`LqrWeights::mpc`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LqrWeights {
    /// On e_y², 1/m².
    pub lateral_per_m2: f64,
    /// On ė_y², s²/m².
    pub lateral_rate_s2_per_m2: f64,
    /// On e_ψ² (about its steady-state value), 1/rad².
    pub heading_per_rad2: f64,
    /// On ė_ψ², s²/rad².
    pub heading_rate_s2_per_rad2: f64,
    /// On the road-wheel angle about its steady-state value, 1/rad².
    pub steer_per_rad2: f64,
    /// On the commanded steer rate (δ̇)², s²/rad²; must be > 0.
    pub steer_rate_s2_per_rad2: f64,
}

impl Default for LqrWeights {
    fn default() -> Self {
        Self {
            lateral_per_m2: 0.5,
            lateral_rate_s2_per_m2: 0.1,
            heading_per_rad2: 40.0,
            heading_rate_s2_per_rad2: 1.0,
            steer_per_rad2: 1.0,
            steer_rate_s2_per_rad2: 10.0,
        }
    }
}

impl LqrWeights {
    /// The MPC's defaults: its lateral, heading and steer-rate weights from the tuning protocol
    /// (docs/tuning.md; 2 / 2.5 / 10), the others the LQR's.
    pub fn mpc() -> Self {
        Self {
            lateral_per_m2: 2.0,
            heading_per_rad2: 2.5,
            steer_rate_s2_per_rad2: 10.0,
            ..Self::default()
        }
    }
}

impl LqrWeights {
    /// The weights on [e_y, ė_y, e_ψ, ė_ψ, δ].
    pub(super) fn state_weights(&self) -> [f64; 5] {
        [
            self.lateral_per_m2,
            self.lateral_rate_s2_per_m2,
            self.heading_per_rad2,
            self.heading_rate_s2_per_rad2,
            self.steer_per_rad2,
        ]
    }

    pub(super) fn validate(&self) -> Result<(), ControlError> {
        non_negative("weights.lateral_per_m2", self.lateral_per_m2)?;
        non_negative(
            "weights.lateral_rate_s2_per_m2",
            self.lateral_rate_s2_per_m2,
        )?;
        non_negative("weights.heading_per_rad2", self.heading_per_rad2)?;
        non_negative(
            "weights.heading_rate_s2_per_rad2",
            self.heading_rate_s2_per_rad2,
        )?;
        non_negative("weights.steer_per_rad2", self.steer_per_rad2)?;
        positive(
            "weights.steer_rate_s2_per_rad2",
            self.steer_rate_s2_per_rad2,
        )
    }
}

/// Speeds the Riccati equation is solved at; gains between are interpolated, outside clamped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedSchedule {
    /// Lowest design speed, 5 m/s (the model has 1/v terms).
    pub min_speed_mps: f64,
    /// Highest design speed, 35 m/s (above the paper's 89 km/h).
    pub max_speed_mps: f64,
    /// Grid step, 2 m/s.
    pub step_mps: f64,
}

impl Default for SpeedSchedule {
    fn default() -> Self {
        Self {
            min_speed_mps: 5.0,
            max_speed_mps: 35.0,
            step_mps: 2.0,
        }
    }
}

impl SpeedSchedule {
    pub(super) fn validate(&self) -> Result<(), ControlError> {
        positive("schedule.min_speed_mps", self.min_speed_mps)?;
        positive("schedule.step_mps", self.step_mps)?;
        if !(self.max_speed_mps.is_finite() && self.max_speed_mps >= self.min_speed_mps) {
            return Err(invalid(
                "schedule.max_speed_mps",
                format!(
                    "empty range [{}, {}] m/s",
                    self.min_speed_mps, self.max_speed_mps
                ),
            ));
        }
        if self.speeds().len() > MAX_SCHEDULE_POINTS {
            return Err(invalid(
                "schedule.step_mps",
                format!("more than {MAX_SCHEDULE_POINTS} design speeds"),
            ));
        }
        Ok(())
    }

    pub(super) fn speeds(&self) -> Vec<f64> {
        let n = ((self.max_speed_mps - self.min_speed_mps) / self.step_mps).floor() as usize;
        (0..=n.min(MAX_SCHEDULE_POINTS))
            .map(|i| self.min_speed_mps + i as f64 * self.step_mps)
            .collect()
    }
}

/// Bound on the start-up work.
const MAX_SCHEDULE_POINTS: usize = 200;

/// How the path ahead enters the command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PreviewConfig {
    /// Optimal preview horizon, s; 0 = none (the feed-forward of `time_s` and `window_s`
    /// instead). Default 2.5 s [ENG], the MPC's horizon. The last preview gain is 0.7 % of the
    /// largest at 25 m/s and 1.6 % at 10 m/s (11 % at 5 m/s, where 2.5 s is 12.5 m), measured on
    /// the shipped tractor's model: the path beyond would move the command little. Measured on
    /// the rapier plant at the tuned weights: the tractor's FHWA lane change at 80 km/h +0.19 m
    /// to the line with it, −0.16 m without. ISO 3888-1 at 35 km/h is lost with every weight of
    /// the tuning grids either way (best −0.21 m with, −1.12 m without, tractor): the
    /// unconstrained law asks more steer rate than the 0.35 rad/s the output is limited to.
    pub horizon_s: f64,
    /// Without the optimal preview only: the centre of the window the feed-forward curvature is
    /// averaged over, s ahead of the CG; `null`/absent = the actuator's lag plus delay, the time a
    /// command takes to act.
    pub time_s: Option<f64>,
    /// Without the optimal preview only: the length of that window, s (0 = one point); 0.5 s
    /// [ENG] smooths the curvature steps at the ends of arcs.
    pub window_s: f64,
}

impl Default for PreviewConfig {
    fn default() -> Self {
        Self {
            horizon_s: 2.5,
            time_s: None,
            window_s: 0.5,
        }
    }
}

/// Control steps between the samples of the optimal preview: its gains are per step, the steady
/// state is read every 100 ms and interpolated linearly between (exact for one linear over
/// 100 ms of travel), which keeps the step's cost down: 26 samples over 2.5 s, each a road
/// evaluation and, with `steady_state: lut`, a table lookup. Against 50 ms: step p50 18 → 10 µs,
/// the paper manoeuvres' margins within 2 mm.
const PREVIEW_STRIDE: usize = 10;

/// Longest optimal preview, s: 1,000 control steps.
const MAX_PREVIEW_S: f64 = 10.0;

/// Points the preview window is sampled at.
const PREVIEW_SAMPLES: usize = 5;

/// `{"type": "lqr", "model": {...}, ...}`: see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LqrConfig {
    /// The vehicle's linear model (numbers from `SingleTrackModel::from_vehicle`). A suite
    /// scenario may leave it out: the suite loader fills in its vehicle file's.
    pub model: SingleTrackModel,
    #[serde(default)]
    pub weights: LqrWeights,
    #[serde(default)]
    pub schedule: SpeedSchedule,
    #[serde(default)]
    pub preview: PreviewConfig,
    #[serde(default)]
    pub limits: SteerLimits,
    /// Design with the articulated tractor-semitrailer model (`trailer`) instead of the
    /// tractor's single-track model. Default false for a config on its own; a scenario whose
    /// vehicle has a trailer writes true (and the trailer) when the field is left out, as for
    /// the MPC.
    #[serde(default, skip_serializing_if = "is_false")]
    pub articulated: bool,
    /// The trailer of the articulated model (numbers from `TrailerModel::from_vehicle`); a
    /// suite scenario with `articulated` may leave it out: the suite loader fills in its
    /// vehicle file's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trailer: Option<TrailerModel>,
    /// Extra stage weights of the articulated model.
    #[serde(default, skip_serializing_if = "TrailerWeights::is_default")]
    pub trailer_weights: TrailerWeights,
    /// The steady state the LQR regulates about (`model` or `lut`, as for the MPC). Default
    /// `model` for a config on its own; a scenario with a table writes `lut` when the field is
    /// left out.
    #[serde(default, skip_serializing_if = "SteadyStateSource::is_model")]
    pub steady_state: SteadyStateSource,
}

/// The discrete design at one speed: z_{k+1} = A·z_k + B·Δu_k, z = [e_y, ė_y, e_ψ, ė_ψ, δ,
/// u_{k−1}, …, u_{k−d}], cost Σ zᵀQz + R·Δu², Δu = −K·z.
#[derive(Debug, Clone)]
pub struct LqrDesign {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub r: f64,
    /// Riccati solution.
    pub p: DMatrix<f64>,
    /// Gain row, length of z.
    pub k: DVector<f64>,
}

impl LqrConfig {
    pub fn validate(&self) -> Result<(), ControlError> {
        self.model.validate()?;
        self.weights.validate()?;
        self.schedule.validate()?;
        if let Some(t) = self.preview.time_s {
            non_negative("preview.time_s", t)?;
        }
        non_negative("preview.window_s", self.preview.window_s)?;
        non_negative("preview.horizon_s", self.preview.horizon_s)?;
        if self.preview.horizon_s > MAX_PREVIEW_S {
            return Err(invalid(
                "preview.horizon_s",
                format!(
                    "{} s, longer than {MAX_PREVIEW_S} s",
                    self.preview.horizon_s
                ),
            ));
        }
        steady::validate_trailer(
            self.articulated,
            self.trailer.as_ref(),
            &self.trailer_weights,
        )?;
        self.limits.validate("limits")
    }

    /// The CG on the tractor centreline.
    pub fn tracking_point(&self) -> Point {
        Point::Centreline {
            behind_steer_axle_m: self.model.cg_behind_steer_axle_m,
        }
    }

    /// The linear model the LQR designs with.
    fn design_model(&self) -> DesignModel<'_> {
        DesignModel {
            model: &self.model,
            trailer: self.trailer.as_ref().filter(|_| self.articulated),
            weights: &self.weights,
            trailer_weights: &self.trailer_weights,
        }
    }

    /// Discretise the augmented model at `speed_mps` and solve its Riccati equation.
    pub fn design(&self, speed_mps: f64) -> Result<LqrDesign, ControlError> {
        let (a, b, q) = self.design_model().continuous(speed_mps, 1.0)?;
        design_of(
            &a,
            &b,
            &q,
            self.weights.steer_rate_s2_per_rad2,
            speed_mps,
            CONTROL_PERIOD_S,
            self.model.delay_steps(),
        )
    }

    /// The steady-state channels' basis vectors b_c in the augmented state: heading error e_ψ;
    /// steer, which moves δ and every past command together; the articulation Γ when
    /// articulated.
    pub fn channels(&self) -> Vec<DVector<f64>> {
        let model = self.design_model();
        let nx = if model.trailer.is_some() { 7 } else { 5 };
        let n = nx + self.model.delay_steps().max(1);
        let mut heading = DVector::zeros(n);
        heading[2] = 1.0;
        let mut steer = DVector::zeros(n);
        steer.rows_mut(nx - 1, n - nx + 1).fill(1.0);
        let mut c = vec![heading, steer];
        if model.trailer.is_some() {
            let mut gamma = DVector::zeros(n);
            gamma[4] = 1.0;
            c.push(gamma);
        }
        c
    }

    /// X = ∂z_ss/∂κ at `speed_mps`: the linear model's steady state per unit curvature in the
    /// augmented state, Σ_c σ_c·b_c.
    pub fn steady_state_per_curvature(&self, speed_mps: f64) -> Result<DVector<f64>, ControlError> {
        let sigma = self.design_model().steady_state_per_curvature(speed_mps)?;
        let channels = self.channels();
        let n = channels[0].len();
        Ok(channels
            .iter()
            .zip(&sigma)
            .fold(DVector::zeros(n), |x, (b, s)| x + b * *s))
    }

    /// Control steps of the optimal preview.
    pub fn preview_steps(&self) -> usize {
        (self.preview.horizon_s / CONTROL_PERIOD_S).round() as usize
    }
}

/// The augmented design of any continuous model ẋ = A·x + B·u whose last state is the road-wheel
/// angle: x weighted by `q_x`, the steer rate by `rate_weight` per (δ̇·dt)².
pub(super) fn design_of(
    ac: &DMatrix<f64>,
    bc: &DMatrix<f64>,
    q_x: &DMatrix<f64>,
    rate_weight: f64,
    speed_mps: f64,
    dt_s: f64,
    d: usize,
) -> Result<LqrDesign, ControlError> {
    let (ad, bd) = zoh(ac, bc, dt_s);
    let nx = ad.nrows();
    let nh = d.max(1);
    let n = nx + nh;
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 1);
    a.view_mut((0, 0), (nx, nx)).copy_from(&ad);
    // The command acting now is u_{k−d}; with no delay it is u_{k−1} + Δu_k.
    let acting = nx + d.max(1) - 1;
    a.view_mut((0, acting), (nx, 1)).copy_from(&bd);
    if d == 0 {
        b.view_mut((0, 0), (nx, 1)).copy_from(&bd);
    }
    a[(nx, nx)] = 1.0;
    b[(nx, 0)] = 1.0;
    for j in 1..nh {
        a[(nx + j, nx + j - 1)] = 1.0;
    }
    let mut q = DMatrix::zeros(n, n);
    q.view_mut((0, 0), (nx, nx)).copy_from(q_x);
    let r = rate_weight / (dt_s * dt_s);
    let p = solve_dare(&a, &b, &q, r).ok_or_else(|| {
        invalid(
            "weights",
            format!("the Riccati equation has no stabilising solution at {speed_mps} m/s"),
        )
    })?;
    let k = lqr_gain(&a, &b, &p, r);
    Ok(LqrDesign { a, b, q, r, p, k })
}

/// The optimal preview gains g_j = (R + BᵀPB)⁻¹·Bᵀ·(A_clᵀ)^j·P·X, j = 0 … n − 1, of `design`
/// with the steady state per unit curvature `x_ss` (X, or one channel's basis vector b_c; see
/// the module documentation): the command change adds Σ_j g_j·(κ_{j+1} − κ_j) over the
/// previewed steps.
pub fn preview_gains(design: &LqrDesign, x_ss: &DVector<f64>, n: usize) -> Vec<f64> {
    let LqrDesign { a, b, p, k, r, .. } = design;
    let a_cl_t = (a - b * k.transpose()).transpose();
    let denom = r + (b.transpose() * p * b)[(0, 0)];
    let mut y = p * x_ss;
    (0..n)
        .map(|_| {
            let g = b.column(0).dot(&y) / denom;
            y = &a_cl_t * &y;
            g
        })
        .collect()
}

/// The preview gains `g` as weights on the curvature read every [`PREVIEW_STRIDE`] steps:
/// Σ_j g_j·(κ_{j+1} − κ_j) = Σ_j c_j·κ_j, each fine κ_j linear between the samples around it.
fn preview_sample_weights(g: &[f64]) -> Vec<f64> {
    let n = g.len();
    let mut fine = vec![0.0; n + 1];
    for (j, gj) in g.iter().enumerate() {
        fine[j] -= gj;
        fine[j + 1] += gj;
    }
    let mut coarse = vec![0.0; n.div_ceil(PREVIEW_STRIDE) + 1];
    for (j, c) in fine.iter().enumerate() {
        let (i, f) = (
            j / PREVIEW_STRIDE,
            (j % PREVIEW_STRIDE) as f64 / PREVIEW_STRIDE as f64,
        );
        coarse[i] += c * (1.0 - f);
        if f > 0.0 {
            coarse[i + 1] += c * f;
        }
    }
    coarse
}

/// K = (R + BᵀPB)⁻¹·BᵀPA for a single input, as a column.
pub fn lqr_gain(a: &DMatrix<f64>, b: &DMatrix<f64>, p: &DMatrix<f64>, r: f64) -> DVector<f64> {
    let bt_p = b.transpose() * p;
    let denom = r + (&bt_p * b)[(0, 0)];
    let row = (&bt_p * a) / denom;
    row.transpose().column(0).into_owned()
}

/// e^M by scaling and squaring with a Taylor series: M is scaled by 2^−s until its ∞-norm is
/// ≤ 0.5, where 20 terms leave a truncation error below 1e−25, then squared s times.
pub fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let norm = m
        .row_iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scaled = m / 2f64.powi(s);
    let mut sum = DMatrix::identity(n, n);
    let mut term = DMatrix::identity(n, n);
    for k in 1..=20 {
        term = &term * &scaled / k as f64;
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

/// Exact zero-order-hold discretisation: exp([[A, B], [0, 0]]·T) = [[A_d, B_d], [0, I]].
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, dt_s: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut big = DMatrix::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * dt_s));
    big.view_mut((0, n), (n, m)).copy_from(&(b * dt_s));
    let e = expm(&big);
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// Discrete algebraic Riccati equation P = Q + AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA by the
/// structure-preserving doubling algorithm (Chu, Fan, Lin, Linear Algebra Appl. 396, 2005),
/// which converges quadratically; `None` when it does not converge.
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: f64,
) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut ak = a.clone();
    let mut gk = b * b.transpose() / r;
    let mut hk = q.clone();
    for _ in 0..SDA_MAX_ITERATIONS {
        let w = (&eye + &gk * &hk).try_inverse()?;
        let wa = &w * &ak;
        let a_next = &ak * &wa;
        let g_next = &gk + &ak * &w * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &wa;
        let change = (&h_next - &hk).abs().max();
        let scale = h_next.abs().max().max(1e-300);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if !hk.iter().all(|x| x.is_finite()) {
            return None;
        }
        if change <= 1e-13 * scale {
            return Some((&hk + hk.transpose()) / 2.0);
        }
    }
    None
}

/// Doubling iterations: each doubles the horizon, so 80 covers 2^80 steps.
const SDA_MAX_ITERATIONS: usize = 80;

/// The LQR controller: gains per design speed, the command history of the delay chain.
pub struct Lqr {
    cfg: LqrConfig,
    speeds_mps: Vec<f64>,
    gains: Vec<Vec<f64>>,
    /// Per design speed, the linear model's steady state per curvature, per channel.
    sigma: Vec<Vec<f64>>,
    /// Per design speed and channel, the optimal preview's weights on the channel's samples
    /// ([`preview_sample_weights`]); empty without the optimal preview.
    preview_weights: Vec<Vec<Vec<f64>>>,
    steady: SteadyStates,
    scratch: PreviewScratch,
    /// u_{k−1}, …, u_{k−d}: the controller's own saturated outputs.
    history_rad: Vec<f64>,
    /// The articulation at the previous step, for its rate (articulated model only).
    prev_articulation_rad: Option<f64>,
    preview_time_s: f64,
    core: Core,
}

impl Lqr {
    /// `lut` is the vehicle's table, which `steady_state: lut` needs.
    pub fn new(
        cfg: LqrConfig,
        geom: &ControlGeometry,
        lut: Option<Arc<dyn CurvatureToSteer>>,
    ) -> Result<Self, ControlError> {
        cfg.validate()?;
        check_wheelbase(&cfg.model, geom)?;
        let speeds_mps = cfg.schedule.speeds();
        let designs = speeds_mps
            .iter()
            .map(|&v| cfg.design(v))
            .collect::<Result<Vec<LqrDesign>, _>>()?;
        let gains = designs
            .iter()
            .map(|d| d.k.iter().copied().collect())
            .collect();
        let sigma = speeds_mps
            .iter()
            .map(|&v| cfg.design_model().steady_state_per_curvature(v))
            .collect::<Result<Vec<_>, _>>()?;
        let n_preview = cfg.preview_steps();
        let channels = cfg.channels();
        let preview_weights = if n_preview == 0 {
            Vec::new()
        } else {
            designs
                .iter()
                .map(|d| {
                    channels
                        .iter()
                        .map(|b| preview_sample_weights(&preview_gains(d, b, n_preview)))
                        .collect()
                })
                .collect()
        };
        let n_history = cfg.model.delay_steps().max(1);
        Ok(Self {
            preview_time_s: cfg
                .preview
                .time_s
                .unwrap_or(cfg.model.steer_lag_s + cfg.model.steer_delay_s),
            steady: SteadyStates::new(&cfg.design_model(), cfg.steady_state, lut)?,
            cfg,
            speeds_mps,
            gains,
            sigma,
            preview_weights,
            history_rad: vec![f64::NAN; n_history],
            prev_articulation_rad: None,
            scratch: PreviewScratch::default(),
            core: Core::new(cfg.limits),
        })
    }

    /// Gain row at a speed, linear between design speeds, clamped outside.
    fn gain(&self, speed_mps: f64, out: &mut [f64]) {
        let (lo, hi, t) = bracket(&self.speeds_mps, speed_mps);
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.gains[lo][j] * (1.0 - t) + self.gains[hi][j] * t;
        }
    }

    /// The optimal preview's command change: each channel's steady state sampled from station
    /// `s_m` on, weighted at the speed's blend of the design speeds around it; and whether the
    /// table saturated at a sample. The first sample is station `s_m` itself: its steady state
    /// goes into `now`.
    fn preview_command(
        &mut self,
        obs: &Observation,
        s_m: f64,
        speed_mps: f64,
        sigma: &[f64],
        now: &mut [f64],
    ) -> (f64, bool) {
        let Some(first) = self.preview_weights.first() else {
            return (0.0, false);
        };
        let (lo, hi, t) = bracket(&self.speeds_mps, speed_mps);
        let ds = speed_mps * CONTROL_PERIOD_S * PREVIEW_STRIDE as f64;
        let stations = (0..first[0].len()).map(|i| s_m + i as f64 * ds);
        let (w_lo, w_hi) = (&self.preview_weights[lo], &self.preview_weights[hi]);
        let v = speed_mps.max(self.cfg.schedule.min_speed_mps);
        let out = self
            .scratch
            .weighted(&self.steady, obs, stations, v, sigma, |i, c| {
                w_lo[c][i] * (1.0 - t) + w_hi[c][i] * t
            });
        now.copy_from_slice(&self.scratch.values[0][..now.len()]);
        out
    }

    /// The stations of the preview window centred v·τ ahead of station `s_m`.
    fn window_stations(&self, s_m: f64, speed_mps: f64) -> impl Iterator<Item = f64> + use<> {
        let (w, tau) = (self.cfg.preview.window_s, self.preview_time_s);
        (0..PREVIEW_SAMPLES).map(move |i| {
            let f = i as f64 / (PREVIEW_SAMPLES - 1) as f64 - 0.5;
            s_m + (speed_mps * (tau + f * w)).max(0.0)
        })
    }

    /// Mean steady steer over the preview window, and whether the table saturated in it.
    fn preview_steer(
        &mut self,
        obs: &Observation,
        s_m: f64,
        speed_mps: f64,
        sigma: &[f64],
    ) -> (f64, bool) {
        let stations = self.window_stations(s_m, speed_mps);
        let mean = 1.0 / PREVIEW_SAMPLES as f64;
        let v = speed_mps.max(self.cfg.schedule.min_speed_mps);
        self.scratch
            .weighted(&self.steady, obs, stations, v, sigma, |_, c| {
                if c == 1 { mean } else { 0.0 }
            })
    }

    /// Mean path curvature over the preview window (the `curvature_cmd` internal).
    fn preview_curvature(&self, obs: &Observation, s_m: f64, speed_mps: f64) -> f64 {
        let end = obs.road.length_m();
        self.window_stations(s_m, speed_mps)
            .map(|s| obs.road.eval_plan(s.min(end)).curvature_1pm)
            .sum::<f64>()
            / PREVIEW_SAMPLES as f64
    }
}

/// The optimal preview's work between steps: the stations, the steady state at each, the
/// table's lookups (a step allocates nothing once they have grown).
#[derive(Default)]
struct PreviewScratch {
    stations: Vec<f64>,
    values: Vec<[f64; MAX_CHANNELS]>,
    steady: SteadyScratch,
}

impl PreviewScratch {
    /// Σ_i Σ_c weight(i, c)·v_c(s_i) over the steady-state channels v_c at the stations s_i at
    /// design speed `speed_mps`, and whether the table saturated at one of them.
    fn weighted(
        &mut self,
        steady: &SteadyStates,
        obs: &Observation,
        stations: impl Iterator<Item = f64>,
        speed_mps: f64,
        sigma: &[f64],
        weight: impl Fn(usize, usize) -> f64,
    ) -> (f64, bool) {
        self.stations.clear();
        self.stations.extend(stations);
        self.values.resize(self.stations.len(), [0.0; MAX_CHANNELS]);
        let saturated = steady.along(
            obs.road,
            speed_mps,
            &self.stations,
            sigma,
            &mut self.steady,
            &mut self.values,
        );
        let sum = self
            .values
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v[..sigma.len()]
                    .iter()
                    .enumerate()
                    .map(|(c, x)| weight(i, c) * x)
                    .sum::<f64>()
            })
            .sum();
        (sum, saturated)
    }
}

/// The design speeds either side of `speed_mps` and the blend weight of the upper one; clamped
/// to the end speeds outside the grid.
pub(super) fn bracket(speeds_mps: &[f64], speed_mps: f64) -> (usize, usize, f64) {
    let sp = speeds_mps;
    let i = sp.partition_point(|&s| s <= speed_mps);
    if i == 0 {
        (0, 0, 0.0)
    } else if i >= sp.len() {
        (sp.len() - 1, sp.len() - 1, 0.0)
    } else {
        (i - 1, i, (speed_mps - sp[i - 1]) / (sp[i] - sp[i - 1]))
    }
}

/// A model of another vehicle is refused: its wheelbase must be the vehicle's.
pub(super) fn check_wheelbase(
    model: &SingleTrackModel,
    geom: &ControlGeometry,
) -> Result<(), ControlError> {
    if (model.wheelbase_m - geom.wheelbase_m).abs() > 1e-3 {
        return Err(invalid(
            "model.wheelbase_m",
            format!(
                "{} m, but the vehicle's wheelbase is {} m (model of another vehicle?)",
                model.wheelbase_m, geom.wheelbase_m
            ),
        ));
    }
    Ok(())
}

/// The measured error state [e_y, ė_y, e_ψ, ė_ψ, δ] of the single-track model about its steady
/// state on the path at `pr` (curvature `kappa_1pm`, heading error `heading_ss_rad`, steer
/// `steer_ss_rad`).
pub(super) fn error_state(
    obs: &Observation,
    pr: &Projection,
    kappa_1pm: f64,
    heading_ss_rad: f64,
    steer_ss_rad: f64,
) -> [f64; 5] {
    let path_heading_rad = obs.body_heading_rad + pr.heading_error_rad;
    [
        pr.lateral_m,
        obs.speed_mps * (obs.heading_rad - path_heading_rad).sin(),
        -pr.heading_error_rad - heading_ss_rad,
        obs.yaw_rate_radps - obs.speed_mps * kappa_1pm,
        obs.steer_measured_rad - steer_ss_rad,
    ]
}

impl LateralController for Lqr {
    fn step(&mut self, obs: &Observation) -> Result<f64, ControlError> {
        let pr = self.core.locate(obs, obs.body_heading_rad)?;
        let v = obs.speed_mps.abs();
        let kappa_now = obs.road.eval_plan(pr.s_m).curvature_1pm;
        let optimal_preview = !self.preview_weights.is_empty();
        let design_v = v.max(self.cfg.schedule.min_speed_mps);
        let (lo, hi, t) = bracket(&self.speeds_mps, v);
        let mut sigma = [0.0; MAX_CHANNELS];
        let sigma = &mut sigma[..self.sigma[0].len()];
        for (c, s) in sigma.iter_mut().enumerate() {
            *s = (1.0 - t) * self.sigma[lo][c] + t * self.sigma[hi][c];
        }
        let mut now = [0.0; MAX_CHANNELS];
        let now = &mut now[..sigma.len()];
        let (saturated, steer_ff, kappa_ff, mut du) = if optimal_preview {
            let (du, sat) = self.preview_command(obs, pr.s_m, v, sigma, now);
            (sat, now[1], kappa_now, du)
        } else {
            let sat_now = self.steady.at(obs.road, design_v, pr.s_m, sigma, now);
            let (steer, sat) = self.preview_steer(obs, pr.s_m, v, sigma);
            let kappa_ff = self.preview_curvature(obs, pr.s_m, v);
            (sat_now || sat, steer, kappa_ff, 0.0)
        };
        if self.history_rad[0].is_nan() {
            self.history_rad.fill(obs.steer_measured_rad);
        }
        let articulated = now.len() > 2;
        let nx = if articulated { 7 } else { 5 };
        let mut k = [0.0; 7 + MAX_DELAY_STEPS];
        let k = &mut k[..nx + self.history_rad.len()];
        self.gain(v, k);
        let e = error_state(obs, &pr, kappa_now, now[0], steer_ff);
        let mut state = [0.0; 7];
        state[..4].copy_from_slice(&e[..4]);
        state[nx - 1] = e[4];
        if articulated {
            let rate = self
                .prev_articulation_rad
                .map_or(0.0, |g| (obs.articulation_rad - g) / CONTROL_PERIOD_S);
            state[4] = obs.articulation_rad - now[2];
            state[5] = rate;
            self.prev_articulation_rad = Some(obs.articulation_rad);
        }
        for (z, g) in state[..nx].iter().zip(&k[..nx]) {
            du -= z * g;
        }
        for (h, g) in self.history_rad.iter().zip(&k[nx..]) {
            du -= (h - steer_ff) * g;
        }
        let it = &mut self.core.internals;
        it.curvature_cmd_1pm = Some(kappa_ff);
        // How far ahead the path acts on the command: the optimal preview's horizon, else the
        // feed-forward window's centre.
        let ahead_s = if optimal_preview {
            self.cfg.preview.horizon_s
        } else {
            self.preview_time_s
        };
        it.lookahead_m = Some(v * ahead_s);
        it.lut_saturated = saturated;
        Ok(self
            .core
            .finish_into(self.history_rad[0] + du, obs, &mut self.history_rad))
    }

    fn internals(&self) -> &ControllerInternals {
        &self.core.internals
    }

    fn name(&self) -> &str {
        "lqr"
    }
}
