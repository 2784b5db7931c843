//! The chain rule from segment ends to the unknown vector: every residual row is a linear
//! combination of segment-end components, node components, constraint targets and constants,
//! and this module adds each term's value and, when the segments carry derivatives, its
//! Jacobian columns. Which derivative feeds which column is the table
//! [`super::layout::Unknown::column`]; the columns it marks [`Column::Difference`] are left
//! zero here and filled by [`super::ShootingProblem`].

use super::chain::Chain;
use super::layout::{Column, Constraint, Layout};
use crate::model::idx;
use nalgebra::{DMatrix, DVector};

/// Accumulates residual rows (and their Jacobian) term by term.
pub struct Assembler<'a> {
    layout: &'a Layout,
    chains: &'a [Chain],
    /// The residual being built.
    pub residual: DVector<f64>,
    /// The Jacobian being built, when requested.
    pub jacobian: Option<DMatrix<f64>>,
}

impl<'a> Assembler<'a> {
    /// An empty system for `layout` (`rows x dimension`), from evaluated `chains`.
    pub fn new(layout: &'a Layout, chains: &'a [Chain], with_jacobian: bool) -> Self {
        Self::with_rows(layout, chains, layout.rows(), with_jacobian)
    }

    /// An empty system of `rows` rows over `layout`'s unknowns.
    pub fn with_rows(
        layout: &'a Layout,
        chains: &'a [Chain],
        rows: usize,
        with_jacobian: bool,
    ) -> Self {
        let n = layout.dimension();
        Self {
            layout,
            chains,
            residual: DVector::zeros(rows),
            jacobian: with_jacobian.then(|| DMatrix::zeros(rows, n)),
        }
    }

    /// The end state of a segment.
    pub fn end(&self, chain: usize, segment: usize) -> &crate::model::State {
        &self.chains[chain].segments[segment].end
    }

    /// `row += coefficient * constant`.
    pub fn add_constant(&mut self, row: usize, value: f64) {
        self.residual[row] += value;
    }

    /// `row += coefficient * (component of node `node` of `chain`)`.
    pub fn add_node(
        &mut self,
        row: usize,
        chain: usize,
        node: usize,
        value: f64,
        component: usize,
        coefficient: f64,
    ) {
        self.residual[row] += coefficient * value;
        if let Some(j) = self.jacobian.as_mut() {
            j[(row, self.layout.node_column(chain, node, component))] += coefficient;
        }
    }

    /// `row += coefficient * end[component]` of segment `segment` of `chain`.
    pub fn add_end(
        &mut self,
        row: usize,
        chain: usize,
        segment: usize,
        component: usize,
        coefficient: f64,
    ) {
        let seg = &self.chains[chain].segments[segment];
        self.residual[row] += coefficient * seg.end[component];
        let Some(j) = self.jacobian.as_mut() else {
            return;
        };
        let d = seg
            .derivative
            .as_ref()
            .expect("a Jacobian needs segment derivatives");
        let layout = self.layout;
        if segment > 0 {
            for c in 0..idx::DYNAMIC {
                j[(row, layout.node_column(chain, segment, c))] +=
                    coefficient * d.start[(component, c)];
            }
        }
        for (col, unknown) in layout.scalar_columns() {
            let derivative = match unknown.column() {
                Column::Slope(c) if c == chain && segment == 0 => d.slope[component],
                Column::Multiplier(k) => d.params[(component, k)],
                // The south chain's tension is Sigma + lambda.
                Column::SouthTension if chain == 1 => d.params[(component, 1)],
                Column::Length => d.length[component],
                Column::Slope(_)
                | Column::SouthTension
                | Column::Target(_)
                | Column::Difference => continue,
            };
            j[(row, col)] += coefficient * derivative;
        }
    }

    /// `row -= target of constraint` (`value`), with its column when the target is unknown.
    pub fn subtract_target(&mut self, row: usize, constraint: Constraint, value: f64) {
        self.residual[row] -= value;
        let Some(j) = self.jacobian.as_mut() else {
            return;
        };
        for (col, unknown) in self.layout.scalar_columns() {
            if unknown.column() == Column::Target(constraint) {
                j[(row, col)] -= 1.0;
            }
        }
    }

    /// `row += coefficient * (sum of component over every segment of every chain)`.
    pub fn add_total(&mut self, row: usize, component: usize, coefficient: f64) {
        for chain in 0..self.chains.len() {
            for segment in 0..self.chains[chain].segments.len() {
                self.add_end(row, chain, segment, component, coefficient);
            }
        }
    }
}
