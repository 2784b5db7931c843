//! One shape from a run description: build the shooting problem, start Newton from the guess,
//! and return a report. A solve never fails hard: non-convergence is a [`SolveReport`] with
//! `converged = false`, the residual, the stop reason and a hint.

use crate::guess::{Guess, starting_point};
use crate::integrate::IntegratorSettings;
use crate::observables::{Shape, all_finite, shape};
use crate::root::{DampedNewton, NewtonSettings, StopReason};
use crate::scene::Scene;
use crate::series::OffsetRule;
use crate::shooting::{Layout, ShootingProblem};
use argmin::core::{Executor, State, TerminationReason, TerminationStatus};
use nalgebra::DVector;
use serde::Serialize;
use std::time::Instant;

/// Numerical settings of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SolverSettings {
    /// Newton stops once every residual is at most this (the integrator and the pole series
    /// are held ten times tighter, so that the residual is not swamped by their errors).
    pub tolerance: f64,
    /// Shooting segments per chain (pole to matching point).
    pub segments: usize,
    /// Newton iteration limit.
    pub max_iterations: u64,
    /// Highest (odd) power of `s` kept in the pole series of `psi`.
    pub series_order: usize,
    /// A fixed pole offset `s0`, overriding the automatic choice from the tolerance.
    pub pole_offset: Option<f64>,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            segments: 8,
            max_iterations: 60,
            series_order: 7,
            pole_offset: None,
        }
    }
}

impl SolverSettings {
    /// Integrator tolerance: a tenth of the Newton tolerance, kept above round-off.
    pub fn integrator(&self) -> IntegratorSettings {
        IntegratorSettings::with_tolerance((0.1 * self.tolerance).max(1e-14))
    }

    /// Pole offset rule: the series' truncation estimate at most a tenth of the tolerance.
    pub fn offset(&self) -> OffsetRule {
        OffsetRule {
            series_order: self.series_order,
            tolerance: (0.1 * self.tolerance).max(1e-15),
            fixed: self.pole_offset,
            s_min: 1e-7,
            s_max: 0.1,
        }
    }
}

/// A complete, checked description of one solve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Run {
    /// What is fixed.
    pub scene: Scene,
    /// Where Newton starts.
    pub guess: Guess,
    /// How hard it tries.
    pub solver: SolverSettings,
}

impl Run {
    /// A run with default guess and settings.
    pub fn new(scene: Scene) -> Self {
        Self {
            scene,
            guess: Guess::default(),
            solver: SolverSettings::default(),
        }
    }
}

/// The outcome of a solve.
#[derive(Clone, Debug, Serialize)]
pub struct SolveReport {
    /// `true` if Newton met the tolerance and the shape could be recorded.
    pub converged: bool,
    /// Why Newton stopped.
    pub stop: StopReason,
    /// Newton iterations.
    pub iterations: u64,
    /// `max |F_i|` at the last iterate.
    pub residual: f64,
    /// Right-hand-side evaluations, all shots included.
    pub rhs_evaluations: u64,
    /// Residual-only evaluations (line-search trials).
    pub residual_evaluations: u64,
    /// Residual-and-Jacobian evaluations.
    pub jacobian_evaluations: u64,
    /// Wall-clock time of the solve.
    pub wall_seconds: f64,
    /// Damping factor of each accepted Newton step.
    pub dampings: Vec<f64>,
    /// `max |F_i|` at the start and after each accepted step.
    pub residual_history: Vec<f64>,
    /// The shape at the last iterate, if it could be integrated.
    #[serde(skip)]
    pub shape: Option<Shape>,
    /// The last iterate.
    #[serde(skip)]
    pub unknowns: DVector<f64>,
    /// A hint for users when not converged.
    pub hint: Option<String>,
}

impl SolveReport {
    /// The shape, if the solve converged.
    pub fn converged_shape(&self) -> Option<&Shape> {
        self.shape.as_ref().filter(|_| self.converged)
    }
}

/// Solves one shape.
pub fn solve(run: &Run) -> SolveReport {
    let started = Instant::now();
    let layout = Layout::new(&run.scene, run.solver.segments);
    let problem =
        ShootingProblem::new(layout.clone(), run.solver.offset(), run.solver.integrator());
    let start = starting_point(&run.scene, &run.guess, &layout, &problem);
    let x0 = layout.encode(&start);
    solve_from(run, problem, x0, started)
}

/// Solves from an explicit unknown vector (a continuation predictor, for instance).
pub fn solve_from(
    run: &Run,
    problem: ShootingProblem,
    x0: DVector<f64>,
    started: Instant,
) -> SolveReport {
    let newton = DampedNewton::new(NewtonSettings::with_tolerance(run.solver.tolerance));
    let outcome = Executor::new(problem, newton)
        .configure(|s| s.param(x0.clone()).max_iters(run.solver.max_iterations))
        .ctrlc(false)
        .run();
    let (problem, solver, state) = match outcome {
        Ok(result) => (
            result
                .problem
                .problem
                .expect("the executor returns its problem"),
            result.solver,
            result.state,
        ),
        Err(e) => {
            // argmin only errs on a missing start point, which `solve` always provides.
            return SolveReport {
                converged: false,
                stop: StopReason::StartFailed,
                iterations: 0,
                residual: f64::INFINITY,
                rhs_evaluations: 0,
                residual_evaluations: 0,
                jacobian_evaluations: 0,
                wall_seconds: started.elapsed().as_secs_f64(),
                dampings: Vec::new(),
                residual_history: Vec::new(),
                shape: None,
                unknowns: x0,
                hint: Some(e.to_string()),
            };
        }
    };
    let mut stop = match (solver.stop_reason(), state.get_termination_status()) {
        (Some(reason), _) => reason.clone(),
        (None, TerminationStatus::Terminated(TerminationReason::MaxItersReached)) => {
            StopReason::MaxIterations
        }
        (None, _) => StopReason::MaxIterations,
    };
    let x = state.get_param().cloned().unwrap_or(x0);
    let residual = state.get_cost();
    let recorded = problem.record(&x);
    let work = problem.work();
    let shape = recorded
        .ok()
        .map(|r| shape(&r, run.scene.symmetry))
        .filter(all_finite);
    // A converged residual means nothing if the series the shots start from is off.
    if let Some(s) = &shape {
        if stop == StopReason::Converged && s.observables.pole_truncation > run.solver.tolerance {
            stop = StopReason::PoleSeriesInaccurate;
        }
    }
    let converged = stop == StopReason::Converged && shape.is_some();
    let truncation = shape
        .as_ref()
        .map(|s| (s.observables.pole_offset, s.observables.pole_truncation));
    let hint = (!converged).then(|| {
        hint(
            &stop,
            residual,
            solver.last_failure.as_deref(),
            truncation,
            run,
        )
    });
    SolveReport {
        converged,
        stop,
        iterations: state.get_iter(),
        residual,
        rhs_evaluations: work.rhs_evaluations,
        residual_evaluations: work.residuals,
        jacobian_evaluations: work.linearizations,
        wall_seconds: started.elapsed().as_secs_f64(),
        dampings: solver.dampings,
        residual_history: solver.residuals,
        shape,
        unknowns: x,
        hint,
    }
}

fn hint(
    stop: &StopReason,
    residual: f64,
    failure: Option<&str>,
    truncation: Option<(f64, f64)>,
    run: &Run,
) -> String {
    let cause = failure
        .map(|f| format!(" (last failure: {f})"))
        .unwrap_or_default();
    let what = match stop {
        StopReason::Converged => "the converged shape could not be integrated for output".into(),
        StopReason::StartFailed => format!(
            "{}; give [guess] values closer to a solution (pole_slope, tension, pressure, length), or another profile",
            failure.unwrap_or("no details")
        ),
        StopReason::SingularJacobian => "the Jacobian is singular: the fixed quantities may not determine the shape here (a bifurcation point, or nu = 1, which admits the sphere with any tension)".into(),
        StopReason::LineSearchFailed | StopReason::MaxIterations => format!(
            "Newton stalled at residual {residual:.3e}{cause}; start closer (guess.from = the --out directory of a nearby converged run), or raise solver.segments (now {})",
            run.solver.segments
        ),
        StopReason::PoleSeriesInaccurate => {
            let (s0, error) = truncation.unwrap_or((f64::NAN, f64::NAN));
            format!(
                "its truncation error at s0 = {s0:.3e} is about {error:.2e}, above the tolerance {:.0e}; lower solver.pole_offset, raise solver.series_order, or remove pole_offset to let spindle choose s0",
                run.solver.tolerance
            )
        }
    };
    format!("{}: {what}", stop.describe())
}
