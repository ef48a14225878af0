//! Cost of recording a 460 s run (46,000 samples, tractor-semitrailer): `log_run` alone (what
//! the runner waits for before the next scenario) and `log_run` + `finish` (until the file is
//! complete). Compare with the few seconds of simulation such a run costs.

#[path = "../tests/integration/common/synthetic_trace.rs"]
mod synthetic_trace;

use criterion::{Criterion, criterion_group, criterion_main};
use synthetic_trace as synth;
use truckbench::record::{Recorder, RerunMode};

fn log_run_46k(c: &mut Criterion) {
    let road = synth::arc_road(1_000.0, 46_000.0 * 0.01 * synth::SPEED_MPS + 100.0);
    let trace = synth::trace(&road, 46_000, true);
    let boxes = synth::boxes(true);
    let dir = std::env::temp_dir().join(format!("truckbench_record_bench_{}", std::process::id()));
    let mut group = c.benchmark_group("record_46k_samples");
    group.sample_size(10);
    group.bench_function("log_run", |b| {
        b.iter_with_large_drop(|| {
            let mut rec = Recorder::open(&RerunMode::Save, &dir, "bench")
                .unwrap()
                .unwrap();
            rec.log_run("clothoid", &trace, &boxes, &road).unwrap();
            rec
        })
    });
    group.bench_function("log_run_and_finish", |b| {
        b.iter(|| {
            let mut rec = Recorder::open(&RerunMode::Save, &dir, "bench")
                .unwrap()
                .unwrap();
            rec.log_run("clothoid", &trace, &boxes, &road).unwrap();
            rec.finish().unwrap()
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, log_run_46k);
criterion_main!(benches);
