//! The `truckbench` command line: argument parsing and dispatch only; the work lives in the library.

use anyhow::Result;
use clap::{Parser, Subcommand};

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
    }
    Ok(())
}
