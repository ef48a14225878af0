//! Truck tyre model: TMeasy-style load-dependent stiffnesses (docs/design/vehicle-physics.md §6.3,
//! Chrono `ChTMeasyTire::GuessTruck80Par`) with a combined-slip brush curve and a friction ellipse.
//!
//! Pure functions of slip, load and road friction; the plant adds relaxation and the wheel-spin ODE.

use serde::{Deserialize, Serialize};

use crate::units::G_MPS2;

/// One tyre (per tyre, not per dual pair). See `vehicles/README.md` for field sources.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreParams {
    /// Size designation, for reports only (e.g. "315/80R22.5").
    pub size: String,
    /// ISO 4209 load index; sets the nominal load p_n = 0.5·F_max(LI)
    /// (docs/design/vehicle-physics.md §6.3).
    pub load_index: u32,
    /// Effective rolling radius [m].
    pub radius_m: f64,
    /// Sidewall (section) height [m]; sets the carcass stiffness c_z = p_n/(0.16·h)
    /// (docs/design/vehicle-physics.md §6.3).
    pub section_height_m: f64,
    /// Inflation pressure over the load-index pressure; p_n scales with its 0.8th power
    /// (docs/design/vehicle-physics.md §6.3).
    pub inflation_ratio: f64,
    /// Spin inertia of tyre + rim [kg·m²].
    pub spin_inertia_kgm2: f64,
    /// Rolling-resistance coefficient f_r (moment f_r·F_z·R on the wheel)
    /// (docs/design/vehicle-physics.md §7).
    pub rolling_resistance: f64,
    /// Peak longitudinal over peak lateral friction (friction-ellipse aspect); 1 = circle.
    pub longitudinal_friction_ratio: f64,
}

/// ISO 4209 load index → maximum load [kg], for the truck range 120..=170.
const LOAD_INDEX_KG: [(u32, f64); 51] = [
    (120, 1400.0),
    (121, 1450.0),
    (122, 1500.0),
    (123, 1550.0),
    (124, 1600.0),
    (125, 1650.0),
    (126, 1700.0),
    (127, 1750.0),
    (128, 1800.0),
    (129, 1850.0),
    (130, 1900.0),
    (131, 1950.0),
    (132, 2000.0),
    (133, 2060.0),
    (134, 2120.0),
    (135, 2180.0),
    (136, 2240.0),
    (137, 2300.0),
    (138, 2360.0),
    (139, 2430.0),
    (140, 2500.0),
    (141, 2575.0),
    (142, 2650.0),
    (143, 2725.0),
    (144, 2800.0),
    (145, 2900.0),
    (146, 3000.0),
    (147, 3075.0),
    (148, 3150.0),
    (149, 3250.0),
    (150, 3350.0),
    (151, 3450.0),
    (152, 3550.0),
    (153, 3650.0),
    (154, 3750.0),
    (155, 3875.0),
    (156, 4000.0),
    (157, 4125.0),
    (158, 4250.0),
    (159, 4375.0),
    (160, 4500.0),
    (161, 4625.0),
    (162, 4750.0),
    (163, 4875.0),
    (164, 5000.0),
    (165, 5150.0),
    (166, 5300.0),
    (167, 5450.0),
    (168, 5600.0),
    (169, 5800.0),
    (170, 6000.0),
];

/// Maximum load of a load index [kg], `None` outside the truck range 120..=170.
pub fn load_index_max_kg(load_index: u32) -> Option<f64> {
    LOAD_INDEX_KG
        .iter()
        .find(|(li, _)| *li == load_index)
        .map(|(_, kg)| *kg)
}

/// y(F_z) = a·F_z + b·F_z², fitted through (p_n, y1) and (2p_n, y2) (TMeasy interpolation).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Quadratic {
    a: f64,
    b: f64,
}

impl Quadratic {
    fn through(pn: f64, y1: f64, y2: f64) -> Self {
        let b = (y2 - 2.0 * y1) / (2.0 * pn * pn);
        Self {
            a: (y1 - b * pn * pn) / pn,
            b,
        }
    }
    fn at(&self, fz: f64) -> f64 {
        (self.a * fz + self.b * fz * fz).max(0.0)
    }
}

/// Load-dependent characteristics derived once from [`TyreParams`] (per tyre).
#[derive(Debug, Clone, PartialEq)]
pub struct TyreModel {
    /// Nominal load p_n [N].
    pub nominal_load_n: f64,
    cornering: Quadratic,
    longitudinal: Quadratic,
    peak_lateral: Quadratic,
    /// Lateral carcass stiffness c_y = 0.8·c_z [N/m] (relaxation length σ = C/c_y).
    lateral_carcass_n_per_m: f64,
    /// Vertical carcass stiffness c_z [N/m].
    pub vertical_n_per_m: f64,
    mu_x_over_mu_y: f64,
}

/// Steady-state contact forces of one wheel position, contact frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreForce {
    /// Along the wheel heading in the road plane [N].
    pub long_n: f64,
    /// Lateral, + left [N].
    pub lat_n: f64,
}

impl TyreModel {
    /// Returns `None` if the load index is outside 120..=170 (validate() reports it first).
    pub fn new(p: &TyreParams) -> Option<Self> {
        let fmax_n = load_index_max_kg(p.load_index)? * G_MPS2;
        let pn = 0.5 * fmax_n * p.inflation_ratio.powf(0.8);
        let cz = pn / (0.16 * p.section_height_m);
        Some(Self {
            nominal_load_n: pn,
            cornering: Quadratic::through(pn, 5.948 * pn, 5.506 * 2.0 * pn),
            longitudinal: Quadratic::through(pn, 17.69 * pn, 13.80 * 2.0 * pn),
            peak_lateral: Quadratic::through(pn, 0.7725 * pn, 0.7305 * 2.0 * pn),
            lateral_carcass_n_per_m: 0.8 * cz,
            vertical_n_per_m: cz,
            mu_x_over_mu_y: p.longitudinal_friction_ratio,
        })
    }

    /// Scale the cornering stiffness at every load by `factor`.
    pub fn scale_cornering_stiffness(&mut self, factor: f64) {
        self.cornering.a *= factor;
        self.cornering.b *= factor;
    }

    /// Cornering stiffness dF_y/dα at α = 0 of one tyre at load `fz_n` [N/rad].
    pub fn cornering_stiffness_n_per_rad(&self, fz_n: f64) -> f64 {
        self.cornering.at(fz_n)
    }

    /// Longitudinal slip stiffness dF_x/dκ at κ = 0 of one tyre [N].
    pub fn slip_stiffness_n(&self, fz_n: f64) -> f64 {
        self.longitudinal.at(fz_n)
    }

    /// Peak lateral friction coefficient of one tyre, scaled so that it equals `mu_road` at the
    /// nominal load and keeps the tyre's load sensitivity elsewhere
    /// (docs/design/vehicle-physics.md §6.3 baseline choice).
    pub fn peak_mu(&self, fz_n: f64, mu_road: f64) -> f64 {
        let mu_tyre = |fz: f64| self.peak_lateral.at(fz) / fz;
        mu_road * mu_tyre(fz_n.max(1.0)) / mu_tyre(self.nominal_load_n)
    }

    /// Lateral relaxation length σ_y = C(F_z)/c_y [m] (docs/design/vehicle-physics.md §6.3 table).
    pub fn relaxation_length_m(&self, fz_n: f64) -> f64 {
        self.cornering_stiffness_n_per_rad(fz_n) / self.lateral_carcass_n_per_m
    }

    /// Steady-state forces of `n_tyres` identical tyres sharing `fz_n` (duals = 2: per-tyre load
    /// Fz/2, twice the per-tyre force), at slip ratio `kappa` and slip-angle tangent `tan_alpha`.
    ///
    /// Combined-slip brush curve (Pacejka, *Tire and Vehicle Dynamics*, section 3.2.5, theoretical
    /// slip): σ_x = κ/(1+κ), σ_y = tanα/(1+κ); with normalised slips ψ_i = C_i·σ_i/(μ_i·F_z) and
    /// ψ = |ψ|, F = μF_z·(ψ − ψ²/3 + ψ³/27) for ψ < 3, else μF_z, split along ψ. The forces
    /// stay inside the ellipse (F_x/μ_x F_z)² + (F_y/μ_y F_z)² ≤ 1; at small slip F_x = C_x κ,
    /// F_y = −C_y tanα. Sign: `kappa` > 0 drives forward, `tan_alpha` = v_y/|v_x| gives F_y < 0.
    pub fn steady_force(
        &self,
        n_tyres: f64,
        fz_n: f64,
        kappa: f64,
        tan_alpha: f64,
        mu_road: f64,
    ) -> TyreForce {
        if fz_n <= 0.0 || n_tyres <= 0.0 {
            return TyreForce {
                long_n: 0.0,
                lat_n: 0.0,
            };
        }
        let fz1 = fz_n / n_tyres;
        let mu_y = self.peak_mu(fz1, mu_road);
        let mu_x = mu_y * self.mu_x_over_mu_y;
        // Theoretical slip; 1 + κ floored so locked-wheel braking (κ → −1) stays finite.
        let den = (1.0 + kappa).max(0.05);
        let sx = kappa / den;
        let sy = tan_alpha / den;
        let px = self.slip_stiffness_n(fz1) * sx / (mu_x * fz1);
        let py = self.cornering_stiffness_n_per_rad(fz1) * sy / (mu_y * fz1);
        let psi = px.hypot(py);
        if psi < 1e-12 {
            return TyreForce {
                long_n: 0.0,
                lat_n: 0.0,
            };
        }
        let g = if psi < 3.0 {
            psi - psi * psi / 3.0 + psi * psi * psi / 27.0
        } else {
            1.0
        };
        TyreForce {
            long_n: n_tyres * mu_x * fz1 * g * px / psi,
            lat_n: -n_tyres * mu_y * fz1 * g * py / psi,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tyre_315() -> TyreModel {
        TyreModel::new(&TyreParams {
            size: "315/80R22.5".into(),
            load_index: 156,
            radius_m: 0.52,
            section_height_m: 0.252,
            inflation_ratio: 1.0,
            spin_inertia_kgm2: 10.0,
            rolling_resistance: 0.007,
            longitudinal_friction_ratio: 1.0,
        })
        .unwrap()
    }

    #[test]
    fn cornering_stiffness_matches_design_table_for_315_80() {
        // docs/design/vehicle-physics.md §6.3: 61.6 / 118.8 / 171.4 kN/rad at 10 / 20 / 30 kN.
        let t = tyre_315();
        for (fz, c) in [(10e3, 61.6e3), (20e3, 118.8e3), (30e3, 171.4e3)] {
            let got = t.cornering_stiffness_n_per_rad(fz);
            assert!((got - c).abs() / c < 0.002, "C({fz}) = {got}, table {c}");
        }
    }

    #[test]
    fn small_slip_force_equals_linear_stiffness() {
        let t = tyre_315();
        let f = t.steady_force(1.0, 20e3, 0.0, 1e-5, 0.85);
        let c = t.cornering_stiffness_n_per_rad(20e3);
        assert!((f.lat_n + c * 1e-5).abs() < 1e-3 * c * 1e-5);
        let f = t.steady_force(1.0, 20e3, 1e-5, 0.0, 0.85);
        assert!((f.long_n - t.slip_stiffness_n(20e3) * 1e-5).abs() / f.long_n < 1e-3);
    }

    #[test]
    fn force_saturates_at_mu_road_at_nominal_load() {
        let t = tyre_315();
        let fz = t.nominal_load_n;
        let f = t.steady_force(1.0, fz, 0.0, 1.0, 0.85);
        assert!((f.lat_n.abs() - 0.85 * fz).abs() < 1e-6 * fz);
        let f = t.steady_force(1.0, fz, 0.5, 0.0, 0.85);
        assert!((f.long_n - 0.85 * fz).abs() < 1e-6 * fz);
        // Load sensitivity: at twice the nominal load the peak coefficient is lower.
        assert!(t.peak_mu(2.0 * fz, 0.85) < 0.85);
    }

    #[test]
    fn combined_slip_stays_inside_friction_ellipse() {
        let t = tyre_315();
        let fz = 25e3;
        let mu = t.peak_mu(fz, 0.85);
        for k in [-0.5, -0.1, 0.0, 0.05, 0.2, 1.0] {
            for a in [-0.5, -0.05, 0.0, 0.02, 0.3] {
                let f = t.steady_force(1.0, fz, k, a, 0.85);
                let r = (f.long_n / (mu * fz)).hypot(f.lat_n / (mu * fz));
                assert!(r <= 1.0 + 1e-9, "κ {k} tanα {a}: {r}");
            }
        }
        // Driving force reduces the available lateral force.
        let pure = t.steady_force(1.0, fz, 0.0, 0.05, 0.85).lat_n.abs();
        let comb = t.steady_force(1.0, fz, 0.1, 0.05, 0.85).lat_n.abs();
        assert!(comb < pure);
    }

    #[test]
    fn duals_give_twice_the_single_force_at_the_per_tyre_load() {
        let t = tyre_315();
        let single = t.steady_force(1.0, 15e3, 0.01, 0.02, 0.85);
        let dual = t.steady_force(2.0, 30e3, 0.01, 0.02, 0.85);
        assert!((dual.lat_n - 2.0 * single.lat_n).abs() < 1e-9 * single.lat_n.abs());
        assert!((dual.long_n - 2.0 * single.long_n).abs() < 1e-9 * single.long_n.abs());
    }

    #[test]
    fn unknown_load_index_is_rejected() {
        assert!(load_index_max_kg(50).is_none());
        assert_eq!(load_index_max_kg(164), Some(5000.0));
    }
}
