//! One place that drives `ode_solvers`' Dop853 (explicit Runge–Kutta 8(5,3)): plain shots of
//! the shape equations, shots with their variational equations, and recorded shots for output.
//!
//! Dop853 is run with sparse output (one sample per accepted step; its dense output misbehaves
//! when integrating backwards, and spindle never needs it: every shot runs forward, from a pole
//! or a shooting node), its stiffness test disabled (the shape equations are not stiff away from
//! the poles, and the test misfires on thin tethers) and a stop hook that ends a shot as soon as
//! the state leaves the physical domain (`r <= 0` or a non-finite component), which a wild
//! Newton iterate can cause.

use crate::model::variational::{Extended, extended_rhs};
use crate::model::{Parameters, State, idx, rhs};
use nalgebra::SVector;
use ode_solvers::dop_shared::{IntegrationError, SolverResult};
use ode_solvers::{Dop853, OutputType, System};

/// Tolerances and limits of one shot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegratorSettings {
    /// Relative tolerance of the step control.
    pub rtol: f64,
    /// Absolute tolerance of the step control.
    pub atol: f64,
    /// Largest number of steps before a shot is abandoned.
    pub max_steps: u32,
    /// First step size to try; 0 lets Dop853 estimate it.
    pub initial_step: f64,
}

impl IntegratorSettings {
    /// Settings with `rtol = atol = tolerance`.
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            rtol: tolerance,
            atol: tolerance,
            max_steps: 50_000,
            initial_step: 0.0,
        }
    }

    /// The same settings starting with a step of `h` (at most half the shot); a chain passes
    /// each segment the step its predecessor ended with, instead of re-estimating it.
    pub fn starting_with(&self, h: f64, span: f64) -> Self {
        Self {
            initial_step: if h.is_finite() && h > 0.0 {
                h.min(0.5 * span)
            } else {
                0.0
            },
            ..*self
        }
    }
}

/// Why a shot did not reach its end.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ShotError {
    /// The state left the physical domain.
    #[error("the contour left the physical domain at s = {} ({reason})", arclength(*s))]
    Unphysical {
        /// Arclength at which the shot stopped.
        s: f64,
        /// What was wrong.
        reason: &'static str,
    },
    /// Dop853 gave up.
    #[error("the integrator stopped at s = {}: {message}", arclength(*s))]
    Integrator {
        /// Arclength at which the shot stopped.
        s: f64,
        /// The integrator's message.
        message: String,
    },
}

/// An arclength for messages: six decimals, or three significant digits close to a pole.
fn arclength(s: f64) -> String {
    if s.abs() >= 1e-3 || s == 0.0 {
        format!("{s:.6}")
    } else {
        format!("{s:.3e}")
    }
}

/// The result of a shot.
#[derive(Clone, Debug)]
pub struct Shot<V> {
    /// The state at the end.
    pub end: V,
    /// Right-hand-side evaluations spent.
    pub rhs_evaluations: u64,
    /// The last full step (the final one is cut to land on the end).
    pub last_step: f64,
}

/// A recorded shot: one sample per accepted step, start and end included.
#[derive(Clone, Debug)]
pub struct Path {
    /// Arclengths of the samples.
    pub s: Vec<f64>,
    /// States at the samples.
    pub states: Vec<State>,
    /// Right-hand-side evaluations spent.
    pub rhs_evaluations: u64,
}

/// The shape equations as an `ode_solvers` system, with a stop hook for unphysical states.
struct Equations<'a, const N: usize> {
    params: &'a Parameters,
    field: fn(&SVector<f64, N>, &Parameters) -> SVector<f64, N>,
}

impl<const N: usize> System<f64, SVector<f64, N>> for Equations<'_, N> {
    fn system(&self, _s: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        *dy = (self.field)(y, self.params);
    }

    fn solout(&mut self, _s: f64, y: &SVector<f64, N>, _dy: &SVector<f64, N>) -> bool {
        y[idx::R] <= 0.0 || !y.iter().all(|v| v.is_finite())
    }
}

/// The accepted-step samples of a finished shot.
type Samples<const N: usize> = SolverResult<f64, SVector<f64, N>>;

/// Runs Dop853 from `s_start` to `s_end`; returns the accepted-step samples.
fn run<const N: usize>(
    field: fn(&SVector<f64, N>, &Parameters) -> SVector<f64, N>,
    params: &Parameters,
    y0: SVector<f64, N>,
    s_start: f64,
    s_end: f64,
    settings: &IntegratorSettings,
) -> Result<(Samples<N>, u64), ShotError> {
    if s_end.partial_cmp(&s_start) != Some(std::cmp::Ordering::Greater) {
        return Err(ShotError::Unphysical {
            s: s_start,
            reason: "empty segment (the pole offset reaches past the first node)",
        });
    }
    let mut stepper = Dop853::from_param(
        Equations { params, field },
        s_start,
        s_end,
        0.0,
        y0,
        settings.rtol,
        settings.atol,
        0.9,
        0.0,
        0.333,
        6.0,
        s_end - s_start,
        settings.initial_step,
        settings.max_steps,
        u32::MAX,
        OutputType::Sparse,
    );
    let outcome = stepper.integrate();
    let samples: Samples<N> = stepper.into();
    let (s, y) = samples.get();
    let s_last = s.last().copied().unwrap_or(s_start);
    let stats = outcome.map_err(|e| ShotError::Integrator {
        s: s_last,
        message: match e {
            IntegrationError::MaxNumStepReached { n_step, .. } => {
                format!("more than {n_step} steps were needed")
            }
            IntegrationError::StepSizeUnderflow { .. } => {
                "the step size underflowed (the solution is singular there)".to_string()
            }
            IntegrationError::StiffnessDetected { .. } => "the problem became stiff".to_string(),
        },
    })?;
    // The stop hook ends the shot early; its reason is re-derived from the last sample.
    let last = y.last().ok_or(ShotError::Unphysical {
        s: s_start,
        reason: "no accepted step",
    })?;
    if !last.iter().all(|v| v.is_finite()) {
        return Err(ShotError::Unphysical {
            s: s_last,
            reason: "non-finite state",
        });
    }
    if last[idx::R] <= 0.0 {
        return Err(ShotError::Unphysical {
            s: s_last,
            reason: "r <= 0 before the end of the segment",
        });
    }
    if (s_last - s_end).abs() > 1e-12 * s_end.abs().max(1.0) {
        return Err(ShotError::Unphysical {
            s: s_last,
            reason: "stopped before the end of the segment",
        });
    }
    Ok((samples, u64::from(stats.num_eval)))
}

/// The step before the last (which is cut to land on the end), or the only step.
fn last_full_step(s: &[f64]) -> f64 {
    match s.len() {
        0 | 1 => 0.0,
        2 => s[1] - s[0],
        n => (s[n - 2] - s[n - 3]).max(s[n - 1] - s[n - 2]),
    }
}

/// Integrates the shape equations from `(s_start, y0)` to `s_end`.
pub fn shoot(
    params: &Parameters,
    y0: State,
    s_start: f64,
    s_end: f64,
    settings: &IntegratorSettings,
) -> Result<Shot<State>, ShotError> {
    let (samples, evals) = run(rhs, params, y0, s_start, s_end, settings)?;
    Ok(Shot {
        end: *samples.get().1.last().expect("a finished shot has samples"),
        rhs_evaluations: evals,
        last_step: last_full_step(samples.get().0),
    })
}

/// Integrates the shape equations with their variational equations.
pub fn shoot_variational(
    params: &Parameters,
    y0: Extended,
    s_start: f64,
    s_end: f64,
    settings: &IntegratorSettings,
) -> Result<Shot<Extended>, ShotError> {
    let (samples, evals) = run(extended_rhs, params, y0, s_start, s_end, settings)?;
    Ok(Shot {
        end: *samples.get().1.last().expect("a finished shot has samples"),
        rhs_evaluations: evals,
        last_step: last_full_step(samples.get().0),
    })
}

/// Integrates the shape equations and keeps every accepted step.
pub fn record(
    params: &Parameters,
    y0: State,
    s_start: f64,
    s_end: f64,
    settings: &IntegratorSettings,
) -> Result<Path, ShotError> {
    let (samples, evals) = run(rhs, params, y0, s_start, s_end, settings)?;
    let (s, states) = samples.get();
    Ok(Path {
        s: s.clone(),
        states: states.clone(),
        rhs_evaluations: evals,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sphere_params(sigma: f64) -> Parameters {
        Parameters {
            eta: 0.0,
            sigma,
            pressure: -2.0 * sigma,
            c0: 0.0,
        }
    }

    #[test]
    fn sphere_is_integrated_to_round_off() {
        let sigma = 2.0;
        let s0 = 0.1;
        let mut y0 = State::zeros();
        y0[idx::PSI] = s0;
        y0[idx::PSI_S] = 1.0;
        y0[idx::GAMMA] = 0.5 * sigma * (2.0 * s0).sin();
        y0[idx::R] = s0.sin();
        let settings = IntegratorSettings::with_tolerance(1e-12);
        let shot = shoot(&sphere_params(sigma), y0, s0, 2.5, &settings).unwrap();
        assert_relative_eq!(shot.end[idx::PSI], 2.5, epsilon = 1e-11);
        assert_relative_eq!(shot.end[idx::R], 2.5f64.sin(), epsilon = 1e-11);
        assert_relative_eq!(shot.end[idx::Z], 2.5f64.cos() - s0.cos(), epsilon = 1e-11);
        assert!(shot.rhs_evaluations > 0);
    }

    #[test]
    fn leaving_the_domain_is_reported() {
        // psi = pi is an exact solution with r = 0.2 - s: the shot crosses the axis at s = 0.2
        // and must stop there with an error rather than return a state with r < 0.
        let mut y0 = State::zeros();
        y0[idx::PSI] = std::f64::consts::PI;
        y0[idx::R] = 0.2;
        let settings = IntegratorSettings::with_tolerance(1e-10);
        let err = shoot(&sphere_params(0.0), y0, 0.0, 1.0, &settings).unwrap_err();
        match err {
            ShotError::Unphysical { s, .. } => assert!(s > 0.2 && s < 1.0, "stopped at {s}"),
            other => panic!("unexpected {other}"),
        }
    }
}
