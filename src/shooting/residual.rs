//! The residual rows of the shooting system: continuity at the nodes, the end conditions at
//! the matching point, the area, and the constraints a scene adds.
//!
//! Every row is dimensionless and of order one: a mismatch of state component `c` is divided
//! by `1 + m_c`, with `m_c` the largest `|y_c|` over the nodes and segment ends
//! ([`component_scales`]), which matches the integrator's mixed error control
//! `atol + rtol |y_c|` (so that the residual's noise floor is the integrator's tolerance
//! whatever the size of `gamma` or `psi_s` on a tether); the area and volume are relative to
//! the sphere's, the height in units of `l_c`. The scales are taken at the start of a solve and
//! then held fixed (see [`super::ShootingProblem`]), so that the residual is one function for
//! Newton's line search.

use super::chain::Chain;
use super::jacobian::Assembler;
use super::layout::{Constraint, Layout};
use super::point::Point;
use crate::conventions::{AREA, SPHERE_VOLUME};
use crate::model::idx;
use crate::scene::Symmetry;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::{FRAC_PI_2, PI};

/// Builds the residual (and, if the chains carry derivatives, the Jacobian) at `point`, with
/// the row scales `scale` of the dynamic components.
pub fn assemble(
    layout: &Layout,
    point: &Point,
    chains: &[Chain],
    scale: &[f64; idx::DYNAMIC],
    with_jacobian: bool,
) -> (DVector<f64>, Option<DMatrix<f64>>) {
    let mut a = Assembler::new(layout, chains, with_jacobian);
    let last = layout.segments - 1;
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
            // North end = mirror image of the south end: psi_n = pi - psi_t, psi_s,n = psi_s,t,
            // gamma_n = -gamma_t, r_n = r_t. All four are imposed; the south chain's tension
            // offset (`Unknown::TensionSplit`) is the extra unknown that makes this square.
            let signs = [1.0, -1.0, 1.0, -1.0];
            for (c, sign) in signs.into_iter().enumerate() {
                a.add_end(e + c, 0, last, c, 1.0 / scale[c]);
                a.add_end(e + c, 1, last, c, sign / scale[c]);
            }
            a.add_constant(e + idx::PSI, -PI / scale[idx::PSI]);
        }
    }
    // Quadratures: the mirror chain covers half the contour.
    let halves = layout.symmetry.copies();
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
pub fn component_scales(point: &Point, chains: &[Chain]) -> [f64; idx::DYNAMIC] {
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
