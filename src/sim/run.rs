//! The closed loop of one scenario: physics every tick, controllers every 10 ms, one trace
//! sample per controller tick.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::{Point2, Point3};

use super::disturbance::Sensor;
use super::scenario::{Scenario, resolve_path};
use super::{BodyBoxes, Box3, Event, EventKind, Pose, SimError, Trace, TraceSample};
use crate::control::speed::{
    LongitudinalParams, SpeedControlConfig, SpeedController, SpeedSchedule,
};
use crate::control::{
    ControlGeometry, CurvatureToSteer, LateralController, Observation, TrackingPoint,
};
use crate::lut::LutMap;
use crate::metrics::{ScenarioMetrics, Timing};
use crate::road::mesh::{MeshOptions, RoadMesh};
use crate::road::{Road, shipped};
use crate::vehicle::{BodyState, Plant, StartPose, VehicleParams, VehicleState};

/// Controller period, s: 100 Hz (paper S-01).
pub const CONTROL_DT_S: f64 = 0.01;
/// Projection window around the previous station (controller.md §2).
const PROJECTION_WINDOW_M: f64 = 20.0;
/// Below this speed of the tracking point its course is ill-defined and the body heading is used
/// (controller.md §1).
const COURSE_MIN_SPEED_MPS: f64 = 2.0;

/// Everything needed to run a scenario, loaded and checked before the clock starts.
pub struct Prepared {
    pub scenario: Scenario,
    pub road: Arc<Road>,
    pub mesh: RoadMesh,
    pub params: VehicleParams,
    pub map: Option<Arc<dyn CurvatureToSteer>>,
    pub speed: SpeedSchedule,
}

/// A finished run.
pub struct RunOutput {
    pub trace: Trace,
    pub metrics: Option<ScenarioMetrics>,
    pub timing: Timing,
    /// Empty when the run passed.
    pub failures: Vec<String>,
    /// True when the run was cut short by an interrupt.
    pub interrupted: bool,
}

/// Load the road: a shipped name, or a path to a road file.
pub fn load_road(name_or_path: &str) -> Result<Road, SimError> {
    let path = resolve_path(name_or_path);
    if path.is_file() {
        Ok(Road::from_file(&path)?)
    } else {
        Ok(shipped(name_or_path)?)
    }
}

impl Prepared {
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        if !(scenario.course_filter_s >= 0.0 && scenario.course_filter_s.is_finite()) {
            return Err(SimError::Config(format!(
                "scenario '{}': course_filter_s must be ≥ 0 s and finite, got {}",
                scenario.name, scenario.course_filter_s
            )));
        }
        if let Some(w) = scenario.metrics.lane_width_m.filter(|w| !(*w > 0.0 && w.is_finite())) {
            return Err(SimError::Config(format!(
                "scenario '{}': metrics.lane_width_m must be > 0 m and finite, got {w}",
                scenario.name
            )));
        }
        let road = load_road(&scenario.road)?;
        let mesh = RoadMesh::build(&road, &MeshOptions::default())?;
        scenario
            .disturbances
            .validate()
            .map_err(|source| SimError::Disturbance {
                scenario: scenario.name.clone(),
                source,
            })?;
        let mut params = VehicleParams::from_file(&resolve_path(&scenario.vehicle))?;
        scenario.disturbances.apply_to_vehicle(&mut params);
        let map: Option<Arc<dyn CurvatureToSteer>> = match &scenario.lut {
            Some(p) => Some(Arc::new(LutMap::load(
                &resolve_path(p),
                &resolve_path(&scenario.vehicle),
            )?)),
            None => None,
        };
        // Build once here so a bad controller config fails before any physics runs.
        scenario
            .controller
            .build(&control_geometry(&params), map.clone())?;
        let speed = scenario
            .speed
            .schedule(&road, &crate::sim::scenario::crate_root())?;
        Ok(Self {
            scenario: scenario.clone(),
            road: Arc::new(road),
            mesh,
            params,
            map,
            speed,
        })
    }
}

/// The geometry the controllers need, read off the vehicle file.
pub fn control_geometry(p: &VehicleParams) -> ControlGeometry {
    let t = &p.tractor;
    ControlGeometry {
        wheelbase_m: t.wheelbase_m,
        front_overhang_m: t.body.front_m,
        rear_overhang_m: (t.body.length_m - t.body.front_m - t.wheelbase_m).max(0.0),
        hitch_behind_steer_axle_m: p.hitch_behind_steer_axle_m(),
        trailer_cg_behind_hitch_m: p.trailer.as_ref().map(|tr| tr.cg_x_m),
        trailer_axle_behind_hitch_m: p.trailer.as_ref().map(|tr| tr.axle_x_m),
    }
}

/// Clearance between the rear of the vehicle and the start of the road mesh at t = 0.
const START_MARGIN_M: f64 = 5.0;

/// How far the vehicle reaches behind the steer axle, so it can start wholly on the road.
fn rear_extent_m(p: &VehicleParams) -> f64 {
    let tractor = p.tractor.body.length_m - p.tractor.body.front_m;
    let trailer = p
        .trailer
        .as_ref()
        .zip(p.hitch_behind_steer_axle_m())
        .map(|(t, h)| h + t.body.length_m - t.body.front_m);
    trailer.map_or(tractor, |t| t.max(tractor))
}

fn speed_controller(p: &VehicleParams) -> Result<SpeedController, SimError> {
    Ok(SpeedController::new(
        SpeedControlConfig::default(),
        LongitudinalParams::for_vehicle(p),
    )?)
}

fn pose(b: &BodyState) -> Pose {
    let q = b.rotation.quaternion();
    Pose {
        position: [b.position.x, b.position.y, b.position.z],
        rotation_xyzw: [q.i, q.j, q.k, q.w],
    }
}

fn arr(p: &Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

/// Position of the tracking point and the body it belongs to.
fn tracking_point(
    state: &VehicleState,
    tp: &TrackingPoint,
) -> Result<(Point3<f64>, BodyState), SimError> {
    let missing = |what: &str| {
        SimError::Config(format!(
            "tracking point {what} needs a trailer; this vehicle has none"
        ))
    };
    Ok(match tp {
        TrackingPoint::SteerAxle => (state.steer_axle, state.tractor),
        TrackingPoint::RearAxle => (state.drive_axle, state.tractor),
        TrackingPoint::Centreline {
            behind_steer_axle_m,
        } => (
            state.tractor_centreline_point(*behind_steer_axle_m),
            state.tractor,
        ),
        TrackingPoint::Hitch => (state.hitch.ok_or_else(|| missing("hitch"))?, state.tractor),
        TrackingPoint::TrailerCg => (
            state.trailer_cg.ok_or_else(|| missing("trailer_cg"))?,
            state.trailer.ok_or_else(|| missing("trailer_cg"))?,
        ),
    })
}

/// Windowed projection of one point, keeping its own previous station.
pub(super) struct Tracker {
    s_prev: Option<f64>,
}

impl Tracker {
    /// Seeded with the start station: a global first search can land on an overlapping lap
    /// (the two-lap figure-eight) for points behind the steer axle.
    pub(super) fn new(start_station_m: f64) -> Self {
        Self {
            s_prev: Some(start_station_m),
        }
    }
    pub(super) fn cte(&mut self, road: &Road, p: &Point3<f64>, heading_rad: f64) -> (f64, f64, f64) {
        let pr = road.project(
            Point2::new(p.x, p.y),
            heading_rad,
            self.s_prev,
            PROJECTION_WINDOW_M,
        );
        self.s_prev = Some(pr.s_m);
        (pr.s_m, pr.lateral_m, pr.heading_error_rad)
    }
}

/// Run a prepared scenario to its end, a divergence, a controller failure or an interrupt.
pub fn run(prep: &Prepared, interrupt: &AtomicBool) -> Result<RunOutput, SimError> {
    run_with_progress(prep, interrupt, |_| {})
}

/// [`run`], reporting the fraction done (by station) about once per simulated second.
pub fn run_with_progress(
    prep: &Prepared,
    interrupt: &AtomicBool,
    mut progress: impl FnMut(f64),
) -> Result<RunOutput, SimError> {
    let scn = &prep.scenario;
    let road = prep.road.as_ref();
    let wall = Instant::now();

    let start_station = scn
        .start_station_m
        .max(rear_extent_m(&prep.params) + START_MARGIN_M);
    let start = road.eval(start_station);
    let n = start.left_normal();
    let (sx, sy) = (
        start.position.x + n.x * scn.initial_offset_m,
        start.position.y + n.y * scn.initial_offset_m,
    );
    let target0 = prep.speed.target_mps(start_station);
    let mut plant = Plant::new(
        &prep.params,
        prep.mesh.colliders()?,
        StartPose {
            x_m: sx,
            y_m: sy,
            z_m: start.surface_z_at(scn.initial_offset_m),
            yaw_rad: start.heading_rad,
            // On the road's grade and cross-slope, so every axle starts on the surface.
            pitch_rad: start.grade.atan(),
            roll_rad: -start.superelevation.atan(),
            speed_mps: target0,
        },
        &scn.physics,
    )?;
    let geom = control_geometry(&prep.params);
    let mut lateral: Box<dyn LateralController> = scn.controller.build(&geom, prep.map.clone())?;
    let tp = scn.controller.tracking_point();
    let mut speed = speed_controller(&prep.params)?;

    let ticks_per_control = (CONTROL_DT_S / scn.physics.dt_s).round().max(1.0) as usize;
    let end_station = scn
        .end_station_m
        .unwrap_or(road.length_m() - 20.0)
        .min(road.length_m());
    let duration = scn.duration_s.unwrap_or(f64::INFINITY);

    let mut samples = Vec::new();
    let mut events = Vec::new();
    let mut trackers: [Tracker; 5] = std::array::from_fn(|_| Tracker::new(start_station));
    let mut corners = super::corners::CornerProbe::new(&prep.params, start_station);
    let mut sensor = Sensor::new(scn.disturbances.sensing.as_ref(), scn.seed);
    let mut saturated = [false; 3];
    let mut interrupted = false;
    let mut tick: usize = 0;
    let mut slip_lp_rad = 0.0_f64;
    loop {
        let state = plant.state();
        if tick % ticks_per_control == 0 {
            if interrupt.load(Ordering::Relaxed) {
                interrupted = true;
                break;
            }
            let (p, body) = tracking_point(&state, &tp)?;
            // controller.md §1: the heading of P is the course of P's own velocity above
            // 2 m/s (the LUT maps the curvature of P's path, so the plan must start along it);
            // its sideslip against the body is low-passed (`course_filter_s`).
            let body_heading = body.yaw_rad();
            let v_p = body.velocity_at(p);
            let slip = if v_p.xy().norm() > COURSE_MIN_SPEED_MPS {
                crate::road::wrap_angle(v_p.y.atan2(v_p.x) - body_heading)
            } else {
                0.0
            };
            slip_lp_rad += (slip - slip_lp_rad) * (CONTROL_DT_S / scn.course_filter_s).min(1.0);
            let course = body_heading + slip_lp_rad;
            let (station, cte_tp, heading_error) = trackers[0].cte(road, &p, course);
            let tractor_yaw = state.tractor.yaw_rad();
            let (_, cte_sa, _) = trackers[1].cte(road, &state.steer_axle, tractor_yaw);
            let (_, cte_da, _) = trackers[2].cte(road, &state.drive_axle, tractor_yaw);
            let trailer_yaw = state.trailer.map(|t| t.yaw_rad()).unwrap_or(tractor_yaw);
            let cte_hitch = state
                .hitch
                .map(|h| trackers[3].cte(road, &h, tractor_yaw).1);
            let cte_tt = state
                .trailer_axle
                .map(|a| trackers[4].cte(road, &a, trailer_yaw).1);
            let time_s = plant.time_s();

            let obs = sensor.observe(Observation {
                time_s,
                position: Point2::new(p.x, p.y),
                heading_rad: course,
                body_heading_rad: body_heading,
                speed_mps: state.speed_mps,
                yaw_rate_radps: state.yaw_rate_radps,
                steer_measured_rad: state.steer_rad,
                articulation_rad: state.articulation_rad,
                road,
            });
            let t0 = Instant::now();
            let steer = lateral.step(&obs);
            let compute_s = t0.elapsed().as_secs_f64();
            let steer_cmd = match steer {
                Ok(d) => d,
                Err(e) => {
                    events.push(Event {
                        time_s,
                        station_m: station,
                        kind: EventKind::ControllerFailure,
                        message: format!("controller '{}' failed: {e}", lateral.name()),
                    });
                    break;
                }
            };
            plant.set_steer_command(steer_cmd);
            let target = prep.speed.target_mps(station);
            let lon = speed.step(
                target,
                prep.speed.target_accel_mps2(station),
                state.speed_mps,
                road.eval(station).grade,
                CONTROL_DT_S,
            );
            plant.set_longitudinal(lon.drive_force_n, lon.brake_force_n);
            if let Some(wind) = &scn.disturbances.crosswind {
                let (tractor, trailer) = wind.loads(&prep.params, &state, time_s);
                plant.set_external_loads(tractor, trailer);
            }

            let internals = lateral.internals().clone();
            for (flag, (i, channel)) in [
                internals.steer_saturated,
                internals.rate_saturated,
                internals.lut_saturated,
            ]
            .into_iter()
            .zip([(0, "steer_angle"), (1, "steer_rate"), (2, "lut")])
            {
                if flag && !saturated[i] {
                    events.push(Event {
                        time_s,
                        station_m: station,
                        kind: EventKind::Saturation {
                            channel: channel.into(),
                        },
                        message: format!("{channel} saturation began"),
                    });
                }
                saturated[i] = flag;
            }
            samples.push(TraceSample {
                time_s,
                station_m: station,
                tractor: pose(&state.tractor),
                fifth_wheel: state.fifth_wheel.as_ref().map(pose),
                trailer: state.trailer.as_ref().map(pose),
                tracking_point: arr(&p),
                steer_axle: arr(&state.steer_axle),
                drive_axle: arr(&state.drive_axle),
                hitch: state.hitch.as_ref().map(arr),
                trailer_axle: state.trailer_axle.as_ref().map(arr),
                cte_tracking_m: cte_tp,
                cte_steer_axle_m: cte_sa,
                cte_drive_axle_m: cte_da,
                cte_hitch_m: cte_hitch,
                cte_trailer_axle_m: cte_tt,
                body_corners_lateral_m: corners.sample(road, &state),
                heading_error_rad: heading_error,
                steer_cmd_rad: steer_cmd,
                steer_meas_rad: state.steer_rad,
                speed_mps: state.speed_mps,
                target_speed_mps: target,
                lat_accel_tractor_mps2: state.lat_accel_tractor_mps2,
                lat_accel_trailer_mps2: state.lat_accel_trailer_mps2,
                articulation_rad: state.articulation_rad,
                wheel_contacts: state
                    .wheels
                    .iter()
                    .filter_map(|w| w.contact.as_ref().map(arr))
                    .collect(),
                controller: internals,
                controller_compute_s: compute_s,
            });
            if samples.len() % 100 == 0 {
                let by_station = (station - start_station) / (end_station - start_station);
                let by_time = if duration.is_finite() {
                    time_s / duration
                } else {
                    0.0
                };
                progress(by_station.max(by_time).clamp(0.0, 1.0));
            }
            if station >= end_station || time_s >= duration {
                break;
            }
        }
        if let Err(e) = plant.step() {
            let station = samples.last().map_or(start_station, |s| s.station_m);
            let (body, quantity) = match &e {
                crate::vehicle::VehicleError::Diverged { body, quantity, .. } => {
                    (body.clone(), quantity.clone())
                }
                _ => ("plant".to_string(), "step".to_string()),
            };
            events.push(Event {
                time_s: plant.time_s(),
                station_m: station,
                kind: EventKind::Divergence { body, quantity },
                message: e.to_string(),
            });
            break;
        }
        tick += 1;
    }

    let trace = Trace {
        scenario: scn.name.clone(),
        sample_dt_s: CONTROL_DT_S,
        samples,
        events,
    };
    let metrics = ScenarioMetrics::of(&trace, &scn.metrics.with_road_lane(road));
    let mut failures = crate::metrics::failure_reasons(&trace, metrics.as_ref());
    if interrupted {
        failures.push("interrupted before the end".into());
    }
    let timing = Timing::of(&trace, wall.elapsed().as_secs_f64());
    Ok(RunOutput {
        trace,
        metrics,
        timing,
        failures,
        interrupted,
    })
}

fn body_box(b: &crate::vehicle::params::BodyBox) -> Box3 {
    Box3 {
        half_extents_m: [0.5 * b.length_m, 0.5 * b.width_m, 0.5 * b.height_m],
        centre_in_body_m: [
            b.front_m - 0.5 * b.length_m,
            0.0,
            b.floor_height_m + 0.5 * b.height_m,
        ],
    }
}

/// Boxes for drawing the bodies, in each body's frame (tractor: steer-axle centre at ground
/// level; plate: kingpin; trailer: ground point below the kingpin).
pub fn body_boxes(p: &VehicleParams) -> BodyBoxes {
    BodyBoxes {
        tractor: body_box(&p.tractor.body),
        // The plate is drawn as a 0.9 m disc-sized slab just under the kingpin.
        fifth_wheel: Box3 {
            half_extents_m: [0.45, 0.45, 0.05],
            centre_in_body_m: [0.0, 0.0, -0.05],
        },
        trailer: p.trailer.as_ref().map(|t| body_box(&t.body)),
    }
}
