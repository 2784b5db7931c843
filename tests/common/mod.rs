//! Shared fixtures for the integration tests: running configs and reading the paper's table.
#![allow(dead_code)]

use spindle::config;
use spindle::observables::Observables;
use spindle::run::Run;
use spindle::solve::{SolveReport, solve};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the `spindle` binary with `args` in `dir` and collects what it did.
pub fn spindle(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("runs")
}

/// Loads `configs/<name>.toml`.
pub fn config(name: &str) -> Run {
    config::load(&root().join("configs").join(format!("{name}.toml")))
        .unwrap_or_else(|e| panic!("configs/{name}.toml: {e}"))
}

/// Parses config text.
pub fn parse(text: &str) -> Run {
    config::parse(text, "test").unwrap_or_else(|e| panic!("{e}"))
}

/// Solves and insists on convergence.
pub fn solved(run: &Run) -> (SolveReport, Observables) {
    let report = solve(run);
    assert!(
        report.converged(),
        "not converged: {:?} residual {:e}: {:?}",
        report.status,
        report.residual,
        report.hint
    );
    let observables = report.shape.as_ref().expect("a shape").observables.clone();
    (report, observables)
}

/// One row of `validation/table1/paper.csv`.
#[derive(Clone, Debug)]
pub struct PaperRow {
    pub shape: String,
    pub nu: f64,
    pub energy: f64,
    pub pressure: f64,
    pub tension: f64,
    pub height: f64,
    pub force: f64,
}

/// The paper's Table 1, as transcribed in `validation/table1/paper.csv`.
pub fn paper_table() -> Vec<PaperRow> {
    let path: &Path = &root().join("validation/table1/paper.csv");
    let text = std::fs::read_to_string(path).expect("validation/table1/paper.csv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').map(str::trim).collect();
            let n = |i: usize| f[i].parse::<f64>().unwrap();
            PaperRow {
                shape: f[0].to_string(),
                nu: n(1),
                energy: n(2),
                pressure: n(3),
                tension: n(4),
                height: n(5),
                force: n(6),
            }
        })
        .collect()
}

/// The paper's row `shape`.
pub fn paper_row(shape: &str) -> PaperRow {
    paper_table()
        .into_iter()
        .find(|r| r.shape == shape)
        .unwrap_or_else(|| panic!("no row {shape}"))
}
