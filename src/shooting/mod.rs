//! Multiple shooting: the residual of a shape and its Jacobian, as an argmin problem.
//!
//! A [`ShootingProblem`] maps an unknown vector (see [`Layout`]) to the residual of the
//! closed-shape conditions. [`ShootingProblem::evaluate`] is the reusable kernel (a
//! continuation corrector appends its own rows to what it returns); the argmin traits
//! [`argmin::core::Operator`] (residual) and [`argmin::core::Jacobian`] (residual and Jacobian
//! from one integration with the variational equations) wrap it for the Newton solver.

pub mod chain;
pub mod jacobian;
pub mod layout;
pub mod point;
pub mod residual;

pub use chain::{Chain, ChainError, ChainSpec, Recording};
pub use layout::{Constraint, Layout, Unknown};
pub use point::Point;

use crate::integrate::IntegratorSettings;
use crate::scene::Symmetry;
use crate::series::OffsetRule;
use nalgebra::{DMatrix, DVector};
use std::cell::Cell;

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

/// The residual and Jacobian at one point.
#[derive(Clone, Debug)]
pub struct Linearization {
    /// The residual.
    pub residual: DVector<f64>,
    /// Its Jacobian with respect to the unknown vector.
    pub jacobian: DMatrix<f64>,
}

/// A full evaluation: residual, optional Jacobian, and the chains behind them.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The residual.
    pub residual: DVector<f64>,
    /// The Jacobian, if requested.
    pub jacobian: Option<DMatrix<f64>>,
    /// The integrated chains.
    pub chains: Vec<Chain>,
}

/// A recorded shape: every accepted integration step of every chain.
#[derive(Clone, Debug)]
pub struct Recorded {
    /// The decoded point.
    pub point: Point,
    /// Per chain: the pole offset, the series' truncation there, and the samples.
    pub chains: Vec<Recording>,
}

/// Counters of the work done.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Work {
    /// Right-hand-side evaluations (plain and variational alike).
    pub rhs_evaluations: u64,
    /// Evaluations of the residual alone.
    pub residuals: u64,
    /// Evaluations of residual and Jacobian together.
    pub linearizations: u64,
}

/// The shooting system for one layout.
#[derive(Debug)]
pub struct ShootingProblem {
    /// Unknowns and rows.
    pub layout: Layout,
    /// Pole offset rule.
    pub offset: OffsetRule,
    /// Integrator tolerances of the converged answer (the finest used).
    pub integrator: IntegratorSettings,
    breakpoints: Vec<f64>,
    work: Cell<Work>,
    /// Integrator tolerance of the evaluations in progress (at least `integrator.rtol`).
    accuracy: Cell<f64>,
    /// Row scales of the dynamic components, fixed by the first evaluation.
    scales: Cell<Option<[f64; crate::model::idx::DYNAMIC]>>,
}

impl ShootingProblem {
    /// A problem for `layout`.
    pub fn new(layout: Layout, offset: OffsetRule, integrator: IntegratorSettings) -> Self {
        let breakpoints = (0..=layout.segments)
            .map(|i| layout.breakpoint(i))
            .collect();
        Self {
            layout,
            offset,
            accuracy: Cell::new(integrator.rtol),
            integrator,
            breakpoints,
            work: Cell::new(Work::default()),
            scales: Cell::new(None),
        }
    }

    /// The row scales in use (`None` before the first evaluation); see
    /// [`residual::component_scales`].
    pub fn scales(&self) -> Option<[f64; crate::model::idx::DYNAMIC]> {
        self.scales.get()
    }

    /// Fixes the row scales (a continuation corrector keeps one set along a branch step).
    pub fn set_scales(&self, scales: [f64; crate::model::idx::DYNAMIC]) {
        self.scales.set(Some(scales));
    }

    /// The integrator settings of the evaluations in progress.
    fn current_integrator(&self) -> IntegratorSettings {
        let tol = self.accuracy.get().max(self.integrator.rtol);
        IntegratorSettings {
            rtol: tol,
            atol: tol.max(self.integrator.atol),
            ..self.integrator
        }
    }

    /// Work done so far.
    pub fn work(&self) -> Work {
        self.work.get()
    }

    fn specs<'a>(
        &'a self,
        point: &'a Point,
        south: &'a crate::model::Parameters,
        integrator: &'a IntegratorSettings,
    ) -> Vec<ChainSpec<'a>> {
        let mut specs = vec![ChainSpec {
            pole: "north",
            slope: point.slope,
            params: &point.params,
            length: point.length,
            breakpoints: &self.breakpoints,
            offset: &self.offset,
            integrator,
            eta_free: self.layout.solves_for(Unknown::Eta),
        }];
        if self.layout.symmetry == Symmetry::None {
            specs.push(ChainSpec {
                pole: "south",
                slope: point.slope_south,
                params: south,
                ..specs[0]
            });
        }
        specs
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
            if nodes.iter().any(|n| n[crate::model::idx::R] <= 0.0) {
                return Err(ShootingError::InvalidPoint("a node has r <= 0".into()));
            }
        }
        Ok(point)
    }

    /// The residual at `x`, and its Jacobian if `with_jacobian`.
    pub fn evaluate(
        &self,
        x: &DVector<f64>,
        with_jacobian: bool,
    ) -> Result<Evaluation, ShootingError> {
        let point = self.check(x)?;
        let mut work = self.work.get();
        if with_jacobian {
            work.linearizations += 1;
        } else {
            work.residuals += 1;
        }
        let integrator = self.current_integrator();
        let south = point.south_params();
        let result = self
            .specs(&point, &south, &integrator)
            .iter()
            .zip(&point.nodes)
            .map(|(spec, nodes)| spec.evaluate(nodes, with_jacobian))
            .collect::<Result<Vec<_>, _>>();
        let chains = match result {
            Ok(chains) => chains,
            Err(e) => {
                self.work.set(work);
                return Err(e.into());
            }
        };
        work.rhs_evaluations += chains.iter().map(|c| c.rhs_evaluations).sum::<u64>();
        self.work.set(work);
        let scales = self.scales.get().unwrap_or_else(|| {
            let s = residual::component_scales(&point, &chains);
            self.scales.set(Some(s));
            s
        });
        let (residual, jacobian) =
            residual::assemble(&self.layout, &point, &chains, &scales, with_jacobian);
        Ok(Evaluation {
            residual,
            jacobian,
            chains,
        })
    }

    /// Integrates the shape at `x` once more, keeping every accepted step.
    pub fn record(&self, x: &DVector<f64>) -> Result<Recorded, ShootingError> {
        let point = self.check(x)?;
        let south = point.south_params();
        let chains = self
            .specs(&point, &south, &self.integrator)
            .iter()
            .zip(&point.nodes)
            .map(|(spec, nodes)| spec.record(nodes))
            .collect::<Result<Vec<_>, _>>()?;
        let mut work = self.work.get();
        work.rhs_evaluations += chains.iter().map(|c| c.path.rhs_evaluations).sum::<u64>();
        self.work.set(work);
        Ok(Recorded { point, chains })
    }
}

impl crate::root::Accuracy for ShootingProblem {
    fn finest(&self) -> f64 {
        self.integrator.rtol
    }

    fn set_accuracy(&self, tolerance: f64) {
        self.accuracy.set(tolerance.max(self.integrator.rtol));
    }
}

impl argmin::core::Operator for ShootingProblem {
    type Param = DVector<f64>;
    type Output = DVector<f64>;

    fn apply(&self, x: &Self::Param) -> Result<Self::Output, argmin::core::Error> {
        Ok(self.evaluate(x, false)?.residual)
    }
}

impl argmin::core::Jacobian for ShootingProblem {
    type Param = DVector<f64>;
    type Jacobian = Linearization;

    fn jacobian(&self, x: &Self::Param) -> Result<Self::Jacobian, argmin::core::Error> {
        let e = self.evaluate(x, true)?;
        Ok(Linearization {
            residual: e.residual,
            jacobian: e.jacobian.expect("requested"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::root::Accuracy;
    use crate::run::Run;
    use argmin::core::{Jacobian, Operator};

    fn run(toml: &str) -> Run {
        crate::config::parse(toml, "test").unwrap_or_else(|e| panic!("{e}"))
    }

    /// The problem of a config with its Newton start.
    fn problem_and_start(run: &Run) -> (ShootingProblem, DVector<f64>) {
        let layout = Layout::new(&run.scene, run.solver.segments.unwrap_or(8));
        let problem =
            ShootingProblem::new(layout.clone(), run.solver.offset(), run.solver.integrator());
        let start = crate::guess::starting_point(&run.scene, &run.guess, &layout, &problem);
        let x = layout.encode(&start);
        (problem, x)
    }

    const PROLATE: &str = "[fixed]\nreduced_volume = 0.9\nforce = 0.0\n";
    const SPINDLE: &str = "[fixed]\nlength = 3.619846757804\npressure = -42.11\n\
        [guess]\npole_slope = -0.919\neta = 5.258\ntension = 23.58\nprofile = \"shooting\"\n";
    const WHOLE: &str = "[membrane]\nspontaneous_curvature = 0.5\n\
        [fixed]\nreduced_volume = 0.9\nforce = 0.0\n[shape]\nsymmetry = \"none\"\n";

    /// `x` with every node's `gamma` and `psi_s` moved far (four and one and a half times
    /// larger in magnitude).
    fn inflated(problem: &ShootingProblem, x: &DVector<f64>) -> DVector<f64> {
        let mut point = problem.layout.decode(x);
        for node in point.nodes.iter_mut().flatten() {
            node[crate::model::idx::GAMMA] *= 4.0;
            node[crate::model::idx::PSI_S] *= 1.5;
        }
        problem.layout.encode(&point)
    }

    #[test]
    fn scales_are_set_by_the_first_evaluation_and_then_frozen() {
        let (problem, x) = problem_and_start(&run(PROLATE));
        assert_eq!(problem.scales(), None);
        // A point that cannot be evaluated sets nothing.
        let mut bad = x.clone();
        bad[problem.layout.column(Unknown::Length).unwrap()] = -1.0;
        assert!(matches!(
            problem.evaluate(&bad, false),
            Err(ShootingError::InvalidPoint(_))
        ));
        assert_eq!(problem.scales(), None);

        let first = problem.evaluate(&x, false).unwrap();
        let point = problem.layout.decode(&x);
        let scales = residual::component_scales(&point, &first.chains);
        assert_eq!(problem.scales(), Some(scales));

        // Elsewhere the scales would be different, but the problem keeps the first ones,
        // and its residual is assembled with them.
        let y = inflated(&problem, &x);
        let second = problem.evaluate(&y, true).unwrap();
        let moved = problem.layout.decode(&y);
        let would_be = residual::component_scales(&moved, &second.chains);
        assert!(would_be[crate::model::idx::GAMMA] > scales[crate::model::idx::GAMMA] + 1.0);
        assert_eq!(problem.scales(), Some(scales));
        let (expected, _) =
            residual::assemble(&problem.layout, &moved, &second.chains, &scales, false);
        assert_eq!(second.residual, expected);
        // Going back to the first point reproduces the first residual exactly.
        assert_eq!(
            problem.evaluate(&x, false).unwrap().residual,
            first.residual
        );
    }

    #[test]
    fn set_scales_is_honoured_before_and_after_the_first_evaluation() {
        let (problem, x) = problem_and_start(&run(PROLATE));
        let point = problem.layout.decode(&x);
        let chosen = [2.0, 4.0, 8.0, 16.0];
        problem.set_scales(chosen);
        assert_eq!(problem.scales(), Some(chosen));
        let e = problem.evaluate(&x, false).unwrap();
        assert_eq!(
            problem.scales(),
            Some(chosen),
            "the first evaluation keeps them"
        );
        let (expected, _) = residual::assemble(&problem.layout, &point, &e.chains, &chosen, false);
        assert_eq!(e.residual, expected);
        // The natural scales give a different residual: the choice is really used.
        let natural = residual::component_scales(&point, &e.chains);
        let (unscaled, _) = residual::assemble(&problem.layout, &point, &e.chains, &natural, false);
        assert!((&unscaled - &e.residual).amax() > 1e-6);
        // Replacing frozen scales works too.
        problem.set_scales(natural);
        assert_eq!(problem.evaluate(&x, false).unwrap().residual, unscaled);
    }

    #[test]
    fn operator_residual_is_the_residual_of_the_linearization() {
        for toml in [PROLATE, SPINDLE, WHOLE] {
            let (problem, x) = problem_and_start(&run(toml));
            let n = problem.layout.dimension();
            let before = problem.work();
            let residual = problem.apply(&x).unwrap();
            let lin = problem.jacobian(&x).unwrap();
            let work = problem.work();
            assert_eq!(work.residuals, before.residuals + 1);
            assert_eq!(work.linearizations, before.linearizations + 1);
            assert!(work.rhs_evaluations > before.rhs_evaluations);
            assert_eq!(residual.len(), n);
            assert_eq!(lin.residual.len(), n);
            assert_eq!(lin.jacobian.shape(), (n, n));
            // Away from the root (a spheroid or single-shooting start), so the comparison is
            // not between two zeros.
            assert!(residual.amax() > 1e-4, "{toml}: {:e}", residual.amax());
            // The linearised shots integrate the state together with its sensitivities,
            // whose error control takes other steps: the two residuals are the same function
            // to the integrator tolerance (1e-11 here) times the growth over a segment and
            // the 1 / scale of the rows (at most one): below 1e-11 is seen, 1e-10 bounds it.
            let gap = (&lin.residual - &residual).amax();
            assert!(gap < 10.0 * problem.finest(), "{toml}: gap {gap:e}");
            // Each is reproducible: the same kind of evaluation gives the same bits.
            assert_eq!(problem.apply(&x).unwrap(), residual);
            assert_eq!(problem.evaluate(&x, true).unwrap().residual, lin.residual);
        }
    }

    #[test]
    fn converged_point_meets_the_tolerance_through_the_operator() {
        // A fresh problem with the solve's row scales (from its start) reproduces the
        // converged residual: below the tolerance, through `apply` and `jacobian` alike (the
        // latter to the tolerance plus the gap of the test above).
        let run = run(PROLATE);
        let report = crate::solve::solve(&run);
        assert!(report.converged, "{:?}", report.stop);
        let (problem, x0) = problem_and_start(&run);
        problem.evaluate(&x0, false).unwrap();
        let x = &report.unknowns;
        let tolerance = run.solver.tolerance;
        assert!(problem.apply(x).unwrap().amax() <= tolerance);
        assert!(problem.jacobian(x).unwrap().residual.amax() <= 2.0 * tolerance);
        // The start is far from it.
        assert!(problem.apply(&x0).unwrap().amax() > 1e3 * tolerance);
    }

    #[test]
    fn accuracy_never_goes_finer_than_the_finest() {
        let run = run(PROLATE);
        let (problem, x) = problem_and_start(&run);
        let finest = problem.finest();
        assert_eq!(finest, run.solver.integrator().rtol);
        for (asked, used) in [
            (0.0, finest),
            (1e-30, finest),
            (0.1 * finest, finest),
            (f64::NAN, finest),
            (finest, finest),
            (1e-6, 1e-6),
        ] {
            problem.set_accuracy(asked);
            let settings = problem.current_integrator();
            assert_eq!(settings.rtol, used, "asked {asked:e}");
            assert!(settings.atol >= problem.integrator.atol && settings.atol >= used);
        }
        // Observable: below the finest the residual is the finest one to the last bit; a
        // coarse accuracy gives another residual, for less work.
        problem.set_accuracy(1e-20);
        let fine = problem.apply(&x).unwrap();
        let (fresh, _) = problem_and_start(&run);
        assert_eq!(fresh.apply(&x).unwrap(), fine);
        let spent = problem.work().rhs_evaluations;
        problem.set_accuracy(1e-5);
        let coarse = problem.apply(&x).unwrap();
        let coarse_cost = problem.work().rhs_evaluations - spent;
        assert_ne!(coarse, fine);
        assert!(coarse_cost < spent, "{coarse_cost} vs {spent}");
        // Recording always runs at the finest, whatever the accuracy in progress.
        let recorded = problem.record(&x).unwrap();
        let reference = fresh.record(&x).unwrap();
        assert_eq!(recorded.chains[0].path.s, reference.chains[0].path.s);
    }
}
