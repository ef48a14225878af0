//! `truckbench bench`: one table of performance figures. Absolute times on shared machines are
//! noise, so every cost is also given as a ratio to a reference loop timed in the same process
//! (a fixed kinematic single-track integration), which compares across machines.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

use crate::control::ControllerConfig;
use crate::control::speed::{CurvatureCap, SpeedProfile};
use crate::runner::{self, RunOptions, RunnerError};
use crate::sim::{self, Prepared, Scenario, Suite};

/// Above this cost of one closed-loop physics step, in reference-loop steps, something is badly
/// wrong; CI fails on it. A ratio, not a real-time factor: on the shared 2-core machines the
/// reference step itself has measured 55-91 ns from one run to the next, so an absolute RTF floor
/// fails or passes with the machine's load. 1000 steps is a 20x real-time floor at a 50 ns
/// reference step (the 20x floor this replaced, at the 55 ns of the machine it was set on).
pub const MAX_REFERENCE_RATIO: f64 = 1000.0;

#[derive(Debug, Clone, Serialize)]
pub struct BenchRow {
    pub name: String,
    pub value: f64,
    pub unit: String,
    /// Cost in reference-loop steps, where the row is a cost.
    pub reference_ratio: Option<f64>,
    pub target: Option<String>,
    pub pass: Option<bool>,
}

#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub machine: String,
    pub quick: bool,
    /// Median cost of one reference step, ns.
    pub reference_step_ns: f64,
    /// Physics step of the closed-loop rows (the default), s.
    pub physics_dt_s: f64,
    pub rows: Vec<BenchRow>,
}

impl BenchReport {
    /// Closed-loop rows costing more than [`MAX_REFERENCE_RATIO`] reference steps per physics
    /// step, and a suite memory growth per pending scenario of [`MAX_MB_PER_PENDING_SCENARIO`]
    /// or more; other targets are reported, not enforced.
    pub fn hard_failures(&self) -> Vec<&BenchRow> {
        self.rows
            .iter()
            .filter(|r| {
                let slow = r.name.starts_with("closed loop")
                    && r.reference_ratio.is_some_and(|x| x > MAX_REFERENCE_RATIO);
                let grows = r.name.starts_with(MEMORY_PER_PENDING)
                    && r.value >= MAX_MB_PER_PENDING_SCENARIO;
                slow || grows
            })
            .collect()
    }

    pub fn table(&self) -> String {
        let mut out = format!(
            "truckbench bench{} on {}\nreference step (kinematic single-track, 1 kHz): {:.1} ns\nphysics dt {} ms, controller 100 Hz\n\n",
            if self.quick { " --quick" } else { "" },
            self.machine,
            self.reference_step_ns,
            self.physics_dt_s * 1e3
        );
        out.push_str("| measurement | value | unit | × reference step | target | pass |\n|---|---|---|---|---|---|\n");
        for r in &self.rows {
            out.push_str(&format!(
                "| {} | {:.3} | {} | {} | {} | {} |\n",
                r.name,
                r.value,
                r.unit,
                r.reference_ratio.map_or("—".into(), |x| format!("{x:.0}")),
                r.target.as_deref().unwrap_or("—"),
                r.pass.map_or("—", |p| if p { "yes" } else { "NO" })
            ));
        }
        out
    }
}

/// Kinematic single-track with a first-order steer lag, integrated at 1 kHz under a sine steer:
/// the yardstick every other cost is divided by. Returns ns per step (median of 5).
fn reference_step_ns(steps: usize) -> f64 {
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let (mut x, mut y, mut yaw, mut steer) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            let (dt, v, l, lag) = (0.001, 25.0, 3.5, 0.1);
            let t0 = Instant::now();
            for k in 0..steps {
                let cmd = 0.02 * (k as f64 * dt * 2.0).sin();
                steer += (cmd - steer) / lag * dt;
                yaw += v * steer.tan() / l * dt;
                x += v * yaw.cos() * dt;
                y += v * yaw.sin() * dt;
            }
            std::hint::black_box((x, y));
            t0.elapsed().as_secs_f64() * 1e9 / steps as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[2]
}

fn scenario(
    name: &str,
    vehicle: &str,
    controller: ControllerConfig,
    duration_s: f64,
) -> Result<Scenario, RunnerError> {
    let lut = format!("vehicles/{vehicle}.lut.json");
    let uses_lut = controller.uses_lut();
    Ok(Scenario {
        name: name.into(),
        road: "i84_cabbage_hill_wb".into(),
        vehicle: format!("vehicles/{vehicle}.json"),
        controller,
        label: None,
        recording: None,
        lut: uses_lut.then_some(lut),
        // The paper suite's Cabbage Hill profile: 89 km/h capped at 0.75 m/s² (mean ≈ 75 km/h).
        speed: SpeedProfile::Constant {
            kmh: 89.0,
            curvature_cap: Some(CurvatureCap {
                lat_accel_max_mps2: 0.75,
                ..Default::default()
            }),
        },
        start_station_m: 0.0,
        initial_offset_m: 0.0,
        initial_heading_offset_rad: 0.0,
        end_station_m: None,
        duration_s: Some(duration_s),
        time_limit_s: None,
        physics: Default::default(),
        course_filter_s: crate::sim::DEFAULT_COURSE_FILTER_S,
        metrics: Default::default(),
        disturbances: Default::default(),
        tags: vec!["bench".into()],
        seed: 0,
        base_dir: crate::data::root()
            .map_err(sim::SimError::from)?
            .to_path_buf(),
        sweep_point: None,
    })
}

fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Start a new peak: Linux resets the process's high-water mark to its current resident size
/// when `5` is written to `/proc/self/clear_refs`. False where that is not available.
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Name of the row with a suite's memory growth per pending scenario.
const MEMORY_PER_PENDING: &str = "suite memory per pending scenario";
/// Scenarios in the memory sweeps: short runs (60 m) on I-84, the largest shipped road.
const SMALL_SWEEP: usize = 20;
const LARGE_SWEEP: usize = 200;
/// At this growth of a suite's peak memory per scenario, MB (10⁶ bytes), or more, the suite
/// holds something per pending scenario that it should build when the scenario runs (a road and
/// its mesh were 3.6 MB per pending I-84 scenario); a hard failure of the full bench (the sweeps
/// do not run with `--quick`). Measured 0.05 MB per scenario in a fresh process and 0.23-0.26 MB
/// in the bench's (whose heap the runs before have grown), so the limit holds a 4x margin.
pub const MAX_MB_PER_PENDING_SCENARIO: f64 = 1.0;
const MB_PER_MIB: f64 = 1.048_576;

/// Peak resident memory of a sweep of `n` short I-84 runs (2 jobs, recordings and plots off),
/// MiB, with the roads it built; `None` where the peak cannot be reset.
fn sweep_peak_rss(
    n: usize,
    base: &Scenario,
    never: &AtomicBool,
) -> Result<Option<(f64, usize)>, RunnerError> {
    let suite = Suite {
        name: format!("bench_memory_{n}"),
        description: "memory sweep".into(),
        scenarios: (0..n)
            .map(|i| Scenario {
                name: format!("sweep_{i:04}"),
                ..base.clone()
            })
            .collect(),
        report: sim::ReportSpec::default(),
    };
    let dir = std::env::temp_dir().join(format!(
        "truckbench-bench-memory-{n}-{}",
        std::process::id()
    ));
    let opts = RunOptions {
        out_dir: dir.clone(),
        jobs: 2,
        shard: None,
        rerun: crate::record::RerunMode::Off,
        trace: crate::export::TraceFormat::Off,
        progress: false,
    };
    if !reset_peak_rss() {
        return Ok(None);
    }
    let outcome = runner::run_suite(&suite, &opts, never);
    let peak = peak_rss_mb();
    let _ = std::fs::remove_dir_all(&dir);
    let roads_built = outcome?.roads_built;
    Ok(peak.map(|mb| (mb, roads_built)))
}

/// A child that answers every observation with a constant: what is timed is the protocol
/// (serialising, the pipes, the child's line I/O, parsing), not a control law.
const ECHO_CHILD_PY: &str = "import sys
for line in sys.stdin:
    if line.startswith('{\"type\":\"hello\"'):
        sys.stdout.write('{\"type\":\"ready\",\"protocol\":1}\\n')
    elif line.startswith('{\"type\":\"bye\"'):
        break
    else:
        sys.stdout.write('{\"steer_cmd_rad\":0.0}\\n')
    sys.stdout.flush()
";

/// Wall time of `steps` external-controller steps (after 10 warm-up steps, the first of which
/// starts the child) on observations along I-84, µs each, sorted; `None` without `python3`.
fn external_round_trips_us(steps: usize) -> Result<Option<Vec<f64>>, RunnerError> {
    use crate::control::{ControlGeometry, ExternalConfig, Observation};
    let dir =
        std::env::temp_dir().join(format!("truckbench-bench-external-{}", std::process::id()));
    let script = dir.join("echo.py");
    std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::write(&script, ECHO_CHILD_PY))
        .map_err(|e| sim::SimError::Io {
            path: script.clone(),
            source: e,
        })?;
    let cfg = ControllerConfig::External(ExternalConfig {
        preview_offsets_m: vec![12.0],
        ..ExternalConfig::for_command(vec!["python3".into(), script.display().to_string()])
    });
    let Ok(mut ctrl) = cfg.build(&ControlGeometry::tractor(3.5), None) else {
        let _ = std::fs::remove_dir_all(&dir);
        return Ok(None);
    };
    let road = crate::road::shipped("i84_cabbage_hill_wb").map_err(sim::SimError::from)?;
    let mut times = Vec::with_capacity(steps);
    for k in 0..steps + 10 {
        let s_m = 30.0 + 0.25 * k as f64;
        let p = road.eval_plan(s_m);
        let obs = Observation {
            time_s: 0.01 * k as f64,
            position: p.position,
            heading_rad: p.heading_rad,
            body_heading_rad: p.heading_rad,
            speed_mps: 25.0,
            yaw_rate_radps: 25.0 * p.curvature_1pm,
            steer_measured_rad: 0.0,
            articulation_rad: 0.0,
            road: &road,
        };
        let t0 = Instant::now();
        let step = ctrl.step(&obs);
        let us = t0.elapsed().as_secs_f64() * 1e6;
        step.map_err(|e| sim::SimError::Config(format!("bench external controller: {e}")))?;
        if k >= 10 {
            times.push(us);
        }
    }
    drop(ctrl);
    let _ = std::fs::remove_dir_all(&dir);
    times.sort_by(f64::total_cmp);
    Ok(Some(times))
}

/// One plant step of the tractor-semitrailer on a flat plane against rapier's step alone on the
/// same world (the 3-body multibody chain with the forces held, no rays, tyres or checks), ns
/// each: medians of 5 blocks of `steps`, the two plants stepped in alternating blocks.
fn plant_vs_rapier_step_ns(steps: usize) -> Result<(f64, f64), RunnerError> {
    use crate::proving::validate;
    use crate::vehicle::{Plant, PlantConfig, StartPose, VehicleParams};
    let config = |e: crate::vehicle::VehicleError| sim::SimError::Config(e.to_string());
    let file = crate::data::root()
        .map_err(sim::SimError::from)?
        .join("vehicles/tractor_semitrailer.json");
    let params = VehicleParams::from_file(&file).map_err(config)?;
    let fresh = || -> Result<Plant, RunnerError> {
        let ground =
            validate::plane_ground(2000.0, 0.0, nalgebra::Vector3::zeros()).map_err(config)?;
        Ok(Plant::new(
            &params,
            ground,
            StartPose::at_origin(20.0),
            &PlantConfig::default(),
        )
        .map_err(config)?)
    };
    let (mut plant, mut floor) = (fresh()?, fresh()?);
    floor.step().map_err(config)?;
    let (mut plant_ns, mut floor_ns) = (Vec::new(), Vec::new());
    let mut k = 0usize;
    for _ in 0..5 {
        let t0 = Instant::now();
        for _ in 0..steps {
            plant.set_steer_command(0.02 * (k as f64 * 0.002).sin());
            plant.step().map_err(config)?;
            k += 1;
        }
        plant_ns.push(t0.elapsed().as_secs_f64() * 1e9 / steps as f64);
        let t1 = Instant::now();
        for _ in 0..steps {
            floor.step_rapier_only();
        }
        floor_ns.push(t1.elapsed().as_secs_f64() * 1e9 / steps as f64);
    }
    plant_ns.sort_by(f64::total_cmp);
    floor_ns.sort_by(f64::total_cmp);
    Ok((plant_ns[2], floor_ns[2]))
}

/// Run the benchmark set; `quick` shortens every run (CI).
pub fn run(quick: bool) -> Result<BenchReport, RunnerError> {
    let reference_ns = reference_step_ns(if quick { 200_000 } else { 2_000_000 });
    let bench = Bench {
        reference_ns,
        sim_s: if quick { 20.0 } else { 120.0 },
        clothoid: serde_json::from_value(
            serde_json::json!({"type": "clothoid", "curvature_map": {"type": "lut"}}),
        )
        .map_err(|e| sim::SimError::Config(e.to_string()))?,
    };
    let mut rows = bench.closed_loop_rows()?;
    rows.extend(bench.plant_rows(if quick { 1_000 } else { 4_000 })?);
    rows.extend(bench.controller_rows()?);
    rows.extend(bench.external_rows(if quick { 2_000 } else { 20_000 })?);
    let mut process_peak_mb = None;
    if !quick {
        rows.extend(bench.suite_rows(&mut process_peak_mb)?);
    }
    let now_mb = peak_rss_mb();
    if let Some(mb) = now_mb.map(|now| process_peak_mb.map_or(now, |p: f64| p.max(now))) {
        rows.push(BenchRow {
            name: "peak memory (resident)".into(),
            value: mb,
            unit: "MiB".into(),
            reference_ratio: None,
            target: None,
            pass: None,
        });
    }
    Ok(BenchReport {
        machine: runner::machine(),
        quick,
        reference_step_ns: reference_ns,
        physics_dt_s: crate::vehicle::PlantConfig::default().dt_s,
        rows,
    })
}

/// What every measurement of one benchmark run shares.
struct Bench {
    /// The reference step's time, ns: every time is also given in reference steps.
    reference_ns: f64,
    /// Simulated time of a closed-loop run, s.
    sim_s: f64,
    /// The paper's controller.
    clothoid: ControllerConfig,
}

impl Bench {
    /// Real-time factor of the paper's controller on Cabbage Hill, each vehicle, with and
    /// without a recording.
    fn closed_loop_rows(&self) -> Result<Vec<BenchRow>, RunnerError> {
        let (reference_ns, sim_s, clothoid) = (self.reference_ns, self.sim_s, &self.clothoid);
        let never = AtomicBool::new(false);
        let mut rows = Vec::new();
        for vehicle in ["tractor_semitrailer", "tractor_4x2"] {
            let prep = Prepared::new(&scenario(
                &format!("bench_{vehicle}"),
                vehicle,
                clothoid.clone(),
                sim_s,
            )?)?;
            let t0 = Instant::now();
            let out = sim::run(&prep, &never)?;
            let wall_off = t0.elapsed().as_secs_f64();
            let simulated = out.trace.samples.last().map_or(0.0, |s| s.time_s);
            let steps = simulated / prep.scenario.physics.dt_s;
            let rtf_off = simulated / wall_off;
            rows.push(BenchRow {
                name: format!("closed loop RTF, {vehicle}, Cabbage Hill, recording off"),
                value: rtf_off,
                unit: "× real time".into(),
                reference_ratio: Some(wall_off * 1e9 / steps / reference_ns),
                target: Some("≥ 200× (hard limit ≤ 1000 reference steps)".into()),
                pass: Some(rtf_off >= 200.0),
            });
            #[cfg(feature = "rerun")]
            {
                let dir =
                    std::env::temp_dir().join(format!("truckbench-bench-{}", std::process::id()));
                let t1 = Instant::now();
                let mut rec = crate::record::Recorder::open(
                    &crate::record::RerunMode::Save,
                    &dir,
                    &prep.scenario.name,
                )?;
                if let Some(r) = rec.as_mut() {
                    r.log_road(&prep.road, &prep.mesh)?;
                    r.log_run(
                        &prep.scenario.name,
                        &out.trace,
                        &sim::body_boxes(&prep.params),
                        &prep.road,
                    )?;
                }
                if let Some(r) = rec {
                    r.finish()?;
                }
                let wall_rec = t1.elapsed().as_secs_f64();
                let _ = std::fs::remove_dir_all(&dir);
                let rtf_on = simulated / (wall_off + wall_rec);
                rows.push(BenchRow {
                    name: format!("closed loop RTF, {vehicle}, Cabbage Hill, recording on"),
                    value: rtf_on,
                    unit: "× real time".into(),
                    reference_ratio: Some((wall_off + wall_rec) * 1e9 / steps / reference_ns),
                    target: Some("recording overhead ≤ 30 %".into()),
                    pass: Some(wall_rec <= 0.3 * wall_off),
                });
            }
        }
        Ok(rows)
    }

    /// The plant's step against rapier's alone on the same multibody chain.
    fn plant_rows(&self, steps: usize) -> Result<Vec<BenchRow>, RunnerError> {
        let reference_ns = self.reference_ns;
        let mut rows = Vec::new();
        let (plant_ns, floor_ns) = plant_vs_rapier_step_ns(steps)?;
        for (name, ns) in [
            ("plant step, tractor-semitrailer, flat plane", plant_ns),
            (
                "rapier step alone, same 3-body multibody chain, no wheels",
                floor_ns,
            ),
        ] {
            rows.push(BenchRow {
                name: name.into(),
                value: ns * 1e-3,
                unit: "µs".into(),
                reference_ratio: Some(ns / reference_ns),
                target: None,
                pass: None,
            });
        }
        rows.push(BenchRow {
            name: "rapier step alone / plant step".into(),
            value: floor_ns / plant_ns,
            unit: "ratio".into(),
            reference_ratio: None,
            target: None,
            pass: None,
        });
        Ok(rows)
    }

    /// Step-time percentiles of every shipped controller, on the semitrailer (the LQR and the MPC
    /// as a scenario runs them there: articulated, about the table's steady state).
    fn controller_rows(&self) -> Result<Vec<BenchRow>, RunnerError> {
        let (reference_ns, sim_s) = (self.reference_ns, self.sim_s);
        let never = AtomicBool::new(false);
        let mut rows = Vec::new();
        let vehicle_file = crate::data::root()
            .map_err(sim::SimError::from)?
            .join("vehicles/tractor_semitrailer.json");
        let controllers: [(&str, serde_json::Value); 7] = [
            (
                "clothoid (all enhancements)",
                serde_json::json!({"type": "clothoid", "curvature_map": {"type": "lut"}}),
            ),
            (
                "clothoid (all off)",
                serde_json::json!({"type": "clothoid", "curvature_map": {"type": "lut"}, "candidates": {"offsets_m": [0.0]},
                    "tangential_check": {"enabled": false}, "frechet": {"enabled": false}, "classification": {"enabled": false},
                    "rate_control": {"enabled": false}, "lead": {"enabled": false}}),
            ),
            ("pure pursuit", serde_json::json!({"type": "pure_pursuit"})),
            (
                "adaptive pure pursuit",
                serde_json::json!({"type": "adaptive_pure_pursuit"}),
            ),
            ("stanley", serde_json::json!({"type": "stanley"})),
            ("lqr", shipped_model_based("lqr", &vehicle_file)?),
            ("mpc", shipped_model_based("mpc", &vehicle_file)?),
        ];
        for (label, cfg) in controllers {
            let cfg: ControllerConfig =
                serde_json::from_value(cfg).map_err(|e| sim::SimError::Config(e.to_string()))?;
            let prep = Prepared::new(&scenario(
                "bench_controller",
                "tractor_semitrailer",
                cfg,
                sim_s / 2.0,
            )?)?;
            let out = sim::run(&prep, &never)?;
            let timing = crate::metrics::Timing::of(&out.trace, 1.0);
            // Reported targets (not enforced): 50 µs for the paper's controller, 20 µs for the LQR,
            // 2 ms for the MPC.
            let target_us = match label {
                "clothoid (all enhancements)" => Some(50.0),
                "lqr" => Some(20.0),
                // The target: p99 under 20 % of the 10 ms period at N = 50.
                "mpc" => Some(2000.0),
                _ => None,
            };
            for (q, v) in [
                ("p50", timing.controller_p50_us),
                ("p99", timing.controller_p99_us),
            ] {
                rows.push(BenchRow {
                    name: format!("controller step {q}, {label}"),
                    value: v,
                    unit: "µs".into(),
                    reference_ratio: Some(v * 1e3 / reference_ns),
                    target: target_us
                        .filter(|_| q == "p99")
                        .map(|t| format!("< {t} µs")),
                    pass: target_us.filter(|_| q == "p99").map(|t| v < t),
                });
            }
        }
        Ok(rows)
    }

    /// Round trip of the external-controller protocol to a Python echo child, when Python
    /// runs here.
    fn external_rows(&self, trips: usize) -> Result<Vec<BenchRow>, RunnerError> {
        let reference_ns = self.reference_ns;
        let mut rows = Vec::new();
        if let Some(times_us) = external_round_trips_us(trips)? {
            for (q, v) in [
                ("p50", crate::metrics::percentile_sorted(&times_us, 0.5)),
                ("p99", crate::metrics::percentile_sorted(&times_us, 0.99)),
            ] {
                rows.push(BenchRow {
                    name: format!("external controller round trip {q}, Python echo child"),
                    value: v,
                    unit: "µs".into(),
                    reference_ratio: Some(v * 1e3 / reference_ns),
                    target: (q == "p99").then(|| "< 200 µs".to_string()),
                    pass: (q == "p99").then_some(v < 200.0),
                });
            }
        }
        Ok(rows)
    }

    /// The full bench only: suite `quick`'s wall time and the suite runner's memory per pending
    /// scenario. `process_peak_mb` keeps the process's peak from before the sweeps reset it.
    fn suite_rows(&self, process_peak_mb: &mut Option<f64>) -> Result<Vec<BenchRow>, RunnerError> {
        let clothoid = &self.clothoid;
        let never = AtomicBool::new(false);
        let mut rows = Vec::new();
        let suite = Suite::load("quick")?;
        let dir =
            std::env::temp_dir().join(format!("truckbench-bench-quick-{}", std::process::id()));
        let opts = RunOptions {
            out_dir: dir.clone(),
            jobs: 2,
            shard: None,
            rerun: crate::record::RerunMode::Save,
            trace: crate::export::TraceFormat::Off,
            progress: false,
        };
        let t0 = Instant::now();
        runner::run_suite(&suite, &opts, &never)?;
        let wall = t0.elapsed().as_secs_f64();
        let _ = std::fs::remove_dir_all(&dir);
        rows.push(BenchRow {
            name: "suite `quick` wall time, 2 jobs, recordings on".into(),
            value: wall,
            unit: "s".into(),
            reference_ratio: None,
            target: Some("< 120 s".into()),
            pass: Some(wall < 120.0),
        });
        let mut base = scenario("sweep", "tractor_semitrailer", clothoid.clone(), 60.0)?;
        base.end_station_m = Some(60.0);
        base.metrics.settle_s = 1.0;
        // The sweeps reset the high-water mark; the process's own peak is kept from before.
        *process_peak_mb = peak_rss_mb();
        let small = sweep_peak_rss(SMALL_SWEEP, &base, &never)?;
        let large = sweep_peak_rss(LARGE_SWEEP, &base, &never)?;
        if let (Some((small_mb, _)), Some((large_mb, roads_built))) = (small, large) {
            for (n, mb) in [(SMALL_SWEEP, small_mb), (LARGE_SWEEP, large_mb)] {
                rows.push(BenchRow {
                    name: format!("suite peak memory, {n} short I-84 runs, 2 jobs"),
                    value: mb,
                    unit: "MiB".into(),
                    reference_ratio: None,
                    target: None,
                    pass: None,
                });
            }
            let per_mb = (large_mb - small_mb) * MB_PER_MIB / (LARGE_SWEEP - SMALL_SWEEP) as f64;
            rows.push(BenchRow {
                name: format!("{MEMORY_PER_PENDING} ({LARGE_SWEEP} vs {SMALL_SWEEP} runs)"),
                value: per_mb,
                unit: "MB".into(),
                reference_ratio: None,
                target: Some(format!("< {MAX_MB_PER_PENDING_SCENARIO} MB (hard limit)")),
                pass: Some(per_mb < MAX_MB_PER_PENDING_SCENARIO),
            });
            rows.push(BenchRow {
                name: format!("roads built for the {LARGE_SWEEP} runs on one road"),
                value: roads_built as f64,
                unit: "builds".into(),
                reference_ratio: None,
                target: Some("1".into()),
                pass: Some(roads_built == 1),
            });
        }
        Ok(rows)
    }
}

/// The LQR or MPC (`kind`) a scenario with `vehicle_file` and its table runs at the defaults.
fn shipped_model_based(
    kind: &str,
    vehicle_file: &std::path::Path,
) -> Result<serde_json::Value, RunnerError> {
    let mut c = serde_json::json!({ "type": kind });
    sim::complete_model_controller(&mut c, Some(vehicle_file), true, &mut Default::default())
        .map_err(|e| sim::SimError::Config(format!("{kind}: {e}")))?;
    Ok(c)
}
