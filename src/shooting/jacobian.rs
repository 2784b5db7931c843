//! The chain rule from segment ends to the unknown vector: every residual row is a linear
//! combination of segment-end components, node components and constants, and this module
//! adds each term's value and, when the segments carry derivatives, its Jacobian columns.

use super::chain::Chain;
use super::layout::{Layout, Unknown};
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
    /// An empty system for `layout`, from evaluated `chains`.
    pub fn new(layout: &'a Layout, chains: &'a [Chain], with_jacobian: bool) -> Self {
        let n = layout.dimension();
        Self {
            layout,
            chains,
            residual: DVector::zeros(n),
            jacobian: with_jacobian.then(|| DMatrix::zeros(n, n)),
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
        if segment == 0 {
            let slope = if chain == 0 {
                Unknown::PoleSlope
            } else {
                Unknown::PoleSlopeSouth
            };
            if let Some(col) = layout.column(slope) {
                j[(row, col)] += coefficient * d.slope[component];
            }
        } else {
            for c in 0..idx::DYNAMIC {
                j[(row, layout.node_column(chain, segment, c))] +=
                    coefficient * d.start[(component, c)];
            }
        }
        for (k, unknown) in [Unknown::Eta, Unknown::Tension, Unknown::Pressure]
            .into_iter()
            .enumerate()
        {
            if let Some(col) = layout.column(unknown) {
                j[(row, col)] += coefficient * d.params[(component, k)];
            }
        }
        // The south chain's tension is Sigma + lambda.
        if chain == 1 {
            if let Some(col) = layout.column(Unknown::TensionSplit) {
                j[(row, col)] += coefficient * d.params[(component, 1)];
            }
        }
        if let Some(col) = layout.column(Unknown::Length) {
            j[(row, col)] += coefficient * d.length[component];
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
