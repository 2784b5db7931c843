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
