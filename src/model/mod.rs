//! The tilt-angle Euler–Lagrange system: state layout, right-hand side, Hamiltonian, curvatures.
//!
//! With `kappa = 1` (units in [`crate::conventions`]) the Lagrangian of the paper's Eq.
//! `eq Lagrangian`, with spontaneous curvature `C0` and this crate's sign of `eta`, is
//!
//! ```text
//!   Lag = (r/2)(psi_s + sin psi / r - C0)^2 + Sigma r + (P/2) r^2 sin psi
//!         + gamma (r_s - cos psi) - eta (z_s + sin psi).
//! ```
//!
//! Its Euler–Lagrange equations for `psi`, `r`, `z` are (paper Eqs. `eq JulicherSeifert 1`,
//! `eq JulicherSeifert 2 C0`, `eq JulicherSeifert 3`, with `eta -> -eta`):
//!
//! ```text
//!   psi_ss  = sin psi cos psi / r^2 - psi_s cos psi / r + (P/2) r cos psi
//!             + gamma sin psi / r - eta cos psi / r,
//!   gamma_s = (psi_s - C0)^2 / 2 - sin^2 psi / (2 r^2) + Sigma + P r sin psi,
//!   eta_s   = 0,
//! ```
//!
//! with `r_s = cos psi`, `z_s = -sin psi`. `C0` cancels from the `psi` equation because
//! `d/ds [C0 r] = C0 cos psi`. The state carries the four dynamic components
//! `(psi, psi_s, gamma, r)` and four quadratures `(z, area, volume, energy)` that nothing feeds
//! back on. Since `Lag` does not depend on `s`, the Hamiltonian
//!
//! ```text
//!   Ham = (r/2)[psi_s^2 - sin^2 psi / r^2] - C0^2 r / 2 + C0 sin psi - Sigma r
//!         - (P/2) r^2 sin psi + gamma cos psi + eta sin psi
//! ```
//!
//! (minus `Lag - psi_s dLag/dpsi_s - r_s dLag/dr_s - z_s dLag/dz_s`; paper Eq. `eq Hamiltonian`
//! with `eta -> -eta` and the `C0` terms) is conserved; free ends at the poles make it zero
//! (paper Eq. `eq Hamiltonian eq 0`), which the pole series satisfies through `gamma(0) = 0`.

pub mod variational;

use nalgebra::SVector;
use std::f64::consts::PI;

/// Indices into a [`State`].
pub mod idx {
    /// Tilt angle `psi`.
    pub const PSI: usize = 0;
    /// `psi_s = d psi / ds`.
    pub const PSI_S: usize = 1;
    /// Multiplier function `gamma`.
    pub const GAMMA: usize = 2;
    /// Distance from the axis `r`.
    pub const R: usize = 3;
    /// Height `z` relative to the start of the integration.
    pub const Z: usize = 4;
    /// Area swept, `int 2 pi r ds`.
    pub const AREA: usize = 5;
    /// Volume swept, `int pi r^2 sin psi ds`.
    pub const VOLUME: usize = 6;
    /// Reduced bending energy swept, `(1/8) int r (psi_s + sin psi / r - C0)^2 ds`.
    pub const ENERGY: usize = 7;
    /// Number of dynamic components (the first four).
    pub const DYNAMIC: usize = 4;
    /// Length of the state.
    pub const LEN: usize = 8;
}

/// `(psi, psi_s, gamma, r, z, area, volume, energy)`; see [`idx`].
pub type State = SVector<f64, { idx::LEN }>;

/// The constants in the right-hand side: multipliers and spontaneous curvature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameters {
    /// Pole-force multiplier; tensile force `F = 2 pi kappa eta` (see [`crate::conventions`]).
    pub eta: f64,
    /// Tension `Sigma`, the multiplier of the area.
    pub sigma: f64,
    /// Pressure difference `P = p_ex - p_in`, the multiplier of the volume.
    pub pressure: f64,
    /// Spontaneous curvature `C0`.
    pub c0: f64,
}

/// The right-hand side `dy/ds` of the shape equations, paper Eqs. `eq JulicherSeifert 1`,
/// `eq JulicherSeifert 2 C0` and `eq JulicherSeifert 3` with this crate's sign of `eta`:
///
/// ```text
///   psi_ss  = sin psi cos psi / r^2 - psi_s cos psi / r + (P/2) r cos psi
///             + gamma sin psi / r - eta cos psi / r,
///   gamma_s = (psi_s - C0)^2 / 2 - sin^2 psi / (2 r^2) + Sigma + P r sin psi,
///   r_s = cos psi,   z_s = -sin psi,
///   area_s = 2 pi r,   volume_s = pi r^2 sin psi,
///   energy_s = (r / 8)(psi_s + sin psi / r - C0)^2   (E_b / 8 pi with kappa = 1).
/// ```
///
/// Singular at `r = 0`; near the poles the series in [`crate::series`] take over.
#[inline]
pub fn rhs(y: &State, p: &Parameters) -> State {
    rhs_with(y, p, y[idx::PSI].sin_cos())
}

/// [`rhs`] with `(sin psi, cos psi)` supplied.
#[inline]
pub(crate) fn rhs_with(y: &State, p: &Parameters, (sn, cs): (f64, f64)) -> State {
    let (psi_s, gamma, r) = (y[idx::PSI_S], y[idx::GAMMA], y[idx::R]);
    let inv_r = 1.0 / r;
    let sin_over_r = sn * inv_r;
    let w = psi_s + sin_over_r - p.c0;
    let mut dy = State::zeros();
    dy[idx::PSI] = psi_s;
    dy[idx::PSI_S] =
        cs * inv_r * (sin_over_r - psi_s - p.eta) + 0.5 * p.pressure * r * cs + gamma * sin_over_r;
    dy[idx::GAMMA] = 0.5 * (psi_s - p.c0).powi(2) - 0.5 * sin_over_r * sin_over_r
        + p.sigma
        + p.pressure * r * sn;
    dy[idx::R] = cs;
    dy[idx::Z] = -sn;
    dy[idx::AREA] = 2.0 * PI * r;
    dy[idx::VOLUME] = PI * r * r * sn;
    dy[idx::ENERGY] = 0.125 * r * w * w;
    dy
}

/// The `gamma` that makes the `psi` equation hold on a given profile: for a curve with tilt
/// `psi`, `psi_s`, `psi_ss` at distance `r` from the axis, [`rhs`]'s `psi` equation solved for
/// `gamma`,
///
/// ```text
///   gamma = [r psi_ss - sin psi cos psi / r + psi_s cos psi - (P/2) r^2 cos psi
///            + eta cos psi] / sin psi.
/// ```
///
/// It is how a starting profile that is not a solution (a spheroid) gets the multiplier
/// function closest to one; undefined where `sin psi = 0` (the poles).
pub fn gamma_on_profile(psi: f64, psi_s: f64, psi_ss: f64, r: f64, p: &Parameters) -> f64 {
    let (sn, cs) = psi.sin_cos();
    (r * psi_ss - sn * cs / r + psi_s * cs - 0.5 * p.pressure * r * r * cs + p.eta * cs) / sn
}

/// The Hamiltonian (module documentation); zero on every shape spindle computes.
pub fn hamiltonian(y: &State, p: &Parameters) -> f64 {
    let (psi, psi_s, gamma, r) = (y[idx::PSI], y[idx::PSI_S], y[idx::GAMMA], y[idx::R]);
    let (sn, cs) = psi.sin_cos();
    0.5 * r * psi_s * psi_s - 0.5 * sn * sn / r - 0.5 * p.c0 * p.c0 * r + p.c0 * sn
        - p.sigma * r
        - 0.5 * p.pressure * r * r * sn
        + gamma * cs
        + p.eta * sn
}

/// The mirror map of the dynamic components, `(psi, psi_s, gamma, r) -> (pi - psi, psi_s,
/// -gamma, r)`: if `y(s)` solves the equations, so does `reflect(y(L - s))` in `s`. A
/// two-fold symmetric shape is a fixed point of it at the equator (`psi = pi/2`, `gamma = 0`).
pub fn reflect(y: &State) -> State {
    let mut out = *y;
    out[idx::PSI] = PI - y[idx::PSI];
    out[idx::GAMMA] = -y[idx::GAMMA];
    out
}

/// Principal curvatures `(c1, c2) = (-psi_s, -sin psi / r)` (paper sign; the unit sphere has -1).
pub fn principal_curvatures(y: &State) -> (f64, f64) {
    (-y[idx::PSI_S], -y[idx::PSI].sin() / y[idx::R])
}

/// Mean curvature `H = -(c1 + c2)/2` (the unit sphere has `H = 1`).
pub fn mean_curvature(y: &State) -> f64 {
    let (c1, c2) = principal_curvatures(y);
    -0.5 * (c1 + c2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The unit sphere at arclength `s` with tension `sigma` (pressure `-2 sigma`):
    /// `psi = s`, `r = sin s`, `gamma = (sigma/2) sin 2s` solves the equations exactly.
    pub(crate) fn unit_sphere_state(s: f64, sigma: f64) -> State {
        let mut y = State::zeros();
        y[idx::PSI] = s;
        y[idx::PSI_S] = 1.0;
        y[idx::GAMMA] = 0.5 * sigma * (2.0 * s).sin();
        y[idx::R] = s.sin();
        y
    }

    #[test]
    fn sphere_is_a_solution_for_any_tension() {
        for sigma in [-6.0, 0.0, 3.7] {
            let p = Parameters {
                eta: 0.0,
                sigma,
                pressure: -2.0 * sigma,
                c0: 0.0,
            };
            for s in [0.3, 1.0, 1.5, 2.4] {
                let y = unit_sphere_state(s, sigma);
                let dy = rhs(&y, &p);
                assert_relative_eq!(dy[idx::PSI_S], 0.0, epsilon = 1e-13);
                assert_relative_eq!(dy[idx::GAMMA], sigma * (2.0 * s).cos(), epsilon = 1e-13);
                assert_relative_eq!(dy[idx::R], s.cos(), epsilon = 1e-15);
                assert_relative_eq!(hamiltonian(&y, &p), 0.0, epsilon = 1e-13);
                assert_relative_eq!(mean_curvature(&y), 1.0, epsilon = 1e-14);
            }
        }
    }

    #[test]
    fn gamma_on_a_profile_makes_the_psi_equation_hold() {
        let p = Parameters {
            eta: 0.7,
            sigma: -2.0,
            pressure: 5.5,
            c0: 0.3,
        };
        let (psi, psi_s, psi_ss, r) = (1.1, 0.8, -0.35, 0.6);
        let mut y = State::zeros();
        y[idx::PSI] = psi;
        y[idx::PSI_S] = psi_s;
        y[idx::R] = r;
        y[idx::GAMMA] = gamma_on_profile(psi, psi_s, psi_ss, r, &p);
        assert_relative_eq!(rhs(&y, &p)[idx::PSI_S], psi_ss, epsilon = 1e-14);
        // On the unit sphere it is the exact gamma = (Sigma/2) sin 2s, for P = -2 Sigma.
        let sigma = 1.5;
        let sphere = Parameters {
            eta: 0.0,
            sigma,
            pressure: -2.0 * sigma,
            c0: 0.0,
        };
        let s = 0.9f64;
        assert_relative_eq!(
            gamma_on_profile(s, 1.0, 0.0, s.sin(), &sphere),
            0.5 * sigma * (2.0 * s).sin(),
            epsilon = 1e-14
        );
    }

    #[test]
    fn hamiltonian_is_conserved_by_the_flow() {
        // dHam/ds = grad Ham . rhs, by central differences, at generic states.
        let p = Parameters {
            eta: 1.3,
            sigma: -2.1,
            pressure: 4.5,
            c0: 0.7,
        };
        let mut y = State::zeros();
        y[idx::PSI] = 0.9;
        y[idx::PSI_S] = 1.4;
        y[idx::GAMMA] = -0.35;
        y[idx::R] = 0.6;
        let f = rhs(&y, &p);
        let h = 1e-6;
        let mut dham = 0.0;
        for i in 0..idx::DYNAMIC {
            let mut yp = y;
            let mut ym = y;
            yp[i] += h;
            ym[i] -= h;
            dham += (hamiltonian(&yp, &p) - hamiltonian(&ym, &p)) / (2.0 * h) * f[i];
        }
        assert_relative_eq!(dham, 0.0, epsilon = 1e-8);
    }

    #[test]
    fn reflection_maps_solutions_to_solutions() {
        // d/ds [reflect(y)(L - s)] = -J rhs(y) must equal rhs(reflect(y)) on the dynamic part.
        let p = Parameters {
            eta: -0.8,
            sigma: 1.2,
            pressure: -3.0,
            c0: 0.4,
        };
        let mut y = State::zeros();
        y[idx::PSI] = 0.7;
        y[idx::PSI_S] = 0.9;
        y[idx::GAMMA] = 0.25;
        y[idx::R] = 0.8;
        let f = rhs(&y, &p);
        let g = rhs(&reflect(&y), &p);
        assert_relative_eq!(g[idx::PSI], f[idx::PSI], epsilon = 1e-14);
        assert_relative_eq!(g[idx::PSI_S], -f[idx::PSI_S], epsilon = 1e-14);
        assert_relative_eq!(g[idx::GAMMA], f[idx::GAMMA], epsilon = 1e-14);
        assert_relative_eq!(g[idx::R], -f[idx::R], epsilon = 1e-14);
        // The quadrature integrands are mirror invariant.
        for i in [idx::AREA, idx::VOLUME, idx::ENERGY] {
            assert_relative_eq!(g[i], f[i], epsilon = 1e-14);
        }
        assert_relative_eq!(
            hamiltonian(&reflect(&y), &p),
            hamiltonian(&y, &p),
            epsilon = 1e-14
        );
    }
}
