//! Argument definitions and dispatch. Each subcommand lives in its own file.

mod branch;
mod solve;
mod validate;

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
    /// Follow a branch from a config's shape by continuation (its [branch] table).
    Branch(BranchArgs),
    /// Check the paper's Table 1, the prolate family and the force relation in one run.
    Validate(ValidateArgs),
}

/// Arguments of `spindle validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Print one JSON object ({"checks": [...]}) on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write REPORT.md and its figures into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Arguments of `spindle branch`.
#[derive(Debug, clap::Args)]
pub struct BranchArgs {
    /// The TOML config, with a [branch] table; see README.md ("spindle branch").
    pub config: PathBuf,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write branch.csv, folds.csv, branch.json and branch.svg into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// With --out: the contours of N points spread along the branch and of every stop.
    #[arg(long, value_name = "N")]
    pub contours: Option<usize>,
    /// The quantity branch.svg draws against the parameter (default: energy).
    #[arg(long, value_name = "QUANTITY")]
    pub plot: Option<String>,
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
        Command::Branch(args) => branch::run(&args),
        Command::Validate(args) => validate::run(&args),
    }
}

/// Writes `text` to stdout. A closed pipe (`spindle solve | head -1`) is not an error: the
/// reader has what it wanted. Any other failure (a full disk) is.
fn print(text: &str) -> anyhow::Result<()> {
    use anyhow::Context;
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(e).context("cannot write to standard output")
        }
        _ => Ok(()),
    }
}

/// A warning on stderr, written so that a closed stderr is no panic.
fn warn(message: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "spindle: warning: {message}");
}
