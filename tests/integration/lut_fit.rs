//! Circle fits used for the LUT (docs/design/controller.md §7.3 item 3) and their test vector
//! (docs/design/controller.md §11).

use nalgebra::Point2;
use truckbench::lut::fit;

/// SplitMix64 → uniform → Box–Muller: deterministic Gaussian noise without a rand dependency.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn gaussian(&mut self, sigma: f64) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

fn arc(
    n: usize,
    radius: f64,
    centre: (f64, f64),
    start_rad: f64,
    span_rad: f64,
) -> Vec<Point2<f64>> {
    (0..n)
        .map(|i| {
            let t = start_rad + span_rad * i as f64 / (n - 1) as f64;
            Point2::new(centre.0 + radius * t.cos(), centre.1 + radius * t.sin())
        })
        .collect()
}

#[test]
fn kasa_and_taubin_recover_the_controller_md_vector_to_a_micrometre() {
    // 61 points on a 60° arc of radius 250 m about (10, −5) (docs/design/controller.md §11).
    let pts = arc(61, 250.0, (10.0, -5.0), 0.3, 60_f64.to_radians());
    for (name, c) in [
        ("kasa", fit::kasa(&pts).unwrap()),
        ("taubin", fit::taubin(&pts).unwrap()),
        ("geometric", fit::geometric(&pts).unwrap()),
    ] {
        assert!(
            (c.radius_m - 250.0).abs() < 1e-6,
            "{name}: R = {}",
            c.radius_m
        );
        assert!(
            (c.centre.x - 10.0).abs() < 1e-6,
            "{name}: x = {}",
            c.centre.x
        );
        assert!(
            (c.centre.y + 5.0).abs() < 1e-6,
            "{name}: y = {}",
            c.centre.y
        );
        assert!(
            c.rms_residual_m < 1e-6,
            "{name}: rms = {}",
            c.rms_residual_m
        );
    }
}

#[test]
fn geometric_fit_on_noisy_quarter_arcs_is_within_a_tenth_of_a_percent() {
    let mut noise = Noise(42);
    for &radius in &[25.0, 60.0, 150.0, 400.0, 1000.0] {
        // 90° of arc sampled every ~0.5 m (as logged), far from the origin like a real run.
        let n = ((radius * std::f64::consts::FRAC_PI_2 / 0.5) as usize).max(100);
        let centre = (3000.0, -1500.0);
        let mut pts = arc(n, radius, centre, 1.0, std::f64::consts::FRAC_PI_2);
        for p in &mut pts {
            p.x += noise.gaussian(0.01);
            p.y += noise.gaussian(0.01);
        }
        let c = fit::geometric(&pts).unwrap();
        let rel = (c.radius_m - radius).abs() / radius;
        assert!(
            rel < 1e-3,
            "R = {radius}: fitted {} (rel {rel:.2e})",
            c.radius_m
        );
        // The residual is the noise, not model error: ≈ σ = 1 cm.
        assert!(
            (c.rms_residual_m - 0.01).abs() < 0.002,
            "R = {radius}: rms {}",
            c.rms_residual_m
        );
    }
}

#[test]
fn kasa_is_biased_low_on_a_short_noisy_arc_and_the_geometric_fit_is_not() {
    // Why the refinement exists: 10° of a 500 m arc with 5 cm noise, averaged over seeds.
    let (mut kasa_sum, mut geo_sum) = (0.0, 0.0);
    let trials = 40;
    for seed in 0..trials {
        let mut noise = Noise(seed);
        let mut pts = arc(200, 500.0, (0.0, 0.0), 0.2, 10_f64.to_radians());
        for p in &mut pts {
            p.x += noise.gaussian(0.05);
            p.y += noise.gaussian(0.05);
        }
        kasa_sum += fit::kasa(&pts).unwrap().radius_m;
        geo_sum += fit::geometric(&pts).unwrap().radius_m;
    }
    let (kasa_mean, geo_mean) = (kasa_sum / trials as f64, geo_sum / trials as f64);
    assert!(kasa_mean < 500.0, "Kåsa mean {kasa_mean}");
    assert!(
        (geo_mean - 500.0).abs() < (kasa_mean - 500.0).abs(),
        "geo {geo_mean} vs kasa {kasa_mean}"
    );
}

#[test]
fn collinear_points_are_reported_not_fitted() {
    let pts: Vec<_> = (0..20)
        .map(|i| Point2::new(i as f64, 0.5 * i as f64))
        .collect();
    assert!(fit::taubin(&pts).is_err());
    assert!(fit::geometric(&pts).is_err());
}
