//! What the model-based controllers (LQR, MPC) share: the linear model they design with (the
//! tractor's single-track model, or the articulated tractor-semitrailer model) and the steady
//! state they regulate about along the path.
//!
//! A steady state is a vector of channel values (heading error, steer, and the articulation
//! with the articulated model), each a kinematic part set by the path curvature κ plus a slip
//! part set by the lateral force the tyres carry: on a road banked by e that is the force of
//! κ_eff = κ − g·e/(√(1 + e²)·v²) (the bank's gravity carries the rest), as the clothoid
//! controller's sideslip feed-forward has it. The slip part is the linear model's, or with
//! `steady_state: lut` the steer and CG sideslip of the vehicle's measured table.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::articulated::{self, TrailerModel};
use super::lqr::{LqrWeights, SingleTrackModel};
use super::{ControlError, CurvatureToSteer, SteerLookup, invalid, non_negative};
use crate::road::{Road, wrap_angle};
use crate::units::G_MPS2;
use crate::vehicle::Point;

/// Where the steady state comes from: `model`, the linear model's own; `lut`, the steer and CG
/// sideslip of the vehicle's measured curvature-to-steer table (the scenario's `lut`), which
/// hold where the linear tyres no longer do (the articulation, which the table does not
/// record, stays the model's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SteadyStateSource {
    #[default]
    Model,
    Lut,
}

impl SteadyStateSource {
    pub(super) fn is_model(&self) -> bool {
        *self == Self::Model
    }
}

/// Stage weights on the trailer of the articulated model, per control period like
/// [`LqrWeights`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrailerWeights {
    /// On the trailer axle's lateral error e_y − (c₁ + e₂)·e_ψ + e₂·Γ (about its steady
    /// offtracking: the articulation's from the path's mean curvature over the trailer's length
    /// behind the tractor, the heading's from the curvature at the tractor's station), 1/m²;
    /// 0.3 [ENG]. Measured with the MPC (semitrailer, the LUT's steady state), trailer's margin
    /// on ISO 3888-1 at 35 km/h / the FHWA lane change at 80 km/h: 0 → +0.18 / −0.09 m,
    /// 0.3 → +0.18 / −0.07 m, 1 → +0.11 / −0.04 m, 3 → −0.05 / +0.003 m; no weight holds both.
    pub trailer_lateral_per_m2: f64,
    /// On Γ̇², s²/rad²; 1 [ENG] (0 … 3 changed the MPC's lane-change margins by ≤ 0.002 m).
    pub articulation_rate_s2_per_rad2: f64,
}

impl Default for TrailerWeights {
    fn default() -> Self {
        Self {
            trailer_lateral_per_m2: 0.3,
            articulation_rate_s2_per_rad2: 1.0,
        }
    }
}

impl TrailerWeights {
    pub(super) fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

pub(super) fn is_false(b: &bool) -> bool {
    !*b
}

/// Steady-state channels at most: heading error, steer, articulation.
pub(super) const MAX_CHANNELS: usize = 3;
/// Index of the articulation among the steady-state channels.
pub(super) const ARTICULATION_CHANNEL: usize = 2;

/// The speed the kinematic part of the steady state is taken at (its slip part is K·v²·κ,
/// 1e-5 of the kinematic part here).
const KINEMATIC_SPEED_MPS: f64 = 0.1;

/// A config's `articulated`, `trailer` and `trailer_weights` fit together.
pub(super) fn validate_trailer(
    articulated: bool,
    trailer: Option<&TrailerModel>,
    weights: &TrailerWeights,
) -> Result<(), ControlError> {
    match (trailer, articulated) {
        (Some(t), _) => t.validate()?,
        (None, true) => {
            return Err(invalid(
                "trailer",
                "`articulated` needs the trailer's model (a suite fills it in from a vehicle file with a trailer)",
            ));
        }
        (None, false) => {}
    }
    non_negative(
        "trailer_weights.trailer_lateral_per_m2",
        weights.trailer_lateral_per_m2,
    )?;
    non_negative(
        "trailer_weights.articulation_rate_s2_per_rad2",
        weights.articulation_rate_s2_per_rad2,
    )
}

/// The linear model a model-based controller designs with, and its stage weights.
#[derive(Debug, Clone, Copy)]
pub(super) struct DesignModel<'a> {
    pub model: &'a SingleTrackModel,
    /// The trailer, when the model is articulated.
    pub trailer: Option<&'a TrailerModel>,
    pub weights: &'a LqrWeights,
    pub trailer_weights: &'a TrailerWeights,
}

impl DesignModel<'_> {
    /// Continuous (A, B) of [e_y, ė_y, e_ψ, ė_ψ, (Γ, Γ̇,) δ] with the steer command as input, on
    /// a straight path, and the stage weight on that state per control period times `scale`.
    pub fn continuous(
        &self,
        speed_mps: f64,
        scale: f64,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>), ControlError> {
        let w = self.weights.state_weights().map(|x| x * scale);
        let Some(tr) = self.trailer else {
            let (a, b) = self.model.continuous(speed_mps);
            return Ok((a, b, DMatrix::from_diagonal(&DVector::from_row_slice(&w))));
        };
        let (a, b) = articulated::continuous(self.model, tr, speed_mps).ok_or_else(|| {
            invalid(
                "trailer",
                format!("singular articulated model at {speed_mps} m/s"),
            )
        })?;
        let tw = self.trailer_weights;
        let mut q = DMatrix::from_diagonal(&DVector::from_row_slice(&[
            w[0],
            w[1],
            w[2],
            w[3],
            0.0,
            tw.articulation_rate_s2_per_rad2 * scale,
            w[4],
        ]));
        let e2 = tr.axle_behind_hitch_m;
        let h =
            DVector::from_row_slice(&[1.0, 0.0, -(tr.hitch_behind_cg_m + e2), 0.0, e2, 0.0, 0.0]);
        q += &h * h.transpose() * (tw.trailer_lateral_per_m2 * scale);
        Ok((a, b, q))
    }

    /// The linear model's steady state per unit path curvature, per channel. Single-track: the
    /// steer from the whole vehicle's understeer gradient; articulated: the articulated
    /// model's own.
    pub fn steady_state_per_curvature(&self, speed_mps: f64) -> Result<Vec<f64>, ControlError> {
        let Some(tr) = self.trailer else {
            let (steer, heading) = self.model.steady_state(speed_mps, 1.0);
            return Ok(vec![heading, steer]);
        };
        let (heading, gamma, steer) = articulated::steady_state(self.model, tr, speed_mps, 1.0)
            .ok_or_else(|| {
                invalid(
                    "trailer",
                    format!("no articulated steady state at {speed_mps} m/s"),
                )
            })?;
        Ok(vec![heading, steer, gamma])
    }
}

/// The steady state along the path (see the module documentation).
pub(super) struct SteadyStates {
    /// The measured table, when the steady state is the LUT's, and the point it is read at.
    lut: Option<Arc<dyn CurvatureToSteer>>,
    cg: Point,
    /// The channels' kinematic part per unit curvature.
    kinematic: Vec<f64>,
    /// Tractor CG to trailer axle, m, when articulated: the length the articulation channel's
    /// curvature is averaged over.
    trailer_length_m: Option<f64>,
}

impl SteadyStates {
    pub fn new(
        model: &DesignModel,
        source: SteadyStateSource,
        lut: Option<Arc<dyn CurvatureToSteer>>,
    ) -> Result<Self, ControlError> {
        let lut = match source {
            SteadyStateSource::Model => None,
            SteadyStateSource::Lut => Some(lut.ok_or_else(|| {
                invalid(
                    "steady_state",
                    "`lut` needs the vehicle's curvature-to-steer table (the scenario's `lut`)",
                )
            })?),
        };
        Ok(Self {
            lut,
            cg: Point::Centreline {
                behind_steer_axle_m: model.model.cg_behind_steer_axle_m,
            },
            kinematic: model.steady_state_per_curvature(KINEMATIC_SPEED_MPS)?,
            trailer_length_m: model
                .trailer
                .map(|tr| tr.hitch_behind_cg_m + tr.axle_behind_hitch_m),
        })
    }

    /// The channel values at station `s_m` into `out`, with `sigma` the linear model's steady
    /// state per curvature at this speed; returns whether the table saturated.
    pub fn at(
        &self,
        road: &Road,
        speed_mps: f64,
        s_m: f64,
        sigma: &[f64],
        out: &mut [f64],
    ) -> bool {
        let shape = self.shape(road, speed_mps, s_m);
        let mut look = [NO_LOOKUP];
        if let Some(lut) = &self.lut {
            lut.steady_for_each(&self.cg, speed_mps, &[shape.kappa_eff()], &mut look);
        }
        self.assemble(&shape, sigma, look[0], out)
    }

    /// [`Self::at`] at every station of `stations`, into `out` (one row per station); the table
    /// finds its cells once for all of them. `scratch` holds the work between calls.
    pub fn along(
        &self,
        road: &Road,
        speed_mps: f64,
        stations: &[f64],
        sigma: &[f64],
        scratch: &mut SteadyScratch,
        out: &mut [[f64; MAX_CHANNELS]],
    ) -> bool {
        let SteadyScratch {
            shapes,
            kappa_eff,
            looks,
        } = scratch;
        shapes.clear();
        shapes.extend(stations.iter().map(|&s| self.shape(road, speed_mps, s)));
        looks.clear();
        looks.resize(stations.len(), NO_LOOKUP);
        if let Some(lut) = &self.lut {
            kappa_eff.clear();
            kappa_eff.extend(shapes.iter().map(RoadShape::kappa_eff));
            lut.steady_for_each(&self.cg, speed_mps, kappa_eff, looks);
        }
        let mut saturated = false;
        for ((shape, look), o) in shapes.iter().zip(looks.iter()).zip(out.iter_mut()) {
            saturated |= self.assemble(shape, sigma, *look, &mut o[..sigma.len()]);
        }
        saturated
    }

    /// What the steady state at station `s_m` reads off the road.
    fn shape(&self, road: &Road, speed_mps: f64, s_m: f64) -> RoadShape {
        let s_m = s_m.clamp(0.0, road.length_m());
        let (rp, e) = road.eval_plan_banked(s_m);
        let kappa = rp.curvature_1pm;
        // The trailer's articulation follows the curvature the combination has driven over,
        // not the curvature under the tractor: its channel takes the path's mean curvature over
        // the trailer's length behind (ψ(s) − ψ(s − L))/L, which on a constant curve is κ.
        let kappa_behind = match self.trailer_length_m {
            Some(l) if s_m > 1.0 => {
                let l = l.min(s_m);
                wrap_angle(rp.heading_rad - road.eval_plan(s_m - l).heading_rad) / l
            }
            _ => kappa,
        };
        RoadShape {
            kappa,
            bank_1pm: G_MPS2 * e / ((1.0 + e * e).sqrt() * speed_mps * speed_mps),
            kappa_behind,
        }
    }

    /// The channel values of one station from its road shape and, with the table, its lookup
    /// at κ_eff; returns whether the table saturated.
    fn assemble(
        &self,
        shape: &RoadShape,
        sigma: &[f64],
        look: (SteerLookup, Option<f64>),
        out: &mut [f64],
    ) -> bool {
        let RoadShape {
            kappa, bank_1pm, ..
        } = *shape;
        for (c, ((o, s), k)) in out.iter_mut().zip(sigma).zip(&self.kinematic).enumerate() {
            let kc = if c == ARTICULATION_CHANNEL {
                shape.kappa_behind
            } else {
                kappa
            };
            *o = k * kc + (s - k) * (kc - bank_1pm);
        }
        if self.lut.is_none() {
            return false;
        }
        let kappa_eff = shape.kappa_eff();
        let (steer, sideslip) = look;
        out[1] = steer.steer_rad + self.kinematic[1] * (kappa - kappa_eff);
        // The heading error of a body whose velocity runs along the path is minus its sideslip.
        if let Some(beta) = sideslip {
            out[0] = -beta + self.kinematic[0] * (kappa - kappa_eff);
        }
        steer.saturated
    }
}

/// A station's road data for its steady state: the path curvature, the part of it the bank
/// carries, g·e/(√(1 + e²)·v²), and the mean curvature over the trailer's length behind.
#[derive(Debug, Clone, Copy)]
pub(super) struct RoadShape {
    kappa: f64,
    bank_1pm: f64,
    kappa_behind: f64,
}

impl RoadShape {
    /// The curvature whose lateral force the tyres carry.
    fn kappa_eff(&self) -> f64 {
        self.kappa - self.bank_1pm
    }
}

/// Work buffers of [`SteadyStates::along`], kept by the controller so a step allocates nothing.
#[derive(Debug, Default)]
pub(super) struct SteadyScratch {
    shapes: Vec<RoadShape>,
    kappa_eff: Vec<f64>,
    looks: Vec<(SteerLookup, Option<f64>)>,
}

/// A lookup slot before the table fills it.
const NO_LOOKUP: (SteerLookup, Option<f64>) = (
    SteerLookup {
        steer_rad: 0.0,
        saturated: false,
    },
    None,
);
