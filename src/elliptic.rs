//! Elliptic integrals, for the arclength of a spheroid's meridian (the starting shape,
//! [`crate::guess::Spheroid`]).
//!
//! Carlson's symmetric forms (B. C. Carlson, "Numerical computation of real or complex
//! elliptic integrals", Numer. Algorithms 10, 1995; DLMF 19.16 and 19.36): the duplication
//! theorem, `R_F(x, y, z) = R_F(x', y', z')` and `R_D(x, y, z) = R_D(x', y', z') / 4 + 3 /
//! (sqrt(z) (z + l))` with `x' = (x + l)/4` (and so on) and `l = sqrt(x y) + sqrt(y z) +
//! sqrt(z x)`, moves the three arguments together by a factor of four per step; once they
//! agree to a relative `ERRTOL`, the
//! fifth-order Taylor series about their mean finishes the integral, with a relative error of
//! about `ERRTOL^6 / 4`. Each step takes three square roots and no transcendental function,
//! so an integral costs a few hundred instructions, against the sixteen `sin_cos` of one
//! Gauss–Legendre panel of the same integrand.

/// `R_F(x, y, z) = (1/2) int_0^inf dt / sqrt((t + x)(t + y)(t + z))` and
/// `R_D(x, y, z) = (3/2) int_0^inf dt / ((t + z) sqrt((t + x)(t + y)(t + z)))` together, for
/// `x, y >= 0` (at most one of them zero) and `z > 0`. The duplication moves the three
/// arguments alike for either integral (the same `l` at each step), so one sequence of
/// square roots serves both, run until `R_D`'s tolerance (`ERRTOL = 0.0015`; `R_F`'s alone
/// would be `0.0025`) is met, which leaves `R_F`'s series more accurate still; each is then
/// finished by its own series. The spheroid's arclength needs both at the same point: half
/// the square roots of computing them apart, and one division a step instead of three.
pub fn carlson_rf_rd(x: f64, y: f64, z: f64) -> (f64, f64) {
    const ERRTOL: f64 = 0.0015;
    let (mut x, mut y, mut z) = (x, y, z);
    let (mut sum, mut factor) = (0.0, 1.0);
    loop {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lambda = sx * (sy + sz) + sy * sz;
        sum += factor / (sz * (z + lambda));
        factor *= 0.25;
        x = 0.25 * (x + lambda);
        y = 0.25 * (y + lambda);
        z = 0.25 * (z + lambda);
        // Both means' deviations, from one reciprocal each.
        let (f, d) = ((x + y + z) / 3.0, 0.2 * (x + y + 3.0 * z));
        let inv = 1.0 / (f * d);
        let (fi, di) = (d * inv, f * inv);
        let deviation = |mean: f64, inverse: f64| {
            let (dx, dy, dz) = (
                (mean - x) * inverse,
                (mean - y) * inverse,
                (mean - z) * inverse,
            );
            (dx, dy, dz, dx.abs().max(dy.abs()).max(dz.abs()))
        };
        let (rx, ry, rz, rd_error) = deviation(d, di);
        if rd_error <= ERRTOL {
            let (ex, ey, ez, _) = deviation(f, fi);
            let e2 = ex * ey - ez * ez;
            let e3 = ex * ey * ez;
            let rf = (1.0 + (e2 / 24.0 - 0.1 - 3.0 / 44.0 * e3) * e2 + e3 / 14.0) * fi.sqrt();
            let (c1, c2, c3, c4) = (3.0 / 14.0, 1.0 / 6.0, 9.0 / 22.0, 3.0 / 26.0);
            let (c5, c6) = (0.25 * c3, 1.5 * c4);
            let ea = rx * ry;
            let eb = rz * rz;
            let ec = ea - eb;
            let ed = ea - 6.0 * eb;
            let ee = ed + ec + ec;
            let series = 1.0
                + ed * (-c1 + c5 * ed - c6 * rz * ee)
                + rz * (c2 * ee + rz * (-c3 * ec + rz * c4 * ea));
            let rd = 3.0 * sum + factor * series * di * di.sqrt();
            return (rf, rd);
        }
    }
}

/// The incomplete elliptic integral of the second kind, `E(phi | m) = int_0^phi
/// sqrt(1 - m sin^2 t) dt`, for `0 <= phi <= pi` and `m < 1` (any negative `m`):
/// `sin phi R_F(cos^2, D, 1) - (m/3) sin^3 phi R_D(cos^2, D, 1)` with `D = 1 - m sin^2 phi`
/// (DLMF 19.25.9) up to `pi/2`, and `2 E(pi/2 | m) - E(pi - phi | m)` beyond, by the
/// integrand's symmetry about `pi/2`.
pub fn second_kind(phi: f64, m: f64) -> f64 {
    let quarter = |phi: f64| {
        let (s, c) = phi.sin_cos();
        let (rf, rd) = carlson_rf_rd(c * c, 1.0 - m * s * s, 1.0);
        s * rf - m / 3.0 * s * s * s * rd
    };
    if phi <= std::f64::consts::FRAC_PI_2 {
        quarter(phi)
    } else {
        let (rf, rd) = carlson_rf_rd(0.0, 1.0 - m, 1.0);
        2.0 * (rf - m / 3.0 * rd) - quarter(std::f64::consts::PI - phi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn the_symmetric_integrals_have_their_closed_forms() {
        // R_F(x, x, x) = x^(-1/2), R_D(x, x, x) = x^(-3/2); R_F(0, y, y) = pi / (2 sqrt y);
        // R_F(0, 1, 2) and R_D(0, 2, 1) from Carlson (1995), section 3.
        for x in [1e-3, 0.5, 1.0, 7.0, 1e4] {
            let (rf, rd) = carlson_rf_rd(x, x, x);
            assert_relative_eq!(rf, x.powf(-0.5), max_relative = 1e-15);
            assert_relative_eq!(rd, x.powf(-1.5), max_relative = 1e-15);
            let (rf, _) = carlson_rf_rd(0.0, x, x);
            assert_relative_eq!(rf, FRAC_PI_2 / x.sqrt(), max_relative = 1e-15);
        }
        let (rf, _) = carlson_rf_rd(0.0, 1.0, 2.0);
        assert_relative_eq!(rf, 1.311_028_777_146_059_9, max_relative = 1e-15);
        let (_, rd) = carlson_rf_rd(0.0, 2.0, 1.0);
        assert_relative_eq!(rd, 1.797_210_352_103_388_3, max_relative = 1e-15);
    }

    /// `int_0^phi sqrt(1 - m sin^2 t) dt` by the composite Simpson rule on `n` panels.
    fn simpson(phi: f64, m: f64, n: usize) -> f64 {
        let f = |t: f64| (1.0 - m * t.sin().powi(2)).sqrt();
        let h = phi / n as f64;
        let inner: f64 = (1..n)
            .map(|k| if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * h))
            .sum();
        h / 3.0 * (f(0.0) + inner + f(phi))
    }

    #[test]
    fn the_second_kind_is_its_integral() {
        // Oblate-like (0 < m < 1), the circle (m = 0) and prolate-like (m < 0, to aspect 20),
        // on both sides of pi / 2, against Simpson's rule on 4000 panels.
        for m in [0.9, 0.5, 0.0, -0.4, -3.0, -24.0, -399.0] {
            for phi in [1e-3, 0.3, 1.0, FRAC_PI_2, 2.0, 3.0, PI] {
                let reference = simpson(phi, m, 4000);
                assert_relative_eq!(
                    second_kind(phi, m),
                    reference,
                    max_relative = 1e-12,
                    epsilon = 1e-15
                );
            }
        }
        assert_relative_eq!(second_kind(1.2, 0.0), 1.2, max_relative = 1e-15);
        assert_eq!(second_kind(0.0, 0.7), 0.0);
    }
}
