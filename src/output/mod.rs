//! Everything a run writes: the JSON summary (also printed by `spindle solve --json`), the
//! contour CSV and the figures ([`plot`]). A directory's files are written as one set with an
//! index that lists them ([`files`]): a reader can always tell a complete set from a mixed or
//! partial one. Nothing is written for a solve that did not converge.

pub mod bench;
pub mod branch;
pub mod crossval;
pub mod files;
pub mod map;
pub mod plot;
pub mod pole;
pub mod spectral;
pub mod validate;

pub use files::{FileSet, OutputError, Prepared, ReadError, prepare, write_set};

use crate::observables::Shape;
use crate::run::{PreviousShape, Run, Sample, start_limit};
use crate::scene::{C0_LIMIT, MAX_POLE_SLOPE};
use crate::solve::SolveReport;
use serde::Serialize;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// Reads the shape of a converged run from its `--out` directory: `summary.json` and the
/// `contour.csv` it lists, checked to belong together ([`files::read_set`]) and to describe a
/// shape (finite scalars, a length above `2 sqrt 2`, samples along `0 <= s <= length` in
/// increasing order with `r >= 0`).
pub fn read_previous(dir: &Path) -> Result<PreviousShape, ReadError> {
    let set = files::read_set(dir, "summary.json")?;
    let summary = &set.index;
    let summary_path = dir.join("summary.json");
    let contour_path = dir.join("contour.csv");
    let bad = |path: &Path, message: String| ReadError::Format {
        path: path.to_path_buf(),
        message,
    };
    // Each scalar within the limits a config's [guess] has (README, input limits).
    let number = |key: &str| {
        let limit = start_limit(key).expect("a starting scalar");
        let value = summary
            .get(key)
            .and_then(Value::as_f64)
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                bad(
                    &summary_path,
                    format!("no finite number \"{key}\" (is it the summary of a converged run?)"),
                )
            })?;
        if value.abs() > limit {
            return Err(bad(
                &summary_path,
                format!(
                    "{key} = {} is beyond the largest magnitude spindle starts from, {}",
                    crate::display::show(value),
                    crate::display::show(limit)
                ),
            ));
        }
        Ok(value)
    };
    let length = number("length")?;
    if length <= crate::conventions::MIN_LENGTH {
        return Err(bad(
            &summary_path,
            format!(
                "length = {} is not the length of a closed shape of area 4 pi (more than 2 sqrt 2 = {:.6})",
                crate::display::show(length),
                crate::conventions::MIN_LENGTH
            ),
        ));
    }
    let c0 = match summary.pointer("/config/scene/c0") {
        None | Some(Value::Null) => 0.0,
        Some(v) => v
            .as_f64()
            .filter(|c| c.is_finite() && c.abs() <= C0_LIMIT)
            .ok_or_else(|| {
                bad(
                    &summary_path,
                    format!(
                        "config.scene.c0 is not a finite number of magnitude at most {}",
                        crate::display::show(C0_LIMIT)
                    ),
                )
            })?,
    };
    let south = match summary.get("pole_slope_south") {
        None | Some(Value::Null) => None,
        Some(v) => Some(
            v.as_f64()
                .filter(|x| x.is_finite() && x.abs() <= MAX_POLE_SLOPE)
                .ok_or_else(|| {
                    bad(
                        &summary_path,
                        format!(
                            "pole_slope_south is not a finite number of magnitude at most {}",
                            crate::display::show(MAX_POLE_SLOPE)
                        ),
                    )
                })?,
        ),
    };
    let contour_bytes = set.files.get("contour.csv").ok_or_else(|| {
        bad(
            &summary_path,
            "lists no contour.csv (is it the summary of a converged solve?)".into(),
        )
    })?;
    let contour_text = std::str::from_utf8(contour_bytes)
        .map_err(|_| bad(&contour_path, "not UTF-8 text".into()))?;
    let mut lines = contour_text.lines();
    if lines.next().map(str::trim) != Some(CONTOUR_COLUMNS) {
        return Err(bad(
            &contour_path,
            format!("the header must be {CONTOUR_COLUMNS}"),
        ));
    }
    let mut contour: Vec<Sample> = Vec::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let at = |what: &str| bad(&contour_path, format!("line {}: {what}", i + 2));
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| at("not a row of numbers"))?;
        if v.len() != 9 || !v.iter().all(|x| x.is_finite()) {
            return Err(at("expected 9 finite numbers"));
        }
        let sample = Sample {
            s: v[0],
            psi: v[3],
            psi_s: v[4],
            gamma: v[5],
            r: v[1],
        };
        if sample.r < 0.0 || sample.s < 0.0 || sample.s > length * (1.0 + 1e-12) {
            return Err(at("r must be at least 0 and s between 0 and the length"));
        }
        if contour.last().is_some_and(|p| sample.s <= p.s) {
            return Err(at("s must increase down the rows"));
        }
        contour.push(sample);
    }
    if contour.len() < 4 {
        return Err(bad(&contour_path, "needs at least four rows".into()));
    }
    Ok(PreviousShape {
        source: Some(dir.to_path_buf()),
        pole_slope: number("pole_slope")?,
        pole_slope_south: south,
        eta: number("eta")?,
        tension: number("tension")?,
        pressure: number("pressure")?,
        c0,
        length,
        samples: contour,
        linearized: None,
    })
}

/// The CSV columns, in order.
pub const CONTOUR_COLUMNS: &str = "s,r,z,psi,psi_s,gamma,c1,c2,mean_curvature";

/// The summary of a solve as one JSON object: the report, the observables of a converged
/// shape, and the resolved run.
pub fn summary(report: &SolveReport, run: &Run) -> Value {
    let mut object = json!({
        "converged": report.converged(),
        "stop": report.status,
        "segments": report.segments,
        "continuation_steps": report.continuation_steps,
        "continuation_parameter": report.continuation_parameter,
        "continuation_folds": report.continuation_folds,
        "residual": finite_or_null(report.residual),
        "jacobian_condition": report.jacobian_condition.map_or(Value::Null, finite_or_null),
        "error_estimate": report.error_estimate.map_or(Value::Null, finite_or_null),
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
        map.insert("contour_points".into(), json!(shape.closed_contour_len()));
    }
    map.insert("config".into(), to_value(run));
    map.insert("spindle_version".into(), json!(env!("CARGO_PKG_VERSION")));
    object
}

pub(crate) fn to_value<T: Serialize>(value: &T) -> Value {
    serde_json::to_value(value).unwrap_or(Value::Null)
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// The contour as CSV text, full precision: with its pole caps ([`Shape::closed_contour`]), so
/// that it runs from next to one pole to next to the other.
pub fn contour_csv(shape: &Shape) -> String {
    let contour = shape.closed_contour();
    let mut out = String::with_capacity(contour.len() * 200);
    out.push_str(CONTOUR_COLUMNS);
    out.push('\n');
    for p in &contour {
        let _ = writeln!(
            out,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            p.s, p.r, p.z, p.psi, p.psi_s, p.gamma, p.c1, p.c2, p.mean_curvature
        );
    }
    out
}

/// The files `spindle solve --out` writes.
pub const SOLVE_FILES: [&str; 3] = ["contour.csv", "summary.json", "shape.svg"];

/// Writes `contour.csv`, `shape.svg` and `summary.json` (their index) of a converged solve
/// into `dir` (created if missing) as one set, or nothing; see [`files`].
pub fn write(dir: &Path, report: &SolveReport, run: &Run) -> Result<(), OutputError> {
    write_set(dir, &solve_set(report, run)?)
}

/// The files of a converged solve.
pub fn solve_set(report: &SolveReport, run: &Run) -> Result<FileSet, OutputError> {
    let shape = report.converged_shape().ok_or(OutputError::NotConverged)?;
    Ok(FileSet {
        run_id: None,
        files: vec![
            ("contour.csv".to_string(), contour_csv(shape)),
            (
                "shape.svg".to_string(),
                plot::shape_svg(shape, &describe_scene(run)),
            ),
        ],
        index: "summary.json".to_string(),
        object: summary(report, run),
    })
}

/// A one-line description of a run's scene, for figure titles.
pub fn describe_scene(run: &Run) -> String {
    let fixed: Vec<String> = run
        .scene
        .fixed()
        .iter()
        .map(|(q, v)| format!("{q} = {v}"))
        .collect();
    let c0 = if run.scene.c0 == 0.0 {
        String::new()
    } else {
        format!(", C0 = {}", run.scene.c0)
    };
    format!("{}{c0}", fixed.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observables::all_finite;
    use crate::solve::solve;

    /// The names in `dir`, sorted.
    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .expect("readable")
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// The unit sphere with spontaneous curvature 0.5 (stationary at P = -2 Sigma + 2 C0 -
    /// C0^2), so that `c0` has something to be read back.
    const SPHERE_C0: &str = "[membrane]\nspontaneous_curvature = 0.5\n\
        [fixed]\ntension = 2.0\npressure = -3.25\n\
        [guess]\npole_slope = 1.2\nlength = 3.0\n[solver]\ntolerance = 1e-12\n";

    fn solved(text: &str) -> (SolveReport, Run) {
        let run = crate::config::parse(text, "test").expect("a valid config");
        let report = solve(&run);
        assert!(report.converged(), "{:?}", report.hint);
        (report, run)
    }

    fn not_converged() -> (SolveReport, Run) {
        let run = crate::config::parse(
            "[fixed]\nreduced_volume = 0.9\nforce = 0\n[solver]\nmax_iterations = 1\n",
            "test",
        )
        .expect("a valid config");
        let report = solve(&run);
        assert!(!report.converged());
        (report, run)
    }

    #[test]
    fn finite_or_null_keeps_numbers_and_drops_the_rest() {
        assert_eq!(finite_or_null(1.5), json!(1.5));
        assert_eq!(finite_or_null(-0.0), json!(-0.0));
        assert_eq!(finite_or_null(f64::MAX), json!(f64::MAX));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(finite_or_null(bad), Value::Null, "{bad}");
        }
    }

    #[test]
    fn summary_of_a_failed_start_has_a_null_residual_and_no_nan() {
        // A start that cannot be integrated leaves the residual infinite; the summary says null.
        let (_, run) = not_converged();
        let problem = crate::solve::prepare(&run).problem;
        let x0 = nalgebra::DVector::from_element(problem.layout.dimension(), f64::NAN);
        let mut report = crate::solve::solve_from(&run, problem, x0);
        assert_eq!(report.status, crate::solve::SolveStatus::StartFailed);
        assert!(!report.residual.is_finite());
        // Non-finite numbers elsewhere come out as null too.
        report.residual_history.push(f64::NAN);
        report.wall_seconds = f64::INFINITY;
        let value = summary(&report, &run);
        assert_eq!(value["residual"], Value::Null);
        assert_eq!(value["stop"], "start_failed");
        assert_eq!(value["residual_history"], json!([Value::Null]));
        assert_eq!(value["wall_seconds"], Value::Null);
        let text = serde_json::to_string_pretty(&value).unwrap();
        for word in ["NaN", "nan", "inf"] {
            assert!(!text.contains(word), "{word} in {text}");
        }
        // And it is valid JSON.
        let back: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back["converged"], false);
    }

    #[test]
    fn summary_of_a_failed_solve_has_no_observables() {
        let (report, run) = not_converged();
        let value = summary(&report, &run);
        assert_eq!(value["converged"], false);
        assert_eq!(value["stop"], "max_iterations");
        assert_eq!(value["residual"], json!(report.residual));
        assert!(
            value["hint"]
                .as_str()
                .unwrap()
                .contains("solver.max_iterations")
        );
        for absent in [
            "energy",
            "reduced_volume",
            "height",
            "force",
            "contour_points",
        ] {
            assert!(
                value.get(absent).is_none(),
                "{absent} reported without a shape"
            );
        }
        assert!(value["config"].is_object());
        assert_eq!(value["spindle_version"], env!("CARGO_PKG_VERSION"));
    }

    #[test]
    fn summary_of_a_converged_solve_has_the_schema() {
        let (report, run) = solved(SPHERE_C0);
        let shape = report.converged_shape().unwrap();
        let value = summary(&report, &run);
        assert_eq!(value["converged"], true);
        assert_eq!(value["stop"], "converged");
        assert!(value.get("hint").is_none());
        for key in [
            "residual",
            "residual_history",
            "iterations",
            "newton_dampings",
            "rhs_evaluations",
            "residual_evaluations",
            "jacobian_evaluations",
            "wall_seconds",
            "reduced_volume",
            "area",
            "length",
            "height",
            "pressure",
            "tension",
            "force",
            "eta",
            "pole_slope",
            "pole_slope_south",
            "energy",
            "hamiltonian_max",
            "pole_offset",
            "pole_offset_south",
            "pole_truncation",
            "tension_split",
            "contour_points",
            "config",
            "spindle_version",
        ] {
            assert!(value.get(key).is_some(), "{key} missing");
        }
        // Mirror symmetry: the south-pole fields are null, not absent.
        assert_eq!(value["pole_slope_south"], Value::Null);
        assert_eq!(value["tension_split"], Value::Null);
        assert_eq!(value["contour_points"], json!(shape.closed_contour_len()));
        assert_eq!(value["energy"], json!(shape.observables.energy));
        assert_eq!(value["config"]["scene"]["c0"], json!(0.5));
        // A converged shape reports every observable as a number: none became null.
        for key in [
            "residual",
            "wall_seconds",
            "reduced_volume",
            "area",
            "length",
            "height",
            "pressure",
            "tension",
            "force",
            "eta",
            "pole_slope",
            "energy",
            "hamiltonian_max",
            "pole_offset",
            "pole_truncation",
        ] {
            assert!(value[key].is_number(), "{key} = {}", value[key]);
        }
    }

    #[test]
    fn write_creates_both_files_and_nothing_else() {
        let (report, run) = solved(SPHERE_C0);
        let shape = report.converged_shape().unwrap();
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let dir = tmp.path().join("nested/out"); // created on demand
        write(&dir, &report, &run).expect("written");
        assert_eq!(entries(&dir), ["contour.csv", "shape.svg", "summary.json"]);

        let csv = std::fs::read_to_string(dir.join("contour.csv")).unwrap();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next(),
            Some("s,r,z,psi,psi_s,gamma,c1,c2,mean_curvature")
        );
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), shape.closed_contour_len());
        assert!(rows.iter().all(|r| r.split(',').count() == 9));

        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        assert!(text.ends_with('\n'));
        let written: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(written["converged"], true);
        assert_eq!(written["contour_points"], json!(shape.closed_contour_len()));
        assert_eq!(written["stop"], "converged");
        // The same object as `summary` (floats to within serde_json's parsing, <= 1 ulp).
        let expected = summary(&report, &run);
        for key in ["energy", "height", "length", "pressure", "tension", "eta"] {
            let (a, b) = (
                written[key].as_f64().unwrap(),
                expected[key].as_f64().unwrap(),
            );
            assert!(
                (a - b).abs() <= 2.0 * f64::EPSILON * b.abs(),
                "{key}: {a} vs {b}"
            );
        }
        assert_eq!(written["config"], expected["config"]);

        // Writing again replaces the files in place, still without leftovers.
        write(&dir, &report, &run).expect("rewritten");
        assert_eq!(entries(&dir), ["contour.csv", "shape.svg", "summary.json"]);
    }

    #[test]
    fn an_unconverged_solve_writes_nothing() {
        let (report, run) = not_converged();
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let dir = tmp.path().join("out");
        assert!(matches!(
            write(&dir, &report, &run),
            Err(OutputError::NotConverged)
        ));
        assert!(!dir.exists(), "not even the directory");
    }

    #[test]
    fn a_target_that_is_a_file_is_an_error_and_leaves_nothing() {
        let (report, run) = solved(SPHERE_C0);
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let target = tmp.path().join("out");
        std::fs::write(&target, "not a directory").unwrap();
        match write(&target, &report, &run) {
            Err(OutputError::NotADirectory(path)) => assert_eq!(path, target),
            other => panic!("expected an I/O error, got {other:?}"),
        }
        assert_eq!(entries(tmp.path()), ["out"]);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "not a directory");
    }

    #[test]
    fn a_directory_in_the_way_is_an_error_and_leaves_nothing() {
        // contour.csv is taken by a (non-empty) directory: refused before anything is
        // written, and the directory is left alone.
        let (report, run) = solved(SPHERE_C0);
        let tmp = tempfile::tempdir().expect("a temporary directory");
        std::fs::create_dir(tmp.path().join("contour.csv")).unwrap();
        std::fs::write(tmp.path().join("contour.csv/keep"), "").unwrap();
        match write(tmp.path(), &report, &run) {
            Err(OutputError::InTheWay(path)) => assert_eq!(path, tmp.path().join("contour.csv")),
            other => panic!("expected InTheWay, got {other:?}"),
        }
        assert_eq!(entries(tmp.path()), ["contour.csv"]);
        assert_eq!(entries(&tmp.path().join("contour.csv")), ["keep"]);
    }

    #[test]
    fn a_rewrite_replaces_every_file_and_leaves_nothing_else() {
        let (report, run) = solved(SPHERE_C0);
        let tmp = tempfile::tempdir().expect("a temporary directory");
        std::fs::write(tmp.path().join("contour.csv"), "old contour").unwrap();
        std::fs::write(tmp.path().join("summary.json"), "old summary").unwrap();
        write(tmp.path(), &report, &run).unwrap();
        // No lock, no temporary: only the set.
        assert_eq!(
            entries(tmp.path()),
            ["contour.csv", "shape.svg", "summary.json"]
        );
        let csv = std::fs::read_to_string(tmp.path().join("contour.csv")).unwrap();
        assert!(csv.starts_with(CONTOUR_COLUMNS));
        // The summary lists both data files, and the contour's rows are its points.
        let set = files::read_set(tmp.path(), "summary.json").unwrap();
        let listed = set.index["files"].as_object().unwrap();
        assert_eq!(listed.len(), 2);
        assert_eq!(
            listed["contour.csv"]["rows"], set.index["contour_points"],
            "rows = contour_points"
        );
        assert_eq!(set.index["run_id"].as_str().unwrap().len(), 16);
    }

    #[test]
    fn read_previous_reads_back_what_write_wrote() {
        let (report, run) = solved(SPHERE_C0);
        let shape = report.converged_shape().unwrap();
        assert!(all_finite(shape));
        let o = &shape.observables;
        let tmp = tempfile::tempdir().expect("a temporary directory");
        write(tmp.path(), &report, &run).unwrap();
        let back = read_previous(tmp.path()).expect("readable");
        assert_eq!(back.source.as_deref(), Some(tmp.path()));
        // JSON floats parse back to within an ulp (serde_json without float_roundtrip).
        let close = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON * b.abs();
        for (name, a, b) in [
            ("pole_slope", back.pole_slope, o.pole_slope),
            ("eta", back.eta, o.eta),
            ("tension", back.tension, o.tension),
            ("pressure", back.pressure, o.pressure),
            ("length", back.length, o.length),
        ] {
            assert!(close(a, b), "{name}: {a} vs {b}");
        }
        assert_eq!(back.c0, 0.5);
        assert_eq!(back.pole_slope_south, None);
        // The CSV is written at full precision: the contour comes back bit for bit, and it is
        // the start an in-memory shape gives.
        let in_memory = crate::guess::previous_from_shape(shape, 0.5);
        assert_eq!(back.samples, in_memory.samples);
    }

    /// Writes a set of `contour.csv` (`rows` under the header) indexed by `object`.
    fn write_pair(dir: &Path, object: Value, rows: &str) {
        let set = FileSet {
            run_id: None,
            files: vec![(
                "contour.csv".to_string(),
                format!("{CONTOUR_COLUMNS}\n{rows}"),
            )],
            index: "summary.json".to_string(),
            object,
        };
        write_set(dir, &set).unwrap();
    }

    #[test]
    fn read_previous_refuses_what_spindle_does_not_write() {
        let tmp = tempfile::tempdir().expect("a temporary directory");
        assert!(matches!(
            read_previous(tmp.path()),
            Err(ReadError::Io { .. })
        ));
        let rows = "0.1,0.1,2,0.1,1,0,-1,-1,1\n0.2,0.2,2,0.2,1,0,-1,-1,1\n\
                    0.3,0.3,2,0.3,1,0,-1,-1,1\n0.4,0.4,2,0.4,1,0,-1,-1,1\n";
        let format_error = |dir: &Path| match read_previous(dir) {
            Err(ReadError::Format { message, .. }) => message,
            other => panic!("expected a format error, got {other:?}"),
        };
        // A summary without observables (a failed run) is not a start.
        let (report, run) = not_converged();
        write_pair(tmp.path(), summary(&report, &run), rows);
        assert!(format_error(tmp.path()).contains("converged run"));
        // Nor is one of a negative length, or a contour with another header, out of order,
        // or beyond the length.
        let (report, run) = solved(SPHERE_C0);
        let good = summary(&report, &run);
        let mut negative = good.clone();
        negative["length"] = json!(-3.0);
        write_pair(tmp.path(), negative, rows);
        assert!(format_error(tmp.path()).contains("length = -3"));
        let reversed: String = rows.lines().rev().map(|l| format!("{l}\n")).collect();
        write_pair(tmp.path(), good.clone(), &reversed);
        assert!(format_error(tmp.path()).contains("s must increase"));
        write_pair(tmp.path(), good.clone(), "0.1,-0.1,2,0.1,1,0,-1,-1,1\n");
        assert!(format_error(tmp.path()).contains("r must be at least 0"));
        write_pair(tmp.path(), good.clone(), rows);
        assert!(read_previous(tmp.path()).is_ok());
        // A summary written by hand (no run id, no manifest) is not read.
        std::fs::write(
            tmp.path().join("summary.json"),
            serde_json::to_string(&good).unwrap(),
        )
        .unwrap();
        assert!(format_error(tmp.path()).contains("run_id"));
    }

    #[test]
    fn a_contour_that_is_not_the_summarys_is_refused() {
        // A whole pair, then the contour of another run put beside its summary: refused,
        // naming both files, as is a contour cut short.
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let (report, run) = solved(SPHERE_C0);
        write(tmp.path(), &report, &run).unwrap();
        assert!(read_previous(tmp.path()).is_ok());
        let path = tmp.path().join("contour.csv");
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replacen('1', "2", 1)).unwrap();
        match read_previous(tmp.path()) {
            Err(e @ ReadError::Mismatch { .. }) => {
                let m = e.to_string();
                assert!(
                    m.contains("contour.csv") && m.contains("summary.json"),
                    "{m}"
                );
                assert!(m.contains("SHA-256"), "{m}");
            }
            other => panic!("expected a mismatch, got {other:?}"),
        }
        std::fs::write(&path, &text[..text.len() / 2]).unwrap();
        assert!(matches!(
            read_previous(tmp.path()),
            Err(ReadError::Mismatch { what: "size", .. })
        ));
    }
}
