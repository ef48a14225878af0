//! Suite-level figures, built from `results.json` alone so merged shards plot exactly like one
//! run: published vs simulated RMS CTE, the tracking-point study (paper Fig. 7), the
//! per-controller bars and the robustness envelopes, each written to `<out>/plots/` when the suite's report asks for it.
//!
//! Failed runs are left out of the figures (drawn as "n/a" in bar charts): a run that left its
//! lane or diverged has errors of metres that would flatten every other bar; its numbers stay
//! in the tables, marked failed. The envelopes are the exception: where runs start to fail is
//! what they show.

use std::collections::BTreeMap;
use std::path::Path;

use super::ReportError;
use super::plots::{BarGroup, StudyPoint, StudySeries};
use super::published::{Published, PublishedPoint, comparisons, metric, tracking_point_distance_m};
use super::results::{RunResult, Status, SuiteResults};

/// Directory of the plots, relative to the output directory (report.md links are relative).
pub const PLOTS_DIR: &str = "plots";
pub const PUBLISHED_PNG: &str = "published_vs_simulated.png";
pub const STUDY_PNG: &str = "tracking_point_study.png";
pub const CONTROLLERS_PNG: &str = "controller_comparison.png";

/// File of the robustness envelope of one disturbance kind.
pub fn envelope_png(kind: &str) -> String {
    format!("robustness_{kind}.png")
}

/// What happened to one suite figure, for report.md.
#[derive(Debug, Clone, PartialEq)]
pub enum Figure {
    /// Written to `plots/<file>`.
    Written(String),
    /// Not drawn, and why (e.g. every run it would show failed).
    Skipped(String),
    /// Drawing failed; the error is returned to the caller as well.
    Failed(String),
}

/// The suite figures the report asked for; `None` = not asked for.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SuiteFigures {
    pub published: Option<Figure>,
    pub study: Option<Figure>,
    pub controllers: Option<Figure>,
    /// One robustness envelope per disturbance kind, (kind, figure), when the report asks for
    /// the robustness section.
    pub envelopes: Vec<(String, Figure)>,
    /// Per-run plots found under `plots/`, (run name, file names), in run order.
    pub runs: Vec<(String, Vec<String>)>,
}

/// The per-run plots (`plot_run`) that exist under `<dir>/plots/`, for report.md to link.
pub fn run_plots_on_disk(res: &SuiteResults, dir: &Path) -> Vec<(String, Vec<String>)> {
    res.runs
        .iter()
        .map(|r| {
            let files: Vec<String> = super::plots::run_plot_files(&r.name)
                .into_iter()
                .filter(|f| dir.join(PLOTS_DIR).join(f).is_file())
                .collect();
            (r.name.clone(), files)
        })
        .filter(|(_, files)| !files.is_empty())
        .collect()
}

/// The footer line of a figure or table built from these runs: each road's data label and
/// attribution, once.
pub fn provenance_footer<'a>(runs: impl IntoIterator<Item = &'a RunResult>) -> String {
    let mut lines: Vec<String> = runs
        .into_iter()
        .map(|r| {
            let label = r
                .road_provenance
                .as_ref()
                .map_or(crate::road::USER_ROAD_LABEL, |p| p.label.as_str());
            provenance_line(&r.road, label, r.attribution.as_deref())
        })
        .collect();
    lines.sort();
    lines.dedup();
    lines.join(" · ")
}

/// One road's provenance line: "road: data label", then its attribution if it has one.
pub fn provenance_line(road: &str, label: &str, attribution: Option<&str>) -> String {
    match attribution {
        Some(a) => format!("{road}: {label}. {a}"),
        None => format!("{road}: {label}"),
    }
}

fn passed(r: &RunResult) -> bool {
    r.status == Status::Passed
}

fn tagged<'a>(res: &'a SuiteResults, tag: &'a str) -> impl Iterator<Item = &'a RunResult> {
    res.runs
        .iter()
        .filter(move |r| r.tags.iter().any(|t| t == tag))
}

/// Draw the figures `res.report` asks for into `<dir>/plots/`. Every error is also returned, so
/// the caller can report it after everything else is written.
pub fn write_suite_figures(
    res: &SuiteResults,
    published: &Published,
    dir: &Path,
) -> (SuiteFigures, Vec<ReportError>) {
    let rep = &res.report;
    let runs = run_plots_on_disk(res, dir);
    let envelopes = if rep.robustness {
        super::robustness::envelopes(res)
    } else {
        Vec::new()
    };
    if !(rep.published_comparison
        || rep.tracking_point_study
        || rep.controller_comparison
        || !envelopes.is_empty())
    {
        let figures = SuiteFigures {
            runs,
            ..Default::default()
        };
        return (figures, Vec::new());
    }
    let plots = dir.join(PLOTS_DIR);
    if let Err(source) = std::fs::create_dir_all(&plots) {
        let e = ReportError::CreateDir {
            path: plots,
            source,
        };
        let failed = Figure::Failed(e.to_string());
        let figures = SuiteFigures {
            published: rep.published_comparison.then(|| failed.clone()),
            study: rep.tracking_point_study.then(|| failed.clone()),
            controllers: rep.controller_comparison.then(|| failed.clone()),
            envelopes: envelopes
                .iter()
                .map(|e| (e.kind.clone(), failed.clone()))
                .collect(),
            runs,
        };
        return (figures, vec![e]);
    }
    let mut errors = Vec::new();
    let mut draw = |file: &str, what: Result<(), ReportError>| -> Figure {
        match what {
            Ok(()) => Figure::Written(file.to_string()),
            Err(ReportError::NothingToPlot { what, .. }) => Figure::Skipped(what),
            Err(e) => {
                let text = e.to_string();
                errors.push(e);
                Figure::Failed(text)
            }
        }
    };
    let mut figures = SuiteFigures {
        runs,
        ..Default::default()
    };
    if rep.published_comparison {
        figures.published = Some(draw(
            PUBLISHED_PNG,
            published_figure(res, published, &plots),
        ));
    }
    if rep.tracking_point_study {
        figures.study = Some(draw(STUDY_PNG, study_figure(res, &plots)));
    }
    if rep.controller_comparison {
        figures.controllers = Some(draw(CONTROLLERS_PNG, controllers_figure(res, &plots)));
    }
    for env in &envelopes {
        let file = envelope_png(&env.kind);
        let footer = provenance_footer(
            res.runs
                .iter()
                .filter(|r| super::robustness::kind(r) == Some(env.kind.as_str())),
        );
        let drawn = super::plots::plot_envelope(env, &plots.join(&file), &footer);
        figures
            .envelopes
            .push((env.kind.clone(), draw(&file, drawn)));
    }
    (figures, errors)
}

fn published_figure(
    res: &SuiteResults,
    published: &Published,
    plots: &Path,
) -> Result<(), ReportError> {
    let rows = comparisons(res, published);
    let used = rows.iter().filter_map(|c| c.run);
    let footer = provenance_footer(used);
    let bars: Vec<(String, f64, Option<f64>)> = rows
        .iter()
        .map(|c| {
            let ours = c.simulated.filter(|_| c.run.is_some_and(passed));
            (
                format!(
                    "{} {} {} {}",
                    c.row.id,
                    c.run.map_or(c.row.road.as_str(), |r| r.road_label.as_str()),
                    c.row.vehicle,
                    c.row.point.code()
                ),
                c.row.rms_cte_m,
                ours,
            )
        })
        .collect();
    if !bars.iter().any(|b| b.2.is_some()) {
        return Err(ReportError::NothingToPlot {
            path: plots.join(PUBLISHED_PNG),
            what: "no passed run reproduces a published figure".into(),
        });
    }
    super::plots::plot_published_vs_simulated(&bars, &plots.join(PUBLISHED_PNG), &footer)
}

fn study_figure(res: &SuiteResults, plots: &Path) -> Result<(), ReportError> {
    let mut groups: BTreeMap<(String, String), Vec<&RunResult>> = BTreeMap::new();
    for r in tagged(res, "tracking_point_study").filter(|r| passed(r)) {
        groups
            .entry((r.road_label.clone(), r.vehicle_code.clone()))
            .or_default()
            .push(r);
    }
    let series: Vec<StudySeries> = groups
        .iter()
        .map(|((road, veh), runs)| StudySeries {
            label: format!("{road}, vehicle {veh}"),
            points: runs
                .iter()
                .filter_map(|r| {
                    Some(StudyPoint {
                        behind_steer_axle_m: tracking_point_distance_m(r)?,
                        rms_cte_m: metric(r, |m| Some(m.cte_m.tracking_point.rms))?,
                        max_cte_m: metric(r, |m| Some(m.cte_m.tracking_point.max_abs))?,
                    })
                })
                .collect(),
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    let path = plots.join(STUDY_PNG);
    if series.is_empty() {
        return Err(ReportError::NothingToPlot {
            path,
            what: "no passed tracking-point-study run".into(),
        });
    }
    let footer = provenance_footer(groups.values().flatten().copied());
    super::plots::plot_tracking_point_study(&series, &path, &footer)
}

/// (road label, vehicle code, axle code) of one group of controller bars.
type GroupKey = (String, String, &'static str);

fn controllers_figure(res: &SuiteResults, plots: &Path) -> Result<(), ReportError> {
    let runs: Vec<&RunResult> = tagged(res, "controllers").collect();
    // One group per (road, vehicle, axle): the steer axle, and the trailer axle when there is one.
    let mut groups: BTreeMap<GroupKey, Vec<(String, f64)>> = BTreeMap::new();
    for r in &runs {
        for point in [PublishedPoint::SA, PublishedPoint::TT] {
            let axle = point.code();
            let Some(v) = point.rms_m(r) else {
                continue;
            };
            let v = if passed(r) { v } else { f64::NAN };
            groups
                .entry((r.road_label.clone(), r.vehicle_code.clone(), axle))
                .or_default()
                .push((r.controller.clone(), v));
        }
    }
    let bar_groups: Vec<BarGroup> = groups
        .into_iter()
        .map(|((road, veh, axle), bars)| BarGroup {
            label: format!("{road} / {veh} / {axle}"),
            bars,
        })
        .collect();
    super::plots::plot_bars(
        &bar_groups,
        "RMS cross-track error per controller (failed runs: n/a)",
        "RMS cross-track error (m)",
        &plots.join(CONTROLLERS_PNG),
        &provenance_footer(runs.iter().copied()),
    )
}
