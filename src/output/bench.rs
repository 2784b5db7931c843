//! What `spindle bench` writes: `work_precision.csv`, a work-precision diagram (error against
//! time, log-log, one line per case) and `bench.json`, the set's index.

use super::FileSet;
use super::plot::{self, Series};
use crate::bench::BenchPoint;
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The files of `spindle bench --out`, the index last.
pub const FILES: [&str; 3] = ["work_precision.csv", "work_precision.svg", "bench.json"];

/// The rows as `--json` prints them: one per point, then the one-shot row.
pub fn rows(points: &[BenchPoint], one_shot: f64) -> Value {
    let mut rows: Vec<Value> = points
        .iter()
        .map(|p| {
            let mut v = serde_json::to_value(p).unwrap_or(Value::Null);
            v["shots"] = json!(p.seconds / one_shot);
            v
        })
        .collect();
    rows.push(json!({ "case": "one-shot", "tolerance": 1e-10, "seconds": one_shot }));
    Value::Array(rows)
}

/// `work_precision.csv`.
pub fn csv(points: &[BenchPoint], one_shot: f64) -> String {
    let mut out = String::from(
        "case,tolerance,seconds,shots,rhs_evaluations,iterations,continuation_steps,converged,error,worst\n",
    );
    for p in points {
        let _ = writeln!(
            out,
            "{},{:e},{:e},{},{},{},{},{},{},{}",
            p.case,
            p.tolerance,
            p.seconds,
            p.seconds / one_shot,
            p.rhs_evaluations,
            p.iterations,
            p.continuation_steps,
            p.converged,
            p.error.map(|e| format!("{e:e}")).unwrap_or_default(),
            p.worst.as_deref().unwrap_or("")
        );
    }
    let _ = writeln!(out, "one-shot,1e-10,{one_shot:e},1,,,,,,");
    out
}

/// Error against time, both as `log10`, one line per case through its tolerances.
pub fn svg(points: &[BenchPoint]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for p in points {
        if !names.contains(&p.case.as_str()) {
            names.push(&p.case);
        }
    }
    let series: Vec<Series> = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let line = points
                .iter()
                .filter(|p| p.case == *name)
                .filter_map(|p| Some((p.seconds.log10(), p.error?.max(1e-16).log10())))
                .collect();
            let series = Series::new(name, line, i);
            // Past the palette the colours repeat: dashed, to tell them apart.
            if i >= plot::PALETTE.len() {
                series.dashed()
            } else {
                series
            }
        })
        .collect();
    plot::line_svg(
        "Work against precision (each line from tolerance 1e-4, top left, to 1e-12, bottom right)",
        ("log10 seconds per solve", "log10 error"),
        &series,
        &[],
    )
}

/// The set of `spindle bench --out`.
pub fn files(points: &[BenchPoint], one_shot: f64) -> FileSet {
    FileSet {
        files: vec![
            ("work_precision.csv".into(), csv(points, one_shot)),
            ("work_precision.svg".into(), svg(points)),
        ],
        index: "bench.json".into(),
        object: json!({
            "points": rows(points, one_shot),
            "spindle_version": env!("CARGO_PKG_VERSION"),
        }),
        run_id: None,
    }
}
