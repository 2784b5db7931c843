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
