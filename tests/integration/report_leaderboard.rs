//! A controller comparison's report leads with one row per controller: its passed runs, its
//! worst lane margin and the run it came from, and its step times; the comparison table beside
//! it gives each run's lane margin, maxima per axle, steer jerk and step time.

use crate::suite_common;

use suite_common::{fresh_dir, run_suite};

#[test]
fn the_leaderboard_counts_each_controllers_passed_runs_and_names_its_worst_margin() {
    let dir = fresh_dir("leaderboard");
    let root = env!("CARGO_MANIFEST_DIR");
    // Stanley twice (a straight it holds, a 25 m circle at 70 km/h no tyre holds), pure pursuit
    // once on the straight.
    let suite = format!(
        r#"{{
        "name": "leaderboard",
        "defaults": {{ "vehicle": "{root}/vehicles/tractor_4x2.json", "tags": ["controllers"],
                      "speed": {{ "type": "constant", "kmh": 70 }}, "end_station_m": 300 }},
        "scenarios": [
            {{ "name": "straight", "road": "straight", "initial_offset_m": 0.3,
               "controllers": [{{ "controller": {{ "type": "stanley" }} }},
                               {{ "controller": {{ "type": "pure_pursuit" }} }}] }},
            {{ "name": "circle", "road": "circle_r25",
               "controllers": [{{ "controller": {{ "type": "stanley" }} }}] }}
        ],
        "report": {{ "controller_comparison": true, "run_plots": false }}
    }}"#
    );
    let file = dir.join("suite.json");
    std::fs::write(&file, suite).unwrap();
    let out = dir.join("out");
    let status = run_suite(&file, &out, 1).status;
    assert_eq!(status.code(), Some(2), "the circle run fails");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let row = |controller: &str| {
        report
            .lines()
            .find(|l| l.starts_with(&format!("| {controller} | ")))
            .unwrap_or_else(|| panic!("no leaderboard row for {controller}:\n{report}"))
            .split(" | ")
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let stanley = row("stanley");
    assert_eq!(stanley[1], "1 / 2", "{stanley:?}");
    let margin: f64 = stanley[2].parse().unwrap();
    assert!(margin < 0.0, "the circle run left the lane: {stanley:?}");
    assert_eq!(stanley[3], "circle_stanley");
    let pursuit = row("pure_pursuit");
    assert_eq!(pursuit[1], "1 / 1", "{pursuit:?}");
    assert!(pursuit[2].parse::<f64>().unwrap() > 0.0, "{pursuit:?}");
    let (p50, p99) = pursuit[4].trim_end_matches(" |").split_once(" / ").unwrap();
    let (p50, p99): (f64, f64) = (p50.parse().unwrap(), p99.parse().unwrap());
    assert!(p50 > 0.0 && p99 >= p50, "{pursuit:?}");
    assert!(
        report.contains(
            "| margin | max \\|a_y\\| | steer rate | steer jerk | step p50 / p99 | status |"
        ),
        "{report}"
    );
}
