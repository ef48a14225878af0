//! Lane lines a run is scored against, as lateral bounds from the reference path by station.
//!
//! A road whose path is the centre of one lane (every CSV road) has no corridor: the lane is
//! centred on the path, `±lane_width_m / 2`. A manoeuvre road whose path moves between lanes
//! (a lane change) carries fixed lane lines instead; scoring it against a lane that moves with
//! the path would flag the manoeuvre itself (measured: every tracking point of the FHWA lane
//! change at 80 km/h "departed" with the path-centred lane, tractor and trailer within
//! 0.65–0.98 m of the path).

use serde::Serialize;

use super::Centreline;

/// Allowed band of lateral offsets (+ left of the path), sampled along the path.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneCorridor {
    /// What the lines are, for results and reports.
    pub description: String,
    right_m: Vec<f64>,
    left_m: Vec<f64>,
}

/// A band's two edges at one station, lateral from the path (+ left), m; `right_m < left_m`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LaneBand {
    pub right_m: f64,
    pub left_m: f64,
}

impl LaneBand {
    /// One lane of this width centred on the path.
    pub fn centred(width_m: f64) -> Self {
        Self {
            right_m: -0.5 * width_m,
            left_m: 0.5 * width_m,
        }
    }

    /// Distance of a lateral offset inside the nearer edge, m (negative beyond it).
    pub fn margin_m(&self, lateral_m: f64) -> f64 {
        (self.left_m - lateral_m).min(lateral_m - self.right_m)
    }

    /// The edge nearer to a lateral offset (the one crossed, when beyond).
    pub fn nearer_edge_m(&self, lateral_m: f64) -> f64 {
        if self.left_m - lateral_m < lateral_m - self.right_m {
            self.left_m
        } else {
            self.right_m
        }
    }
}

impl LaneCorridor {
    /// Sample spacing along the path, m: well below a body corner's travel per 10 ms sample at
    /// highway speed (0.25 m), so the interpolated edge is the edge at the corner.
    pub const STEP_M: f64 = 0.25;

    /// Lane lines that are straight lines `y = const` of the frame a centreline was built in
    /// (the manoeuvre frame of a lane-change road, before placement). `band_y(x)` gives the
    /// allowed (right, left) `y` at manoeuvre `x`; each is turned into the offset along the
    /// path's left normal that reaches it, `(y_line − y_path) / cos ψ`.
    pub fn from_frame_lines(
        description: impl Into<String>,
        local: &Centreline,
        band_y: impl Fn(f64) -> (f64, f64),
    ) -> Self {
        let n = (local.length_m() / Self::STEP_M).ceil() as usize + 1;
        let (mut right_m, mut left_m) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let p = local.eval_plan(i as f64 * Self::STEP_M);
            // Lane-change paths stay within ~10° of +x; the floor only keeps the division finite.
            let cos = p.heading_rad.cos().max(0.1);
            let (yr, yl) = band_y(p.position.x);
            right_m.push((yr - p.position.y) / cos);
            left_m.push((yl - p.position.y) / cos);
        }
        Self {
            description: description.into(),
            right_m,
            left_m,
        }
    }

    /// The band at a station, linear between samples, held beyond the ends.
    pub fn band_at(&self, s_m: f64) -> LaneBand {
        let last = self.right_m.len() - 1;
        let u = (s_m / Self::STEP_M).clamp(0.0, last as f64);
        let i = (u.floor() as usize).min(last);
        let j = (i + 1).min(last);
        let t = u - i as f64;
        let lerp = |v: &[f64]| v[i] + (v[j] - v[i]) * t;
        LaneBand {
            right_m: lerp(&self.right_m),
            left_m: lerp(&self.left_m),
        }
    }
}
