//! `spindle pole`: the series at each pole of a config's solved shape against the integrated
//! solution, printed as tables or JSON, optionally written to a directory with its plot.

use super::{PoleArgs, deliver, exit, signals};
use anyhow::Context;
use spindle::config;
use spindle::output;
use spindle::poles::report::poles_of;
use spindle::series::pole::MAX_SERIES_ORDER;
use spindle::solve::solve;
use std::process::ExitCode;

pub fn run(args: &PoleArgs) -> anyhow::Result<ExitCode> {
    if args.order.is_multiple_of(2) || args.order > MAX_SERIES_ORDER - 2 {
        anyhow::bail!(
            "--order {}: give an odd series order from 1 to {} (the error is read against the series at {MAX_SERIES_ORDER})",
            args.order,
            MAX_SERIES_ORDER - 2
        );
    }
    let run = config::load(&args.config)?;
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::pole::FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let report = solve(&run);
    let Some(shape) = report.converged_shape() else {
        signals::nothing_to_write();
        super::message(&format!(
            "not converged ({}, residual {:.3e}): no pole to analyse: {}",
            report.status.describe(),
            report.residual,
            report.hint.as_deref().unwrap_or("no hint")
        ));
        return Ok(ExitCode::from(exit::NUMERICS));
    };
    let name = args.config.display().to_string();
    let poles = match poles_of(
        shape,
        run.scene.symmetry,
        run.scene.c0,
        run.solver.series_order,
        args.order,
    ) {
        Ok(p) => p,
        Err(e) => {
            signals::nothing_to_write();
            super::message(&format!(
                "the reference integration from the pole failed: {e}"
            ));
            return Ok(ExitCode::from(exit::NUMERICS));
        }
    };
    let scene = output::describe_scene(&run);
    let mut text = if args.json {
        serde_json::to_string(&output::pole::object(&name, &poles)).context("serialising")? + "\n"
    } else {
        output::pole::table(&format!("spindle pole: {name}: {scene}"), &poles)
    };
    if let Some(dir) = &args.out {
        let set = output::pole::files(&name, &scene, &poles);
        signals::writing(|| output::write_set(dir, &set))?;
        if !args.json {
            text += &format!("wrote {}/pole.csv, pole.svg and pole.json\n", dir.display());
        }
    } else {
        signals::nothing_to_write();
    }
    deliver(&text, exit::OK, args.out.is_some())
}
