//! The clothoid adaptive-lookahead controller (docs/design/controller.md §2–§9, R1 reconstruction),
//! with every enhancement switchable for ablations.

use std::sync::Arc;

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use super::{
    CONTROL_PERIOD_S, ClassificationConfig, Clothoid, ControlError, ControlGeometry,
    ControllerInternals, CurvatureMapConfig, CurvatureToSteer, DiscreteFrechet, LateralController,
    LeadFilter, LookaheadRateControl, Observation, RateControlConfig, RejectReason, Rejection,
    SegmentClassifier, SteerLimits, SteerSaturation, invalid, low_pass_gain, non_negative,
    path_pose, positive, solve_g1, solve_r1, to_local,
};
use crate::road::{Localiser, wrap_angle};
use crate::units::G_MPS2;
use crate::vehicle::Point;

/// Where the plan's start curvature κ0 comes from (docs/design/controller.md §3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kappa0Source {
    /// The previous commanded curvature (f_P⁻¹(δ_meas) on the first step): κ_{k+1} = κ_k + c·v·τ_p,
    /// the curvature-rate law of docs/design/controller.md §3.2. Default [ENG]: taking κ0 from
    /// δ_meas and then lead-filtering δ closes a positive loop around the steer actuator, unstable
    /// for actuator lag < τ_z − τ_p. Measured (kinematic plant, 0.1 s lag, 1 m offset at 25 m/s):
    /// this source 0.04 m overshoot; `yaw_rate` or `measured_steer` with τ_p = 0.1 s and the lead
    /// off, 2.7 m.
    #[default]
    Commanded,
    /// f_P⁻¹(v, δ_meas) through the curvature map (docs/design/controller.md §3.1 first option).
    MeasuredSteer,
    /// r/v above 2 m/s, f_P⁻¹(v, δ_meas) below (docs/design/controller.md §3.1 second option).
    YawRate,
}

/// Which end conditions the plan meets at the lookahead point (docs/design/controller.md §3.1
/// and docs/design/controller.md §3.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanFit {
    /// R1, the paper's reading: position only, start curvature κ0 given (`kappa0_source`), and
    /// the command is the plan's curvature `preview_s` in. In the small-angle limit this is
    /// pure pursuit, κ = 2·y_L/S²: one gain on the lateral error, the damping only from the
    /// lookahead. The tangent check and Fréchet test then judge a plan that does not know the
    /// path's heading.
    #[default]
    R1,
    /// G1 Hermite: position and the path's tangent at the lookahead point, κ0, c and S all
    /// solved, the command is κ0. Small-angle, on a straight: κ = 6·e/S² − 4·ψ_e/S, separate
    /// position and heading gains (ζ = 2/√6 ≈ 0.82 on a kinematic vehicle, against 1/√2 for
    /// R1), and on a path of constant sharpness the command is the path's own curvature at
    /// the vehicle whatever S is, so a longer lookahead costs no curve tracking. The tangent
    /// check is met by construction (it is skipped); the Fréchet test still ranks candidates.
    ///
    /// Not the default. Measured on the rapier plant, LUT map, both vehicles alike to ±2 %:
    /// with the published 6–13 m ranges the stiffer loop (ω_n = √6·v/S against √2·v/S) rings
    /// at the rate limit (400 m circle at 80 km/h: steer-rate RMS 0.19 rad/s). With
    /// `min_lookahead_time_s` 1.5 s and the lead filter off, the straight-road recoveries
    /// (offset 2 / 1 / 2 m + 0.05 rad at 80 / 89 / 89 km/h) overshoot 24 / 48 / 32 % and settle
    /// into 0.05 m in 7.9–8.4 s, against 49–115 % and 8.5–14.1 s for the R1 default; but plans
    /// that long cut curvature steps (circle entry 0.31 m against 0.16 m) and the I-5 steer-axle
    /// RMS rises from 0.023 to 0.060 m. With the body heading instead of the filtered course
    /// the same recoveries overshoot 14–27 % and settle in 5.0–5.9 s: the 3 s sideslip filter
    /// is what G1's heading term trips on in a transient.
    G1,
}

impl PlanFit {
    fn is_r1(&self) -> bool {
        *self == Self::R1
    }
}

/// The heading the plan starts along at the tracking point P. The curvature map gives the
/// curvature of P's own path, so the plan must start along P's velocity, not along the body
/// (docs/design/controller.md §1); the options differ in how that direction is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadingSource {
    /// The observation's heading: the course of P's velocity, its sideslip against the body
    /// low-passed by the scenario's `course_filter_s` (the sensor's estimate). It lags P's
    /// sideslip at every curvature change: on the figure-eight at 40 km/h the drive axle tracks
    /// with 0.078 m RMS against 0.005 m for `steady_sideslip`.
    Observed,
    /// The observed course with P's steady-state sideslip fed forward: the map gives β_ss(v, κ)
    /// on the path's curvature at P's projection, less the part of it the road's bank carries
    /// (κ − g·e/(√(1+e²)·v²)); heading = observed + β_ss − LP(β_ss), the low-pass with
    /// `sideslip_filter_s`. The fast part of the sideslip comes from the feed-forward, the slow
    /// part from the observed course, so a curvature change moves the heading at once and the
    /// steady state stays the measured course on any road. The plain feed-forward (body + β_ss)
    /// was tried: the flat-pad table misses what bank, crown and roll do to the real sideslip,
    /// and the I-5 steer-axle RMS rose from 0.023 to 0.043 m. On a curvature step with no
    /// transition it kicks the steering: entering a 400 m circle at 80 km/h, the semitrailer's
    /// command swings −0.014 to +0.046 rad around the steady 0.011 rad and holds the rate limit
    /// 0.03 s (0.68 s with the lead filter on; observed heading: 0 s), while its CTE peak is a
    /// third of the observed heading's (0.057 against 0.161 m). The default (before results
    /// schema 4 it was `observed`).
    #[default]
    SteadySideslip,
    /// Body heading alone (right only where P's sideslip is zero).
    Body,
}

/// See [`ClothoidConfig::sideslip_filter_s`].
const DEFAULT_SIDESLIP_FILTER_S: f64 = 3.0;

fn is_default_sideslip_filter(t: &f64) -> bool {
    *t == DEFAULT_SIDESLIP_FILTER_S
}

/// See [`ClothoidConfig::sideslip_rate_share`].
const DEFAULT_SIDESLIP_RATE_SHARE: f64 = 0.25;

fn is_default_sideslip_rate_share(share: &f64) -> bool {
    *share == DEFAULT_SIDESLIP_RATE_SHARE
}

/// Path and plan samples the step's buffers hold from the start: 128 m at the default Fréchet
/// step of 0.25 m, longer than any lookahead the preview-time floor or the correction lookahead
/// gives within the lane at highway speed, so a run that first meets a long lookahead late
/// does not allocate then.
const PLAN_POINTS_RESERVED: usize = 512;

impl HeadingSource {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// docs/design/controller.md §3.3 fallback lookahead, used when classification is off:
/// clamp(offset + gain·v, min, max).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FallbackLookahead {
    /// 4 m (docs/design/controller.md §3.3 [ENG]).
    pub offset_m: f64,
    /// 0.35 s (docs/design/controller.md §3.3 [ENG]).
    pub gain_s: f64,
    /// 6 m (docs/design/controller.md §3.3 [ENG]).
    pub min_m: f64,
    /// 13 m (docs/design/controller.md §3.3 [ENG]).
    pub max_m: f64,
}

impl Default for FallbackLookahead {
    fn default() -> Self {
        Self {
            offset_m: 4.0,
            gain_s: 0.35,
            min_m: 6.0,
            max_m: 13.0,
        }
    }
}

impl FallbackLookahead {
    pub fn lookahead_m(&self, speed_mps: f64) -> f64 {
        (self.offset_m + self.gain_s * speed_mps.abs()).clamp(self.min_m, self.max_m)
    }
}

/// Candidate lookaheads around L_d (docs/design/controller.md §2 step 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CandidateConfig {
    /// Offsets added to L_d, m; {−0.5, −0.25, 0, 0.25, 0.5} (docs/design/controller.md §2 [ENG]).
    pub offsets_m: Vec<f64>,
}

impl Default for CandidateConfig {
    fn default() -> Self {
        Self {
            offsets_m: vec![-0.5, -0.25, 0.0, 0.25, 0.5],
        }
    }
}

/// Tangential check (docs/design/controller.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TangentialCheckConfig {
    pub enabled: bool,
    /// θ_tol, 3° = 0.052 rad (docs/design/controller.md §6 [ENG]).
    pub tolerance_rad: f64,
}

impl Default for TangentialCheckConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            tolerance_rad: 0.052,
        }
    }
}

/// Fréchet criterion (docs/design/controller.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrechetConfig {
    pub enabled: bool,
    /// Resampling step Δ of both curves, 0.25 m (docs/design/controller.md §6 [ENG]).
    pub step_m: f64,
    /// ε_F: reject when δ_dF − |e| exceeds it, 0.10 m (docs/design/controller.md §6 [ENG]).
    pub max_excess_m: f64,
}

impl Default for FrechetConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            step_m: 0.25,
            max_excess_m: 0.10,
        }
    }
}

/// Candidate ranking J = w_F·E_F + w_θ·Δθ + w_L·|L_i − L_prev|
/// (docs/design/controller.md §6 [ENG]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RankingWeights {
    /// w_F, 1 per m.
    pub frechet_per_m: f64,
    /// w_θ, 1 per rad.
    pub tangent_per_rad: f64,
    /// w_L, 0.05 per m.
    pub lookahead_per_m: f64,
}

impl Default for RankingWeights {
    fn default() -> Self {
        Self {
            frechet_per_m: 1.0,
            tangent_per_rad: 1.0,
            lookahead_per_m: 0.05,
        }
    }
}

/// Lead filter on δ (docs/design/controller.md §8). Off by default [measured]: its high-frequency
/// gain (τ_z/τ_p = 4) turns every quick change of the plan into a steering spike. On the
/// rapier plant with the correction lookahead on, switching it off took the 400 m circle entry
/// at 80 km/h from 0.68 to 0.03 s of steer-rate saturation (semitrailer), ISO 3888-1 from 0.79
/// to 0.20 s, and the I-5 B steer-axle RMS from 0.0174 to 0.0166 m; the straight-road recoveries
/// at 89 km/h stay within 1–4 points of overshoot (57 / 31 / 16 % from 0.5 / 1 / 2 m). The
/// price is the FHWA lane change's rearmost tracking point: 0.27 → 0.04 m of margin at 3.5 m.
/// Without the correction lookahead the lead is what damps the recoveries (off: 185 % from
/// 0.5 m at 89 km/h, tractor), so the two defaults go together.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LeadConfig {
    pub enabled: bool,
    /// τ_z, 0.20 s (docs/design/controller.md §8 [ENG]).
    pub tau_zero_s: f64,
    /// τ_p, 0.05 s (docs/design/controller.md §8 [ENG]).
    pub tau_pole_s: f64,
    /// K, 1 (docs/design/controller.md §8 [ENG]).
    pub gain: f64,
}

impl Default for LeadConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            tau_zero_s: 0.20,
            tau_pole_s: 0.05,
            gain: 1.0,
        }
    }
}

/// Bounds on the plan itself (docs/design/controller.md §9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClothoidLimits {
    /// j_max in |c| ≤ j_max/v³, 5 m/s³ (docs/design/controller.md §9 [ENG]).
    pub jerk_max_mps3: f64,
    /// a_y,max in |κ0 + c·S| ≤ a_y,max/v², 0.5 g (docs/design/controller.md §9, the paper's
    /// envelope [PUB]).
    pub lat_accel_max_mps2: f64,
    /// Correction budget [ENG]: the commanded curvature (and with it the curvature state of
    /// the R1 recursion, its anti-windup) stays within a_corr/v² of the path curvature between
    /// s_c and the lookahead point, so a recovery never asks for more than a_corr of lateral
    /// acceleration on top of what the road needs. 0.3 g leaves 0.2 g of the 0.5 g envelope
    /// for the road itself. The band used to be derived from the sharpness limit (½·c_max·S),
    /// ≈ 0.14 g at 80 km/h with the published lookaheads: too little to stop a 1.5 m offset or
    /// a heading error from growing.
    pub correction_lat_accel_mps2: f64,
}

impl Default for ClothoidLimits {
    fn default() -> Self {
        Self {
            jerk_max_mps3: 5.0,
            lat_accel_max_mps2: 0.5 * G_MPS2,
            correction_lat_accel_mps2: 0.3 * G_MPS2,
        }
    }
}

/// Clothoid controller configuration; omitted fields take the docs/design/controller.md §10
/// defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClothoidConfig {
    /// Tracked point, steer-axle centre [PUB].
    pub tracking_point: Point,
    /// f_P(v, κ); kinematic by default, `lut` for the paper's empirical tables [PUB].
    pub curvature_map: CurvatureMapConfig,
    /// R1 (position only, the default) or G1 (position and tangent). Not written when R1, so
    /// the configs and hashes of runs made before the option existed stay the same.
    #[serde(skip_serializing_if = "PlanFit::is_r1")]
    pub plan: PlanFit,
    /// Heading of the plan's start (see [`HeadingSource`]). Not written at the default; results
    /// schema 4 reads an older config without it as `observed`, what that run used.
    #[serde(skip_serializing_if = "HeadingSource::is_default")]
    pub heading: HeadingSource,
    /// `steady_sideslip` only: time constant of the low-pass that hands the sideslip over from
    /// the feed-forward to the observed course, s. Default 3 s [ENG], the observation's own
    /// course filter (`course_filter_s`), so the two slow parts cancel in steady state.
    #[serde(skip_serializing_if = "is_default_sideslip_filter")]
    pub sideslip_filter_s: f64,
    /// `steady_sideslip` only: the feed-forward reads β_ss at a curvature that follows the
    /// path's no faster than this share of `limits.max_steer_rate_radps` moves P's curvature
    /// (through the map, at the measured steer). A heading change makes the plan command a
    /// curvature change of its own on top of the path's, so the feed-forward must leave the
    /// actuator most of its rate. Default 0.25 [measured, tractor-semitrailer, rapier plant,
    /// lead filter on]:
    /// ISO 3888-1 at 35 km/h holds the rate limit 2.55 s with no limit on the feed-forward,
    /// 2.21 s at share 1, 1.21 s at 0.5, 0.41 s at 0.25, 0.35 s at 0.1 (0.31 s with the observed
    /// heading: the path's quintic transitions ask for 0.64 rad/s of kinematic steer rate there,
    /// 1.8× the actuator's 0.35 rad/s); FHWA at 80 km/h and the I-5 and I-84 runs are identical
    /// at shares 0.25 to ∞, and at 0.1 FHWA fails at two more tracking points.
    #[serde(skip_serializing_if = "is_default_sideslip_rate_share")]
    pub sideslip_rate_share: f64,
    /// Start curvature of an R1 plan (G1 solves it).
    pub kappa0_source: Kappa0Source,
    /// R1 only: preview τ_p in κ_cmd = κ0 + c·v·τ_p, at most 0.2 s [ENG]; each step uses
    /// τ_p = min(preview_s, S/(3v)) for the chosen plan of length S, i.e. the plan's curvature
    /// at most a third of the way along it.
    ///
    /// Why the cap: κ0 is the previous command, and the R1 solve gives (small angles)
    /// c = 6·(y_L − κ0·S²/2)/S³, so κ_{k+1} = κ_k + c·v·τ_p has per-step gain 1 − 3·v·τ_p/S
    /// on κ_k. A fixed 0.2 s makes that gain < −1 (a growing 50 Hz period-2 mode) whenever
    /// S < 1.5·v·τ_p: 6.7 m at 80 km/h, 7.4 m at 89 km/h, the whole tight range; only the
    /// rate limit bounded it. At the cap the gain is 0, the command is 2·y_L/S² whatever κ0
    /// was, and no state is left to ring. Below the cap (low speed) the gain is in (0, 1), a
    /// monotone first-order approach. Measured on the rapier tractor-semitrailer, 400 m circle
    /// at 80 km/h after 12 s: command steer-rate RMS 0.215 → 0.003 rad/s, rate limit active
    /// 8.8 s → 0 s of 40 s.
    pub preview_s: f64,
    /// Floor on the lookahead as a preview time; 0 s (off) keeps the published distance
    /// ranges alone. Default 0.5 s from the tuning protocol (docs/tuning.md; with k = 5, J
    /// 0.0639 m against 0.0651 m at 0 s; at 80 km/h it moves the tight range up by 5 m). When
    /// v·T is above a range's lower end the whole range moves up by the difference, so each class keeps its width and rate control keeps working inside it (a
    /// floor that clipped both ends collapsed every range to v·T at speed). The loop's time
    /// scale is L/v, and it must stay well above the steering actuator's delay and lag
    /// (0.15 s), which the published 6–13 m (0.3–0.6 s at 80 km/h) do not.
    ///
    /// Measured on the rapier semitrailer with the steady-sideslip heading, FHWA lane change at
    /// 80 km/h on its fixed lane lines, worst body-corner margin over tracking points 0–3.5 m
    /// behind the steer axle (negative = out of the lane; the trailer's rear corner, which
    /// swings wider the further back the tracked point): 1.0 s −0.31 m (tracking points
    /// 2.0–3.5 m out), 1.5 s +0.000 m, 1.8 s +0.17 m, 1.9 s +0.22 m, **2.0 s +0.24 m**, 2.1 s
    /// +0.21 m, 2.5 s +0.08 m (the plan now cuts the change). The longer lookahead costs the
    /// curved roads: 2.0 s everywhere raises the I-5 steer-axle RMS from 0.017 to 0.26 m and
    /// (1.0 s) ISO 3888-1 leaves its cones, because the stiffness of the position loop falls as
    /// 1/L². So the default is far below that, and the shipped suites set a long floor for
    /// the FHWA runs only.
    /// Those numbers are with the lead filter on; with it off (the default) the same sweep
    /// gives 1.6 s 4 runs out, 1.8 s 2 out, 2.0 s +0.04 m, 2.2 s +0.15 m, **2.3 s +0.20 m**,
    /// 2.4 s +0.17 m, 2.6 s +0.10 m, 2.8 s +0.04 m, and the shipped suites use 2.3 s.
    pub min_lookahead_time_s: f64,
    /// Correction lookahead factor k, default 16 from the tuning protocol (docs/tuning.md, with
    /// the curvature trim and the preview cap; without the trim the protocol chose 5, because
    /// a larger k was blown out of the lane by its 20 m/s crosswind), 0 = off: shift the range
    /// up, like the preview-time floor, so the lookahead is at least v·√(k·|e|/a_corr) for the
    /// CTE e and `clothoid_limits.correction_lat_accel_mps2`. An R1 correction of e over S asks
    /// a_y ≈ 2·e·v²/S², so k = 2 is the length whose correction just fits the budget and a
    /// larger k leaves room for the heading error. The paper's rate control does the
    /// opposite (a larger error tightens the lookahead within its class), which asks for more
    /// than the budget, and the clipped command overshoots. Near the path (|e| below about
    /// 5 cm at k = 16) the floor is under the class ranges and the paper's law stands.
    ///
    /// Measured on the rapier plant with the lead filter on, straight road, start offset
    /// 0.5 / 1 / 2 m + 0.05 rad, overshoot at 89 km/h: off 83 / 58 / 96 % for the
    /// tractor-semitrailer and 93 / 79 / 115 % for the tractor (which settles into 0.05 m
    /// 14.1 s after a 2 m start). Without the trim and the cap (lead off, 0.2 s
    /// compensation), k = 5: 57 / 29 / 15 % at 89 km/h and 42 / 22 / 11 % at 80 km/h, settling
    /// in 5.1–8.5 s. The defaults (k = 16, the 2.6 s cap, the 0.75 s trim): 18–20 / 10–11 /
    /// 6–7 % at 89 km/h and 13–14 / 7 / 4 % at 80 km/h, settling in 5.6–7.7 s, both vehicles;
    /// k = 5 with the trim and the cap: at most 44 %.
    pub correction_lookahead_factor: f64,
    /// Longest correction lookahead as a preview time, s; 0 = no cap. Default 2.6 s
    /// [measured]. The law's lookahead grows as √|e|, and with it the time the truck takes to
    /// come back: from 2 m at 89 km/h, k = 16 puts it at 3.3 s (81 m) and the recovery settles
    /// into 0.05 m only after 10.8 s. Measured on the rapier plant with the other defaults
    /// (both vehicles, straight road, 0.5 / 1 / 2 m + 0.05 rad at 60 / 80 / 89 km/h), worst
    /// overshoot and slowest settling: cap 2.0 s 30 % and 6.8 s, 2.5 s 20.7 % and 7.5 s,
    /// **2.6 s 19.8 % and 7.7 s**, 3.0 s 18 % and 8.4 s, none 18 % and 10.8 s: 2.6 s is the
    /// only value tried that holds both of the bounds (≤ 20 %, < 8 s), with little
    /// to spare on either. The tuning set's J is the same with and without the cap
    /// (0.0525 m): its offset starts are 0.3 m.
    pub correction_lookahead_max_s: f64,
    /// Latency compensation, s [ENG]: plan from the tracking point's pose this far ahead,
    /// predicted on an arc of the measured curvature r/v; 0 = plan from the measured pose.
    /// The steering actuator (0.05 s delay + 0.1 s lag) and the yaw build-up of the vehicle
    /// make the loop lag; planning from where the vehicle will be puts the yaw rate in the
    /// loop as damping. The arc uses the measured r/v only: predicting with the last command
    /// would close an algebraic loop on κ_cmd with per-step gain ≈ −d/L (period-2 again for
    /// d = v·τ > L). Measured on the rapier semitrailer at 89 km/h, straight, 1 m offset +
    /// 0.05 rad: 0 s diverges (rolls over), 0.15 s overshoot 1.3 m, 0.25–0.35 s 0.57–0.71 m
    /// and settles (|CTE| < 0.05 m) in 8.5–8.9 s; on the 400 m circle at 80 km/h (tight
    /// class, 6–7 m) 0.25 s is free of rate saturation, 0.35 s rings at the rate limit
    /// (steer-rate RMS 0.30 rad/s). Default 0.2 s from the tuning protocol (docs/tuning.md),
    /// which the 0.1 s observation latency of its tuning set keeps off the grid's 0.1 s end.
    pub latency_compensation_s: f64,
    /// Curvature trim, s; 0 = off [ENG, measured]: the curvature the map misses, learned from
    /// the yaw rate and added to every command, b ← LP(LP_lag(f⁻¹_drive(v, δ_meas)) − r/v)
    /// with this time constant, δ = f_P(v, κ_cmd + b). In steady state the vehicle then drives
    /// the commanded curvature whatever pushes it off the table's: a side wind, bank and
    /// crown, a payload or tyres unlike the proving ground's. Without it the plan holds a side
    /// force only with a standing lateral error, at the correction lookahead's stiffness,
    /// which a long correction lookahead cannot give (see `correction_lookahead_max_s`).
    /// While the body's yaw lags the steering the residual also feeds the yaw rate back,
    /// which damps the recoveries (see `curvature_trim_lag_s`). The drive axle's row is the
    /// one compared with r/v: the drive axle has no kinematic sideslip, so its curvature is
    /// r/v on any steady circle.
    ///
    /// Default 0.75 s, measured on the rapier plant with k = 16, the 2.6 s cap and the 0.2 s
    /// lag: the tuning set's J 0.0525 m (1.0 s 0.0495, 1.5 s 0.0485; with the trim off k = 16
    /// is blown out of its lane by the 20 m/s crosswind, J 1.55, and the protocol's best
    /// without a trim was k = 5, J 0.0639); the straight-road recoveries (both vehicles, 0.5 /
    /// 1 / 2 m + 0.05 rad at 60 / 80 / 89 km/h) overshoot at most 19.8 % and settle within
    /// 7.7 s (1.0 s: 20.6 %, 7.6 s; 1.5 s: 22.8 %, 9.0 s; off: 33.5 %, 9.7 s; off with k = 5,
    /// the old defaults: 57 %, 8.5 s). The price is ISO 3888-1 at 35 km/h: the semitrailer's
    /// trailer keeps 0.023 m to the cones (trim off 0.044 m, the old defaults 0.082 m; 0.006 m
    /// before the trim was held while the steering sits at a limit).
    pub curvature_trim_filter_s: f64,
    /// Lag of the table's curvature before the trim compares it with r/v, s; 0 = none
    /// [measured]. The body's yaw answers the steering only after the tyres and the yaw
    /// inertia have, and read without a lag that transient is taken for a trim: it then acts
    /// as fast yaw-rate feedback, which a late observation turns against the loop. Default
    /// 0.2 s, with the other defaults (rapier semitrailer; margin to the lane or cones):
    /// no lag, ISO 3888-1 at 35 km/h −0.22 m and the I-84 run with 0.2 s of observation
    /// latency −1.9 m; 0.15 s, −0.014 / −0.066 m; 0.2 s, +0.023 / +0.124 m; 0.25 s, +0.049 /
    /// +0.171 m. The worst straight-road recovery overshoot is 15 % with no lag, 18 % at
    /// 0.15 s, 19.8 % at 0.2 s and 21.6 % at 0.25 s: the yaw damping the lag takes away.
    pub curvature_trim_lag_s: f64,
    pub fallback_lookahead: FallbackLookahead,
    pub candidates: CandidateConfig,
    pub tangential_check: TangentialCheckConfig,
    pub frechet: FrechetConfig,
    pub ranking: RankingWeights,
    pub classification: ClassificationConfig,
    /// Acts on the class ranges, so it needs `classification.enabled`.
    pub rate_control: RateControlConfig,
    pub lead: LeadConfig,
    pub limits: SteerLimits,
    pub clothoid_limits: ClothoidLimits,
}

impl Default for ClothoidConfig {
    fn default() -> Self {
        Self {
            tracking_point: Point::SteerAxle,
            curvature_map: CurvatureMapConfig::Kinematic,
            plan: PlanFit::R1,
            heading: HeadingSource::default(),
            sideslip_filter_s: DEFAULT_SIDESLIP_FILTER_S,
            sideslip_rate_share: DEFAULT_SIDESLIP_RATE_SHARE,
            kappa0_source: Kappa0Source::Commanded,
            preview_s: 0.2,
            min_lookahead_time_s: 0.5,
            correction_lookahead_factor: 16.0,
            correction_lookahead_max_s: 2.6,
            latency_compensation_s: 0.2,
            curvature_trim_filter_s: 0.75,
            curvature_trim_lag_s: 0.2,
            fallback_lookahead: FallbackLookahead::default(),
            candidates: CandidateConfig::default(),
            tangential_check: TangentialCheckConfig::default(),
            frechet: FrechetConfig::default(),
            ranking: RankingWeights::default(),
            classification: ClassificationConfig::default(),
            rate_control: RateControlConfig::default(),
            lead: LeadConfig::default(),
            limits: SteerLimits::default(),
            clothoid_limits: ClothoidLimits::default(),
        }
    }
}

impl ClothoidConfig {
    /// The base controller: no classification, checks, rate control or lead (ablation "all off").
    pub fn base() -> Self {
        let mut c = Self::default();
        c.candidates.offsets_m = vec![0.0];
        c.tangential_check.enabled = false;
        c.frechet.enabled = false;
        c.classification.enabled = false;
        c.rate_control.enabled = false;
        c.lead.enabled = false;
        c
    }

    pub fn validate(&self) -> Result<(), ControlError> {
        positive("preview_s", self.preview_s)?;
        positive("sideslip_filter_s", self.sideslip_filter_s)?;
        positive("sideslip_rate_share", self.sideslip_rate_share)?;
        non_negative("min_lookahead_time_s", self.min_lookahead_time_s)?;
        non_negative(
            "correction_lookahead_factor",
            self.correction_lookahead_factor,
        )?;
        non_negative(
            "correction_lookahead_max_s",
            self.correction_lookahead_max_s,
        )?;
        non_negative("curvature_trim_filter_s", self.curvature_trim_filter_s)?;
        non_negative("curvature_trim_lag_s", self.curvature_trim_lag_s)?;
        if !(0.0..=1.0).contains(&self.latency_compensation_s) {
            return Err(invalid(
                "latency_compensation_s",
                format!(
                    "must be within 0 … 1 s, got {}",
                    self.latency_compensation_s
                ),
            ));
        }
        let fb = &self.fallback_lookahead;
        positive("fallback_lookahead.min_m", fb.min_m)?;
        if !(fb.max_m.is_finite() && fb.max_m >= fb.min_m) {
            return Err(invalid(
                "fallback_lookahead.max_m",
                format!("empty range [{}, {}] m", fb.min_m, fb.max_m),
            ));
        }
        non_negative("fallback_lookahead.gain_s", fb.gain_s)?;
        if !fb.offset_m.is_finite() {
            return Err(invalid("fallback_lookahead.offset_m", "must be finite"));
        }
        if self.candidates.offsets_m.is_empty() {
            return Err(invalid("candidates.offsets_m", "needs at least one offset"));
        }
        if let Some(o) = self
            .candidates
            .offsets_m
            .iter()
            .find(|o| !o.is_finite() || o.abs() > 5.0)
        {
            return Err(invalid(
                "candidates.offsets_m",
                format!("offset {o} m is not within ±5 m"),
            ));
        }
        positive(
            "tangential_check.tolerance_rad",
            self.tangential_check.tolerance_rad,
        )?;
        positive("frechet.step_m", self.frechet.step_m)?;
        positive("frechet.max_excess_m", self.frechet.max_excess_m)?;
        non_negative("ranking.frechet_per_m", self.ranking.frechet_per_m)?;
        non_negative("ranking.tangent_per_rad", self.ranking.tangent_per_rad)?;
        non_negative("ranking.lookahead_per_m", self.ranking.lookahead_per_m)?;
        self.classification.validate("classification")?;
        self.rate_control.validate("rate_control")?;
        positive("lead.tau_zero_s", self.lead.tau_zero_s)?;
        positive("lead.tau_pole_s", self.lead.tau_pole_s)?;
        positive("lead.gain", self.lead.gain)?;
        if self.lead.tau_zero_s <= self.lead.tau_pole_s {
            return Err(invalid(
                "lead.tau_zero_s",
                "a lead filter needs tau_zero_s > tau_pole_s",
            ));
        }
        self.limits.validate("limits")?;
        positive(
            "clothoid_limits.jerk_max_mps3",
            self.clothoid_limits.jerk_max_mps3,
        )?;
        positive(
            "clothoid_limits.lat_accel_max_mps2",
            self.clothoid_limits.lat_accel_max_mps2,
        )?;
        positive(
            "clothoid_limits.correction_lat_accel_mps2",
            self.clothoid_limits.correction_lat_accel_mps2,
        )
    }
}

fn no_sideslip(point: &Point) -> ControlError {
    invalid(
        "heading",
        format!(
            "`steady_sideslip` needs the curvature map's sideslip at {point:?} and this table has none: rebuild it with `truckbench lut build`, or use `observed`"
        ),
    )
}

/// Smallest and largest path curvature between s and s + length (five samples; highway
/// curvature varies over tens of metres, the lookahead is ≤ 13.5 m).
fn path_curvature_span(road: &crate::road::Road, s_m: f64, length_m: f64) -> (f64, f64) {
    (0..5)
        .map(|k| {
            road.eval_plan(s_m + length_m * k as f64 / 4.0)
                .curvature_1pm
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), k| {
            (lo.min(k), hi.max(k))
        })
}

/// One evaluated candidate.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    lookahead_m: f64,
    clothoid: Clothoid,
    target_world: [f64; 2],
    cost: f64,
}

/// State of the steady-sideslip heading ([`HeadingSource::SteadySideslip`]).
#[derive(Debug, Default)]
struct SideslipFeedForward {
    /// P's curvature as fast as the steering can follow the path's, 1/m.
    kappa_1pm: Option<f64>,
    /// Low-passed feed-forward sideslip, rad.
    lp_rad: Option<f64>,
}

/// The clothoid controller's state and reusable buffers.
pub struct ClothoidController {
    cfg: ClothoidConfig,
    map: Arc<dyn CurvatureToSteer>,
    wheelbase_m: f64,
    localiser: Localiser,
    /// Projects the measured (not latency-predicted) point, for the steady-sideslip heading.
    heading_localiser: Localiser,
    sideslip: SideslipFeedForward,
    classifier: SegmentClassifier,
    rate: LookaheadRateControl,
    lead: LeadFilter,
    saturation: SteerSaturation,
    frechet: DiscreteFrechet,
    kappa_state_1pm: Option<f64>,
    /// See [`ClothoidConfig::curvature_trim_filter_s`], 1/m.
    trim_1pm: f64,
    trim_lag_1pm: Option<f64>,
    prev_lookahead_m: Option<f64>,
    path_buf: Vec<Point2<f64>>,
    cand_path: Vec<Point2<f64>>,
    plan_buf: Vec<Point2<f64>>,
    internals: ControllerInternals,
}

impl ClothoidController {
    pub fn new(
        cfg: ClothoidConfig,
        geom: &ControlGeometry,
        lut: Option<Arc<dyn CurvatureToSteer>>,
    ) -> Result<Self, ControlError> {
        cfg.validate()?;
        geom.point_behind_steer_axle_m(&cfg.tracking_point)?;
        positive("geometry.wheelbase_m", geom.wheelbase_m)?;
        let map = cfg.curvature_map.build(geom, lut)?;
        if cfg.heading == HeadingSource::SteadySideslip {
            // Refuse a table without sideslip now rather than at the first step.
            map.steady_sideslip_rad(&cfg.tracking_point, 10.0, 0.0)
                .ok_or_else(|| no_sideslip(&cfg.tracking_point))?;
        }
        Ok(Self {
            map,
            wheelbase_m: geom.wheelbase_m,
            localiser: Localiser::default(),
            heading_localiser: Localiser::default(),
            sideslip: SideslipFeedForward::default(),
            classifier: SegmentClassifier::new(cfg.classification),
            rate: LookaheadRateControl::new(cfg.rate_control, cfg.classification.ranges),
            lead: LeadFilter::new(
                cfg.lead.gain,
                cfg.lead.tau_zero_s,
                cfg.lead.tau_pole_s,
                CONTROL_PERIOD_S,
            ),
            saturation: SteerSaturation::new(cfg.limits),
            frechet: DiscreteFrechet::with_capacity(PLAN_POINTS_RESERVED),
            kappa_state_1pm: None,
            trim_1pm: 0.0,
            trim_lag_1pm: None,
            prev_lookahead_m: None,
            path_buf: Vec::with_capacity(PLAN_POINTS_RESERVED),
            cand_path: Vec::with_capacity(PLAN_POINTS_RESERVED),
            plan_buf: Vec::with_capacity(PLAN_POINTS_RESERVED),
            internals: ControllerInternals {
                plan: Vec::with_capacity(PLAN_POINTS_RESERVED),
                // Each candidate can fail both checks.
                rejected: Vec::with_capacity(2 * cfg.candidates.offsets_m.len()),
                ..Default::default()
            },
            cfg,
        })
    }

    /// Lookahead L_d and the range candidates are clipped to: the class range
    /// (docs/design/controller.md §4–§5) or, without classes, the fallback range
    /// (docs/design/controller.md §3.3); shifted up to the preview-time floor and the
    /// correction lookahead.
    fn lookahead(&mut self, obs: &Observation, s_c: f64, cte_m: f64) -> (f64, (f64, f64)) {
        let (l_d, (lo, hi)) = self.lookahead_in_range(obs, s_c, cte_m);
        let v = obs.speed_mps.abs();
        let a_corr = self.cfg.clothoid_limits.correction_lat_accel_mps2;
        let mut correction_s = (self.cfg.correction_lookahead_factor * cte_m.abs() / a_corr).sqrt();
        if self.cfg.correction_lookahead_max_s > 0.0 {
            correction_s = correction_s.min(self.cfg.correction_lookahead_max_s);
        }
        let correction_m = v * correction_s;
        let floor_m = (self.cfg.min_lookahead_time_s * v).max(correction_m);
        let shift = (floor_m - lo).max(0.0);
        (l_d + shift, (lo + shift, hi + shift))
    }

    fn lookahead_in_range(&mut self, obs: &Observation, s_c: f64, cte_m: f64) -> (f64, (f64, f64)) {
        let v = obs.speed_mps;
        if !self.cfg.classification.enabled {
            let fb = &self.cfg.fallback_lookahead;
            self.internals.segment_class = None;
            return (fb.lookahead_m(v), (fb.min_m, fb.max_m));
        }
        let class = self.classifier.update(obs.road, s_c, v, CONTROL_PERIOD_S);
        self.internals.segment_class = Some(class);
        let ranges = &self.cfg.classification.ranges;
        if !self.cfg.rate_control.enabled {
            return (ranges.mid(class), ranges.range(class));
        }
        let next = self.classifier.next_class(obs.road, s_c, class);
        let st = self.rate.step(class, next, cte_m, v, CONTROL_PERIOD_S);
        (st.lookahead_m, st.range_m)
    }

    /// The observation moved `latency_compensation_s` ahead on an arc of curvature r/v
    /// (unchanged when off, below 2 m/s, or on the first step: that one localises globally,
    /// and from a predicted point it can land on the second lap of the figure-eight).
    fn predicted<'a>(&self, obs: &Observation<'a>) -> Observation<'a> {
        let v = obs.speed_mps.abs();
        let d = v * self.cfg.latency_compensation_s;
        if d <= 0.0 || v <= 2.0 || self.kappa_state_1pm.is_none() {
            return *obs;
        }
        let arc = Clothoid {
            kappa0_1pm: obs.yaw_rate_radps / v,
            sharpness_1pm2: 0.0,
            length_m: d,
        };
        let end = arc.end_point();
        let (s, c) = obs.heading_rad.sin_cos();
        let turn = arc.theta(d);
        Observation {
            position: obs.position
                + nalgebra::Vector2::new(c * end.x - s * end.y, s * end.x + c * end.y),
            heading_rad: obs.heading_rad + turn,
            body_heading_rad: obs.body_heading_rad + turn,
            ..*obs
        }
    }

    /// The observation with the heading [`ClothoidConfig::heading`] asks for.
    fn with_heading<'a>(&mut self, obs: &Observation<'a>) -> Result<Observation<'a>, ControlError> {
        let heading_rad = match self.cfg.heading {
            HeadingSource::Observed => return Ok(*obs),
            HeadingSource::Body => obs.body_heading_rad,
            HeadingSource::SteadySideslip => {
                let pr = self
                    .heading_localiser
                    .locate(obs.road, obs.position, obs.heading_rad);
                let rp = obs.road.eval(pr.s_m);
                let v = obs.speed_mps.abs().max(0.1);
                let e = rp.superelevation;
                let kappa = rp.curvature_1pm - G_MPS2 * e / ((1.0 + e * e).sqrt() * v * v);
                let point = &self.cfg.tracking_point;
                // P's sideslip follows its curvature, which cannot change faster than the
                // steering lets it (see `sideslip_rate_share`).
                let steer_rad = obs.steer_measured_rad;
                let step_rad = self.cfg.limits.max_steer_rate_radps * CONTROL_PERIOD_S;
                let reach_1pm = (self.map.curvature_for(point, v, steer_rad + step_rad)
                    - self.map.curvature_for(point, v, steer_rad - step_rad))
                .abs()
                    / 2.0
                    * self.cfg.sideslip_rate_share;
                let k = self.sideslip.kappa_1pm.get_or_insert(kappa);
                *k += (kappa - *k).clamp(-reach_1pm, reach_1pm);
                let beta = self
                    .map
                    .steady_sideslip_rad(point, v, *k)
                    .ok_or_else(|| no_sideslip(point))?;
                // Complementary: the feed-forward's fast part on top of the observed course,
                // whose slow part is right on any road (bank, crown, load) where the flat-pad
                // table is not.
                let lp = self.sideslip.lp_rad.get_or_insert(beta);
                *lp += (beta - *lp) * low_pass_gain(self.cfg.sideslip_filter_s);
                obs.heading_rad + beta - *lp
            }
        };
        Ok(Observation {
            heading_rad,
            ..*obs
        })
    }

    fn kappa0(&self, obs: &Observation) -> f64 {
        let measured = || {
            self.map.curvature_for(
                &self.cfg.tracking_point,
                obs.speed_mps,
                obs.steer_measured_rad,
            )
        };
        match self.cfg.kappa0_source {
            Kappa0Source::Commanded => self.kappa_state_1pm.unwrap_or_else(measured),
            Kappa0Source::MeasuredSteer => measured(),
            Kappa0Source::YawRate if obs.speed_mps.abs() > 2.0 => {
                obs.yaw_rate_radps / obs.speed_mps.abs()
            }
            Kappa0Source::YawRate => measured(),
        }
    }

    /// One step of the curvature trim's low-pass (see
    /// [`ClothoidConfig::curvature_trim_filter_s`]); held below 2 m/s, where r/v says nothing,
    /// and after a step whose command the steering limits or the table's edge clipped.
    fn update_trim(&mut self, obs: &Observation) {
        let t = self.cfg.curvature_trim_filter_s;
        let v = obs.speed_mps.abs();
        if t <= 0.0 || v <= 2.0 {
            return;
        }
        // While the steering sits at a limit the measured angle trails the command and the yaw
        // trails the angle: the residual then is the actuator's, not the map's. Past the
        // table's last steady cell the steer sent is the edge's, and the yaw lags a command
        // the map never produced (the tractor on the FHWA lane change at 80 km/h wound the
        // trim to −0.0023 1/m there and left its lane by 0.42 m).
        if self.internals.rate_saturated
            || self.internals.steer_saturated
            || self.internals.lut_saturated
        {
            return;
        }
        let table_1pm =
            self.map
                .curvature_for(&Point::DriveAxle, obs.speed_mps, obs.steer_measured_rad);
        let lag = self.cfg.curvature_trim_lag_s;
        let lagged = self.trim_lag_1pm.get_or_insert(table_1pm);
        *lagged += (table_1pm - *lagged) * low_pass_gain(lag);
        let missed_1pm = *lagged - obs.yaw_rate_radps / obs.speed_mps;
        self.trim_1pm += (missed_1pm - self.trim_1pm) * low_pass_gain(t);
    }

    /// Path samples every Δ from s_c up to the longest candidate.
    fn sample_path(&mut self, road: &crate::road::Road, s_c: f64, longest_m: f64) {
        let step = self.cfg.frechet.step_m;
        self.path_buf.clear();
        let n = (longest_m / step).floor() as usize;
        for k in 0..=n {
            self.path_buf.push(path_pose(road, s_c + k as f64 * step).0);
        }
    }

    /// Solve, saturate and score one candidate; rejections go to the internals.
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &mut self,
        obs: &Observation,
        s_c: f64,
        lookahead_m: f64,
        kappa0: f64,
        limits: PlanLimits,
        cte_m: f64,
    ) -> Option<(Candidate, bool)> {
        let PlanLimits {
            sharpness_max,
            kappa_end_max,
        } = limits;
        let psi = obs.heading_rad;
        let (pl, th_path) = path_pose(obs.road, s_c + lookahead_m);
        let local = Point2::from(to_local(pl - obs.position, psi));
        let reject = |s: &mut Self, reason| {
            s.internals.rejected.push(Rejection {
                lookahead_m,
                reason,
            })
        };
        let solved = match self.cfg.plan {
            PlanFit::R1 => solve_r1(local, kappa0),
            PlanFit::G1 => solve_g1(local, wrap_angle(th_path - psi)),
        };
        let Some(sol) = solved.filter(|s| s.converged) else {
            reject(self, RejectReason::NoConvergence);
            return None;
        };
        // The checks judge the plan that lands on the candidate point; the
        // docs/design/controller.md §9 bounds then saturate what is commanded (a saturated plan
        // misses the point, so its end tangent says nothing about the path there).
        let geo = sol.clothoid;
        let s_len = geo.length_m;
        let c_lo = ((-kappa_end_max - kappa0) / s_len).max(-sharpness_max);
        let c_hi = ((kappa_end_max - kappa0) / s_len).min(sharpness_max);
        let commanded = match self.cfg.plan {
            // A G1 plan's command is its start curvature, bounded in `step`.
            PlanFit::G1 => geo,
            PlanFit::R1 => Clothoid {
                sharpness_1pm2: if c_lo <= c_hi {
                    geo.sharpness_1pm2.clamp(c_lo, c_hi)
                } else {
                    0.0
                },
                ..geo
            },
        };
        let mut survives = true;
        let mut cost = self.cfg.ranking.lookahead_per_m
            * (lookahead_m - self.prev_lookahead_m.unwrap_or(lookahead_m)).abs();
        if self.cfg.tangential_check.enabled && self.cfg.plan == PlanFit::R1 {
            let mismatch = wrap_angle(geo.theta(s_len) - (th_path - psi)).abs();
            cost += self.cfg.ranking.tangent_per_rad * mismatch;
            if mismatch > self.cfg.tangential_check.tolerance_rad {
                reject(
                    self,
                    RejectReason::TangentMismatch {
                        mismatch_rad: mismatch,
                    },
                );
                survives = false;
            }
        }
        if self.cfg.frechet.enabled {
            let step = self.cfg.frechet.step_m;
            let n = ((lookahead_m / step) - 1e-9).floor() as usize + 1;
            self.cand_path.clear();
            self.cand_path
                .extend_from_slice(&self.path_buf[..n.min(self.path_buf.len())]);
            self.cand_path.push(pl);
            geo.sample_into(step, obs.position, psi, &mut self.plan_buf);
            let excess = self.frechet.distance(&self.plan_buf, &self.cand_path) - cte_m.abs();
            cost += self.cfg.ranking.frechet_per_m * excess.max(0.0);
            if excess > self.cfg.frechet.max_excess_m {
                reject(self, RejectReason::Frechet { excess_m: excess });
                survives = false;
            }
        }
        Some((
            Candidate {
                lookahead_m,
                clothoid: commanded,
                target_world: [pl.x, pl.y],
                cost,
            },
            survives,
        ))
    }
}

/// The curvature bounds a candidate plan must respect at this speed.
#[derive(Debug, Clone, Copy)]
struct PlanLimits {
    /// Largest sharpness dκ/ds, 1/m²: the steer-rate and lateral-jerk limits.
    sharpness_max: f64,
    /// Largest end curvature, 1/m: the lateral-acceleration limit.
    kappa_end_max: f64,
}

impl ClothoidController {
    /// The candidate search: one plan per lookahead offset around `l_d` (within `clip`), the
    /// cheapest that survives the checks, else the cheapest of all; `None` when no plan fits.
    #[allow(clippy::too_many_arguments)]
    fn search(
        &mut self,
        obs: &Observation,
        s_c: f64,
        l_d: f64,
        clip: (f64, f64),
        kappa0: f64,
        limits: PlanLimits,
        cte_m: f64,
    ) -> Option<Candidate> {
        let longest = self
            .cfg
            .candidates
            .offsets_m
            .iter()
            .fold(0.0_f64, |m, o| m.max((l_d + o).clamp(clip.0, clip.1)));
        if self.cfg.frechet.enabled {
            self.sample_path(obs.road, s_c, longest);
        }
        let mut best: Option<Candidate> = None;
        let mut best_any: Option<Candidate> = None;
        let mut tried = [f64::NAN; 16];
        for i in 0..self.cfg.candidates.offsets_m.len() {
            let l_i = (l_d + self.cfg.candidates.offsets_m[i]).clamp(clip.0, clip.1);
            // Offsets clipped onto the same value are one candidate.
            if tried.iter().any(|t| (t - l_i).abs() < 1e-9) {
                continue;
            }
            tried[i % tried.len()] = l_i;
            let Some((cand, survives)) = self.evaluate(obs, s_c, l_i, kappa0, limits, cte_m) else {
                continue;
            };
            if survives && best.is_none_or(|b| cand.cost < b.cost) {
                best = Some(cand);
            }
            if best_any.is_none_or(|b| cand.cost < b.cost) {
                best_any = Some(cand);
            }
        }
        self.internals.no_survivor = best.is_none();
        best.or(best_any)
    }

    /// The curvature to steer by for the chosen plan (`kappa0` without one), held within the
    /// end-curvature limit and what full lock reaches.
    fn commanded_curvature(
        &self,
        obs: &Observation,
        s_c: f64,
        kappa0: f64,
        kappa_end_max: f64,
        chosen: Option<Candidate>,
    ) -> f64 {
        let v = obs.speed_mps;
        let va = v.abs().max(0.1);
        // Commanded curvature: R1, the plan's curvature a preview distance in, at most S/3 (see
        // `preview_s`); G1, its start curvature. Either is held within the correction budget
        // around the path curvature ahead.
        let kappa_reach = self
            .map
            .curvature_for(&self.cfg.tracking_point, v, self.cfg.limits.max_steer_rad)
            .abs();
        let mut kappa_cmd = kappa0;
        if let Some(c) = chosen {
            kappa_cmd = match self.cfg.plan {
                PlanFit::R1 => {
                    let preview_m = (va * self.cfg.preview_s).min(c.clothoid.length_m / 3.0);
                    kappa0 + c.clothoid.sharpness_1pm2 * preview_m
                }
                PlanFit::G1 => c.clothoid.kappa0_1pm,
            };
            let (lo, hi) = path_curvature_span(obs.road, s_c, c.lookahead_m);
            let w = self.cfg.clothoid_limits.correction_lat_accel_mps2 / (va * va);
            kappa_cmd = kappa_cmd.clamp(lo - w, hi + w);
        }
        let kappa_max = kappa_end_max.min(kappa_reach);
        kappa_cmd.clamp(-kappa_max, kappa_max)
    }
}

impl LateralController for ClothoidController {
    fn step(&mut self, obs: &Observation) -> Result<f64, ControlError> {
        obs.check_pose(obs.heading_rad)?;
        let headed = self.with_heading(obs)?;
        let predicted = self.predicted(&headed);
        let obs = &predicted;
        let v = obs.speed_mps;
        let pr = self
            .localiser
            .locate(obs.road, obs.position, obs.heading_rad);
        let (s_c, cte_m) = (pr.s_m, -pr.lateral_m);
        self.internals.rejected.clear();
        let (l_d, clip) = self.lookahead(obs, s_c, cte_m);

        let kappa0 = self.kappa0(obs);
        let va = v.abs().max(0.1);
        let limits = PlanLimits {
            sharpness_max: (self.cfg.limits.max_steer_rate_radps / (self.wheelbase_m * va))
                .min(self.cfg.clothoid_limits.jerk_max_mps3 / (va * va * va)),
            kappa_end_max: self.cfg.clothoid_limits.lat_accel_max_mps2 / (va * va),
        };
        let chosen = self.search(obs, s_c, l_d, clip, kappa0, limits, cte_m);
        let kappa_cmd = self.commanded_curvature(obs, s_c, kappa0, limits.kappa_end_max, chosen);
        // The R1 curvature state is the command itself, so it cannot wind up past the budget.
        self.kappa_state_1pm = Some(kappa_cmd);
        let point = self.cfg.tracking_point;
        self.update_trim(obs);
        let lookup = self.map.steer_for(&point, v, kappa_cmd + self.trim_1pm);
        let delta = if self.cfg.lead.enabled {
            self.lead.step(lookup.steer_rad, obs.steer_measured_rad)
        } else {
            lookup.steer_rad
        };
        let (out, steer_sat, rate_sat) =
            self.saturation
                .apply(delta, obs.steer_measured_rad, CONTROL_PERIOD_S);

        let it = &mut self.internals;
        it.cte_m = Some(cte_m);
        it.curvature_cmd_1pm = Some(kappa_cmd);
        it.curvature_trim_1pm = (self.cfg.curvature_trim_filter_s > 0.0).then_some(self.trim_1pm);
        it.lut_saturated = lookup.saturated;
        it.steer_saturated = steer_sat;
        it.rate_saturated = rate_sat;
        it.plan.clear();
        match chosen {
            Some(c) => {
                self.prev_lookahead_m = Some(c.lookahead_m);
                it.lookahead_m = Some(c.lookahead_m);
                it.lookahead_point = Some(c.target_world);
                c.clothoid
                    .sample_into(1.0, obs.position, obs.heading_rad, &mut self.plan_buf);
                it.plan.extend(self.plan_buf.iter().map(|p| [p.x, p.y]));
            }
            None => {
                it.lookahead_m = Some(l_d);
                it.lookahead_point = None;
            }
        }
        Ok(out)
    }

    fn internals(&self) -> &ControllerInternals {
        &self.internals
    }

    fn name(&self) -> &str {
        "clothoid"
    }
}
