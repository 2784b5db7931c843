//! Integration of one chain of shooting segments, from a pole to the matching point, with or
//! without the derivatives of every segment end.
//!
//! Segment 0 starts at the pole offset `s0` from the pole series; segment `i >= 1` starts at
//! node `i` with zero quadratures. All shots run forward in the chain's own arclength (`s` for
//! the north chain, `sigma = L - s` for the south one). The equations are autonomous, so the
//! derivative of a segment end with respect to `L` is `f(end)` times the scaled length of the
//! segment (`t_1` for segment 0, whose start `s0` is treated as fixed: the automatic offset
//! may move with `L` and the multipliers, but moving `s0` along the series changes the end
//! only at the series' truncation level, below the tolerance).
//!
//! The energy rows of the derivatives are zero (no residual row contains the energy; see
//! [`crate::model::variational`]), except in `length`; so are the `z` rows where nothing reads
//! the height's ([`ChainSpec::z_derivatives`]).

use crate::integrate::{IntegratorSettings, Path, ShotError, record, shoot, shoot_variational};
use crate::model::variational::{
    COL_ETA, COL_PRESSURE, COL_SIGMA, SENS_COLS, SENS_ROWS, SENS_ROWS_WITHOUT_Z, Sensitivity,
    extended_len, extended_rhs_columns, initial_sensitivity, pack_columns, pack_seeds,
    pole_rhs_columns, unpack_columns, unpack_seeds,
};
use crate::model::{Parameters, State, idx, rhs};
use crate::series::{OffsetRule, PoleSeries, pole_start, pole_start_value};
use nalgebra::SMatrix;

/// A pole series whose truncation estimate at `s0` exceeds this is not an approximation at
/// all (every converged run holds it below a tenth of its tolerance): integrating from it
/// only costs time, so the chain fails at once.
const SERIES_DIVERGES: f64 = 1e-2;

/// A shot's end, with its sensitivity when asked for.
struct Leg {
    end: State,
    sensitivity: Option<Sensitivity>,
    next_step: f64,
    evaluations: u64,
}

/// Derivatives of a segment end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentDerivative {
    /// With respect to the dynamic components of the segment's start node (segments >= 1).
    pub start: SMatrix<f64, { idx::LEN }, { idx::DYNAMIC }>,
    /// With respect to the chain's pole slope (segment 0).
    pub slope: State,
    /// With respect to `(eta, Sigma, P)`. With [`ChainSpec::eta_free`] false the `eta` column
    /// is zero: neither the pole series nor the shots carry it (the Jacobian reads that
    /// column only when `eta` is an unknown).
    pub params: SMatrix<f64, { idx::LEN }, 3>,
    /// With respect to the length `L`.
    pub length: State,
}

/// The end of a segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentEnd {
    /// The state at the end (quadratures over this segment, plus the series for segment 0).
    pub end: State,
    /// Its derivatives, when asked for.
    pub derivative: Option<SegmentDerivative>,
}

/// One evaluated chain.
#[derive(Clone, Debug, PartialEq)]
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
    /// Each segment's end as [`ChainSpec::evaluate`] gives it: the quadratures and `z` of a
    /// segment after the first taken over that segment alone.
    pub segment_ends: Vec<State>,
    /// The series the chain started from, which holds between its pole and `s0`.
    pub series: PoleSeries,
}

impl Recording {
    /// The chain's segment ends, as [`ChainSpec::evaluate`] returns them without derivatives.
    pub fn chain(&self) -> Chain {
        let segments = self
            .segment_ends
            .iter()
            .map(|&end| SegmentEnd {
                end,
                derivative: None,
            })
            .collect();
        Chain {
            s0: self.s0,
            truncation: self.truncation,
            segments,
            rhs_evaluations: self.path.rhs_evaluations,
        }
    }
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
    /// Whether derivatives of `z` are needed ([`super::Layout::height_derivatives`]): without
    /// them the shots do not integrate its row, and the derivatives' `z` rows are zero (but
    /// for `length`'s, which is no integration).
    pub z_derivatives: bool,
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

    /// Refuses a pole series that is no approximation at all ([`SERIES_DIVERGES`]): only for
    /// an offset spindle chose (it tried down to the smallest one); a fixed offset that is too
    /// far out is the user's to change, and the solve reports it as
    /// `pole_series_inaccurate`. (Written to catch NaN as well.)
    fn check_series(&self, rule: &OffsetRule, s0: f64, truncation: f64) -> Result<(), ChainError> {
        if rule.fixed.is_none() && (truncation.is_nan() || truncation > SERIES_DIVERGES) {
            return Err(self.fail(
                0,
                ShotError::Unphysical {
                    s: s0,
                    reason: "the pole series does not converge even at the smallest offset: the pole slope or force of this point is far too large",
                },
            ));
        }
        Ok(())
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
            // The eta column only where eta is an unknown, the z row where z's is needed.
            const R: usize = SENS_ROWS;
            const R_: usize = SENS_ROWS_WITHOUT_Z;
            const K: usize = SENS_COLS;
            const K_: usize = SENS_COLS - 1;
            let span = (s_start, s_end);
            let leg = match (self.eta_free, self.z_derivatives) {
                (true, true) => linearized_leg::<{ extended_len(R, K) }, K, R>,
                (true, false) => linearized_leg::<{ extended_len(R_, K) }, K, R_>,
                (false, true) => linearized_leg::<{ extended_len(R, K_) }, K_, R>,
                (false, false) => linearized_leg::<{ extended_len(R_, K_) }, K_, R_>,
            }(self.params, start, span, settings);
            leg.map_err(fail)
        } else {
            let shot = shoot(self.params, *start, s_start, s_end, settings).map_err(fail)?;
            Ok(Leg {
                end: shot.end,
                sensitivity: None,
                next_step: shot.next_step,
                evaluations: shot.rhs_evaluations,
            })
        }
    }

    /// The first segment with the end's derivative in `(a, eta, Sigma, P)`, from the start
    /// state's (`jac`, the series'): the shot integrates those directions alone
    /// ([`crate::model::variational::pole_rhs`]; `eta`'s only where it is an unknown, its
    /// column zero otherwise, and `z`'s row only with [`Self::z_derivatives`]), and the
    /// start's quadratures, which pass straight through the shot, add their derivatives.
    fn pole_leg(
        &self,
        start: &State,
        jac: &SMatrix<f64, { idx::LEN }, 4>,
        span: (f64, f64),
    ) -> Result<(Leg, SMatrix<f64, { idx::LEN }, 4>), ChainError> {
        let mut seeds = *jac;
        seeds
            .fixed_rows_mut::<{ idx::LEN - idx::DYNAMIC }>(idx::DYNAMIC)
            .fill(0.0);
        const R: usize = SENS_ROWS;
        const R_: usize = SENS_ROWS_WITHOUT_Z;
        let (params, integrator) = (self.params, self.integrator);
        let (leg, mut total) = if self.eta_free {
            let leg = match self.z_derivatives {
                true => seeded_leg::<{ extended_len(R, 4) }, 4, R>,
                false => seeded_leg::<{ extended_len(R_, 4) }, 4, R_>,
            };
            leg(params, start, &seeds, span, integrator)
        } else {
            let seeds = SMatrix::<f64, { idx::LEN }, 3>::from_columns(&[
                seeds.column(0),
                seeds.column(2),
                seeds.column(3),
            ]);
            let leg = match self.z_derivatives {
                true => seeded_leg::<{ extended_len(R, 3) }, 3, R>,
                false => seeded_leg::<{ extended_len(R_, 3) }, 3, R_>,
            };
            leg(params, start, &seeds, span, integrator).map(|(leg, c)| {
                let zero = State::zeros();
                let columns = [c.column(0), zero.column(0), c.column(1), c.column(2)];
                (leg, SMatrix::<f64, { idx::LEN }, 4>::from_columns(&columns))
            })
        }
        .map_err(|e| self.fail(0, e))?;
        // (A `z` row left out stays zero.)
        for row in (idx::DYNAMIC..idx::LEN).filter(|&row| row != idx::Z || self.z_derivatives) {
            for col in 0..4 {
                total[(row, col)] += jac[(row, col)];
            }
        }
        Ok((leg, total))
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
        self.check_series(&rule, s0, truncation)?;
        let span = (s0, self.length * self.breakpoints[1]);
        let (first, derivative) = match &start_jacobian {
            Some(jac) => {
                let (leg, total) = self.pole_leg(&state, jac, span)?;
                let derivative = SegmentDerivative {
                    start: SMatrix::zeros(),
                    slope: total.column(0).into_owned(),
                    params: total.fixed_columns::<3>(1).into_owned(),
                    length: rhs(&leg.end, self.params) * self.breakpoints[1],
                };
                (leg, Some(derivative))
            }
            None => (self.leg(0, &state, span, self.integrator, false)?, None),
        };
        let mut evaluations = first.evaluations;
        let mut next_step = first.next_step;
        let mut segments = Vec::with_capacity(m);
        segments.push(SegmentEnd {
            end: first.end,
            derivative,
        });
        // Segments 1.., from the nodes, each starting with the step its predecessor ended on.
        for (i, node) in nodes.iter().enumerate() {
            let segment = i + 1;
            let (from, to) = (self.breakpoints[segment], self.breakpoints[segment + 1]);
            let span = (self.length * from, self.length * to);
            let settings = self.integrator.starting_with(next_step, span.1 - span.0);
            let leg = self.leg(
                segment,
                &self.start_of(node),
                span,
                &settings,
                with_derivatives,
            )?;
            evaluations += leg.evaluations;
            next_step = leg.next_step;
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

    /// Integrates the chain, keeping every accepted step (for output), with the quadratures
    /// and `z` accumulated along the whole chain. The shots are [`Self::evaluate`]'s, step for
    /// step (each segment from its node with its own quadratures, starting with the step its
    /// predecessor ended on; the samples get the quadratures before them added), so
    /// [`Recording::chain`] gives the same segment ends, bit for bit.
    pub fn record(&self, nodes: &[[f64; idx::DYNAMIC]]) -> Result<Recording, ChainError> {
        let rule = self.offset_rule();
        let (s0, state, truncation) = pole_start_value(self.slope, self.params, &rule);
        self.check_series(&rule, s0, truncation)?;
        let mut path = record(
            self.params,
            state,
            s0,
            self.length * self.breakpoints[1],
            self.integrator,
        )
        .map_err(|e| self.fail(0, e))?;
        let mut segment_ends = vec![*path.states.last().expect("a recorded shot has samples")];
        for (i, node) in nodes.iter().enumerate() {
            let segment = i + 1;
            let carried = *path.states.last().expect("a recorded shot has samples");
            let span = (
                self.length * self.breakpoints[segment],
                self.length * self.breakpoints[segment + 1],
            );
            let settings = self
                .integrator
                .starting_with(path.next_step, span.1 - span.0);
            let piece = record(self.params, self.start_of(node), span.0, span.1, &settings)
                .map_err(|e| self.fail(segment, e))?;
            segment_ends.push(*piece.states.last().expect("a recorded shot has samples"));
            // The first sample repeats the node.
            path.s.extend_from_slice(&piece.s[1..]);
            path.states.extend(piece.states[1..].iter().map(|y| {
                let mut y = *y;
                for c in idx::DYNAMIC..idx::LEN {
                    y[c] += carried[c];
                }
                y
            }));
            path.rhs_evaluations += piece.rhs_evaluations;
            path.next_step = piece.next_step;
        }
        Ok(Recording {
            s0,
            truncation,
            path,
            segment_ends,
            series: PoleSeries {
                slope: self.slope,
                params: *self.params,
                rule,
            },
        })
    }
}

/// A shot with its sensitivity, integrating the `K` sensitivity columns of
/// `variational::carried`, each of `R` rows ([`carried_row`]; the others are zero).
fn linearized_leg<const N: usize, const K: usize, const R: usize>(
    params: &Parameters,
    start: &State,
    (s_start, s_end): (f64, f64),
    settings: &IntegratorSettings,
) -> Result<Leg, ShotError> {
    let y0 = pack_columns::<N, K, R>(start, &initial_sensitivity());
    let field = extended_rhs_columns::<N, K, R>;
    let shot = shoot_variational(field, params, y0, s_start, s_end, settings)?;
    let (end, sens) = unpack_columns::<N, K, R>(&shot.end);
    Ok(Leg {
        end,
        sensitivity: Some(sens),
        next_step: shot.next_step,
        evaluations: shot.rhs_evaluations,
    })
}

/// A shot with `K` sensitivity columns of `R` rows seeded with `seeds` ([`pack_seeds`]),
/// returning them at the end in their order.
fn seeded_leg<const N: usize, const K: usize, const R: usize>(
    params: &Parameters,
    start: &State,
    seeds: &SMatrix<f64, { idx::LEN }, K>,
    (s_start, s_end): (f64, f64),
    settings: &IntegratorSettings,
) -> Result<(Leg, SMatrix<f64, { idx::LEN }, K>), ShotError> {
    let y0 = pack_seeds::<N, K, R>(start, seeds);
    let field = pole_rhs_columns::<N, K, R>;
    let shot = shoot_variational(field, params, y0, s_start, s_end, settings)?;
    let (end, columns) = unpack_seeds::<N, K, R>(&shot.end);
    let leg = Leg {
        end,
        sensitivity: None,
        next_step: shot.next_step,
        evaluations: shot.rhs_evaluations,
    };
    Ok((leg, columns))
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

impl ChainSpec<'_> {
    /// The dynamic state of the chain through `nodes` at each scaled arclength in `at`
    /// (ascending, inside the chain's span): each integrated from the start of the segment that
    /// holds it (the pole series or a node). On a converged chain these are the nodes of a finer
    /// mesh of the same shape. With the right-hand sides the shots took.
    pub fn states_at(
        &self,
        nodes: &[[f64; idx::DYNAMIC]],
        at: &[f64],
    ) -> Result<(Vec<[f64; idx::DYNAMIC]>, u64), ChainError> {
        let rule = self.offset_rule();
        let (s0, pole, _) = pole_start_value(self.slope, self.params, &rule);
        let m = self.breakpoints.len() - 1;
        let mut work = 0;
        let states = at
            .iter()
            .map(|&t| {
                let segment = self.breakpoints[1..m].partition_point(|b| *b <= t);
                let (from, start) = if segment == 0 {
                    (s0, pole)
                } else {
                    (
                        self.length * self.breakpoints[segment],
                        self.start_of(&nodes[segment - 1]),
                    )
                };
                let to = self.length * t;
                let end = if to > from {
                    let shot = shoot(self.params, start, from, to, self.integrator)
                        .map_err(|e| self.fail(segment, e))?;
                    work += shot.rhs_evaluations;
                    shot.end
                } else {
                    start
                };
                Ok(std::array::from_fn(|c| end[c]))
            })
            .collect::<Result<_, _>>()?;
        Ok((states, work))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Everything a [`ChainSpec`] borrows, owned, for one north chain.
    #[derive(Clone)]
    struct Setup {
        slope: f64,
        params: Parameters,
        length: f64,
        nodes: Vec<[f64; idx::DYNAMIC]>,
        breakpoints: Vec<f64>,
        offset: OffsetRule,
        integrator: IntegratorSettings,
        eta_free: bool,
        z_derivatives: bool,
    }

    impl Setup {
        /// The Newton start of a config (scalars and nodes), with its offset rule and
        /// integrator and `segments` segments.
        fn from_config(toml: &str, segments: usize) -> Self {
            let run = crate::config::parse(toml, "test").unwrap_or_else(|e| panic!("{e}"));
            let problem = crate::solve::problem_for(&run, segments);
            let layout = problem.layout.clone();
            let point = crate::guess::starting_point(&run, &layout, &problem);
            Setup {
                slope: point.slope,
                params: point.params,
                length: point.length,
                nodes: point.nodes[0].clone(),
                breakpoints: (0..=segments).map(|i| layout.breakpoint(i)).collect(),
                offset: problem.offset,
                integrator: problem.integrator,
                eta_free: layout.solves_for(crate::shooting::Unknown::Eta),
                // Every row, for the derivative checks.
                z_derivatives: true,
            }
        }

        fn spec(&self) -> ChainSpec<'_> {
            ChainSpec {
                pole: "north",
                slope: self.slope,
                params: &self.params,
                length: self.length,
                breakpoints: &self.breakpoints,
                offset: &self.offset,
                integrator: &self.integrator,
                eta_free: self.eta_free,
                z_derivatives: self.z_derivatives,
            }
        }

        fn evaluate(&self, with_derivatives: bool) -> Chain {
            self.spec()
                .evaluate(&self.nodes, with_derivatives)
                .unwrap_or_else(|e| panic!("{e}"))
        }

        /// The same chain with the pole offset fixed where the automatic rule puts it, and
        /// a tight integrator: its segment ends are smooth functions of every input.
        fn for_differences(mut self) -> Self {
            self.offset.fixed = Some(self.evaluate(false).s0);
            self.integrator = IntegratorSettings::with_tolerance(1e-13);
            self
        }
    }

    const PROLATE: &str = "[fixed]\nreduced_volume = 0.9\nforce = 0.0\n";
    /// Table 1 row (c): a spindle, `eta` unknown and large (logarithms in the pole series).
    const SPINDLE: &str = "[fixed]\nlength = 3.619846757804\npressure = -42.11\n\
        [guess]\npole_slope = -0.919\neta = 5.258\ntension = 23.58\nprofile = \"shooting\"\n";

    /// Largest mismatch `end of segment i - node i+1` over the dynamic components, each
    /// relative to `1 + |node|` (the integrator's mixed error control).
    fn worst_mismatch(chain: &Chain, nodes: &[[f64; idx::DYNAMIC]]) -> f64 {
        let mut worst: f64 = 0.0;
        for (segment, node) in chain.segments.iter().zip(nodes) {
            for (c, value) in node.iter().enumerate() {
                worst = worst.max((segment.end[c] - value).abs() / (1.0 + value.abs()));
            }
        }
        worst
    }

    #[test]
    fn marched_nodes_close_the_chain_to_integrator_accuracy() {
        for toml in [PROLATE, SPINDLE] {
            for segments in [2, 5, 8] {
                let mut setup = Setup::from_config(toml, segments);
                let (nodes, failure) = setup.spec().march();
                assert!(failure.is_none(), "{failure:?}");
                assert_eq!(nodes.len(), segments - 1);
                setup.nodes = nodes;
                let plain = setup.evaluate(false);
                let linearized = setup.evaluate(true);
                assert_eq!(plain.segments.len(), segments);
                // Segment 0 is the very shot march took: the same start and settings.
                for c in 0..idx::DYNAMIC {
                    assert_eq!(plain.segments[0].end[c], setup.nodes[0][c]);
                }
                // Later segments start with their predecessor's last step (march lets Dop853
                // pick its own), and the linearised shots control the error of the extended
                // state: both are the same trajectory to the integrator tolerance (1e-11 at
                // the default solver tolerance), amplified by a few over a segment (about one
                // tolerance is seen); 20 tolerances bound it, far below any modelling error.
                let tol = setup.integrator.rtol;
                for chain in [&plain, &linearized] {
                    let worst = worst_mismatch(chain, &setup.nodes);
                    assert!(
                        worst < 20.0 * tol,
                        "{segments} segments: mismatch {worst:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn states_between_the_nodes_are_those_of_the_chain() {
        // On a marched chain (nodes closing it to integrator accuracy), the states at the
        // breakpoints of a finer mesh are the finer chain's own marched nodes.
        let mut coarse = Setup::from_config(PROLATE, 3);
        let (nodes, failure) = coarse.spec().march();
        assert!(failure.is_none());
        coarse.nodes = nodes;
        let mut fine = coarse.clone();
        fine.breakpoints = (0..=7).map(|i| i as f64 / 14.0).collect();
        let (fine_nodes, failure) = fine.spec().march();
        assert!(failure.is_none());
        let at: Vec<f64> = fine.breakpoints[1..7].to_vec();
        let (states, _) = coarse.spec().states_at(&coarse.nodes, &at).unwrap();
        assert_eq!(states.len(), fine_nodes.len());
        let tol = coarse.integrator.rtol;
        for (a, b) in states.iter().zip(&fine_nodes) {
            for c in 0..idx::DYNAMIC {
                assert!(
                    (a[c] - b[c]).abs() < 20.0 * tol * (1.0 + b[c].abs()),
                    "{a:?} vs {b:?}"
                );
            }
        }
        // A breakpoint of the coarse mesh itself is its node.
        let (at_node, _) = coarse
            .spec()
            .states_at(&coarse.nodes, &[coarse.breakpoints[2]])
            .unwrap();
        assert_eq!(at_node[0], coarse.nodes[1]);
    }

    #[test]
    fn marching_the_sphere_lands_on_the_sphere() {
        // The unit sphere with tension 3 (pressure -6): psi = s, psi_s = 1,
        // gamma = (3/2) sin 2s (see `crate::model`), r = sin s, at the breakpoints s = L t_i.
        let mut setup = Setup::from_config(
            "[fixed]\ntension = 3.0\npressure = -6.0\n[solver]\ntolerance = 1e-12\n",
            6,
        );
        setup.slope = 1.0;
        setup.length = PI;
        let (nodes, failure) = setup.spec().march();
        assert!(failure.is_none());
        for (i, node) in nodes.iter().enumerate() {
            let s = PI * setup.breakpoints[i + 1];
            let exact = [s, 1.0, 1.5 * (2.0 * s).sin(), s.sin()];
            for c in 0..idx::DYNAMIC {
                // The integrator runs at 1e-13; the global error stays below 1e-12.
                assert!(
                    (node[c] - exact[c]).abs() < 1e-12,
                    "node {}: {node:?}",
                    i + 1
                );
            }
        }
    }

    /// Compares every [`SegmentDerivative`] of the chain with central differences of
    /// [`ChainSpec::evaluate`], and returns the worst discrepancy relative to each column.
    fn check_derivatives(setup: &Setup) -> f64 {
        let chain = setup.evaluate(true);
        let derivatives: Vec<SegmentDerivative> = chain
            .segments
            .iter()
            .map(|s| s.derivative.expect("asked for"))
            .collect();
        let mut worst: f64 = 0.0;
        // The bending energy has no sensitivity row (`model::variational`: no residual uses
        // it), so only its length derivative is exact; every other row is compared.
        let mut compare = |analytic: &[State], fd: &[State], rows: usize| {
            let scale = 1.0 + fd.iter().map(|c| c.amax()).fold(0.0, f64::max);
            for (a, f) in analytic.iter().zip(fd) {
                for row in 0..rows {
                    worst = worst.max((a[row] - f[row]).abs() / scale);
                }
            }
        };
        let ends = |s: &Setup| -> Vec<State> {
            s.evaluate(false).segments.iter().map(|e| e.end).collect()
        };
        let difference = |perturb: &dyn Fn(&mut Setup, f64), h: f64| -> Vec<State> {
            let (mut plus, mut minus) = (setup.clone(), setup.clone());
            perturb(&mut plus, h);
            perturb(&mut minus, -h);
            ends(&plus)
                .iter()
                .zip(ends(&minus))
                .map(|(p, m)| (p - m) / (2.0 * h))
                .collect()
        };
        let h = 1e-5;
        // Pole slope.
        let fd = difference(&|s, d| s.slope += d, h);
        let analytic: Vec<State> = derivatives.iter().map(|d| d.slope).collect();
        compare(&analytic, &fd, idx::ENERGY);
        // (eta, Sigma, P).
        for k in 0..3 {
            let fd = difference(
                &|s, d| match k {
                    0 => s.params.eta += d,
                    1 => s.params.sigma += d,
                    _ => s.params.pressure += d,
                },
                h * (1.0 + [setup.params.eta, setup.params.sigma, setup.params.pressure][k].abs()),
            );
            let analytic: Vec<State> = derivatives
                .iter()
                .map(|d| d.params.column(k).into_owned())
                .collect();
            compare(&analytic, &fd, idx::ENERGY);
        }
        // Length (the energy included: its derivative is f(end) times the scaled span).
        let fd = difference(&|s, d| s.length += d, h * setup.length);
        let analytic: Vec<State> = derivatives.iter().map(|d| d.length).collect();
        compare(&analytic, &fd, idx::LEN);
        // Start nodes: node i starts segment i, and nothing else.
        for node in 0..setup.nodes.len() {
            for c in 0..idx::DYNAMIC {
                let fd = difference(
                    &|s, d| s.nodes[node][c] += d,
                    h * (1.0 + setup.nodes[node][c].abs()),
                );
                let analytic: Vec<State> = derivatives
                    .iter()
                    .enumerate()
                    .map(|(segment, d)| {
                        if segment == node + 1 {
                            d.start.column(c).into_owned()
                        } else {
                            State::zeros()
                        }
                    })
                    .collect();
                compare(&analytic, &fd, idx::ENERGY);
            }
        }
        worst
    }

    // Central differences with steps of 1e-5 (relative to the input) have a truncation
    // error of order h^2 = 1e-10 times third derivatives of order one to a hundred. The
    // integrator's error (1e-13) would add up to 1e-13 / h = 1e-8 if the step sequence
    // jumped between the two shots, but with the pole offset fixed the steps move smoothly
    // with the inputs and that error largely cancels; the variational equations carry the
    // sensitivities to
    // about 1e3 times the integrator tolerance (`SENSITIVITY_WEIGHT`), 1e-10. A discrepancy
    // of 2e-8 relative to the column therefore means a wrong derivative, not noise (the
    // worst seen is about a tenth of it, on the spindle).
    const DERIVATIVE_TOLERANCE: f64 = 2e-8;

    #[test]
    fn segment_derivatives_match_central_differences_force_free() {
        // The scene fixes the force (eta = 0); seeding eta anyway makes every column of the
        // derivatives complete, so all of them can be compared with differences.
        let mut setup = Setup::from_config(PROLATE, 4).for_differences();
        assert!(!setup.eta_free);
        setup.eta_free = true;
        let worst = check_derivatives(&setup);
        assert!(worst < DERIVATIVE_TOLERANCE, "worst {worst:e}");
    }

    #[test]
    fn segment_derivatives_match_central_differences_with_a_pole_force() {
        let setup = Setup::from_config(SPINDLE, 4).for_differences();
        assert!(setup.eta_free && setup.params.eta > 5.0);
        let worst = check_derivatives(&setup);
        assert!(worst < DERIVATIVE_TOLERANCE, "worst {worst:e}");
    }

    #[test]
    fn without_eta_free_the_eta_column_is_left_out_and_the_others_are_the_same() {
        // With `eta_free = false` neither the series (`pole_start`) nor the shots carry
        // eta's column (the Jacobian reads it only when eta is an unknown); every other
        // column of every segment is the same as with eta seeded.
        for toml in [PROLATE, SPINDLE] {
            let mut fixed = Setup::from_config(toml, 4).for_differences();
            fixed.eta_free = false;
            let seeded = Setup {
                eta_free: true,
                ..fixed.clone()
            };
            let (a, b) = (fixed.evaluate(true), seeded.evaluate(true));
            // The force-free series takes its log-free path without the seed: the same
            // state to round-off (bitwise here), hence the same derivatives; 1e-9 relative
            // allows for round-off moving a step, and is far below any column's size.
            let same = |x: &State, y: &State| (x - y).amax() <= 1e-9 * (1.0 + y.amax());
            for (segment, (sa, sb)) in a.segments.iter().zip(&b.segments).enumerate() {
                let (da, db) = (sa.derivative.unwrap(), sb.derivative.unwrap());
                assert!(same(&da.slope, &db.slope) && same(&da.length, &db.length));
                for k in 1..3 {
                    let (ca, cb) = (da.params.column(k).into_owned(), db.params.column(k));
                    assert!(same(&ca, &cb.into_owned()), "segment {segment}, column {k}");
                }
                for c in 0..idx::DYNAMIC {
                    let (ca, cb) = (da.start.column(c).into_owned(), db.start.column(c));
                    assert!(same(&ca, &cb.into_owned()), "segment {segment}, node {c}");
                }
            }
            // The eta column is not integrated: zero in every segment, where with eta
            // seeded it is far from negligible (in segment 0, the series' s ln s terms
            // and the shot's direct dependence; in later ones the direct one).
            for (segment, (sa, sb)) in a.segments.iter().zip(&b.segments).enumerate() {
                let (da, db) = (sa.derivative.unwrap(), sb.derivative.unwrap());
                assert_eq!(da.params.column(0).amax(), 0.0, "segment {segment}");
                let scale = 1.0 + db.start.amax();
                let seeded = db.params.column(0).rows(0, idx::ENERGY).amax();
                assert!(seeded > 1e-3 * scale, "segment {segment}: {seeded:e}");
            }
        }
    }

    #[test]
    fn without_z_derivatives_the_z_row_is_left_out_and_the_rest_is_bit_for_bit_the_same() {
        // The steps follow the state's error alone (as every shooting problem's do,
        // `ShootingProblem::integrator_at`), so leaving z's row out of the shots changes no
        // other number; with and without eta's column.
        for toml in [PROLATE, SPINDLE] {
            let mut full = Setup::from_config(toml, 4);
            full.integrator.control_sensitivities = false;
            let lean = Setup {
                z_derivatives: false,
                ..full.clone()
            };
            let (a, b) = (full.evaluate(true), lean.evaluate(true));
            assert_eq!(a.rhs_evaluations, b.rhs_evaluations);
            for (segment, (sa, sb)) in a.segments.iter().zip(&b.segments).enumerate() {
                assert_eq!(sa.end, sb.end, "segment {segment}");
                let (mut da, db) = (sa.derivative.unwrap(), sb.derivative.unwrap());
                let z_row = |d: &SegmentDerivative| {
                    d.start.row(idx::Z).amax() + d.slope[idx::Z].abs() + d.params.row(idx::Z).amax()
                };
                assert_eq!(z_row(&db), 0.0, "segment {segment}");
                assert!(
                    z_row(&da) > 1e-3,
                    "segment {segment}: z's row is not negligible"
                );
                da.start.row_mut(idx::Z).fill(0.0);
                da.slope[idx::Z] = 0.0;
                da.params.row_mut(idx::Z).fill(0.0);
                assert_eq!(da, db, "segment {segment}");
            }
        }
    }
}
