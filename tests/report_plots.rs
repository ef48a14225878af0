//! The report's PNG plots: each function writes a decodable PNG of the documented size from a
//! synthetic run, prints the footer, and names the file when it cannot write.

use std::path::{Path, PathBuf};

mod common {
    pub mod plot_fixture;
}

use common::plot_fixture::{arc_road, synthetic_trace, winding_road};
use truckbench::report::ReportError;
use truckbench::report::plots::{
    BarGroup, StudyPoint, StudySeries, plot_bars, plot_published_vs_simulated, plot_run,
    plot_tracking_point_study,
};
use truckbench::sim::Trace;

const ODBL: &str = "I-84 road data © OpenStreetMap contributors, available under the Open Database Licence (ODbL) \
                    — https://www.openstreetmap.org/copyright";

fn out_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("report_plots")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Decoded RGB8 image.
struct Png {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Png {
    fn read(path: &Path) -> Png {
        let bytes = std::fs::read(path).unwrap();
        assert!(
            bytes.len() > 10_000,
            "{}: only {} bytes",
            path.display(),
            bytes.len()
        );
        assert_eq!(
            &bytes[..8],
            b"\x89PNG\r\n\x1a\n",
            "{}: not a PNG signature",
            path.display()
        );
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
        buf.truncate(info.buffer_size());
        Png {
            width: info.width,
            height: info.height,
            rgb: buf,
        }
    }

    /// Pixels darker than mid-grey in rows `y0..y1`.
    fn dark_pixels_in_rows(&self, y0: u32, y1: u32) -> usize {
        let row = 3 * self.width as usize;
        self.rgb[y0 as usize * row..y1 as usize * row]
            .chunks(3)
            .filter(|p| (p[0] as u32 + p[1] as u32 + p[2] as u32) < 3 * 128)
            .count()
    }

    /// Pixels that are neither white nor grey: drawn series (blue, orange, …).
    fn coloured_pixels(&self) -> usize {
        self.rgb
            .chunks(3)
            .filter(|p| {
                let (mx, mn) = (p.iter().max().unwrap(), p.iter().min().unwrap());
                mx - mn > 60
            })
            .count()
    }
}

fn assert_plot(path: &Path, width: u32, height: u32) -> Png {
    let png = Png::read(path);
    assert_eq!(
        (png.width, png.height),
        (width, height),
        "{}",
        path.display()
    );
    assert!(
        png.coloured_pixels() > 2_000,
        "{}: hardly anything coloured was drawn",
        path.display()
    );
    assert!(
        png.dark_pixels_in_rows(0, 40) > 200,
        "{}: no title text",
        path.display()
    );
    png
}

#[test]
fn plot_run_writes_path_and_time_pngs_with_footer() {
    let road = arc_road();
    let trace = synthetic_trace(&road, 25.0, true);
    let dir = out_dir("run");
    let files = plot_run(&trace, &road, &dir, "arc_b", ODBL).unwrap();
    assert_eq!(
        files,
        vec![dir.join("arc_b_path.png"), dir.join("arc_b_time.png")]
    );
    let path_png = assert_plot(&files[0], 1400, 900);
    let time_png = assert_plot(&files[1], 1400, 1200);
    for png in [&path_png, &time_png] {
        let h = png.height;
        assert!(
            png.dark_pixels_in_rows(h - 22, h) > 300,
            "footer text missing at the bottom"
        );
    }
}

#[test]
fn plot_run_handles_a_long_winding_run_with_many_station_markers() {
    // 46,000 samples over 9.2 km: 46 station markers, labels thinned to every 1 km.
    let road = winding_road(9200.0);
    let trace = synthetic_trace(&road, 20.0, true);
    assert_eq!(trace.samples.len(), 46_000);
    let files = plot_run(&trace, &road, &out_dir("winding"), "winding_b", ODBL).unwrap();
    assert_plot(&files[0], 1400, 900);
    assert_plot(&files[1], 1400, 1200);
}

#[test]
fn footer_changes_only_the_bottom_strip_it_is_printed_in() {
    let road = arc_road();
    let trace = synthetic_trace(&road, 25.0, false);
    let with = plot_run(&trace, &road, &out_dir("footer_with"), "a", ODBL).unwrap();
    let without = plot_run(&trace, &road, &out_dir("footer_without"), "a", "").unwrap();
    let (a, b) = (Png::read(&with[0]), Png::read(&without[0]));
    let h = a.height;
    assert!(a.dark_pixels_in_rows(h - 22, h) > 300);
    assert!(b.dark_pixels_in_rows(h - 22, h) < a.dark_pixels_in_rows(h - 22, h) / 4);

    // A footer wider than the image wraps onto more lines instead of being cut off.
    let long = format!("{ODBL} {ODBL}");
    let path = out_dir("footer_long").join("bars.png");
    let groups = [BarGroup {
        label: "g".into(),
        bars: vec![("a".into(), 1.0)],
    }];
    plot_bars(&groups, "t", "y", &path, &long).unwrap();
    let c = Png::read(&path);
    assert!(
        c.dark_pixels_in_rows(h - 42, h - 22) > 300,
        "second footer line missing"
    );
    assert!(c.dark_pixels_in_rows(h - 22, h) > 300);
}

#[test]
fn plot_run_skips_non_finite_tail_of_a_diverged_run() {
    let road = arc_road();
    let mut trace = synthetic_trace(&road, 25.0, true);
    let n = trace.samples.len();
    for s in &mut trace.samples[n - 50..] {
        s.cte_trailer_axle_m = Some(f64::NAN);
        s.tracking_point = [f64::INFINITY, f64::NAN, 0.0];
        s.lat_accel_tractor_mps2 = f64::NAN;
    }
    let files = plot_run(&trace, &road, &out_dir("diverged"), "d", "").unwrap();
    assert_plot(&files[0], 1400, 900);
    assert_plot(&files[1], 1400, 1200);
}

#[test]
fn plot_run_refuses_an_empty_trace_naming_the_file() {
    let road = arc_road();
    let trace = Trace {
        scenario: "empty".into(),
        sample_dt_s: 0.01,
        samples: Vec::new(),
        events: Vec::new(),
    };
    let err = plot_run(&trace, &road, &out_dir("empty"), "e", "").unwrap_err();
    assert!(matches!(err, ReportError::NothingToPlot { .. }), "{err}");
    assert!(err.to_string().contains("e_path.png"), "{err}");
}

#[test]
fn tracking_point_study_writes_png() {
    let series: Vec<StudySeries> = [("DLC 88 km/h", 1.0), ("figure-eight 40 km/h", 1.6)]
        .iter()
        .map(|&(label, k)| StudySeries {
            label: label.into(),
            points: (0..8)
                .rev() // unsorted input must still draw as a curve
                .map(|i| {
                    let x = 0.5 * i as f64;
                    StudyPoint {
                        behind_steer_axle_m: x,
                        rms_cte_m: k * (0.05 + 0.01 * x * x),
                        max_cte_m: k * (0.2 + 0.03 * x * x),
                    }
                })
                .collect(),
        })
        .collect();
    let path = out_dir("study").join("study.png");
    plot_tracking_point_study(&series, &path, "synthetic study data").unwrap();
    assert_plot(&path, 1400, 900);
}

#[test]
fn bars_write_png() {
    let groups: Vec<BarGroup> = [
        "I-84 Cabbage Hill / A / SA",
        "I-84 Cabbage Hill / B / TT",
        "I-5 (synthetic stand-in) / B / SA",
    ]
    .iter()
    .enumerate()
    .map(|(i, g)| BarGroup {
        label: g.to_string(),
        bars: vec![
            ("clothoid".into(), 0.05 * (i + 1) as f64),
            ("pure pursuit".into(), 0.09 * (i + 1) as f64),
            ("Stanley".into(), if i == 1 { f64::NAN } else { 0.07 }),
        ],
    })
    .collect();
    let path = out_dir("bars").join("bars.png");
    plot_bars(
        &groups,
        "RMS CTE per controller",
        "RMS CTE (m)",
        &path,
        ODBL,
    )
    .unwrap();
    assert_plot(&path, 1400, 900);
}

#[test]
fn published_vs_simulated_writes_png() {
    let rows: Vec<(String, f64, Option<f64>)> = [0.0620, 0.083, 0.2967, 0.0631, 0.080]
        .iter()
        .enumerate()
        .map(|(i, &p)| (format!("R-{:02}", i + 1), p, (i != 2).then_some(p * 1.3)))
        .collect();
    let path = out_dir("published").join("published.png");
    plot_published_vs_simulated(&rows, &path, "I-5 (synthetic stand-in)").unwrap();
    assert_plot(&path, 1400, 900);
}

#[test]
fn bars_without_finite_values_are_refused_naming_the_file() {
    let path = out_dir("no_bars").join("none.png");
    let err = plot_bars(&[], "t", "y", &path, "").unwrap_err();
    assert!(err.to_string().contains("none.png"), "{err}");
    assert!(!path.exists());
}

#[test]
fn unwritable_paths_give_errors_naming_the_path() {
    // A regular file used as a directory fails even for root.
    let dir = out_dir("unwritable");
    let file = dir.join("not_a_dir");
    std::fs::write(&file, b"x").unwrap();
    let target = file.join("plot.png");
    let groups = [BarGroup {
        label: "g".into(),
        bars: vec![("a".into(), 1.0)],
    }];

    let err = plot_bars(&groups, "t", "y", &target, "").unwrap_err();
    assert!(matches!(err, ReportError::Plot { .. }), "{err}");
    assert!(
        err.to_string().contains(&target.display().to_string()),
        "{err}"
    );

    let err = plot_published_vs_simulated(&[("R-01".into(), 0.062, Some(0.07))], &target, "")
        .unwrap_err();
    assert!(
        err.to_string().contains(&target.display().to_string()),
        "{err}"
    );

    let series = [StudySeries {
        label: "DLC".into(),
        points: vec![StudyPoint {
            behind_steer_axle_m: 0.0,
            rms_cte_m: 0.1,
            max_cte_m: 0.3,
        }],
    }];
    let err = plot_tracking_point_study(&series, &target, "").unwrap_err();
    assert!(
        err.to_string().contains(&target.display().to_string()),
        "{err}"
    );

    let jpg = dir.join("plot.jpg");
    let err = plot_bars(&groups, "t", "y", &jpg, "").unwrap_err();
    assert!(
        err.to_string().contains("plot.jpg") && err.to_string().contains(".png"),
        "{err}"
    );
    assert!(!jpg.exists());

    let road = arc_road();
    let trace = synthetic_trace(&road, 25.0, false);
    let err = plot_run(&trace, &road, &file, "x", "").unwrap_err();
    assert!(matches!(err, ReportError::CreateDir { .. }), "{err}");
    assert!(
        err.to_string().contains(&file.display().to_string()),
        "{err}"
    );
}
