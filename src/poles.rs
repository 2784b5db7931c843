//! The shape near a pole from the integrated equations, and the pole force read off it.
//!
//! Near a pole the mean curvature of a shape with pole force `eta` is
//! `2H = 2a - eta ln s - eta/2 + O(s^2 ln^2 s)` ([`crate::conventions`]), so
//! `H_s r -> -eta/2` and the tensile force is `F = -4 pi kappa (H_s r)_pole`, i.e.
//! `force = -2 B` for the coefficient `B` of `ln s` in `H`. [`fit_force`] measures `B` on the
//! integrated solution: the equations are integrated from a pole start at a small offset (the
//! series at a truncation of `1e-13`), sampled at 40 log-spaced arclengths from four offsets
//! out to `s_1` (`0.02`, or less where the pole's curvature scale is shorter), and
//! `H = A + B L + s^2 (c_0 + c_1 L + c_2 L^2) + s^4 (c_3 + c_4 L + c_5 L^2)`, `L = ln s`, is
//! fitted by least squares. The samples span two decades of integration away from the series
//! start; the fit recovers the force to `1e-6` of `eta` on the paper's thinnest tether and
//! `1e-8` or better on the other rows (`spindle validate`).

use crate::integrate::{IntegratorSettings, ShotError, shoot};
use crate::model::{Parameters, State, mean_curvature};
use crate::series::{OffsetRule, pole_start_value};
use nalgebra::{DMatrix, DVector};

pub mod report;

/// Samples of the integrated state near a pole, in the pole's own arclength.
#[derive(Clone, Debug)]
pub struct PoleSamples {
    /// Arclengths from the pole.
    pub s: Vec<f64>,
    /// The states there.
    pub states: Vec<State>,
}

/// The pole offset rule for samples out to `s_end`: a truncation of `1e-13`, far below a
/// solve's, and an offset at most `s_end / 400`, so that the samples from four offsets out
/// span at least two decades of integration.
fn tight_rule(s_end: f64) -> OffsetRule {
    OffsetRule {
        series_order: crate::series::pole::MAX_SERIES_ORDER,
        tolerance: 1e-13,
        fixed: None,
        s_min: 1e-7,
        s_max: s_end / 400.0,
    }
}

/// The arclength out to which a pole with slope `a` and parameters `p` is sampled: `0.02`,
/// or half the shortest length its curvature, force, tension or pressure sets.
pub fn fit_range(a: f64, p: &Parameters) -> f64 {
    let scale = [
        1.0,
        a.abs(),
        p.eta.abs(),
        p.sigma.abs().sqrt(),
        p.pressure.abs().cbrt(),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    (0.5 / scale).min(0.02)
}

/// Integrates from the pole of slope `a` with parameters `p` and samples the state at `n`
/// log-spaced arclengths from four pole offsets out to `s_end`.
pub fn samples(a: f64, p: &Parameters, s_end: f64, n: usize) -> Result<PoleSamples, ShotError> {
    let (s0, mut y, _) = pole_start_value(a, p, &tight_rule(s_end));
    let settings = IntegratorSettings::with_tolerance(1e-13);
    let first = 4.0 * s0;
    let mut s = s0;
    let mut out = PoleSamples {
        s: Vec::with_capacity(n),
        states: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = (first.ln() + (s_end.ln() - first.ln()) * k as f64 / (n - 1).max(1) as f64).exp();
        if t > s * (1.0 + 1e-9) {
            y = shoot(p, y, s, t, &settings)?.end;
            s = t;
        }
        out.s.push(s);
        out.states.push(y);
    }
    Ok(out)
}

/// The fit of the mean curvature near a pole.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceFit {
    /// The force, `-2 B`.
    pub force: f64,
    /// `B`, the coefficient of `ln s` in `H`.
    pub log_coefficient: f64,
    /// The fitted range `[s_first, s_last]`.
    pub range: (f64, f64),
    /// The largest misfit of `H` over the samples.
    pub misfit: f64,
}

/// Fits `H = A + B ln s + s^2 (...) + s^4 (...)` to `samples` (module documentation).
pub fn fit(samples: &PoleSamples) -> ForceFit {
    let h: Vec<f64> = samples.states.iter().map(mean_curvature).collect();
    let (c, misfit) = fit_log(&samples.s, &h);
    ForceFit {
        force: -2.0 * c[1],
        log_coefficient: c[1],
        range: (samples.s[0], samples.s[samples.s.len() - 1]),
        misfit,
    }
}

/// Least squares of `2H = A - eta ln t + B t^2` over `(t, H)` pairs a distance `t` from a
/// pole: the leading terms of the mean curvature there (README, "Conventions"), the fit a
/// contour known only at points allows. `(A, eta)`; `None` with fewer than three points or
/// no solution. (For a solved shape, [`fit`] carries the series' further terms.)
pub fn curvature_fit(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    if points.len() < 3 {
        return None;
    }
    let a = DMatrix::from_fn(points.len(), 3, |i, k| match k {
        0 => 1.0,
        1 => -points[i].0.ln(),
        _ => points[i].0 * points[i].0,
    });
    let b = DVector::from_fn(points.len(), |i, _| 2.0 * points[i].1);
    let c = a.svd(true, true).solve(&b, 1e-14).ok()?;
    (c[0].is_finite() && c[1].is_finite()).then_some((c[0], c[1]))
}

/// Least squares of `values` at arclengths `s` on the basis of the module documentation,
/// `1, L, s^2 (1, L, L^2), s^4 (1, L, L^2)` with `L = ln s`: the eight coefficients in that
/// order, and the largest misfit.
pub fn fit_log(s: &[f64], values: &[f64]) -> ([f64; 8], f64) {
    let basis = |s: f64| {
        let l = s.ln();
        let (s2, s4) = (s * s, s.powi(4));
        [1.0, l, s2, s2 * l, s2 * l * l, s4, s4 * l, s4 * l * l]
    };
    let m = s.len();
    let a = DMatrix::from_fn(m, 8, |i, j| basis(s[i])[j]);
    let h = DVector::from_column_slice(values);
    let c = a
        .clone()
        .svd(true, true)
        .solve(&h, 1e-15)
        .unwrap_or_else(|_| DVector::zeros(8));
    let misfit = (&a * &c - &h).amax();
    let mut out = [0.0; 8];
    out.copy_from_slice(c.as_slice());
    (out, misfit)
}

/// The force at the pole of slope `a` with parameters `p`, fitted on the integrated solution.
pub fn fit_force(a: f64, p: &Parameters) -> Result<ForceFit, ShotError> {
    Ok(fit(&samples(a, p, fit_range(a, p), 40)?))
}

/// The pole parameters of a solved shape's north pole, or its south pole in that pole's own
/// frame (the same `eta`; the south chain's tension carries the split, zero at a solution).
pub fn pole_of(o: &crate::observables::Observables, c0: f64, south: bool) -> (f64, Parameters) {
    let a = if south {
        o.pole_slope_south.unwrap_or(o.pole_slope)
    } else {
        o.pole_slope
    };
    let sigma = o.tension
        + if south {
            o.tension_split.unwrap_or(0.0)
        } else {
            0.0
        };
    (
        a,
        Parameters {
            eta: o.eta,
            sigma,
            pressure: o.pressure,
            c0,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_the_force_of_a_pole_series_solution() {
        // Any pole slope and multipliers give a local solution; the fit on its integration
        // recovers eta, for a pull and a push.
        for eta in [3.0, -1.5] {
            let p = Parameters {
                eta,
                sigma: 4.0,
                pressure: -6.0,
                c0: 0.0,
            };
            let f = fit_force(1.2, &p).unwrap();
            assert!((f.force - eta).abs() < 1e-7 * (1.0 + eta.abs()), "{f:?}");
            assert!(f.range.0 < f.range.1 && f.range.1 <= 0.02);
        }
        // No pole force: the log coefficient vanishes.
        let p = Parameters {
            eta: 0.0,
            sigma: -5.0,
            pressure: 11.0,
            c0: 0.0,
        };
        assert!(fit_force(1.6, &p).unwrap().force.abs() < 1e-8);
    }
}
