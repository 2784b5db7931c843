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

/// Length of the extended state of a shot from the pole series
/// ([`pole_rhs`]): one column for the pole slope, then `eta`, `Sigma` and `P`, each seeded
/// with the series' derivative of the start state (see [`pack_seeds`]).
pub const EXT_LEN_POLE: usize = idx::LEN + SENS_ROWS * 4;
/// [`EXT_LEN_POLE`] without the `eta` column ([`pole_rhs_without_eta`]).
pub const EXT_LEN_POLE_WITHOUT_ETA: usize = idx::LEN + SENS_ROWS * 3;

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

/// The extended system of a shot from the pole series, in the directions the solve needs.
///
/// A segment from a node needs the end's derivative in each of the four dynamic start
/// components (each an unknown), but the first segment starts from the series, whose state
/// depends on four scalars alone, `(a, eta, Sigma, P)`: the end's derivative in them is
/// `S_dyn dy0/d(a, eta, Sigma, P)` plus the direct `Sigma`, `P` (and `eta`) columns, which by
/// linearity is the solution of `S' = (df/dy) S + [0 | df/dp]` for the four columns seeded
/// with `dy0/d(a, eta, Sigma, P)` (the first unforced, the others forced by their
/// multiplier). So this shot integrates `8 + 7 x 4` components instead of `8 + 7 x 7`
/// ([`EXT_LEN_POLE`]; `8 + 7 x 3` instead of `8 + 7 x 6` without `eta`,
/// [`pole_rhs_without_eta`]). On the same steps the two agree to rounding
/// (`the_pole_directions_are_the_start_columns_times_the_series_derivative`).
#[inline]
pub fn pole_rhs(ext: &SVector<f64, EXT_LEN_POLE>, p: &Parameters) -> SVector<f64, EXT_LEN_POLE> {
    extended_rhs_directions::<EXT_LEN_POLE, 1, 4>(ext, p)
}

/// [`pole_rhs`] without the `eta` column.
#[inline]
pub fn pole_rhs_without_eta(
    ext: &SVector<f64, EXT_LEN_POLE_WITHOUT_ETA>,
    p: &Parameters,
) -> SVector<f64, EXT_LEN_POLE_WITHOUT_ETA> {
    extended_rhs_directions::<EXT_LEN_POLE_WITHOUT_ETA, 1, 3>(ext, p)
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

/// Checks, at compile time, an extended state of `K` columns, the first `D` unforced
/// directions in the start state and the rest forced by `(eta, Sigma, P)` or `(Sigma, P)`.
const fn check_directions<const N: usize, const D: usize, const K: usize>() {
    assert!(
        D == 1 || D == idx::DYNAMIC,
        "the slope's direction or every start component"
    );
    assert!(K == D + 3 || K == D + 2, "all multipliers, or all but eta");
    assert!(
        N == idx::LEN + SENS_ROWS * K,
        "the extended length of K columns"
    );
}

/// The multiplier (`0, 1, 2` for `eta, Sigma, P`) that forces column `k` of an extended
/// state of `K` columns whose first `D` are unforced, if any.
const fn forcing<const D: usize, const K: usize>(k: usize) -> Option<usize> {
    if k < D {
        None
    } else {
        Some(k - D + (D + 3 - K))
    }
}

/// Packs a state and `K` seed columns (their first [`SENS_ROWS`] rows; weighted by
/// [`SENSITIVITY_WEIGHT`]) into an extended state, for [`pole_rhs`] and its variant.
pub fn pack_seeds<const N: usize, const K: usize>(
    y: &State,
    seeds: &SMatrix<f64, { idx::LEN }, K>,
) -> SVector<f64, N> {
    const {
        assert!(
            N == idx::LEN + SENS_ROWS * K,
            "the extended length of K columns"
        )
    };
    let mut ext = SVector::<f64, N>::zeros();
    ext.fixed_rows_mut::<{ idx::LEN }>(0).copy_from(y);
    for k in 0..K {
        ext.fixed_rows_mut::<SENS_ROWS>(column_base(k))
            .copy_from(&(seeds.fixed_view::<SENS_ROWS, 1>(0, k) * SENSITIVITY_WEIGHT));
    }
    ext
}

/// Splits an extended state of `K` columns into the state and the (unweighted) columns, in
/// their order (energy row zero).
pub fn unpack_seeds<const N: usize, const K: usize>(
    ext: &SVector<f64, N>,
) -> (State, SMatrix<f64, { idx::LEN }, K>) {
    const {
        assert!(
            N == idx::LEN + SENS_ROWS * K,
            "the extended length of K columns"
        )
    };
    let y = State::from(ext.fixed_rows::<{ idx::LEN }>(0));
    let mut columns = SMatrix::<f64, { idx::LEN }, K>::zeros();
    for k in 0..K {
        columns
            .fixed_view_mut::<SENS_ROWS, 1>(0, k)
            .copy_from(&(ext.fixed_rows::<SENS_ROWS>(column_base(k)) / SENSITIVITY_WEIGHT));
    }
    (y, columns)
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
    extended_rhs_directions::<N, { idx::DYNAMIC }, K>(ext, p)
}

/// The extended system for `K` columns, the first `D` unforced directions in the start state
/// and the others forced by a multiplier ([`forcing`]).
#[inline]
fn extended_rhs_directions<const N: usize, const D: usize, const K: usize>(
    ext: &SVector<f64, N>,
    p: &Parameters,
) -> SVector<f64, N> {
    const { check_directions::<N, D, K>() };
    let y = State::from(ext.fixed_rows::<{ idx::LEN }>(0));
    let trig = y[idx::PSI].sin_cos();
    let f = super::rhs_with(&y, p, trig);
    let jy = state_jacobian_with(&y, p, trig);
    let jp = parameter_jacobian_with(&y, trig);
    let mut out = SVector::<f64, N>::zeros();
    out.fixed_rows_mut::<{ idx::LEN }>(0).copy_from(&f);
    let jy = jy.fixed_rows::<SENS_ROWS>(0);
    for k in 0..K {
        let base = column_base(k);
        let dyn_part = ext.fixed_rows::<{ idx::DYNAMIC }>(base);
        let mut col = jy * dyn_part;
        if let Some(m) = forcing::<D, K>(k) {
            col += jp.fixed_view::<SENS_ROWS, 1>(0, m) * SENSITIVITY_WEIGHT;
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

    #[test]
    fn the_pole_directions_are_the_start_columns_times_the_series_derivative() {
        // By linearity, a column seeded with `S_dyn g` (plus a multiplier's forced column)
        // moves as the full system's columns combined alike; with and without eta.
        let (y, p) = generic();
        let mut sens = initial_sensitivity();
        for (k, v) in sens.iter_mut().enumerate() {
            *v += 0.013 * k as f64 - 0.3;
        }
        sens.row_mut(idx::ENERGY).fill(0.0);
        let g = SMatrix::<f64, { idx::DYNAMIC }, 4>::from_fn(|i, j| {
            0.7 - 0.2 * i as f64 + 0.31 * j as f64
        });
        let combine = |s: &Sensitivity, k: usize| {
            let mut c = s.fixed_columns::<{ idx::DYNAMIC }>(0) * g.column(k);
            if k > 0 {
                c += s.column(idx::DYNAMIC + k - 1);
            }
            c
        };
        let seeds = SMatrix::<f64, { idx::LEN }, 4>::from_fn(|i, k| combine(&sens, k)[i]);
        let (_, full) = unpack(&extended_rhs(&pack(&y, &sens), &p));
        let (f, pole) = unpack_seeds::<EXT_LEN_POLE, 4>(&pole_rhs(
            &pack_seeds::<EXT_LEN_POLE, 4>(&y, &seeds),
            &p,
        ));
        assert_eq!(f, rhs(&y, &p));
        for k in 0..4 {
            let expected = combine(&full, k);
            for i in 0..idx::LEN {
                assert_relative_eq!(
                    pole[(i, k)],
                    expected[i],
                    epsilon = 1e-13,
                    max_relative = 1e-12
                );
            }
        }
        // Without eta: the slope, Sigma and P columns alone, the same values.
        let three = SMatrix::<f64, { idx::LEN }, 3>::from_columns(&[
            seeds.column(0),
            seeds.column(2),
            seeds.column(3),
        ]);
        let (_, lean) = unpack_seeds::<EXT_LEN_POLE_WITHOUT_ETA, 3>(&pole_rhs_without_eta(
            &pack_seeds::<EXT_LEN_POLE_WITHOUT_ETA, 3>(&y, &three),
            &p,
        ));
        for (c, k) in [(0, 0), (1, 2), (2, 3)] {
            assert_eq!(lean.column(c), pole.column(k), "column {k}");
        }
    }
}
