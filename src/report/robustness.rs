//! The robustness section: pass rate per controller and disturbance kind, and the worst run of
//! each kind by how far a body corner went beyond the lane edge. Runs are tagged `robustness`
//! and `kind:<kind>`; the level is the run's sweep value (and in its name). One envelope per kind
//! plots the worst corner's distance beyond the lane edge against the level.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::figures::Figure;
use super::markdown::{figure_link, metric};
use super::plots::{Envelope, EnvelopeSeries};
use super::results::{RunResult, Status, SuiteResults};

/// The disturbance kind of a robustness run: its `kind:<kind>` tag.
pub fn kind(r: &RunResult) -> Option<&str> {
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

/// The robustness runs that have a sweep value, by disturbance kind: one series per road,
/// vehicle and controller. A level that is not a number (a set of friction zones) is placed by
/// its position in the sweep and named by its label, or by its position.
pub fn envelopes(res: &SuiteResults) -> Vec<Envelope> {
    let mut by_kind: BTreeMap<&str, Vec<&RunResult>> = BTreeMap::new();
    for r in res
        .runs
        .iter()
        .filter(|r| r.tags.iter().any(|t| t == "robustness"))
    {
        if let (Some(k), Some(_)) = (kind(r), &r.sweep) {
            by_kind.entry(k).or_default().push(r);
        }
    }
    by_kind
        .into_iter()
        .map(|(k, runs)| {
            let numeric = runs
                .iter()
                .all(|r| r.sweep.as_ref().is_some_and(|p| p.value.is_number()));
            // Non-numeric levels sit at their position in the sweep, 1, 2, …
            let mut categories: Vec<String> = Vec::new();
            let mut fields: Vec<&str> = Vec::new();
            let mut series: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
            for r in &runs {
                let Some(p) = &r.sweep else { continue };
                if !fields.contains(&p.field.as_str()) {
                    fields.push(&p.field);
                }
                let x = match p.value.as_f64().filter(|_| numeric) {
                    Some(x) => x,
                    None => {
                        if categories.len() <= p.index {
                            categories.resize(p.index + 1, String::new());
                        }
                        let name = p.label.clone().unwrap_or_else(|| p.value.to_string());
                        // Long zone lists do not fit under the axis: name them by position.
                        categories[p.index] = if name.len() > 24 {
                            format!("level {}", p.index + 1)
                        } else {
                            name
                        };
                        (p.index + 1) as f64
                    }
                };
                let y = min_margin_m(r).map_or(f64::NAN, |m| -m);
                series
                    .entry(format!("{} {} {}", r.road, r.vehicle_code, r.controller))
                    .or_default()
                    .push((x, y));
            }
            Envelope {
                kind: k.to_string(),
                x_desc: fields.join(", "),
                categories,
                series: series
                    .into_iter()
                    .map(|(label, points)| EnvelopeSeries { label, points })
                    .collect(),
            }
        })
        .collect()
}

pub(crate) fn section(
    md: &mut String,
    res: &SuiteResults,
    envelopes: &[(String, Figure)],
) -> std::fmt::Result {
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
    writeln!(md)?;
    if !envelopes.is_empty() {
        writeln!(md, "## Robustness: envelopes\n")?;
        for (k, fig) in envelopes {
            figure_link(
                md,
                Some(fig),
                &format!("Robustness envelope: {k}"),
                &format!(
                    "{k}: the worst body corner's distance beyond the lane edge (> 0 is a departure) \
                     against the disturbance level, failed runs included."
                ),
            )?;
        }
    }
    Ok(())
}
