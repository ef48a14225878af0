//! The `truckbench` command line: argument parsing and dispatch only; the work lives in the library.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};
use truckbench::lut;

#[derive(Parser)]
#[command(
    name = "truckbench",
    version,
    about = "Benchmark harness for autonomous-truck lateral control"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the version and the physics build (f64 rapier) in use.
    Info,
    /// Run the vehicle-plant validation manoeuvres against closed forms; non-zero exit on failure.
    Validate {
        /// Print the checks as JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Directory holding tractor_4x2.json and tractor_semitrailer.json.
        #[arg(long, default_value = "vehicles")]
        vehicles_dir: std::path::PathBuf,
    },
    /// Curvature-to-steer lookup tables per tracking point (steady-state runs on the flat pad).
    Lut {
        #[command(subcommand)]
        command: LutCommand,
    },
}

#[derive(Subcommand)]
enum LutCommand {
    /// Run the constant-speed, constant-steer grid and write the table.
    Build {
        /// Vehicle parameter file (vehicles/<v>.json).
        #[arg(long)]
        vehicle: PathBuf,
        /// Output table; default: the vehicle path with .lut.json.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Speeds in km/h, comma-separated (default 10–100 every 10, plus 75 and 89).
        #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = lut::DEFAULT_SPEEDS_KMH)]
        speeds: Vec<f64>,
        /// Road-wheel steer angles in degrees, positive side, comma-separated.
        #[arg(long, value_delimiter = ',', num_args = 1.., default_values_t = lut::DEFAULT_STEER_DEG)]
        steer: Vec<f64>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Plot steer angle against curvature per tracking point and speed (the paper's Figure 5).
    Plot {
        /// Table file (vehicles/<v>.lut.json).
        file: PathBuf,
        #[arg(long)]
        out: PathBuf,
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
        Command::Validate { json, vehicles_dir } => {
            let checks = truckbench::vehicle::validate::run_all(&vehicles_dir)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&checks)?);
            } else {
                print!("{}", truckbench::vehicle::validate::format_table(&checks));
            }
            let failed = checks.iter().filter(|c| !c.pass).count();
            if failed > 0 {
                anyhow::bail!("{failed} of {} validation checks failed", checks.len());
            }
        }
        Command::Lut {
            command:
                LutCommand::Build {
                    vehicle,
                    out,
                    speeds,
                    steer,
                    jobs,
                },
        } => {
            let opts = lut::BuildOptions {
                vehicle,
                out,
                speeds_kmh: speeds,
                steer_deg: steer,
                jobs,
                progress: true,
                procedure: lut::Procedure::default(),
            };
            println!("{}", lut::build_table(&opts)?);
        }
        Command::Lut {
            command: LutCommand::Plot { file, out },
        } => lut::plot_table(&lut::LutTable::load(&file)?, &out)?,
    }
    Ok(())
}
