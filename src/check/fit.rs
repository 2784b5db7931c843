//! The smooth representation of a sampled meridian: `r(s)` and `z(s)` by local least-squares
//! polynomials.
//!
//! Around each sample interval, a polynomial of degree [`DEGREE`] is fitted to the
//! [`WINDOW`] nearest samples (least squares, so a window of irregular spacing stays
//! stable); its value and first four derivatives at a point are those of the window of the
//! interval containing the point. Before fitting, the samples are continued through each pole
//! by the axis symmetry, `r(-s) = -r(s)`, `z(-s) = z(s)` (and the same about `s = L`), so that
//! the windows at the poles are centred rather than one-sided. Near a pole with a force the
//! meridian carries `z ~ (eta/4) s^2 ln s`, which no polynomial follows: the fitted third and
//! fourth derivatives are poor within a few sample spacings of the poles, and the quantities
//! built from them are evaluated away from the poles ([`super`]).
//!
//! Without an `s` column the arclength is computed: first the cumulative chord length, then
//! twice the arclength of the fitted curve (five-point Gauss–Legendre per interval).

use nalgebra::{DMatrix, DVector};

/// Polynomial degree of a local fit.
pub const DEGREE: usize = 7;
/// Samples per local fit.
pub const WINDOW: usize = 10;

/// Five-point Gauss–Legendre nodes and weights on `[-1, 1]`.
pub const GAUSS: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (0.0, 0.568_888_888_888_888_9),
    (0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// A meridian from pole (`s = 0`, `r = 0`) to pole (`s = L`, `r = 0`), fitted.
#[derive(Clone, Debug)]
pub struct Fit {
    /// The samples' arclength, `0` first and `L` last.
    pub s: Vec<f64>,
    /// The samples' `r`.
    pub r: Vec<f64>,
    /// The samples' `z`.
    pub z: Vec<f64>,
    /// Samples with the mirrored continuations through the poles.
    ext_s: Vec<f64>,
    ext_r: Vec<f64>,
    ext_z: Vec<f64>,
    /// The coefficients of each interval's window (in `u = (s - centre) / half`), and its
    /// centre and half-width.
    windows: Vec<Window>,
}

/// One local fit: polynomials in `u = (s - centre) / half`, and in a window that holds a
/// pole also the pole series' logarithmic terms `v^m ln|v|` (`m = 2, 3, 4`,
/// `v = (s - pole) / half`: `z ~ (eta/4) s^2 ln s`, `r ~ s^3 ln s`), with two degrees of
/// polynomial fewer.
#[derive(Clone, Debug)]
struct Window {
    centre: f64,
    half: f64,
    pole: Option<f64>,
    r: DVector<f64>,
    z: DVector<f64>,
}

impl Window {
    fn degree(&self) -> usize {
        if self.pole.is_some() { 5 } else { DEGREE }
    }

    fn columns(&self) -> usize {
        self.degree() + 1 + if self.pole.is_some() { 3 } else { 0 }
    }

    /// The `d`-th derivative in `s` of basis function `k` at `s`.
    fn basis(&self, k: usize, d: usize, s: f64) -> f64 {
        let scale = self.half.powi(d as i32);
        if k <= self.degree() {
            if d > k {
                return 0.0;
            }
            let u = (s - self.centre) / self.half;
            let falling: f64 = (0..d).map(|j| (k - j) as f64).product();
            return falling * u.powi((k - d) as i32) / scale;
        }
        let v = (s - self.pole.unwrap_or(0.0)) / self.half;
        if v == 0.0 {
            return 0.0;
        }
        // d^d/dv^d of v^m ln|v| is v^p (a ln|v| + b).
        let (mut p, mut a, mut b) = ((k - self.degree() + 1) as i32, 1.0, 0.0);
        for _ in 0..d {
            let pf = f64::from(p);
            (a, b) = (pf * a, pf * b + a);
            p -= 1;
        }
        v.powi(p) * (a * v.abs().ln() + b) / scale
    }
}

impl Fit {
    /// Fits samples at arclengths `s` (strictly increasing, `s[0] = 0`, the last `L`, with
    /// `r = 0` at both ends).
    pub fn new(s: Vec<f64>, r: Vec<f64>, z: Vec<f64>) -> Fit {
        let n = s.len();
        let length = s[n - 1];
        let ghosts = WINDOW.min(n - 1);
        let mut ext: Vec<(f64, f64, f64)> =
            (1..=ghosts).rev().map(|k| (-s[k], -r[k], z[k])).collect();
        ext.extend((0..n).map(|k| (s[k], r[k], z[k])));
        ext.extend(
            (1..=ghosts).map(|k| (2.0 * length - s[n - 1 - k], -r[n - 1 - k], z[n - 1 - k])),
        );
        let ext_s: Vec<f64> = ext.iter().map(|p| p.0).collect();
        let ext_r: Vec<f64> = ext.iter().map(|p| p.1).collect();
        let ext_z: Vec<f64> = ext.iter().map(|p| p.2).collect();
        let mut fit = Fit {
            s,
            r,
            z,
            ext_s,
            ext_r,
            ext_z,
            windows: Vec::new(),
        };
        fit.windows = (0..n - 1).map(|i| fit.window(i + ghosts)).collect();
        fit
    }

    /// The meridian length `L`.
    pub fn length(&self) -> f64 {
        self.s[self.s.len() - 1]
    }

    /// The least-squares window of extended interval `i` (from sample `i` to `i + 1`).
    fn window(&self, i: usize) -> Window {
        let m = self.ext_s.len();
        let start = (i + 1).saturating_sub(WINDOW / 2).min(m - WINDOW);
        let idx: Vec<usize> = (start..start + WINDOW).collect();
        let centre = 0.5 * (self.ext_s[i] + self.ext_s[i + 1]);
        let (lo, hi) = (self.ext_s[idx[0]], self.ext_s[idx[WINDOW - 1]]);
        let half = 0.5 * (hi - lo);
        let pole = [0.0, self.length()]
            .into_iter()
            .find(|p| lo <= *p && *p <= hi);
        let window = Window {
            centre,
            half,
            pole,
            r: DVector::zeros(0),
            z: DVector::zeros(0),
        };
        let columns = window.columns();
        let a = DMatrix::from_fn(WINDOW, columns, |row, k| {
            window.basis(k, 0, self.ext_s[idx[row]])
        });
        let svd = a.svd(true, true);
        let solve = |v: &[f64]| {
            let b = DVector::from_fn(WINDOW, |row, _| v[idx[row]]);
            svd.solve(&b, 1e-14)
                .unwrap_or_else(|_| DVector::zeros(columns))
        };
        Window {
            r: solve(&self.ext_r),
            z: solve(&self.ext_z),
            ..window
        }
    }

    /// `[f, f', f'', f''', f'''']` of `r` and of `z` at `t` (clamped to `[0, L]`).
    pub fn at(&self, t: f64) -> ([f64; 5], [f64; 5]) {
        let n = self.s.len();
        let t = t.clamp(0.0, self.length());
        let i = self
            .s
            .partition_point(|&s| s <= t)
            .saturating_sub(1)
            .min(n - 2);
        let w = &self.windows[i];
        let eval = |c: &DVector<f64>| {
            let mut out = [0.0; 5];
            for (d, o) in out.iter_mut().enumerate() {
                *o = (0..c.len()).map(|k| c[k] * w.basis(k, d, t)).sum();
            }
            out
        };
        (eval(&w.r), eval(&w.z))
    }
    /// `int_0^L f(t) dt` by five-point Gauss–Legendre on each sample interval.
    pub fn integrate(&self, f: impl Fn(f64) -> f64) -> f64 {
        self.s
            .windows(2)
            .map(|w| {
                let (mid, half) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
                half * GAUSS
                    .iter()
                    .map(|(x, g)| g * f(mid + half * x))
                    .sum::<f64>()
            })
            .sum()
    }

    /// The arclength of the fitted curve at each sample, from the first.
    pub fn arclength(&self) -> Vec<f64> {
        let mut out = vec![0.0];
        for w in self.s.windows(2) {
            let (mid, half) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
            let piece: f64 = GAUSS
                .iter()
                .map(|(x, g)| {
                    let (r, z) = self.at(mid + half * x);
                    g * r[1].hypot(z[1])
                })
                .sum();
            out.push(out[out.len() - 1] + half * piece);
        }
        out
    }
}

/// The fit of samples without arclength: chord lengths, then twice the arclength of the fit.
pub fn by_arclength(r: Vec<f64>, z: Vec<f64>) -> Fit {
    let mut s = vec![0.0];
    for k in 1..r.len() {
        s.push(s[k - 1] + (r[k] - r[k - 1]).hypot(z[k] - z[k - 1]));
    }
    let mut fit = Fit::new(s, r.clone(), z.clone());
    for _ in 0..2 {
        fit = Fit::new(fit.arclength(), r.clone(), z.clone());
    }
    fit
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_coarse_unit_circle_is_fitted_to_high_order() {
        // 25 irregular samples of r = sin s, z = 1 + cos s, without arclength.
        let n = 24;
        let s: Vec<f64> = (0..=n)
            .map(|k| {
                let x = k as f64 / n as f64;
                PI * (x + 0.05 * (2.0 * PI * x).sin())
            })
            .collect();
        let r: Vec<f64> = s.iter().map(|s| s.sin()).collect();
        let z: Vec<f64> = s.iter().map(|s| 1.0 + s.cos()).collect();
        let fit = by_arclength(r, z);
        assert!((fit.length() - PI).abs() < 2e-6, "{}", fit.length());
        for t in [0.3, 1.0, 1.7, 2.9] {
            let (r, z) = fit.at(t);
            // Fits of degree 7 (5 and the logarithms at the poles) on spacings of about 0.13,
            // the arclength computed: 1e-6 in the value, 2e-2 in the fourth derivative.
            assert!((r[0] - t.sin()).abs() < 1e-6, "r at {t}");
            assert!((z[1] + t.sin()).abs() < 1e-5, "z_s at {t}");
            assert!((r[4] - t.sin()).abs() < 2e-2, "r_ssss at {t}: {}", r[4]);
        }
        let area = 2.0 * PI * fit.integrate(|t| fit.at(t).0[0]);
        assert!((area - 4.0 * PI).abs() < 1e-5, "{area}");
    }
}
