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
    }
    Ok(())
}
