//! Windowed localisation, the one used by the controllers (where they are), the metrics (where
//! each vehicle point is) and the lane verdicts (where each body corner is).

use nalgebra::Point2;

use super::{Projection, Road};

/// Half-width of the projection window around the previous station, 20 m
/// (docs/design/controller.md §2 [ENG]).
pub const LOCALISATION_WINDOW_M: f64 = 20.0;

/// A point's projection onto the road, searched within [`LOCALISATION_WINDOW_M`] of its previous
/// station so hairpins and the figure-eight crossing never jump branches.
#[derive(Debug, Clone, Default)]
pub struct Localiser {
    s_prev_m: Option<f64>,
}

impl Localiser {
    /// Seeded with a known station. Without a seed ([`Localiser::default`]) the first
    /// projection searches the whole road, which can land on an overlapping lap (the two-lap
    /// figure-eight) for points behind the steer axle.
    pub fn starting_at(station_m: f64) -> Self {
        Self {
            s_prev_m: Some(station_m),
        }
    }

    /// Project a point; `lateral_m` is + when the point is left of the path.
    pub fn locate(&mut self, road: &Road, p: Point2<f64>, heading_rad: f64) -> Projection {
        let pr = road.project(p, heading_rad, self.s_prev_m, LOCALISATION_WINDOW_M);
        self.s_prev_m = Some(pr.s_m);
        pr
    }
}
