//! `truckbench timestep`: the time-step convergence study that chose the default physics step.
//! Every paper scenario (published rows and the lane changes) runs at each step of
//! [`STUDY_DTS_S`]; each figure the report publishes is compared with the finest step's.

use std::sync::atomic::AtomicBool;

use rayon::prelude::*;
use serde::Serialize;

use crate::report::published::PublishedPoint;
use crate::runner::RunnerError;
use crate::sim::{self, Prepared, Scenario, SimError, Suite};

/// Physics steps of the study, s, finest (the reference) first. Each divides the 10 ms
/// controller period: a step that does not (4 ms) would move the controller to 12 ms and mix
/// the controller's rate into the physics' convergence.
pub const STUDY_DTS_S: [f64; 6] = [0.000_25, 0.000_5, 0.001, 0.002, 0.002_5, 0.005];

/// Largest physics step whose paper figures all stay within [`REL_TOL`] (or the absolute floor)
/// of the 0.25 ms reference, s (measured with `truckbench timestep`, docs/performance.md).
pub const MAX_ACCURATE_DT_S: f64 = 0.001;

/// A figure converges when it is within this fraction of the reference value…
pub const REL_TOL: f64 = 0.01;
/// …or within this much in absolute terms: 1 mm for lengths.
pub const ABS_TOL_M: f64 = 1e-3;
/// 0.1 mrad for the articulation angle (1 mm at the 10 m trailer's rear).
pub const ABS_TOL_RAD: f64 = 1e-4;
/// 0.001 g for lateral accelerations.
pub const ABS_TOL_G: f64 = 1e-3;

/// The physics step's warning, when it lies above the range the study found accurate.
pub fn dt_warning(dt_s: f64) -> Option<String> {
    (dt_s > MAX_ACCURATE_DT_S * (1.0 + 1e-9)).then(|| {
        format!(
            "physics dt {} ms is above {} ms, the largest step whose paper figures stay within 1 % \
             (or 1 mm) of a 0.25 ms step (docs/performance.md): results may differ from the published ones",
            dt_s * 1e3,
            MAX_ACCURATE_DT_S * 1e3
        )
    })
}

/// One figure of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    RmsCte(&'static str),
    MaxCte(&'static str),
    ArticulationPeak,
    LatAccelTractorPeak,
    LatAccelTrailerPeak,
}

impl Quantity {
    pub fn label(self) -> String {
        match self {
            Self::RmsCte(p) => format!("RMS CTE {p} [m]"),
            Self::MaxCte(p) => format!("max CTE {p} [m]"),
            Self::ArticulationPeak => "articulation peak [rad]".into(),
            Self::LatAccelTractorPeak => "a_y tractor peak [g]".into(),
            Self::LatAccelTrailerPeak => "a_y trailer peak [g]".into(),
        }
    }

    fn abs_tol(self) -> f64 {
        match self {
            Self::RmsCte(_) | Self::MaxCte(_) => ABS_TOL_M,
            Self::ArticulationPeak => ABS_TOL_RAD,
            Self::LatAccelTractorPeak | Self::LatAccelTrailerPeak => ABS_TOL_G,
        }
    }
}

/// The figures of one run, `None` where it has no metrics (it ended before its window).
/// A run that failed a pass criterion (a lane departure) still has figures to compare.
fn figures(out: &sim::RunOutput) -> Option<Vec<(Quantity, f64)>> {
    let m = out.metrics.as_ref()?;
    let mut f = Vec::new();
    for p in [PublishedPoint::SA, PublishedPoint::TR, PublishedPoint::TT] {
        if let Some(s) = p.stats(&m.cte_m) {
            f.push((Quantity::RmsCte(p.code()), s.rms));
            f.push((Quantity::MaxCte(p.code()), s.max_abs));
        }
    }
    let [t0, t1] = m.window_s;
    let in_window = || {
        out.trace
            .samples
            .iter()
            .filter(move |s| s.time_s >= t0 && s.time_s <= t1)
    };
    if m.cte_m.trailer_axle.is_some() {
        let peak = in_window()
            .map(|s| s.articulation_rad.abs())
            .fold(0.0, f64::max);
        f.push((Quantity::ArticulationPeak, peak));
    }
    f.push((Quantity::LatAccelTractorPeak, m.lat_accel_tractor_g.max_abs));
    if let Some(s) = m.lat_accel_trailer_g {
        f.push((Quantity::LatAccelTrailerPeak, s.max_abs));
    }
    Some(f)
}

/// One figure of one scenario at every step, with its change against the reference.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub scenario: String,
    pub quantity: String,
    /// Value at each step of [`TimestepReport::dts_s`]; `None` where that run has no metrics.
    pub values: Vec<Option<f64>>,
    /// Value minus the reference value at each step.
    pub deltas: Vec<Option<f64>>,
    /// Whether each step is within tolerance of the reference.
    pub within: Vec<bool>,
}

#[derive(Debug, Clone, Serialize)]
pub struct TimestepReport {
    pub dts_s: Vec<f64>,
    /// Wall time of each step's runs together, s (jobs in parallel share the machine).
    pub wall_s: Vec<f64>,
    pub rows: Vec<Row>,
    /// Largest step at which every row is within tolerance, with every finer step too.
    pub largest_accurate_dt_s: Option<f64>,
    pub quick: bool,
}

/// The study's scenarios: the paper suite's published-comparison runs and lane changes
/// (the extra synthetic road and the figure-eight left out; of the tracking-point sweep on the
/// FHWA lane change, the steer-axle point alone). `quick`: that FHWA lane change alone.
pub fn scenarios(quick: bool) -> Result<Vec<Scenario>, SimError> {
    let suite = Suite::load("paper")?;
    Ok(suite
        .scenarios
        .into_iter()
        .filter(|s| {
            let tagged = |t: &str| s.tags.iter().any(|x| x == t);
            let fhwa =
                s.road == "fhwa_lane_change" && s.sweep_point.as_ref().is_none_or(|p| p.index == 0);
            if quick {
                fhwa
            } else {
                (tagged("paper") && !tagged("extra") && !s.road.contains("figure_eight"))
                    || fhwa
                    || s.road.contains("iso3888")
            }
        })
        .collect())
}

/// Run `scenarios` at each step of `dts_s` (finest first), `jobs` runs at a time; `done(dt_s,
/// wall_s)` after each step's runs (the full study takes a quarter of an hour on 2 cores).
pub fn study(
    scenarios: &[Scenario],
    dts_s: &[f64],
    jobs: usize,
    quick: bool,
    interrupt: &AtomicBool,
    mut done: impl FnMut(f64, f64),
) -> Result<TimestepReport, RunnerError> {
    if jobs == 0 {
        return Err(RunnerError::NoJobs);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| RunnerError::Threads { jobs, source: e })?;
    let mut per_dt: Vec<Vec<Option<Vec<(Quantity, f64)>>>> = Vec::new();
    let mut wall_s = Vec::new();
    for &dt in dts_s {
        let t0 = std::time::Instant::now();
        let runs: Result<Vec<_>, RunnerError> = pool.install(|| {
            scenarios
                .par_iter()
                .map(|s| {
                    let mut s = s.clone();
                    s.physics.dt_s = dt;
                    s.recording = None;
                    let prep = Prepared::new(&s).map_err(|e| RunnerError::Setup {
                        scenario: s.name.clone(),
                        source: e,
                    })?;
                    Ok(figures(&sim::run(&prep, interrupt)?))
                })
                .collect()
        });
        per_dt.push(runs?);
        let wall = t0.elapsed().as_secs_f64();
        done(dt, wall);
        wall_s.push(wall);
    }
    let mut rows = Vec::new();
    for (k, s) in scenarios.iter().enumerate() {
        let Some(reference) = per_dt.first().and_then(|r| r[k].clone()) else {
            continue;
        };
        for (q, ref_value) in reference {
            let values: Vec<Option<f64>> = per_dt
                .iter()
                .map(|r| {
                    r[k].as_ref()
                        .and_then(|f| f.iter().find(|(x, _)| *x == q).map(|(_, v)| *v))
                })
                .collect();
            let deltas: Vec<Option<f64>> =
                values.iter().map(|v| v.map(|v| v - ref_value)).collect();
            let within = deltas
                .iter()
                .map(|d| {
                    d.is_some_and(|d| {
                        d.abs() <= REL_TOL * ref_value.abs() || d.abs() <= q.abs_tol()
                    })
                })
                .collect();
            rows.push(Row {
                scenario: s.name.clone(),
                quantity: q.label(),
                values,
                deltas,
                within,
            });
        }
    }
    let largest_accurate_dt_s = dts_s
        .iter()
        .enumerate()
        .take_while(|(i, _)| !rows.is_empty() && rows.iter().all(|r| r.within[*i]))
        .last()
        .map(|(_, dt)| *dt);
    Ok(TimestepReport {
        dts_s: dts_s.to_vec(),
        wall_s,
        rows,
        largest_accurate_dt_s,
        quick,
    })
}

impl TimestepReport {
    /// Markdown: one row per figure, the reference value and the change at each coarser step
    /// (relative, and absolute in mm or mrad or mg), `*` outside the tolerance.
    pub fn table(&self) -> String {
        let ms = |dt: f64| format!("{} ms", dt * 1e3);
        let mut out = format!(
            "truckbench timestep{}: change against dt = {} (tolerance {} % or {} mm / {} mrad / {} mg; * = outside)\n\n",
            if self.quick { " --quick" } else { "" },
            ms(self.dts_s[0]),
            REL_TOL * 100.0,
            ABS_TOL_M * 1e3,
            ABS_TOL_RAD * 1e3,
            ABS_TOL_G * 1e3
        );
        out.push_str("| scenario | figure | reference |");
        for &dt in &self.dts_s[1..] {
            out.push_str(&format!(" {} |", ms(dt)));
        }
        out.push_str("\n|---|---|---|");
        out.push_str(&"---|".repeat(self.dts_s.len() - 1));
        out.push('\n');
        for r in &self.rows {
            let reference = r.values[0].unwrap_or(f64::NAN);
            out.push_str(&format!(
                "| {} | {} | {reference:.5} |",
                r.scenario, r.quantity
            ));
            for i in 1..self.dts_s.len() {
                let cell = match r.deltas[i] {
                    Some(d) => format!(
                        "{:+.2} % ({:+.2}){}",
                        100.0 * d / reference,
                        d * 1e3,
                        if r.within[i] { "" } else { " *" }
                    ),
                    None => "no metrics *".into(),
                };
                out.push_str(&format!(" {cell} |"));
            }
            out.push('\n');
        }
        out.push_str("\nwall time per step (all runs, s):");
        for (dt, w) in self.dts_s.iter().zip(&self.wall_s) {
            out.push_str(&format!(" {}: {w:.1};", ms(*dt)));
        }
        out.push_str(&format!(
            "\nlargest step within tolerance on every figure: {}\n",
            self.largest_accurate_dt_s.map_or("none".into(), ms)
        ));
        out
    }
}
