//! `spindle validate`: the paper's results and the physics checks, as a table or JSON, and with
//! `--out` a report with figures.

use super::{ValidateArgs, deliver, exit, signals};
use anyhow::Context;
use spindle::output;
use spindle::output::validate::{difference, number};
use spindle::validate::{Check, validate};
use std::io::IsTerminal;
use std::process::ExitCode;

pub fn run(args: &ValidateArgs) -> anyhow::Result<ExitCode> {
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::validate::FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new_spinner()
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    let validation = validate(&mut |stage| bar.set_message(format!("validating: {stage}")));
    bar.finish_and_clear();
    match &args.out {
        Some(dir) => {
            signals::writing(|| output::write_set(dir, &output::validate::files(&validation)))?
        }
        None => signals::nothing_to_write(),
    }
    let text = if args.json {
        serde_json::to_string(&output::validate::json(&validation)).context("serialising")? + "\n"
    } else {
        table(&validation.checks, validation.wall_seconds)
    };
    let failed = validation.checks.iter().filter(|c| !c.pass).count();
    let code = if failed > 0 { exit::NUMERICS } else { exit::OK };
    let delivered = deliver(&text, code, args.out.is_some())?;
    if failed > 0 {
        super::warn(&format!(
            "{failed} of {} checks failed",
            validation.checks.len()
        ));
    }
    Ok(delivered)
}

/// A number in a table cell: six significant digits, in exponent form when small or large.
fn table(checks: &[Check], seconds: f64) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<18} {:<26} {:>13} {:>15} {:>11} {:>10}  pass",
        "case", "quantity", "paper", "computed", "difference", "tolerance"
    );
    for c in checks {
        let _ = writeln!(
            s,
            "{:<18} {:<26} {:>13} {:>15} {:>11} {:>10.1e}  {}",
            c.case,
            c.quantity,
            c.paper.map_or("-".to_string(), number),
            number(c.computed),
            difference(c.difference()),
            c.tolerance,
            if c.pass { "yes" } else { "NO" }
        );
    }
    let passed = checks.iter().filter(|c| c.pass).count();
    let _ = writeln!(
        s,
        "{passed} of {} checks pass ({seconds:.2} s)",
        checks.len()
    );
    s
}
