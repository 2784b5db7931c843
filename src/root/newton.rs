//! A damped Newton method with an LU solve, as an argmin [`Solver`].
//!
//! argmin's `GaussNewton` forms `J^T J` (squaring the condition number) and stops on cost
//! stagnation, which suits least squares, not a square shooting system whose residual must
//! reach a tolerance. This solver takes the Newton step `dx = -J^{-1} F` by partial-pivoting LU
//! and backtracks along it: a step `lambda dx` is accepted when
//! `|F(x + lambda dx)| <= (1 - alpha lambda) |F(x)|` (Armijo on `|F|`, `alpha = 1e-4`), and
//! `lambda` is halved otherwise, also when the trial point cannot be integrated. Far from the
//! root the full step is tried with the residual and Jacobian together (one integration with
//! the variational equations); once `|F|` is below `sqrt(tolerance)` the next iterate is likely
//! the last, so its residual is evaluated alone first and the Jacobian only if still needed.
//!
//! It stops with [`StopReason::Converged`] once `max |F_i| <= tolerance`; every other stop is
//! reported, not raised: the executor always returns the last iterate.

use crate::shooting::Linearization;
use argmin::core::{
    IterState, Jacobian, KV, Operator, Problem, Solver, State, TerminationReason, TerminationStatus,
};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The argmin state the solver runs on: parameters, residuals and Jacobian as nalgebra types.
pub type NewtonState = IterState<DVector<f64>, (), DMatrix<f64>, (), DVector<f64>, f64>;

/// Why a Newton solve stopped.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// `max |F_i| <= tolerance`.
    Converged,
    /// The iteration limit was reached first.
    MaxIterations,
    /// No damping factor down to the minimum gave a sufficient decrease.
    LineSearchFailed,
    /// The Jacobian could not be factorised.
    SingularJacobian,
    /// The starting point could not be evaluated.
    StartFailed,
    /// Newton converged, but the pole series is not accurate to the tolerance at the offset
    /// used (a fixed `pole_offset` too large for the series order); set by the solve.
    PoleSeriesInaccurate,
}

impl StopReason {
    /// A short explanation for users.
    pub fn describe(&self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::MaxIterations => "iteration limit reached",
            StopReason::LineSearchFailed => "no damped Newton step reduced the residual",
            StopReason::SingularJacobian => "the Jacobian is singular",
            StopReason::StartFailed => "the starting guess could not be integrated",
            StopReason::PoleSeriesInaccurate => {
                "the pole series is not accurate to the tolerance at the pole offset"
            }
        }
    }
}

/// Settings of the damped Newton method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSettings {
    /// Stop once `max |F_i|` is at most this.
    pub tolerance: f64,
    /// Smallest damping factor tried before giving up.
    pub min_damping: f64,
    /// Armijo constant.
    pub armijo: f64,
    /// Coarsest evaluation accuracy (see [`Accuracy`]).
    pub coarsest: f64,
    /// Trials from an iterate with residual `r` are evaluated to accuracy `schedule * r^4`.
    pub schedule: f64,
}

impl NewtonSettings {
    /// Defaults for a tolerance.
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            tolerance,
            min_damping: 1.0 / 1024.0,
            armijo: 1e-4,
            coarsest: 1e-6,
            schedule: 1e-2,
        }
    }
}

/// A problem whose residual is computed to an adjustable accuracy (for the shooting system,
/// the integrator's tolerance).
///
/// Far from the root a residual need not be computed to the final accuracy (inexact Newton).
/// From an iterate with residual `r` the next iterate has a residual of order `r^2`, and the
/// step taken from it, of order `r^4`; the error of the next iterate's evaluation limits that
/// second step, so the solver evaluates it to `schedule * r^4` (never coarser than
/// `coarsest`, never finer than [`Accuracy::finest`]), which keeps the convergence quadratic,
/// and it confirms convergence only with an evaluation at the finest.
pub trait Accuracy {
    /// The accuracy the converged answer needs; evaluations never go finer.
    fn finest(&self) -> f64;
    /// Evaluations from now on are computed to `tolerance` (at least [`Self::finest`]).
    fn set_accuracy(&self, tolerance: f64);
}

/// The damped Newton solver.
#[derive(Clone, Debug)]
pub struct DampedNewton {
    settings: NewtonSettings,
    stop: Option<StopReason>,
    /// Damping factors of the accepted steps, in order.
    pub dampings: Vec<f64>,
    /// `max |F_i|` at the start and after each accepted step.
    pub residuals: Vec<f64>,
    /// The message of the last failed evaluation, if any.
    pub last_failure: Option<String>,
    /// Whether the start was (re-)evaluated at the finest accuracy.
    start_is_finest: bool,
}

impl DampedNewton {
    /// A solver with `settings`.
    pub fn new(settings: NewtonSettings) -> Self {
        Self {
            settings,
            stop: None,
            dampings: Vec::new(),
            residuals: Vec::new(),
            last_failure: None,
            start_is_finest: false,
        }
    }

    /// Why the solver stopped itself (`None` if the executor stopped it, e.g. at the
    /// iteration limit).
    pub fn stop_reason(&self) -> Option<&StopReason> {
        self.stop.as_ref()
    }

    fn halt(&mut self, state: NewtonState, reason: StopReason) -> NewtonState {
        let text = reason.describe().to_string();
        self.stop = Some(reason);
        state.terminate_with(TerminationReason::SolverExit(text))
    }
}

/// The outcome of a trial step.
enum Trial {
    /// Sufficient decrease: the residual there, and the Jacobian unless the point already
    /// meets the tolerance.
    Accepted(DVector<f64>, Option<DMatrix<f64>>),
    /// Not evaluable, or not enough decrease.
    Rejected,
}

impl DampedNewton {
    /// Sets the accuracy for evaluations from an iterate whose residual is `residual`;
    /// returns whether that is the finest.
    fn schedule<O: Accuracy>(&self, problem: &mut Problem<O>, residual: f64) -> bool {
        let finest = problem
            .problem("accuracy", |p| Ok(p.finest()))
            .unwrap_or(0.0);
        let wanted = (self.settings.schedule * residual.powi(4))
            .min(self.settings.coarsest)
            .max(finest);
        let _ = problem.problem("accuracy", |p| {
            p.set_accuracy(wanted);
            Ok(())
        });
        wanted <= finest
    }

    fn record_failure(&mut self, e: argmin::core::Error) {
        self.last_failure = Some(e.to_string());
    }

    /// Evaluates a trial point; `together` evaluates residual and Jacobian in one pass (the
    /// optimistic full step far from the root), otherwise the residual comes first. A residual
    /// below the tolerance computed at a coarse accuracy is confirmed at the finest.
    fn try_step<O>(
        &mut self,
        problem: &mut Problem<O>,
        trial: &DVector<f64>,
        bound: f64,
        together: bool,
        finest: bool,
    ) -> Trial
    where
        O: Operator<Param = DVector<f64>, Output = DVector<f64>>
            + Jacobian<Param = DVector<f64>, Jacobian = Linearization>
            + Accuracy,
    {
        let tolerance = self.settings.tolerance;
        let (residual, jacobian) = if together {
            match problem.jacobian(trial) {
                Ok(lin) if lin.residual.norm() <= bound => (lin.residual, Some(lin.jacobian)),
                Ok(_) => return Trial::Rejected,
                Err(e) => {
                    self.record_failure(e);
                    return Trial::Rejected;
                }
            }
        } else {
            match problem.apply(trial) {
                Ok(r) if r.norm() <= bound => (r, None),
                Ok(_) => return Trial::Rejected,
                Err(e) => {
                    self.record_failure(e);
                    return Trial::Rejected;
                }
            }
        };
        if max_norm(&residual) > tolerance {
            return match jacobian {
                Some(j) => Trial::Accepted(residual, Some(j)),
                None => match problem.jacobian(trial) {
                    Ok(lin) => Trial::Accepted(lin.residual, Some(lin.jacobian)),
                    Err(e) => {
                        self.record_failure(e);
                        Trial::Rejected
                    }
                },
            };
        }
        if finest {
            return Trial::Accepted(residual, jacobian);
        }
        // Below the tolerance at a coarse accuracy: confirm at the finest.
        self.schedule(problem, 0.0);
        match problem.apply(trial) {
            Ok(r) if max_norm(&r) <= tolerance => Trial::Accepted(r, None),
            Ok(_) => match problem.jacobian(trial) {
                Ok(lin) => Trial::Accepted(lin.residual, Some(lin.jacobian)),
                Err(e) => {
                    self.record_failure(e);
                    Trial::Rejected
                }
            },
            Err(e) => {
                self.record_failure(e);
                Trial::Rejected
            }
        }
    }
}

fn max_norm(v: &DVector<f64>) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

impl<O> Solver<O, NewtonState> for DampedNewton
where
    O: Operator<Param = DVector<f64>, Output = DVector<f64>>
        + Jacobian<Param = DVector<f64>, Jacobian = Linearization>
        + Accuracy,
{
    fn name(&self) -> &str {
        "damped Newton (LU)"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        state: NewtonState,
    ) -> Result<(NewtonState, Option<KV>), argmin::core::Error> {
        let x = state
            .get_param()
            .cloned()
            .ok_or_else(|| argmin::core::Error::msg("Newton needs a starting point"))?;
        // The start is evaluated at the coarsest accuracy (its residual is unknown); a start
        // that looks close to the root is evaluated again at the finest, so that a good start
        // (a continuation step, a converged shape) is used to the full and may be accepted.
        self.schedule(problem, f64::INFINITY);
        let mut first = problem.jacobian(&x);
        if let Ok(lin) = &first {
            if max_norm(&lin.residual) <= self.settings.tolerance.sqrt() {
                self.schedule(problem, 0.0);
                first = problem.jacobian(&x);
                self.start_is_finest = true;
            }
        }
        match first {
            Ok(lin) => {
                let cost = max_norm(&lin.residual);
                self.residuals.push(cost);
                Ok((
                    state
                        .param(x)
                        .residuals(lin.residual)
                        .jacobian(lin.jacobian)
                        .cost(cost),
                    None,
                ))
            }
            Err(e) => {
                self.last_failure = Some(e.to_string());
                Ok((self.halt(state, StopReason::StartFailed), None))
            }
        }
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        mut state: NewtonState,
    ) -> Result<(NewtonState, Option<KV>), argmin::core::Error> {
        let x = state.take_param().expect("initialised");
        let residual = state.take_residuals().expect("initialised");
        let jacobian_at_x = state.take_jacobian().expect("initialised");
        let norm = residual.norm();
        let lu = jacobian_at_x.clone().lu();
        // Partial pivoting leaves |U_ii| ordered only loosely; a pivot ratio at round-off level
        // means the Jacobian is numerically singular (a bifurcation, or a degenerate scene).
        let pivots = lu.u().diagonal().map(f64::abs);
        let regular = pivots.min() > 1e-13 * pivots.max();
        let step = lu.solve(&(-&residual)).filter(|_| regular);
        let Some(step) = step.filter(|d| d.iter().all(|v| v.is_finite())) else {
            let cost = max_norm(&residual);
            let state = state
                .param(x)
                .residuals(residual)
                .jacobian(jacobian_at_x)
                .cost(cost);
            return Ok((self.halt(state, StopReason::SingularJacobian), None));
        };
        // Close to the root (|F| below sqrt(tolerance)) the next iterate is likely the last:
        // its residual is then evaluated alone, and the Jacobian only if it is still needed.
        let near = max_norm(&residual) <= self.settings.tolerance.sqrt();
        let finest = self.schedule(problem, max_norm(&residual));
        let mut damping = 1.0;
        loop {
            let trial = &x + &step * damping;
            let bound = (1.0 - self.settings.armijo * damping) * norm;
            match self.try_step(problem, &trial, bound, damping == 1.0 && !near, finest) {
                Trial::Accepted(residual, jacobian) => {
                    self.dampings.push(damping);
                    let cost = max_norm(&residual);
                    self.residuals.push(cost);
                    let kv = argmin::kv!("damping" => damping; "residual" => cost;);
                    // A final iterate keeps the previous Jacobian: it is never used again.
                    let jacobian = jacobian.unwrap_or_else(|| jacobian_at_x.clone());
                    return Ok((
                        state
                            .param(trial)
                            .residuals(residual)
                            .jacobian(jacobian)
                            .cost(cost),
                        Some(kv),
                    ));
                }
                Trial::Rejected => {}
            }
            damping *= 0.5;
            if damping < self.settings.min_damping {
                let cost = max_norm(&residual);
                let state = state
                    .param(x)
                    .residuals(residual)
                    .jacobian(jacobian_at_x)
                    .cost(cost);
                return Ok((self.halt(state, StopReason::LineSearchFailed), None));
            }
        }
    }

    fn terminate(&mut self, state: &NewtonState) -> TerminationStatus {
        // `next_iter` confirms small residuals at the finest accuracy; the start counts only
        // if it was evaluated there.
        let confirmed = state.get_iter() > 0 || self.start_is_finest;
        if confirmed && state.get_cost() <= self.settings.tolerance {
            self.stop = Some(StopReason::Converged);
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        TerminationStatus::NotTerminated
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use argmin::core::Executor;

    /// F(x, y) = (x^2 + y^2 - 4, x y - 1): a square system with known roots.
    struct Circle;

    fn f(p: &DVector<f64>) -> DVector<f64> {
        DVector::from_vec(vec![p[0] * p[0] + p[1] * p[1] - 4.0, p[0] * p[1] - 1.0])
    }

    impl Operator for Circle {
        type Param = DVector<f64>;
        type Output = DVector<f64>;
        fn apply(&self, p: &Self::Param) -> Result<Self::Output, argmin::core::Error> {
            Ok(f(p))
        }
    }

    impl Accuracy for Circle {
        fn finest(&self) -> f64 {
            0.0
        }
        fn set_accuracy(&self, _: f64) {}
    }

    impl Jacobian for Circle {
        type Param = DVector<f64>;
        type Jacobian = Linearization;
        fn jacobian(&self, p: &Self::Param) -> Result<Self::Jacobian, argmin::core::Error> {
            let j = DMatrix::from_row_slice(2, 2, &[2.0 * p[0], 2.0 * p[1], p[1], p[0]]);
            Ok(Linearization {
                residual: f(p),
                jacobian: j,
            })
        }
    }

    #[test]
    fn converges_quadratically_to_a_root() {
        let result = Executor::new(
            Circle,
            DampedNewton::new(NewtonSettings::with_tolerance(1e-13)),
        )
        .configure(|s| s.param(DVector::from_vec(vec![2.0, 0.3])).max_iters(50))
        .run()
        .unwrap();
        assert_eq!(result.solver.stop_reason(), Some(&StopReason::Converged));
        let x = result.state.get_best_param().unwrap();
        assert!(max_norm(&f(x)) <= 1e-13);
        // Roots: x = sqrt(2 + sqrt 3), y = 1/x.
        let root = (2.0 + 3f64.sqrt()).sqrt();
        assert!((x[0] - root).abs() < 1e-12 && (x[1] - 1.0 / root).abs() < 1e-12);
        assert!(
            result.state.get_iter() <= 8,
            "{} iterations",
            result.state.get_iter()
        );
    }

    #[test]
    fn singular_jacobian_is_a_stop_reason_not_an_error() {
        // At the origin the Jacobian [[0, 0], [0, 0]] is singular.
        let result = Executor::new(
            Circle,
            DampedNewton::new(NewtonSettings::with_tolerance(1e-13)),
        )
        .configure(|s| s.param(DVector::from_vec(vec![0.0, 0.0])).max_iters(50))
        .run()
        .unwrap();
        assert_eq!(
            result.solver.stop_reason(),
            Some(&StopReason::SingularJacobian)
        );
    }
}
