//! `truckbench road inspect`: a road's headline geometry (what a reader checks before
//! trusting results on it) and an export of the resampled centreline.

use std::fmt;
use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::{ProvenanceRecord, Road, RoadError};

/// Headline geometry of a road, from its dense centreline nodes (0.5 m).
///
/// Minimum radius is 1/max|κ| over the nodes, with no further smoothing. That is not noisy,
/// because κ is the derivative of a smooth heading, not of positions. For the shared CSV
/// layout, κ = dψ/ds of a C1 cubic through the file headings, which are rounded to
/// 1e-5 rad, so about 2e-6 m⁻¹ of noise (0.05 % of R at 250 m). Taking κ from x, y
/// rounded to 0.01 m would give spikes up to 0.04 m⁻¹. For plain x, y files, κ comes from
/// least-squares cubic fits over ±15 m. Parametric roads have exact κ. Consequence: on
/// I-84 the value is the spline's own peak, slightly tighter than the file's 40 m moving
/// average (docs/design/roads.md §3.1 gives 253 m for the file).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoadSummary {
    pub name: String,
    pub length_m: f64,
    /// Infinite on a straight road (serialised as null).
    pub min_radius_m: f64,
    pub min_radius_station_m: f64,
    /// ∫|κ| ds: left and right turning both count.
    pub total_turning_deg: f64,
    pub max_abs_grade: f64,
    pub max_abs_superelevation: f64,
    pub z_min_m: f64,
    pub z_max_m: f64,
    pub lane_width_m: f64,
    /// What results on this road are labelled with (from its metadata, never its name).
    pub label: String,
    /// The line every result built from this road must carry, if its licence asks for one.
    pub attribution: Option<String>,
    /// The road's metadata: source, licence and which parts are real, synthetic or
    /// placeholder. `null` for a user road that gives none.
    pub provenance: Option<ProvenanceRecord>,
}

impl RoadSummary {
    pub fn of(road: &Road) -> Self {
        let nodes = road.centreline.nodes();
        let (mut k_max, mut k_station) = (0.0f64, 0.0);
        for n in nodes {
            if n.curvature_1pm.abs() > k_max {
                k_max = n.curvature_1pm.abs();
                k_station = n.s_m;
            }
        }
        let turning_rad: f64 = nodes
            .windows(2)
            .map(|w| {
                0.5 * (w[0].curvature_1pm.abs() + w[1].curvature_1pm.abs()) * (w[1].s_m - w[0].s_m)
            })
            .sum();
        let fold = |f: fn(&super::Node) -> f64, pick: fn(f64, f64) -> f64, init: f64| {
            nodes.iter().map(f).fold(init, pick)
        };
        RoadSummary {
            name: road.name.clone(),
            length_m: road.length_m(),
            min_radius_m: 1.0 / k_max,
            min_radius_station_m: k_station,
            total_turning_deg: turning_rad.to_degrees(),
            max_abs_grade: fold(|n| n.grade.abs(), f64::max, 0.0),
            max_abs_superelevation: fold(|n| n.superelevation.abs(), f64::max, 0.0),
            z_min_m: fold(|n| n.z_m, f64::min, f64::INFINITY),
            z_max_m: fold(|n| n.z_m, f64::max, f64::NEG_INFINITY),
            lane_width_m: road.lane_width_m,
            label: road.provenance.label().to_string(),
            attribution: road.provenance.attribution().map(String::from),
            provenance: road.provenance.record.clone(),
        }
    }
}

impl fmt::Display for RoadSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "road            {} ({})", self.name, self.label)?;
        writeln!(f, "length          {:.1} m", self.length_m)?;
        if self.min_radius_m.is_finite() {
            writeln!(
                f,
                "min radius      {:.1} m at s = {:.1} m",
                self.min_radius_m, self.min_radius_station_m
            )?;
        } else {
            writeln!(f, "min radius      none (straight)")?;
        }
        writeln!(f, "total turning   {:.1}°", self.total_turning_deg)?;
        writeln!(f, "max |grade|     {:.2} %", 100.0 * self.max_abs_grade)?;
        writeln!(
            f,
            "max |superelev| {:.2} %",
            100.0 * self.max_abs_superelevation
        )?;
        writeln!(
            f,
            "z range         {:.2} … {:.2} m",
            self.z_min_m, self.z_max_m
        )?;
        writeln!(f, "lane width      {:.2} m", self.lane_width_m)?;
        if let Some(p) = &self.provenance {
            writeln!(f, "source          {}", p.source)?;
            writeln!(f, "licence         {}", p.licence)?;
            writeln!(f, "data            {}", p.parts_line())?;
        }
        if let Some(a) = &self.attribution {
            writeln!(f, "attribution     {a}")?;
        }
        Ok(())
    }
}

/// A road from a command-line argument: an existing file, anything that looks like a path
/// (so a missing file is reported as such), or else a shipped road name.
pub fn open(file_or_name: &str) -> Result<Road, RoadError> {
    let p = Path::new(file_or_name);
    let looks_like_path = p.extension().is_some() || file_or_name.contains(['/', '\\']);
    if p.is_file() || looks_like_path {
        Road::from_file(p)
    } else {
        super::shipped(file_or_name)
    }
}

/// The dense centreline in the shared CSV layout (docs/design/roads.md §2, `x_m`/`y_m` column
/// names), one row per node; precise enough (0.1 mm, 1e-9 rad) to load back as the same road.
pub fn centreline_csv(road: &Road) -> String {
    let mut out = String::from("s_m,x_m,y_m,heading_rad,curvature_1pm,grade,z_m,superelevation\n");
    for n in road.centreline.nodes() {
        // Writing to a String cannot fail.
        let _ = writeln!(
            out,
            "{:.4},{:.4},{:.4},{:.9},{:.9},{:.6},{:.4},{:.6}",
            n.s_m, n.x_m, n.y_m, n.heading_rad, n.curvature_1pm, n.grade, n.z_m, n.superelevation
        );
    }
    out
}

/// The `road inspect` command: the summary as text or JSON, and optionally the centreline
/// written to `export_csv`.
pub fn inspect(
    file_or_name: &str,
    json: bool,
    export_csv: Option<&Path>,
) -> Result<String, RoadError> {
    let road = open(file_or_name)?;
    let summary = RoadSummary::of(&road);
    if let Some(out) = export_csv {
        std::fs::write(out, centreline_csv(&road)).map_err(|source| RoadError::Io {
            file: out.display().to_string(),
            source,
        })?;
    }
    if json {
        serde_json::to_string_pretty(&summary)
            .map(|s| s + "\n")
            .map_err(|e| RoadError::Invalid(format!("cannot serialise the road summary: {e}")))
    } else {
        Ok(summary.to_string())
    }
}
