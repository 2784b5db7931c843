//! What `spindle branch` writes: one JSON object, `branch.csv` (one row per point), `folds.csv`,
//! a figure of a quantity against the parameter, and contours of chosen points.

use super::plot::{self, Marker, MarkerKind, Series};
use super::{FileSet, contour_csv, to_value};
use crate::branch::{BranchReport, Point};
use crate::continuation::PointKind;
use crate::run::Run;
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The observables of a point in the order of the CSV columns (the names of `solve --json`).
pub const OBSERVABLE_COLUMNS: [&str; 20] = [
    "reduced_volume",
    "length",
    "height",
    "pressure",
    "tension",
    "force",
    "eta",
    "pole_slope",
    "pole_slope_south",
    "energy",
    "area",
    "hamiltonian_max",
    "pole_offset",
    "pole_offset_south",
    "pole_truncation",
    "tension_split",
    "min_gap",
    "self_contact",
    "c1_min",
    "c1_max",
];

/// The columns before the observables.
const POINT_COLUMNS: [&str; 9] = [
    "index",
    "kind",
    "arm",
    "arclength",
    "parameter",
    "stop_value",
    "in",
    "segments",
    "iterations",
];

pub(super) fn kind_name(kind: PointKind) -> &'static str {
    match kind {
        PointKind::Start => "start",
        PointKind::Step => "step",
        PointKind::Stop(_) => "stop",
        PointKind::Fold(_) => "fold",
        PointKind::Target => "target",
        PointKind::Contact => "contact",
    }
}

/// One point as a JSON object: its place on the branch and every scalar of its shape.
pub fn point_json(index: usize, p: &Point) -> Value {
    let mut object = json!({
        "index": index,
        "kind": kind_name(p.kind),
        "arm": p.arm,
        "arclength": p.arclength,
        "parameter": p.parameter,
        "segments": p.segments,
        "iterations": p.iterations,
        "contour_points": p.shape.closed_contour_len(),
    });
    let map = object.as_object_mut().expect("an object");
    match p.kind {
        PointKind::Stop(v) => {
            map.insert("stop_value".into(), json!(v));
        }
        PointKind::Fold(q) => {
            map.insert("in".into(), json!(q.key()));
        }
        _ => {}
    }
    if let Value::Object(fields) = to_value(&p.shape.observables) {
        map.extend(fields);
    }
    object
}

/// The whole branch as one JSON object: `{"points", "folds", "stops", "stop", ...}`.
pub fn branch_json(report: &BranchReport, run: &Run) -> Value {
    let points: Vec<Value> = report
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| point_json(i, p))
        .collect();
    let folds: Vec<Value> = report.folds().map(|(i, p, _)| point_json(i, p)).collect();
    let stops: Vec<Value> = report.stops().map(|(i, p, _)| point_json(i, p)).collect();
    let arms: Vec<Value> = report
        .arms
        .iter()
        .map(|a| {
            json!({
                "to": a.target,
                "stop": a.stop,
                "message": a.message,
                "points": a.points,
                "rhs_evaluations": a.counts.work,
            })
        })
        .collect();
    let stop = match report.stop {
        Some(s) => json!(s),
        None => json!("start_failed"),
    };
    json!({
        "parameter": report.parameter,
        "stop": stop,
        "arms": arms,
        "points": points,
        "folds": folds,
        "stops": stops,
        "start": super::summary(&report.start, run),
        "wall_seconds": report.wall_seconds,
        "config": to_value(run),
        "spindle_version": env!("CARGO_PKG_VERSION"),
    })
}

/// A JSON value as a CSV cell: numbers at full precision, booleans as words, null empty.
pub(super) fn cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Rows of points as CSV, one per point, the columns of [`POINT_COLUMNS`] then
/// [`OBSERVABLE_COLUMNS`].
fn points_csv<'a>(points: impl Iterator<Item = (usize, &'a Point)>) -> String {
    let mut out = String::new();
    let header: Vec<&str> = POINT_COLUMNS
        .iter()
        .chain(OBSERVABLE_COLUMNS.iter())
        .copied()
        .collect();
    out.push_str(&header.join(","));
    out.push('\n');
    for (i, p) in points {
        let object = point_json(i, p);
        let row: Vec<String> = header
            .iter()
            .map(|key| object.get(*key).map(cell).unwrap_or_default())
            .collect();
        let _ = writeln!(out, "{}", row.join(","));
    }
    out
}

/// `branch.csv`: every point.
pub fn branch_csv(report: &BranchReport) -> String {
    points_csv(report.points.iter().enumerate())
}

/// `folds.csv`: the folds.
pub fn folds_csv(report: &BranchReport) -> String {
    points_csv(report.folds().map(|(i, p, _)| (i, p)))
}

/// An observable of a point by its JSON name (one of [`OBSERVABLE_COLUMNS`]).
fn scalar(p: &Point, name: &str) -> Option<f64> {
    to_value(&p.shape.observables)
        .get(name)
        .and_then(Value::as_f64)
}

/// `quantity` against the parameter along the branch, folds and stops marked.
pub fn branch_svg(report: &BranchReport, quantity: &str, title: &str) -> String {
    let xy = |p: &Point| Some((p.parameter, scalar(p, quantity)?));
    let mut series = Vec::new();
    for (arm, a) in report.arms.iter().enumerate() {
        let points: Vec<(f64, f64)> = report.arm(arm).into_iter().filter_map(xy).collect();
        series.push(Series::new(
            &format!(
                "to {} = {}",
                report.parameter,
                crate::display::show(a.target)
            ),
            points,
            arm,
        ));
    }
    let mut markers = Vec::new();
    for (_, p, q) in report.folds() {
        if let Some(at) = xy(p) {
            markers.push(Marker {
                label: format!("fold in {}", q.key()),
                at,
                kind: MarkerKind::Fold,
            });
        }
    }
    for (_, p, v) in report.stops() {
        if let Some(at) = xy(p) {
            markers.push(Marker {
                label: format!("{v}"),
                at,
                kind: MarkerKind::Stop,
            });
        }
    }
    plot::line_svg(title, (report.parameter.key(), quantity), &series, &markers)
}

/// The points whose contours `--contours n` writes: `n` spread evenly along the branch (by
/// index), and every stop.
pub fn contour_points(report: &BranchReport, n: usize) -> Vec<usize> {
    let len = report.points.len();
    let n = n.min(len);
    let mut chosen: Vec<usize> = match (n, len) {
        (_, 0) | (0, _) => Vec::new(),
        (1, _) => vec![0],
        _ => (0..n)
            .map(|k| ((k as f64) * (len - 1) as f64 / (n - 1) as f64).round() as usize)
            .collect(),
    };
    chosen.extend(report.stops().map(|(i, _, _)| i));
    chosen.sort_unstable();
    chosen.dedup();
    chosen
}

/// The files of `--out DIR` every branch writes, its index (the object of `--json`) last.
pub const FILES: [&str; 4] = ["branch.csv", "folds.csv", "branch.svg", "branch.json"];

/// Every file of `--out DIR`: the branch, its folds, the figure, and the contours of
/// `contours` (indices into the points) under `contours/`, indexed by `branch.json`.
pub fn files(report: &BranchReport, run: &Run, contours: &[usize], quantity: &str) -> FileSet {
    let title = format!(
        "{} along {} ({})",
        quantity,
        report.parameter,
        super::describe_scene(run)
    );
    let mut files = vec![
        ("branch.csv".to_string(), branch_csv(report)),
        ("folds.csv".to_string(), folds_csv(report)),
        (
            "branch.svg".to_string(),
            branch_svg(report, quantity, &title),
        ),
    ];
    for &i in contours {
        if let Some(p) = report.points.get(i) {
            files.push((format!("contours/point-{i:04}.csv"), contour_csv(&p.shape)));
        }
    }
    FileSet {
        run_id: None,
        files,
        index: "branch.json".to_string(),
        object: branch_json(report, run),
    }
}
