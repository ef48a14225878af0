//! `results.json`: the versioned, machine-readable result of a suite (or a shard of one).
//!
//! Everything outside `timing` is deterministic: two runs of a suite, with any `--jobs`, give
//! byte-identical files once `timing` is removed.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::ReportError;
use crate::metrics::ScenarioMetrics;
use crate::sim::{Event, Scenario};
use crate::vehicle::Point;

/// Bump when a field changes meaning or is removed.
/// 3: every run field typed (a field that cannot be written is an error, never `null`).
/// 4: a clothoid config leaves out its defaults `heading` (`steady_sideslip`; before,
/// `observed`) and `correction_lookahead_factor` (4; before, 0: off), and its lead filter is
/// off by default (older configs write `lead` out in full).
/// 5: the clothoid's left-out `correction_lookahead_factor` is 8, the tuning protocol's (before, 4).
/// 6: a clothoid config always writes `correction_lookahead_factor` (the protocol's default moved
/// to 5; a left-out default made two configs that ran differently hash alike).
/// 7: a tracking point on the drive axle is written `drive_axle`, the name every other part
/// uses (before, `rear_axle`; still read).
/// 8: the clothoid's `correction_lookahead_max_s` (2.5 s) and curvature trim
/// (`curvature_trim_filter_s` 0.75 s, `curvature_trim_lag_s` 0.2 s) are new and on by default,
/// and its left-out `correction_lookahead_factor` is 16; older configs ran without either.
/// 9: the LQR's optimal preview (`preview.horizon_s`, 2.5 s) is new and on by default; older
/// LQR configs ran without it.
pub const SCHEMA_VERSION: u32 = 9;

/// Older versions [`SuiteResults::read`] still accepts: schema 2 wrote the same fields as
/// untyped JSON, schema 3 left out the clothoid defaults of its day; both are read as they
/// meant, so shards of an older build still merge.
pub const READABLE_SCHEMA_VERSIONS: [u32; 8] = [2, 3, 4, 5, 6, 7, 8, SCHEMA_VERSION];

/// The schema from which a controller config's left-out fields mean today's defaults.
const DEFAULTS_SINCE: u32 = 9;

/// A clothoid config of an older schema without `heading` or `correction_lookahead_factor` ran
/// with that schema's defaults, not today's: before schema 4 the observed heading and no
/// correction lookahead, in schema 4 a factor of 4, in schema 5 a factor of 8, in schemas 6–7
/// (which always wrote the factor) 5. Before schema 8 none had a correction-lookahead cap or a
/// curvature trim, and before schema 9 no LQR had the optimal preview. Say so.
fn name_the_old_defaults(results: &mut Value, schema: u32) {
    let old_factor = match schema {
        ..=3 => 0.0,
        4 => 4.0,
        5 => 8.0,
        _ => 5.0,
    };
    let Some(runs) = results.get_mut("runs").and_then(Value::as_array_mut) else {
        return;
    };
    for run in runs {
        let Some(ctrl) = run
            .pointer_mut("/config/controller")
            .and_then(Value::as_object_mut)
        else {
            continue;
        };
        if schema < 9 && ctrl.get("type").and_then(Value::as_str) == Some("lqr") {
            if let Some(preview) = ctrl
                .entry("preview")
                .or_insert_with(|| serde_json::json!({}))
                .as_object_mut()
            {
                preview.entry("horizon_s").or_insert_with(|| 0.0.into());
            }
        }
        if ctrl.get("type").and_then(Value::as_str) == Some("clothoid") {
            if schema < 4 {
                ctrl.entry("heading").or_insert_with(|| "observed".into());
            }
            ctrl.entry("correction_lookahead_factor")
                .or_insert_with(|| old_factor.into());
            if schema < 8 {
                ctrl.entry("correction_lookahead_max_s")
                    .or_insert_with(|| 0.0.into());
                ctrl.entry("curvature_trim_filter_s")
                    .or_insert_with(|| 0.0.into());
            }
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Passed,
    Failed,
}

/// One scenario's outcome, written and read by serde.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub name: String,
    pub road: String,
    /// Road name as it must appear in tables: the name and its data label, e.g.
    /// "i5_shasta_lake (real x/y (Caltrans), placeholder profile)".
    pub road_label: String,
    /// The road's metadata (source, licence, real/synthetic/placeholder parts); `None` for a
    /// user road that gives none.
    pub road_provenance: Option<crate::road::ProvenanceRecord>,
    pub vehicle: String,
    /// Paper vehicle code: A = tractor, B = tractor-semitrailer.
    pub vehicle_code: String,
    pub controller: String,
    pub tracking_point: Point,
    pub tags: Vec<String>,
    /// SHA-256 (first 12 hex digits) of the scenario configuration as run.
    pub config_hash: String,
    /// The scenario as run.
    pub config: Scenario,
    /// The attribution line of the road data, when its licence asks for one.
    pub attribution: Option<String>,
    pub status: Status,
    pub failures: Vec<String>,
    /// `None` when the run ended before its settling window did.
    pub metrics: Option<ScenarioMetrics>,
    pub events: Vec<Event>,
    /// The sweep value the run was expanded with (the robustness envelopes plot against it);
    /// absent when the scenario was not swept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<crate::sim::SweepPoint>,
    /// The run's per-sample trace (`--trace csv|parquet`), relative to the results directory;
    /// absent when none was written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trace_file: Option<String>,
}

/// Wall-clock data: varies run to run, so it is kept apart.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TimingSection {
    pub machine: String,
    pub jobs: usize,
    pub total_wall_s: f64,
    pub runs: BTreeMap<String, Value>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuiteResults {
    pub schema_version: u32,
    pub suite: String,
    pub description: String,
    pub truckbench_version: String,
    pub git_revision: String,
    pub physics_dt_s: f64,
    /// Which slice of the suite this file holds, `I/N`; `None` for a whole or merged suite.
    pub shard: Option<String>,
    pub report: crate::sim::ReportSpec,
    /// Every scenario of the suite (all shards), in suite order, so a merge can tell which
    /// scenarios no shard holds.
    #[serde(default)]
    pub scenarios: Vec<String>,
    pub runs: Vec<RunResult>,
    /// Scenarios selected for this run that have no result (pending, interrupted, or stopped by
    /// an error), sorted. Written from the first write on, so a shard killed mid-run reads as
    /// incomplete. Empty for a complete run.
    #[serde(default)]
    pub not_finished: Vec<String>,
    pub timing: TimingSection,
}

impl SuiteResults {
    /// Write `results.json` atomically (temporary file, then rename): an interrupted write
    /// never leaves a truncated file where a valid one stood.
    pub fn write(&self, dir: &Path) -> Result<(), ReportError> {
        let text = serde_json::to_string_pretty(self).map_err(ReportError::Serialize)?;
        write_atomic(&dir.join("results.json"), text.as_bytes())
    }

    /// Read a results file of this or an older readable schema
    /// ([`READABLE_SCHEMA_VERSIONS`]); the version is checked before the layout.
    pub fn read(path: &Path) -> Result<Self, ReportError> {
        #[derive(Deserialize)]
        struct Version {
            schema_version: u32,
        }
        let text = std::fs::read_to_string(path).map_err(|e| ReportError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        let parse_err = |e| ReportError::Parse {
            path: path.to_path_buf(),
            source: e,
        };
        let found = serde_json::from_str::<Version>(&text)
            .map_err(parse_err)?
            .schema_version;
        if !READABLE_SCHEMA_VERSIONS.contains(&found) {
            return Err(ReportError::Schema {
                path: path.to_path_buf(),
                found,
                readable: READABLE_SCHEMA_VERSIONS.to_vec(),
            });
        }
        if found >= DEFAULTS_SINCE {
            return serde_json::from_str(&text).map_err(parse_err);
        }
        let mut value: Value = serde_json::from_str(&text).map_err(parse_err)?;
        name_the_old_defaults(&mut value, found);
        serde_json::from_value(value).map_err(parse_err)
    }

    /// Combine shards of one suite; a scenario present twice is an error (overlapping shards).
    /// The merged `not_finished` lists every scenario of the suite without a result; the gaps
    /// say which shards are missing or incomplete.
    pub fn merge(parts: Vec<SuiteResults>) -> Result<(Self, MergeGaps), ReportError> {
        let mut gaps = MergeGaps::default();
        let mut given_shards: Vec<(usize, usize)> = Vec::new();
        for p in &parts {
            if let Some((i, n)) = p.shard.as_deref().and_then(parse_shard) {
                given_shards.push((i, n));
            }
            if !p.not_finished.is_empty() {
                gaps.incomplete.push((
                    p.shard.clone().unwrap_or_else(|| "whole suite".into()),
                    p.not_finished.len(),
                ));
            }
        }
        if let Some(&(_, n)) = given_shards.first() {
            if let Some(&(_, other)) = given_shards.iter().find(|(_, m)| *m != n) {
                return Err(ReportError::Merge(format!(
                    "shards of {n} and of {other} slices cannot merge: run every shard with the same count"
                )));
            }
            gaps.missing_shards = (0..n)
                .filter(|i| given_shards.iter().all(|(g, _)| g != i))
                .map(|i| format!("{i}/{n}"))
                .collect();
        }
        let mut it = parts.into_iter();
        let Some(mut out) = it.next() else {
            return Err(ReportError::Merge("nothing to merge".into()));
        };
        let mut not_finished = std::mem::take(&mut out.not_finished);
        for p in it {
            if p.suite != out.suite {
                return Err(ReportError::Merge(format!(
                    "results of suite '{}' cannot merge with suite '{}'",
                    p.suite, out.suite
                )));
            }
            if p.scenarios != out.scenarios {
                return Err(ReportError::Merge(format!(
                    "shard {} of suite '{}' lists other scenarios than shard {}: the suite file changed between shards",
                    p.shard.as_deref().unwrap_or("?"),
                    p.suite,
                    out.shard.as_deref().unwrap_or("?")
                )));
            }
            out.runs.extend(p.runs);
            not_finished.extend(p.not_finished);
            out.timing.total_wall_s += p.timing.total_wall_s;
            out.timing.runs.extend(p.timing.runs);
        }
        out.runs.sort_by(|a, b| a.name.cmp(&b.name));
        if let Some(w) = out.runs.windows(2).find(|w| w[0].name == w[1].name) {
            return Err(ReportError::Merge(format!(
                "scenario '{}' appears in more than one shard",
                w[0].name
            )));
        }
        // Scenarios of shards not given have no row anywhere: they are not finished either.
        not_finished.extend(out.scenarios.iter().cloned());
        not_finished.retain(|n| out.runs.iter().all(|r| &r.name != n));
        not_finished.sort();
        not_finished.dedup();
        out.not_finished = not_finished;
        out.shard = None;
        // Written by this build, in this build's layout, whatever the shards' versions.
        out.schema_version = SCHEMA_VERSION;
        Ok((out, gaps))
    }
}

/// What a merge lacks: shards not given, and given shards that did not finish.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MergeGaps {
    /// `I/N` of each shard no directory holds.
    pub missing_shards: Vec<String>,
    /// Shard (`I/N`) and how many of its scenarios have no result.
    pub incomplete: Vec<(String, usize)>,
}

impl MergeGaps {
    pub fn is_empty(&self) -> bool {
        self.missing_shards.is_empty() && self.incomplete.is_empty()
    }
}

fn parse_shard(s: &str) -> Option<(usize, usize)> {
    let (i, n) = s.split_once('/')?;
    Some((i.parse().ok()?, n.parse().ok()?))
}

/// Atomic write (see [`crate::fsutil::write_atomically`]) with the report error type.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    crate::fsutil::write_atomically(path, bytes)
        .map_err(|(path, source)| ReportError::Io { path, source })
}
