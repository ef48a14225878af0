//! No heap allocation per step in the physics and control loop after warm-up: the plant's own
//! work around rapier's step and the clothoid controller's step. Counted with a counting global
//! allocator (its own test binary, one test, so no other thread allocates meanwhile).
//!
//! Rapier 0.36's `PhysicsWorld::step` allocates inside every step (measured 17 a step for the
//! combination: multibody and solver workspaces, and the list of bodies modified by the
//! forces applied); that count is measured and printed, and the assertion covers what is ours:
//! `Plant::step` minus the same number of `Plant::step_rapier_only` steps.

#[path = "integration/common/mod.rs"]
mod common;
#[path = "integration/support/mod.rs"]
mod support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Point2;
use truckbench::control::{ClothoidConfig, ControllerConfig, Observation};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    f();
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

const WARM_UP: usize = 200;
const COUNTED: usize = 1000;

#[test]
fn plant_step_and_clothoid_step_allocate_nothing_after_warm_up() {
    // Plant: the combination on a flat plane, steering a gentle sine.
    let mut plant = common::combination_on_plane(20.0);
    for k in 0..WARM_UP {
        plant.set_steer_command(0.02 * (k as f64 * 0.002).sin());
        plant.step().unwrap();
    }
    let plant_steps = allocations_during(|| {
        for k in 0..COUNTED {
            plant.set_steer_command(0.02 * ((WARM_UP + k) as f64 * 0.002).sin());
            plant.step().unwrap();
        }
    });
    let world_steps = allocations_during(|| {
        for _ in 0..COUNTED {
            plant.step_rapier_only();
        }
    });
    let ours = plant_steps.saturating_sub(world_steps);
    println!(
        "allocations per step: plant {:.2}, rapier world step alone {:.2}, ours {:.2}",
        plant_steps as f64 / COUNTED as f64,
        world_steps as f64 / COUNTED as f64,
        ours as f64 / COUNTED as f64
    );
    assert_eq!(
        ours, 0,
        "Plant::step allocates beyond rapier's own step: {plant_steps} vs {world_steps} in {COUNTED} steps"
    );

    // Clothoid controller with every enhancement, on the kinematic loop along a winding road.
    let road = support::roads::curvy(3000.0);
    let start = road.eval(0.0);
    let mut kin = support::kinematic::Plant::tractor(
        Point2::new(start.position.x, start.position.y),
        start.heading_rad,
        25.0,
        0.0,
    );
    let cfg = ControllerConfig::Clothoid(ClothoidConfig::default());
    let tp = cfg.tracking_point();
    let mut ctrl = cfg.build(&kin.geometry(), None).unwrap();
    let mut tick = |kin: &mut support::kinematic::Plant| {
        let (position, heading_rad) = kin.point(&tp);
        let obs = Observation {
            time_s: kin.time_s,
            position,
            heading_rad,
            body_heading_rad: kin.heading_rad,
            speed_mps: kin.speed_mps,
            yaw_rate_radps: kin.yaw_rate(),
            steer_measured_rad: kin.actuator.steer_rad,
            articulation_rad: 0.0,
            road: &road,
        };
        let mut cmd = 0.0;
        let n = allocations_during(|| cmd = ctrl.step(&obs).unwrap());
        for _ in 0..10 {
            kin.step(cmd, 0.001);
        }
        n
    };
    for _ in 0..WARM_UP {
        tick(&mut kin);
    }
    let controller_steps: usize = (0..COUNTED).map(|_| tick(&mut kin)).sum();
    println!(
        "allocations per clothoid controller step: {:.2}",
        controller_steps as f64 / COUNTED as f64
    );
    assert_eq!(
        controller_steps, 0,
        "the clothoid controller allocated {controller_steps} times in {COUNTED} steps"
    );
}
