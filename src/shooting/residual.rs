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
    for (k, &constraint) in layout.constraints.iter().enumerate() {
        let row = area_row + 1 + k;
        add_measure(&mut a, row, constraint, layout.symmetry);
        a.subtract_target(row, constraint, point.target(constraint));
    }
    (a.residual, a.jacobian)
}

/// Adds the shape's reduced volume or height (what a [`Constraint`] measures) to `row`.
fn add_measure(a: &mut Assembler, row: usize, measure: Constraint, symmetry: Symmetry) {
    // Quadratures: the mirror chain covers half the contour.
    let halves = symmetry.copies();
    match measure {
        Constraint::ReducedVolume => a.add_total(row, idx::VOLUME, halves / SPHERE_VOLUME),
        // z decreases along each chain: the height is minus the sum of the drops.
        Constraint::Height => a.add_total(row, idx::Z, -halves),
    }
}

/// The reduced volume or height of the shape at `point` from its integrated `chains`, and its
/// gradient with respect to the unknown vector if the chains carry derivatives (a fold
/// monitor along a branch: `d nu / ds = grad nu . tangent`).
pub fn measure(
    layout: &Layout,
    chains: &[Chain],
    measure: Constraint,
    with_gradient: bool,
) -> (f64, Option<DVector<f64>>) {
    let mut a = Assembler::with_rows(layout, chains, 1, with_gradient);
    add_measure(&mut a, 0, measure, layout.symmetry);
    let gradient = a.jacobian.map(|j| j.row(0).transpose());
    (a.residual[0], gradient)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::Run;
    use crate::shooting::ShootingProblem;
    use crate::shooting::chain::SegmentEnd;

    fn run(toml: &str) -> Run {
        crate::config::parse(toml, "test").unwrap_or_else(|e| panic!("{e}"))
    }

    fn problem(run: &Run, segments: usize) -> ShootingProblem {
        crate::solve::problem_for(run, segments)
    }

    /// The sphere of radius `radius` with tension `sigma`, as a point of `layout`. It is an
    /// exact solution for `P = -2 sigma / R`: with `psi = s / R`, `psi_s = 1/R`,
    /// `r = R sin psi`, the `psi` equation of `crate::model` reduces to
    /// `0 = (P/2) r cos psi + gamma sin psi / r` (the first two terms cancel), so
    /// `gamma = -(P/2) R^2 sin psi cos psi = sigma R sin psi cos psi`; the `gamma` equation
    /// then reads `gamma_s = sigma cos 2 psi`, which that `gamma` satisfies, and the
    /// Hamiltonian vanishes. The south chain, in its own arclength on the mirrored state,
    /// sees the same nodes.
    fn sphere(layout: &Layout, radius: f64, sigma: f64) -> Point {
        let length = PI * radius;
        let node = |i: usize| {
            let psi = length * layout.breakpoint(i) / radius;
            let (sn, cs) = psi.sin_cos();
            [psi, 1.0 / radius, sigma * radius * sn * cs, radius * sn]
        };
        Point {
            slope: 1.0 / radius,
            slope_south: 1.0 / radius,
            params: crate::model::Parameters {
                eta: 0.0,
                sigma,
                pressure: -2.0 * sigma / radius,
                c0: 0.0,
            },
            tension_split: 0.0,
            length,
            target_volume: layout.fixed.reduced_volume,
            target_height: layout.fixed.height,
            nodes: vec![(1..layout.segments).map(node).collect(); layout.chains()],
        }
    }

    // The integrator runs at 1e-13 (a tenth of the solver tolerance 1e-12) with mixed error
    // control on components of order one, and the pole series meets its truncation target
    // 1e-13 at s0. The global error of a segment end is then a small multiple of 1e-13, and
    // so is every row of an exact solution; 1e-12 (ten times the integrator tolerance)
    // bounds it, and is a hundred times below what a wrong sign or factor would leave.
    const EXACT: f64 = 1e-12;

    #[test]
    fn residual_vanishes_on_the_unit_sphere() {
        for symmetry in ["mirror", "none"] {
            let run = run(&format!(
                "[fixed]\ntension = 3.0\npressure = -6.0\n[shape]\nsymmetry = \"{symmetry}\"\n\
                 [solver]\ntolerance = 1e-12\n"
            ));
            for segments in [1, 4] {
                let problem = problem(&run, segments);
                let layout = &problem.layout;
                let point = sphere(layout, 1.0, 3.0);
                let x = layout.encode(&point);
                assert_eq!(
                    layout.decode(&x),
                    point,
                    "the fixed values are the sphere's"
                );
                let chains = problem
                    .evaluate(&x, problem.integrator.rtol, false)
                    .unwrap()
                    .chains;
                let scales = component_scales(&point, &chains);
                let (f, jacobian) = assemble(layout, &point, &chains, &scales, false);
                assert!(jacobian.is_none());
                assert_eq!(f.len(), layout.rows());
                assert!(
                    f.amax() < EXACT,
                    "{symmetry}, {segments} segments: max |F| = {:e}",
                    f.amax()
                );
                // ...and it is the residual the problem itself reports.
                let scaled = problem.clone().with_scales(scales);
                let own = scaled.evaluate(&x, scaled.integrator.rtol, false).unwrap();
                assert_eq!(own.residual, f);
            }
        }
    }

    #[test]
    fn constraint_rows_measure_a_sphere_of_another_radius() {
        // A sphere of radius R is a stationary shape too (P = -2 Sigma / R), so continuity
        // and matching rows vanish, while the area row is R^2 - 1, the reduced-volume row
        // R^3 - nu and the height row 2R - h, exactly as the scene's targets are missed.
        let (radius, sigma, nu, height) = (1.1, 2.0, 0.9, 2.5);
        for symmetry in ["mirror", "none"] {
            let run = run(&format!(
                "[fixed]\nreduced_volume = {nu}\nheight = {height}\n\
                 [shape]\nsymmetry = \"{symmetry}\"\n[solver]\ntolerance = 1e-12\n"
            ));
            let problem = problem(&run, 4);
            let layout = &problem.layout;
            assert_eq!(
                layout.constraints,
                [Constraint::ReducedVolume, Constraint::Height]
            );
            let point = sphere(layout, radius, sigma);
            let f = problem
                .evaluate(&layout.encode(&point), problem.integrator.rtol, false)
                .unwrap()
                .residual;
            assert_eq!(f.len(), layout.rows());
            let area = layout.area_row();
            assert_eq!(area + 3, f.len());
            for row in 0..area {
                assert!(f[row].abs() < EXACT, "{symmetry}: row {row}: {:e}", f[row]);
            }
            // The quadratures run at the same relative accuracy as the state.
            let expected = [
                radius * radius - 1.0,
                radius.powi(3) - nu,
                2.0 * radius - height,
            ];
            for (k, want) in expected.into_iter().enumerate() {
                let got = f[area + k];
                assert!(
                    (got - want).abs() < EXACT,
                    "{symmetry}: row {}: {got} vs {want}",
                    area + k
                );
            }
        }
    }

    #[test]
    fn rows_are_linear_in_the_nodes_with_the_documented_scales() {
        // With the chains held fixed, moving node i's component c by delta moves exactly one
        // row, the continuity row of (i, c), by -delta / scale_c; and rescaling a component
        // divides its continuity and matching rows and nothing else. The scales are powers of
        // two, so the rescaling is exact to the last bit, and the moved row differs from
        // -delta / scale_c only by the rounding of two sums of order one (1e-14 bounds it).
        for symmetry in ["mirror", "none"] {
            let run = run(&format!(
                "[fixed]\nreduced_volume = 0.9\nforce = 0.0\n[shape]\nsymmetry = \"{symmetry}\"\n"
            ));
            let problem = problem(&run, 3);
            let layout = &problem.layout;
            let point = sphere(layout, 1.0, 3.0);
            let chains = problem
                .evaluate(&layout.encode(&point), problem.integrator.rtol, false)
                .unwrap()
                .chains;
            let ones = [1.0; idx::DYNAMIC];
            let scales = [2.0, 4.0, 8.0, 0.5];
            let (base, _) = assemble(layout, &point, &chains, &ones, false);
            let (scaled, _) = assemble(layout, &point, &chains, &scales, false);
            let e = layout.end_row();
            for row in 0..layout.rows() {
                let component = if row < e {
                    Some(row % idx::DYNAMIC)
                } else if row < layout.area_row() {
                    match symmetry {
                        "mirror" => Some([idx::PSI, idx::GAMMA][row - e]),
                        _ => Some(row - e),
                    }
                } else {
                    None
                };
                let divisor = component.map_or(1.0, |c| scales[c]);
                assert_eq!(scaled[row], base[row] / divisor, "{symmetry}: row {row}");
            }
            let delta = 0.25;
            for chain in 0..layout.chains() {
                for node in 1..layout.segments {
                    for c in 0..idx::DYNAMIC {
                        let mut moved = point.clone();
                        moved.nodes[chain][node - 1][c] += delta;
                        let (f, _) = assemble(layout, &moved, &chains, &scales, false);
                        let target = layout.continuity_row(chain, node, c);
                        for row in 0..layout.rows() {
                            let change = f[row] - scaled[row];
                            if row == target {
                                assert!((change + delta / scales[c]).abs() < 1e-14);
                            } else {
                                assert_eq!(
                                    change, 0.0,
                                    "row {row} moved with ({chain},{node},{c})"
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn row_count_and_jacobian_shape_follow_the_layout() {
        for (fixed, symmetry) in [
            ("reduced_volume = 0.9\nforce = 0.0", "mirror"),
            ("length = 3.6\npressure = -42.0", "mirror"),
            ("reduced_volume = 0.9\nheight = 3.2", "mirror"),
            ("reduced_volume = 0.9\nforce = 0.0", "none"),
            ("tension = 3.0\npressure = -6.0", "none"),
        ] {
            let run = run(&format!(
                "[fixed]\n{fixed}\n[shape]\nsymmetry = \"{symmetry}\"\n"
            ));
            for segments in [1, 2, 5] {
                let problem = problem(&run, segments);
                let layout = &problem.layout;
                let mut point = sphere(layout, 1.0, 3.0);
                // Scenes that fix a value the sphere does not have keep it: decode the
                // encoded sphere to get a point of this layout.
                point = layout.decode(&layout.encode(&point));
                let x = layout.encode(&point);
                let evaluation = problem.evaluate(&x, problem.integrator.rtol, true).unwrap();
                let scales = problem.scales;
                let (f, j) = assemble(layout, &point, &evaluation.chains, &scales, true);
                let j = j.expect("requested");
                assert_eq!(f.len(), layout.rows(), "{fixed} {symmetry} {segments}");
                assert_eq!(f.len(), layout.dimension());
                assert_eq!(j.shape(), (layout.rows(), layout.dimension()));
                assert_eq!(evaluation.residual.len(), layout.rows());
                // The node columns of the continuity rows carry -1 / scale on the diagonal.
                for chain in 0..layout.chains() {
                    for node in 1..segments {
                        for (c, scale) in scales.iter().enumerate() {
                            let row = layout.continuity_row(chain, node, c);
                            let col = layout.node_column(chain, node, c);
                            assert_eq!(j[(row, col)], -1.0 / scale);
                        }
                    }
                }
            }
        }
    }

    /// A chain with the given segment ends and no derivatives.
    fn chain_of(ends: &[[f64; idx::LEN]]) -> Chain {
        Chain {
            s0: 0.01,
            truncation: 0.0,
            segments: ends
                .iter()
                .map(|e| SegmentEnd {
                    end: crate::model::State::from(*e),
                    derivative: None,
                })
                .collect(),
            rhs_evaluations: 0,
        }
    }

    #[test]
    fn component_scales_are_one_plus_the_largest_magnitude_over_nodes_and_ends() {
        // Ends of two chains and nodes of two chains, with the largest |y_c| of each
        // component placed in a different one of the four, some of them negative; the
        // quadratures (z, area, volume, energy) are huge and must not matter.
        let chains = [
            chain_of(&[
                [-7.0, 0.5, 0.25, 0.5, 1e9, 1e9, -1e9, 1e9],
                [1.0, 0.5, 0.25, 0.5, 0.0, 0.0, 0.0, 0.0],
            ]),
            chain_of(&[[0.5, -3.0, 0.25, 0.5, 1e9, 1e9, 1e9, 1e9]]),
        ];
        let point = Point {
            slope: 1.0,
            slope_south: 1.0,
            params: crate::model::Parameters {
                eta: 0.0,
                sigma: 0.0,
                pressure: 0.0,
                c0: 0.0,
            },
            tension_split: 0.0,
            length: 3.0,
            target_volume: None,
            target_height: None,
            nodes: vec![
                vec![[0.5, 0.5, -40.0, 0.5], [0.5, 0.5, 0.25, 0.5]],
                vec![[0.5, 0.5, 0.25, 2.0]],
            ],
        };
        assert_eq!(component_scales(&point, &chains), [8.0, 4.0, 41.0, 3.0]);
        // Without nodes only the ends count; without anything every scale is one.
        let bare = Point {
            nodes: Vec::new(),
            ..point.clone()
        };
        assert_eq!(component_scales(&bare, &chains), [8.0, 4.0, 1.25, 1.5]);
        assert_eq!(component_scales(&bare, &[]), [1.0; idx::DYNAMIC]);
    }

    #[test]
    fn component_scales_of_the_unit_sphere() {
        let run = run("[fixed]\ntension = 3.0\npressure = -6.0\n[solver]\ntolerance = 1e-12\n");
        let problem = problem(&run, 4);
        let point = sphere(&problem.layout, 1.0, 3.0);
        let evaluation = problem
            .evaluate(
                &problem.layout.encode(&point),
                problem.integrator.rtol,
                false,
            )
            .unwrap();
        let expected = component_scales(&point, &evaluation.chains);
        // On the unit sphere: max psi is pi/2 at the equator, psi_s = 1, max |gamma| is
        // sigma/2 at psi = pi/4 (a node for 4 segments), max r = 1 at the equator.
        let analytic = [1.0 + FRAC_PI_2, 2.0, 1.0 + 1.5, 2.0];
        for c in 0..idx::DYNAMIC {
            assert!(
                (expected[c] - analytic[c]).abs() < EXACT,
                "{c}: {expected:?}"
            );
        }
    }
}
