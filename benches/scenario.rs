//! A whole short scenario through the sim API, as a suite runs it: the first 500 m of I-84
//! Cabbage Hill westbound, tractor-semitrailer, clothoid controller with every enhancement and
//! the curvature-to-steer table, 89 km/h capped at 0.75 m/s² (the `paper` suite's setting).
//! One iteration = one run (about 20 s simulated), loading and meshing excluded.

use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use truckbench::sim::{Prepared, Scenario, run};

fn scenario() -> Scenario {
    serde_json::from_value(serde_json::json!({
        "name": "bench_i84_500m_B",
        "road": "i84_cabbage_hill_wb",
        "vehicle": "vehicles/tractor_semitrailer.json",
        "lut": "vehicles/tractor_semitrailer.lut.json",
        "controller": { "type": "clothoid", "curvature_map": { "type": "lut" } },
        "speed": { "type": "constant", "kmh": 89, "curvature_cap": { "lat_accel_max_mps2": 0.75 } },
        "end_station_m": 500
    }))
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let prep = Prepared::new(&scenario()).unwrap();
    let never = AtomicBool::new(false);
    let first = run(&prep, &never).unwrap();
    let sim_s = first.trace.samples.last().map_or(0.0, |s| s.time_s);
    assert!(first.failures.is_empty(), "{:?}", first.failures);
    println!(
        "{}: {sim_s:.1} s simulated, real-time factor {:.0}×, controller p50 {:.1} µs / p99 {:.1} µs",
        prep.scenario.name,
        first.timing.real_time_factor,
        first.timing.controller_p50_us,
        first.timing.controller_p99_us
    );
    c.bench_function("scenario/i84_wb_500m_tractor_semitrailer_clothoid", |b| {
        b.iter(|| run(&prep, &never).unwrap().trace.samples.len())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .measurement_time(std::time::Duration::from_secs(10))
        .warm_up_time(std::time::Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
