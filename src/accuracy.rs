//! An a posteriori estimate of a converged solve's error: how far its unknowns are from the
//! exact shape's, measured, not bounded.
//!
//! A converged solve `x` is the root of the shooting residual as it is *computed*: integrated
//! by Dop853 at the run's integrator tolerance, started from the pole series at the offset the
//! tolerance chose, and driven by Newton to a residual of at most the tolerance. Each of the
//! three leaves an error in `x`, and none of the tolerances says how large: Dop853 controls
//! a local estimate of a lower order than the solution it propagates, so its global error is
//! anywhere from `1e-3` to `10` times its tolerance depending on the shape's conditioning
//! (`validation/bench/`), and Newton's last step lands well below its stopping test.
//!
//! The estimate evaluates the residual once more at `x` with the integrator and the pole
//! series [`REFINEMENT`] times tighter, `F_fine(x)`, and takes the Newton correction
//! `dx = J^{-1} F_fine(x)` with the solve's last Jacobian `J`: `x - dx` is the root of the
//! refined residual to first order, so `|dx|` is the error of `x` relative to a solution
//! `REFINEMENT` times more accurate, which is the error of `x` itself to about `1 /
//! REFINEMENT` (the error is proportional to the integrator tolerance: measured in
//! `spindle bench`, the estimate is within a factor of 3 of the error against an independent
//! reference on most points). The row scales do not matter (`(D J)^{-1} D F = J^{-1} F`), and a Jacobian a
//! step away from `x` changes `dx` only in its second order. The reported figure is the
//! largest relative change over the scalar unknowns, `max_i |dx_i| / max(|x_i|, 1)`: the measure
//! `spindle bench` reports errors in.
//!
//! It costs one residual evaluation at the refined accuracy and one LU solve. That residual
//! comes from a recorded shot ([`ShootingProblem::record`], the same shots step for step), and
//! when the unknowns stay where the estimate was made (it is within [`HELD_SHARE`] of the
//! tolerance, or [`hold`] can refine no further) that recording is the solve's shape: the output
//! is integrated [`REFINEMENT`] times more accurately than the solve, at no integration
//! beyond the estimate's (a recording at the solve's own accuracy cost 170k instructions, 2.7
//! plain shots, on the default shape).
//!
//! # The tolerance holds
//! [`hold`] holds the estimate to the tolerance: a converged solve whose estimate exceeds
//! [`HELD_SHARE`] of the tolerance (a margin for the estimate's own error) is refined. Below
//! [`LINEAR`] the estimate's correction is that refinement: `x - dx` is the refined problem's
//! Newton step from `x`, so it is taken, at no further
//! evaluation, and its estimate is a tenth of `x`'s (plus its square); if that still exceeds
//! the share, the corrected point is estimated again on the refined problem. Above it, the solve is
//! repeated on the refined problem from where it stands (Newton with its last Jacobian) and
//! estimated again, up to [`MAX_REFINEMENTS`] times or until the refinement reaches
//! round-off. The free prolate at the default `1e-10` is an estimated `2.8e-10` from the
//! exact shape after Newton's last step (residual `7.9e-11`); Table 1 row j at `1e-7`, reached by a
//! continuation walked at `1e-6`, lands on a point that meets the residual test at `1e-7` but
//! is `4.4e-7` away. Both are corrected.

use crate::root::{
    self, Counts, Factors, NewtonOutcome, NewtonSettings, Start, StartJacobian, StopReason,
};
use crate::shooting::{Recorded, ShootingProblem};
use nalgebra::DVector;

/// How much tighter the refined evaluation is than the solve's own.
pub const REFINEMENT: f64 = 10.0;

/// The finest integrator tolerance the refined evaluation uses (Dop853 above round-off).
pub const FINEST_INTEGRATOR: f64 = crate::run::MIN_INTEGRATOR_TOLERANCE;

/// The finest pole-series truncation target the refined evaluation uses.
pub const FINEST_SERIES: f64 = 1e-15;

/// The share of the tolerance an estimate may reach before [`hold`] refines the solve:
/// `1 - 1 / REFINEMENT`, a margin for the estimate's own error. The estimate is the distance
/// from `x` to the refined problem's root; if that root's error is `1 / REFINEMENT` of `x`'s
/// (the error proportional to the integrator's tolerance), the error of `x` is at most the
/// estimate over `1 - 1 / REFINEMENT`, and an estimate within this share keeps it within the
/// tolerance. That is the model, not a bound: measured against `spindle bench`'s reference the
/// error reaches up to 2.6 times the estimate, on points far below their tolerance (Table 1
/// row a at `1e-4`: `1.0e-8` against `3.9e-9`), and up to 1.25 times on points within ten times
/// of it; no point of the bench exceeds its tolerance. (Held at the tolerance itself, once
/// the last step was stretched, `crate::integrate::LAST_STEP_STRETCH`, Table 1 row j at `1e-6`
/// was kept at an estimate of `9.96e-7` and measured `1.03e-6`.)
pub const HELD_SHARE: f64 = 1.0 - 1.0 / REFINEMENT;

/// Whether an error estimate is held to `tolerance`: within [`HELD_SHARE`] of it.
pub fn held_to(estimate: f64, tolerance: f64) -> bool {
    estimate <= HELD_SHARE * tolerance
}

/// How many times [`hold`] refines a solve whose estimate exceeds [`HELD_SHARE`] of the
/// tolerance.
pub const MAX_REFINEMENTS: usize = 2;

/// The largest estimated error [`hold`] corrects with the estimate's own Newton step; a
/// larger one is solved again on the refined problem.
pub const LINEAR: f64 = 1e-3;

/// A converged solve held to its tolerance.
#[derive(Clone, Debug)]
pub struct Held {
    /// The problem of the last solve (refined if the first one's estimate was too large).
    pub problem: ShootingProblem,
    /// Its outcome.
    pub outcome: NewtonOutcome,
    /// The error estimate of the last solve (`None` if it did not converge, or could not be
    /// estimated).
    pub estimate: Option<f64>,
    /// The evaluations the estimates and refinements took.
    pub counts: Counts,
    /// How many refinements were made.
    pub refinements: usize,
    /// The LU factors of the last outcome's Jacobian, if an estimate made them (for its
    /// condition estimate, [`crate::root::condition_estimate_factored`]).
    pub factors: Option<Factors>,
    /// The shape at the last outcome's unknowns, when the last estimate was made there: it
    /// recorded the shape with the refined integration its residual came from, which is then
    /// the solve's output at no further integration. `None` after a correction (the unknowns
    /// moved) or without an estimate.
    pub recorded: Option<Recorded>,
}

/// Estimates the error of a solve and, while it exceeds [`HELD_SHARE`] of `tolerance`, refines
/// it (module docs). `newton` and `max_iterations` are the solve's own. A refinement that does
/// not converge is dropped: the solve before it is returned, with its estimate above the
/// share.
pub fn hold(
    tolerance: f64,
    problem: &ShootingProblem,
    outcome: NewtonOutcome,
    newton: NewtonSettings,
    max_iterations: u64,
) -> Held {
    hold_recorded(tolerance, problem, outcome, (newton, max_iterations), None)
}

/// [`hold`] with the refined problem's recording of an iterate made already (Newton's final
/// evaluation, `solve`'s shooting system): the first estimate takes it when it is of the
/// outcome's unknowns, at no integration (its work was Newton's).
pub fn hold_recorded(
    tolerance: f64,
    problem: &ShootingProblem,
    outcome: NewtonOutcome,
    (newton, max_iterations): (NewtonSettings, u64),
    mut recorded: Option<(DVector<f64>, Recorded)>,
) -> Held {
    let mut held = Held {
        problem: problem.clone(),
        outcome,
        estimate: None,
        counts: Counts::default(),
        refinements: 0,
        factors: None,
        recorded: None,
    };
    while held.outcome.stop == StopReason::Converged {
        let Some(jacobian) = held.outcome.jacobian.as_ref() else {
            break;
        };
        // Factored once for the estimate, a correction and the condition estimate; every
        // path that replaces the outcome comes back here.
        let factors = held.factors.insert(jacobian.clone().lu());
        let made = recorded
            .take()
            .filter(|(x, _)| *x == held.outcome.x)
            .map(|(_, r)| r);
        let reused = made.is_some();
        let Some(e) = estimate_from(&held.problem, &held.outcome.x, factors, made) else {
            held.estimate = None;
            break;
        };
        held.estimate = Some(e.error);
        if !reused {
            held.counts.work += e.work;
            held.counts.residuals += 1;
        }
        let fine = refined(&held.problem);
        if held_to(e.error, tolerance)
            || held.refinements == MAX_REFINEMENTS
            || fine.integrator == held.problem.integrator
        {
            held.recorded = Some(e.recorded);
            break;
        }
        held.refinements += 1;
        if e.error <= LINEAR {
            // The estimate has taken the refined problem's Newton step already: `x - dx`.
            // Its error is the refined problem's own (the error is proportional to the
            // integrator tolerance: a tenth) and the step's second order. The shape is
            // recorded on the solve's own problem: the observables its integration adds carry
            // that integration's error, which `e` exceeds by the condition number.
            // (A sharper figure, from Newton's own residual, would take the estimate's Newton
            // part as gone: with a Broyden Jacobian, 0.3 to 2 % off the exact one, it is not,
            // and that figure fell 300 times below the error; `e / 10` covers it.)
            held.outcome.x -= &e.correction;
            let corrected = e.error / REFINEMENT + e.error * e.error;
            held.estimate = Some(corrected);
            if held_to(corrected, tolerance) || held.refinements == MAX_REFINEMENTS {
                break;
            }
            // Still above the share (an estimate over about nine times the tolerance): the
            // corrected point is estimated again, on the refined problem whose Newton step it
            // took.
            held.problem = fine;
            continue;
        }
        // Far from the refined root: Newton on the refined problem, asked for a residual as
        // many times smaller than it has now as the error must shrink, and a tenth more.
        let settings = NewtonSettings {
            tolerance: newton
                .tolerance
                .min(e.fine_residual * tolerance / (10.0 * e.error)),
            ..newton
        };
        let start = Start {
            x: held.outcome.x.clone(),
            jacobian: Some(StartJacobian::nearby(jacobian.clone())),
        };
        let next = root::solve(&fine, start, settings, max_iterations);
        held.counts += next.counts;
        if next.stop != StopReason::Converged {
            break;
        }
        held.problem = fine;
        held.outcome = next;
    }
    held
}

/// The same problem with its integrator and pole series [`REFINEMENT`] times tighter (never
/// past [`FINEST_INTEGRATOR`] and [`FINEST_SERIES`]).
pub fn refined(problem: &ShootingProblem) -> ShootingProblem {
    let mut fine = problem.clone();
    let tighter = |t: f64, floor: f64| (t / REFINEMENT).max(floor).min(t);
    fine.integrator.rtol = tighter(problem.integrator.rtol, FINEST_INTEGRATOR);
    fine.integrator.atol = tighter(problem.integrator.atol, FINEST_INTEGRATOR);
    if problem.offset.fixed.is_none() {
        fine.offset.tolerance = tighter(problem.offset.tolerance, FINEST_SERIES);
    }
    fine
}

/// An error estimate and what it was made from.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// `max_i |dx_i| / max(|x_i|, 1)` over the scalar unknowns.
    pub error: f64,
    /// `max |F_fine(x)|`: the residual of `x` on the refined problem.
    pub fine_residual: f64,
    /// Right-hand-side evaluations it took.
    pub work: u64,
    /// The correction `dx = J^{-1} F_fine(x)` itself.
    pub correction: DVector<f64>,
    /// The shape at `x`, recorded by the refined integration that gave `F_fine(x)`.
    pub recorded: Recorded,
}

/// The estimated error of the converged unknowns `x` of `problem`: `max_i |dx_i| /
/// max(|x_i|, 1)` over its scalar unknowns (slopes, multipliers, length: what the
/// observables are made of) with `dx = J^{-1} F_fine(x)` (module docs); `None` if the refined
/// residual cannot be evaluated or `jacobian` does not factorise.
///
/// The node components are left out: at a tether's neck `psi_s` at a node moves by more,
/// relatively, than any reported quantity (Table 1 row a: the estimate over every unknown is
/// 20 to 100 times the error of the observables, over the scalars 1 to 5 times).
pub fn error_estimate(
    problem: &ShootingProblem,
    x: &DVector<f64>,
    factors: &Factors,
) -> Option<Estimate> {
    estimate_from(problem, x, factors, None)
}

/// [`error_estimate`] from the refined problem's recording at `x` when it was made already.
fn estimate_from(
    problem: &ShootingProblem,
    x: &DVector<f64>,
    factors: &Factors,
    recorded: Option<Recorded>,
) -> Option<Estimate> {
    let fine = refined(problem);
    let recorded = match recorded {
        Some(recorded) => recorded,
        None => fine.record(x).ok()?,
    };
    let residual = fine.residual_of(&recorded);
    let dx = factors.solve(&residual)?;
    let error = problem
        .layout
        .scalar_columns()
        .map(|(i, _)| dx[i].abs() / x[i].abs().max(1.0))
        .fold(0.0, f64::max);
    let work = recorded.rhs_evaluations();
    error.is_finite().then_some(Estimate {
        error,
        fine_residual: residual.amax(),
        work,
        correction: dx,
        recorded,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::parse;
    use crate::solve::{problem_for, solve};

    #[test]
    fn a_recording_made_already_is_the_estimate_s_own_at_no_work() {
        // Newton's final evaluation hands the estimate the refined recording of its last
        // iterate: the estimate is the one it would make itself, and costs nothing more. A
        // recording of other unknowns is not taken.
        let run = parse("[fixed]\nreduced_volume = 0.9\nforce = 0.0\n", "t").unwrap();
        let prepared = crate::solve::prepare(&run);
        let outcome = crate::solve::newton(&run, &prepared);
        let (problem, x) = (&prepared.problem, outcome.x.clone());
        let settings = (
            crate::solve::newton_settings(&run),
            run.solver.max_iterations,
        );
        let alone = hold(
            run.solver.tolerance,
            problem,
            outcome.clone(),
            settings.0,
            settings.1,
        );
        let recorded = refined(problem).record(&x).unwrap();
        let work = recorded.rhs_evaluations();
        let given = (x.clone(), recorded.clone());
        let with = hold_recorded(
            run.solver.tolerance,
            problem,
            outcome.clone(),
            settings,
            Some(given),
        );
        assert_eq!(with.estimate, alone.estimate);
        assert!(alone.estimate.unwrap() <= run.solver.tolerance);
        assert_eq!(with.counts.work + work, alone.counts.work);
        assert_eq!(with.counts.residuals + 1, alone.counts.residuals);
        let moved = (&x * (1.0 + 1e-9), recorded);
        let other = hold_recorded(
            run.solver.tolerance,
            problem,
            outcome,
            settings,
            Some(moved),
        );
        assert_eq!(other.counts, alone.counts);
        assert_eq!(other.estimate, alone.estimate);
    }

    #[test]
    fn the_refined_problem_is_ten_times_tighter_down_to_round_off() {
        let mut run = parse("[fixed]\nreduced_volume = 0.9\nforce = 0.0\n", "t").unwrap();
        for (tolerance, integrator) in [(1e-6, 1e-8), (1e-10, 1e-12), (1e-12, 1e-14)] {
            run.solver.tolerance = tolerance;
            let problem = problem_for(&run, 8);
            let fine = refined(&problem);
            let rtol = fine.integrator.rtol;
            assert!(
                (rtol / integrator - 1.0).abs() < 1e-12,
                "{tolerance}: {rtol:e}"
            );
            assert!(fine.offset.tolerance < problem.offset.tolerance);
            assert_eq!(fine.layout.dimension(), problem.layout.dimension());
        }
    }

    /// Table 1 row j from its config at `tolerance`: the solve's estimate, and its error against
    /// the same row at `1e-12` as `spindle bench` measures it ([`crate::bench::error`]).
    fn row_j_at(tolerance: f64) -> (f64, f64) {
        let mut run = parse(include_str!("../configs/table1-j.toml"), "j").unwrap();
        run.solver.tolerance = tolerance;
        let report = solve(&run);
        assert!(report.converged(), "{:?}", report.hint);
        run.solver.tolerance = 1e-12;
        let reference = solve(&run);
        let (o, r) = (
            &report.converged_shape().unwrap().observables,
            &reference.converged_shape().unwrap().observables,
        );
        let error = crate::bench::error(o, r).0;
        (report.error_estimate.expect("an estimate"), error)
    }

    #[test]
    fn a_solve_whose_estimate_exceeds_the_tolerance_is_refined_until_it_holds() {
        // Table 1 row j at 1e-7: the point a continuation walked at 1e-6 lands on meets the
        // residual test at 1e-7, but is about 4e-7 from the exact shape (spindle bench).
        let (estimate, error) = row_j_at(1e-7);
        assert!(estimate <= HELD_SHARE * 1e-7, "{estimate:e}");
        assert!(error <= 1e-7, "{error:e}");
    }

    #[test]
    fn an_estimate_just_within_the_tolerance_is_refined_to_the_share() {
        // Row j at 1e-6 lands at an estimate of 9.96e-7, within the tolerance, but measured
        // 1.03e-6 from the exact shape: held to `HELD_SHARE` of the tolerance, it is refined.
        let (estimate, error) = row_j_at(1e-6);
        assert!(estimate <= HELD_SHARE * 1e-6, "{estimate:e}");
        assert!(error <= 1e-6, "{error:e}");
    }

    #[test]
    fn the_estimate_of_a_converged_prolate_is_its_distance_to_a_finer_solve() {
        // Solved at 1e-6 and at 1e-12 (the reference): the estimate of the first must be
        // within a factor of 10 of its measured distance to the second.
        let text = "[fixed]\nreduced_volume = 0.9\nforce = 0.0\n[solver]\ntolerance = 1e-6\nsegments = 8\n";
        let coarse = solve(&parse(text, "t").unwrap());
        let fine = solve(&parse(&text.replace("1e-6", "1e-12"), "t").unwrap());
        let (x, y) = (&coarse.unknowns, &fine.unknowns);
        let distance = x
            .iter()
            .zip(y.iter())
            .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
            .fold(0.0, f64::max);
        let estimate = coarse.error_estimate.expect("an estimate");
        assert!(
            (0.1..10.0).contains(&(estimate / distance)),
            "estimate {estimate:e}, distance {distance:e}"
        );
    }
}
