//! A damped Newton method with an LU solve, as an argmin [`Solver`].
//!
//! argmin's `GaussNewton` forms `J^T J` (squaring the condition number) and stops on cost
//! stagnation, which suits least squares, not a square shooting system whose residual must
//! reach a tolerance. This solver takes the Newton step `dx = -J^{-1} F` by partial-pivoting LU
//! and backtracks along it: a step `lambda dx` is accepted when
//! `|F(x + lambda dx)| <= (1 - alpha lambda) |F(x)|` (Armijo on `|F|`, `alpha = 1e-4`), and
//! `lambda` is halved otherwise, also when the trial point cannot be evaluated. Far from the
//! root the full step is tried with the residual and Jacobian together (one integration with
//! the variational equations); once `|F|` is below `sqrt(tolerance)` the next iterate is likely
//! the last, so its residual is evaluated alone first and the Jacobian only if still needed.
//!
//! **Chord steps.** With [`NewtonSettings::chord_contraction`] above zero, a step that divided
//! the residual by at least `1 / chord_contraction` keeps its Jacobian for the next step
//! (each such step costs one residual instead of a linearization); a chord step that fails the
//! Armijo test, or a Jacobian that no longer factorises, is replaced by a fresh one at the
//! current iterate before any damping. A kept Jacobian keeps its LU factors: a chord step costs
//! its residual and two triangular solves. A Jacobian handed in with the start
//! ([`crate::root::StartJacobian::Nearby`], the last point of a branch) is used the same way,
//! with its factors and the start's residual when they are known (the previous point of a
//! family: `solve::prepare_nearby`).
//! The root found is the same (the residual is always evaluated anew), only the path to it is
//! linear instead of quadratic, at a rate bounded by the contraction.
//!
//! **Broyden steps.** With [`NewtonSettings::broyden`] as well, a kept Jacobian is not frozen:
//! after a step `dx` that changed the residual by `dF` it gets the good Broyden update
//! `J += (dF - J dx) dx^T / (dx^T dx)`, the smallest change (in the Frobenius norm) that maps
//! the step to the change it made, on the row-scaled system the solver sees; its LU factors
//! follow by Sherman and Morrison in the product form of the inverse, so a Broyden step costs
//! one residual and `O(k n^2)` operations after `k` updates. Exact Jacobians come back by the
//! chord rule (MINPACK's `hybrj` takes one after two steps whose actual reduction of `|F|`
//! falls below a tenth of the predicted one, KINSOL's modified Newton after a failed line
//! search): a step that did not contract `max |F|` by `chord_contraction` gets one at its
//! trial point, and a Broyden step that fails Armijo's test (or a Broyden Jacobian that does
//! not factorise) one at the current iterate before any damping. After a full step from an
//! exact Jacobian that contracted by `q`, the next is predicted to contract by `q^2`
//! (quadratic convergence); if that is weaker than `chord_contraction`, its trial is
//! linearized at once instead of evaluating a residual that a linearization would follow.
//! Both rules weigh the cost when [`NewtonSettings::jacobian_cost`] is set (a linearization
//! costs that many residuals): a contraction `q` weaker than `chord_contraction` keeps the
//! Jacobian all the same when `ln(tolerance / |F|) / ln q`, the residuals steps at that rate
//! still need, is at most the cost (for a steady `q <= MAX_KEPT_RATE`). A solve from the
//! previous point of a family with its Jacobian (`nu = 0.89` from `0.90`) on eight segments
//! goes from `1e-2` to `1e-10` at rates of 0.02 to 0.06 with no linearization at all, instead
//! of taking one at `5e-9` (1.80M instructions instead of 2.69M when it was measured; in
//! `solve::tests`,
//! `the_next_point_of_a_family_starts_from_the_previous_solve_at_no_linearization`).
//! On the two segments the default solve converges on, the first step contracts by only
//! `0.09` (to `8.9e-4`), the six or seven steps left at that rate cost more than a
//! linearization, and the solve takes one (the `profile_solve previous` benchmark).
//! Between exact Jacobians the convergence is Broyden's, superlinear in theory and in practice
//! linear at a rate of about `chord_contraction` or better, instead of quadratic; it is as
//! safe: every iterate's residual is evaluated anew, convergence is confirmed at the finest
//! accuracy, and every failure falls back to an exact Jacobian. The Jacobian a solve ends
//! with is the updated one: on the free prolate it is within 0.3 % (Frobenius) of the exact
//! Jacobian at the last iterate (2 % from the previous point of the family, 0.5 % with
//! `C0 = 1`), and the error estimate of [`crate::accuracy`] made with it within 1 % of the one
//! made with the exact Jacobian there, from `1e-6` to `1e-12`.
//!
//! Off in [`NewtonSettings::with_tolerance`] (exact Newton), on in a solve's settings
//! (`solve::newton_settings`: `chord_contraction = 0.05`, `broyden = true`). There it saves
//! linearizations and lands nearer the tolerance, where exact Newton's last quadratic step
//! overshoots it: the default solve (the free prolate at `nu = 0.90`, `1e-10`) takes 3
//! linearizations instead of 4 and 4 residuals instead of 1 (3.87M instructions instead of
//! 4.31M when measured alone), a solve from the previous point of the family 1 linearization
//! instead of 3; in `spindle bench` 21 of the 63 errors are within a factor of 10 below their
//! tolerance instead of 14 (the free prolate at `1e-6`: `1.2e-7` instead of `2.1e-10`), none
//! above it. The continuation corrector keeps plain chord steps: there Broyden's updates are
//! a wash (+0.15 % on the prolate family's walk, -4.7 % on the Table 1 walk).
//!
//! **Inexact Newton.** From an iterate with residual `r` the next iterate has a residual of
//! order `r^2`, and the step taken from it, of order `r^4`; the error of the next iterate's
//! evaluation limits that second step, so trials are evaluated to `schedule * r^4` (never
//! coarser than `coarsest`, never finer than [`crate::root::Equations::finest`]), which keeps
//! the convergence quadratic, and convergence is confirmed only with an evaluation at the
//! finest. From a kept (Broyden or chord) Jacobian the convergence is linear at the rate `q`
//! of the last step, not quadratic: the trial's residual is predicted at `q r` and the step
//! from it at `q^2 r`, so the trial is evaluated to `schedule * q^2 * r` (with the same
//! bounds). On the free prolate at `1e-10`, when it was measured, that put the first two
//! Broyden trials at `4e-8` and `4e-9` instead of the integrator's `1e-11` (1869 right-hand
//! sides a solve instead of 2131; the `r^4` rule assumed a contraction to `7e-4` where the
//! step made `0.08`). A fresh Jacobian taken after a kept one failed goes back to the `r^4`
//! rule. A trial whose own residual is predicted to miss the tolerance by ten times or more
//! while the step from it is predicted to meet it sets only that last step, whose landing
//! point is evaluated again (and, in a solve, estimated): it is evaluated to
//! [`NewtonSettings::last_step_share`] of the tolerance when that is coarser than the rule
//! above (a solve's: the tolerance itself; the default solve's fifth trial at `1e-10`
//! instead of the integrator's `1e-11`, its last step landing at `2.1e-11` instead of
//! `3.4e-12`). A kept Jacobian with no step behind it (one handed in: a family's previous point)
//! is expected to contract by `chord_contraction`, what the chord rule asks of it before it
//! is replaced: the previous-point solve (`nu = 0.89` from `0.90`) evaluates its first trial
//! to `2.5e-7` instead of `1e-10` (111 right-hand sides instead of 208; its residual is
//! `8.9e-4`, from `1e-2`).
//! A start evaluated to a coarse accuracy whose residual is within a hundred times of it
//! (which cannot tell it from a root) is evaluated again at the finest, its Jacobian kept.
//!
//! **The final evaluation.** A full step whose trial is predicted to meet the tolerance (the
//! residual times the predicted contraction: `q^2` after a full step from a fresh Jacobian
//! that contracted by `q`, the residual itself after another from a fresh one, the last step's
//! rate from a kept one) has its trial evaluated by [`crate::root::Equations::final_residual`]
//! instead of at the finest: as accurate or more, and for a solve the refined evaluation its
//! error estimate makes next anyway (`solve`'s shooting system records it there), so a solve
//! that converges there saves its last residual. The predicted contraction is never taken
//! below [`NewtonSettings::contraction_floor`] (a solve's: what its coarse Jacobians allow). A
//! final evaluation that misses the tolerance is followed by the trial's residual at the
//! finest, and Newton goes on from that one, so that its iterates stay on their own problem
//! (a solve's refined residual would pull the next step to the refined root, and the error
//! estimate, made on the refined problem, would then miss the refined problem's own error).
//! On the default solve the last trial is one (`1.8e-9` to `2.1e-11`).
//!
//! **Stagnation.** Armijo's test only asks each step for a decrease of `alpha lambda` in `|F|`,
//! so a scene with no solution near the iterates (a pole force that a reduced volume this
//! close to 1 cannot hold, say) can creep for thousands of accepted steps at a residual far
//! above the tolerance. The linear model promises a step damped by `lambda` a decrease of
//! `|F|` (the 2-norm Armijo measures) by the factor `1 - lambda`; a working iteration gets
//! that, and quadratic convergence far more. After every accepted step the solver compares the
//! smallest `|F|_2` of the last [`NewtonSettings::stagnation_window`] (12) iterates with the
//! smallest before them, and stops with [`StopReason::Stagnated`] if the window did not reach
//! the factor `max(prod (1 - lambda_i / 4), stagnation_factor)` over its steps: a quarter of
//! the promised decrease (in logarithm), and at most a halving when the steps were full. A
//! long damped phase that makes its progress before the fast phase goes on: a window of 8 and
//! half the promise stopped 7 of 238 random scenes that converge within 60 iterations (slow
//! phases of 20 to 30 steps at `lambda = 1/16`); 12 and a quarter stopped 1 of 472 (one that
//! needed 59), while every other scene it stops would have failed anyway, later.
//!
//! It stops with [`StopReason::Converged`] once `max |F_i| <= tolerance`; every other stop is
//! reported, not raised: the executor always returns the last iterate.

use super::{Counts, Equations, Linearization, StartJacobian};
use argmin::core::{IterState, KV, Problem, Solver, State, TerminationReason, TerminationStatus};
use nalgebra::{DMatrix, DVector, Dyn, LU};
use serde::Serialize;

/// The weakest contraction per step at which [`NewtonSettings::jacobian_cost`] predicts the
/// steps left with a kept Jacobian: slower than that, the rate is no guide.
pub const MAX_KEPT_RATE: f64 = 0.3;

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
    /// The residual stopped decreasing: the best of the last
    /// [`NewtonSettings::stagnation_window`] iterates is not below
    /// [`NewtonSettings::stagnation_factor`] times the best before them.
    Stagnated,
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
            StopReason::Stagnated => "the residual stagnated",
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
    /// Coarsest evaluation accuracy.
    pub coarsest: f64,
    /// Trials from an iterate with residual `r` are evaluated to accuracy `schedule * r^4`.
    pub schedule: f64,
    /// Keep the Jacobian after a step that reduced `|F|` to at most this fraction (chord
    /// steps); 0 takes a fresh Jacobian after every step.
    pub chord_contraction: f64,
    /// Correct a kept Jacobian after each step by the good Broyden rank-one update, so that
    /// it maps the step to the residual's change (Broyden steps instead of chord steps, with
    /// `chord_contraction` above zero; see the module docs).
    pub broyden: bool,
    /// What a linearization costs, in residual evaluations (0: not weighed). With chord or
    /// Broyden steps, a step that contracted by `q` weaker than `chord_contraction` keeps its
    /// Jacobian all the same when steps at that rate are predicted to reach the tolerance in
    /// at most this many residuals, which a fresh Jacobian could not undercut (see the module
    /// docs).
    pub jacobian_cost: f64,
    /// The strongest contraction a step is predicted to make when Newton decides whether its
    /// trial gets the final evaluation ([`crate::root::Equations::final_residual`]): a
    /// Jacobian integrated coarsely contracts no better than its own error allows (0: no
    /// floor).
    pub contraction_floor: f64,
    /// A trial predicted to miss the tolerance, whose step is predicted to meet it, is
    /// evaluated to at least this share of the tolerance instead of `schedule` times the
    /// residual after that step (0: the schedule alone; see "Inexact Newton" in the module
    /// docs).
    pub last_step_share: f64,
    /// Accepted steps over which the residual must make progress (0: never stop for it).
    pub stagnation_window: usize,
    /// The share of the linear model's promise a window must make good: steps damped by
    /// `lambda_i` must bring `|F|_2` down by `prod (1 - share lambda_i)`.
    pub stagnation_share: f64,
    /// The progress asked of a window of full steps: its best `|F|_2` at most this times the
    /// best before it (damped steps ask less; see the module docs).
    pub stagnation_factor: f64,
}

impl NewtonSettings {
    /// Defaults for a tolerance: no chord steps.
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            tolerance,
            min_damping: 1.0 / 1024.0,
            armijo: 1e-4,
            coarsest: 1e-6,
            schedule: 1e-2,
            chord_contraction: 0.0,
            broyden: false,
            jacobian_cost: 0.0,
            contraction_floor: 0.0,
            last_step_share: 0.0,
            stagnation_window: 12,
            stagnation_share: 0.25,
            stagnation_factor: 0.5,
        }
    }
}

/// The damped Newton solver.
#[derive(Clone, Debug)]
pub struct DampedNewton {
    settings: NewtonSettings,
    start: Option<StartJacobian>,
    stop: Option<StopReason>,
    /// Damping factors of the accepted steps, in order.
    pub dampings: Vec<f64>,
    /// `max |F_i|` at the start and after each accepted step.
    pub residuals: Vec<f64>,
    /// `|F|_2` at the start and after each accepted step (what Armijo's test and the
    /// stagnation test measure).
    norms: Vec<f64>,
    /// The message of the last failed evaluation, if any.
    pub last_failure: Option<String>,
    /// Evaluations made.
    pub counts: Counts,
    /// `max |F_i|` at the current iterate.
    cost: f64,
    /// Whether the Jacobian in the state was computed at the current iterate.
    fresh: bool,
    /// Whether the start's residual was evaluated at the finest accuracy.
    start_is_finest: bool,
    /// The contraction `max |F|` is predicted to make in the next step from a fresh Jacobian:
    /// the square of the last one's, after a full step from a fresh Jacobian (quadratic
    /// convergence), `None` otherwise.
    predicted: Option<f64>,
    /// The factors of the Jacobian in the state, once a step has needed them.
    factors: Option<Factors>,
}

impl DampedNewton {
    /// A solver with `settings`, optionally starting with a Jacobian the caller has.
    pub fn new(settings: NewtonSettings, start: Option<StartJacobian>) -> Self {
        Self {
            settings,
            start,
            stop: None,
            // Room for a solve's iterations without growing (a default solve takes 5).
            dampings: Vec::with_capacity(16),
            residuals: Vec::with_capacity(16),
            norms: Vec::with_capacity(16),
            last_failure: None,
            counts: Counts::default(),
            cost: f64::INFINITY,
            fresh: false,
            start_is_finest: false,
            predicted: None,
            factors: None,
        }
    }

    /// Why the solver stopped itself (`None` if the executor stopped it, e.g. at the
    /// iteration limit).
    pub fn stop_reason(&self) -> Option<&StopReason> {
        self.stop.as_ref()
    }

    /// `max |F_i|` at the last iterate (infinite before the start was evaluated).
    pub fn last_residual(&self) -> f64 {
        self.cost
    }

    /// Whether the last [`NewtonSettings::stagnation_window`] iterates made too little progress
    /// (see the module docs). `norms` holds the start and every accepted step, `dampings`
    /// every accepted step.
    fn stagnated(&self) -> bool {
        let w = self.settings.stagnation_window;
        let n = self.norms.len();
        if w == 0 || n <= w {
            return false;
        }
        let best = |r: &[f64]| r.iter().copied().fold(f64::INFINITY, f64::min);
        let before = best(&self.norms[..n - w]);
        let window = best(&self.norms[n - w..]);
        let promised: f64 = self.dampings[self.dampings.len() - w..]
            .iter()
            .map(|lambda| 1.0 - self.settings.stagnation_share * lambda)
            .product();
        // Accepted residuals are finite (a non-finite trial is never accepted).
        window > promised.max(self.settings.stagnation_factor) * before
    }

    fn halt(&mut self, state: NewtonState, reason: StopReason) -> NewtonState {
        let text = reason.describe().to_string();
        self.stop = Some(reason);
        state.terminate_with(TerminationReason::SolverExit(text))
    }

    /// Whether steps with a kept Jacobian, contracting `max |F|` by `q` each from `residual`,
    /// are predicted to reach the tolerance within [`NewtonSettings::jacobian_cost`]
    /// residuals: then a fresh Jacobian, which costs that many, cannot pay for itself. Only for
    /// a steady rate, `q <= MAX_KEPT_RATE`.
    fn kept_jacobian_finishes(&self, residual: f64, q: f64) -> bool {
        let (tolerance, cost) = (self.settings.tolerance, self.settings.jacobian_cost);
        if cost <= 0.0 || !(q > 0.0 && q <= MAX_KEPT_RATE) {
            return false;
        }
        residual <= tolerance || (tolerance / residual).ln() / q.ln() <= cost
    }

    /// The accuracy for evaluations from an iterate whose residual is `residual`:
    /// `schedule` times the residual predicted after the step from the trial, `residual^4`
    /// from an exact Jacobian (quadratic convergence) and `rate^2 residual` from a kept one,
    /// `rate` the contraction of the last step (see the module docs).
    fn accuracy_for(&self, finest: f64, residual: f64, rate: Option<f64>) -> f64 {
        let after_next = match rate {
            Some(q) => q.min(1.0).powi(2) * residual,
            None => residual.powi(4),
        };
        // The trial itself is predicted to miss the tolerance (by ten times: a trial that
        // meets it at a coarse accuracy is evaluated again at the finest), the step from it
        // to meet it: that step need only resolve the tolerance, not `schedule` times the
        // residual it reaches.
        let trial = match rate {
            Some(q) => q.min(1.0) * residual,
            None => residual.powi(2),
        };
        let floor = if trial > 10.0 * self.settings.tolerance {
            self.settings.last_step_share * self.settings.tolerance
        } else {
            0.0
        };
        (self.settings.schedule * after_next)
            .max(floor)
            .min(self.settings.coarsest)
            .max(finest)
    }

    /// The contraction of `max |F|` in the last accepted step, if there was one.
    fn last_rate(&self) -> Option<f64> {
        match self.residuals[..] {
            [.., before, last] if before > 0.0 => Some(last / before),
            _ => None,
        }
    }

    /// One evaluation through argmin's problem (counted under `name`), its work added and
    /// its failure kept.
    fn evaluated<E: Equations, T>(
        &mut self,
        problem: &mut Problem<E>,
        name: &'static str,
        evaluate: impl FnOnce(&E) -> Result<(T, u64), String>,
    ) -> Option<T> {
        let outcome = problem
            .problem(name, |e| Ok(evaluate(e)))
            .expect("the closure never errs");
        match outcome {
            Ok((value, work)) => {
                self.counts.work += work;
                Some(value)
            }
            Err(message) => {
                self.last_failure = Some(message);
                None
            }
        }
    }

    /// [`Equations::final_residual`]: a trial predicted to be the last.
    fn final_residual_at<E: Equations>(
        &mut self,
        problem: &mut Problem<E>,
        x: &DVector<f64>,
    ) -> Option<DVector<f64>> {
        self.counts.residuals += 1;
        self.evaluated(problem, "final residual", |e| e.final_residual(x))
    }

    /// Whether the trial from an iterate of residual `cost` is predicted to meet the
    /// tolerance: `q cost` with `q` the contraction predicted from a fresh Jacobian (`q^2`
    /// after a full step from one that contracted by `q`, else `cost` itself: quadratic
    /// convergence) or, from a kept one, the last step's; never below
    /// [`NewtonSettings::contraction_floor`].
    fn predicted_final(&self, cost: f64) -> bool {
        let q = if self.fresh {
            self.predicted.unwrap_or(cost)
        } else {
            match self.last_rate() {
                Some(q) => q,
                None => return false,
            }
        };
        q.max(self.settings.contraction_floor) * cost <= self.settings.tolerance
    }

    fn residual_at<E: Equations>(
        &mut self,
        problem: &mut Problem<E>,
        x: &DVector<f64>,
        accuracy: f64,
    ) -> Option<DVector<f64>> {
        self.counts.residuals += 1;
        self.evaluated(problem, "residual", |e| e.residual(x, accuracy))
    }

    fn linearize_at<E: Equations>(
        &mut self,
        problem: &mut Problem<E>,
        x: &DVector<f64>,
        accuracy: f64,
    ) -> Option<Linearization> {
        self.counts.linearizations += 1;
        self.evaluated(problem, "jacobian", |e| e.linearize(x, accuracy))
    }

    /// The Jacobian alone at a point whose residual is known to `accuracy`.
    fn jacobian_at<E: Equations>(
        &mut self,
        problem: &mut Problem<E>,
        x: &DVector<f64>,
        accuracy: f64,
    ) -> Option<DMatrix<f64>> {
        self.counts.linearizations += 1;
        self.evaluated(problem, "jacobian", |e| e.jacobian(x, accuracy))
    }

    fn finest<E: Equations>(problem: &mut Problem<E>) -> f64 {
        problem
            .problem("finest", |e| Ok(e.finest()))
            .expect("the closure never errs")
    }

    /// The start's residual and Jacobian, from what the caller handed in or evaluated here.
    fn evaluate_start<E: Equations>(
        &mut self,
        problem: &mut Problem<E>,
        x: &DVector<f64>,
    ) -> Option<(DVector<f64>, DMatrix<f64>)> {
        let finest = Self::finest(problem);
        let near = self.settings.tolerance.sqrt();
        let (lin, accuracy) = match self.start.take() {
            Some(StartJacobian::Nearby {
                jacobian,
                factors,
                residual,
            }) => {
                // A start close to a known solution: its residual at the finest accuracy.
                let residual = match residual {
                    Some(residual) => residual,
                    None => self.residual_at(problem, x, finest)?,
                };
                self.factors = factors.and_then(Factors::from_lu);
                self.start_is_finest = true;
                self.fresh = false;
                return Some((residual, jacobian));
            }
            Some(StartJacobian::AtStart(lin, accuracy)) => (lin, accuracy.max(finest)),
            None => {
                // Its residual is unknown: the coarsest accuracy first.
                let accuracy = self.settings.coarsest.max(finest);
                (self.linearize_at(problem, x, accuracy)?, accuracy)
            }
        };
        // A start that looks close to the root (below `sqrt(tolerance)`, or within a hundred
        // times the accuracy it was evaluated to, which cannot tell it from the root) has its
        // residual evaluated again at the finest, so that a good start (a continuation step,
        // a converged shape) is used to the full and may be accepted. Its Jacobian stays.
        let close = max_norm(&lin.residual) <= near.max(100.0 * accuracy);
        let lin = if accuracy > finest && close {
            Linearization {
                residual: self.residual_at(problem, x, finest)?,
                jacobian: lin.jacobian,
            }
        } else {
            lin
        };
        self.start_is_finest = accuracy <= finest || close;
        self.fresh = true;
        Some((lin.residual, lin.jacobian))
    }

    /// The Newton step `-J^{-1} F` with the Jacobian in the state, `jacobian` (factorised on
    /// first use), or `None` if it is numerically singular.
    fn newton_step(
        &mut self,
        jacobian: &DMatrix<f64>,
        residual: &DVector<f64>,
    ) -> Option<DVector<f64>> {
        if self.factors.is_none() {
            self.factors = Factors::new(jacobian);
        }
        self.factors.as_ref()?.solve(&(-residual))
    }

    /// Evaluates a trial point: its residual (with the Jacobian too if `together`), accepted if
    /// it decreases `|F|` to `bound`. A residual below the tolerance computed at a coarse
    /// accuracy is confirmed at the finest.
    fn try_step<E: Equations>(
        &mut self,
        problem: &mut Problem<E>,
        trial: &DVector<f64>,
        bound: f64,
        (together, last): (bool, bool),
        (accuracy, finest): (f64, f64),
    ) -> Option<(DVector<f64>, Option<DMatrix<f64>>)> {
        let (residual, jacobian) = if together {
            let lin = self.linearize_at(problem, trial, accuracy)?;
            (lin.residual, Some(lin.jacobian))
        } else if last {
            let residual = self.final_residual_at(problem, trial)?;
            // A final evaluation that misses the tolerance may be of another problem (a
            // solve's refined one): Newton goes on from the trial's own residual.
            if max_norm(&residual) <= self.settings.tolerance {
                (residual, None)
            } else {
                (self.residual_at(problem, trial, finest)?, None)
            }
        } else {
            (self.residual_at(problem, trial, accuracy)?, None)
        };
        if residual.norm() > bound {
            return None;
        }
        if max_norm(&residual) > self.settings.tolerance || accuracy <= finest || last {
            return Some((residual, jacobian));
        }
        // Below the tolerance at a coarse accuracy: confirm at the finest.
        let confirmed = self.residual_at(problem, trial, finest)?;
        Some((confirmed, None))
    }
}

fn max_norm(v: &DVector<f64>) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The good Broyden update of `jacobian` for a step `dx` that changed the residual by `df`:
/// `J + (df - J dx) dx^T / (dx^T dx)`, the matrix nearest `J` (in the Frobenius norm) that
/// maps `dx` to `df`. A zero step leaves `J` as it is.
fn broyden_update(
    mut jacobian: DMatrix<f64>,
    dx: &DVector<f64>,
    df: &DVector<f64>,
) -> DMatrix<f64> {
    let norm2 = dx.norm_squared();
    if norm2 > 0.0 && norm2.is_finite() {
        let defect = df - &jacobian * dx;
        jacobian.ger(1.0 / norm2, &defect, dx, 1.0);
    }
    jacobian
}

/// The Jacobian Newton holds, factorised: the LU factors of a matrix `J_0` and the Broyden
/// updates made since, in the product form of the inverse (`J_k^{-1} = (I + a_k s_k^T) ...
/// (I + a_1 s_1^T) J_0^{-1}`, Sherman and Morrison for each rank-one update), so that a step
/// with an updated Jacobian costs `O(k n^2)` instead of a new factorisation.
#[derive(Clone, Debug)]
struct Factors {
    lu: LU<f64, Dyn, Dyn>,
    updates: Vec<(DVector<f64>, DVector<f64>)>,
}

impl Factors {
    /// The factors of `jacobian`, or `None` if it is numerically singular.
    fn new(jacobian: &DMatrix<f64>) -> Option<Self> {
        Self::from_lu(jacobian.clone().lu())
    }

    /// [`Self::new`] from the matrix's LU factors, made already.
    fn from_lu(lu: crate::root::Factors) -> Option<Self> {
        // Partial pivoting leaves |U_ii| ordered only loosely; a pivot ratio at round-off
        // level means the Jacobian is numerically singular (a bifurcation, or a degenerate
        // scene).
        // (The diagonal of the packed factors is U's: `lu.u()` would copy U out first, 33k
        // instructions for the default run's 32 x 32 against a few hundred.)
        let packed = lu.lu_internal();
        let (min, max, finite) = (0..packed.nrows().min(packed.ncols()))
            .map(|i| packed[(i, i)].abs())
            .fold((f64::INFINITY, 0.0f64, true), |(lo, hi, finite), p| {
                (lo.min(p), hi.max(p), finite && p.is_finite())
            });
        let regular = finite && min > 1e-13 * max;
        regular.then_some(Self {
            lu,
            updates: Vec::new(),
        })
    }

    /// `J^{-1} b`, or `None` if it is not finite.
    fn solve(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        let mut x = self.lu.solve(b)?;
        for (a, s) in &self.updates {
            let c = s.dot(&x);
            x.axpy(c, a, 1.0);
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
    }

    /// Follows the good Broyden update of `J` for a step `s` that changed the residual by `y`
    /// ([`broyden_update`]): `J_+^{-1} = (I + a s^T) J^{-1}` with `a = (s - J^{-1} y) / (s^T
    /// J^{-1} y)`. `false` if the updated matrix is numerically singular (`s^T J^{-1} y`,
    /// `|s|^2 det J_+ / det J`, at round-off level against `|s| |J^{-1} y|`).
    fn update(&mut self, s: &DVector<f64>, y: &DVector<f64>) -> bool {
        let Some(hy) = self.solve(y) else {
            return false;
        };
        let denominator = s.dot(&hy);
        if !denominator.is_finite() || denominator.abs() <= 1e-12 * s.norm() * hy.norm() {
            return false;
        }
        self.updates.push(((s - hy) / denominator, s.clone()));
        true
    }
}

impl<E: Equations> Solver<E, NewtonState> for DampedNewton {
    fn name(&self) -> &str {
        "damped Newton (LU)"
    }

    fn init(
        &mut self,
        problem: &mut Problem<E>,
        state: NewtonState,
    ) -> Result<(NewtonState, Option<KV>), argmin::core::Error> {
        let x = state
            .get_param()
            .cloned()
            .ok_or_else(|| argmin::core::Error::msg("Newton needs a starting point"))?;
        match self.evaluate_start(problem, &x) {
            Some((residual, jacobian)) => {
                self.cost = max_norm(&residual);
                self.residuals.push(self.cost);
                self.norms.push(residual.norm());
                Ok((
                    state
                        .param(x)
                        .residuals(residual)
                        .jacobian(jacobian)
                        .cost(self.cost),
                    None,
                ))
            }
            None => Ok((self.halt(state, StopReason::StartFailed), None)),
        }
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<E>,
        mut state: NewtonState,
    ) -> Result<(NewtonState, Option<KV>), argmin::core::Error> {
        let x = state.take_param().expect("initialised");
        let mut residual = state.take_residuals().expect("initialised");
        let mut jacobian = state.take_jacobian().expect("initialised");
        let finest = Self::finest(problem);
        let cost = max_norm(&residual);
        let norm = residual.norm();
        let chords = self.settings.chord_contraction > 0.0;
        // A kept Jacobian with no step behind it (the previous point's, handed in) is
        // expected to contract at least as the chord rule asks of it, or it is replaced.
        let rate = match self.last_rate() {
            _ if self.fresh => None,
            None if chords => Some(self.settings.chord_contraction),
            rate => rate,
        };
        let mut accuracy = self.accuracy_for(finest, cost, rate);
        let keep = |s: NewtonState, r: DVector<f64>, j: DMatrix<f64>| {
            s.param(x.clone()).residuals(r).jacobian(j).cost(cost)
        };
        // Close to the root (|F| below sqrt(tolerance)) the next iterate is likely the last:
        // its residual is then evaluated alone, and the Jacobian only if it is still needed.
        let near = cost <= self.settings.tolerance.sqrt();
        loop {
            let Some(step) = self.newton_step(&jacobian, &residual) else {
                // A fresh Jacobian at x: its trials go by the quadratic rule.
                accuracy = self.accuracy_for(finest, cost, None);
                if !self.fresh
                    && let Some(lin) = self.linearize_at(problem, &x, accuracy)
                {
                    (residual, jacobian) = (lin.residual, lin.jacobian);
                    self.fresh = true;
                    self.factors = None;
                    continue;
                }
                let state = keep(state, residual, jacobian);
                return Ok((self.halt(state, StopReason::SingularJacobian), None));
            };
            let mut damping = 1.0;
            loop {
                let trial = &x + &step * damping;
                let bound = (1.0 - self.settings.armijo * damping) * norm;
                // With chord or Broyden steps a trial's residual is evaluated alone, so that a
                // step that contracts keeps its Jacobian, unless the contraction predicted
                // from the last step is too weak for that (then the trial's Jacobian will be
                // needed anyway).
                let weak = self.settings.broyden
                    && self.predicted.is_some_and(|q| {
                        q > self.settings.chord_contraction && !self.kept_jacobian_finishes(cost, q)
                    });
                let together = self.fresh && damping == 1.0 && !near && (!chords || weak);
                // A full step predicted to meet the tolerance gets the final evaluation.
                let last = !together && damping == 1.0 && self.predicted_final(cost);
                let accepted =
                    self.try_step(problem, &trial, bound, (together, last), (accuracy, finest));
                if let Some((trial_residual, trial_jacobian)) = accepted {
                    let trial_cost = max_norm(&trial_residual);
                    self.dampings.push(damping);
                    self.residuals.push(trial_cost);
                    self.norms.push(trial_residual.norm());
                    self.cost = trial_cost;
                    let contracted = trial_cost <= self.settings.chord_contraction * cost
                        || self.kept_jacobian_finishes(trial_cost, trial_cost / cost);
                    self.predicted =
                        (self.fresh && damping == 1.0).then(|| (trial_cost / cost).powi(2));
                    let (next_jacobian, fresh) = match trial_jacobian {
                        Some(j) => {
                            self.factors = None;
                            (j, true)
                        }
                        // A final iterate keeps the previous Jacobian, as does a chord step that
                        // contracted well.
                        None if trial_cost <= self.settings.tolerance || contracted => {
                            let jacobian = if self.settings.broyden {
                                let dx = &trial - &x;
                                let df = &trial_residual - &residual;
                                let followed =
                                    self.factors.as_mut().is_some_and(|f| f.update(&dx, &df));
                                if !followed {
                                    self.factors = None;
                                }
                                broyden_update(jacobian, &dx, &df)
                            } else {
                                jacobian
                            };
                            (jacobian, false)
                        }
                        None => match self.jacobian_at(problem, &trial, accuracy) {
                            Some(j) => {
                                self.factors = None;
                                (j, true)
                            }
                            None => (jacobian, false),
                        },
                    };
                    self.fresh = fresh;
                    let kv = argmin::kv!("damping" => damping; "residual" => trial_cost;);
                    let next = state
                        .param(trial)
                        .residuals(trial_residual)
                        .jacobian(next_jacobian)
                        .cost(trial_cost);
                    if trial_cost > self.settings.tolerance && self.stagnated() {
                        return Ok((self.halt(next, StopReason::Stagnated), Some(kv)));
                    }
                    return Ok((next, Some(kv)));
                }
                if !self.fresh {
                    // A stale Jacobian's step failed: a fresh one at x before any damping.
                    break;
                }
                damping *= 0.5;
                if damping < self.settings.min_damping {
                    let state = keep(state, residual, jacobian);
                    return Ok((self.halt(state, StopReason::LineSearchFailed), None));
                }
            }
            accuracy = self.accuracy_for(finest, cost, None);
            match self.linearize_at(problem, &x, accuracy) {
                Some(lin) => {
                    (residual, jacobian) = (lin.residual, lin.jacobian);
                    self.fresh = true;
                    self.factors = None;
                }
                None => {
                    let state = keep(state, residual, jacobian);
                    return Ok((self.halt(state, StopReason::LineSearchFailed), None));
                }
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
    use crate::root::{Start, solve};
    use std::cell::Cell;

    /// F(x, y) = (x^2 + y^2 - 4, x y - 1): a square system with known roots, counting how
    /// often its Jacobian is taken.
    #[derive(Default)]
    struct Circle {
        jacobians: Cell<u32>,
    }

    fn f(p: &DVector<f64>) -> DVector<f64> {
        DVector::from_vec(vec![p[0] * p[0] + p[1] * p[1] - 4.0, p[0] * p[1] - 1.0])
    }

    fn j(p: &DVector<f64>) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 2, &[2.0 * p[0], 2.0 * p[1], p[1], p[0]])
    }

    impl Equations for Circle {
        fn finest(&self) -> f64 {
            0.0
        }
        fn residual(&self, p: &DVector<f64>, _: f64) -> Result<(DVector<f64>, u64), String> {
            Ok((f(p), 1))
        }
        fn linearize(&self, p: &DVector<f64>, _: f64) -> Result<(Linearization, u64), String> {
            self.jacobians.set(self.jacobians.get() + 1);
            Ok((
                Linearization {
                    residual: f(p),
                    jacobian: j(p),
                },
                2,
            ))
        }
    }

    /// The root near (2, 0.3): x = sqrt(2 + sqrt 3), y = 1/x.
    fn root() -> DVector<f64> {
        let x = (2.0 + 3f64.sqrt()).sqrt();
        DVector::from_vec(vec![x, 1.0 / x])
    }

    #[test]
    fn converges_quadratically_to_a_root() {
        let circle = Circle::default();
        let start = Start::at(DVector::from_vec(vec![2.0, 0.3]));
        let outcome = solve(&circle, start, NewtonSettings::with_tolerance(1e-13), 50);
        assert_eq!(outcome.stop, StopReason::Converged);
        assert!(max_norm(&f(&outcome.x)) <= 1e-13);
        assert!((&outcome.x - root()).amax() < 1e-12);
        assert!(outcome.iterations <= 8, "{} iterations", outcome.iterations);
        // Quadratic: each residual at most a constant times the square of the one before.
        for w in outcome.residual_history.windows(2) {
            assert!(
                w[1] <= 10.0 * w[0] * w[0] + 1e-15,
                "{:?}",
                outcome.residual_history
            );
        }
        let counts = outcome.counts;
        assert_eq!(counts.work, counts.residuals + 2 * counts.linearizations);
        assert_eq!(u64::from(circle.jacobians.get()), counts.linearizations);
    }

    /// [`Circle`] whose final evaluations are recorded where each is made, and are of the
    /// system off by `offset` (0: the same system; else another, as a solve's refined problem
    /// is, exaggerated).
    #[derive(Default)]
    struct Finals {
        circle: Circle,
        at: std::cell::RefCell<Vec<DVector<f64>>>,
        offset: f64,
    }

    impl Equations for Finals {
        fn finest(&self) -> f64 {
            0.0
        }
        fn residual(&self, p: &DVector<f64>, a: f64) -> Result<(DVector<f64>, u64), String> {
            self.circle.residual(p, a)
        }
        fn linearize(&self, p: &DVector<f64>, a: f64) -> Result<(Linearization, u64), String> {
            self.circle.linearize(p, a)
        }
        fn final_residual(&self, p: &DVector<f64>) -> Result<(DVector<f64>, u64), String> {
            self.at.borrow_mut().push(p.clone());
            let (r, work) = self.circle.residual(p, 0.0)?;
            Ok((r.add_scalar(self.offset), work))
        }
    }

    #[test]
    fn the_trial_predicted_to_converge_gets_the_final_evaluation() {
        // Exact Newton (quadratic: the prediction is the last contraction squared) and
        // Broyden steps (linear: the last rate): the trial predicted to meet the tolerance is
        // evaluated by `final_residual`, and it is the converged iterate, after at most one
        // that missed.
        let broyden = NewtonSettings {
            chord_contraction: 0.05,
            broyden: true,
            ..NewtonSettings::with_tolerance(1e-13)
        };
        for settings in [NewtonSettings::with_tolerance(1e-13), broyden] {
            let finals = Finals::default();
            let start = Start::at(DVector::from_vec(vec![2.0, 0.3]));
            let outcome = solve(&finals, start, settings, 50);
            assert_eq!(outcome.stop, StopReason::Converged);
            assert!((&outcome.x - root()).amax() < 1e-12);
            let at = finals.at.borrow();
            assert_eq!(at.last(), Some(&outcome.x), "{settings:?}");
            assert!(at.len() <= 2, "{} final evaluations", at.len());
        }
    }

    #[test]
    fn after_a_final_evaluation_that_misses_newton_goes_on_from_its_own_residual() {
        // Every final evaluation misses (its system is off by 1e-6, far above the tolerance):
        // Newton still converges to its own system's root, at the finest evaluations that
        // follow each miss, not to the other system's.
        let shifted = Finals {
            offset: 1e-6,
            ..Finals::default()
        };
        let start = Start::at(DVector::from_vec(vec![2.0, 0.3]));
        let outcome = solve(&shifted, start, NewtonSettings::with_tolerance(1e-13), 50);
        assert_eq!(outcome.stop, StopReason::Converged);
        assert!((&outcome.x - root()).amax() < 1e-12);
        assert!(!shifted.at.borrow().is_empty());
    }

    /// [`Circle`] that records the accuracy each residual is asked for.
    #[derive(Default)]
    struct Asked {
        circle: Circle,
        accuracies: std::cell::RefCell<Vec<f64>>,
    }

    impl Equations for Asked {
        fn finest(&self) -> f64 {
            1e-14
        }
        fn residual(&self, p: &DVector<f64>, a: f64) -> Result<(DVector<f64>, u64), String> {
            self.accuracies.borrow_mut().push(a);
            self.circle.residual(p, a)
        }
        fn linearize(&self, p: &DVector<f64>, a: f64) -> Result<(Linearization, u64), String> {
            self.circle.linearize(p, a)
        }
    }

    #[test]
    fn a_handed_in_jacobian_s_first_trial_is_evaluated_for_the_chord_rate() {
        // From a nearby point with its Jacobian (a family's previous point), the first trial
        // is expected at `chord_contraction` times the start's residual, not at its square,
        // and evaluated to `schedule * chord_contraction^2 * r` instead of `schedule * r^4`.
        let settings = NewtonSettings {
            chord_contraction: 0.05,
            broyden: true,
            ..NewtonSettings::with_tolerance(1e-13)
        };
        let near = &root() + DVector::from_vec(vec![1e-3, -1e-3]);
        let start = Start {
            x: root() + DVector::from_vec(vec![2e-3, -1e-3]),
            jacobian: Some(StartJacobian::nearby(j(&near))),
        };
        let r0 = max_norm(&f(&start.x));
        let asked = Asked::default();
        let outcome = solve(&asked, start, settings, 50);
        assert_eq!(outcome.stop, StopReason::Converged);
        assert!((&outcome.x - root()).amax() < 1e-12);
        let first = asked.accuracies.borrow()[1];
        let expected = (settings.schedule * 0.05f64.powi(2) * r0).min(settings.coarsest);
        assert_eq!(first, expected, "{:?}", asked.accuracies.borrow());
        assert!(first > 1e3 * settings.schedule * r0.powi(4));
    }

    #[test]
    fn singular_jacobian_is_a_stop_reason_not_an_error() {
        // At the origin the Jacobian [[0, 0], [0, 0]] is singular.
        let outcome = solve(
            &Circle::default(),
            Start::at(DVector::from_vec(vec![0.0, 0.0])),
            NewtonSettings::with_tolerance(1e-13),
            50,
        );
        assert_eq!(outcome.stop, StopReason::SingularJacobian);
        assert_eq!(outcome.iterations, 0);
    }

    #[test]
    fn chord_steps_reach_the_same_root_with_fewer_jacobians() {
        let start = || DVector::from_vec(vec![1.95, 0.52]);
        let newton = Circle::default();
        let plain = solve(
            &newton,
            Start::at(start()),
            NewtonSettings::with_tolerance(1e-13),
            50,
        );
        let chord = Circle::default();
        let settings = NewtonSettings {
            chord_contraction: 0.5,
            ..NewtonSettings::with_tolerance(1e-13)
        };
        let chorded = solve(&chord, Start::at(start()), settings, 50);
        assert!(plain.converged() && chorded.converged());
        assert!((&chorded.x - root()).amax() < 1e-12);
        assert!(
            chord.jacobians.get() < newton.jacobians.get(),
            "{} vs {}",
            chord.jacobians.get(),
            newton.jacobians.get()
        );
        // Every chord step contracted by at least the factor asked for.
        for w in chorded.residual_history.windows(2) {
            assert!(w[1] <= 0.5 * w[0], "{:?}", chorded.residual_history);
        }
    }

    #[test]
    fn broyden_steps_reach_the_same_root_with_fewer_jacobians_than_newton_and_chords() {
        let start = || DVector::from_vec(vec![1.95, 0.52]);
        let newton = Circle::default();
        let plain = solve(
            &newton,
            Start::at(start()),
            NewtonSettings::with_tolerance(1e-13),
            50,
        );
        let chord = NewtonSettings {
            chord_contraction: 0.5,
            ..NewtonSettings::with_tolerance(1e-13)
        };
        let frozen = Circle::default();
        let chorded = solve(&frozen, Start::at(start()), chord, 50);
        let updated = Circle::default();
        let broyden = NewtonSettings {
            broyden: true,
            ..chord
        };
        let outcome = solve(&updated, Start::at(start()), broyden, 50);
        assert!(plain.converged() && chorded.converged() && outcome.converged());
        assert!((&outcome.x - root()).amax() < 1e-12);
        assert!(max_norm(&f(&outcome.x)) <= 1e-13);
        assert!(
            updated.jacobians.get() < newton.jacobians.get(),
            "{} vs {}",
            updated.jacobians.get(),
            newton.jacobians.get()
        );
        // The updates make the kept Jacobian better than a frozen one.
        assert!(
            outcome.iterations < chorded.iterations,
            "{:?} vs {:?}",
            outcome.residual_history,
            chorded.residual_history
        );
        // Every step contracted by the factor asked for, and the Jacobian the solve ends with
        // is close to the exact one at the root.
        for w in outcome.residual_history.windows(2) {
            assert!(w[1] <= 0.5 * w[0], "{:?}", outcome.residual_history);
        }
        let last = outcome.jacobian.expect("a Jacobian");
        let exact = j(&root());
        assert!((&last - &exact).norm() < 0.05 * exact.norm(), "{last}");
    }

    #[test]
    fn the_factors_follow_the_broyden_update_and_refuse_a_singular_one() {
        let mut jacobian =
            DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0]);
        let mut factors = Factors::new(&jacobian).expect("regular");
        let b = DVector::from_vec(vec![1.0, 2.0, -1.0]);
        for (dx, df) in [
            ([1.0, -0.5, 0.25], [3.0, 0.0, 1.5]),
            ([0.1, 0.2, -0.3], [-1.0, 0.5, 0.2]),
            ([0.0, 1.0, 1.0], [2.0, 1.0, -3.0]),
        ] {
            let (dx, df) = (DVector::from_row_slice(&dx), DVector::from_row_slice(&df));
            jacobian = broyden_update(jacobian, &dx, &df);
            // The secant condition: the updated matrix maps the step to the change.
            assert!((&jacobian * &dx - &df).amax() < 1e-12);
            assert!(factors.update(&dx, &df));
            let x = factors.solve(&b).expect("finite");
            assert!(
                (&jacobian * &x - &b).amax() < 1e-12,
                "{}",
                &jacobian * &x - &b
            );
        }
        // A step that no change is expected for, where the identity saw one, would make the
        // updated matrix diag(0, 1): refused.
        let mut factors = Factors::new(&DMatrix::identity(2, 2)).expect("regular");
        let (dx, df) = (DVector::from_vec(vec![1.0, 0.0]), DVector::zeros(2));
        assert!(!factors.update(&dx, &df));
        let singular = broyden_update(DMatrix::identity(2, 2), &dx, &df);
        assert!(Factors::new(&singular).is_none());
    }

    #[test]
    fn a_broyden_step_that_fails_falls_back_to_an_exact_jacobian() {
        // A useless Jacobian handed in (the wrong sign): its Broyden step fails Armijo's test
        // and an exact Jacobian replaces it, as for chord steps.
        let settings = NewtonSettings {
            chord_contraction: 0.5,
            broyden: true,
            ..NewtonSettings::with_tolerance(1e-13)
        };
        let near = root() + DVector::from_vec(vec![1e-3, -2e-3]);
        let circle = Circle::default();
        let outcome = solve(
            &circle,
            Start {
                x: near.clone(),
                jacobian: Some(StartJacobian::nearby(-j(&root()))),
            },
            settings,
            50,
        );
        assert!(outcome.converged(), "{:?}", outcome.stop);
        assert!((&outcome.x - root()).amax() < 1e-12);
        assert!(circle.jacobians.get() >= 1);
        // A good one is kept and updated: no Jacobian is taken at all.
        let circle = Circle::default();
        let outcome = solve(
            &circle,
            Start {
                x: near,
                jacobian: Some(StartJacobian::nearby(j(&root()))),
            },
            settings,
            50,
        );
        assert!(outcome.converged());
        assert_eq!(circle.jacobians.get(), 0);
    }

    #[test]
    fn a_kept_jacobian_is_replaced_only_when_a_fresh_one_pays_for_itself() {
        // Chord steps with 1.15 J: a steady rate of 1 - 1 / 1.15 = 0.13, weaker than the
        // contraction of 0.05 asked for. From 1e-3 to 1e-13 that is about 12 more residuals.
        let near = root() + DVector::from_vec(vec![1e-3, -2e-3]);
        let jacobians_with = |jacobian_cost: f64| {
            let settings = NewtonSettings {
                chord_contraction: 0.05,
                jacobian_cost,
                ..NewtonSettings::with_tolerance(1e-13)
            };
            let circle = Circle::default();
            let outcome = solve(
                &circle,
                Start {
                    x: near.clone(),
                    jacobian: Some(StartJacobian::nearby(j(&root()) * 1.15)),
                },
                settings,
                80,
            );
            assert!(outcome.converged(), "{:?}", outcome.stop);
            assert!((&outcome.x - root()).amax() < 1e-12);
            (circle.jacobians.get(), outcome.residual_history)
        };
        // Not weighed, or a Jacobian cheaper than the residuals left: a fresh one at once.
        assert!(jacobians_with(0.0).0 >= 1);
        assert!(jacobians_with(3.0).0 >= 1);
        // Dearer than the residuals left: kept to the end, each step at the steady rate.
        let (taken, history) = jacobians_with(20.0);
        assert_eq!(taken, 0, "{history:?}");
        for w in history.windows(2) {
            assert!(w[1] <= MAX_KEPT_RATE * w[0], "{history:?}");
        }
    }

    #[test]
    fn a_nearby_jacobian_starts_chord_steps_and_a_bad_one_is_replaced() {
        // The Jacobian of a point near the start: Newton evaluates only the residual there,
        // and converges without taking a Jacobian when the chord steps contract.
        let settings = NewtonSettings {
            chord_contraction: 0.5,
            ..NewtonSettings::with_tolerance(1e-13)
        };
        let near = root() + DVector::from_vec(vec![1e-3, -2e-3]);
        let circle = Circle::default();
        let outcome = solve(
            &circle,
            Start {
                x: near.clone(),
                jacobian: Some(StartJacobian::nearby(j(&root()))),
            },
            settings,
            50,
        );
        assert!(outcome.converged());
        assert_eq!(circle.jacobians.get(), 0, "no Jacobian was taken");
        // A useless Jacobian (the wrong sign): its step fails, a fresh one replaces it.
        let circle = Circle::default();
        let outcome = solve(
            &circle,
            Start {
                x: near,
                jacobian: Some(StartJacobian::nearby(-j(&root()))),
            },
            settings,
            50,
        );
        assert!(outcome.converged(), "{:?}", outcome.stop);
        assert!(circle.jacobians.get() >= 1);
        // And a singular one too.
        let circle = Circle::default();
        let outcome = solve(
            &circle,
            Start {
                x: root() + DVector::from_vec(vec![1e-3, 0.0]),
                jacobian: Some(StartJacobian::nearby(DMatrix::zeros(2, 2))),
            },
            settings,
            50,
        );
        assert!(outcome.converged(), "{:?}", outcome.stop);
    }

    #[test]
    fn a_start_at_the_root_with_its_linearization_costs_nothing() {
        // A start at the root, handed in with its linearization: converged at once, without
        // evaluating anything.
        let x = root();
        let lin = Linearization {
            residual: f(&x),
            jacobian: j(&x),
        };
        let outcome = solve(
            &Circle::default(),
            Start {
                x: x.clone(),
                jacobian: Some(StartJacobian::AtStart(lin, 0.0)),
            },
            NewtonSettings::with_tolerance(1e-13),
            50,
        );
        assert!(outcome.converged());
        assert_eq!(outcome.iterations, 0);
        assert_eq!(outcome.counts.linearizations, 0);
        assert_eq!(outcome.counts.residuals, 0);
    }

    /// F(x) = x with a Jacobian 20 times too large: every full step is accepted and removes
    /// 5 % of the residual, so Newton creeps towards the root (it would need about 450 steps
    /// for 1e-10).
    struct Creeping;

    impl Equations for Creeping {
        fn finest(&self) -> f64 {
            0.0
        }
        fn residual(&self, p: &DVector<f64>, _: f64) -> Result<(DVector<f64>, u64), String> {
            Ok((p.clone(), 1))
        }
        fn linearize(&self, p: &DVector<f64>, _: f64) -> Result<(Linearization, u64), String> {
            let jacobian = DMatrix::from_element(1, 1, 20.0);
            let residual = p.clone();
            Ok((Linearization { residual, jacobian }, 1))
        }
    }

    #[test]
    fn a_creeping_residual_stops_as_stagnated_after_the_window() {
        let settings = NewtonSettings::with_tolerance(1e-10);
        let start = || Start::at(DVector::from_element(1, 1.0));
        let outcome = solve(&Creeping, start(), settings, 1000);
        assert_eq!(outcome.stop, StopReason::Stagnated);
        // 0.95^12 = 0.54 > 0.5: the first full window already fails the test.
        assert_eq!(outcome.iterations, settings.stagnation_window as u64);
        assert!(outcome.dampings.iter().all(|d| *d == 1.0));
        // Without the test it creeps on to the iteration limit.
        let patient = NewtonSettings {
            stagnation_window: 0,
            ..settings
        };
        let outcome = solve(&Creeping, start(), patient, 100);
        assert_eq!(outcome.stop, StopReason::MaxIterations);
        assert!((outcome.residual - 0.95f64.powi(100)).abs() < 1e-12);
    }

    #[test]
    fn converging_newton_is_never_stagnated() {
        // The window test needs a full window: quadratic convergence ends before one.
        let settings = NewtonSettings {
            stagnation_window: 2,
            ..NewtonSettings::with_tolerance(1e-13)
        };
        let outcome = solve(
            &Circle::default(),
            Start::at(DVector::from_vec(vec![2.0, 0.3])),
            settings,
            50,
        );
        assert_eq!(outcome.stop, StopReason::Converged);
    }
}
