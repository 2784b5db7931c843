//! The residual rows of the shooting system: continuity at the nodes, the end conditions at
//! the matching point, the area, and the constraints a scene adds.
//!
//! Every row is dimensionless and of order one: a mismatch of state component `c` is divided
//! by `1 + m_c`, with `m_c` the largest `|y_c|` over the nodes and segment ends, which matches
//! the integrator's mixed error control `atol + rtol |y_c|` (so that the residual's noise floor
//! is the integrator's tolerance whatever the size of `gamma` or `psi_s` on a tether); the
//! area and volume are relative to the sphere's, the height in units of `l_c`. The scales are
//! frozen in the Jacobian; the neglected term is proportional to the residual, so Newton's
//! convergence stays quadratic.

use super::chain::Chain;
use super::jacobian::Assembler;
use super::layout::{Constraint, Layout};
use super::point::Point;
use crate::conventions::{AREA, SPHERE_VOLUME};
use crate::model::idx;
use crate::scene::Symmetry;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::{FRAC_PI_2, PI};

/// Builds the residual (and, if the chains carry derivatives, the Jacobian) at `point`.
pub fn assemble(
    layout: &Layout,
    point: &Point,
    chains: &[Chain],
    with_jacobian: bool,
) -> (DVector<f64>, Option<DMatrix<f64>>) {
    let mut a = Assembler::new(layout, chains, with_jacobian);
    let last = layout.segments - 1;
    let scale = component_scales(point, chains);
    // Continuity at the nodes: end of segment i-1 = node i.
    for (chain, nodes) in point.nodes.iter().enumerate() {
        for (i, node) in nodes.iter().enumerate() {
            let node_index = i + 1;
            for (c, value) in node.iter().enumerate() {
                let row = layout.continuity_row(chain, node_index, c);
                a.add_end(row, chain, node_index - 1, c, 1.0 / scale[c]);
                a.add_node(row, chain, node_index, *value, c, -1.0 / scale[c]);
            }
        }
    }
    // End conditions at the matching point.
    let e = layout.end_row();
    match layout.symmetry {
        Symmetry::Mirror => {
            // The equator is a fixed point of the mirror map: psi = pi/2, gamma = 0.
            a.add_end(e, 0, last, idx::PSI, 1.0 / scale[idx::PSI]);
            a.add_constant(e, -FRAC_PI_2 / scale[idx::PSI]);
            a.add_end(e + 1, 0, last, idx::GAMMA, 1.0 / scale[idx::GAMMA]);
        }
        Symmetry::None => {
            // North end = mirror image of the south end: psi_n = pi - psi_t, r_n = r_t,
            // psi_s,n = psi_s,t, gamma_n = -gamma_t. Both sides have Ham = 0, and Ham is
            // stationary along (r psi_s) d psi_s + (cos psi) d gamma, so that combination of the
            // last two mismatches is implied; the row keeps the orthogonal one,
            // cos psi (psi_s mismatch) - r psi_s (gamma mismatch), in scaled components and
            // normalised.
            let (s_psi, s_r) = (scale[idx::PSI], scale[idx::R]);
            let (s_psi_s, s_gamma) = (scale[idx::PSI_S], scale[idx::GAMMA]);
            a.add_end(e, 0, last, idx::PSI, 1.0 / s_psi);
            a.add_end(e, 1, last, idx::PSI, 1.0 / s_psi);
            a.add_constant(e, -PI / s_psi);
            a.add_end(e + 1, 0, last, idx::R, 1.0 / s_r);
            a.add_end(e + 1, 1, last, idx::R, -1.0 / s_r);
            let north = *a.end(0, last);
            // The gradient of Ham in the scaled (psi_s, gamma) plane, and its normal.
            let g_psi_s = north[idx::R] * north[idx::PSI_S] * s_psi_s;
            let g_gamma = north[idx::PSI].cos() * s_gamma;
            let norm = g_psi_s.hypot(g_gamma).max(f64::MIN_POSITIVE);
            let (c1, c2) = (g_gamma / norm / s_psi_s, -g_psi_s / norm / s_gamma);
            a.add_end(e + 2, 0, last, idx::PSI_S, c1);
            a.add_end(e + 2, 1, last, idx::PSI_S, -c1);
            a.add_end(e + 2, 0, last, idx::GAMMA, c2);
            a.add_end(e + 2, 1, last, idx::GAMMA, c2);
        }
    }
    // Quadratures: the mirror chain covers half the contour.
    let halves = match layout.symmetry {
        Symmetry::Mirror => 2.0,
        Symmetry::None => 1.0,
    };
    let area_row = layout.area_row();
    a.add_total(area_row, idx::AREA, halves / AREA);
    a.add_constant(area_row, -1.0);
    for (k, constraint) in layout.constraints.iter().enumerate() {
        let row = area_row + 1 + k;
        match *constraint {
            Constraint::ReducedVolume(nu) => {
                a.add_total(row, idx::VOLUME, halves / SPHERE_VOLUME);
                a.add_constant(row, -nu);
            }
            Constraint::Height(h) => {
                // z decreases along each chain: the height is minus the sum of the drops.
                a.add_total(row, idx::Z, -halves);
                a.add_constant(row, -h);
            }
        }
    }
    (a.residual, a.jacobian)
}

/// `1 + max |y_c|` over the nodes and segment ends, per dynamic component.
fn component_scales(point: &Point, chains: &[Chain]) -> [f64; idx::DYNAMIC] {
    let mut scale = [0.0f64; idx::DYNAMIC];
    let ends = chains
        .iter()
        .flat_map(|c| c.segments.iter().map(|s| &s.end));
    for end in ends {
        for (c, m) in scale.iter_mut().enumerate() {
            *m = m.max(end[c].abs());
        }
    }
    for node in point.nodes.iter().flatten() {
        for (c, m) in scale.iter_mut().enumerate() {
            *m = m.max(node[c].abs());
        }
    }
    scale.map(|m| 1.0 + m)
}
