//! Lateral controllers (clothoid with the paper's enhancements, pure pursuit, Stanley) and
//! longitudinal speed control.

mod internals;

pub use internals::{ControllerInternals, RejectReason, Rejection, SegmentClass};
