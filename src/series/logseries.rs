//! Truncated series in `s` and `ln s`: the algebra the pole expansion is computed in.
//!
//! A [`LogSeries`] stands for
//!
//! ```text
//!     f(s) = sum_{k=0}^{K} sum_{j=0}^{J} c[k][j] s^k (ln s)^j  +  O(s^{K+1} (ln s)^p),
//! ```
//!
//! where `K` is the series' *accuracy* ([`LogSeries::order`]): every coefficient of `s^k` with
//! `k <= K` is exact, everything above is unknown and dropped. Near the pole of a vesicle with a
//! point force the tilt angle is `psi = a s - (eta/2) s ln s + O(s^3 ln^2 s)`, so the logarithms
//! multiply every power of `s`; since `s^k |ln s|^j = o(s^(k-1))` for every `j`, truncating by the
//! power of `s` alone is consistent.
//!
//! Every operation tracks the accuracy the way big-O arithmetic does: for a product,
//! `K(f g) = min(K_f + m_g, K_g + m_f)` with `m` the lowest power present; integration from 0
//! raises it by one, the derivative lowers it by one. Compositions (`sin`, `cos`,
//! `1/(1 + u)`) only take arguments with no `s^0` part, so their Taylor sums are finite.

use super::scalar::Scalar;

/// Highest power of `s` a series can hold.
pub const MAX_ORDER: usize = 11;
/// Highest power of `ln s` a series can hold.
pub const MAX_LOG: usize = MAX_ORDER;

const NK: usize = MAX_ORDER + 1;
const NJ: usize = MAX_LOG + 1;

/// A truncated series in `s^k (ln s)^j`; see the module documentation.
#[derive(Clone, Copy, Debug)]
pub struct LogSeries<T: Scalar> {
    c: [[T; NJ]; NK],
    /// Highest `j` that may be non-zero at each `k`; -1 if the whole order is zero.
    top: [i8; NK],
    /// Accuracy: coefficients of `s^k` are exact for `k <= order`.
    order: usize,
}

impl<T: Scalar> LogSeries<T> {
    /// The zero series, exact through `s^order`.
    pub fn zero(order: usize) -> Self {
        Self {
            c: [[T::constant(0.0); NJ]; NK],
            top: [-1; NK],
            order: order.min(MAX_ORDER),
        }
    }

    /// The constant `value`, exact through `s^order`.
    pub fn constant(value: T, order: usize) -> Self {
        let mut out = Self::zero(order);
        out.set(0, 0, value);
        out
    }

    /// `value * s^k (ln s)^j`, exact through `s^order`.
    pub fn monomial(value: T, k: usize, j: usize, order: usize) -> Self {
        let mut out = Self::zero(order);
        out.set(k, j, value);
        out
    }

    /// Accuracy: coefficients of `s^k` are exact for `k <= order()`.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The coefficient of `s^k (ln s)^j` (zero outside the stored range).
    pub fn coeff(&self, k: usize, j: usize) -> T {
        if k <= self.order && j < NJ {
            self.c[k][j]
        } else {
            T::constant(0.0)
        }
    }

    /// The highest power of `ln s` present at `s^k`, or `None` if that order is zero.
    pub fn log_degree(&self, k: usize) -> Option<usize> {
        if k > self.order {
            return None;
        }
        (0..=self.top[k].max(-1))
            .rev()
            .find(|&j| j >= 0 && !self.c[k][j as usize].is_zero())
            .map(|j| j as usize)
    }

    /// Sets the coefficient of `s^k (ln s)^j`; terms above the accuracy are ignored.
    pub fn set(&mut self, k: usize, j: usize, value: T) {
        assert!(j < NJ, "log power {j} exceeds MAX_LOG");
        if k > self.order {
            return;
        }
        self.c[k][j] = value;
        self.top[k] = self.top[k].max(j as i8);
    }

    fn add_to(&mut self, k: usize, j: usize, value: T) {
        if k > self.order {
            return;
        }
        assert!(j < NJ, "log power {j} exceeds MAX_LOG");
        self.c[k][j] += value;
        self.top[k] = self.top[k].max(j as i8);
    }

    /// The lowest power of `s` present (`MAX_ORDER + 1` for the zero series).
    pub fn lowest(&self) -> usize {
        (0..=self.order)
            .find(|&k| self.log_degree(k).is_some())
            .unwrap_or(MAX_ORDER + 1)
    }

    /// `self += f(other)` coefficient by coefficient, in place.
    fn add_mapped(&mut self, other: &Self, f: impl Fn(T) -> T) {
        self.order = self.order.min(other.order);
        for k in 0..=self.order {
            for j in 0..=other.top[k].max(-1) {
                let j = j as usize;
                self.add_to(k, j, f(other.c[k][j]));
            }
        }
    }

    /// `self = f(self)` coefficient by coefficient, in place.
    fn map_in_place(&mut self, f: impl Fn(T) -> T) {
        for k in 0..=self.order {
            for j in 0..=self.top[k].max(-1) {
                let j = j as usize;
                self.c[k][j] = f(self.c[k][j]);
            }
        }
    }

    /// `self += factor * other`, in place.
    pub fn add_scaled(&mut self, other: &Self, factor: T) {
        self.add_mapped(other, |v| v * factor);
    }

    /// `self += factor * other` for a real factor, in place.
    pub fn add_scaled_f64(&mut self, other: &Self, factor: f64) {
        self.add_mapped(other, |v| v * factor);
    }

    /// `self + other`.
    pub fn add(&self, other: &Self) -> Self {
        let mut out = *self;
        out.add_scaled_f64(other, 1.0);
        out
    }

    /// `self - other`.
    pub fn sub(&self, other: &Self) -> Self {
        let mut out = *self;
        out.add_scaled_f64(other, -1.0);
        out
    }

    /// `factor * self`.
    pub fn scale(&self, factor: T) -> Self {
        let mut out = *self;
        out.scale_in_place(factor);
        out
    }

    /// `factor * self` for a real factor.
    pub fn scale_f64(&self, factor: f64) -> Self {
        let mut out = *self;
        out.map_in_place(|v| v * factor);
        out
    }

    /// `self + value` (a constant).
    pub fn add_constant(&self, value: T) -> Self {
        let mut out = *self;
        out.add_to(0, 0, value);
        out
    }

    /// `self += value` (a constant), in place.
    pub fn add_to_constant(&mut self, value: T) {
        self.add_to(0, 0, value);
    }

    /// `self *= factor`, in place.
    pub fn scale_in_place(&mut self, factor: T) {
        self.map_in_place(|v| v * factor);
    }

    /// Accuracy of the product of `self` and `other` (the big-O rule).
    fn product_order(&self, other: &Self) -> usize {
        (self.order + other.lowest())
            .min(other.order + self.lowest())
            .min(MAX_ORDER)
    }

    /// `self += factor * a * b`, in place, without forming the product.
    pub fn add_product(&mut self, a: &Self, b: &Self, factor: f64) {
        let order = self.order.min(a.product_order(b));
        self.order = order;
        for k1 in 0..=a.order.min(order) {
            if a.top[k1] < 0 {
                continue;
            }
            for k2 in 0..=b.order.min(order - k1) {
                if b.top[k2] < 0 {
                    continue;
                }
                let row_a = &a.c[k1];
                let row_b = &b.c[k2];
                let k = k1 + k2;
                for (j1, x) in row_a.iter().enumerate().take(a.top[k1] as usize + 1) {
                    let xf = *x * factor;
                    for (j2, y) in row_b.iter().enumerate().take(b.top[k2] as usize + 1) {
                        self.c[k][j1 + j2] += xf * *y;
                    }
                }
                self.top[k] = self.top[k].max(a.top[k1] + b.top[k2]);
            }
        }
    }

    /// The truncated product; its accuracy follows the big-O rule of the module documentation.
    pub fn mul(&self, other: &Self) -> Self {
        let mut out = Self::zero(self.product_order(other));
        out.add_product(self, other, 1.0);
        out
    }

    /// `s * self`.
    pub fn shift_up(&self) -> Self {
        let mut out = Self::zero((self.order + 1).min(MAX_ORDER));
        for k in (0..=self.order.min(MAX_ORDER - 1)).rev() {
            out.c[k + 1] = self.c[k];
            out.top[k + 1] = self.top[k];
        }
        out
    }

    /// `self / s`; the series must have no `s^0` terms.
    pub fn shift_down(&self) -> Self {
        debug_assert!(self.top[0] < 0 || self.c[0].iter().all(|v| v.is_zero()));
        let mut out = Self::zero(self.order.saturating_sub(1));
        for k in 1..=self.order {
            out.c[k - 1] = self.c[k];
            out.top[k - 1] = self.top[k];
        }
        out
    }

    /// The Euler operator `s d/ds`, which keeps every power of `s`:
    /// `s d/ds [s^k L^j] = s^k (k L^j + j L^(j-1))` with `L = ln s`.
    pub fn theta(&self) -> Self {
        let mut out = Self::zero(self.order);
        for k in 0..=self.order {
            for j in 0..=self.top[k].max(-1) {
                let j = j as usize;
                let v = self.c[k][j];
                if k > 0 {
                    out.add_to(k, j, v * k as f64);
                }
                if j > 0 {
                    out.add_to(k, j - 1, v * j as f64);
                }
            }
        }
        out
    }

    /// `d/ds self`; the series may hold `s^0` only as a constant (no `ln s` there).
    pub fn derivative(&self) -> Self {
        debug_assert!((1..NJ).all(|j| self.c[0][j].is_zero()));
        let mut th = self.theta();
        th.c[0] = [T::constant(0.0); NJ];
        th.top[0] = -1;
        th.shift_down()
    }

    /// `int_0^s self`, using
    /// `int_0^s t^k L^j dt = s^(k+1) sum_{i=0}^{j} (-1)^i j!/(j-i)! L^(j-i) / (k+1)^(i+1)`.
    pub fn integral(&self) -> Self {
        let mut out = Self::zero((self.order + 1).min(MAX_ORDER));
        for k in 0..=self.order.min(MAX_ORDER - 1) {
            for j in 0..=self.top[k].max(-1) {
                let j = j as usize;
                let v = self.c[k][j];
                let kp = (k + 1) as f64;
                // factor = (-1)^i j!/(j-i)! / (k+1)^(i+1)
                let mut factor = 1.0 / kp;
                for i in 0..=j {
                    out.add_to(k + 1, j - i, v * factor);
                    factor *= -((j - i) as f64) / kp;
                }
            }
        }
        out
    }

    /// `M` power series `sum_n coefficients[m](n) x^n` in one pass over the powers of a series
    /// `x` without an `s^0` part; `coefficients[m](0)` is the constant term. Each sum stops once
    /// `x^n` lies wholly beyond its own accuracy.
    pub fn power_series<const M: usize>(&self, coefficients: [fn(usize) -> f64; M]) -> [Self; M] {
        let lowest = self.lowest();
        debug_assert!(
            lowest >= 1,
            "power series need an argument that vanishes at s = 0"
        );
        let mut sums = coefficients.map(|c| Self::constant(T::constant(c(0)), MAX_ORDER));
        let mut power = *self;
        let mut n = 1;
        loop {
            let live = sums.iter().map(|s| s.order).max().unwrap_or(0);
            if n * lowest > live {
                break;
            }
            for (sum, c) in sums.iter_mut().zip(coefficients) {
                let c = c(n);
                if c != 0.0 && n * lowest <= sum.order {
                    sum.add_scaled_f64(&power, c);
                }
            }
            n += 1;
            power = power.mul(self);
        }
        sums
    }

    /// `sin(self)` and `cos(self)` for a series without an `s^0` part.
    pub fn sin_cos(&self) -> (Self, Self) {
        let [sin, cos] = self.power_series([sin_coefficient, cos_coefficient]);
        (sin, cos)
    }

    /// `1 / (1 + self)` for a series without an `s^0` part.
    pub fn recip_one_plus(&self) -> Self {
        let [inverse] = self.power_series([sign]);
        inverse
    }

    /// The value at `s > 0`.
    pub fn eval(&self, s: f64) -> T {
        let ln_s = s.ln();
        let mut total = T::constant(0.0);
        let mut s_k = 1.0;
        for k in 0..=self.order {
            total += self.eval_order(k, s_k, ln_s);
            s_k *= s;
        }
        total
    }

    /// The part of order `s^k` evaluated at `s > 0`.
    pub fn eval_term(&self, k: usize, s: f64) -> T {
        self.eval_order(k, s.powi(k as i32), s.ln())
    }

    fn eval_order(&self, k: usize, s_k: f64, ln_s: f64) -> T {
        if k > self.order || self.top[k] < 0 {
            return T::constant(0.0);
        }
        // Horner in ln s.
        let mut acc = T::constant(0.0);
        for j in (0..=self.top[k] as usize).rev() {
            acc = acc * ln_s + self.c[k][j];
        }
        acc * s_k
    }
}

/// Taylor coefficient of `x^n` in `sin x`.
pub fn sin_coefficient(n: usize) -> f64 {
    if n % 2 == 1 {
        sign((n - 1) / 2) / factorial(n)
    } else {
        0.0
    }
}

/// Taylor coefficient of `x^n` in `cos x`.
pub fn cos_coefficient(n: usize) -> f64 {
    if n.is_multiple_of(2) {
        sign(n / 2) / factorial(n)
    } else {
        0.0
    }
}

/// Taylor coefficient of `x^n` in `sin x cos x - x = sin(2x)/2 - x`: `(-4)^m / (2m+1)!` for
/// `n = 2m + 1 >= 3`.
pub fn sin_cos_minus_identity_coefficient(n: usize) -> f64 {
    if n % 2 == 1 && n >= 3 {
        let m = (n - 1) / 2;
        sign(m) * 4f64.powi(m as i32) / factorial(n)
    } else {
        0.0
    }
}

fn sign(n: usize) -> f64 {
    if n.is_multiple_of(2) { 1.0 } else { -1.0 }
}

fn factorial(n: usize) -> f64 {
    (1..=n).map(|i| i as f64).product()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    type S = LogSeries<f64>;

    /// psi = a s + b s ln s, accurate through s^2.
    fn log_linear(a: f64, b: f64, order: usize) -> S {
        let mut x = S::zero(order);
        x.set(1, 0, a);
        x.set(1, 1, b);
        x
    }

    #[test]
    fn integral_inverts_derivative() {
        let mut f = S::zero(7);
        f.set(1, 0, 0.3);
        f.set(1, 1, -1.2);
        f.set(3, 3, 0.7);
        f.set(3, 1, 2.0);
        f.set(5, 2, -0.4);
        let back = f.derivative().integral();
        for k in 0..=6 {
            for j in 0..=5 {
                assert_relative_eq!(back.coeff(k, j), f.coeff(k, j), epsilon = 1e-14);
            }
        }
    }

    #[test]
    fn integral_matches_quadrature() {
        // int_0^x t^2 ln^2 t dt at x = 0.3 by composite Simpson on a log-free substitution.
        let f = S::monomial(1.0, 2, 2, 9);
        let x = 0.3;
        let exact = f.integral().eval(x);
        let n = 20_000;
        let h = x / n as f64;
        let g = |t: f64| {
            if t == 0.0 {
                0.0
            } else {
                t * t * t.ln() * t.ln()
            }
        };
        let mut simpson = g(0.0) + g(x);
        for i in 1..n {
            simpson += g(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        simpson *= h / 3.0;
        assert_relative_eq!(exact, simpson, max_relative = 1e-9);
    }

    #[test]
    fn sin_cos_agree_with_libm_and_track_accuracy() {
        let x = log_linear(0.8, -0.6, 8);
        let (sn, cs) = x.sin_cos();
        assert_eq!(sn.order(), 8);
        assert_eq!(cs.order(), 9);
        let s = 0.05;
        let psi = x.eval(s);
        // The truncation error of sin and cos at accuracy 8 is O(s^9 ln^9 s).
        assert_relative_eq!(sn.eval(s), psi.sin(), epsilon = 1e-12);
        assert_relative_eq!(cs.eval(s), psi.cos(), epsilon = 1e-12);
    }

    #[test]
    fn accuracy_follows_big_o_rule() {
        let x = log_linear(1.0, 0.5, 2); // error O(s^3)
        let sq = x.mul(&x); // lowest 2, error O(s^4): exact through s^3
        assert_eq!(sq.order(), 3);
        assert_eq!(x.integral().order(), 3);
        assert_eq!(x.shift_down().order(), 1);
        assert_eq!(x.derivative().order(), 1);
    }

    #[test]
    fn reciprocal_inverts() {
        let mut u = S::zero(9);
        u.set(2, 2, 0.3);
        u.set(2, 0, -0.1);
        u.set(4, 1, 0.05);
        let inv = u.recip_one_plus();
        let one = inv.mul(&u.add_constant(1.0));
        assert_relative_eq!(one.coeff(0, 0), 1.0);
        for k in 1..=9 {
            for j in 0..=MAX_LOG {
                assert_relative_eq!(one.coeff(k, j), 0.0, epsilon = 1e-14);
            }
        }
    }

    #[test]
    fn theta_is_s_times_derivative() {
        let mut f = S::zero(9);
        f.set(3, 2, 1.5);
        f.set(1, 1, -0.5);
        let s = 0.2;
        let lhs = f.theta().eval(s);
        let rhs = s * f.derivative().eval(s);
        assert_relative_eq!(lhs, rhs, epsilon = 1e-15);
    }
}
