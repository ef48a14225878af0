//! Dual-adaptive lookahead rate control (docs/design/controller.md §5): a CTE-driven target and
//! rate inside the class range, plus a proactive blend toward the next (tighter) class before its
//! boundary.

use serde::{Deserialize, Serialize};

use super::{ClassRanges, ControlError, SegmentClass, non_negative, positive};

/// Rate-control parameters (docs/design/controller.md §5, §10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RateControlConfig {
    /// Off: the lookahead sits at the class middle (or the fallback law) (ablation).
    pub enabled: bool,
    /// Off: reactive (CTE) part only, no anticipation of the next class.
    pub proactive: bool,
    /// CTE at which the reactive target reaches the bottom of the range, 0.20 m
    /// (docs/design/controller.md §5 [ENG]).
    pub e_sat_m: f64,
    /// Base rate r0, 0.5 m/s (docs/design/controller.md §5 [ENG]).
    pub r0_mps: f64,
    /// CTE rate gain k_e, 1 (docs/design/controller.md §5 [ENG]).
    pub k_e: f64,
    /// Proactive horizon T_pro, 2.0 s (docs/design/controller.md §5 [ENG]).
    pub t_pro_s: f64,
}

impl Default for RateControlConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            proactive: true,
            e_sat_m: 0.20,
            r0_mps: 0.5,
            k_e: 1.0,
            t_pro_s: 2.0,
        }
    }
}

impl RateControlConfig {
    pub(crate) fn validate(&self, prefix: &str) -> Result<(), ControlError> {
        positive(&format!("{prefix}.e_sat_m"), self.e_sat_m)?;
        positive(&format!("{prefix}.r0_mps"), self.r0_mps)?;
        non_negative(&format!("{prefix}.k_e"), self.k_e)?;
        positive(&format!("{prefix}.t_pro_s"), self.t_pro_s)
    }
}

/// What one rate-control step did, for logs and the rate/range tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateStep {
    pub lookahead_m: f64,
    /// Rate bound used this step, m/s.
    pub rate_mps: f64,
    /// Range the lookahead was clipped to (the union of two class ranges during a transition).
    pub range_m: (f64, f64),
    pub proactive: bool,
}

/// Lookahead state across steps.
#[derive(Debug, Clone)]
pub struct LookaheadRateControl {
    cfg: RateControlConfig,
    ranges: ClassRanges,
    lookahead_m: Option<f64>,
    active: Option<SegmentClass>,
    /// Class we are leaving while the lookahead is still outside the new class range.
    leaving: Option<SegmentClass>,
}

fn union(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0.min(b.0), a.1.max(b.1))
}

impl LookaheadRateControl {
    pub fn new(cfg: RateControlConfig, ranges: ClassRanges) -> Self {
        Self {
            cfg,
            ranges,
            lookahead_m: None,
            active: None,
            leaving: None,
        }
    }

    /// One step. `next` is the next class from the offline labels with the distance to its
    /// boundary. The first step starts at the reactive target.
    pub fn step(
        &mut self,
        class: SegmentClass,
        next: Option<(f64, SegmentClass)>,
        cte_m: f64,
        speed_mps: f64,
        dt_s: f64,
    ) -> RateStep {
        let cfg = self.cfg;
        let ranges = self.ranges;
        let range = ranges.range(class);
        let mid = |c| ranges.mid(c);
        let sat = (cte_m.abs() / cfg.e_sat_m).min(1.0);
        let target_e = range.1 - (range.1 - range.0) * sat;
        let Some(l) = self.lookahead_m else {
            self.lookahead_m = Some(target_e);
            self.active = Some(class);
            return RateStep {
                lookahead_m: target_e,
                rate_mps: 0.0,
                range_m: range,
                proactive: false,
            };
        };
        if let Some(prev) = self.active.filter(|&p| p != class) {
            self.leaving = Some(prev);
        }
        self.active = Some(class);
        if self.leaving.is_some() && l >= range.0 && l <= range.1 {
            self.leaving = None;
        }
        let v = speed_mps.abs().max(0.1);
        let mut target = target_e;
        let mut r_pro = 0.0;
        let mut clip = self
            .leaving
            .map_or(range, |c| union(range, ranges.range(c)));
        let mut proactive = false;
        if cfg.proactive {
            // Tightening ahead: blend toward the next class's middle before its boundary.
            if let Some((d_b, nc)) =
                next.filter(|&(d, nc)| mid(nc) < mid(class) && d < v * cfg.t_pro_s)
            {
                let lambda = 1.0 - d_b.max(0.0) / (v * cfg.t_pro_s);
                target = (1.0 - lambda) * target_e + lambda * mid(nc);
                r_pro = (mid(nc) - l).abs() / (d_b.max(0.0) / v).max(0.5);
                clip = union(clip, ranges.range(nc));
                proactive = true;
            } else if self.leaving.is_some_and(|c| mid(c) > mid(class)) {
                // The online class turned tighter before the offline boundary: arrive by it.
                let d_b = next
                    .filter(|&(_, nc)| nc == class)
                    .map_or(0.0, |(d, _)| d.max(0.0));
                r_pro = (mid(class) - l).abs() / (d_b / v).max(0.5);
                proactive = true;
            }
        }
        let rate = cfg.r0_mps * (1.0 + cfg.k_e * cte_m.abs() / cfg.e_sat_m) + r_pro;
        let step = rate * dt_s;
        let new_l = (l + (target - l).clamp(-step, step)).clamp(clip.0, clip.1);
        // The clip may only tighten the move, never make it faster than the rate.
        let new_l = new_l.clamp(l - step, l + step);
        self.lookahead_m = Some(new_l);
        RateStep {
            lookahead_m: new_l,
            rate_mps: rate,
            range_m: clip,
            proactive,
        }
    }
}
