//! Discrete Fréchet distance (Eiter–Mannila), as an iterative table with one reusable row
//! (controller.md §6): no recursion, no per-call allocation once warmed up.

use nalgebra::Point2;

/// Reusable workspace for [`DiscreteFrechet::distance`].
#[derive(Debug, Clone, Default)]
pub struct DiscreteFrechet {
    row: Vec<f64>,
}

impl DiscreteFrechet {
    /// δ_dF between polylines `u` and `v` (∞ when either is empty). Works on squared distances
    /// (max/min commute with the square root) and takes one root at the end.
    pub fn distance(&mut self, u: &[Point2<f64>], v: &[Point2<f64>]) -> f64 {
        if u.is_empty() || v.is_empty() {
            return f64::INFINITY;
        }
        let d2 = |a: &Point2<f64>, b: &Point2<f64>| (a - b).norm_squared();
        self.row.clear();
        // Row i = 0: ca(1, j) = max(ca(1, j−1), d(u1, vj)).
        let mut acc = 0.0_f64;
        for vj in v {
            acc = acc.max(d2(&u[0], vj));
            self.row.push(acc);
        }
        // Plain comparisons instead of f64::min/max: squared distances of finite points are
        // never NaN, and this keeps the serial chain along a row to bare minsd/maxsd.
        let min = |a: f64, b: f64| if a < b { a } else { b };
        let max = |a: f64, b: f64| if a > b { a } else { b };
        for ui in &u[1..] {
            // `diag` holds ca(i−1, j−1) while `left` holds ca(i, j−1).
            let mut diag = self.row[0];
            let mut left = max(diag, d2(ui, &v[0]));
            self.row[0] = left;
            for (cell, vj) in self.row[1..].iter_mut().zip(&v[1..]) {
                let up = *cell;
                left = max(min(min(up, diag), left), d2(ui, vj));
                diag = up;
                *cell = left;
            }
        }
        self.row[v.len() - 1].sqrt()
    }
}

/// One-off convenience for [`DiscreteFrechet::distance`].
pub fn discrete_frechet(u: &[Point2<f64>], v: &[Point2<f64>]) -> f64 {
    DiscreteFrechet::default().distance(u, v)
}
