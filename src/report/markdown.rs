//! `report.md`: the tables a vehicle-dynamics researcher pastes into a paper — published vs
//! simulated figures keyed by the IDs of docs/design/published-results.md, full metrics per
//! scenario, the tracking-point study and the controller comparison. Built from `results.json`
//! alone, so merged shards report exactly like a single run.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::ReportError;
use super::figures::{Figure, PLOTS_DIR, SuiteFigures};
use super::published::{Published, PublishedPoint, comparisons, metric, tracking_point_distance_m};
use super::results::{RunResult, Status, SuiteResults};
use super::robustness;
use crate::units::KMH_PER_MPS;

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.digits$}"))
}

const CAVEATS: &str = "Caveats: (1) the roads are not the paper's TruckSim roads: each road's real, synthetic and \
placeholder parts are listed under *Road data* below (on I-5 the x/y are real Caltrans linework but the profile is a flat \
placeholder; on I-84 the x/y are simplified OpenStreetMap polylines with synthetic z, grade and superelevation); event times \
will not line up exactly. (2) The plant is rapier3d-f64 with estimated parameters and our own tyre model, not TruckSim. \
(3) CTE is the signed lateral distance of each point from its own closest-point projection onto the reference path; RMS \
over the run excluding the first 5 s. (4) Controller internals are engineering defaults, documented with their sources in the code; the \
configuration hash is printed beside each row. (5) The I-5 speed profile is not published: a constant 89 km/h target \
capped by lateral acceleration is used. (6) DLC, figure-eight, steering, lookahead, rearward amplification and compute \
time are this project's additions, with no paper column.";

/// Render the whole report; `figures` says which suite figures exist to link.
pub fn render(
    res: &SuiteResults,
    published: &Published,
    figures: &SuiteFigures,
) -> Result<String, ReportError> {
    let mut md = String::new();
    let w = |e: std::fmt::Error| ReportError::Format(e.to_string());
    writeln!(md, "# truckbench report: suite `{}`\n", res.suite).map_err(w)?;
    if !res.description.is_empty() {
        writeln!(md, "{}\n", res.description).map_err(w)?;
    }
    writeln!(
        md,
        "truckbench {} · git {} · physics dt {} s · controller 100 Hz · {} runs ({} failed)\n",
        res.truckbench_version,
        res.git_revision,
        res.physics_dt_s,
        res.runs.len(),
        res.runs
            .iter()
            .filter(|r| r.status == Status::Failed)
            .count()
    )
    .map_err(w)?;
    if !res.not_finished.is_empty() {
        writeln!(
            md,
            "**Incomplete:** {} scenario(s) of this suite did not finish (interrupted or stopped) \
             and are in no table: {}.\n",
            res.not_finished.len(),
            res.not_finished.join(", ")
        )
        .map_err(w)?;
    }

    if res.report.published_comparison {
        published_section(&mut md, res, published).map_err(w)?;
        figure_link(
            &mut md,
            figures.published.as_ref(),
            "Published vs simulated RMS CTE",
            FAILED_LEFT_OUT,
        )
        .map_err(w)?;
    }
    if res.report.controller_comparison {
        controller_section(&mut md, res).map_err(w)?;
        figure_link(
            &mut md,
            figures.controllers.as_ref(),
            "RMS CTE per controller",
            FAILED_LEFT_OUT,
        )
        .map_err(w)?;
    }
    if res.report.tracking_point_study {
        study_section(&mut md, res).map_err(w)?;
        figure_link(
            &mut md,
            figures.study.as_ref(),
            "Tracking-point study",
            FAILED_LEFT_OUT,
        )
        .map_err(w)?;
    }
    if res.report.robustness {
        robustness_section(&mut md, res, &figures.envelopes).map_err(w)?;
    }
    metrics_section(&mut md, res).map_err(w)?;
    run_plots_section(&mut md, &figures.runs).map_err(w)?;
    failures_section(&mut md, res).map_err(w)?;
    attribution_section(&mut md, res).map_err(w)?;
    Ok(md)
}

/// A file name as a Markdown link destination: scenario names may hold spaces or parentheses.
fn link_target(file: &str) -> String {
    file.replace(' ', "%20")
        .replace('(', "%28")
        .replace(')', "%29")
}

/// What the published, controller and study figures leave out.
const FAILED_LEFT_OUT: &str =
    "Failed runs are left out of the figure (n/a in bars); their numbers are in the table.";

/// The image link of a suite figure and a note under it, or why there is none.
pub(crate) fn figure_link(
    md: &mut String,
    figure: Option<&Figure>,
    alt: &str,
    note: &str,
) -> std::fmt::Result {
    match figure {
        None => Ok(()),
        Some(Figure::Written(file)) => writeln!(
            md,
            "![{alt}]({PLOTS_DIR}/{})\n\n{note}\n",
            link_target(file)
        ),
        Some(Figure::Skipped(why)) => writeln!(md, "*Figure not drawn: {why}.*\n"),
        Some(Figure::Failed(err)) => writeln!(md, "*Figure could not be written: {err}*\n"),
    }
}

fn published_section(
    md: &mut String,
    res: &SuiteResults,
    published: &Published,
) -> std::fmt::Result {
    writeln!(md, "## Published vs simulated\n")?;
    writeln!(md, "{} — {}.\n", published.metric, published.source)?;
    writeln!(
        md,
        "| ID | road | vehicle | axle | published RMS (m) | simulated RMS (m) | ratio sim/pub | config |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    for c in comparisons(res, published) {
        let label = c.run.map_or(c.row.road.clone(), |r| r.road_label.clone());
        let ratio = c.simulated.map(|s| s / c.row.rms_cte_m);
        let status = match c.run {
            Some(r) if r.status == Status::Failed => " (run failed)",
            None => " (not run)",
            _ => "",
        };
        writeln!(
            md,
            "| {} | {} | {} | {} | {:.4} | {}{} | {} | {} |",
            c.row.id,
            label,
            c.row.vehicle,
            c.row.point.code(),
            c.row.rms_cte_m,
            fmt_opt(c.simulated, 4),
            status,
            fmt_opt(ratio, 2),
            c.run.map_or("—", |r| r.config_hash.as_str())
        )?;
    }
    writeln!(md)?;
    writeln!(md, "| ID | road | vehicle | quantity | paper | simulated |")?;
    writeln!(md, "|---|---|---|---|---|---|")?;
    for b in &published.bounds {
        for run in res.runs.iter().filter(|r| {
            r.tags.iter().any(|t| t == "paper")
                && r.road == b.road
                && (b.vehicle == "*" || r.vehicle_code == b.vehicle)
        }) {
            let value = b.quantity.of(run);
            let verdict = match (value, b.limit) {
                (Some(v), Some(l)) if v <= l => " ✓",
                (Some(_), Some(_)) => " ✗",
                _ => "",
            };
            writeln!(
                md,
                "| {} | {} | {} | {} | {} | {}{} |",
                b.id,
                run.road_label,
                run.vehicle_code,
                b.quantity.name(),
                b.paper,
                fmt_opt(value, 3),
                verdict
            )?;
        }
    }
    writeln!(md)?;
    write!(md, "| ratio |")?;
    for c in &published.ratio_roads {
        write!(md, " {0} paper | {0} ours |", c.label)?;
    }
    writeln!(
        md,
        "\n|---|{}",
        "---|---|".repeat(published.ratio_roads.len())
    )?;
    for ratio in &published.ratios {
        let digits = ratio.digits;
        write!(md, "| {} {} |", ratio.id, ratio.label)?;
        for c in &published.ratio_roads {
            write!(
                md,
                " {} | {} |",
                fmt_opt(ratio.paper.get(&c.road).copied(), digits),
                fmt_opt(ratio.simulated(&res.runs, &c.road), digits)
            )?;
        }
        writeln!(md)?;
    }
    writeln!(md)?;
    writeln!(md, "{CAVEATS}\n")?;
    Ok(())
}

fn controller_section(md: &mut String, res: &SuiteResults) -> std::fmt::Result {
    let runs: Vec<&RunResult> = res
        .runs
        .iter()
        .filter(|r| r.tags.iter().any(|t| t == "controllers"))
        .collect();
    if runs.is_empty() {
        return Ok(());
    }
    leaderboard(md, res, &runs)?;
    writeln!(
        md,
        "## Controller comparison (CTE in m; max |a_y| in g; steer rate in rad/s, steer jerk in rad/s³; \
         margin: the worst body corner to its lane line in m, negative beyond it; controller step in µs)\n"
    )?;
    let mut groups: BTreeMap<(String, String), Vec<&RunResult>> = BTreeMap::new();
    for r in &runs {
        groups
            .entry((r.road_label.clone(), r.vehicle_code.clone()))
            .or_default()
            .push(r);
    }
    writeln!(
        md,
        "| road | vehicle | controller | SA | TR | TT | max SA | max TR | max TT | margin | max \\|a_y\\| | steer rate | steer jerk | step p50 / p99 | status |"
    )?;
    writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )?;
    for ((road, veh), rs) in groups {
        for r in rs {
            writeln!(
                md,
                "| {road} | {veh} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {:?} |",
                r.controller,
                fmt_opt(metric(r, |m| Some(m.cte_m.steer_axle.rms)), 4),
                fmt_opt(metric(r, |m| Some(m.cte_m.drive_axle.rms)), 4),
                fmt_opt(metric(r, |m| Some(m.cte_m.trailer_axle?.rms)), 4),
                fmt_opt(metric(r, |m| Some(m.cte_m.steer_axle.max_abs)), 3),
                fmt_opt(metric(r, |m| Some(m.cte_m.drive_axle.max_abs)), 3),
                fmt_opt(metric(r, |m| Some(m.cte_m.trailer_axle?.max_abs)), 3),
                fmt_opt(robustness::min_margin_m(r), 3),
                fmt_opt(metric(r, |m| Some(m.lat_accel_tractor_g.max_abs)), 3),
                fmt_opt(metric(r, |m| Some(m.steer_rate_radps.rms)), 4),
                fmt_opt(metric(r, |m| Some(m.steer_jerk_radps2?.rms)), 3),
                fmt_opt(step_us(res, r, "controller_p50_us"), 1),
                fmt_opt(step_us(res, r, "controller_p99_us"), 1),
                r.status
            )?;
        }
    }
    writeln!(md)
}

/// A run's controller step time (`key` of its timing record), µs.
fn step_us(res: &SuiteResults, r: &RunResult, key: &str) -> Option<f64> {
    res.timing.runs.get(&r.name)?.get(key)?.as_f64()
}

/// One row per controller of the comparison: how many of its runs passed, its worst lane margin
/// and where, and the median over its runs of each run's step-time p50 and p99.
fn leaderboard(md: &mut String, res: &SuiteResults, runs: &[&RunResult]) -> std::fmt::Result {
    let mut by_controller: BTreeMap<&str, Vec<&RunResult>> = BTreeMap::new();
    for r in runs {
        by_controller
            .entry(r.controller.as_str())
            .or_default()
            .push(r);
    }
    writeln!(
        md,
        "## Leaderboard (per controller, over the runs of the comparison below)\n\n\
         Step times are wall clock inside this suite, beside its other jobs: `truckbench bench` \
         times each controller alone.\n"
    )?;
    writeln!(
        md,
        "| controller | passed | worst margin (m) | worst run | step p50 / p99 (µs) |"
    )?;
    writeln!(md, "|---|---|---|---|---|")?;
    for (controller, rs) in by_controller {
        let passed = rs.iter().filter(|r| r.failures.is_empty()).count();
        let worst = rs
            .iter()
            .filter_map(|r| Some((robustness::min_margin_m(r)?, r)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let median_us = |key| {
            let mut v: Vec<f64> = rs.iter().filter_map(|r| step_us(res, r, key)).collect();
            v.sort_by(f64::total_cmp);
            (!v.is_empty()).then(|| crate::metrics::percentile_sorted(&v, 0.5))
        };
        writeln!(
            md,
            "| {controller} | {passed} / {} | {} | {} | {} / {} |",
            rs.len(),
            fmt_opt(worst.map(|w| w.0), 3),
            worst.map_or("—", |w| w.1.name.as_str()),
            fmt_opt(median_us("controller_p50_us"), 1),
            fmt_opt(median_us("controller_p99_us"), 1)
        )?;
    }
    writeln!(md)
}

fn study_section(md: &mut String, res: &SuiteResults) -> std::fmt::Result {
    let mut runs: Vec<&RunResult> = res
        .runs
        .iter()
        .filter(|r| r.tags.iter().any(|t| t == "tracking_point_study"))
        .collect();
    if runs.is_empty() {
        return Ok(());
    }
    runs.sort_by(|a, b| {
        (a.road_label.as_str(), a.vehicle_code.as_str())
            .cmp(&(b.road_label.as_str(), b.vehicle_code.as_str()))
            .then(
                tracking_point_distance_m(a)
                    .unwrap_or(0.0)
                    .total_cmp(&tracking_point_distance_m(b).unwrap_or(0.0)),
            )
    });
    writeln!(md, "## Tracking-point study (paper Figs 6–7)\n")?;
    writeln!(
        md,
        "Tracking point on the tractor centreline, metres behind the steer axle (0 = steer axle, 3.5 = drive axle).\n"
    )?;
    writeln!(
        md,
        "| manoeuvre | vehicle | point (m) | RMS CTE tracked (m) | max CTE tracked (m) | RMS SA | RMS TR | RMS TT | max \\|a_y\\| (g) | status |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|")?;
    for r in runs {
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:?} |",
            r.road_label,
            r.vehicle_code,
            fmt_opt(tracking_point_distance_m(r), 1),
            fmt_opt(metric(r, |m| Some(m.cte_m.tracking_point.rms)), 4),
            fmt_opt(metric(r, |m| Some(m.cte_m.tracking_point.max_abs)), 3),
            fmt_opt(metric(r, |m| Some(m.cte_m.steer_axle.rms)), 4),
            fmt_opt(metric(r, |m| Some(m.cte_m.drive_axle.rms)), 4),
            fmt_opt(metric(r, |m| Some(m.cte_m.trailer_axle?.rms)), 4),
            fmt_opt(metric(r, |m| Some(m.lat_accel_tractor_g.max_abs)), 3),
            r.status
        )?;
    }
    writeln!(md)
}

fn metrics_section(md: &mut String, res: &SuiteResults) -> std::fmt::Result {
    writeln!(md, "## All scenarios\n")?;
    writeln!(
        md,
        "CTE in m (RMS / max / p95); heading error RMS in mrad; steer in mrad; steer rate in mrad/s; a_y in g; jerk in m/s³.\n"
    )?;
    writeln!(
        md,
        "| scenario | road | veh | controller | SA | TR | TT | ψ_e | steer RMS/max | rate max | sat (s) | a_y tractor / trailer | jerk RMS | RA | offtrack max | lookahead mean | speed mean / over target (km/h) | config |"
    )?;
    writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )?;
    let triple = |r: &RunResult, point: PublishedPoint| match r
        .metrics
        .as_ref()
        .and_then(|m| point.stats(&m.cte_m))
    {
        Some(s) => format!("{:.4} / {:.3} / {:.3}", s.rms, s.max_abs, s.p95_abs),
        None => "—".into(),
    };
    let milli = |v: Option<f64>| fmt_opt(v.map(|x| x * 1e3), 1);
    for r in &res.runs {
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {} | {} | {} / {} | {} | {} | {} | {} | {} / {} | {} |",
            r.name,
            r.road_label,
            r.vehicle_code,
            r.controller,
            triple(r, PublishedPoint::SA),
            triple(r, PublishedPoint::TR),
            triple(r, PublishedPoint::TT),
            milli(metric(r, |m| Some(m.heading_error_rad.rms))),
            milli(metric(r, |m| Some(m.steer_rad.rms))),
            milli(metric(r, |m| Some(m.steer_rad.max_abs))),
            milli(metric(r, |m| Some(m.steer_rate_radps.max_abs))),
            fmt_opt(metric(r, |m| Some(m.steer_saturated_s)), 2),
            fmt_opt(metric(r, |m| Some(m.lat_accel_tractor_g.max_abs)), 3),
            fmt_opt(metric(r, |m| Some(m.lat_accel_trailer_g?.max_abs)), 3),
            fmt_opt(metric(r, |m| Some(m.lat_jerk_tractor_mps3.rms)), 2),
            fmt_opt(metric(r, |m| m.rearward_amplification), 2),
            fmt_opt(metric(r, |m| Some(m.trailer_offtracking_m?.max_abs)), 3),
            fmt_opt(metric(r, |m| Some(m.lookahead_m?.mean)), 2),
            fmt_opt(
                metric(r, |m| Some(m.speed_mps.mean)).map(|v| v * KMH_PER_MPS),
                1
            ),
            fmt_opt(
                metric(r, |m| Some(m.speed_mps.max_above_target)).map(|v| v * KMH_PER_MPS),
                2
            ),
            r.config_hash
        )?;
    }
    writeln!(md)
}

fn run_plots_section(md: &mut String, runs: &[(String, Vec<String>)]) -> std::fmt::Result {
    if runs.is_empty() {
        return Ok(());
    }
    writeln!(
        md,
        "## Per-run plots\n\nBird's-eye path with 200 m markers; speed, lateral acceleration and CTE per axle over time (paper Figs 8–9).\n"
    )?;
    for (name, files) in runs {
        let links: Vec<String> = files
            .iter()
            .map(|f| format!("[{f}]({PLOTS_DIR}/{})", link_target(f)))
            .collect();
        writeln!(md, "- {name}: {}", links.join(" · "))?;
    }
    writeln!(md)
}

fn failures_section(md: &mut String, res: &SuiteResults) -> std::fmt::Result {
    let failed: Vec<&RunResult> = res
        .runs
        .iter()
        .filter(|r| r.status == Status::Failed)
        .collect();
    if failed.is_empty() {
        return writeln!(
            md,
            "All scenarios passed (no lane departure, divergence or controller failure).\n"
        );
    }
    writeln!(md, "## Failed scenarios\n")?;
    for r in failed {
        writeln!(md, "- **{}**: {}", r.name, r.failures.join("; "))?;
    }
    writeln!(md)
}

/// One entry per road used: its data label, what is real/synthetic/placeholder, source, licence
/// and attribution, all from the road's metadata.
fn attribution_section(md: &mut String, res: &SuiteResults) -> std::fmt::Result {
    let mut roads: BTreeMap<&str, &RunResult> = BTreeMap::new();
    for r in &res.runs {
        roads.entry(r.road.as_str()).or_insert(r);
    }
    if roads.is_empty() {
        return Ok(());
    }
    writeln!(
        md,
        "## Road data
"
    )?;
    for (road, r) in roads {
        match &r.road_provenance {
            Some(p) => {
                writeln!(md, "- **{road}** — {}. {}.", p.label, p.parts_line())?;
                writeln!(md, "  Source: {}. Licence: {}.", p.source, p.licence)?;
                if let Some(a) = &p.attribution {
                    writeln!(md, "  *{a}*")?;
                }
            }
            None => writeln!(md, "- **{road}** — {}.", crate::road::USER_ROAD_LABEL)?,
        }
    }
    writeln!(md)
}

/// Controllers as rows, disturbance kinds as columns: passed/runs per cell.
fn pass_rate_table(md: &mut String, runs: &[(&str, &RunResult)]) -> std::fmt::Result {
    writeln!(
        md,
        "## Robustness: pass rate (runs with no body corner beyond the lane edge)\n"
    )?;
    let mut rate: BTreeMap<&str, BTreeMap<&str, (usize, usize)>> = BTreeMap::new();
    let mut kinds: Vec<&str> = Vec::new();
    for (k, r) in runs {
        if !kinds.contains(k) {
            kinds.push(k);
        }
        let e = rate
            .entry(r.controller.as_str())
            .or_default()
            .entry(k)
            .or_default();
        e.1 += 1;
        if r.status == Status::Passed {
            e.0 += 1;
        }
    }
    kinds.sort_unstable();
    writeln!(md, "| controller | {} | all |", kinds.join(" | "))?;
    writeln!(md, "|---|{}---|", "---|".repeat(kinds.len()))?;
    for (c, by_kind) in &rate {
        let cells: Vec<String> = kinds
            .iter()
            .map(|k| {
                by_kind
                    .get(k)
                    .map_or("—".into(), |(p, n)| format!("{p}/{n}"))
            })
            .collect();
        let (p, n) = by_kind
            .values()
            .fold((0, 0), |(p, n), (dp, dn)| (p + dp, n + dn));
        writeln!(md, "| {c} | {} | {p}/{n} |", cells.join(" | "))?;
    }
    Ok(())
}

/// The run of each disturbance kind with the smallest margin to the lane edge.
fn worst_run_table(md: &mut String, runs: &[(&str, &RunResult)]) -> std::fmt::Result {
    writeln!(md, "\n## Robustness: worst run per disturbance\n")?;
    writeln!(
        md,
        "| disturbance | run | beyond edge (m) | min margin (m) | time outside (s) | first failure |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|")?;
    let mut worst: BTreeMap<&str, &RunResult> = BTreeMap::new();
    for (k, r) in runs {
        let score = |x: &RunResult| {
            (
                -robustness::min_margin_m(x).unwrap_or(f64::INFINITY),
                robustness::beyond_edge_m(x),
            )
        };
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
            f(robustness::beyond_edge_m(r)),
            f(robustness::min_margin_m(r)),
            f(metric(r, |m| Some(m.lane.time_outside_s))),
            r.failures.first().map_or("—", String::as_str)
        )?;
    }
    Ok(())
}

/// Pass rate per controller and disturbance kind, the worst run of each kind, and the envelopes.
fn robustness_section(
    md: &mut String,
    res: &SuiteResults,
    envelopes: &[(String, Figure)],
) -> std::fmt::Result {
    let runs: Vec<(&str, &RunResult)> = res
        .runs
        .iter()
        .filter(|r| r.tags.iter().any(|t| t == "robustness"))
        .filter_map(|r| robustness::kind(r).map(|k| (k, r)))
        .collect();
    if runs.is_empty() {
        return Ok(());
    }
    pass_rate_table(md, &runs)?;
    worst_run_table(md, &runs)?;
    writeln!(md)?;
    if !envelopes.is_empty() {
        writeln!(md, "## Robustness: envelopes\n")?;
        for (k, fig) in envelopes {
            figure_link(
                md,
                Some(fig),
                &format!("Robustness envelope: {k}"),
                &format!(
                    "{k}: per controller, the worst body corner's distance beyond the lane edge \
                     (> 0 is a departure) over the kind's roads and vehicles, against the \
                     disturbance level, failed runs included."
                ),
            )?;
        }
    }
    Ok(())
}
