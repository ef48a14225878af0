//! Refusals say the real problem and name the file: BOM headers, sharp corners in plain x,y
//! files, controller JSON, `--export-csv` onto its input, write failures name the target; and
//! the plain loader's curvature holds at the road ends.

use crate::cli;

use cli::{run_args, scratch, truckbench, write};
use truckbench::road::Road;

/// x,y points along an arc of radius `r_m`, every `step_m`, over `length_m`.
fn arc_csv(r_m: f64, step_m: f64, length_m: f64, bom: bool) -> String {
    let mut s = String::from(if bom { "\u{feff}x,y\n" } else { "x,y\n" });
    let n = (length_m / step_m) as usize;
    for i in 0..=n {
        let a = i as f64 * step_m / r_m;
        s += &format!("{:.3},{:.3}\n", r_m * a.sin(), r_m * (1.0 - a.cos()));
    }
    s
}

#[test]
fn a_utf8_bom_before_the_header_is_ignored() {
    let dir = scratch("bom");
    let path = write(&dir, "bom.csv", &arc_csv(500.0, 5.0, 400.0, true));
    let road = Road::from_file(std::path::Path::new(&path)).expect("BOM file loads");
    assert!((road.length_m() - 400.0).abs() < 1.0, "{}", road.length_m());
}

#[test]
fn plain_csv_curvature_holds_at_the_road_ends() {
    let dir = scratch("end_curvature");
    let path = write(&dir, "arc.csv", &arc_csv(500.0, 5.0, 400.0, false));
    let road = Road::from_file(std::path::Path::new(&path)).unwrap();
    for s in [0.0, 2.0, 200.0, road.length_m() - 2.0, road.length_m()] {
        let r = 1.0 / road.eval(s).curvature_1pm;
        assert!((r - 500.0).abs() < 25.0, "radius {r:.1} m at s = {s:.1} m");
    }
}

#[test]
fn a_sharp_corner_in_a_plain_file_is_named_as_a_corner() {
    let dir = scratch("corner");
    let mut text = String::from("x,y\n");
    for i in 0..=20 {
        text += &format!("{},0\n", i * 5);
    }
    for i in 1..=20 {
        text += &format!("100,{}\n", i * 5);
    }
    let path = write(&dir, "corner.csv", &text);
    let err = Road::from_file(std::path::Path::new(&path))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("corner") && err.contains("corner.csv"),
        "{err}"
    );
    assert!(
        !err.contains("`heading_rad`"),
        "no heading_rad column in this file: {err}"
    );
}

#[test]
fn a_controller_json_error_names_the_file_and_the_field() {
    let dir = scratch("controller_json");
    let ctl = write(
        &dir,
        "ctl.json",
        "{ \"type\": \"clothoid\",\n  \"nonsense\": 1 }\n",
    );
    let out = dir.join("out").display().to_string();
    let mut args = run_args("straight", "80", &out);
    args[6] = &ctl;
    truckbench(&args).assert_refused(
        "controller JSON",
        &[
            "ctl.json: invalid controller JSON",
            "unknown field `nonsense`",
        ],
    );
}

#[test]
fn export_csv_onto_the_inspected_file_is_refused() {
    let dir = scratch("export_onto_input");
    let path = write(&dir, "arc.csv", &arc_csv(500.0, 5.0, 400.0, false));
    let before = std::fs::read(&path).unwrap();
    truckbench(&["road", "inspect", &path, "--export-csv", &path]).assert_refused(
        "--export-csv onto input",
        &["is the road file being inspected"],
    );
    assert_eq!(std::fs::read(&path).unwrap(), before, "input untouched");
}

#[test]
fn a_failed_atomic_write_names_the_target_not_the_temporary_file() {
    let dir = scratch("write_target");
    let target = dir.join("missing_dir").join("results.json");
    let (path, _) = truckbench::fsutil::write_atomically(&target, b"{}").unwrap_err();
    assert_eq!(path, target);
}
