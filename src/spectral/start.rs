//! Where Newton starts: a spheroid, or any contour `r(s)`, `z(s)` (for example a shape of
//! the shooting solver) resampled to the Chebyshev nodes.

use super::cheb;
use std::f64::consts::PI;

/// A meridian sampled at increasing arclength from the north pole: what a start needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Contour {
    /// Arclength, increasing, from (about) 0 to (about) `length`.
    pub s: Vec<f64>,
    /// Distance from the axis.
    pub r: Vec<f64>,
    /// Height (any offset).
    pub z: Vec<f64>,
    /// Meridian length `L`.
    pub length: f64,
}

/// A contour that cannot start a solve.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StartError {
    /// Too few points, mismatched columns, or arclength not increasing.
    #[error("the starting contour is unusable: {0}")]
    Contour(String),
}

impl Contour {
    /// Checks the columns: equal lengths, at least 4 points, finite, `s` strictly increasing
    /// within `[0, length]`.
    pub fn new(s: Vec<f64>, r: Vec<f64>, z: Vec<f64>, length: f64) -> Result<Self, StartError> {
        let bad = |m: &str| Err(StartError::Contour(m.to_string()));
        if s.len() != r.len() || s.len() != z.len() {
            return bad("columns s, r, z differ in length");
        }
        if s.len() < 4 {
            return bad("fewer than 4 points");
        }
        if !(length.is_finite() && length > 0.0) {
            return bad("length is not a positive number");
        }
        if s.iter().chain(&r).chain(&z).any(|v| !v.is_finite()) {
            return bad("a value is not finite");
        }
        if s.windows(2).any(|w| w[1] <= w[0]) || s[0] < 0.0 || s[s.len() - 1] > length {
            return bad("arclength is not strictly increasing within [0, length]");
        }
        Ok(Contour { s, r, z, length })
    }

    /// The contour of a shape of the shooting solver ([`crate::observables::Shape`]), with
    /// the poles (`r = 0` at `s = 0` and `s = L`) added where its samples stop at the offsets.
    pub fn from_shape(shape: &crate::observables::Shape) -> Result<Self, StartError> {
        let o = &shape.observables;
        let mut s = vec![0.0];
        let mut r = vec![0.0];
        let mut z = vec![o.height];
        for p in &shape.contour {
            if p.s > s[s.len() - 1] && p.s < o.length {
                s.push(p.s);
                r.push(p.r);
                z.push(p.z);
            }
        }
        s.push(o.length);
        r.push(0.0);
        z.push(0.0);
        Contour::new(s, r, z, o.length)
    }

    /// `(r, z)` at `t` by four-point Lagrange interpolation in `s`.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let n = self.s.len();
        let k = self
            .s
            .partition_point(|&s| s < t)
            .saturating_sub(2)
            .min(n - 4);
        let idx = [k, k + 1, k + 2, k + 3];
        let (mut r, mut z) = (0.0, 0.0);
        for (a, &i) in idx.iter().enumerate() {
            let mut l = 1.0;
            for (b, &j) in idx.iter().enumerate() {
                if a != b {
                    l *= (t - self.s[j]) / (self.s[i] - self.s[j]);
                }
            }
            r += l * self.r[i];
            z += l * self.z[i];
        }
        (r, z)
    }

    /// The nodal values at degree `n`: `r`, `z` at `s_j = L (1 - x_j) / 2`, with `r = 0`
    /// exactly at the poles and `z` shifted so that the south pole is at 0.
    pub fn resample(&self, n: usize) -> (Vec<f64>, Vec<f64>) {
        self.resample_at(&cheb::nodes(n))
    }

    /// The same at any nodes `x` in `[-1, 1]` from `1` down to `-1` (e.g. mapped ones).
    pub fn resample_at(&self, x: &nalgebra::DVector<f64>) -> (Vec<f64>, Vec<f64>) {
        let n = x.len() - 1;
        let (mut r, mut z): (Vec<f64>, Vec<f64>) = x
            .iter()
            .map(|&x| self.at(0.5 * self.length * (1.0 - x)))
            .unzip();
        r[0] = 0.0;
        r[n] = 0.0;
        let south = z[n];
        z.iter_mut().for_each(|v| *v -= south);
        (r, z)
    }
}

/// The spheroid of area `4 pi` with polar semi-axis `aspect` times the equatorial one
/// (`aspect > 1` prolate, `< 1` oblate), sampled densely (2048 intervals in the polar angle,
/// arclength by the trapezoid rule: an `O(1e-7)` start, which Newton refines).
pub fn spheroid(aspect: f64) -> Contour {
    let m = 2048;
    let (a, c) = (1.0, aspect);
    let theta: Vec<f64> = (0..=m).map(|k| PI * k as f64 / m as f64).collect();
    let speed = |t: f64| (a * a * t.cos().powi(2) + c * c * t.sin().powi(2)).sqrt();
    let mut s = vec![0.0; m + 1];
    let mut area = 0.0;
    for k in 1..=m {
        let (t0, t1) = (theta[k - 1], theta[k]);
        let ds = 0.5 * (speed(t0) + speed(t1)) * (t1 - t0);
        s[k] = s[k - 1] + ds;
        area += PI * a * (t0.sin() + t1.sin()) * ds;
    }
    let scale = (4.0 * PI / area).sqrt();
    let r: Vec<f64> = theta.iter().map(|t| scale * a * t.sin()).collect();
    let z: Vec<f64> = theta.iter().map(|t| scale * c * (1.0 + t.cos())).collect();
    let s: Vec<f64> = s.iter().map(|v| v * scale).collect();
    let length = s[m];
    Contour { s, r, z, length }
}

/// The reduced volume of the spheroid of aspect ratio `aspect` (semi-axes 1, 1, `aspect`).
pub fn spheroid_reduced_volume(aspect: f64) -> f64 {
    let c = aspect;
    let volume = 4.0 / 3.0 * PI * c;
    let area = if (c - 1.0).abs() < 1e-12 {
        4.0 * PI
    } else if c > 1.0 {
        let e = (1.0 - 1.0 / (c * c)).sqrt();
        2.0 * PI * (1.0 + c / e * e.asin())
    } else {
        let e = (1.0 - c * c).sqrt();
        2.0 * PI * (1.0 + (1.0 - e * e) / e * e.atanh())
    };
    crate::conventions::reduced_volume(area, volume)
}

/// The spheroid aspect with reduced volume `nu` on the prolate (`prolate`) or oblate side,
/// by bisection.
pub fn spheroid_aspect_for(nu: f64, prolate: bool) -> f64 {
    let (mut lo, mut hi) = if prolate { (1.0, 50.0) } else { (0.02, 1.0) };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        // nu falls away from the sphere on both sides: too round (v > nu) means a larger
        // aspect on the prolate side, a smaller one on the oblate side.
        let too_round = spheroid_reduced_volume(mid) > nu;
        if too_round == prolate {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The spheroid aspect whose meridian has length `length` (area `4 pi`), by bisection on
/// the prolate (`length > pi`) or oblate side; clamped to the range the bisection covers.
pub fn spheroid_aspect_for_length(length: f64, prolate: bool) -> f64 {
    let (mut lo, mut hi) = if prolate { (1.0, 20.0) } else { (0.05, 1.0) };
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        // The meridian lengthens away from the sphere on both sides.
        let longer = spheroid(mid).length > length;
        if longer == prolate {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_spheroid_is_the_unit_sphere() {
        let c = spheroid(1.0);
        assert!((c.length - PI).abs() < 1e-6, "{}", c.length);
        let (r, z) = c.resample(16);
        let x = cheb::nodes(16);
        for j in 0..=16 {
            let s = 0.5 * PI * (1.0 - x[j]);
            assert!((r[j] - s.sin()).abs() < 1e-6 && (z[j] - 1.0 - s.cos()).abs() < 1e-6);
        }
    }

    #[test]
    fn aspect_for_a_reduced_volume_inverts_it() {
        for (nu, prolate) in [(0.9, true), (0.7, true), (0.9, false), (0.75, false)] {
            let a = spheroid_aspect_for(nu, prolate);
            assert!((spheroid_reduced_volume(a) - nu).abs() < 1e-12, "{nu}");
            assert_eq!(a > 1.0, prolate);
        }
    }

    #[test]
    fn a_bad_contour_is_an_error() {
        let ok = Contour::new(vec![0.0, 1.0, 2.0, 3.0], vec![0.0; 4], vec![0.0; 4], 3.0);
        assert!(ok.is_ok());
        let unsorted = Contour::new(vec![0.0, 2.0, 1.0, 3.0], vec![0.0; 4], vec![0.0; 4], 3.0);
        assert!(matches!(unsorted, Err(StartError::Contour(_))));
        let short = Contour::new(vec![0.0, 1.0], vec![0.0; 2], vec![0.0; 2], 3.0);
        assert!(short.is_err());
    }
}
