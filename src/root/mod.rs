//! Root finding for square systems `F(x) = 0`: a damped Newton method run by argmin's executor.
//!
//! The system is anything that implements [`Equations`]: a residual and a Jacobian, each
//! computed to an accuracy the solver chooses (inexact Newton: far from the root a coarse
//! evaluation is enough). [`solve`] runs [`DampedNewton`] on it from a [`Start`] and returns a
//! [`NewtonOutcome`]; nothing here knows what the unknowns mean.

pub mod newton;

pub use newton::{DampedNewton, NewtonSettings, NewtonState, StopReason};

use argmin::core::{Executor, State, TerminationReason, TerminationStatus};
use nalgebra::{DMatrix, DVector};

/// A residual and its Jacobian at one point.
#[derive(Clone, Debug)]
pub struct Linearization {
    /// The residual `F(x)`.
    pub residual: DVector<f64>,
    /// The Jacobian `dF/dx`.
    pub jacobian: DMatrix<f64>,
}

/// A square system whose residual and Jacobian are computed to an adjustable accuracy.
///
/// Each evaluation returns its value and the work it cost (in the system's own unit, for
/// shooting the right-hand-side evaluations); a failed evaluation returns why.
pub trait Equations {
    /// The accuracy the converged answer needs; evaluations never go finer.
    fn finest(&self) -> f64;
    /// `F(x)`, computed to `accuracy`.
    fn residual(&self, x: &DVector<f64>, accuracy: f64) -> Result<(DVector<f64>, u64), String>;
    /// `F(x)` and `dF/dx`, computed to `accuracy`.
    fn linearize(&self, x: &DVector<f64>, accuracy: f64) -> Result<(Linearization, u64), String>;
}

impl<E: Equations + ?Sized> Equations for &E {
    fn finest(&self) -> f64 {
        (**self).finest()
    }
    fn residual(&self, x: &DVector<f64>, accuracy: f64) -> Result<(DVector<f64>, u64), String> {
        (**self).residual(x, accuracy)
    }
    fn linearize(&self, x: &DVector<f64>, accuracy: f64) -> Result<(Linearization, u64), String> {
        (**self).linearize(x, accuracy)
    }
}

/// Where Newton starts: a point, and optionally a linearization the caller already has.
///
/// The linearization need not be taken at `x`: a continuation step starts from its predictor
/// with the Jacobian of the last point on the branch (a chord step), and only its residual
/// is evaluated anew. When it is taken at `x`, `accuracy` says to which accuracy.
#[derive(Clone, Debug)]
pub struct Start {
    /// The starting point.
    pub x: DVector<f64>,
    /// A Jacobian to start with, and where it comes from.
    pub jacobian: Option<StartJacobian>,
}

/// A Jacobian handed to Newton with its start.
#[derive(Clone, Debug)]
pub enum StartJacobian {
    /// Residual and Jacobian at the start itself, computed to `accuracy`.
    AtStart(Linearization, f64),
    /// A Jacobian from elsewhere (a nearby point): Newton evaluates the residual at the start
    /// and takes chord steps with it while they contract.
    Nearby(DMatrix<f64>),
}

impl Start {
    /// A start without any evaluation.
    pub fn at(x: DVector<f64>) -> Self {
        Self { x, jacobian: None }
    }
}

/// Evaluations a solve made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Residual-only evaluations.
    pub residuals: u64,
    /// Residual-and-Jacobian evaluations.
    pub linearizations: u64,
    /// The work they cost, in the system's unit.
    pub work: u64,
}

impl std::ops::AddAssign for Counts {
    fn add_assign(&mut self, other: Self) {
        self.residuals += other.residuals;
        self.linearizations += other.linearizations;
        self.work += other.work;
    }
}

/// What a Newton solve ended with. Every stop is a value: the last iterate is always there.
#[derive(Clone, Debug)]
pub struct NewtonOutcome {
    /// Why it stopped.
    pub stop: StopReason,
    /// The last iterate.
    pub x: DVector<f64>,
    /// `max |F_i|` at the last iterate (infinite if the start could not be evaluated).
    pub residual: f64,
    /// Newton iterations: the accepted steps.
    pub iterations: u64,
    /// Damping factor of each accepted step.
    pub dampings: Vec<f64>,
    /// `max |F_i|` at the start and after each accepted step.
    pub residual_history: Vec<f64>,
    /// The message of the last failed evaluation, if any.
    pub last_failure: Option<String>,
    /// Evaluations made.
    pub counts: Counts,
}

impl NewtonOutcome {
    /// Whether the tolerance was met.
    pub fn converged(&self) -> bool {
        self.stop == StopReason::Converged
    }
}

/// Runs [`DampedNewton`] on `equations` from `start`, for at most `max_iterations` steps.
pub fn solve<E: Equations>(
    equations: &E,
    start: Start,
    settings: NewtonSettings,
    max_iterations: u64,
) -> NewtonOutcome {
    let x0 = start.x.clone();
    let newton = DampedNewton::new(settings, start.jacobian);
    let result = Executor::new(equations, newton)
        .configure(|s| s.param(x0.clone()).max_iters(max_iterations))
        .ctrlc(false)
        .run();
    match result {
        Ok(result) => {
            let mut solver = result.solver;
            let mut state = result.state;
            let stop = match (solver.stop_reason(), state.get_termination_status()) {
                (Some(reason), _) => reason.clone(),
                (None, TerminationStatus::Terminated(TerminationReason::MaxItersReached)) => {
                    StopReason::MaxIterations
                }
                (None, _) => StopReason::MaxIterations,
            };
            let x = state.take_param().unwrap_or(x0);
            let iterations = solver.dampings.len() as u64;
            NewtonOutcome {
                stop,
                residual: solver.last_residual(),
                iterations,
                dampings: std::mem::take(&mut solver.dampings),
                residual_history: std::mem::take(&mut solver.residuals),
                last_failure: solver.last_failure.take(),
                counts: solver.counts,
                x,
            }
        }
        // argmin only errs on a missing starting point, which is always given here.
        Err(e) => NewtonOutcome {
            stop: StopReason::StartFailed,
            x: x0,
            residual: f64::INFINITY,
            iterations: 0,
            dampings: Vec::new(),
            residual_history: Vec::new(),
            last_failure: Some(e.to_string()),
            counts: Counts::default(),
        },
    }
}
