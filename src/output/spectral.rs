//! What `spindle spectral` prints and writes: the JSON keys of `spindle solve --json`
//! ([`super::summary`]) and its files ([`super::SOLVE_FILES`]), from a spectral solve.
//!
//! Every key of a solve's summary is there. Those the collocation has no counterpart of are
//! `null`: `segments`, `jacobian_condition`, `error_estimate`, `rhs_evaluations`,
//! `residual_evaluations`, `jacobian_evaluations`, `newton_dampings`, `hamiltonian_max`,
//! `pole_offset`, `pole_truncation` (and, with `symmetry = "none"`, `pole_offset_south`,
//! `tension_split`); `continuation_steps` is 0. Added: `"solver": "spectral"`, `nodes`, and
//! the spectral diagnostics `eta_pole_fit`, `eta_pole_fit_south`, `shape_residual_max`,
//! `first_integral_spread`, `arclength_error`; `config` carries the `spectral` settings.

use super::{FileSet, OutputError, contour_csv, describe_scene, finite_or_null, plot, to_value};
pub use crate::crossval::SpectralSolve;
use crate::run::Run;
use serde_json::{Value, json};
use std::path::Path;

/// The summary object: the keys of [`super::summary`], as the module says.
pub fn summary(solve: &SpectralSolve, run: &Run) -> Value {
    let report = &solve.report;
    let mut object = json!({
        "converged": report.converged(),
        "stop": report.status,
        "solver": "spectral",
        "nodes": report.nodes,
        "segments": Value::Null,
        "continuation_steps": 0,
        "continuation_parameter": Value::Null,
        "continuation_folds": [],
        "residual": finite_or_null(report.residual),
        "jacobian_condition": Value::Null,
        "error_estimate": Value::Null,
        "iterations": report.iterations,
        "rhs_evaluations": Value::Null,
        "residual_evaluations": Value::Null,
        "jacobian_evaluations": Value::Null,
        "wall_seconds": finite_or_null(solve.wall_seconds),
        "newton_dampings": Value::Null,
        "residual_history": report.residual_history,
    });
    let map = object.as_object_mut().expect("an object");
    if !report.converged() {
        map.insert(
            "hint".into(),
            json!(format!(
                "the spectral Newton iteration stopped ({:?}) at max |F| = {:.3e}: start it from the shooting shape (spindle crossval does), or change spectral.nodes (now {})",
                report.status, report.residual, report.nodes
            )),
        );
    }
    if report.converged() {
        if let Value::Object(fields) = to_value(&solve.shape.observables) {
            map.extend(fields);
        }
        let o = &report.shape.observables;
        for (key, value) in [
            ("eta_pole_fit", o.eta_pole_fit.unwrap_or(f64::NAN)),
            (
                "eta_pole_fit_south",
                o.eta_pole_fit_south.unwrap_or(f64::NAN),
            ),
            ("shape_residual_max", o.shape_residual_max),
            ("first_integral_spread", o.first_integral_spread),
            ("arclength_error", o.arclength_error),
        ] {
            map.insert(key.into(), finite_or_null(value));
        }
        map.insert(
            "contour_points".into(),
            json!(solve.shape.closed_contour_len()),
        );
    }
    let mut config = to_value(run);
    if let Some(c) = config.as_object_mut() {
        c.insert("spectral".into(), to_value(&solve.settings));
    }
    map.insert("config".into(), config);
    map.insert("spindle_version".into(), json!(env!("CARGO_PKG_VERSION")));
    object
}

/// The files of a converged spectral solve: those of `spindle solve --out`.
pub fn spectral_set(solve: &SpectralSolve, run: &Run) -> Result<FileSet, OutputError> {
    if !solve.converged() {
        return Err(OutputError::NotConverged);
    }
    Ok(FileSet {
        run_id: None,
        files: vec![
            ("contour.csv".to_string(), contour_csv(&solve.shape)),
            (
                "shape.svg".to_string(),
                plot::shape_svg(
                    &solve.shape,
                    &format!(
                        "{} (spectral, N = {})",
                        describe_scene(run),
                        solve.report.nodes
                    ),
                ),
            ),
        ],
        index: "summary.json".to_string(),
        object: summary(solve, run),
    })
}

/// Writes [`spectral_set`] into `dir` as one set, or nothing.
pub fn write(dir: &Path, solve: &SpectralSolve, run: &Run) -> Result<(), OutputError> {
    super::write_set(dir, &spectral_set(solve, run)?)
}
