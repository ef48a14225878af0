//! The `truckbench` command line: argument parsing and dispatch only; the work lives in the library.

use anyhow::Result;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "truckbench", version, about = "Benchmark harness for autonomous-truck lateral control")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the version and the physics build (f64 rapier) in use.
    Info,
    /// Road files and shipped roads.
    Road {
        #[command(subcommand)]
        cmd: RoadCommand,
    },
}

#[derive(Subcommand)]
enum RoadCommand {
    /// Length, minimum radius, turning, grade, superelevation, height range and attribution.
    Inspect {
        /// A .csv / .json road file, or a shipped road name (e.g. i84_cabbage_hill_wb).
        road: String,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
        /// Also write the resampled centreline (0.5 m nodes) in the shared CSV layout.
        #[arg(long, value_name = "OUT")]
        export_csv: Option<std::path::PathBuf>,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Info => {
            println!(
                "truckbench {} (rapier3d-f64 0.36, f64 physics)",
                env!("CARGO_PKG_VERSION")
            );
        }
        Command::Road {
            cmd:
                RoadCommand::Inspect {
                    road,
                    json,
                    export_csv,
                },
        } => print!(
            "{}",
            truckbench::road::inspect::inspect(&road, json, export_csv.as_deref())?
        ),
    }
    Ok(())
}
