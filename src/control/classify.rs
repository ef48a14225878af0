//! Segment classification by polynomial curvature estimation (docs/design/controller.md §4): online
//! over the window ahead of the vehicle, and offline along the whole route for boundaries and the
//! next class.

use serde::{Deserialize, Serialize};

use super::{ControlError, SegmentClass, invalid, non_negative, positive};
use std::collections::VecDeque;

use crate::road::{PlanPoint, Road};

/// Lookahead range per class, [lo, hi] in m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassRanges {
    /// Straight: 11–13 m [PUB].
    pub straight_m: [f64; 2],
    /// Moderate curve: 8–10 m [PUB].
    pub moderate_m: [f64; 2],
    /// Tight curve: 6–7 m [PUB].
    pub tight_m: [f64; 2],
}

impl Default for ClassRanges {
    fn default() -> Self {
        Self {
            straight_m: [11.0, 13.0],
            moderate_m: [8.0, 10.0],
            tight_m: [6.0, 7.0],
        }
    }
}

impl ClassRanges {
    pub fn range(&self, class: SegmentClass) -> (f64, f64) {
        let r = match class {
            SegmentClass::Straight => self.straight_m,
            SegmentClass::Moderate => self.moderate_m,
            SegmentClass::Tight => self.tight_m,
        };
        (r[0], r[1])
    }

    pub fn mid(&self, class: SegmentClass) -> f64 {
        let (lo, hi) = self.range(class);
        0.5 * (lo + hi)
    }

    pub(crate) fn validate(&self, prefix: &str) -> Result<(), ControlError> {
        for (name, r) in [
            ("straight_m", self.straight_m),
            ("moderate_m", self.moderate_m),
            ("tight_m", self.tight_m),
        ] {
            let field = format!("{prefix}.{name}");
            positive(&field, r[0])?;
            if !(r[1].is_finite() && r[1] >= r[0]) {
                return Err(invalid(
                    &field,
                    format!("empty range [{}, {}] m: need lo ≤ hi", r[0], r[1]),
                ));
            }
        }
        Ok(())
    }
}

/// Classification parameters (docs/design/controller.md §4, §10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClassificationConfig {
    /// Off: one lookahead range from the fallback law (docs/design/controller.md §3.3), no classes
    /// (ablation).
    pub enabled: bool,
    /// κ1: below it a segment is straight, 0.0007 1/m (R > 1430 m)
    /// (docs/design/controller.md §4 [ENG]).
    pub kappa_straight_1pm: f64,
    /// κ2: at or above it a segment is tight, 0.0025 1/m (R ≤ 400 m)
    /// (docs/design/controller.md §4 [ENG]).
    pub kappa_tight_1pm: f64,
    /// Relative hysteresis on both thresholds, 0.15 (docs/design/controller.md §4 [ENG]).
    pub hysteresis: f64,
    /// Minimum time in a class before the next change, 0.5 s (docs/design/controller.md §4 [ENG]).
    pub dwell_s: f64,
    /// Window length W = max(window_min_m, window_time_s·v): 40 m
    /// (docs/design/controller.md §4 [ENG]).
    pub window_min_m: f64,
    /// 3 s (docs/design/controller.md §4 [ENG]).
    pub window_time_s: f64,
    /// Fit point spacing, 1 m (docs/design/controller.md §4 [ENG]).
    pub fit_spacing_m: f64,
    /// Fit a quintic instead of a cubic above this heading change in a window, 30°
    /// (docs/design/controller.md §4 [ENG]).
    pub quintic_above_rad: f64,
    /// Chain a new window when the heading change reaches this, 60° [ENG]: keeps y(x) single-valued on hairpins.
    pub chain_above_rad: f64,
    /// Offline labels: centred window length around each station, 20 m [ENG].
    pub offline_window_m: f64,
    /// Offline labels: station step, 2 m [ENG].
    pub offline_step_m: f64,
    /// Use the offline labels for the next class and its boundary (proactive lookahead,
    /// docs/design/controller.md §4.5).
    pub precompute: bool,
    pub ranges: ClassRanges,
}

impl Default for ClassificationConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            kappa_straight_1pm: 0.0007,
            kappa_tight_1pm: 0.0025,
            hysteresis: 0.15,
            dwell_s: 0.5,
            window_min_m: 40.0,
            window_time_s: 3.0,
            fit_spacing_m: 1.0,
            quintic_above_rad: 30f64.to_radians(),
            chain_above_rad: 60f64.to_radians(),
            offline_window_m: 20.0,
            offline_step_m: 2.0,
            precompute: true,
            ranges: ClassRanges::default(),
        }
    }
}

impl ClassificationConfig {
    pub(crate) fn validate(&self, prefix: &str) -> Result<(), ControlError> {
        let f = |n: &str| format!("{prefix}.{n}");
        positive(&f("kappa_straight_1pm"), self.kappa_straight_1pm)?;
        if !(self.kappa_tight_1pm > self.kappa_straight_1pm) {
            return Err(invalid(
                &f("kappa_tight_1pm"),
                "must exceed kappa_straight_1pm",
            ));
        }
        if !(0.0..1.0).contains(&self.hysteresis) {
            return Err(invalid(
                &f("hysteresis"),
                format!("must be in [0, 1), got {}", self.hysteresis),
            ));
        }
        non_negative(&f("dwell_s"), self.dwell_s)?;
        positive(&f("window_min_m"), self.window_min_m)?;
        non_negative(&f("window_time_s"), self.window_time_s)?;
        positive(&f("fit_spacing_m"), self.fit_spacing_m)?;
        positive(&f("quintic_above_rad"), self.quintic_above_rad)?;
        positive(&f("chain_above_rad"), self.chain_above_rad)?;
        positive(&f("offline_window_m"), self.offline_window_m)?;
        positive(&f("offline_step_m"), self.offline_step_m)?;
        self.ranges.validate(&f("ranges"))
    }

    /// Class of a curvature statistic, with hysteresis relative to `current`: moving to a
    /// tighter class needs the threshold ×(1 + h), moving back needs ×(1 − h).
    pub fn class_of(&self, kappa_hat: f64, current: Option<SegmentClass>) -> SegmentClass {
        let rank = |c: SegmentClass| match c {
            SegmentClass::Straight => 0,
            SegmentClass::Moderate => 1,
            SegmentClass::Tight => 2,
        };
        let cur = current.map(rank);
        let threshold = |k: f64, level: i32| match cur {
            Some(r) if r >= level => k * (1.0 - self.hysteresis),
            Some(_) => k * (1.0 + self.hysteresis),
            None => k,
        };
        if kappa_hat >= threshold(self.kappa_tight_1pm, 2) {
            SegmentClass::Tight
        } else if kappa_hat >= threshold(self.kappa_straight_1pm, 1) {
            SegmentClass::Moderate
        } else {
            SegmentClass::Straight
        }
    }
}

/// Least-squares polynomial curvature estimate over a stretch of road, with reusable buffers.
#[derive(Debug, Clone, Default)]
pub struct CurvatureEstimator {
    xs: Vec<f64>,
    ys: Vec<f64>,
    grid: GridCache,
}

/// Road points on the absolute grid s = k·spacing, kept while the window slides over them: the
/// online window moves a quarter metre per control step, so each step evaluates about one new
/// point instead of the whole window.
#[derive(Debug, Clone, Default)]
struct GridCache {
    /// Spacing the points were computed for.
    spacing_bits: u64,
    first: i64,
    points: VecDeque<PlanPoint>,
}

impl GridCache {
    const CAPACITY: usize = 1024;

    /// Drop the points unless they belong to this road and spacing (one evaluation: the
    /// estimator may be handed another road at any call).
    fn revalidate(&mut self, road: &Road, spacing_m: f64) {
        let same = self.spacing_bits == spacing_m.to_bits()
            && self
                .points
                .front()
                .is_some_and(|p| *p == road.eval_plan(self.first as f64 * spacing_m));
        if !same {
            self.spacing_bits = spacing_m.to_bits();
            self.points.clear();
        }
    }

    fn point(&mut self, road: &Road, k: i64, spacing_m: f64) -> PlanPoint {
        let end = self.first + self.points.len() as i64;
        if self.points.is_empty() || k < self.first || k > end {
            self.first = k;
            self.points.clear();
        }
        let i = k - self.first;
        if let Some(p) = self.points.get(i as usize) {
            return *p;
        }
        let p = road.eval_plan(k as f64 * spacing_m);
        self.points.push_back(p);
        if self.points.len() > Self::CAPACITY {
            self.points.pop_front();
            self.first += 1;
        }
        p
    }
}

impl CurvatureEstimator {
    /// κ̂ = max |κ(x)| of the fitted cubic/quintic over [s0, s0 + length], sampled at s0, on the
    /// absolute grid k·`cfg.fit_spacing_m` inside, and at the end; windows are chained at
    /// `cfg.chain_above_rad` of heading change.
    pub fn max_abs_curvature(
        &mut self,
        road: &Road,
        s0_m: f64,
        length_m: f64,
        cfg: &ClassificationConfig,
    ) -> f64 {
        let spacing = cfg.fit_spacing_m;
        self.grid.revalidate(road, spacing);
        let s_end = (s0_m + length_m).min(road.length_m());
        let mut start = s0_m.clamp(0.0, road.length_m());
        let mut kappa_hat: f64 = 0.0;
        while start < s_end - 1e-9 {
            let origin = road.eval_plan(start);
            let (sh, ch) = origin.heading_rad.sin_cos();
            self.xs.clear();
            self.ys.clear();
            let mut s = start;
            let mut rp = origin;
            // Next grid index strictly after `start`.
            let mut k = (start / spacing).floor() as i64 + 1;
            if k as f64 * spacing - start < 1e-9 {
                k += 1;
            }
            let mut dtheta_max: f64 = 0.0;
            loop {
                let dtheta = (rp.heading_rad - origin.heading_rad).abs();
                if dtheta > cfg.chain_above_rad && self.xs.len() >= 6 {
                    break;
                }
                dtheta_max = dtheta_max.max(dtheta);
                let d = rp.position - origin.position;
                self.xs.push(ch * d.x + sh * d.y);
                self.ys.push(-sh * d.x + ch * d.y);
                if s >= s_end - 1e-9 {
                    break;
                }
                let s_grid = k as f64 * spacing;
                if s_grid < s_end - 1e-9 {
                    s = s_grid;
                    rp = self.grid.point(road, k, spacing);
                    k += 1;
                } else {
                    s = s_end;
                    rp = road.eval_plan(s_end);
                }
            }
            let degree = if dtheta_max > cfg.quintic_above_rad {
                5
            } else {
                3
            };
            kappa_hat = kappa_hat.max(self.fit_max_curvature(degree, road, start, s));
            // The next window starts where this one stopped.
            if s <= start {
                break;
            }
            start = s;
        }
        kappa_hat
    }

    fn fit_max_curvature(&self, degree: usize, road: &Road, s_a: f64, s_b: f64) -> f64 {
        let n = self.xs.len();
        if n < degree + 2 {
            // Too few points for a fit (road end): fall back to the road's own curvature.
            return road
                .eval_plan(s_a)
                .curvature_1pm
                .abs()
                .max(road.eval_plan(s_b).curvature_1pm.abs());
        }
        let scale = self
            .xs
            .iter()
            .fold(0.0_f64, |m, x| m.max(x.abs()))
            .max(1e-9);
        let m = degree + 1;
        // Normal equations in t = x/scale.
        let mut a = [[0.0_f64; 7]; 6];
        for (&x, &y) in self.xs.iter().zip(self.ys.iter()) {
            let t = x / scale;
            let mut pw = [1.0_f64; 11];
            for k in 1..2 * m - 1 {
                pw[k] = pw[k - 1] * t;
            }
            for (r, row) in a.iter_mut().enumerate().take(m) {
                for (c, cell) in row.iter_mut().enumerate().take(m) {
                    *cell += pw[r + c];
                }
                row[6] += pw[r] * y;
            }
        }
        let Some(b) = solve_normal(&mut a, m) else {
            return road.eval_plan(s_a).curvature_1pm.abs();
        };
        self.xs
            .iter()
            .map(|&x| {
                let t = x / scale;
                let (mut d1, mut d2, mut pw) = (0.0, 0.0, 1.0);
                // d1 = Σ k·b_k·t^(k−1), d2 = Σ k(k−1)·b_k·t^(k−2), built up with one running power.
                for k in 1..m {
                    d1 += k as f64 * b[k] * pw;
                    if k + 1 < m {
                        d2 += ((k + 1) * k) as f64 * b[k + 1] * pw;
                    }
                    pw *= t;
                }
                let (yp, ypp) = (d1 / scale, d2 / (scale * scale));
                let q = 1.0 + yp * yp;
                (ypp / (q * q.sqrt())).abs()
            })
            .fold(0.0, f64::max)
    }
}

/// Gaussian elimination with partial pivoting on the augmented m×(m+1) system in `a` (column 6 = rhs).
fn solve_normal(a: &mut [[f64; 7]; 6], m: usize) -> Option<[f64; 6]> {
    for col in 0..m {
        let piv = (col..m).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, piv);
        for r in col + 1..m {
            let f = a[r][col] / a[col][col];
            for c in col..m {
                a[r][c] -= f * a[col][c];
            }
            a[r][6] -= f * a[col][6];
        }
    }
    let mut x = [0.0; 6];
    for r in (0..m).rev() {
        let mut acc = a[r][6];
        for c in r + 1..m {
            acc -= a[r][c] * x[c];
        }
        x[r] = acc / a[r][r];
    }
    Some(x)
}

/// Offline class labels along a route: runs of constant class starting at `start_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct OfflineClasses {
    pub runs: Vec<(f64, SegmentClass)>,
}

impl OfflineClasses {
    /// Label every `offline_step_m` with a centred window, hysteresis applied along s.
    pub fn compute(road: &Road, cfg: &ClassificationConfig, est: &mut CurvatureEstimator) -> Self {
        let mut runs: Vec<(f64, SegmentClass)> = Vec::new();
        let n = (road.length_m() / cfg.offline_step_m).ceil() as usize;
        let mut current = None;
        for i in 0..=n {
            let s = (i as f64 * cfg.offline_step_m).min(road.length_m());
            let lo = (s - 0.5 * cfg.offline_window_m).max(0.0);
            let k = est.max_abs_curvature(road, lo, cfg.offline_window_m, cfg);
            let c = cfg.class_of(k, current);
            if current != Some(c) {
                runs.push((s, c));
                current = Some(c);
            }
        }
        Self { runs }
    }

    pub fn class_at(&self, s_m: f64) -> SegmentClass {
        let i = self.runs.partition_point(|r| r.0 <= s_m).saturating_sub(1);
        self.runs.get(i).map_or(SegmentClass::Straight, |r| r.1)
    }

    /// First run after `s_m` whose class differs from `than`: (distance ahead, class).
    pub fn next_different(&self, s_m: f64, than: SegmentClass) -> Option<(f64, SegmentClass)> {
        let i = self.runs.partition_point(|r| r.0 <= s_m);
        self.runs[i..]
            .iter()
            .find(|r| r.1 != than)
            .map(|r| (r.0 - s_m, r.1))
    }
}

/// Online classifier with hysteresis and dwell, plus the offline table for the road in use.
#[derive(Debug, Clone)]
pub struct SegmentClassifier {
    cfg: ClassificationConfig,
    est: CurvatureEstimator,
    current: Option<SegmentClass>,
    since_change_s: f64,
    offline: Option<(usize, OfflineClasses)>,
    /// Last κ̂ seen, for logs and tests.
    pub kappa_hat_1pm: f64,
}

impl SegmentClassifier {
    pub fn new(cfg: ClassificationConfig) -> Self {
        Self {
            cfg,
            est: CurvatureEstimator::default(),
            current: None,
            since_change_s: 0.0,
            offline: None,
            kappa_hat_1pm: 0.0,
        }
    }

    /// Classify the window ahead of `s_m`; returns the active class after hysteresis and dwell.
    pub fn update(&mut self, road: &Road, s_m: f64, speed_mps: f64, dt_s: f64) -> SegmentClass {
        let window = self
            .cfg
            .window_min_m
            .max(self.cfg.window_time_s * speed_mps.abs());
        self.kappa_hat_1pm = self.est.max_abs_curvature(road, s_m, window, &self.cfg);
        let raw = self.cfg.class_of(self.kappa_hat_1pm, self.current);
        self.since_change_s += dt_s;
        match self.current {
            Some(c) if c == raw || self.since_change_s < self.cfg.dwell_s => c,
            _ => {
                self.current = Some(raw);
                self.since_change_s = 0.0;
                raw
            }
        }
    }

    /// Next class ahead from the offline labels (computed on first use for each road) and the
    /// distance to its boundary; `None` when precompute is off or nothing differs ahead.
    pub fn next_class(
        &mut self,
        road: &Road,
        s_m: f64,
        than: SegmentClass,
    ) -> Option<(f64, SegmentClass)> {
        if !self.cfg.precompute {
            return None;
        }
        let key = road as *const Road as usize ^ road.length_m().to_bits() as usize;
        if self.offline.as_ref().is_none_or(|(k, _)| *k != key) {
            self.offline = Some((key, OfflineClasses::compute(road, &self.cfg, &mut self.est)));
        }
        self.offline
            .as_ref()
            .and_then(|(_, o)| o.next_different(s_m, than))
    }
}
