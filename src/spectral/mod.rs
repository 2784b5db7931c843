//! An independent spectral solver: Chebyshev collocation of the general shape equation in
//! `(r, z)` on the whole contour, pole to pole (paper Section II and Appendix
//! `Appendix pseudospectral`). It shares only the model's conventions
//! ([`crate::conventions`]), the scene ([`crate::scene`]) and the observables' names with
//! the shooting solver: no residual, pole series or Newton of it.
//!
//! # The equation
//! With arclength `s` from the north pole (`s = 0`) to the south pole (`s = L`) and `z`
//! decreasing along `s` ([`crate::conventions`]), the principal curvatures in `(r, z)` are
//! (paper Eqs. `eq meridional curvature`, `eq azimuthal curvature`)
//!
//! ```text
//!   c1 = r_s z_ss - z_s r_ss,   c2 = z_s / r,   H = -(c1 + c2) / 2,   K = c1 c2,
//! ```
//!
//! which on the unit sphere (`r = sin s`, `z = cos s`) give `c1 = c2 = -1`, `H = 1`, as
//! spindle's `c1 = -psi_s`, `c2 = -sin psi / r` (`r_s = cos psi`, `z_s = -sin psi`). The
//! general shape equation (paper Eq. `Shape Eq normal`, `kappa = 1`, with the spontaneous
//! curvature of spindle's energy `(1/2) int (2H - C0)^2 dA`) is
//!
//! ```text
//!   S = 2 Delta H + (2H - C0)(2H^2 + C0 H - 2K) - 2 Sigma H - P = 0,
//!   Delta H = (r H_s)_s / r,
//! ```
//!
//! with the arclength constraint `r_s^2 + z_s^2 = 1` (paper Eq. `eq arclength`).
//!
//! ## The pressure sign, verified
//! `P = p_ex - p_in`. On the unit sphere `Delta H = 0`, `H = K = 1`, and `S = 0` reads
//! `(2 - C0) C0 - 2 Sigma - P = 0`, i.e. `P = -2 Sigma + 2 C0 - C0^2`: exactly
//! [`crate::conventions::sphere_pressure`]. So with spindle's orientation the printed `-P`
//! of Eq. `Shape Eq normal` is right. The slip is in the orientation: a contour run the other
//! way (`s` from the south pole, or `z` increasing along `s`, as the Appendix's
//! `x = 1 - 2 s` with `z` measured downward would give) flips `c1`, `c2` and `H`, and the same
//! printed equation then makes the sphere stationary at `P = +2 Sigma`; the Appendix's own
//! variation (Eq. `Shape Eq normal tilde`, `+P` with `H -> -H`) is that form. The test
//! `the_unit_sphere_is_an_exact_solution` checks the residual on the exact unit sphere for
//! several `(Sigma, C0)` with `P` from `sphere_pressure`, and that the opposite sign leaves a
//! residual `2 |P|`; the free prolate agreeing with the shooting solver to `1e-10` checks the
//! sign of the bending terms against the tension (a wrong one converges to another shape).
//!
//! ## What is collocated, and where the pole force enters
//! `r S` (`S` times `r`, regular at the poles) is collocated at the interior nodes, with
//! `H_s`, `H_ss` from the third and fourth derivatives of the polynomials `r`, `z` (not from
//! differentiating nodal `H`, whose top mode `T_N` has a derivative vanishing at every
//! interior node). `S` is fourth order; its solutions near a pole are `1, s^2` (regular) and
//! `s^2 ln s`, `ln s` in the normal displacement, and the `s^2 ln s` mode is the pole force:
//! an integration constant a polynomial cannot carry. Eliminating `gamma` between the
//! tilt-angle `psi` equation and the Hamiltonian of [`crate::model`] gives the first
//! integral of `S` (the axial force balance on every circle of latitude; paper Eq.
//! `eq axial force H` at the pole):
//!
//! ```text
//!   eta = -2 r r_s H_s + r z_s (c2 - c1) H + (P/2) r^2 - (Sigma + C0^2/2) r z_s - C0 z_s^2.
//! ```
//!
//! At the pole (`r = 0`, `r_s = 1`) it is `-2 (r H_s)`, so `F = 2 pi kappa eta =
//! -4 pi kappa (H_s r)` as in Eq. `eq axial force H`; on the unit sphere it is
//! `(P/2 + Sigma + C0^2/2 - C0) sin^2 s`, zero exactly at `sphere_pressure`; the unit test
//! `the_first_integral_is_eta_on_every_state_of_a_solution` checks it against the model's
//! `eta`. As the paper does, `eta` is recovered from this Hamiltonian at the equator: one row
//! sets the first integral at mid-arclength (from the interpolants) equal to `eta`, which is
//! an unknown or fixed by a `force` scene (`force = 0` for a free vesicle, the role of the
//! paper's `H_s = 0`). That row replaces `z_s = 0` at the south pole, which the others
//! nearly imply ([`system`] says how this was found). Collocating the first integral itself
//! instead of `S` fails: its highest derivative carries the factor `r_s`, which vanishes at
//! the equator, and the collocation has a spurious odd-even mode there (tried and measured:
//! the free prolate converged to a wrong `P`, 27% off, at `N = 25`).
//!
//! # Discretisation
//! `s = L (1 - x) / 2` maps the Chebyshev–Gauss–Lobatto nodes `x_j = cos(j pi / N)` onto
//! the meridian (paper Eq. `eq collocation change of variables`), `d/ds = -(2/L) d/dx`; `H`
//! is formed at the nodes (`c2 = z_ss / r_s` at the poles) and differentiated as a
//! polynomial. Unknowns: `r_j`, `z_j`, and those of `L`, `P`, `Sigma`, `eta` the scene leaves
//! free. Rows: [`system::residual`]. Newton: [`newton`], dense LU, the exact Jacobian.
//!
//! # Convergence
//! A smooth shape (`eta = 0`) converges spectrally in `N` (free prolate: `6e-5` at `N = 15`,
//! `1e-7` at 25, `4e-11` at 35 in the tension). With `eta != 0` the shape has
//! `z = ... + (eta/4) s^2 ln s + ...` at each pole, which a polynomial on Chebyshev nodes
//! approximates only algebraically: Table 1 row c (`eta = 5.26`) has tension errors
//! `4.8e-4` at `N = 65` and `8.0e-5` at 125 (order 2.7) and `eta` errors `9.5e-2`, `3.0e-2`
//! (order 1.8); the nodal first integral oscillates about `eta` from node to node (by `O(1)`
//! there: the third derivatives of the interpolated `s^2 ln s`), while `S` vanishes at the
//! nodes. `cargo run --release --example spectral_convergence -- CONFIG.toml` prints the
//! table.

pub mod cheb;
pub mod newton;
pub mod observe;
pub mod shape;
pub mod start;
pub mod system;

pub use cheb::NodeMap;
pub use newton::Status;
pub use observe::{NodePoint, SpectralObservables, SpectralShape};
pub use start::{Contour, StartError};

use crate::scene::{Quantity, Scene};
use serde::Serialize;
use system::{Grid, Layout, Scalar};

/// Numerical settings of a spectral solve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SpectralSettings {
    /// Chebyshev degree `N`: `N + 1` nodes from pole to pole. At least 8, at most 400
    /// (the dense Jacobian has `(2N + 6)^2` entries). Default 75, the paper's.
    pub nodes: usize,
    /// Newton stops when `max |F| <= tolerance`. Positive. Default `1e-11`.
    pub tolerance: f64,
    /// Or when no damped step reduces `max |F|` while it is at most this: the round-off
    /// floor of the collocated fourth derivatives, which grows like `N^4` (measured on the
    /// free prolate: `1e-9` at `N = 45`, `1e-8` at 75, `1e-6` at 125). `None`: `1e-14 N^4`.
    pub floor_tolerance: Option<f64>,
    /// Newton iteration limit, at least 1. Default 60.
    pub max_iterations: usize,
    /// Where the collocation points lie: the plain Chebyshev nodes (default) or a map
    /// clustering them at the poles ([`NodeMap::Tanh`]; README "Accuracy at the poles").
    pub map: NodeMap,
}

impl Default for SpectralSettings {
    fn default() -> Self {
        Self {
            nodes: 75,
            tolerance: 1e-11,
            floor_tolerance: None,
            max_iterations: 60,
            map: NodeMap::Chebyshev,
        }
    }
}

impl SpectralSettings {
    /// The default settings at degree `nodes`.
    pub fn with_nodes(nodes: usize) -> Self {
        Self {
            nodes,
            ..Self::default()
        }
    }

    /// The round-off floor in use: `floor_tolerance`, or `1e-14 N^4`, never below
    /// `tolerance`.
    pub fn floor(&self) -> f64 {
        self.floor_tolerance
            .unwrap_or(1e-14 * (self.nodes as f64).powi(4))
            .max(self.tolerance)
    }

    /// Checks the ranges stated on each field.
    pub fn validate(&self) -> Result<(), SpectralError> {
        if !(8..=400).contains(&self.nodes) {
            return Err(SpectralError::Settings(format!(
                "nodes = {} is out of range: the degree N must lie in 8..=400",
                self.nodes
            )));
        }
        for (name, v) in [
            ("tolerance", self.tolerance),
            ("floor_tolerance", self.floor()),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SpectralError::Settings(format!(
                    "{name} = {v} must be a positive number"
                )));
            }
        }
        if !self.map.is_valid() {
            return Err(SpectralError::Settings(format!(
                "map = {:?}: beta must lie in (0, 10]",
                self.map
            )));
        }
        if self.max_iterations == 0 {
            return Err(SpectralError::Settings(
                "max_iterations = 0: at least one Newton step is needed".into(),
            ));
        }
        Ok(())
    }
}

/// A spectral solve that cannot start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpectralError {
    /// Settings out of range.
    #[error("spectral settings: {0}")]
    Settings(String),
    /// A starting contour that cannot be resampled.
    #[error(transparent)]
    Start(#[from] StartError),
    /// A scene the (r, z) collocation does not solve.
    #[error("the spectral solver does not support this scene: {0}")]
    Unsupported(String),
}

/// The shape Newton starts from.
#[derive(Clone, Debug, PartialEq)]
pub enum StartShape {
    /// A spheroid of area `4 pi` matching the scene's reduced volume (or length), prolate or
    /// oblate.
    Spheroid {
        /// Elongated along the axis (`true`) or flattened.
        prolate: bool,
    },
    /// Any contour, resampled to the nodes (e.g. [`Contour::from_shape`] of a shooting
    /// shape).
    Contour(Contour),
}

/// Where Newton starts: a shape and the scalars that are not fixed.
#[derive(Clone, Debug, PartialEq)]
pub struct Start {
    /// The shape.
    pub shape: StartShape,
    /// Starting pressure (default: the sphere's for the starting tension).
    pub pressure: Option<f64>,
    /// Starting tension (default `-5`, near the free prolate's).
    pub tension: Option<f64>,
    /// Starting `eta` (default 0).
    pub eta: Option<f64>,
}

impl Start {
    /// A prolate spheroid with default scalars.
    pub fn prolate() -> Self {
        Start {
            shape: StartShape::Spheroid { prolate: true },
            pressure: None,
            tension: None,
            eta: None,
        }
    }

    /// A shooting solver's shape with its scalars: the cross-validation start.
    pub fn from_shape(shape: &crate::observables::Shape) -> Result<Self, SpectralError> {
        let o = &shape.observables;
        Ok(Start {
            shape: StartShape::Contour(Contour::from_shape(shape)?),
            pressure: Some(o.pressure),
            tension: Some(o.tension),
            eta: Some(o.eta),
        })
    }
}

/// The outcome of a spectral solve: converged or not, always with the last iterate's shape.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpectralReport {
    /// How Newton ended.
    pub status: Status,
    /// The degree `N`.
    pub nodes: usize,
    /// The node map the solve used.
    pub map: NodeMap,
    /// Newton steps.
    pub iterations: usize,
    /// `max |F|` of the collocation system at the last iterate.
    pub residual: f64,
    /// `max |dx|` of the last step.
    pub last_step: f64,
    /// `max |F|` at the start and after each step.
    pub residual_history: Vec<f64>,
    /// The shape at the last iterate.
    pub shape: SpectralShape,
}

impl SpectralReport {
    /// Whether Newton converged.
    pub fn converged(&self) -> bool {
        self.status == Status::Converged
    }
}

/// Solves `scene` by Chebyshev collocation from `start`.
///
/// Every scene [`Scene::new`] accepts is supported: `length`, `pressure`, `tension` and
/// `force` remove an unknown, `reduced_volume` and `height` add a row. (`symmetry` is not
/// imposed: the whole contour is solved.) Non-convergence is a report, not an error.
pub fn solve(
    scene: &Scene,
    settings: &SpectralSettings,
    start: &Start,
) -> Result<SpectralReport, SpectralError> {
    settings.validate()?;
    let n = settings.nodes;
    let layout = Layout::new(scene, n);
    let grid = Grid::mapped(n, settings.map);
    let x0 = starting_point(scene, &layout, &grid, start)?;
    let newton_settings = newton::NewtonSettings {
        tolerance: settings.tolerance,
        floor_tolerance: settings.floor(),
        max_iterations: settings.max_iterations,
    };
    let outcome = newton::solve(x0, &newton_settings, |x| {
        system::residual(&grid, &layout, x)
    });
    let shape = observe::shape(&grid, &layout, &outcome.x);
    Ok(SpectralReport {
        status: outcome.status,
        nodes: n,
        map: settings.map,
        iterations: outcome.iterations,
        residual: outcome.residual,
        last_step: outcome.last_step,
        residual_history: outcome.residual_history,
        shape,
    })
}

/// The unknown vector Newton starts from.
fn starting_point(
    scene: &Scene,
    layout: &Layout,
    grid: &Grid,
    start: &Start,
) -> Result<nalgebra::DVector<f64>, SpectralError> {
    let contour = match &start.shape {
        StartShape::Contour(c) => c.clone(),
        StartShape::Spheroid { prolate } => {
            let aspect = if let Some(nu) = scene.get(Quantity::ReducedVolume) {
                start::spheroid_aspect_for(nu.min(1.0 - 1e-9), *prolate)
            } else if let Some(length) = scene.get(Quantity::Length) {
                start::spheroid_aspect_for_length(length, *prolate)
            } else {
                if *prolate { 1.2 } else { 0.8 }
            };
            start::spheroid(aspect)
        }
    };
    let (r, z) = contour.resample_at(&grid.x);
    let tension = scene
        .get(Quantity::Tension)
        .or(start.tension)
        .unwrap_or(-5.0);
    let pressure = scene
        .get(Quantity::Pressure)
        .or(start.pressure)
        .unwrap_or_else(|| crate::conventions::sphere_pressure(tension, scene.c0));
    let eta = layout.eta.or(start.eta).unwrap_or(0.0);
    let length = layout.length.unwrap_or(contour.length);
    let _ = Scalar::Length;
    Ok(layout.pack(&r, &z, [length, pressure, tension, eta]))
}
