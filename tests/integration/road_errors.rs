//! Bad road input: every loader error names what is wrong and where (file, line, column or
//! field), and nothing panics.

use truckbench::road::{Road, RoadError};

/// Write `text` to a temp file called `name` and load it.
fn load(name: &str, text: &str) -> (String, RoadError) {
    let path = std::env::temp_dir().join(format!("truckbench_road_errors_{name}"));
    std::fs::write(&path, text).unwrap();
    let err = Road::from_file(&path).unwrap_err();
    (path.display().to_string(), err)
}

const SHARED_HEADER: &str = "s_m,x_m,y_m,heading_rad,curvature_1pm,grade,z_m,superelevation";

/// A straight shared-layout file heading east, 5 m rows, with row `bad` replaced.
fn shared_rows(n: usize, bad: Option<(usize, &str)>) -> String {
    let mut out = vec![SHARED_HEADER.to_string()];
    for i in 0..n {
        let s = 5.0 * i as f64;
        out.push(match bad {
            Some((k, row)) if k == i => row.to_string(),
            _ => format!("{s},{s},0,0,0,0,0,-0.02"),
        });
    }
    out.join("\n")
}

#[test]
fn non_numeric_cell_names_file_line_and_column() {
    let (file, err) = load(
        "text.csv",
        &shared_rows(6, Some((3, "15,15,0,0,zero,0,0,-0.02"))),
    );
    let msg = err.to_string();
    assert!(matches!(err, RoadError::Parse { line: 5, .. }), "{msg}");
    assert!(msg.contains(&file) && msg.contains("line 5") && msg.contains("`curvature_1pm`"));
    assert!(msg.contains("`zero` is not a number"), "{msg}");
}

#[test]
fn non_increasing_station_names_the_line() {
    let (_, err) = load(
        "order.csv",
        &shared_rows(6, Some((4, "10,20,0,0,0,0,0,-0.02"))),
    );
    let msg = err.to_string();
    assert!(
        matches!(err, RoadError::NonIncreasingStation { line: 6, .. }),
        "{msg}"
    );
    assert!(
        msg.contains("station 10 m does not increase (previous 15 m)"),
        "{msg}"
    );
}

#[test]
fn repeated_point_names_the_line() {
    let (_, err) = load("dup.csv", "x,y\n0,0\n1,0\n1,0\n2,0\n3,0\n");
    let msg = err.to_string();
    assert!(
        matches!(err, RoadError::DuplicatePoint { line: 4, .. }),
        "{msg}"
    );
    assert!(
        msg.contains("line 4: point repeats the previous one"),
        "{msg}"
    );
}

#[test]
fn nan_and_infinite_cells_name_line_and_column() {
    for (cell, name) in [
        ("NaN", "nan.csv"),
        ("inf", "inf.csv"),
        ("-infinity", "ninf.csv"),
    ] {
        let (_, err) = load(name, &format!("x,y\n0,0\n1,0\n2,{cell}\n3,0\n"));
        let msg = err.to_string();
        assert!(
            matches!(&err, RoadError::NonFinite { line: 4, column, .. } if column == "y"),
            "{msg}"
        );
        assert!(
            msg.contains("line 4, column `y`: value is NaN or infinite"),
            "{msg}"
        );
    }
}

#[test]
fn fewer_than_three_points_is_refused_with_the_count() {
    let (file, err) = load("short.csv", "x,y\n0,0\n1,0\n");
    let msg = err.to_string();
    assert!(
        matches!(err, RoadError::TooFewPoints { count: 2, .. }),
        "{msg}"
    );
    assert!(msg.contains(&file) && msg.contains("at least 3 points, got 2"));
}

#[test]
fn gap_of_more_than_ten_median_spacings_names_the_line() {
    let mut text = String::from("x,y\n");
    for i in 0..=10 {
        text.push_str(&format!("{i},0\n"));
    }
    text.push_str("100,0\n101,0\n");
    let (_, err) = load("gap.csv", &text);
    let msg = err.to_string();
    assert!(matches!(err, RoadError::Jump { line: 13, .. }), "{msg}");
    assert!(
        msg.contains("line 13: 90.0 m from the previous point"),
        "{msg}"
    );
    assert!(msg.contains("median spacing 1.00 m"), "{msg}");
}

#[test]
fn headings_that_disagree_with_positions_name_the_first_row_missed() {
    // Row 10 (line 12) turns the heading by 0.1 rad while x, y stay on the straight line.
    let (_, err) = load(
        "heading.csv",
        &shared_rows(20, Some((10, "50,50,0,0.1,0,0,0,-0.02"))),
    );
    let msg = err.to_string();
    assert!(
        matches!(&err, RoadError::Parse { column, .. } if column == "heading_rad"),
        "{msg}"
    );
    assert!(msg.contains("headings and positions disagree"), "{msg}");
}

#[test]
fn unknown_json_field_names_the_field_line_and_column() {
    let json = "{\n  \"name\": \"x\",\n  \"lane_widht_m\": 3.5,\n  \"geometry\": {\"type\": \"figure_eight\"}\n}\n";
    let (file, err) = load("unknown_field.json", json);
    let msg = err.to_string();
    assert!(matches!(err, RoadError::Json { line: 3, .. }), "{msg}");
    assert!(
        msg.contains(&file) && msg.contains("unknown field `lane_widht_m`"),
        "{msg}"
    );
}

#[test]
fn unknown_element_field_is_refused_too() {
    let json = r#"{"name":"x","geometry":{"type":"elements","elements":[{"type":"arc","length_m":10,"curvature":0.01}]}}"#;
    let (_, err) = load("unknown_element_field.json", json);
    assert!(
        err.to_string().contains("unknown field `curvature`"),
        "{err}"
    );
}
