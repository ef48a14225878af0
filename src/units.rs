//! Physical constants and unit conversions: one value each, used by every module.

/// Gravitational acceleration, m/s²: the plant's gravity, tyre loads, the validation closed forms,
/// the LUT friction envelope, the controllers' lateral-acceleration limits, the speed
/// controller's grade feed-forward and every figure "in g" (metrics, plots). 9.81 rather than standard
/// gravity (9.80665): the plant, its validation and the shipped results were made with it;
/// standard gravity would move them by about 0.03 %.
pub const G_MPS2: f64 = 9.81;

/// km/h per m/s.
pub const KMH_PER_MPS: f64 = 3.6;
