//! `spindle crossval`: one scene by shooting and by collocation, side by side, with the
//! spectral error against N; exit 1 when they disagree beyond the spectral side's
//! achievable accuracy ([`spindle::crossval`] states the rule).

use super::{CrossvalArgs, deliver, exit, signals};
use anyhow::Context;
use spindle::config;
use spindle::crossval::{StartKind, crossval};
use spindle::output;
use std::process::ExitCode;

pub fn run(args: &CrossvalArgs) -> anyhow::Result<ExitCode> {
    let (run, settings) = config::load_spectral(&args.config)?;
    let start = match args.start.as_deref() {
        None | Some("shooting") => StartKind::Shooting,
        Some("prolate") => StartKind::Prolate,
        Some("oblate") => StartKind::Oblate,
        Some(other) => anyhow::bail!(
            "--start {other}: use \"shooting\" (the shooting shape, the default), \"prolate\" or \"oblate\""
        ),
    };
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::crossval::CROSSVAL_FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let c = crossval(&run, &settings, start)?;
    let mut text = if args.json {
        serde_json::to_string(&output::crossval::summary(&c, &run))
            .context("serialising the summary")?
            + "\n"
    } else {
        output::crossval::text(&c, &run)
    };
    if let Some(dir) = &args.out {
        signals::writing(|| output::crossval::write(dir, &c, &run))?;
        if !args.json {
            text += &format!(
                "wrote {}/crossval.json, crossval.csv and crossval.svg\n",
                dir.display()
            );
        }
    } else {
        signals::nothing_to_write();
    }
    let code = if c.agree { exit::OK } else { exit::NUMERICS };
    let delivered = deliver(&text, code, args.out.is_some())?;
    if !c.agree {
        super::message(&format!("shooting and spectral disagree: {}", c.reason));
    }
    Ok(delivered)
}
