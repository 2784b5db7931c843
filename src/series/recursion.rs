//! The pole expansion computed order by order (Taylor mode): every coefficient once, no
//! temporaries. This is the general path behind [`super::pole::expand`] (a force-free pole
//! takes the log-free form of it in module `series::power`); the simple fixed-point
//! form in [`super::pole::expand_reference`] computes the same series with the generic algebra
//! and the tests hold the two to round-off.
//!
//! Write every series as `X = sum_k s^k X_k(L)` with `L = ln s` and `X_k` a polynomial in `L`.
//! The Euler operator acts order by order, `theta (s^k X_k) = s^k (k + D) X_k` with
//! `D = d/dL`, and `int_0^s t^k X_k dt = s^(k+1) ((k+1) + D)^(-1) X_k`. With
//! `theta psi = th`, `sin psi = psi + S^`, `cos psi = C`, `rho = r/s`, `v = 1/rho`:
//!
//! ```text
//!   (k + D) S^_k = sum_{i=1}^{k-1} th_i C_{k-i}          (theta sin = cos theta psi)
//!   (k + D) C_k  = -sum_{i=1}^{k-1} th_i S_{k-i}          (theta cos = -sin theta psi)
//!   r_{k+1}      = ((k+1) + D)^(-1) C_k,   v_k = -sum_{i=1}^{k} rho_i v_{k-i}
//!   E_k          = S^_k + sum_{i=1}^{k-1} S_i C_{k-i}     (E = sin psi cos psi - psi)
//!   Lpole_k psi_k = [E v^2 + psi (v^2 - 1) - th (q - 1) + (P/2) s^2 r C + s (gamma S - eta C) v]_k
//! ```
//!
//! with `q = C v`. Each right side needs only orders below `k` of `psi`, so the orders are
//! filled in sequence; `gamma_k` follows from `(gamma_s)_(k-1)`, which needs `psi_k`.

use super::logseries::{LogSeries, MAX_LOG, MAX_ORDER};
use super::pole::PoleExpansion;
use super::scalar::Scalar;
use std::f64::consts::PI;

const NK: usize = MAX_ORDER + 1;

/// A polynomial in `L = ln s` (coefficients of `L^0 .. L^(len-1)`, at most `J` of them).
#[derive(Clone, Copy)]
struct Poly<T: Scalar, const J: usize> {
    c: [T; J],
    len: usize,
}

impl<T: Scalar, const J: usize> Poly<T, J> {
    fn zero() -> Self {
        Self {
            c: [T::constant(0.0); J],
            len: 0,
        }
    }

    /// The constant `value`; an exact zero is the empty polynomial (so a vanishing `eta`
    /// brings no logarithms, see [`expand_log_capacity`]).
    fn constant(value: T) -> Self {
        let mut p = Self::zero();
        if !value.is_zero() {
            p.c[0] = value;
            p.len = 1;
        }
        p
    }

    /// `self += factor * a * b`.
    fn add_product(&mut self, a: &Self, b: &Self, factor: f64) {
        if a.len == 0 || b.len == 0 {
            return;
        }
        let len = a.len + b.len - 1;
        assert!(len <= J, "log power exceeds the capacity J");
        for (i, x) in a.c[..a.len].iter().enumerate() {
            let xf = *x * factor;
            for (j, y) in b.c[..b.len].iter().enumerate() {
                self.c[i + j] += xf * *y;
            }
        }
        self.len = self.len.max(len);
    }

    /// `self += factor * a`.
    fn add_scaled(&mut self, a: &Self, factor: T) {
        for j in 0..a.len {
            self.c[j] += a.c[j] * factor;
        }
        self.len = self.len.max(a.len);
    }

    /// `(k + D) self`.
    fn apply_k_plus_d(&self, k: f64) -> Self {
        let mut out = Self::zero();
        for j in 0..self.len {
            let next = if j + 1 < self.len {
                self.c[j + 1] * (j + 1) as f64
            } else {
                T::constant(0.0)
            };
            out.c[j] = self.c[j] * k + next;
        }
        out.len = self.len;
        out
    }

    /// `(k + D)^(-1) self` for `k > 0`: `X_j = (Y_j - (j+1) X_(j+1)) / k` from the top.
    fn solve_k_plus_d(&self, k: f64) -> Self {
        let mut out = Self::zero();
        let inv = 1.0 / k;
        for j in (0..self.len).rev() {
            let next = if j + 1 < self.len {
                out.c[j + 1] * (j + 1) as f64
            } else {
                T::constant(0.0)
            };
            out.c[j] = (self.c[j] - next) * inv;
        }
        out.len = self.len;
        out
    }

    /// Solves `Lpole_k X = self`, `Lpole_k = (k^2-1) + 2k D + D^2` on `s^k L^j`; for `k = 1`
    /// the resonant part is `(2 + D) D X`, solved for `D X` and integrated, with `X_0 = a`.
    fn solve_pole_operator(&self, k: usize, a: T) -> Self {
        let mut out = Self::zero();
        if k == 1 {
            assert!(self.len < J, "log power exceeds the capacity J");
            // 2 (j+1) X_(j+1) + (j+1)(j+2) X_(j+2) = Y_j
            for j in (0..self.len).rev() {
                let next = if j + 2 <= self.len {
                    out.c[j + 2] * ((j + 1) * (j + 2)) as f64
                } else {
                    T::constant(0.0)
                };
                out.c[j + 1] = (self.c[j] - next) * (1.0 / (2 * (j + 1)) as f64);
            }
            out.c[0] = a;
            out.len = self.len + 1;
        } else {
            let kf = k as f64;
            let inv = 1.0 / (kf * kf - 1.0);
            for j in (0..self.len).rev() {
                let mut acc = self.c[j];
                if j + 1 < self.len {
                    acc = acc - out.c[j + 1] * (2.0 * kf * (j + 1) as f64);
                }
                if j + 2 < self.len {
                    acc = acc - out.c[j + 2] * ((j + 1) * (j + 2)) as f64;
                }
                out.c[j] = acc * inv;
            }
            out.len = self.len;
        }
        out
    }
}

/// A series stored order by order.
#[derive(Clone, Copy)]
struct Rows<T: Scalar, const J: usize> {
    k: [Poly<T, J>; NK],
}

impl<T: Scalar, const J: usize> Rows<T, J> {
    fn zero() -> Self {
        Self {
            k: [Poly::zero(); NK],
        }
    }

    /// `out += factor * sum_{i in lo..=hi} a_i b_(k-i)`.
    fn cauchy_into(
        out: &mut Poly<T, J>,
        a: &Self,
        b: &Self,
        k: usize,
        lo: usize,
        hi: usize,
        f: f64,
    ) {
        for i in lo..=hi.min(k) {
            out.add_product(&a.k[i], &b.k[k - i], f);
        }
    }

    fn into_series(self, order: usize) -> LogSeries<T> {
        const { assert!(J <= MAX_LOG + 1) };
        let mut series = LogSeries::zero(order);
        for (k, poly) in self.k.iter().enumerate().take(order + 1) {
            for j in 0..poly.len {
                if !poly.c[j].is_zero() {
                    series.set(k, j, poly.c[j]);
                }
            }
        }
        series
    }
}

/// The pole expansion, by [`expand_recursive`] with the capacity in powers of `ln s` it needs,
/// `series_order + 3`; when `eta` and all its derivatives vanish there are no logarithms
/// (every log term carries a factor `eta`), and the log-free recursion of module
/// `series::power` gives the same coefficients, bit for bit, at a fraction of the cost. The series themselves have degree at most `k` at `s^k` with
/// `k <= series_order + 1` (`gamma_k`, the energy); the working sums are one degree higher
/// before their top terms cancel (`psi_3` has `ln^2 s`, its right side a nominal `ln^3 s`),
/// and their lengths count the nominal degree. The capacity is asserted on every product;
/// the tests run every order with `eta != 0`. The small capacities keep the working set in
/// cache: the recursion is the cost of a pole start.
pub(crate) fn expand_log_capacity<T: Scalar>(
    a: T,
    eta: T,
    sigma: T,
    pressure: T,
    c0: f64,
    series_order: usize,
) -> PoleExpansion<T> {
    if eta.is_zero() {
        return super::power::expand_power(a, sigma, pressure, c0, series_order + 1)
            .expansion(series_order);
    }
    match series_order {
        1 => expand_recursive::<T, 4>(a, eta, sigma, pressure, c0, series_order),
        3 => expand_recursive::<T, 6>(a, eta, sigma, pressure, c0, series_order),
        5 => expand_recursive::<T, 8>(a, eta, sigma, pressure, c0, series_order),
        7 => expand_recursive::<T, 10>(a, eta, sigma, pressure, c0, series_order),
        _ => expand_recursive::<T, { MAX_LOG + 1 }>(a, eta, sigma, pressure, c0, series_order),
    }
}

/// The pole expansion with `psi` exact through `s^(series_order + 1)`; see the module docs.
pub(super) fn expand_recursive<T: Scalar, const J: usize>(
    a: T,
    eta: T,
    sigma: T,
    pressure: T,
    c0: f64,
    series_order: usize,
) -> PoleExpansion<T> {
    let kmax = series_order + 1; // psi, sin psi, gamma exact through s^kmax
    assert!(
        kmax + 3 <= MAX_ORDER + 1,
        "series order too high for the storage"
    );
    let one = T::constant(1.0);
    let c0_t = T::constant(c0);

    let mut psi = Rows::zero();
    let mut th = Rows::zero(); // theta psi
    let mut s_hat = Rows::zero(); // sin psi - psi
    let mut sin = Rows::zero();
    let mut cos = Rows::zero();
    let mut r = Rows::zero();
    let mut v = Rows::zero(); // s / r
    let mut v2 = Rows::zero(); // v^2
    let mut q = Rows::zero(); // s cos psi / r
    let mut gamma = Rows::zero();
    let mut gsc = Rows::zero(); // gamma sin psi - eta cos psi
    let mut psi_s = Rows::zero();
    let mut sor = Rows::zero(); // sin psi / r
    let mut r_cos = Rows::zero();
    let mut r_sin = Rows::zero();

    cos.k[0] = Poly::constant(one);
    r.k[1] = Poly::constant(one);
    v.k[0] = Poly::constant(one);
    v2.k[0] = Poly::constant(one);
    q.k[0] = Poly::constant(one);
    gsc.k[0] = Poly::constant(-eta);

    // Fills sin^, cos, r, v, v^2, q at order k from lower orders of psi.
    let geometry = |k: usize,
                    th: &Rows<T, J>,
                    s_hat: &mut Rows<T, J>,
                    sin: &Rows<T, J>,
                    cos: &mut Rows<T, J>,
                    r: &mut Rows<T, J>,
                    v: &mut Rows<T, J>,
                    v2: &mut Rows<T, J>,
                    q: &mut Rows<T, J>| {
        let kf = k as f64;
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, th, cos, k, 1, k - 1, 1.0);
        s_hat.k[k] = acc.solve_k_plus_d(kf);
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, th, sin, k, 1, k - 1, -1.0);
        cos.k[k] = acc.solve_k_plus_d(kf);
        if k + 1 < NK {
            r.k[k + 1] = cos.k[k].solve_k_plus_d(kf + 1.0);
        }
        // rho_i = r_(i+1)
        let mut acc = Poly::zero();
        for i in 1..=k {
            if i + 1 < NK {
                acc.add_product(&r.k[i + 1], &v.k[k - i], -1.0);
            }
        }
        v.k[k] = acc;
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, v, v, k, 0, k, 1.0);
        v2.k[k] = acc;
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, cos, v, k, 0, k, 1.0);
        q.k[k] = acc;
    };

    let mut e = Rows::zero(); // sin psi cos psi - psi
    for k in 1..=kmax {
        geometry(
            k, &th, &mut s_hat, &sin, &mut cos, &mut r, &mut v, &mut v2, &mut q,
        );
        // E_k = S^_k + sum_{i=1}^{k-1} S_i C_(k-i)
        let mut e_k = s_hat.k[k];
        Rows::cauchy_into(&mut e_k, &sin, &cos, k, 1, k - 1, 1.0);
        e.k[k] = e_k;
        // (gamma sin psi - eta cos psi) at order k-1 needs gamma and sin psi below k-1 only.
        if k >= 2 {
            let m = k - 1;
            let mut acc = Poly::zero();
            Rows::cauchy_into(&mut acc, &gamma, &sin, m, 1, m - 1, 1.0);
            acc.add_scaled(&cos.k[m], -eta);
            gsc.k[m] = acc;
        }
        // The right side of the psi recursion at order k (module documentation).
        let mut rhs = Poly::zero();
        Rows::cauchy_into(&mut rhs, &e, &v2, k, 1, k, 1.0);
        for i in 1..k {
            rhs.add_product(&psi.k[i], &v2.k[k - i], 1.0); // psi (v^2 - 1): v2_0 excluded
            rhs.add_product(&th.k[i], &q.k[k - i], -1.0); // -th (q - 1): q_0 excluded
        }
        if k >= 2 {
            rhs.add_scaled(&r_cos.k[k - 2], pressure * 0.5);
        }
        Rows::cauchy_into(&mut rhs, &gsc, &v, k - 1, 0, k - 1, 1.0);

        psi.k[k] = rhs.solve_pole_operator(k, a);
        th.k[k] = psi.k[k].apply_k_plus_d(k as f64);
        let mut s_k = s_hat.k[k];
        s_k.add_scaled(&psi.k[k], one);
        sin.k[k] = s_k;

        // psi_s, sin psi / r and gamma_s at order k-1, then gamma_k.
        let m = k - 1;
        psi_s.k[m] = th.k[k];
        let mut acc = Poly::zero();
        for i in 0..=m {
            acc.add_product(&sin.k[i + 1], &v.k[m - i], 1.0);
        }
        sor.k[m] = acc;
        let mut g = Poly::zero();
        for i in 0..=m {
            let mut diff = psi_s.k[i];
            diff.add_scaled(&sor.k[i], -one);
            let mut sum = psi_s.k[m - i];
            sum.add_scaled(&sor.k[m - i], one);
            g.add_product(&diff, &sum, 0.5);
        }
        g.add_scaled(&psi_s.k[m], -c0_t);
        if m == 0 {
            g.add_scaled(&Poly::constant(one), T::constant(0.5 * c0 * c0) + sigma);
        }
        // r sin psi and r cos psi at order m (r_0 = 0).
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, &r, &sin, m, 1, m, 1.0);
        r_sin.k[m] = acc;
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, &r, &cos, m, 1, m, 1.0);
        r_cos.k[m] = acc;
        g.add_scaled(&r_sin.k[m], pressure);
        gamma.k[k] = g.solve_k_plus_d(k as f64);
    }
    // One more geometric order: cos through kmax + 1, r through kmax + 2.
    geometry(
        kmax + 1,
        &th,
        &mut s_hat,
        &sin,
        &mut cos,
        &mut r,
        &mut v,
        &mut v2,
        &mut q,
    );

    // Quadratures and the remaining outputs.
    let sin_order = kmax;
    let r_order = kmax + 2;
    let mut z = Rows::zero();
    let mut area = Rows::zero();
    let mut volume = Rows::zero();
    let mut energy = Rows::zero();
    let mut r2 = Rows::zero();
    for k in 0..=sin_order {
        z.k[k + 1] = sin.k[k].solve_k_plus_d((k + 1) as f64);
        let mut neg = Poly::zero();
        neg.add_scaled(&z.k[k + 1], T::constant(-1.0));
        z.k[k + 1] = neg;
    }
    let area_order = (r_order + 1).min(MAX_ORDER);
    for k in 1..area_order {
        let mut scaled = Poly::zero();
        scaled.add_scaled(&r.k[k], T::constant(2.0 * PI));
        area.k[k + 1] = scaled.solve_k_plus_d((k + 1) as f64);
    }
    // volume' = pi r^2 sin psi, exact through s^(sin_order + 2).
    let volume_integrand_order = sin_order + 2;
    for k in 0..=volume_integrand_order {
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, &r, &r, k, 1, k.saturating_sub(1), 1.0);
        r2.k[k] = acc;
    }
    for k in 0..=volume_integrand_order.min(MAX_ORDER - 1) {
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, &r2, &sin, k, 0, k, PI);
        volume.k[k + 1] = acc.solve_k_plus_d((k + 1) as f64);
    }
    // energy' = (1/8) r w^2 with w = psi_s + sin psi / r - C0, exact through s^(kmax - 1 + 1).
    let w_order = kmax - 1;
    let mut w = Rows::zero();
    for k in 0..=w_order {
        let mut acc = psi_s.k[k];
        acc.add_scaled(&sor.k[k], one);
        if k == 0 {
            acc.add_scaled(&Poly::constant(one), -c0_t);
        }
        w.k[k] = acc;
    }
    let mut w2 = Rows::zero();
    for k in 0..=w_order {
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, &w, &w, k, 0, k, 1.0);
        w2.k[k] = acc;
    }
    for k in 1..=w_order + 1 {
        let mut acc = Poly::zero();
        Rows::cauchy_into(&mut acc, &r, &w2, k, 1, k, 0.125);
        energy.k[k + 1] = acc.solve_k_plus_d((k + 1) as f64);
    }

    PoleExpansion {
        psi: psi.into_series(kmax),
        psi_s: psi_s.into_series(kmax - 1),
        gamma: gamma.into_series(kmax),
        r: r.into_series(r_order),
        z: z.into_series(sin_order + 1),
        area: area.into_series(area_order),
        volume: volume.into_series((volume_integrand_order + 1).min(MAX_ORDER)),
        energy: energy.into_series(w_order + 2),
        series_order,
    }
}
