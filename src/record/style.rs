//! Colours: a run palette for overlays, the road surface and the colour map for grade.

/// Tableau-10: distinct, colour-blind-tolerant line colours for runs and series.
const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// Diverging blue (downhill) – grey (flat) – red (uphill).
const DIVERGING: [[u8; 3]; 3] = [[49, 104, 196], [200, 200, 200], [214, 47, 39]];

/// Asphalt grey: neutral under every run colour, darker than the white lane edges.
pub const ROAD_SURFACE_RGB: [u8; 3] = [105, 105, 110];

pub fn palette(index: usize) -> [u8; 3] {
    PALETTE[index % PALETTE.len()]
}

/// Grade colour, saturating at ±`full_scale` (a fraction, 0.06 = 6 %).
pub fn grade_colour(grade: f64, full_scale: f64) -> [u8; 3] {
    interpolate(&DIVERGING, 0.5 + 0.5 * grade / full_scale)
}

/// Piecewise-linear colour map over evenly spaced stops, t clamped to [0, 1] (NaN → first stop).
fn interpolate(stops: &[[u8; 3]], t: f64) -> [u8; 3] {
    let last = stops.len() - 1;
    let x = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * last as f64;
    let i = (x.floor() as usize).min(last.saturating_sub(1));
    let f = x - i as f64;
    let j = (i + 1).min(last);
    let mut out = [0u8; 3];
    for (k, channel) in out.iter_mut().enumerate() {
        let a = f64::from(stops[i][k]);
        let b = f64::from(stops[j][k]);
        *channel = (a + (b - a) * f).round() as u8;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_map_hits_its_end_stops_and_clamps() {
        assert_eq!(grade_colour(-0.06, 0.06), DIVERGING[0]);
        assert_eq!(grade_colour(0.0, 0.06), DIVERGING[1]);
        assert_eq!(grade_colour(0.5, 0.06), DIVERGING[2]);
        assert_eq!(grade_colour(f64::NAN, 0.06), DIVERGING[0]);
    }
}
