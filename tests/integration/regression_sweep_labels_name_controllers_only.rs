//! A sweep's `labels` used to become every run's controller name, whatever the swept field: the
//! robustness pass-rate table then listed friction levels ("wet0.5", "ice0.2_patch") as
//! controllers. Only a sweep over the controller names a controller variant now.

use std::path::Path;

use truckbench::sim::Suite;

fn labels_of(field: &str, values: &str) -> Vec<(String, Option<String>)> {
    let text = format!(
        r#"{{
        "name": "labels",
        "description": "",
        "defaults": {{ "road": "straight", "vehicle": "vehicles/tractor_4x2.json",
                      "controller": {{ "type": "clothoid" }},
                      "speed": {{ "type": "constant", "kmh": 60 }},
                      "disturbances": {{}} }},
        "scenarios": [{{ "name": "s", "sweep": {{ "field": "{field}", "values": {values},
                         "labels": ["first", "second"], "name_suffix": "_{{}}" }} }}]
    }}"#
    );
    let suite = Suite::parse(&text, Path::new("labels.json"), Path::new(".")).unwrap();
    suite
        .scenarios
        .into_iter()
        .map(|s| (s.name, s.label))
        .collect()
}

#[test]
fn labels_of_a_disturbance_sweep_name_the_runs_but_not_the_controller() {
    let runs = labels_of(
        "disturbances.friction_zones",
        r#"[[{"station_from_m": 0, "station_to_m": 100, "mu": 0.5}], []]"#,
    );
    assert_eq!(
        runs,
        [
            ("s_first".to_string(), None),
            ("s_second".to_string(), None)
        ]
    );
}

#[test]
fn labels_of_a_controller_sweep_name_the_controller_variant() {
    for field in ["controller", "controller.preview_s"] {
        let values = if field == "controller" {
            r#"[{"type": "clothoid"}, {"type": "stanley"}]"#
        } else {
            "[0.1, 0.2]"
        };
        let runs = labels_of(field, values);
        assert_eq!(runs[0].1.as_deref(), Some("first"), "{field}");
        assert_eq!(runs[1].1.as_deref(), Some("second"), "{field}");
    }
}
