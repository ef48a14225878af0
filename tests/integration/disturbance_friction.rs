//! Friction zones: the wheels' rays read μ from the triangle they hit, so a low-μ patch or a
//! μ-split acts exactly where the scenario puts it.

use crate::support;

use truckbench::road::mesh::{FrictionZone, MeshOptions, RoadMesh, ZoneSide};
use truckbench::road::shipped;
use truckbench::sim::{Prepared, RunOutput, Scenario};

fn circle_run(zones: serde_json::Value) -> RunOutput {
    support::half_circle_run(serde_json::json!({ "friction_zones": zones }), 25.0)
}

#[test]
fn an_ice_patch_on_a_curve_makes_the_combination_slide_out_where_dry_road_holds() {
    let dry = circle_run(serde_json::json!([]));
    assert!(dry.failures.is_empty(), "{:?}", dry.failures);
    // Ice from 150 m on: the truck reaches it after ~9 s and cannot hold 0.14 g on μ = 0.1.
    let ice = circle_run(serde_json::json!([
        { "station_from_m": 150.0, "station_to_m": 10000.0, "mu": 0.1 }
    ]));
    assert!(!ice.failures.is_empty(), "held 0.14 g on ice");
    let first = ice
        .trace
        .events
        .iter()
        .map(|e| e.station_m)
        .chain(
            ice.metrics
                .iter()
                .flat_map(|m| m.lane_departures.iter().map(|d| d.station_m)),
        )
        .fold(f64::INFINITY, f64::min);
    assert!(first > 150.0, "failed at {first} m, before the ice");
    // Wet asphalt (0.5) still holds 0.14 g.
    let wet = circle_run(serde_json::json!([
        { "station_from_m": 150.0, "station_to_m": 10000.0, "mu": 0.5 }
    ]));
    assert!(wet.failures.is_empty(), "{:?}", wet.failures);
}

#[test]
fn a_mu_split_zone_covers_one_side_of_the_centreline_and_later_zones_win() {
    let road = shipped("straight").unwrap();
    let mesh = RoadMesh::build(&road, &MeshOptions::default()).unwrap();
    let zones = [
        FrictionZone {
            station_from_m: 100.0,
            station_to_m: 200.0,
            mu: 0.2,
            side: ZoneSide::Right,
        },
        FrictionZone {
            station_from_m: 150.0,
            station_to_m: 160.0,
            mu: 0.5,
            side: ZoneSide::Both,
        },
    ];
    let field = mesh.friction_field(&zones).unwrap();
    let all: Vec<f64> = field.iter().flatten().copied().collect();
    assert_eq!(all.len(), mesh.triangles().len());
    let count = |mu: f64| all.iter().filter(|&&m| m == mu).count();
    // Rows every 2 m: the right half of 100-200 m minus 150-160 m is ice, 150-160 m wet.
    assert!(count(0.2) > 0 && count(0.5) > 0 && count(0.85) > count(0.2));
    let per_row = all.len() as f64 / (road.length_m() / 2.0);
    let ice_rows = count(0.2) as f64 / (0.5 * per_row);
    assert!((ice_rows - 45.0).abs() <= 1.0, "{ice_rows} rows of ice");
    // No zones: every triangle keeps the surface's friction.
    assert!(
        mesh.friction_field(&[])
            .unwrap()
            .iter()
            .flatten()
            .all(|&m| m == 0.85)
    );
}

#[test]
fn bad_friction_zones_are_refused_naming_the_field() {
    for (zones, field) in [
        (
            serde_json::json!([{ "station_from_m": 10.0, "station_to_m": 5.0, "mu": 0.2 }]),
            "friction_zones[0].station_to_m",
        ),
        (
            serde_json::json!([{ "station_from_m": 0.0, "station_to_m": 5.0, "mu": 0.0 }]),
            "friction_zones[0].mu",
        ),
        (
            serde_json::json!([
                { "station_from_m": 0.0, "station_to_m": 5.0, "mu": 0.3 },
                { "station_from_m": -1.0, "station_to_m": 5.0, "mu": 0.3 }
            ]),
            "friction_zones[1].station_from_m",
        ),
    ] {
        let v = serde_json::json!({
            "name": "bad_friction",
            "road": "straight",
            "vehicle": "vehicles/tractor_4x2.json",
            "controller": { "type": "pure_pursuit" },
            "speed": { "type": "constant", "kmh": 30 },
            "disturbances": { "friction_zones": zones }
        });
        let scn: Scenario = serde_json::from_value(v).unwrap();
        let e = Prepared::new(&scn).err().expect("accepted").to_string();
        assert!(e.contains(field), "{e}");
    }
}
