//! A decoded unknown vector: the scalars of a shape and its shooting nodes.

use super::layout::{Constraint, Layout, Unknown};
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
    /// Target of the reduced-volume row (`None` without one).
    pub target_volume: Option<f64>,
    /// Target of the height row (`None` without one).
    pub target_height: Option<f64>,
    /// Shooting nodes per chain (`segments - 1` each), `(psi, psi_s, gamma, r)`.
    pub nodes: Vec<Vec<[f64; idx::DYNAMIC]>>,
}

impl Point {
    /// Whether `other` integrates to the same chains: everything equal but the targets
    /// (which only the rows that subtract them read).
    pub fn integrates_as(&self, other: &Point) -> bool {
        self.slope == other.slope
            && self.slope_south == other.slope_south
            && self.params == other.params
            && self.tension_split == other.tension_split
            && self.length == other.length
            && self.nodes == other.nodes
    }

    /// The target of `constraint` (NaN if the point has none).
    pub fn target(&self, constraint: Constraint) -> f64 {
        match constraint {
            Constraint::ReducedVolume => self.target_volume,
            Constraint::Height => self.target_height,
        }
        .unwrap_or(f64::NAN)
    }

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
        let has = |c: Constraint| self.constraints.contains(&c);
        Point {
            slope,
            slope_south: get(Unknown::PoleSlopeSouth).unwrap_or(slope),
            params: Parameters {
                eta: get(Unknown::Eta).or(self.fixed.eta).unwrap_or(0.0),
                sigma: get(Unknown::Tension).or(self.fixed.tension).unwrap_or(0.0),
                pressure: get(Unknown::Pressure)
                    .or(self.fixed.pressure)
                    .unwrap_or(0.0),
                c0: get(Unknown::SpontaneousCurvature)
                    .or(self.fixed.c0)
                    .unwrap_or(0.0),
            },
            tension_split: get(Unknown::TensionSplit).unwrap_or(0.0),
            length: get(Unknown::Length)
                .or(self.fixed.length)
                .unwrap_or(f64::NAN),
            target_volume: has(Constraint::ReducedVolume).then(|| {
                get(Unknown::ReducedVolume)
                    .or(self.fixed.reduced_volume)
                    .unwrap_or(f64::NAN)
            }),
            target_height: has(Constraint::Height).then(|| {
                get(Unknown::Height)
                    .or(self.fixed.height)
                    .unwrap_or(f64::NAN)
            }),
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
        for (col, unknown) in self.scalar_columns() {
            x[col] = match unknown {
                Unknown::PoleSlope => point.slope,
                Unknown::PoleSlopeSouth => point.slope_south,
                Unknown::TensionSplit => point.tension_split,
                Unknown::Eta => point.params.eta,
                Unknown::Tension => point.params.sigma,
                Unknown::Pressure => point.params.pressure,
                Unknown::Length => point.length,
                Unknown::ReducedVolume => point.target(Constraint::ReducedVolume),
                Unknown::Height => point.target(Constraint::Height),
                Unknown::SpontaneousCurvature => point.params.c0,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Symmetry;

    /// The layout of a scene given as the body of a `[fixed]` table (plus extra TOML).
    fn layout(toml: &str, segments: usize) -> Layout {
        let run = crate::config::parse(toml, "test").unwrap_or_else(|e| panic!("{e}"));
        Layout::new(&run.scene, segments)
    }

    /// A point whose every scalar and node component is distinct, with the layout's fixed
    /// values (and zeros for what the layout cannot carry) filled in where decode puts them.
    fn distinct_point(layout: &Layout) -> Point {
        let solved = |u: Unknown| layout.solves_for(u);
        let slope = 1.25;
        Point {
            slope,
            slope_south: if solved(Unknown::PoleSlopeSouth) {
                -0.75
            } else {
                slope
            },
            params: Parameters {
                eta: layout.fixed.eta.unwrap_or(0.375),
                sigma: layout.fixed.tension.unwrap_or(-5.5),
                pressure: layout.fixed.pressure.unwrap_or(11.25),
                c0: layout.fixed.c0.unwrap_or(0.4375),
            },
            tension_split: if solved(Unknown::TensionSplit) {
                0.0625
            } else {
                0.0
            },
            length: layout.fixed.length.unwrap_or(3.625),
            target_volume: layout
                .constraints
                .contains(&Constraint::ReducedVolume)
                .then(|| layout.fixed.reduced_volume.unwrap_or(0.8125)),
            target_height: layout
                .constraints
                .contains(&Constraint::Height)
                .then(|| layout.fixed.height.unwrap_or(2.5)),
            nodes: (0..layout.chains())
                .map(|chain| {
                    (1..layout.segments)
                        .map(|node| {
                            std::array::from_fn(|c| {
                                100.0 * chain as f64 + 10.0 * node as f64 + c as f64 + 0.5
                            })
                        })
                        .collect()
                })
                .collect(),
        }
    }

    const FREE: &str = "[fixed]\nreduced_volume = 0.9\nforce = 0.7\n";
    const LENGTH_PRESSURE: &str = "[fixed]\nlength = 3.6\npressure = -42.0\n";
    const VOLUME_HEIGHT: &str = "[fixed]\nreduced_volume = 0.9\nheight = 3.2\n";
    const ASYMMETRIC: &str = "[membrane]\nspontaneous_curvature = 1.5\n\
        [fixed]\nreduced_volume = 0.9\nforce = 0.0\n[shape]\nsymmetry = \"none\"\n";

    #[test]
    fn encode_then_decode_is_the_identity() {
        for toml in [FREE, LENGTH_PRESSURE, VOLUME_HEIGHT, ASYMMETRIC] {
            for segments in [1, 3, 8] {
                let layout = layout(toml, segments);
                let point = distinct_point(&layout);
                let x = layout.encode(&point);
                assert_eq!(x.len(), layout.dimension(), "{toml}");
                assert_eq!(layout.decode(&x), point, "{toml} with {segments} segments");
            }
        }
    }

    #[test]
    fn decode_then_encode_is_the_identity_and_uses_every_column_once() {
        for toml in [FREE, LENGTH_PRESSURE, VOLUME_HEIGHT, ASYMMETRIC] {
            let layout = layout(toml, 5);
            let x = DVector::from_fn(layout.dimension(), |i, _| 0.5 + i as f64);
            let point = layout.decode(&x);
            assert_eq!(layout.encode(&point), x, "{toml}");
            // The nodes sit where the layout says, component by component.
            assert_eq!(point.nodes.len(), layout.chains());
            for (chain, nodes) in point.nodes.iter().enumerate() {
                assert_eq!(nodes.len(), layout.segments - 1);
                for (i, node) in nodes.iter().enumerate() {
                    for (c, value) in node.iter().enumerate() {
                        assert_eq!(*value, x[layout.node_column(chain, i + 1, c)]);
                    }
                }
            }
            assert_eq!(point.slope, x[layout.column(Unknown::PoleSlope).unwrap()]);
        }
    }

    #[test]
    fn fixed_values_come_from_the_layout_not_the_vector() {
        // reduced volume + force: eta is fixed (force 0.7 is eta 0.7), the rest unknown.
        let free = layout(FREE, 4);
        assert_eq!(free.symmetry, Symmetry::Mirror);
        let mut point = distinct_point(&free);
        assert_eq!(point.params.eta, 0.7);
        let x = free.encode(&point);
        // A point carrying another eta encodes to the same vector: fixed values are dropped.
        point.params.eta = -3.0;
        assert_eq!(free.encode(&point), x);
        let decoded = free.decode(&x);
        assert_eq!(decoded.params.eta, 0.7);
        // Under mirror the south slope is the north one and there is no tension split.
        assert_eq!(decoded.slope_south, decoded.slope);
        assert_eq!(decoded.tension_split, 0.0);
        assert_eq!(decoded.south_params(), decoded.params);

        // length + pressure: both come from the scene.
        let lp = layout(LENGTH_PRESSURE, 4);
        let decoded = lp.decode(&DVector::from_element(lp.dimension(), 0.25));
        assert_eq!(decoded.length, 3.6);
        assert_eq!(decoded.params.pressure, -42.0);
        assert_eq!(decoded.params.eta, 0.25);
        assert_eq!(decoded.params.sigma, 0.25);
    }

    #[test]
    fn south_chain_carries_the_tension_split() {
        let layout = layout(ASYMMETRIC, 4);
        assert_eq!(layout.symmetry, Symmetry::None);
        let mut point = distinct_point(&layout);
        point.tension_split = 0.125;
        let decoded = layout.decode(&layout.encode(&point));
        assert_eq!(decoded.tension_split, 0.125);
        assert_eq!(decoded.slope_south, -0.75);
        assert_ne!(decoded.slope_south, decoded.slope);
        let south = decoded.south_params();
        assert_eq!(south.sigma, decoded.params.sigma + 0.125);
        assert_eq!(south.eta, decoded.params.eta);
        assert_eq!(south.pressure, decoded.params.pressure);
        assert_eq!(south.c0, 1.5);
        // The two chains' nodes are kept apart.
        assert_ne!(decoded.nodes[0], decoded.nodes[1]);
        assert_eq!(decoded.nodes, point.nodes);
    }
}
