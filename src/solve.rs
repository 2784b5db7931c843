//! One shape from a run description: build the shooting problem, start Newton from the guess,
//! and return a report. A solve never fails hard: non-convergence is a [`SolveReport`] with
//! `converged = false`, the residual, the stop reason and a hint.

use crate::guess::{start_length_and_tension, starting_point};
use crate::observables::{Shape, all_finite, shape};
use crate::root::{DampedNewton, NewtonSettings, StopReason};
use crate::run::{MAX_SEGMENTS, Run};
use crate::shooting::{Layout, ShootingProblem};
use argmin::core::{Executor, State, TerminationReason, TerminationStatus};
use nalgebra::DVector;
use serde::Serialize;
use std::time::Instant;

/// The outcome of a solve.
#[derive(Clone, Debug, Serialize)]
pub struct SolveReport {
    /// `true` if Newton met the tolerance and the shape could be recorded.
    pub converged: bool,
    /// Why Newton stopped.
    pub stop: StopReason,
    /// Shooting segments per chain.
    pub segments: usize,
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
    let (length, tension) = start_length_and_tension(&run.scene, &run.guess);
    let layout = Layout::new(&run.scene, run.solver.segments_for(length, tension));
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
    let problem_segments = problem.layout.segments;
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
                segments: problem_segments,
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
            problem_segments,
        )
    });
    SolveReport {
        converged,
        stop,
        segments: problem_segments,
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
    segments: usize,
) -> String {
    let cause = failure
        .map(|f| format!(" (last failure: {f})"))
        .unwrap_or_default();
    // More segments help a shape under tension (see `auto_segments`), not the others.
    let (_, tension) = start_length_and_tension(&run.scene, &run.guess);
    let segments = if tension > 0.0 && segments < MAX_SEGMENTS {
        format!(
            ", or raise solver.segments (now {segments}; the start's tension {tension:.4} grows errors like exp({:.1} s))",
            tension.sqrt(),
        )
    } else {
        String::new()
    };
    let what = match stop {
        StopReason::Converged => "the converged shape could not be integrated for output".into(),
        StopReason::StartFailed => format!(
            "{}; give [guess] values closer to a solution (pole_slope, tension, pressure, length), or another profile",
            failure.unwrap_or("no details")
        ),
        StopReason::SingularJacobian => "the Jacobian is singular: the fixed quantities may not determine the shape here (a bifurcation point, or nu = 1, which admits the sphere with any tension)".into(),
        StopReason::LineSearchFailed => format!(
            "Newton stalled at residual {residual:.3e}{cause}; start closer (guess.from = the --out directory of a nearby converged run){segments}",
        ),
        StopReason::MaxIterations => format!(
            "solver.max_iterations = {} reached at residual {residual:.3e}{cause}; raise solver.max_iterations, or start closer (guess.from = the --out directory of a nearby converged run){segments}",
            run.solver.max_iterations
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_start_whose_pole_series_diverges_fails_at_once() {
        // A pole force of 1e6 from the default start: the series is meaningless at every
        // offset, and the solve stops before integrating from it.
        let run = parse("[fixed]\nreduced_volume = 0.9\nforce = 1e6\n", "test").unwrap();
        let report = solve(&run);
        assert_eq!(report.stop, StopReason::StartFailed);
        let hint = report.hint.unwrap();
        assert!(hint.contains("pole series does not converge"), "{hint}");
    }

    use crate::config::parse;

    fn run(text: &str) -> Run {
        parse(text, "test").expect("a valid config")
    }

    const PROLATE: &str = "[fixed]\nreduced_volume = 0.9\nforce = 0.0\n";

    #[test]
    fn a_converged_solve_reports_consistently() {
        let run = run(PROLATE);
        let report = solve(&run);
        assert!(report.converged);
        assert_eq!(report.stop, StopReason::Converged);
        assert_eq!(report.hint, None);
        assert!(report.residual <= run.solver.tolerance);
        // One damping per accepted step, one residual at the start and after each step.
        assert_eq!(report.residual_history.len(), report.dampings.len() + 1);
        assert_eq!(report.iterations as usize, report.dampings.len());
        assert_eq!(report.residual_history.last(), Some(&report.residual));
        assert!(report.dampings.iter().all(|d| *d > 0.0 && *d <= 1.0));
        assert!(report.jacobian_evaluations >= 1 && report.rhs_evaluations > 0);
        let shape = report.converged_shape().expect("a converged shape");
        // README: the series is held at a tenth of the tolerance where s0 is chosen freely.
        assert!(shape.observables.pole_truncation <= run.solver.offset().tolerance);
        assert!(all_finite(shape));
        // The unknown vector is the iterate the shape was recorded from.
        assert_eq!(report.unknowns.len(), run_layout(&run).dimension());
    }

    fn run_layout(run: &Run) -> Layout {
        let (length, tension) = start_length_and_tension(&run.scene, &run.guess);
        Layout::new(&run.scene, run.solver.segments_for(length, tension))
    }

    #[test]
    fn the_iteration_limit_gives_a_report_not_a_shape() {
        // The default start needs several Newton steps; one is not enough.
        let run = run(&format!("{PROLATE}[solver]\nmax_iterations = 1\n"));
        assert_eq!(run.solver.max_iterations, 1);
        let report = solve(&run);
        assert!(!report.converged);
        assert_eq!(report.stop, StopReason::MaxIterations);
        assert_eq!(report.iterations, 1);
        assert!(report.converged_shape().is_none());
        assert!(report.residual.is_finite() && report.residual > run.solver.tolerance);
        assert_eq!(report.residual_history.len(), report.dampings.len() + 1);
        assert_eq!(report.residual_history.last(), Some(&report.residual));
        let hint = report.hint.as_deref().expect("a failed solve has a hint");
        assert!(
            hint.starts_with(StopReason::MaxIterations.describe()),
            "{hint}"
        );
        assert!(hint.contains("solver.max_iterations = 1"), "{hint}");
        assert!(hint.contains("raise solver.max_iterations"), "{hint}");
        // The report serialises with its stop reason in snake case.
        let json = serde_json::to_value(&report).unwrap();
        assert_eq!(json["stop"], "max_iterations");
        assert_eq!(json["converged"], false);
    }

    #[test]
    fn an_inaccurate_pole_series_is_not_converged() {
        // A fixed s0 = 0.04 with a three-term series: its truncation error (~ s0^4 up to
        // coefficients) is far above the tolerance 1e-10, whatever Newton does.
        let run = run(&format!(
            "{PROLATE}[solver]\ntolerance = 1e-10\nseries_order = 3\npole_offset = 0.04\n"
        ));
        let report = solve(&run);
        assert!(!report.converged);
        assert_eq!(report.stop, StopReason::PoleSeriesInaccurate);
        assert!(report.converged_shape().is_none());
        let shape = report
            .shape
            .as_ref()
            .expect("the last iterate was recorded");
        assert_eq!(shape.observables.pole_offset, 0.04);
        assert!(shape.observables.pole_truncation > run.solver.tolerance);
        let hint = report.hint.as_deref().unwrap();
        assert!(hint.contains("s0 = 4.000e-2"), "{hint}");
        assert!(hint.contains("solver.pole_offset"), "{hint}");
    }

    #[test]
    fn an_unusable_start_fails_softly() {
        // solve_from with a start that is no shape: StartFailed, no residual, no shape.
        let run = run(PROLATE);
        let layout = run_layout(&run);
        let problem =
            ShootingProblem::new(layout.clone(), run.solver.offset(), run.solver.integrator());
        let x0 = DVector::from_element(layout.dimension(), f64::NAN);
        let report = solve_from(&run, problem, x0, Instant::now());
        assert!(!report.converged);
        assert_eq!(report.stop, StopReason::StartFailed);
        assert_eq!(report.iterations, 0);
        assert!(
            !report.residual.is_finite(),
            "no residual at an unusable start"
        );
        assert!(report.residual_history.is_empty() && report.dampings.is_empty());
        assert!(report.shape.is_none() && report.converged_shape().is_none());
        let hint = report.hint.as_deref().unwrap();
        assert!(
            hint.starts_with(StopReason::StartFailed.describe()),
            "{hint}"
        );
        assert!(hint.contains("[guess]"), "{hint}");
    }
}
