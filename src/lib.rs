//! truckbench: an open benchmark harness for autonomous-truck lateral control.
//!
//! Data flow (see ARCHITECTURE.md): [`road`] → [`vehicle`] (the plant) → [`control`] →
//! [`sim`] (the closed loop) → [`metrics`] → `report` and `record`.

pub mod control;
pub mod metrics;
pub mod record;
pub mod report;
pub mod road;
pub mod sim;
pub mod vehicle;
