//! Cross-validation: one scene by shooting ([`crate::solve`]) and by Chebyshev collocation
//! ([`crate::spectral`]), every quantity side by side, and the spectral error against the
//! degree `N` relative to the shooting result (`spindle crossval`).
//!
//! # How "they disagree" is decided
//! Errors are relative with the unit as floor: `|spectral - shooting| / max(|shooting|, 1)`
//! (relative for the `O(1)` and larger quantities, absolute for a force near zero). The
//! verdict uses the quantities both solvers solve for: reduced volume, length, height,
//! pressure, tension, force, energy and area (the pole slope and the pole fits of `eta` are
//! shown, not judged: near a pole with `eta != 0` they are fits to a diverging curvature).
//!
//! The accuracy the spectral side can reach at its degree `N` is read off its own
//! convergence, never off the shooting result or a table: the same scene is solved at
//! `N = 15, 25, ..., 125` (the sweep, each from the same start), and for every quantity the
//! converged degrees `M >= N` (at least the sweep's three largest, never below 35) are fitted
//! by least squares with `q(M) = q_inf + C M^-p` (linear in `q_inf`, `C` for each order `p`
//! of the grid 0.25, 0.30, ..., 12; the best `p` kept, [`extrapolate`]). Then
//!
//! ```text
//!   achievable(q) = 2 (|q(N) - q_inf| + scatter) / max(|q_inf|, 1) + 10 tolerance,
//! ```
//!
//! with `scatter` the largest distance of a fitted point from the fit (the round-off of a
//! spectrally converged sequence, or the wiggle of an algebraic one) and `tolerance` the
//! shooting solver's (`solver.tolerance`; spindle's shooting result is good to about it).
//! Spectral convergence (`eta = 0`) gives a flat sequence and an achievable accuracy at the
//! round-off of the collocation (free prolate, `N = 75`: `1e-9` to `5e-8`); the algebraic
//! convergence of `eta != 0` gives the distance to the extrapolated limit, whatever its
//! order (Table 1 rows c, e, i: orders near 1 to 3). The factor 2 is the margin for a fit
//! that misjudges the order. The two agree when `|spectral(N) - shooting| / max(|shooting|, 1)
//! <= achievable(q)` for every judged quantity; otherwise `spindle crossval` exits 1. An
//! unconverged shooting or spectral solve at `N` is exit 1
//! too (nothing to compare).

use crate::observables::{Observables, Shape, relative_error};
use crate::run::{Family, Run};
use crate::solve::SolveReport;
use crate::spectral::{self, SpectralError, SpectralReport, SpectralSettings, Start, StartShape};
use serde::Serialize;
use std::time::Instant;

/// The degrees of the sweep: 15, 25, ..., 125.
pub const SWEEP: [usize; 12] = [15, 25, 35, 45, 55, 65, 75, 85, 95, 105, 115, 125];

/// The factor on the spectral side's distance to its extrapolated limit (module
/// documentation).
pub const SAFETY: f64 = 2.0;

/// The multiple of the shooting tolerance added to the achievable accuracy.
pub const SHOOTING_MARGIN: f64 = 10.0;

/// A spectral solve with what its outputs need.
#[derive(Clone, Debug)]
pub struct SpectralSolve {
    /// The solver's report.
    pub report: SpectralReport,
    /// Its shape in the shooting solver's terms ([`spectral::shape::to_shape`]).
    pub shape: Shape,
    /// The settings it ran with.
    pub settings: SpectralSettings,
    /// Wall-clock time of the solve.
    pub wall_seconds: f64,
}

impl SpectralSolve {
    /// Whether Newton converged.
    pub fn converged(&self) -> bool {
        self.report.converged()
    }
}

/// Where the spectral Newton starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StartKind {
    /// The shooting solver's converged shape (the cross-validation default).
    Shooting,
    /// A prolate spheroid of the scene's reduced volume (or length).
    Prolate,
    /// An oblate one.
    Oblate,
}

impl StartKind {
    /// The spheroid of a run's family.
    pub fn of_family(family: Family) -> Self {
        match family {
            Family::Prolate => StartKind::Prolate,
            Family::Oblate => StartKind::Oblate,
        }
    }

    /// The start; `shooting` is needed for [`StartKind::Shooting`].
    pub fn start(self, shooting: Option<&Shape>) -> Result<Start, SpectralError> {
        match self {
            StartKind::Shooting => {
                let shape = shooting.ok_or_else(|| {
                    SpectralError::Unsupported("no converged shooting shape to start from".into())
                })?;
                Start::from_shape(shape)
            }
            StartKind::Prolate => Ok(Start::prolate()),
            StartKind::Oblate => Ok(Start {
                shape: StartShape::Spheroid { prolate: false },
                ..Start::prolate()
            }),
        }
    }
}

/// Solves `run`'s scene spectrally with `settings` from `start`.
pub fn solve_spectral(
    run: &Run,
    settings: &SpectralSettings,
    start: &Start,
) -> Result<SpectralSolve, SpectralError> {
    let started = Instant::now();
    let report = spectral::solve(&run.scene, settings, start)?;
    let shape = spectral::shape::to_shape(&report, &run.scene, run.solver.tolerance);
    Ok(SpectralSolve {
        report,
        shape,
        settings: *settings,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

/// The quantities compared, in order, and whether the verdict judges them.
pub const QUANTITIES: [(&str, bool); 9] = [
    ("reduced_volume", true),
    ("length", true),
    ("height", true),
    ("pressure", true),
    ("tension", true),
    ("force", true),
    ("energy", true),
    ("area", true),
    ("pole_slope", false),
];

/// The value of quantity `name` of `o` (NaN for a name it does not have).
fn value(o: &Observables, name: &str) -> f64 {
    o.named(name).unwrap_or(f64::NAN)
}

/// One quantity both ways.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Its key (as in `solve --json`).
    pub quantity: String,
    /// Shooting.
    pub shooting: f64,
    /// Spectral at the run's degree.
    pub spectral: f64,
    /// `spectral - shooting`.
    pub difference: f64,
    /// [`relative_error`] of the spectral value.
    pub error: f64,
    /// The accuracy the spectral side can reach (module documentation); `None` if the
    /// quantity is not judged or the sweep has nothing to say.
    pub achievable: Option<f64>,
    /// Judged by the verdict.
    pub judged: bool,
    /// `error <= achievable` (true when not judged).
    pub agrees: bool,
}

/// One degree of the sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepPoint {
    /// `N`.
    pub nodes: usize,
    /// Converged.
    pub converged: bool,
    /// Newton steps.
    pub iterations: usize,
    /// [`relative_error`] against shooting of every quantity of [`QUANTITIES`], in order (`None`
    /// when not converged).
    pub errors: Vec<Option<f64>>,
    /// The largest error of the judged quantities.
    pub max_error: Option<f64>,
    /// `eta` recovered from the equator's first integral minus the shooting `eta`.
    pub eta_error: Option<f64>,
    /// The pole fit of `eta` (north) minus the shooting `eta`.
    pub eta_pole_fit_error: Option<f64>,
    /// Its observables (`None` when not converged).
    #[serde(skip)]
    pub observables: Option<Observables>,
}

/// The outcome of a cross-validation.
#[derive(Clone, Debug)]
pub struct Crossval {
    /// The shooting solve.
    pub shooting: SolveReport,
    /// The spectral solve at the configured degree (`None` if shooting did not converge
    /// and the start needed it).
    pub spectral: Option<SpectralSolve>,
    /// Where the spectral side started.
    pub start: StartKind,
    /// Every quantity side by side (empty unless both converged).
    pub rows: Vec<Row>,
    /// The sweep over [`SWEEP`].
    pub sweep: Vec<SweepPoint>,
    /// The shooting tolerance.
    pub tolerance: f64,
    /// Both converged and every judged quantity agrees.
    pub agree: bool,
    /// Why not, in words (empty when they agree).
    pub reason: String,
}

/// Cross-validates `run`'s scene: shooting, then the spectral solve at `settings.nodes`
/// and the sweep, each started as `start` says.
pub fn crossval(
    run: &Run,
    settings: &SpectralSettings,
    start: StartKind,
) -> Result<Crossval, SpectralError> {
    settings.validate()?;
    let shooting = crate::solve::solve(run);
    let shape = shooting.converged_shape();
    let tolerance = run.solver.tolerance;
    let mut out = Crossval {
        shooting: shooting.clone(),
        spectral: None,
        start,
        rows: Vec::new(),
        sweep: Vec::new(),
        tolerance,
        agree: false,
        reason: String::new(),
    };
    if start == StartKind::Shooting && shape.is_none() {
        out.reason = "the shooting solve did not converge".into();
        return Ok(out);
    }
    let begin = start.start(shape)?;
    let main = solve_spectral(run, settings, &begin)?;
    for &n in &SWEEP {
        let s = SpectralSettings {
            nodes: n,
            ..*settings
        };
        let point = if n == settings.nodes {
            main.clone()
        } else {
            solve_spectral(run, &s, &begin)?
        };
        out.sweep
            .push(sweep_point(&point, shape.map(|s| &s.observables)));
    }
    out.spectral = Some(main);
    let Some(shape) = shape else {
        out.reason = "the shooting solve did not converge".into();
        return Ok(out);
    };
    let main = out.spectral.as_ref().expect("just set");
    if !main.converged() {
        out.reason = format!(
            "the spectral solve at N = {} did not converge ({:?})",
            settings.nodes, main.report.status
        );
        return Ok(out);
    }
    let reference = &shape.observables;
    let mine = &main.shape.observables;
    let converged: Vec<&SweepPoint> = out.sweep.iter().filter(|p| p.converged).collect();
    for (name, judged) in QUANTITIES.iter() {
        let (a, b) = (value(mine, name), value(reference, name));
        let err = relative_error(a, b);
        let achievable = judged
            .then(|| achievable(mine, name, settings.nodes, &converged, tolerance))
            .flatten();
        let agrees = !judged || achievable.is_some_and(|limit| err <= limit);
        out.rows.push(Row {
            quantity: name.to_string(),
            shooting: b,
            spectral: a,
            difference: a - b,
            error: err,
            achievable,
            judged: *judged,
            agrees,
        });
    }
    let failing: Vec<String> = out
        .rows
        .iter()
        .filter(|r| !r.agrees)
        .map(|r| {
            format!(
                "{} differs by {:.2e}, beyond the achievable {:.2e}",
                r.quantity,
                r.error,
                r.achievable.unwrap_or(f64::NAN)
            )
        })
        .collect();
    out.agree = failing.is_empty();
    out.reason = failing.join("; ");
    Ok(out)
}

/// The achievable accuracy of quantity `name` at degree `n` (module documentation), from
/// the converged points of the sweep; `mine` is the solve at `n`.
fn achievable(
    mine: &Observables,
    name: &str,
    n: usize,
    converged: &[&SweepPoint],
    tolerance: f64,
) -> Option<f64> {
    let from = n.clamp(MIN_FIT_NODES, SWEEP[SWEEP.len() - 3]);
    let points: Vec<(f64, f64)> = converged
        .iter()
        .filter(|p| p.nodes >= from)
        .filter_map(|p| Some((p.nodes as f64, value(p.observables.as_ref()?, name))))
        .collect();
    let fit = extrapolate(&points)?;
    let q = value(mine, name);
    let scale = fit.limit.abs().max(1.0);
    Some(SAFETY * ((q - fit.limit).abs() + fit.scatter) / scale + SHOOTING_MARGIN * tolerance)
}

/// The smallest degree the extrapolation uses (below it the sequences are pre-asymptotic);
/// it uses the degrees from `N` up (at least the sweep's three largest).
pub const MIN_FIT_NODES: usize = 35;

/// The fit `q(N) = limit + C N^-order` of a spectral sequence.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Extrapolation {
    /// The extrapolated limit `q(infinity)`.
    pub limit: f64,
    /// The order `p` (from the grid 0.25, 0.30, ..., 12).
    pub order: f64,
    /// The largest distance of a point from the fit.
    pub scatter: f64,
}

/// Least squares of `q(N) = limit + C N^-p` over `points` `(N, q)`, linear in `limit` and
/// `C` for each `p` of the grid 0.25, 0.30, ..., 12, the `p` of the smallest sum of squares
/// kept; `None` for fewer than three points.
pub fn extrapolate(points: &[(f64, f64)]) -> Option<Extrapolation> {
    if points.len() < 3 {
        return None;
    }
    let top = points.iter().map(|p| p.0).fold(0.0, f64::max);
    let mut best: Option<(f64, Extrapolation)> = None;
    for k in 0..=235 {
        let p = 0.25 + 0.05 * k as f64;
        // Basis 1 and (N / N_top)^-p, for conditioning.
        let (mut s00, mut s01, mut s11, mut b0, mut b1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(m, q) in points {
            let g = (m / top).powf(-p);
            s00 += 1.0;
            s01 += g;
            s11 += g * g;
            b0 += q;
            b1 += g * q;
        }
        let det = s00 * s11 - s01 * s01;
        if det.abs() <= 1e-300 {
            continue;
        }
        let limit = (s11 * b0 - s01 * b1) / det;
        let c = (s00 * b1 - s01 * b0) / det;
        let residuals = points
            .iter()
            .map(|&(m, q)| q - limit - c * (m / top).powf(-p));
        let sse: f64 = residuals.clone().map(|r| r * r).sum();
        let scatter = residuals.map(f64::abs).fold(0.0, f64::max);
        if best.as_ref().is_none_or(|(e, _)| sse < *e) {
            best = Some((
                sse,
                Extrapolation {
                    limit,
                    order: p,
                    scatter,
                },
            ));
        }
    }
    best.map(|(_, e)| e)
}

fn sweep_point(solve: &SpectralSolve, reference: Option<&Observables>) -> SweepPoint {
    let converged = solve.converged();
    let o = &solve.shape.observables;
    let errors: Vec<Option<f64>> = QUANTITIES
        .iter()
        .map(|(name, _)| {
            reference
                .filter(|_| converged)
                .map(|r| relative_error(value(o, name), value(r, name)))
        })
        .collect();
    let max_error = errors
        .iter()
        .zip(QUANTITIES)
        .filter(|(_, (_, judged))| *judged)
        .filter_map(|(e, _)| *e)
        .reduce(f64::max);
    let r = reference.filter(|_| converged);
    SweepPoint {
        nodes: solve.report.nodes,
        converged,
        iterations: solve.report.iterations,
        errors,
        max_error,
        eta_error: r.map(|r| solve.report.shape.observables.eta - r.eta),
        eta_pole_fit_error: r.and_then(|r| {
            solve
                .report
                .shape
                .observables
                .eta_pole_fit
                .map(|e| e - r.eta)
        }),
        observables: converged.then(|| o.clone()),
    }
}
