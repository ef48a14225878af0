//! Discrete Fréchet distance (Eiter–Mannila), as an iterative table with one reusable row
//! (docs/design/controller.md §6): no recursion, no per-call allocation once warmed up.

use nalgebra::Point2;

/// Reusable workspace for [`DiscreteFrechet::distance`].
#[derive(Debug, Clone, Default)]
pub struct DiscreteFrechet {
    row: Vec<f64>,
}

fn d2(a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    (a - b).norm_squared()
}

// Plain comparisons instead of f64::min/max: squared distances of finite points are never
// NaN, and this keeps the serial chain along a row to bare minsd/maxsd.
fn min(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

fn max(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// Squared coupling distance of the greedy monotone walk from (0, 0) to (n−1, m−1): the cost of
/// one valid coupling, so an upper bound on δ_dF².
fn greedy_bound2(u: &[Point2<f64>], v: &[Point2<f64>]) -> f64 {
    let (mut i, mut j) = (0, 0);
    let mut acc = d2(&u[0], &v[0]);
    while i + 1 < u.len() || j + 1 < v.len() {
        let step = |di: usize, dj: usize| match (u.get(i + di), v.get(j + dj)) {
            (Some(a), Some(b)) => d2(a, b),
            _ => f64::INFINITY,
        };
        let (both, down, right) = (step(1, 1), step(1, 0), step(0, 1));
        let next = if both <= down && both <= right {
            (i += 1, j += 1, both).2
        } else if down <= right {
            (i += 1, down).1
        } else {
            (j += 1, right).1
        };
        acc = max(acc, next);
    }
    acc
}

impl DiscreteFrechet {
    /// A workspace for curves of up to `points` samples without allocating.
    pub fn with_capacity(points: usize) -> Self {
        Self {
            row: Vec::with_capacity(points),
        }
    }

    /// δ_dF between polylines `u` and `v` (∞ when either is empty). Works on squared distances
    /// (max/min commute with the square root) and takes one root at the end.
    ///
    /// Exact, but banded: an optimal coupling only visits cells with d ≤ δ_dF ≤ B, where B is
    /// the cost of a greedy coupling, so cells above B are never on it and each row is only
    /// evaluated over the run of cells reachable from the row above. For the controller's
    /// near-parallel plan and path this visits a narrow band around the diagonal instead of
    /// the whole n × m table.
    pub fn distance(&mut self, u: &[Point2<f64>], v: &[Point2<f64>]) -> f64 {
        if u.is_empty() || v.is_empty() {
            return f64::INFINITY;
        }
        let bound2 = greedy_bound2(u, v);
        let inf = f64::INFINITY;
        // Invariant: every cell outside the last evaluated run holds ∞.
        self.row.clear();
        self.row.resize(v.len(), inf);
        // Row 0: ca(0, j) = max(ca(0, j−1), d(u0, vj)).
        let (mut lo, mut hi) = (0, 0);
        let mut acc = 0.0_f64;
        for (cell, vj) in self.row.iter_mut().zip(v) {
            acc = max(acc, d2(&u[0], vj));
            if acc > bound2 {
                break;
            }
            *cell = acc;
        }
        while hi + 1 < v.len() && self.row[hi + 1] < inf {
            hi += 1;
        }
        for ui in &u[1..] {
            // `diag` holds ca(i−1, j−1) while `left` holds ca(i, j−1); left of `lo` all is ∞.
            let (mut diag, mut left) = (inf, inf);
            let (mut new_lo, mut new_hi) = (usize::MAX, 0);
            for j in lo..v.len() {
                let up = self.row[j];
                let pred = min(min(up, diag), left);
                let cell = if pred < inf {
                    let c = max(pred, d2(ui, &v[j]));
                    if c > bound2 { inf } else { c }
                } else {
                    inf
                };
                self.row[j] = cell;
                diag = up;
                left = cell;
                if cell < inf {
                    new_lo = new_lo.min(j);
                    new_hi = j;
                } else if j > hi {
                    // Beyond the row above only `left` can reach; it is ∞ from here on.
                    break;
                }
            }
            if new_lo == usize::MAX {
                // Unreachable in exact arithmetic (the greedy coupling stays within B).
                return bound2.sqrt();
            }
            (lo, hi) = (new_lo, new_hi);
        }
        let last = self.row[v.len() - 1];
        if last < inf {
            last.sqrt()
        } else {
            bound2.sqrt()
        }
    }
}

/// One-off convenience for [`DiscreteFrechet::distance`].
pub fn discrete_frechet(u: &[Point2<f64>], v: &[Point2<f64>]) -> f64 {
    DiscreteFrechet::default().distance(u, v)
}
