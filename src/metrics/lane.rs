//! Lane verdicts by the body's edges: a departure is a body corner beyond the lane edge (lane
//! centred on the reference path). Checked over the whole run, the settling window included:
//! leaving the lane is never averaged away.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::sim::{CORNERS, Trace, UNITS};

/// One corner crossing the lane edge (inside → outside, or outside at the first sample).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Departure {
    /// `unit.corner`, e.g. `trailer.rear_left`.
    pub point: String,
    pub time_s: f64,
    /// Station of the tracking point.
    pub station_m: f64,
    /// Lateral offset of the corner from the reference path (+ left), m.
    pub lateral_m: f64,
}

/// Lane-edge figures of one unit over the whole run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UnitLane {
    /// Time with any corner of the unit beyond the edge, s.
    pub time_outside_s: f64,
    /// Largest distance of a corner beyond the edge, m (0 when always inside).
    pub max_beyond_edge_m: f64,
    /// Smallest distance of a corner inside the edge, m (negative once it is beyond).
    pub min_margin_m: f64,
}

/// Lane-edge figures of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaneMetrics {
    pub lane_width_m: f64,
    /// Number of [`Departure`]s.
    pub departures: usize,
    /// Time with any corner of any unit beyond the edge, s.
    pub time_outside_s: f64,
    /// Keyed by unit name (`tractor`, `trailer`).
    pub units: BTreeMap<String, UnitLane>,
}

/// Every corner crossing of the lane edge, in time order.
pub fn lane_departures(trace: &Trace, lane_width_m: f64) -> Vec<Departure> {
    let half = 0.5 * lane_width_m;
    let mut out = Vec::new();
    let mut was_outside: Vec<[bool; 4]> = Vec::new();
    for s in &trace.samples {
        was_outside.resize(s.body_corners_lateral_m.len(), [false; 4]);
        for (u, lat) in s.body_corners_lateral_m.iter().enumerate() {
            for (c, &y) in lat.iter().enumerate() {
                let outside = y.abs() > half;
                if outside && !was_outside[u][c] {
                    out.push(Departure {
                        point: format!("{}.{}", UNITS[u], CORNERS[c]),
                        time_s: s.time_s,
                        station_m: s.station_m,
                        lateral_m: y,
                    });
                }
                was_outside[u][c] = outside;
            }
        }
    }
    out
}

/// Lane-edge metrics of a trace (units without corner samples are absent).
pub fn lane_metrics(trace: &Trace, lane_width_m: f64) -> LaneMetrics {
    let half = 0.5 * lane_width_m;
    let dt = trace.sample_dt_s;
    let mut units: BTreeMap<String, UnitLane> = BTreeMap::new();
    let mut time_outside_s = 0.0;
    for s in &trace.samples {
        let mut any = false;
        for (u, lat) in s.body_corners_lateral_m.iter().enumerate() {
            let margin = lat
                .iter()
                .map(|y| half - y.abs())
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
        lane_width_m,
        departures: lane_departures(trace, lane_width_m).len(),
        time_outside_s,
        units,
    }
}
