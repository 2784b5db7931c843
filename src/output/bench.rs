//! What `spindle bench` writes: `work_precision.csv`, a work-precision diagram (error against
//! time, log-log, one line per case) and `bench.json`, the set's index.

use super::FileSet;
use super::plot::{self, Series};
use crate::bench::{BasinRow, BenchPoint, HardResult};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The files of `spindle bench --out`, the index last.
pub const FILES: [&str; 3] = ["work_precision.csv", "work_precision.svg", "bench.json"];

/// The rows as `--json` prints them: one per point, then the one-shot row.
pub fn rows(points: &[BenchPoint], one_shot: f64) -> Value {
    let mut rows: Vec<Value> = points
        .iter()
        .map(|p| serde_json::to_value(p).unwrap_or(Value::Null))
        .collect();
    rows.push(json!({ "case": "one-shot", "tolerance": 1e-10, "seconds": one_shot }));
    Value::Array(rows)
}

/// `work_precision.csv`.
pub fn csv(points: &[BenchPoint], one_shot: f64) -> String {
    let mut out = String::from(
        "case,tolerance,seconds,shots,rhs_evaluations,iterations,continuation_steps,converged,error,worst,estimate,integrator_tolerance\n",
    );
    for p in points {
        let _ = writeln!(
            out,
            "{},{:e},{:e},{},{},{},{},{},{},{},{},{}",
            p.case,
            p.tolerance,
            p.seconds,
            p.shots,
            p.rhs_evaluations,
            p.iterations,
            p.continuation_steps,
            p.converged,
            p.error.map(|e| format!("{e:e}")).unwrap_or_default(),
            p.worst.as_deref().unwrap_or(""),
            p.estimate.map(|e| format!("{e:e}")).unwrap_or_default(),
            p.integrator_tolerance
                .map(|e| format!("{e:e}"))
                .unwrap_or_default()
        );
    }
    let _ = writeln!(out, "one-shot,1e-10,{one_shot:e},1,,,,,,,,");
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

/// The study as a table, with the one-shot unit in its heading.
pub fn table(points: &[BenchPoint], one_shot: f64, repeats: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "spindle bench: median of {repeats} solves per point; shots: each solve over the unit shot, one plain pole-to-equator shot of the free prolate (nu = 0.90, 1e-10), timed right after it for as long again (before the sweep it took {:.2} us)",
        one_shot * 1e6
    );
    let _ = writeln!(
        s,
        "{:<22} {:>9} {:>11} {:>8} {:>10} {:>6} {:>10} {:>10}  worst",
        "case", "tolerance", "seconds", "shots", "rhs evals", "iters", "error", "estimate"
    );
    for p in points {
        let _ = writeln!(
            s,
            "{:<22} {:>9.0e} {:>11.3e} {:>8.1} {:>10} {:>6} {:>10} {:>10}  {}",
            p.case,
            p.tolerance,
            p.seconds,
            p.shots,
            p.rhs_evaluations,
            p.iterations,
            p.error
                .map(|e| format!("{e:.2e}"))
                .unwrap_or_else(|| if p.converged {
                    "-".into()
                } else {
                    "failed".into()
                }),
            p.estimate
                .map(|e| format!("{e:.2e}"))
                .unwrap_or_else(|| "-".into()),
            p.worst.as_deref().unwrap_or("")
        );
    }
    s
}

/// The files of `spindle bench --hard --out`, the index last.
pub const HARD_FILES: [&str; 3] = ["hard_cases.csv", "basin.csv", "hard.json"];

fn or_dash(x: Option<f64>) -> String {
    x.map(|v| format!("{v:.3e}")).unwrap_or_else(|| "-".into())
}

/// The hard cases as a Markdown table, then the basin as one.
pub fn hard_table(results: &[HardResult], basin: &[BasinRow]) -> String {
    let mut s = String::from(
        "| case | what | converged | iterations | continuation steps | residual | seconds | max abs(Ham) | min gap | height |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {:.1e} | {:.3} | {} | {} | {} |",
            r.case,
            r.what,
            if r.converged { "yes" } else { "NO" },
            r.iterations,
            r.continuation_steps,
            r.residual,
            r.seconds,
            or_dash(r.hamiltonian_max),
            or_dash(r.min_gap),
            r.height
                .map(|h| format!("{h:.5}"))
                .unwrap_or_else(|| "-".into()),
        );
    }
    s.push_str("\nThe free prolate at nu = 0.90 from perturbed starts (the converged scalar times the factor; `same` = the same shape, `other` = converged elsewhere, `-` = not converged):\n\n");
    let factors: Vec<f64> = {
        let mut f: Vec<f64> = basin.iter().map(|b| b.factor).collect();
        f.dedup();
        f.truncate(crate::bench::BASIN_FACTORS.len());
        f
    };
    let _ = writeln!(
        s,
        "| start | {} |\n|---|{}",
        factors
            .iter()
            .map(|f| format!("x {f}"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(factors.len())
    );
    let mut quantities: Vec<&str> = Vec::new();
    for b in basin {
        if !quantities.contains(&b.quantity.as_str()) {
            quantities.push(&b.quantity);
        }
    }
    for q in quantities {
        let cells: Vec<String> = basin
            .iter()
            .filter(|b| b.quantity == q)
            .map(|b| match (b.converged, b.same_shape) {
                (true, true) => format!("same ({})", b.iterations),
                (true, false) => "other".into(),
                _ => "-".into(),
            })
            .collect();
        let _ = writeln!(s, "| `{q}` | {} |", cells.join(" | "));
    }
    s
}

/// The set of `spindle bench --hard --out`.
pub fn hard_files(results: &[HardResult], basin: &[BasinRow]) -> FileSet {
    let mut cases = String::from(
        "case,converged,iterations,continuation_steps,residual,seconds,hamiltonian_max,min_gap,self_contact,height\n",
    );
    for r in results {
        let cell = |x: Option<f64>| x.map(|v| format!("{v:e}")).unwrap_or_default();
        let _ = writeln!(
            cases,
            "{},{},{},{},{:e},{:e},{},{},{},{}",
            r.case,
            r.converged,
            r.iterations,
            r.continuation_steps,
            r.residual,
            r.seconds,
            cell(r.hamiltonian_max),
            cell(r.min_gap),
            r.self_contact.map(|b| b.to_string()).unwrap_or_default(),
            cell(r.height)
        );
    }
    let mut basin_csv = String::from("quantity,factor,converged,same_shape,iterations\n");
    for b in basin {
        let _ = writeln!(
            basin_csv,
            "{},{},{},{},{}",
            b.quantity, b.factor, b.converged, b.same_shape, b.iterations
        );
    }
    FileSet {
        files: vec![
            ("hard_cases.csv".into(), cases),
            ("basin.csv".into(), basin_csv),
        ],
        index: "hard.json".into(),
        object: json!({ "cases": results, "basin": basin, "spindle_version": env!("CARGO_PKG_VERSION") }),
        run_id: None,
    }
}
