//! The linear yaw-plane model of a tractor-semitrailer: the MPC's articulated option.
//!
//! Two rigid bodies pinned at the kingpin, constant forward speed u, small angles, linear axle
//! forces F = C·α (the classic three-degree-of-freedom articulated model, e.g. Ellis, *Vehicle
//! Dynamics*, 1969; Vlk, *Vehicle System Dynamics* 11, 1982). Tractor: lateral velocity v and yaw
//! rate r at its CG; articulation Γ = ψ_tractor − ψ_trailer and its rate. The hitch force is
//! eliminated between the two bodies' equations, which leaves M·[v̇, ṙ, Γ̈] = K·[v, r, Γ, Γ̇] + E·δ.
//! In the error coordinates of the single-track model (e_y, ė_y, e_ψ, ė_ψ at the tractor CG, with
//! v = ė_y − u·e_ψ and r = ė_ψ + u·κ) it adds Γ and Γ̇ to the state.

use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::lqr::SingleTrackModel;
use super::{ControlError, positive};
use crate::vehicle::VehicleParams;

/// The trailer's linear data and where it is coupled; `TrailerModel::from_vehicle` reads it off
/// a vehicle file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrailerModel {
    /// Laden trailer mass m₂ (tare + payload), kg.
    pub mass_kg: f64,
    /// Laden trailer yaw inertia about its CG, kg·m².
    pub yaw_inertia_kgm2: f64,
    /// Kingpin behind the tractor CG, c₁, m.
    pub hitch_behind_cg_m: f64,
    /// Trailer CG behind the kingpin, d₂, m.
    pub cg_behind_hitch_m: f64,
    /// Trailer axle behind the kingpin, e₂, m.
    pub axle_behind_hitch_m: f64,
    /// Trailer-axle cornering stiffness at its coupled static load (whole axle), N/rad.
    pub cornering_n_per_rad: f64,
}

impl TrailerModel {
    /// The trailer of a vehicle file, `None` without one.
    pub fn from_vehicle(p: &VehicleParams) -> Result<Option<Self>, crate::vehicle::VehicleError> {
        let lc = p.linear_constants()?;
        Ok(match (&p.trailer, lc.trailer_cornering_n_per_rad) {
            (Some(t), Some(ct)) => Some(Self {
                mass_kg: t.tare_kg + t.payload_kg,
                yaw_inertia_kgm2: t.inertia_kgm2.zz,
                hitch_behind_cg_m: p.kingpin_behind_steer_axle_m() - p.tractor.cg_x_m,
                cg_behind_hitch_m: t.cg_x_m,
                axle_behind_hitch_m: t.axle_x_m,
                cornering_n_per_rad: ct,
            }),
            _ => None,
        })
    }

    pub(super) fn validate(&self) -> Result<(), ControlError> {
        positive("trailer.mass_kg", self.mass_kg)?;
        positive("trailer.yaw_inertia_kgm2", self.yaw_inertia_kgm2)?;
        positive("trailer.cg_behind_hitch_m", self.cg_behind_hitch_m)?;
        positive("trailer.axle_behind_hitch_m", self.axle_behind_hitch_m)?;
        positive("trailer.cornering_n_per_rad", self.cornering_n_per_rad)?;
        if !self.hitch_behind_cg_m.is_finite() {
            return Err(super::invalid(
                "trailer.hitch_behind_cg_m",
                "must be finite",
            ));
        }
        Ok(())
    }
}

/// M, K (columns v, r, Γ, Γ̇) and E of M·[v̇, ṙ, Γ̈] = K·x + E·δ at forward speed u.
fn body_equations(
    t: &SingleTrackModel,
    tr: &TrailerModel,
    u: f64,
) -> (Matrix3<f64>, nalgebra::Matrix3x4<f64>, Vector3<f64>) {
    let (m1, i1, m2, i2) = (
        t.mass_kg,
        t.yaw_inertia_kgm2,
        tr.mass_kg,
        tr.yaw_inertia_kgm2,
    );
    let a1 = t.cg_behind_steer_axle_m;
    let b1 = t.wheelbase_m - a1;
    let (c1, d2, e2) = (
        tr.hitch_behind_cg_m,
        tr.cg_behind_hitch_m,
        tr.axle_behind_hitch_m,
    );
    let (cf, cr, ct) = (
        t.steer_cornering_n_per_rad,
        t.drive_cornering_n_per_rad,
        tr.cornering_n_per_rad,
    );
    // Axle forces as rows over [v, r, Γ, Γ̇] (and δ for the steer axle): F = −C·(lateral velocity
    // of the axle)/u, the trailer axle's velocity v − c₁r + uΓ − e₂(r − Γ̇) in the trailer frame.
    let ff = [-cf / u, -cf * a1 / u, 0.0, 0.0];
    let fr = [-cr / u, cr * b1 / u, 0.0, 0.0];
    let ft = [-ct / u, ct * (c1 + e2) / u, -ct, -ct * e2 / u];
    let mut k = nalgebra::Matrix3x4::zeros();
    for j in 0..4 {
        k[(0, j)] = ff[j] + fr[j] + ft[j];
        k[(1, j)] = a1 * ff[j] - b1 * fr[j] - c1 * ft[j];
        k[(2, j)] = -e2 * ft[j];
    }
    // The centripetal u·r terms of the two bodies' lateral accelerations.
    k[(0, 1)] -= (m1 + m2) * u;
    k[(1, 1)] += c1 * m2 * u;
    k[(2, 1)] += d2 * m2 * u;
    let m = Matrix3::new(
        m1 + m2,
        -m2 * (c1 + d2),
        m2 * d2,
        -c1 * m2,
        i1 + c1 * m2 * (c1 + d2),
        -c1 * m2 * d2,
        -d2 * m2,
        i2 + d2 * m2 * (c1 + d2),
        -(i2 + m2 * d2 * d2),
    );
    let e = Vector3::new(cf, a1 * cf, 0.0);
    (m, k, e)
}

/// Continuous (A, B) of [e_y, ė_y, e_ψ, ė_ψ, Γ, Γ̇, δ] with the steer command as input, on a
/// straight path (curvature enters the MPC through the steady state): the articulated body
/// equations plus the actuator lag. `None` when the mass matrix is singular.
pub fn continuous(
    t: &SingleTrackModel,
    tr: &TrailerModel,
    speed_mps: f64,
) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let u = speed_mps;
    let (m, k, e) = body_equations(t, tr, u);
    let m_inv = m.try_inverse()?;
    let (mk, me) = (m_inv * k, m_inv * e);
    // [v, r, Γ, Γ̇] from [e_y, ė_y, e_ψ, ė_ψ, Γ, Γ̇]: v = ė_y − u·e_ψ, r = ė_ψ.
    let mut to_body = nalgebra::Matrix4x6::zeros();
    to_body[(0, 1)] = 1.0;
    to_body[(0, 2)] = -u;
    to_body[(1, 3)] = 1.0;
    to_body[(2, 4)] = 1.0;
    to_body[(3, 5)] = 1.0;
    let acc = mk * to_body; // [v̇, ṙ, Γ̈] per error state
    let mut a = DMatrix::zeros(7, 7);
    a[(0, 1)] = 1.0;
    // ë_y = v̇ + u·ė_ψ.
    for j in 0..6 {
        a[(1, j)] = acc[(0, j)];
        a[(3, j)] = acc[(1, j)];
        a[(5, j)] = acc[(2, j)];
    }
    a[(1, 3)] += u;
    a[(1, 6)] = me[0];
    a[(3, 6)] = me[1];
    a[(5, 6)] = me[2];
    a[(2, 3)] = 1.0;
    a[(4, 5)] = 1.0;
    a[(6, 6)] = -1.0 / t.steer_lag_s;
    let mut b = DMatrix::zeros(7, 1);
    b[(6, 0)] = 1.0 / t.steer_lag_s;
    Some((a, b))
}

/// Steady state on a path of curvature κ at speed u: (e_ψ, Γ, δ) with r = u·κ, no
/// accelerations and no articulation rate. `None` when the equations are singular.
pub fn steady_state(
    t: &SingleTrackModel,
    tr: &TrailerModel,
    speed_mps: f64,
    curvature_1pm: f64,
) -> Option<(f64, f64, f64)> {
    let u = speed_mps;
    let (_, k, e) = body_equations(t, tr, u);
    // 0 = K·[v, uκ, Γ, 0] + E·δ: three equations in v, Γ, δ.
    let lhs = Matrix3::from_columns(&[k.column(0).into(), k.column(2).into(), e]);
    let rhs = -k.column(1) * (u * curvature_1pm);
    let x = lhs.try_inverse()? * rhs;
    Some((-x[0] / u, x[1], x[2]))
}
