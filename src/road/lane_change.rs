//! Lane-change manoeuvre geometry: the ISO 3888-1 gates in Project Chrono's convention
//! (docs/design/roads.md §6) and the lateral-offset profiles the generators turn into centrelines.

use serde::Serialize;

/// Width of a traffic cone's base, m; Chrono places cone centres half of it outside the
/// lane limits (docs/design/roads.md §6).
pub const CONE_BASE_M: f64 = 0.415;

/// One gate of the course: a section between two cone lines, in the manoeuvre frame
/// (x along the approach from the section-1 entry, y left).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gate {
    pub x_start_m: f64,
    pub x_end_m: f64,
    /// Right lane limit (cone line), m.
    pub y_right_m: f64,
    /// Left lane limit, m.
    pub y_left_m: f64,
}

impl Gate {
    /// Centre of the lane between the cone lines.
    pub fn centre_y_m(&self) -> f64 {
        0.5 * (self.y_right_m + self.y_left_m)
    }
    /// Cone centres: three per side (start, middle, end), half a base outside the lines.
    pub fn cones(&self) -> Vec<[f64; 2]> {
        let xm = 0.5 * (self.x_start_m + self.x_end_m);
        let (yr, yl) = (
            self.y_right_m - 0.5 * CONE_BASE_M,
            self.y_left_m + 0.5 * CONE_BASE_M,
        );
        [self.x_start_m, xm, self.x_end_m]
            .iter()
            .flat_map(|&x| [[x, yr], [x, yl]])
            .collect()
    }
    /// True if a point (manoeuvre frame) is inside the gate's x range but outside its lines: the
    /// project scoring rule counts any body corner doing this as a gate hit
    /// (docs/design/roads.md §6).
    pub fn is_hit_by(&self, x_m: f64, y_m: f64) -> bool {
        (self.x_start_m..=self.x_end_m).contains(&x_m)
            && !(self.y_right_m..=self.y_left_m).contains(&y_m)
    }
}

/// ISO 3888-1 double lane change for a vehicle of width b, Chrono convention: section 3's
/// right cone line 3.5 m left of the section-1 centreline, section 5 right-aligned with
/// section 1. Left turn first; x = 0 at the section-1 entry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Iso3888Gates {
    pub vehicle_width_m: f64,
    /// Sections 1 (entry, 0–15 m), 3 (offset lane, 45–70 m) and 5 (exit, 95–110 m).
    pub gates: [Gate; 3],
}

impl Iso3888Gates {
    pub fn new(vehicle_width_m: f64) -> Self {
        let b = vehicle_width_m;
        let (wa, wb, wc) = (1.1 * b + 0.25, 1.2 * b + 0.25, 1.3 * b + 0.25);
        let gate = |x0, x1, yr| Gate {
            x_start_m: x0,
            x_end_m: x1,
            y_right_m: yr,
            y_left_m: 0.0,
        };
        let g1 = Gate {
            y_left_m: 0.5 * wa,
            ..gate(0.0, 15.0, -0.5 * wa)
        };
        let g3 = Gate {
            y_left_m: 3.5 + wb,
            ..gate(45.0, 70.0, 3.5)
        };
        let g5 = Gate {
            y_left_m: -0.5 * wa + wc,
            ..gate(95.0, 110.0, -0.5 * wa)
        };
        Self {
            vehicle_width_m,
            gates: [g1, g3, g5],
        }
    }

    /// Allowed (right, left) `y` at manoeuvre `x` for the lane verdict: a gate's cone lines
    /// inside it; between two gates, where the course has no cones, the hull of both; on the
    /// run-in and run-out, a lane of `lane_width_m` centred on the entry or exit gate.
    pub fn band_y(&self, lane_width_m: f64, x_m: f64) -> (f64, f64) {
        let half = 0.5 * lane_width_m;
        let [g1, .., g5] = self.gates;
        if x_m < g1.x_start_m {
            return (g1.centre_y_m() - half, g1.centre_y_m() + half);
        }
        if x_m > g5.x_end_m {
            return (g5.centre_y_m() - half, g5.centre_y_m() + half);
        }
        let inside = |g: &Gate| (g.x_start_m..=g.x_end_m).contains(&x_m);
        if let Some(g) = self.gates.iter().find(|g| inside(g)) {
            return (g.y_right_m, g.y_left_m);
        }
        let next = self
            .gates
            .iter()
            .position(|g| g.x_start_m > x_m)
            .unwrap_or(2)
            .max(1);
        let (a, b) = (self.gates[next - 1], self.gates[next]);
        (a.y_right_m.min(b.y_right_m), a.y_left_m.max(b.y_left_m))
    }

    /// Centreline offset profile: hold the gate centres, quintic transitions over
    /// sections 2 (15–45 m) and 4 (70–95 m) (the project's choice, docs/design/roads.md §6).
    pub fn profile(&self) -> OffsetProfile {
        let [g1, g3, g5] = self.gates;
        OffsetProfile {
            transitions: vec![
                Transition {
                    x_start_m: g1.x_end_m,
                    x_end_m: g3.x_start_m,
                    y_from_m: g1.centre_y_m(),
                    y_to_m: g3.centre_y_m(),
                },
                Transition {
                    x_start_m: g3.x_end_m,
                    x_end_m: g5.x_start_m,
                    y_from_m: g3.centre_y_m(),
                    y_to_m: g5.centre_y_m(),
                },
            ],
        }
    }
}

/// End of the FHWA course: the 3.66 m offset is held from 183 m to here (1100 ft).
pub const FHWA_COURSE_END_X_M: f64 = 335.0;

/// A quintic smooth step y_from → y_to over [x_start, x_end]: zero slope and curvature at
/// both ends, so curvature is continuous.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    pub x_start_m: f64,
    pub x_end_m: f64,
    pub y_from_m: f64,
    pub y_to_m: f64,
}

/// Lateral offset y(x) made of held values joined by quintic transitions (in x order).
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetProfile {
    pub transitions: Vec<Transition>,
}

impl OffsetProfile {
    /// Allowed (right, left) `y` at manoeuvre `x` for the FHWA lane change's verdict, lanes of
    /// `lane_width_m` on fixed lines: the origin lane before the lane change starts, both lanes
    /// from there to the end of the course ([`FHWA_COURSE_END_X_M`], where the trailer has
    /// long settled), the target lane after it.
    pub fn fhwa_band_y(lane_width_m: f64, x_m: f64) -> (f64, f64) {
        let half = 0.5 * lane_width_m;
        let t = Self::fhwa_12ft().transitions[0];
        if x_m < t.x_start_m {
            (t.y_from_m - half, t.y_from_m + half)
        } else if x_m <= FHWA_COURSE_END_X_M {
            (t.y_from_m - half, t.y_to_m + half)
        } else {
            (t.y_to_m - half, t.y_to_m + half)
        }
    }

    /// FHWA 12-ft avoidance: y = 0 to 122 m (400 ft), quintic to 3.66 m (12 ft) by 183 m
    /// (600 ft), held after (docs/design/roads.md §7).
    pub fn fhwa_12ft() -> Self {
        Self {
            transitions: vec![Transition {
                x_start_m: 122.0,
                x_end_m: 183.0,
                y_from_m: 0.0,
                y_to_m: 3.66,
            }],
        }
    }

    /// (y, dy/dx, d²y/dx²) at x.
    pub fn eval(&self, x: f64) -> [f64; 3] {
        let first = self.transitions.first().map_or(0.0, |t| t.y_from_m);
        let mut held = first;
        for t in &self.transitions {
            if x < t.x_start_m {
                return [held, 0.0, 0.0];
            }
            if x <= t.x_end_m {
                let l = t.x_end_m - t.x_start_m;
                let d = t.y_to_m - t.y_from_m;
                let u = (x - t.x_start_m) / l;
                let (u2, u3) = (u * u, u * u * u);
                return [
                    t.y_from_m + d * u3 * (10.0 - 15.0 * u + 6.0 * u2),
                    d / l * 30.0 * u2 * (1.0 - u) * (1.0 - u),
                    d / (l * l) * 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
                ];
            }
            held = t.y_to_m;
        }
        [held, 0.0, 0.0]
    }

    /// The last x where the offset still changes.
    pub fn end_x_m(&self) -> f64 {
        self.transitions.last().map_or(0.0, |t| t.x_end_m)
    }
}
