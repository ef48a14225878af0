//! The closed loop: plant at 1 kHz, controllers at 100 Hz, and the per-step trace that metrics,
//! reports and recordings read.

mod trace;

pub use trace::{BodyBoxes, Box3, Event, EventKind, Pose, Trace, TraceSample};
