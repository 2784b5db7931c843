//! A spectral solution as a shooting solver's [`Shape`]: the nodes as contour points and the
//! observables under the same names, so that `spindle spectral` writes the files and keys
//! of `spindle solve` ([`crate::output::spectral`]) and `spindle crossval` compares like
//! with like. What the collocation has no counterpart of is `NaN` here (`null` in JSON):
//! `hamiltonian_max`, `pole_offset`, `pole_truncation` and `tension_split`.
//!
//! Two fields are derived, not solved for:
//! - `gamma`, the multiplier function of the tilt-angle system ([`crate::model`]), which the
//!   `(r, z)` collocation does not carry: from the Hamiltonian `Ham = 0` where
//!   `|cos psi| >= |sin psi|` (near the poles), and from the `psi` equation
//!   `psi_ss = sin psi cos psi / r^2 - psi_s cos psi / r + (P/2) r cos psi + gamma sin psi / r
//!   - eta cos psi / r` elsewhere (near the equator, where `cos psi` vanishes), with
//!   `psi_ss = -c1_s` from the Chebyshev derivative of the nodal `c1`.
//! - `pole_slope` (`a` of `psi = a s - (eta/2) s ln s + ...`): `psi_s = -c1` at the pole when
//!   `|eta| <= 1e-8`; otherwise, where `psi_s` diverges like `ln s`, from the least-squares fit
//!   `2H + eta ln s = A + B s^2` over the nodes with `0 < s <= L/8` (the pole series
//!   `2H = 2a - eta ln s - eta/2 + ...`), `a = (A + eta/2) / 2`.

use super::SpectralReport;
use super::cheb;
use crate::observables::{ContourPoint, Observables, Shape};
use crate::scene::{Scene, Symmetry};
use nalgebra::{DMatrix, DVector};

/// `|eta|` at or below which the pole slope is read off the polynomial directly.
pub const SMOOTH_ETA: f64 = 1e-8;

/// The shape of a spectral solve of `scene`; `tolerance` is the distance below which the
/// meridian counts as touching itself (as in [`crate::observables::shape`]).
pub fn to_shape(report: &SpectralReport, scene: &Scene, tolerance: f64) -> Shape {
    let o = &report.shape.observables;
    let nodes = &report.shape.nodes;
    let n = nodes.len() - 1;
    let length = o.length;
    let (p, sigma, eta, c0) = (o.pressure, o.tension, o.eta, scene.c0);
    // psi_ss = -d c1 / ds = (2 / L) d c1 / dx.
    let c1 = DVector::from_iterator(n + 1, nodes.iter().map(|q| q.c1));
    let psi_ss = cheb::mapped(n, report.map).1 * &c1 * (2.0 / length);
    let contour: Vec<ContourPoint> = nodes
        .iter()
        .enumerate()
        .map(|(j, q)| {
            let psi_s = -q.c1;
            let (sn, cs) = q.psi.sin_cos();
            // The poles carry r = 0 up to round-off, never below it in the contour.
            let r = q.r.max(0.0);
            let gamma = if r <= 0.0 {
                // At a pole the Hamiltonian reads gamma cos psi + eta sin psi = 0.
                -eta * sn / cs
            } else if cs.abs() >= sn.abs() {
                let rest = 0.5 * r * psi_s * psi_s - 0.5 * sn * sn / r - 0.5 * c0 * c0 * r
                    + c0 * sn
                    - sigma * r
                    - 0.5 * p * r * r * sn
                    + eta * sn;
                -rest / cs
            } else {
                (r * psi_ss[j] - sn * cs / r + psi_s * cs - 0.5 * p * r * r * cs + eta * cs) / sn
            };
            ContourPoint {
                s: q.s,
                r,
                z: q.z,
                psi: q.psi,
                psi_s,
                gamma,
                c1: q.c1,
                c2: q.c2,
                mean_curvature: q.mean_curvature,
            }
        })
        .collect();
    let north: Vec<(f64, f64)> = nodes.iter().map(|q| (q.s, q.mean_curvature)).collect();
    let south: Vec<(f64, f64)> = nodes
        .iter()
        .rev()
        .map(|q| (length - q.s, q.mean_curvature))
        .collect();
    let slope = |pole: &[(f64, f64)], c1: f64| {
        if eta.abs() <= SMOOTH_ETA {
            -c1
        } else {
            fitted_slope(pole, eta, length)
        }
    };
    let pole_slope = slope(&north, nodes[0].c1);
    let pole_slope_south = (scene.symmetry == Symmetry::None).then(|| slope(&south, nodes[n].c1));
    let gap = crate::contact::gap(&contour, length, o.height);
    let (c1_min, c1_max) = contour
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
            (lo.min(q.c1), hi.max(q.c1))
        });
    Shape {
        observables: Observables {
            reduced_volume: o.reduced_volume,
            length,
            height: o.height,
            pressure: p,
            tension: sigma,
            force: o.force,
            eta,
            pole_slope,
            pole_slope_south,
            energy: o.energy,
            area: o.area,
            hamiltonian_max: f64::NAN,
            pole_offset: f64::NAN,
            pole_offset_south: pole_slope_south.map(|_| f64::NAN),
            pole_truncation: f64::NAN,
            tension_split: pole_slope_south.map(|_| f64::NAN),
            min_gap: gap.distance,
            self_contact: gap.distance <= tolerance,
            c1_min,
            c1_max,
        },
        contour,
        // The collocation's contour reaches both poles.
        caps: None,
    }
}

/// `a` from the fit `2H + eta ln t = A + B t^2` over `0 < t <= L/8` (the first node past the
/// pole skipped, as in the `eta` pole fit): `a = (A + eta/2) / 2`.
fn fitted_slope(pole: &[(f64, f64)], eta: f64, length: f64) -> f64 {
    let rows: Vec<(f64, f64)> = pole
        .iter()
        .filter(|(t, _)| *t > 0.0 && *t <= length / 8.0)
        .skip(1)
        .copied()
        .collect();
    if rows.len() < 2 {
        return f64::NAN;
    }
    let a = DMatrix::from_fn(rows.len(), 2, |i, k| {
        if k == 0 { 1.0 } else { rows[i].0 * rows[i].0 }
    });
    let b = DVector::from_fn(rows.len(), |i, _| 2.0 * rows[i].1 + eta * rows[i].0.ln());
    (a.transpose() * &a)
        .lu()
        .solve(&(a.transpose() * b))
        .map_or(f64::NAN, |c| 0.5 * (c[0] + 0.5 * eta))
}
