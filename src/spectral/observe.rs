//! What a spectral solve reports: the contour at the nodes and the observables, under the
//! key names of the shooting solver's [`crate::observables::Observables`].

use super::system::{self, Grid, Layout};
use crate::conventions::{force_from_eta, reduced_volume};
use nalgebra::DVector;
use serde::Serialize;

/// One collocation node.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NodePoint {
    /// Arclength from the north pole.
    pub s: f64,
    /// Distance from the axis.
    pub r: f64,
    /// Height above the south pole.
    pub z: f64,
    /// Tilt angle `psi = atan2(-z_s, r_s)`, continued across `pi`.
    pub psi: f64,
    /// Meridional curvature `c1`.
    pub c1: f64,
    /// Azimuthal curvature `c2`.
    pub c2: f64,
    /// Mean curvature `H`.
    pub mean_curvature: f64,
}

/// Scalar observables, with the names of [`crate::observables::Observables`] where they mean
/// the same.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpectralObservables {
    /// `nu = 6 sqrt(pi) V / A^(3/2)`.
    pub reduced_volume: f64,
    /// Meridian length `L`.
    pub length: f64,
    /// Pole-to-pole distance `z_0 - z_N`.
    pub height: f64,
    /// `P = p_ex - p_in`.
    pub pressure: f64,
    /// `Sigma`.
    pub tension: f64,
    /// Tensile force `F l_c / (2 pi kappa)`, equal to `eta`.
    pub force: f64,
    /// `eta`, the constant of the collocated first integral.
    pub eta: f64,
    /// `eta` from the curvature near the north pole: the least-squares fit
    /// `2H = A - eta ln s + B s^2` over the nodes with `0 < s <= L/8` beyond the first
    /// (the pole series `2H = 2a - eta ln s - eta/2 + O(s^2 ln^2 s)`).
    pub eta_pole_fit: Option<f64>,
    /// The same near the south pole (in `L - s`).
    pub eta_pole_fit_south: Option<f64>,
    /// `E_b / (8 pi kappa) = (1/8) int r (2H - C0)^2 ds`.
    pub energy: f64,
    /// Area (`4 pi` at convergence).
    pub area: f64,
    /// `max |S|` of the fourth-order shape equation (paper Eq. `Shape Eq normal`) at the
    /// interior nodes.
    pub shape_residual_max: f64,
    /// The spread `max - min` of the nodal first integral over the nodes of the middle half
    /// of the meridian (`L/4 <= s <= 3L/4`): how constant `eta` is along the shape.
    pub first_integral_spread: f64,
    /// `max |r_s^2 + z_s^2 - 1|` at the interior nodes.
    pub arclength_error: f64,
}

/// The contour and observables.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpectralShape {
    /// Scalars.
    pub observables: SpectralObservables,
    /// The nodes, north pole first.
    pub nodes: Vec<NodePoint>,
}

/// `eta` of `2H = A - eta ln t + B t^2` ([`crate::poles::curvature_fit`]) fitted to the nodes
/// with `t` (distance along the meridian from the pole) in `(0, L/8]`, skipping the node
/// nearest the pole; `None` with fewer than three such nodes (`N = 15`).
fn pole_fit(t: &[f64], h: &[f64], length: f64) -> Option<f64> {
    let rows: Vec<(f64, f64)> = t
        .iter()
        .zip(h)
        .filter(|(t, _)| **t > 0.0 && **t <= length / 8.0)
        .skip(1)
        .map(|(t, h)| (*t, *h))
        .collect();
    crate::poles::curvature_fit(&rows).map(|(_, eta)| eta)
}

/// The shape of the unknowns `x`.
pub fn shape(grid: &Grid, layout: &Layout, x: &DVector<f64>) -> SpectralShape {
    let f = system::fields(grid, layout, x);
    let n = grid.n;
    let s = grid.arclength(f.length);
    let (area, volume) = system::area_volume(grid, &f);
    let energy = 0.0625
        * f.length
        * (0..=n)
            .map(|j| grid.w[j] * f.r[j] * (2.0 * f.h[j] - layout.c0).powi(2))
            .sum::<f64>();
    let (fi, _) = system::first_integral_nodal(grid, layout, &f);
    let middle = || {
        (1..n)
            .filter(|&j| s[j] >= 0.25 * f.length && s[j] <= 0.75 * f.length)
            .map(|j| fi[j])
    };
    let spread =
        middle().fold(f64::NEG_INFINITY, f64::max) - middle().fold(f64::INFINITY, f64::min);
    let alpha = f.alpha;
    let shape_residual_max = system::shape_equation(grid, layout, &f).amax();
    let arclength_error = (1..n)
        .map(|j| (alpha * alpha * (f.r1[j].powi(2) + f.z1[j].powi(2)) - 1.0).abs())
        .fold(0.0, f64::max);
    let h: Vec<f64> = f.h.iter().copied().collect();
    let north: Vec<f64> = s.iter().copied().collect();
    let south_t: Vec<f64> = s.iter().rev().map(|s| f.length - s).collect();
    let south_h: Vec<f64> = h.iter().rev().copied().collect();
    let eta_pole_fit = pole_fit(&north, &h, f.length);
    let eta_pole_fit_south = pole_fit(&south_t, &south_h, f.length);

    let mut nodes = Vec::with_capacity(n + 1);
    let mut previous: Option<f64> = None;
    for j in 0..=n {
        let mut psi = (-alpha * f.z1[j]).atan2(alpha * f.r1[j]);
        if let Some(p) = previous {
            psi +=
                (2.0 * std::f64::consts::PI) * ((p - psi) / (2.0 * std::f64::consts::PI)).round();
        }
        previous = Some(psi);
        nodes.push(NodePoint {
            s: s[j],
            r: f.r[j],
            z: f.z[j] - f.z[n],
            psi,
            c1: f.c1[j],
            c2: f.c2[j],
            mean_curvature: f.h[j],
        });
    }
    SpectralShape {
        observables: SpectralObservables {
            reduced_volume: reduced_volume(area, volume),
            length: f.length,
            height: f.z[0] - f.z[n],
            pressure: f.pressure,
            tension: f.tension,
            force: force_from_eta(f.eta),
            eta: f.eta,
            eta_pole_fit,
            eta_pole_fit_south,
            energy,
            area,
            shape_residual_max,
            first_integral_spread: spread,
            arclength_error,
        },
        nodes,
    }
}
