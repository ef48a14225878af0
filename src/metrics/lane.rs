//! Lane verdicts by the body's edges: a departure is a body corner beyond a lane line. The lines
//! are the road's own when it has fixed ones (a lane change), else a lane centred on the path.
//! Checked over the whole run, the settling window included: leaving the lane is never averaged
//! away.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::road::Road;
use crate::road::corridor::{LaneBand, LaneCorridor};
use crate::sim::{CORNERS, Trace, UNITS};

/// The lane lines a run is scored against.
#[derive(Debug, Clone, Copy)]
pub enum LaneLines<'a> {
    /// One lane of this width centred on the reference path, m.
    Centred { width_m: f64 },
    /// The road's fixed lane lines.
    Road(&'a LaneCorridor),
}

impl<'a> LaneLines<'a> {
    /// A width override scores one lane of that width centred on the path; else the road's
    /// fixed lines if it has them, else its lane width centred on the path.
    pub fn for_road(road: &'a Road, width_override_m: Option<f64>) -> Self {
        match (width_override_m, &road.corridor) {
            (Some(width_m), _) => Self::Centred { width_m },
            (None, Some(c)) => Self::Road(c),
            (None, None) => Self::Centred {
                width_m: road.lane_width_m,
            },
        }
    }

    pub fn band_at(&self, station_m: f64) -> LaneBand {
        match self {
            Self::Centred { width_m } => LaneBand::centred(*width_m),
            Self::Road(c) => c.band_at(station_m),
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Self::Centred { width_m } => format!("one lane of {width_m:.2} m centred on the path"),
            Self::Road(c) => c.description.clone(),
        }
    }
}

/// One corner crossing the lane edge (inside → outside, or outside at the first sample).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Departure {
    /// `unit.corner`, e.g. `trailer.rear_left`.
    pub point: String,
    pub time_s: f64,
    /// Station of the tracking point.
    pub station_m: f64,
    /// Lateral offset of the corner from the reference path (+ left), m.
    pub lateral_m: f64,
    /// The lane line it crossed, lateral from the path at the corner's station, m.
    pub edge_m: f64,
}

/// Lane-edge figures of one unit over the whole run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UnitLane {
    /// Time with any corner of the unit beyond the edge, s.
    pub time_outside_s: f64,
    /// Largest distance of a corner beyond the edge, m (0 when always inside).
    pub max_beyond_edge_m: f64,
    /// Smallest distance of a corner inside the edge, m (negative once it is beyond).
    pub min_margin_m: f64,
}

/// Lane-edge figures of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaneMetrics {
    /// What the lines were (see [`LaneLines::describe`]).
    pub lane_lines: String,
    /// Number of [`Departure`]s.
    pub departures: usize,
    /// Time with any corner of any unit beyond the edge, s.
    pub time_outside_s: f64,
    /// Keyed by unit name (`tractor`, `trailer`).
    pub units: BTreeMap<String, UnitLane>,
}

/// Every corner crossing of a lane line, in time order.
pub fn lane_departures(trace: &Trace, lines: &LaneLines) -> Vec<Departure> {
    let mut out = Vec::new();
    let mut was_outside: Vec<[bool; 4]> = Vec::new();
    for s in &trace.samples {
        was_outside.resize(s.body_corners.len(), [false; 4]);
        for (u, corners) in s.body_corners.iter().enumerate() {
            for (c, corner) in corners.iter().enumerate() {
                let band = lines.band_at(corner.station_m);
                let outside = band.margin_m(corner.lateral_m) < 0.0;
                if outside && !was_outside[u][c] {
                    out.push(Departure {
                        point: format!("{}.{}", UNITS[u], CORNERS[c]),
                        time_s: s.time_s,
                        station_m: s.station_m,
                        lateral_m: corner.lateral_m,
                        edge_m: band.nearer_edge_m(corner.lateral_m),
                    });
                }
                was_outside[u][c] = outside;
            }
        }
    }
    out
}

/// Lane-line metrics of a trace (units without corner samples are absent).
pub fn lane_metrics(trace: &Trace, lines: &LaneLines) -> LaneMetrics {
    let dt = trace.sample_dt_s;
    let mut units: BTreeMap<String, UnitLane> = BTreeMap::new();
    let mut time_outside_s = 0.0;
    for s in &trace.samples {
        let mut any = false;
        for (u, corners) in s.body_corners.iter().enumerate() {
            let margin = corners
                .iter()
                .map(|c| lines.band_at(c.station_m).margin_m(c.lateral_m))
                .fold(f64::INFINITY, f64::min);
            let e = units.entry(UNITS[u].to_string()).or_insert(UnitLane {
                time_outside_s: 0.0,
                max_beyond_edge_m: 0.0,
                min_margin_m: f64::INFINITY,
            });
            e.min_margin_m = e.min_margin_m.min(margin);
            e.max_beyond_edge_m = e.max_beyond_edge_m.max(-margin);
            if margin < 0.0 {
                e.time_outside_s += dt;
                any = true;
            }
        }
        if any {
            time_outside_s += dt;
        }
    }
    LaneMetrics {
        lane_lines: lines.describe(),
        departures: lane_departures(trace, lines).len(),
        time_outside_s,
        units,
    }
}
