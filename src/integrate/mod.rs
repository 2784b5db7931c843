//! One place that integrates the shape equations, with spindle's own lean Dormand–Prince 8(5,3)
//! stepper ([`dop853`], Hairer's DOP853): plain shots of the shape equations, shots with their
//! variational equations, and recorded shots for output.
//!
//! The stepper keeps one sample per accepted step only when recording (spindle never needs dense
//! output: every shot runs forward, from a pole or a shooting node), has no stiffness test (the
//! shape equations are not stiff away from the poles, and `ode_solvers`' test misfired on thin
//! tethers; it was always switched off) and stops a shot as soon as the state leaves the
//! physical domain (`r <= 0` or a non-finite component), which a wild Newton iterate can cause.
//! It replaces `ode_solvers`' `Dop853`, whose per-step overhead was half the cost of a
//! variational shot; `ode_solvers` stays as the reference the tests compare it with, step for
//! step (see [`dop853`]).

pub mod dop853;

use crate::model::{Parameters, State, idx, rhs};
use nalgebra::SVector;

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
    /// Whether a shot with its variational equations controls the error of its sensitivities
    /// too, or of the state alone ([`shoot_variational`]).
    pub control_sensitivities: bool,
    /// How far the last step of a shot is stretched to land on its end
    /// ([`dop853::Control::stretch`]): [`LAST_STEP_STRETCH`], or Hairer's
    /// [`dop853::HAIRER_STRETCH`] to step as `ode_solvers` does.
    pub last_step_stretch: f64,
}

/// The stretch of a shot's last step ([`IntegratorSettings::last_step_stretch`]): a step that
/// would end within `1.08` times itself of the end is stretched to land on it, where Hairer's
/// DOP853 stretches by 1 % only and otherwise takes the step and then the sliver left.
///
/// The controller proposes `h_new = 0.9 h err^(-1/8)` after a step of error `err` (in units
/// of the tolerance; `err <= 1` is accepted), which by the `h^8` law of the error estimate it
/// controls (the exponent `1/8`) predicts `0.9^8 = 0.43` for the proposed step; the same step
/// stretched by `S` is predicted at `0.43 S^8`, and `S = 0.8^(1/8) / 0.9 = 1.08` keeps that at
/// `0.8`, a fifth below acceptance (a margin chosen, not derived; the clamps on the proposal,
/// its growth limit and `h_max`, only make the prediction smaller). The step is checked like
/// any other (a rejected one is retried smaller, and the sliver is then taken as before), so
/// the accuracy is the tolerance's either way, and a sliver step costs as much as any other:
/// the Jacobians of the default solve (at `1e-4`, five steps over their two segments) each
/// took a sixth step of `0.06` after one of `0.84` stopped `7 %` short of the equator. With
/// the stretch the default solve costs 0.681M instructions instead of 0.715M
/// (`examples/profile_solve.rs`), and the plain shot the speed targets count in the same 62.0k
/// (its last step falls on the equator either way). In `spindle bench` the
/// errors moved with the steps, by up to 40 % either way (Table 1 row j at `1e-4` to `0.89` of
/// its tolerance; 26 of the 63 within ten times their tolerance instead of 29); one, row j at
/// `1e-6`, went to `1.03` times its tolerance under an estimate just within it, which
/// `crate::accuracy::HELD_SHARE` now refines (none exceeds it).
pub const LAST_STEP_STRETCH: f64 = 1.08;

impl IntegratorSettings {
    /// Settings with `rtol = atol = tolerance`.
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            rtol: tolerance,
            atol: tolerance,
            max_steps: 50_000,
            initial_step: 0.0,
            control_sensitivities: true,
            last_step_stretch: LAST_STEP_STRETCH,
        }
    }

    /// The same settings starting with a step of `h` (at most the shot's span); a chain passes
    /// each segment the step its predecessor ended with, instead of re-estimating it.
    pub fn starting_with(&self, h: f64, span: f64) -> Self {
        Self {
            initial_step: if h.is_finite() && h > 0.0 {
                h.min(span)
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
    /// The integrator gave up (too many steps, or the step size underflowed).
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
    /// The step the integrator would take next (`dop853::Outcome::next_step`).
    pub next_step: f64,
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
    /// The step the integrator would take next (`dop853::Outcome::next_step`).
    pub next_step: f64,
}

/// The stop rule of a shot: the state left the physical domain.
fn unphysical<const N: usize>(y: &SVector<f64, N>) -> bool {
    y[idx::R] <= 0.0 || !y.as_slice().iter().all(|v| v.is_finite())
}

/// A shot that reached its end.
struct Finished<const N: usize> {
    /// The state at the end.
    end: SVector<f64, N>,
    /// Right-hand-side evaluations spent.
    evaluations: u64,
    /// The step the integrator would take next.
    next_step: f64,
}

/// Runs the stepper from `s_start` to `s_end`; `keep(s, y)` sees every accepted step. The
/// error of every component is controlled, or of the state's alone without
/// [`IntegratorSettings::control_sensitivities`] (the same for a plain shot).
fn run<const N: usize>(
    field: impl Fn(&SVector<f64, N>, &Parameters) -> SVector<f64, N>,
    params: &Parameters,
    y0: SVector<f64, N>,
    s_start: f64,
    s_end: f64,
    settings: &IntegratorSettings,
    mut keep: impl FnMut(f64, &SVector<f64, N>),
) -> Result<Finished<N>, ShotError> {
    if s_end.partial_cmp(&s_start) != Some(std::cmp::Ordering::Greater) {
        return Err(ShotError::Unphysical {
            s: s_start,
            reason: "empty segment (the pole offset reaches past the first node)",
        });
    }
    let control = dop853::Control {
        rtol: settings.rtol,
        atol: settings.atol,
        h_max: s_end - s_start,
        initial_step: settings.initial_step,
        max_steps: settings.max_steps,
        controlled: if settings.control_sensitivities {
            usize::MAX
        } else {
            idx::LEN
        },
        stretch: settings.last_step_stretch,
    };
    let outcome = dop853::integrate(
        |y| field(y, params),
        s_start,
        s_end,
        y0,
        &control,
        |s, y| {
            keep(s, y);
            unphysical(y)
        },
    );
    let s_last = outcome.x;
    if let Some(failure) = outcome.failure {
        return Err(ShotError::Integrator {
            s: s_last,
            message: match failure {
                dop853::Failure::TooManySteps { n_step } => {
                    format!("more than {n_step} steps were needed")
                }
                dop853::Failure::StepSizeUnderflow => {
                    "the step size underflowed (the solution is singular there)".to_string()
                }
            },
        });
    }
    // The stop rule ends the shot early; its reason is re-derived from the last state.
    let last = &outcome.y;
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
    Ok(Finished {
        end: outcome.y,
        evaluations: outcome.evaluations,
        next_step: outcome.next_step,
    })
}

/// Integrates the shape equations from `(s_start, y0)` to `s_end`.
pub fn shoot(
    params: &Parameters,
    y0: State,
    s_start: f64,
    s_end: f64,
    settings: &IntegratorSettings,
) -> Result<Shot<State>, ShotError> {
    shoot_variational(rhs, params, y0, s_start, s_end, settings)
}

/// Integrates the shape equations with their variational equations: `field` is
/// [`crate::model::variational::extended_rhs`], or its variant without the `eta` column.
///
/// Without [`IntegratorSettings::control_sensitivities`] the step size controls the error of
/// the state alone (the first [`idx::LEN`] components), and the sensitivities are carried on
/// its steps, as CVODES does with its sensitivity error control off (`errconS = false`): the
/// shot then takes the plain shot's steps, and its state is the plain shot's. For Newton's
/// Jacobians controlling the sensitivities too only made more steps for no better Jacobian: on
/// the default shape's two segments (`cargo run --release --example jacobian_accuracy`,
/// `||J^-1 (J_acc - J)||_F` against the Jacobian at `1e-13`) at `1e-4` 64 right-hand sides and
/// `2.6e-3` against 87 and `3.0e-3`, at `1e-6` 88 and `5.6e-5` against 111 and `6.7e-5`, at
/// `1e-10` 208 and `3.8e-9` against 243 and `1.3e-8` (the sensitivities are linear in
/// themselves, driven by the state: where its steps are accurate, so are theirs). Every
/// shooting problem runs so ([`crate::shooting::ShootingProblem::integrator_at`]): the Table 1
/// walk, whose points are linearized at the finest, takes 1.69G instructions instead of 1.92G,
/// and the map's located boundaries move by at most `1.2e-9` in `nu` (the onsets `2.8e-10`;
/// the inflections, located to about `1e-8`, `9e-9`), while `validation/map/refinement.md`
/// holds them against a map at `1e-12` as before.
pub fn shoot_variational<const N: usize>(
    field: impl Fn(&SVector<f64, N>, &Parameters) -> SVector<f64, N>,
    params: &Parameters,
    y0: SVector<f64, N>,
    s_start: f64,
    s_end: f64,
    settings: &IntegratorSettings,
) -> Result<Shot<SVector<f64, N>>, ShotError> {
    let done = run(field, params, y0, s_start, s_end, settings, |_, _| {})?;
    Ok(Shot {
        end: done.end,
        rhs_evaluations: done.evaluations,
        next_step: done.next_step,
    })
}

/// The samples a recorded shot reserves room for: a segment of a solve takes 20 to 40
/// steps, so both segments of the default shape's chain fit without the vectors growing (they
/// grew a dozen times a solve).
const RECORD_CAPACITY: usize = 64;

/// Integrates the shape equations and keeps every accepted step.
pub fn record(
    params: &Parameters,
    y0: State,
    s_start: f64,
    s_end: f64,
    settings: &IntegratorSettings,
) -> Result<Path, ShotError> {
    let mut s = Vec::with_capacity(RECORD_CAPACITY);
    let mut states = Vec::with_capacity(RECORD_CAPACITY);
    s.push(s_start);
    states.push(y0);
    let done = run(rhs, params, y0, s_start, s_end, settings, |si, yi| {
        s.push(si);
        states.push(*yi);
    })?;
    Ok(Path {
        s,
        states,
        rhs_evaluations: done.evaluations,
        next_step: done.next_step,
    })
}

/// The reference the stepper is checked against: the shots as spindle ran them with
/// `ode_solvers`' `Dop853` (0.6.2) and the settings it passed (safety 0.9, beta 0, fac1 0.333,
/// fac2 6.0, `h_max` the span, sparse output, the stiffness test off).
#[cfg(test)]
mod reference {
    use super::*;
    use ode_solvers::dop_shared::{IntegrationError, SolverResult, Stats};
    use ode_solvers::{Dop853, OutputType, System};

    struct Equations<'a, const N: usize> {
        params: &'a Parameters,
        field: fn(&SVector<f64, N>, &Parameters) -> SVector<f64, N>,
    }

    impl<const N: usize> System<f64, SVector<f64, N>> for Equations<'_, N> {
        fn system(&self, _s: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
            *dy = (self.field)(y, self.params);
        }

        fn solout(&mut self, _s: f64, y: &SVector<f64, N>, _dy: &SVector<f64, N>) -> bool {
            unphysical(y)
        }
    }

    /// The samples (start and accepted steps) and the statistics, or how it gave up.
    pub type Outcome<const N: usize> = (
        SolverResult<f64, SVector<f64, N>>,
        Result<Stats, IntegrationError>,
    );

    pub fn run<const N: usize>(
        field: fn(&SVector<f64, N>, &Parameters) -> SVector<f64, N>,
        params: &Parameters,
        y0: SVector<f64, N>,
        s_start: f64,
        s_end: f64,
        settings: &IntegratorSettings,
    ) -> Outcome<N> {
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
        let stats = stepper.integrate();
        (stepper.into(), stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::variational::{extended_rhs, initial_sensitivity, pack};
    use crate::series::{OffsetRule, pole_start_value};
    use approx::assert_relative_eq;
    use ode_solvers::dop_shared::IntegrationError;

    /// Runs both steppers and checks that they agree to the last bit: every sample, the number
    /// of accepted steps and of evaluations, and how the shot ended. Returns the accepted steps.
    fn agrees_with_ode_solvers<const N: usize>(
        field: fn(&SVector<f64, N>, &Parameters) -> SVector<f64, N>,
        params: &Parameters,
        y0: SVector<f64, N>,
        (s_start, s_end): (f64, f64),
        settings: &IntegratorSettings,
    ) -> u32 {
        let (samples, stats) = reference::run(field, params, y0, s_start, s_end, settings);
        let (ref_s, ref_y) = samples.get();
        let control = dop853::Control {
            rtol: settings.rtol,
            atol: settings.atol,
            h_max: s_end - s_start,
            initial_step: settings.initial_step,
            max_steps: settings.max_steps,
            controlled: usize::MAX,
            stretch: dop853::HAIRER_STRETCH,
        };
        let (mut s, mut y) = (vec![s_start], vec![y0]);
        let lean = dop853::integrate(
            |y| field(y, params),
            s_start,
            s_end,
            y0,
            &control,
            |si, yi| {
                s.push(si);
                y.push(*yi);
                unphysical(yi)
            },
        );
        assert_eq!(&s, ref_s, "sample points");
        assert_eq!(&y, ref_y, "sample states");
        assert_eq!(lean.x, *ref_s.last().unwrap());
        assert_eq!(lean.y, *ref_y.last().unwrap());
        match stats {
            Ok(stats) => {
                assert_eq!(lean.failure, None);
                assert_eq!(lean.accepted, stats.accepted_steps, "accepted steps");
                assert_eq!(lean.rejected, stats.rejected_steps, "rejected steps");
                assert_eq!(lean.evaluations, u64::from(stats.num_eval), "evaluations");
            }
            Err(IntegrationError::MaxNumStepReached { n_step, .. }) => {
                assert_eq!(lean.failure, Some(dop853::Failure::TooManySteps { n_step }));
            }
            Err(IntegrationError::StepSizeUnderflow { .. }) => {
                assert_eq!(lean.failure, Some(dop853::Failure::StepSizeUnderflow));
            }
            Err(e) => panic!(
                "the reference failed ({e}); the lean stepper: {:?}",
                lean.failure
            ),
        }
        eprintln!(
            "N = {N}, tolerance {:e}: {} accepted, {} rejected, {} evaluations, {:?}; bit-identical",
            settings.rtol, lean.accepted, lean.rejected, lean.evaluations, lean.failure
        );
        lean.accepted
    }

    /// The converged free prolate at nu = 0.90 (as in `benches/solve.rs`): its parameters, its
    /// pole start and the equator.
    fn prolate() -> (Parameters, f64, State, f64) {
        let p = Parameters {
            eta: 0.0,
            sigma: -5.105367638721652,
            pressure: 11.345261419381458,
            c0: 0.0,
        };
        let (a, length) = (1.6303109701839156, 3.619846757803933);
        let rule = OffsetRule {
            series_order: 7,
            tolerance: 1e-11,
            fixed: None,
            s_min: 1e-7,
            s_max: 0.1,
        };
        let (s0, y0, _) = pole_start_value(a, &p, &rule);
        (p, s0, y0, 0.5 * length)
    }

    fn sphere_start(sigma: f64, s0: f64) -> State {
        let mut y0 = State::zeros();
        y0[idx::PSI] = s0;
        y0[idx::PSI_S] = 1.0;
        y0[idx::GAMMA] = 0.5 * sigma * (2.0 * s0).sin();
        y0[idx::R] = s0.sin();
        y0
    }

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
        agrees_with_ode_solvers(rhs, &sphere_params(0.0), y0, (0.0, 1.0), &settings);
        match err {
            ShotError::Unphysical { s, .. } => assert!(s > 0.2 && s < 1.0, "stopped at {s}"),
            other => panic!("unexpected {other}"),
        }
    }

    #[test]
    fn the_sphere_agrees_with_ode_solvers() {
        let p = sphere_params(2.0);
        let y0 = sphere_start(2.0, 0.1);
        for tolerance in [1e-6, 1e-10, 1e-12] {
            let settings = IntegratorSettings::with_tolerance(tolerance);
            let steps = agrees_with_ode_solvers(rhs, &p, y0, (0.1, 2.5), &settings);
            assert!(steps > 3, "{steps} steps at {tolerance:e}");
            // A given first step (a chain's segments pass theirs on).
            let given = settings.starting_with(0.05, 2.4);
            agrees_with_ode_solvers(rhs, &p, y0, (0.1, 2.5), &given);
        }
    }

    #[test]
    fn the_prolate_agrees_with_ode_solvers() {
        let (p, s0, y0, equator) = prolate();
        let ext = pack(&y0, &initial_sensitivity());
        for tolerance in [1e-6, 1e-10] {
            let settings = IntegratorSettings::with_tolerance(tolerance);
            agrees_with_ode_solvers(rhs, &p, y0, (s0, equator), &settings);
            let steps = agrees_with_ode_solvers(extended_rhs, &p, ext, (s0, equator), &settings);
            assert!(steps > 5, "{steps} variational steps at {tolerance:e}");
        }
        // A wrong pressure: the contour turns back to the axis, where the step size underflows.
        let wild = Parameters {
            pressure: 40.0,
            ..p
        };
        let settings = IntegratorSettings::with_tolerance(1e-10);
        agrees_with_ode_solvers(extended_rhs, &wild, ext, (s0, 3.0 * equator), &settings);
        assert!(shoot_variational(extended_rhs, &wild, ext, s0, 3.0 * equator, &settings).is_err());
    }

    #[test]
    fn the_public_shots_agree_with_ode_solvers() {
        let (p, s0, y0, equator) = prolate();
        let settings = IntegratorSettings {
            last_step_stretch: dop853::HAIRER_STRETCH,
            ..IntegratorSettings::with_tolerance(1e-10)
        };
        let (samples, stats) = reference::run(rhs, &p, y0, s0, equator, &settings);
        let evaluations = u64::from(stats.unwrap().num_eval);
        let shot = shoot(&p, y0, s0, equator, &settings).unwrap();
        assert_eq!(shot.end, *samples.get().1.last().unwrap());
        assert_eq!(shot.rhs_evaluations, evaluations);
        let path = record(&p, y0, s0, equator, &settings).unwrap();
        assert_eq!(&path.s, samples.get().0);
        assert_eq!(&path.states, samples.get().1);
        assert_eq!(path.rhs_evaluations, evaluations);
    }

    #[test]
    fn a_last_step_a_little_short_of_the_end_is_stretched_to_it() {
        // A first step of 0.02 from the pole start (Hairer's guess there is 0.025) towards an
        // end 1.05 steps away: DOP853 takes it and then a sliver of 0.001; stretched by up to
        // `LAST_STEP_STRETCH`, the one step lands on the end, to the same state.
        let (p, s0, y0, _) = prolate();
        let h = 0.02;
        let end = s0 + 1.05 * h;
        let stretched = IntegratorSettings::with_tolerance(1e-10).starting_with(h, end - s0);
        let hairer = IntegratorSettings {
            last_step_stretch: dop853::HAIRER_STRETCH,
            ..stretched
        };
        let one = record(&p, y0, s0, end, &stretched).unwrap();
        let two = record(&p, y0, s0, end, &hairer).unwrap();
        assert_eq!(one.s, [s0, end]);
        assert_eq!(two.s.len(), 3);
        assert_eq!(two.s[1], s0 + h);
        assert_eq!(one.rhs_evaluations + 12, two.rhs_evaluations);
        let (a, b) = (one.states.last().unwrap(), two.states.last().unwrap());
        for i in 0..idx::LEN {
            assert_relative_eq!(a[i], b[i], epsilon = 1e-10, max_relative = 1e-10);
        }
    }

    /// `y' = y` from `0` with a first step of `0.1` towards `end` (backwards for a negative
    /// end), stretched by up to `stretch`: the accepted points and the step it would take next.
    fn exponential(end: f64, stretch: f64, h_max: f64) -> (Vec<f64>, f64) {
        let control = dop853::Control {
            rtol: 1e-6,
            atol: 1e-6,
            h_max,
            initial_step: 0.1 * end.signum(),
            max_steps: 100,
            controlled: usize::MAX,
            stretch,
        };
        let mut xs = vec![0.0];
        let out = dop853::integrate(
            |y: &SVector<f64, 1>| *y,
            0.0,
            end,
            SVector::<f64, 1>::new(1.0),
            &control,
            |x, _| {
                xs.push(x);
                false
            },
        );
        assert_eq!(out.failure, None);
        (xs, out.next_step)
    }

    #[test]
    fn the_stretch_lands_on_the_end_within_its_factor_only() {
        // The first step, 0.1, is accepted at error far below 1 (its proposal grows by the
        // controller's limit), so the end is the only thing that cuts or stretches it.
        let (one, next) = exponential(0.105, 1.08, 1.0);
        assert_eq!(one, [0.0, 0.105]);
        // The step the next segment would start with is the controller's, not the stretched.
        assert!(next > 0.105, "{next}");
        // Backwards alike.
        assert_eq!(exponential(-0.105, 1.08, 1.0).0, [0.0, -0.105]);
        // Beyond the factor: the step, then the rest.
        let (two, _) = exponential(0.109, 1.08, 1.0);
        assert_eq!(two.len(), 3);
        assert_eq!(two[1], 0.1);
        assert_eq!(*two.last().unwrap(), 0.109);
        // Past `h_max` by at most the factor (documented), and never below a factor of 1 (a
        // NaN is 1).
        assert_eq!(exponential(0.105, 1.08, 0.1).0, [0.0, 0.105]);
        for stretch in [0.9, f64::NAN] {
            let (points, _) = exponential(0.095, stretch, 1.0);
            assert_eq!(points, [0.0, 0.095]);
        }
    }

    #[test]
    fn too_many_steps_are_reported() {
        let (p, s0, y0, equator) = prolate();
        let settings = IntegratorSettings {
            max_steps: 5,
            last_step_stretch: dop853::HAIRER_STRETCH,
            ..IntegratorSettings::with_tolerance(1e-10)
        };
        let (samples, stats) = reference::run(rhs, &p, y0, s0, equator, &settings);
        assert!(stats.is_err());
        let err = shoot(&p, y0, s0, equator, &settings).unwrap_err();
        assert_eq!(
            err,
            ShotError::Integrator {
                s: *samples.get().0.last().unwrap(),
                message: "more than 5 steps were needed".to_string(),
            }
        );
    }
}
