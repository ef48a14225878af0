//! Plant throughput on the I-84 Cabbage Hill westbound mesh (the trimesh tiles the suites drive
//! on), for the tractor and the tractor-semitrailer at 1 kHz. One iteration = 1 s of simulated
//! time (1000 steps), so the real-time factor is 1 s / (time per iteration).
//!
//! Each iteration starts from a fresh plant, settled for 0.2 s outside the timing, at station
//! 20 m (where the suites start the combination: the whole vehicle on the mesh), steered open
//! loop by the kinematic feed-forward atan(L·κ): in 1 s at 20 m/s the vehicle stays well inside
//! the meshed carriageway, so every step is a real contact step on the road mesh.

use std::path::Path;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use truckbench::road::mesh::{MeshOptions, RoadMesh};
use truckbench::road::{Road, shipped};
use truckbench::vehicle::{Plant, PlantConfig, StartPose, VehicleParams};

const START_STATION_M: f64 = 20.0;
const SPEED_MPS: f64 = 20.0;
const SETTLE_STEPS: usize = 200;

fn vehicle(file: &str) -> VehicleParams {
    VehicleParams::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("vehicles")
            .join(file),
    )
    .unwrap()
}

fn settled_plant(params: &VehicleParams, road: &Road, mesh: &RoadMesh) -> Plant {
    let rp = road.eval(START_STATION_M);
    let mut plant = Plant::new(
        params,
        mesh.colliders().unwrap(),
        StartPose {
            x_m: rp.position.x,
            y_m: rp.position.y,
            z_m: rp.surface_z_at(0.0),
            yaw_rad: rp.heading_rad,
            speed_mps: SPEED_MPS,
            ..Default::default()
        },
        &PlantConfig::default(),
    )
    .unwrap();
    plant.set_steer_command((params.tractor.wheelbase_m * rp.curvature_1pm).atan());
    for _ in 0..SETTLE_STEPS {
        plant.step().unwrap();
    }
    plant
}

fn bench(c: &mut Criterion) {
    let road = shipped("i84_cabbage_hill_wb").unwrap();
    let mesh = RoadMesh::build(&road, &MeshOptions::default()).unwrap();
    let mut group = c.benchmark_group("plant_i84_wb_1s_at_1kHz");
    for (name, file) in [
        ("tractor", "tractor_4x2.json"),
        ("tractor_semitrailer", "tractor_semitrailer.json"),
    ] {
        let params = vehicle(file);
        group.bench_function(name, |b| {
            b.iter_batched(
                || settled_plant(&params, &road, &mesh),
                |mut plant| {
                    for _ in 0..1000 {
                        plant.step().unwrap();
                    }
                    plant
                },
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .measurement_time(std::time::Duration::from_secs(8))
        .warm_up_time(std::time::Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
