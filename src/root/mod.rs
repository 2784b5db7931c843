//! Root finding for square systems `F(x) = 0`: a damped Newton method run by argmin's executor.
//!
//! The system is anything that implements [`Equations`]: a residual and a Jacobian, each
//! computed to an accuracy the solver chooses (inexact Newton: far from the root a coarse
//! evaluation is enough). [`solve`] runs [`DampedNewton`] on it from a [`Start`] and returns a
//! [`NewtonOutcome`]; nothing here knows what the unknowns mean. A scalar root in a bracket is
//! [`bracket::illinois`]'s.

pub mod bracket;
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
    /// `dF/dx` alone, where `F(x)` is known to `accuracy` already (Newton's trial, whose
    /// residual was evaluated first); [`Self::linearize`]'s unless a system makes it cheaper.
    fn jacobian(&self, x: &DVector<f64>, accuracy: f64) -> Result<(DMatrix<f64>, u64), String> {
        self.linearize(x, accuracy)
            .map(|(lin, work)| (lin.jacobian, work))
    }
    /// `F(x)` at a trial Newton predicts to be its last, at least as accurate as
    /// `residual(x, finest)`, which it is unless a system has a finer evaluation it will need
    /// anyway (a solve's error estimate: `solve`'s shooting system gives that one).
    fn final_residual(&self, x: &DVector<f64>) -> Result<(DVector<f64>, u64), String> {
        self.residual(x, self.finest())
    }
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
    fn jacobian(&self, x: &DVector<f64>, accuracy: f64) -> Result<(DMatrix<f64>, u64), String> {
        (**self).jacobian(x, accuracy)
    }
    fn final_residual(&self, x: &DVector<f64>) -> Result<(DVector<f64>, u64), String> {
        (**self).final_residual(x)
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
    /// A Jacobian from elsewhere (a nearby point), with which Newton takes chord steps while
    /// they contract, and what is known already ([`Self::nearby`] for none of it): the
    /// Jacobian's LU factors, and the residual at the start at the finest accuracy (the
    /// previous point of a family, whose recorded chains give it). Newton makes what is not
    /// given.
    Nearby {
        /// The Jacobian.
        jacobian: DMatrix<f64>,
        /// Its LU factors, if made.
        factors: Option<Factors>,
        /// The residual at the start at the finest accuracy, if known.
        residual: Option<DVector<f64>>,
    },
}

impl StartJacobian {
    /// A Jacobian from a nearby point, with neither its factors nor the start's residual.
    pub fn nearby(jacobian: DMatrix<f64>) -> Self {
        Self::Nearby {
            jacobian,
            factors: None,
            residual: None,
        }
    }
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
    /// `max |F_i|` at the last iterate (infinite if the start could not be evaluated); where
    /// Newton converged on its final evaluation, that one's ([`Equations::final_residual`]:
    /// for a solve, the refined problem's residual).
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
///
/// Every solve runs in place on one of three vectors allocated once, on the packed factors
/// (`U` the upper triangle with the diagonal, `L` the strict lower triangle below a unit
/// diagonal) without unpacking them, with the operations of nalgebra's `LU::solve` and of
/// its triangular transposed solves on the unpacked `L` and `U`, in the same order, so the
/// estimate is the one those give to the last bit.
pub fn condition_estimate_factored(jacobian: &DMatrix<f64>, lu: &Factors) -> Option<f64> {
    let n = jacobian.nrows();
    if n == 0 || jacobian.ncols() != n {
        return None;
    }
    let norm_1 = jacobian
        .as_slice()
        .chunks_exact(n)
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let packed = lu.lu_internal().as_slice();
    let finite = |v: &DVector<f64>| v.as_slice().iter().all(|v| v.is_finite());
    // J y = b in place: false if J is singular or y not finite.
    let solve = |b: &mut DVector<f64>| {
        lu.p().permute_rows(b);
        packed::solve(packed, b.as_mut_slice()) && finite(b)
    };
    // P J = L U, so J^T z = b is U^T L^T P z = b.
    let solve_t = |b: &mut DVector<f64>| {
        if !packed::solve_transposed(packed, b.as_mut_slice()) {
            return false;
        }
        lu.p().inv_permute_rows(b);
        finite(b)
    };
    let l1 = |v: &DVector<f64>| v.as_slice().iter().map(|x| x.abs()).sum::<f64>();
    let mut x = DVector::from_element(n, 1.0 / n as f64);
    let mut y = DVector::zeros(n);
    let mut z = DVector::zeros(n);
    let mut estimate = 0.0;
    for _ in 0..5 {
        y.copy_from(&x);
        if !solve(&mut y) {
            return Some(f64::INFINITY);
        }
        estimate = l1(&y);
        for (s, v) in z.as_mut_slice().iter_mut().zip(y.as_slice()) {
            *s = if *v >= 0.0 { 1.0 } else { -1.0 };
        }
        if !solve_t(&mut z) {
            return Some(f64::INFINITY);
        }
        let (j, zmax) =
            z.as_slice()
                .iter()
                .map(|v| v.abs())
                .enumerate()
                .fold(
                    (0, 0.0),
                    |best, (i, v)| if v > best.1 { (i, v) } else { best },
                );
        if zmax <= packed::dot(z.as_slice(), x.as_slice()) {
            break;
        }
        x.fill(0.0);
        x[j] = 1.0;
    }
    // The alternative bound, for matrices the iteration is blind to.
    for (i, b) in y.as_mut_slice().iter_mut().enumerate() {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        *b = sign * (1.0 + i as f64 / (n.max(2) - 1) as f64);
    }
    if solve(&mut y) {
        estimate = f64::max(estimate, 2.0 * l1(&y) / (3.0 * n as f64));
    }
    Some(norm_1 * estimate)
}

/// Triangular solves on packed LU factors (column-major, `n x n`: `U` on and above the
/// diagonal, `L` below it with a unit diagonal), each the same floating-point operations in
/// the same order as nalgebra 0.34's on the unpacked factors: `solve` as
/// `solve_lower_triangular_with_diag_mut(b, 1)` then `solve_upper_triangular_mut` (the
/// solves of `LU::solve_mut` after the row permutation), `solve_transposed` as
/// `U.tr_solve_upper_triangular_mut` then `L.tr_solve_lower_triangular_mut`, and [`dot`]
/// as nalgebra's `dot` on dynamically sized vectors (8 accumulators).
mod packed {
    /// `L U x = b` in place; false if a diagonal entry of `U` is zero.
    pub(super) fn solve(lu: &[f64], b: &mut [f64]) -> bool {
        let n = b.len();
        assert_eq!(lu.len(), n * n);
        for i in 0..n.saturating_sub(1) {
            let (head, tail) = b.split_at_mut(i + 1);
            axpy(-head[i], &lu[i * n + i + 1..(i + 1) * n], tail);
        }
        for i in (0..n).rev() {
            let diag = lu[i * n + i];
            if diag == 0.0 {
                return false;
            }
            let (head, tail) = b.split_at_mut(i);
            let coeff = tail[0] / diag;
            tail[0] = coeff;
            axpy(-coeff, &lu[i * n..i * n + i], head);
        }
        true
    }

    /// `y += a x`, as nalgebra's `axpy(a, x, 1)`: `a * x_k * 1 + 1 * y_k`, the same as
    /// `a * x_k + y_k`.
    fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
        let x = &x[..y.len()];
        for k in 0..y.len() {
            y[k] += a * x[k];
        }
    }

    /// `U^T L^T x = b` in place; false if a diagonal entry of `U` is zero.
    pub(super) fn solve_transposed(lu: &[f64], b: &mut [f64]) -> bool {
        let n = b.len();
        assert_eq!(lu.len(), n * n);
        for i in 0..n {
            let (head, tail) = b.split_at_mut(i);
            let dot = dot(&lu[i * n..i * n + i], head);
            let diag = lu[i * n + i];
            if diag == 0.0 {
                return false;
            }
            tail[0] = (tail[0] - dot) / diag;
        }
        for i in (0..n).rev() {
            let (head, tail) = b.split_at_mut(i + 1);
            let dot = dot(&lu[i * n + i + 1..(i + 1) * n], tail);
            head[i] -= dot;
        }
        true
    }

    /// `sum a_i b_i`, summed as nalgebra sums a dynamically sized dot product.
    pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        let mut acc = [0.0; 8];
        let mut chunks = a.chunks_exact(8).zip(b.chunks_exact(8));
        for (x, y) in &mut chunks {
            for k in 0..8 {
                acc[k] += x[k] * y[k];
            }
        }
        let mut res = 0.0;
        res += acc[0] + acc[4];
        res += acc[1] + acc[5];
        res += acc[2] + acc[6];
        res += acc[3] + acc[7];
        let done = a.len() - a.len() % 8;
        for (x, y) in a[done..].iter().zip(&b[done..]) {
            res += x * y;
        }
        res
    }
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

    /// The estimate as it was computed through the unpacked factors `lu.l()` and `lu.u()` and
    /// nalgebra's solves, which the packed solves must reproduce to the bit.
    fn unpacked(jacobian: &DMatrix<f64>) -> Option<f64> {
        let n = jacobian.nrows();
        if n == 0 || jacobian.ncols() != n {
            return None;
        }
        let lu = jacobian.clone().lu();
        let norm_1 = |m: &DMatrix<f64>| {
            m.column_iter()
                .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let finite = |x: DVector<f64>| Some(x).filter(|x| x.iter().all(|v| v.is_finite()));
        let solve = |b: &DVector<f64>| lu.solve(b).and_then(finite);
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
        let b = DVector::from_fn(n, |i, _| {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            sign * (1.0 + i as f64 / (n.max(2) - 1) as f64)
        });
        if let Some(y) = solve(&b) {
            estimate = f64::max(estimate, 2.0 * l1(&y) / (3.0 * n as f64));
        }
        Some(norm_1(jacobian) * estimate)
    }

    fn same(a: Option<f64>, b: Option<f64>) -> bool {
        a.map(f64::to_bits) == b.map(f64::to_bits)
    }

    #[test]
    fn the_packed_solves_give_the_unpacked_estimate_to_the_bit() {
        let hilbert = DMatrix::from_fn(8, 8, |i, j| 1.0 / (i + j + 1) as f64);
        let pivoting =
            DMatrix::from_row_slice(3, 3, &[0.0, 2.0, 1.0, 1.0, 0.0, 3.0, 4.0, 1.0, 0.0]);
        let mut singular = DMatrix::from_fn(5, 5, |i, j| ((i * 3 + j * 5) % 7) as f64 - 3.0);
        singular.column_mut(2).fill(0.0);
        for m in [
            hilbert,
            pivoting,
            singular,
            DMatrix::zeros(2, 2),
            DMatrix::from_element(1, 1, -3.0),
            DMatrix::zeros(2, 3),
        ] {
            let (packed, reference) = (condition_estimate(&m), unpacked(&m));
            assert!(same(packed, reference), "{packed:?} vs {reference:?}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 64,
            failure_persistence: None,
            rng_seed: proptest::test_runner::RngSeed::Fixed(31_337),
            ..proptest::test_runner::Config::default()
        })]
        /// Random square matrices of every size up to 40 (some of 8 or more for the unrolled
        /// dot products), graded over 12 decades by column, some with a repeated column
        /// (singular, or nearly so after rounding).
        #[test]
        fn the_packed_estimate_is_the_unpacked_one_on_random_matrices(
            n in 1usize..=40,
            entries in proptest::collection::vec(-1.0f64..1.0, 40 * 40),
            grade in 0.0f64..12.0,
            repeat in proptest::bool::weighted(0.2),
        ) {
            let mut m = DMatrix::from_fn(n, n, |i, j| {
                entries[i * 40 + j] * 10f64.powf(-grade * j as f64 / n as f64)
            });
            if repeat && n > 1 {
                let first = m.column(0).clone_owned();
                m.set_column(n - 1, &first);
            }
            let (packed, reference) = (condition_estimate(&m), unpacked(&m));
            proptest::prop_assert!(same(packed, reference), "{:?} vs {:?}", packed, reference);
            // The solves themselves, whose round-off the estimate sees only in part (the
            // transposed ones only pick the next unit vector).
            let lu = m.clone().lu();
            let b = DVector::from_fn(n, |i, _| entries[40 * 40 - 1 - i]);
            let bits = |v: &DVector<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let mut x = b.clone();
            lu.p().permute_rows(&mut x);
            let solved = packed::solve(lu.lu_internal().as_slice(), x.as_mut_slice());
            if let Some(reference) = lu.solve(&b) {
                proptest::prop_assert!(solved && bits(&x) == bits(&reference));
            }
            let mut x = b.clone();
            let solved = packed::solve_transposed(lu.lu_internal().as_slice(), x.as_mut_slice());
            let reference = lu
                .u()
                .tr_solve_upper_triangular(&b)
                .and_then(|w| lu.l().tr_solve_lower_triangular(&w));
            proptest::prop_assert_eq!(solved, reference.is_some());
            if let Some(reference) = reference {
                proptest::prop_assert!(bits(&x) == bits(&reference));
            }
        }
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
