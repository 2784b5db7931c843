//! Integration of one chain of shooting segments, from a pole to the matching point, with or
//! without the derivatives of every segment end.
//!
//! Segment 0 starts at the pole offset `s0` from the pole series; segment `i >= 1` starts at
//! node `i` with zero quadratures. All shots run forward in the chain's own arclength (`s` for
//! the north chain, `sigma = L - s` for the south one). The equations are autonomous, so the
//! derivative of a segment end with respect to `L` is `f(end)` times the scaled length of the
//! segment (`t_1` for segment 0, whose start `s0` does not move with `L`).

use crate::integrate::{IntegratorSettings, Path, ShotError, record, shoot, shoot_variational};
use crate::model::variational::{
    COL_ETA, COL_PRESSURE, COL_SIGMA, Sensitivity, initial_sensitivity, pack, unpack,
};
use crate::model::{Parameters, State, idx, rhs};
use crate::series::{OffsetRule, pole_start, pole_start_value};
use nalgebra::SMatrix;

/// A shot's end, with its sensitivity when asked for.
struct Leg {
    end: State,
    sensitivity: Option<Sensitivity>,
    last_step: f64,
    evaluations: u64,
}

/// Derivatives of a segment end.
#[derive(Clone, Copy, Debug)]
pub struct SegmentDerivative {
    /// With respect to the dynamic components of the segment's start node (segments >= 1).
    pub start: SMatrix<f64, { idx::LEN }, { idx::DYNAMIC }>,
    /// With respect to the chain's pole slope (segment 0).
    pub slope: State,
    /// With respect to `(eta, Sigma, P)`.
    pub params: SMatrix<f64, { idx::LEN }, 3>,
    /// With respect to the length `L`.
    pub length: State,
}

/// The end of a segment.
#[derive(Clone, Copy, Debug)]
pub struct SegmentEnd {
    /// The state at the end (quadratures over this segment, plus the series for segment 0).
    pub end: State,
    /// Its derivatives, when asked for.
    pub derivative: Option<SegmentDerivative>,
}

/// One evaluated chain.
#[derive(Clone, Debug)]
pub struct Chain {
    /// The pole offset used.
    pub s0: f64,
    /// The pole series' truncation estimate at `s0`.
    pub truncation: f64,
    /// Segment ends, in order.
    pub segments: Vec<SegmentEnd>,
    /// Right-hand-side evaluations spent.
    pub rhs_evaluations: u64,
}

/// A recorded chain: every accepted step, quadratures accumulated along it.
#[derive(Clone, Debug)]
pub struct Recording {
    /// The pole offset.
    pub s0: f64,
    /// The pole series' truncation estimate at `s0`.
    pub truncation: f64,
    /// The samples.
    pub path: Path,
}

/// Where a chain failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("segment {segment} of the {pole} chain: {source}")]
pub struct ChainError {
    /// Which pole the chain starts at.
    pub pole: &'static str,
    /// Which segment.
    pub segment: usize,
    /// What went wrong.
    pub source: ShotError,
}

/// Everything a chain needs besides its nodes.
#[derive(Clone, Copy, Debug)]
pub struct ChainSpec<'a> {
    /// `"north"` or `"south"`, for messages.
    pub pole: &'static str,
    /// The chain's pole slope.
    pub slope: f64,
    /// Multipliers and spontaneous curvature.
    pub params: &'a Parameters,
    /// Meridional length `L`.
    pub length: f64,
    /// Scaled breakpoints `t_0 = 0 < t_1 < ... < t_m`.
    pub breakpoints: &'a [f64],
    /// How the pole offset is chosen.
    pub offset: &'a OffsetRule,
    /// Integrator tolerances.
    pub integrator: &'a IntegratorSettings,
    /// Whether `eta` is an unknown: only then are derivatives with respect to it needed, and
    /// only then does the pole series of a force-free shape carry logarithms in them.
    pub eta_free: bool,
}

impl ChainSpec<'_> {
    /// The offset rule with its upper bound capped at a quarter of the first segment.
    fn offset_rule(&self) -> OffsetRule {
        let mut rule = *self.offset;
        rule.s_max = rule.s_max.min(0.25 * self.length * self.breakpoints[1]);
        rule.s_min = rule.s_min.min(rule.s_max);
        rule
    }

    fn start_of(&self, node: &[f64; idx::DYNAMIC]) -> State {
        let mut y = State::zeros();
        y.fixed_rows_mut::<{ idx::DYNAMIC }>(0)
            .copy_from_slice(node);
        y
    }

    fn fail(&self, segment: usize, source: ShotError) -> ChainError {
        ChainError {
            pole: self.pole,
            segment,
            source,
        }
    }

    /// One shot from `start` over `[s_start, s_end]`, with its sensitivity if asked.
    fn leg(
        &self,
        segment: usize,
        start: &State,
        (s_start, s_end): (f64, f64),
        settings: &IntegratorSettings,
        with_derivatives: bool,
    ) -> Result<Leg, ChainError> {
        let fail = |e| self.fail(segment, e);
        if with_derivatives {
            let shot = shoot_variational(
                self.params,
                pack(start, &initial_sensitivity()),
                s_start,
                s_end,
                settings,
            )
            .map_err(fail)?;
            let (end, sens) = unpack(&shot.end);
            Ok(Leg {
                end,
                sensitivity: Some(sens),
                last_step: shot.last_step,
                evaluations: shot.rhs_evaluations,
            })
        } else {
            let shot = shoot(self.params, *start, s_start, s_end, settings).map_err(fail)?;
            Ok(Leg {
                end: shot.end,
                sensitivity: None,
                last_step: shot.last_step,
                evaluations: shot.rhs_evaluations,
            })
        }
    }

    /// Integrates the chain through `nodes` (one per segment after the first).
    pub fn evaluate(
        &self,
        nodes: &[[f64; idx::DYNAMIC]],
        with_derivatives: bool,
    ) -> Result<Chain, ChainError> {
        let m = self.breakpoints.len() - 1;
        debug_assert_eq!(nodes.len(), m - 1);
        let rule = self.offset_rule();
        // Segment 0, from the pole series (with its derivatives in (a, eta, Sigma, P) if asked).
        let (s0, state, start_jacobian, truncation) = if with_derivatives {
            let start = pole_start(self.slope, self.params, &rule, self.eta_free);
            (
                start.s0,
                start.state,
                Some(start.jacobian),
                start.truncation,
            )
        } else {
            let (s0, state, truncation) = pole_start_value(self.slope, self.params, &rule);
            (s0, state, None, truncation)
        };
        let first = self.leg(
            0,
            &state,
            (s0, self.length * self.breakpoints[1]),
            self.integrator,
            with_derivatives,
        )?;
        let mut evaluations = first.evaluations;
        let mut last_step = first.last_step;
        let mut segments = Vec::with_capacity(m);
        segments.push(SegmentEnd {
            end: first.end,
            derivative: first.sensitivity.zip(start_jacobian).map(|(sens, jac)| {
                // d end / d(a, eta, Sigma, P) through the start state (whose quadratures pass
                // straight through), plus the direct dependence on (eta, Sigma, P).
                let mut total = sens.fixed_columns::<{ idx::DYNAMIC }>(0)
                    * jac.fixed_rows::<{ idx::DYNAMIC }>(0);
                for row in idx::DYNAMIC..idx::LEN {
                    for col in 0..4 {
                        total[(row, col)] += jac[(row, col)];
                    }
                }
                let mut params = total.fixed_columns::<3>(1).into_owned();
                add_direct(&mut params, &sens);
                SegmentDerivative {
                    start: SMatrix::zeros(),
                    slope: total.column(0).into_owned(),
                    params,
                    length: rhs(&first.end, self.params) * self.breakpoints[1],
                }
            }),
        });
        // Segments 1.., from the nodes, each starting with the step its predecessor ended on.
        for (i, node) in nodes.iter().enumerate() {
            let segment = i + 1;
            let (from, to) = (self.breakpoints[segment], self.breakpoints[segment + 1]);
            let span = (self.length * from, self.length * to);
            let settings = self.integrator.starting_with(last_step, span.1 - span.0);
            let leg = self.leg(
                segment,
                &self.start_of(node),
                span,
                &settings,
                with_derivatives,
            )?;
            evaluations += leg.evaluations;
            last_step = leg.last_step;
            segments.push(SegmentEnd {
                end: leg.end,
                derivative: leg.sensitivity.map(|sens| {
                    let mut params = SMatrix::<f64, { idx::LEN }, 3>::zeros();
                    add_direct(&mut params, &sens);
                    SegmentDerivative {
                        start: sens.fixed_columns::<{ idx::DYNAMIC }>(0).into_owned(),
                        slope: State::zeros(),
                        params,
                        length: rhs(&leg.end, self.params) * (to - from),
                    }
                }),
            });
        }
        Ok(Chain {
            s0,
            truncation,
            segments,
            rhs_evaluations: evaluations,
        })
    }

    /// Integrates the chain once more, keeping every accepted step (for output), with the
    /// quadratures and `z` accumulated along the whole chain.
    pub fn record(&self, nodes: &[[f64; idx::DYNAMIC]]) -> Result<Recording, ChainError> {
        let rule = self.offset_rule();
        let (s0, state, truncation) = pole_start_value(self.slope, self.params, &rule);
        let mut path = record(
            self.params,
            state,
            s0,
            self.length * self.breakpoints[1],
            self.integrator,
        )
        .map_err(|e| self.fail(0, e))?;
        for (i, node) in nodes.iter().enumerate() {
            let segment = i + 1;
            let mut start = self.start_of(node);
            let carried = *path.states.last().expect("a recorded shot has samples");
            for c in idx::DYNAMIC..idx::LEN {
                start[c] = carried[c];
            }
            let piece = record(
                self.params,
                start,
                self.length * self.breakpoints[segment],
                self.length * self.breakpoints[segment + 1],
                self.integrator,
            )
            .map_err(|e| self.fail(segment, e))?;
            // The first sample repeats the node.
            path.s.extend_from_slice(&piece.s[1..]);
            path.states.extend_from_slice(&piece.states[1..]);
            path.rhs_evaluations += piece.rhs_evaluations;
        }
        Ok(Recording {
            s0,
            truncation,
            path,
        })
    }
}

/// Adds the direct dependence of a segment end on `(eta, Sigma, P)`.
fn add_direct(params: &mut SMatrix<f64, { idx::LEN }, 3>, sens: &Sensitivity) {
    for (k, col) in [COL_ETA, COL_SIGMA, COL_PRESSURE].into_iter().enumerate() {
        for row in 0..idx::LEN {
            params[(row, k)] += sens[(row, col)];
        }
    }
}

impl ChainSpec<'_> {
    /// Single shooting: integrates segment after segment, each from the end of the one
    /// before, and returns those ends as nodes (a starting profile for multiple shooting).
    /// Stops at the first failure, returning the nodes found so far.
    pub fn march(&self) -> (Vec<[f64; idx::DYNAMIC]>, Option<ChainError>) {
        let m = self.breakpoints.len() - 1;
        let rule = self.offset_rule();
        let (s0, mut state, _) = pole_start_value(self.slope, self.params, &rule);
        let mut nodes = Vec::with_capacity(m.saturating_sub(1));
        let mut from = s0;
        for segment in 0..m - 1 {
            let to = self.length * self.breakpoints[segment + 1];
            match shoot(self.params, state, from, to, self.integrator) {
                Ok(shot) => {
                    let mut node = [0.0; idx::DYNAMIC];
                    node.copy_from_slice(&shot.end.as_slice()[..idx::DYNAMIC]);
                    nodes.push(node);
                    state = self.start_of(&node);
                    from = to;
                }
                Err(e) => return (nodes, Some(self.fail(segment, e))),
            }
        }
        (nodes, None)
    }
}
