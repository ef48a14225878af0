//! The road centreline: a dense node table indexed by arc length `s`, evaluated C2-smoothly
//! between nodes, with windowed projection so hairpins and crossings never jump branches.
//!
//! Frames: world x east, y north, z up. Heading is measured from east, counter-clockwise,
//! unwrapped. Curvature + = left turn. Grade + = uphill in the direction of travel.
//! Superelevation + = surface lower on the left (docs/design/roads.md §2).

use nalgebra::{Point2, Point3, Vector2};

use super::RoadError;

/// Two passes of a road whose nearest nodes are this close (m) are one place passed twice,
/// for the first global localisation: half a lane, far more than the 0.25 m by which the node
/// grids of two laps can be offset, far less than the distance between two lanes.
const SAME_PLACE_M: f64 = 1.0;
/// Passes at one place whose directions differ by less than this (rad) are laps of one
/// path, not branches of a crossing (the figure-eight's cross at 90°).
const SAME_DIRECTION_RAD: f64 = 0.2;

/// One centreline node. Every field is the value *at* `s_m`; evaluation between nodes
/// uses quintic Hermite interpolation of position with these first and second derivatives,
/// which makes position, heading and curvature continuous (C2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    pub s_m: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
    pub heading_rad: f64,
    pub curvature_1pm: f64,
    pub grade: f64,
    pub superelevation: f64,
}

/// The centreline's ground-plane geometry at a station: what a lateral controller needs, without
/// the elevation and cross-slope work of [`RoadPoint`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanPoint {
    pub position: Point2<f64>,
    pub heading_rad: f64,
    pub curvature_1pm: f64,
}

impl PlanPoint {
    /// Unit tangent in the ground plane.
    pub fn tangent(&self) -> Vector2<f64> {
        unit_tangent(self.heading_rad)
    }

    /// Unit normal to the left of the tangent.
    pub fn left_normal(&self) -> Vector2<f64> {
        unit_tangent(self.heading_rad + std::f64::consts::FRAC_PI_2)
    }
}

/// The centreline evaluated at a station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadPoint {
    pub s_m: f64,
    pub position: Point3<f64>,
    pub heading_rad: f64,
    pub curvature_1pm: f64,
    pub grade: f64,
    pub superelevation: f64,
}

impl RoadPoint {
    /// Unit tangent in the ground plane.
    pub fn tangent(&self) -> Vector2<f64> {
        unit_tangent(self.heading_rad)
    }
    /// Unit left normal in the ground plane, n = (−sin ψ, cos ψ).
    pub fn left_normal(&self) -> Vector2<f64> {
        unit_tangent(self.heading_rad + std::f64::consts::FRAC_PI_2)
    }
    /// Road surface height at a lateral offset (+ left) across the section: z = z_c − e·y.
    pub fn surface_z_at(&self, lateral_m: f64) -> f64 {
        self.position.z - self.superelevation * lateral_m
    }
}

/// Where a world point lies relative to the centreline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Station of the closest point.
    pub s_m: f64,
    /// Signed lateral offset of the point from the centreline, + left of the direction of travel.
    pub lateral_m: f64,
    /// Path heading at `s_m` minus the given heading, wrapped to (−π, π].
    pub heading_error_rad: f64,
}

/// Nodes with strictly increasing `s`, at most [`Centreline::MAX_NODE_SPACING_M`] apart.
#[derive(Debug, Clone)]
pub struct Centreline {
    nodes: Vec<Node>,
    /// (cos, sin) of each node's heading, computed once: evaluation needs them at every call.
    node_dirs: Vec<(f64, f64)>,
    /// Nodes are uniformly spaced, so a station maps to a segment index in O(1).
    ds_m: f64,
}

fn unit_tangent(heading_rad: f64) -> Vector2<f64> {
    let (sin, cos) = heading_rad.sin_cos();
    Vector2::new(cos, sin)
}

/// Wrap an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a.rem_euclid(two_pi);
    if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

impl Centreline {
    /// Dense spacing of the node table: 0.5 m, the controller's reference resolution
    /// (docs/design/controller.md §2, docs/design/roads.md §2).
    pub const NODE_SPACING_M: f64 = 0.5;

    /// Build from nodes already on a uniform grid `s_i = s_0 + i·ds`. Use
    /// [`Centreline::resample`] for anything else.
    pub fn from_uniform_nodes(nodes: Vec<Node>) -> Result<Self, RoadError> {
        if nodes.len() < 3 {
            return Err(RoadError::Invalid(format!(
                "a centreline needs at least 3 nodes, got {}",
                nodes.len()
            )));
        }
        for (i, n) in nodes.iter().enumerate() {
            let vals = [
                n.s_m,
                n.x_m,
                n.y_m,
                n.z_m,
                n.heading_rad,
                n.curvature_1pm,
                n.grade,
                n.superelevation,
            ];
            if vals.iter().any(|v| !v.is_finite()) {
                return Err(RoadError::Invalid(format!(
                    "centreline node {i} (s = {} m): a value is NaN or infinite",
                    n.s_m
                )));
            }
        }
        let ds_m = nodes[1].s_m - nodes[0].s_m;
        for (i, w) in nodes.windows(2).enumerate() {
            let d = w[1].s_m - w[0].s_m;
            if d <= 0.0 {
                return Err(RoadError::Invalid(format!(
                    "centreline node {}: station {} m does not increase",
                    i + 1,
                    w[1].s_m
                )));
            }
            if (d - ds_m).abs() > 1e-6 * ds_m.max(1.0) {
                return Err(RoadError::Invalid(format!(
                    "centreline nodes must be uniformly spaced: node {} is {d} m after its predecessor, expected {ds_m} m",
                    i + 1
                )));
            }
        }
        let node_dirs = nodes
            .iter()
            .map(|n| {
                let (sin, cos) = n.heading_rad.sin_cos();
                (cos, sin)
            })
            .collect();
        Ok(Self {
            nodes,
            node_dirs,
            ds_m,
        })
    }

    /// Resample any sampled description onto the dense uniform grid. `eval` gives the exact
    /// node at a station in `[s_start, s_end]` and is called in increasing order of `s` (so
    /// integrating generators may keep state); the grid step is the largest ≤
    /// [`Self::NODE_SPACING_M`] that divides the length evenly.
    pub fn resample(
        s_start: f64,
        s_end: f64,
        mut eval: impl FnMut(f64) -> Node,
    ) -> Result<Self, RoadError> {
        let length = s_end - s_start;
        if !(length.is_finite() && length > 0.0) {
            return Err(RoadError::Invalid(format!(
                "road length must be positive and finite, got {length} m"
            )));
        }
        let n_seg = (length / Self::NODE_SPACING_M).ceil().max(2.0) as usize;
        let ds = length / n_seg as f64;
        let nodes = (0..=n_seg)
            .map(|i| {
                let s = s_start + ds * i as f64;
                let mut n = eval(s);
                n.s_m = s - s_start;
                n
            })
            .collect();
        Self::from_uniform_nodes(nodes)
    }

    /// Resample a curve known by its heading ψ(s): positions come from integrating
    /// (cos ψ, sin ψ) from `start_xy` by Simpson's rule on sub-steps of at most 0.05 m
    /// (≪ 1 mm over kilometres), so heading, curvature and position of every node agree.
    /// `node(s)` supplies the other fields (its `x_m`, `y_m` are overwritten) and is called
    /// in increasing order of `s`.
    pub(crate) fn from_heading(
        s_start: f64,
        s_end: f64,
        start_xy: [f64; 2],
        heading: impl Fn(f64) -> f64,
        mut node: impl FnMut(f64) -> Node,
    ) -> Result<Self, RoadError> {
        let (mut s_done, [mut x, mut y]) = (s_start, start_xy);
        Self::resample(s_start, s_end, |s| {
            let n = ((s - s_done) / 0.05).ceil().max(1.0) as usize;
            let h = (s - s_done) / n as f64;
            for k in 0..n {
                let a = s_done + h * k as f64;
                let (pa, pm, pb) = (heading(a), heading(a + 0.5 * h), heading(a + h));
                x += h / 6.0 * (pa.cos() + 4.0 * pm.cos() + pb.cos());
                y += h / 6.0 * (pa.sin() + 4.0 * pm.sin() + pb.sin());
            }
            s_done = s;
            Node {
                x_m: x,
                y_m: y,
                ..node(s)
            }
        })
    }

    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    pub fn length_m(&self) -> f64 {
        self.nodes[self.nodes.len() - 1].s_m
    }

    pub fn node_spacing_m(&self) -> f64 {
        self.ds_m
    }

    /// Segment index and local parameter t ∈ [0, 1] of a station (clamped to the road).
    fn locate(&self, s_m: f64) -> (usize, f64) {
        let last = self.nodes.len() - 2;
        let u = (s_m.clamp(0.0, self.length_m())) / self.ds_m;
        let i = (u.floor() as usize).min(last);
        (i, (u - i as f64).clamp(0.0, 1.0))
    }

    /// Evaluate at a station; stations outside `[0, length]` are clamped.
    pub fn eval(&self, s_m: f64) -> RoadPoint {
        let (i, t) = self.locate(s_m);
        let basis = HermiteBasis::at(t);
        let plan = self.plan_at(i, &basis);
        let (a, b) = (&self.nodes[i], &self.nodes[i + 1]);
        let h = self.ds_m;
        let z = basis.value(
            [a.z_m, a.grade * h, dgrade(self, i) * h * h],
            [b.z_m, b.grade * h, dgrade(self, i + 1) * h * h],
        );
        RoadPoint {
            s_m: s_m.clamp(0.0, self.length_m()),
            position: Point3::new(plan.position.x, plan.position.y, z),
            heading_rad: plan.heading_rad,
            curvature_1pm: plan.curvature_1pm,
            grade: lerp(a.grade, b.grade, t),
            superelevation: lerp(a.superelevation, b.superelevation, t),
        }
    }

    /// Ground-plane position, heading and curvature at a station (clamped like [`Self::eval`]);
    /// the same curve as `eval`, at about half the cost.
    pub fn eval_plan(&self, s_m: f64) -> PlanPoint {
        let (i, t) = self.locate(s_m);
        self.plan_at(i, &HermiteBasis::at(t))
    }

    /// [`Self::eval_plan`] and the superelevation, as `eval` gives them, without the profile.
    pub fn eval_plan_banked(&self, s_m: f64) -> (PlanPoint, f64) {
        let (i, t) = self.locate(s_m);
        let (a, b) = (&self.nodes[i], &self.nodes[i + 1]);
        (
            self.plan_at(i, &HermiteBasis::at(t)),
            lerp(a.superelevation, b.superelevation, t),
        )
    }

    /// Plane position on segment `i` with its derivatives with respect to s. The Hermite runs
    /// on coordinates relative to node `a`, so the derivatives (heading, curvature) do not
    /// lose digits to the road's distance from the world origin.
    fn plan_at(&self, i: usize, basis: &HermiteBasis) -> PlanPoint {
        let (a, b) = (&self.nodes[i], &self.nodes[i + 1]);
        let h = self.ds_m;
        let ends = |n: &Node, (c, s): (f64, f64), x: f64, y: f64| {
            let k = n.curvature_1pm;
            ([x, c * h, -k * s * h * h], [y, s * h, k * c * h * h])
        };
        let (ax, ay) = ends(a, self.node_dirs[i], 0.0, 0.0);
        let (bx, by) = ends(b, self.node_dirs[i + 1], b.x_m - a.x_m, b.y_m - a.y_m);
        let (x, dx, ddx) = basis.all(ax, bx);
        let (y, dy, ddy) = basis.all(ay, by);
        let d1 = Vector2::new(dx / h, dy / h);
        let speed2 = d1.norm_squared();
        let curvature_1pm = (dx * ddy - dy * ddx) / (h * h * h * speed2 * speed2.sqrt());
        PlanPoint {
            position: Point2::new(a.x_m + x, a.y_m + y),
            heading_rad: blend_heading(a.heading_rad, b.heading_rad, d1),
            curvature_1pm,
        }
    }

    /// Closest point over the whole road. Use it once to acquire; afterwards use
    /// [`Self::project_near`] so the answer cannot jump to another branch.
    ///
    /// Where the road passes one place more than once (the laps of a circle or a figure-eight)
    /// the nearest node is a coin toss between the passes, so this takes the first pass, by
    /// station, that comes within [`SAME_PLACE_M`] of the nearest and runs closest to
    /// `heading_rad` (within [`SAME_DIRECTION_RAD`]; the branches of a crossing differ by more): a run started on lap 1 is localised on lap 1 and sees
    /// the whole road ahead, not the road's end one lap early.
    pub fn project_global(&self, p: Point2<f64>, heading_rad: f64) -> Projection {
        let d = |n: &Node| (n.x_m - p.x).hypot(n.y_m - p.y);
        let near_m = self.nodes.iter().map(d).fold(f64::INFINITY, f64::min);
        let same_place = |n: &Node| d(n) <= near_m + SAME_PLACE_M;
        let turn = |n: &Node| wrap_angle(n.heading_rad - heading_rad).abs();
        let best_turn = self
            .nodes
            .iter()
            .filter(|n| same_place(n))
            .map(turn)
            .fold(f64::INFINITY, f64::min);
        let first = self
            .nodes
            .iter()
            .position(|n| same_place(n) && turn(n) <= best_turn + SAME_DIRECTION_RAD);
        match first {
            // The window holds that pass's nearest node and no other pass's.
            Some(i) => self.project_near(p, heading_rad, self.nodes[i].s_m, near_m + 2.0),
            None => self.project_in(p, heading_rad, 0, self.nodes.len() - 1),
        }
    }

    /// Closest point within `±window_m` of a previous station.
    pub fn project_near(
        &self,
        p: Point2<f64>,
        heading_rad: f64,
        s_prev_m: f64,
        window_m: f64,
    ) -> Projection {
        let (lo, _) = self.locate(s_prev_m - window_m);
        let (hi, _) = self.locate(s_prev_m + window_m);
        self.project_in(p, heading_rad, lo, (hi + 1).min(self.nodes.len() - 1))
    }

    fn project_in(&self, p: Point2<f64>, heading_rad: f64, lo: usize, hi: usize) -> Projection {
        // Nearest node first, then a Newton refinement on the smooth curve over the two
        // adjacent segments (the nearest point lies on one of them).
        let mut best = lo;
        let mut best_d2 = f64::INFINITY;
        for (k, n) in self.nodes[lo..=hi].iter().enumerate() {
            let d2 = (n.x_m - p.x).powi(2) + (n.y_m - p.y).powi(2);
            if d2 < best_d2 {
                best_d2 = d2;
                best = lo + k;
            }
        }
        let s_lo = self.nodes[best.saturating_sub(1).max(lo)].s_m;
        let s_hi = self.nodes[(best + 1).min(hi)].s_m;
        let mut s = self.nodes[best].s_m;
        for _ in 0..8 {
            let rp = self.eval_plan(s);
            let t = rp.tangent();
            let d = Vector2::new(p.x - rp.position.x, p.y - rp.position.y);
            // f(s) = t·d; f'(s) ≈ −1 + κ·(n·d)
            let f = t.dot(&d);
            let fp = -1.0 + rp.curvature_1pm * rp.left_normal().dot(&d);
            if fp.abs() < 1e-9 {
                break;
            }
            let step = -f / fp;
            s = (s + step).clamp(s_lo, s_hi);
            if step.abs() < 1e-10 {
                break;
            }
        }
        let rp = self.eval_plan(s);
        let d = Vector2::new(p.x - rp.position.x, p.y - rp.position.y);
        Projection {
            s_m: s.clamp(0.0, self.length_m()),
            lateral_m: rp.left_normal().dot(&d),
            heading_error_rad: wrap_angle(rp.heading_rad - heading_rad),
        }
    }
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

/// d(grade)/ds at a node by central differences (one-sided at the ends).
fn dgrade(c: &Centreline, i: usize) -> f64 {
    let n = &c.nodes;
    let (lo, hi) = (i.saturating_sub(1), (i + 1).min(n.len() - 1));
    (n[hi].grade - n[lo].grade) / (n[hi].s_m - n[lo].s_m)
}

/// Heading is stored unwrapped; the interpolated direction comes from the curve derivative,
/// unwrapped onto the branch of the node headings so the result stays continuous.
fn blend_heading(ha: f64, hb: f64, d1: Vector2<f64>) -> f64 {
    let raw = d1.y.atan2(d1.x);
    let reference = 0.5 * (ha + hb);
    reference + wrap_angle(raw - reference)
}

/// Quintic Hermite basis on [0,1] at one t, with its first and second derivatives: computed once
/// per evaluation and shared by x, y and z.
struct HermiteBasis {
    h: [f64; 6],
    dh: [f64; 6],
    ddh: [f64; 6],
}

impl HermiteBasis {
    fn at(t: f64) -> Self {
        let (t2, t3) = (t * t, t * t * t);
        let (t4, t5) = (t3 * t, t3 * t2);
        Self {
            h: [
                1.0 - 10.0 * t3 + 15.0 * t4 - 6.0 * t5,
                t - 6.0 * t3 + 8.0 * t4 - 3.0 * t5,
                0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5,
                0.5 * t3 - t4 + 0.5 * t5,
                -4.0 * t3 + 7.0 * t4 - 3.0 * t5,
                10.0 * t3 - 15.0 * t4 + 6.0 * t5,
            ],
            dh: [
                -30.0 * t2 + 60.0 * t3 - 30.0 * t4,
                1.0 - 18.0 * t2 + 32.0 * t3 - 15.0 * t4,
                t - 4.5 * t2 + 6.0 * t3 - 2.5 * t4,
                1.5 * t2 - 4.0 * t3 + 2.5 * t4,
                -12.0 * t2 + 28.0 * t3 - 15.0 * t4,
                30.0 * t2 - 60.0 * t3 + 30.0 * t4,
            ],
            ddh: [
                -60.0 * t + 180.0 * t2 - 120.0 * t3,
                -36.0 * t + 96.0 * t2 - 60.0 * t3,
                1.0 - 9.0 * t + 18.0 * t2 - 10.0 * t3,
                3.0 * t - 12.0 * t2 + 10.0 * t3,
                -24.0 * t + 84.0 * t2 - 60.0 * t3,
                60.0 * t - 180.0 * t2 + 120.0 * t3,
            ],
        }
    }

    /// Coefficients in basis order from end data `[f, h·f', h²·f'']` at t = 0 and t = 1.
    fn coefficients(a: [f64; 3], b: [f64; 3]) -> [f64; 6] {
        [a[0], a[1], a[2], b[2], b[1], b[0]]
    }

    fn dot(w: &[f64; 6], c: &[f64; 6]) -> f64 {
        w.iter().zip(c.iter()).map(|(w, c)| w * c).sum::<f64>()
    }

    fn value(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        Self::dot(&self.h, &Self::coefficients(a, b))
    }

    /// (value, d/dt, d²/dt²).
    fn all(&self, a: [f64; 3], b: [f64; 3]) -> (f64, f64, f64) {
        let c = Self::coefficients(a, b);
        (
            Self::dot(&self.h, &c),
            Self::dot(&self.dh, &c),
            Self::dot(&self.ddh, &c),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(radius: f64, cx: f64, cy: f64) -> Centreline {
        let len = radius * std::f64::consts::PI * 1.5;
        Centreline::resample(0.0, len, |s| {
            let th = s / radius;
            Node {
                s_m: s,
                x_m: cx + radius * th.sin(),
                y_m: cy + radius * (1.0 - th.cos()),
                z_m: 0.0,
                heading_rad: th,
                curvature_1pm: 1.0 / radius,
                grade: 0.0,
                superelevation: 0.0,
            }
        })
        .unwrap()
    }

    #[test]
    fn eval_between_nodes_stays_on_a_circle() {
        let c = circle(300.0, 0.0, 0.0);
        for k in 0..1000 {
            let s = 0.137 + k as f64 * 0.7;
            let rp = c.eval(s);
            let r = (rp.position.x.powi(2) + (rp.position.y - 300.0).powi(2)).sqrt();
            assert!((r - 300.0).abs() < 1e-6, "radius {r} at s {s}");
            assert!((rp.curvature_1pm - 1.0 / 300.0).abs() < 1e-6);
            assert!((rp.heading_rad - s / 300.0).abs() < 1e-6);
        }
    }

    #[test]
    fn projection_onto_a_circle_recovers_station_and_offset() {
        let c = circle(300.0, 0.0, 0.0);
        let mut s_prev = None;
        for k in 0..200 {
            let s = 5.0 + k as f64 * 3.3;
            let off = ((k as f64) * 0.37).sin() * 2.0;
            let th = s / 300.0;
            let r = 300.0 - off; // + left = towards the centre of a left turn
            let p = Point2::new(r * th.sin(), 300.0 - r * th.cos());
            let pr = match s_prev {
                None => c.project_global(p, th),
                Some(sp) => c.project_near(p, th, sp, 20.0),
            };
            assert!(
                (pr.lateral_m - off).abs() < 1e-3,
                "offset {} vs {off}",
                pr.lateral_m
            );
            assert!((pr.s_m - s).abs() < 1e-2, "station {} vs {s}", pr.s_m);
            assert!(pr.heading_error_rad.abs() < 1e-6);
            s_prev = Some(pr.s_m);
        }
    }

    #[test]
    fn wrap_angle_maps_into_half_open_interval() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
        assert!((wrap_angle(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
