//! Bad input, as a hostile or careless user gives it, through the real binary: every case must
//! end (timeout), with the documented exit code (1 = refused, 2 = a command-line usage error or
//! an incomplete merge), a message naming the file, field or line, and no panic.
//!
//! The cases fail before any physics runs, so the whole file takes seconds. Signals, killed
//! shards and concurrent runs are in `regression_shard_merge.rs`.

use crate::cli;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;

use cli::{scratch, truckbench_in};

/// One hostile case: arguments (`{dir}` = the scratch directory), expected exit code, and what
/// stderr must name.
struct Case {
    name: String,
    args: Vec<String>,
    code: i32,
    needles: Vec<String>,
}

struct Cases {
    dir: PathBuf,
    list: Vec<Case>,
}

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

impl Cases {
    fn file(&self, name: &str, text: &str) -> String {
        let p = self.dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    }
    fn add(&mut self, name: &str, args: &[impl AsRef<str>], code: i32, needles: &[&str]) {
        self.list.push(Case {
            name: name.into(),
            args: args
                .iter()
                .map(|a| {
                    // Each case its own output directory: parallel cases on one would (rightly)
                    // be refused by the lock.
                    a.as_ref()
                        .replace("{out}", &format!("{{dir}}/out/{name}"))
                        .replace("{dir}", &self.dir.display().to_string())
                })
                .collect(),
            code,
            needles: needles.iter().map(|n| n.to_string()).collect(),
        });
    }
    /// `road inspect FILE` on a road file with this text: refused, naming the file and `needles`.
    fn road(&mut self, name: &str, file: &str, text: &str, needles: &[&str]) {
        let path = self.file(file, text);
        let mut all = vec![file];
        all.extend_from_slice(needles);
        self.add(name, &["road", "inspect", &path], 1, &all);
    }
    /// `run` with this vehicle file: refused, naming the file.
    fn vehicle(&mut self, name: &str, text: &str, needles: &[&str]) {
        let file = format!("{name}.json");
        let path = self.file(&file, text);
        let mut all = vec![file.as_str()];
        all.extend_from_slice(needles);
        self.add(name, &run(&["--vehicle", &path]), 1, &all);
    }
    /// A one-scenario suite whose scenario is the tractor on the straight plus `extra` fields.
    fn scenario(&mut self, name: &str, extra: &str, needles: &[&str]) {
        let text = format!(
            r#"{{ "name": "hostile", "scenarios": [ {{ "name": "s", "road": "straight",
                "vehicle": "{ROOT}/vehicles/tractor_4x2.json",
                "controller": {{ "type": "pure_pursuit" }},
                "speed": {{ "type": "constant", "kmh": 80 }}{extra} }} ] }}"#
        );
        self.suite(name, &text, needles);
    }
    fn suite(&mut self, name: &str, text: &str, needles: &[&str]) {
        let file = format!("{name}.json");
        let path = self.file(&file, text);
        self.add(name, &suite(&path), 1, needles);
    }
    /// `lut plot` of a table file with this text.
    fn lut(&mut self, name: &str, text: &str, needles: &[&str]) {
        let file = format!("{name}.lut.json");
        let path = self.file(&file, text);
        let mut all = vec![file.as_str()];
        all.extend_from_slice(needles);
        self.add(
            name,
            &["lut", "plot", &path, "--out", "{dir}/lut.png"],
            1,
            &all,
        );
    }
}

/// `truckbench run` on the straight with the tractor and pure pursuit; `over` replaces flags.
fn run(over: &[&str]) -> Vec<String> {
    let mut flags: Vec<(String, String)> = [
        ("--road", "straight"),
        ("--vehicle", "vehicles/tractor_4x2.json"),
        ("--controller", "pure_pursuit"),
        ("--speed", "80"),
        ("--out", "{out}"),
    ]
    .iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    for pair in over.chunks(2) {
        match flags.iter_mut().find(|(f, _)| f == pair[0]) {
            Some(f) => f.1 = pair[1].to_string(),
            None => flags.push((pair[0].to_string(), pair.get(1).unwrap_or(&"").to_string())),
        }
    }
    let mut args = vec!["run".to_string()];
    for (f, v) in flags {
        args.push(f);
        if !v.is_empty() {
            args.push(v);
        }
    }
    args.extend(["--rerun", "off", "--no-progress"].map(String::from));
    args
}

fn suite(path: &str) -> Vec<String> {
    [
        "suite",
        path,
        "--out",
        "{out}",
        "--rerun",
        "off",
        "--no-progress",
    ]
    .map(String::from)
    .to_vec()
}

fn road_cases(c: &mut Cases) {
    c.road("csv_empty", "empty.csv", "", &["at least 3 points"]);
    c.road(
        "csv_header_only",
        "header.csv",
        "x,y\n",
        &["at least 3 points"],
    );
    c.road("csv_two_rows", "two.csv", "x,y\n0,0\n1,0\n", &["got 2"]);
    c.road(
        "csv_text_cell",
        "text.csv",
        "x,y\n0,0\n1,abc\n2,0\n",
        &["line 3", "`y`", "not a number"],
    );
    c.road(
        "csv_nan",
        "nan.csv",
        "x,y\n0,0\n1,NaN\n2,0\n",
        &["line 3", "NaN or infinite"],
    );
    c.road(
        "csv_inf",
        "inf.csv",
        "x,y\n0,0\ninf,0\n2,0\n",
        &["line 3", "NaN or infinite"],
    );
    c.road(
        "csv_short_row",
        "short.csv",
        "x,y\n0,0\n1\n2,0\n",
        &["line 3", "expected 2 cells"],
    );
    c.road(
        "csv_long_row",
        "long_row.csv",
        "x,y\n0,0\n1,0,5\n2,0\n",
        &["line 3", "expected 2 cells"],
    );
    c.road(
        "csv_duplicate",
        "dup.csv",
        "x,y\n0,0\n1,0\n1,0\n2,0\n",
        &["line 4", "repeats"],
    );
    c.road(
        "csv_jump",
        "jump.csv",
        "x,y\n0,0\n1,0\n2,0\n3,0\n500,0\n501,0\n",
        &["line 6", "median spacing"],
    );
    c.road(
        "csv_spacing_1e9",
        "sparse.csv",
        "x,y\n0,0\n1e9,0\n2e9,0\n",
        &["line 3", "more than 1000 m"],
    );
    c.road(
        "csv_missing_y",
        "noy.csv",
        "x,z\n0,0\n1,0\n2,0\n",
        &["missing column `y`"],
    );
    c.road(
        "csv_bom_missing_y",
        "bomnoy.csv",
        "\u{feff}x,q\n0,0\n1,0\n2,0\n",
        &["(header: x,q)"],
    );
    c.road(
        "csv_lat_range",
        "lat.csv",
        "lat,lon\n95,0\n95.001,0\n95.002,0\n",
        &["line 2", "not a WGS84"],
    );
    c.road(
        "csv_lon_missing",
        "lon.csv",
        "lat,q\n45,0\n45.001,0\n45.002,0\n",
        &["missing column `lon`"],
    );
    c.road("csv_shared_s_back", "shared.csv",
        "s_m,x_east_m,y_north_m,z_m,heading_rad,curvature_1pm,grade,superelevation\n0,0,0,0,0,0,0,0\n10,10,0,0,0,0,0,0\n5,20,0,0,0,0,0,0\n",
        &["line 4", "does not increase"]);
    c.road("csv_shared_bad_heading", "shared_h.csv",
        "s_m,x_east_m,y_north_m,z_m,heading_rad,curvature_1pm,grade,superelevation\n0,0,0,0,0,0,0,0\n10,10,0,0,1.5,0,0,0\n20,20,0,0,0,0,0,0\n",
        &["heading_rad", "disagree"]);
    c.road(
        "csv_shared_missing_grade",
        "shared_g.csv",
        "s_m,x_east_m,y_north_m,z_m,heading_rad\n0,0,0,0,0\n10,10,0,0,0\n20,20,0,0,0\n",
        &["missing column `grade`"],
    );
    let mut corner = String::from("x,y\n");
    (0..=20).for_each(|i| corner += &format!("{},0\n", i * 5));
    (1..=20).for_each(|i| corner += &format!("100,{}\n", i * 5));
    c.road(
        "csv_sharp_corner",
        "corner.csv",
        &corner,
        &["corner", "x,y"],
    );
    c.road(
        "csv_binary",
        "binary.csv",
        "\u{0}\u{1}\u{2}garbage\n\u{3},\u{4}\n",
        &["line 2"],
    );
    let straight = |len: &str| {
        format!(
            r#"{{"name": "r", "geometry": {{"type": "elements", "elements": [{{"type": "straight", "length_m": {len}}}]}}}}"#
        )
    };
    c.road(
        "json_straight_1e12",
        "s1e12.json",
        &straight("1e12"),
        &["geometry.elements", "longest road"],
    );
    c.road(
        "json_straight_negative",
        "sneg.json",
        &straight("-5"),
        &["element 0", "length must be > 0"],
    );
    c.road(
        "json_straight_zero",
        "szero.json",
        &straight("0"),
        &["element 0"],
    );
    c.road(
        "json_straight_string",
        "sstr.json",
        &straight("\"long\""),
        &["line 1"],
    );
    c.road(
        "json_straight_1e400",
        "s1e400.json",
        &straight("1e400"),
        &["line 1"],
    );
    c.road(
        "json_no_elements",
        "noel.json",
        r#"{"name": "r", "geometry": {"type": "elements", "elements": []}}"#,
        &["at least one element"],
    );
    c.road("json_grade", "grade.json", r#"{"name": "r", "geometry": {"type": "elements", "elements": [{"type": "straight", "length_m": 100, "grade": 0.5}]}}"#, &["element 0", "grade"]);
    c.road("json_arc_nan_like", "arc.json", r#"{"name": "r", "geometry": {"type": "elements", "elements": [{"type": "arc", "length_m": 100}]}}"#, &["curvature_1pm"]);
    c.road(
        "json_laps_1e7",
        "laps.json",
        r#"{"name": "r", "geometry": {"type": "figure_eight", "laps": 1e7}}"#,
        &["geometry.laps", "longest road"],
    );
    c.road(
        "json_laps_zero",
        "laps0.json",
        r#"{"name": "r", "geometry": {"type": "figure_eight", "laps": 0}}"#,
        &["geometry.laps"],
    );
    c.road(
        "json_laps_negative",
        "lapsneg.json",
        r#"{"name": "r", "geometry": {"type": "figure_eight", "laps": -1}}"#,
        &["geometry.laps"],
    );
    c.road(
        "json_a_zero",
        "a0.json",
        r#"{"name": "r", "geometry": {"type": "figure_eight", "a_m": 0}}"#,
        &["geometry.a_m"],
    );
    c.road(
        "json_a_huge",
        "ahuge.json",
        r#"{"name": "r", "geometry": {"type": "figure_eight", "a_m": 1e9}}"#,
        &["geometry.laps", "longest road"],
    );
    c.road("json_iso_width_zero", "iso0.json", r#"{"name": "r", "geometry": {"type": "iso3888_double_lane_change", "vehicle_width_m": 0}}"#, &["geometry.vehicle_width_m"]);
    c.road("json_iso_run_in_negative", "isoneg.json", r#"{"name": "r", "geometry": {"type": "iso3888_double_lane_change", "vehicle_width_m": 2.5, "run_in_m": -1}}"#, &["geometry.run_in_m"]);
    c.road(
        "json_fhwa_run_out_huge",
        "fhwa.json",
        r#"{"name": "r", "geometry": {"type": "fhwa_lane_change", "run_out_m": 1e12}}"#,
        &["geometry.run_out_m", "longest road"],
    );
    c.road(
        "json_lane_width_zero",
        "lw.json",
        r#"{"name": "r", "lane_width_m": 0, "geometry": {"type": "figure_eight"}}"#,
        &["lane_width_m"],
    );
    c.road(
        "json_lane_count_zero",
        "lc.json",
        r#"{"name": "r", "lane_count": 0, "geometry": {"type": "figure_eight"}}"#,
        &["lane_count"],
    );
    c.road(
        "json_superelevation",
        "se.json",
        r#"{"name": "r", "superelevation": 1, "geometry": {"type": "figure_eight"}}"#,
        &["superelevation"],
    );
    c.road(
        "json_unknown_field",
        "uf.json",
        r#"{"name": "r", "colour": "red", "geometry": {"type": "figure_eight"}}"#,
        &["colour"],
    );
    c.road(
        "json_unknown_geometry",
        "ug.json",
        r#"{"name": "r", "geometry": {"type": "spiral_staircase"}}"#,
        &["spiral_staircase"],
    );
    c.road(
        "json_truncated",
        "trunc.json",
        r#"{"name": "r", "geometry": {"type": "#,
        &["line 1"],
    );
    c.road("json_array", "arr.json", "[1, 2, 3]", &["line 1"]);
    c.road(
        "json_bom_bad",
        "bom.json",
        "\u{feff}{\"name\": 5}",
        &["line 1"],
    );
    c.road(
        "road_unknown_extension",
        "road.txt",
        "x,y\n0,0\n1,0\n2,0\n",
        &["unknown road file type"],
    );
    c.add(
        "road_unknown_name",
        &["road", "inspect", "no_such_road"],
        1,
        &["unknown road `no_such_road`", "shipped roads"],
    );
    c.add(
        "road_is_a_directory",
        &[
            "run",
            "--road",
            "{dir}",
            "--vehicle",
            "vehicles/tractor_4x2.json",
            "--rerun",
            "off",
            "--no-progress",
        ],
        1,
        &["road"],
    );
    c.add(
        "run_missing_road_path",
        &run(&["--road", "{dir}/nope.csv"]),
        1,
        &["road file", "nope.csv", "not found"],
    );
    let csv = c.file("export_src.csv", "x,y\n0,0\n10,0\n20,0\n30,0\n");
    c.add(
        "export_onto_input",
        &["road", "inspect", &csv, "--export-csv", &csv],
        1,
        &["is the road file being inspected"],
    );
    c.add(
        "export_into_missing_dir",
        &[
            "road",
            "inspect",
            "straight",
            "--export-csv",
            "{dir}/no/such/dir/out.csv",
        ],
        1,
        &["no/such/dir/out.csv"],
    );
}

fn vehicle_cases(c: &mut Cases) {
    let good = std::fs::read_to_string(Path::new(ROOT).join("vehicles/tractor_4x2.json")).unwrap();
    c.add(
        "vehicle_missing",
        &run(&["--vehicle", "{dir}/no_vehicle.json"]),
        1,
        &["no_vehicle.json"],
    );
    c.add(
        "vehicle_relative_missing",
        &run(&["--vehicle", "vehicles/no_vehicle.json"]),
        1,
        &["vehicles/no_vehicle.json"],
    );
    c.vehicle("vehicle_empty", "", &["1:"]);
    c.vehicle("vehicle_not_json", "mass: heavy", &["1:"]);
    c.vehicle(
        "vehicle_unknown_field",
        &good.replacen('{', "{ \"wings\": 2,", 1),
        &["wings"],
    );
    c.vehicle(
        "vehicle_negative_mass",
        &good.replacen("\"mass_kg\": 7600.0", "\"mass_kg\": -1.0", 1),
        &["mass"],
    );
    c.vehicle(
        "vehicle_zero_mass",
        &good.replacen("\"mass_kg\": 7600.0", "\"mass_kg\": 0.0", 1),
        &["mass"],
    );
    // Accepted by the vehicle checks; refused before physics because it cannot move.
    let huge = c.file(
        "vehicle_huge_mass.json",
        &good.replacen("\"mass_kg\": 7600.0", "\"mass_kg\": 1e300", 1),
    );
    c.add(
        "vehicle_huge_mass",
        &run(&["--vehicle", &huge]),
        1,
        &["vehicle_huge_mass", "above what the plant can drive"],
    );
    c.vehicle(
        "vehicle_zero_power",
        &good.replacen("\"max_power_w\": 225000.0", "\"max_power_w\": 0.0", 1),
        &["max_power_w"],
    );
    c.vehicle(
        "vehicle_efficiency",
        &good.replacen("\"efficiency\": 0.9", "\"efficiency\": 1.5", 1),
        &["efficiency"],
    );
    c.vehicle(
        "vehicle_negative_cda",
        &good.replacen("\"cda_m2\": 6.0", "\"cda_m2\": -6.0", 1),
        &["cda_m2"],
    );
    c.vehicle("vehicle_truncated", &good[..good.len() / 2], &[":"]);
    let missing = c.file(
        "tractor_file_missing.json",
        r#"{"name": "x", "tractor_file": "nope.json"}"#,
    );
    c.add(
        "vehicle_tractor_file_missing",
        &run(&["--vehicle", &missing]),
        1,
        &["nope.json"],
    );
    c.vehicle("vehicle_no_tractor", r#"{"name": "x"}"#, &["tractor"]);
}

fn scenario_cases(c: &mut Cases) {
    c.scenario(
        "scn_duration_negative",
        r#", "duration_s": -5"#,
        &["scenario 's'", "duration_s"],
    );
    c.scenario(
        "scn_duration_zero",
        r#", "duration_s": 0"#,
        &["scenario 's'", "duration_s"],
    );
    c.scenario(
        "scn_time_limit_zero",
        r#", "time_limit_s": 0"#,
        &["scenario 's'", "time_limit_s"],
    );
    c.scenario(
        "scn_end_negative",
        r#", "end_station_m": -100"#,
        &["scenario 's'", "end_station_m"],
    );
    c.scenario(
        "scn_end_zero",
        r#", "end_station_m": 0"#,
        &["scenario 's'", "end_station_m"],
    );
    c.scenario(
        "scn_end_before_start",
        r#", "start_station_m": 500, "end_station_m": 400"#,
        &["scenario 's'", "start at station 500.0 m"],
    );
    c.scenario(
        "scn_start_negative",
        r#", "start_station_m": -5"#,
        &["scenario 's'", "start_station_m"],
    );
    c.scenario(
        "scn_start_past_road",
        r#", "start_station_m": 5000"#,
        &["scenario 's'", "3000.0 m long"],
    );
    c.scenario(
        "scn_course_filter_negative",
        r#", "course_filter_s": -1"#,
        &["scenario 's'", "course_filter_s"],
    );
    c.scenario(
        "scn_unknown_field",
        r#", "velocity": 3"#,
        &["hostile", "velocity"],
    );
    c.scenario(
        "scn_speed_zero",
        r#", "speed": {"type": "constant", "kmh": 0}"#,
        &["speed.kmh"],
    );
    c.scenario(
        "scn_speed_tiny",
        r#", "speed": {"type": "constant", "kmh": 0.01}"#,
        &["target speed 0.01 km/h"],
    );
    c.scenario(
        "scn_speed_negative",
        r#", "speed": {"type": "constant", "kmh": -50}"#,
        &["speed.kmh"],
    );
    c.scenario(
        "scn_speed_1000",
        r#", "speed": {"type": "constant", "kmh": 1000}"#,
        &["above what the plant can drive"],
    );
    c.scenario(
        "scn_table_lengths",
        r#", "speed": {"type": "table", "station_m": [0, 10], "kmh": [80]}"#,
        &["same non-zero length"],
    );
    c.scenario(
        "scn_table_not_increasing",
        r#", "speed": {"type": "table", "station_m": [0, 0], "kmh": [80, 80]}"#,
        &["station_m[1]"],
    );
    c.scenario(
        "scn_table_stops",
        r#", "speed": {"type": "table", "station_m": [0, 500], "kmh": [80, 0]}"#,
        &["target speed", "at station", "could not reach its end"],
    );
    c.scenario(
        "scn_table_negative",
        r#", "speed": {"type": "table", "station_m": [0, 500], "kmh": [80, -1]}"#,
        &["kmh[1]"],
    );
    c.scenario(
        "scn_csv_missing",
        r#", "speed": {"type": "csv", "path": "no_speed.csv"}"#,
        &["no_speed.csv"],
    );
    let bad_header = c.file("bad_header.csv", "s,v\n0,80\n");
    c.scenario(
        "scn_csv_header",
        &format!(r#", "speed": {{"type": "csv", "path": "{bad_header}"}}"#),
        &["bad_header.csv", "header must be"],
    );
    let bad_cell = c.file("bad_cell.csv", "station_m,speed_kmh\n0,80\n10,fast\n");
    c.scenario(
        "scn_csv_cell",
        &format!(r#", "speed": {{"type": "csv", "path": "{bad_cell}"}}"#),
        &["bad_cell.csv:3", "speed_kmh"],
    );
    c.scenario("scn_cap_negative", r#", "speed": {"type": "constant", "kmh": 80, "curvature_cap": {"lat_accel_max_mps2": -1}}"#, &["lat_accel_max_mps2"]);
    c.scenario(
        "scn_lut_missing",
        r#", "lut": "no_table.lut.json""#,
        &["no_table.lut.json"],
    );
    c.scenario(
        "scn_vehicle_missing",
        r#", "vehicle": "no_vehicle.json""#,
        &["no_vehicle.json"],
    );
    c.scenario(
        "scn_road_missing_file",
        r#", "road": "roads/no_road.csv""#,
        &["no_road.csv", "not found"],
    );
    c.scenario(
        "scn_road_unknown",
        r#", "road": "no_road""#,
        &["unknown road `no_road`"],
    );
    c.scenario(
        "scn_controller_unknown",
        r#", "controller": {"type": "autopilot"}"#,
        &["autopilot"],
    );
    c.scenario(
        "scn_controller_bad_field",
        r#", "controller": {"type": "pure_pursuit", "gain": 2}"#,
        &["gain"],
    );
    c.scenario(
        "scn_trailer_point_on_tractor",
        r#", "controller": {"type": "pure_pursuit", "tracking_point": {"type": "trailer_cg"}}"#,
        &["trailer"],
    );
    c.scenario(
        "scn_recording_path",
        r#", "recording": "../rec""#,
        &["recording '../rec'"],
    );
    let names = [
        ("scn_name_dotdot", "../../x"),
        ("scn_name_absolute", "/tmp/x"),
        ("scn_name_hidden", ".hidden"),
        ("scn_name_backslash", "a\\\\b"),
        ("scn_name_empty", ""),
        ("scn_name_newline", "a\\nb"),
    ];
    for (case, name) in names {
        let text = format!(
            r#"{{ "name": "hostile", "scenarios": [ {{ "name": "{name}", "road": "straight",
                "vehicle": "{ROOT}/vehicles/tractor_4x2.json", "controller": {{ "type": "pure_pursuit" }},
                "speed": {{ "type": "constant", "kmh": 80 }} }} ] }}"#
        );
        c.suite(case, &text, &["scenario name"]);
    }
    c.suite(
        "suite_name_absolute",
        r#"{"name": "/tmp/elsewhere", "scenarios": []}"#,
        &["suite name '/tmp/elsewhere'"],
    );
    c.suite(
        "suite_name_dotdot",
        r#"{"name": "../up", "scenarios": []}"#,
        &["suite name '../up'"],
    );
    c.suite(
        "suite_empty",
        r#"{"name": "empty", "scenarios": []}"#,
        &["suite 'empty' has no scenarios"],
    );
    c.suite(
        "suite_not_json",
        "scenarios: none",
        &["suite_not_json.json", "line 1"],
    );
    c.suite(
        "suite_no_scenarios_field",
        r#"{"name": "x"}"#,
        &["scenarios"],
    );
    c.suite(
        "suite_unknown_field",
        r#"{"name": "x", "scenarios": [], "jobs": 4}"#,
        &["jobs"],
    );
    let one = format!(
        r#"{{ "name": "d", "road": "straight", "vehicle": "{ROOT}/vehicles/tractor_4x2.json",
            "controller": {{ "type": "pure_pursuit" }}, "speed": {{ "type": "constant", "kmh": 80 }} }}"#
    );
    c.suite(
        "suite_duplicate_names",
        &format!(r#"{{"name": "x", "scenarios": [{one}, {one}]}}"#),
        &["two scenarios are named 'd'"],
    );
    let sweep = |sw: &str| {
        format!(
            r#"{{"name": "x", "defaults": {}, "scenarios": [{{ "sweep": {sw} }}]}}"#,
            one
        )
    };
    c.suite(
        "suite_sweep_no_values",
        &sweep(r#"{"field": "initial_offset_m", "values": [], "name_suffix": "_{}"}"#),
        &["scenario 0", "no values"],
    );
    c.suite("suite_sweep_labels", &sweep(r#"{"field": "initial_offset_m", "values": [1, 2], "labels": ["a"], "name_suffix": "_{}"}"#), &["scenario 0", "1 labels for 2 values"]);
    c.suite(
        "suite_sweep_into_scalar",
        &sweep(r#"{"field": "seed.x", "values": [1], "name_suffix": "_{}"}"#),
        &["scenario 0", "not inside an object"],
    );
    c.suite(
        "suite_sweep_path_suffix",
        &sweep(r#"{"field": "initial_offset_m", "values": [1], "name_suffix": "/../{}"}"#),
        &["scenario name"],
    );
    c.add(
        "suite_missing",
        &suite("{dir}/no_suite.json"),
        1,
        &["no suite named or at", "no_suite.json"],
    );
}

fn cli_cases(c: &mut Cases) {
    c.add(
        "cli_jobs_zero",
        &[
            "suite",
            "quick",
            "--out",
            "{dir}/j0",
            "--jobs",
            "0",
            "--no-progress",
        ],
        1,
        &["--jobs 0"],
    );
    c.add(
        "cli_shard_out_of_range",
        &["suite", "quick", "--out", "{dir}/sh", "--shard", "3/3"],
        2,
        &["--shard", "3/3"],
    );
    c.add(
        "cli_shard_zero_count",
        &["suite", "quick", "--out", "{dir}/sh", "--shard", "0/0"],
        2,
        &["--shard", "0/0"],
    );
    c.add(
        "cli_shard_text",
        &["suite", "quick", "--out", "{dir}/sh", "--shard", "half"],
        2,
        &["--shard", "half"],
    );
    c.add(
        "cli_shard_negative",
        &["suite", "quick", "--out", "{dir}/sh", "--shard", "-1/2"],
        2,
        &["unexpected argument"],
    );
    c.add(
        "cli_jobs_text",
        &["suite", "quick", "--jobs", "many"],
        2,
        &["--jobs", "many"],
    );
    c.add(
        "cli_speed_text",
        &run(&["--speed", "fast"]),
        1,
        &["--speed 'fast'", "neither a number"],
    );
    c.add("cli_speed_zero", &run(&["--speed", "0"]), 1, &["speed.kmh"]);
    c.add(
        "cli_speed_negative",
        &run(&["--speed", "-10"]),
        2,
        &["unexpected argument"],
    );
    c.add(
        "cli_speed_negative_equals",
        &[
            "run",
            "--road",
            "straight",
            "--vehicle",
            "vehicles/tractor_4x2.json",
            "--speed=-10",
            "--out",
            "{out}",
            "--rerun",
            "off",
        ],
        1,
        &["speed.kmh"],
    );
    c.add(
        "cli_speed_tiny",
        &run(&["--speed", "0.01"]),
        1,
        &["target speed 0.01 km/h"],
    );
    c.add(
        "cli_speed_nan",
        &run(&["--speed", "NaN"]),
        1,
        &["speed.kmh"],
    );
    c.add(
        "cli_speed_inf",
        &run(&["--speed", "inf"]),
        1,
        &["speed.kmh"],
    );
    c.add(
        "cli_speed_1000",
        &run(&["--speed", "1000"]),
        1,
        &["above what the plant can drive"],
    );
    c.add(
        "cli_speed_200",
        &run(&["--speed", "200"]),
        1,
        &["above what the plant can drive"],
    );
    let zero_csv = c.file("zero_speed.csv", "station_m,speed_kmh\n0,0\n");
    c.add(
        "cli_speed_csv_zero",
        &run(&["--speed", &zero_csv]),
        1,
        &["target speed 0.00 km/h"],
    );
    c.add(
        "cli_controller_unknown",
        &run(&["--controller", "autopilot"]),
        1,
        &["--controller 'autopilot'"],
    );
    let ctl = c.file(
        "ctl_bad.json",
        "{ \"type\": \"clothoid\",\n \"nonsense\": true }",
    );
    c.add(
        "cli_controller_json_field",
        &run(&["--controller", &ctl]),
        1,
        &["ctl_bad.json", "invalid controller JSON", "nonsense"],
    );
    let ctl_syntax = c.file("ctl_syntax.json", "{ \"type\": ");
    c.add(
        "cli_controller_json_syntax",
        &run(&["--controller", &ctl_syntax]),
        1,
        &["ctl_syntax.json", "line 1"],
    );
    c.add(
        "cli_lut_ignored",
        &run(&["--lut", "vehicles/tractor_4x2.lut.json"]),
        1,
        &["--lut", "does not use a curvature-to-steer table"],
    );
    c.add(
        "cli_lut_missing",
        &run(&[
            "--controller",
            &c.file(
                "ctl_lut.json",
                r#"{"type": "clothoid", "curvature_map": {"type": "lut"}}"#,
            ),
            "--lut",
            "{dir}/no.lut.json",
        ]),
        1,
        &["no.lut.json"],
    );
    c.add(
        "cli_lut_other_vehicle",
        &run(&[
            "--controller",
            &c.dir.join("ctl_lut.json").display().to_string(),
            "--lut",
            "vehicles/tractor_semitrailer.lut.json",
        ]),
        1,
        &["tractor_semitrailer.lut.json"],
    );
    c.add(
        "cli_out_is_a_file",
        &run(&["--out", &c.file("plain_file", "x")]),
        1,
        &["plain_file"],
    );
    c.add(
        "cli_merge_nothing",
        &["merge", "--out", "{dir}/m0"],
        1,
        &["nothing to merge"],
    );
    c.add(
        "cli_merge_missing_dir",
        &["merge", "{dir}/no_dir", "--out", "{dir}/m1"],
        1,
        &["no_dir/results.json"],
    );
    let corrupt = c.dir.join("corrupt_shard");
    std::fs::create_dir_all(&corrupt).unwrap();
    std::fs::write(corrupt.join("results.json"), "{\"schema_version\": 1,").unwrap();
    c.add(
        "cli_merge_corrupt",
        &["merge", &corrupt.display().to_string(), "--out", "{dir}/m2"],
        1,
        &["corrupt_shard/results.json"],
    );
    c.add("cli_unknown_command", &["drive"], 2, &["drive"]);
    c.add(
        "cli_validate_missing_dir",
        &["validate", "--vehicles-dir", "{dir}/no_vehicles"],
        1,
        &["no_vehicles"],
    );
    c.add(
        "cli_validate_missing_vehicle_file",
        &["validate", "--vehicle", "{dir}/nope.json"],
        1,
        &["nope.json"],
    );
    c.add(
        "cli_lut_build_missing_vehicle",
        &["lut", "build", "--vehicle", "{dir}/nope.json"],
        1,
        &["nope.json"],
    );
    c.add(
        "cli_lut_build_bad_speed",
        &[
            "lut",
            "build",
            "--vehicle",
            "vehicles/tractor_4x2.json",
            "--speeds",
            "fast",
        ],
        2,
        &["fast"],
    );
}

fn lut_cases(c: &mut Cases) {
    let good =
        std::fs::read_to_string(Path::new(ROOT).join("vehicles/tractor_4x2.lut.json")).unwrap();
    // The edits below are checked as tables without a content hash (older or third-party
    // tables): the structural and physical checks must catch them. A hashed table that was
    // edited is refused by its hash first (`lut_edited_after_hash`).
    let mut table: serde_json::Value = serde_json::from_str(&good).unwrap();
    if let Some(t) = table.as_object_mut() {
        t.remove("content_sha256");
    }
    c.lut("lut_empty", "", &["1:"]);
    c.add(
        "lut_plot_missing",
        &["lut", "plot", "{dir}/none.lut.json", "--out", "{dir}/x.png"],
        1,
        &["none.lut.json"],
    );
    c.lut("lut_not_json", "table", &["1:"]);
    c.lut("lut_truncated", &good[..good.len() / 3], &[":"]);
    let edit = |name: &str, f: &dyn Fn(&mut serde_json::Value), needles: &[&str], c: &mut Cases| {
        let mut t = table.clone();
        f(&mut t);
        c.lut(name, &serde_json::to_string_pretty(&t).unwrap(), needles);
    };
    edit(
        "lut_format",
        &|t| t["format"] = "other/9".into(),
        &["not a LUT table"],
        c,
    );
    edit(
        "lut_no_rows",
        &|t| t["rows"] = serde_json::json!([]),
        &["no speed rows"],
        c,
    );
    edit(
        "lut_speeds_descend",
        &|t| {
            let rows = t["rows"].as_array_mut().unwrap();
            rows.swap(0, 1);
        },
        &["rows[1].speed_mps", "ascend"],
        c,
    );
    edit(
        "lut_negative_speed",
        &|t| t["rows"][0]["speed_mps"] = (-1.0).into(),
        &["rows[0].speed_mps"],
        c,
    );
    edit(
        "lut_steer_descend",
        &|t| {
            let cells = t["rows"][0]["cells"].as_array_mut().unwrap();
            cells.swap(0, 1);
        },
        &["rows[0].cells[1].steer_rad"],
        c,
    );
    edit(
        "lut_unknown_field",
        &|t| t["note"] = "x".into(),
        &["note"],
        c,
    );
    edit(
        "lut_points_count",
        &|t| {
            t["rows"][0]["cells"][0]["points"]
                .as_array_mut()
                .unwrap()
                .pop();
        },
        &["rows[0].cells[0].points"],
        c,
    );
    // Curvature falling as steer rises: a hand edit that would roll the truck over.
    edit(
        "lut_curvature_falls",
        &|t| {
            let cells = t["rows"][2]["cells"].as_array_mut().unwrap();
            let k = cells[0]["points"][0]["curvature_1pm"].as_f64().unwrap();
            cells[1]["points"][0]["curvature_1pm"] = (k * 0.5).into();
        },
        &["rows[2].cells[1].points[0]", "rises with steer"],
        c,
    );
    edit(
        "lut_curvature_negative",
        &|t| {
            t["rows"][2]["cells"][0]["points"][0]["curvature_1pm"] = (-0.01).into();
        },
        &["rows[2].cells[0].points[0]", "left steer turns left"],
        c,
    );
    edit(
        "lut_edited_after_hash",
        &|t| {
            t["content_sha256"] = "0".repeat(64).into();
        },
        &["content_sha256 does not match"],
        c,
    );
}

/// At least this many cases, as the acceptance asks.
const MIN_CASES: usize = 100;

#[test]
fn every_hostile_input_is_refused_with_its_exit_code_and_a_message_naming_where() {
    let dir = scratch("hostile");
    let mut c = Cases {
        dir,
        list: Vec::new(),
    };
    road_cases(&mut c);
    vehicle_cases(&mut c);
    scenario_cases(&mut c);
    cli_cases(&mut c);
    lut_cases(&mut c);
    assert!(c.list.len() >= MIN_CASES, "{} cases", c.list.len());
    let failures = Mutex::new(Vec::new());
    let next = Mutex::new(c.list.iter());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let Some(case) = next.lock().unwrap().next() else {
                        break;
                    };
                    let args: Vec<&str> = case.args.iter().map(String::as_str).collect();
                    let o = truckbench_in(Path::new(ROOT), &args, Duration::from_secs(60));
                    let mut why = Vec::new();
                    if o.stderr.contains("panicked") {
                        why.push("panicked".to_string());
                    }
                    if o.code != Some(case.code) {
                        why.push(format!("exit {:?}, expected {}", o.code, case.code));
                    }
                    for n in &case.needles {
                        if !o.stderr.contains(n.as_str()) {
                            why.push(format!("stderr lacks {n:?}"));
                        }
                    }
                    if !why.is_empty() {
                        failures.lock().unwrap().push(format!(
                            "{}: {}\n  args: {:?}\n  stderr: {}",
                            case.name,
                            why.join("; "),
                            case.args,
                            o.stderr.trim()
                        ));
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        c.list.len(),
        failures.join("\n")
    );
}
