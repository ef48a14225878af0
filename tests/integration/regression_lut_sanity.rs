//! A curvature-to-steer table is what `lut build` measured: a content hash catches later edits,
//! and a table whose clean curvature falls as steer rises (a hand edit that rolled the truck
//! over) is refused; `--lut` with a controller that ignores tables is an error, not silence.

use crate::cli;

use std::path::Path;

use cli::{run_args, scratch, truckbench};
use truckbench::lut::LutTable;

fn shipped_table() -> LutTable {
    LutTable::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/tractor_4x2.lut.json"))
        .unwrap()
}

#[test]
fn a_saved_table_carries_its_content_hash_and_an_edit_after_saving_is_refused() {
    let dir = scratch("lut_hash");
    let path = dir.join("t.lut.json");
    shipped_table().save(&path).unwrap();
    let saved = LutTable::load(&path).expect("a saved table loads");
    assert!(saved.content_sha256.is_some());

    let text = std::fs::read_to_string(&path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["rows"][0]["speed_mps"] = (v["rows"][0]["speed_mps"].as_f64().unwrap() * 0.99).into();
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let err = LutTable::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("content_sha256 does not match") && err.contains("t.lut.json"),
        "{err}"
    );
}

#[test]
fn a_table_whose_curvature_falls_as_steer_rises_is_refused_naming_the_cell() {
    let dir = scratch("lut_monotone");
    let path = dir.join("t.lut.json");
    let mut t = shipped_table();
    // A table without a content hash (older or third-party): the physical check must catch it.
    t.content_sha256 = None;
    let k0 = t.rows[2].cells[0].points[0].curvature_1pm.unwrap();
    t.rows[2].cells[1].points[0].curvature_1pm = Some(0.5 * k0);
    std::fs::write(&path, serde_json::to_string_pretty(&t).unwrap()).unwrap();
    let err = LutTable::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("rows[2].cells[1].points[0]") && err.contains("rises with steer"),
        "{err}"
    );
}

#[test]
fn lut_with_a_controller_that_ignores_tables_is_an_error() {
    let dir = scratch("lut_ignored");
    let out = dir.display().to_string();
    let mut args = run_args("straight", "80", &out);
    args.extend(["--lut", "vehicles/tractor_4x2.lut.json"]);
    truckbench(&args).assert_refused(
        "--lut with pure pursuit",
        &["--lut", "does not use a curvature-to-steer table"],
    );
}
