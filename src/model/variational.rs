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
//! that column zero. Nor, finally, is the row of `z` when no residual row measures the height
//! and no branch watches it ([`crate::shooting::Layout::height_derivatives`]): `z` feeds back
//! into nothing, so its row is read only by a height row or a fold monitor's gradient, and a
//! free solve's columns carry six rows instead of seven ([`SENS_ROWS_WITHOUT_Z`], a tenth of
//! a linearised shot's components). The state's error alone sets the steps
//! ([`crate::integrate::shoot_variational`]), so the rows carried are bit for bit the same
//! either way.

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
/// Components with sensitivities when the height's are not needed: all but `z` and the energy.
pub const SENS_ROWS_WITHOUT_Z: usize = SENS_ROWS - 1;
const _: () = assert!(
    idx::Z == SENS_ROWS - 3 && idx::AREA == idx::Z + 1 && idx::VOLUME == idx::Z + 2,
    "z must come right before the quadratures"
);
/// Length of an extended state with `columns` sensitivity columns of `rows` rows each.
pub const fn extended_len(rows: usize, columns: usize) -> usize {
    idx::LEN + rows * columns
}
/// Length of the extended state `(y, vec S)`.
pub const EXT_LEN: usize = extended_len(SENS_ROWS, SENS_COLS);
/// Length of the extended state without the `eta` column, for shots whose `eta` is not an
/// unknown (a fixed force): [`pack_columns`] with `K = SENS_COLS - 1`.
pub const EXT_LEN_WITHOUT_ETA: usize = extended_len(SENS_ROWS, SENS_COLS - 1);

/// Length of the extended state of a shot from the pole series
/// ([`pole_rhs`]): one column for the pole slope, then `eta`, `Sigma` and `P`, each seeded
/// with the series' derivative of the start state (see [`pack_seeds`]).
pub const EXT_LEN_POLE: usize = extended_len(SENS_ROWS, 4);
/// [`EXT_LEN_POLE`] without the `eta` column ([`pole_rhs_without_eta`]).
pub const EXT_LEN_POLE_WITHOUT_ETA: usize = extended_len(SENS_ROWS, 3);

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
    pack_columns::<EXT_LEN, SENS_COLS, SENS_ROWS>(y, sens)
}

/// Splits an extended state into the state and its (unweighted) sensitivity.
pub fn unpack(ext: &Extended) -> (State, Sensitivity) {
    unpack_columns::<EXT_LEN, SENS_COLS, SENS_ROWS>(ext)
}

/// The right-hand side of the extended system (in the weighted sensitivities).
#[inline]
pub fn extended_rhs(ext: &Extended, p: &Parameters) -> Extended {
    extended_rhs_columns::<EXT_LEN, SENS_COLS, SENS_ROWS>(ext, p)
}

/// [`extended_rhs`] without the `eta` column.
#[inline]
pub fn extended_rhs_without_eta(ext: &ExtendedWithoutEta, p: &Parameters) -> ExtendedWithoutEta {
    extended_rhs_columns::<EXT_LEN_WITHOUT_ETA, { SENS_COLS - 1 }, SENS_ROWS>(ext, p)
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
    pole_rhs_columns::<EXT_LEN_POLE, 4, SENS_ROWS>(ext, p)
}

/// [`pole_rhs`] without the `eta` column.
#[inline]
pub fn pole_rhs_without_eta(
    ext: &SVector<f64, EXT_LEN_POLE_WITHOUT_ETA>,
    p: &Parameters,
) -> SVector<f64, EXT_LEN_POLE_WITHOUT_ETA> {
    pole_rhs_columns::<EXT_LEN_POLE_WITHOUT_ETA, 3, SENS_ROWS>(ext, p)
}

/// [`pole_rhs`] for `K` columns (4, or 3 without `eta`'s) of `R` rows (the first
/// [`SENS_ROWS`], or [`SENS_ROWS_WITHOUT_Z`] without `z`'s; [`carried_row`]).
#[inline]
pub fn pole_rhs_columns<const N: usize, const K: usize, const R: usize>(
    ext: &SVector<f64, N>,
    p: &Parameters,
) -> SVector<f64, N> {
    extended_rhs_directions::<N, 1, K, R>(ext, p)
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

/// The state component that row `i` of a sensitivity column of `R` rows carries: the first
/// [`SENS_ROWS`] components when `R = SENS_ROWS`; when `R = SENS_ROWS_WITHOUT_Z`, the same but
/// for `z`.
pub const fn carried_row<const R: usize>(i: usize) -> usize {
    if R == SENS_ROWS || i < idx::Z {
        i
    } else {
        i + 1
    }
}

/// Checks, at compile time, the rows carried and that `N` is the length of an extended state
/// of `K` columns of `R` rows.
const fn check_length<const N: usize, const K: usize, const R: usize>() {
    assert!(
        R == SENS_ROWS || R == SENS_ROWS_WITHOUT_Z,
        "all rows but the energy's, or all but z's too"
    );
    assert!(N == extended_len(R, K), "the extended length of K columns");
}

/// Checks, at compile time, that `N` is the length of an extended state with `K` columns of
/// `R` rows.
const fn check_extended<const N: usize, const K: usize, const R: usize>() {
    assert!(
        K == SENS_COLS || K == SENS_COLS - 1,
        "all columns, or all but eta's"
    );
    check_length::<N, K, R>();
}

/// Checks, at compile time, an extended state of `K` columns of `R` rows, the first `D`
/// unforced directions in the start state and the rest forced by `(eta, Sigma, P)` or
/// `(Sigma, P)`.
const fn check_directions<const N: usize, const D: usize, const K: usize, const R: usize>() {
    assert!(
        D == 1 || D == idx::DYNAMIC,
        "the slope's direction or every start component"
    );
    assert!(K == D + 3 || K == D + 2, "all multipliers, or all but eta");
    check_length::<N, K, R>();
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

/// Column `column` of `m` in the extended state `ext` (its carried rows, weighted by
/// [`SENSITIVITY_WEIGHT`]) as column `k` of `R` rows.
fn store<const N: usize, const C: usize, const R: usize>(
    ext: &mut SVector<f64, N>,
    k: usize,
    m: &SMatrix<f64, { idx::LEN }, C>,
    column: usize,
) {
    let base = column_base::<R>(k);
    for i in 0..R {
        ext[base + i] = m[(carried_row::<R>(i), column)] * SENSITIVITY_WEIGHT;
    }
}

/// Column `k` of `R` rows of the extended state `ext` (unweighted) into column `column` of
/// `m`, whose other rows it leaves as they are.
fn load<const N: usize, const C: usize, const R: usize>(
    ext: &SVector<f64, N>,
    k: usize,
    m: &mut SMatrix<f64, { idx::LEN }, C>,
    column: usize,
) {
    let base = column_base::<R>(k);
    for i in 0..R {
        m[(carried_row::<R>(i), column)] = ext[base + i] / SENSITIVITY_WEIGHT;
    }
}

/// Packs a state and `K` seed columns (their [`carried_row`]s of `R`; weighted by
/// [`SENSITIVITY_WEIGHT`]) into an extended state, for [`pole_rhs_columns`].
pub fn pack_seeds<const N: usize, const K: usize, const R: usize>(
    y: &State,
    seeds: &SMatrix<f64, { idx::LEN }, K>,
) -> SVector<f64, N> {
    const { check_length::<N, K, R>() };
    let mut ext = SVector::<f64, N>::zeros();
    ext.fixed_rows_mut::<{ idx::LEN }>(0).copy_from(y);
    for k in 0..K {
        store::<N, K, R>(&mut ext, k, seeds, k);
    }
    ext
}

/// Splits an extended state of `K` columns of `R` rows into the state and the (unweighted)
/// columns, in their order (the rows not carried, the energy's among them, zero).
pub fn unpack_seeds<const N: usize, const K: usize, const R: usize>(
    ext: &SVector<f64, N>,
) -> (State, SMatrix<f64, { idx::LEN }, K>) {
    const { check_length::<N, K, R>() };
    let y = State::from(ext.fixed_rows::<{ idx::LEN }>(0));
    let mut columns = SMatrix::<f64, { idx::LEN }, K>::zeros();
    for k in 0..K {
        load::<N, K, R>(ext, k, &mut columns, k);
    }
    (y, columns)
}

/// [`pack`] for an extended state of `K` columns (all, or all but `eta`'s) of `R` rows (all
/// but the energy's, or all but `z`'s too); the columns and rows it leaves out are not stored.
pub fn pack_columns<const N: usize, const K: usize, const R: usize>(
    y: &State,
    sens: &Sensitivity,
) -> SVector<f64, N> {
    const { check_extended::<N, K, R>() };
    let mut ext = SVector::<f64, N>::zeros();
    ext.fixed_rows_mut::<{ idx::LEN }>(0).copy_from(y);
    for k in 0..K {
        store::<N, SENS_COLS, R>(&mut ext, k, sens, carried::<K>(k));
    }
    ext
}

/// [`unpack`] for an extended state of `K` columns of `R` rows: the columns and rows it does
/// not carry are zero.
pub fn unpack_columns<const N: usize, const K: usize, const R: usize>(
    ext: &SVector<f64, N>,
) -> (State, Sensitivity) {
    const { check_extended::<N, K, R>() };
    let y = State::from(ext.fixed_rows::<{ idx::LEN }>(0));
    let mut sens = Sensitivity::zeros();
    for k in 0..K {
        load::<N, SENS_COLS, R>(ext, k, &mut sens, carried::<K>(k));
    }
    (y, sens)
}

/// Where column `k` of a sensitivity of `R` rows starts in the extended state.
#[inline]
const fn column_base<const R: usize>(k: usize) -> usize {
    idx::LEN + R * k
}

/// The sensitivity at the start of a segment: identity on the dynamic start components.
pub fn initial_sensitivity() -> Sensitivity {
    let mut sens = Sensitivity::zeros();
    for i in 0..idx::DYNAMIC {
        sens[(i, i)] = 1.0;
    }
    sens
}

/// [`extended_rhs`] for an extended state of `K` columns (all, or all but `eta`'s) of `R`
/// rows (all but the energy's, or all but `z`'s too).
#[inline]
pub fn extended_rhs_columns<const N: usize, const K: usize, const R: usize>(
    ext: &SVector<f64, N>,
    p: &Parameters,
) -> SVector<f64, N> {
    const { check_extended::<N, K, R>() };
    extended_rhs_directions::<N, { idx::DYNAMIC }, K, R>(ext, p)
}

/// The extended system for `K` columns of `R` rows, the first `D` unforced directions in the
/// start state and the others forced by a multiplier ([`forcing`]).
#[inline]
fn extended_rhs_directions<const N: usize, const D: usize, const K: usize, const R: usize>(
    ext: &SVector<f64, N>,
    p: &Parameters,
) -> SVector<f64, N> {
    const { check_directions::<N, D, K, R>() };
    let y = State::from(ext.fixed_rows::<{ idx::LEN }>(0));
    let trig = y[idx::PSI].sin_cos();
    let f = super::rhs_with(&y, p, trig);
    let jy = state_jacobian_with(&y, p, trig);
    let jp = parameter_jacobian_with(&y, trig);
    let mut out = SVector::<f64, N>::zeros();
    out.fixed_rows_mut::<{ idx::LEN }>(0).copy_from(&f);
    // The carried rows of `df/dy` and `df/dp` (a view of the first rows when all are).
    let jy = SMatrix::<f64, R, { idx::DYNAMIC }>::from_fn(|i, j| jy[(carried_row::<R>(i), j)]);
    let jp = SMatrix::<f64, R, 3>::from_fn(|i, j| jp[(carried_row::<R>(i), j)]);
    for k in 0..K {
        let base = column_base::<R>(k);
        let dyn_part = ext.fixed_rows::<{ idx::DYNAMIC }>(base);
        let mut col = jy * dyn_part;
        if let Some(m) = forcing::<D, K>(k) {
            col += jp.column(m) * SENSITIVITY_WEIGHT;
        }
        out.fixed_rows_mut::<R>(base).copy_from(&col);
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
            unpack_columns::<EXT_LEN_WITHOUT_ETA, { SENS_COLS - 1 }, SENS_ROWS>(&pack_columns::<
                EXT_LEN_WITHOUT_ETA,
                { SENS_COLS - 1 },
                SENS_ROWS,
            >(
                &y, &sens
            ));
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
        let without = unpack_columns::<EXT_LEN_WITHOUT_ETA, { SENS_COLS - 1 }, SENS_ROWS>(
            &extended_rhs_without_eta(
                &pack_columns::<EXT_LEN_WITHOUT_ETA, { SENS_COLS - 1 }, SENS_ROWS>(&y, &sens),
                &p,
            ),
        );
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
        let (f, pole) = unpack_seeds::<EXT_LEN_POLE, 4, SENS_ROWS>(&pole_rhs(
            &pack_seeds::<EXT_LEN_POLE, 4, SENS_ROWS>(&y, &seeds),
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
        let (_, lean) =
            unpack_seeds::<EXT_LEN_POLE_WITHOUT_ETA, 3, SENS_ROWS>(&pole_rhs_without_eta(
                &pack_seeds::<EXT_LEN_POLE_WITHOUT_ETA, 3, SENS_ROWS>(&y, &three),
                &p,
            ));
        for (c, k) in [(0, 0), (1, 2), (2, 3)] {
            assert_eq!(lean.column(c), pole.column(k), "column {k}");
        }
    }
    #[test]
    fn without_z_every_system_is_the_full_one_without_its_row() {
        // The rows carried are computed as with z's, bit for bit; z's comes back zero.
        const R: usize = SENS_ROWS_WITHOUT_Z;
        let (y, p) = generic();
        let mut sens = initial_sensitivity();
        for (k, v) in sens.iter_mut().enumerate() {
            *v += 0.011 * k as f64 - 0.25;
        }
        sens.row_mut(idx::ENERGY).fill(0.0);
        let without_z = |mut m: Sensitivity| {
            m.row_mut(idx::Z).fill(0.0);
            m
        };
        // Packing drops the row and nothing else.
        const N: usize = extended_len(R, SENS_COLS);
        let (y2, s2) =
            unpack_columns::<N, SENS_COLS, R>(&pack_columns::<N, SENS_COLS, R>(&y, &sens));
        assert_eq!(y, y2);
        assert_eq!(s2, without_z(sens));
        // Every column of every system: all of them, without eta's, and from the pole.
        let (f, full) = unpack(&extended_rhs(&pack(&y, &sens), &p));
        let (f2, lean) =
            unpack_columns::<N, SENS_COLS, R>(&extended_rhs_columns::<N, SENS_COLS, R>(
                &pack_columns::<N, SENS_COLS, R>(&y, &sens),
                &p,
            ));
        assert_eq!(f, f2);
        assert_eq!(lean, without_z(full));
        const M: usize = extended_len(R, SENS_COLS - 1);
        let (_, lean) = unpack_columns::<M, { SENS_COLS - 1 }, R>(&extended_rhs_columns::<
            M,
            { SENS_COLS - 1 },
            R,
        >(
            &pack_columns::<M, { SENS_COLS - 1 }, R>(&y, &sens),
            &p,
        ));
        let mut expected = without_z(full);
        expected.set_column(COL_ETA, &State::zeros());
        assert_eq!(lean, expected);
        let seeds = sens.fixed_columns::<4>(0).into_owned();
        let (_, pole) = unpack_seeds::<EXT_LEN_POLE, 4, SENS_ROWS>(&pole_rhs(
            &pack_seeds::<EXT_LEN_POLE, 4, SENS_ROWS>(&y, &seeds),
            &p,
        ));
        const P: usize = extended_len(R, 4);
        let (_, lean) = unpack_seeds::<P, 4, R>(&pole_rhs_columns::<P, 4, R>(
            &pack_seeds::<P, 4, R>(&y, &seeds),
            &p,
        ));
        let mut expected = pole;
        expected.row_mut(idx::Z).fill(0.0);
        assert_eq!(lean, expected);
    }
}
