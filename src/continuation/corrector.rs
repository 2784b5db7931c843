//! The corrector: Newton on the shooting system closed by one more row, started from a
//! predictor with the Jacobian of the last point on the branch.
//!
//! The shooting residual `F(y)` of a layout with a parameter has `n` rows for `n + 1`
//! unknowns. One [`Condition`] closes it:
//!
//! * **arclength** (Keller's pseudo-arclength): `<t_k, y - y_k> - sigma = 0`, the point at
//!   pseudo-arclength `sigma` along the tangent `t_k` of the point `y_k` (a step, or a trial
//!   point while a fold is being located). Through a fold in the parameter this row stays
//!   regular where fixing the parameter would not;
//! * **value**: `(lambda - v) / (1 + |v|) = 0`, the point where the parameter is exactly `v`
//!   (a stop value, the target, or a point solved again on a finer mesh).
//!
//! Newton runs with chord steps ([`crate::root::NewtonSettings::chord_contraction`]): the
//! first steps reuse the last point's Jacobian bordered by the new row, and a fresh Jacobian
//! is taken only when they stop contracting, so a step from a good predictor costs a few
//! residuals.

use super::predictor::Metric;
use crate::root::{self, Counts, Equations, Linearization, NewtonSettings, Start, StartJacobian};
use crate::shooting::ShootingProblem;
use nalgebra::{DMatrix, DVector};

/// The row that closes the shooting system.
#[derive(Clone, Debug)]
pub enum Condition {
    /// `<t, y - from> = sigma`, with `row = W t`.
    Arclength {
        /// The point the arclength is measured from.
        from: DVector<f64>,
        /// `W t`: the tangent lowered by the metric.
        row: DVector<f64>,
        /// The pseudo-arclength.
        sigma: f64,
    },
    /// `lambda = value`, scaled by `1 + |value|`.
    Value {
        /// The parameter's value.
        value: f64,
    },
}

impl Condition {
    /// The pseudo-arclength condition `sigma` along the unit tangent `t` of `from`.
    pub fn arclength(from: &DVector<f64>, t: &DVector<f64>, metric: &Metric, sigma: f64) -> Self {
        Condition::Arclength {
            from: from.clone(),
            row: metric.lower(t),
            sigma,
        }
    }

    fn value_at(&self, y: &DVector<f64>) -> f64 {
        match self {
            Condition::Arclength { from, row, sigma } => row.dot(&(y - from)) - sigma,
            Condition::Value { value } => (y[y.len() - 1] - value) / (1.0 + value.abs()),
        }
    }

    fn gradient(&self, m: usize) -> DVector<f64> {
        match self {
            Condition::Arclength { row, .. } => row.clone(),
            Condition::Value { value } => {
                let mut g = DVector::zeros(m);
                g[m - 1] = 1.0 / (1.0 + value.abs());
                g
            }
        }
    }

    /// `[J; gradient^T]`: a shooting Jacobian bordered by this row.
    pub fn border(&self, jacobian: &DMatrix<f64>) -> DMatrix<f64> {
        let (n, m) = jacobian.shape();
        let mut bordered = jacobian.clone().insert_row(n, 0.0);
        bordered.row_mut(n).copy_from(&self.gradient(m).transpose());
        bordered
    }
}

/// The shooting residual closed by a condition: a square system for [`root::solve`].
struct Closed<'a> {
    problem: &'a ShootingProblem,
    condition: &'a Condition,
}

impl Equations for Closed<'_> {
    fn finest(&self) -> f64 {
        self.problem.integrator.rtol
    }

    fn residual(&self, y: &DVector<f64>, accuracy: f64) -> Result<(DVector<f64>, u64), String> {
        let e = self
            .problem
            .evaluate(y, accuracy, false)
            .map_err(|e| e.to_string())?;
        let n = e.residual.len();
        Ok((
            e.residual.insert_row(n, self.condition.value_at(y)),
            e.rhs_evaluations,
        ))
    }

    fn linearize(&self, y: &DVector<f64>, accuracy: f64) -> Result<(Linearization, u64), String> {
        let e = self
            .problem
            .evaluate(y, accuracy, true)
            .map_err(|e| e.to_string())?;
        let n = e.residual.len();
        let jacobian = e.jacobian.expect("asked for");
        Ok((
            Linearization {
                residual: e.residual.insert_row(n, self.condition.value_at(y)),
                jacobian: self.condition.border(&jacobian),
            },
            e.rhs_evaluations,
        ))
    }
}

/// A corrected point.
#[derive(Clone, Debug)]
pub struct Corrected {
    /// The point on the branch.
    pub y: DVector<f64>,
    /// Newton iterations it took.
    pub iterations: u64,
    /// `max |F|` at the predictor and after each iteration.
    pub residuals: Vec<f64>,
    /// The evaluations made.
    pub counts: Counts,
}

/// A corrector that did not converge: why, and what it cost.
#[derive(Clone, Debug)]
pub struct Failed {
    /// Newton's stop reason and last failure, for messages.
    pub reason: String,
    /// The evaluations made.
    pub counts: Counts,
}

/// Newton's settings for a corrector at `tolerance`: chord steps while they contract to a
/// quarter. A chord corrector converges linearly, so it stops just below the tolerance.
pub fn settings(tolerance: f64) -> NewtonSettings {
    NewtonSettings {
        chord_contraction: 0.25,
        ..NewtonSettings::with_tolerance(tolerance)
    }
}

/// Newton's settings for a point whose values are reported (a stop, the target): a fresh
/// Jacobian after the first step, so that the convergence ends quadratic.
pub fn exact_settings(tolerance: f64) -> NewtonSettings {
    NewtonSettings::with_tolerance(tolerance)
}

/// Polishes a corrected point `y` whose shooting residual `residual` and Jacobian `jacobian`
/// were just taken there at the finest accuracy: Newton steps on the closed system towards a
/// hundredth of `tolerance` (at most two, stopping at the integrator's noise), as the last
/// quadratic step of a solve lands far below its tolerance. A converged residual only bounds
/// the error by the conditioning times the tolerance; a reported point (a stop, the target)
/// should be as good as a solve of its scene. Returns the better point and what it cost.
pub fn polish(
    problem: &ShootingProblem,
    condition: &Condition,
    y: &DVector<f64>,
    (residual, jacobian): (&DVector<f64>, &DMatrix<f64>),
    tolerance: f64,
) -> (DVector<f64>, Counts) {
    let closed = Closed { problem, condition };
    let n = residual.len();
    let linearization = Linearization {
        residual: residual.clone().insert_row(n, condition.value_at(y)),
        jacobian: condition.border(jacobian),
    };
    let before = linearization.residual.amax();
    let start = Start {
        x: y.clone(),
        jacobian: Some(StartJacobian::AtStart(
            linearization,
            problem.integrator.rtol,
        )),
    };
    let outcome = root::solve(
        &closed,
        start,
        NewtonSettings::with_tolerance(0.01 * tolerance),
        2,
    );
    let better = outcome.residual < before;
    (if better { outcome.x } else { y.clone() }, outcome.counts)
}

/// Corrects `predictor` onto the branch of `problem` under `condition`, starting with the
/// shooting Jacobian `jacobian` of a nearby point (`n x (n + 1)`).
pub fn correct(
    problem: &ShootingProblem,
    condition: &Condition,
    predictor: DVector<f64>,
    jacobian: &DMatrix<f64>,
    settings: NewtonSettings,
    max_iterations: u64,
) -> Result<Corrected, Failed> {
    let closed = Closed { problem, condition };
    let start = Start {
        x: predictor,
        jacobian: Some(StartJacobian::nearby(condition.border(jacobian))),
    };
    let outcome = root::solve(&closed, start, settings, max_iterations);
    if outcome.converged() {
        Ok(Corrected {
            y: outcome.x,
            iterations: outcome.iterations,
            residuals: outcome.residual_history,
            counts: outcome.counts,
        })
    } else {
        let reason = match &outcome.last_failure {
            Some(failure) => format!("{} ({failure})", outcome.stop.describe()),
            None => format!(
                "{} at residual {:.3e}",
                outcome.stop.describe(),
                outcome.residual
            ),
        };
        Err(Failed {
            reason,
            counts: outcome.counts,
        })
    }
}
