//! The road mesh the plant ray-casts: surface heights against the centreline model, tiling,
//! friction, the flat pad.

use nalgebra::Point2;
use rapier3d_f64::prelude::{PhysicsWorld, QueryFilter, Ray, Vector};
use truckbench::road::{
    self, Road,
    mesh::{MeshOptions, RoadMesh},
};

/// Deterministic xorshift so the sample points are reproducible without a rand dependency.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn world_with(mesh: &RoadMesh) -> PhysicsWorld {
    let mut world = PhysicsWorld::default();
    for c in mesh.colliders().unwrap() {
        world.insert_collider(c, None);
    }
    // The broad phase only sees the road after collision detection ran
    // (docs/design/vehicle-physics.md §3).
    world.detect_collisions(&(), &());
    world
}

/// Height of the mesh below a point, by a ray cast straight down from 50 m above `z_top`.
fn ray_z(world: &PhysicsWorld, x: f64, y: f64, z_top: f64) -> Option<f64> {
    let origin = Vector::new(x, y, z_top + 50.0);
    let ray = Ray::new(origin, Vector::new(0.0, 0.0, -1.0));
    world
        .cast_ray_and_get_normal(&ray, 200.0, true, QueryFilter::default())
        .map(|(_, hit)| {
            assert!(
                hit.normal.z > 0.9,
                "surface normal should face up, got {:?}",
                hit.normal
            );
            origin.z - hit.time_of_impact
        })
}

#[test]
fn ray_cast_onto_cabbage_hill_mesh_matches_superelevated_centreline_model_within_2mm() {
    let road = road::shipped("i84_cabbage_hill_wb").unwrap();
    let mesh = RoadMesh::build(&road, &MeshOptions::default()).unwrap();
    let world = world_with(&mesh);
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let s = rng.uniform(0.0, road.length_m());
        let lat = rng.uniform(-10.0, 10.0);
        let rp = road.eval(s);
        let n = rp.left_normal();
        let p = Point2::new(rp.position.x + lat * n.x, rp.position.y + lat * n.y);
        let pr = road.project(p, rp.heading_rad, Some(s), 20.0);
        let model = road.eval(pr.s_m).surface_z_at(pr.lateral_m);
        let z = ray_z(&world, p.x, p.y, model).expect("ray must hit the road");
        worst = worst.max((z - model).abs());
    }
    println!(
        "worst |mesh z − model z| over 1000 rays: {:.3} mm",
        worst * 1e3
    );
    assert!(worst < 2e-3, "worst height error {worst} m");
}

#[test]
fn mesh_is_tiled_every_100m_with_asphalt_friction_on_every_collider() {
    let road = road::shipped("straight").unwrap();
    let mesh = RoadMesh::build(&road, &MeshOptions::default()).unwrap();
    let tiles = (road.length_m() / 100.0).ceil() as usize;
    assert_eq!(mesh.tile_count(), tiles);
    let colliders = mesh.colliders().unwrap();
    assert_eq!(colliders.len(), tiles);
    assert!(colliders.iter().all(|c| c.friction() == 0.85));
    // 2 lanes + shoulder each side: 7 offsets, 6 quads per row, rows ≤ 2 m apart.
    assert!(mesh.triangles().len() >= 12 * (road.length_m() / 2.0) as usize);
    let half = mesh
        .vertices()
        .iter()
        .map(|v| v.y.abs())
        .fold(0.0, f64::max);
    assert!((half - 10.2).abs() < 1e-9, "half width {half}");
}

#[test]
fn flat_pad_is_hit_at_zero_height_everywhere_inside_and_missed_outside() {
    let pad = RoadMesh::flat_pad(250.0).unwrap();
    assert_eq!(pad.tile_count(), 25);
    let world = world_with(&pad);
    let mut rng = Rng(42);
    for _ in 0..200 {
        let (x, y) = (rng.uniform(-249.0, 249.0), rng.uniform(-249.0, 249.0));
        let z = ray_z(&world, x, y, 0.0).unwrap();
        assert!(z.abs() < 1e-9);
    }
    assert!(ray_z(&world, 260.0, 0.0, 0.0).is_none());
    assert!(RoadMesh::flat_pad(-1.0).is_err());
}

#[test]
fn mesh_refuses_a_radius_smaller_than_its_half_width() {
    let json = r#"{"name":"tight","geometry":{"type":"elements","elements":[
        {"type":"straight","length_m":20},{"type":"arc","length_m":20,"curvature_1pm":0.125}]}}"#;
    let dir = std::env::temp_dir().join("truckbench_road_mesh_tight.json");
    std::fs::write(&dir, json).unwrap();
    let road = Road::from_file(&dir).unwrap();
    let err = RoadMesh::build(&road, &MeshOptions::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("radius 8.0 m"), "{err}");
}
