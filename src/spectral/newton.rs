//! A damped Newton iteration with nalgebra's dense LU on the collocation system. Its own,
//! not [`crate::root`]'s: the spectral solver shares no numerics with the shooting code.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// How a Newton iteration ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// `max |F| <= tolerance`, or no damped step reduces `max |F|` any more while it is
    /// at most `floor_tolerance` (the round-off floor of the collocation).
    Converged,
    /// The iteration limit was reached.
    MaxIterations,
    /// No step of length `2^-k`, `k <= 30`, reduced `max |F|`.
    LineSearchFailed,
    /// The LU factorisation found the Jacobian singular.
    SingularJacobian,
    /// The residual or an unknown became non-finite.
    NotFinite,
}

/// Stopping rules.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NewtonSettings {
    /// Converged when `max |F| <= tolerance`.
    pub tolerance: f64,
    /// Also converged when no damped step reduces `max |F|` and it is at most this: the
    /// residual of collocated fourth derivatives cannot fall below round-off times `N^4`.
    pub floor_tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

/// What the iteration did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// Newton steps taken.
    pub iterations: usize,
    /// `max |F|` at the last iterate.
    pub residual: f64,
    /// `max |dx|` of the last step.
    pub last_step: f64,
    /// `max |F|` at the start and after every step.
    pub residual_history: Vec<f64>,
    /// The last iterate.
    #[serde(skip)]
    pub x: DVector<f64>,
}

/// Runs Newton from `x0` on `system`, which returns `(F, J)`.
pub fn solve(
    mut x: DVector<f64>,
    settings: &NewtonSettings,
    system: impl Fn(&DVector<f64>) -> (DVector<f64>, DMatrix<f64>),
) -> Outcome {
    let norm = |f: &DVector<f64>| {
        if f.iter().all(|v| v.is_finite()) {
            f.amax()
        } else {
            f64::INFINITY
        }
    };
    let (mut f, mut j) = system(&x);
    let mut residual = norm(&f);
    let mut history = vec![residual];
    let mut last_step = f64::INFINITY;
    let finish = |status, iterations, residual, last_step, history, x| Outcome {
        status,
        iterations,
        residual,
        last_step,
        residual_history: history,
        x,
    };
    if !residual.is_finite() {
        return finish(Status::NotFinite, 0, residual, last_step, history, x);
    }
    for iteration in 0..settings.max_iterations {
        if residual <= settings.tolerance {
            return finish(
                Status::Converged,
                iteration,
                residual,
                last_step,
                history,
                x,
            );
        }
        let dx = j.clone().lu().solve(&(-&f));
        let Some(dx) = dx.filter(|dx| dx.iter().all(|v| v.is_finite())) else {
            return finish(
                Status::SingularJacobian,
                iteration,
                residual,
                last_step,
                history,
                x,
            );
        };
        let step = dx.amax();
        let mut lambda = 1.0;
        let mut accepted = None;
        for _ in 0..=30 {
            let trial = &x + &dx * lambda;
            let (ft, jt) = system(&trial);
            let rt = norm(&ft);
            if rt < residual {
                accepted = Some((trial, ft, jt, rt));
                break;
            }
            lambda *= 0.5;
        }
        let Some((xt, ft, jt, rt)) = accepted else {
            let status = if residual <= settings.floor_tolerance {
                Status::Converged
            } else {
                Status::LineSearchFailed
            };
            return finish(status, iteration, residual, step, history, x);
        };
        // At the round-off floor a step that does not halve the residual is round-off
        // moving it: the iteration has converged as far as the floor lets it.
        let stalled = residual <= settings.floor_tolerance && rt > 0.5 * residual;
        x = xt;
        f = ft;
        j = jt;
        residual = rt;
        last_step = step * lambda;
        history.push(residual);
        if stalled {
            return finish(
                Status::Converged,
                iteration + 1,
                residual,
                last_step,
                history,
                x,
            );
        }
    }
    let status = if residual <= settings.tolerance.max(settings.floor_tolerance) {
        Status::Converged
    } else {
        Status::MaxIterations
    };
    finish(
        status,
        settings.max_iterations,
        residual,
        last_step,
        history,
        x,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> NewtonSettings {
        NewtonSettings {
            tolerance: 1e-13,
            floor_tolerance: 1e-13,
            max_iterations: 30,
        }
    }

    #[test]
    fn newton_finds_a_root_quadratically() {
        // x^2 = 2, y = x^3: from (1, 1) to (sqrt 2, 2 sqrt 2) in a handful of steps.
        let out = solve(DVector::from_vec(vec![1.0, 1.0]), &settings(), |x| {
            let f = DVector::from_vec(vec![x[0] * x[0] - 2.0, x[1] - x[0].powi(3)]);
            let j = DMatrix::from_row_slice(2, 2, &[2.0 * x[0], 0.0, -3.0 * x[0] * x[0], 1.0]);
            (f, j)
        });
        assert_eq!(out.status, Status::Converged);
        assert!((out.x[0] - 2f64.sqrt()).abs() < 1e-14);
        assert!(out.iterations <= 7, "{}", out.iterations);
    }

    #[test]
    fn a_singular_jacobian_and_a_rootless_system_are_statuses() {
        let singular = solve(DVector::from_vec(vec![1.0]), &settings(), |x| {
            (
                DVector::from_vec(vec![x[0] * 0.0 + 1.0]),
                DMatrix::zeros(1, 1),
            )
        });
        assert_eq!(singular.status, Status::SingularJacobian);
        // x^2 + 1 = 0 has no real root: the line search fails at the minimum x = 0.
        let rootless = solve(DVector::from_vec(vec![0.5]), &settings(), |x| {
            (
                DVector::from_vec(vec![x[0] * x[0] + 1.0]),
                DMatrix::from_element(1, 1, 2.0 * x[0]),
            )
        });
        assert_ne!(rootless.status, Status::Converged);
        assert!(rootless.residual >= 1.0);
    }
}
