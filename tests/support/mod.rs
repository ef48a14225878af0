//! Test support: analytic roads and kinematic plants for closed-loop controller tests.
#![allow(dead_code)]

pub mod kinematic;
pub mod roads;
