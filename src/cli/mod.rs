//! Argument definitions and dispatch. Each subcommand lives in its own file.

mod bench;
mod branch;
mod check;
mod crossval;
mod map;
mod pole;
mod signals;
mod solve;
mod spectral;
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
    /// The spindle map (the paper's Section IV): branches from free prolates, classified.
    Map(MapArgs),
    /// Join the --out directories of a map's shards into the files of the whole map.
    Merge(MergeArgs),
    /// Work against precision: built-in cases over tolerances 1e-4 .. 1e-12.
    Bench(BenchArgs),
    /// Check another solver's contour (a CSV of r, z and optionally s): is it stationary?
    Check(CheckArgs),
    /// The series at each pole of a config's solved shape against the integrated solution.
    Pole(PoleArgs),
    /// Solve one shape by Chebyshev collocation (the independent solver; [spectral] nodes).
    Spectral(SpectralArgs),
    /// One scene by shooting and by collocation, side by side, with the error against N.
    Crossval(CrossvalArgs),
}

/// Arguments of `spindle check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The contour: a CSV with a header naming the columns r, z and optionally s (other
    /// columns ignored), from pole to pole in either order.
    pub contour: PathBuf,
    /// Divide the contour's lengths by this (its l_c in the file's units); default: the
    /// l_c = sqrt(A / 4 pi) of its measured area.
    #[arg(long, value_name = "X")]
    pub scale: Option<f64>,
    /// Spontaneous curvature of the re-solve (in 1/l_c after scaling).
    #[arg(
        long,
        value_name = "C0",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub c0: f64,
    /// Print one JSON object on stdout instead of the report.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `spindle pole`.
#[derive(Debug, clap::Args)]
pub struct PoleArgs {
    /// The run's TOML config; see README.md ("spindle pole").
    pub config: PathBuf,
    /// Print one JSON object ({"config", "poles": [...]}) instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Also write pole.csv, pole.svg and pole.json into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The series order (odd, 1 ..= 5) whose error the table shows (default 1, whose error
    /// stands above the reference's floor over most of 1e-4 .. 1e-1).
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub order: usize,
}

/// Arguments of `spindle spectral`.
#[derive(Debug, clap::Args)]
pub struct SpectralArgs {
    /// The TOML config (a scene, as for `spindle solve`, with an optional [spectral] table).
    pub config: PathBuf,
    /// Print one JSON object (the keys of `spindle solve --json`) instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Also write summary.json, contour.csv and shape.svg into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Where Newton starts: "prolate" or "oblate" (a spheroid; default: the config's
    /// shape.family) or "shooting" (the shooting solver's shape of the same config).
    #[arg(long, value_name = "START")]
    pub start: Option<String>,
}

/// Arguments of `spindle crossval`.
#[derive(Debug, clap::Args)]
pub struct CrossvalArgs {
    /// The TOML config (a scene, as for `spindle solve`, with an optional [spectral] table).
    pub config: PathBuf,
    /// Print one JSON object instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Also write crossval.csv (error against N), crossval.svg and crossval.json here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Where the spectral Newton starts: "shooting" (default: the shooting shape),
    /// "prolate" or "oblate" (a spheroid: an independent start).
    #[arg(long, value_name = "START")]
    pub start: Option<String>,
}

/// Arguments of `spindle bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Two cases (the free prolate and Table 1 row c) and fewer repeats: under 20 s.
    #[arg(long)]
    pub quick: bool,
    /// Print the rows as JSON ([{"case", "tolerance", "seconds", ...}, ...]).
    #[arg(long)]
    pub json: bool,
    /// Also write work_precision.csv, work_precision.svg and bench.json here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Solves per point (the median is reported; default 5, with --quick 3).
    #[arg(long, value_name = "N")]
    pub repeats: Option<usize>,
    /// Run the integrator at K times each point's tolerance (solver.integrator_tolerance,
    /// K in (0, 1], at least 1e-14) instead of spindle's tenth: what its accuracy buys.
    #[arg(
        long,
        value_name = "K",
        conflicts_with = "hard",
        allow_hyphen_values = true
    )]
    pub integrator_factor: Option<f64>,
    /// Instead: the hard cases of shooting (tethers, near self-contact, the sphere's
    /// bifurcation, large C0 and force), and the basin of attraction of the free prolate.
    #[arg(long, conflicts_with = "quick")]
    pub hard: bool,
}

/// Arguments of `spindle map`.
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// The TOML config, with a [map] table; see README.md ("spindle map").
    pub config: PathBuf,
    /// Print the map's index (its summary, jobs and config) as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write map.csv, boundaries.csv, map.json, the figures and contours here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Compute only the K-th of N disjoint parts of the map (1 <= K <= N); join the parts
    /// with `spindle merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Threads (default: every core); the output is the same for any number.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// Arguments of `spindle merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The --out directories of every shard of one map, each once.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the merged map goes.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Print the merged index as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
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
        Command::Map(args) => map::run(&args),
        Command::Merge(args) => map::merge(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Check(args) => check::run(&args),
        Command::Pole(args) => pole::run(&args),
        Command::Spectral(args) => spectral::run(&args),
        Command::Crossval(args) => crossval::run(&args),
    }
}

/// The exit codes. The rule: the code says what happened to the computation (0, 1, 3, or
/// `128 + signal` when stopped), unless the input was unusable or the result could not be
/// delivered at all (2). A result that reached its files is delivered even if stdout fails
/// (that is warned about); a result that failed keeps its code whatever happens to stdout.
pub mod exit {
    /// Converged; every arm of a branch reached its target; every check passed.
    pub const OK: u8 = 0;
    /// The numerics did not get there: not converged, an arm that ended before its target,
    /// a failed check.
    pub const NUMERICS: u8 = 1;
    /// Unusable input (config, arguments, `guess.from`, `--out`), or a result that could not
    /// be delivered (its files not written, or stdout failing when it was the only output).
    pub const INPUT: u8 = 2;
    /// Converged to a shape that touches itself.
    pub const SELF_CONTACT: u8 = 3;
}

/// Prints the result `text` and returns `code`, by the rule of [`exit`]: a failure to print
/// is an error (exit 2) only for a successful result that went nowhere else (`in_files`
/// false); otherwise it is warned about and `code` stands.
fn deliver(text: &str, code: u8, in_files: bool) -> anyhow::Result<ExitCode> {
    match print(text) {
        Ok(()) => Ok(ExitCode::from(code)),
        Err(e) if in_files || code != exit::OK => {
            warn(&format!("{e:#}"));
            Ok(ExitCode::from(code))
        }
        Err(e) => Err(e),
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
fn warn(text: &str) {
    message(&format!("warning: {text}"));
}

/// A line on stderr after `spindle: `, written so that a closed stderr is no panic.
fn message(text: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "spindle: {text}");
}
