//! Every convention spindle adopts, in one place. Nothing else in the crate re-derives them;
//! README.md ("Conventions") repeats this text for users.
//!
//! # Units and scale
//! The bending rigidity is `kappa = 1` and lengths are in units of `l_c = sqrt(A / 4 pi)`, so the
//! area is always `A = 4 pi` (it is the scale, never an unknown). Then
//! * reduced volume `nu = V / (4 pi / 3)` (`= 3V / (4 pi)`; `nu = 1` only for the sphere),
//! * pressure `P` in `kappa / l_c^3`, tension `Sigma` in `kappa / l_c^2`,
//! * `energy = E_b / (8 pi kappa)`: the unit sphere gives exactly 1 for `C0 = 0`,
//! * `force = F l_c / (2 pi kappa)`: the paper's `2 Fbar` column (its `Fbar = F l_c / (4 pi kappa)`),
//! * spontaneous curvature `C0` in `1 / l_c`.
//!
//! # Geometry
//! * Arclength `s` runs from the north pole (`s = 0`) to the south pole (`s = L`); `L` is the
//!   `length`. The tilt angle `psi` (paper Fig. 1b) obeys `r_s = cos psi`, `z_s = -sin psi`
//!   (paper Eq. `eq drds dzds tilt`), so `psi = 0` at the north pole and `psi = pi` at the south
//!   pole, and `z` decreases along `s`.
//! * Outputs put the south pole at `z = 0` and the north pole at `z = height` (the paper's `h0`,
//!   the pole-to-pole distance).
//! * Principal curvatures as in the paper (Eq. `eq principal curvatures tilt angle`):
//!   `c1 = -psi_s`, `c2 = -sin psi / r`, mean curvature `H = -(c1 + c2) / 2`. The unit sphere
//!   has `c1 = c2 = -1` and `H = 1`.
//! * Bending energy `E_b = (kappa/2) int (2H - C0)^2 dA` (paper Eq. `eq Bending Energy`): a sphere
//!   of radius `R` has `2H = 2/R`, so its energy vanishes when `C0 = 2/R`.
//!
//! # Pressure and tension
//! `P = p_ex - p_in` (exterior minus interior, paper Eq. `eq Bending Energy no force`) and `Sigma`
//! is the multiplier of the area. A sphere of radius `R` is stationary with `P = -2 Sigma / R`
//! for every `Sigma` (when `C0 = 0`): the unit sphere has `P = -2 Sigma`, and `nu = 1` with zero
//! force is degenerate (any `Sigma`).
//!
//! The free prolate branch leaves the sphere where the `l = 2` mode becomes neutral: the
//! linearised shape equation on the unit sphere gives `Sigma = -l(l+1)`, so as `nu -> 1` the
//! free prolate has `Sigma -> -6` and `P -> +12` (`P/2 = -Sigma = 6`). The paper's sentence
//! "`-P/2 = Sigma = 6` at `nu = 1`" has both signs flipped relative to its own Table 1 row (d)
//! (`P = 11.34`, `Sigma = -5.11` at `nu = 0.90`); the test `free_prolate_approaches_sphere_limit`
//! shows the approach.
//!
//! # The pole force and the sign of `eta`
//! `eta` is the multiplier of `z_s = -sin psi`; it is constant along the contour. spindle takes
//! the sign that makes the paper's force relation `F = 2 pi kappa eta` (Eq.
//! `eq relation eta and force`) true with `F > 0` tensile (pulling the poles apart):
//!
//! | quantity | relation to `eta` |
//! |---|---|
//! | `psi` equation | `psi_ss = ... + gamma sin psi / r - eta cos psi / r` |
//! | Hamiltonian | `Ham = ... + gamma cos psi + eta sin psi` (zero on every solution) |
//! | pole series | `psi = a s - (eta/2) s ln s + O(s^3 ln^2 s)` |
//! | mean curvature at the pole | `2H = 2a - eta ln s - eta/2 + ...`, so `H_s r -> -eta/2` |
//! | tensile force | `F = -4 pi kappa (H_s r)_pole = 2 pi kappa eta` |
//! | reported `force` | `F l_c / (2 pi kappa) = eta` |
//! | thermodynamics | `F = dE_b/dh` at fixed area and volume |
//!
//! With `eta > 0` the curvature at the pole grows like `-eta ln s`: a pointed, spindle-like tip.
//! With `eta < 0` it falls: a dimple. The paper's Appendix C (its `psi` equation and Hamiltonian,
//! Eqs. `eq JulicherSeifert 1`, `eq Hamiltonian`) carries `+eta cos psi / r` and `-eta sin psi`,
//! i.e. `eta_C = -eta`; its Appendix D (`eq ode for psi` onwards) and the force relation use this
//! crate's `eta`. A solver that copies Appendix C together with `F = 2 pi kappa eta` reports the
//! force with the wrong sign.
//!
//! The south pole carries the mirror image: in `sigma = L - s` the state
//! `(pi - psi, psi_s, -gamma, r)` obeys the same equations with the same `eta` (equal and
//! opposite forces), and its own pole slope; see [`crate::model::reflect`].

/// The pressure at which the unit sphere is stationary for tension `sigma` and spontaneous
/// curvature `c0`: `P = -2 Sigma + 2 C0 - C0^2`.
///
/// On the unit sphere (`psi = s`, `psi_s = 1`, `r = sin s`) the `psi` equation reduces to
/// `0 = (P/2) r cos psi + gamma sin psi / r`, so `gamma = -(P/2) sin s cos s`, and the `gamma`
/// equation `gamma_s = (1 - C0)^2 / 2 - 1/2 + Sigma + P sin^2 s` then holds for every `s`
/// exactly when `-P/2 = (1 - C0)^2 / 2 - 1/2 + Sigma`, i.e. the relation above (for `C0 = 0`,
/// `P = -2 Sigma`: the sphere is stationary for every tension).
pub fn sphere_pressure(sigma: f64, c0: f64) -> f64 {
    -2.0 * sigma + 2.0 * c0 - c0 * c0
}

/// The tension at which the unit sphere is stationary for pressure `pressure`: the inverse of
/// [`sphere_pressure`], `Sigma = (2 C0 - C0^2 - P) / 2`.
pub fn sphere_tension(pressure: f64, c0: f64) -> f64 {
    (2.0 * c0 - c0 * c0 - pressure) / 2.0
}

/// The shortest meridian a closed shape of area `4 pi` can have: `2 sqrt 2` (the flat double
/// disc). Along the meridian `r <= min(s, L - s)`, so the area is at most
/// `int 2 pi min(s, L - s) ds = pi L^2 / 2`, which reaches `4 pi` only for `L >= 2 sqrt 2`.
pub const MIN_LENGTH: f64 = 2.0 * std::f64::consts::SQRT_2;

/// Tensile pole force in units of `2 pi kappa / l_c`, from `eta`: the identity, stated once.
#[inline]
pub fn force_from_eta(eta: f64) -> f64 {
    eta
}

/// `eta` from a tensile pole force in units of `2 pi kappa / l_c`.
#[inline]
pub fn eta_from_force(force: f64) -> f64 {
    force
}

/// The coefficient of `s ln s` in the tilt angle at a pole: `-eta / 2`.
#[inline]
pub fn pole_log_coefficient<T>(eta: T) -> T
where
    T: std::ops::Mul<f64, Output = T>,
{
    eta * -0.5
}

/// The area in units of `l_c^2`: `4 pi`.
pub const AREA: f64 = 4.0 * std::f64::consts::PI;

/// The volume of the sphere of area [`AREA`]: `4 pi / 3`, so that `nu = V / SPHERE_VOLUME`.
pub const SPHERE_VOLUME: f64 = 4.0 * std::f64::consts::PI / 3.0;

/// Reduced volume of a shape with area `area` and volume `volume`: `nu = 6 sqrt(pi) V / A^(3/2)`.
pub fn reduced_volume(area: f64, volume: f64) -> f64 {
    volume / SPHERE_VOLUME / (area / AREA).powf(1.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{idx, mean_curvature};
    use crate::series::{Dual, expand};
    use std::f64::consts::PI;

    #[test]
    fn reported_force_is_eta_in_both_directions() {
        // `force = F l_c / (2 pi kappa) = eta`: the identity, with the sign kept (tensile
        // positive both ways) and exact round trips.
        for x in [-51.06, -1.0, -1e-300, 0.0, 1e-12, 0.5, 2.0, 1328.6387] {
            assert_eq!(force_from_eta(x), x);
            assert_eq!(eta_from_force(x), x);
            assert_eq!(eta_from_force(force_from_eta(x)), x);
            assert_eq!(force_from_eta(eta_from_force(x)), x);
            assert_eq!(force_from_eta(x).signum(), x.signum(), "the sign is kept");
        }
        // Not even the sign of zero is lost.
        assert!(force_from_eta(-0.0).is_sign_negative());
        assert!(eta_from_force(-0.0).is_sign_negative());
    }

    #[test]
    fn pole_log_coefficient_is_minus_half_eta_also_for_duals() {
        for eta in [-3.0, 0.0, 0.25, 5.2576] {
            assert_eq!(pole_log_coefficient(eta), -0.5 * eta);
        }
        // Generic in the scalar: a dual carries the derivative d/d eta = -1/2.
        let eta = Dual::<2>::variable(1.5, 1);
        let c = pole_log_coefficient(eta);
        assert_eq!(c.re, -0.75);
        assert_eq!(c.eps, [0.0, -0.5]);
    }

    #[test]
    fn the_pole_series_uses_the_documented_coefficients() {
        // psi = a s - (eta/2) s ln s + O(s^3 ln^2 s): the production expansion carries exactly
        // `a` at s^1 and `pole_log_coefficient(eta)` at s^1 ln s.
        let (a, eta) = (1.3, 0.8);
        let series = expand(a, eta, -5.1, 11.3, 0.0, 7);
        assert_eq!(series.psi.coeff(1, 0), a);
        assert_eq!(series.psi.coeff(1, 1), pole_log_coefficient(eta));
        assert_eq!(series.psi.coeff(1, 1), -0.4);
    }

    #[test]
    fn mean_curvature_at_the_pole_gives_the_tensile_force() {
        // 2H = 2a - eta ln s - eta/2 + O(s^2 ln^2 s), so H_s r -> -eta/2 and the tensile force
        // F / (2 pi kappa) = -2 (H_s r)_pole equals eta = force_from_eta(eta). Checked on the
        // pole series itself, for both signs of eta (spindle tip and dimple).
        let (a, sigma, pressure) = (1.2, -4.0, 9.0);
        for eta in [1.5, -0.7] {
            let series = expand(a, eta, sigma, pressure, 0.0, 7);
            let h = |s: f64| {
                let y = crate::model::State::from(series.state_at(s));
                mean_curvature(&y)
            };
            // The leading terms: the corrections are O(s^2 ln^2 s) ~ 1e-6 at s = 1e-4, so a
            // bound of 1e-4 is generous yet far below any sign or factor slip (O(1)).
            let s: f64 = 1e-4;
            let leading = 2.0 * a - eta * s.ln() - 0.5 * eta;
            assert!((2.0 * h(s) - leading).abs() < 1e-4, "eta = {eta}");
            // H_s by a central difference (step 1e-3 s, error ~ 1e-6 relative) times r.
            let d = 1e-3 * s;
            let h_s = (h(s + d) - h(s - d)) / (2.0 * d);
            let r = series.state_at(s)[idx::R];
            let force = -2.0 * h_s * r;
            assert!(
                (force - force_from_eta(eta)).abs() < 1e-3 * eta.abs(),
                "eta = {eta}: -2 H_s r = {force}"
            );
            // eta > 0: the curvature grows towards the pole (a pointed tip); eta < 0: it falls.
            assert_eq!((h(1e-6) > h(1e-3)), eta > 0.0, "eta = {eta}");
        }
    }

    #[test]
    fn the_sphere_relation_is_its_own_inverse_and_makes_the_sphere_stationary() {
        for (sigma, c0) in [(0.0, 0.0), (3.0, 0.0), (-6.0, 0.5), (2.0, -1.25)] {
            let p = sphere_pressure(sigma, c0);
            assert_eq!(sphere_tension(p, c0), sigma);
            // The unit sphere solves the shape equations for (Sigma, P, C0): psi = s,
            // psi_s = 1, r = sin s and gamma = -(P/2) sin s cos s, with zero Hamiltonian.
            let params = crate::model::Parameters {
                eta: 0.0,
                sigma,
                pressure: p,
                c0,
            };
            for s in [0.4f64, 1.2, 2.5] {
                let mut y = crate::model::State::zeros();
                y[idx::PSI] = s;
                y[idx::PSI_S] = 1.0;
                y[idx::GAMMA] = -0.5 * p * s.sin() * s.cos();
                y[idx::R] = s.sin();
                let dy = crate::model::rhs(&y, &params);
                assert!(dy[idx::PSI_S].abs() < 1e-13, "psi_ss at {s}");
                let gamma_s = -0.5 * p * (2.0 * s).cos();
                assert!((dy[idx::GAMMA] - gamma_s).abs() < 1e-13, "gamma_s at {s}");
                assert!(crate::model::hamiltonian(&y, &params).abs() < 1e-13);
            }
        }
        assert_eq!(sphere_pressure(3.0, 0.0), -6.0);
        assert_eq!(sphere_tension(1.0, 0.5), -0.125);
    }

    #[test]
    fn the_minimum_length_is_that_of_the_flat_double_disc() {
        // The double disc of radius R has area 2 pi R^2 = 4 pi, so R = sqrt 2, and its
        // meridian runs across one face and back: L = 2 R.
        assert_eq!(MIN_LENGTH, 2.0 * 2f64.sqrt());
        assert!((PI * MIN_LENGTH * MIN_LENGTH / 2.0 - AREA).abs() < 1e-14);
    }

    #[test]
    fn area_and_sphere_volume_are_those_of_the_unit_sphere() {
        assert_eq!(AREA, 4.0 * PI);
        assert_eq!(SPHERE_VOLUME, 4.0 * PI / 3.0);
        // The sphere of area AREA has radius 1, hence volume 4 pi / 3.
        let radius = (AREA / (4.0 * PI)).sqrt();
        assert_eq!(radius, 1.0);
        assert!((SPHERE_VOLUME - 4.0 / 3.0 * PI * radius.powi(3)).abs() < 1e-15);
    }

    #[test]
    fn reduced_volume_is_one_for_every_sphere_and_scale_free() {
        for radius in [0.1, 1.0, 2.5, 40.0] {
            let area = 4.0 * PI * radius * radius;
            let volume = 4.0 / 3.0 * PI * radius.powi(3);
            assert!(
                (reduced_volume(area, volume) - 1.0).abs() < 1e-14,
                "R = {radius}"
            );
        }
        // At the unit scale nu = 3 V / (4 pi); any shape keeps its nu under scaling.
        let (area, volume) = (AREA, 3.0);
        assert!((reduced_volume(area, volume) - 3.0 * volume / (4.0 * PI)).abs() < 1e-15);
        for scale in [0.3, 7.0] {
            let scaled = reduced_volume(scale * scale * area, scale.powi(3) * volume);
            assert!((scaled - reduced_volume(area, volume)).abs() < 1e-14);
        }
    }

    #[test]
    fn reduced_volume_of_a_prolate_spheroid() {
        // Semi-axes 1, 1, 2: V = 8 pi / 3, A = 2 pi (1 + (c / e) asin e), e = sqrt(3)/2.
        // nu = 6 sqrt(pi) V / A^(3/2), below 1 (isoperimetric inequality).
        let e = 3.0f64.sqrt() / 2.0;
        let area = 2.0 * PI * (1.0 + 2.0 / e * e.asin());
        let volume = 8.0 * PI / 3.0;
        let nu = reduced_volume(area, volume);
        let expected = 6.0 * PI.sqrt() * volume / area.powf(1.5);
        assert!((nu - expected).abs() < 1e-14, "{nu} vs {expected}");
        // The same as (R_V / R_A)^3, the radii of the spheres of equal volume and equal area.
        let r_v = 2.0f64.cbrt();
        let r_a = (area / (4.0 * PI)).sqrt();
        assert!((nu - (r_v / r_a).powi(3)).abs() < 1e-14);
        assert!(nu < 1.0, "{nu}");
    }

    /// Solves a mirror-symmetric scene at `nu = 0.9` fixed together with `extra`.
    fn prolate_with(extra: &str) -> crate::observables::Observables {
        let text = format!("[fixed]\nreduced_volume = 0.9\n{extra}\n");
        let run = crate::config::parse(&text, "test").expect("valid");
        let report = crate::solve::solve(&run);
        assert!(report.converged(), "{extra}: {:?}", report.hint);
        report.converged_shape().unwrap().observables.clone()
    }

    #[test]
    fn a_tensile_force_is_positive_and_pulls_the_poles_apart() {
        // The free prolate at nu = 0.9 is stable; holding it longer than its free height needs
        // a pull (positive force), and pulling with a positive force lengthens it.
        let free = prolate_with("force = 0.0");
        assert!(free.force.abs() < 1e-8, "{}", free.force);
        let held = prolate_with(&format!("height = {}", free.height + 0.3));
        assert!(held.force > 0.0, "stretched: force {}", held.force);
        assert_eq!(held.force, force_from_eta(held.eta));
        let pulled = prolate_with("force = 2.0");
        assert!(
            pulled.height > free.height,
            "{} vs {}",
            pulled.height,
            free.height
        );
        assert_eq!(pulled.eta, eta_from_force(2.0));
        // F = dE/dh > 0 beyond the free height: stretching costs energy.
        assert!(held.energy > free.energy);
    }
}
