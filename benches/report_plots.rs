//! Plot-set cost of one long run (46,000 samples, the I-84 run length): target < 1 s.

use criterion::{Criterion, criterion_group, criterion_main};

#[path = "../tests/integration/common/plot_fixture.rs"]
mod plot_fixture;

fn bench_plot_run(c: &mut Criterion) {
    let road = plot_fixture::winding_road(9200.0);
    let trace = plot_fixture::synthetic_trace(&road, 20.0, true);
    let dir = std::env::temp_dir().join("truckbench_bench_report_plots");
    let mut group = c.benchmark_group("report_plots");
    group.sample_size(10);
    group.bench_function("plot_run_46000_samples", |b| {
        b.iter(|| {
            truckbench::report::plots::plot_run(&trace, &road, &dir, "bench", "footer").unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, bench_plot_run);
criterion_main!(benches);
