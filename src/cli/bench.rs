//! `spindle bench`: the work-precision study, as a table or JSON, optionally written to a
//! directory with its diagram.

use super::{BenchArgs, deliver, exit, signals};
use anyhow::Context;
use spindle::bench::{self, BenchPoint, TOLERANCES};
use spindle::output;
use std::io::IsTerminal;
use std::process::ExitCode;

pub fn run(args: &BenchArgs) -> anyhow::Result<ExitCode> {
    if args.hard {
        return hard(args);
    }
    let repeats = args.repeats.unwrap_or(if args.quick { 3 } else { 5 });
    if repeats == 0 {
        anyhow::bail!("--repeats 0: give at least one solve per point");
    }
    if let Some(k) = args.integrator_factor
        && !(k > 0.0 && k <= 1.0)
    {
        anyhow::bail!(
            "--integrator-factor {k}: give a factor in (0, 1] (0.1 is spindle's own; above 1 Newton's residual cannot reach the tolerance)"
        );
    }
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::bench::FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let cases = bench::cases(args.quick);
    let bar = progress(cases.len() * (TOLERANCES.len() + 1));
    let one_shot = bench::one_shot_seconds(if args.quick { 200 } else { 1000 });
    let unit = bench::UnitShot::new();
    let mut points: Vec<BenchPoint> = Vec::new();
    for case in &cases {
        bar.set_message(format!("{}: reference", case.name));
        let reference = bench::reference(case);
        bar.inc(1);
        for &tolerance in &TOLERANCES {
            bar.set_message(format!("{}: tolerance {tolerance:e}", case.name));
            let mut case = case.clone();
            case.run.solver.integrator_tolerance = args
                .integrator_factor
                .map(|k| bench::integrator_tolerance(k, tolerance));
            points.push(bench::measure(
                &case,
                tolerance,
                repeats,
                reference.as_ref(),
                &unit,
            ));
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let text = if args.json {
        serde_json::to_string(&output::bench::rows(&points, one_shot)).context("serialising")?
            + "\n"
    } else {
        let factor = args.integrator_factor.map_or(String::new(), |k| {
            format!("integrator tolerance: {k} x the tolerance (at least 1e-14)\n")
        });
        factor + &output::bench::table(&points, one_shot, repeats)
    };
    let failed = points
        .iter()
        .filter(|p| !p.converged)
        .map(|p| format!("{} at {:e}", p.case, p.tolerance))
        .collect();
    finish(args, output::bench::files(&points, one_shot), &text, failed)
}

/// Writes `set` if `--out` asked for it, prints `text`, and exits `1` (naming them) if any
/// of `failed` did not converge.
fn finish(
    args: &BenchArgs,
    set: output::FileSet,
    text: &str,
    failed: Vec<String>,
) -> anyhow::Result<ExitCode> {
    if let Some(dir) = &args.out {
        signals::writing(|| output::write_set(dir, &set))?;
    } else {
        signals::nothing_to_write();
    }
    let code = if failed.is_empty() {
        exit::OK
    } else {
        exit::NUMERICS
    };
    let delivered = deliver(text, code, args.out.is_some())?;
    if !failed.is_empty() {
        super::warn(&format!("not converged: {}", failed.join(", ")));
    }
    Ok(delivered)
}

/// A progress bar of `len` steps on a terminal's stderr, else a hidden one.
fn progress(len: usize) -> indicatif::ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(len as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed} {msg}")
            .expect("a valid template"),
    );
    bar
}

/// `spindle bench --hard`: each hard case solved once from its config, then the basin.
fn hard(args: &BenchArgs) -> anyhow::Result<ExitCode> {
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::bench::HARD_FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let cases = bench::hard_cases();
    // (the hard cases, then the basin)
    let bar = progress(cases.len() + 1);
    let results: Vec<bench::HardResult> = cases
        .iter()
        .map(|c| {
            bar.set_message(c.name);
            let r = bench::hard(c);
            bar.inc(1);
            r
        })
        .collect();
    bar.set_message("basin of attraction");
    let basin = bench::basin();
    bar.inc(1);
    bar.finish_and_clear();
    let text = if args.json {
        serde_json::to_string(&serde_json::json!({ "cases": results, "basin": basin }))
            .context("serialising")?
            + "\n"
    } else {
        output::bench::hard_table(&results, &basin)
    };
    let failed = results
        .iter()
        .filter(|r| !r.converged)
        .map(|r| r.case.clone())
        .collect();
    finish(
        args,
        output::bench::hard_files(&results, &basin),
        &text,
        failed,
    )
}
