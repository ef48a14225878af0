//! Writes `<out>/synthetic_arc.rrd` from the synthetic test trace (two controllers, one with a
//! trailer), for looking at the layout in the viewer or for `scripts/check_recording.py`
//! without running a simulation: `cargo run --release --example record_synthetic -- OUT_DIR`.

#[path = "../tests/integration/common/synthetic_trace.rs"]
mod synthetic_trace;

use std::path::PathBuf;

use anyhow::{Context, Result};
use synthetic_trace as synth;
use truckbench::record::{Recorder, RerunMode};
use truckbench::road::mesh::{MeshOptions, RoadMesh};

fn main() -> Result<()> {
    let out: PathBuf = std::env::args_os()
        .nth(1)
        .context("usage: record_synthetic OUT_DIR")?
        .into();
    let road = synth::arc_road(400.0, 1_400.0);
    let mesh = RoadMesh::build(&road, &MeshOptions::default())?;
    let mut rec = Recorder::open(&RerunMode::Save, &out, "synthetic_arc")?
        .context("save mode always records")?;
    rec.log_road(&road, &mesh)?;
    rec.log_run(
        "clothoid",
        &synth::trace(&road, 6_000, true),
        &synth::boxes(true),
        &road,
    )?;
    rec.log_run(
        "pure_pursuit",
        &synth::trace(&road, 6_000, false),
        &synth::boxes(false),
        &road,
    )?;
    let path = rec.finish()?.context("save mode writes a file")?;
    println!("{}", path.display());
    Ok(())
}
