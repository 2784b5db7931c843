//! Variational equations: the exact derivatives of a shot with respect to its start state and
//! the multipliers `(eta, Sigma, P)`, integrated alongside the state.
//!
//! For `y' = f(y; p)` the sensitivity `S = dy/d(y0_dyn, eta, Sigma, P)` (an 8 x 7 matrix) obeys
//! `S' = (df/dy) S + [0 | df/dp]`, with `S(s_start) = [I_4 0; 0 0]` on the dynamic rows. Only the
//! four dynamic components feed back, so `df/dy` is 8 x 4. The extended state packs `y` and the
//! columns of `S` into one vector of length [`EXT_LEN`] for the integrator. No residual row
//! contains the bending energy, so its row of `S` is not integrated (it is zero in
//! [`unpack`]): every column carries the first [`SENS_ROWS`] components only, which saves a
//! ninth of the work of a linearised shot.

use super::{Parameters, State, idx};
use nalgebra::{SMatrix, SVector};
use std::f64::consts::PI;

/// Number of sensitivity columns: four start components, then `eta`, `Sigma`, `P`.
pub const SENS_COLS: usize = idx::DYNAMIC + 3;
/// Components with sensitivities: all but the energy (the last component).
pub const SENS_ROWS: usize = idx::ENERGY;
const _: () = assert!(
    idx::ENERGY == idx::LEN - 1,
    "the energy must be the last component"
);
/// Length of the extended state `(y, vec S)`.
pub const EXT_LEN: usize = idx::LEN + SENS_ROWS * SENS_COLS;

/// Column of `eta` in the sensitivity matrix.
pub const COL_ETA: usize = idx::DYNAMIC;
/// Column of `Sigma` in the sensitivity matrix.
pub const COL_SIGMA: usize = idx::DYNAMIC + 1;
/// Column of `P` in the sensitivity matrix.
pub const COL_PRESSURE: usize = idx::DYNAMIC + 2;

/// Weight of the sensitivities in the extended state. Dop853 controls one mixed error
/// `atol + rtol |y_i|` over every component; carrying `w S` instead of `S` holds the
/// sensitivities to an absolute `atol / w` (about `1e3 atol`) instead of `atol`, so the steps
/// are set by the shape, not by its derivatives. A Jacobian a few digits less accurate than the
/// residual leaves Newton's convergence quadratic down to the tolerance
/// (`newton_converges_quadratically` in `tests/prolate.rs` checks the residual sequence).
pub const SENSITIVITY_WEIGHT: f64 = 1e-3;

/// The extended state.
pub type Extended = SVector<f64, EXT_LEN>;
/// The sensitivity matrix `dy / d(y0_dyn, eta, Sigma, P)` (its energy row is zero).
pub type Sensitivity = SMatrix<f64, { idx::LEN }, SENS_COLS>;

/// `df/dy` restricted to the dynamic columns `(psi, psi_s, gamma, r)`.
pub fn state_jacobian(y: &State, p: &Parameters) -> SMatrix<f64, { idx::LEN }, { idx::DYNAMIC }> {
    state_jacobian_with(y, p, y[idx::PSI].sin_cos())
}

fn state_jacobian_with(
    y: &State,
    p: &Parameters,
    (sn, cs): (f64, f64),
) -> SMatrix<f64, { idx::LEN }, { idx::DYNAMIC }> {
    let (psi_s, gamma, r) = (y[idx::PSI_S], y[idx::GAMMA], y[idx::R]);
    let inv_r = 1.0 / r;
    let sin_over_r = sn * inv_r;
    let w = psi_s + sin_over_r - p.c0;
    let mut j = SMatrix::<f64, { idx::LEN }, { idx::DYNAMIC }>::zeros();
    // psi' = psi_s
    j[(idx::PSI, idx::PSI_S)] = 1.0;
    // psi_s' = sin cos / r^2 - psi_s cos / r + (P/2) r cos + gamma sin / r - eta cos / r
    j[(idx::PSI_S, idx::PSI)] = (cs * cs - sn * sn) * inv_r * inv_r + (psi_s + p.eta) * sin_over_r
        - 0.5 * p.pressure * r * sn
        + gamma * cs * inv_r;
    j[(idx::PSI_S, idx::PSI_S)] = -cs * inv_r;
    j[(idx::PSI_S, idx::GAMMA)] = sin_over_r;
    j[(idx::PSI_S, idx::R)] =
        (-2.0 * sn * cs * inv_r + (psi_s + p.eta) * cs - gamma * sn) * inv_r * inv_r
            + 0.5 * p.pressure * cs;
    // gamma' = (psi_s - C0)^2/2 - sin^2/(2 r^2) + Sigma + P r sin
    j[(idx::GAMMA, idx::PSI)] = -sn * cs * inv_r * inv_r + p.pressure * r * cs;
    j[(idx::GAMMA, idx::PSI_S)] = psi_s - p.c0;
    j[(idx::GAMMA, idx::R)] = sin_over_r * sin_over_r * inv_r + p.pressure * sn;
    // r' = cos, z' = -sin
    j[(idx::R, idx::PSI)] = -sn;
    j[(idx::Z, idx::PSI)] = -cs;
    // area' = 2 pi r, volume' = pi r^2 sin, energy' = r w^2 / 8
    j[(idx::AREA, idx::R)] = 2.0 * PI;
    j[(idx::VOLUME, idx::PSI)] = PI * r * r * cs;
    j[(idx::VOLUME, idx::R)] = 2.0 * PI * r * sn;
    j[(idx::ENERGY, idx::PSI)] = 0.25 * w * cs;
    j[(idx::ENERGY, idx::PSI_S)] = 0.25 * r * w;
    j[(idx::ENERGY, idx::R)] = 0.125 * w * w - 0.25 * w * sin_over_r;
    j
}

/// `df/d(eta, Sigma, P)`.
pub fn parameter_jacobian(y: &State, _p: &Parameters) -> SMatrix<f64, { idx::LEN }, 3> {
    parameter_jacobian_with(y, y[idx::PSI].sin_cos())
}

fn parameter_jacobian_with(y: &State, (sn, cs): (f64, f64)) -> SMatrix<f64, { idx::LEN }, 3> {
    let r = y[idx::R];
    let mut j = SMatrix::<f64, { idx::LEN }, 3>::zeros();
    j[(idx::PSI_S, 0)] = -cs / r;
    j[(idx::PSI_S, 2)] = 0.5 * r * cs;
    j[(idx::GAMMA, 1)] = 1.0;
    j[(idx::GAMMA, 2)] = r * sn;
    j
}

/// Packs a state and its sensitivity into an extended state (sensitivities weighted by
/// [`SENSITIVITY_WEIGHT`]).
pub fn pack(y: &State, sens: &Sensitivity) -> Extended {
    let mut ext = Extended::zeros();
    ext.fixed_rows_mut::<{ idx::LEN }>(0).copy_from(y);
    for c in 0..SENS_COLS {
        ext.fixed_rows_mut::<SENS_ROWS>(column_base(c))
            .copy_from(&(sens.fixed_view::<SENS_ROWS, 1>(0, c) * SENSITIVITY_WEIGHT));
    }
    ext
}

/// Splits an extended state into the state and its (unweighted) sensitivity.
pub fn unpack(ext: &Extended) -> (State, Sensitivity) {
    let y = State::from(ext.fixed_rows::<{ idx::LEN }>(0));
    let mut sens = Sensitivity::zeros();
    for c in 0..SENS_COLS {
        sens.fixed_view_mut::<SENS_ROWS, 1>(0, c)
            .copy_from(&(ext.fixed_rows::<SENS_ROWS>(column_base(c)) / SENSITIVITY_WEIGHT));
    }
    (y, sens)
}

/// Where column `c` of the sensitivity starts in the extended state.
#[inline]
fn column_base(c: usize) -> usize {
    idx::LEN + SENS_ROWS * c
}

/// The sensitivity at the start of a segment: identity on the dynamic start components.
pub fn initial_sensitivity() -> Sensitivity {
    let mut sens = Sensitivity::zeros();
    for i in 0..idx::DYNAMIC {
        sens[(i, i)] = 1.0;
    }
    sens
}

/// The right-hand side of the extended system (in the weighted sensitivities).
#[inline]
pub fn extended_rhs(ext: &Extended, p: &Parameters) -> Extended {
    let y = State::from(ext.fixed_rows::<{ idx::LEN }>(0));
    let trig = y[idx::PSI].sin_cos();
    let f = super::rhs_with(&y, p, trig);
    let jy = state_jacobian_with(&y, p, trig);
    let jp = parameter_jacobian_with(&y, trig);
    let mut out = Extended::zeros();
    out.fixed_rows_mut::<{ idx::LEN }>(0).copy_from(&f);
    let jy = jy.fixed_rows::<SENS_ROWS>(0);
    for c in 0..SENS_COLS {
        let base = column_base(c);
        let dyn_part = ext.fixed_rows::<{ idx::DYNAMIC }>(base);
        let mut col = jy * dyn_part;
        if c >= idx::DYNAMIC {
            col += jp.fixed_view::<SENS_ROWS, 1>(0, c - idx::DYNAMIC) * SENSITIVITY_WEIGHT;
        }
        out.fixed_rows_mut::<SENS_ROWS>(base).copy_from(&col);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::rhs;
    use approx::assert_relative_eq;

    fn generic() -> (State, Parameters) {
        let mut y = State::zeros();
        y[idx::PSI] = 1.1;
        y[idx::PSI_S] = 0.8;
        y[idx::GAMMA] = -0.4;
        y[idx::R] = 0.55;
        y[idx::Z] = 0.3;
        let p = Parameters {
            eta: 0.9,
            sigma: -1.7,
            pressure: 3.3,
            c0: -0.6,
        };
        (y, p)
    }

    #[test]
    fn state_jacobian_matches_central_differences() {
        let (y, p) = generic();
        let j = state_jacobian(&y, &p);
        let h = 1e-6;
        for c in 0..idx::DYNAMIC {
            let mut yp = y;
            let mut ym = y;
            yp[c] += h;
            ym[c] -= h;
            let fd = (rhs(&yp, &p) - rhs(&ym, &p)) / (2.0 * h);
            for r in 0..idx::LEN {
                assert_relative_eq!(j[(r, c)], fd[r], epsilon = 1e-7, max_relative = 1e-7);
            }
        }
    }

    #[test]
    fn parameter_jacobian_matches_central_differences() {
        let (y, p) = generic();
        let j = parameter_jacobian(&y, &p);
        let h = 1e-6;
        let bump = |i: usize, d: f64| {
            let mut q = p;
            match i {
                0 => q.eta += d,
                1 => q.sigma += d,
                _ => q.pressure += d,
            }
            q
        };
        for c in 0..3 {
            let fd = (rhs(&y, &bump(c, h)) - rhs(&y, &bump(c, -h))) / (2.0 * h);
            for r in 0..idx::LEN {
                assert_relative_eq!(j[(r, c)], fd[r], epsilon = 1e-7, max_relative = 1e-7);
            }
        }
    }

    #[test]
    fn pack_unpack_round_trip() {
        let (y, _) = generic();
        let mut sens = initial_sensitivity();
        sens[(5, 6)] = 2.5;
        let (y2, s2) = unpack(&pack(&y, &sens));
        assert_eq!(y, y2);
        assert_eq!(sens, s2);
    }
}
