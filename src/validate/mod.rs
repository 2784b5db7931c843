//! `spindle validate`: the paper's results and the physics they rest on, checked in one run.
//!
//! * **Table 1** ([`table1`]): every row from one walk along the fixed-length branch
//!   (`configs/table1-branch.toml`), each cell against the paper at its printed precision, or,
//!   where `validation/table1/differences.csv` documents that the paper differs, against
//!   spindle's converged value recorded there.
//! * **The free prolate family** ([`family`]): its shapes from one walk in the reduced volume
//!   (`configs/prolate-family.toml`), each against an independent computation: the pressure
//!   against `-6 dE/dnu` (the identity `dE = -(P/6) dnu` at zero force, by central
//!   differences), the tension against the dilation identity `Sigma = -P nu / 2` (for
//!   `C0 = 0` and no force), and energy, length and height against a direct solve at a tighter
//!   tolerance.
//! * **The force relation** ([`force`]) three ways: `eta` itself; the `ln s` coefficient of the
//!   mean curvature fitted on the integrated solution near the pole ([`crate::poles`]); and
//!   thermodynamics: `d(energy) = -(P/6) d(nu) + (force/4) d(height)` along the walk at every
//!   row, and `force = 4 d(energy)/d(height)` along a fixed-volume family of heights. And the
//!   tether law: on the inflated side the force approaches `sqrt(2 Sigma)`, as the tube law with
//!   pressure predicts.
//!
//! Every check is a [`Check`]; nothing here prints or writes (the command and
//! [`crate::output::validate`] do).

pub mod family;
pub mod force;
pub mod table1;

use crate::branch::{BranchReport, follow};
use crate::run::Run;
use serde::Serialize;
use std::ops::ControlFlow;

/// One check.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// What was computed (`table1-c`, `prolate-0.90`, `force-a`, ...).
    pub case: String,
    /// Which quantity.
    pub quantity: String,
    /// The paper's printed value, where it prints one.
    pub paper: Option<f64>,
    /// spindle's value.
    pub computed: f64,
    /// What it is checked against (the paper's value, or an independent computation).
    pub reference: f64,
    /// What the reference is.
    pub against: String,
    /// The largest `|computed - reference|` that passes.
    pub tolerance: f64,
    /// Whether it passes.
    pub pass: bool,
}

impl Check {
    /// A check of `computed` against `reference` within `tolerance`.
    pub fn new(
        (case, quantity): (&str, &str),
        computed: f64,
        (reference, against): (f64, &str),
        tolerance: f64,
    ) -> Self {
        Self {
            case: case.to_string(),
            quantity: quantity.to_string(),
            paper: None,
            computed,
            reference,
            against: against.to_string(),
            tolerance,
            pass: (computed - reference).abs() <= tolerance,
        }
    }

    /// `computed - reference`.
    pub fn difference(&self) -> f64 {
        self.computed - self.reference
    }

    /// A failed check of a case whose shape is missing (its walk did not get there).
    pub fn missing(case: &str, quantity: &str) -> Self {
        Check::new((case, quantity), f64::NAN, (0.0, "no shape"), 0.0)
    }
}

/// The observables of the config `text`, solved as `spindle solve` would.
pub fn solved(text: &str) -> Option<crate::observables::Observables> {
    let run = crate::config::parse(text, "validate").ok()?;
    crate::solve::solve(&run)
        .converged_shape()
        .map(|s| s.observables.clone())
}

/// A walk that validation rests on, from an embedded config.
fn walk(name: &str, text: &str) -> (Run, BranchReport) {
    let run = crate::config::parse(text, name).expect("the shipped config is valid");
    let settings = run.branch.clone().expect("a [branch] table");
    let report = follow(&run, &settings, &mut |_| ControlFlow::Continue(()));
    (run, report)
}

/// Everything `spindle validate` computes.
#[derive(Clone, Debug)]
pub struct Validation {
    /// Every check, in the order of the report.
    pub checks: Vec<Check>,
    /// The Table 1 walk.
    pub table1: BranchReport,
    /// The free prolate family.
    pub family: BranchReport,
    /// The tether walk (row a's branch continued to `P = -10^4`).
    pub tether: BranchReport,
    /// Wall-clock time.
    pub wall_seconds: f64,
}

impl Validation {
    /// Whether every check passes.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }
}

/// The Table 1 walk (`configs/table1-branch.toml`).
pub const TABLE1_BRANCH: &str = include_str!("../../configs/table1-branch.toml");
/// The free prolate family (`configs/prolate-family.toml`).
pub const PROLATE_FAMILY: &str = include_str!("../../configs/prolate-family.toml");

/// Runs every check; `stage` hears what is being computed.
pub fn validate(stage: &mut dyn FnMut(&str)) -> Validation {
    let started = std::time::Instant::now();
    stage("the Table 1 walk");
    let (table1_run, table1) = walk("configs/table1-branch.toml", TABLE1_BRANCH);
    stage("the free prolate family");
    let (_, family) = walk("configs/prolate-family.toml", PROLATE_FAMILY);
    stage("the tether walk");
    let (_, tether) = walk("the tether walk", force::TETHER_WALK);
    let mut checks = Vec::new();
    stage("Table 1 against the paper");
    checks.extend(table1::checks(&table1));
    stage("the prolate family against independent solves");
    checks.extend(family::checks(&family));
    stage("the force relation");
    checks.extend(force::checks(&table1_run, &table1, &tether));
    Validation {
        checks,
        table1,
        family,
        tether,
        wall_seconds: started.elapsed().as_secs_f64(),
    }
}
