//! Multiple shooting: the residual of a shape and its Jacobian.
//!
//! A [`ShootingProblem`] maps an unknown vector (see [`Layout`]) to the residual of the
//! closed-shape conditions. It holds no state: the row scales are fixed at construction, the
//! integrator accuracy is passed into each evaluation, and each evaluation returns the work it
//! cost. [`ShootingProblem::integrate`] runs the chains and [`ShootingProblem::assemble`]
//! builds rows (and the Jacobian) from them; [`ShootingProblem::evaluate`] does both. With a
//! continuation parameter in the layout the Jacobian is `n x (n + 1)`; a continuation
//! corrector appends its own row to it.

pub mod chain;
pub mod jacobian;
pub mod layout;
pub mod point;
pub mod residual;

pub use chain::{Chain, ChainError, ChainSpec, Recording};
pub use layout::{Column, Constraint, Layout, Unknown};
pub use point::Point;

use crate::integrate::IntegratorSettings;
use crate::model::idx;
use crate::scene::Symmetry;
use crate::series::OffsetRule;
use nalgebra::{DMatrix, DVector};

/// Why the residual could not be evaluated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ShootingError {
    /// The unknown vector is not a shape (non-finite entries, `L <= 0`, ...).
    #[error("not a valid shape: {0}")]
    InvalidPoint(String),
    /// A shot failed.
    #[error(transparent)]
    Chain(#[from] ChainError),
}

/// Row scales of the dynamic components (see [`residual::component_scales`]).
pub type Scales = [f64; idx::DYNAMIC];

/// A converged point of a shooting problem with the last Jacobian Newton held there (of the
/// row-scaled system): a start for a scene nearby on the same mesh ([`Layout::same_mesh`]),
/// the previous point of a family. From it, Newton's first step with this Jacobian is the
/// tangent predictor's (`J dx = -F`, where `F` is the change of the fixed values), and the
/// steps after it are Broyden's, at no linearization.
///
/// What it keeps beside them saves the next solve work it would repeat: the LU factors of
/// the Jacobian, and the chains of the shape recorded at `x`, from which a problem that
/// integrates `x` the same way has its residual there without integrating
/// ([`ShootingProblem::residual_known`]; a new target of a fixed reduced volume or height
/// changes only the rows that subtract it).
#[derive(Clone, Debug)]
pub struct Linearized {
    /// The layout it was solved on.
    pub layout: Layout,
    /// Its row scales (the Jacobian's rows are scaled by them).
    pub scales: Scales,
    /// The converged unknowns.
    pub x: DVector<f64>,
    /// The last Jacobian there.
    pub jacobian: DMatrix<f64>,
    /// Its LU factors, when the solve made them.
    pub factors: Option<crate::root::Factors>,
    /// The chains integrated at `x` for the output, when they are the solve's own
    /// integration of it.
    pub known: Option<KnownChains>,
}

/// Equal when the unknowns, the Jacobian and the chains are; the factors are a function of
/// the Jacobian.
impl PartialEq for Linearized {
    fn eq(&self, other: &Self) -> bool {
        self.layout == other.layout
            && self.scales == other.scales
            && self.x == other.x
            && self.jacobian == other.jacobian
            && self.known == other.known
    }
}

/// Chains integrated at a point, with everything their integration depended on.
#[derive(Clone, Debug, PartialEq)]
pub struct KnownChains {
    /// The point.
    pub point: Point,
    /// Its chains (segment ends, without derivatives).
    pub chains: Vec<Chain>,
    /// The integrator settings, pole offset rule and breakpoints they were integrated with.
    integrator: IntegratorSettings,
    offset: OffsetRule,
    breakpoints: Vec<f64>,
}

/// The chains integrated at one point.
#[derive(Clone, Debug)]
pub struct Integrated {
    /// The decoded point.
    pub point: Point,
    /// The chains, with segment derivatives if they were asked for.
    pub chains: Vec<Chain>,
    /// With derivatives, for each [`Column::Difference`] column: the chains at the points a
    /// step `h` either side, from which its column is differenced.
    pub sides: Vec<Side>,
    /// Right-hand-side evaluations spent (the sides included).
    pub rhs_evaluations: u64,
}

/// The chains a step either side of a point along one unknown (a difference column).
#[derive(Clone, Debug)]
pub struct Side {
    /// The unknown's column.
    pub column: usize,
    /// The step.
    pub step: f64,
    /// The chains at `x + step e_column`.
    pub plus: Vec<Chain>,
    /// The chains at `x - step e_column`.
    pub minus: Vec<Chain>,
    /// The points there.
    pub points: (Point, Point),
}

/// A full evaluation: residual, optional Jacobian, and the chains behind them.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The residual.
    pub residual: DVector<f64>,
    /// The Jacobian (`rows x dimension`), if requested.
    pub jacobian: Option<DMatrix<f64>>,
    /// The integrated chains.
    pub chains: Vec<Chain>,
    /// Right-hand-side evaluations spent (the difference columns included).
    pub rhs_evaluations: u64,
}

/// A recorded shape: every accepted integration step of every chain.
#[derive(Clone, Debug)]
pub struct Recorded {
    /// The decoded point.
    pub point: Point,
    /// Per chain: the pole offset, the series' truncation there, and the samples.
    pub chains: Vec<Recording>,
}

impl Recorded {
    /// The right-hand-side evaluations the recording took.
    pub fn rhs_evaluations(&self) -> u64 {
        self.chains.iter().map(|c| c.path.rhs_evaluations).sum()
    }
}

/// The shooting system for one layout.
#[derive(Clone, Debug)]
pub struct ShootingProblem {
    /// Unknowns and rows.
    pub layout: Layout,
    /// Pole offset rule.
    pub offset: OffsetRule,
    /// Integrator tolerances of the converged answer (the finest an evaluation uses).
    pub integrator: IntegratorSettings,
    /// Row scales of the dynamic components.
    pub scales: Scales,
    breakpoints: Vec<f64>,
}

impl ShootingProblem {
    /// A problem for `layout`, with unit row scales.
    pub fn new(layout: Layout, offset: OffsetRule, integrator: IntegratorSettings) -> Self {
        let breakpoints = (0..=layout.segments)
            .map(|i| layout.breakpoint(i))
            .collect();
        Self {
            layout,
            offset,
            integrator,
            scales: [1.0; idx::DYNAMIC],
            breakpoints,
        }
    }

    /// The same problem with row scales `scales`.
    pub fn with_scales(self, scales: Scales) -> Self {
        Self { scales, ..self }
    }

    /// The integrator settings of an evaluation at `accuracy` (never finer than
    /// [`Self::integrator`]).
    /// (The error of the state alone controlled: `integrate::shoot_variational`.)
    pub fn integrator_at(&self, accuracy: f64) -> IntegratorSettings {
        let tol = accuracy.max(self.integrator.rtol);
        IntegratorSettings {
            rtol: tol,
            atol: tol.max(self.integrator.atol),
            control_sensitivities: false,
            ..self.integrator
        }
    }

    /// The chains' specs: the north pole's, and the south pole's on a whole contour (an
    /// iterator, not a vector: an evaluation's specs cost no allocation).
    fn specs<'a>(
        &'a self,
        point: &'a Point,
        south: &'a crate::model::Parameters,
        integrator: &'a IntegratorSettings,
    ) -> impl Iterator<Item = ChainSpec<'a>> + 'a {
        let with_eta = self
            .layout
            .scalar_columns()
            .any(|(_, u)| u.column() == Column::Multiplier(0));
        let north = ChainSpec {
            pole: "north",
            slope: point.slope,
            params: &point.params,
            length: point.length,
            breakpoints: &self.breakpoints,
            offset: &self.offset,
            integrator,
            eta_free: with_eta,
            z_derivatives: self.layout.height_derivatives(),
        };
        let south = (self.layout.symmetry == Symmetry::None).then_some(ChainSpec {
            pole: "south",
            slope: point.slope_south,
            params: south,
            ..north
        });
        std::iter::once(north).chain(south)
    }

    fn check(&self, x: &DVector<f64>) -> Result<Point, ShootingError> {
        if x.len() != self.layout.dimension() {
            return Err(ShootingError::InvalidPoint(format!(
                "{} unknowns given, {} expected",
                x.len(),
                self.layout.dimension()
            )));
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(ShootingError::InvalidPoint("non-finite unknown".into()));
        }
        let point = self.layout.decode(x);
        if point.length.is_nan() || point.length <= 0.0 {
            return Err(ShootingError::InvalidPoint(format!(
                "length {} is not positive",
                point.length
            )));
        }
        for nodes in &point.nodes {
            if nodes.iter().any(|n| n[idx::R] <= 0.0) {
                return Err(ShootingError::InvalidPoint("a node has r <= 0".into()));
            }
        }
        Ok(point)
    }

    /// The chains at `point` to `accuracy`, with the segment derivatives if asked.
    fn chains(
        &self,
        point: &Point,
        accuracy: f64,
        with_derivatives: bool,
    ) -> Result<Vec<Chain>, ShootingError> {
        let integrator = self.integrator_at(accuracy);
        let south = point.south_params();
        Ok(self
            .specs(point, &south, &integrator)
            .zip(&point.nodes)
            .map(|(spec, nodes)| spec.evaluate(nodes, with_derivatives))
            .collect::<Result<Vec<_>, _>>()?)
    }

    /// Integrates the chains at `x` to `accuracy`, with the segment derivatives if
    /// `with_derivatives` (and then the [`Side`]s of the difference columns).
    ///
    /// A difference column's step is `accuracy^(1/3) (1 + |x_j|)`, which balances the
    /// truncation error of the central difference (`h^2`) against the integrator's
    /// (`accuracy / h`): the column is good to about `accuracy^(2/3)`, enough for a tangent and
    /// a Newton step.
    pub fn integrate(
        &self,
        x: &DVector<f64>,
        accuracy: f64,
        with_derivatives: bool,
    ) -> Result<Integrated, ShootingError> {
        let point = self.check(x)?;
        let chains = self.chains(&point, accuracy, with_derivatives)?;
        let count = |chains: &[Chain]| chains.iter().map(|c| c.rhs_evaluations).sum::<u64>();
        let mut rhs_evaluations = count(&chains);
        let mut sides = Vec::new();
        if with_derivatives {
            let accuracy = accuracy.max(self.integrator.rtol);
            for (column, unknown) in self.layout.scalar_columns() {
                if unknown.column() != Column::Difference {
                    continue;
                }
                let step = accuracy.cbrt() * (1.0 + x[column].abs());
                let beside = |sign: f64| -> Result<(Point, Vec<Chain>), ShootingError> {
                    let mut moved = x.clone();
                    moved[column] += sign * step;
                    let p = self.check(&moved)?;
                    let c = self.chains(&p, accuracy, false)?;
                    Ok((p, c))
                };
                let ((p_plus, plus), (p_minus, minus)) = (beside(1.0)?, beside(-1.0)?);
                rhs_evaluations += count(&plus) + count(&minus);
                sides.push(Side {
                    column,
                    step,
                    plus,
                    minus,
                    points: (p_plus, p_minus),
                });
            }
        }
        Ok(Integrated {
            point,
            chains,
            sides,
            rhs_evaluations,
        })
    }

    /// The residual built from integrated chains, and the Jacobian if they carry derivatives
    /// (its [`Column::Difference`] columns from the [`Side`]s).
    pub fn assemble(&self, integrated: &Integrated) -> (DVector<f64>, Option<DMatrix<f64>>) {
        let with_jacobian = integrated
            .chains
            .iter()
            .all(|c| c.segments.iter().all(|s| s.derivative.is_some()));
        let rows = |point: &Point, chains: &[Chain], with_jacobian: bool| {
            residual::assemble(&self.layout, point, chains, &self.scales, with_jacobian)
        };
        let (residual, mut jacobian) = rows(&integrated.point, &integrated.chains, with_jacobian);
        if let Some(j) = jacobian.as_mut() {
            for side in &integrated.sides {
                let (plus, _) = rows(&side.points.0, &side.plus, false);
                let (minus, _) = rows(&side.points.1, &side.minus, false);
                j.set_column(side.column, &((plus - minus) / (2.0 * side.step)));
            }
        }
        (residual, jacobian)
    }

    /// The reduced volume or height of the shape (what a [`Constraint`] measures) from
    /// integrated chains, with its gradient with respect to the unknowns if they carry
    /// derivatives (its difference columns from the [`Side`]s) and, for the height, if the
    /// layout integrates them ([`Layout::height_derivatives`]).
    pub fn measure(
        &self,
        integrated: &Integrated,
        which: Constraint,
    ) -> (f64, Option<DVector<f64>>) {
        let with_gradient = integrated
            .chains
            .iter()
            .all(|c| c.segments.iter().all(|s| s.derivative.is_some()))
            && (which != Constraint::Height || self.layout.height_derivatives());
        let (value, mut gradient) =
            residual::measure(&self.layout, &integrated.chains, which, with_gradient);
        if let Some(g) = gradient.as_mut() {
            for side in &integrated.sides {
                let (plus, _) = residual::measure(&self.layout, &side.plus, which, false);
                let (minus, _) = residual::measure(&self.layout, &side.minus, which, false);
                g[side.column] = (plus - minus) / (2.0 * side.step);
            }
        }
        (value, gradient)
    }

    /// The residual at `x` computed to `accuracy`, and its Jacobian if `with_jacobian`.
    pub fn evaluate(
        &self,
        x: &DVector<f64>,
        accuracy: f64,
        with_jacobian: bool,
    ) -> Result<Evaluation, ShootingError> {
        let integrated = self.integrate(x, accuracy, with_jacobian)?;
        let (residual, jacobian) = self.assemble(&integrated);
        Ok(Evaluation {
            residual,
            jacobian,
            rhs_evaluations: integrated.rhs_evaluations,
            chains: integrated.chains,
        })
    }

    /// The dynamic states of chain `chain` of the shape at `x` at the scaled arclengths `at`
    /// (ascending, within the chain), at the finest accuracy: the nodes of another mesh.
    pub fn states_at(
        &self,
        x: &DVector<f64>,
        chain: usize,
        at: &[f64],
    ) -> Result<(Vec<[f64; idx::DYNAMIC]>, u64), ShootingError> {
        let point = self.check(x)?;
        let south = point.south_params();
        let spec = self
            .specs(&point, &south, &self.integrator)
            .nth(chain)
            .ok_or_else(|| ShootingError::InvalidPoint(format!("no chain {chain}")))?;
        Ok(spec.states_at(&point.nodes[chain], at)?)
    }

    /// The same shape on a mesh of `segments` segments per chain: the problem (unit row
    /// scales) and the unknown vector, its nodes integrated from the current ones.
    pub fn refined(
        &self,
        x: &DVector<f64>,
        segments: usize,
    ) -> Result<(ShootingProblem, DVector<f64>, u64), ShootingError> {
        let layout = self.layout.with_segments(segments);
        let at: Vec<f64> = (1..layout.segments).map(|i| layout.breakpoint(i)).collect();
        let mut point = self.check(x)?;
        let mut work = 0;
        point.nodes = (0..layout.chains())
            .map(|chain| {
                let (states, rhs) = self.states_at(x, chain, &at)?;
                work += rhs;
                Ok(states)
            })
            .collect::<Result<_, ShootingError>>()?;
        let problem = ShootingProblem::new(layout, self.offset, self.integrator);
        let y = problem.layout.encode(&point);
        Ok((problem, y, work))
    }

    /// Integrates the shape at `x` once more at the finest accuracy, keeping every accepted
    /// step: the shots of [`Self::evaluate`] at that accuracy, step for step
    /// ([`Self::residual_of`]).
    pub fn record(&self, x: &DVector<f64>) -> Result<Recorded, ShootingError> {
        let point = self.check(x)?;
        let south = point.south_params();
        // The settings of an evaluation at the finest accuracy, so that the shots are its.
        let integrator = self.integrator_at(self.integrator.rtol);
        let chains = self
            .specs(&point, &south, &integrator)
            .zip(&point.nodes)
            .map(|(spec, nodes)| spec.record(nodes))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Recorded { point, chains })
    }

    /// The chains of a shape recorded on this problem, for [`Self::residual_known`].
    pub fn known(&self, recorded: &Recorded) -> KnownChains {
        KnownChains {
            point: recorded.point.clone(),
            chains: recorded.chains.iter().map(Recording::chain).collect(),
            integrator: self.integrator_at(self.integrator.rtol),
            offset: self.offset,
            breakpoints: self.breakpoints.clone(),
        }
    }

    /// The residual at `x` from chains integrated before, when this problem would integrate
    /// `x` exactly as they were: the same point but for its targets, the same integrator
    /// settings, offset rule and breakpoints. It is then, bit for bit, the residual
    /// [`Self::evaluate`] gives at the finest accuracy (as [`Self::record`] makes the same
    /// shots): `None` when anything differs.
    pub fn residual_known(&self, x: &DVector<f64>, known: &KnownChains) -> Option<DVector<f64>> {
        let point = self.check(x).ok()?;
        let same = point.integrates_as(&known.point)
            && self.integrator_at(self.integrator.rtol) == known.integrator
            && self.offset == known.offset
            && self.breakpoints == known.breakpoints;
        same.then(|| residual::assemble(&self.layout, &point, &known.chains, &self.scales, false).0)
    }

    /// The residual of a shape recorded on this problem ([`Self::record`]): the same rows as
    /// [`Self::evaluate`] builds from the same integration, so that one recorded shot is both
    /// the output and a residual evaluation.
    pub fn residual_of(&self, recorded: &Recorded) -> DVector<f64> {
        let chains: Vec<Chain> = recorded.chains.iter().map(Recording::chain).collect();
        residual::assemble(&self.layout, &recorded.point, &chains, &self.scales, false).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::Run;

    fn run(toml: &str) -> Run {
        crate::config::parse(toml, "test").unwrap_or_else(|e| panic!("{e}"))
    }

    const PROLATE: &str = "[fixed]\nreduced_volume = 0.9\nforce = 0.0\n";
    const SPINDLE: &str = "[fixed]\nlength = 3.619846757804\npressure = -42.11\n\
        [guess]\npole_slope = -0.919\neta = 5.258\ntension = 23.58\nprofile = \"shooting\"\n";
    const WHOLE: &str = "[membrane]\nspontaneous_curvature = 0.5\n\
        [fixed]\nreduced_volume = 0.9\nforce = 0.0\n[shape]\nsymmetry = \"none\"\n";

    #[test]
    fn the_residual_uses_the_scales_it_was_given() {
        let prepared = crate::solve::prepare(&run(PROLATE));
        let problem = prepared.problem;
        let x = prepared.start.x;
        let finest = problem.integrator.rtol;
        let integrated = problem.integrate(&x, finest, false).unwrap();
        // The solve's scales are the component scales of its start ...
        let natural = residual::component_scales(&integrated.point, &integrated.chains);
        let coarsest = crate::solve::SPHEROID_START_ACCURACY;
        let coarse = problem.integrate(&x, coarsest, true).unwrap();
        assert_eq!(
            problem.scales,
            residual::component_scales(&coarse.point, &coarse.chains)
        );
        // ... and another set gives another residual, the one `assemble` builds with it.
        let chosen = [2.0, 4.0, 8.0, 16.0];
        let rescaled = problem.clone().with_scales(chosen);
        let e = rescaled.evaluate(&x, finest, false).unwrap();
        let (expected, _) = residual::assemble(
            &rescaled.layout,
            &integrated.point,
            &e.chains,
            &chosen,
            false,
        );
        assert_eq!(e.residual, expected);
        let (unscaled, _) = residual::assemble(
            &rescaled.layout,
            &integrated.point,
            &e.chains,
            &natural,
            false,
        );
        assert!((&unscaled - &e.residual).amax() > 1e-6);
    }

    #[test]
    fn residual_alone_is_the_residual_of_the_linearization() {
        for toml in [PROLATE, SPINDLE, WHOLE] {
            let prepared = crate::solve::prepare(&run(toml));
            let (problem, x) = (prepared.problem, prepared.start.x);
            let n = problem.layout.dimension();
            let finest = problem.integrator.rtol;
            let plain = problem.evaluate(&x, finest, false).unwrap();
            let lin = problem.evaluate(&x, finest, true).unwrap();
            // The linearised shots take the plain shots' steps: their error control sees the
            // state alone (`integrate::shoot_variational`).
            assert_eq!(lin.rhs_evaluations, plain.rhs_evaluations);
            assert_eq!(plain.residual.len(), n);
            assert_eq!(lin.jacobian.as_ref().unwrap().shape(), (n, n));
            // Away from the root (a spheroid or single-shooting start), so the comparison is
            // not between two zeros.
            assert!(plain.residual.amax() > 1e-4, "{toml}");
            // On the same steps the state is the same function of the same numbers: the two
            // residuals agree to round-off (the extended field computes the state's slope as
            // the plain one does).
            let gap = (&lin.residual - &plain.residual).amax();
            assert!(gap <= 1e-14, "{toml}: gap {gap:e}");
            // Each is reproducible: the same kind of evaluation gives the same bits, whatever
            // was evaluated before (the problem has no state).
            let _ = problem.evaluate(&(&x * 1.01), 1e-6, true);
            assert_eq!(
                problem.evaluate(&x, finest, false).unwrap().residual,
                plain.residual
            );
            assert_eq!(
                problem.evaluate(&x, finest, true).unwrap().residual,
                lin.residual
            );
        }
    }

    #[test]
    fn a_recorded_shape_has_the_residual_of_its_evaluation() {
        for toml in [PROLATE, SPINDLE, WHOLE] {
            let prepared = crate::solve::prepare(&run(toml));
            let (problem, x) = (prepared.problem, prepared.start.x);
            let plain = problem
                .evaluate(&x, problem.integrator.rtol, false)
                .unwrap();
            let recorded = problem.record(&x).unwrap();
            // The same shots, step for step: the same residual, bit for bit.
            assert_eq!(problem.residual_of(&recorded), plain.residual, "{toml}");
            for (chain, recording) in plain.chains.iter().zip(&recorded.chains) {
                assert_eq!(chain.rhs_evaluations, recording.path.rhs_evaluations);
                assert_eq!(recording.segment_ends.len(), problem.layout.segments);
                // The samples accumulate z and the quadratures along the chain: the last one
                // is the sum of the segments'.
                let last = recording.path.states.last().unwrap();
                let total: f64 = recording.segment_ends.iter().map(|e| e[idx::AREA]).sum();
                assert!((last[idx::AREA] - total).abs() <= 1e-14 * total, "{toml}");
            }
        }
    }

    #[test]
    fn converged_point_meets_the_tolerance() {
        // The solve's problem reproduces the converged residual: below the tolerance, with
        // and without the Jacobian (the latter to the tolerance plus the gap above).
        let run = run(PROLATE);
        let report = crate::solve::solve(&run);
        assert!(report.converged(), "{:?}", report.status);
        let problem = crate::solve::problem_of(&run, &report);
        let x = &report.unknowns;
        let (tolerance, finest) = (run.solver.tolerance, problem.integrator.rtol);
        assert!(problem.evaluate(x, finest, false).unwrap().residual.amax() <= tolerance);
        assert!(problem.evaluate(x, finest, true).unwrap().residual.amax() <= 2.0 * tolerance);
        // The start is far from it.
        let prepared = crate::solve::prepare(&run);
        let start = prepared
            .problem
            .evaluate(&prepared.start.x, finest, false)
            .unwrap();
        assert!(start.residual.amax() > 1e3 * tolerance);
    }

    #[test]
    fn accuracy_never_goes_finer_than_the_finest() {
        let prepared = crate::solve::prepare(&run(PROLATE));
        let (problem, x) = (prepared.problem, prepared.start.x);
        let finest = problem.integrator.rtol;
        for (asked, used) in [
            (0.0, finest),
            (1e-30, finest),
            (0.1 * finest, finest),
            (f64::NAN, finest),
            (finest, finest),
            (1e-6, 1e-6),
        ] {
            let settings = problem.integrator_at(asked);
            assert_eq!(settings.rtol, used, "asked {asked:e}");
            assert!(settings.atol >= problem.integrator.atol && settings.atol >= used);
        }
        // Below the finest the residual is the finest one to the last bit; a coarse accuracy
        // gives another residual, for less work.
        let fine = problem.evaluate(&x, finest, false).unwrap();
        assert_eq!(
            problem.evaluate(&x, 1e-20, false).unwrap().residual,
            fine.residual
        );
        let coarse = problem.evaluate(&x, 1e-5, false).unwrap();
        assert_ne!(coarse.residual, fine.residual);
        assert!(coarse.rhs_evaluations < fine.rhs_evaluations);
    }

    #[test]
    fn a_parameter_column_is_the_derivative_in_the_parameter() {
        // The n x (n + 1) Jacobian of a continuation in each kind of parameter against central
        // differences of the residual, at a converged shape moved off the root: a multiplier
        // (pressure), the length, a constraint target (reduced volume) and the spontaneous
        // curvature (itself a difference column).
        use crate::scene::{Parameter, Quantity};
        for (toml, parameter) in [
            (SPINDLE, Parameter::Fixed(Quantity::Pressure)),
            (SPINDLE, Parameter::Fixed(Quantity::Length)),
            (PROLATE, Parameter::Fixed(Quantity::ReducedVolume)),
            (WHOLE, Parameter::SpontaneousCurvature),
        ] {
            let run = run(toml);
            let report = crate::solve::solve(&run);
            assert!(report.converged(), "{toml}");
            let square = Layout::new(&run.scene, report.segments);
            let layout = Layout::with_parameter(&run.scene, report.segments, parameter).unwrap();
            let mut point = square.decode(&report.unknowns);
            let shape = report.converged_shape().unwrap();
            point.target_volume = point
                .target_volume
                .map(|_| shape.observables.reduced_volume);
            let mut offset = run.solver.offset();
            offset.fixed = Some(shape.observables.pole_offset);
            let problem = ShootingProblem::new(
                layout.clone(),
                offset,
                IntegratorSettings::with_tolerance(1e-13),
            );
            let x = layout.encode(&point).map(|v| v * (1.0 + 1e-4));
            let accuracy = 1e-13;
            let lin = problem.evaluate(&x, accuracy, true).unwrap();
            let j = lin.jacobian.unwrap();
            assert_eq!(j.shape(), (layout.rows(), layout.dimension()));
            let col = layout.dimension() - 1;
            let h = 1e-5 * (1.0 + x[col].abs());
            let (mut plus, mut minus) = (x.clone(), x.clone());
            plus[col] += h;
            minus[col] -= h;
            let f = |y: &DVector<f64>| problem.evaluate(y, accuracy, false).unwrap().residual;
            let fd = (f(&plus) - f(&minus)) / (2.0 * h);
            let worst = (j.column(col) - &fd).amax() / (1.0 + fd.amax());
            assert!(worst < 1e-6, "{parameter}: {worst:e}");
            assert!(
                fd.amax() > 1e-3,
                "{parameter}: the parameter moves the residual"
            );
        }
    }
}
