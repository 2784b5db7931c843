//! `spindle solve`: one shape, printed as a summary or JSON, optionally written to a directory.

use super::{SolveArgs, deliver, exit, signals};
use anyhow::Context;
use spindle::config;
use spindle::output;
use spindle::run::Run;
use spindle::scene::{Quantity, Symmetry};
use spindle::solve::{SolveReport, SolveStatus, solve};
use std::process::ExitCode;

pub fn run(args: &SolveArgs) -> anyhow::Result<ExitCode> {
    let run = match &args.config {
        Some(path) => config::load(path)?,
        None => config::default_run(),
    };
    // A bad --out is refused before the solve, not after it.
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::SOLVE_FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let report = solve(&run);
    let mut text = if args.json {
        serde_json::to_string(&output::summary(&report, &run)).context("serialising the summary")?
            + "\n"
    } else {
        summary_text(&report, &run, args.config.is_none())
    };
    if !report.converged() {
        signals::nothing_to_write(); // nothing is written for an unconverged solve
        let code = deliver(&text, exit::NUMERICS, false)?;
        let status = if report.status == SolveStatus::FamilyNotReached {
            format!(
                "no shape after {} continuation steps",
                report.continuation_steps
            )
        } else if report.residual.is_finite() {
            format!(
                "residual {:.3e} after {}",
                report.residual,
                iterations(report.iterations, "")
            )
        } else {
            "no residual".to_string()
        };
        super::message(&format!(
            "not converged ({status}): {}",
            report.hint.as_deref().unwrap_or("no hint")
        ));
        return Ok(code);
    }
    let shape = report.converged_shape().expect("converged");
    let code = if shape.observables.self_contact {
        exit::SELF_CONTACT
    } else {
        exit::OK
    };
    if let Some(dir) = &args.out {
        signals::writing(|| output::write(dir, &report, &run))?;
        if !args.json {
            text += &format!(
                "wrote {}/summary.json, contour.csv and shape.svg\n",
                dir.display(),
            );
        }
    } else {
        signals::nothing_to_write();
    }
    let delivered = deliver(&text, code, args.out.is_some())?;
    if code == exit::SELF_CONTACT {
        super::warn(&format!(
            "the converged shape touches itself (min_gap = {:.3e}, within the tolerance {:.0e}): it solves the shape equations but is not a vesicle",
            shape.observables.min_gap, run.solver.tolerance
        ));
    }
    // Warned at the tolerance itself, what the user asked for; the solve refines from
    // `accuracy::HELD_SHARE` of it, a margin for the estimate's own error.
    if let Some(estimate) = report.error_estimate.filter(|e| *e > run.solver.tolerance) {
        super::warn(&format!(
            "the estimated error of the shape, {estimate:.1e} (error_estimate), exceeds the tolerance {} after the solve was refined as far as it could be (twice at most, and not past round-off): lower solver.tolerance, or raise solver.segments (now {})",
            spindle::display::show(run.solver.tolerance),
            report.segments
        ));
    }
    if report.ill_conditioned(run.solver.tolerance) {
        super::warn(&format!(
            "the shooting Jacobian's condition number is about {:.1e} (jacobian_condition): the tolerance {} bounds the shape's relative error only by about {:.0e}; lower solver.tolerance, or raise solver.segments (now {}), which shortens the shots",
            report.jacobian_condition.unwrap_or(f64::NAN),
            spindle::display::show(run.solver.tolerance),
            report.jacobian_condition.unwrap_or(f64::NAN) * run.solver.tolerance,
            report.segments
        ));
    }
    Ok(delivered)
}

/// "1 Newton iteration", "4 Newton iterations" (with `kind = "Newton "`).
fn iterations(n: u64, kind: &str) -> String {
    let plural = if n == 1 { "" } else { "s" };
    format!("{n} {kind}iteration{plural}")
}

fn describe(run: &Run, segments: usize) -> String {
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
        segments,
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

fn summary_text(report: &SolveReport, run: &Run, default: bool) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let source = if default { " [built-in default]" } else { "" };
    let _ = writeln!(
        s,
        "spindle solve{source}: {}",
        describe(run, report.segments)
    );
    let verdict = if report.converged() {
        "converged".to_string()
    } else {
        format!("NOT converged ({})", report.status.describe())
    };
    let work = if report.status == SolveStatus::FamilyNotReached {
        // The scene itself was never solved: only the walk towards it counts.
        format!(
            "{} continuation steps{}",
            report.continuation_steps,
            folds_passed(report)
        )
    } else if report.residual.is_finite() {
        format!(
            "{}, residual {:.2e}",
            iterations(report.iterations, "Newton "),
            report.residual
        )
    } else {
        format!("{}, no residual", iterations(report.iterations, "Newton "))
    };
    let reached = report.continuation_steps > 0 && report.status != SolveStatus::FamilyNotReached;
    let work = if reached {
        format!(
            "{} continuation steps{}, then {work}",
            report.continuation_steps,
            folds_passed(report)
        )
    } else {
        work
    };
    let _ = writeln!(
        s,
        "{verdict}: {work}, {} rhs evaluations, {:.3} ms",
        report.rhs_evaluations,
        report.wall_seconds * 1e3
    );
    let Some(shape) = report.converged_shape() else {
        return s;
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
        let _ = writeln!(s, "  {name:<20} {value:>18.12}");
    }
    if let Some(a) = o.pole_slope_south {
        let _ = writeln!(s, "  {:<20} {a:>18.12}", "pole slope (south)");
    }
    let _ = writeln!(
        s,
        "  {:<20} {:>18.3e}",
        "max |Hamiltonian|", o.hamiltonian_max
    );
    let contact = if o.self_contact {
        " (self-contact)"
    } else {
        ""
    };
    let _ = writeln!(s, "  {:<20} {:>18.3e}{contact}", "min gap", o.min_gap);
    let _ = writeln!(s, "  {:<20} {:>18.3e}", "pole offset s0", o.pole_offset);
    if let Some(e) = report.error_estimate {
        let _ = writeln!(s, "  {:<20} {e:>18.3e}", "estimated error");
    }
    s
}

/// ` (through N folds in PARAMETER: at v1, v2)` for a walk that passed folds in its
/// parameter, empty otherwise.
fn folds_passed(report: &SolveReport) -> String {
    match (
        report.continuation_folds.as_slice(),
        report.continuation_parameter,
    ) {
        ([], _) | (_, None) => String::new(),
        (values, Some(parameter)) => format!(
            " (through {} fold{} in {}: at {})",
            values.len(),
            if values.len() == 1 { "" } else { "s" },
            parameter.key(),
            values
                .iter()
                .map(|v| format!("{v:.6}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
