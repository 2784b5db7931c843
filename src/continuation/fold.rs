//! Folds: where a quantity turns along the branch.
//!
//! A fold in a quantity `q` (the parameter itself, or the reduced volume, height or force
//! where the scene leaves them free) is a point where `dq/ds`, its derivative along the branch,
//! changes sign. At every point `dq/ds = grad q . t` with `t` the unit tangent: for an unknown
//! `q` that is an entry of `t`; for the reduced volume and the height, the gradient of the
//! quadrature ([`crate::shooting::residual::measure`]) from the segment derivatives the point's
//! linearization already carries. A sign change between two points brackets a fold, and
//! [`locate`] finds it: regula falsi with the Illinois modification on `sigma`, the
//! pseudo-arclength from the first point, each trial a corrected point on the branch with its
//! own tangent. It stops when `sigma` no longer moves (to `1e-10` of the step) or `dq/ds` is
//! at round-off.

use crate::root::bracket::{Stop, illinois};
use crate::scene::{Parameter, Quantity};
use crate::shooting::{Constraint, Integrated, Layout, ShootingProblem, Unknown};
use nalgebra::DVector;
use serde::Serialize;

/// A quantity watched for folds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Monitored {
    /// The continuation parameter.
    Parameter(Parameter),
    /// The reduced volume, where the scene leaves it free.
    ReducedVolume,
    /// The height, where the scene leaves it free.
    Height,
    /// The pole force, where the scene leaves it free.
    Force,
}

impl Monitored {
    /// The quantity's key in outputs (`"in"` of a fold).
    pub fn key(self) -> &'static str {
        match self {
            Monitored::Parameter(p) => p.key(),
            Monitored::ReducedVolume => Quantity::ReducedVolume.key(),
            Monitored::Height => Quantity::Height.key(),
            Monitored::Force => Quantity::Force.key(),
        }
    }
}

/// The quantities a branch of `layout` (continued in `parameter`) watches: the parameter, and
/// each of reduced volume, height and force that the layout neither fixes nor continues in.
pub fn monitored(layout: &Layout, parameter: Parameter) -> Vec<Monitored> {
    let mut watched = vec![Monitored::Parameter(parameter)];
    let free = |q: Quantity| parameter != Parameter::Fixed(q);
    if free(Quantity::ReducedVolume) && layout.fixed.reduced_volume.is_none() {
        watched.push(Monitored::ReducedVolume);
    }
    if free(Quantity::Height) && layout.fixed.height.is_none() {
        watched.push(Monitored::Height);
    }
    if free(Quantity::Force) && layout.fixed.eta.is_none() {
        watched.push(Monitored::Force);
    }
    watched
}

/// A monitored quantity at a point: its value and its derivative along the branch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// Which quantity.
    pub quantity: Monitored,
    /// Its value.
    pub value: f64,
    /// `dq/ds` along the unit tangent.
    pub slope: f64,
}

/// Reads `watched` at a point of `problem` from its chains integrated with derivatives and
/// its unit `tangent`.
pub fn read(
    problem: &ShootingProblem,
    integrated: &Integrated,
    tangent: &DVector<f64>,
    watched: &[Monitored],
) -> Vec<Reading> {
    let layout = &problem.layout;
    let y = layout.encode(&integrated.point);
    let last = y.len() - 1;
    watched
        .iter()
        .map(|&quantity| {
            let entry = |col: usize| (y[col], tangent[col]);
            let (value, slope) = match quantity {
                Monitored::Parameter(_) => entry(last),
                Monitored::Force => {
                    let col = layout.column(Unknown::Eta).expect("eta is free");
                    let (eta, slope) = entry(col);
                    (crate::conventions::force_from_eta(eta), slope)
                }
                Monitored::ReducedVolume | Monitored::Height => {
                    let measure = if quantity == Monitored::ReducedVolume {
                        Constraint::ReducedVolume
                    } else {
                        Constraint::Height
                    };
                    let (value, gradient) = problem.measure(integrated, measure);
                    let gradient = gradient.expect("chains with derivatives");
                    (value, gradient.dot(tangent))
                }
            };
            Reading {
                quantity,
                value,
                slope,
            }
        })
        .collect()
}

/// The quantities whose slope changes sign from `before` to `after` (readings of the same
/// watched list), or vanishes exactly at `after` (a fold on the point itself, which the next
/// step, starting from a zero slope, would not see).
pub fn turning(before: &[Reading], after: &[Reading]) -> Vec<Monitored> {
    before
        .iter()
        .zip(after)
        .filter(|(a, b)| a.slope * b.slope < 0.0 || (b.slope == 0.0 && a.slope != 0.0))
        .map(|(a, _)| a.quantity)
        .collect()
}

/// Where `slope(sigma)` vanishes in `(0, h)`, given its values `g0` at 0 and `gh` at `h` of
/// opposite signs: the `sigma` found, and the width of the last bracket (0 when the slope
/// itself fell to `noise`, the accuracy it is computed to, or to `1e-13` of the larger end
/// value), by [`illinois`] until the bracket is `1e-10` of the step. `slope` evaluates a
/// trial point; an error ends the search.
pub fn locate<E>(
    slope: impl FnMut(f64) -> Result<f64, E>,
    (g0, gh): (f64, f64),
    h: f64,
    noise: f64,
) -> Result<(f64, f64), E> {
    let stop = Stop {
        residual: noise.max(1e-13 * g0.abs().max(gh.abs())),
        width: 1e-10 * h,
        evaluations: 60,
    };
    illinois(slope, (0.0, g0), (h, gh), stop)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_finds_a_simple_root_to_the_bracket_limit() {
        // A smooth slope with a root at 0.0371 in (0, 0.1), evaluated only inside.
        let root = 0.0371;
        let mut evaluations = 0;
        let f = |s: f64| (s - root) * (1.0 + 3.0 * s) + 2.0 * (s - root).powi(3);
        let (sigma, width) = locate(
            |s| {
                evaluations += 1;
                assert!(s > 0.0 && s < 0.1);
                Ok::<f64, ()>(f(s))
            },
            (f(0.0), f(0.1)),
            0.1,
            0.0,
        )
        .unwrap();
        assert!((sigma - root).abs() < 1e-11, "{sigma}");
        assert!(width <= 1e-10);
        assert!(evaluations <= 12, "{evaluations} evaluations");
        // With a noise floor it stops as soon as the slope is within it.
        let (sigma, width) = locate(|s| Ok::<f64, ()>(f(s)), (f(0.0), f(0.1)), 0.1, 1e-4).unwrap();
        assert_eq!(width, 0.0);
        assert!(f(sigma).abs() <= 1e-4);
    }

    #[test]
    fn a_slope_zero_at_the_end_is_a_fold_at_the_end() {
        let (sigma, width) = locate(|_| Err::<f64, ()>(()), (1.0, 0.0), 0.3, 0.0).unwrap();
        assert_eq!((sigma, width), (0.3, 0.0));
    }

    #[test]
    fn an_error_ends_the_search() {
        let result = locate(|_| Err::<f64, &str>("no"), (1.0, -1.0), 1.0, 0.0);
        assert_eq!(result, Err("no"));
    }

    #[test]
    fn turning_needs_a_sign_change() {
        let r = |q, slope| Reading {
            quantity: q,
            value: 0.0,
            slope,
        };
        let before = [
            r(Monitored::ReducedVolume, 0.5),
            r(Monitored::Height, -0.2),
            r(Monitored::Force, 0.1),
        ];
        let after = [
            r(Monitored::ReducedVolume, -0.1),
            r(Monitored::Height, -0.3),
            r(Monitored::Force, 0.0),
        ];
        // A slope that falls to zero exactly at the end is a fold there; one that starts at
        // zero was counted by the step before.
        assert_eq!(
            turning(&before, &after),
            [Monitored::ReducedVolume, Monitored::Force]
        );
        assert_eq!(turning(&after, &before), [Monitored::ReducedVolume]);
        assert_eq!(
            Monitored::Parameter(Parameter::SpontaneousCurvature).key(),
            "spontaneous_curvature"
        );
        assert_eq!(Monitored::Force.key(), "force");
    }
}
