//! spindle: stationary shapes of axisymmetric lipid vesicles.
//!
//! A vesicle is a closed membrane of fixed area with the Helfrich bending energy
//! `E_b = (kappa/2) int (2H - C0)^2 dA`. Its stationary shapes at fixed area and volume, and
//! with an axial force at the poles, solve the tilt-angle Euler–Lagrange system of the paper
//! (Reboucas, Faizi, Miksis, Vlahovska, *Stationary shapes of axisymmetric vesicles beyond
//! lowest-energy configurations*, Appendix C):
//!
//! ```text
//!   psi_ss  = sin psi cos psi / r^2 - psi_s cos psi / r + (P/2) r cos psi
//!             + gamma sin psi / r - eta cos psi / r
//!   gamma_s = (psi_s - C0)^2 / 2 - sin^2 psi / (2 r^2) + Sigma + P r sin psi
//!   r_s     = cos psi,   z_s = -sin psi,   eta = const
//! ```
//!
//! with `Sigma`, `P` the multipliers of area and volume and `eta` the pole force
//! (`F = 2 pi kappa eta`, tensile positive; every convention is in [`conventions`]).
//!
//! # How a shape is computed
//! 1. The run fixes two of `reduced_volume, force, length, height, pressure, tension`
//!    ([`scene::Scene`]); that decides the unknowns and equations ([`shooting::Layout`]).
//! 2. At each pole the solution is not analytic when `eta != 0`:
//!    `psi = a s - (eta/2) s ln s + O(s^3 ln^2 s)`. [`series`] expands it order by order in
//!    `s` and `ln s` and picks the offset `s0` where its truncation error meets the tolerance.
//! 3. From `s0` the equations are integrated with Dop853 ([`integrate`]) over segments of the
//!    scaled arclength `t = s / L`, north pole to equator (`mirror`) or from both poles to a
//!    matching point (`none`), with variational equations for the Jacobian ([`shooting`]).
//! 4. A damped Newton method with an LU solve, an argmin `Solver` ([`root`]), drives the
//!    residual (continuity at the nodes, the equator or matching conditions, area and the
//!    fixed volume or height) to zero from a starting point ([`guess`]).
//! 5. [`solve::solve`] returns a [`solve::SolveReport`], converged or not, with the shape's
//!    [`observables`]; [`output`] writes it.
//!
//! ```
//! use spindle::scene::{Quantity, Scene, Symmetry};
//! use spindle::run::Run;
//! use spindle::solve::solve;
//!
//! // The free prolate vesicle at reduced volume 0.9 (the paper's Table 1, row d).
//! let scene = Scene::new(
//!     &[(Quantity::ReducedVolume, 0.9), (Quantity::Force, 0.0)],
//!     0.0,
//!     Symmetry::Mirror,
//! )
//! .unwrap();
//! let report = solve(&Run::new(scene));
//! assert!(report.converged());
//! let shape = report.converged_shape().unwrap();
//! assert!((shape.observables.pressure - 11.345).abs() < 1e-3);
//! assert!((shape.observables.tension + 5.105).abs() < 1e-3);
//! ```

pub mod accuracy;
pub mod bench;
pub mod branch;
pub mod check;
pub mod config;
pub mod contact;
pub mod continuation;
pub mod conventions;
pub mod crossval;
pub mod display;
pub mod elliptic;
pub mod guess;
pub mod integrate;
pub mod map;
pub mod model;
pub mod observables;
pub mod output;
pub mod poles;
pub mod root;
pub mod run;
pub mod scene;
pub mod series;
pub mod shooting;
pub mod solve;
pub mod spectral;
pub mod validate;
