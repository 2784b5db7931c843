//! Argument definitions and dispatch. Each subcommand lives in its own file.

mod solve;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Stationary shapes of axisymmetric lipid vesicles (Helfrich bending energy, fixed area,
/// pole forces), by multiple shooting from log-corrected pole series.
#[derive(Debug, Parser)]
#[command(name = "spindle", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Solve one shape from a TOML config (without one: the free prolate at nu = 0.90).
    Solve(SolveArgs),
}

/// Arguments of `spindle solve`.
#[derive(Debug, clap::Args)]
pub struct SolveArgs {
    /// The run's TOML config; see README.md ("Config reference").
    pub config: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the human summary.
    #[arg(long)]
    pub json: bool,
    /// Also write summary.json and contour.csv into this directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Solve(args) => solve::run(&args),
    }
}
