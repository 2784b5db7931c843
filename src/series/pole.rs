//! The local expansion of the shape equations at a pole, with the `s ln s` terms a point force
//! brings, and the choice of the offset `s0` at which integration starts.
//!
//! # Derivation
//! Near the north pole (`s -> 0`, `r ~ s`, `psi -> 0`) write `rho = r/s = 1 + O(s^2)`.
//! Multiplying the `psi` equation ([`crate::model::rhs`], paper Eq. `eq JulicherSeifert 1`
//! with this crate's sign of `eta`, see [`crate::conventions`]) by `s^2` gives
//!
//! ```text
//!   s^2 psi_ss + s psi_s - psi
//!     = [sin psi cos psi - psi]/rho^2 + psi (1/rho^2 - 1) + s psi_s (1 - s cos psi / r)
//!       + (P/2) s^2 r cos psi + s gamma sin psi / rho - eta s cos psi / rho.            (1)
//! ```
//!
//! The operator on the left, `Lpole = s^2 d^2/ds^2 + s d/ds - 1`, maps `s^k (ln s)^j` to
//! `s^k [(k^2 - 1) L^j + 2 k j L^(j-1) + j (j-1) L^(j-2)]` (`L = ln s`). For `k = 1` it is
//! resonant: `s` is a free homogeneous solution (its coefficient is the pole slope `a`), and the
//! forcing `-eta s` from the last term of (1) is met by the particular solution
//! `-(eta/2) s ln s` (paper Eq. `eq tilt sol local s=0`). For `k >= 3` the map is triangular in
//! `j` and is inverted from the highest power of `L` down.
//!
//! The right side of (1) is cubic in small quantities, so one pass of
//! `psi <- a s + Lpole^{-1}[rhs(psi, gamma, r)]`, with `r = int cos psi` and
//! `gamma = int gamma_s` (paper Eq. `eq JulicherSeifert 2 C0`) computed from the current `psi`,
//! gains two orders of `s`. Starting from `psi = a s - (eta/2) s ln s` (exact through `s^2`),
//! `n` passes give `psi` exact through `s^(2n+2)`. The bookkeeping of which orders are exact is
//! done by [`LogSeries`] itself, so every derived series (`psi_s`, `gamma`, `r`, `z` and the
//! quadratures of area, volume and energy) carries its own honest accuracy.
//!
//! The first terms, checked in the tests against the ODE residual and the Hamiltonian:
//!
//! ```text
//!   psi   = a s - (eta/2) s ln s + O(s^3 ln^2 s)
//!   gamma = s [Sigma + C0^2/2 - C0 a - (eta/2)(a + eta/4)] + s ln s [eta^2/4 + C0 eta/2] + ...
//!   r     = s - (eta^2/24) s^3 ln^2 s + eta (a/6 + eta/36) s^3 ln s
//!             - (a^2/6 + a eta/18 + eta^2/108) s^3 + ...
//!   z - h = (eta/4) s^2 ln s - (a/2 + eta/8) s^2 + ...
//! ```
//!
//! The paper's `r3 = -a/6 - ...` (Eq. `eq local coeffs r`) lacks a power of `a`, and its
//! spontaneous-curvature coefficients (Eqs. `eq gamma_0 C0`, `eq gamma_1`) drop the
//! `-C0 psi~/r` term of its own Eq. `eq Gamma asymptotic C0`: with `C0 != 0` they leave an
//! `O(1)` residual in the `gamma` equation. No rescaling of `psi` is needed: the expansion above
//! keeps `C0` explicitly, and its parity (odd powers of `s` in `psi`, `gamma`, `r`; even in `z`)
//! holds for any `C0`.

use super::logseries::{
    LogSeries, MAX_LOG, MAX_ORDER, cos_coefficient, sin_coefficient,
    sin_cos_minus_identity_coefficient,
};
use super::power::expand_power;
use super::scalar::{Dual, Scalar};
use crate::model::{Parameters, State, idx};
use nalgebra::SMatrix;
use std::f64::consts::PI;

/// Highest odd power of `s` kept in `psi` that the storage supports.
pub const MAX_SERIES_ORDER: usize = MAX_ORDER - 4;

/// The expansion of every state component about a pole.
#[derive(Clone, Copy, Debug)]
pub struct PoleExpansion<T: Scalar> {
    /// Tilt angle.
    pub psi: LogSeries<T>,
    /// Its arclength derivative.
    pub psi_s: LogSeries<T>,
    /// The multiplier function `gamma` (zero at the pole, so that the Hamiltonian vanishes).
    pub gamma: LogSeries<T>,
    /// Distance from the axis.
    pub r: LogSeries<T>,
    /// Height relative to the pole, `z - z(pole)`.
    pub z: LogSeries<T>,
    /// Area swept from the pole, `int 2 pi r ds`.
    pub area: LogSeries<T>,
    /// Volume swept from the pole, `int pi r^2 sin psi ds`.
    pub volume: LogSeries<T>,
    /// Reduced bending energy swept from the pole, `(1/8) int r (psi_s + sin psi / r - C0)^2 ds`.
    pub energy: LogSeries<T>,
    /// Highest power of `s` kept in `psi` (odd).
    pub series_order: usize,
}

/// Expands the pole of a shape with pole slope `a` (the coefficient of `s` in `psi`) and
/// multipliers `eta, sigma, pressure`, spontaneous curvature `c0`, keeping `psi` through
/// `s^series_order` (odd, at most [`MAX_SERIES_ORDER`]).
///
/// Computed order by order (module `series::recursion`); [`expand_reference`] is the same series by
/// the fixed-point passes of the module documentation.
pub fn expand<T: Scalar>(
    a: T,
    eta: T,
    sigma: T,
    pressure: T,
    c0: f64,
    series_order: usize,
) -> PoleExpansion<T> {
    check_series_order(series_order);
    super::recursion::expand_log_capacity(a, eta, sigma, pressure, c0, series_order)
}

/// Panics unless `series_order` is odd and supported (configs are checked before this).
fn check_series_order(series_order: usize) {
    assert!(
        series_order % 2 == 1 && series_order <= MAX_SERIES_ORDER,
        "series order must be odd and at most {MAX_SERIES_ORDER}"
    );
}

/// The pole expansion by the fixed-point passes of the module documentation, written with the
/// generic series algebra: slower than [`expand`], and kept as its independent cross-check.
pub fn expand_reference<T: Scalar>(
    a: T,
    eta: T,
    sigma: T,
    pressure: T,
    c0: f64,
    series_order: usize,
) -> PoleExpansion<T> {
    check_series_order(series_order);
    let accuracy = series_order + 1;
    let log_coefficient = crate::conventions::pole_log_coefficient(eta);
    let mut psi = LogSeries::zero(2);
    psi.set(1, 0, a);
    psi.set(1, 1, log_coefficient);

    let c0_t = T::constant(c0);
    let half_c0_sq = T::constant(0.5 * c0 * c0);
    loop {
        let parts = Parts::new(&psi, sigma, pressure, c0_t, half_c0_sq);
        if psi.order() >= accuracy {
            return parts.finish(psi, c0_t, series_order);
        }
        // The right side of Eq. (1) of the module documentation, accumulated in place.
        let mut inv_rho_sq_minus_one = parts.inv_rho.mul(&parts.inv_rho);
        inv_rho_sq_minus_one.add_to_constant(T::constant(-1.0));
        // 1 - s cos(psi) / r
        let mut one_minus_q = LogSeries::constant(T::constant(1.0), MAX_ORDER);
        one_minus_q.add_product(&parts.cos, &parts.inv_rho, -1.0);
        // (P/2) s^2 r cos psi and s gamma sin psi / rho - eta s cos psi / rho
        let mut r_cos = parts.r.mul(&parts.cos);
        r_cos.scale_in_place(pressure * 0.5);
        let mut inner = parts.gamma.mul(&parts.sin);
        inner.add_scaled(&parts.cos, -eta);
        let rhs = {
            let mut acc = parts.sin_cos_minus_psi.mul(&inv_rho_sq_minus_one);
            acc.add_scaled_f64(&parts.sin_cos_minus_psi, 1.0);
            acc.add_product(&psi, &inv_rho_sq_minus_one, 1.0);
            acc.add_product(&psi.theta(), &one_minus_q, 1.0);
            acc.add_scaled_f64(&r_cos.shift_up().shift_up(), 1.0);
            acc.add_product(&inner, &parts.inv_rho.shift_up(), 1.0);
            acc
        };
        let next = invert_pole_operator(&rhs, a);
        assert!(
            next.order() > psi.order(),
            "a pass of the pole recursion must gain accuracy"
        );
        psi = next;
    }
}

/// Every series derived from a given `psi`.
struct Parts<T: Scalar> {
    sin: LogSeries<T>,
    cos: LogSeries<T>,
    /// `sin psi cos psi - psi`, summed from its cubic term so that it keeps that accuracy.
    sin_cos_minus_psi: LogSeries<T>,
    r: LogSeries<T>,
    inv_rho: LogSeries<T>,
    psi_s: LogSeries<T>,
    sin_over_r: LogSeries<T>,
    gamma: LogSeries<T>,
}

impl<T: Scalar> Parts<T> {
    fn new(psi: &LogSeries<T>, sigma: T, pressure: T, c0: T, half_c0_sq: T) -> Self {
        let [sin, cos, sin_cos_minus_psi] = psi.power_series([
            sin_coefficient,
            cos_coefficient,
            sin_cos_minus_identity_coefficient,
        ]);
        let r = cos.integral();
        let mut u = r.shift_down();
        u.add_to_constant(T::constant(-1.0));
        let inv_rho = u.recip_one_plus();
        let psi_s = psi.derivative();
        let sin_over_r = sin.shift_down().mul(&inv_rho);
        // gamma_s = (psi_s - C0)^2/2 - sin^2 psi/(2 r^2) + Sigma + P r sin psi, written with the
        // factor (psi_s - sin psi / r) so that no intermediate carries spurious powers of ln s.
        let mut gamma_s = psi_s.sub(&sin_over_r).mul(&psi_s.add(&sin_over_r));
        gamma_s.scale_in_place(T::constant(0.5));
        gamma_s.add_scaled(&psi_s, -c0);
        gamma_s.add_to_constant(half_c0_sq + sigma);
        let mut r_sin = r.mul(&sin);
        r_sin.scale_in_place(pressure);
        gamma_s.add_scaled_f64(&r_sin, 1.0);
        let gamma = gamma_s.integral();
        Self {
            sin,
            cos,
            sin_cos_minus_psi,
            r,
            inv_rho,
            psi_s,
            sin_over_r,
            gamma,
        }
    }

    fn finish(self, psi: LogSeries<T>, c0: T, series_order: usize) -> PoleExpansion<T> {
        let z = self.sin.integral().scale_f64(-1.0);
        let area = self.r.integral().scale_f64(2.0 * PI);
        let volume = self.r.mul(&self.r).mul(&self.sin).integral().scale_f64(PI);
        let mut w = self.psi_s.add(&self.sin_over_r);
        w.add_to_constant(-c0);
        let energy = self.r.mul(&w.mul(&w)).integral().scale_f64(0.125);
        PoleExpansion {
            psi,
            psi_s: self.psi_s,
            gamma: self.gamma,
            r: self.r,
            z,
            area,
            volume,
            energy,
            series_order,
        }
    }
}

/// Solves `Lpole[psi] = rhs` with `Lpole = s^2 d^2/ds^2 + s d/ds - 1`, choosing `a` for the
/// free coefficient of `s` (see the module documentation).
fn invert_pole_operator<T: Scalar>(rhs: &LogSeries<T>, a: T) -> LogSeries<T> {
    let mut psi = LogSeries::zero(rhs.order());
    debug_assert!(
        rhs.lowest() >= 1,
        "the pole operator is inverted on O(s) data only"
    );
    for k in 1..=rhs.order() {
        let Some(deg) = rhs.log_degree(k) else {
            if k == 1 {
                psi.set(1, 0, a);
            }
            continue;
        };
        if k == 1 {
            // 2 (j+1) c_{j+1} + (j+1)(j+2) c_{j+2} = g_j, solved for c_{j+1} from the top.
            let mut c = [T::constant(0.0); MAX_LOG + 3];
            for j in (0..=deg).rev() {
                let g = rhs.coeff(1, j);
                c[j + 1] =
                    (g - c[j + 2] * ((j + 1) * (j + 2)) as f64) * (1.0 / (2 * (j + 1)) as f64);
            }
            c[0] = a;
            for (j, v) in c.iter().enumerate().take(deg + 2) {
                if !v.is_zero() {
                    psi.set(1, j, *v);
                }
            }
        } else {
            // (k^2-1) c_j + 2k(j+1) c_{j+1} + (j+1)(j+2) c_{j+2} = g_j, from the top.
            let kf = k as f64;
            let mut c = [T::constant(0.0); MAX_LOG + 3];
            for j in (0..=deg).rev() {
                let g = rhs.coeff(k, j);
                c[j] = (g
                    - c[j + 1] * (2.0 * kf * (j + 1) as f64)
                    - c[j + 2] * ((j + 1) * (j + 2)) as f64)
                    * (1.0 / (kf * kf - 1.0));
            }
            for (j, v) in c.iter().enumerate().take(deg + 1) {
                if !v.is_zero() {
                    psi.set(k, j, *v);
                }
            }
        }
    }
    psi
}

impl<T: Scalar> PoleExpansion<T> {
    /// The full state at `s` (quadratures swept from the pole, `z` relative to the pole).
    pub fn state_at(&self, s: f64) -> [T; idx::LEN] {
        let mut y = [T::constant(0.0); idx::LEN];
        y[idx::PSI] = self.psi.eval(s);
        y[idx::PSI_S] = self.psi_s.eval(s);
        y[idx::GAMMA] = self.gamma.eval(s);
        y[idx::R] = self.r.eval(s);
        y[idx::Z] = self.z.eval(s);
        y[idx::AREA] = self.area.eval(s);
        y[idx::VOLUME] = self.volume.eval(s);
        y[idx::ENERGY] = self.energy.eval(s);
        y
    }

    /// An estimate of the truncation error at `s`: the first dropped terms of `psi / s`,
    /// `psi_s` and `gamma`, each estimated as the last retained term times its ratio to the
    /// one before (capped at 1, and taken as 1 when the earlier term vanishes or the series
    /// has a single order). It scales like `s^(K+1)` up to powers of `ln s`.
    pub fn truncation_estimate(&self, s: f64) -> f64 {
        let k = self.series_order;
        let terms = |order: usize| {
            [
                self.psi.eval_term(order, s).value().abs() / s,
                self.psi_s.eval_term(order - 1, s).value().abs(),
                self.gamma.eval_term(order, s).value().abs(),
            ]
        };
        truncation_from(terms(k), (k >= 3).then(|| terms(k - 2)))
    }

    /// The largest offset in `[s_min, s_max]` at which [`Self::truncation_estimate`] is at most
    /// `tolerance`.
    pub fn choose_offset(&self, tolerance: f64, s_min: f64, s_max: f64) -> f64 {
        choose_offset(
            |s| self.truncation_estimate(s),
            self.series_order,
            tolerance,
            s_min,
            s_max,
        )
        .0
    }
}

/// The largest offset in `[s_min, s_max]` at which `estimate` (growing like `s^(K+1)` up to
/// logarithms, `K` the series order) is at most `tolerance`; `s_min` if none is. With it, the
/// estimate there when the search evaluated it last (as it does unless it ends at `s_min`), so
/// that the caller need not evaluate it again.
fn choose_offset(
    estimate: impl Fn(f64) -> f64,
    series_order: usize,
    tolerance: f64,
    s_min: f64,
    s_max: f64,
) -> (f64, Option<f64>) {
    let exponent = (series_order + 1) as f64;
    let mut s = s_max;
    for _ in 0..8 {
        let e = estimate(s);
        if !e.is_finite() {
            return (s_min, None);
        }
        if e <= tolerance && s >= s_max {
            return (s_max, Some(e));
        }
        let ratio = if e > 0.0 {
            (tolerance / e).powf(1.0 / exponent).min(2.0)
        } else {
            2.0
        };
        let next = (s * ratio).clamp(s_min, s_max);
        let settled = (next / s - 1.0).abs() < 1e-3;
        s = next;
        if settled {
            break;
        }
    }
    // The fixed point may sit just above the bound: step down until it holds.
    while s > s_min {
        let e = estimate(s);
        if e <= tolerance {
            return (s, Some(e));
        }
        s = (s * 0.9).max(s_min);
    }
    (s, None)
}

/// [`PoleExpansion::truncation_estimate`] from the last retained terms of `psi / s`, `psi_s`
/// and `gamma` and those of two orders before (`None` for a series of a single order).
pub(super) fn truncation_from(last: [f64; 3], prev: Option<[f64; 3]>) -> f64 {
    last.iter()
        .zip(prev.unwrap_or([0.0; 3]))
        .map(|(l, p)| if p > 0.0 { l * (l / p).min(1.0) } else { *l })
        .fold(0.0, f64::max)
}

/// The truncation error at `s` of a series of order `K` measured by the first dropped terms
/// themselves, read from `next`, the expansion of order `K + 2`: the largest of the `s^(K+2)`
/// terms of `psi / s`, `psi_s` (its `s^(K+1)` term) and `gamma`.
fn dropped_terms(next: &PoleExpansion<f64>, s: f64) -> f64 {
    let k = next.series_order;
    [
        next.psi.eval_term(k, s).abs() / s,
        next.psi_s.eval_term(k - 1, s).abs(),
        next.gamma.eval_term(k, s).abs(),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// The start of an integration at a pole: the offset, the state there, and the state's
/// derivatives with respect to `(a, eta, sigma, pressure)` (the `eta` column only when asked
/// for, else zero).
#[derive(Clone, Copy, Debug)]
pub struct PoleStart {
    /// Arclength offset from the pole at which the series hands over to the integrator.
    pub s0: f64,
    /// The state at `s0` (`z` relative to the pole, quadratures swept from the pole).
    pub state: State,
    /// `d state / d (a, eta, sigma, pressure)`; the `eta` column is zero unless `eta` was
    /// seeded (see [`pole_start`]).
    pub jacobian: SMatrix<f64, { idx::LEN }, 4>,
    /// The truncation estimate at `s0` (see [`PoleExpansion::truncation_estimate`]).
    pub truncation: f64,
}

/// How the pole offset is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OffsetRule {
    /// Highest odd power of `s` kept in `psi`.
    pub series_order: usize,
    /// Target for [`PoleExpansion::truncation_estimate`] at `s0`.
    pub tolerance: f64,
    /// A fixed offset, overriding the automatic choice.
    pub fixed: Option<f64>,
    /// Smallest offset the automatic choice may take.
    pub s_min: f64,
    /// Largest offset the automatic choice may take.
    pub s_max: f64,
}

/// The pole start for slope `a` and parameters `params`, with derivatives with respect to
/// `a`, `sigma`, `pressure` and, if `with_eta`, `eta`. Leaving `eta` out when it is fixed
/// matters for a force-free pole: with `eta = 0` and no `eta` derivative the series has no
/// logarithms and costs a fraction of the general one.
pub fn pole_start(a: f64, params: &Parameters, rule: &OffsetRule, with_eta: bool) -> PoleStart {
    if !with_eta && params.eta.is_zero() {
        return force_free_pole_start(a, params, rule);
    }
    let seed = |value, i| Dual::<4>::variable(value, i);
    let eta = if with_eta {
        seed(params.eta, 1)
    } else {
        Dual::constant(params.eta)
    };
    let expansion = expand(
        seed(a, 0),
        eta,
        seed(params.sigma, 2),
        seed(params.pressure, 3),
        params.c0,
        rule.series_order,
    );
    let (s0, truncation) = offset_and_truncation(&expansion, a, params, rule);
    let (state, jacobian) = split_derivatives(&expansion.state_at(s0), [0, 1, 2, 3]);
    PoleStart {
        s0,
        state,
        jacobian,
        truncation,
    }
}

/// [`pole_start`] at a force-free pole whose `eta` is no unknown: the log-free series in
/// three derivative directions, `(a, sigma, pressure)`, instead of four with `eta`'s left
/// zero (each direction of a dual number is computed apart from the others, so the
/// derivatives are the same bit for bit; the default solve's three starts with derivatives
/// 10.6k instructions each to 8.9k).
fn force_free_pole_start(a: f64, params: &Parameters, rule: &OffsetRule) -> PoleStart {
    let seed = |value, i| Dual::<3>::variable(value, i);
    let (s0, y, truncation) = force_free_start(
        seed(a, 0),
        seed(params.sigma, 1),
        seed(params.pressure, 2),
        params.c0,
        rule,
    );
    let (state, jacobian) = split_derivatives(&y, [0, 2, 3]);
    PoleStart {
        s0,
        state,
        jacobian,
        truncation,
    }
}

/// The values of a state of dual numbers, and their derivatives as the columns of
/// `(a, eta, sigma, pressure)` that `columns` names, direction by direction (the others zero).
fn split_derivatives<const N: usize>(
    y: &[Dual<N>; idx::LEN],
    columns: [usize; N],
) -> (State, SMatrix<f64, { idx::LEN }, 4>) {
    let mut state = State::zeros();
    let mut jacobian = SMatrix::<f64, { idx::LEN }, 4>::zeros();
    for (i, component) in y.iter().enumerate() {
        state[i] = component.re;
        for (j, &column) in columns.iter().enumerate() {
            jacobian[(i, column)] = component.eps[j];
        }
    }
    (state, jacobian)
}

/// The pole start without derivatives (cheaper; for residual-only evaluations): the offset,
/// the state there and the truncation estimate.
pub fn pole_start_value(a: f64, params: &Parameters, rule: &OffsetRule) -> (f64, State, f64) {
    if params.eta.is_zero() {
        let (s0, y, truncation) =
            force_free_start(a, params.sigma, params.pressure, params.c0, rule);
        return (s0, State::from(y), truncation);
    }
    let expansion = expand(
        a,
        params.eta,
        params.sigma,
        params.pressure,
        params.c0,
        rule.series_order,
    );
    let (s0, truncation) = offset_and_truncation(&expansion, a, params, rule);
    (s0, State::from(expansion.state_at(s0)), truncation)
}

/// The series a chain starts from: its pole's slope, its multipliers and the offset rule
/// (what [`pole_start_value`] takes), kept with a recorded chain so that the stretch between
/// the pole and `s0` can be sampled for output ([`Self::states_at`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoleSeries {
    /// The pole slope `a`.
    pub slope: f64,
    /// The multipliers and `C0`.
    pub params: Parameters,
    /// The offset rule (its series order is the expansion's).
    pub rule: OffsetRule,
}

impl PoleSeries {
    /// The series' states at the arclengths `at` from the pole (within `(0, s0]`, where the
    /// series holds to the tolerance: `offset_and_truncation` chose `s0` for that, and the
    /// truncation falls with `s`). At `s0` the state the chain starts from, to rounding.
    pub fn states_at(&self, at: &[f64]) -> Vec<State> {
        let p = &self.params;
        let expansion = expand(
            self.slope,
            p.eta,
            p.sigma,
            p.pressure,
            p.c0,
            self.rule.series_order,
        );
        at.iter()
            .map(|&s| State::from(expansion.state_at(s)))
            .collect()
    }
}

/// The start at a force-free pole (`eta = 0`, not a derivative variable): the offset, the
/// state there and the truncation estimate, as [`offset_and_truncation`] and
/// [`PoleExpansion::state_at`] give them for [`expand`], but from the log-free series of
/// module `series::power` (the same numbers; no log-series storage). When the storage allows
/// the order `K + 2` that the estimate reads, that one expansion also gives the state, read
/// at order `K`.
fn force_free_start<T: Scalar>(
    a: T,
    sigma: T,
    pressure: T,
    c0: f64,
    rule: &OffsetRule,
) -> (f64, [T; idx::LEN], f64) {
    let order = rule.series_order;
    check_series_order(order);
    let next = order + 2;
    if next <= MAX_SERIES_ORDER {
        let rows = expand_power(a, sigma, pressure, c0, next + 1);
        let (s0, truncation) = offset_by(rule, &|s| rows.dropped_terms(next, s));
        (s0, rows.state_at(order, s0), truncation)
    } else {
        let rows = expand_power(a, sigma, pressure, c0, order + 1);
        let (s0, truncation) = offset_by(rule, &|s| rows.truncation_estimate(order, s));
        (s0, rows.state_at(order, s0), truncation)
    }
}

/// The offset `rule` gives for the truncation `estimate` (fixed, or [`choose_offset`]), and
/// the estimate there: the search's own last evaluation when it has one (the estimate is a
/// pure function of `s`; at the default solve's converged point the search evaluates it six
/// times, and evaluating it a seventh time cost 0.2k instructions of a 4.6k force-free start).
fn offset_by(rule: &OffsetRule, estimate: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let (s0, known) = match rule.fixed {
        Some(s0) => (s0, None),
        None => choose_offset(
            estimate,
            rule.series_order,
            rule.tolerance,
            rule.s_min,
            rule.s_max,
        ),
    };
    (s0, known.unwrap_or_else(|| estimate(s0)))
}

/// The offset `rule` gives for `expansion` (of slope `a` and `params`), and the truncation
/// estimate there: when the storage allows, the first dropped terms themselves (from the
/// expansion of order `K + 2`, [`dropped_terms`]), otherwise
/// [`PoleExpansion::truncation_estimate`].
///
/// The two cases are two branches rather than an `Option` of the higher expansion: the
/// compiler moved such an `Option` by copying its whole 9.4 kB payload, `None` included, on
/// every pole start (at the default order 7, which has no room for order 9): a sixth of the
/// instructions of a start with derivatives, a quarter of one without.
fn offset_and_truncation<T: Scalar>(
    expansion: &PoleExpansion<T>,
    a: f64,
    params: &Parameters,
    rule: &OffsetRule,
) -> (f64, f64) {
    if rule.series_order + 2 <= MAX_SERIES_ORDER {
        let next = expand(
            a,
            params.eta,
            params.sigma,
            params.pressure,
            params.c0,
            rule.series_order + 2,
        );
        offset_by(rule, &|s| dropped_terms(&next, s))
    } else {
        offset_by(rule, &|s| expansion.truncation_estimate(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{IntegratorSettings, shoot};
    use crate::model::{hamiltonian, rhs};
    use approx::assert_relative_eq;

    const A: f64 = 1.3;
    const ETA: f64 = 2.5;
    const SIGMA: f64 = 8.0;
    const PRESSURE: f64 = -20.0;
    const C0: f64 = 0.7;

    fn params() -> Parameters {
        Parameters {
            eta: ETA,
            sigma: SIGMA,
            pressure: PRESSURE,
            c0: C0,
        }
    }

    fn expansion(order: usize) -> PoleExpansion<f64> {
        expand(A, ETA, SIGMA, PRESSURE, C0, order)
    }

    #[test]
    fn leading_coefficients_match_the_closed_forms() {
        let e = expansion(7);
        let (a, eta, c0) = (A, ETA, C0);
        assert_relative_eq!(e.psi.coeff(1, 0), a);
        assert_relative_eq!(e.psi.coeff(1, 1), -eta / 2.0);
        let gamma0 = SIGMA + c0 * c0 / 2.0 - c0 * a - eta / 2.0 * (a + eta / 4.0);
        let gamma1 = eta * eta / 4.0 + c0 * eta / 2.0;
        assert_relative_eq!(e.gamma.coeff(1, 0), gamma0, epsilon = 1e-14);
        assert_relative_eq!(e.gamma.coeff(1, 1), gamma1, epsilon = 1e-14);
        assert_relative_eq!(e.r.coeff(1, 0), 1.0);
        assert_relative_eq!(e.r.coeff(3, 2), -eta * eta / 24.0, epsilon = 1e-14);
        assert_relative_eq!(
            e.r.coeff(3, 1),
            eta * (a / 6.0 + eta / 36.0),
            epsilon = 1e-14
        );
        // r3 = -a^2/6 - a eta/18 - eta^2/108 (the paper prints -a/6 for the first term).
        assert_relative_eq!(
            e.r.coeff(3, 0),
            -a * a / 6.0 - a * eta / 18.0 - eta * eta / 108.0,
            epsilon = 1e-14
        );
        assert_relative_eq!(e.z.coeff(2, 1), eta / 4.0, epsilon = 1e-14);
        assert_relative_eq!(e.z.coeff(2, 0), -(a / 2.0 + eta / 8.0), epsilon = 1e-14);
    }

    #[test]
    fn parity_and_log_powers() {
        // psi, gamma, r odd in s; z even; the power of ln s at s^k never exceeds k + 1.
        let e = expansion(7);
        for k in 0..=e.psi.order() {
            if k % 2 == 0 {
                assert!(e.psi.log_degree(k).is_none(), "psi has s^{k}");
                assert!(e.gamma.log_degree(k).is_none(), "gamma has s^{k}");
                assert!(e.r.log_degree(k).is_none(), "r has s^{k}");
            } else {
                assert!(e.z.log_degree(k).is_none(), "z has s^{k}");
            }
            for series in [&e.psi, &e.gamma, &e.r, &e.z] {
                if let Some(d) = series.log_degree(k) {
                    assert!(d <= k + 1, "ln^{d} s at s^{k}");
                }
            }
        }
        // The s ln s terms bring s^3 ln^2 s into psi and r (in psi the s^3 ln^3 s
        // contributions of sin psi cos psi, psi/rho^2 and s psi_s cos psi/rho cancel).
        assert_eq!(e.psi.log_degree(3), Some(2));
        assert_eq!(e.r.log_degree(3), Some(2));
    }

    /// Residuals of the three shape equations evaluated on the truncated series at `s`.
    fn residuals(e: &PoleExpansion<f64>, p: &Parameters, s: f64) -> [f64; 3] {
        let y = State::from(e.state_at(s));
        let f = rhs(&y, p);
        // s^2 psi_ss = theta(theta psi) - theta psi.
        let s2_psi_ss = e.psi.theta().theta().sub(&e.psi.theta()).eval(s);
        [
            s2_psi_ss / (s * s) - f[idx::PSI_S],
            e.gamma.derivative().eval(s) - f[idx::GAMMA],
            e.r.derivative().eval(s) - f[idx::R],
        ]
    }

    #[test]
    fn series_solves_the_equations_to_its_order() {
        // Without a pole force the series is a power series, and truncating psi after s^K
        // leaves the psi equation unsatisfied at s^K, the gamma equation at s^(K+1) and the r
        // equation at s^(K+3) (C0 != 0 keeps every coefficient generic).
        let p = Parameters {
            eta: 0.0,
            ..params()
        };
        for (order, s1) in [(3, 0.04), (5, 0.08), (7, 0.2)] {
            let e = expand(A, 0.0, SIGMA, PRESSURE, C0, order);
            let r1 = residuals(&e, &p, s1);
            let r2 = residuals(&e, &p, s1 / 2.0);
            let expected = [order as f64, order as f64 + 1.0, order as f64 + 3.0];
            for i in 0..3 {
                let slope = (r1[i].abs() / r2[i].abs()).log2();
                assert!(
                    (slope - expected[i]).abs() < 0.35,
                    "order {order}, equation {i}: slope {slope} ({:e} -> {:e})",
                    r1[i],
                    r2[i]
                );
            }
        }
        // With a pole force the residuals carry up to K+2 powers of ln s, which lower the
        // apparent slope between s and s/2 by at most (K+2) log2(ln s / ln(s/2)).
        let (s1, s2) = (0.02f64, 0.01f64);
        let log_bits = (s2.ln() / s1.ln()).log2();
        for order in [3, 5] {
            let e = expansion(order);
            let r1 = residuals(&e, &params(), s1);
            let r2 = residuals(&e, &params(), s2);
            let expected = [order as f64, order as f64 + 1.0, order as f64 + 3.0];
            for i in 0..3 {
                let slope = (r1[i].abs() / r2[i].abs()).log2();
                let floor = expected[i] - (order as f64 + 2.0) * log_bits;
                assert!(
                    slope > floor,
                    "order {order}, equation {i}: slope {slope} < {floor}"
                );
            }
        }
    }

    #[test]
    fn hamiltonian_vanishes_on_the_series() {
        let e = expansion(7);
        let h1 = hamiltonian(&State::from(e.state_at(0.08)), &params()).abs();
        let h2 = hamiltonian(&State::from(e.state_at(0.04)), &params()).abs();
        assert!(h1 < 1e-5, "Ham = {h1:e}");
        assert!((h1 / h2).log2() > 7.0, "Ham slope {}", (h1 / h2).log2());
    }

    #[test]
    fn paper_spontaneous_curvature_coefficients_leave_an_order_one_residual() {
        // The paper's Eqs. (gamma_0 C0), (gamma_1): gamma ~ s [Sigma - C0^2/2 - (eta/2)(a~ + eta/4)]
        // + (eta^2/4) s ln s with a~ = a - C0 the slope of psi~ = psi - C0 r. Its gamma_s at the
        // pole differs from the gamma equation by an O(1) amount (and by O(ln s) in the log term).
        let e = expansion(7);
        let a_tilde = A - C0;
        let paper_gamma0 = SIGMA - C0 * C0 / 2.0 - ETA / 2.0 * (a_tilde + ETA / 4.0);
        let paper_gamma1 = ETA * ETA / 4.0;
        for s in [1e-3f64, 1e-4] {
            let ln_s = s.ln();
            let paper_gamma_s = paper_gamma0 + paper_gamma1 * (ln_s + 1.0);
            let ours = e.gamma.derivative().eval(s);
            let y = State::from(e.state_at(s));
            let exact = rhs(&y, &params())[idx::GAMMA];
            assert!((ours - exact).abs() < 1e-4);
            // The missing terms are C0 (C0 - a - eta/2) + (C0 eta/2)(ln s + 1): not small.
            let missing = C0 * (C0 - A - ETA / 2.0) + C0 * ETA / 2.0 * (ln_s + 1.0);
            assert_relative_eq!(exact - paper_gamma_s, missing, max_relative = 1e-3);
            assert!((exact - paper_gamma_s).abs() > 0.5);
            // The Hamiltonian tells the same: with the paper's gamma it is O(s) at the pole
            // (Ham = gamma cos psi + ... there), with ours it vanishes to the series' order.
            let mut paper_state = y;
            paper_state[idx::GAMMA] = paper_gamma0 * s + paper_gamma1 * s * ln_s;
            let paper_ham = hamiltonian(&paper_state, &params());
            let our_ham = hamiltonian(&y, &params());
            assert!(
                paper_ham.abs() > 0.1 * s,
                "paper: Ham = {paper_ham:e} at s = {s}"
            );
            assert!(our_ham.abs() < 1e-12, "ours: Ham = {our_ham:e} at s = {s}");
        }
    }

    #[test]
    fn series_agrees_with_integration_at_the_expected_order() {
        // Start deep inside the pole region with a high-order series (error ~ 1e-20),
        // integrate out to s1 and compare with the series truncated after s^5 there: the
        // difference must be the first dropped term, s^7 (ln s)^j, up to O(s^9) corrections.
        let deep = expansion(7);
        let s_start = 1e-3;
        let y_start = State::from(deep.state_at(s_start));
        let settings = IntegratorSettings::with_tolerance(1e-14);
        let low = expansion(5);
        let mut previous: Option<(f64, f64)> = None;
        for s1 in [0.08, 0.04, 0.02] {
            let shot = shoot(&params(), y_start, s_start, s1, &settings).unwrap();
            let series = low.state_at(s1);
            for (i, series_k) in [(idx::PSI, &deep.psi), (idx::GAMMA, &deep.gamma)] {
                let error = shot.end[i] - series[i];
                let next_term = series_k.eval_term(7, s1);
                let mismatch = (error / next_term - 1.0).abs();
                assert!(
                    mismatch < 0.15,
                    "s1 = {s1}, component {i}: mismatch {mismatch}"
                );
                if i == idx::PSI {
                    if let Some((s_prev, m_prev)) = previous {
                        // The mismatch itself shrinks like s^2 (up to logs).
                        assert!(
                            mismatch < m_prev * 0.6,
                            "{s_prev} -> {s1}: {m_prev} -> {mismatch}"
                        );
                    }
                    previous = Some((s1, mismatch));
                }
            }
        }
    }

    #[test]
    fn sphere_series_is_exact() {
        // a = 1, eta = 0, P = -2 Sigma: psi = s, r = sin s, gamma = (Sigma/2) sin 2s.
        let sigma = 3.0;
        let e = expand(1.0, 0.0, sigma, -2.0 * sigma, 0.0, 7);
        for k in 2..=e.psi.order() {
            assert!(e.psi.coeff(k, 0).abs() < 1e-15, "psi has s^{k}");
        }
        let s = 0.1;
        assert_relative_eq!(e.r.eval(s), s.sin(), epsilon = 1e-14);
        // gamma is exact through s^8; the first dropped term is (Sigma/2)(2s)^9/9! ~ 2e-12.
        assert_relative_eq!(
            e.gamma.eval(s),
            0.5 * sigma * (2.0 * s).sin(),
            epsilon = 5e-12
        );
        assert_relative_eq!(e.z.eval(s), s.cos() - 1.0, epsilon = 1e-14);
        assert_relative_eq!(e.area.eval(s), 2.0 * PI * (1.0 - s.cos()), epsilon = 1e-14);
        // psi is exact, so only the gamma series limits the offset.
        let s0 = e.choose_offset(1e-12, 1e-6, 0.25);
        assert!(e.truncation_estimate(s0) <= 1e-12 && s0 > 0.02, "s0 = {s0}");
    }

    #[test]
    fn a_recorded_series_gives_back_the_start_at_its_offset() {
        // With and without a pole force (the force-free start takes the log-free series).
        for eta in [ETA, 0.0] {
            let p = Parameters { eta, ..params() };
            let rule = OffsetRule {
                series_order: 5,
                tolerance: 1e-10,
                fixed: None,
                s_min: 1e-6,
                s_max: 0.1,
            };
            let (s0, start, _) = pole_start_value(A, &p, &rule);
            let series = PoleSeries {
                slope: A,
                params: p,
                rule,
            };
            let at = series.states_at(&[0.5 * s0, s0]);
            for c in 0..idx::LEN {
                assert_relative_eq!(at[1][c], start[c], epsilon = 1e-15, max_relative = 1e-12);
            }
            // Half way to the pole: r about s, psi about its leading terms a s - (eta/2) s ln s.
            let h = 0.5 * s0;
            assert_relative_eq!(at[0][idx::R], h, max_relative = 1e-2);
            assert_relative_eq!(
                at[0][idx::PSI],
                A * h - 0.5 * eta * h * h.ln(),
                max_relative = 1e-2
            );
        }
    }

    #[test]
    fn dual_derivatives_match_finite_differences() {
        let rule = OffsetRule {
            series_order: 7,
            tolerance: 1e-12,
            fixed: Some(0.03),
            s_min: 1e-6,
            s_max: 0.1,
        };
        let p = params();
        let start = pole_start(A, &p, &rule, true);
        let h = 1e-6;
        for col in 0..4 {
            let bumped = |d: f64| {
                let (mut a, mut q) = (A, p);
                match col {
                    0 => a += d,
                    1 => q.eta += d,
                    2 => q.sigma += d,
                    _ => q.pressure += d,
                }
                pole_start_value(a, &q, &rule).1
            };
            let fd = (bumped(h) - bumped(-h)) / (2.0 * h);
            for row in 0..idx::LEN {
                assert_relative_eq!(
                    start.jacobian[(row, col)],
                    fd[row],
                    epsilon = 1e-8,
                    max_relative = 1e-7
                );
            }
        }
    }

    /// Without a pole force and without the `eta` derivative the series takes the log-free
    /// path; its state and derivatives are those of the general path with `eta` seeded.
    #[test]
    fn force_free_start_without_eta_matches_the_general_path() {
        let rule = OffsetRule {
            series_order: 7,
            tolerance: 1e-12,
            fixed: None,
            s_min: 1e-6,
            s_max: 0.1,
        };
        let p = Parameters {
            eta: 0.0,
            ..params()
        };
        let general = pole_start(A, &p, &rule, true);
        let plain = pole_start(A, &p, &rule, false);
        assert_eq!(general.s0, plain.s0);
        for row in 0..idx::LEN {
            assert_relative_eq!(general.state[row], plain.state[row], max_relative = 1e-14);
            for col in [0, 2, 3] {
                assert_relative_eq!(
                    general.jacobian[(row, col)],
                    plain.jacobian[(row, col)],
                    epsilon = 1e-15,
                    max_relative = 1e-13
                );
            }
            assert_eq!(plain.jacobian[(row, 1)], 0.0);
        }
        // The eta column of the general path is not zero: the force's s ln s terms.
        assert!(general.jacobian[(idx::PSI, 1)].abs() > 1e-3);
    }

    /// The start as the general recursion gives it: the expansion of order `K`, and the
    /// estimate from that of order `K + 2` when the storage has room for it.
    fn general_start(a: f64, p: &Parameters, rule: &OffsetRule) -> (f64, [Dual<4>; 8], f64) {
        use super::super::recursion::expand_recursive;
        const J: usize = MAX_LOG + 1;
        let seed = |value, i| Dual::<4>::variable(value, i);
        let (k, eta) = (rule.series_order, Dual::constant(p.eta));
        let e = expand_recursive::<_, J>(
            seed(a, 0),
            eta,
            seed(p.sigma, 2),
            seed(p.pressure, 3),
            p.c0,
            k,
        );
        let (s0, truncation) = if k + 2 <= MAX_SERIES_ORDER {
            let next = expand_recursive::<_, J>(a, p.eta, p.sigma, p.pressure, p.c0, k + 2);
            offset_by(rule, &|s| dropped_terms(&next, s))
        } else {
            offset_by(rule, &|s| e.truncation_estimate(s))
        };
        (s0, e.state_at(s0), truncation)
    }

    /// The force-free starts (log-free series, one expansion) are the general path's numbers
    /// exactly: offsets, states, derivatives and truncation estimates, at every order, for a
    /// fixed and a chosen offset.
    #[test]
    fn force_free_starts_equal_the_general_recursion() {
        for (a, sigma, pressure, c0) in [
            (A, SIGMA, PRESSURE, C0),
            (1.63, -5.1, 11.3, 0.0),
            (2.0, 3.0, 6.0, -1.5),
        ] {
            let p = Parameters {
                eta: 0.0,
                sigma,
                pressure,
                c0,
            };
            for series_order in (1..=MAX_SERIES_ORDER).step_by(2) {
                for fixed in [None, Some(0.02)] {
                    let rule = OffsetRule {
                        series_order,
                        tolerance: 1e-10,
                        fixed,
                        s_min: 1e-6,
                        s_max: 0.2,
                    };
                    let (s0, y, truncation) = general_start(a, &p, &rule);
                    let (value_s0, value_y, value_truncation) = pole_start_value(a, &p, &rule);
                    let start = pole_start(a, &p, &rule, false);
                    assert_eq!((value_s0, value_truncation), (s0, truncation));
                    assert_eq!((start.s0, start.truncation), (s0, truncation));
                    for (i, yi) in y.iter().enumerate() {
                        assert_eq!(value_y[i], yi.re, "order {series_order}, row {i}");
                        assert_eq!(start.state[i], yi.re, "order {series_order}, row {i}");
                        for col in 0..4 {
                            assert_eq!(start.jacobian[(i, col)], yi.eps[col]);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn offset_meets_the_tolerance() {
        let e = expansion(7);
        for tol in [1e-8, 1e-10, 1e-12] {
            let s0 = e.choose_offset(tol, 1e-6, 0.2);
            assert!(e.truncation_estimate(s0) <= tol);
            // ... and is not needlessly small.
            assert!(e.truncation_estimate(s0 * 1.5) > tol || s0 == 0.2);
        }
    }
}

#[cfg(test)]
mod cross_check {
    use super::*;

    /// The order-by-order recursion and the fixed-point passes give the same series.
    #[test]
    fn recursion_matches_reference() {
        for (a, eta, sigma, pressure, c0) in [
            (1.3, 2.5, 8.0, -20.0, 0.7),
            (0.9, 0.0, -5.1, 11.3, 0.0),
            (2.0, -1.2, 3.0, 6.0, -1.5),
        ] {
            for order in [1, 3, 5, 7] {
                let fast = expand(a, eta, sigma, pressure, c0, order);
                let slow = expand_reference(a, eta, sigma, pressure, c0, order);
                let pairs = [
                    ("psi", &fast.psi, &slow.psi),
                    ("psi_s", &fast.psi_s, &slow.psi_s),
                    ("gamma", &fast.gamma, &slow.gamma),
                    ("r", &fast.r, &slow.r),
                    ("z", &fast.z, &slow.z),
                    ("area", &fast.area, &slow.area),
                    ("volume", &fast.volume, &slow.volume),
                    ("energy", &fast.energy, &slow.energy),
                ];
                for (name, f, g) in pairs {
                    assert_eq!(f.order(), g.order(), "{name} accuracy at order {order}");
                    for k in 0..=f.order() {
                        for j in 0..=MAX_LOG {
                            let (x, y) = (f.coeff(k, j), g.coeff(k, j));
                            assert!(
                                (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                                "{name} s^{k} ln^{j} s at order {order}: {x} vs {y}"
                            );
                        }
                    }
                }
            }
        }
    }
}
