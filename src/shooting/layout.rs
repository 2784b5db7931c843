//! The layout of the multiple-shooting system: which scalars are unknown, where the shooting
//! nodes sit, and which residual row is which.
//!
//! Arclength is scaled, `t = s / L`. Each chain runs from a pole (`t = 0`) to the matching
//! point `t = 1/2` in `segments` equal pieces, `t_i = i / (2 segments)`; the first piece starts
//! at the pole offset `s0` from the pole series, the others at shooting nodes, each carrying
//! the four dynamic components `(psi, psi_s, gamma, r)`. `mirror` has one chain (north pole to
//! equator); `none` has two, the second running from the south pole in `sigma = L - s` on the
//! mirror image of the state (see [`crate::model::reflect`]).
//!
//! The unknown vector is `[scalars..., nodes of chain 0..., nodes of chain 1...]`, the residual
//! `[continuity of chain 0..., continuity of chain 1..., end conditions, area, constraints...]`.

use crate::model::idx;
use crate::scene::{Quantity, Scene, Symmetry};

/// A scalar unknown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unknown {
    /// Pole slope `a` at the north pole (always unknown).
    PoleSlope,
    /// Pole slope at the south pole (`symmetry = "none"` only).
    PoleSlopeSouth,
    /// `symmetry = "none"` only: the south chain runs with tension `Sigma + lambda`. Both
    /// chains start with `Ham = 0`, so the four matching conditions are one too many unless
    /// something can break that; at the matching point the two Hamiltonians differ by
    /// `lambda r`, so closing all four components forces `lambda = 0`. This unfolding
    /// parameter keeps the system square and regular without dividing by `cos psi` anywhere.
    TensionSplit,
    /// Pole-force multiplier `eta` (unless the force is fixed).
    Eta,
    /// Tension `Sigma` (unless fixed).
    Tension,
    /// Pressure `P` (unless fixed).
    Pressure,
    /// Meridional length `L` (unless fixed).
    Length,
}

/// An equation beyond closure and area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Constraint {
    /// `nu = value`.
    ReducedVolume(f64),
    /// `height = value`.
    Height(f64),
}

/// The multiplier values a scene fixes (the others come from the unknown vector).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedValues {
    /// `eta`, if the force is fixed.
    pub eta: Option<f64>,
    /// `Sigma`, if fixed.
    pub tension: Option<f64>,
    /// `P`, if fixed.
    pub pressure: Option<f64>,
    /// `L`, if fixed.
    pub length: Option<f64>,
}

/// The shape of the shooting system for a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Imposed symmetry.
    pub symmetry: Symmetry,
    /// Segments per chain.
    pub segments: usize,
    /// Scalar unknowns, in the order they lead the unknown vector.
    pub unknowns: Vec<Unknown>,
    /// Extra equations, in the order they end the residual.
    pub constraints: Vec<Constraint>,
    /// Values of the multipliers the scene fixes.
    pub fixed: FixedValues,
    /// Spontaneous curvature.
    pub c0: f64,
}

/// Number of residual rows closing the chain(s) at the matching point.
pub fn end_rows(symmetry: Symmetry) -> usize {
    match symmetry {
        Symmetry::Mirror => 2,
        // all four dynamic components (see `Unknown::TensionSplit`)
        Symmetry::None => 4,
    }
}

impl Layout {
    /// The layout for `scene` with `segments` segments per chain (at least one).
    pub fn new(scene: &Scene, segments: usize) -> Self {
        let segments = segments.max(1);
        let mut unknowns = vec![Unknown::PoleSlope];
        if scene.symmetry == Symmetry::None {
            unknowns.push(Unknown::PoleSlopeSouth);
            unknowns.push(Unknown::TensionSplit);
        }
        let fixed = FixedValues {
            eta: scene
                .get(Quantity::Force)
                .map(crate::conventions::eta_from_force),
            tension: scene.get(Quantity::Tension),
            pressure: scene.get(Quantity::Pressure),
            length: scene.get(Quantity::Length),
        };
        if fixed.eta.is_none() {
            unknowns.push(Unknown::Eta);
        }
        if fixed.tension.is_none() {
            unknowns.push(Unknown::Tension);
        }
        if fixed.pressure.is_none() {
            unknowns.push(Unknown::Pressure);
        }
        if fixed.length.is_none() {
            unknowns.push(Unknown::Length);
        }
        let mut constraints = Vec::new();
        if let Some(nu) = scene.get(Quantity::ReducedVolume) {
            constraints.push(Constraint::ReducedVolume(nu));
        }
        if let Some(h) = scene.get(Quantity::Height) {
            constraints.push(Constraint::Height(h));
        }
        let layout = Layout {
            symmetry: scene.symmetry,
            segments,
            unknowns,
            constraints,
            fixed,
            c0: scene.c0,
        };
        debug_assert_eq!(layout.dimension(), layout.rows());
        layout
    }

    /// Number of chains (1 for `mirror`, 2 for `none`).
    pub fn chains(&self) -> usize {
        match self.symmetry {
            Symmetry::Mirror => 1,
            Symmetry::None => 2,
        }
    }

    /// Length of the unknown vector.
    pub fn dimension(&self) -> usize {
        self.unknowns.len() + self.chains() * (self.segments - 1) * idx::DYNAMIC
    }

    /// Number of residual rows (equal to [`Self::dimension`]).
    pub fn rows(&self) -> usize {
        self.chains() * (self.segments - 1) * idx::DYNAMIC
            + end_rows(self.symmetry)
            + 1
            + self.constraints.len()
    }

    /// Column of a scalar unknown, if it is one.
    pub fn column(&self, unknown: Unknown) -> Option<usize> {
        self.unknowns.iter().position(|u| *u == unknown)
    }

    /// Column of component `component` of node `node` (1-based, `1..segments`) of `chain`.
    pub fn node_column(&self, chain: usize, node: usize, component: usize) -> usize {
        debug_assert!(node >= 1 && node < self.segments && component < idx::DYNAMIC);
        self.unknowns.len() + (chain * (self.segments - 1) + node - 1) * idx::DYNAMIC + component
    }

    /// Row of the continuity of `component` at node `node` of `chain`.
    pub fn continuity_row(&self, chain: usize, node: usize, component: usize) -> usize {
        (chain * (self.segments - 1) + node - 1) * idx::DYNAMIC + component
    }

    /// First row of the end conditions.
    pub fn end_row(&self) -> usize {
        self.chains() * (self.segments - 1) * idx::DYNAMIC
    }

    /// Row of the area equation.
    pub fn area_row(&self) -> usize {
        self.end_row() + end_rows(self.symmetry)
    }

    /// Scaled arclength of breakpoint `i` (`0..=segments`) along a chain.
    pub fn breakpoint(&self, i: usize) -> f64 {
        i as f64 / (2 * self.segments) as f64
    }

    /// Whether the unknown vector carries `unknown`.
    pub fn solves_for(&self, unknown: Unknown) -> bool {
        self.column(unknown).is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknowns_follow_the_fixed_quantities() {
        let cases = [
            (
                [(Quantity::ReducedVolume, 0.9), (Quantity::Force, 0.0)],
                vec![
                    Unknown::PoleSlope,
                    Unknown::Tension,
                    Unknown::Pressure,
                    Unknown::Length,
                ],
                1,
            ),
            (
                [(Quantity::Length, 3.4), (Quantity::Pressure, -42.0)],
                vec![Unknown::PoleSlope, Unknown::Eta, Unknown::Tension],
                0,
            ),
            (
                [(Quantity::ReducedVolume, 0.9), (Quantity::Height, 2.5)],
                vec![
                    Unknown::PoleSlope,
                    Unknown::Eta,
                    Unknown::Tension,
                    Unknown::Pressure,
                    Unknown::Length,
                ],
                2,
            ),
            (
                [(Quantity::Tension, 1.0), (Quantity::Pressure, -2.0)],
                vec![Unknown::PoleSlope, Unknown::Eta, Unknown::Length],
                0,
            ),
        ];
        for (fixed, unknowns, constraints) in cases {
            for symmetry in [Symmetry::Mirror, Symmetry::None] {
                let scene = Scene::new(&fixed, 0.0, symmetry).unwrap();
                for segments in [1, 4, 7] {
                    let layout = Layout::new(&scene, segments);
                    let mut expected = unknowns.clone();
                    if symmetry == Symmetry::None {
                        expected.insert(1, Unknown::PoleSlopeSouth);
                        expected.insert(2, Unknown::TensionSplit);
                    }
                    assert_eq!(layout.unknowns, expected);
                    assert_eq!(layout.constraints.len(), constraints);
                    assert_eq!(layout.dimension(), layout.rows());
                }
            }
        }
    }
}
