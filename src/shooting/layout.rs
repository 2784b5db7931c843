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
use crate::scene::{Parameter, Quantity, Scene, Symmetry};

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
    /// The target of the reduced-volume row (a continuation parameter only).
    ReducedVolume,
    /// The target of the height row (a continuation parameter only).
    Height,
    /// The spontaneous curvature (a continuation parameter only).
    SpontaneousCurvature,
}

/// An equation beyond closure and area; its target value is part of the point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Constraint {
    /// `nu = target`.
    ReducedVolume,
    /// `height = target`.
    Height,
}

/// Where the Jacobian column of a scalar unknown comes from: the one table that ties each
/// unknown to the derivatives the chains carry ([`super::chain::SegmentDerivative`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    /// The pole slope of chain `c`: through the pole series into segment 0 of that chain.
    Slope(usize),
    /// A multiplier of the right-hand side: column `k` of every segment's `params` derivative
    /// (`0 = eta`, `1 = Sigma`, `2 = P`), in every chain.
    Multiplier(usize),
    /// The south chain's tension offset: the `Sigma` column, in the south chain only.
    SouthTension,
    /// The length: every segment's `length` derivative.
    Length,
    /// The target of a constraint row: `-1` in that row and nothing else.
    Target(Constraint),
    /// Not carried by the variational equations (the spontaneous curvature enters the pole
    /// series and the `gamma` equation, and only a continuation in it needs its column):
    /// central differences of the residual.
    Difference,
}

impl Unknown {
    /// The table: where this unknown's Jacobian column comes from.
    pub fn column(self) -> Column {
        match self {
            Unknown::PoleSlope => Column::Slope(0),
            Unknown::PoleSlopeSouth => Column::Slope(1),
            Unknown::TensionSplit => Column::SouthTension,
            Unknown::Eta => Column::Multiplier(0),
            Unknown::Tension => Column::Multiplier(1),
            Unknown::Pressure => Column::Multiplier(2),
            Unknown::Length => Column::Length,
            Unknown::ReducedVolume => Column::Target(Constraint::ReducedVolume),
            Unknown::Height => Column::Target(Constraint::Height),
            Unknown::SpontaneousCurvature => Column::Difference,
        }
    }

    /// The unknown a continuation in `parameter` adds.
    pub fn of(parameter: Parameter) -> Unknown {
        match parameter {
            Parameter::Fixed(Quantity::ReducedVolume) => Unknown::ReducedVolume,
            Parameter::Fixed(Quantity::Force) => Unknown::Eta,
            Parameter::Fixed(Quantity::Length) => Unknown::Length,
            Parameter::Fixed(Quantity::Height) => Unknown::Height,
            Parameter::Fixed(Quantity::Pressure) => Unknown::Pressure,
            Parameter::Fixed(Quantity::Tension) => Unknown::Tension,
            Parameter::SpontaneousCurvature => Unknown::SpontaneousCurvature,
        }
    }
}

/// The values a scene fixes (the others come from the unknown vector).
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
    /// The reduced-volume target, if fixed.
    pub reduced_volume: Option<f64>,
    /// The height target, if fixed.
    pub height: Option<f64>,
    /// Spontaneous curvature (unless it is the continuation parameter).
    pub c0: Option<f64>,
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
    /// The continuation parameter, if any: one more unknown, the last entry of the vector,
    /// which makes the system `n x (n + 1)`.
    pub parameter: Option<Unknown>,
    /// Extra equations, in the order they end the residual.
    pub constraints: Vec<Constraint>,
    /// Values of what the scene fixes.
    pub fixed: FixedValues,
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
    /// Whether `other` has the same unknowns, rows and mesh as this layout, whatever values
    /// the two scenes fix: a point and a Jacobian of one are then a start for the other.
    pub fn same_mesh(&self, other: &Layout) -> bool {
        self.symmetry == other.symmetry
            && self.segments == other.segments
            && self.unknowns == other.unknowns
            && self.parameter == other.parameter
            && self.constraints == other.constraints
    }

    /// The square layout for `scene` with `segments` segments per chain (at least one).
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
            reduced_volume: scene.get(Quantity::ReducedVolume),
            height: scene.get(Quantity::Height),
            c0: Some(scene.c0),
        };
        for (value, unknown) in [
            (fixed.eta, Unknown::Eta),
            (fixed.tension, Unknown::Tension),
            (fixed.pressure, Unknown::Pressure),
            (fixed.length, Unknown::Length),
        ] {
            if value.is_none() {
                unknowns.push(unknown);
            }
        }
        let mut constraints = Vec::new();
        if fixed.reduced_volume.is_some() {
            constraints.push(Constraint::ReducedVolume);
        }
        if fixed.height.is_some() {
            constraints.push(Constraint::Height);
        }
        let layout = Layout {
            symmetry: scene.symmetry,
            segments,
            unknowns,
            parameter: None,
            constraints,
            fixed,
        };
        debug_assert_eq!(layout.dimension(), layout.rows());
        layout
    }

    /// The layout of a continuation of `scene` in `parameter`: the square layout, with the
    /// parameter's fixed value released into one more unknown (`n x (n + 1)`). `None` if the
    /// scene does not fix `parameter`.
    pub fn with_parameter(scene: &Scene, segments: usize, parameter: Parameter) -> Option<Self> {
        Layout::new(scene, segments)
            .released(parameter)
            .map(|(layout, _)| layout)
    }

    /// This square layout with `parameter`'s fixed value released into one more unknown, the
    /// last column, and the value of that unknown. `None` if the layout has a parameter already or does not
    /// fix this one.
    pub fn released(&self, parameter: Parameter) -> Option<(Self, f64)> {
        if self.parameter.is_some() {
            return None;
        }
        let mut layout = self.clone();
        let unknown = Unknown::of(parameter);
        let f = &mut layout.fixed;
        let slot = match unknown {
            Unknown::Eta => &mut f.eta,
            Unknown::Tension => &mut f.tension,
            Unknown::Pressure => &mut f.pressure,
            Unknown::Length => &mut f.length,
            Unknown::ReducedVolume => &mut f.reduced_volume,
            Unknown::Height => &mut f.height,
            Unknown::SpontaneousCurvature => &mut f.c0,
            Unknown::PoleSlope | Unknown::PoleSlopeSouth | Unknown::TensionSplit => {
                unreachable!("not a parameter")
            }
        };
        // For the force that is eta, the unknown that carries it (the same number).
        let value = slot.take()?;
        layout.parameter = Some(unknown);
        debug_assert_eq!(layout.dimension(), layout.rows() + 1);
        Some((layout, value))
    }

    /// The same layout with `segments` segments per chain.
    pub fn with_segments(&self, segments: usize) -> Self {
        Self {
            segments: segments.max(1),
            ..self.clone()
        }
    }

    /// Number of chains (1 for `mirror`, 2 for `none`).
    pub fn chains(&self) -> usize {
        match self.symmetry {
            Symmetry::Mirror => 1,
            Symmetry::None => 2,
        }
    }

    /// Number of node components in the unknown vector.
    fn node_count(&self) -> usize {
        self.chains() * (self.segments - 1) * idx::DYNAMIC
    }

    /// Length of the unknown vector (one more than [`Self::rows`] with a parameter).
    pub fn dimension(&self) -> usize {
        self.unknowns.len() + self.node_count() + usize::from(self.parameter.is_some())
    }

    /// Number of residual rows.
    pub fn rows(&self) -> usize {
        self.node_count() + end_rows(self.symmetry) + 1 + self.constraints.len()
    }

    /// Column of a scalar unknown, if it is one (the parameter is the last column).
    pub fn column(&self, unknown: Unknown) -> Option<usize> {
        if self.parameter == Some(unknown) {
            return Some(self.dimension() - 1);
        }
        self.unknowns.iter().position(|u| *u == unknown)
    }

    /// Every scalar unknown with its column, the parameter included.
    pub fn scalar_columns(&self) -> impl Iterator<Item = (usize, Unknown)> + '_ {
        let last = self.dimension() - 1;
        self.unknowns
            .iter()
            .copied()
            .enumerate()
            .chain(self.parameter.map(|p| (last, p)))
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
        self.node_count()
    }

    /// Row of the area equation.
    pub fn area_row(&self) -> usize {
        self.end_row() + end_rows(self.symmetry)
    }

    /// Row of a constraint, if the layout has it.
    pub fn constraint_row(&self, constraint: Constraint) -> Option<usize> {
        self.constraints
            .iter()
            .position(|c| *c == constraint)
            .map(|k| self.area_row() + 1 + k)
    }

    /// Scaled arclength of breakpoint `i` (`0..=segments`) along a chain.
    pub fn breakpoint(&self, i: usize) -> f64 {
        i as f64 / (2 * self.segments) as f64
    }

    /// Whether the unknown vector carries `unknown`.
    pub fn solves_for(&self, unknown: Unknown) -> bool {
        self.column(unknown).is_some()
    }

    /// Whether anything reads the derivatives of the height `z`: a row that measures the
    /// height ([`Constraint::Height`]), or a branch (a continuation parameter), whose fold
    /// monitor watches the height when it neither fixes nor continues in it
    /// (`continuation::fold::monitored`). `z` feeds back into no other component, so nothing
    /// else does, and the shots of a solve without a height row leave its row out
    /// ([`crate::model::variational`]).
    pub fn height_derivatives(&self) -> bool {
        self.parameter.is_some() || self.constraints.contains(&Constraint::Height)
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
                    assert_eq!(layout.parameter, None);
                }
            }
        }
    }

    #[test]
    fn a_parameter_is_released_into_the_last_column() {
        let scene = Scene::new(
            &[(Quantity::Length, 3.6), (Quantity::Pressure, -42.0)],
            0.5,
            Symmetry::Mirror,
        )
        .unwrap();
        for (parameter, unknown, column) in [
            (
                Parameter::Fixed(Quantity::Pressure),
                Unknown::Pressure,
                Column::Multiplier(2),
            ),
            (
                Parameter::Fixed(Quantity::Length),
                Unknown::Length,
                Column::Length,
            ),
            (
                Parameter::SpontaneousCurvature,
                Unknown::SpontaneousCurvature,
                Column::Difference,
            ),
        ] {
            let square = Layout::new(&scene, 4);
            let layout = Layout::with_parameter(&scene, 4, parameter).unwrap();
            assert_eq!(layout.rows(), square.rows());
            assert_eq!(layout.dimension(), square.dimension() + 1);
            assert_eq!(layout.parameter, Some(unknown));
            assert_eq!(layout.column(unknown), Some(layout.dimension() - 1));
            assert_eq!(unknown.column(), column);
            // The scalars and nodes keep their columns.
            assert_eq!(layout.unknowns, square.unknowns);
            assert_eq!(layout.node_column(0, 3, 2), square.node_column(0, 3, 2));
            assert_eq!(
                layout.scalar_columns().last(),
                Some((layout.dimension() - 1, unknown))
            );
        }
        let released = Layout::with_parameter(&scene, 4, Parameter::Fixed(Quantity::Pressure));
        assert_eq!(released.unwrap().fixed.pressure, None);
        // A quantity the scene does not fix is no parameter of it.
        assert!(Layout::with_parameter(&scene, 4, Parameter::Fixed(Quantity::Height)).is_none());
        // Reduced volume and height stay constraints, with an unknown target.
        let free = Scene::new(
            &[(Quantity::ReducedVolume, 0.9), (Quantity::Force, 0.0)],
            0.0,
            Symmetry::None,
        )
        .unwrap();
        let layout =
            Layout::with_parameter(&free, 3, Parameter::Fixed(Quantity::ReducedVolume)).unwrap();
        assert_eq!(layout.constraints, [Constraint::ReducedVolume]);
        assert_eq!(layout.fixed.reduced_volume, None);
        assert_eq!(
            layout.constraint_row(Constraint::ReducedVolume),
            Some(layout.rows() - 1)
        );
        assert_eq!(
            Unknown::ReducedVolume.column(),
            Column::Target(Constraint::ReducedVolume)
        );
    }
}
