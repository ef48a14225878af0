//! The closed loop of one scenario: physics every tick, controllers every 10 ms, one trace
//! sample per controller tick.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::{Point2, Point3};

use super::disturbance::Sensor;
use super::scenario::Scenario;
use super::shared::{BuiltRoad, LutCache, RoadKey};
use super::{BodyBoxes, Box3, Event, EventKind, Pose, SimError, Trace, TraceSample};
use crate::control::speed::{
    LongitudinalParams, SpeedControlConfig, SpeedController, SpeedSchedule,
};
use crate::control::{
    ControlGeometry, CurvatureToSteer, LateralController, Observation, TrackingPoint,
};
use crate::metrics::{ScenarioMetrics, Timing};
use crate::road::mesh::RoadMesh;
use crate::road::{Road, shipped_path};
use crate::units::G_MPS2;
use crate::vehicle::{BodyState, Plant, StartPose, VehicleParams, VehicleState};

/// Controller period, s: 100 Hz (paper S-01).
pub const CONTROL_DT_S: f64 = 0.01;
/// Projection window around the previous station (docs/design/controller.md §2).
const PROJECTION_WINDOW_M: f64 = 20.0;
/// Below this speed of the tracking point its course is ill-defined and the body heading is used
/// (docs/design/controller.md §1).
const COURSE_MIN_SPEED_MPS: f64 = 2.0;

/// Everything needed to run a scenario, loaded and checked before the clock starts.
pub struct Prepared {
    pub scenario: Scenario,
    /// Shared with the other scenarios of a suite on the same road.
    pub road: Arc<Road>,
    pub mesh: Arc<RoadMesh>,
    /// The vehicle file as the controllers know it.
    pub params: VehicleParams,
    /// The vehicle the plant simulates: `params` with the scenario's vehicle disturbance.
    pub plant_params: VehicleParams,
    pub map: Option<Arc<dyn CurvatureToSteer>>,
    pub speed: SpeedSchedule,
    /// Station of the steer axle at t = 0 (the scenario's, moved in so the vehicle stands on
    /// the road).
    pub start_station_m: f64,
    /// The run passes when the tracking point reaches this station.
    pub end_station_m: f64,
    /// The run fails when it has not ended by this simulated time, s.
    pub time_limit_s: f64,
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

/// The file of a road: a path to a road file (relative to `base_dir`), or a shipped name.
/// Anything that looks like a path (a separator or a .csv/.json ending) must be a file.
pub fn road_file(base_dir: &Path, name_or_path: &str) -> Result<PathBuf, SimError> {
    let path = super::scenario::resolve_path(base_dir, name_or_path);
    if path.is_file() {
        return Ok(path);
    }
    let looks_like_path = name_or_path.contains(['/', '\\'])
        || [".csv", ".json"]
            .iter()
            .any(|e| name_or_path.to_ascii_lowercase().ends_with(e));
    if looks_like_path {
        return Err(SimError::Config(format!(
            "road file {} not found{}",
            path.display(),
            relative_note(base_dir, name_or_path)
        )));
    }
    Ok(shipped_path(name_or_path)?)
}

/// For errors about a missing relative path: what it was relative to.
pub(crate) fn relative_note(base_dir: &Path, p: &str) -> String {
    if Path::new(p).is_absolute() {
        return String::new();
    }
    let base = if base_dir.as_os_str().is_empty() {
        std::env::current_dir().map_or_else(
            |_| "the working directory".into(),
            |d| format!("the working directory {}", d.display()),
        )
    } else {
        base_dir.display().to_string()
    };
    format!(" (relative paths resolve against {base})")
}

impl Prepared {
    /// Load and check everything a scenario needs, its road included.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let road = RoadKey::of_file(&road_file(&scenario.base_dir, &scenario.road)?)?.build()?;
        Self::on_road(scenario, road, &LutCache::default())
    }

    /// A scenario on a road already built (shared by a suite's runs on it), its table from
    /// `luts`.
    pub fn on_road(
        scenario: &Scenario,
        road: BuiltRoad,
        luts: &LutCache,
    ) -> Result<Self, SimError> {
        let setup = Setup::new(scenario, &road.road, luts)?;
        Ok(Self {
            scenario: scenario.clone(),
            road: road.road,
            mesh: road.mesh,
            params: setup.params,
            plant_params: setup.plant_params,
            map: setup.map,
            speed: setup.speed,
            start_station_m: setup.start_station_m,
            end_station_m: setup.end_station_m,
            time_limit_s: setup.time_limit_s,
        })
    }
}

/// Check a scenario against its road (parsed, not meshed): every error [`Prepared::on_road`]
/// would report, so a suite refuses a bad scenario before any run.
pub fn check(scenario: &Scenario, road: &Road, luts: &LutCache) -> Result<(), SimError> {
    Setup::new(scenario, road, luts).map(drop)
}

/// What a run needs besides its road, read and checked against the road.
struct Setup {
    params: VehicleParams,
    plant_params: VehicleParams,
    map: Option<Arc<dyn CurvatureToSteer>>,
    speed: SpeedSchedule,
    start_station_m: f64,
    end_station_m: f64,
    time_limit_s: f64,
}

impl Setup {
    fn new(scenario: &Scenario, road: &Road, luts: &LutCache) -> Result<Self, SimError> {
        if !(scenario.course_filter_s >= 0.0 && scenario.course_filter_s.is_finite()) {
            return Err(SimError::Config(format!(
                "scenario '{}': course_filter_s must be ≥ 0 s and finite, got {}",
                scenario.name, scenario.course_filter_s
            )));
        }
        if !(scenario.initial_heading_offset_rad.abs() < std::f64::consts::FRAC_PI_2) {
            return Err(SimError::Config(format!(
                "scenario '{}': initial_heading_offset_rad must be within ±π/2, got {}",
                scenario.name, scenario.initial_heading_offset_rad
            )));
        }
        if let Some(w) = scenario
            .metrics
            .lane_width_m
            .filter(|w| !(*w > 0.0 && w.is_finite()))
        {
            return Err(SimError::Config(format!(
                "scenario '{}': metrics.lane_width_m must be > 0 m and finite, got {w}",
                scenario.name
            )));
        }
        scenario
            .disturbances
            .validate()
            .map_err(|source| SimError::Disturbance {
                scenario: scenario.name.clone(),
                source,
            })?;
        let vehicle_path = scenario.resolve(&scenario.vehicle);
        let mut params = VehicleParams::from_file(&vehicle_path)?;
        scenario.disturbances.apply_to_vehicle(&mut params);
        // Refuses a payload the vehicle cannot carry before any physics runs.
        let plant_params = scenario
            .disturbances
            .plant_vehicle(&params)
            .map_err(|source| SimError::Disturbance {
                scenario: scenario.name.clone(),
                source,
            })?;
        let map: Option<Arc<dyn CurvatureToSteer>> = match &scenario.lut {
            Some(p) => Some(luts.get(&scenario.resolve(p), &vehicle_path)?),
            None => None,
        };
        // Build once here so a bad controller config fails before any physics runs.
        scenario
            .controller
            .build(&control_geometry(&params), map.clone())?;
        let speed = scenario.speed.schedule(road, &scenario.base_dir)?;
        let (start_station_m, end_station_m) = run_span(scenario, road, &params)?;
        check_speeds(scenario, &speed, &params, start_station_m, end_station_m)?;
        let time_limit_s = match scenario.time_limit_s {
            Some(t) => t,
            None => {
                TIME_LIMIT_FACTOR * nominal_time_s(&speed, start_station_m, end_station_m)
                    + TIME_LIMIT_MARGIN_S
            }
        };
        Ok(Self {
            params,
            plant_params,
            map,
            speed,
            start_station_m,
            end_station_m,
            time_limit_s,
        })
    }
}

/// Default time limit: this many times the speed profile's own time over the run, plus
/// [`TIME_LIMIT_MARGIN_S`]. Generous (a run that tracks its profile ends at 1×), but bounded.
const TIME_LIMIT_FACTOR: f64 = 3.0;
const TIME_LIMIT_MARGIN_S: f64 = 10.0;
/// Slowest target speed a run may ask for between its start and end stations, m/s: below it
/// the station barely advances and the run would end on its time limit, not its station.
const MIN_TARGET_SPEED_MPS: f64 = 1.0;
/// Stall guard: the run fails when the tracking point advances less than
/// [`STALL_MIN_ADVANCE_M`] in [`STALL_WINDOW_S`] of simulated time.
const STALL_WINDOW_S: f64 = 30.0;
const STALL_MIN_ADVANCE_M: f64 = 1.0;

fn config_error(scenario: &Scenario, msg: String) -> SimError {
    SimError::Config(format!("scenario '{}': {msg}", scenario.name))
}

/// Start and end station of a run, checked: times positive, end ahead of the start.
fn run_span(
    scenario: &Scenario,
    road: &Road,
    params: &VehicleParams,
) -> Result<(f64, f64), SimError> {
    let bad = |msg: String| config_error(scenario, msg);
    for (field, v) in [
        ("duration_s", scenario.duration_s),
        ("time_limit_s", scenario.time_limit_s),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && v > 0.0)
        {
            return Err(bad(format!("{field} must be > 0 s and finite, got {v}")));
        }
    }
    for (field, v) in [
        ("start_station_m", scenario.start_station_m),
        ("initial_offset_m", scenario.initial_offset_m),
    ] {
        if !v.is_finite() {
            return Err(bad(format!("{field} must be finite, got {v}")));
        }
    }
    if scenario.start_station_m < 0.0 {
        return Err(bad(format!(
            "start_station_m must be ≥ 0 m, got {}",
            scenario.start_station_m
        )));
    }
    let length_m = road.length_m();
    let end = match scenario.end_station_m {
        Some(e) if !(e.is_finite() && e > 0.0) => {
            return Err(bad(format!(
                "end_station_m must be > 0 m and finite, got {e}"
            )));
        }
        Some(e) => e.min(length_m),
        None => length_m - ROAD_END_MARGIN_M,
    };
    let rear_m = rear_extent_m(params) + START_MARGIN_M;
    let start = scenario.start_station_m.max(rear_m);
    if end <= start {
        return Err(bad(format!(
            "road '{}' is {length_m:.1} m long: the run would start at station {start:.1} m \
             (start_station_m, at least the vehicle's rear extent + {START_MARGIN_M} m = \
             {rear_m:.1} m) and end at {end:.1} m ({}); give a longer road or a later end",
            road.name,
            if scenario.end_station_m.is_some() {
                "end_station_m, at most the road length".to_string()
            } else {
                format!("the road length − {ROAD_END_MARGIN_M} m")
            }
        )));
    }
    Ok((start, end))
}

/// Refuse a speed profile the run cannot finish (too slow between start and end) or the plant
/// cannot drive (faster than its level-road top speed, or than the divergence limit).
fn check_speeds(
    scenario: &Scenario,
    speed: &SpeedSchedule,
    params: &VehicleParams,
    start_m: f64,
    end_m: f64,
) -> Result<(), SimError> {
    let top_mps = level_top_speed_mps(params).min(scenario.physics.divergence.max_speed_mps);
    let mut s = start_m;
    while s <= end_m {
        let v = speed.target_mps(s);
        if !(v >= MIN_TARGET_SPEED_MPS) {
            return Err(config_error(
                scenario,
                format!(
                    "target speed {:.2} km/h at station {s:.0} m: the run could not reach its end \
                     at {end_m:.0} m (targets between start and end must be ≥ {:.1} km/h)",
                    v * 3.6,
                    MIN_TARGET_SPEED_MPS * 3.6
                ),
            ));
        }
        if v > top_mps {
            return Err(config_error(
                scenario,
                format!(
                    "target speed {:.1} km/h at station {s:.0} m is above what the plant can \
                     drive: {:.1} km/h (the vehicle's level-road top speed from its power and \
                     drag, or physics.divergence.max_speed_mps)",
                    v * 3.6,
                    top_mps * 3.6
                ),
            ));
        }
        s += SpeedSchedule::STEP_M;
    }
    Ok(())
}

/// Speed at which wheel power η·P balances rolling resistance and drag on a level road, m/s.
fn level_top_speed_mps(p: &VehicleParams) -> f64 {
    let t = &p.tractor;
    let power_w = t.powertrain.efficiency * t.powertrain.max_power_w;
    let rolling_n = t.steer_axle.tyre.rolling_resistance * p.total_mass_kg() * G_MPS2;
    let drag = 0.5 * t.aero.air_density_kgpm3 * t.aero.cda_m2;
    let surplus = |v: f64| power_w - (rolling_n + drag * v * v) * v;
    let (mut lo, mut hi) = (0.0, 1000.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if surplus(mid) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    lo
}

/// Time the speed profile itself takes from `start_m` to `end_m`, s.
fn nominal_time_s(speed: &SpeedSchedule, start_m: f64, end_m: f64) -> f64 {
    let step = SpeedSchedule::STEP_M;
    let mut s = start_m;
    let mut t = 0.0;
    while s < end_m {
        let ds = step.min(end_m - s);
        t += ds / speed.target_mps(s + 0.5 * ds).max(MIN_TARGET_SPEED_MPS);
        s += ds;
    }
    t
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
/// Default end station: this far before the end of the road.
const ROAD_END_MARGIN_M: f64 = 20.0;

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
    pub(super) fn cte(
        &mut self,
        road: &Road,
        p: &Point3<f64>,
        heading_rad: f64,
    ) -> (f64, f64, f64) {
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

    let start_station = prep.start_station_m;
    let start = road.eval(start_station);
    let n = start.left_normal();
    let (sx, sy) = (
        start.position.x + n.x * scn.initial_offset_m,
        start.position.y + n.y * scn.initial_offset_m,
    );
    let target0 = prep.speed.target_mps(start_station);
    let mut plant = Plant::new(
        &prep.plant_params,
        prep.mesh.colliders()?,
        StartPose {
            x_m: sx,
            y_m: sy,
            z_m: start.surface_z_at(scn.initial_offset_m),
            yaw_rad: start.heading_rad + scn.initial_heading_offset_rad,
            // On the road's grade and cross-slope, so every axle starts on the surface.
            pitch_rad: start.grade.atan(),
            roll_rad: -start.superelevation.atan(),
            speed_mps: target0,
        },
        &scn.physics,
    )?;
    if let Some(k) = scn
        .disturbances
        .vehicle
        .as_ref()
        .and_then(|v| v.cornering_stiffness_scale)
    {
        plant.scale_cornering_stiffness(k);
    }
    if !scn.disturbances.friction_zones.is_empty() {
        plant.set_ground_friction(prep.mesh.friction_field(&scn.disturbances.friction_zones)?);
    }
    let geom = control_geometry(&prep.params);
    let mut lateral: Box<dyn LateralController> = scn.controller.build(&geom, prep.map.clone())?;
    let tp = scn.controller.tracking_point();
    let mut speed = speed_controller(&prep.params)?;

    let ticks_per_control = (CONTROL_DT_S / scn.physics.dt_s).round().max(1.0) as usize;
    let end_station = prep.end_station_m;
    let duration = scn.duration_s.unwrap_or(f64::INFINITY);
    let mut stall_check = (0.0, start_station);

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
            // docs/design/controller.md §1: the heading of P is the course of P's own velocity
            // above 2 m/s (the LUT maps the curvature of P's path, so the plan must start along
            // it); its sideslip against the body is low-passed (`course_filter_s`).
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
                body_corners: corners.sample(road, &state),
                heading_error_rad: heading_error,
                steer_cmd_rad: steer_cmd,
                steer_meas_rad: state.steer_rad,
                speed_mps: state.speed_mps,
                target_speed_mps: target,
                lat_accel_tractor_mps2: state.lat_accel_tractor_mps2,
                lat_accel_trailer_mps2: state.lat_accel_trailer_mps2,
                articulation_rad: state.articulation_rad,
                yaw_rate_tractor_radps: state.yaw_rate_radps,
                yaw_rate_trailer_radps: state.trailer_yaw_rate_radps,
                articulation_rate_radps: state.articulation_rate_radps,
                wheels: super::trace::wheel_samples(&state),
                crosswind_side_force_n: super::trace::crosswind_side_forces_n(&plant, &state),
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
            if let Some(e) = no_progress(prep, &mut stall_check, time_s, station) {
                events.push(e);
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
    let metrics = ScenarioMetrics::of(&trace, &scn.metrics, &scn.metrics.lane_lines(road));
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

/// The time limit or the stall guard, checked once per controller tick: an event when the run
/// must stop because it is not getting to its end.
fn no_progress(
    prep: &Prepared,
    checkpoint: &mut (f64, f64),
    time_s: f64,
    station_m: f64,
) -> Option<Event> {
    let event = |reason: &str, message: String| Event {
        time_s,
        station_m,
        kind: EventKind::NoProgress {
            reason: reason.into(),
        },
        message,
    };
    if time_s >= prep.time_limit_s {
        return Some(event(
            "time_limit",
            format!(
                "time limit {:.1} s reached at station {station_m:.1} m, before the end at {:.1} m \
                 (set time_limit_s to allow longer)",
                prep.time_limit_s, prep.end_station_m
            ),
        ));
    }
    let (t0, s0) = *checkpoint;
    if time_s - t0 >= STALL_WINDOW_S {
        if station_m - s0 < STALL_MIN_ADVANCE_M {
            return Some(event(
                "stall",
                format!(
                    "stalled: station advanced {:.2} m in the last {STALL_WINDOW_S} s (now \
                     {station_m:.1} m, end {:.1} m)",
                    station_m - s0,
                    prep.end_station_m
                ),
            ));
        }
        *checkpoint = (time_s, station_m);
    }
    None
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
