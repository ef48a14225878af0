//! Adding the crosswind block (`aero.side`, `trailer.aero_side`) to the vehicle parameters must
//! not change the parameter hash of vehicle files that leave it at its default: the shipped
//! curvature-to-steer tables were refused as stale when the new fields were serialised.

use std::path::Path;
use truckbench::lut::LutMap;

#[test]
fn shipped_tables_still_match_their_vehicle_files() {
    for v in ["tractor_4x2", "tractor_semitrailer"] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles");
        let vehicle = dir.join(format!("{v}.json"));
        let table = dir.join(format!("{v}.lut.json"));
        if let Err(e) = LutMap::load(&table, &vehicle) {
            panic!("{v}: {e}");
        }
    }
}
