//! `truckbench run --controller clothoid` used the kinematic map although the vehicle ships a
//! LUT: the CLI default was not the paper's controller.

use truckbench::runner::single_run_suite;

#[test]
fn run_clothoid_uses_the_vehicles_lut_and_names_it() {
    let suite = single_run_suite(
        "straight",
        "vehicles/tractor_4x2.json",
        "clothoid",
        "80",
        None,
    )
    .unwrap();
    let scn = &suite.scenarios[0];
    assert!(scn.controller.uses_lut(), "{:?}", scn.controller);
    let lut = scn.lut.as_deref().unwrap_or_default();
    assert!(lut.ends_with("tractor_4x2.lut.json"), "{lut}");
    let label = scn.label.as_deref().unwrap_or_default();
    assert!(
        label.contains("LUT") && label.contains("tractor_4x2.lut.json"),
        "{label}"
    );
    assert!(suite.description.contains("LUT"), "{}", suite.description);
}

#[test]
fn run_clothoid_without_a_lut_file_says_kinematic() {
    let dir = std::env::temp_dir().join("truckbench_run_no_lut");
    std::fs::create_dir_all(&dir).unwrap();
    let vehicle = dir.join("tractor_4x2.json");
    std::fs::copy("vehicles/tractor_4x2.json", &vehicle).unwrap();
    let suite = single_run_suite(
        "straight",
        vehicle.to_str().unwrap(),
        "clothoid",
        "80",
        None,
    )
    .unwrap();
    let scn = &suite.scenarios[0];
    assert!(!scn.controller.uses_lut() && scn.lut.is_none());
    assert!(
        scn.label
            .as_deref()
            .is_some_and(|l| l.contains("kinematic")),
        "{:?}",
        scn.label
    );
}
