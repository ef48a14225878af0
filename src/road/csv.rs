//! CSV road loaders: the shared roads layout (docs/design/roads.md §2) and plain `x,y[,z]` /
//! `lat,lon[,z]`.

use super::param::MAX_ROAD_LENGTH_M;
use super::{Centreline, Node, RoadError};

/// Most data rows a road CSV may have (a 200 km road at 0.2 m spacing); more is not a road.
const MAX_ROWS: usize = 1_000_000;
/// Largest distance between consecutive rows, m: beyond it the curve between them is guessed,
/// not measured (survey and map extracts are metres to tens of metres apart).
const MAX_ROW_SPACING_M: f64 = 1_000.0;

/// A numeric CSV table with the source line of every row, so errors can say where.
pub(crate) struct Table<'a> {
    file: &'a str,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
    lines: Vec<usize>,
}

impl<'a> Table<'a> {
    /// Parse: first non-blank line is the header; every cell must be a finite number.
    pub(crate) fn parse(file: &'a str, text: &str) -> Result<Self, RoadError> {
        // Editors on Windows start UTF-8 files with a byte-order mark; it is not part of the header.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut numbered = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty());
        let Some((_, header_line)) = numbered.next() else {
            return Err(RoadError::TooFewPoints {
                file: file.to_string(),
                count: 0,
            });
        };
        let header: Vec<String> = header_line
            .split(',')
            .map(|h| h.trim().to_ascii_lowercase())
            .collect();
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for (line, l) in numbered {
            let cells: Vec<&str> = l.split(',').map(str::trim).collect();
            if cells.len() != header.len() {
                return Err(RoadError::Parse {
                    file: file.to_string(),
                    line,
                    column: header.last().cloned().unwrap_or_default(),
                    message: format!("expected {} cells, found {}", header.len(), cells.len()),
                });
            }
            let mut row = Vec::with_capacity(cells.len());
            for (cell, name) in cells.iter().zip(&header) {
                let v: f64 = cell.parse().map_err(|_| RoadError::Parse {
                    file: file.to_string(),
                    line,
                    column: name.clone(),
                    message: format!("`{cell}` is not a number"),
                })?;
                if !v.is_finite() {
                    return Err(RoadError::NonFinite {
                        file: file.to_string(),
                        line,
                        column: name.clone(),
                    });
                }
                row.push(v);
            }
            if rows.len() == MAX_ROWS {
                return Err(RoadError::Parse {
                    file: file.to_string(),
                    line,
                    column: header.first().cloned().unwrap_or_default(),
                    message: format!("more than {MAX_ROWS} rows; a road file has fewer"),
                });
            }
            rows.push(row);
            lines.push(line);
        }
        if rows.len() < 3 {
            return Err(RoadError::TooFewPoints {
                file: file.to_string(),
                count: rows.len(),
            });
        }
        Ok(Self {
            file,
            header,
            rows,
            lines,
        })
    }

    /// Index of the first column called any of `names`.
    fn find(&self, names: &[&str]) -> Option<usize> {
        self.header.iter().position(|h| names.contains(&h.as_str()))
    }

    fn column(&self, names: &[&str]) -> Result<Vec<f64>, RoadError> {
        let c = self.find(names).ok_or_else(|| {
            RoadError::Invalid(format!(
                "{}: missing column `{}` (header: {})",
                self.file,
                names.join("` or `"),
                self.header.join(",")
            ))
        })?;
        Ok(self.rows.iter().map(|r| r[c]).collect())
    }

    /// Reject repeated points, non-increasing stations and gaps (a step more than 10× the
    /// median spacing), naming the line.
    fn check_samples(&self, xy: &[[f64; 2]], s: Option<&[f64]>) -> Result<(), RoadError> {
        let file = self.file.to_string();
        if let Some(s) = s {
            for i in 1..s.len() {
                if s[i] <= s[i - 1] {
                    return Err(RoadError::NonIncreasingStation {
                        file,
                        line: self.lines[i],
                        s_m: s[i],
                        prev_s_m: s[i - 1],
                    });
                }
            }
        }
        let d: Vec<f64> = xy
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .collect();
        if let Some(i) = d.iter().position(|&d| d <= 1e-9) {
            return Err(RoadError::DuplicatePoint {
                file,
                line: self.lines[i + 1],
            });
        }
        let bad = |i: usize, message: String| RoadError::Parse {
            file: file.clone(),
            line: self.lines[i],
            column: "x,y".into(),
            message,
        };
        if let Some(i) = d.iter().position(|&d| d > MAX_ROW_SPACING_M) {
            return Err(bad(
                i + 1,
                format!(
                    "{:.3e} m from the previous point, more than {MAX_ROW_SPACING_M} m",
                    d[i]
                ),
            ));
        }
        let total_m = match s {
            Some(s) => (s[s.len() - 1] - s[0]).max(d.iter().sum()),
            None => d.iter().sum(),
        };
        if total_m > MAX_ROAD_LENGTH_M {
            return Err(bad(
                self.lines.len() - 1,
                format!("the road is {total_m:.3e} m long, more than {MAX_ROAD_LENGTH_M} m"),
            ));
        }
        let mut sorted = d.clone();
        sorted.sort_by(f64::total_cmp);
        let median_m = sorted[sorted.len() / 2];
        if let Some(i) = d.iter().position(|&d| d > 10.0 * median_m) {
            return Err(RoadError::Jump {
                file,
                line: self.lines[i + 1],
                distance_m: d[i],
                median_m,
            });
        }
        Ok(())
    }
}

/// Load either CSV layout: the shared one if the header has `heading_rad`, plain otherwise.
pub(crate) fn load(file: &str, text: &str) -> Result<Centreline, RoadError> {
    let table = Table::parse(file, text)?;
    if table.find(&["heading_rad"]).is_some() {
        load_shared(&table)
    } else {
        load_plain(&table)
    }
}

/// The shared layout. Positions are integrated from `heading_rad` (cubic Hermite in s) and start at
/// row 0; they then pass within mm of every row. Interpolating x, y themselves would not do: they
/// are rounded to 0.01 m, and a spline forced through them puts that rounding into the heading (±3
/// mrad) and curvature (±0.04 m⁻¹, R ≈ 26 m on a 250 m curve). Curvature is dψ/ds of the same
/// Hermite, so it agrees with the positions. The file's `curvature_1pm` column (a 40 m moving
/// average on I-84, docs/design/roads.md §2) is not used. z is a cubic Hermite with slope `grade`;
/// grade and superelevation are linear.
fn load_shared(t: &Table) -> Result<Centreline, RoadError> {
    let s = t.column(&["s_m"])?;
    let x = t.column(&["x_east_m", "x_m"])?;
    let y = t.column(&["y_north_m", "y_m"])?;
    let psi = t.column(&["heading_rad"])?;
    let grade = t.column(&["grade"])?;
    let z = t.column(&["z_m"])?;
    let e = t.column(&["superelevation"])?;
    let xy: Vec<[f64; 2]> = x.iter().zip(&y).map(|(&x, &y)| [x, y]).collect();
    t.check_samples(&xy, Some(&s))?;
    let kappa = (0..s.len())
        .map(|i| three_point_slope(&s, &psi, i))
        .collect();
    heading_resample(
        t,
        &Samples {
            s,
            x,
            y,
            psi,
            kappa,
            grade,
            z,
            e,
        },
        Layout::Shared,
    )
}

/// Which CSV layout a centreline came from, for the wording of errors.
#[derive(Clone, Copy)]
enum Layout {
    Shared,
    Plain,
}

/// Per-row centreline values, the shared layout's columns.
struct Samples {
    s: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    psi: Vec<f64>,
    /// dψ/ds at the rows: the slope of the heading cubic.
    kappa: Vec<f64>,
    grade: Vec<f64>,
    z: Vec<f64>,
    e: Vec<f64>,
}

/// Largest distance allowed between a row's x, y and the path integrated from the headings,
/// m. The shipped files agree to < 8 mm (x, y are rounded to 0.01 m); more means the
/// `heading_rad` column does not describe the x, y columns.
const MAX_ROW_DEVIATION_M: f64 = 0.05;

/// Dense nodes from rows (see [`load_shared`]): heading by cubic Hermite with slopes
/// `kappa`, positions integrated from it, z by cubic Hermite with slope `grade`, the rest
/// linear. Fails naming the first row the integrated path misses by more than
/// [`MAX_ROW_DEVIATION_M`].
fn heading_resample(t: &Table, r: &Samples, layout: Layout) -> Result<Centreline, RoadError> {
    let n = r.s.len();
    let seg = |si: f64| {
        let i = r.s.partition_point(|&v| v <= si).clamp(1, n - 1) - 1;
        let h = r.s[i + 1] - r.s[i];
        (i, h, ((si - r.s[i]) / h).clamp(0.0, 1.0))
    };
    let heading = |si: f64| {
        let (i, h, u) = seg(si);
        cubic_hermite(u, h, [r.psi[i], r.kappa[i], r.psi[i + 1], r.kappa[i + 1]])
    };
    let centreline = Centreline::from_heading(
        r.s[0],
        r.s[n - 1],
        [r.x[0], r.y[0]],
        |si| heading(si).0,
        |si| {
            let (i, h, u) = seg(si);
            let (psi, kappa) = heading(si);
            let lerp = |v: &[f64]| v[i] + (v[i + 1] - v[i]) * u;
            Node {
                s_m: si,
                x_m: 0.0,
                y_m: 0.0,
                z_m: cubic_hermite(u, h, [r.z[i], r.grade[i], r.z[i + 1], r.grade[i + 1]]).0,
                heading_rad: psi,
                curvature_1pm: kappa,
                grade: lerp(&r.grade),
                superelevation: lerp(&r.e),
            }
        },
    )?;
    for i in 0..n {
        let p = centreline.eval(r.s[i] - r.s[0]).position;
        let miss_m = (p.x - r.x[i]).hypot(p.y - r.y[i]);
        if miss_m > MAX_ROW_DEVIATION_M {
            let (column, message) = match layout {
                Layout::Shared => (
                    "heading_rad",
                    format!(
                        "the path integrated from the headings passes {miss_m:.3} m from this row's x, y (more than {MAX_ROW_DEVIATION_M} m): headings and positions disagree"
                    ),
                ),
                Layout::Plain => (
                    "x,y",
                    format!(
                        "the smoothed path passes {miss_m:.3} m from this point (more than {MAX_ROW_DEVIATION_M} m): the corner here is too sharp for the plain loader, which fits curves over ±{FIT_HALF_WINDOW_M} m; round the corner with more points or use the shared layout with a heading_rad column"
                    ),
                ),
            };
            return Err(RoadError::Parse {
                file: t.file.to_string(),
                line: t.lines[i],
                column: column.into(),
                message,
            });
        }
    }
    Ok(centreline)
}

/// Slope at row i of the parabola through rows i−1, i, i+1 (one-sided at the ends).
fn three_point_slope(s: &[f64], v: &[f64], i: usize) -> f64 {
    let last = s.len() - 1;
    if i == 0 || i == last {
        let (a, b) = if i == 0 { (0, 1) } else { (last - 1, last) };
        return (v[b] - v[a]) / (s[b] - s[a]);
    }
    let (h0, h1) = (s[i] - s[i - 1], s[i + 1] - s[i]);
    let (d0, d1) = ((v[i] - v[i - 1]) / h0, (v[i + 1] - v[i]) / h1);
    (d0 * h1 + d1 * h0) / (h0 + h1)
}

/// Cubic Hermite on a segment of length h at u ∈ [0, 1] from [p0, slope0, p1, slope1]
/// (slopes per metre): value and derivative per metre.
fn cubic_hermite(u: f64, h: f64, [p0, m0, p1, m1]: [f64; 4]) -> (f64, f64) {
    let (u2, u3) = (u * u, u * u * u);
    let value = (2.0 * u3 - 3.0 * u2 + 1.0) * p0
        + (u3 - 2.0 * u2 + u) * h * m0
        + (-2.0 * u3 + 3.0 * u2) * p1
        + (u3 - u2) * h * m1;
    let d = (6.0 * u2 - 6.0 * u) * p0 / h
        + (3.0 * u2 - 4.0 * u + 1.0) * m0
        + (-6.0 * u2 + 6.0 * u) * p1 / h
        + (3.0 * u2 - 2.0 * u) * m1;
    (value, d)
}

/// Mean Earth radius used by the shared files' equirectangular projection, m
/// (docs/design/roads.md §2).
const EARTH_RADIUS_M: f64 = 6_371_008.8;
/// AASHTO-style superelevation of docs/design/roads.md §3.2: e_max 8 %, R_min 293 m (55 mph
/// design).
const E_MAX: f64 = 0.08;
const DESIGN_R_MIN_M: f64 = 293.0;
/// Normal cross slope on tangents, draining right (docs/design/roads.md §2).
const NORMAL_CROWN: f64 = -0.02;

/// e = sign(κ)·clamp(e_max·R_min·|κ|, 0.02, e_max) where |κ| > 1/3000 m⁻¹, else −0.02.
fn aashto_superelevation(kappa: f64) -> f64 {
    if kappa.abs() > 1.0 / 3000.0 {
        kappa.signum() * (E_MAX * DESIGN_R_MIN_M * kappa.abs()).clamp(-NORMAL_CROWN, E_MAX)
    } else {
        NORMAL_CROWN
    }
}

/// Plain `x,y[,z]` or `lat,lon[,z]`: lat/lon projected equirectangular about the first point
/// (docs/design/roads.md §3.1); heading, curvature and grade from local least-squares cubic fits of
/// x(s), y(s), z(s) over a window (see [`local_fit`]); superelevation by the
/// docs/design/roads.md §3.2 rule.
fn load_plain(t: &Table) -> Result<Centreline, RoadError> {
    let (x, y) = if t.find(&["lat", "lat_deg", "latitude"]).is_some() {
        let lat = t.column(&["lat", "lat_deg", "latitude"])?;
        let lon = t.column(&["lon", "lon_deg", "longitude", "lng"])?;
        for (i, (&la, &lo)) in lat.iter().zip(&lon).enumerate() {
            if la.abs() > 90.0 || lo.abs() > 180.0 {
                return Err(RoadError::Parse {
                    file: t.file.to_string(),
                    line: t.lines[i],
                    column: "lat/lon".into(),
                    message: format!("({la}, {lo}) is not a WGS84 latitude/longitude in degrees"),
                });
            }
        }
        let k = EARTH_RADIUS_M * std::f64::consts::PI / 180.0;
        let c = lat[0].to_radians().cos();
        let x = lon.iter().map(|lo| k * c * (lo - lon[0])).collect();
        let y = lat.iter().map(|la| k * (la - lat[0])).collect();
        (x, y)
    } else {
        (
            t.column(&["x", "x_m", "x_east_m"])?,
            t.column(&["y", "y_m", "y_north_m"])?,
        )
    };
    let z_raw = match t.find(&["z", "z_m", "elevation_m"]) {
        Some(_) => Some(t.column(&["z", "z_m", "elevation_m"])?),
        None => None,
    };
    let xy: Vec<[f64; 2]> = x.iter().zip(&y).map(|(&x, &y)| [x, y]).collect();
    t.check_samples(&xy, None)?;
    // Chord-length stations, then fit; the fitted positions become the rows.
    let mut chord = vec![0.0];
    for w in xy.windows(2) {
        chord.push(chord[chord.len() - 1] + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
    }
    let n = xy.len();
    let mut r = Samples {
        s: Vec::with_capacity(n),
        x: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        psi: Vec::with_capacity(n),
        kappa: Vec::with_capacity(n),
        grade: Vec::with_capacity(n),
        z: Vec::with_capacity(n),
        e: Vec::with_capacity(n),
    };
    for i in 0..n {
        let fx = local_fit(&chord, &x, i);
        let fy = local_fit(&chord, &y, i);
        let speed2 = fx[1] * fx[1] + fy[1] * fy[1];
        let raw = fy[1].atan2(fx[1]);
        let psi = r
            .psi
            .last()
            .map_or(raw, |&p: &f64| p + super::wrap_angle(raw - p));
        let kappa = (fx[1] * fy[2] - fy[1] * fx[2]) / (speed2 * speed2.sqrt());
        let (z, grade) = match &z_raw {
            Some(z) => {
                let fz = local_fit(&chord, z, i);
                (fz[0], fz[1] / speed2.sqrt())
            }
            None => (0.0, 0.0),
        };
        r.x.push(fx[0]);
        r.y.push(fy[0]);
        r.psi.push(psi);
        r.z.push(z);
        r.grade.push(grade);
        r.kappa.push(kappa);
        r.e.push(aashto_superelevation(kappa));
    }
    // Stations: arc length of the fitted rows (chord of the smoothed points).
    r.s.push(0.0);
    for i in 1..n {
        let d = (r.x[i] - r.x[i - 1]).hypot(r.y[i] - r.y[i - 1]);
        if d <= 1e-9 {
            return Err(RoadError::DuplicatePoint {
                file: t.file.to_string(),
                line: t.lines[i],
            });
        }
        r.s.push(r.s[i - 1] + d);
    }
    heading_resample(t, &r, Layout::Plain)
}

/// Half width of the smoothing window of the plain loader, m: long enough to average out
/// survey/GPS noise of a few centimetres, short against highway curves (R ≥ 100 m).
const FIT_HALF_WINDOW_M: f64 = 15.0;

/// At most this many samples each side enter a fit, so a very dense file costs linear time.
const MAX_FIT_NEIGHBOURS: usize = 200;

/// Value, first and second derivative at `s[i]` of a least-squares cubic through the
/// samples within ±[`FIT_HALF_WINDOW_M`] (widened to at least 3 neighbours each side where
/// the data allow, so sparse points still fit; at most [`MAX_FIT_NEIGHBOURS`]).
///
/// Near a road end the window is one-sided, and a cubic's second derivative at the edge of
/// its window amplifies the survey rounding (a 500 m arc read 313 m at s = 0). There the
/// second derivative comes from a quadratic over a full window's length on the open side: its
/// constant second derivative is the mean curvature there, insensitive to the noise.
fn local_fit(s: &[f64], v: &[f64], i: usize) -> [f64; 3] {
    let n = s.len();
    let (mut lo, mut hi) = (i, i);
    while lo > 0
        && i - lo < MAX_FIT_NEIGHBOURS
        && (s[i] - s[lo - 1] <= FIT_HALF_WINDOW_M || i - lo < 3)
    {
        lo -= 1;
    }
    while hi + 1 < n
        && hi - i < MAX_FIT_NEIGHBOURS
        && (s[hi + 1] - s[i] <= FIT_HALF_WINDOW_M || hi - i < 3)
    {
        hi += 1;
    }
    let fit = poly_fit(s, v, i, lo, hi, 3);
    let one_sided = (lo == 0 && s[i] - s[0] < FIT_HALF_WINDOW_M)
        || (hi == n - 1 && s[n - 1] - s[i] < FIT_HALF_WINDOW_M);
    if !one_sided {
        return fit;
    }
    let full = 2.0 * FIT_HALF_WINDOW_M;
    let (mut lo2, mut hi2) = (lo, hi);
    while hi2 + 1 < n && hi2 - lo2 < 2 * MAX_FIT_NEIGHBOURS && s[hi2 + 1] - s[lo2] <= full {
        hi2 += 1;
    }
    while lo2 > 0 && hi2 - lo2 < 2 * MAX_FIT_NEIGHBOURS && s[hi2] - s[lo2 - 1] <= full {
        lo2 -= 1;
    }
    [fit[0], fit[1], poly_fit(s, v, i, lo2, hi2, 2)[2]]
}

/// Least-squares polynomial of at most `max_degree` through samples `lo..=hi`: value, first
/// and second derivative at `s[i]`.
fn poly_fit(s: &[f64], v: &[f64], i: usize, lo: usize, hi: usize, max_degree: usize) -> [f64; 3] {
    let scale = (s[hi] - s[lo]).max(1e-9);
    let degree = (hi - lo).min(max_degree);
    let mut ata = nalgebra::DMatrix::<f64>::zeros(degree + 1, degree + 1);
    let mut atb = nalgebra::DVector::<f64>::zeros(degree + 1);
    for k in lo..=hi {
        let u = (s[k] - s[i]) / scale;
        let powers: Vec<f64> = (0..=degree).map(|p| u.powi(p as i32)).collect();
        for a in 0..=degree {
            atb[a] += powers[a] * v[k];
            for b in 0..=degree {
                ata[(a, b)] += powers[a] * powers[b];
            }
        }
    }
    let c = ata
        .lu()
        .solve(&atb)
        .unwrap_or_else(|| nalgebra::DVector::zeros(degree + 1));
    let coef = |p: usize| if p <= degree { c[p] } else { 0.0 };
    [coef(0), coef(1) / scale, 2.0 * coef(2) / (scale * scale)]
}
