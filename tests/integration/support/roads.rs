//! Analytic test roads built with `Centreline::resample`.

use std::f64::consts::PI;

use truckbench::road::{Centreline, Node, Provenance, Road};

fn road(name: &str, centreline: Centreline) -> Road {
    Road {
        name: name.into(),
        centreline,
        lane_width_m: Road::DEFAULT_LANE_WIDTH_M,
        lane_count: 1,
        corridor: None,
        provenance: Provenance {
            file: "tests/integration/support/roads.rs".into(),
            record: None,
        },
    }
}

fn node(s: f64, x: f64, y: f64, heading: f64, kappa: f64) -> Node {
    Node {
        s_m: s,
        x_m: x,
        y_m: y,
        z_m: 0.0,
        heading_rad: heading,
        curvature_1pm: kappa,
        grade: 0.0,
        superelevation: 0.0,
    }
}

/// Straight along +x from the origin.
pub fn straight(length_m: f64) -> Road {
    road(
        "straight",
        Centreline::resample(0.0, length_m, |s| node(s, s, 0.0, 0.0, 0.0)).unwrap(),
    )
}

/// Left-turning circle of `radius_m` starting at the origin heading +x, `turns` laps.
pub fn circle(radius_m: f64, turns: f64) -> Road {
    let len = 2.0 * PI * radius_m * turns;
    road(
        "circle",
        Centreline::resample(0.0, len, |s| {
            let th = s / radius_m;
            node(
                s,
                radius_m * th.sin(),
                radius_m * (1.0 - th.cos()),
                th,
                1.0 / radius_m,
            )
        })
        .unwrap(),
    )
}

/// A straight, then an arc of constant curvature, then a straight (tangent-arc-tangent).
pub fn straight_arc_straight(
    lead_m: f64,
    radius_m: f64,
    arc_m: f64,
    tail_m: f64,
    left: bool,
) -> Road {
    let k = if left {
        1.0 / radius_m
    } else {
        -1.0 / radius_m
    };
    let th_end = k * arc_m;
    let arc_end = (
        radius_m * (k * arc_m).abs().sin(),
        k.signum() * radius_m * (1.0 - (k * arc_m).cos()),
    );
    road(
        "tangent_arc_tangent",
        Centreline::resample(0.0, lead_m + arc_m + tail_m, |s| {
            if s <= lead_m {
                node(s, s, 0.0, 0.0, 0.0)
            } else if s <= lead_m + arc_m {
                let th = k * (s - lead_m);
                node(
                    s,
                    lead_m + th.abs().sin() * radius_m,
                    k.signum() * radius_m * (1.0 - th.cos()),
                    th,
                    k,
                )
            } else {
                let d = s - lead_m - arc_m;
                node(
                    s,
                    lead_m + arc_end.0 + d * th_end.cos(),
                    arc_end.1 + d * th_end.sin(),
                    th_end,
                    0.0,
                )
            }
        })
        .unwrap(),
    )
}

/// Lemniscate of Bernoulli (x² + y²)² = a²(x² − y²): a figure-eight crossing itself at the
/// origin, |κ| = 3r/a², max 3/a at the lobes. `laps` passes of the full eight.
pub fn lemniscate(a_m: f64, laps: usize) -> Road {
    let pos = |t: f64| {
        let d = 1.0 + t.sin().powi(2);
        (a_m * t.cos() / d, a_m * t.sin() * t.cos() / d)
    };
    // Start at the crossing (t = π/2) heading down-right; arc length by dense trapezoid in t.
    let n = 200_000 * laps;
    let t0 = PI / 2.0;
    let dt = 2.0 * PI * laps as f64 / n as f64;
    let mut s_tab = Vec::with_capacity(n + 1);
    s_tab.push(0.0);
    let speed = |t: f64| {
        let h = 1e-6;
        let (a, b) = (pos(t - h), pos(t + h));
        ((b.0 - a.0).hypot(b.1 - a.1)) / (2.0 * h)
    };
    for i in 0..n {
        let (ta, tb) = (t0 + dt * i as f64, t0 + dt * (i + 1) as f64);
        let tm = 0.5 * (ta + tb);
        let ds = dt * (speed(ta) + 4.0 * speed(tm) + speed(tb)) / 6.0;
        s_tab.push(s_tab[i] + ds);
    }
    let total = s_tab[n];
    let mut heading_prev: Option<f64> = None;
    let cl = Centreline::resample(0.0, total, move |s| {
        let i = s_tab.partition_point(|&v| v <= s).clamp(1, n) - 1;
        // Table spacing is ≈ 8 mm of arc per lap-200k: linear interpolation of t is exact enough.
        let t = t0 + dt * (i as f64 + (s - s_tab[i]) / (s_tab[i + 1] - s_tab[i]));
        let (x, y) = pos(t);
        let h = 1e-5;
        let (a, b) = (pos(t - h), pos(t + h));
        let (dx, dy) = ((b.0 - a.0) / (2.0 * h), (b.1 - a.1) / (2.0 * h));
        let (ddx, ddy) = (
            (b.0 - 2.0 * x + a.0) / (h * h),
            (b.1 - 2.0 * y + a.1) / (h * h),
        );
        let kappa = (dx * ddy - dy * ddx) / (dx * dx + dy * dy).powf(1.5);
        let raw = dy.atan2(dx);
        let heading = match heading_prev {
            None => raw,
            Some(p) => p + truckbench::road::wrap_angle(raw - p),
        };
        heading_prev = Some(heading);
        node(s, x, y, heading, kappa)
    })
    .unwrap();
    road("figure_eight", cl)
}

/// A winding road: κ(s) = 0.004·sin(2πs/400) + 0.002·sin(2πs/150) (R down to ≈ 170 m),
/// heading and position integrated with a fine midpoint rule.
pub fn curvy(length_m: f64) -> Road {
    let kappa =
        |s: f64| 0.004 * (2.0 * PI * s / 400.0).sin() + 0.002 * (2.0 * PI * s / 150.0).sin();
    let heading = |s: f64| {
        -0.004 * 400.0 / (2.0 * PI) * ((2.0 * PI * s / 400.0).cos() - 1.0)
            - 0.002 * 150.0 / (2.0 * PI) * ((2.0 * PI * s / 150.0).cos() - 1.0)
    };
    let h = 0.01;
    let n = (length_m / h).ceil() as usize;
    let mut xy = Vec::with_capacity(n + 1);
    xy.push((0.0, 0.0));
    for i in 0..n {
        let th = heading((i as f64 + 0.5) * h);
        let (x, y) = xy[i];
        xy.push((x + h * th.cos(), y + h * th.sin()));
    }
    road(
        "curvy",
        Centreline::resample(0.0, length_m, |s| {
            let i = ((s / h) as usize).min(n - 1);
            let f = s / h - i as f64;
            let (a, b) = (xy[i], xy[i + 1]);
            node(
                s,
                a.0 + (b.0 - a.0) * f,
                a.1 + (b.1 - a.1) * f,
                heading(s),
                kappa(s),
            )
        })
        .unwrap(),
    )
}
