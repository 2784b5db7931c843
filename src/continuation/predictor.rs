//! The predictor: the inner product that measures arclength, the tangent of the branch from
//! the bordered Jacobian (with the secant as fallback), and the cubic Hermite curve between two
//! points that predicts any point in between.
//!
//! # The metric
//! The unknowns `y = (x, lambda)` mix node components, multipliers, the length and the
//! parameter, of very different sizes. Arclength is measured in
//!
//! ```text
//!   <a, b> = (1/n) sum_{i<n} a_i b_i / D_i^2 + a_lambda b_lambda / D_lambda^2,
//! ```
//!
//! with `D_i` the row scale of its component for a node (`1 + max |y_c|` over the nodes, as
//! the residual rows use) and `1 + |y_i|` for a scalar: the shape part is a root-mean-square
//! relative change (so a step means the same whatever the number of segments), the parameter
//! a relative change of its own, weighted like the whole shape (`kappa = 1/n`, the choice
//! getfem and pde2path document). The weights are those of the point a step starts from.
//!
//! # The tangent
//! At a point on the branch the Jacobian `J = dF/dy` is `n x (n + 1)` with a one-dimensional
//! null space, at folds in `lambda` too: that null vector is the tangent `t`. It solves the
//! bordered system `[J; c^T] t = [0; 1]` for any `c` not orthogonal to it; `c = W t_prev` (the
//! previous tangent in the metric) keeps the orientation, `c = e_lambda` starts a branch.

use crate::shooting::ShootingProblem;
use nalgebra::{DMatrix, DVector};

/// The diagonal inner product of the module documentation, at one point.
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    weights: DVector<f64>,
}

impl Metric {
    /// The metric at `y` of `problem` (a layout with a parameter, the last entry of `y`).
    pub fn at(problem: &ShootingProblem, y: &DVector<f64>) -> Self {
        let layout = &problem.layout;
        let n = layout.dimension() - 1;
        let mut weights = y.map(|v| 1.0 / (1.0 + v.abs()).powi(2) / n as f64);
        for chain in 0..layout.chains() {
            for node in 1..layout.segments {
                for (c, scale) in problem.scales.iter().enumerate() {
                    weights[layout.node_column(chain, node, c)] = 1.0 / (scale * scale) / n as f64;
                }
            }
        }
        weights[n] = 1.0 / (1.0 + y[n].abs()).powi(2);
        Self { weights }
    }

    /// `<a, b>`.
    pub fn dot(&self, a: &DVector<f64>, b: &DVector<f64>) -> f64 {
        a.iter()
            .zip(b.iter())
            .zip(self.weights.iter())
            .map(|((x, y), w)| x * y * w)
            .sum()
    }

    /// `|a|`.
    pub fn norm(&self, a: &DVector<f64>) -> f64 {
        self.dot(a, a).sqrt()
    }

    /// `W a`, the row that takes `<a, .>`.
    pub fn lower(&self, a: &DVector<f64>) -> DVector<f64> {
        a.component_mul(&self.weights)
    }

    /// The weight of entry `i` (`1 / (n D_i^2)`, or `1 / D_lambda^2` for the parameter).
    pub fn weight(&self, i: usize) -> f64 {
        self.weights[i]
    }
}

/// Solves the bordered system `[J; border^T] t = [0; 1]`: the null vector of the `n x (n + 1)`
/// Jacobian `J` normalised by `border . t = 1`, or `None` if the border is (numerically)
/// orthogonal to it or `J` has no one-dimensional null space.
pub fn bordered_null_vector(
    jacobian: &DMatrix<f64>,
    border: &DVector<f64>,
) -> Option<DVector<f64>> {
    let (n, m) = jacobian.shape();
    debug_assert_eq!(m, n + 1);
    let mut a = jacobian.clone().insert_row(n, 0.0);
    a.row_mut(n).copy_from(&border.transpose());
    let mut rhs = DVector::zeros(m);
    rhs[n] = 1.0;
    let lu = a.lu();
    let pivots = lu.u().diagonal().map(f64::abs);
    let regular = pivots.min() > 1e-13 * pivots.max();
    if !regular {
        return None;
    }
    lu.solve(&rhs).filter(|t| t.iter().all(|v| v.is_finite()))
}

/// The unit tangent at a point with Jacobian `jacobian`, in `metric`, oriented along
/// `previous` (a unit tangent of the point before, taken in the same metric), or, at the start
/// of a branch, so that the parameter moves in the direction of `sign`.
pub fn tangent(
    jacobian: &DMatrix<f64>,
    metric: &Metric,
    previous: Option<&DVector<f64>>,
    sign: f64,
) -> Option<DVector<f64>> {
    let m = jacobian.ncols();
    let parameter = {
        let mut e = DVector::zeros(m);
        e[m - 1] = 1.0;
        e
    };
    // The borders to try, best first: the previous tangent keeps the orientation; the
    // parameter direction fails only at a fold in the parameter; a fixed mixture of every
    // unknown is a last resort.
    let mut borders = Vec::new();
    if let Some(p) = previous {
        borders.push(metric.lower(p));
    }
    borders.push(parameter.clone());
    borders.push(DVector::from_fn(m, |i, _| {
        (1.0 + (0.618_033_988_75 * (i + 1) as f64).fract()) * metric.weight(i).sqrt()
    }));
    let t = borders
        .iter()
        .find_map(|b| bordered_null_vector(jacobian, b))?;
    let t = &t / metric.norm(&t);
    let orientation = match previous {
        Some(p) => metric.dot(p, &t),
        None => sign * t[m - 1],
    };
    Some(if orientation < 0.0 { -t } else { t })
}

/// The unit secant from `from` to `to` in `metric`: the tangent's fallback.
pub fn secant(from: &DVector<f64>, to: &DVector<f64>, metric: &Metric) -> Option<DVector<f64>> {
    let d = to - from;
    let norm = metric.norm(&d);
    (norm > 0.0 && norm.is_finite()).then(|| d / norm)
}

/// The cubic Hermite curve through two points of a branch, in the pseudo-arclength `sigma`
/// from the first: `y(0) = y0`, `y(h) = y1`, `y'(0) = d0`, `y'(h) = d1`.
#[derive(Clone, Debug)]
pub struct Hermite {
    y0: DVector<f64>,
    y1: DVector<f64>,
    d0: DVector<f64>,
    d1: DVector<f64>,
    h: f64,
}

impl Hermite {
    /// The curve from `y0` (unit tangent `t0` in `metric`) to `y1` (tangent `t1`), where
    /// `y1 - y0` has pseudo-arclength `h = <t0, y1 - y0>`; `t1` is rescaled to the
    /// derivative in that same `sigma`.
    pub fn new(
        y0: &DVector<f64>,
        t0: &DVector<f64>,
        y1: &DVector<f64>,
        t1: &DVector<f64>,
        metric: &Metric,
    ) -> Self {
        let h = metric.dot(t0, &(y1 - y0));
        let along = metric.dot(t0, t1);
        let d1 = if along.abs() > 1e-3 {
            t1 / along
        } else {
            t1.clone()
        };
        Self {
            y0: y0.clone(),
            y1: y1.clone(),
            d0: t0.clone(),
            d1,
            h,
        }
    }

    /// The pseudo-arclength between the two points.
    pub fn span(&self) -> f64 {
        self.h
    }

    /// The point at `sigma` in `[0, h]`.
    pub fn at(&self, sigma: f64) -> DVector<f64> {
        let h = self.h;
        let u = sigma / h;
        let (h00, h10, h01, h11) = (
            (1.0 + 2.0 * u) * (1.0 - u).powi(2),
            u * (1.0 - u).powi(2),
            u * u * (3.0 - 2.0 * u),
            u * u * (u - 1.0),
        );
        &self.y0 * h00 + &self.d0 * (h10 * h) + &self.y1 * h01 + &self.d1 * (h11 * h)
    }

    /// The `sigma` in `[0, h]` where entry `i` of the curve equals `value`, if it crosses it
    /// there (the first such, by bisection on a sign change of the cubic).
    pub fn crossing(&self, i: usize, value: f64) -> Option<f64> {
        self.crossing_in(i, value, (0.0, self.h))
    }

    /// [`Self::crossing`] on the part `[from, to]` of the curve.
    pub fn crossing_in(&self, i: usize, value: f64, (from, to): (f64, f64)) -> Option<f64> {
        let f = |sigma: f64| self.at(sigma)[i] - value;
        let samples = 16;
        let mut lo = from;
        let mut f_lo = f(lo);
        if f_lo == 0.0 {
            return Some(from);
        }
        for k in 1..=samples {
            let hi = from + (to - from) * k as f64 / samples as f64;
            let f_hi = f(hi);
            if f_hi == 0.0 {
                return Some(hi);
            }
            if f_lo * f_hi < 0.0 {
                let (mut a, mut b) = (lo, hi);
                for _ in 0..60 {
                    let mid = 0.5 * (a + b);
                    if f(mid) * f_lo > 0.0 {
                        a = mid;
                    } else {
                        b = mid;
                    }
                }
                return Some(0.5 * (a + b));
            }
            (lo, f_lo) = (hi, f_hi);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_null_vector_of_a_wide_matrix_is_found_with_any_good_border() {
        // J = [1 2 3; 0 1 1]: null vector (1, 1, -1) up to scale.
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 0.0, 1.0, 1.0]);
        for border in [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.3, 0.2, 0.1]] {
            let b = DVector::from_row_slice(&border);
            let t = bordered_null_vector(&j, &b).unwrap();
            assert!((&j * &t).amax() < 1e-14);
            assert!((b.dot(&t) - 1.0).abs() < 1e-14);
            assert!((t[0] - t[1]).abs() < 1e-14 && (t[0] + t[2]).abs() < 1e-14);
        }
        // A border orthogonal to the null vector gives nothing.
        let orthogonal = DVector::from_row_slice(&[1.0, 0.0, 1.0]);
        assert!(bordered_null_vector(&j, &orthogonal).is_none());
    }

    /// A metric with the given weights.
    fn metric(weights: &[f64]) -> Metric {
        Metric {
            weights: DVector::from_row_slice(weights),
        }
    }

    #[test]
    fn tangents_are_unit_and_keep_their_orientation() {
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 0.0, 1.0, 1.0]);
        let m = metric(&[0.5, 0.5, 2.0]);
        // Starting with the parameter decreasing: t_lambda < 0.
        let t = tangent(&j, &m, None, -1.0).unwrap();
        assert!((m.norm(&t) - 1.0).abs() < 1e-14);
        assert!(t[2] < 0.0);
        // Along a previous tangent: the same direction as it, whichever way it points.
        for sign in [1.0, -1.0] {
            let previous = &t * sign;
            let next = tangent(&j, &m, Some(&previous), 1.0).unwrap();
            assert!(m.dot(&previous, &next) > 0.99);
        }
        // At a fold in the parameter (null vector with t_lambda = 0) it is still found.
        let fold = DMatrix::from_row_slice(2, 3, &[1.0, -1.0, 3.0, 0.0, 0.0, 1.0]);
        let t = tangent(&fold, &m, None, 1.0).unwrap();
        assert!((&fold * &t).amax() < 1e-14 && t[2].abs() < 1e-14);
    }

    #[test]
    fn hermite_interpolates_a_circle_to_its_order() {
        // The unit circle y(s) = (cos s, sin s), s from 0 to 0.4, in the plain metric.
        let m = metric(&[1.0, 1.0]);
        let y = |s: f64| DVector::from_row_slice(&[s.cos(), s.sin()]);
        let t = |s: f64| DVector::from_row_slice(&[-s.sin(), s.cos()]);
        let h = 0.4;
        let curve = Hermite::new(&y(0.0), &t(0.0), &y(h), &t(h), &m);
        // sigma is the projection on the first tangent, sin s: a cubic fit is good to h^4.
        assert!((curve.span() - h.sin()).abs() < 1e-15);
        let s = 0.25f64;
        let point = curve.at(s.sin());
        assert!((point[0] - s.cos()).abs() < 1e-3 && (point[1] - s.sin()).abs() < 1e-3);
        assert_eq!(curve.at(0.0), y(0.0));
        assert!((curve.at(curve.span()) - y(h)).amax() < 1e-15);
        // Where the first coordinate falls to cos(0.3): near sin(0.3).
        let sigma = curve.crossing(0, 0.3f64.cos()).unwrap();
        assert!((sigma - 0.3f64.sin()).abs() < 1e-3, "{sigma}");
        assert!(curve.crossing(0, 2.0).is_none());
    }
}
