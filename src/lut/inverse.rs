//! The runtime map (docs/design/controller.md §7.3 items 4–5): (tracking point, speed, desired
//! curvature) → road-wheel steer, by interpolation over the monotone part of each measured speed
//! curve.
//!
//! Per point and speed row the trusted cells, prefixed by the origin (odd symmetry), form a
//! piecewise-linear curve δ(|κ|) on its native knots (no resampling, so the small curvatures of
//! high-speed rows keep their resolution). At a query speed the two neighbouring rows are blended
//! linearly in v: bilinear in (v, |κ|), sign restored. A centreline point between two recorded
//! points (e.g. 1.25 m behind the steer axle) blends the neighbouring point tables linearly in
//! position as well; in steady state every tractor point moves on a circle about one centre, so the
//! curvature varies smoothly along the centreline and 0.5 m spacing keeps this error far below
//! the table's own. `curvature_for` is the exact inverse of the same blend, so steer → curvature
//! → steer round-trips inside the table. Outside the table (speed, curvature, or a centreline point
//! beyond the recorded ones) the value clamps to the edge and `saturated` is set.

use std::path::Path;

use crate::control::{CurvatureToSteer, SteerLookup};
use crate::vehicle::Point;

use super::LutError;
use super::table::LutTable;

/// δ(|κ|) of one point at one speed: knots (κ, δ), both strictly ascending from (0, 0); and the
/// point's sideslip β(|κ|) on the same knots (from β = 0 on the straight), when every knot's cell
/// recorded it.
#[derive(Debug, Clone)]
struct Curve {
    knots: Vec<(f64, f64)>,
    sideslip: Option<Vec<(f64, f64)>>,
}

impl Curve {
    fn max_curvature(&self) -> f64 {
        self.knots.last().map_or(0.0, |k| k.0)
    }

    /// δ at |κ| = `k`, clamped to the last knot beyond it.
    fn steer(&self, k: f64) -> f64 {
        interp(&self.knots, k, |p| p.0, |p| p.1)
    }

    /// β at |κ| = `k` for a left turn (odd in κ), clamped like [`Curve::steer`].
    fn sideslip(&self, k: f64) -> Option<f64> {
        Some(interp(self.sideslip.as_ref()?, k, |p| p.0, |p| p.1))
    }
}

/// Piecewise-linear y(x) over knots ascending in x, clamped at the last knot.
fn interp<T>(knots: &[T], x: f64, kx: impl Fn(&T) -> f64, ky: impl Fn(&T) -> f64) -> f64 {
    let Some(last) = knots.last() else {
        return 0.0;
    };
    if x >= kx(last) {
        return ky(last);
    }
    let i = knots.partition_point(|k| kx(k) <= x).max(1);
    let (a, b) = (&knots[i - 1], &knots[i]);
    let t = (x - kx(a)) / (kx(b) - kx(a));
    ky(a) + t * (ky(b) - ky(a))
}

/// One tracking point's rows; `speeds_mps[i]` goes with `curves[i]`. Rows without a trusted cell
/// are left out.
#[derive(Debug, Clone)]
struct PointCurves {
    speeds_mps: Vec<f64>,
    curves: Vec<Curve>,
}

impl PointCurves {
    fn from_table(table: &LutTable, index: usize) -> Self {
        let mut speeds_mps = Vec::new();
        let mut curves = Vec::new();
        for row in &table.rows {
            let mut knots = vec![(0.0, 0.0)];
            let mut sideslip = Some(vec![(0.0, 0.0)]);
            for cell in &row.cells {
                let Some(k) = cell.trusted_curvature(index) else {
                    continue;
                };
                let k = k.abs();
                if k <= knots.last().map_or(0.0, |p| p.0) {
                    break; // past the monotone part
                }
                knots.push((k, cell.steer_rad));
                // Grid cells steer left, so their sideslip is already the left-turn value.
                let beta = cell.points.get(index).and_then(|p| p.sideslip_rad);
                sideslip = sideslip.zip(beta).map(|(mut b, beta)| {
                    b.push((k, beta));
                    b
                });
            }
            if knots.len() > 1 {
                speeds_mps.push(row.speed_mps);
                curves.push(Curve { knots, sideslip });
            }
        }
        Self { speeds_mps, curves }
    }

    /// The two rows around `v` with the weight of the upper one; `true` if v is outside.
    fn bracket(&self, v: f64) -> ([(usize, f64); 2], bool) {
        let n = self.speeds_mps.len();
        if v <= self.speeds_mps[0] || n == 1 {
            let outside = v < self.speeds_mps[0] || (n == 1 && v != self.speeds_mps[0]);
            return ([(0, 1.0), (0, 0.0)], outside);
        }
        if v >= self.speeds_mps[n - 1] {
            return ([(n - 1, 1.0), (n - 1, 0.0)], v > self.speeds_mps[n - 1]);
        }
        let i = self.speeds_mps.partition_point(|&s| s <= v);
        let t = (v - self.speeds_mps[i - 1]) / (self.speeds_mps[i] - self.speeds_mps[i - 1]);
        ([(i - 1, 1.0 - t), (i, t)], false)
    }
}

/// A weighted sum of curves: the map at one (point, speed) query.
struct Blend<'a> {
    /// Up to two points × two speed rows, in a fixed array: a lookup runs per control step and,
    /// for the model-based controllers, per previewed point, so it allocates nothing.
    slots: [Option<(f64, &'a Curve)>; 4],
    saturated: bool,
}

impl<'a> Blend<'a> {
    fn terms(&self) -> impl Iterator<Item = &(f64, &'a Curve)> {
        self.slots.iter().flatten()
    }

    fn steer(&self, k: f64) -> f64 {
        self.terms().map(|(w, c)| w * c.steer(k)).sum()
    }

    /// Blended β(|κ|); None when a blended row has no sideslip.
    fn sideslip(&self, k: f64) -> Option<f64> {
        self.terms()
            .map(|(w, c)| c.sideslip(k).map(|b| w * b))
            .sum()
    }

    /// Largest |κ| inside every blended row.
    fn inside_limit(&self) -> f64 {
        self.terms()
            .map(|(_, c)| c.max_curvature())
            .fold(f64::INFINITY, f64::min)
    }

    /// Exact inverse of [`Blend::steer`]: the blend is piecewise linear on the union of the knots.
    fn curvature(&self, d: f64) -> f64 {
        let mut ks: Vec<f64> = self
            .terms()
            .flat_map(|(_, c)| c.knots.iter().map(|k| k.0))
            .collect();
        ks.sort_by(f64::total_cmp);
        ks.dedup();
        // The blend stops rising at the largest knot; keep strictly rising points for inversion.
        let mut pts: Vec<(f64, f64)> = Vec::with_capacity(ks.len());
        for k in ks {
            let d_k = self.steer(k);
            if pts.last().is_none_or(|p| d_k > p.1) {
                pts.push((k, d_k));
            }
        }
        interp(&pts, d, |p| p.1, |p| p.0)
    }
}

/// Which recorded point(s) a [`Point`] reads.
enum PointQuery {
    Named(std::borrow::Cow<'static, str>),
    Centreline(f64),
}

/// The inverse LUT of one vehicle, all tracking points. Implements [`CurvatureToSteer`].
#[derive(Debug, Clone)]
pub struct LutMap {
    names: Vec<String>,
    /// Recorded centreline points (steer axle, every 0.5 m, drive axle), ascending in distance.
    centreline: Vec<(f64, usize)>,
    points: Vec<PointCurves>,
}

impl LutMap {
    pub fn new(table: &LutTable) -> Self {
        let mut centreline: Vec<(f64, usize)> = table
            .points
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.behind_steer_axle_m.map(|x| (x, i)))
            .collect();
        centreline.sort_by(|a, b| a.0.total_cmp(&b.0));
        let points: Vec<PointCurves> = (0..table.points.len())
            .map(|i| PointCurves::from_table(table, i))
            .collect();
        centreline.retain(|&(_, i)| !points[i].curves.is_empty());
        Self {
            names: table.points.iter().map(|p| p.name.clone()).collect(),
            centreline,
            points,
        }
    }

    /// Load the table for a vehicle file (stale tables are refused) and build the map.
    pub fn load(table: &Path, vehicle_file: &Path) -> Result<Self, LutError> {
        Ok(Self::new(&LutTable::load_for_vehicle(table, vehicle_file)?))
    }

    /// Whether the table covers a tracking point; call once before a run (the trait methods
    /// cannot fail and answer an unsupported point with a saturated zero).
    pub fn supports(&self, point: &Point) -> Result<(), LutError> {
        let ok = match query(point) {
            PointQuery::Named(n) => self.named(&n).is_some(),
            PointQuery::Centreline(_) => !self.centreline.is_empty(),
        };
        if ok {
            Ok(())
        } else {
            Err(LutError::UnsupportedPoint {
                point: point.name().into_owned(),
                available: self.names.join(", "),
            })
        }
    }

    fn named(&self, name: &str) -> Option<usize> {
        self.names
            .iter()
            .position(|n| n == name)
            .filter(|&i| !self.points[i].curves.is_empty())
    }

    /// The blend for a query: up to two points × two speed rows.
    fn blend(&self, point: &Point, speed_mps: f64) -> Option<Blend<'_>> {
        let (pts, mut saturated) = match query(point) {
            PointQuery::Named(n) => ([(self.named(&n)?, 1.0), (0, 0.0)], false),
            PointQuery::Centreline(x) => {
                let c = &self.centreline;
                let (first, last) = (c.first()?, c.last()?);
                if x <= first.0 || c.len() == 1 {
                    ([(first.1, 1.0), (0, 0.0)], x < first.0)
                } else if x >= last.0 {
                    ([(last.1, 1.0), (0, 0.0)], x > last.0)
                } else {
                    let i = c.partition_point(|p| p.0 <= x);
                    let t = (x - c[i - 1].0) / (c[i].0 - c[i - 1].0);
                    ([(c[i - 1].1, 1.0 - t), (c[i].1, t)], false)
                }
            }
        };
        let mut slots = [None; 4];
        let mut free = slots.iter_mut();
        for (p, wp) in pts {
            if wp == 0.0 {
                continue;
            }
            let pc = &self.points[p];
            let (rows, outside) = pc.bracket(speed_mps);
            saturated |= outside;
            for (r, wr) in rows.into_iter().filter(|&(_, wr)| wr > 0.0) {
                if let Some(slot) = free.next() {
                    *slot = Some((wp * wr, &pc.curves[r]));
                }
            }
        }
        Some(Blend { slots, saturated })
    }
}

fn query(point: &Point) -> PointQuery {
    match *point {
        Point::Centreline {
            behind_steer_axle_m,
        } => PointQuery::Centreline(behind_steer_axle_m),
        _ => PointQuery::Named(point.name()),
    }
}

impl CurvatureToSteer for LutMap {
    fn steer_for(&self, point: &Point, speed_mps: f64, curvature_1pm: f64) -> SteerLookup {
        steer_of(self.blend(point, speed_mps).as_ref(), curvature_1pm)
    }

    fn curvature_for(&self, point: &Point, speed_mps: f64, steer_rad: f64) -> f64 {
        self.blend(point, speed_mps)
            .map_or(0.0, |b| b.curvature(steer_rad.abs()).copysign(steer_rad))
    }

    fn steady_sideslip_rad(
        &self,
        point: &Point,
        speed_mps: f64,
        curvature_1pm: f64,
    ) -> Option<f64> {
        sideslip_of(self.blend(point, speed_mps).as_ref()?, curvature_1pm)
    }

    fn steady_for_each(
        &self,
        point: &Point,
        speed_mps: f64,
        curvatures_1pm: &[f64],
        out: &mut [(SteerLookup, Option<f64>)],
    ) {
        let b = self.blend(point, speed_mps);
        for (&k, o) in curvatures_1pm.iter().zip(out) {
            *o = (
                steer_of(b.as_ref(), k),
                b.as_ref().and_then(|b| sideslip_of(b, k)),
            );
        }
    }
}

/// The steer of a blend at a signed curvature; saturated without a blend.
fn steer_of(b: Option<&Blend<'_>>, curvature_1pm: f64) -> SteerLookup {
    let Some(b) = b else {
        return SteerLookup {
            steer_rad: 0.0,
            saturated: true,
        };
    };
    let k = curvature_1pm.abs();
    SteerLookup {
        steer_rad: b.steer(k).copysign(curvature_1pm),
        saturated: b.saturated || k > b.inside_limit(),
    }
}

/// The sideslip of a blend at a signed curvature.
fn sideslip_of(b: &Blend<'_>, curvature_1pm: f64) -> Option<f64> {
    let beta = b.sideslip(curvature_1pm.abs())?;
    Some(if curvature_1pm < 0.0 { -beta } else { beta })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lut::{Cell, PointResult, PointSpec, Procedure, SpeedRow};

    /// A table from a model κ(x behind steer axle, v, δ) with an understeer-like speed term.
    fn table(kappa: impl Fn(f64, f64, f64) -> f64) -> LutTable {
        let xs = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5];
        let points = xs
            .iter()
            .map(|&x| PointSpec {
                name: match x {
                    0.0 => "steer_axle".to_string(),
                    3.5 => "drive_axle".to_string(),
                    _ => format!("centreline_{x:.1}"),
                },
                behind_steer_axle_m: Some(x),
            })
            .collect();
        let rows = [10.0, 20.0, 30.0]
            .iter()
            .map(|&v| SpeedRow {
                speed_mps: v,
                cells: [0.5_f64, 1.0, 2.0, 4.0]
                    .iter()
                    .map(|d| {
                        let d = d.to_radians();
                        Cell {
                            steer_rad: d,
                            flags: vec![],
                            steady_at_s: Some(20.0),
                            measured: None,
                            points: xs
                                .iter()
                                .map(|&x| PointResult {
                                    curvature_1pm: Some(kappa(x, v, d)),
                                    rms_residual_m: Some(0.0),
                                    crosscheck_curvature_1pm: kappa(x, v, d),
                                    sideslip_rad: Some(model_sideslip(x, v, d)),
                                    flags: vec![],
                                })
                                .collect(),
                            error: None,
                        }
                    })
                    .collect(),
            })
            .collect();
        LutTable {
            format: crate::lut::FORMAT.into(),
            tool_version: "test".into(),
            vehicle_file: "test.json".into(),
            vehicle_sha256: String::new(),
            params_sha256: String::new(),
            physics_dt_s: 0.001,
            plant_config: serde_json::Value::Null,
            procedure: Procedure::default(),
            command: String::new(),
            points,
            rows,
            symmetry_checks: vec![],
            content_sha256: None,
        }
    }

    /// Rigid-body steady turning about a centre level with the rear axle, radius grown with v².
    fn model(x: f64, v: f64, d: f64) -> f64 {
        1.0 / model_rear_radius(v, d).hypot(3.5 - x)
    }

    fn model_rear_radius(v: f64, d: f64) -> f64 {
        (3.5 + 2e-3 * v * v) / d.tan()
    }

    /// The same turn's sideslip at x: the velocity is normal to the radius from the centre.
    fn model_sideslip(x: f64, v: f64, d: f64) -> f64 {
        ((3.5 - x) / model_rear_radius(v, d)).atan()
    }

    #[test]
    fn sideslip_is_read_at_the_curvature_and_is_odd_in_it() {
        let map = LutMap::new(&table(model));
        let (x, v, d) = (1.5, 20.0, 1.0_f64.to_radians());
        let point = Point::Centreline {
            behind_steer_axle_m: x,
        };
        let k = model(x, v, d);
        let left = map.steady_sideslip_rad(&point, v, k).unwrap();
        assert!((left - model_sideslip(x, v, d)).abs() < 1e-12, "{left}");
        let right = map.steady_sideslip_rad(&point, v, -k).unwrap();
        assert_eq!(right, -left);
        assert_eq!(map.steady_sideslip_rad(&point, v, 0.0), Some(0.0));
    }

    #[test]
    fn batch_lookup_gives_each_single_lookup() {
        let map = LutMap::new(&table(model));
        let point = Point::Centreline {
            behind_steer_axle_m: 1.2,
        };
        let v = 17.0;
        // Both signs, zero, between knots and beyond the table's edge (saturated).
        let ks = [-0.004, -0.0005, 0.0, 0.0013, 0.003, 0.5];
        let mut out = [(
            SteerLookup {
                steer_rad: f64::NAN,
                saturated: false,
            },
            None,
        ); 6];
        map.steady_for_each(&point, v, &ks, &mut out);
        for (&k, got) in ks.iter().zip(&out) {
            let single = (
                map.steer_for(&point, v, k),
                map.steady_sideslip_rad(&point, v, k),
            );
            assert_eq!(*got, single, "κ = {k}");
        }
        assert!(out[5].0.saturated);
    }

    #[test]
    fn a_table_without_sideslip_answers_none() {
        let mut t = table(model);
        for c in t.rows.iter_mut().flat_map(|r| r.cells.iter_mut()) {
            c.points[0].sideslip_rad = None;
        }
        let map = LutMap::new(&t);
        assert_eq!(
            map.steady_sideslip_rad(&Point::SteerAxle, 20.0, 0.001),
            None
        );
    }

    #[test]
    fn on_grid_lookup_returns_the_measured_steer_with_sign() {
        let map = LutMap::new(&table(model));
        let d = 2_f64.to_radians();
        let k = model(0.0, 20.0, d);
        let l = map.steer_for(&Point::SteerAxle, 20.0, -k);
        assert!((l.steer_rad + d).abs() < 1e-12 && !l.saturated, "{l:?}");
    }

    #[test]
    fn beyond_the_largest_curvature_saturates_at_the_edge() {
        let map = LutMap::new(&table(model));
        let edge = 4_f64.to_radians();
        let l = map.steer_for(&Point::SteerAxle, 20.0, 2.0 * model(0.0, 20.0, edge));
        assert!(l.saturated && (l.steer_rad - edge).abs() < 1e-12, "{l:?}");
        let slow = map.steer_for(&Point::SteerAxle, 5.0, 0.001);
        assert!(slow.saturated, "below the lowest speed must be flagged");
    }

    #[test]
    fn centreline_point_between_grid_points_matches_the_model_closely() {
        let map = LutMap::new(&table(model));
        // On a grid speed and steer, so only the interpolation between points 1.0 and 1.5 m acts.
        let (v, d) = (20.0, 2_f64.to_radians());
        let k = model(1.25, v, d);
        let l = map.steer_for(
            &Point::Centreline {
                behind_steer_axle_m: 1.25,
            },
            v,
            k,
        );
        assert!(!l.saturated);
        assert!(
            (l.steer_rad - d).abs() / d < 1e-4,
            "{} vs {}",
            l.steer_rad.to_degrees(),
            d.to_degrees()
        );
        let back = map.curvature_for(
            &Point::Centreline {
                behind_steer_axle_m: 1.25,
            },
            v,
            l.steer_rad,
        );
        assert!((back - k).abs() / k < 1e-9);
        let off = map.steer_for(
            &Point::Centreline {
                behind_steer_axle_m: -1.0,
            },
            v,
            k,
        );
        assert!(
            off.saturated,
            "a point ahead of the recorded ones is outside the table"
        );
    }

    #[test]
    fn non_monotone_tail_and_flagged_cells_are_not_used() {
        let mut t = table(model);
        // The last cell of the 20 m/s row curves less than the one before (past saturation).
        let row = &mut t.rows[1];
        let k3 = row.cells[2].points[0].curvature_1pm.unwrap();
        row.cells[3].points[0].curvature_1pm = Some(0.9 * k3);
        row.cells[1].flags.push(crate::lut::CellFlag::Unconverged);
        let map = LutMap::new(&t);
        let l = map.steer_for(&Point::SteerAxle, 20.0, 1.01 * k3);
        assert!(
            l.saturated && (l.steer_rad - 2_f64.to_radians()).abs() < 1e-12,
            "{l:?}"
        );
    }

    #[test]
    fn cells_beyond_the_friction_envelope_are_never_inverted() {
        let mut t = table(model);
        let row = &mut t.rows[1];
        let k2 = row.cells[2].points[0].curvature_1pm.unwrap();
        let steer2 = row.cells[2].steer_rad;
        row.cells[3]
            .flags
            .push(crate::lut::CellFlag::BeyondFrictionLimit);
        let map = LutMap::new(&t);
        let l = map.steer_for(&Point::SteerAxle, 20.0, 1.01 * k2);
        assert!(l.saturated && (l.steer_rad - steer2).abs() < 1e-12, "{l:?}");
    }

    #[test]
    fn trailer_point_is_unsupported_on_a_tractor_table() {
        let map = LutMap::new(&table(model));
        let e = map.supports(&Point::TrailerCg).unwrap_err();
        assert!(e.to_string().contains("steer_axle"), "{e}");
        assert!(map.supports(&Point::DriveAxle).is_ok());
        assert!(map.steer_for(&Point::Hitch, 20.0, 0.001).saturated);
    }
}
