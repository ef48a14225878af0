//! `lut plot`: steer angle against steady-state curvature per tracking point, one line per speed,
//! like the seed paper's Figure 5.

use std::path::Path;

use plotters::prelude::*;

use super::LutError;
use super::table::LutTable;

/// Points drawn (the intermediate centreline points would crowd the figure); the paper's panels
/// are steer axle, hitch and trailer CG.
const PANELS: [(&str, &str); 5] = [
    ("steer_axle", "(a) steer axle"),
    ("drive_axle", "(b) drive axle"),
    ("hitch", "(c) hitch"),
    ("trailer_cg", "(d) trailer CG"),
    ("trailer_axle", "(e) trailer axle"),
];

/// Curvature axis limit: the controller's κ range (docs/design/controller.md §7.3 item 4).
const MAX_CURVATURE_1PM: f64 = 0.03;

/// Render `table` to a PNG (written to a temp file beside `out`, then renamed).
pub fn plot_table(table: &LutTable, out: &Path) -> Result<(), LutError> {
    let panels: Vec<(usize, &str)> = PANELS
        .iter()
        .filter_map(|(name, title)| table.point_index(name).map(|i| (i, *title)))
        .collect();
    if panels.is_empty() {
        return Err(LutError::Plot {
            path: out.to_path_buf(),
            message: "the table has none of the plotted points".into(),
        });
    }
    let dir = out.parent().filter(|d| !d.as_os_str().is_empty());
    let tmp = dir
        .unwrap_or(Path::new("."))
        .join(format!(".lut-plot.tmp-{}.png", std::process::id()));
    let result = draw(table, &panels, &tmp).and_then(|()| {
        std::fs::rename(&tmp, out).map_err(|source| LutError::Io {
            path: out.to_path_buf(),
            source,
        })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn draw(table: &LutTable, panels: &[(usize, &str)], path: &Path) -> Result<(), LutError> {
    let err = |e: &dyn std::fmt::Display| LutError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    crate::report::plots::ensure_font().map_err(|e| err(&e))?;
    let cols = if panels.len() > 3 { 3 } else { panels.len() };
    let rows = panels.len().div_ceil(cols);
    let root =
        BitMapBackend::new(path, (560 * cols as u32, 460 * rows as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(
            &format!(
                "Steer angle vs steady-state curvature: {} (filled: trusted, x: flagged)",
                table.vehicle_file
            ),
            ("sans-serif", 22),
        )
        .map_err(|e| err(&e))?;
    let n_rows = table.rows.len().max(2) as f64;
    for (area, &(index, title)) in root.split_evenly((rows, cols)).iter().zip(panels) {
        let all = || {
            table.rows.iter().flat_map(|r| {
                r.cells.iter().filter_map(|c| {
                    c.points
                        .get(index)?
                        .curvature_1pm
                        .map(|k| (k.abs(), c.steer_rad))
                })
            })
        };
        let k_max = all()
            .map(|p| p.0)
            .fold(0.0, f64::max)
            .clamp(1e-4, MAX_CURVATURE_1PM)
            * 1.05;
        let d_max = all()
            .filter(|p| p.0 <= k_max)
            .map(|p| p.1.to_degrees())
            .fold(0.0, f64::max)
            .max(0.1)
            * 1.05;
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..k_max, 0.0..d_max)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("curvature (1/m)")
            .y_desc("road-wheel steer (deg)")
            .x_label_formatter(&|k| format!("{k:.3}"))
            .draw()
            .map_err(|e| err(&e))?;
        for (ri, row) in table.rows.iter().enumerate() {
            let colour = HSLColor(0.75 * ri as f64 / (n_rows - 1.0), 0.85, 0.42).to_rgba();
            let mut trusted = vec![(0.0, 0.0)];
            let mut flagged = Vec::new();
            for cell in &row.cells {
                match (
                    cell.trusted_curvature(index),
                    cell.points.get(index).and_then(|p| p.curvature_1pm),
                ) {
                    (Some(k), _) => trusted.push((k.abs(), cell.steer_rad.to_degrees())),
                    (None, Some(k)) => flagged.push((k.abs(), cell.steer_rad.to_degrees())),
                    (None, None) => {}
                }
            }
            chart
                .draw_series(LineSeries::new(trusted.clone(), colour.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label(format!("{:.0} km/h", row.speed_mps * 3.6))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(
                    trusted
                        .iter()
                        .skip(1)
                        .map(|&p| Circle::new(p, 3, colour.filled())),
                )
                .map_err(|e| err(&e))?;
            chart
                .draw_series(
                    flagged
                        .iter()
                        .map(|&p| Cross::new(p, 5, RED.stroke_width(2))),
                )
                .map_err(|e| err(&e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
