//! `spindle map`: the spindle map of a config, on all cores or as one shard of many; and
//! `spindle merge`: the shards' sets joined into the set of the whole map.

use super::{MapArgs, MergeArgs, deliver, exit, signals};
use anyhow::{Context, bail};
use rayon::prelude::*;
use serde_json::Value;
use spindle::config;
use spindle::map::{self, run_job};
use spindle::output;
use spindle::output::map::{JobOutput, config_of, job_output, map_set};
use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::Instant;

/// `K/N` with `1 <= K <= N`.
fn parse_shard(text: &str) -> anyhow::Result<(usize, usize)> {
    let parsed = text.split_once('/').and_then(|(k, n)| {
        Some((
            k.trim().parse::<usize>().ok()?,
            n.trim().parse::<usize>().ok()?,
        ))
    });
    match parsed {
        Some((k, n)) if k >= 1 && k <= n => Ok((k, n)),
        _ => bail!(
            "--shard {text}: write K/N with 1 <= K <= N, e.g. --shard 3/8 for the third of eight parts"
        ),
    }
}

pub fn run(args: &MapArgs) -> anyhow::Result<ExitCode> {
    let settings = config::load_map(&args.config)?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let threads = match args.threads {
        Some(0) => bail!("--threads 0: give at least one thread (or leave it out for all cores)"),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let prepared = match &args.out {
        Some(dir) => output::prepare(dir, &output::map::FILES)?,
        None => output::Prepared::default(),
    };
    signals::install(signals::Mode::Exit, prepared);
    let started = Instant::now();
    let jobs = settings.jobs();
    let chosen: Vec<usize> = match shard {
        Some((k, n)) => map::shard(jobs.len(), k, n),
        None => (0..jobs.len()).collect(),
    };
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(chosen.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} branches, {elapsed} {msg}")
            .expect("a valid template"),
    );
    // More threads than jobs would only idle (and thousands of them cost seconds to start).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.min(chosen.len()).max(1))
        .build()
        .context("starting the threads")?;
    let cancelled = || signals::received().is_some();
    let outputs: Vec<JobOutput> = pool.install(|| {
        chosen
            .par_iter()
            .map(|&i| {
                let result = run_job(jobs[i], &settings, &cancelled);
                bar.inc(1);
                job_output(i, &result)
            })
            .collect()
    });
    bar.finish_and_clear();
    let set = map_set(&config_of(&settings), shard, &outputs);
    if let Some(dir) = &args.out {
        signals::writing(|| output::write_set(dir, &set))?;
    } else {
        signals::nothing_to_write();
    }
    finish(
        &set.object,
        args.json,
        args.out.is_some(),
        Some(started.elapsed().as_secs_f64()),
    )
}

pub fn merge(args: &MergeArgs) -> anyhow::Result<ExitCode> {
    // Writing the merged map over one of its shards would lose that shard.
    let same = |a: &std::path::Path, b: &std::path::Path| match (a.canonicalize(), b.canonicalize())
    {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if let Some(dir) = args.dirs.iter().find(|d| same(d, &args.out)) {
        bail!(
            "--out {} is one of the shards being merged: write the merged map to another directory",
            dir.display()
        );
    }
    let prepared = output::prepare(&args.out, &output::map::FILES)?;
    signals::install(signals::Mode::Exit, prepared);
    let dirs: Vec<&std::path::Path> = args.dirs.iter().map(|d| d.as_path()).collect();
    let set = match output::map::merge(&dirs) {
        Ok(set) => set,
        Err(e) => {
            signals::nothing_to_write();
            return Err(e.into());
        }
    };
    signals::writing(|| output::write_set(&args.out, &set))?;
    finish(&set.object, args.json, true, None)
}

/// Prints the map's summary (or its index as JSON) and returns the exit code: 0 when every
/// job's start converged and every arm ended at its target, a tether or self-contact; 1
/// otherwise.
fn finish(
    index: &Value,
    json: bool,
    in_files: bool,
    seconds: Option<f64>,
) -> anyhow::Result<ExitCode> {
    let jobs = index["jobs"].as_array().cloned().unwrap_or_default();
    let troubles: Vec<String> = jobs
        .iter()
        .flat_map(|j| {
            let name = job_name(j);
            let failure = j["failure"].as_str().map(|f| format!("{name}: {f}"));
            let arms = j["arms"].as_array().cloned().unwrap_or_default();
            failure
                .into_iter()
                .chain(arms.into_iter().filter_map(move |a| {
                    let stop = a["stop"].as_str().unwrap_or("");
                    (!["target", "tether", "self_contact"].contains(&stop)).then(|| {
                        format!(
                            "{name}, {} arm: ended by {stop}{}",
                            a["arm"].as_str().unwrap_or(""),
                            a["message"]
                                .as_str()
                                .map(|m| format!(" ({m})"))
                                .unwrap_or_default()
                        )
                    })
                }))
        })
        .collect();
    let text = if json {
        serde_json::to_string(index).context("serialising the map")? + "\n"
    } else {
        summary_text(index, seconds)
    };
    let code = signals::exit_code().unwrap_or(if troubles.is_empty() {
        exit::OK
    } else {
        exit::NUMERICS
    });
    let delivered = deliver(&text, code, in_files)?;
    for t in &troubles {
        super::warn(t);
    }
    Ok(delivered)
}

fn job_name(j: &Value) -> String {
    match j["job"]["nu0"].as_f64() {
        Some(nu) => format!("branch nu0 = {nu}"),
        None => "the free family".to_string(),
    }
}

fn summary_text(index: &Value, seconds: Option<f64>) -> String {
    use std::fmt::Write;
    let s = &index["summary"];
    let mut out = String::new();
    let jobs = index["jobs"].as_array().map_or(0, Vec::len);
    let shard = match &index["shard"] {
        Value::Null => String::new(),
        v => format!(" (shard {}/{})", v["index"], v["count"]),
    };
    let time = seconds.map(|t| format!(", {t:.1} s")).unwrap_or_default();
    let _ = writeln!(out, "spindle map: {jobs} jobs{shard}{time}");
    let _ = writeln!(
        out,
        "{:>7} {:>17} {:>10} {:>10} {:>10} {:>17} {:>17} {:>9}",
        "nu0",
        "convex nu",
        "onset nu",
        "Sigma",
        "P",
        "Sigma'' = 0 at nu",
        "P'' = 0 at nu",
        "tether"
    );
    let nums = |v: &Value| -> String {
        v.as_array()
            .map(|a| {
                a.iter()
                    .filter_map(Value::as_f64)
                    .map(|x| format!("{x:.4}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .filter(|t| !t.is_empty())
            .unwrap_or_else(|| "-".into())
    };
    let num = |v: &Value, digits: usize| {
        v.as_f64()
            .map_or("-".to_string(), |x| format!("{x:.digits$}"))
    };
    for b in s["branches"].as_array().cloned().unwrap_or_default() {
        let convex = match b["convex_nu"].as_array() {
            Some(r) => format!(
                "{:.4}..{:.4}",
                r[0].as_f64().unwrap_or(0.0),
                r[1].as_f64().unwrap_or(0.0)
            ),
            None => "-".into(),
        };
        let o = &b["spindle_onset"];
        let _ = writeln!(
            out,
            "{:>7} {:>17} {:>10} {:>10} {:>10} {:>17} {:>17} {:>9}",
            b["nu0"].as_f64().map_or("-".to_string(), |x| x.to_string()),
            convex,
            num(&o["reduced_volume"], 4),
            num(&o["tension"], 3),
            num(&o["pressure"], 3),
            nums(&b["tension_inflections_nu"]),
            nums(&b["pressure_inflections_nu"]),
            nums(&b["tether_nu"]),
        );
    }
    let _ = writeln!(
        out,
        "spindles for nu in {} (on the branches of the paper's markers: {})",
        nums(&s["spindle_nu"]).replace(' ', " .. "),
        nums(&s["spindle_nu_marked_branches"]).replace(' ', " .. ")
    );
    let _ = writeln!(
        out,
        "mean tension at the {} spindle onsets: {}",
        s["spindle_onsets"],
        num(&s["mean_tension_at_onsets"], 3)
    );
    let _ = writeln!(
        out,
        "onsets where d2Sigma/dnu2 > 0 and d2P/dnu2 < 0 (the paper's markers): nu0 = {}, mean tension {}",
        nums(&s["marked_onsets_nu0"]),
        num(&s["mean_tension_at_marked_onsets"], 3)
    );
    let _ = writeln!(
        out,
        "free prolates convex above nu = {}",
        nums(&s["free_family_convex_boundary_nu"])
    );
    let _ = writeln!(
        out,
        "Sigma(nu) convex and P(nu) concave at the onsets from nu0 = {} on (not at nu0 = {})",
        num(&s["onset_concavity_changes_between_nu0"][1], 3),
        num(&s["onset_concavity_changes_between_nu0"][0], 3),
    );
    out
}
