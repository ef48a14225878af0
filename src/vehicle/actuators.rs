//! Steering actuator and drive-force limits (docs/design/vehicle-physics.md §7).

use std::collections::VecDeque;

use super::params::{PowertrainParams, SteeringParams};

/// Road-wheel steering: angle limit → transport delay → free play → first-order lag with rate
/// limit (pattern of Autoware `SimModelDelaySteerAcc`).
#[derive(Debug, Clone)]
pub struct SteeringActuator {
    params: SteeringParams,
    delay_line: VecDeque<f64>,
    command_rad: f64,
    /// Demand after the free play: within ±free_play/2 of the delayed demand.
    engaged_rad: f64,
    angle_rad: f64,
}

impl SteeringActuator {
    pub fn new(params: &SteeringParams, dt_s: f64, initial_rad: f64) -> Self {
        let n = (params.delay_s / dt_s).round() as usize;
        let a = initial_rad.clamp(-params.max_angle_rad, params.max_angle_rad);
        Self {
            params: params.clone(),
            delay_line: std::iter::repeat_n(a, n).collect(),
            command_rad: a,
            engaged_rad: a,
            angle_rad: a,
        }
    }

    /// Latch a new road-wheel demand (held until the next call).
    pub fn set_command(&mut self, steer_rad: f64) {
        if steer_rad.is_finite() {
            self.command_rad =
                steer_rad.clamp(-self.params.max_angle_rad, self.params.max_angle_rad);
        }
    }

    /// Advance one physics step; returns the road-wheel angle.
    pub fn step(&mut self, dt_s: f64) -> f64 {
        self.delay_line.push_back(self.command_rad);
        let demand = self.delay_line.pop_front().unwrap_or(self.command_rad);
        let p = &self.params;
        let half_play = 0.5 * p.free_play_rad;
        self.engaged_rad = self
            .engaged_rad
            .clamp(demand - half_play, demand + half_play);
        let tau = p.lag_s.max(dt_s);
        let rate =
            ((self.engaged_rad - self.angle_rad) / tau).clamp(-p.max_rate_radps, p.max_rate_radps);
        self.angle_rad = (self.angle_rad + rate * dt_s).clamp(-p.max_angle_rad, p.max_angle_rad);
        self.angle_rad
    }

    pub fn angle_rad(&self) -> f64 {
        self.angle_rad
    }

    /// (left, right) road-wheel angles for a track `track_m` and wheelbase `wheelbase_m`.
    pub fn wheel_angles(&self, track_m: f64, wheelbase_m: f64) -> (f64, f64) {
        let d = self.angle_rad;
        if !self.params.ackermann || d.abs() < 1e-9 {
            return (d, d);
        }
        // Inner wheel on the side of the turn: cot δ_i = cot δ ∓ t/(2L).
        let half = 0.5 * track_m / wheelbase_m;
        let cot = 1.0 / d.tan();
        ((1.0 / (cot - half)).atan(), (1.0 / (cot + half)).atan())
    }
}

/// Drive force at the wheels after the power, force and traction caps:
/// F = min(F_cmd, η·P/max(v, 1 m/s), F_max, μ·F_z,drive).
pub fn capped_drive_force_n(
    p: &PowertrainParams,
    command_n: f64,
    speed_mps: f64,
    traction_limit_n: f64,
) -> f64 {
    command_n
        .max(0.0)
        .min(p.drive_force_limit_n(speed_mps))
        .min(traction_limit_n.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steering(delay_s: f64) -> SteeringParams {
        SteeringParams {
            ratio: 18.0,
            max_angle_rad: 0.55,
            max_rate_radps: 0.71,
            lag_s: 0.1,
            delay_s,
            ackermann: true,
            free_play_rad: 0.0,
        }
    }

    /// Angle after `t_s` of a step to `u` from 0, physics at 1 ms.
    fn step_response(p: &SteeringParams, u: f64, t_s: f64) -> f64 {
        let mut a = SteeringActuator::new(p, 0.001, 0.0);
        a.set_command(u);
        let mut angle = 0.0;
        for _ in 0..(t_s / 0.001).round() as usize {
            angle = a.step(0.001);
        }
        angle
    }

    #[test]
    fn a_slow_simulator_steering_is_a_pure_delay_then_a_first_order_lag() {
        // 0.24 s delay + 0.27 s lag, a common simulator default; rate limit out of the way.
        let p = SteeringParams {
            delay_s: 0.24,
            lag_s: 0.27,
            max_rate_radps: 10.0,
            ..steering(0.0)
        };
        assert_eq!(step_response(&p, 0.05, 0.24), 0.0);
        for t in [0.3, 0.51, 1.0] {
            // Explicit Euler at 1 ms against exp(−(t − d)/τ): within 0.5 % of the step.
            let exact = 0.05 * (1.0 - (-(t - 0.24) / 0.27_f64).exp());
            let got = step_response(&p, 0.05, t);
            assert!(
                (got - exact).abs() < 0.005 * 0.05,
                "t {t}: {got} vs {exact}"
            );
        }
    }

    #[test]
    fn free_play_swallows_small_reversals_and_offsets_larger_moves_by_half_of_it() {
        let p = SteeringParams {
            free_play_rad: 0.02,
            max_rate_radps: 10.0,
            ..steering(0.0)
        };
        // Inside the play the wheels stay where they are.
        assert_eq!(step_response(&p, 0.009, 2.0), 0.0);
        // Beyond it they settle half the play short of the demand.
        assert!((step_response(&p, 0.05, 2.0) - 0.04).abs() < 1e-6);
        let mut a = SteeringActuator::new(&p, 0.001, 0.0);
        a.set_command(0.05);
        for _ in 0..2000 {
            a.step(0.001);
        }
        // A reversal smaller than the play does not move them back.
        a.set_command(0.035);
        for _ in 0..2000 {
            a.step(0.001);
        }
        assert!((a.angle_rad() - 0.04).abs() < 1e-6);
    }

    #[test]
    fn steering_is_rate_limited_then_lags() {
        let mut a = SteeringActuator::new(&steering(0.0), 0.001, 0.0);
        a.set_command(0.5);
        for _ in 0..100 {
            a.step(0.001);
        }
        // Rate-limited ramp: 0.71 rad/s for 0.1 s.
        assert!((a.angle_rad() - 0.071).abs() < 1e-9);
        a.set_command(0.01);
        let before = a.angle_rad();
        a.step(0.001);
        assert!((before - a.angle_rad() - 0.001 * (before - 0.01) / 0.1).abs() < 1e-12);
    }

    #[test]
    fn steering_delay_holds_the_old_angle() {
        let mut a = SteeringActuator::new(&steering(0.05), 0.001, 0.0);
        a.set_command(0.1);
        for _ in 0..50 {
            assert_eq!(a.step(0.001), 0.0);
        }
        assert!(a.step(0.001) > 0.0);
    }

    #[test]
    fn ackermann_turns_the_inner_wheel_more() {
        let mut a = SteeringActuator::new(&steering(0.0), 0.001, 0.2);
        a.set_command(0.2);
        let (l, r) = a.wheel_angles(2.0, 3.5);
        assert!(l > 0.2 && r < 0.2);
    }

    #[test]
    fn drive_force_is_capped_by_power_force_and_traction() {
        let p = PowertrainParams {
            max_power_w: 225e3,
            efficiency: 0.9,
            max_drive_force_n: 80e3,
        };
        assert!((capped_drive_force_n(&p, 1e6, 20.0, 1e6) - 0.9 * 225e3 / 20.0).abs() < 1e-9);
        assert_eq!(capped_drive_force_n(&p, 1e6, 0.0, 1e6), 80e3);
        assert_eq!(capped_drive_force_n(&p, 1e6, 0.0, 5e3), 5e3);
        assert_eq!(capped_drive_force_n(&p, -5.0, 10.0, 1e6), 0.0);
    }
}
