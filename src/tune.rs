//! `truckbench tune`: one tuning protocol for every controller (docs/tuning.md).
//!
//! The protocol (`tuning.json` in the data directory) names a tuning suite, which is not the
//! evaluation set, one objective, and per controller at most three parameters, each with a
//! grid of values and a declared start. The search is coordinate descent over those grids:
//! each parameter in turn runs every one of its values with the others held, keeps the best,
//! and passes repeat until one changes nothing. Everything is deterministic (the runs are, and
//! ties keep the current value, then the earlier one in the grid), so a clean checkout
//! reproduces the shipped defaults bit for bit; `--check` fails when they differ.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::record::RerunMode;
use crate::report::results::{RunResult, Status};
use crate::runner::{self, RunOptions, RunnerError};
use crate::sim::{SimError, Suite, SuiteSource, merge};

/// The protocol's file in the data directory.
pub const PROTOCOL_FILE: &str = "tuning.json";
/// A search tunes at most this many parameters (the protocol's rule: a search any reader can
/// follow, and one that stays affordable).
pub const MAX_PARAMETERS: usize = 3;

#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    #[error("{path}: {message}")]
    Protocol { path: PathBuf, message: String },
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Data(#[from] crate::data::DataError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("tuning {controller}: {source}")]
    Candidates {
        controller: String,
        source: SimError,
    },
    #[error(transparent)]
    Runner(#[from] RunnerError),
    #[error(
        "interrupted: the finished rounds' results are in {0} (each round-NN/results.json); tune again to restart"
    )]
    Interrupted(PathBuf),
}

/// The protocol file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Protocol {
    /// What the protocol is for, shown nowhere but the file.
    #[serde(default)]
    pub description: String,
    /// Suite the candidates run on: a shipped name or a suite file. Its scenarios' own
    /// controller is replaced by each candidate's (merged over it when of the same type).
    pub suite: String,
    pub objective: Objective,
    /// Coordinate-descent passes at most; the search stops earlier after a pass that moves no
    /// parameter.
    pub max_passes: usize,
    /// One search per controller, by the name `tune --controller` takes.
    pub searches: BTreeMap<String, Search>,
}

/// J = mean over the suite's runs of (steer-axle CTE RMS + w_rate·steer-rate RMS +
/// w_os·recovery overshoot + P if the run failed), in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// w_rate, m per rad/s of steer-rate RMS: a smooth command is worth some tracking.
    pub steer_rate_weight_m_per_radps: f64,
    /// w_os, m per m of overshoot after an offset start (the statistics window starts after
    /// the recovery, so without this term a ringing recovery costs nothing).
    pub overshoot_weight: f64,
    /// P, m per failed run (a lane departure by a body corner, a divergence, a rollover): large
    /// enough that no tracking gain pays for one.
    pub failure_penalty_m: f64,
}

/// One controller's search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Search {
    /// Why these parameters and grids.
    #[serde(default)]
    pub description: String,
    /// The controller config every candidate starts from (`{"type": ...}` and any fixed field).
    pub controller: Value,
    pub parameters: Vec<Parameter>,
}

/// A tuned parameter: a dotted field inside the controller config, its grid and its start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    pub field: String,
    pub values: Vec<f64>,
    /// One of `values`: where the descent starts (declared, so the result does not depend on
    /// the shipped default it is meant to reproduce).
    pub start: f64,
}

impl Protocol {
    /// The shipped protocol (`tuning.json` in the data directory) or a file.
    pub fn load(path: Option<&Path>) -> Result<(Self, PathBuf), TuneError> {
        let path = match path {
            Some(p) => p.to_path_buf(),
            None => crate::data::root()?.join(PROTOCOL_FILE),
        };
        let text = std::fs::read_to_string(&path).map_err(|e| TuneError::Io {
            path: path.clone(),
            source: e,
        })?;
        Ok((Self::parse(&text, &path)?, path))
    }

    /// Parse and check the protocol's own rules; `origin` names the file in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, TuneError> {
        let bad = |message: String| TuneError::Protocol {
            path: origin.to_path_buf(),
            message,
        };
        let p: Self = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        let o = &p.objective;
        for (name, v) in [
            (
                "objective.steer_rate_weight_m_per_radps",
                o.steer_rate_weight_m_per_radps,
            ),
            ("objective.overshoot_weight", o.overshoot_weight),
            ("objective.failure_penalty_m", o.failure_penalty_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(format!("{name}: {v} is not a finite number ≥ 0")));
            }
        }
        if p.max_passes == 0 {
            return Err(bad("max_passes: 0 runs nothing; at least 1".into()));
        }
        for (name, s) in &p.searches {
            s.check().map_err(|m| bad(format!("searches.{name}.{m}")))?;
        }
        Ok(p)
    }

    pub fn search(&self, controller: &str, origin: &Path) -> Result<&Search, TuneError> {
        self.searches
            .get(controller)
            .ok_or_else(|| TuneError::Protocol {
                path: origin.to_path_buf(),
                message: format!(
                    "no search for controller '{controller}'; searches: {}",
                    self.searches.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            })
    }
}

impl Search {
    /// The rules a search must keep; errors start with the field.
    fn check(&self) -> Result<(), String> {
        if !self.controller.get("type").is_some_and(Value::is_string) {
            return Err("controller: needs a \"type\"".into());
        }
        if self.parameters.is_empty() || self.parameters.len() > MAX_PARAMETERS {
            return Err(format!(
                "parameters: {} given; a search tunes 1 to {MAX_PARAMETERS}",
                self.parameters.len()
            ));
        }
        for (i, p) in self.parameters.iter().enumerate() {
            let at = |m: String| format!("parameters[{i}] ('{}'): {m}", p.field);
            if p.field.is_empty() || p.field.split('.').any(str::is_empty) {
                return Err(at("field: not a dotted field name".into()));
            }
            if self.parameters[..i].iter().any(|q| q.field == p.field) {
                return Err(at("field: tuned twice".into()));
            }
            if p.values.is_empty() {
                return Err(at("values: empty".into()));
            }
            if let Some(v) = p.values.iter().find(|v| !v.is_finite()) {
                return Err(at(format!("values: {v} is not finite")));
            }
            for (k, v) in p.values.iter().enumerate() {
                if p.values[..k].contains(v) {
                    return Err(at(format!("values: {v} appears twice")));
                }
            }
            if !p.values.contains(&p.start) {
                return Err(at(format!("start: {} is not one of the values", p.start)));
            }
        }
        Ok(())
    }

    /// The controller config of one point of the grid (indices into each parameter's values).
    fn candidate(&self, point: &[usize]) -> Value {
        let mut c = self.controller.clone();
        for (p, &i) in self.parameters.iter().zip(point) {
            merge(&mut c, nested(&p.field, Value::from(p.values[i])));
        }
        c
    }

    /// A candidate's label, which names its runs: `field=value` joined by `_`, the last
    /// component of each field.
    fn label(&self, point: &[usize]) -> String {
        self.parameters
            .iter()
            .zip(point)
            .map(|(p, &i)| {
                let short = p.field.rsplit('.').next().unwrap_or(&p.field);
                format!("{short}={}", p.values[i])
            })
            .collect::<Vec<_>>()
            .join("_")
    }
}

/// `{"a": {"b": value}}` for the dotted field `a.b`: merged over a config, it sets that field
/// and keeps the rest.
fn nested(field: &str, value: Value) -> Value {
    field
        .rsplit('.')
        .fold(value, |inner, k| serde_json::json!({ k: inner }))
}

fn get_field<'a>(v: &'a Value, field: &str) -> Option<&'a Value> {
    field.split('.').try_fold(v, |cur, k| cur.get(k))
}

/// What the objective reads from one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunScore {
    pub scenario: String,
    pub sa_rms_m: f64,
    pub steer_rate_rms_radps: f64,
    pub overshoot_m: f64,
    pub failed: bool,
    /// The failure's first reason, for the table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub why: Option<String>,
}

impl RunScore {
    fn of(r: &RunResult, scenario: String) -> Self {
        let m = r.metrics.as_ref();
        Self {
            scenario,
            sa_rms_m: m.map_or(0.0, |m| m.cte_m.steer_axle.rms),
            steer_rate_rms_radps: m.map_or(0.0, |m| m.steer_rate_radps.rms),
            overshoot_m: m
                .and_then(|m| m.recovery)
                .map_or(0.0, |rec| rec.overshoot_m),
            failed: r.status == Status::Failed,
            why: (r.status == Status::Failed)
                .then(|| r.failures.first().cloned().unwrap_or_default()),
        }
    }
}

impl Objective {
    /// J of one candidate's runs, m.
    pub fn of(&self, runs: &[RunScore]) -> f64 {
        if runs.is_empty() {
            return f64::INFINITY;
        }
        let sum: f64 = runs
            .iter()
            .map(|r| {
                r.sa_rms_m
                    + self.steer_rate_weight_m_per_radps * r.steer_rate_rms_radps
                    + self.overshoot_weight * r.overshoot_m
                    + if r.failed {
                        self.failure_penalty_m
                    } else {
                        0.0
                    }
            })
            .sum();
        sum / runs.len() as f64
    }
}

/// One evaluated point of the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    pub values: Vec<f64>,
    pub label: String,
    pub objective: f64,
    pub runs: Vec<RunScore>,
}

impl Candidate {
    pub fn failed_runs(&self) -> usize {
        self.runs.iter().filter(|r| r.failed).count()
    }

    fn mean(&self, f: impl Fn(&RunScore) -> f64) -> f64 {
        self.runs.iter().map(f).sum::<f64>() / self.runs.len().max(1) as f64
    }
}

/// What `tune` found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TuneReport {
    pub controller: String,
    pub suite: String,
    pub objective: Objective,
    pub fields: Vec<String>,
    /// In the order they ran.
    pub candidates: Vec<Candidate>,
    /// Index into `candidates` of the result.
    pub best: usize,
    /// Passes the descent made.
    pub passes: usize,
    /// The shipped defaults of `fields` (the controller's `Default`, as a suite scenario gets it).
    pub shipped: Vec<f64>,
    pub git_revision: String,
}

impl TuneReport {
    pub fn tuned(&self) -> &[f64] {
        &self.candidates[self.best].values
    }

    /// Whether the search lands on the shipped defaults exactly.
    pub fn matches_shipped(&self) -> bool {
        self.tuned() == self.shipped.as_slice()
    }

    /// The candidates by objective, then the result against the shipped defaults (Markdown).
    pub fn table(&self) -> String {
        let o = &self.objective;
        let mut t = format!(
            "tune {} on suite '{}' ({} runs per candidate, {} candidates, {} passes, rev {}).\n\
             J = mean over runs of SA RMS + {} m·s/rad × steer-rate RMS + {} × recovery overshoot + {} m per failed run.\n\n",
            self.controller,
            self.suite,
            self.candidates.first().map_or(0, |c| c.runs.len()),
            self.candidates.len(),
            self.passes,
            self.git_revision,
            o.steer_rate_weight_m_per_radps,
            o.overshoot_weight,
            o.failure_penalty_m,
        );
        t.push_str("| rank | ");
        for f in &self.fields {
            t.push_str(&format!("{f} | "));
        }
        t.push_str("J [m] | SA RMS mean [m] | steer-rate RMS mean [rad/s] | failed runs |\n|");
        t.push_str(&"---|".repeat(self.fields.len() + 5));
        t.push('\n');
        let mut order: Vec<usize> = (0..self.candidates.len()).collect();
        order.sort_by(|&a, &b| {
            self.candidates[a]
                .objective
                .total_cmp(&self.candidates[b].objective)
                .then(a.cmp(&b))
        });
        for (rank, &i) in order.iter().enumerate() {
            let c = &self.candidates[i];
            let mark = if i == self.best { " (tuned)" } else { "" };
            t.push_str(&format!("| {}{mark} | ", rank + 1));
            for v in &c.values {
                t.push_str(&format!("{v} | "));
            }
            let failed: Vec<&str> = c
                .runs
                .iter()
                .filter(|r| r.failed)
                .map(|r| r.scenario.as_str())
                .collect();
            t.push_str(&format!(
                "{:.4} | {:.4} | {:.4} | {} |\n",
                c.objective,
                c.mean(|r| r.sa_rms_m),
                c.mean(|r| r.steer_rate_rms_radps),
                if failed.is_empty() {
                    "0".to_string()
                } else {
                    format!("{} ({})", failed.len(), failed.join(", "))
                }
            ));
        }
        let show = |vals: &[f64]| {
            self.fields
                .iter()
                .zip(vals)
                .map(|(f, v)| format!("{f} = {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        t.push_str(&format!(
            "\ntuned:   {}\nshipped: {}\n{}\n",
            show(self.tuned()),
            show(&self.shipped),
            if self.matches_shipped() {
                "the shipped defaults are the protocol's result"
            } else {
                "the shipped defaults DIFFER from the protocol's result"
            }
        ));
        t
    }
}

/// How to run a search.
pub struct TuneOptions {
    /// Each round's suite results go in `<out_dir>/round-NN/`, the report in `tune.json`.
    pub out_dir: PathBuf,
    pub jobs: usize,
    pub progress: bool,
}

/// The tuning suite, read and checked once: its JSON, into which each round puts its
/// candidates as the `controllers` list of `defaults`.
struct TuningSuite {
    value: Value,
    path: PathBuf,
    base_dir: PathBuf,
}

impl TuningSuite {
    fn read(name_or_path: &str) -> Result<Self, TuneError> {
        let source = SuiteSource::read(name_or_path)?;
        // The suite as written must hold, before any candidate goes in.
        Suite::parse(&source.text, &source.path, &source.base_dir)?;
        let bad = |message: String| TuneError::Protocol {
            path: source.path.clone(),
            message,
        };
        let value: Value = serde_json::from_str(source.text.trim_start_matches('\u{feff}'))
            .map_err(|e| bad(format!("suite: {e}")))?;
        if let Some(list) = value.get("scenarios").and_then(Value::as_array)
            && let Some(i) = list.iter().position(|s| s.get("controllers").is_some())
        {
            return Err(bad(format!(
                "scenario {i} has its own `controllers` list; a tuning suite's scenarios run the candidates"
            )));
        }
        Ok(Self {
            value,
            path: source.path,
            base_dir: source.base_dir,
        })
    }

    /// The suite with `candidates` in place of its scenarios' controller, parsed.
    fn with(&self, candidates: &[(String, Value)]) -> Result<Suite, TuneError> {
        let list: Vec<Value> = candidates
            .iter()
            .map(|(label, c)| serde_json::json!({"label": label, "controller": c}))
            .collect();
        let mut v = self.value.clone();
        merge(
            &mut v,
            serde_json::json!({"defaults": {"controllers": list}}),
        );
        Ok(Suite::parse(&v.to_string(), &self.path, &self.base_dir)?)
    }
}

/// A search checked and ready to run: every value of every parameter (with the others at
/// their start) makes a valid controller on every scenario of the tuning suite, and the shipped
/// defaults are read.
pub struct Tuning<'a> {
    protocol: &'a Protocol,
    controller: String,
    search: &'a Search,
    suite: TuningSuite,
    start: Vec<usize>,
    /// The shipped defaults of the tuned fields.
    pub shipped: Vec<f64>,
    /// Runs each candidate makes: the tuning suite's scenarios.
    pub runs_per_candidate: usize,
}

/// The candidates evaluated so far, by grid point.
#[derive(Default)]
struct Evaluated {
    candidates: Vec<Candidate>,
    index_of: BTreeMap<Vec<usize>, usize>,
    rounds: usize,
}

impl Evaluated {
    fn objective(&self, point: &[usize]) -> f64 {
        self.index_of
            .get(point)
            .map_or(f64::INFINITY, |&i| self.candidates[i].objective)
    }
}

impl<'a> Tuning<'a> {
    pub fn new(protocol: &'a Protocol, origin: &Path, controller: &str) -> Result<Self, TuneError> {
        let search = protocol.search(controller, origin)?;
        let suite = TuningSuite::read(&protocol.suite)?;
        let start: Vec<usize> = search
            .parameters
            .iter()
            .map(|p| p.values.iter().position(|v| *v == p.start).unwrap_or(0))
            .collect();
        let mut t = Self {
            protocol,
            controller: controller.to_string(),
            search,
            suite,
            start,
            shipped: Vec::new(),
            runs_per_candidate: 0,
        };
        let mut probes = vec![t.start.clone()];
        for (k, p) in search.parameters.iter().enumerate() {
            for i in 0..p.values.len() {
                let mut pt = t.start.clone();
                pt[k] = i;
                if !probes.contains(&pt) {
                    probes.push(pt);
                }
            }
        }
        let probe_suite = t.suite_of(&probes)?;
        for s in &probe_suite.scenarios {
            s.controller
                .validate()
                .map_err(|e| t.bad(format!("scenario '{}': {e}", s.name)))?;
        }
        t.runs_per_candidate = probe_suite.scenarios.len() / probes.len();
        t.shipped = shipped_values(&t.suite, search).map_err(|m| t.bad(m))?;
        Ok(t)
    }

    fn bad(&self, message: String) -> TuneError {
        TuneError::Protocol {
            path: self.suite.path.clone(),
            message: format!("tuning {}: {message}", self.controller),
        }
    }

    /// The tuning suite with one candidate per grid point.
    fn suite_of(&self, points: &[Vec<usize>]) -> Result<Suite, TuneError> {
        let configs: Vec<(String, Value)> = points
            .iter()
            .map(|pt| (self.search.label(pt), self.search.candidate(pt)))
            .collect();
        self.suite.with(&configs).map_err(|e| match e {
            TuneError::Sim(source) => TuneError::Candidates {
                controller: self.controller.clone(),
                source,
            },
            other => other,
        })
    }

    /// Run the points not evaluated yet, as one suite in `round-NN/`.
    fn evaluate(
        &self,
        points: &[Vec<usize>],
        done: &mut Evaluated,
        opts: &TuneOptions,
        interrupt: &AtomicBool,
        progress: &mut impl FnMut(&str),
    ) -> Result<(), TuneError> {
        let mut fresh: Vec<Vec<usize>> = Vec::new();
        for p in points {
            if !done.index_of.contains_key(p) && !fresh.contains(p) {
                fresh.push(p.clone());
            }
        }
        if fresh.is_empty() {
            return Ok(());
        }
        done.rounds += 1;
        progress(&format!(
            "round {}: {} candidates × {} runs",
            done.rounds,
            fresh.len(),
            self.runs_per_candidate
        ));
        let suite = self.suite_of(&fresh)?;
        let out_dir = opts.out_dir.join(format!("round-{:02}", done.rounds));
        let run_opts = RunOptions {
            out_dir: out_dir.clone(),
            jobs: opts.jobs,
            shard: None,
            rerun: RerunMode::Off,
            trace: crate::export::TraceFormat::Off,
            progress: opts.progress,
        };
        let outcome = runner::run_suite(&suite, &run_opts, interrupt)?;
        if outcome.interrupted {
            return Err(TuneError::Interrupted(opts.out_dir.clone()));
        }
        for pt in fresh {
            let label = self.search.label(&pt);
            let suffix = format!("_{label}");
            let runs: Vec<RunScore> = outcome
                .results
                .runs
                .iter()
                .filter(|r| r.controller == label)
                .map(|r| {
                    let scenario = r.name.strip_suffix(&suffix).unwrap_or(&r.name).to_string();
                    RunScore::of(r, scenario)
                })
                .collect();
            if runs.len() != self.runs_per_candidate {
                return Err(self.bad(format!(
                    "candidate {label}: {} of {} runs finished (see {})",
                    runs.len(),
                    self.runs_per_candidate,
                    out_dir.join("results.json").display()
                )));
            }
            let values = self
                .search
                .parameters
                .iter()
                .zip(&pt)
                .map(|(p, &i)| p.values[i])
                .collect();
            done.index_of.insert(pt, done.candidates.len());
            done.candidates.push(Candidate {
                values,
                label,
                objective: self.protocol.objective.of(&runs),
                runs,
            });
        }
        Ok(())
    }

    /// The coordinate descent; writes `tune.json` into the output directory.
    pub fn run(
        &self,
        opts: &TuneOptions,
        interrupt: &AtomicBool,
        mut progress: impl FnMut(&str),
    ) -> Result<TuneReport, TuneError> {
        let mut done = Evaluated::default();
        let mut current = self.start.clone();
        self.evaluate(
            std::slice::from_ref(&current),
            &mut done,
            opts,
            interrupt,
            &mut progress,
        )?;
        let mut passes = 0;
        for _ in 0..self.protocol.max_passes {
            passes += 1;
            let mut moved = false;
            for (k, p) in self.search.parameters.iter().enumerate() {
                let line: Vec<Vec<usize>> = (0..p.values.len())
                    .map(|i| {
                        let mut pt = current.clone();
                        pt[k] = i;
                        pt
                    })
                    .collect();
                self.evaluate(&line, &mut done, opts, interrupt, &mut progress)?;
                let here = current[k];
                // Lowest J; a tie keeps the current value, then the earlier grid value.
                let best = line
                    .iter()
                    .min_by(|a, b| {
                        done.objective(a)
                            .total_cmp(&done.objective(b))
                            .then((a[k] != here).cmp(&(b[k] != here)))
                            .then(a[k].cmp(&b[k]))
                    })
                    .map_or(here, |pt| pt[k]);
                if best != here {
                    current[k] = best;
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
        let best = done.index_of.get(&current).copied().unwrap_or(0);
        let report = TuneReport {
            controller: self.controller.clone(),
            suite: self.protocol.suite.clone(),
            objective: self.protocol.objective,
            fields: self
                .search
                .parameters
                .iter()
                .map(|p| p.field.clone())
                .collect(),
            candidates: done.candidates,
            best,
            passes,
            shipped: self.shipped.clone(),
            git_revision: env!("TRUCKBENCH_GIT_REVISION").into(),
        };
        let path = opts.out_dir.join("tune.json");
        let text = serde_json::to_string_pretty(&report).map_err(|e| self.bad(e.to_string()))?;
        crate::fsutil::write_atomically(&path, text.as_bytes())
            .map_err(|(path, source)| TuneError::Io { path, source })?;
        Ok(report)
    }
}

/// The shipped default of each tuned field: the search's controller as a suite scenario
/// gets it (the type's `Default`, the fixed fields, a filled-in model). A field the config
/// leaves out at its default (to keep older configs' hashes) is the grid value that makes it
/// disappear again.
fn shipped_values(suite: &TuningSuite, search: &Search) -> Result<Vec<f64>, String> {
    let as_run = |c: Value| -> Result<(Value, &'static str), String> {
        let suite = suite
            .with(&[("shipped".into(), c)])
            .map_err(|e| e.to_string())?;
        let scenario = suite
            .scenarios
            .first()
            .ok_or("the tuning suite has no scenarios")?;
        let config = serde_json::to_value(&scenario.controller).map_err(|e| e.to_string())?;
        Ok((config, scenario.controller.kind()))
    };
    let (config, kind) = as_run(search.controller.clone())?;
    search
        .parameters
        .iter()
        .map(|p| {
            if let Some(v) = get_field(&config, &p.field) {
                return v.as_f64().ok_or_else(|| {
                    format!("'{}' is not a number field of the {kind} config", p.field)
                });
            }
            for &v in &p.values {
                let mut c = search.controller.clone();
                merge(&mut c, nested(&p.field, Value::from(v)));
                if get_field(&as_run(c)?.0, &p.field).is_none() {
                    return Ok(v);
                }
            }
            Err(format!(
                "'{}': the {kind} config does not write it, and no value of its grid is its default",
                p.field
            ))
        })
        .collect()
}
