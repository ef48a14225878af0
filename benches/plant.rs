//! Plant throughput: tractor-semitrailer at 1 kHz. One iteration = 1 s of simulated time (1000
//! steps), so the real-time factor is 1 s / (time per iteration).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use truckbench::vehicle::validate::plane_ground;
use truckbench::vehicle::{Plant, PlantConfig, StartPose, VehicleParams};

fn combination() -> VehicleParams {
    VehicleParams::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/tractor_semitrailer.json"),
    )
    .unwrap()
}

fn flat_circle(c: &mut Criterion) {
    let params = combination();
    let start = StartPose {
        x_m: 0.0,
        y_m: 0.0,
        z_m: 0.0,
        yaw_rad: 0.0,
        speed_mps: 25.0,
    };
    let mut plant = Plant::new(
        &params,
        plane_ground(1000.0, 0.0, Vector3::zeros()).unwrap(),
        start,
        &PlantConfig::default(),
    )
    .unwrap();
    // A steady R ≈ 175 m circle so the vehicle stays on the pad however many iterations run.
    plant.set_steer_command(0.02);
    plant.set_longitudinal(3700.0, 0.0);
    c.bench_function("combination_flat_1s_at_1kHz", |b| {
        b.iter(|| {
            for _ in 0..1000 {
                plant.step().unwrap();
            }
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(5));
    targets = flat_circle
}
criterion_main!(benches);
