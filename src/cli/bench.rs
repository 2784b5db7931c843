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
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::bench::FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let cases = bench::cases(args.quick);
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new((cases.len() * (TOLERANCES.len() + 1)) as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed} {msg}")
            .expect("a valid template"),
    );
    let one_shot = bench::one_shot_seconds(if args.quick { 200 } else { 1000 });
    let mut points: Vec<BenchPoint> = Vec::new();
    for case in &cases {
        bar.set_message(format!("{}: reference", case.name));
        let reference = bench::reference(case);
        bar.inc(1);
        for &tolerance in &TOLERANCES {
            bar.set_message(format!("{}: tolerance {tolerance:e}", case.name));
            points.push(bench::measure(case, tolerance, repeats, reference.as_ref()));
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    if let Some(dir) = &args.out {
        signals::writing(|| output::write_set(dir, &output::bench::files(&points, one_shot)))?;
    } else {
        signals::nothing_to_write();
    }
    let text = if args.json {
        serde_json::to_string(&output::bench::rows(&points, one_shot)).context("serialising")?
            + "\n"
    } else {
        table(&points, one_shot, repeats)
    };
    let failed: Vec<String> = points
        .iter()
        .filter(|p| !p.converged)
        .map(|p| format!("{} at {:e}", p.case, p.tolerance))
        .collect();
    let code = if failed.is_empty() {
        exit::OK
    } else {
        exit::NUMERICS
    };
    let delivered = deliver(&text, code, args.out.is_some())?;
    if !failed.is_empty() {
        super::warn(&format!("not converged: {}", failed.join(", ")));
    }
    Ok(delivered)
}

fn table(points: &[BenchPoint], one_shot: f64, repeats: usize) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "spindle bench: median of {repeats} solves per point; one plain pole-to-equator shot of the free prolate (nu = 0.90, 1e-10) takes {:.2} us",
        one_shot * 1e6
    );
    let _ = writeln!(
        s,
        "{:<22} {:>9} {:>11} {:>8} {:>10} {:>6} {:>10}  worst",
        "case", "tolerance", "seconds", "shots", "rhs evals", "iters", "error"
    );
    for p in points {
        let _ = writeln!(
            s,
            "{:<22} {:>9.0e} {:>11.3e} {:>8.1} {:>10} {:>6} {:>10}  {}",
            p.case,
            p.tolerance,
            p.seconds,
            p.seconds / one_shot,
            p.rhs_evaluations,
            p.iterations,
            p.error
                .map(|e| format!("{e:.2e}"))
                .unwrap_or_else(|| if p.converged {
                    "-".into()
                } else {
                    "failed".into()
                }),
            p.worst.as_deref().unwrap_or("")
        );
    }
    s
}

/// `spindle bench --hard`: each hard case solved once from its config, then the basin.
fn hard(args: &BenchArgs) -> anyhow::Result<ExitCode> {
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::bench::HARD_FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let cases = bench::hard_cases();
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(cases.len() as u64 + 1)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let results: Vec<bench::HardResult> = cases
        .iter()
        .map(|c| {
            bar.set_message(c.name);
            let r = bench::hard(c);
            bar.inc(1);
            r
        })
        .collect();
    let basin = bench::basin();
    bar.finish_and_clear();
    if let Some(dir) = &args.out {
        signals::writing(|| output::write_set(dir, &output::bench::hard_files(&results, &basin)))?;
    } else {
        signals::nothing_to_write();
    }
    let text = if args.json {
        serde_json::to_string(&serde_json::json!({ "cases": results, "basin": basin }))
            .context("serialising")?
            + "\n"
    } else {
        output::bench::hard_table(&results, &basin)
    };
    let failed: Vec<&str> = results
        .iter()
        .filter(|r| !r.converged)
        .map(|r| r.case.as_str())
        .collect();
    let code = if failed.is_empty() {
        exit::OK
    } else {
        exit::NUMERICS
    };
    let delivered = deliver(&text, code, args.out.is_some())?;
    if !failed.is_empty() {
        super::warn(&format!("not converged: {}", failed.join(", ")));
    }
    Ok(delivered)
}
