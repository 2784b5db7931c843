//! A decoded unknown vector: the scalars of a shape and its shooting nodes.

use super::layout::{Layout, Unknown};
use crate::model::{Parameters, idx};
use nalgebra::DVector;

/// Everything the unknown vector encodes, with the fixed values filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// North pole slope `a`.
    pub slope: f64,
    /// South pole slope (equal to `slope` under `mirror`).
    pub slope_south: f64,
    /// Multipliers and spontaneous curvature.
    pub params: Parameters,
    /// The south chain's tension offset `lambda` (see [`Unknown::TensionSplit`]); zero at a
    /// solution, and always zero under `mirror`.
    pub tension_split: f64,
    /// Meridional length `L`.
    pub length: f64,
    /// Shooting nodes per chain (`segments - 1` each), `(psi, psi_s, gamma, r)`.
    pub nodes: Vec<Vec<[f64; idx::DYNAMIC]>>,
}

impl Point {
    /// The parameters of the south chain: the tension offset by `tension_split`.
    pub fn south_params(&self) -> Parameters {
        Parameters {
            sigma: self.params.sigma + self.tension_split,
            ..self.params
        }
    }
}

impl Layout {
    /// Decodes an unknown vector.
    pub fn decode(&self, x: &DVector<f64>) -> Point {
        let get = |u: Unknown| self.column(u).map(|c| x[c]);
        let slope = get(Unknown::PoleSlope).unwrap_or(f64::NAN);
        Point {
            slope,
            slope_south: get(Unknown::PoleSlopeSouth).unwrap_or(slope),
            params: Parameters {
                eta: get(Unknown::Eta).or(self.fixed.eta).unwrap_or(0.0),
                sigma: get(Unknown::Tension).or(self.fixed.tension).unwrap_or(0.0),
                pressure: get(Unknown::Pressure)
                    .or(self.fixed.pressure)
                    .unwrap_or(0.0),
                c0: self.c0,
            },
            tension_split: get(Unknown::TensionSplit).unwrap_or(0.0),
            length: get(Unknown::Length)
                .or(self.fixed.length)
                .unwrap_or(f64::NAN),
            nodes: (0..self.chains())
                .map(|chain| {
                    (1..self.segments)
                        .map(|node| std::array::from_fn(|c| x[self.node_column(chain, node, c)]))
                        .collect()
                })
                .collect(),
        }
    }

    /// Encodes a point (fixed values are dropped).
    pub fn encode(&self, point: &Point) -> DVector<f64> {
        let mut x = DVector::zeros(self.dimension());
        for (col, unknown) in self.unknowns.iter().enumerate() {
            x[col] = match unknown {
                Unknown::PoleSlope => point.slope,
                Unknown::PoleSlopeSouth => point.slope_south,
                Unknown::TensionSplit => point.tension_split,
                Unknown::Eta => point.params.eta,
                Unknown::Tension => point.params.sigma,
                Unknown::Pressure => point.params.pressure,
                Unknown::Length => point.length,
            };
        }
        for (chain, nodes) in point.nodes.iter().enumerate().take(self.chains()) {
            for (i, node) in nodes.iter().enumerate() {
                for (c, value) in node.iter().enumerate() {
                    x[self.node_column(chain, i + 1, c)] = *value;
                }
            }
        }
        x
    }
}
