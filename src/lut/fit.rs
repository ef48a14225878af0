//! Circle fits for steady-state paths (docs/design/controller.md §7.3 item 3).
//!
//! All fits centre the data first (subtract the mean): paths of radius 10²–10³ m sit far from
//! the origin, and the algebraic fits square the coordinates. The geometric Levenberg–Marquardt
//! refinement then minimises the true radial distances, seeded by the algebraic (Taubin) fit.

use nalgebra::{DMatrix, Matrix3, Point2, Vector3};

/// A fitted circle in the input frame, with the RMS of the radial residuals ‖p_i − c‖ − R.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    pub centre: Point2<f64>,
    pub radius_m: f64,
    pub rms_residual_m: f64,
}

/// Why a fit could not produce a circle (too few points, or collinear / degenerate data).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("a circle fit needs at least 3 points, got {0}")]
    TooFewPoints(usize),
    #[error("the points are collinear or degenerate: no finite circle fits them")]
    Degenerate,
}

/// The data shifted to its mean, which the algebraic fits need for conditioning.
struct Centred {
    mean: Point2<f64>,
    xy: Vec<(f64, f64)>,
}

impl Centred {
    fn new(points: &[Point2<f64>]) -> Result<Self, FitError> {
        if points.len() < 3 {
            return Err(FitError::TooFewPoints(points.len()));
        }
        let n = points.len() as f64;
        let mean = Point2::new(
            points.iter().map(|p| p.x).sum::<f64>() / n,
            points.iter().map(|p| p.y).sum::<f64>() / n,
        );
        let xy = points
            .iter()
            .map(|p| (p.x - mean.x, p.y - mean.y))
            .collect();
        Ok(Self { mean, xy })
    }

    /// The circle (centre in centred coordinates, radius) with its RMS radial residual in the input frame.
    fn circle(&self, a: f64, b: f64, r: f64) -> Result<Circle, FitError> {
        if !(a.is_finite() && b.is_finite() && r.is_finite() && r > 0.0) {
            return Err(FitError::Degenerate);
        }
        let ss: f64 = self
            .xy
            .iter()
            .map(|&(x, y)| ((x - a).hypot(y - b) - r).powi(2))
            .sum();
        Ok(Circle {
            centre: Point2::new(self.mean.x + a, self.mean.y + b),
            radius_m: r,
            rms_residual_m: (ss / self.xy.len() as f64).sqrt(),
        })
    }
}

/// Kåsa fit: linear least squares of [x y 1]·[D E F]ᵀ = −(x² + y²). Fast, biased low on short noisy arcs.
pub fn kasa(points: &[Point2<f64>]) -> Result<Circle, FitError> {
    let c = Centred::new(points)?;
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for &(x, y) in &c.xy {
        let row = Vector3::new(x, y, 1.0);
        ata += row * row.transpose();
        atb += row * (-(x * x + y * y));
    }
    let sol = ata.lu().solve(&atb).ok_or(FitError::Degenerate)?;
    let (a, b) = (-sol[0] / 2.0, -sol[1] / 2.0);
    c.circle(a, b, (a * a + b * b - sol[2]).sqrt())
}

/// Taubin fit by SVD (Chernov's "TaubinSVD"): minimise Σ(A·z + B·x + C·y + D)² subject to
/// 4A²·z̄ + B² + C² = 1 on centred data. Nearly unbiased; the default algebraic fit.
pub fn taubin(points: &[Point2<f64>]) -> Result<Circle, FitError> {
    let c = Centred::new(points)?;
    let n = c.xy.len();
    let z_mean = c.xy.iter().map(|&(x, y)| x * x + y * y).sum::<f64>() / n as f64;
    if z_mean <= 0.0 {
        return Err(FitError::Degenerate);
    }
    let z_scale = 2.0 * z_mean.sqrt();
    let m = DMatrix::from_fn(n, 3, |i, j| {
        let (x, y) = c.xy[i];
        match j {
            0 => (x * x + y * y - z_mean) / z_scale,
            1 => x,
            _ => y,
        }
    });
    let svd = m.svd(false, true);
    let v_t = svd.v_t.ok_or(FitError::Degenerate)?;
    // The right singular vector of the smallest singular value (nalgebra does not sort them).
    let k = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
        .ok_or(FitError::Degenerate)?;
    let (a0, b, cc) = (v_t[(k, 0)] / z_scale, v_t[(k, 1)], v_t[(k, 2)]);
    let d = -z_mean * a0;
    if a0 == 0.0 {
        return Err(FitError::Degenerate);
    }
    let (ca, cb) = (-b / (2.0 * a0), -cc / (2.0 * a0));
    let r = (b * b + cc * cc - 4.0 * a0 * d).sqrt() / (2.0 * a0.abs());
    c.circle(ca, cb, r)
}

/// Geometric fit: Levenberg–Marquardt on Σ(‖p_i − c‖ − R)², seeded by [`taubin`], on centred data.
pub fn geometric(points: &[Point2<f64>]) -> Result<Circle, FitError> {
    let seed = taubin(points)?;
    let c = Centred::new(points)?;
    let mut p = Vector3::new(
        seed.centre.x - c.mean.x,
        seed.centre.y - c.mean.y,
        seed.radius_m,
    );
    let cost = |p: &Vector3<f64>| -> f64 {
        c.xy.iter()
            .map(|&(x, y)| ((x - p[0]).hypot(y - p[1]) - p[2]).powi(2))
            .sum()
    };
    let mut f = cost(&p);
    let mut lambda = 1e-3;
    for _ in 0..100 {
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for &(x, y) in &c.xy {
            let (dx, dy) = (x - p[0], y - p[1]);
            let d = dx.hypot(dy);
            if d == 0.0 {
                continue;
            }
            let j = Vector3::new(-dx / d, -dy / d, -1.0);
            jtj += j * j.transpose();
            jtr += j * (d - p[2]);
        }
        let mut improved = false;
        while lambda < 1e12 {
            let mut a = jtj;
            for i in 0..3 {
                a[(i, i)] *= 1.0 + lambda;
            }
            let Some(step) = a.lu().solve(&(-jtr)) else {
                lambda *= 10.0;
                continue;
            };
            let trial = p + step;
            let f_trial = cost(&trial);
            if f_trial <= f {
                let converged = step.norm() <= 1e-12 * (1.0 + p.norm());
                p = trial;
                f = f_trial;
                lambda = (lambda / 10.0).max(1e-15);
                improved = !converged;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    c.circle(p[0], p[1], p[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arc(n: usize, radius: f64, centre: (f64, f64), span_rad: f64) -> Vec<Point2<f64>> {
        (0..n)
            .map(|i| {
                let t = span_rad * i as f64 / (n - 1) as f64;
                Point2::new(centre.0 + radius * t.cos(), centre.1 + radius * t.sin())
            })
            .collect()
    }

    #[test]
    fn two_points_are_rejected() {
        let pts = arc(2, 10.0, (0.0, 0.0), 1.0);
        assert_eq!(geometric(&pts), Err(FitError::TooFewPoints(2)));
    }

    #[test]
    fn exact_arc_gives_zero_residual() {
        let pts = arc(50, 80.0, (3.0, 4.0), 0.7);
        let c = geometric(&pts).unwrap();
        assert!((c.radius_m - 80.0).abs() < 1e-8);
        assert!(c.rms_residual_m < 1e-8);
    }
}
