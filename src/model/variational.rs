//! Variational equations: the exact derivatives of a shot with respect to its start state and
//! the multipliers `(eta, Sigma, P)`, integrated alongside the state.
//!
//! For `y' = f(y; p)` the sensitivity `S = dy/d(y0_dyn, eta, Sigma, P)` (an 8 x 7 matrix) obeys
//! `S' = (df/dy) S + [0 | df/dp]`, with `S(s_start) = [I_4 0; 0 0]` on the dynamic rows. Only the
//! four dynamic components feed back, so `df/dy` is 8 x 4. The extended state packs `y` and the
//! columns of `S` into one vector of length [`EXT_LEN`] for the integrator. No residual row
//! contains the bending energy, so its row of `S` is not integrated (it is zero in
//! [`unpack`]): every column carries the first [`SENS_ROWS`] components only, which saves a
//! ninth of the work of a linearised shot. Nor is the `eta` column when `eta` is not an
//! unknown (a fixed force, the free vesicle's zero among them): [`extended_rhs_without_eta`]
//! integrates `8 + 7 x 6` components instead of `8 + 7 x 7`, and [`unpack_columns`] leaves
//! that column zero.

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
/// Length of the extended state without the `eta` column, for shots whose `eta` is not an
/// unknown (a fixed force): [`pack_columns`] with `K = SENS_COLS - 1`.
pub const EXT_LEN_WITHOUT_ETA: usize = idx::LEN + SENS_ROWS * (SENS_COLS - 1);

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
/// The extended state without the `eta` column.
pub type ExtendedWithoutEta = SVector<f64, EXT_LEN_WITHOUT_ETA>;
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
/// [`SENSITIVITY_WEIGHT`]), all [`SENS_COLS`] columns.
pub fn pack(y: &State, sens: &Sensitivity) -> Extended {
    pack_columns::<EXT_LEN, SENS_COLS>(y, sens)
}

/// Splits an extended state into the state and its (unweighted) sensitivity.
pub fn unpack(ext: &Extended) -> (State, Sensitivity) {
    unpack_columns::<EXT_LEN, SENS_COLS>(ext)
}

/// The right-hand side of the extended system (in the weighted sensitivities).
#[inline]
pub fn extended_rhs(ext: &Extended, p: &Parameters) -> Extended {
    extended_rhs_columns::<EXT_LEN, SENS_COLS>(ext, p)
}

/// [`extended_rhs`] without the `eta` column.
#[inline]
pub fn extended_rhs_without_eta(ext: &ExtendedWithoutEta, p: &Parameters) -> ExtendedWithoutEta {
    extended_rhs_columns::<EXT_LEN_WITHOUT_ETA, { SENS_COLS - 1 }>(ext, p)
}

/// The sensitivity column that column `k` of an extended state with `K` columns carries:
/// every column when `K = SENS_COLS`; when `K = SENS_COLS - 1`, every column but `eta`'s.
/// (A shot whose `eta` is fixed need not integrate it: a seventh of a linearised shot's
/// sensitivity work, 8 + 7 x 6 components instead of 8 + 7 x 7.)
const fn carried<const K: usize>(k: usize) -> usize {
    if K == SENS_COLS || k < COL_ETA {
        k
    } else {
        k + 1
    }
}

/// Checks, at compile time, that `N` is the length of an extended state with `K` columns.
const fn check_extended<const N: usize, const K: usize>() {
    assert!(
        K == SENS_COLS || K == SENS_COLS - 1,
        "all columns, or all but eta's"
    );
    assert!(
        N == idx::LEN + SENS_ROWS * K,
        "the extended length of K columns"
    );
}

/// [`pack`] for an extended state of `K` columns (all, or all but `eta`'s); the columns it leaves out are
/// not stored.
pub fn pack_columns<const N: usize, const K: usize>(
    y: &State,
    sens: &Sensitivity,
) -> SVector<f64, N> {
    const { check_extended::<N, K>() };
    let mut ext = SVector::<f64, N>::zeros();
    ext.fixed_rows_mut::<{ idx::LEN }>(0).copy_from(y);
    for k in 0..K {
        ext.fixed_rows_mut::<SENS_ROWS>(column_base(k))
            .copy_from(&(sens.fixed_view::<SENS_ROWS, 1>(0, carried::<K>(k)) * SENSITIVITY_WEIGHT));
    }
    ext
}

/// [`unpack`] for an extended state of `K` columns: the columns it does not carry are zero.
pub fn unpack_columns<const N: usize, const K: usize>(
    ext: &SVector<f64, N>,
) -> (State, Sensitivity) {
    const { check_extended::<N, K>() };
    let y = State::from(ext.fixed_rows::<{ idx::LEN }>(0));
    let mut sens = Sensitivity::zeros();
    for k in 0..K {
        sens.fixed_view_mut::<SENS_ROWS, 1>(0, carried::<K>(k))
            .copy_from(&(ext.fixed_rows::<SENS_ROWS>(column_base(k)) / SENSITIVITY_WEIGHT));
    }
    (y, sens)
}

/// Where column `k` of the sensitivity starts in the extended state.
#[inline]
fn column_base(k: usize) -> usize {
    idx::LEN + SENS_ROWS * k
}

/// The sensitivity at the start of a segment: identity on the dynamic start components.
pub fn initial_sensitivity() -> Sensitivity {
    let mut sens = Sensitivity::zeros();
    for i in 0..idx::DYNAMIC {
        sens[(i, i)] = 1.0;
    }
    sens
}

/// [`extended_rhs`] for an extended state of `K` columns (all, or all but `eta`'s).
#[inline]
pub fn extended_rhs_columns<const N: usize, const K: usize>(
    ext: &SVector<f64, N>,
    p: &Parameters,
) -> SVector<f64, N> {
    const { check_extended::<N, K>() };
    let y = State::from(ext.fixed_rows::<{ idx::LEN }>(0));
    let trig = y[idx::PSI].sin_cos();
    let f = super::rhs_with(&y, p, trig);
    let jy = state_jacobian_with(&y, p, trig);
    let jp = parameter_jacobian_with(&y, trig);
    let mut out = SVector::<f64, N>::zeros();
    out.fixed_rows_mut::<{ idx::LEN }>(0).copy_from(&f);
    let jy = jy.fixed_rows::<SENS_ROWS>(0);
    for k in 0..K {
        let c = carried::<K>(k);
        let base = column_base(k);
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
        // Without eta's column: the same but for that column, which comes back zero.
        sens[(2, COL_ETA)] = 1.5;
        let (y3, s3) =
            unpack_columns::<EXT_LEN_WITHOUT_ETA, { SENS_COLS - 1 }>(&pack_columns::<
                EXT_LEN_WITHOUT_ETA,
                { SENS_COLS - 1 },
            >(&y, &sens));
        assert_eq!(y, y3);
        sens.set_column(COL_ETA, &State::zeros());
        assert_eq!(sens, s3);
    }

    #[test]
    fn the_system_without_eta_is_the_full_one_without_its_column() {
        let (y, p) = generic();
        let mut sens = initial_sensitivity();
        for (k, v) in sens.iter_mut().enumerate() {
            *v += 0.01 * k as f64 - 0.2;
        }
        let full = unpack(&extended_rhs(&pack(&y, &sens), &p));
        let without =
            unpack_columns::<EXT_LEN_WITHOUT_ETA, { SENS_COLS - 1 }>(&extended_rhs_without_eta(
                &pack_columns::<EXT_LEN_WITHOUT_ETA, { SENS_COLS - 1 }>(&y, &sens),
                &p,
            ));
        assert_eq!(full.0, without.0);
        for c in 0..SENS_COLS {
            let expected = if c == COL_ETA {
                State::zeros()
            } else {
                full.1.column(c).into_owned()
            };
            assert_eq!(without.1.column(c).into_owned(), expected, "column {c}");
        }
    }
}
