//! The closed loop of one scenario: physics every tick, controllers every 10 ms, one trace
//! sample per controller tick.

use std::borrow::Borrow;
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
    ControlGeometry, ControllerInternals, CurvatureToSteer, LateralController, Observation,
    low_pass_gain,
};
use crate::metrics::{ScenarioMetrics, Timing};
use crate::road::mesh::RoadMesh;
use crate::road::{Localiser, Road, shipped_path};
use crate::units::G_MPS2;
use crate::vehicle::{BodyState, PerPoint, Plant, Point, StartPose, VehicleParams, VehicleState};

/// Controller period, s: 100 Hz (paper S-01).
pub const CONTROL_DT_S: f64 = crate::control::CONTROL_PERIOD_S;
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
fn tracking_point(state: &VehicleState, tp: &Point) -> Result<(Point3<f64>, BodyState), SimError> {
    tp.locate(state).map(|(p, body)| (p, *body)).ok_or_else(|| {
        SimError::Config(format!(
            "tracking point {} needs a trailer; this vehicle has none",
            tp.name()
        ))
    })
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
    let mut sim = Simulation::new(prep)?;
    let mut lateral = prep
        .scenario
        .controller
        .build(&sim.geometry(), prep.map.clone())?;
    sim.drive(lateral.as_mut(), |sim| {
        let n = sim.samples().len();
        if n > 0 && n % 100 == 0 {
            progress(sim.fraction_done());
        }
        !interrupt.load(Ordering::Relaxed)
    })?;
    Ok(sim.finish())
}

/// The truth at one controller tick, measured by [`Simulation::observe`] and recorded by
/// [`Simulation::apply`].
struct Tick {
    state: VehicleState,
    time_s: f64,
    station_m: f64,
    point: Point3<f64>,
    /// Course of the tracking point (low-passed sideslip on the body heading).
    course_rad: f64,
    /// Heading of the body the tracking point belongs to.
    body_heading_rad: f64,
    cte_tracking_m: f64,
    cte_m: PerPoint<f64>,
    heading_error_rad: f64,
    body_corners: Vec<[super::CornerOnPath; 4]>,
}

/// The closed loop of one scenario, one controller tick at a time, for a controller that lives
/// outside the loop (Python, another process): [`Self::observe`] then [`Self::apply`] each
/// 10 ms tick, until `apply` says the run ended, then [`Self::finish`]. `P` is `&Prepared` or
/// an owning handle such as `Arc<Prepared>`.
pub struct Simulation<P: Borrow<Prepared>> {
    prep: P,
    plant: Plant,
    speed: SpeedController,
    tracking_point: Point,
    ticks_per_control: usize,
    /// (time, station) of the last stall checkpoint.
    stall_check: (f64, f64),
    samples: Vec<TraceSample>,
    events: Vec<Event>,
    /// Tracking point, then each of [`Point::MEASURED`].
    trackers: [Localiser; 1 + Point::MEASURED.len()],
    corners: super::corners::CornerProbe,
    sensor: Sensor,
    /// Steer angle, steer rate, LUT: whether each was saturated at the last tick.
    saturated: [bool; 3],
    /// The controller's optimiser status at the last tick, if it failed.
    solver_failure: Option<&'static str>,
    slip_lp_rad: f64,
    /// The tick observed and not yet applied.
    pending: Option<Tick>,
    ended: bool,
    interrupted: bool,
    wall: Instant,
}

impl<P: Borrow<Prepared>> Simulation<P> {
    /// A fresh plant at the scenario's start pose, at t = 0.
    pub fn new(prep: P) -> Result<Self, SimError> {
        let wall = Instant::now();
        let p = prep.borrow();
        let scn = &p.scenario;
        let start_station = p.start_station_m;
        let plant = start_plant(p)?;
        let speed = speed_controller(&p.params)?;
        Ok(Self {
            plant,
            speed,
            tracking_point: scn.controller.tracking_point(),
            ticks_per_control: (CONTROL_DT_S / scn.physics.dt_s).round().max(1.0) as usize,
            stall_check: (0.0, start_station),
            samples: Vec::new(),
            events: Vec::new(),
            trackers: std::array::from_fn(|_| Localiser::starting_at(start_station)),
            corners: super::corners::CornerProbe::new(&p.params, start_station),
            sensor: Sensor::new(scn.disturbances.sensing.as_ref(), scn.seed),
            saturated: [false; 3],
            solver_failure: None,
            slip_lp_rad: 0.0,
            pending: None,
            ended: false,
            interrupted: false,
            wall,
            prep,
        })
    }

    pub fn prepared(&self) -> &Prepared {
        self.prep.borrow()
    }

    /// The geometry the controllers are built with.
    pub fn geometry(&self) -> ControlGeometry {
        control_geometry(&self.prepared().params)
    }

    /// The samples recorded so far, one per applied tick.
    pub fn samples(&self) -> &[TraceSample] {
        &self.samples
    }

    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Whether the run has ended (end station, duration, no progress, divergence, controller
    /// failure, interrupt); `observe` and `apply` refuse after it.
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Fraction of the run done, by station or by `duration_s`, whichever is further.
    pub fn fraction_done(&self) -> f64 {
        let prep = self.prepared();
        let Some(last) = self.samples.last() else {
            return 0.0;
        };
        let by_station =
            (last.station_m - prep.start_station_m) / (prep.end_station_m - prep.start_station_m);
        let by_time = prep.scenario.duration_s.map_or(0.0, |d| last.time_s / d);
        by_station.max(by_time).clamp(0.0, 1.0)
    }

    fn refuse_if_ended(&self, what: &str) -> Result<(), SimError> {
        if self.ended {
            return Err(SimError::Config(format!(
                "scenario '{}': {what} after the run ended at t = {:.2} s (start a new run)",
                self.prepared().scenario.name,
                self.plant.time_s()
            )));
        }
        Ok(())
    }

    /// Measure the truth at this controller tick and return what the controller sees: the
    /// tracking point's pose after the scenario's sensing noise and latency.
    pub fn observe(&mut self) -> Result<Observation<'_>, SimError> {
        self.refuse_if_ended("observe")?;
        if self.pending.is_some() {
            return Err(SimError::Config(format!(
                "scenario '{}': observe called twice at t = {} s without apply",
                self.prepared().scenario.name,
                self.plant.time_s()
            )));
        }
        let tick = self.measure()?;
        let truth = Observation {
            time_s: tick.time_s,
            position: Point2::new(tick.point.x, tick.point.y),
            heading_rad: tick.course_rad,
            body_heading_rad: tick.body_heading_rad,
            speed_mps: tick.state.speed_mps,
            yaw_rate_radps: tick.state.yaw_rate_radps,
            steer_measured_rad: tick.state.steer_rad,
            articulation_rad: tick.state.articulation_rad,
            road: self.prep.borrow().road.as_ref(),
        };
        self.pending = Some(tick);
        Ok(self.sensor.observe(truth))
    }

    /// Tracking point, its course, and every point's projection on the path.
    fn measure(&mut self) -> Result<Tick, SimError> {
        let prep = self.prep.borrow();
        let road = prep.road.as_ref();
        let state = self.plant.state();
        let (p, body) = tracking_point(&state, &self.tracking_point)?;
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
        self.slip_lp_rad +=
            (slip - self.slip_lp_rad) * low_pass_gain(prep.scenario.course_filter_s);
        let course = body_heading + self.slip_lp_rad;
        let [tracker, measured @ ..] = &mut self.trackers;
        let tracked = tracker.locate(road, p.xy(), course);
        let mut measured = measured.iter_mut();
        // `from_fn` visits the points in `Point::MEASURED` order, the trackers' order.
        let cte_m = PerPoint::from_fn(|point| {
            let tracker = measured.next()?;
            let (q, body) = point.locate(&state)?;
            Some(tracker.locate(road, q.xy(), body.yaw_rad()).lateral_m)
        });
        Ok(Tick {
            time_s: self.plant.time_s(),
            station_m: tracked.s_m,
            point: p,
            course_rad: course,
            body_heading_rad: body_heading,
            cte_tracking_m: tracked.lateral_m,
            cte_m,
            heading_error_rad: tracked.heading_error_rad,
            body_corners: self.corners.sample(road, &state),
            state,
        })
    }

    fn take_pending(&mut self, what: &str) -> Result<Tick, SimError> {
        self.refuse_if_ended(what)?;
        self.pending.take().ok_or_else(|| {
            SimError::Config(format!(
                "scenario '{}': {what} called at t = {} s before observe",
                self.prepared().scenario.name,
                self.plant.time_s()
            ))
        })
    }

    /// Apply the controller's steer command to the observed tick: set the actuator, speed and
    /// wind commands, record the sample and its events, and advance the physics to the next
    /// controller tick. Returns whether the run ended.
    pub fn apply(
        &mut self,
        steer_cmd_rad: f64,
        internals: ControllerInternals,
        compute_s: f64,
    ) -> Result<bool, SimError> {
        let tick = self.take_pending("apply")?;
        let target_speed_mps = self.command(&tick, steer_cmd_rad)?;
        self.saturation_events(&tick, &internals);
        // After `command`, so the wind loads are this tick's.
        let wind_n = super::trace::crosswind_side_forces_n(&self.plant, &tick.state);
        let sample = trace_sample(
            tick,
            steer_cmd_rad,
            target_speed_mps,
            wind_n,
            internals,
            compute_s,
        );
        self.samples.push(sample);
        self.ended = self.reached_end() || self.advance();
        Ok(self.ended)
    }

    /// The controller could not give a command at the observed tick: a controller-failure
    /// event ends the run.
    pub fn controller_failed(&mut self, message: String) -> Result<(), SimError> {
        let tick = self.take_pending("controller_failed")?;
        self.events.push(Event {
            time_s: tick.time_s,
            station_m: tick.station_m,
            kind: EventKind::ControllerFailure,
            message,
        });
        self.ended = true;
        Ok(())
    }

    /// Stop the run here; it fails as "interrupted before the end".
    pub fn interrupt(&mut self) {
        self.interrupted = true;
        self.ended = true;
        self.pending = None;
    }

    /// Steer, drive/brake and crosswind commands for the coming period; the target speed.
    fn command(&mut self, tick: &Tick, steer_cmd_rad: f64) -> Result<f64, SimError> {
        let prep = self.prep.borrow();
        let (state, station) = (&tick.state, tick.station_m);
        self.plant.set_steer_command(steer_cmd_rad);
        let target = prep.speed.target_mps(station);
        let lon = self.speed.step(
            target,
            prep.speed.target_accel_mps2(station),
            state.speed_mps,
            prep.road.eval(station).grade,
            CONTROL_DT_S,
        );
        self.plant
            .set_longitudinal(lon.drive_force_n, lon.brake_force_n);
        if let Some(wind) = &prep.scenario.disturbances.crosswind {
            let (tractor, trailer) = wind.loads(&prep.params, state, tick.time_s);
            self.plant.set_external_loads(tractor, trailer);
        }
        Ok(target)
    }

    /// An event for each saturation channel that became active at this tick, and for the
    /// controller's optimiser when it starts failing (or fails differently).
    fn saturation_events(&mut self, tick: &Tick, internals: &ControllerInternals) {
        for (flag, (i, channel)) in [
            internals.steer_saturated,
            internals.rate_saturated,
            internals.lut_saturated,
        ]
        .into_iter()
        .zip([(0, "steer_angle"), (1, "steer_rate"), (2, "lut")])
        {
            if flag && !self.saturated[i] {
                self.events.push(Event {
                    time_s: tick.time_s,
                    station_m: tick.station_m,
                    kind: EventKind::Saturation {
                        channel: channel.into(),
                    },
                    message: format!("{channel} saturation began"),
                });
            }
            self.saturated[i] = flag;
        }
        if let Some(status) = internals.solver_failure
            && internals.solver_failure != self.solver_failure
        {
            self.events.push(Event {
                time_s: tick.time_s,
                station_m: tick.station_m,
                kind: EventKind::SolverFailure {
                    status: status.into(),
                },
                message: format!("the controller's QP gave no solution ({status}); fell back to the unconstrained optimum"),
            });
        }
        self.solver_failure = internals.solver_failure;
    }

    /// End station, duration, time limit or stall at the last sample (the latter two as
    /// events).
    fn reached_end(&mut self) -> bool {
        let Some(last) = self.samples.last() else {
            return false;
        };
        let (time_s, station) = (last.time_s, last.station_m);
        let prep = self.prep.borrow();
        let duration = prep.scenario.duration_s.unwrap_or(f64::INFINITY);
        if station >= prep.end_station_m || time_s >= duration {
            return true;
        }
        if let Some(e) = no_progress(prep, &mut self.stall_check, time_s, station) {
            self.events.push(e);
            return true;
        }
        false
    }

    /// Physics up to the next controller tick; true (and a divergence event) when the plant
    /// diverged.
    fn advance(&mut self) -> bool {
        for _ in 0..self.ticks_per_control {
            if let Err(e) = self.plant.step() {
                let station = self
                    .samples
                    .last()
                    .map_or(self.prepared().start_station_m, |s| s.station_m);
                let (body, quantity) = match &e {
                    crate::vehicle::VehicleError::Diverged { body, quantity, .. } => {
                        (body.clone(), quantity.clone())
                    }
                    _ => ("plant".to_string(), "step".to_string()),
                };
                self.events.push(Event {
                    time_s: self.plant.time_s(),
                    station_m: station,
                    kind: EventKind::Divergence { body, quantity },
                    message: e.to_string(),
                });
                return true;
            }
        }
        false
    }

    /// Run `lateral` to the end of the run. `go_on` is asked before each tick; `false`
    /// interrupts the run there.
    pub fn drive(
        &mut self,
        lateral: &mut dyn LateralController,
        mut go_on: impl FnMut(&Self) -> bool,
    ) -> Result<(), SimError> {
        while !self.ended {
            if !go_on(self) {
                self.interrupt();
                break;
            }
            let obs = self.observe()?;
            let t0 = Instant::now();
            let steer = lateral.step(&obs);
            let compute_s = t0.elapsed().as_secs_f64();
            match steer {
                Ok(d) => {
                    self.apply(d, lateral.internals().clone(), compute_s)?;
                }
                Err(e) => {
                    self.controller_failed(format!("controller '{}' failed: {e}", lateral.name()))?
                }
            }
        }
        Ok(())
    }

    /// The trace, its metrics and failures.
    pub fn finish(self) -> RunOutput {
        let prep = self.prep.borrow();
        let scn = &prep.scenario;
        let trace = Trace {
            scenario: scn.name.clone(),
            sample_dt_s: CONTROL_DT_S,
            samples: self.samples,
            events: self.events,
        };
        let lanes = scn.metrics.lane_lines(prep.road.as_ref());
        let metrics = ScenarioMetrics::of(&trace, &scn.metrics, &lanes);
        let mut failures = crate::metrics::failure_reasons(&trace, metrics.as_ref());
        if self.interrupted {
            failures.push("interrupted before the end".into());
        }
        let timing = Timing::of(&trace, self.wall.elapsed().as_secs_f64());
        RunOutput {
            trace,
            metrics,
            timing,
            failures,
            interrupted: self.interrupted,
        }
    }
}

/// The plant at the scenario's start: on the road at the start station, offset and turned as
/// the scenario asks, at the target speed, with its tyre and friction disturbances.
fn start_plant(prep: &Prepared) -> Result<Plant, SimError> {
    let scn = &prep.scenario;
    let start = prep.road.eval(prep.start_station_m);
    let n = start.left_normal();
    let mut plant = Plant::new(
        &prep.plant_params,
        prep.mesh.colliders()?,
        StartPose {
            x_m: start.position.x + n.x * scn.initial_offset_m,
            y_m: start.position.y + n.y * scn.initial_offset_m,
            z_m: start.surface_z_at(scn.initial_offset_m),
            yaw_rad: start.heading_rad + scn.initial_heading_offset_rad,
            // On the road's grade and cross-slope, so every axle starts on the surface.
            pitch_rad: start.grade.atan(),
            roll_rad: -start.superelevation.atan(),
            speed_mps: prep.speed.target_mps(prep.start_station_m),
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
    Ok(plant)
}

/// The trace sample of one applied tick.
fn trace_sample(
    tick: Tick,
    steer_cmd: f64,
    target: f64,
    crosswind_side_force_n: [Option<f64>; 2],
    internals: ControllerInternals,
    compute_s: f64,
) -> TraceSample {
    let state = tick.state;
    let p = tick.point;
    TraceSample {
        time_s: tick.time_s,
        station_m: tick.station_m,
        tractor: pose(&state.tractor),
        fifth_wheel: state.fifth_wheel.as_ref().map(pose),
        trailer: state.trailer.as_ref().map(pose),
        tracking_point: arr(&p),
        points: PerPoint::from_fn(|point| point.locate(&state).map(|(q, _)| arr(&q))),
        cte_tracking_m: tick.cte_tracking_m,
        cte_m: tick.cte_m,
        body_corners: tick.body_corners,
        heading_error_rad: tick.heading_error_rad,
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
        crosswind_side_force_n,
        controller: internals,
        controller_compute_s: compute_s,
    }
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
