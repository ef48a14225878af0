//! The one column list of a trace file: every [`TraceSample`] field flattened, units in the
//! names. Both writers and `docs/trace-columns.md` read it.

use std::sync::Arc;

use crate::control::SegmentClass;
use crate::sim::{CORNERS, CornerOnPath, Pose, TraceSample, UNITS, WheelSample};
use crate::vehicle::Point;

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// f64; empty (CSV) or null (Parquet) when the sample has no such quantity.
    Number,
    /// true/false, never empty.
    Flag,
    /// Text; empty/null when absent.
    Text,
}

/// One cell of a column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell {
    Number(Option<f64>),
    Flag(bool),
    Text(Option<&'static str>),
}

type Read = Arc<dyn Fn(&TraceSample) -> Cell + Send + Sync>;

/// A named, documented column and how to read it from a sample.
#[derive(Clone)]
pub struct Column {
    pub name: String,
    pub kind: Kind,
    /// One line for `docs/trace-columns.md`.
    pub doc: String,
    read: Read,
}

impl Column {
    pub fn cell(&self, sample: &TraceSample) -> Cell {
        (self.read)(sample)
    }
}

/// Collects columns, each with its doc line.
struct Columns(Vec<Column>);

impl Columns {
    fn push(
        &mut self,
        name: String,
        kind: Kind,
        doc: String,
        read: impl Fn(&TraceSample) -> Cell + Send + Sync + 'static,
    ) {
        self.0.push(Column {
            name,
            kind,
            doc,
            read: Arc::new(read),
        });
    }

    fn number(
        &mut self,
        name: impl Into<String>,
        doc: impl Into<String>,
        read: impl Fn(&TraceSample) -> Option<f64> + Send + Sync + 'static,
    ) {
        self.push(name.into(), Kind::Number, doc.into(), move |s| {
            Cell::Number(read(s))
        });
    }

    fn flag(&mut self, name: &str, doc: &str, read: fn(&TraceSample) -> bool) {
        self.push(name.into(), Kind::Flag, doc.into(), move |s| {
            Cell::Flag(read(s))
        });
    }

    /// `<prefix>_x_m`, `_y_m`, `_z_m` of a world point.
    fn point(
        &mut self,
        prefix: &str,
        what: &str,
        read: impl Fn(&TraceSample) -> Option<[f64; 3]> + Send + Sync + Copy + 'static,
    ) {
        for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
            self.number(
                format!("{prefix}_{axis}_m"),
                format!("{what}, world {axis}"),
                move |s| read(s).map(|p| p[k]),
            );
        }
    }

    /// Position and world_from_body quaternion (x, y, z, w) of a body.
    fn pose(
        &mut self,
        prefix: &str,
        what: &str,
        read: impl Fn(&TraceSample) -> Option<Pose> + Send + Sync + Copy + 'static,
    ) {
        self.point(prefix, &format!("{what} origin"), move |s| {
            read(s).map(|p| p.position)
        });
        for (k, c) in ["x", "y", "z", "w"].into_iter().enumerate() {
            self.number(
                format!("{prefix}_q{c}"),
                format!("{what} world_from_body unit quaternion, {c}"),
                move |s| read(s).map(|p| p.rotation_xyzw[k]),
            );
        }
    }
}

/// Stands for a wheel's name in the documented column list.
pub const WHEEL_PLACEHOLDER: &str = "<wheel>";

/// The columns of a trace whose wheels are named `wheels` (in [`TraceSample::wheels`] order).
/// Quantities of a trailer are columns of every trace, empty without one, so every trace of a
/// vehicle layout has the same header; wheel columns follow the vehicle's wheels.
pub fn columns(wheels: &[Arc<str>]) -> Vec<Column> {
    let mut c = Columns(Vec::new());
    c.number("time_s", "simulated time", |s| Some(s.time_s));
    c.number(
        "station_m",
        "station of the tracking point on the reference path",
        |s| Some(s.station_m),
    );
    pose_columns(&mut c);
    motion_columns(&mut c);
    for (u, unit) in UNITS.into_iter().enumerate() {
        c.number(
            format!("crosswind_side_force_{unit}_n"),
            format!("crosswind force on the {unit} along its left axis; empty without crosswind"),
            move |s| s.crosswind_side_force_n[u],
        );
    }
    for (k, name) in wheels.iter().enumerate() {
        wheel_columns(&mut c, k, name);
    }
    controller_columns(&mut c);
    c.number(
        "controller_compute_s",
        "wall time of the controller step (timing: differs run to run)",
        |s| Some(s.controller_compute_s),
    );
    c.0
}

/// Where the bodies and the measured points are, and their cross-track errors and body corners
/// on the path.
fn pose_columns(c: &mut Columns) {
    c.pose(
        "tractor",
        "tractor (steer-axle centre at ground level)",
        |s| Some(s.tractor),
    );
    c.pose("fifth_wheel", "fifth-wheel plate (kingpin)", |s| {
        s.fifth_wheel
    });
    c.pose("trailer", "trailer (ground point below the kingpin)", |s| {
        s.trailer
    });
    c.point("tracking_point", "tracking point", |s| {
        Some(s.tracking_point)
    });
    for point in Point::MEASURED {
        c.point(&point.name(), point.description(), move |s| {
            s.points.at(point)
        });
    }
    let cte = "cross-track error from the point's own projection on the path, + left of it";
    c.number("cte_tracking_m", format!("tracking point {cte}"), |s| {
        Some(s.cte_tracking_m)
    });
    for point in Point::MEASURED {
        c.number(
            format!("cte_{}_m", point.name()),
            format!("{} {cte}", point.label()),
            move |s| s.cte_m.at(point),
        );
    }
    for (u, unit) in UNITS.into_iter().enumerate() {
        for (k, corner) in CORNERS.into_iter().enumerate() {
            let at = move |s: &TraceSample| -> Option<CornerOnPath> {
                s.body_corners.get(u).map(|c| c[k])
            };
            let what = format!("{unit} body {} corner", corner.replace('_', "-"));
            c.number(
                format!("{unit}_{corner}_station_m"),
                format!("{what}: station of its projection on the path"),
                move |s| at(s).map(|p| p.station_m),
            );
            c.number(
                format!("{unit}_{corner}_lateral_m"),
                format!("{what}: offset from the path, + left"),
                move |s| at(s).map(|p| p.lateral_m),
            );
        }
    }
}

/// Heading error, steering, speed and the units' lateral motion.
fn motion_columns(c: &mut Columns) {
    c.number(
        "heading_error_rad",
        "heading of the tracking point's course minus the path heading",
        |s| Some(s.heading_error_rad),
    );
    c.number("steer_cmd_rad", "road-wheel steer commanded", |s| {
        Some(s.steer_cmd_rad)
    });
    c.number(
        "steer_meas_rad",
        "road-wheel steer measured (actuator output)",
        |s| Some(s.steer_meas_rad),
    );
    c.number(
        "speed_mps",
        "tractor forward speed at the steer axle",
        |s| Some(s.speed_mps),
    );
    c.number("target_speed_mps", "speed profile target", |s| {
        Some(s.target_speed_mps)
    });
    c.number(
        "lat_accel_tractor_mps2",
        "tractor CG lateral acceleration, body frame, gravity excluded",
        |s| Some(s.lat_accel_tractor_mps2),
    );
    c.number(
        "lat_accel_trailer_mps2",
        "trailer CG lateral acceleration, body frame, gravity excluded",
        |s| s.lat_accel_trailer_mps2,
    );
    c.number(
        "articulation_rad",
        "tractor yaw minus trailer yaw about the plate normal, + turning left",
        |s| s.trailer.map(|_| s.articulation_rad),
    );
    c.number(
        "yaw_rate_tractor_radps",
        "tractor angular velocity about its body z axis",
        |s| Some(s.yaw_rate_tractor_radps),
    );
    c.number(
        "yaw_rate_trailer_radps",
        "trailer angular velocity about its body z axis",
        |s| s.yaw_rate_trailer_radps,
    );
    c.number(
        "articulation_rate_radps",
        "plate minus trailer angular velocity about the plate normal (d articulation/dt)",
        |s| s.trailer.map(|_| s.articulation_rate_radps),
    );
}

/// The columns of wheel `k` (named `name`), read from [`TraceSample::wheels`].
fn wheel_columns(c: &mut Columns, k: usize, name: &str) {
    type Of = fn(&WheelSample) -> Option<f64>;
    let fields: [(&str, &str, Of); 6] = [
        ("load_n", "vertical (normal) load", |w| Some(w.load_n)),
        (
            "slip_angle_rad",
            "slip angle, contact frame, + when the patch slides left",
            |w| Some(w.slip_angle_rad),
        ),
        (
            "slip_ratio",
            "longitudinal slip (ωR − v_x) / max(abs(v_x), v_low)",
            |w| Some(w.slip_ratio),
        ),
        (
            "force_long_n",
            "tyre force along the wheel heading, contact frame",
            |w| Some(w.force_long_n),
        ),
        (
            "force_lat_n",
            "lateral tyre force, contact frame, + left",
            |w| Some(w.force_lat_n),
        ),
        (
            "friction_mu",
            "friction coefficient of the ground under the wheel; empty when airborne",
            |w| w.friction_mu,
        ),
    ];
    for (field, doc, of) in fields {
        c.number(
            format!("wheel_{name}_{field}"),
            format!("wheel {name}: {doc}"),
            move |s| s.wheels.get(k).and_then(of),
        );
    }
    c.point(
        &format!("wheel_{name}_contact"),
        &format!("wheel {name}: contact point (empty when airborne)"),
        move |s| s.wheels.get(k).and_then(|w| w.contact),
    );
}

/// The controller's internals; the plan polyline and the rejected candidates are lists, so
/// they are not columns (the plan is in the recording; rejections are counted).
fn controller_columns(c: &mut Columns) {
    c.number(
        "controller_lookahead_m",
        "lookahead distance (controllers with one)",
        |s| s.controller.lookahead_m,
    );
    for (k, axis) in ["x", "y"].into_iter().enumerate() {
        c.number(
            format!("controller_lookahead_{axis}_m"),
            format!("lookahead point, world {axis}"),
            move |s| s.controller.lookahead_point.map(|p| p[k]),
        );
    }
    c.push(
        "controller_segment_class".into(),
        Kind::Text,
        "segment class of the road ahead: straight, moderate, tight".into(),
        |s| Cell::Text(s.controller.segment_class.map(segment_class_name)),
    );
    c.number("controller_curvature_cmd_1pm", "curvature commanded", |s| {
        s.controller.curvature_cmd_1pm
    });
    c.number(
        "controller_curvature_trim_1pm",
        "curvature added to the command for what the map misses",
        |s| s.controller.curvature_trim_1pm,
    );
    c.number(
        "controller_cte_m",
        "cross-track error the controller saw, + when the path lies left",
        |s| s.controller.cte_m,
    );
    c.number(
        "controller_rejected_count",
        "lookahead candidates rejected this step",
        |s| Some(s.controller.rejected.len() as f64),
    );
    c.number(
        "controller_plan_points",
        "points in the plan polyline (the polyline itself is in the recording)",
        |s| Some(s.controller.plan.len() as f64),
    );
    c.flag(
        "controller_no_survivor",
        "no candidate passed the checks; the cheapest was used",
        |s| s.controller.no_survivor,
    );
    c.flag(
        "controller_solver_failed",
        "the controller's QP gave no solution this step (see the run's events for the status)",
        |s| s.controller.solver_failure.is_some(),
    );
    c.flag(
        "controller_lut_saturated",
        "the curvature-to-steer table saturated",
        |s| s.controller.lut_saturated,
    );
    c.flag(
        "controller_steer_saturated",
        "steer angle limit active",
        |s| s.controller.steer_saturated,
    );
    c.flag(
        "controller_rate_saturated",
        "steer rate limit active",
        |s| s.controller.rate_saturated,
    );
}

fn segment_class_name(class: SegmentClass) -> &'static str {
    match class {
        SegmentClass::Straight => "straight",
        SegmentClass::Moderate => "moderate",
        SegmentClass::Tight => "tight",
    }
}

/// Wheel names of a trace, from its first sample (every sample lists the same wheels).
pub fn wheel_names(samples: &[TraceSample]) -> Vec<Arc<str>> {
    samples.first().map_or_else(Vec::new, |s| {
        s.wheels.iter().map(|w| w.name.clone()).collect()
    })
}

/// `docs/trace-columns.md`, generated from [`columns`] with one placeholder wheel.
pub fn markdown() -> String {
    let mut out = String::from(
        "# Trace columns\n\n\
         Generated from the column list in `src/export/columns.rs` (a test fails when this file \
         is stale; regenerate with `TRUCKBENCH_BLESS=1 cargo test --release --test integration \
         trace_export`).\n\n\
         `--trace csv|parquet` on `truckbench run` and `truckbench suite` writes one file per \
         run, `<out>/traces/<run>.csv` or `.parquet`, one row per controller tick (100 Hz); \
         results.json names it in the run's `trace_file`. Units are in the column names (`_m`, \
         `_s`, `_rad`, `_radps`, `_mps`, `_mps2`, `_n`, `_1pm`); names without a unit are \
         dimensionless. World frame: x east, y north, z up.\n\n\
         - Every trace has every column below; a quantity the run does not have (no trailer, no \
         crosswind, a controller without a lookahead, a wheel in the air) is an empty CSV cell \
         and a Parquet null. Flags are `true`/`false`.\n\
         - One group of `wheel_<wheel>_…` columns per wheel position, in the plant's order: \
         tractor axles front to rear, then the trailer's; left before right. A wheel is named \
         `<axle>_<side>` after its axle in the vehicle file: `steer_left`, `steer_right`, \
         `drive_left`, `drive_right`, and with a trailer `trailer_left`, `trailer_right`. Duals \
         are lumped into one wheel.\n\
         - Tyre forces and slips are in the wheel's contact frame (x along the wheel heading, y \
         left). The first row (t = 0) is read before the first physics step, so its tyre \
         quantities are 0.\n\n\
         | column | kind | meaning |\n|---|---|---|\n",
    );
    for col in columns(&[WHEEL_PLACEHOLDER.into()]) {
        let kind = match col.kind {
            Kind::Number => "number",
            Kind::Flag => "flag",
            Kind::Text => "text",
        };
        out.push_str(&format!("| `{}` | {kind} | {} |\n", col.name, col.doc));
    }
    out
}
