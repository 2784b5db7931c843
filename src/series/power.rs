//! The pole expansion of a force-free pole (`eta = 0`, and `eta` not a derivative variable):
//! a pure power series with a fixed parity, computed and evaluated without the log-series
//! storage. This is the path of every pole start of a solve with the force fixed at zero.
//!
//! Every logarithm of the general expansion carries a factor `eta` (module [`super::pole`]),
//! so with `eta` exactly zero the recursion of [`super::recursion`] reduces to plain power
//! series, and these have a parity: `psi`, `theta psi`, `sin psi`, `r`, `gamma` and the Cauchy
//! products built from them are odd in `s`; `cos psi`, `s/r`, `psi_s`, `sin psi / r`,
//! `gamma sin psi`, `z`, the area, volume and energy are even. A coefficient of the wrong parity
//! is exactly zero (every term of its sum has a factor that is), so this module fills only the
//! orders of the right parity and sums only the products whose factors both have it.
//!
//! The remaining terms are added in the order, and with the same operations (`(a_i f) b_j`, the
//! reciprocal factors `1/k`), as in [`super::recursion`], so the coefficients are the same
//! numbers bit for bit, up to the sign of zeros that are never divided by; and a state or a
//! truncation estimate evaluated here sums the same terms in the same order as
//! [`super::LogSeries::eval`] and [`super::LogSeries::eval_term`]. The unit tests hold both to
//! exact equality against the general recursion.
//!
//! The coefficients of orders up to `k` do not depend on how far the recursion runs, so one
//! expansion of order `K + 2` also serves as the expansion of order `K`, read truncated
//! ([`PowerRows::state_at`] and [`PowerRows::truncation_estimate`] take the order to read at).
//!
//! Measured with callgrind at the default solve's converged point (prolate, reduced volume 0.9,
//! order 7): a start without derivatives ([`super::pole_start_value`]) took 32.3k instructions
//! through the general recursion and its log-series storage, 4.6k here; one with derivatives
//! ([`super::pole_start`]) 51.7k and 11.1k.

use super::logseries::{LogSeries, MAX_ORDER};
use super::pole::PoleExpansion;
use super::scalar::Scalar;
use crate::model::idx;
use std::f64::consts::PI;

const NK: usize = MAX_ORDER + 1;

/// The coefficients of `s^k`, `k = 0..NK`, of a power series (zero above what was computed).
type Row<T> = [T; NK];

/// The force-free pole expansion through `psi_(kmax)`: the series a state needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PowerRows<T: Scalar> {
    psi: Row<T>,
    psi_s: Row<T>,
    gamma: Row<T>,
    r: Row<T>,
    z: Row<T>,
    area: Row<T>,
    volume: Row<T>,
    energy: Row<T>,
    /// `psi`, `sin psi` and `gamma` are computed through `s^kmax` (`kmax` even).
    kmax: usize,
}

/// `acc + sum (a_i f) b_(k-i)` over `i = lo, lo + 2, ..., <= hi` (the terms of a Cauchy product
/// that parity leaves), in increasing `i` as the general recursion adds them.
#[inline(always)]
fn dot<T: Scalar>(acc: T, a: &Row<T>, b: &Row<T>, k: usize, lo: usize, hi: usize, f: f64) -> T {
    let mut acc = acc;
    let mut i = lo;
    while i <= hi {
        acc += (a[i] * f) * b[k - i];
        i += 2;
    }
    acc
}

/// The accuracy of each output series of the expansion of order `series_order`, in the order
/// of [`idx`] (the same as [`super::recursion`] gives them).
fn orders(series_order: usize) -> [usize; idx::LEN] {
    let kmax = series_order + 1;
    let capped = |k: usize| k.min(MAX_ORDER);
    let mut o = [0; idx::LEN];
    o[idx::PSI] = kmax;
    o[idx::PSI_S] = kmax - 1;
    o[idx::GAMMA] = kmax;
    o[idx::R] = capped(kmax + 2);
    o[idx::Z] = kmax + 1;
    o[idx::AREA] = capped(kmax + 3);
    o[idx::VOLUME] = capped(kmax + 3);
    o[idx::ENERGY] = kmax + 1;
    o
}

/// The lowest power of `s` each output series can hold (its parity), in the order of [`idx`].
const PARITY: [usize; idx::LEN] = {
    let mut p = [0; idx::LEN];
    p[idx::PSI] = 1;
    p[idx::GAMMA] = 1;
    p[idx::R] = 1;
    p
};

/// The force-free expansion (`eta = 0`) of the pole of slope `a` with multipliers `sigma`,
/// `pressure` and spontaneous curvature `c0`, with `psi` exact through `s^kmax` (`kmax` even).
pub(crate) fn expand_power<T: Scalar>(
    a: T,
    sigma: T,
    pressure: T,
    c0: f64,
    kmax: usize,
) -> PowerRows<T> {
    assert!(
        kmax.is_multiple_of(2) && kmax >= 2 && kmax + 3 <= MAX_ORDER + 1,
        "series order too high for the storage"
    );
    let zero = T::constant(0.0);
    let one = T::constant(1.0);
    let neg_one = -one;
    let c0_t = T::constant(c0);
    let row = || [zero; NK];

    let mut psi = row();
    let mut th = row(); // theta psi
    let mut sin = row();
    let mut cos = row();
    let mut r = row();
    let mut v = row(); // s / r
    let mut v2 = row(); // v^2
    let mut q = row(); // s cos psi / r
    let mut gamma = row();
    let mut gsc = row(); // gamma sin psi (gsc_0 = 0)
    let mut psi_s = row();
    let mut sor = row(); // sin psi / r
    let mut r_cos = row();
    let mut r_sin = row();
    let mut e = row(); // sin psi cos psi - psi

    cos[0] = one;
    r[1] = one;
    v[0] = one;
    v2[0] = one;
    q[0] = one;

    for k in 1..=kmax {
        let kf = k as f64;
        let m = k - 1;
        if k % 2 == 1 {
            // sin^_k (sin^ = sin psi - psi, odd), then E_k = S^_k + sum S_i C_(k-i).
            let s_hat = dot(zero, &th, &cos, k, 1, k - 1, 1.0) * (1.0 / kf);
            e[k] = dot(s_hat, &sin, &cos, k, 1, k - 1, 1.0);
            // gamma sin psi at order m (even).
            if m >= 2 {
                gsc[m] = dot(zero, &gamma, &sin, m, 1, m - 1, 1.0);
            }
            // The right side of the psi recursion (module `recursion`).
            let mut rhs = dot(zero, &e, &v2, k, 1, k, 1.0);
            let mut i = 1;
            while i < k {
                rhs += (psi[i] * 1.0) * v2[k - i]; // psi (v^2 - 1): v2_0 excluded
                rhs += (th[i] * -1.0) * q[k - i]; // -th (q - 1): q_0 excluded
                i += 2;
            }
            if k >= 2 {
                rhs += r_cos[k - 2] * (pressure * 0.5);
            }
            rhs = dot(rhs, &gsc, &v, m, 2, m, 1.0);
            psi[k] = if k == 1 {
                a
            } else {
                rhs * (1.0 / (kf * kf - 1.0))
            };
            th[k] = psi[k] * kf;
            sin[k] = s_hat + psi[k] * one;

            // psi_s, sin psi / r and gamma_s at order m (even), then gamma_k.
            psi_s[m] = th[k];
            let mut acc = zero;
            let mut i = 0;
            while i <= m {
                acc += (sin[i + 1] * 1.0) * v[m - i];
                i += 2;
            }
            sor[m] = acc;
            let mut g = zero;
            let mut i = 0;
            while i <= m {
                let diff = psi_s[i] + sor[i] * neg_one;
                let sum = psi_s[m - i] + sor[m - i] * one;
                g += (diff * 0.5) * sum;
                i += 2;
            }
            g += psi_s[m] * (-c0_t);
            if m == 0 {
                g += one * (T::constant(0.5 * c0 * c0) + sigma);
            }
            r_sin[m] = dot(zero, &r, &sin, m, 1, m, 1.0);
            g += r_sin[m] * pressure;
            gamma[k] = g * (1.0 / kf);
        } else {
            // cos psi, r, s/r, its square and s cos psi / r at order k (even).
            cos[k] = dot(zero, &th, &sin, k, 1, k - 1, -1.0) * (1.0 / kf);
            r[k + 1] = cos[k] * (1.0 / (kf + 1.0));
            let mut acc = zero;
            let mut i = 2;
            while i <= k {
                acc += (r[i + 1] * -1.0) * v[k - i];
                i += 2;
            }
            v[k] = acc;
            v2[k] = dot(zero, &v, &v, k, 0, k, 1.0);
            q[k] = dot(zero, &cos, &v, k, 0, k, 1.0);
            // r cos psi at order m (odd).
            r_cos[m] = dot(zero, &r, &cos, m, 1, m, 1.0);
        }
    }
    // (The general recursion's extra geometric order, kmax + 1, is odd: it only adds
    // sin^_(kmax+1), which no output uses; cos, r, s/r there vanish by parity.)

    // Quadratures (module `recursion`), orders of the right parity only.
    let mut z = row();
    let mut area = row();
    let mut volume = row();
    let mut energy = row();
    let mut k = 1;
    while k <= kmax {
        z[k + 1] = zero + (sin[k] * (1.0 / (k + 1) as f64)) * T::constant(-1.0);
        k += 2;
    }
    let area_order = (kmax + 3).min(MAX_ORDER);
    let mut k = 1;
    while k < area_order {
        area[k + 1] = (zero + r[k] * T::constant(2.0 * PI)) * (1.0 / (k + 1) as f64);
        k += 2;
    }
    // volume' = pi r^2 sin psi (r^2 even, from s^2).
    let volume_integrand_order = kmax + 2;
    let mut r2 = row();
    let mut k = 2;
    while k <= volume_integrand_order {
        r2[k] = dot(zero, &r, &r, k, 1, k - 1, 1.0);
        k += 2;
    }
    let mut k = 1;
    while k <= volume_integrand_order.min(MAX_ORDER - 1) {
        volume[k + 1] = dot(zero, &r2, &sin, k, 2, k, PI) * (1.0 / (k + 1) as f64);
        k += 2;
    }
    // energy' = (1/8) r w^2, w = psi_s + sin psi / r - C0 (even).
    let w_order = kmax - 1;
    let mut w = row();
    let mut k = 0;
    while k <= w_order {
        let mut acc = psi_s[k] + sor[k] * one;
        if k == 0 {
            acc += one * (-c0_t);
        }
        w[k] = acc;
        k += 2;
    }
    let mut w2 = row();
    let mut k = 0;
    while k <= w_order {
        w2[k] = dot(zero, &w, &w, k, 0, k, 1.0);
        k += 2;
    }
    let mut k = 1;
    while k <= w_order + 1 {
        energy[k + 1] = dot(zero, &r, &w2, k, 1, k, 0.125) * (1.0 / (k + 1) as f64);
        k += 2;
    }

    PowerRows {
        psi,
        psi_s,
        gamma,
        r,
        z,
        area,
        volume,
        energy,
        kmax,
    }
}

impl<T: Scalar> PowerRows<T> {
    fn rows(&self) -> [&Row<T>; idx::LEN] {
        let mut out = [&self.psi; idx::LEN];
        out[idx::PSI_S] = &self.psi_s;
        out[idx::GAMMA] = &self.gamma;
        out[idx::R] = &self.r;
        out[idx::Z] = &self.z;
        out[idx::AREA] = &self.area;
        out[idx::VOLUME] = &self.volume;
        out[idx::ENERGY] = &self.energy;
        out
    }

    fn check_order(&self, series_order: usize) {
        assert!(
            series_order % 2 == 1 && series_order < self.kmax,
            "series order {series_order} not held by an expansion through s^{}",
            self.kmax
        );
    }

    /// The full state at `s` of the expansion of order `series_order` (at most the order this
    /// one was computed for): each series summed as [`LogSeries::eval`] sums it.
    pub(crate) fn state_at(&self, series_order: usize, s: f64) -> [T; idx::LEN] {
        self.check_order(series_order);
        let orders = orders(series_order);
        let mut powers = [1.0; NK];
        for k in 1..NK {
            powers[k] = powers[k - 1] * s;
        }
        let mut y = [T::constant(0.0); idx::LEN];
        for (i, row) in self.rows().into_iter().enumerate() {
            let mut total = T::constant(0.0);
            let mut k = PARITY[i];
            while k <= orders[i] {
                total += row[k] * powers[k];
                k += 2;
            }
            y[i] = total;
        }
        y
    }

    /// [`PoleExpansion::truncation_estimate`] of the expansion of order `series_order`.
    pub(crate) fn truncation_estimate(&self, series_order: usize, s: f64) -> f64 {
        self.check_order(series_order);
        let k = series_order;
        let terms = |order: usize| {
            let (s_k, s_k1) = (s.powi(order as i32), s.powi((order - 1) as i32));
            [
                (self.psi[order].value() * s_k).abs() / s,
                (self.psi_s[order - 1].value() * s_k1).abs(),
                (self.gamma[order].value() * s_k).abs(),
            ]
        };
        super::pole::truncation_from(terms(k), (k >= 3).then(|| terms(k - 2)))
    }

    /// The first dropped terms of the expansion of order `next_order - 2`, read from this one
    /// as the terms of order `next_order` (see `dropped_terms` in [`super::pole`]).
    pub(crate) fn dropped_terms(&self, next_order: usize, s: f64) -> f64 {
        self.check_order(next_order);
        let k = next_order;
        let (s_k, s_k1) = (s.powi(k as i32), s.powi((k - 1) as i32));
        [
            (self.psi[k].value() * s_k).abs() / s,
            (self.psi_s[k - 1].value() * s_k1).abs(),
            (self.gamma[k].value() * s_k).abs(),
        ]
        .into_iter()
        .fold(0.0, f64::max)
    }

    /// The expansion of order `series_order` as log series (with no logarithms).
    pub(crate) fn expansion(&self, series_order: usize) -> PoleExpansion<T> {
        self.check_order(series_order);
        let orders = orders(series_order);
        let series = |i: usize, row: &Row<T>| {
            let mut out = LogSeries::zero(orders[i]);
            for (k, c) in row.iter().enumerate().take(orders[i] + 1) {
                if !c.is_zero() {
                    out.set(k, 0, *c);
                }
            }
            out
        };
        PoleExpansion {
            psi: series(idx::PSI, &self.psi),
            psi_s: series(idx::PSI_S, &self.psi_s),
            gamma: series(idx::GAMMA, &self.gamma),
            r: series(idx::R, &self.r),
            z: series(idx::Z, &self.z),
            area: series(idx::AREA, &self.area),
            volume: series(idx::VOLUME, &self.volume),
            energy: series(idx::ENERGY, &self.energy),
            series_order,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::series::logseries::MAX_LOG;
    use crate::series::pole::MAX_SERIES_ORDER;
    use crate::series::recursion::expand_recursive;
    use crate::series::scalar::Dual;

    /// `(a, sigma, pressure, c0)`: generic, the sphere, and mixed signs.
    const CASES: [(f64, f64, f64, f64); 5] = [
        (1.3, 8.0, -20.0, 0.7),
        (1.0, 3.0, -6.0, 0.0),
        (0.9, -5.1, 11.3, 0.0),
        (2.0, 3.0, 6.0, -1.5),
        (-0.4, 0.0, 0.0, 2.2),
    ];

    fn series_of<T: Scalar>(e: &PoleExpansion<T>) -> [(&'static str, &LogSeries<T>); 8] {
        [
            ("psi", &e.psi),
            ("psi_s", &e.psi_s),
            ("gamma", &e.gamma),
            ("r", &e.r),
            ("z", &e.z),
            ("area", &e.area),
            ("volume", &e.volume),
            ("energy", &e.energy),
        ]
    }

    /// Every coefficient and accuracy of `fast` equals that of `general`, exactly.
    fn assert_same<T: Scalar + PartialEq>(fast: &PoleExpansion<T>, general: &PoleExpansion<T>) {
        assert_eq!(fast.series_order, general.series_order);
        for ((name, f), (_, g)) in series_of(fast).into_iter().zip(series_of(general)) {
            assert_eq!(f.order(), g.order(), "{name}: accuracy");
            for k in 0..=MAX_ORDER {
                for j in 0..=MAX_LOG {
                    assert_eq!(
                        f.coeff(k, j),
                        g.coeff(k, j),
                        "{name} s^{k} ln^{j} s at order {}",
                        fast.series_order
                    );
                }
            }
        }
    }

    /// With `eta = 0` the log-free recursion gives the general recursion's series bit for bit,
    /// values and derivatives, at every order, computed for that order or read truncated from
    /// the highest.
    #[test]
    fn power_series_equal_the_general_recursion() {
        let seed = |value, i| Dual::<4>::variable(value, i);
        for (a, sigma, pressure, c0) in CASES {
            let top = expand_power(a, sigma, pressure, c0, MAX_SERIES_ORDER + 1);
            let top_dual = expand_power(
                seed(a, 0),
                seed(sigma, 2),
                seed(pressure, 3),
                c0,
                MAX_SERIES_ORDER + 1,
            );
            for order in (1..=MAX_SERIES_ORDER).step_by(2) {
                let general =
                    expand_recursive::<f64, { MAX_LOG + 1 }>(a, 0.0, sigma, pressure, c0, order);
                let fast = expand_power(a, sigma, pressure, c0, order + 1);
                assert_same(&fast.expansion(order), &general);
                assert_same(&top.expansion(order), &general);

                let general = expand_recursive::<Dual<4>, { MAX_LOG + 1 }>(
                    seed(a, 0),
                    Dual::constant(0.0),
                    seed(sigma, 2),
                    seed(pressure, 3),
                    c0,
                    order,
                );
                assert_same(&top_dual.expansion(order), &general);
                for s in [1e-3, 0.03, 0.1, 0.4] {
                    assert_eq!(top_dual.state_at(order, s), general.state_at(s));
                    assert_eq!(
                        top_dual.truncation_estimate(order, s),
                        general.truncation_estimate(s)
                    );
                }
            }
        }
    }

    #[test]
    fn parity_holds_in_the_general_recursion() {
        // The premise of the log-free path: with eta = 0 the general recursion leaves every
        // coefficient of the wrong parity exactly zero, and needs no logarithms.
        for (a, sigma, pressure, c0) in CASES {
            let e = expand_recursive::<f64, 1>(a, 0.0, sigma, pressure, c0, MAX_SERIES_ORDER);
            for (i, (name, series)) in series_of(&e).into_iter().enumerate() {
                for k in 0..=series.order() {
                    if k % 2 != PARITY[i] {
                        assert!(series.log_degree(k).is_none(), "{name} has s^{k}");
                    }
                }
            }
        }
    }
}
