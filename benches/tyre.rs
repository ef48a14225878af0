//! Tyre-model evaluation: the combined-slip brush curve of `TyreModel::steady_force`, as the
//! plant calls it once per wheel position per step. One iteration = a sweep of 1,000 (load,
//! slip ratio, slip angle) points from the linear range to full sliding, on the tractor's steer
//! tyre (singles) and drive tyres (duals); criterion reports the rate per evaluation.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use truckbench::vehicle::VehicleParams;
use truckbench::vehicle::tyre::TyreModel;

/// Loads (fraction of nominal), slip ratios and slip-angle tangents covering braking to drive
/// and straight running to full lateral sliding: 10 × 10 × 10 points.
fn sweep(nominal_n: f64) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::with_capacity(1000);
    for i in 0..10 {
        let fz = nominal_n * (0.2 + 0.2 * i as f64);
        for j in 0..10 {
            let kappa = -0.2 + 0.04 * j as f64;
            for k in 0..10 {
                let tan_alpha = -0.25 + 0.05 * k as f64;
                out.push((fz, kappa, tan_alpha));
            }
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let params = VehicleParams::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/tractor_4x2.json"),
    )
    .unwrap();
    let mut group = c.benchmark_group("tyre_steady_force");
    for (name, axle) in [
        ("steer_singles", &params.tractor.steer_axle),
        ("drive_duals", &params.tractor.drive_axle),
    ] {
        let model = TyreModel::new(&axle.tyre).unwrap();
        let n = f64::from(axle.tyres_per_side);
        let points = sweep(model.nominal_load_n * n);
        group.throughput(Throughput::Elements(points.len() as u64));
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut sum = 0.0;
                for &(fz, kappa, tan_alpha) in &points {
                    let f = model.steady_force(
                        black_box(n),
                        black_box(fz),
                        black_box(kappa),
                        black_box(tan_alpha),
                        black_box(0.85),
                    );
                    sum += f.long_n + f.lat_n;
                }
                sum
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .measurement_time(std::time::Duration::from_secs(2))
        .warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
