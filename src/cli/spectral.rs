//! `spindle spectral`: one shape by Chebyshev collocation, printed as a summary or JSON with
//! the keys of `spindle solve --json`, optionally written to a directory as solve's files.

use super::{SpectralArgs, deliver, exit, signals};
use anyhow::Context;
use spindle::config;
use spindle::crossval::{StartKind, solve_spectral};
use spindle::output;
use std::process::ExitCode;

pub fn run(args: &SpectralArgs) -> anyhow::Result<ExitCode> {
    let (run, settings) = config::load_spectral(&args.config)?;
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::SOLVE_FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let kind = match args.start.as_deref() {
        None => StartKind::of_family(run.family),
        Some("shooting") => StartKind::Shooting,
        Some("prolate") => StartKind::Prolate,
        Some("oblate") => StartKind::Oblate,
        Some(other) => anyhow::bail!(
            "--start {other}: use \"prolate\", \"oblate\" or \"shooting\" (the shooting solver's shape)"
        ),
    };
    let shooting = (kind == StartKind::Shooting).then(|| spindle::solve::solve(&run));
    let start = kind
        .start(shooting.as_ref().and_then(|r| r.converged_shape()))
        .context("the spectral start")?;
    let solve = solve_spectral(&run, &settings, &start)?;
    let mut text = if args.json {
        serde_json::to_string(&output::spectral::summary(&solve, &run))
            .context("serialising the summary")?
            + "\n"
    } else {
        summary_text(&solve, &run, kind)
    };
    if !solve.converged() {
        signals::nothing_to_write();
        let code = deliver(&text, exit::NUMERICS, false)?;
        super::message(&format!(
            "not converged ({:?}, max |F| = {:.3e} after {} Newton iterations): start from the shooting shape (--start shooting), or change spectral.nodes (now {})",
            solve.report.status, solve.report.residual, solve.report.iterations, settings.nodes
        ));
        return Ok(code);
    }
    let code = if solve.shape.observables.self_contact {
        exit::SELF_CONTACT
    } else {
        exit::OK
    };
    if let Some(dir) = &args.out {
        signals::writing(|| output::spectral::write(dir, &solve, &run))?;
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
            "the converged shape touches itself (min_gap = {:.3e}): it solves the shape equation but is not a vesicle",
            solve.shape.observables.min_gap
        ));
    }
    Ok(delivered)
}

fn summary_text(
    solve: &spindle::crossval::SpectralSolve,
    run: &spindle::run::Run,
    start: StartKind,
) -> String {
    use std::fmt::Write;
    let r = &solve.report;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "spindle spectral: {} (N = {}, {} nodes, start {:?})",
        output::describe_scene(run),
        r.nodes,
        r.nodes + 1,
        start
    );
    let verdict = if r.converged() {
        "converged".to_string()
    } else {
        format!("NOT converged ({:?})", r.status)
    };
    let _ = writeln!(
        s,
        "{verdict}: {} Newton iterations, residual {:.2e}, {:.3} ms",
        r.iterations,
        r.residual,
        solve.wall_seconds * 1e3
    );
    if !r.converged() {
        return s;
    }
    let o = &solve.shape.observables;
    let so = &r.shape.observables;
    for (name, value) in [
        ("reduced volume", o.reduced_volume),
        ("length", o.length),
        ("height", o.height),
        ("pressure P", o.pressure),
        ("tension Sigma", o.tension),
        ("force F l/(2 pi k)", o.force),
        ("pole slope", o.pole_slope),
        ("energy E/(8 pi k)", o.energy),
    ] {
        let _ = writeln!(s, "  {name:<20} {value:>18.12}");
    }
    if let Some(a) = o.pole_slope_south {
        let _ = writeln!(s, "  {:<20} {a:>18.12}", "pole slope (south)");
    }
    // Without a pole fit (too few nodes near the pole) the line says so, as `null` in JSON.
    match so.eta_pole_fit {
        Some(eta) => {
            let _ = writeln!(s, "  {:<20} {eta:>18.3e}", "eta (pole fit)");
        }
        None => {
            let _ = writeln!(s, "  {:<20} {:>18}", "eta (pole fit)", "-");
        }
    }
    for (name, value) in [
        ("max |shape eq.|", so.shape_residual_max),
        ("first-int. spread", so.first_integral_spread),
        ("arclength error", so.arclength_error),
        ("min gap", o.min_gap),
    ] {
        let _ = writeln!(s, "  {name:<20} {value:>18.3e}");
    }
    s
}
