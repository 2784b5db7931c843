//! The collocation system: unknowns, equations, residual and its exact Jacobian.
//!
//! Unknowns, in this order: `r_0..r_N`, `z_0..z_N` at the nodes (`j = 0` the north pole), then
//! those of `L`, `P`, `Sigma`, `eta` that the scene leaves free ([`Layout`]). The rows are
//! listed at [`residual`].
//!
//! Why the first integral replaces one pole condition: with `r S` collocated at the interior
//! nodes, `r_s^2 + z_s^2 = 1` at the interior nodes and `r = 0`, `z_s = 0` at both poles, the
//! system is square but nearly singular (smallest singular value `5e-4` at `N = 24`, exactly
//! singular at odd `N`, measured on the free prolate): a combination of the four pole rows is
//! almost implied by the interior rows, and the near-null direction is the pole force (the
//! `s^2 ln s` mode, which the interior rows cannot see), with `P` and `Sigma` moving along it.
//! Newton then drifts along it to `eta ~ 1`. Replacing `z_s = 0` at the south pole by the
//! first integral at the equator `= eta` removes the dependency and fixes the force, as the
//! paper's `H_s = 0` does for a free vesicle; the south pole's slope is then a result, zero
//! only to the collocation error.

use super::cheb;
use crate::scene::{Quantity, Scene};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// A scene quantity the collocation fixes by an equation rather than by removing an unknown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Constraint {
    /// `V = nu 4 pi / 3`.
    ReducedVolume(f64),
    /// `z_0 - z_N = h`.
    Height(f64),
}

/// Which unknowns are free and which equations close the system.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Chebyshev degree `N` (`N + 1` nodes).
    pub n: usize,
    /// `L` if fixed.
    pub length: Option<f64>,
    /// `P` if fixed.
    pub pressure: Option<f64>,
    /// `Sigma` if fixed.
    pub tension: Option<f64>,
    /// `eta` (the force) if fixed.
    pub eta: Option<f64>,
    /// The scene's equations.
    pub constraints: Vec<Constraint>,
    /// Spontaneous curvature.
    pub c0: f64,
}

impl Layout {
    /// The layout of `scene` at degree `n`.
    pub fn new(scene: &Scene, n: usize) -> Self {
        let mut layout = Layout {
            n,
            length: None,
            pressure: None,
            tension: None,
            eta: None,
            constraints: Vec::new(),
            c0: scene.c0,
        };
        for &(q, v) in scene.fixed() {
            match q {
                Quantity::Length => layout.length = Some(v),
                Quantity::Pressure => layout.pressure = Some(v),
                Quantity::Tension => layout.tension = Some(v),
                Quantity::ReducedVolume => layout.constraints.push(Constraint::ReducedVolume(v)),
                Quantity::Force => layout.eta = Some(crate::conventions::eta_from_force(v)),
                Quantity::Height => layout.constraints.push(Constraint::Height(v)),
            }
        }
        layout
    }

    /// Number of unknowns (equal to the number of equations).
    pub fn len(&self) -> usize {
        2 * (self.n + 1) + self.extras().len()
    }

    /// Never empty.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The free scalars in order.
    pub fn extras(&self) -> Vec<Scalar> {
        let mut v = Vec::new();
        if self.length.is_none() {
            v.push(Scalar::Length);
        }
        if self.pressure.is_none() {
            v.push(Scalar::Pressure);
        }
        if self.tension.is_none() {
            v.push(Scalar::Tension);
        }
        if self.eta.is_none() {
            v.push(Scalar::Eta);
        }
        v
    }

    /// Column of a free scalar.
    pub fn column(&self, s: Scalar) -> Option<usize> {
        self.extras()
            .iter()
            .position(|&e| e == s)
            .map(|k| 2 * (self.n + 1) + k)
    }

    /// Packs nodal `r`, `z` and the scalars into an unknown vector.
    pub fn pack(&self, r: &[f64], z: &[f64], scalars: [f64; 4]) -> DVector<f64> {
        let n1 = self.n + 1;
        let mut x = DVector::zeros(self.len());
        for j in 0..n1 {
            x[j] = r[j];
            x[n1 + j] = z[j];
        }
        for (k, e) in self.extras().iter().enumerate() {
            x[2 * n1 + k] = scalars[*e as usize];
        }
        x
    }

    /// `[L, P, Sigma, eta]` of an unknown vector (fixed or free).
    pub fn scalars(&self, x: &DVector<f64>) -> [f64; 4] {
        let get = |s: Scalar, fixed: Option<f64>| {
            fixed.unwrap_or_else(|| x[self.column(s).expect("a free scalar has a column")])
        };
        [
            get(Scalar::Length, self.length),
            get(Scalar::Pressure, self.pressure),
            get(Scalar::Tension, self.tension),
            get(Scalar::Eta, self.eta),
        ]
    }
}

/// A scalar unknown (its discriminant indexes `[L, P, Sigma, eta]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    /// Meridian length `L`.
    Length = 0,
    /// Pressure `P`.
    Pressure = 1,
    /// Tension `Sigma`.
    Tension = 2,
    /// The pole-force multiplier `eta`.
    Eta = 3,
}

/// The fixed matrices of degree `N`.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Degree.
    pub n: usize,
    /// Nodes `x_j`.
    pub x: DVector<f64>,
    /// `d/dx`.
    pub d: DMatrix<f64>,
    /// `d^2/dx^2`.
    pub d2: DMatrix<f64>,
    /// `d^3/dx^3`.
    pub d3: DMatrix<f64>,
    /// `d^4/dx^4`.
    pub d4: DMatrix<f64>,
    /// Clenshaw–Curtis weights.
    pub w: DVector<f64>,
    /// Interpolation at `x = 0` (mid-arclength).
    pub mid: DVector<f64>,
}

impl Grid {
    /// The grid of degree `n` on the plain Chebyshev nodes.
    pub fn new(n: usize) -> Self {
        Self::mapped(n, cheb::NodeMap::Chebyshev)
    }

    /// The grid of degree `n` on the nodes of `map` ([`cheb::mapped`]): `d` is
    /// `diag(1 / g') D`, `d2 = d d` and so on, so every row and its exact Jacobian are those
    /// of the plain grid with the matrices replaced. `mid` stays the interpolation at
    /// `xi = 0`, which is `x = 0` as the map is odd.
    pub fn mapped(n: usize, map: cheb::NodeMap) -> Self {
        let (x, d, w) = cheb::mapped(n, map);
        let d2 = &d * &d;
        let d3 = &d * &d2;
        let d4 = &d * &d3;
        Grid {
            n,
            x,
            d4,
            d3,
            d2,
            d,
            w,
            mid: cheb::interpolation_row(n, 0.0),
        }
    }

    /// Arclength of the nodes for meridian length `length`: `s = L (1 - x) / 2`.
    pub fn arclength(&self, length: f64) -> DVector<f64> {
        self.x.map(|x| 0.5 * length * (1.0 - x))
    }
}

/// Nodal fields of an iterate, each with its derivative with respect to the unknowns
/// (`(N+1) x len` matrices; the last columns those of the free scalars).
#[derive(Clone, Debug)]
pub struct Fields {
    /// `alpha = ds/dx`'s inverse: `d/ds = alpha d/dx`, `alpha = -2 / L`.
    pub alpha: f64,
    /// `L`, `P`, `Sigma`.
    pub length: f64,
    /// Pressure.
    pub pressure: f64,
    /// Tension.
    pub tension: f64,
    /// `eta`.
    pub eta: f64,
    /// `r` and `z` at the nodes.
    pub r: DVector<f64>,
    /// Height.
    pub z: DVector<f64>,
    /// `r_x`, `z_x`, `r_xx`, `z_xx`.
    pub r1: DVector<f64>,
    /// `z_x`.
    pub z1: DVector<f64>,
    /// `r_xx`.
    pub r2: DVector<f64>,
    /// `z_xx`.
    pub z2: DVector<f64>,
    /// Meridional curvature `c1 = r_s z_ss - z_s r_ss` (paper Eq. `eq meridional curvature`).
    pub c1: DVector<f64>,
    /// Azimuthal curvature `c2 = z_s / r` (paper Eq. `eq azimuthal curvature`), `z_ss / r_s`
    /// at the poles.
    pub c2: DVector<f64>,
    /// Mean curvature `H = -(c1 + c2) / 2`.
    pub h: DVector<f64>,
    /// `r_xxx`.
    pub r3: DVector<f64>,
    /// `z_xxx`.
    pub z3: DVector<f64>,
    /// `H_s` at the interior nodes from the derivatives of `r` and `z` (0 at the poles,
    /// where nothing uses it).
    pub hs: DVector<f64>,
    /// `H_ss` at the interior nodes (0 at the poles).
    pub hss: DVector<f64>,
    /// `d H_ss`.
    pub dhss: DMatrix<f64>,
    /// Derivatives of `c1`, `c2`, `H`, `H_s` with respect to the unknowns.
    pub dc1: DMatrix<f64>,
    /// `d c2`.
    pub dc2: DMatrix<f64>,
    /// `d H`.
    pub dh: DMatrix<f64>,
    /// `d H_s`.
    pub dhs: DMatrix<f64>,
}

/// Evaluates the nodal fields and their derivatives at `x`.
pub fn fields(grid: &Grid, layout: &Layout, x: &DVector<f64>) -> Fields {
    let n1 = grid.n + 1;
    let m = layout.len();
    let [length, pressure, tension, eta] = layout.scalars(x);
    let lcol = layout.column(Scalar::Length);
    let r = x.rows(0, n1).into_owned();
    let z = x.rows(n1, n1).into_owned();
    let (d, d2) = (&grid.d, &grid.d2);
    let r1 = d * &r;
    let z1 = d * &z;
    let r2 = d2 * &r;
    let z2 = d2 * &z;
    let alpha = -2.0 / length;
    let a3 = alpha.powi(3);
    let c1 = (r1.component_mul(&z2) - z1.component_mul(&r2)) * a3;
    let pole = |j: usize| j == 0 || j == grid.n;
    let c2 = DVector::from_fn(n1, |j, _| {
        if pole(j) {
            alpha * z2[j] / r1[j]
        } else {
            alpha * z1[j] / r[j]
        }
    });
    let mut dc1 = DMatrix::zeros(n1, m);
    let mut dc2 = DMatrix::zeros(n1, m);
    for i in 0..n1 {
        for k in 0..n1 {
            dc1[(i, k)] = a3 * (z2[i] * d[(i, k)] - z1[i] * d2[(i, k)]);
            dc1[(i, n1 + k)] = a3 * (r1[i] * d2[(i, k)] - r2[i] * d[(i, k)]);
            if pole(i) {
                dc2[(i, k)] = -alpha * z2[i] / (r1[i] * r1[i]) * d[(i, k)];
                dc2[(i, n1 + k)] = alpha / r1[i] * d2[(i, k)];
            } else {
                dc2[(i, n1 + k)] = alpha / r[i] * d[(i, k)];
            }
        }
        if !pole(i) {
            dc2[(i, i)] = -alpha * z1[i] / (r[i] * r[i]);
        }
        if let Some(l) = lcol {
            dc1[(i, l)] = -3.0 * c1[i] / length;
            dc2[(i, l)] = -c2[i] / length;
        }
    }
    let h = (&c1 + &c2) * -0.5;
    let dh = (&dc1 + &dc2) * -0.5;
    // H_s = -(c1_s + c2_s) / 2 with c1_s = alpha^4 (r_x z_xxx - z_x r_xxx) and
    // c2_s = alpha^2 (z_xx / r - z_x r_x / r^2): third derivatives of the polynomials, not a
    // derivative of nodal H (whose top mode T_N has a derivative vanishing at every interior
    // node, a spurious mode of the collocation).
    let d3 = &grid.d3;
    let r3 = d3 * &r;
    let z3 = d3 * &z;
    let a2 = alpha * alpha;
    let a4 = a2 * a2;
    let mut hs = DVector::zeros(n1);
    let mut dhs = DMatrix::zeros(n1, m);
    for i in 1..grid.n {
        let c1s = a4 * (r1[i] * z3[i] - z1[i] * r3[i]);
        let ri = r[i];
        let c2s = a2 * (z2[i] / ri - z1[i] * r1[i] / (ri * ri));
        hs[i] = -0.5 * (c1s + c2s);
        for k in 0..n1 {
            let dc1s_r = a4 * (z3[i] * d[(i, k)] - z1[i] * d3[(i, k)]);
            let dc1s_z = a4 * (r1[i] * d3[(i, k)] - r3[i] * d[(i, k)]);
            let dc2s_r = -a2 * z1[i] / (ri * ri) * d[(i, k)];
            let dc2s_z = a2 * (d2[(i, k)] / ri - r1[i] / (ri * ri) * d[(i, k)]);
            dhs[(i, k)] = -0.5 * (dc1s_r + dc2s_r);
            dhs[(i, n1 + k)] = -0.5 * (dc1s_z + dc2s_z);
        }
        dhs[(i, i)] += -0.5 * a2 * (-z2[i] / (ri * ri) + 2.0 * z1[i] * r1[i] / (ri * ri * ri));
        if let Some(l) = lcol {
            dhs[(i, l)] = -0.5 * (-4.0 * c1s - 2.0 * c2s) / length;
        }
    }
    // H_ss = -(c1_ss + c2_ss) / 2 with
    //   c1_ss = alpha^5 (r_xx z_xxx + r_x z_xxxx - z_xx r_xxx - z_x r_xxxx),
    //   c2_ss = alpha^3 (z_xxx / r - (2 z_xx r_x + z_x r_xx) / r^2 + 2 z_x r_x^2 / r^3).
    let d4 = &grid.d4;
    let r4 = d4 * &r;
    let z4 = d4 * &z;
    let a3 = a2 * alpha;
    let a5 = a4 * alpha;
    let mut hss = DVector::zeros(n1);
    let mut dhss = DMatrix::zeros(n1, m);
    for i in 1..grid.n {
        let ri = r[i];
        let (p1, p2, p3, p4) = (r1[i], r2[i], r3[i], r4[i]);
        let (q1, q2, q3, q4) = (z1[i], z2[i], z3[i], z4[i]);
        let c1ss = a5 * (p2 * q3 + p1 * q4 - q2 * p3 - q1 * p4);
        let c2ss = a3
            * (q3 / ri - (2.0 * q2 * p1 + q1 * p2) / (ri * ri) + 2.0 * q1 * p1 * p1 / ri.powi(3));
        hss[i] = -0.5 * (c1ss + c2ss);
        // Partial derivatives of c2ss / a3 with respect to r, r_x, r_xx, z_x, z_xx, z_xxx.
        let u_r = -q3 / (ri * ri) + 2.0 * (2.0 * q2 * p1 + q1 * p2) / ri.powi(3)
            - 6.0 * q1 * p1 * p1 / ri.powi(4);
        let u_p1 = -2.0 * q2 / (ri * ri) + 4.0 * q1 * p1 / ri.powi(3);
        let u_p2 = -q1 / (ri * ri);
        let u_q1 = -p2 / (ri * ri) + 2.0 * p1 * p1 / ri.powi(3);
        let u_q2 = -2.0 * p1 / (ri * ri);
        let u_q3 = 1.0 / ri;
        for k in 0..n1 {
            let (e1, e2, e3, e4) = (d[(i, k)], d2[(i, k)], d3[(i, k)], d4[(i, k)]);
            let dc1_r = a5 * (q3 * e2 + q4 * e1 - q2 * e3 - q1 * e4);
            let dc1_z = a5 * (p2 * e3 + p1 * e4 - p3 * e2 - p4 * e1);
            let dc2_r = a3 * (u_p1 * e1 + u_p2 * e2);
            let dc2_z = a3 * (u_q1 * e1 + u_q2 * e2 + u_q3 * e3);
            dhss[(i, k)] = -0.5 * (dc1_r + dc2_r);
            dhss[(i, n1 + k)] = -0.5 * (dc1_z + dc2_z);
        }
        dhss[(i, i)] += -0.5 * a3 * u_r;
        if let Some(l) = lcol {
            dhss[(i, l)] = -0.5 * (-5.0 * c1ss - 3.0 * c2ss) / length;
        }
    }
    Fields {
        alpha,
        length,
        pressure,
        tension,
        eta,
        r,
        z,
        r1,
        z1,
        r2,
        z2,
        c1,
        c2,
        h,
        r3,
        z3,
        hs,
        hss,
        dhss,
        dc1,
        dc2,
        dh,
        dhs,
    }
}

/// The bending part of the shape equation, `g = (2H - C0)(2H^2 + C0 H - 2K) - 2 Sigma H - P`,
/// and its partial derivatives `(g, dg/dH, dg/dK)`.
fn bending(h: f64, k: f64, c0: f64, sigma: f64, p: f64) -> (f64, f64, f64) {
    let a = 2.0 * h - c0;
    let b = 2.0 * h * h + c0 * h - 2.0 * k;
    (
        a * b - 2.0 * sigma * h - p,
        2.0 * b + a * (4.0 * h + c0) - 2.0 * sigma,
        -2.0 * a,
    )
}

/// One row of the system with its Jacobian row.
struct Rows {
    f: DVector<f64>,
    j: DMatrix<f64>,
    next: usize,
}

impl Rows {
    fn push(&mut self, value: f64, grad: impl Fn(&mut [f64])) {
        let i = self.next;
        self.f[i] = value;
        let mut row = vec![0.0; self.j.ncols()];
        grad(&mut row);
        for (k, v) in row.into_iter().enumerate() {
            self.j[(i, k)] = v;
        }
        self.next += 1;
    }
}

/// The first integral of the shape equation (the axial force balance, `eta` in units of
/// `2 pi kappa / l_c`), from pointwise values:
/// `eta = -2 r r_s H_s + r z_s (c2 - c1) H + (P/2) r^2 - (Sigma + C0^2/2) r z_s - C0 z_s^2`,
/// with the partial derivatives with respect to `(r, r_s, z_s, H, H_s, c1, c2, P, Sigma)`.
#[allow(clippy::too_many_arguments)]
pub fn first_integral(
    r: f64,
    rs: f64,
    zs: f64,
    h: f64,
    hs: f64,
    c1: f64,
    c2: f64,
    p: f64,
    sigma: f64,
    c0: f64,
) -> (f64, [f64; 9]) {
    let t = sigma + 0.5 * c0 * c0;
    let value =
        -2.0 * r * rs * hs + r * zs * (c2 - c1) * h + 0.5 * p * r * r - t * r * zs - c0 * zs * zs;
    let grad = [
        -2.0 * rs * hs + zs * (c2 - c1) * h + p * r - t * zs,
        -2.0 * r * hs,
        r * (c2 - c1) * h - t * r - 2.0 * c0 * zs,
        r * zs * (c2 - c1),
        -2.0 * r * rs,
        -r * zs * h,
        r * zs * h,
        0.5 * r * r,
        -r * zs,
    ];
    (value, grad)
}

/// The nodal first integral `eta_j` (see [`first_integral`]) at every node, and its
/// derivative with respect to the unknowns (the `eta` column not included).
pub fn first_integral_nodal(
    grid: &Grid,
    layout: &Layout,
    f: &Fields,
) -> (DVector<f64>, DMatrix<f64>) {
    let n1 = grid.n + 1;
    let m = layout.len();
    let lcol = layout.column(Scalar::Length);
    let pcol = layout.column(Scalar::Pressure);
    let scol = layout.column(Scalar::Tension);
    let alpha = f.alpha;
    let d = &grid.d;
    let mut value = DVector::zeros(n1);
    let mut jac = DMatrix::zeros(n1, m);
    for j in 0..n1 {
        let (rs, zs, hs) = (alpha * f.r1[j], alpha * f.z1[j], f.hs[j]);
        let (v, g) = first_integral(
            f.r[j], rs, zs, f.h[j], hs, f.c1[j], f.c2[j], f.pressure, f.tension, layout.c0,
        );
        value[j] = v;
        for k in 0..m {
            jac[(j, k)] = g[3] * f.dh[(j, k)]
                + g[4] * f.dhs[(j, k)]
                + g[5] * f.dc1[(j, k)]
                + g[6] * f.dc2[(j, k)];
        }
        for k in 0..n1 {
            jac[(j, k)] += g[1] * alpha * d[(j, k)];
            jac[(j, n1 + k)] += g[2] * alpha * d[(j, k)];
        }
        jac[(j, j)] += g[0];
        if let Some(l) = lcol {
            jac[(j, l)] -= (g[1] * rs + g[2] * zs) / f.length;
        }
        if let Some(p) = pcol {
            jac[(j, p)] += g[7];
        }
        if let Some(s) = scol {
            jac[(j, s)] += g[8];
        }
    }
    (value, jac)
}

/// The paper's general shape equation (Eq. `Shape Eq normal`, with `C0`) at the interior
/// nodes, `2 (r H_s)_s / r + (2H - C0)(2H^2 + C0 H - 2K) - 2 Sigma H - P` (the rows of
/// [`residual`] are this times `r`).
pub fn shape_equation(grid: &Grid, layout: &Layout, f: &Fields) -> DVector<f64> {
    DVector::from_fn(grid.n - 1, |k, _| {
        let i = k + 1;
        let laplace = f.alpha * f.r1[i] * f.hs[i] / f.r[i] + f.hss[i];
        let (g, _, _) = bending(f.h[i], f.c1[i] * f.c2[i], layout.c0, f.tension, f.pressure);
        2.0 * laplace + g
    })
}

/// `(c1, c2, H, H_s)` at one point from the `x`-derivatives of `r` and `z` there
/// (`alpha = -2 / L`).
#[allow(clippy::too_many_arguments)]
pub fn curvatures_at(
    alpha: f64,
    r: f64,
    r1: f64,
    r2: f64,
    r3: f64,
    z1: f64,
    z2: f64,
    z3: f64,
) -> (f64, f64, f64, f64) {
    let a2 = alpha * alpha;
    let c1 = a2 * alpha * (r1 * z2 - z1 * r2);
    let c2 = alpha * z1 / r;
    let c1s = a2 * a2 * (r1 * z3 - z1 * r3);
    let c2s = a2 * (z2 / r - z1 * r1 / (r * r));
    (c1, c2, -0.5 * (c1 + c2), -0.5 * (c1s + c2s))
}

/// The first integral at mid-arclength (`x = 0`) from the interpolants of `r` and `z` and
/// their derivatives there, with its gradient with respect to the unknowns (the `eta`
/// column not included): the paper's "eta from the Hamiltonian at the equator".
pub fn equator_first_integral(grid: &Grid, layout: &Layout, f: &Fields) -> (f64, DVector<f64>) {
    let n1 = grid.n + 1;
    let e = &grid.mid;
    let ed: [DVector<f64>; 4] = [
        e.clone(),
        grid.d.tr_mul(e),
        grid.d2.tr_mul(e),
        grid.d3.tr_mul(e),
    ];
    let rv: Vec<f64> = ed.iter().map(|row| row.dot(&f.r)).collect();
    let zv: Vec<f64> = ed.iter().map(|row| row.dot(&f.z)).collect();
    let (a, r) = (f.alpha, rv[0]);
    let (r1, r2, r3) = (rv[1], rv[2], rv[3]);
    let (z1, z2, z3) = (zv[1], zv[2], zv[3]);
    let (c1, c2, h, hs) = curvatures_at(a, r, r1, r2, r3, z1, z2, z3);
    let (rs, zs) = (a * r1, a * z1);
    let (value, g) = first_integral(r, rs, zs, h, hs, c1, c2, f.pressure, f.tension, layout.c0);
    let (a2, a3) = (a * a, a * a * a);
    let a4 = a2 * a2;
    // Partials of (c1, c2, c1s, c2s) with respect to (r, r1, r2, r3, z1, z2, z3).
    let dc1 = [0.0, a3 * z2, -a3 * z1, 0.0, -a3 * r2, a3 * r1, 0.0];
    let dc2 = [-a * z1 / (r * r), 0.0, 0.0, 0.0, a / r, 0.0, 0.0];
    let dc1s = [0.0, a4 * z3, 0.0, -a4 * z1, -a4 * r3, 0.0, a4 * r1];
    let dc2s = [
        a2 * (-z2 / (r * r) + 2.0 * z1 * r1 / (r * r * r)),
        -a2 * z1 / (r * r),
        0.0,
        0.0,
        -a2 * r1 / (r * r),
        a2 / r,
        0.0,
    ];
    let mut w = [0.0; 7];
    for k in 0..7 {
        let dh = -0.5 * (dc1[k] + dc2[k]);
        let dhs = -0.5 * (dc1s[k] + dc2s[k]);
        w[k] = g[3] * dh + g[4] * dhs + g[5] * dc1[k] + g[6] * dc2[k];
    }
    w[0] += g[0];
    w[1] += g[1] * a;
    w[4] += g[2] * a;
    let mut grad = DVector::zeros(layout.len());
    for j in 0..n1 {
        grad[j] = w[0] * ed[0][j] + w[1] * ed[1][j] + w[2] * ed[2][j] + w[3] * ed[3][j];
        grad[n1 + j] = w[4] * ed[1][j] + w[5] * ed[2][j] + w[6] * ed[3][j];
    }
    if let Some(l) = layout.column(Scalar::Length) {
        // rs, zs ~ alpha; c1 ~ alpha^3; c2 ~ alpha; c1s ~ alpha^4; c2s ~ alpha^2.
        let c1s = a4 * (r1 * z3 - z1 * r3);
        let c2s = a2 * (z2 / r - z1 * r1 / (r * r));
        let dl = |k: f64, v: f64| -k * v / f.length;
        let dh = -0.5 * (dl(3.0, c1) + dl(1.0, c2));
        let dhs = -0.5 * (dl(4.0, c1s) + dl(2.0, c2s));
        grad[l] = g[1] * dl(1.0, rs)
            + g[2] * dl(1.0, zs)
            + g[3] * dh
            + g[4] * dhs
            + g[5] * dl(3.0, c1)
            + g[6] * dl(1.0, c2);
    }
    if let Some(p) = layout.column(Scalar::Pressure) {
        grad[p] = g[7];
    }
    if let Some(s) = layout.column(Scalar::Tension) {
        grad[s] = g[8];
    }
    (value, grad)
}

/// The area `2 pi int r ds = pi L sum w_j r_j` and volume
/// `pi int r^2 (-z_s) ds = pi sum w_j r_j^2 z_x,j` (Clenshaw–Curtis).
pub fn area_volume(grid: &Grid, f: &Fields) -> (f64, f64) {
    let area = PI * f.length * grid.w.dot(&f.r);
    let volume = PI
        * (0..=grid.n)
            .map(|j| grid.w[j] * f.r[j] * f.r[j] * f.z1[j])
            .sum::<f64>();
    (area, volume)
}

/// The residual and exact Jacobian of the collocation system at `x`:
///
/// | rows | equation |
/// |---|---|
/// | `N - 1` | `r S` (the shape equation times `r`) at the interior nodes |
/// | `N - 1` | `r_s^2 + z_s^2 = 1` at the interior nodes |
/// | 2 | `r = 0` at both poles |
/// | 1 | `z_s = 0` at the north pole (paper Eq. `boundary condition z`) |
/// | 1 | the first integral at mid-arclength `= eta` ([`equator_first_integral`]) |
/// | 1 | `z_N = 0` (the south pole at the origin: no translation) |
/// | 1 | area `= 4 pi` |
/// | 0..2 | `V = nu 4 pi / 3`, `z_0 - z_N = h`, as the scene fixes |
pub fn residual(grid: &Grid, layout: &Layout, x: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
    let f = fields(grid, layout, x);
    let n = grid.n;
    let n1 = n + 1;
    let m = layout.len();
    let lcol = layout.column(Scalar::Length);
    let ecol = layout.column(Scalar::Eta);
    let alpha = f.alpha;
    let a2 = alpha * alpha;
    let d = &grid.d;
    let mut rows = Rows {
        f: DVector::zeros(m),
        j: DMatrix::zeros(m, m),
        next: 0,
    };

    // r S = 2 r_s H_s + 2 r H_ss + r g at the interior nodes.
    let pcol = layout.column(Scalar::Pressure);
    let scol = layout.column(Scalar::Tension);
    for i in 1..n {
        let k_i = f.c1[i] * f.c2[i];
        let (g, gh, gk) = bending(f.h[i], k_i, layout.c0, f.tension, f.pressure);
        let rs = alpha * f.r1[i];
        let value = 2.0 * rs * f.hs[i] + 2.0 * f.r[i] * f.hss[i] + f.r[i] * g;
        rows.push(value, |row| {
            for (k, v) in row.iter_mut().enumerate() {
                let dk = f.c2[i] * f.dc1[(i, k)] + f.c1[i] * f.dc2[(i, k)];
                *v = 2.0 * rs * f.dhs[(i, k)]
                    + 2.0 * f.r[i] * f.dhss[(i, k)]
                    + f.r[i] * (gh * f.dh[(i, k)] + gk * dk);
            }
            for k in 0..n1 {
                row[k] += 2.0 * alpha * d[(i, k)] * f.hs[i];
            }
            row[i] += 2.0 * f.hss[i] + g;
            if let Some(l) = lcol {
                row[l] += -2.0 * rs * f.hs[i] / f.length;
            }
            if let Some(p) = pcol {
                row[p] += -f.r[i];
            }
            if let Some(s) = scol {
                row[s] += -2.0 * f.r[i] * f.h[i];
            }
        });
    }
    for i in 1..n {
        let sq = f.r1[i] * f.r1[i] + f.z1[i] * f.z1[i];
        rows.push(a2 * sq - 1.0, |row| {
            for k in 0..n1 {
                row[k] = 2.0 * a2 * f.r1[i] * d[(i, k)];
                row[n1 + k] = 2.0 * a2 * f.z1[i] * d[(i, k)];
            }
            if let Some(l) = lcol {
                row[l] = -2.0 * a2 * sq / f.length;
            }
        });
    }
    for j in [0, n] {
        rows.push(f.r[j], |row| row[j] = 1.0);
    }
    {
        let j = 0;
        rows.push(alpha * f.z1[j], |row| {
            for k in 0..n1 {
                row[n1 + k] = alpha * d[(j, k)];
            }
            if let Some(l) = lcol {
                row[l] = -alpha * f.z1[j] / f.length;
            }
        });
    }
    let (fi, grad) = equator_first_integral(grid, layout, &f);
    rows.push(fi - f.eta, |row| {
        row.copy_from_slice(grad.as_slice());
        if let Some(e) = ecol {
            row[e] = -1.0;
        }
    });
    rows.push(f.z[n], |row| row[n1 + n] = 1.0);
    let (area, volume) = area_volume(grid, &f);
    rows.push(area - crate::conventions::AREA, |row| {
        for (v, w) in row.iter_mut().zip(grid.w.iter()) {
            *v = PI * f.length * w;
        }
        if let Some(l) = lcol {
            row[l] = area / f.length;
        }
    });
    for c in &layout.constraints {
        match *c {
            Constraint::ReducedVolume(nu) => {
                rows.push(volume - nu * crate::conventions::SPHERE_VOLUME, |row| {
                    for k in 0..n1 {
                        row[k] = 2.0 * PI * grid.w[k] * f.r[k] * f.z1[k];
                        row[n1 + k] = PI
                            * (0..n1)
                                .map(|j| grid.w[j] * f.r[j] * f.r[j] * d[(j, k)])
                                .sum::<f64>();
                    }
                })
            }
            Constraint::Height(h) => rows.push(f.z[0] - f.z[n] - h, |row| {
                row[n1] = 1.0;
                row[n1 + n] = -1.0;
            }),
        }
    }
    debug_assert_eq!(rows.next, m, "a square system");
    (rows.f, rows.j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Symmetry;

    /// A generic, non-symmetric iterate: a perturbed spheroid with every scalar free but two.
    pub(crate) fn generic(fixed: &[(Quantity, f64)], n: usize) -> (Grid, Layout, DVector<f64>) {
        let scene = Scene::new(fixed, 0.3, Symmetry::None).expect("a valid scene");
        let layout = Layout::new(&scene, n);
        let grid = Grid::new(n);
        let c = super::super::start::spheroid(1.3);
        let (mut r, mut z) = c.resample(n);
        for j in 1..n {
            let x = grid.x[j];
            r[j] *= 1.0 + 0.05 * x + 0.02 * (3.0 * x).sin();
            z[j] += 0.03 * (2.0 * x).cos();
        }
        let x = layout.pack(&r, &z, [c.length * 1.01, 9.0, -4.0, 0.4]);
        (grid, layout, x)
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let cases: [&[(Quantity, f64)]; 4] = [
            &[(Quantity::ReducedVolume, 0.9), (Quantity::Force, 0.0)],
            &[(Quantity::ReducedVolume, 0.9), (Quantity::Height, 2.5)],
            &[(Quantity::Length, 3.7), (Quantity::Pressure, 20.0)],
            &[(Quantity::Tension, -3.0), (Quantity::Force, 0.5)],
        ];
        for fixed in cases {
            let (grid, layout, x) = generic(fixed, 12);
            let (f, j) = residual(&grid, &layout, &x);
            assert_eq!(f.len(), layout.len(), "{fixed:?}: square");
            let mut worst: f64 = 0.0;
            for k in 0..x.len() {
                let h = 1e-6 * x[k].abs().max(1.0);
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[k] += h;
                xm[k] -= h;
                let fd =
                    (residual(&grid, &layout, &xp).0 - residual(&grid, &layout, &xm).0) / (2.0 * h);
                for i in 0..f.len() {
                    let scale = j[(i, k)].abs().max(1.0);
                    worst = worst.max((fd[i] - j[(i, k)]).abs() / scale);
                }
            }
            // Central differences at h = 1e-6 err by O(h^2 f''') ~ 1e-8 relative here.
            assert!(
                worst < 1e-6,
                "{fixed:?}: worst relative difference {worst:e}"
            );
        }
    }
}

#[cfg(test)]
mod first_integral_tests {
    use super::*;
    use crate::model::{Parameters, State, hamiltonian, idx, rhs};

    #[test]
    fn the_first_integral_is_eta_on_every_state_of_a_solution() {
        // A state with zero Hamiltonian (gamma chosen so) and psi_ss from the model's psi
        // equation: the first integral, written in (r, z) through r_s = cos psi,
        // z_s = -sin psi, c1 = -psi_s, c2 = -sin psi / r, returns the model's eta.
        let p = Parameters {
            eta: 0.7,
            sigma: -2.3,
            pressure: 5.1,
            c0: 0.4,
        };
        for (psi, psi_s, r) in [(0.7, 1.3, 0.6), (2.2, -0.4, 1.1), (1.4, 0.2, 0.3)] {
            let mut y = State::zeros();
            y[idx::PSI] = psi;
            y[idx::PSI_S] = psi_s;
            y[idx::R] = r;
            let ham0 = hamiltonian(&y, &p);
            y[idx::GAMMA] = -ham0 / f64::cos(psi);
            assert!(hamiltonian(&y, &p).abs() < 1e-13);
            let psi_ss = rhs(&y, &p)[idx::PSI_S];
            let (sn, cs) = f64::sin_cos(psi);
            let h = 0.5 * (psi_s + sn / r);
            let hs = 0.5 * (psi_ss + (cs * psi_s * r - sn * cs) / (r * r));
            let (v, _) = first_integral(
                r,
                cs,
                -sn,
                h,
                hs,
                -psi_s,
                -sn / r,
                p.pressure,
                p.sigma,
                p.c0,
            );
            assert!((v - p.eta).abs() < 1e-12, "{v} vs {}", p.eta);
        }
    }
}
