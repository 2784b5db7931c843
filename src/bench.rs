//! A work-precision study (`spindle bench`): for each case, the solve swept over tolerances
//! from `1e-4` to `1e-12`, each point's median wall time, right-hand-side evaluations, Newton
//! iterations and error against a reference solved at the tightest settings; and the unit the
//! work is counted in, one plain pole-to-equator shot of the free prolate at `nu = 0.90`.
//!
//! The cases are built in (their configs are compiled into the binary), so `spindle bench`
//! runs anywhere. The **error** of a point is the largest over the reported quantities
//! (reduced volume, length, height, pressure, tension, force, energy) of
//! `|x - x_ref| / max(|x_ref|, 1)`: relative, except for quantities near zero (the free
//! prolate's force), where it is absolute. The **reference** is the same case at tolerance
//! `1e-13` (the smallest the solver accepts) on twice the segments the `1e-12` solve takes (the
//! pole offset follows the tolerance, a tenth of it for the series' truncation). There is no
//! spectral solver to compare against yet (issue 6).
//!
//! Nothing here prints or writes files.

use crate::config;
use crate::integrate::{IntegratorSettings, shoot};
use crate::model::Parameters;
use crate::observables::{Observables, relative_error};
use crate::run::{MIN_INTEGRATOR_TOLERANCE, Run};
use crate::series::pole_start_value;
use crate::solve::{SolveReport, solve};
use serde::Serialize;
use std::time::Instant;

/// The tolerances swept, one per decade.
pub const TOLERANCES: [f64; 9] = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12];

/// The quantities whose error is measured: every scalar `solve` reports of the shape (the
/// pole slope too, which is often the worst: `validation/scipy/results.txt`).
pub const QUANTITIES: [&str; 8] = [
    "reduced_volume",
    "length",
    "height",
    "pressure",
    "tension",
    "force",
    "energy",
    "pole_slope",
];

/// A case: a name (as in `spindle validate` where it has one) and its run.
#[derive(Clone, Debug)]
pub struct Case {
    /// Its name in outputs.
    pub name: &'static str,
    /// The run, at its config's tolerance (the sweep replaces it).
    pub run: Run,
}

/// The built-in configs of the cases.
const CASES: [(&str, &str); 7] = [
    ("prolate-0.90", config::DEFAULT_CONFIG),
    ("table1-a", include_str!("../configs/table1-a.toml")),
    ("table1-c", include_str!("../configs/table1-c.toml")),
    ("table1-f", include_str!("../configs/table1-f.toml")),
    ("table1-j", include_str!("../configs/table1-j.toml")),
    (
        "spontaneous-curvature",
        include_str!("../configs/spontaneous-curvature.toml"),
    ),
    (
        "prolate-0.90-whole",
        "[fixed]\nreduced_volume = 0.90\nforce = 0.0\n[shape]\nsymmetry = \"none\"\n",
    ),
];

/// The cases: all of them, or for `quick` the prolate and the spindle (row c).
pub fn cases(quick: bool) -> Vec<Case> {
    CASES
        .iter()
        .filter(|(name, _)| !quick || ["prolate-0.90", "table1-c"].contains(name))
        .map(|(name, text)| Case {
            name,
            run: config::parse(text, name).expect("a built-in case parses"),
        })
        .collect()
}

/// The hard cases of shooting (issue 8), each solved from its config alone: spindle's own
/// start, or a continuation from a documented neighbour that spindle walks itself
/// (`guess.continue_from`, the automatic one in `C0` beyond
/// [`crate::solve::CURVATURE_ANCHOR`], or the one from zero force where a fixed force's direct
/// solve fails).
const HARD: [(&str, &str, &str); 18] = [
    (
        "tether-2614",
        "Table 1 row a: a tether (neck radius 0.0185)",
        include_str!("../configs/table1-a.toml"),
    ),
    (
        "tether-10000",
        "the same branch at P = -1e4 (from row d)",
        "[fixed]\nlength = 3.619846757804\npressure = -10000\n[guess]\ncontinue_from = { pressure = 11.34 }\n",
    ),
    (
        "tether-40000",
        "the same branch at P = -4e4: neck under 0.005 (from row d)",
        "[fixed]\nlength = 3.619846757804\npressure = -40000\n[guess]\ncontinue_from = { pressure = 11.34 }\n",
    ),
    (
        "contact-f",
        "Table 1 row f: height 0.17, near self-contact",
        include_str!("../configs/table1-f.toml"),
    ),
    (
        "contact-g",
        "Table 1 row g: height 0.22",
        include_str!("../configs/table1-g.toml"),
    ),
    (
        "lobes-j",
        "Table 1 row j: eight lobes",
        include_str!("../configs/table1-j.toml"),
    ),
    (
        "sphere-0.999",
        "free at nu = 0.999: the prolate, not the sphere",
        "[fixed]\nreduced_volume = 0.999\nforce = 0\n",
    ),
    (
        "sphere-0.9999",
        "free at nu = 0.9999",
        "[fixed]\nreduced_volume = 0.9999\nforce = 0\n",
    ),
    (
        "c0+2-0.65",
        "free, C0 = 2, nu = 0.65",
        "[membrane]\nspontaneous_curvature = 2\n[fixed]\nreduced_volume = 0.65\nforce = 0\n",
    ),
    (
        "c0+2-0.80",
        "free, C0 = 2, nu = 0.80",
        "[membrane]\nspontaneous_curvature = 2\n[fixed]\nreduced_volume = 0.80\nforce = 0\n",
    ),
    (
        "c0+3-0.65",
        "free, C0 = 3, nu = 0.65 (through C0 = 2)",
        "[membrane]\nspontaneous_curvature = 3\n[fixed]\nreduced_volume = 0.65\nforce = 0\n",
    ),
    (
        "c0+3-0.80",
        "free, C0 = 3, nu = 0.80 (through C0 = 2)",
        "[membrane]\nspontaneous_curvature = 3\n[fixed]\nreduced_volume = 0.80\nforce = 0\n",
    ),
    (
        "c0-2-0.65",
        "free, C0 = -2, nu = 0.65",
        "[membrane]\nspontaneous_curvature = -2\n[fixed]\nreduced_volume = 0.65\nforce = 0\n",
    ),
    (
        "c0-2-0.80",
        "free, C0 = -2, nu = 0.80",
        "[membrane]\nspontaneous_curvature = -2\n[fixed]\nreduced_volume = 0.80\nforce = 0\n",
    ),
    (
        "c0-3-0.65",
        "free, C0 = -3, nu = 0.65 (through C0 = -2)",
        "[membrane]\nspontaneous_curvature = -3\n[fixed]\nreduced_volume = 0.65\nforce = 0\n",
    ),
    (
        "c0-3-0.80",
        "free, C0 = -3, nu = 0.80 (through C0 = -2)",
        "[membrane]\nspontaneous_curvature = -3\n[fixed]\nreduced_volume = 0.80\nforce = 0\n",
    ),
    (
        "force-50",
        "nu = 0.9 pulled by force 50 (from force 10)",
        "[fixed]\nreduced_volume = 0.9\nforce = 50\n[guess]\ncontinue_from = { force = 10 }\n",
    ),
    (
        "force-20",
        "nu = 0.9 pulled by force 20 (from force 0, by itself)",
        "[fixed]\nreduced_volume = 0.9\nforce = 20\n",
    ),
];

/// A hard case: its name, what it is, its run.
#[derive(Clone, Debug)]
pub struct HardCase {
    /// Its name.
    pub name: &'static str,
    /// What it is.
    pub what: &'static str,
    /// The run.
    pub run: Run,
}

/// The hard cases.
pub fn hard_cases() -> Vec<HardCase> {
    HARD.iter()
        .map(|(name, what, text)| HardCase {
            name,
            what,
            run: config::parse(text, name).expect("a built-in case parses"),
        })
        .collect()
}

/// How a hard case went.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HardResult {
    /// Its name.
    pub case: String,
    /// What it is.
    pub what: String,
    /// Whether it converged.
    pub converged: bool,
    /// Newton iterations (after any continuation).
    pub iterations: u64,
    /// Continuation steps.
    pub continuation_steps: usize,
    /// The final residual.
    pub residual: f64,
    /// Wall time of the solve, in seconds.
    pub seconds: f64,
    /// The largest `|Ham|` along the shape (zero on a solution: its drift).
    pub hamiltonian_max: Option<f64>,
    /// The smallest distance of the meridian to itself or the axis (the height for a convex
    /// shape; the neck for a tether).
    pub min_gap: Option<f64>,
    /// Whether the shape touches itself.
    pub self_contact: Option<bool>,
    /// Its height (to tell the prolate from the sphere).
    pub height: Option<f64>,
}

/// Solves a hard case once.
pub fn hard(case: &HardCase) -> HardResult {
    let report = solve(&case.run);
    let o = report.converged_shape().map(|s| &s.observables);
    HardResult {
        case: case.name.to_string(),
        what: case.what.to_string(),
        converged: report.converged(),
        iterations: report.iterations,
        continuation_steps: report.continuation_steps,
        residual: report.residual,
        seconds: report.wall_seconds,
        hamiltonian_max: o.map(|o| o.hamiltonian_max),
        min_gap: o.map(|o| o.min_gap),
        self_contact: o.map(|o| o.self_contact),
        height: o.map(|o| o.height),
    }
}

/// A perturbed start of the free prolate at `nu = 0.90`, and where it went.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BasinRow {
    /// The starting scalar perturbed (`"all"`: every one at once).
    pub quantity: String,
    /// The factor it was multiplied by (its converged value times this is the start).
    pub factor: f64,
    /// Whether Newton converged.
    pub converged: bool,
    /// Whether to the same shape (energy and height within `1e-8` of the default solve's).
    pub same_shape: bool,
    /// Newton iterations.
    pub iterations: u64,
}

/// The factors of [`basin`].
pub const BASIN_FACTORS: [f64; 6] = [0.5, 0.7, 0.9, 1.1, 1.5, 2.0];

/// The basin of attraction covered: the free prolate at `nu = 0.90` started from its
/// converged pole slope, tension, pressure and length each scaled by [`BASIN_FACTORS`] (the
/// others at their converged values, the nodes from the spheroid), and all four at once.
pub fn basin() -> Vec<BasinRow> {
    let run = config::default_run();
    let report = solve(&run);
    let o = report
        .converged_shape()
        .expect("the default converges")
        .observables
        .clone();
    let exact = [
        ("pole_slope", o.pole_slope),
        ("tension", o.tension),
        ("pressure", o.pressure),
        ("length", o.length),
    ];
    let mut rows = Vec::new();
    for which in ["pole_slope", "tension", "pressure", "length", "all"] {
        for &factor in &BASIN_FACTORS {
            let value = |q: &str| {
                let v = exact.iter().find(|e| e.0 == q).expect("a scalar").1;
                if which == q || which == "all" {
                    v * factor
                } else {
                    v
                }
            };
            let mut start = run.clone();
            start.guess.pole_slope = Some(value("pole_slope"));
            start.guess.tension = Some(value("tension"));
            start.guess.pressure = Some(value("pressure"));
            start.guess.length = Some(value("length"));
            let r = solve(&start);
            let same = r.converged_shape().is_some_and(|s| {
                (s.observables.energy - o.energy).abs() < 1e-8
                    && (s.observables.height - o.height).abs() < 1e-8
            });
            rows.push(BasinRow {
                quantity: which.to_string(),
                factor,
                converged: r.converged(),
                same_shape: same,
                iterations: r.iterations,
            });
        }
    }
    rows
}

/// One point of the study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchPoint {
    /// The case's name.
    pub case: String,
    /// The requested tolerance.
    pub tolerance: f64,
    /// Median wall time of one solve from the case's own start, in seconds.
    pub seconds: f64,
    /// The median over the repeats of one solve's time over the mean time of the unit shots
    /// ([`UnitShot`]) run right after it for as long again: the cost in shots, each solve
    /// counted against shots timed under its own load.
    pub shots: f64,
    /// Right-hand-side evaluations of one solve.
    pub rhs_evaluations: u64,
    /// Newton iterations of one solve (after any continuation to the scene).
    pub iterations: u64,
    /// Continuation steps that reached the scene.
    pub continuation_steps: usize,
    /// Whether it converged.
    pub converged: bool,
    /// The largest error of the reported quantities against the reference (absent if the
    /// point or the reference did not converge).
    pub error: Option<f64>,
    /// The quantity with that error.
    pub worst: Option<String>,
    /// The solve's own estimate of its error ([`crate::accuracy`]).
    pub estimate: Option<f64>,
    /// Dop853's tolerance when fixed (`spindle bench --integrator-factor`); absent for
    /// spindle's own, a tenth of the tolerance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub integrator_tolerance: Option<f64>,
}

/// The reference of a case: at tolerance `1e-13` on twice the segments of the `1e-12` solve.
pub fn reference(case: &Case) -> Option<Observables> {
    let mut run = case.run.clone();
    run.solver.tolerance = 1e-12;
    let tight = solve(&run);
    let segments = tight.segments;
    run.solver.tolerance = 1e-13;
    run.solver.segments = Some((2 * segments).min(crate::run::MAX_SEGMENTS));
    let report = solve(&run);
    report
        .converged_shape()
        .or_else(|| tight.converged_shape())
        .map(|s| s.observables.clone())
}

/// The largest error of `o` against `reference` over [`QUANTITIES`], and which.
pub fn error(o: &Observables, reference: &Observables) -> (f64, &'static str) {
    QUANTITIES
        .iter()
        .map(|&q| {
            let value = |o: &Observables| o.named(q).expect("a quantity Observables names");
            (relative_error(value(o), value(reference)), q)
        })
        .fold(
            (0.0, QUANTITIES[0]),
            |best, e| if e.0 > best.0 { e } else { best },
        )
}

/// The median of `values` (which it sorts).
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// The integrator tolerance `factor` (at most 1) times `tolerance`, kept above round-off as
/// `solver.integrator_tolerance` is.
pub fn integrator_tolerance(factor: f64, tolerance: f64) -> f64 {
    (factor.min(1.0) * tolerance).max(MIN_INTEGRATOR_TOLERANCE)
}

/// `case` solved at `tolerance`, `repeats` times (at least once), against `reference`, each
/// solve followed by the unit `shot` for as long again ([`BenchPoint::shots`]).
pub fn measure(
    case: &Case,
    tolerance: f64,
    repeats: usize,
    reference: Option<&Observables>,
    shot: &UnitShot,
) -> BenchPoint {
    let mut run = case.run.clone();
    run.solver.tolerance = tolerance;
    let (mut times, mut ratios) = (Vec::new(), Vec::new());
    let mut last: Option<SolveReport> = None;
    for _ in 0..repeats.max(1) {
        let started = Instant::now();
        let report = solve(&run);
        let seconds = started.elapsed().as_secs_f64();
        times.push(seconds);
        ratios.push(seconds / shot.seconds_for(seconds));
        last = Some(report);
    }
    let report = last.expect("solved once");
    let measured = report
        .converged_shape()
        .zip(reference)
        .map(|(s, r)| error(&s.observables, r));
    BenchPoint {
        case: case.name.to_string(),
        tolerance,
        seconds: median(&mut times),
        shots: median(&mut ratios),
        rhs_evaluations: report.rhs_evaluations,
        iterations: report.iterations,
        continuation_steps: report.continuation_steps,
        converged: report.converged(),
        error: measured.map(|m| m.0),
        worst: measured.map(|m| m.1.to_string()),
        estimate: report.error_estimate,
        integrator_tolerance: run.solver.integrator_tolerance,
    }
}

/// The unit the speed targets are counted in: one plain pole-to-equator shot (Dop853, the 8
/// states, no variational equations) of the converged free prolate at `nu = 0.90`, at
/// tolerance `1e-10`, from its pole series start.
pub struct UnitShot {
    params: Parameters,
    start: (f64, crate::model::State),
    end: f64,
    settings: IntegratorSettings,
}

impl UnitShot {
    /// The shot, from a solve of the default run.
    pub fn new() -> Self {
        let run = config::default_run();
        let report = solve(&run);
        let o = &report
            .converged_shape()
            .expect("the default converges")
            .observables;
        let params = Parameters {
            eta: o.eta,
            sigma: o.tension,
            pressure: o.pressure,
            c0: 0.0,
        };
        let (s0, y0, _) = pole_start_value(o.pole_slope, &params, &run.solver.offset());
        UnitShot {
            params,
            start: (s0, y0),
            end: o.length / 2.0,
            settings: IntegratorSettings::with_tolerance(1e-10),
        }
    }

    /// Runs the shot once; whether it reached the equator.
    pub fn run(&self) -> bool {
        let (s0, y0) = self.start;
        shoot(&self.params, y0, s0, self.end, &self.settings).is_ok()
    }

    /// The mean wall time of the shot, run now for at least `at_least` seconds (once at
    /// least).
    pub fn seconds_for(&self, at_least: f64) -> f64 {
        let started = Instant::now();
        let mut count = 0u32;
        while count == 0 || started.elapsed().as_secs_f64() < at_least {
            std::hint::black_box(self.run());
            count += 1;
        }
        started.elapsed().as_secs_f64() / f64::from(count)
    }
}

impl Default for UnitShot {
    fn default() -> Self {
        Self::new()
    }
}

/// The second of the speed targets' solves: the free prolate at `nu = 0.89` from `previous`,
/// the converged default (`nu = 0.90`), with its unknowns and last Jacobian
/// ([`SolveReport::as_previous`]): the previous point of the family, 0.01 away in `nu`.
pub fn next_on_family(previous: &SolveReport) -> crate::run::Run {
    use crate::scene::{Parameter, Quantity};
    let mut next = config::default_run();
    next.scene = next
        .scene
        .with(Parameter::Fixed(Quantity::ReducedVolume), 0.89)
        .expect("a valid reduced volume");
    next.guess = crate::run::Guess::from_previous(std::sync::Arc::new(
        previous.as_previous(0.0).expect("the default converges"),
    ));
    next
}

/// The median wall time of one [`UnitShot`] over `repeats` shots.
pub fn one_shot_seconds(repeats: usize) -> f64 {
    let shot = UnitShot::new();
    let mut times: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let started = Instant::now();
            std::hint::black_box(shot.run());
            started.elapsed().as_secs_f64()
        })
        .collect();
    median(&mut times)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_built_in_case_parses_and_the_quick_ones_are_the_prolate_and_the_spindle() {
        assert_eq!(cases(false).len(), 7);
        let quick: Vec<&str> = cases(true).iter().map(|c| c.name).collect();
        assert_eq!(quick, ["prolate-0.90", "table1-c"]);
        assert_eq!(
            cases(false)[6].run.scene.symmetry,
            crate::scene::Symmetry::None
        );
    }

    #[test]
    fn the_error_is_relative_except_near_zero() {
        let report = solve(&config::default_run());
        let o = report.converged_shape().unwrap().observables.clone();
        assert_eq!(error(&o, &o).0, 0.0);
        let mut moved = o.clone();
        moved.pressure *= 1.0 + 1e-6;
        moved.force = 3e-7;
        let (e, q) = error(&moved, &o);
        assert!((e - 1e-6).abs() < 1e-12 && q == "pressure", "{e} {q}");
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
