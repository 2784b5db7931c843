//! What `spindle crossval` prints and writes: the side-by-side table, the error against `N`,
//! their JSON (`--json`, and `crossval.json`, the index of `--out`), `crossval.csv` (one row
//! per degree) and `crossval.svg` (`log10` error against `N`, one line per judged quantity).

use super::{FileSet, OutputError, describe_scene, finite_or_null, plot, to_value};
use crate::crossval::{Crossval, QUANTITIES, SAFETY, SHOOTING_MARGIN};
use crate::run::Run;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// The files of `spindle crossval --out`.
pub const CROSSVAL_FILES: [&str; 3] = ["crossval.csv", "crossval.svg", "crossval.json"];

/// The rule of the verdict, in words.
pub fn rule() -> String {
    format!(
        "error = |spectral - shooting| / max(|shooting|, 1); agree when, for every judged quantity, error <= achievable = {SAFETY} (|q(N) - q_inf| + scatter) / max(|q_inf|, 1) + {SHOOTING_MARGIN} solver.tolerance, where q_inf and scatter come from the least-squares fit q(M) = q_inf + C M^-p of the spectral sweep over M >= N (the spectral side's own convergence)"
    )
}

/// The JSON object.
pub fn summary(c: &Crossval, run: &Run) -> Value {
    let shooting = crate::output::summary(&c.shooting, run);
    let spectral = c
        .spectral
        .as_ref()
        .map_or(Value::Null, |s| super::spectral::summary(s, run));
    let sweep: Vec<Value> = c
        .sweep
        .iter()
        .map(|p| {
            let errors: serde_json::Map<String, Value> = QUANTITIES
                .iter()
                .zip(&p.errors)
                .map(|((q, _), e)| (q.to_string(), e.map_or(Value::Null, finite_or_null)))
                .collect();
            json!({
                "nodes": p.nodes,
                "converged": p.converged,
                "iterations": p.iterations,
                "errors": errors,
                "max_error": p.max_error.map_or(Value::Null, finite_or_null),
                "eta_error": p.eta_error.map_or(Value::Null, finite_or_null),
                "eta_pole_fit_error": p.eta_pole_fit_error.map_or(Value::Null, finite_or_null),
            })
        })
        .collect();
    let rows: Vec<Value> = c
        .rows
        .iter()
        .map(|r| {
            json!({
                "quantity": r.quantity,
                "shooting": finite_or_null(r.shooting),
                "spectral": finite_or_null(r.spectral),
                "difference": finite_or_null(r.difference),
                "error": finite_or_null(r.error),
                "achievable": r.achievable.map_or(Value::Null, finite_or_null),
                "judged": r.judged,
                "agrees": r.agrees,
            })
        })
        .collect();
    json!({
        "agree": c.agree,
        "reason": c.reason,
        "rule": rule(),
        "start": c.start,
        "nodes": c.spectral.as_ref().map(|s| s.report.nodes),
        "quantities": rows,
        "sweep": sweep,
        "shooting": shooting,
        "spectral": spectral,
        "config": to_value(run),
        "spindle_version": env!("CARGO_PKG_VERSION"),
    })
}

/// The tables as text.
pub fn text(c: &Crossval, run: &Run) -> String {
    let mut s = String::new();
    let n = c.spectral.as_ref().map_or(0, |s| s.report.nodes);
    let _ = writeln!(
        s,
        "spindle crossval: {} (shooting tolerance {:e}; spectral N = {n}, start {:?})",
        describe_scene(run),
        c.tolerance,
        c.start
    );
    if !c.rows.is_empty() {
        let _ = writeln!(
            s,
            "  {:<15} {:>20} {:>20} {:>11} {:>9} {:>10}  verdict",
            "quantity", "shooting", "spectral", "difference", "error", "achievable"
        );
        for r in &c.rows {
            let verdict = match (r.judged, r.agrees) {
                (false, _) => "(shown)",
                (true, true) => "agrees",
                (true, false) => "DISAGREES",
            };
            let _ = writeln!(
                s,
                "  {:<15} {:>20.12} {:>20.12} {:>11.2e} {:>9.2e} {:>10}  {verdict}",
                r.quantity,
                r.shooting,
                r.spectral,
                r.difference,
                r.error,
                r.achievable.map_or("-".to_string(), |a| format!("{a:.2e}"))
            );
        }
    }
    let _ = writeln!(s, "spectral error against N (relative to shooting):");
    let _ = write!(s, "  {:>4} {:>5}", "N", "iter");
    for (q, _) in QUANTITIES.iter().filter(|(_, j)| *j) {
        let _ = write!(s, " {:>9}", short(q));
    }
    let _ = writeln!(s, " {:>9} {:>9}", "eta", "eta_fit");
    for p in &c.sweep {
        let _ = write!(s, "  {:>4} {:>5}", p.nodes, p.iterations);
        if !p.converged {
            let _ = writeln!(s, " not converged");
            continue;
        }
        // A value that is absent or not finite (the pole fit at N = 15) prints as "-".
        let shown = |x: Option<f64>| {
            x.filter(|v| v.is_finite())
                .map_or("-".to_string(), |v| format!("{:.2e}", v.abs()))
        };
        for (e, _) in p.errors.iter().zip(QUANTITIES).filter(|(_, (_, j))| *j) {
            let _ = write!(s, " {:>9}", shown(*e));
        }
        let _ = writeln!(
            s,
            " {:>9} {:>9}",
            shown(p.eta_error),
            shown(p.eta_pole_fit_error)
        );
    }
    let verdict = if c.agree {
        "AGREE within the spectral side's achievable accuracy".to_string()
    } else {
        format!("DISAGREE: {}", c.reason)
    };
    let _ = writeln!(s, "{verdict}");
    s
}

fn short(q: &str) -> &str {
    match q {
        "reduced_volume" => "nu",
        other => other,
    }
}

/// The CSV of the sweep: `nodes,converged,iterations,<error of each quantity>,max_error,
/// eta_error,eta_pole_fit_error` (empty cells where not converged, or where a value is not
/// finite: the pole fit needs three nodes within `L/8` of the pole, which `N = 15` lacks).
pub fn csv(c: &Crossval) -> String {
    let mut s = String::from("nodes,converged,iterations");
    for (q, _) in QUANTITIES {
        let _ = write!(s, ",{q}");
    }
    s.push_str(",max_error,eta_error,eta_pole_fit_error\n");
    let cell = |x: Option<f64>| {
        x.filter(|v| v.is_finite())
            .map_or(String::new(), |v| format!("{v:e}"))
    };
    for p in &c.sweep {
        let _ = write!(s, "{},{},{}", p.nodes, p.converged, p.iterations);
        for e in &p.errors {
            let _ = write!(s, ",{}", cell(*e));
        }
        let _ = writeln!(
            s,
            ",{},{},{}",
            cell(p.max_error),
            cell(p.eta_error),
            cell(p.eta_pole_fit_error)
        );
    }
    s
}

/// `log10` error against `N`, one line per judged quantity (and `eta`), floored at `1e-16`.
pub fn svg(c: &Crossval, run: &Run) -> String {
    let mut series = Vec::new();
    for (k, (q, judged)) in QUANTITIES.iter().enumerate() {
        if !judged || *q == "area" || *q == "reduced_volume" {
            continue;
        }
        let points: Vec<(f64, f64)> = c
            .sweep
            .iter()
            .filter_map(|p| Some((p.nodes as f64, p.errors[k]?.max(1e-16).log10())))
            .collect();
        series.push(plot::Series::new(q, points, series.len()));
    }
    let eta: Vec<(f64, f64)> = c
        .sweep
        .iter()
        .filter_map(|p| Some((p.nodes as f64, p.eta_error?.abs().max(1e-16).log10())))
        .collect();
    series.push(plot::Series::new("eta (equator)", eta, series.len()).dashed());
    plot::line_svg(
        &format!("spectral error against N: {}", describe_scene(run)),
        (
            "N (Chebyshev degree)",
            "log10 |spectral - shooting| / max(|shooting|, 1)",
        ),
        &series,
        &[],
    )
}

/// The files of `--out`.
pub fn crossval_set(c: &Crossval, run: &Run) -> FileSet {
    FileSet {
        run_id: None,
        files: vec![
            ("crossval.csv".to_string(), csv(c)),
            ("crossval.svg".to_string(), svg(c, run)),
        ],
        index: "crossval.json".to_string(),
        object: summary(c, run),
    }
}

/// Writes [`crossval_set`] into `dir` as one set.
pub fn write(dir: &Path, c: &Crossval, run: &Run) -> Result<(), OutputError> {
    super::write_set(dir, &crossval_set(c, run))
}
