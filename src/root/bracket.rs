//! A scalar root in a bracket: regula falsi with the Illinois modification.
//!
//! Regula falsi keeps a bracket `[a, b]` with `f(a)` and `f(b)` of opposite signs and takes
//! the secant's zero as the next point. Alone it converges linearly, one end staying put;
//! Illinois halves the value kept at an end that stayed twice in a row, so both ends close
//! in, superlinearly (order about 1.44). A secant zero outside the open bracket, which
//! rounding alone can make, is replaced by the midpoint.
//!
//! The one implementation for every bracketed scalar root in spindle: a spheroid start
//! matched to a measure ([`crate::guess::Spheroid::matching`]), and a fold or class
//! boundary located along a branch ([`crate::continuation::fold::locate`]), where each
//! evaluation is a corrected point and can fail.

/// When [`illinois`] stops.
#[derive(Clone, Copy, Debug)]
pub struct Stop {
    /// A point with `|f|` at most this is the root.
    pub residual: f64,
    /// A bracket at most this wide is closed.
    pub width: f64,
    /// At most this many evaluations inside the bracket.
    pub evaluations: usize,
}

/// The root of `f` between `(a, f(a))` and `(b, f(b))`, whose values have opposite signs
/// (or one is zero), with `a < b`: the point of least `|f|` evaluated, and the width of the
/// last bracket (0 when a value met [`Stop::residual`]). An error of `f` ends the search.
pub fn illinois<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
    stop: Stop,
) -> Result<(f64, f64), E> {
    if fb == 0.0 {
        return Ok((b, 0.0));
    }
    if fa == 0.0 {
        return Ok((a, 0.0));
    }
    let mut best = if fa.abs() < fb.abs() {
        (a, fa)
    } else {
        (b, fb)
    };
    // Which end moved last: +1 for a, -1 for b.
    let mut side = 0i8;
    for _ in 0..stop.evaluations {
        let c = (a * fb - b * fa) / (fb - fa);
        let c = if c > a && c < b { c } else { 0.5 * (a + b) };
        let fc = f(c)?;
        if fc.abs() < best.1.abs() {
            best = (c, fc);
        }
        if fc.abs() <= stop.residual {
            return Ok((c, 0.0));
        }
        if fc * fb > 0.0 {
            (b, fb) = (c, fc);
            if side == -1 {
                // The same end kept twice: halve the stale value (Illinois).
                fa *= 0.5;
            }
            side = -1;
        } else {
            (a, fa) = (c, fc);
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
        if b - a <= stop.width {
            break;
        }
    }
    Ok((best.0, b - a))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    fn exact(f: impl Fn(f64) -> f64) -> impl FnMut(f64) -> Result<f64, Infallible> {
        move |x| Ok(f(x))
    }

    #[test]
    fn a_smooth_root_superlinearly_from_either_orientation() {
        let stop = Stop {
            residual: 0.0,
            width: 1e-15,
            evaluations: 60,
        };
        for sign in [1.0, -1.0] {
            let f = |x: f64| sign * (x.exp() - 2.0);
            let mut calls = 0;
            let (x, _) = illinois(
                |x| {
                    calls += 1;
                    exact(f)(x)
                },
                (0.0, f(0.0)),
                (3.0, f(3.0)),
                stop,
            )
            .unwrap();
            assert!((x - 2f64.ln()).abs() < 1e-15, "{x}");
            assert!(calls <= 15, "{calls} evaluations");
        }
    }

    #[test]
    fn an_end_at_a_zero_is_the_root_and_an_error_ends_the_search() {
        let stop = Stop {
            residual: 0.0,
            width: 0.0,
            evaluations: 60,
        };
        assert_eq!(
            illinois(exact(|x| x), (0.0, 0.0), (1.0, 1.0), stop),
            Ok((0.0, 0.0))
        );
        assert_eq!(
            illinois(exact(|x| x - 1.0), (0.0, -1.0), (1.0, 0.0), stop),
            Ok((1.0, 0.0))
        );
        let failed = illinois(|_| Err("no"), (0.0, -1.0), (1.0, 1.0), stop);
        assert_eq!(failed, Err("no"));
    }

    #[test]
    fn a_residual_within_the_stop_ends_at_once() {
        let stop = Stop {
            residual: 0.4,
            width: 0.0,
            evaluations: 60,
        };
        // The first secant point of x^3 - 1/2 on [0, 1] is 0.5, where |f| = 0.375.
        let f = |x: f64| x.powi(3) - 0.5;
        let (x, width) = illinois(exact(f), (0.0, f(0.0)), (1.0, f(1.0)), stop).unwrap();
        assert_eq!((x, width), (0.5, 0.0));
    }
}
