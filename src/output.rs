//! Everything a run writes: the JSON summary (also printed by `spindle solve --json`) and the
//! contour CSV. Files are written whole or not at all: each goes to a temporary name in the
//! target directory and is renamed into place once both are complete, and nothing is written
//! for a solve that did not converge.

use crate::observables::Shape;
use crate::solve::{Run, SolveReport};
use serde::Serialize;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Why outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The solve did not converge; nothing is written.
    #[error("the solve did not converge; no output written")]
    NotConverged,
    /// A file system error.
    #[error("cannot write {path}")]
    Io {
        /// The path being written.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// A shape written by an earlier run (`summary.json` and `contour.csv` of an `--out` directory),
/// read back as a Newton start.
#[derive(Clone, Debug, PartialEq)]
pub struct PreviousShape {
    /// The directory it was read from.
    pub source: PathBuf,
    /// North pole slope.
    pub pole_slope: f64,
    /// South pole slope, if the run had no mirror symmetry.
    pub pole_slope_south: Option<f64>,
    /// `eta`.
    pub eta: f64,
    /// Tension.
    pub tension: f64,
    /// Pressure.
    pub pressure: f64,
    /// Spontaneous curvature of that run.
    pub c0: f64,
    /// Length.
    pub length: f64,
    /// The contour, in order of arclength.
    pub contour: Vec<crate::observables::ContourPoint>,
}

/// Why an earlier run's output could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// A file could not be read.
    #[error("cannot read {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A file is not what spindle writes.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Reads `summary.json` and `contour.csv` from the `--out` directory of a converged run.
pub fn read_previous(dir: &Path) -> Result<PreviousShape, ReadError> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path)
            .map(|text| (path.clone(), text))
            .map_err(|source| ReadError::Io { path, source })
    };
    let (summary_path, summary_text) = read("summary.json")?;
    let bad = |path: &Path, message: String| ReadError::Format {
        path: path.to_path_buf(),
        message,
    };
    let summary: Value = serde_json::from_str(&summary_text)
        .map_err(|e| bad(&summary_path, format!("not JSON: {e}")))?;
    let number = |key: &str| {
        summary
            .get(key)
            .and_then(Value::as_f64)
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                bad(
                    &summary_path,
                    format!("no finite number \"{key}\" (is it the summary of a converged run?)"),
                )
            })
    };
    let c0 = summary
        .pointer("/config/scene/c0")
        .and_then(Value::as_f64)
        .unwrap_or(0.0);
    let (contour_path, contour_text) = read("contour.csv")?;
    let mut lines = contour_text.lines();
    if lines.next().map(str::trim) != Some(CONTOUR_COLUMNS) {
        return Err(bad(
            &contour_path,
            format!("the header must be {CONTOUR_COLUMNS}"),
        ));
    }
    let mut contour = Vec::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| bad(&contour_path, format!("line {}: {e}", i + 2)))?;
        if v.len() != 9 || !v.iter().all(|x| x.is_finite()) {
            return Err(bad(
                &contour_path,
                format!("line {}: expected 9 finite numbers", i + 2),
            ));
        }
        contour.push(crate::observables::ContourPoint {
            s: v[0],
            r: v[1],
            z: v[2],
            psi: v[3],
            psi_s: v[4],
            gamma: v[5],
            c1: v[6],
            c2: v[7],
            mean_curvature: v[8],
        });
    }
    if contour.len() < 4 || contour.windows(2).any(|w| w[1].s <= w[0].s) {
        return Err(bad(
            &contour_path,
            "needs at least four rows in increasing s".into(),
        ));
    }
    Ok(PreviousShape {
        source: dir.to_path_buf(),
        pole_slope: number("pole_slope")?,
        pole_slope_south: summary.get("pole_slope_south").and_then(Value::as_f64),
        eta: number("eta")?,
        tension: number("tension")?,
        pressure: number("pressure")?,
        c0,
        length: number("length")?,
        contour,
    })
}

/// The CSV columns, in order.
pub const CONTOUR_COLUMNS: &str = "s,r,z,psi,psi_s,gamma,c1,c2,mean_curvature";

/// The summary of a solve as one JSON object: the report, the observables of a converged
/// shape, and the resolved run.
pub fn summary(report: &SolveReport, run: &Run) -> Value {
    let mut object = json!({
        "converged": report.converged,
        "stop": report.stop,
        "residual": finite_or_null(report.residual),
        "iterations": report.iterations,
        "rhs_evaluations": report.rhs_evaluations,
        "residual_evaluations": report.residual_evaluations,
        "jacobian_evaluations": report.jacobian_evaluations,
        "wall_seconds": report.wall_seconds,
        "newton_dampings": report.dampings,
        "residual_history": report.residual_history,
    });
    let map = object.as_object_mut().expect("an object");
    if let Some(hint) = &report.hint {
        map.insert("hint".into(), json!(hint));
    }
    if let Some(shape) = report.converged_shape() {
        if let Value::Object(fields) = to_value(&shape.observables) {
            map.extend(fields);
        }
        map.insert("contour_points".into(), json!(shape.contour.len()));
    }
    map.insert("config".into(), to_value(run));
    map.insert("spindle_version".into(), json!(env!("CARGO_PKG_VERSION")));
    object
}

fn to_value<T: Serialize>(value: &T) -> Value {
    serde_json::to_value(value).unwrap_or(Value::Null)
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// The contour as CSV text, full precision.
pub fn contour_csv(shape: &Shape) -> String {
    let mut out = String::with_capacity(shape.contour.len() * 200);
    out.push_str(CONTOUR_COLUMNS);
    out.push('\n');
    for p in &shape.contour {
        let _ = writeln!(
            out,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            p.s, p.r, p.z, p.psi, p.psi_s, p.gamma, p.c1, p.c2, p.mean_curvature
        );
    }
    out
}

/// Writes `summary.json` and `contour.csv` into `dir` (created if missing), or nothing.
pub fn write(dir: &Path, report: &SolveReport, run: &Run) -> Result<(), OutputError> {
    let shape = report.converged_shape().ok_or(OutputError::NotConverged)?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| OutputError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let summary = serde_json::to_string_pretty(&summary(report, run)).expect("serialisable") + "\n";
    let files = [
        ("summary.json", summary),
        ("contour.csv", contour_csv(shape)),
    ];
    let suffix = format!(".partial-{}", std::process::id());
    let mut staged = Vec::new();
    for (name, text) in &files {
        let tmp = dir.join(format!("{name}{suffix}"));
        if let Err(e) = std::fs::write(&tmp, text) {
            for (t, _) in &staged {
                let _ = std::fs::remove_file(t);
            }
            let _ = std::fs::remove_file(&tmp);
            return Err(io(&tmp)(e));
        }
        staged.push((tmp, dir.join(name)));
    }
    for (tmp, target) in &staged {
        std::fs::rename(tmp, target).map_err(io(target))?;
    }
    Ok(())
}
