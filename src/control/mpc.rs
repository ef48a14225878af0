//! Linear MPC (`"type": "mpc"`): the model-based baseline with constraints, in the formulation of
//! Autoware's `mpc_lateral_controller` (a dynamic single-track error model with a first-order
//! steering lag, the steering delay compensated by predicting the state over it, a QP solved
//! every control step).
//!
//! Model: the LQR's (Rajamani section 2.5 with the actuator lag, see [`super::lqr`]), in
//! deviation coordinates about the steady state of each previewed curvature, with the previous
//! command as a state: z̃ = [e_y, ė_y, e_ψ − e_ψ,ss(κ), ė_ψ, δ − δ_ss(κ), u₋₁ − δ_ss(κ)]. A
//! curvature change from κ_j to κ_{j+1} moves the steady state, which enters as the known
//! disturbance σ·(κ_j − κ_{j+1}); the previewed curvature over the whole horizon is what an MPC
//! adds over the LQR.
//!
//! Each step:
//! 1. the error state is measured as for the LQR and predicted over the steering delay with the
//!    commands already sent (Autoware's input-delay compensation);
//! 2. over N steps of `horizon.step_s` the QP min ½UᵀHU + qᵀU over the commands U is built from
//!    matrices condensed at start-up on the speed grid (interpolated linearly between grid
//!    speeds), cost Σ z̃ᵀQz̃ + R·Δu² with the LQR's weights and the Riccati solution as the
//!    terminal weight (so the unconstrained MPC on the linear model is the LQR);
//! 3. constraints |u_j| ≤ δ_max and |u_j − u_{j−1}| ≤ δ̇_max·Δt, Δt the control period for the
//!    first move (the next step re-plans) and `horizon.step_s` after it;
//! 4. the QP is solved by Clarabel (an interior-point solver, pure Rust). Interior-point methods
//!    have no warm start of the iterate; the solver object, its equilibration and its KKT
//!    factorisation's symbolic analysis are kept between steps and only P, q and b are updated.
//!    A step whose solve does not return `Solved`/`AlmostSolved` sends the unconstrained
//!    optimum (through the shared saturations) and reports the status as an event.
//!
//! The trailer of a tractor-semitrailer is not modelled unless `articulated` (as for the LQR)
//! is set: then the prediction model is the linear tractor-semitrailer model of
//! [`super::articulated`], with the articulation Γ and its rate (Γ̇ by difference of the
//! observed articulation over one control period) in z̃ before δ, and its own steady state.

use std::sync::Arc;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus,
};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::articulated::TrailerModel;
use super::baselines::Core;
use super::lqr::{self, LqrDesign, LqrWeights, SingleTrackModel, SpeedSchedule};
use super::steady::{
    self, DesignModel, MAX_CHANNELS, SteadyStateSource, SteadyStates, TrailerWeights, is_false,
};
use super::{
    CONTROL_PERIOD_S, ControlError, ControlGeometry, ControllerInternals, CurvatureToSteer,
    LateralController, Observation, SteerLimits, invalid,
};
use crate::road::Projection;
use crate::vehicle::Point;

/// The prediction horizon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcHorizon {
    /// N, 50 prediction steps (the performance target is set at N = 50).
    pub steps: usize,
    /// Prediction step, s; a whole number of control periods. 0.05 s [ENG]: with N = 50 the
    /// horizon is 2.5 s, 62 m of preview at 25 m/s, longer than the truck's yaw and lateral
    /// settling; Autoware's default is 50 × 0.1 s.
    pub step_s: f64,
}

impl Default for MpcHorizon {
    fn default() -> Self {
        Self {
            steps: 50,
            step_s: 0.05,
        }
    }
}

/// Bounds on the QP's size and the start-up work.
const MAX_HORIZON_STEPS: usize = 200;
const MAX_STEP_PERIODS: usize = 50;

impl MpcHorizon {
    fn validate(&self) -> Result<(), ControlError> {
        if !(1..=MAX_HORIZON_STEPS).contains(&self.steps) {
            return Err(invalid(
                "horizon.steps",
                format!("{} is not in 1 … {MAX_HORIZON_STEPS}", self.steps),
            ));
        }
        let periods = self.step_s / CONTROL_PERIOD_S;
        if !(self.step_s.is_finite()
            && (periods - periods.round()).abs() < 1e-9
            && (1.0..=MAX_STEP_PERIODS as f64).contains(&periods.round()))
        {
            return Err(invalid(
                "horizon.step_s",
                format!(
                    "{} s is not a whole number (1 … {MAX_STEP_PERIODS}) of {CONTROL_PERIOD_S} s control periods",
                    self.step_s
                ),
            ));
        }
        Ok(())
    }
}

/// `{"type": "mpc", "model": {...}, ...}`: see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MpcConfig {
    /// The vehicle's linear model, as for the LQR (a suite scenario may leave it out: the suite
    /// loader fills in its vehicle file's).
    pub model: SingleTrackModel,
    /// Stage weights per control period, as the LQR's; defaults [`LqrWeights::mpc`], and a
    /// partial `weights` object keeps them for the fields it leaves out.
    #[serde(default = "LqrWeights::mpc", deserialize_with = "mpc_weights")]
    pub weights: LqrWeights,
    #[serde(default)]
    pub horizon: MpcHorizon,
    /// Speeds the QP is condensed at.
    #[serde(default)]
    pub schedule: SpeedSchedule,
    /// Interior-point iterations per solve before the step counts as a solver failure; 50
    /// [ENG] (Clarabel's own default is 200).
    #[serde(default = "default_max_iterations")]
    pub max_iterations: u32,
    #[serde(default)]
    pub limits: SteerLimits,
    /// Predict with the articulated tractor-semitrailer model (`trailer`) instead of the
    /// tractor's single-track model. Default false for a config on its own; a scenario whose
    /// vehicle has a trailer writes true (and the trailer) when the field is left out, the
    /// combination the leaderboard measured best (README, "Baselines").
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
    /// The steady state the MPC regulates about on a curve: `model`, the linear model's own;
    /// `lut`, the steer and CG sideslip of the vehicle's measured curvature-to-steer table (the
    /// scenario's `lut`), which hold where the linear tyres no longer do (the articulation,
    /// which the table does not record, stays the model's). Default `model` for a config on
    /// its own; a scenario with a table writes `lut` when the field is left out.
    #[serde(default, skip_serializing_if = "SteadyStateSource::is_model")]
    pub steady_state: SteadyStateSource,
}

fn default_max_iterations() -> u32 {
    50
}

/// `weights` over the MPC's defaults, not the LQR's (serde's struct default would take those).
fn mpc_weights<'de, D: serde::Deserializer<'de>>(d: D) -> Result<LqrWeights, D::Error> {
    use serde::de::Error;
    let given = serde_json::Value::deserialize(d)?;
    let mut merged = serde_json::to_value(LqrWeights::mpc()).map_err(D::Error::custom)?;
    match (merged.as_object_mut(), given) {
        (Some(base), serde_json::Value::Object(over)) => base.extend(over),
        (_, other) => merged = other,
    }
    serde_json::from_value(merged).map_err(D::Error::custom)
}

impl MpcConfig {
    pub fn validate(&self) -> Result<(), ControlError> {
        self.model.validate()?;
        self.weights.validate()?;
        self.horizon.validate()?;
        self.schedule.validate()?;
        if !(1..=1000).contains(&self.max_iterations) {
            return Err(invalid(
                "max_iterations",
                format!("{} is not in 1 … 1000", self.max_iterations),
            ));
        }
        steady::validate_trailer(
            self.articulated,
            self.trailer.as_ref(),
            &self.trailer_weights,
        )?;
        self.limits.validate("limits")
    }

    /// The CG on the tractor centreline, as for the LQR.
    pub fn tracking_point(&self) -> Point {
        Point::Centreline {
            behind_steer_axle_m: self.model.cg_behind_steer_axle_m,
        }
    }

    /// The trailer model when the prediction is articulated.
    fn articulated_trailer(&self) -> Option<&TrailerModel> {
        self.trailer.as_ref().filter(|_| self.articulated)
    }

    /// States of the prediction model with the previous command: 6, or 8 articulated.
    pub fn states(&self) -> usize {
        if self.articulated { 8 } else { 6 }
    }

    /// The linear model the MPC predicts with.
    fn design_model(&self) -> DesignModel<'_> {
        DesignModel {
            model: &self.model,
            trailer: self.articulated_trailer(),
            weights: &self.weights,
            trailer_weights: &self.trailer_weights,
        }
    }

    /// The condensed QP at one speed, with the Riccati solution of the prediction model as the
    /// terminal weight.
    pub fn problem(&self, speed_mps: f64) -> Result<MpcProblem, ControlError> {
        let d = self.prediction_design(speed_mps)?;
        Ok(MpcProblem::condense(
            &d.a,
            &d.b,
            &d.q,
            d.r,
            &d.p,
            &self.channels(),
            self.horizon.steps,
        ))
    }

    /// The prediction model z̃_{k+1} = A·z̃_k + B·Δu_k at one speed (no delay chain: the delay is
    /// predicted over before the horizon), sampled at `horizon.step_s`, with its Riccati
    /// solution and gain: the infinite-horizon LQR the unconstrained MPC equals. The stage
    /// weights are per control period, so a step of k periods weighs k times as much (the cost
    /// approximates the same integral).
    pub fn prediction_design(&self, speed_mps: f64) -> Result<LqrDesign, ControlError> {
        self.design_at(speed_mps, self.horizon.step_s)
    }

    fn design_at(&self, speed_mps: f64, dt_s: f64) -> Result<LqrDesign, ControlError> {
        let k = dt_s / CONTROL_PERIOD_S;
        let (a, b, q) = self.design_model().continuous(speed_mps, k)?;
        lqr::design_of(
            &a,
            &b,
            &q,
            self.weights.steer_rate_s2_per_rad2 * k,
            speed_mps,
            dt_s,
            0,
        )
    }

    /// The steady-state channels' basis vectors in z̃: heading error e_2; steer, which moves δ
    /// and u₋₁ together; articulation e_4 when articulated.
    pub fn channels(&self) -> Vec<DVector<f64>> {
        let n = self.states();
        let unit = |idx: &[usize]| {
            let mut v = DVector::zeros(n);
            for &i in idx {
                v[i] = 1.0;
            }
            v
        };
        let mut c = vec![unit(&[2]), unit(&[n - 2, n - 1])];
        if self.articulated_trailer().is_some() {
            c.push(unit(&[4]));
        }
        c
    }

    /// The linear model's steady state per unit path curvature, per channel (heading error,
    /// steer, articulation).
    pub fn steady_state_per_curvature(&self, speed_mps: f64) -> Result<Vec<f64>, ControlError> {
        self.design_model().steady_state_per_curvature(speed_mps)
    }
}

/// The QP min ½UᵀHU + qᵀU over the commands U of one horizon, condensed at one speed from
/// z̃_{j+1} = A·z̃_j + B·Δu_j + (s_j − s_{j+1}), Δu_j = u_j − u_{j−1}, with cost
/// Σ_{j=1}^{N−1} z̃_jᵀQz̃_j + z̃_NᵀP_N z̃_N + R·Σ_{j=0}^{N−1} Δu_j². s_j is the steady state at
/// the j-th previewed point, Σ_c v_{c,j}·b_c over the steady-state channels c (heading error,
/// steer, articulation) with basis vectors b_c in z̃; q is linear in the start state z̃₀, the
/// channel values v_{c,0…N} and the previous command u₋₁.
#[derive(Debug, Clone)]
pub struct MpcProblem {
    pub h: DMatrix<f64>,
    /// ∂q/∂z̃₀, N × n.
    pub q_per_state: DMatrix<f64>,
    /// ∂q/∂v_c per channel, each N × (N + 1).
    pub q_per_channel: Vec<DMatrix<f64>>,
    /// ∂q/∂u₋₁, N.
    pub q_per_previous: DVector<f64>,
}

impl MpcProblem {
    /// Condense the horizon: `a` (n × n), `b` (n × 1) of z̃ with input Δu, stage weight `q`,
    /// rate weight `r`, terminal weight `terminal`, steady-state channel basis `channels`.
    pub fn condense(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: f64,
        terminal: &DMatrix<f64>,
        channels: &[DVector<f64>],
        steps: usize,
    ) -> Self {
        let (n, nn) = (a.nrows(), steps);
        // Stacked z̃_1 … z̃_N = Φ·z̃₀ + Γ·ΔU + Σ_c G_c·v_c, built by propagating unit inputs.
        let mut phi = DMatrix::zeros(n * nn, n);
        let mut gamma = DMatrix::zeros(n * nn, nn);
        let mut g_channel = vec![DMatrix::zeros(n * nn, nn + 1); channels.len()];
        let mut power = DMatrix::<f64>::identity(n, n);
        for j in 0..nn {
            power = a * &power;
            phi.view_mut((j * n, 0), (n, n)).copy_from(&power);
        }
        for i in 0..nn {
            // Δu_i enters z̃_{i+1}; v_{c,i} enters z̃_{i+1} with +b_c and v_{c,i+1} with −b_c.
            let mut zb = b.column(0).into_owned();
            let mut zs: Vec<DVector<f64>> = channels.to_vec();
            for j in i..nn {
                gamma.view_mut((j * n, i), (n, 1)).copy_from(&zb);
                for (g, z) in g_channel.iter_mut().zip(&mut zs) {
                    let mut cell = g.view_mut((j * n, i), (n, 1));
                    cell += &*z;
                    let mut next = g.view_mut((j * n, i + 1), (n, 1));
                    next -= &*z;
                    *z = a * &*z;
                }
                zb = a * zb;
            }
        }
        // ΔU = D·U − e₀·u₋₁.
        let mut dmat = DMatrix::<f64>::identity(nn, nn);
        for i in 1..nn {
            dmat[(i, i - 1)] = -1.0;
        }
        let g_u = &gamma * &dmat;
        let g_prev = -gamma.column(0).into_owned();
        // Q̄·G, block by block (Q̄ is block diagonal).
        let weigh = |m: &DMatrix<f64>| {
            let mut out = DMatrix::zeros(m.nrows(), m.ncols());
            for j in 0..nn {
                let w = if j + 1 == nn { terminal } else { q };
                let rows = j * n;
                out.view_mut((rows, 0), (n, m.ncols()))
                    .copy_from(&(w * m.view((rows, 0), (n, m.ncols()))));
            }
            out
        };
        let g_ut = g_u.transpose();
        let h = &g_ut * weigh(&g_u) + dmat.transpose() * &dmat * r;
        let mut q_per_previous = (&g_ut
            * weigh(&DMatrix::from_column_slice(n * nn, 1, g_prev.as_slice())))
        .column(0)
        .into_owned();
        // −R·Dᵀe₀: only the first row of D has e₀ in it.
        q_per_previous[0] -= r;
        Self {
            h: (&h + h.transpose()) / 2.0,
            q_per_state: &g_ut * weigh(&phi),
            q_per_channel: g_channel.iter().map(|g| &g_ut * weigh(g)).collect(),
            q_per_previous,
        }
    }

    pub fn steps(&self) -> usize {
        self.h.nrows()
    }

    /// q for a start state, the steady-state channel values (channel after channel, N + 1 each)
    /// and the previous command, added into `out` with weight `scale` (for blending two grid
    /// speeds).
    fn add_linear_term(
        &self,
        z0: &[f64],
        steady: &[f64],
        u_prev: f64,
        scale: f64,
        out: &mut [f64],
    ) {
        let points = self.steps() + 1;
        for (i, o) in out.iter_mut().enumerate() {
            let mut v = self.q_per_previous[i] * u_prev;
            for (j, z) in z0.iter().enumerate() {
                v += self.q_per_state[(i, j)] * z;
            }
            for (g, values) in self.q_per_channel.iter().zip(steady.chunks(points)) {
                for (j, x) in values.iter().enumerate() {
                    v += g[(i, j)] * x;
                }
            }
            *o += scale * v;
        }
    }

    /// q for a start state, the steady-state channel values and the previous command.
    pub fn linear_term(&self, z0: &[f64], steady: &[f64], u_prev: f64) -> Vec<f64> {
        let mut q = vec![0.0; self.steps()];
        self.add_linear_term(z0, steady, u_prev, 1.0, &mut q);
        q
    }
}

/// −H⁻¹q; `None` if H is not positive definite.
pub fn unconstrained_optimum(h: &DMatrix<f64>, q: &[f64]) -> Option<Vec<f64>> {
    let u = h.clone().cholesky()?.solve(&DVector::from_column_slice(q));
    Some(u.iter().map(|x| -x).collect())
}

/// A QP of the horizon's shape: the solver kept between steps, its data overwritten in place.
pub struct MpcQp {
    solver: DefaultSolver<f64>,
    steps: usize,
    /// H's upper triangle, column by column (the order of P's CSC values).
    p_values: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    /// Steer bound and the rate bounds per move (the first over one control period).
    max_steer_rad: f64,
    max_move_rad: Vec<f64>,
}

impl MpcQp {
    /// Set up the QP with a first H and q; the constraint matrix never changes.
    pub fn new(
        h: &DMatrix<f64>,
        q: &[f64],
        limits: &SteerLimits,
        step_s: f64,
        max_iterations: u32,
    ) -> Result<Self, ControlError> {
        let steps = h.nrows();
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for j in 0..steps {
            rowval.extend(0..=j);
            colptr.push(rowval.len());
        }
        let mut p_values = vec![0.0; steps * (steps + 1) / 2];
        fill_upper_triangle(h, &mut p_values);
        let p = CscMatrix::new(steps, steps, colptr, rowval, p_values.clone());
        // Rows: u ≤ δ_max, −u ≤ δ_max, u_j − u_{j−1} ≤ Δ_j, −(u_j − u_{j−1}) ≤ Δ_j.
        let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
        for j in 0..steps {
            for (block, sign) in [(0, 1.0), (1, -1.0)] {
                rows.push(block * steps + j);
                cols.push(j);
                vals.push(sign);
            }
            for (block, sign) in [(2, 1.0), (3, -1.0)] {
                rows.push(block * steps + j);
                cols.push(j);
                vals.push(sign);
                if j > 0 {
                    rows.push(block * steps + j);
                    cols.push(j - 1);
                    vals.push(-sign);
                }
            }
        }
        let a = CscMatrix::new_from_triplets(4 * steps, steps, rows, cols, vals);
        let max_move_rad: Vec<f64> = (0..steps)
            .map(|j| {
                let dt = if j == 0 { CONTROL_PERIOD_S } else { step_s };
                limits.max_steer_rate_radps * dt
            })
            .collect();
        let mut qp_b = vec![limits.max_steer_rad; 2 * steps];
        qp_b.extend(&max_move_rad);
        qp_b.extend(&max_move_rad);
        let settings: DefaultSettings<f64> = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .max_iter(max_iterations)
            .build()
            .map_err(|e| invalid("max_iterations", format!("QP solver settings: {e}")))?;
        let solver = DefaultSolver::new(&p, q, &a, &qp_b, &[NonnegativeConeT(4 * steps)], settings)
            .map_err(|e| invalid("horizon", format!("QP solver set-up: {e}")))?;
        Ok(Self {
            solver,
            steps,
            p_values,
            q: q.to_vec(),
            b: qp_b,
            max_steer_rad: limits.max_steer_rad,
            max_move_rad,
        })
    }

    /// Solve for the commands U with H, q and the previous command u₋₁; the status when the
    /// solver does not report a solution.
    pub fn solve(
        &mut self,
        h: &DMatrix<f64>,
        q: &[f64],
        u_prev: f64,
    ) -> Result<&[f64], SolverStatus> {
        let n = self.steps;
        fill_upper_triangle(h, &mut self.p_values);
        self.q.copy_from_slice(q);
        self.b[2 * n] = self.max_move_rad[0] + u_prev;
        self.b[3 * n] = self.max_move_rad[0] - u_prev;
        let updated = self
            .solver
            .update_P(&self.p_values)
            .and_then(|()| self.solver.update_q(&self.q))
            .and_then(|()| self.solver.update_b(&self.b));
        if updated.is_err() {
            return Err(SolverStatus::Unsolved);
        }
        self.solver.solve();
        match self.solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(&self.solver.solution.x),
            s => Err(s),
        }
    }

    /// The bounds the solution must satisfy: |u| ≤ δ_max and the moves per step.
    pub fn bounds(&self) -> (f64, &[f64]) {
        (self.max_steer_rad, &self.max_move_rad)
    }
}

/// H's upper triangle, column by column: the order of P's CSC values.
fn fill_upper_triangle(h: &DMatrix<f64>, out: &mut [f64]) {
    let n = h.nrows();
    let cells = (0..n).flat_map(|j| (0..=j).map(move |i| (i, j)));
    for (o, ij) in out.iter_mut().zip(cells) {
        *o = h[ij];
    }
}

/// A solver status as written in events.
fn status_name(s: SolverStatus) -> &'static str {
    match s {
        SolverStatus::Unsolved => "unsolved (data update refused)",
        SolverStatus::Solved => "solved",
        SolverStatus::PrimalInfeasible => "primal infeasible",
        SolverStatus::DualInfeasible => "dual infeasible",
        SolverStatus::AlmostSolved => "almost solved",
        SolverStatus::AlmostPrimalInfeasible => "almost primal infeasible",
        SolverStatus::AlmostDualInfeasible => "almost dual infeasible",
        SolverStatus::MaxIterations => "iteration limit",
        SolverStatus::MaxTime => "time limit",
        SolverStatus::NumericalError => "numerical error",
        SolverStatus::InsufficientProgress => "insufficient progress",
        SolverStatus::CallbackTerminated => "terminated by callback",
    }
}

/// One grid speed's data: the control-period model for the delay prediction, the linear
/// model's steady state per curvature (per channel) and the QP.
struct GridPoint {
    tick_a: DMatrix<f64>,
    tick_b: DMatrix<f64>,
    sigma: Vec<f64>,
    problem: MpcProblem,
}

/// The MPC controller.
pub struct Mpc {
    cfg: MpcConfig,
    speeds_mps: Vec<f64>,
    grid: Vec<GridPoint>,
    qp: MpcQp,
    steady: SteadyStates,
    channels: Vec<DVector<f64>>,
    /// u_{k−1}, …, u_{k−d−1}: the controller's own outputs, newest first (d + 1 of them: the
    /// delay prediction needs the command acting before the oldest in flight).
    history_rad: Vec<f64>,
    /// The articulation at the previous step, for its rate (articulated model only).
    prev_articulation_rad: Option<f64>,
    /// Per-step work: H and q blended between grid speeds, the steady-state channel values at
    /// the horizon's points, the state, the model's steady state per curvature.
    h: DMatrix<f64>,
    q: Vec<f64>,
    horizon_steady: Vec<f64>,
    z: Vec<f64>,
    z_next: Vec<f64>,
    sigma: Vec<f64>,
    core: Core,
}

impl Mpc {
    pub fn new(
        cfg: MpcConfig,
        geom: &ControlGeometry,
        lut: Option<Arc<dyn CurvatureToSteer>>,
    ) -> Result<Self, ControlError> {
        cfg.validate()?;
        lqr::check_wheelbase(&cfg.model, geom)?;
        let steady = SteadyStates::new(&cfg.design_model(), cfg.steady_state, lut)?;
        let speeds_mps = cfg.schedule.speeds();
        let grid = speeds_mps
            .iter()
            .map(|&v| {
                let tick = cfg.design_at(v, CONTROL_PERIOD_S)?;
                Ok(GridPoint {
                    tick_a: tick.a,
                    tick_b: tick.b,
                    sigma: cfg.steady_state_per_curvature(v)?,
                    problem: cfg.problem(v)?,
                })
            })
            .collect::<Result<Vec<_>, ControlError>>()?;
        let first = grid
            .first()
            .ok_or_else(|| invalid("schedule", "no design speeds"))?;
        let steps = cfg.horizon.steps;
        let qp = MpcQp::new(
            &first.problem.h,
            &vec![0.0; steps],
            &cfg.limits,
            cfg.horizon.step_s,
            cfg.max_iterations,
        )?;
        let delay = cfg.model.delay_steps();
        let (n, channels) = (cfg.states(), cfg.channels());
        Ok(Self {
            speeds_mps,
            h: first.problem.h.clone(),
            grid,
            qp,
            steady,
            history_rad: vec![f64::NAN; delay + 1],
            prev_articulation_rad: None,
            q: vec![0.0; steps],
            horizon_steady: vec![0.0; channels.len() * (steps + 1)],
            z: vec![0.0; n],
            z_next: vec![0.0; n],
            sigma: vec![0.0; channels.len()],
            channels,
            core: Core::new(cfg.limits),
            cfg,
        })
    }

    /// z̃ now, about the steady state `now` here: the LQR's error state, with the articulation
    /// and its rate (by difference over one control period) when articulated.
    fn measure(&mut self, obs: &Observation, pr: &Projection, now: &[f64]) {
        let n = self.z.len();
        let e = lqr::error_state(
            obs,
            pr,
            obs.road.eval_plan(pr.s_m).curvature_1pm,
            now[0],
            now[1],
        );
        let oldest = self.history_rad[self.history_rad.len() - 1];
        let z = &mut self.z;
        z[..4].copy_from_slice(&e[..4]);
        z[n - 2] = e[4];
        z[n - 1] = oldest - now[1];
        if n == 8 {
            let rate = self
                .prev_articulation_rad
                .map_or(0.0, |g| (obs.articulation_rad - g) / CONTROL_PERIOD_S);
            z[4] = obs.articulation_rad - now[2];
            z[5] = rate;
            self.prev_articulation_rad = Some(obs.articulation_rad);
        }
    }
}

impl LateralController for Mpc {
    fn step(&mut self, obs: &Observation) -> Result<f64, ControlError> {
        let pr = self.core.locate(obs, obs.body_heading_rad)?;
        let v = obs.speed_mps.abs();
        let design_v = v.max(self.cfg.schedule.min_speed_mps);
        let (lo, hi, t) = lqr::bracket(&self.speeds_mps, v);
        if self.history_rad[0].is_nan() {
            self.history_rad.fill(obs.steer_measured_rad);
        }
        let station_at = |ahead_s: f64| pr.s_m + v * ahead_s;
        for (i, s) in self.sigma.iter_mut().enumerate() {
            *s = (1.0 - t) * self.grid[lo].sigma[i] + t * self.grid[hi].sigma[i];
        }
        let nc = self.channels.len();
        let (mut prev, mut next) = ([0.0; MAX_CHANNELS], [0.0; MAX_CHANNELS]);
        let mut saturated =
            self.steady
                .at(obs.road, design_v, pr.s_m, &self.sigma, &mut prev[..nc]);
        self.measure(obs, &pr, &prev[..nc]);
        // Over the delay, with the commands in flight (oldest first).
        let (g_lo, g_hi) = (&self.grid[lo], &self.grid[hi]);
        let delay = self.history_rad.len() - 1;
        for i in 0..delay {
            let du = self.history_rad[delay - 1 - i] - self.history_rad[delay - i];
            saturated |= self.steady.at(
                obs.road,
                design_v,
                station_at((i + 1) as f64 * CONTROL_PERIOD_S),
                &self.sigma,
                &mut next[..nc],
            );
            let z = &self.z;
            for (r, zn) in self.z_next.iter_mut().enumerate() {
                let row = |g: &GridPoint| {
                    z.iter()
                        .enumerate()
                        .map(|(c, zc)| g.tick_a[(r, c)] * zc)
                        .sum::<f64>()
                        + g.tick_b[(r, 0)] * du
                };
                let shift: f64 = self
                    .channels
                    .iter()
                    .zip(prev.iter().zip(&next))
                    .map(|(b, (p, n))| b[r] * (p - n))
                    .sum();
                *zn = (1.0 - t) * row(g_lo) + t * row(g_hi) + shift;
            }
            std::mem::swap(&mut self.z, &mut self.z_next);
            prev = next;
        }
        // The horizon's steady states, from the end of the delay.
        let delay_s = delay as f64 * CONTROL_PERIOD_S;
        let points = self.cfg.horizon.steps + 1;
        for j in 0..points {
            let s_m = station_at(delay_s + j as f64 * self.cfg.horizon.step_s);
            saturated |= self
                .steady
                .at(obs.road, design_v, s_m, &self.sigma, &mut next[..nc]);
            for (c, x) in next[..nc].iter().enumerate() {
                self.horizon_steady[c * points + j] = *x;
            }
        }
        let (g_lo, g_hi) = (&self.grid[lo], &self.grid[hi]);
        let u_prev = self.history_rad[0];
        self.q.fill(0.0);
        g_lo.problem
            .add_linear_term(&self.z, &self.horizon_steady, u_prev, 1.0 - t, &mut self.q);
        g_hi.problem
            .add_linear_term(&self.z, &self.horizon_steady, u_prev, t, &mut self.q);
        for ((h, a), b) in self.h.iter_mut().zip(&g_lo.problem.h).zip(&g_hi.problem.h) {
            *h = (1.0 - t) * a + t * b;
        }
        let (demand, failure) = match self.qp.solve(&self.h, &self.q, u_prev) {
            Ok(u) => (u[0], None),
            Err(status) => {
                let fallback = unconstrained_optimum(&self.h, &self.q).map_or(u_prev, |u| u[0]);
                (fallback, Some(status_name(status)))
            }
        };
        let it = &mut self.core.internals;
        it.curvature_cmd_1pm = Some(
            obs.road
                .eval_plan(station_at(delay_s).min(obs.road.length_m()))
                .curvature_1pm,
        );
        it.lookahead_m =
            Some(v * (delay_s + self.cfg.horizon.steps as f64 * self.cfg.horizon.step_s));
        it.solver_failure = failure;
        it.lut_saturated = saturated;
        Ok(self.core.finish_into(demand, obs, &mut self.history_rad))
    }

    fn internals(&self) -> &ControllerInternals {
        &self.core.internals
    }

    fn name(&self) -> &str {
        "mpc"
    }
}
