//! The number types the pole series is computed in: `f64` for values, [`Dual`] for values
//! together with their exact first derivatives with respect to the series parameters.
//!
//! The series algebra ([`super::LogSeries`]) only adds, subtracts and multiplies coefficients
//! and scales them by real numbers, so a commutative ring over `f64` is all it needs; forward-mode
//! dual numbers carry the derivatives of every coefficient through the same code.

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A commutative ring over `f64`, as used by the series algebra.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Mul<f64, Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + std::fmt::Debug
{
    /// The constant `x` (zero derivative).
    fn constant(x: f64) -> Self;
    /// The real part.
    fn value(&self) -> f64;
    /// `true` if the value and every derivative are exactly zero.
    fn is_zero(&self) -> bool;
}

impl Scalar for f64 {
    #[inline]
    fn constant(x: f64) -> Self {
        x
    }
    #[inline]
    fn value(&self) -> f64 {
        *self
    }
    #[inline]
    fn is_zero(&self) -> bool {
        *self == 0.0
    }
}

/// A forward-mode dual number: a value and its gradient with respect to `N` seeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub re: f64,
    /// The derivatives with respect to the `N` seeded variables.
    pub eps: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// The independent variable number `index` with value `re` (unit derivative in slot `index`).
    ///
    /// # Panics
    /// If `index >= N` (a programming error, never user input).
    pub fn variable(re: f64, index: usize) -> Self {
        let mut eps = [0.0; N];
        eps[index] = 1.0;
        Self { re, eps }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(self, rhs: Self) -> Self {
        let mut eps = self.eps;
        for (e, r) in eps.iter_mut().zip(rhs.eps) {
            *e += r;
        }
        Self {
            re: self.re + rhs.re,
            eps,
        }
    }
}

impl<const N: usize> AddAssign for Dual<N> {
    #[inline]
    fn add_assign(&mut self, rhs: Self) {
        self.re += rhs.re;
        for (e, r) in self.eps.iter_mut().zip(rhs.eps) {
            *e += r;
        }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(self, rhs: Self) -> Self {
        let mut eps = self.eps;
        for (e, r) in eps.iter_mut().zip(rhs.eps) {
            *e -= r;
        }
        Self {
            re: self.re - rhs.re,
            eps,
        }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, rhs: Self) -> Self {
        let mut eps = [0.0; N];
        for ((e, a), b) in eps.iter_mut().zip(self.eps).zip(rhs.eps) {
            *e = a * rhs.re + self.re * b;
        }
        Self {
            re: self.re * rhs.re,
            eps,
        }
    }
}

impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, rhs: f64) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e *= rhs;
        }
        Self {
            re: self.re * rhs,
            eps,
        }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self * -1.0
    }
}

impl<const N: usize> Scalar for Dual<N> {
    #[inline]
    fn constant(x: f64) -> Self {
        Self {
            re: x,
            eps: [0.0; N],
        }
    }
    #[inline]
    fn value(&self) -> f64 {
        self.re
    }
    #[inline]
    fn is_zero(&self) -> bool {
        self.re == 0.0 && self.eps.iter().all(|e| *e == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_rule_holds() {
        let x = Dual::<2>::variable(3.0, 0);
        let y = Dual::<2>::variable(-2.0, 1);
        // f = x^2 y + 5 x - y, df/dx = 2 x y + 5 = -7, df/dy = x^2 - 1 = 8
        let f = x * x * y + x * 5.0 - y;
        assert_eq!(f.re, -18.0 + 15.0 + 2.0);
        assert_eq!(f.eps, [-7.0, 8.0]);
    }

    #[test]
    fn constants_have_no_derivative() {
        let c = Dual::<3>::constant(1.5);
        assert!(c.eps.iter().all(|e| *e == 0.0));
        assert!(!c.is_zero());
        assert!(Dual::<3>::constant(0.0).is_zero());
    }
}
