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

/// The LU factors of a square Jacobian.
pub type Factors = nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>;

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
    /// The last Jacobian Newton held: at the last iterate, or at the one before it when the
    /// last step needed none (a final or chord step); with [`NewtonSettings::broyden`], the
    /// Broyden-updated one. `None` if the start failed.
    pub jacobian: Option<DMatrix<f64>>,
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
            let jacobian = state.take_jacobian();
            let iterations = solver.dampings.len() as u64;
            NewtonOutcome {
                stop,
                residual: solver.last_residual(),
                iterations,
                dampings: std::mem::take(&mut solver.dampings),
                residual_history: std::mem::take(&mut solver.residuals),
                last_failure: solver.last_failure.take(),
                counts: solver.counts,
                jacobian,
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
            jacobian: None,
        },
    }
}

/// An estimate of the 1-norm condition number `|J|_1 |J^-1|_1` of a square `jacobian`, from
/// its LU factors: Hager's estimator of `|J^-1|_1` (Higham, *Accuracy and Stability of
/// Numerical Algorithms*, Alg. 15.4, with its alternative lower bound), a handful of solves with
/// `J` and `J^T`, all through the one factorisation. A lower bound, almost always within a factor 3 of the truth. Infinite for a
/// matrix that does not factorise; `None` for an empty or non-square one.
pub fn condition_estimate(jacobian: &DMatrix<f64>) -> Option<f64> {
    let n = jacobian.nrows();
    if n == 0 || jacobian.ncols() != n {
        return None;
    }
    condition_estimate_factored(jacobian, &jacobian.clone().lu())
}

/// [`condition_estimate`] through the LU factors `lu` of `jacobian` already at hand (the
/// error estimate of [`crate::accuracy`] has just made them).
pub fn condition_estimate_factored(jacobian: &DMatrix<f64>, lu: &Factors) -> Option<f64> {
    let n = jacobian.nrows();
    if n == 0 || jacobian.ncols() != n {
        return None;
    }
    let norm_1 = |m: &DMatrix<f64>| {
        m.column_iter()
            .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let finite = |x: DVector<f64>| Some(x).filter(|x| x.iter().all(|v| v.is_finite()));
    let solve = |b: &DVector<f64>| lu.solve(b).and_then(finite);
    // P J = L U, so J^T z = b is U^T L^T P z = b.
    let (l, u) = (lu.l(), lu.u());
    let solve_t = |b: &DVector<f64>| {
        let w = u.tr_solve_upper_triangular(b)?;
        let mut v = l.tr_solve_lower_triangular(&w)?;
        lu.p().inv_permute_rows(&mut v);
        finite(v)
    };
    let l1 = |v: &DVector<f64>| v.iter().map(|x| x.abs()).sum::<f64>();
    let mut x = DVector::from_element(n, 1.0 / n as f64);
    let mut estimate = 0.0;
    for _ in 0..5 {
        let Some(y) = solve(&x) else {
            return Some(f64::INFINITY);
        };
        estimate = l1(&y);
        let signs = y.map(|v| if v >= 0.0 { 1.0 } else { -1.0 });
        let Some(z) = solve_t(&signs) else {
            return Some(f64::INFINITY);
        };
        let (j, zmax) = z
            .iter()
            .map(|v| v.abs())
            .enumerate()
            .fold(
                (0, 0.0),
                |best, (i, v)| if v > best.1 { (i, v) } else { best },
            );
        if zmax <= z.dot(&x) {
            break;
        }
        x = DVector::zeros(n);
        x[j] = 1.0;
    }
    // The alternative bound, for matrices the iteration is blind to.
    let b = DVector::from_fn(n, |i, _| {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        sign * (1.0 + i as f64 / (n.max(2) - 1) as f64)
    });
    if let Some(y) = solve(&b) {
        estimate = f64::max(estimate, 2.0 * l1(&y) / (3.0 * n as f64));
    }
    Some(norm_1(jacobian) * estimate)
}

#[cfg(test)]
mod condition_tests {
    use super::*;

    /// The exact 1-norm condition number, by the inverse.
    fn exact(m: &DMatrix<f64>) -> f64 {
        let norm_1 = |m: &DMatrix<f64>| {
            m.column_iter()
                .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        norm_1(m) * norm_1(&m.clone().try_inverse().unwrap())
    }

    #[test]
    fn the_estimate_is_a_close_lower_bound() {
        // Diagonal, a Hilbert matrix (kappa ~ 1e10 at n = 8) and a graded random-like one.
        let hilbert = DMatrix::from_fn(8, 8, |i, j| 1.0 / (i + j + 1) as f64);
        let graded = DMatrix::from_fn(12, 12, |i, j| {
            ((i * 7 + j * 13) % 11) as f64 / 11.0
                + if i == j {
                    10f64.powi(i as i32 - 6)
                } else {
                    0.0
                }
        });
        for m in [
            DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 1e-3, 5.0])),
            hilbert,
            graded,
        ] {
            let estimate = condition_estimate(&m).unwrap();
            let truth = exact(&m);
            assert!(estimate <= truth * (1.0 + 1e-8), "{estimate:e} > {truth:e}");
            assert!(estimate >= truth / 3.0, "{estimate:e} far below {truth:e}");
        }
        assert_eq!(
            condition_estimate(&DMatrix::zeros(2, 2)),
            Some(f64::INFINITY)
        );
        assert_eq!(condition_estimate(&DMatrix::zeros(2, 3)), None);
        // The transposed solves go through the factors of J: a non-symmetric J that needs
        // pivoting, whose 1-norm condition the estimate reaches exactly.
        let m = DMatrix::from_row_slice(3, 3, &[0.0, 2.0, 1.0, 1.0, 0.0, 3.0, 4.0, 1.0, 0.0]);
        let estimate = condition_estimate(&m).unwrap();
        let truth = exact(&m);
        assert!(
            (estimate - truth).abs() <= 1e-12 * truth,
            "{estimate} vs {truth}"
        );
    }
}
