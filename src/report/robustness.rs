//! The robustness section: pass rate per controller and disturbance kind, and the worst run of
//! each kind by how far a body corner went beyond the lane edge. Runs are tagged `robustness`
//! and `kind:<kind>`; the level is in the run name.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::markdown::metric;
use super::results::{RunResult, Status, SuiteResults};

fn kind(r: &RunResult) -> Option<&str> {
    r.tags.iter().find_map(|t| t.strip_prefix("kind:"))
}

/// Largest excursion of any unit's corner beyond the lane edge, m.
fn beyond_edge_m(r: &RunResult) -> Option<f64> {
    let units = &r.metrics.as_ref()?.lane.units;
    units.values().map(|u| u.max_beyond_edge_m).reduce(f64::max)
}

/// Smallest margin of any unit's corner inside the lane edge, m.
fn min_margin_m(r: &RunResult) -> Option<f64> {
    let units = &r.metrics.as_ref()?.lane.units;
    units.values().map(|u| u.min_margin_m).reduce(f64::min)
}

pub(crate) fn section(md: &mut String, res: &SuiteResults) -> std::fmt::Result {
    let runs: Vec<(&str, &RunResult)> = res
        .runs
        .iter()
        .filter(|r| r.tags.iter().any(|t| t == "robustness"))
        .filter_map(|r| kind(r).map(|k| (k, r)))
        .collect();
    if runs.is_empty() {
        return Ok(());
    }
    writeln!(
        md,
        "## Robustness: pass rate (runs with no body corner beyond the lane edge)\n"
    )?;
    let mut rate: BTreeMap<(&str, &str), (usize, usize)> = BTreeMap::new();
    for (k, r) in &runs {
        let e = rate.entry((r.controller.as_str(), k)).or_default();
        e.1 += 1;
        if r.status == Status::Passed {
            e.0 += 1;
        }
    }
    writeln!(md, "| controller | disturbance | passed | runs |")?;
    writeln!(md, "|---|---|---|---|")?;
    for ((c, k), (p, n)) in &rate {
        writeln!(md, "| {c} | {k} | {p} | {n} |")?;
    }
    writeln!(md, "\n## Robustness: worst run per disturbance\n")?;
    writeln!(
        md,
        "| disturbance | run | beyond edge (m) | min margin (m) | time outside (s) | first failure |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|")?;
    let mut worst: BTreeMap<&str, &RunResult> = BTreeMap::new();
    for (k, r) in &runs {
        let score = |x: &RunResult| (-min_margin_m(x).unwrap_or(f64::INFINITY), beyond_edge_m(x));
        let keep = worst.get(k).is_none_or(|w| score(r).0 > score(w).0);
        if keep {
            worst.insert(k, r);
        }
    }
    for (k, r) in worst {
        let f = |v: Option<f64>| v.map_or("—".into(), |x| format!("{x:.3}"));
        writeln!(
            md,
            "| {k} | {} | {} | {} | {} | {} |",
            r.name,
            f(beyond_edge_m(r)),
            f(min_margin_m(r)),
            f(metric(r, |m| Some(m.lane.time_outside_s))),
            r.failures.first().map_or("—", String::as_str)
        )?;
    }
    writeln!(md)
}
