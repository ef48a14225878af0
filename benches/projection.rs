//! Road projection on the I-84 Cabbage Hill westbound centreline (9.7 km, hairpins): the windowed
//! `Centreline::project_near` the simulator calls for five points per control tick, along a
//! drive at 25 m/s and 100 Hz (0.25 m per call) with a ±0.5 m lateral weave and a small heading
//! error; and the global `project_global` used once to acquire. Rates are per projection.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Point2;
use truckbench::road::shipped;

/// Simulator's projection window around the previous station (sim::run), m.
const WINDOW_M: f64 = 20.0;
/// Station step between calls: 25 m/s at the 100 Hz control rate, m.
const STEP_M: f64 = 0.25;

fn bench(c: &mut Criterion) {
    let road = shipped("i84_cabbage_hill_wb").unwrap();
    let line = &road.centreline;
    // (point, heading, true station): a weave of ±0.5 m with an 80 m wavelength.
    let drive: Vec<(Point2<f64>, f64, f64)> = (0..)
        .map(|k| 10.0 + STEP_M * k as f64)
        .take_while(|&s| s < line.length_m() - 10.0)
        .map(|s| {
            let rp = line.eval(s);
            let phase = std::f64::consts::TAU * s / 80.0;
            let offset_m = 0.5 * phase.sin();
            let n = rp.left_normal();
            let p = Point2::new(
                rp.position.x + offset_m * n.x,
                rp.position.y + offset_m * n.y,
            );
            (p, rp.heading_rad + 0.02 * phase.cos(), s)
        })
        .collect();
    // The windowed search must follow the drive: a sanity check, not part of the timing.
    let mut s_prev = drive[0].2;
    for &(p, h, s) in &drive {
        s_prev = line.project_near(p, h, s_prev, WINDOW_M).s_m;
        assert!(
            (s_prev - s).abs() < 0.05,
            "projection lost the drive at {s} m"
        );
    }

    let mut group = c.benchmark_group("projection_i84_wb");
    group.throughput(Throughput::Elements(drive.len() as u64));
    group.bench_function("project_near_whole_drive", |b| {
        b.iter(|| {
            let mut s_prev = drive[0].2;
            for &(p, h, _) in &drive {
                s_prev = line
                    .project_near(black_box(p), black_box(h), s_prev, WINDOW_M)
                    .s_m;
            }
            s_prev
        })
    });
    // Global search: every 200th drive point is enough to time it.
    let sparse: Vec<_> = drive.iter().step_by(200).collect();
    group.throughput(Throughput::Elements(sparse.len() as u64));
    group.bench_function("project_global", |b| {
        b.iter(|| {
            sparse
                .iter()
                .map(|&&(p, h, _)| line.project_global(black_box(p), black_box(h)).s_m)
                .sum::<f64>()
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .measurement_time(std::time::Duration::from_secs(3))
        .warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
