//! What `spindle pole` reports about each pole of a solved shape: the local series, its error
//! against the integrated solution, the near-pole fits of `H` and `c1`, and the profile of
//! `H`, `c1` and `r_sss` against `s`.
//!
//! The pole of slope `a` with multipliers `(eta, Sigma, P)` ([`super::pole_of`]) has one local
//! solution; the solved shape is that solution near its pole. The *reference* is it integrated
//! from an offset `s0 <= 1e-5` (the series at [`MAX_SERIES_ORDER`] there, its truncation far
//! below round-off) with relative tolerance `1e-13`, and sampled on [`error_grid`],
//! `s = 1, 2, 5 x 10^-4 .. 10^-1`. The series kept through `s^K` in `psi` (paper Eqs.
//! `eq tilt sol local s=0`, `eq local coeffs r`; [`crate::series::pole`]) misses it by its
//! first dropped term, `s^m` times a polynomial in `ln s` of degree `j`: `m = K + 2` for `psi`
//! and `gamma`, `K + 1` for `psi_s` (so `K + 1` for `psi / s`, `psi_s` and `gamma / s`, the
//! quantities of [`PoleExpansion::truncation_estimate`]), `K + 3` for `z` and `K + 4` for `r`
//! (whose `s^(K+2)` term needs only the kept terms of `psi`); `j = 0` when `eta = 0`, and `j`
//! grows with `m` when not (`K = 1`: `s^3 ln^2 s` in `psi`, `s^3 ln^3 s` in `gamma`). The
//! observed order between two grid points is the slope of `log error` against `log s`; the
//! expected one is the same slope of that first dropped term (read off the expansion at
//! [`MAX_SERIES_ORDER`]), about `m + j ln(ln s_2 / ln s_1) / ln(s_2 / s_1)`, a little below
//! `m` when logarithms are present. Errors within [`floor`] of the reference's own error are marked and
//! given no order.
//!
//! The curvatures near a pole ([`crate::conventions`], [`crate::model::principal_curvatures`]):
//!
//! ```text
//!   c1 = -psi_s       = -(a - eta/2) + (eta/2) ln s + O(s^2 ln^2 s)
//!   c2 = -sin psi / r = -a           + (eta/2) ln s + O(s^2 ln^2 s)
//!   H  = -(c1 + c2)/2 = a - eta/4    - (eta/2) ln s + O(s^2 ln^2 s)
//! ```
//!
//! The series values are read off the expansion (`psi_s` at `s^0`, `psi / s` at `s^0`);
//! the fitted ones come from [`super::fit_log`] on the reference sampled as [`super::samples`]
//! does for the force fit. `r_s = cos psi`, `r_ss = -sin psi psi_s` and
//! `r_sss = -cos psi psi_s^2 - sin psi psi_ss` (the quantity of the paper's figure
//! `fig: Numerical convergence`). From the series, with `L = ln s`,
//!
//! ```text
//!   r_sss = -psi_s^2 - psi psi_ss + ... = -(a - eta/2 - (eta/2) L)^2 + (eta/2)(a - (eta/2) L)
//!           + O(s^2 ln^4 s):
//! ```
//!
//! `-a^2` at a force-free pole, and diverging like `-(eta^2/4) ln^2 s` at a pole with a force.

use super::{PoleSamples, fit_log, fit_range, pole_of, samples};
use crate::integrate::{IntegratorSettings, ShotError, shoot};
use crate::model::{Parameters, State, idx, mean_curvature, principal_curvatures, rhs};
use crate::observables::Shape;
use crate::scene::Symmetry;
use crate::series::logseries::MAX_LOG;
use crate::series::pole::MAX_SERIES_ORDER;
use crate::series::{LogSeries, OffsetRule, PoleExpansion, expand, pole_start_value};

/// The state components the error table compares, with their names.
pub const COMPONENTS: [(&str, usize); 5] = [
    ("psi", idx::PSI),
    ("psi_s", idx::PSI_S),
    ("gamma", idx::GAMMA),
    ("r", idx::R),
    ("z", idx::Z),
];

/// Relative tolerance of the reference integration.
pub const REFERENCE_TOLERANCE: f64 = 1e-13;

/// The error table's arclengths: `1, 2, 5 x 10^k` for `k = -4 .. -2`, and `10^-1`.
pub fn error_grid() -> Vec<f64> {
    let mut s: Vec<f64> = (-4..-1)
        .flat_map(|k| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(k)))
        .collect();
    s.push(0.1);
    s
}

/// The reference's own error at a component of size `value`: `100` times its tolerance,
/// relative (the reference accumulates about ten steps' worth over the grid).
pub fn floor(value: f64) -> f64 {
    100.0 * REFERENCE_TOLERANCE * value.abs()
}

/// One pole of a solved shape, analysed.
#[derive(Clone, Debug)]
pub struct PoleReport {
    /// `"north"` or `"south"` (the south pole in its own arclength from that pole).
    pub pole: &'static str,
    /// The pole slope, the coefficient of `s` in `psi`.
    pub a: f64,
    /// The pole's multipliers (`eta`, `sigma`, `pressure`) and `c0`.
    pub params: Parameters,
    /// The series order of the solve.
    pub series_order: usize,
    /// Every non-zero coefficient of the solve's expansion (round-off, see [`significant`],
    /// as zero).
    pub coefficients: Vec<Coefficient>,
    /// The error of the series at order [`ErrorTable::order`] against the reference.
    pub errors: ErrorTable,
    /// The fits of `H` and of `c1`, in that order.
    pub fits: [LogFit; 2],
    /// `H`, `c1` and `r_sss` of the reference on a dense grid.
    pub profile: Profile,
}

/// The coefficient of `s^k (ln s)^j` in each of `psi`, `gamma`, `r` and `z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficient {
    /// Power of `s`.
    pub k: usize,
    /// Power of `ln s`.
    pub j: usize,
    /// The coefficients in `psi`, `gamma`, `r`, `z - z(pole)`.
    pub values: [f64; 4],
}

/// The series against the reference on [`error_grid`].
#[derive(Clone, Debug)]
pub struct ErrorTable {
    /// The series order `K` (odd) whose error is tabulated.
    pub order: usize,
    /// The arclengths.
    pub s: Vec<f64>,
    /// `|series - reference|` per arclength, per [`COMPONENTS`].
    pub error: Vec<[f64; 5]>,
    /// Whether the error is within [`floor`] of the reference (no order is read from it).
    pub at_floor: Vec<[bool; 5]>,
    /// The observed order between each arclength and the one before (none for the first, or
    /// where either error is at the floor).
    pub observed: Vec<[Option<f64>; 5]>,
    /// The first dropped term's slope over the same intervals.
    pub expected: Vec<[Option<f64>; 5]>,
    /// The first dropped term, `(m, j)` of `s^m (ln s)^j`, per component.
    pub leading: [Option<(usize, usize)>; 5],
}

impl ErrorTable {
    /// The largest `|observed - expected|` over the intervals where both exist and `s <= s_max`.
    pub fn worst_order_gap(&self, s_max: f64) -> Option<f64> {
        let mut worst: Option<f64> = None;
        for (i, (o, e)) in self.observed.iter().zip(&self.expected).enumerate() {
            if self.s[i] > s_max {
                continue;
            }
            for c in 0..COMPONENTS.len() {
                if let (Some(o), Some(e)) = (o[c], e[c]) {
                    let gap = (o - e).abs();
                    worst = Some(worst.map_or(gap, |w: f64| w.max(gap)));
                }
            }
        }
        worst
    }
}

/// A near-pole fit of a curvature against its series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogFit {
    /// `"H"` or `"c1"`.
    pub quantity: &'static str,
    /// The fitted coefficient of `ln s`.
    pub fitted_log: f64,
    /// The series' coefficient of `ln s`.
    pub series_log: f64,
    /// The fitted constant.
    pub fitted_constant: f64,
    /// The series' constant.
    pub series_constant: f64,
    /// The fitted range `[s_first, s_last]`.
    pub range: (f64, f64),
    /// The largest misfit over the samples.
    pub misfit: f64,
}

/// The reference's curvatures and `r_sss` against `s`.
#[derive(Clone, Debug, Default)]
pub struct Profile {
    /// Arclengths from the pole, log-spaced from `1e-4` to `1e-1`.
    pub s: Vec<f64>,
    /// Mean curvature.
    pub h: Vec<f64>,
    /// Meridional curvature `c1 = -psi_s`.
    pub c1: Vec<f64>,
    /// `r_sss = -cos psi psi_s^2 - sin psi psi_ss`.
    pub r_sss: Vec<f64>,
}

/// Points of [`Profile`].
pub const PROFILE_POINTS: usize = 61;

/// `r_sss` at a state (module documentation).
pub fn r_sss(y: &State, p: &Parameters) -> f64 {
    let psi_ss = rhs(y, p)[idx::PSI_S];
    let (sn, cs) = y[idx::PSI].sin_cos();
    -cs * y[idx::PSI_S].powi(2) - sn * psi_ss
}

/// The reference (module documentation) at the increasing arclengths `s`.
pub fn reference(a: f64, p: &Parameters, s: &[f64]) -> Result<Vec<State>, ShotError> {
    let rule = OffsetRule {
        series_order: MAX_SERIES_ORDER,
        tolerance: 1e-16,
        fixed: None,
        s_min: 1e-8,
        s_max: (s[0] / 10.0).min(1e-5),
    };
    let (mut at, mut y, _) = pole_start_value(a, p, &rule);
    let settings = IntegratorSettings {
        rtol: REFERENCE_TOLERANCE,
        atol: 1e-30,
        ..IntegratorSettings::with_tolerance(REFERENCE_TOLERANCE)
    };
    let mut out = Vec::with_capacity(s.len());
    for &t in s {
        if t > at {
            y = shoot(p, y, at, t, &settings)?.end;
            at = t;
        }
        out.push(y);
    }
    Ok(out)
}

/// Whether `value`, a coefficient of `s^k` in (or a change to) `series`, is more than the
/// round-off of the cancelling terms that make up such coefficients: `1e-13` of the largest
/// coefficient of `s^k` in `series` (the `s^k ln^k s` coefficients of `psi` cancel exactly,
/// to `1e-16`).
pub fn significant(series: &LogSeries<f64>, k: usize, value: f64) -> bool {
    let scale = (0..=MAX_LOG)
        .map(|j| series.coeff(k, j).abs())
        .fold(0.0, f64::max);
    value.abs() > 1e-13 * scale
}

/// The components of [`COMPONENTS`] of one expansion.
fn series_of(e: &PoleExpansion<f64>) -> [&LogSeries<f64>; 5] {
    [&e.psi, &e.psi_s, &e.gamma, &e.r, &e.z]
}

/// The error table of the series at `order` (odd, at most [`MAX_SERIES_ORDER`]) for the pole
/// of slope `a` with parameters `p`.
pub fn error_table(a: f64, p: &Parameters, order: usize) -> Result<ErrorTable, ShotError> {
    let s = error_grid();
    let refs = reference(a, p, &s)?;
    let e = expand(a, p.eta, p.sigma, p.pressure, p.c0, order);
    let full = expand(a, p.eta, p.sigma, p.pressure, p.c0, MAX_SERIES_ORDER);
    let (series, full_series) = (series_of(&e), series_of(&full));
    // The first dropped term: the lowest power at which the full expansion differs.
    let mut leading = [None; 5];
    for c in 0..5 {
        let (lo, hi) = (series[c], full_series[c]);
        leading[c] = (0..=hi.order()).find_map(|k| {
            (0..=MAX_LOG)
                .rev()
                .find(|&j| significant(hi, k, hi.coeff(k, j) - lo.coeff(k, j)))
                .map(|j| (k, j))
        });
    }
    let dropped = |c: usize, t: f64| -> Option<f64> {
        let (m, _) = leading[c]?;
        let d = full_series[c].eval_term(m, t) - series[c].eval_term(m, t);
        Some(d.abs())
    };
    let mut table = ErrorTable {
        order,
        s: s.clone(),
        error: Vec::new(),
        at_floor: Vec::new(),
        observed: Vec::new(),
        expected: Vec::new(),
        leading,
    };
    for (i, (&t, y)) in s.iter().zip(&refs).enumerate() {
        let mut err = [0.0; 5];
        let mut low = [false; 5];
        for (c, &(_, k)) in COMPONENTS.iter().enumerate() {
            err[c] = (series[c].eval(t) - y[k]).abs();
            low[c] = err[c] <= floor(y[k]);
        }
        let mut observed = [None; 5];
        let mut expected = [None; 5];
        if i > 0 {
            let t0 = s[i - 1];
            let span = (t / t0).ln();
            for c in 0..5 {
                if !low[c] && !table.at_floor[i - 1][c] {
                    observed[c] = Some((err[c] / table.error[i - 1][c]).ln() / span);
                }
                if let (Some(d0), Some(d1)) = (dropped(c, t0), dropped(c, t)) {
                    expected[c] = Some((d1 / d0).ln() / span).filter(|v| v.is_finite());
                }
            }
        }
        table.error.push(err);
        table.at_floor.push(low);
        table.observed.push(observed);
        table.expected.push(expected);
    }
    Ok(table)
}

/// The series values of `(constant, ln s coefficient)` of `H` and `c1` (module
/// documentation), from the expansion.
pub fn series_curvatures(e: &PoleExpansion<f64>) -> [(f64, f64); 2] {
    let c1 = (-e.psi_s.coeff(0, 0), -e.psi_s.coeff(0, 1));
    let c2 = (-e.psi.coeff(1, 0), -e.psi.coeff(1, 1));
    let h = (-(c1.0 + c2.0) / 2.0, -(c1.1 + c2.1) / 2.0);
    [h, c1]
}

/// Fits `H` and `c1` on `samples` and sets them beside the series' values.
pub fn fits(samples: &PoleSamples, e: &PoleExpansion<f64>) -> [LogFit; 2] {
    let series = series_curvatures(e);
    let h: Vec<f64> = samples.states.iter().map(mean_curvature).collect();
    let c1: Vec<f64> = samples
        .states
        .iter()
        .map(|y| principal_curvatures(y).0)
        .collect();
    let range = (samples.s[0], samples.s[samples.s.len() - 1]);
    let one = |quantity, values: &[f64], (constant, log): (f64, f64)| {
        let (c, misfit) = fit_log(&samples.s, values);
        LogFit {
            quantity,
            fitted_log: c[1],
            series_log: log,
            fitted_constant: c[0],
            series_constant: constant,
            range,
            misfit,
        }
    };
    [one("H", &h, series[0]), one("c1", &c1, series[1])]
}

/// `H`, `c1` and `r_sss` of the reference at [`PROFILE_POINTS`] log-spaced arclengths.
pub fn profile(a: f64, p: &Parameters) -> Result<Profile, ShotError> {
    let n = PROFILE_POINTS;
    let s: Vec<f64> = (0..n)
        .map(|i| 10f64.powf(-4.0 + 3.0 * i as f64 / (n - 1) as f64))
        .collect();
    let states = reference(a, p, &s)?;
    Ok(Profile {
        h: states.iter().map(mean_curvature).collect(),
        c1: states.iter().map(|y| principal_curvatures(y).0).collect(),
        r_sss: states.iter().map(|y| r_sss(y, p)).collect(),
        s,
    })
}

/// The report of the pole of slope `a` with parameters `p`, for a solve at `series_order`,
/// with the error table at `error_order`.
pub fn analyse(
    pole: &'static str,
    a: f64,
    p: &Parameters,
    series_order: usize,
    error_order: usize,
) -> Result<PoleReport, ShotError> {
    let e = expand(a, p.eta, p.sigma, p.pressure, p.c0, series_order);
    let s = series_of(&e);
    let (psi, gamma, r, z) = (s[0], s[2], s[3], s[4]);
    let mut coefficients = Vec::new();
    for k in 0..=e.psi.order().max(r.order()).max(z.order()) {
        for j in 0..=k {
            let values = [psi, gamma, r, z].map(|x| {
                let v = x.coeff(k, j);
                if significant(x, k, v) { v } else { 0.0 }
            });
            if values.iter().any(|v| *v != 0.0) {
                coefficients.push(Coefficient { k, j, values });
            }
        }
    }
    let near = samples(a, p, fit_range(a, p), 40)?;
    Ok(PoleReport {
        pole,
        a,
        params: *p,
        series_order,
        coefficients,
        errors: error_table(a, p, error_order)?,
        fits: fits(&near, &e),
        profile: profile(a, p)?,
    })
}

/// The reports of a solved shape's poles: the north pole, and the south pole too when the
/// shape has no mirror symmetry.
pub fn poles_of(
    shape: &Shape,
    symmetry: Symmetry,
    c0: f64,
    series_order: usize,
    error_order: usize,
) -> Result<Vec<PoleReport>, ShotError> {
    let o = &shape.observables;
    let mut which = vec![("north", false)];
    if symmetry == Symmetry::None {
        which.push(("south", true));
    }
    which
        .into_iter()
        .map(|(name, south)| {
            let (a, p) = pole_of(o, c0, south);
            analyse(name, a, &p, series_order, error_order)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(eta: f64) -> Parameters {
        Parameters {
            eta,
            sigma: 4.0,
            pressure: -6.0,
            c0: 0.0,
        }
    }

    #[test]
    fn the_error_shows_the_order_of_the_first_dropped_term() {
        // A local solution with and without a force: where the error is above the
        // reference's floor and s <= 1e-2, the observed order is the first dropped term's
        // own slope to 0.1 (the next term is s^2 smaller), and that term is s^(K+2) in psi,
        // s^(K+1) in psi_s, s^(K+2) in gamma, s^(K+4) in r and s^(K+3) in z.
        for eta in [0.0, 3.0] {
            for order in [1, 3] {
                let t = error_table(1.2, &params(eta), order).unwrap();
                let powers = t.leading.map(|l| l.map(|l| l.0));
                let expected = [order + 2, order + 1, order + 2, order + 4, order + 3];
                assert_eq!(powers, expected.map(Some), "{t:?}");
                // Logarithms exactly when there is a force.
                assert_eq!(t.leading[0].map(|l| l.1 > 0), Some(eta != 0.0));
                let gap = t.worst_order_gap(1e-2).expect("some orders");
                assert!(gap < 0.1, "eta {eta}, order {order}: gap {gap}: {t:?}");
            }
        }
    }

    #[test]
    fn the_fits_recover_the_series_log_coefficients() {
        for eta in [0.0, 3.0, -1.5] {
            let p = params(eta);
            let e = expand(1.2, eta, p.sigma, p.pressure, 0.0, MAX_SERIES_ORDER);
            let [h, c1] = series_curvatures(&e);
            // The module documentation's closed forms.
            assert!((h.1 + eta / 2.0).abs() < 1e-15 && (c1.1 - eta / 2.0).abs() < 1e-15);
            assert!((h.0 - (1.2 - eta / 4.0)).abs() < 1e-14);
            let near = samples(1.2, &p, fit_range(1.2, &p), 40).unwrap();
            for f in fits(&near, &e) {
                assert!(
                    (f.fitted_log - f.series_log).abs() < 1e-7 * (1.0 + eta.abs()),
                    "{f:?}"
                );
            }
        }
    }

    #[test]
    fn r_sss_tends_to_minus_a_squared_at_a_force_free_pole() {
        let pr = profile(1.2, &params(0.0)).unwrap();
        assert!((pr.r_sss[0] + 1.44).abs() < 1e-6, "{}", pr.r_sss[0]);
    }
}
