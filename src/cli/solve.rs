//! `spindle solve`: one shape, printed as a summary or JSON, optionally written to a directory.

use super::SolveArgs;
use anyhow::Context;
use spindle::config;
use spindle::output;
use spindle::scene::{Quantity, Symmetry};
use spindle::solve::{Run, SolveReport, solve};
use std::process::ExitCode;

/// Exit code of a solve that did not converge.
const NOT_CONVERGED: u8 = 1;

pub fn run(args: &SolveArgs) -> anyhow::Result<ExitCode> {
    let run = match &args.config {
        Some(path) => config::load(path)?,
        None => config::default_run(),
    };
    let report = solve(&run);
    if args.json {
        let text = serde_json::to_string(&output::summary(&report, &run))
            .context("serialising the summary")?;
        println!("{text}");
    } else {
        print_summary(&report, &run, args.config.is_none());
    }
    if !report.converged {
        eprintln!(
            "spindle: not converged (residual {:.3e} after {} iteration{}): {}",
            report.residual,
            report.iterations,
            if report.iterations == 1 { "" } else { "s" },
            report.hint.as_deref().unwrap_or("no hint")
        );
        return Ok(ExitCode::from(NOT_CONVERGED));
    }
    if let Some(dir) = &args.out {
        output::write(dir, &report, &run)?;
        if !args.json {
            println!(
                "wrote {}/summary.json and {}/contour.csv",
                dir.display(),
                dir.display()
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn describe(run: &Run) -> String {
    let fixed: Vec<String> = run
        .scene
        .fixed()
        .iter()
        .map(|(q, v)| format!("{q} = {}", compact(*v)))
        .collect();
    let kind = match (
        run.scene.get(Quantity::ReducedVolume),
        run.scene.get(Quantity::Force),
    ) {
        (Some(_), Some(0.0)) => "free vesicle, ",
        _ => "",
    };
    let symmetry = match run.scene.symmetry {
        Symmetry::Mirror => "mirror",
        Symmetry::None => "none",
    };
    format!(
        "{kind}{} (C0 = {}, symmetry {symmetry}, {} segments, tolerance {:e})",
        fixed.join(", "),
        compact(run.scene.c0),
        run.solver.segments,
        run.solver.tolerance
    )
}

/// A number as written in a config: plain when moderate, in exponent form otherwise.
fn compact(x: f64) -> String {
    if x == 0.0 || (1e-4..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn print_summary(report: &SolveReport, run: &Run, default: bool) {
    let source = if default { " [built-in default]" } else { "" };
    println!("spindle solve{source}: {}", describe(run));
    let verdict = if report.converged {
        "converged".to_string()
    } else {
        format!("NOT converged ({})", report.stop.describe())
    };
    let plural = if report.iterations == 1 { "" } else { "s" };
    println!(
        "{verdict}: {} Newton iteration{plural}, residual {:.2e}, {} rhs evaluations, {:.3} ms",
        report.iterations,
        report.residual,
        report.rhs_evaluations,
        report.wall_seconds * 1e3
    );
    let Some(shape) = report.converged_shape() else {
        return;
    };
    let o = &shape.observables;
    let rows = [
        ("reduced volume", o.reduced_volume),
        ("length", o.length),
        ("height", o.height),
        ("pressure P", o.pressure),
        ("tension Sigma", o.tension),
        ("force F l/(2 pi k)", o.force),
        ("pole slope", o.pole_slope),
        ("energy E/(8 pi k)", o.energy),
    ];
    for (name, value) in rows {
        println!("  {name:<20} {value:>18.12}");
    }
    if let Some(a) = o.pole_slope_south {
        println!("  {:<20} {a:>18.12}", "pole slope (south)");
    }
    println!("  {:<20} {:>18.3e}", "max |Hamiltonian|", o.hamiltonian_max);
    println!("  {:<20} {:>18.3e}", "pole offset s0", o.pole_offset);
}
