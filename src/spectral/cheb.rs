//! Chebyshev–Gauss–Lobatto nodes, the differentiation matrix, Clenshaw–Curtis weights and
//! barycentric interpolation on `[-1, 1]`, built here (no external spectral library).
//!
//! The nodes are `x_j = cos(j pi / N)`, `j = 0..=N` (paper Eq. `eq Chebyshev points`, with
//! `i = j + 1`): `x_0 = 1` is the north pole, `x_N = -1` the south pole.

use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// The `N + 1` Chebyshev–Gauss–Lobatto points `cos(j pi / N)`, from `1` down to `-1`.
///
/// Computed as `sin(pi (N - 2j) / (2N))`, which is exactly antisymmetric about the middle.
pub fn nodes(n: usize) -> DVector<f64> {
    let nf = n as f64;
    DVector::from_iterator(
        n + 1,
        (0..=n).map(|j| (PI * (nf - 2.0 * j as f64) / (2.0 * nf)).sin()),
    )
}

/// The Chebyshev differentiation matrix `D` on [`nodes`]: `(D f)_i = p'(x_i)` for the
/// polynomial `p` of degree `N` interpolating `f` (Trefethen, *Spectral Methods in MATLAB*,
/// `cheb.m`), with the diagonal from the negative row sums so that `D` maps constants to zero
/// exactly.
pub fn differentiation(n: usize) -> DMatrix<f64> {
    let x = nodes(n);
    let c = |j: usize| {
        let w = if j == 0 || j == n { 2.0 } else { 1.0 };
        if j.is_multiple_of(2) { w } else { -w }
    };
    let mut d = DMatrix::zeros(n + 1, n + 1);
    for i in 0..=n {
        for j in 0..=n {
            if i != j {
                d[(i, j)] = c(i) / c(j) / (x[i] - x[j]);
            }
        }
    }
    for i in 0..=n {
        let sum: f64 = (0..=n).filter(|&j| j != i).map(|j| d[(i, j)]).sum();
        d[(i, i)] = -sum;
    }
    d
}

/// A map `x = g(xi)` of `[-1, 1]` onto itself, odd (`g(0) = 0`, so mid-arclength stays at
/// `xi = 0`), applied to the Chebyshev–Lobatto nodes `xi_j`: the collocation points are
/// `x_j = g(xi_j)` and the unknowns are still polynomials in `xi`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub enum NodeMap {
    /// `g(xi) = xi`: the plain Chebyshev–Gauss–Lobatto nodes (the default).
    #[default]
    Chebyshev,
    /// `g(xi) = tanh(beta xi) / tanh(beta)`, `beta > 0`: nodes clustered at both ends (the
    /// poles), the spacing there `g'(1) / g'(0) = 1 / cosh^2(beta)` of the plain one's
    /// (beta = 1.5: 0.18), coarser in the middle by `beta / tanh(beta)` (1.65).
    Tanh(f64),
}

impl NodeMap {
    /// `g(xi)` and `g'(xi)`.
    pub fn eval(&self, xi: f64) -> (f64, f64) {
        match *self {
            NodeMap::Chebyshev => (xi, 1.0),
            NodeMap::Tanh(beta) => {
                let t = beta.tanh();
                let c = (beta * xi).cosh();
                ((beta * xi).tanh() / t, beta / (t * c * c))
            }
        }
    }

    /// Whether the map is usable: `beta` finite and positive.
    pub fn is_valid(&self) -> bool {
        match *self {
            NodeMap::Chebyshev => true,
            NodeMap::Tanh(beta) => beta.is_finite() && beta > 0.0 && beta <= 10.0,
        }
    }
}

/// The collocation points `g(xi_j)`, the first-derivative matrix `d/dx = diag(1 / g') D` and
/// the quadrature weights `w_j g'(xi_j)` of degree `n` under `map` (for
/// [`NodeMap::Chebyshev`] exactly [`nodes`], [`differentiation`], [`clenshaw_curtis`]).
pub fn mapped(n: usize, map: NodeMap) -> (DVector<f64>, DMatrix<f64>, DVector<f64>) {
    let xi = nodes(n);
    let mut d = differentiation(n);
    let mut w = clenshaw_curtis(n);
    if map == NodeMap::Chebyshev {
        return (xi, d, w);
    }
    let mut x = xi.clone();
    for j in 0..=n {
        let (g, gp) = map.eval(xi[j]);
        x[j] = g;
        w[j] *= gp;
        d.row_mut(j).scale_mut(1.0 / gp);
    }
    (x, d, w)
}

/// Clenshaw–Curtis quadrature weights on [`nodes`]: `sum_j w_j f(x_j)` integrates every
/// polynomial of degree `<= N` over `[-1, 1]` exactly (Trefethen, `clencurt.m`).
pub fn clenshaw_curtis(n: usize) -> DVector<f64> {
    let mut w = DVector::zeros(n + 1);
    if n == 0 {
        w[0] = 2.0;
        return w;
    }
    let nf = n as f64;
    let theta = |j: usize| PI * j as f64 / nf;
    let mut v = vec![1.0; n + 1];
    let interior = 1..n;
    if n.is_multiple_of(2) {
        w[0] = 1.0 / (nf * nf - 1.0);
        w[n] = w[0];
        for k in 1..n / 2 {
            for j in interior.clone() {
                v[j] -= 2.0 * (2.0 * k as f64 * theta(j)).cos() / (4.0 * (k * k) as f64 - 1.0);
            }
        }
        for j in interior.clone() {
            v[j] -= (nf * theta(j)).cos() / (nf * nf - 1.0);
        }
    } else {
        w[0] = 1.0 / (nf * nf);
        w[n] = w[0];
        for k in 1..=(n - 1) / 2 {
            for j in interior.clone() {
                v[j] -= 2.0 * (2.0 * k as f64 * theta(j)).cos() / (4.0 * (k * k) as f64 - 1.0);
            }
        }
    }
    for j in interior {
        w[j] = 2.0 * v[j] / nf;
    }
    w
}

/// The row `e` with `e . f = p(x)` for the interpolant `p` of nodal values `f`: the
/// barycentric formula with the Chebyshev–Lobatto weights `(-1)^j` (halved at the ends).
pub fn interpolation_row(n: usize, x: f64) -> DVector<f64> {
    let nodes = nodes(n);
    let mut e = DVector::zeros(n + 1);
    if let Some(j) = nodes.iter().position(|&xj| xj == x) {
        e[j] = 1.0;
        return e;
    }
    let mut total = 0.0;
    for j in 0..=n {
        let mut w = if j % 2 == 0 { 1.0 } else { -1.0 };
        if j == 0 || j == n {
            w *= 0.5;
        }
        e[j] = w / (x - nodes[j]);
        total += e[j];
    }
    e / total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_run_from_one_to_minus_one_antisymmetrically() {
        for n in [1, 2, 7, 8, 75] {
            let x = nodes(n);
            assert_eq!(x[0], 1.0);
            assert_eq!(x[n], -1.0);
            for j in 0..=n {
                assert_eq!(x[j], -x[n - j], "n = {n}, j = {j}");
                assert!((x[j] - (PI * j as f64 / n as f64).cos()).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn differentiation_is_exact_on_polynomials_of_degree_n() {
        // p(x) = x^n + 3 x^2 - x: D p = n x^(n-1) + 6 x - 1 to round-off (1e-12 relative to
        // the largest entry of D p, ~ n^2).
        for n in [4, 9, 16, 31] {
            let x = nodes(n);
            let d = differentiation(n);
            let p = x.map(|x| x.powi(n as i32) + 3.0 * x * x - x);
            let dp = &d * &p;
            for i in 0..=n {
                let exact = n as f64 * x[i].powi(n as i32 - 1) + 6.0 * x[i] - 1.0;
                assert!((dp[i] - exact).abs() < 1e-12 * (n * n) as f64, "n = {n}");
            }
            // Constants map to zero exactly, by construction of the diagonal.
            let ones = DVector::from_element(n + 1, 1.0);
            assert!((&d * ones).amax() < 1e-12);
        }
    }

    #[test]
    fn clenshaw_curtis_integrates_polynomials_and_cosines() {
        for n in [2, 5, 8, 15, 75] {
            let x = nodes(n);
            let w = clenshaw_curtis(n);
            assert!((w.sum() - 2.0).abs() < 1e-14, "n = {n}");
            // x^2 over [-1, 1] is 2/3 once n >= 2.
            let i2: f64 = w.iter().zip(x.iter()).map(|(w, x)| w * x * x).sum();
            assert!((i2 - 2.0 / 3.0).abs() < 1e-14, "n = {n}");
        }
        // A smooth function converges spectrally: int cos(3x) = 2 sin(3)/3, to 1e-14 at n = 30.
        let (x, w) = (nodes(30), clenshaw_curtis(30));
        let i: f64 = w
            .iter()
            .zip(x.iter())
            .map(|(w, x)| w * (3.0 * x).cos())
            .sum();
        assert!((i - 2.0 * 3f64.sin() / 3.0).abs() < 1e-14);
    }

    #[test]
    fn the_tanh_map_differentiates_and_integrates_smooth_functions() {
        // On x = g(xi) the interpolant is a polynomial in xi: exp(x) is differentiated and
        // integrated spectrally (to 1e-10 at n = 40, beta = 1.5).
        let (x, d, w) = mapped(40, NodeMap::Tanh(1.5));
        assert_eq!((x[0], x[40], x[20]), (1.0, -1.0, 0.0));
        let f = x.map(f64::exp);
        assert!((&d * &f - &f).amax() < 1e-10);
        assert!((w.dot(&f) - (1f64.exp() - (-1f64).exp())).abs() < 1e-12);
    }

    #[test]
    fn interpolation_row_reproduces_the_interpolant() {
        let n = 12;
        let x = nodes(n);
        let f = x.map(|x| x.powi(5) - 2.0 * x);
        for t in [0.0, 0.3, -0.77, x[4]] {
            let e = interpolation_row(n, t);
            assert!((e.dot(&f) - (t.powi(5) - 2.0 * t)).abs() < 1e-14, "x = {t}");
        }
    }
}
