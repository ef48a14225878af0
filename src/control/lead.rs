//! Lead filter C(s) = K·(τ_z·s + 1)/(τ_p·s + 1) discretised with Tustin at T_s
//! (docs/design/controller.md §8). Applied to the road-wheel angle.

/// Tustin lead filter state.
#[derive(Debug, Clone)]
pub struct LeadFilter {
    b0: f64,
    b1: f64,
    a1: f64,
    prev: Option<(f64, f64)>,
}

impl LeadFilter {
    /// `y_k = [K(τ_z·a + 1)·u_k + K(1 − τ_z·a)·u_{k−1} − (1 − τ_p·a)·y_{k−1}] / (τ_p·a + 1)`, a = 2/T_s.
    pub fn new(gain: f64, tau_zero_s: f64, tau_pole_s: f64, dt_s: f64) -> Self {
        let a = 2.0 / dt_s;
        let den = tau_pole_s * a + 1.0;
        Self {
            b0: gain * (tau_zero_s * a + 1.0) / den,
            b1: gain * (1.0 - tau_zero_s * a) / den,
            a1: (1.0 - tau_pole_s * a) / den,
            prev: None,
        }
    }

    /// Filter one sample. The first call seeds u_{−1} = y_{−1} = `initial` (the measured
    /// steer), so the filter does not kick at start-up.
    pub fn step(&mut self, u: f64, initial: f64) -> f64 {
        let (u1, y1) = self.prev.unwrap_or((initial, initial));
        let y = self.b0 * u + self.b1 * u1 - self.a1 * y1;
        self.prev = Some((u, y));
        y
    }

    /// Peak phase lead φ_m = asin((τ_z − τ_p)/(τ_z + τ_p)) at ω_m = 1/√(τ_z·τ_p), continuous time.
    pub fn peak_lead(tau_zero_s: f64, tau_pole_s: f64) -> (f64, f64) {
        (
            ((tau_zero_s - tau_pole_s) / (tau_zero_s + tau_pole_s)).asin(),
            1.0 / (tau_zero_s * tau_pole_s).sqrt(),
        )
    }
}
