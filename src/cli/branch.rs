//! `spindle branch`: a continuation from a config's shape, printed as a table or JSON,
//! optionally written to a directory.

use super::{BranchArgs, deliver, exit, signals};
use anyhow::{Context, bail};
use spindle::branch::{self, BranchReport, Point};
use spindle::config;
use spindle::continuation::{BranchStop, PointKind};
use spindle::output;
use spindle::scene::Quantity;
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::process::ExitCode;

pub fn run(args: &BranchArgs) -> anyhow::Result<ExitCode> {
    let run = config::load(&args.config)?;
    let Some(settings) = run.branch.clone() else {
        // Suggest the first quantity the config fixes, walked a tenth of the way from its value.
        let (quantity, value) = Quantity::ALL
            .into_iter()
            .find_map(|q| Some((q, run.scene.get(q)?)))
            .unwrap_or((Quantity::Pressure, 0.0));
        let to = if value == 0.0 { 1.0 } else { 0.9 * value };
        bail!(
            "{} has no [branch] table: add one that walks a quantity the config fixes, e.g.\n\
             [branch]\nparameter = \"{}\"   # fixed at {value} in [fixed]\nto = {to}",
            args.config.display(),
            quantity.key()
        );
    };
    let quantity = args.plot.as_deref().unwrap_or("energy");
    if !output::branch::OBSERVABLE_COLUMNS.contains(&quantity) || quantity == "self_contact" {
        bail!(
            "--plot {quantity}: not a scalar of a shape; use one of {}",
            output::branch::OBSERVABLE_COLUMNS
                .iter()
                .filter(|c| **c != "self_contact")
                .copied()
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    // The south pole's slope is a column only where the shape has its own south pole.
    if quantity == "pole_slope_south" && run.scene.symmetry == spindle::scene::Symmetry::Mirror {
        bail!(
            "--plot pole_slope_south: a mirror-symmetric shape's south pole is its north pole's image (use pole_slope, or [shape] symmetry = \"none\")"
        );
    }
    // Options that only shape the files are refused without them, not ignored.
    if args.out.is_none() {
        if let Some(n) = args.contours {
            bail!(
                "--contours {n} writes contours into the --out directory: give --out DIR as well"
            );
        }
        if let Some(q) = &args.plot {
            bail!("--plot {q} draws branch.svg in the --out directory: give --out DIR as well");
        }
    }
    // A bad --out is refused before the walk, not after it.
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::branch::FILES)?,
        None => output::Prepared::default(),
    };
    // A signal ends the walk at the next point; what was computed is written.
    signals::install(signals::Mode::Finish, prepared);
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new_spinner()
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}")
            .expect("a valid template"),
    );
    let mut count = 0usize;
    let mut progress = |p: &Point| {
        count += 1;
        let o = &p.shape.observables;
        bar.set_message(format!(
            "arm {}: {} = {:.6} (nu = {:.4}, {} points)",
            p.arm + 1,
            settings.parameter,
            p.parameter,
            o.reduced_volume,
            count
        ));
        bar.tick();
        if signals::received().is_some() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let report = branch::follow(&run, &settings, &mut progress);
    bar.finish_and_clear();
    let text = if args.json {
        serde_json::to_string(&output::branch::branch_json(&report, &run))
            .context("serialising the branch")?
            + "\n"
    } else {
        summary_text(&report, &settings.parameter.to_string())
    };
    // A signal at any moment (during the start's solve, after the last point) is the code.
    let code = signals::exit_code().unwrap_or_else(|| exit_code(&report));
    if report.stop.is_none() {
        signals::nothing_to_write();
        let code = deliver(&text, code, false)?;
        super::warn(&format!(
            "the start did not converge: {}",
            report.start.hint.as_deref().unwrap_or("no hint")
        ));
        return Ok(code);
    }
    if let Some(dir) = &args.out {
        let contours = match args.contours {
            Some(n) => output::branch::contour_points(&report, n),
            None => Vec::new(),
        };
        let files = output::branch::files(&report, &run, &contours, quantity);
        if let Err(e) = signals::writing(|| output::write_set(dir, &files)) {
            // Stopped while waiting for another run's lock: stopped, not an I/O failure.
            if let Some(code) = signals::exit_code() {
                super::warn(&format!("nothing written: {e}"));
                return Ok(ExitCode::from(code));
            }
            return Err(e.into());
        }
    } else {
        signals::nothing_to_write();
    }
    // A signal that came during the write still ends the job as stopped.
    let code = signals::exit_code().unwrap_or(code);
    let delivered = deliver(&text, code, args.out.is_some())?;
    if let Some(stop) = report.stop.filter(|s| *s != BranchStop::Target) {
        let details: Vec<String> = report
            .arms
            .iter()
            .filter(|a| a.stop != BranchStop::Target)
            .map(|a| {
                format!(
                    "the arm to {} ended: {}{}",
                    spindle::display::show(a.target),
                    a.stop.describe(),
                    a.message
                        .as_ref()
                        .map(|m| format!(" ({m})"))
                        .unwrap_or_default()
                )
            })
            .collect();
        super::warn(&format!("{}: {}", stop.describe(), details.join("; ")));
    }
    Ok(delivered)
}

/// 0 when every arm reached its target, 3 when one ended by self-contact, `128 + signal`
/// (130, 143) when stopped by one, 1 for any other end (a step below the minimum, the most
/// points, a point that could not be solved, a start that did not converge).
fn exit_code(report: &BranchReport) -> u8 {
    match report.stop {
        Some(BranchStop::Target) => exit::OK,
        Some(BranchStop::SelfContact) => exit::SELF_CONTACT,
        Some(BranchStop::Interrupted) => signals::exit_code().unwrap_or(130),
        _ => exit::NUMERICS,
    }
}

fn summary_text(report: &BranchReport, parameter: &str) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let steps = report
        .points
        .iter()
        .filter(|p| p.kind == PointKind::Step)
        .count();
    let _ = writeln!(
        s,
        "spindle branch in {parameter}: {} points ({steps} steps), {} folds, {} stops, {:.3} s",
        report.points.len(),
        report.folds().count(),
        report.stops().count(),
        report.wall_seconds
    );
    let _ = writeln!(
        s,
        "{:<24} {:>14} {:>10} {:>10} {:>12} {:>11} {:>9} {:>10}",
        "point", parameter, "nu", "energy", "P", "Sigma", "h", "force"
    );
    for p in &report.points {
        let label = match p.kind {
            PointKind::Step => continue,
            PointKind::Start => "start".to_string(),
            PointKind::Stop(_) => "stop".to_string(),
            PointKind::Fold(q) => format!("fold in {}", q.key()),
            PointKind::Target => "target".to_string(),
            PointKind::Contact => "self-contact".to_string(),
        };
        let o = &p.shape.observables;
        let _ = writeln!(
            s,
            "{label:<24} {:>14.6} {:>10.6} {:>10.6} {:>12.5} {:>11.5} {:>9.5} {:>10.5}",
            p.parameter, o.reduced_volume, o.energy, o.pressure, o.tension, o.height, o.force
        );
    }
    for a in &report.arms {
        let _ = writeln!(
            s,
            "arm to {parameter} = {}: {} ({} points)",
            spindle::display::show(a.target),
            a.stop.describe(),
            a.points
        );
    }
    s
}
