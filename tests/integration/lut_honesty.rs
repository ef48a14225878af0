//! Honesty check: rebuilding cells of each committed table reproduces the stored curvature, so a
//! table gone stale after a physics or vehicle change fails CI (rebuild with the table's `command`).

use std::path::{Path, PathBuf};

use truckbench::lut::{LutTable, build_cell};
use truckbench::vehicle::{PlantConfig, VehicleParams};

fn path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("vehicles")
        .join(name)
}

fn check(vehicle: &str) {
    let vehicle_file = path(&format!("{vehicle}.json"));
    let table =
        LutTable::load_for_vehicle(&path(&format!("{vehicle}.lut.json")), &vehicle_file).unwrap();
    let params = VehicleParams::from_file(&vehicle_file).unwrap();
    let cfg = PlantConfig::default();
    assert_eq!(
        table.plant_config,
        serde_json::to_value(&cfg).unwrap(),
        "plant defaults changed: rebuild with `{}`",
        table.command
    );
    let n = table.rows.len();
    // Low speed mid steer, mid speed smallest steer, top speed largest steer below the envelope.
    let picks = [
        (0, table.rows[0].cells.len() / 2),
        (n / 2, 0),
        (n - 1, table.rows[n - 1].cells.len() - 2),
    ];
    for (r, c) in picks {
        let row = &table.rows[r];
        let stored = &row.cells[c];
        let fresh = build_cell(
            &params,
            &cfg,
            &table.procedure,
            row.speed_mps,
            stored.steer_rad,
        )
        .unwrap();
        assert_eq!(
            fresh.flags, stored.flags,
            "{vehicle} cell ({r}, {c}): flags moved; rebuild with `{}`",
            table.command
        );
        for (i, (a, b)) in stored.points.iter().zip(&fresh.points).enumerate() {
            let (ka, kb) = (a.curvature_1pm.unwrap(), b.curvature_1pm.unwrap());
            let rel = (kb - ka).abs() / ka.abs();
            assert!(
                rel < 5e-3,
                "{vehicle} {} at {:.0} km/h, {:.2}°: stored κ {ka:.6e}, rebuilt {kb:.6e} ({:.2} %); the table is stale, rebuild with `{}`",
                table.points[i].name,
                row.speed_mps * 3.6,
                stored.steer_rad.to_degrees(),
                rel * 100.0,
                table.command
            );
        }
    }
}

#[test]
fn rebuilt_tractor_cells_reproduce_the_committed_table() {
    check("tractor_4x2");
}

#[test]
fn rebuilt_tractor_semitrailer_cells_reproduce_the_committed_table() {
    check("tractor_semitrailer");
}
