//! One shape from a run description: build the shooting problem, start Newton from the guess,
//! and return a report. A solve never fails hard: non-convergence is a [`SolveReport`] with a
//! [`SolveStatus`] other than `Converged`, the residual and a hint.
//!
//! The steps are separate so that other jobs (a continuation, a check of another solver's
//! shape) can reuse them: [`prepare`] builds the layout, the problem and Newton's start (the
//! one place that does), [`newton`] runs the root finder, [`finish`] records the shape and
//! writes the report.
//!
//! # Free vesicles follow their family
//! A free vesicle (`reduced_volume` and `force = 0` fixed) has many stationary shapes at one
//! reduced volume, and the spheroid start finds the one of its [`Family`] only down to some
//! reduced volume: below `0.58` the prolate start lands on a dumbbell with inverted poles, below
//! `0.63` the oblate start fails. Without a `[guess]`, [`solve`] therefore solves at
//! [`family_anchor`] (or directly at the target, above it) and reaches lower targets by
//! continuation in the reduced volume along the family ([`crate::continuation`]), stopping
//! where the family ends by self-contact (the oblate discocyte's poles meet at `nu = 0.5027`;
//! the prolate thins into a tube and has no such end).
//!
//! # Fixed quantities beyond the start's reach
//! A scene fixing the reduced volume and a force, height, length, pressure or tension is
//! solved directly from the spheroid start, which converges only near the free shape (at
//! `nu = 0.9`: forces `-1` to `10`, `15` and `16`, not `12` nor `20`; heights `1.3` to
//! `4.3`, not `4.4`); where that fails and the start is spindle's own, [`solve`] walks that
//! quantity from its value on the free vesicle of the same reduced volume, through any folds
//! in it, which the report lists (`by_walk`).

use crate::continuation::fold::Monitored;
use crate::continuation::{self, BranchPoint, BranchStop, Observer};
use crate::guess::{StartScalars, start_length_and_tension, starting_point_from};
use crate::observables::{Shape, all_finite, shape};
use crate::root::{
    self, Counts, Equations, Linearization, NewtonOutcome, NewtonSettings, Start, StartJacobian,
    StopReason,
};
use crate::run::{
    Family, Guess, MAX_SEGMENTS, MIN_AUTO_SEGMENTS, PreviousShape, Run, auto_segments,
};
use crate::scene::{Parameter, Quantity};
use crate::shooting::{Layout, Linearized, Recorded, ShootingProblem, residual};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::sync::Arc;
use std::time::Instant;

/// The bound on the unknowns' relative error above which a solve's result is not trusted:
/// `condition * tolerance` above it is reported as ill-conditioned (a warning), and an error
/// estimate above it ends the solve as [`SolveStatus::ErrorUntrusted`] (not converged).
/// (A bound: the error itself is usually far smaller. Table 1 row a, a tether with condition
/// `2e7` at tolerance `1e-10`, agrees with independent re-solves to `2e-11`.)
pub const UNTRUSTED_ERROR: f64 = 1e-2;

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// Newton met the tolerance and the shape was recorded.
    Converged,
    /// The iteration limit was reached first.
    MaxIterations,
    /// No damped Newton step reduced the residual.
    LineSearchFailed,
    /// The Jacobian could not be factorised.
    SingularJacobian,
    /// The residual stopped decreasing ([`StopReason::Stagnated`]).
    Stagnated,
    /// The starting point could not be integrated.
    StartFailed,
    /// Newton converged, but the pole series is not accurate to the tolerance at the offset
    /// used (a fixed `pole_offset` too large for the series order).
    PoleSeriesInaccurate,
    /// Newton converged, but the shape could not be integrated again for output (or gave a
    /// non-finite number).
    RecordFailed,
    /// Newton met the tolerance, but the error estimate ([`crate::accuracy`]) puts the
    /// unknowns' relative error above [`UNTRUSTED_ERROR`]: the fixed quantities hardly
    /// determine the shape (a reduced volume within rounding of the sphere's, say).
    ErrorUntrusted,
    /// The continuation that was to reach the scene (along the family from its anchor, from
    /// `guess.continue_from`, or from the free vesicle's value where the direct solve failed)
    /// did not get there: the branch ended by self-contact, or a step failed.
    FamilyNotReached,
}

impl SolveStatus {
    /// A short explanation for users.
    pub fn describe(self) -> &'static str {
        match self {
            SolveStatus::Converged => "converged",
            SolveStatus::MaxIterations => StopReason::MaxIterations.describe(),
            SolveStatus::LineSearchFailed => StopReason::LineSearchFailed.describe(),
            SolveStatus::SingularJacobian => StopReason::SingularJacobian.describe(),
            SolveStatus::Stagnated => StopReason::Stagnated.describe(),
            SolveStatus::StartFailed => StopReason::StartFailed.describe(),
            SolveStatus::PoleSeriesInaccurate => {
                "the pole series is not accurate to the tolerance at the pole offset"
            }
            SolveStatus::RecordFailed => "the converged shape could not be integrated for output",
            SolveStatus::ErrorUntrusted => {
                "the residual met the tolerance, but the shape's estimated error exceeds 1e-2"
            }
            SolveStatus::FamilyNotReached => "the continuation did not reach the scene",
        }
    }
}

impl From<&StopReason> for SolveStatus {
    fn from(stop: &StopReason) -> Self {
        match stop {
            StopReason::Converged => SolveStatus::Converged,
            StopReason::MaxIterations => SolveStatus::MaxIterations,
            StopReason::LineSearchFailed => SolveStatus::LineSearchFailed,
            StopReason::SingularJacobian => SolveStatus::SingularJacobian,
            StopReason::Stagnated => SolveStatus::Stagnated,
            StopReason::StartFailed => SolveStatus::StartFailed,
        }
    }
}

/// The outcome of a solve.
#[derive(Clone, Debug)]
pub struct SolveReport {
    /// How it ended; [`Self::converged`] is `status == Converged`, and only then is there a
    /// [`Self::converged_shape`].
    pub status: SolveStatus,
    /// Shooting segments per chain.
    pub segments: usize,
    /// Continuation steps before the last solve, of every walk on the way (a walk's start
    /// may itself be reached by one: a free vesicle below its family's anchor pulled by a
    /// force); 0 for a direct solve. The steps whose end a walk kept: the step that crossed
    /// the run's value, whose end the landing on it replaced, is not among them.
    pub continuation_steps: usize,
    /// The parameter the last continuation to the scene walked in, also when it did not
    /// arrive (`None` for a direct solve).
    pub continuation_parameter: Option<Parameter>,
    /// Its values at the folds in it that the walk passed, in order (empty for a direct
    /// solve and a walk without one). Between two consecutive folds the branch meets a value
    /// more than once; the scene's shape is the walk's first landing on its value.
    pub continuation_folds: Vec<f64>,
    /// Newton iterations.
    pub iterations: u64,
    /// `max |F_i|` at Newton's last iterate (infinite if the start could not be integrated).
    /// When the error estimate moved the unknowns by the refined problem's Newton step (an
    /// estimate above [`crate::accuracy::HELD_SHARE`] of the tolerance but small enough for
    /// its linear model, [`crate::accuracy::hold_recorded`]) it is the residual before that
    /// step.
    pub residual: f64,
    /// Right-hand-side evaluations, all shots included.
    pub rhs_evaluations: u64,
    /// Residual-only evaluations.
    pub residual_evaluations: u64,
    /// Residual-and-Jacobian evaluations.
    pub jacobian_evaluations: u64,
    /// Wall-clock time of the solve.
    pub wall_seconds: f64,
    /// Damping factor of each accepted Newton step.
    pub dampings: Vec<f64>,
    /// `max |F_i|` at the start and after each accepted step.
    pub residual_history: Vec<f64>,
    /// The shape at the last iterate, if it could be integrated.
    pub shape: Option<Shape>,
    /// The last iterate.
    pub unknowns: DVector<f64>,
    /// A hint for users when not converged.
    pub hint: Option<String>,
    /// The estimated 1-norm condition number of the last Jacobian of the (row-scaled) shooting
    /// system ([`crate::root::condition_estimate`]): a residual `r` bounds the relative error
    /// of the unknowns by about `condition * r`. `None` without a Jacobian.
    pub jacobian_condition: Option<f64>,
    /// The estimated relative error of the converged unknowns, from one evaluation of the
    /// residual ten times more accurate ([`crate::accuracy`]); after the estimate's own Newton
    /// step was taken (see [`Self::residual`]), that estimate's model of the corrected point's
    /// error (a tenth of it, plus its square). `None` unless converged or
    /// [`SolveStatus::ErrorUntrusted`].
    pub error_estimate: Option<f64>,
    /// The converged unknowns with the last Jacobian, on the solve's mesh: a start for the
    /// next point of a family ([`Self::as_previous`]). `None` unless converged (and for a
    /// system with a continuation parameter).
    pub linearized: Option<Arc<Linearized>>,
}

impl SolveReport {
    /// Whether the condition number is so large that the tolerance does not bound the
    /// shape's error: `condition * tolerance` above [`UNTRUSTED_ERROR`].
    pub fn ill_conditioned(&self, tolerance: f64) -> bool {
        self.jacobian_condition
            .is_some_and(|c| c * tolerance > UNTRUSTED_ERROR)
    }

    /// The evaluations the solve made.
    pub fn counts(&self) -> Counts {
        Counts {
            residuals: self.residual_evaluations,
            linearizations: self.jacobian_evaluations,
            work: self.rhs_evaluations,
        }
    }

    /// Counts `counts` in (the work of an attempt made on the way to this report).
    pub fn add_counts(&mut self, counts: Counts) {
        self.residual_evaluations += counts.residuals;
        self.jacobian_evaluations += counts.linearizations;
        self.rhs_evaluations += counts.work;
    }

    /// Whether the solve converged (and recorded its shape).
    pub fn converged(&self) -> bool {
        self.status == SolveStatus::Converged
    }

    /// The shape, if the solve converged.
    pub fn converged_shape(&self) -> Option<&Shape> {
        self.shape.as_ref().filter(|_| self.converged())
    }

    /// The converged solve as a Newton start for a scene nearby (the next point of a family):
    /// [`crate::guess::previous_from_shape`] with the solve's unknowns and last Jacobian
    /// ([`Self::linearized`]), so that a scene on the same mesh starts from the very point and
    /// takes no linearization to get going. `c0` is the shape's spontaneous curvature; `None`
    /// if the solve did not converge.
    pub fn as_previous(&self, c0: f64) -> Option<PreviousShape> {
        Some(PreviousShape {
            linearized: self.linearized.clone(),
            ..crate::guess::previous_from_shape(self.converged_shape()?, c0)
        })
    }
}

/// The shooting problem of a run and Newton's start on it.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The problem, with the row scales of the start.
    pub problem: ShootingProblem,
    /// The start, with its linearization when it could be integrated.
    pub start: Start,
    /// The evaluations that took.
    pub counts: Counts,
}

impl Equations for ShootingProblem {
    fn finest(&self) -> f64 {
        self.integrator.rtol
    }

    fn residual(&self, x: &DVector<f64>, accuracy: f64) -> Result<(DVector<f64>, u64), String> {
        self.evaluate(x, accuracy, false)
            .map(|e| (e.residual, e.rhs_evaluations))
            .map_err(|e| e.to_string())
    }

    /// Below `1e-2` [`JACOBIAN_ACCURACY`] (`1e-6`), the Jacobian from the variational
    /// equations integrated to [`JACOBIAN_ACCURACY`] and the residual from a plain integration
    /// to `accuracy`: the two cost less than the variational equations integrated to
    /// `accuracy` (on the default shape, counted in right-hand sides at about 2.3k and 0.45k
    /// instructions each: 496k against 717k at `1e-10`, 452k against 466k at `1e-8`).
    fn linearize(&self, x: &DVector<f64>, accuracy: f64) -> Result<(Linearization, u64), String> {
        let coarse = jacobian_accuracy(accuracy);
        let e = self.evaluate(x, coarse, true).map_err(|e| e.to_string())?;
        let mut work = e.rhs_evaluations;
        let residual = if coarse > accuracy {
            let (residual, n) = self.residual(x, accuracy)?;
            work += n;
            residual
        } else {
            e.residual
        };
        let linearization = Linearization {
            residual,
            jacobian: e.jacobian.expect("asked for"),
        };
        Ok((linearization, work))
    }

    /// The variational equations alone, to [`JACOBIAN_ACCURACY`] below `1e-6` as in
    /// [`Self::linearize`]: the residual, known already, is not integrated again.
    fn jacobian(&self, x: &DVector<f64>, accuracy: f64) -> Result<(DMatrix<f64>, u64), String> {
        let e = self
            .evaluate(x, jacobian_accuracy(accuracy), true)
            .map_err(|e| e.to_string())?;
        Ok((e.jacobian.expect("asked for"), e.rhs_evaluations))
    }
}

/// The accuracy a solve's Jacobian is integrated to when its residual is asked for to
/// `accuracy`: [`JACOBIAN_ACCURACY`] below `1e-2` of it, `accuracy` itself above.
fn jacobian_accuracy(accuracy: f64) -> f64 {
    if accuracy <= 1e-2 * JACOBIAN_ACCURACY {
        JACOBIAN_ACCURACY
    } else {
        accuracy
    }
}

/// The accuracy a solve's Jacobians are integrated to when Newton asks for a much finer
/// residual ([`ShootingProblem`]'s `linearize`). On the default shape
/// (`cargo run --release --example jacobian_accuracy`) the Jacobian at `1e-4` is within
/// `||J^-1 dJ|| = 2e-5` of the one at `1e-13` on eight segments and `3e-3` on two (at
/// `1e-6`: `2.6e-6` and `6.7e-5`), so a Newton step with it contracts by that factor besides
/// the quadratic term ([`JACOBIAN_CONTRACTION`]); every residual is still evaluated at the
/// accuracy Newton asks for, so the root is the same. On two segments it took 87 right-hand
/// sides of the variational system against 111 at `1e-6` when it was chosen (the default
/// solve: 1.40M instructions against 1.45M); with the state's error alone controlled
/// ([`crate::integrate::shoot_variational`]) 64 against 88, and the contraction `2.6e-3`.
pub const JACOBIAN_ACCURACY: f64 = 1e-4;

/// The strongest contraction a Newton step with a Jacobian at [`JACOBIAN_ACCURACY`] is
/// predicted to make ([`NewtonSettings::contraction_floor`]): `||J^-1 dJ||` of such a
/// Jacobian on the default shape's two segments, `3e-3` (`examples/jacobian_accuracy.rs`). A
/// Broyden step of the previous-point solve contracted by `3e-4` once and by `2e-3` right
/// after: without the floor its final evaluation was predicted a step early and missed.
pub const JACOBIAN_CONTRACTION: f64 = 3e-3;

/// The share of the tolerance a solve's next-to-last trial is evaluated to
/// ([`NewtonSettings::last_step_share`]): the trial's residual only sets the last step, and
/// that step's landing point is evaluated again (on the refined problem, `Solving`) and
/// estimated, so its evaluation error need only stay below the tolerance, not a hundredth
/// of the residual the step will reach. An evaluation at accuracy `a` is off by about
/// `0.3 a` on the free prolate (its error at tolerance `1e-9`, integrated to `1e-10`, is
/// `3.4e-11`). In `spindle bench` (against `0`, the schedule alone): the default solve 1205
/// right-hand sides to 1134 (0.834M instructions to 0.811M), its error `3.5e-12` to
/// `4.7e-11` (estimated `4.6e-11`), within a factor of ten of its tolerance where it was 28
/// times below; single solves from `1e-6` to `1e-12` 2 % to 11 % cheaper, none dearer; 27
/// of the 63 errors within a factor of ten of their tolerance instead of 21, none above it.
/// The walks' correctors keep their own settings (0), but a walk starts from a solve, and
/// its step control is sensitive to its start at the rounding level: the Table 1 walk took
/// another path from its start converged to another residual within the tolerance (1.660G
/// instructions instead of 1.567G, the same rows and folds), as it does from a start moved
/// by rounding alone.
pub const LAST_STEP_SHARE: f64 = 1.0;

/// What a linearization of the shooting system costs in residual evaluations, for Newton's
/// choice between a fresh Jacobian and more Broyden steps
/// ([`NewtonSettings::jacobian_cost`]). Measured with callgrind on the default shape
/// (`profile_solve jacobian N` and `profile_solve residual N`, with `1e-6` as a third argument
/// for the coarse figures): on 8 segments 814k instructions against 136k at the finest
/// accuracy (`1e-11`), 584k against 106k at `1e-6`; about six for both. After the cuts that
/// followed (the log-free pole series, the Jacobian without the `eta` column) 727k against
/// 109k and 512k against 79k, 6.7 and 6.5. On the two segments the default solve now
/// converges on, 228k against 37k at `1e-6` (6.1), and at the finest 592k against 98k, or
/// 326k with the Jacobian at [`JACOBIAN_ACCURACY`] (3.3). Six until the Jacobian was
/// integrated at `1e-4` with the state's error alone controlled
/// ([`crate::integrate::shoot_variational`]): now (`SEGS=2` and `SEGS=8 profile_solve
/// jacobian N 1e-4` against `profile_solve residual N`) 136k against 100k at the finest on two
/// segments (1.35) and 303k against 107k on eight (2.83). Two, between them: the default solve
/// takes a third Jacobian at `5.7e-5` and two steps to `1.6e-13` instead of four Broyden steps
/// to `1.2e-11` (1.127M instructions instead of 1.173M; the last of those steps is now the
/// final evaluation, `Solving`).
pub const JACOBIAN_COST: f64 = 2.0;

/// Newton's settings for a run: damped Newton to the run's tolerance, with Broyden steps
/// between exact Jacobians (`chord_contraction = 0.05`, and a Jacobian only when it can pay
/// for itself, [`JACOBIAN_COST`]; [`crate::root::newton`] says what they save and why they are
/// as safe as a Jacobian at every step).
pub fn newton_settings(run: &Run) -> NewtonSettings {
    NewtonSettings {
        chord_contraction: 0.05,
        broyden: true,
        jacobian_cost: JACOBIAN_COST,
        contraction_floor: JACOBIAN_CONTRACTION,
        last_step_share: LAST_STEP_SHARE,
        ..NewtonSettings::with_tolerance(run.solver.tolerance)
    }
}

/// Builds a run's layout, shooting problem and starting point, the one place this is done.
///
/// The row scales are those of the start ([`residual::component_scales`] over its nodes and
/// segment ends), from one integration at Newton's coarsest accuracy with the Jacobian, which
/// is handed to Newton as its first linearization; a start that cannot be integrated keeps
/// the scales of its nodes, and Newton reports why it failed.
pub fn prepare(run: &Run) -> Prepared {
    if let Some(prepared) = prepare_nearby(run) {
        return prepared;
    }
    prepare_from(run, StartScalars::of(run))
}

/// [`prepare`]'s start from the run's scalars, worked out already.
fn prepare_from(run: &Run, scalars: StartScalars) -> Prepared {
    let (length, tension) = scalars.length_and_tension();
    let problem = problem_for(run, run.solver.segments_for(length, tension));
    let start = starting_point_from(scalars, run, &problem.layout, &problem);
    let x = problem.layout.encode(&start);
    prepare_at(problem, x, SPHEROID_START_ACCURACY)
}

/// The accuracy a start from spindle's own spheroid (or a guess's scalars) is linearized to:
/// coarser than Newton's coarsest, as such a start is far from the root (the default's
/// residual is `0.3`), and a Jacobian at `1e-4` is within `||J^-1 dJ|| = 3e-3` of the exact
/// one on the default shape's two segments (`examples/jacobian_accuracy.rs`): the default
/// solve costs 1.25M instructions instead of 1.32M at `1e-6`. (Newton's coarsest itself at
/// `1e-4` lost the onset of the map's `nu0 = 0.46` branch at tolerance `1e-12`.)
pub const SPHEROID_START_ACCURACY: f64 = 1e-4;

/// [`prepare`] from the previous point of a family with its Jacobian
/// ([`SolveReport::as_previous`]): the problem on the previous solve's mesh and row scales,
/// its converged unknowns as the start and its last Jacobian as Newton's, so that Newton's
/// first step is the tangent predictor's and no linearization is made before it. `None`
/// (the start is built as usual, from the previous contour) unless the run starts from such a
/// point as it is ([`Guess::from_previous`], no starting value changed), on the same unknowns
/// and rows, and on the same segments (or leaves them to spindle).
fn prepare_nearby(run: &Run) -> Option<Prepared> {
    let previous = run.guess.previous.as_ref()?;
    let linearized = previous.linearized.as_ref()?;
    // The guess must be the previous shape's and nothing else. Compared without the shape
    // itself (the same `Arc` on both sides): its deep comparison, samples and Jacobian, cost
    // 33k instructions, 2 % of the solve.
    let bare = |guess: &Guess| Guess {
        previous: None,
        ..guess.clone()
    };
    if bare(&run.guess) != bare(&Guess::from_previous(previous.clone()))
        || run
            .solver
            .segments
            .is_some_and(|n| n != linearized.layout.segments)
    {
        return None;
    }
    let problem = problem_for(run, linearized.layout.segments);
    if !problem.layout.same_mesh(&linearized.layout)
        || linearized.x.len() != problem.layout.dimension()
    {
        return None;
    }
    // Segments left to spindle follow the start's length and tension (`auto_segments`), as
    // `prepare` chooses them: a family whose tension grows is carried to a finer mesh, not
    // kept on the first point's.
    if run.solver.segments.is_none() {
        let start = problem.layout.decode(&linearized.x);
        let tension = crate::guess::shooting_tension(&start.params);
        if !auto_mesh(linearized.layout.segments, start.length, tension) {
            return None;
        }
    }
    let problem = problem.with_scales(linearized.scales);
    // Where only a target moved, the previous solve's chains give the residual at its
    // unknowns (the first of about six residuals this solve needs): bit for bit an
    // evaluation's when they were integrated on this problem, ten times more accurate when
    // they are the error estimate's recording, on the refined problem.
    let residual = linearized.known.as_ref().and_then(|known| {
        problem
            .residual_known(&linearized.x, known)
            .or_else(|| crate::accuracy::refined(&problem).residual_known(&linearized.x, known))
    });
    Some(Prepared {
        problem,
        start: Start {
            x: linearized.x.clone(),
            jacobian: Some(StartJacobian::Nearby {
                jacobian: linearized.jacobian.clone(),
                factors: linearized.factors.clone(),
                residual,
            }),
        },
        counts: Counts::default(),
    })
}

/// The shooting problem of a run's scene and settings with `segments` segments per chain
/// (unit row scales).
pub fn problem_for(run: &Run, segments: usize) -> ShootingProblem {
    ShootingProblem::new(
        Layout::new(&run.scene, segments),
        run.solver.offset(),
        run.solver.integrator(),
    )
}

/// [`prepare`] for a problem and a start given: the row scales of `x`, and its linearization
/// at `accuracy`.
pub fn prepare_at(problem: ShootingProblem, x: DVector<f64>, accuracy: f64) -> Prepared {
    let unusable = |problem: ShootingProblem, x: DVector<f64>, counts: Counts| {
        let scales = residual::component_scales(&problem.layout.decode(&x), &[]);
        Prepared {
            problem: problem.with_scales(scales),
            start: Start::at(x),
            counts,
        }
    };
    let mut counts = Counts {
        linearizations: 1,
        ..Counts::default()
    };
    let integrated = match problem.integrate(&x, accuracy, true) {
        Ok(integrated) => integrated,
        Err(_) => return unusable(problem, x, counts),
    };
    counts.work += integrated.rhs_evaluations;
    let scales = residual::component_scales(&integrated.point, &integrated.chains);
    let problem = problem.with_scales(scales);
    let (residual, jacobian) = problem.assemble(&integrated);
    let linearization = Linearization {
        residual,
        jacobian: jacobian.expect("integrated with derivatives"),
    };
    let start = Start {
        x,
        jacobian: Some(StartJacobian::AtStart(linearization, accuracy)),
    };
    Prepared {
        problem,
        start,
        counts,
    }
}

/// Runs Newton on a prepared problem.
pub fn newton(run: &Run, prepared: &Prepared) -> NewtonOutcome {
    newton_recorded(prepared, newton_settings(run), run.solver.max_iterations).0
}

/// [`newton`] with its settings and iteration limit, and the refined problem's recording of
/// the trial Newton evaluated last as its final one, if any ([`Solving`]).
fn newton_recorded(
    prepared: &Prepared,
    settings: NewtonSettings,
    max_iterations: u64,
) -> (NewtonOutcome, Option<(DVector<f64>, Recorded)>) {
    let solving = Solving {
        problem: &prepared.problem,
        last: std::cell::RefCell::new(None),
    };
    let outcome = root::solve(&solving, prepared.start.clone(), settings, max_iterations);
    (outcome, solving.last.into_inner())
}

/// A solve's shooting system as Newton sees it: the problem's own evaluations, except that a
/// trial Newton predicts to be its last is evaluated on the refined problem
/// ([`crate::accuracy::refined`]) and recorded, as the error estimate would evaluate it next:
/// when the trial converges, the estimate takes that recording (and the output is it) and the
/// solve saves the last residual at the finest accuracy (the default solve: 1484 right-hand
/// sides to 1205). A trial that does not converge costs its final evaluation (374 right-hand
/// sides there) on top of the residual Newton goes on with ([`crate::root::newton`]).
struct Solving<'a> {
    problem: &'a ShootingProblem,
    /// The last final evaluation: its unknowns and recording.
    last: std::cell::RefCell<Option<(DVector<f64>, Recorded)>>,
}

impl Equations for Solving<'_> {
    fn finest(&self) -> f64 {
        self.problem.finest()
    }
    fn residual(&self, x: &DVector<f64>, accuracy: f64) -> Result<(DVector<f64>, u64), String> {
        self.problem.residual(x, accuracy)
    }
    fn linearize(&self, x: &DVector<f64>, accuracy: f64) -> Result<(Linearization, u64), String> {
        self.problem.linearize(x, accuracy)
    }
    fn jacobian(&self, x: &DVector<f64>, accuracy: f64) -> Result<(DMatrix<f64>, u64), String> {
        self.problem.jacobian(x, accuracy)
    }
    fn final_residual(&self, x: &DVector<f64>) -> Result<(DVector<f64>, u64), String> {
        let fine = crate::accuracy::refined(self.problem);
        let recorded = fine.record(x).map_err(|e| e.to_string())?;
        let residual = fine.residual_of(&recorded);
        let work = recorded.rhs_evaluations();
        *self.last.borrow_mut() = Some((x.clone(), recorded));
        Ok((residual, work))
    }
}

/// Records the shape at Newton's last iterate and writes the report; `counts` are the
/// evaluations made to get there (Newton's, and any before it), `started` when the solve
/// began.
pub fn finish(
    run: &Run,
    problem: &ShootingProblem,
    outcome: NewtonOutcome,
    counts: Counts,
    started: Instant,
) -> SolveReport {
    finish_recorded(run, problem, (outcome, None), counts, started)
}

/// [`finish`] with Newton's final evaluation, if it made one ([`Solving`]).
fn finish_recorded(
    run: &Run,
    problem: &ShootingProblem,
    (outcome, last): (NewtonOutcome, Option<(DVector<f64>, Recorded)>),
    mut counts: Counts,
    started: Instant,
) -> SolveReport {
    let held = crate::accuracy::hold_recorded(
        run.solver.tolerance,
        problem,
        outcome,
        (newton_settings(run), run.solver.max_iterations),
        last,
    );
    counts += held.counts;
    let (problem, outcome) = (&held.problem, held.outcome);
    // The error estimate recorded the shape at the last iterate, unless it moved it. (That
    // recording is the refined problem's; one made here is this problem's own integration,
    // which the next point of a family can take its first residual from.)
    let (recorded, record_work, own) = match held.recorded {
        Some(recorded) => (Ok(recorded), 0, false),
        None => {
            let recorded = problem.record(&outcome.x);
            let work = recorded.as_ref().map_or(0, Recorded::rhs_evaluations);
            (recorded, work, true)
        }
    };
    // The chains of the output's recording, for the next point of a family: this problem's
    // own, or the refined problem's the estimate recorded on (a residual that much more
    // accurate, which the next point takes as its start's: `prepare_nearby`).
    let known = recorded.as_ref().ok().map(|r| {
        if own {
            problem.known(r)
        } else {
            crate::accuracy::refined(problem).known(r)
        }
    });
    let shape = recorded
        .ok()
        .map(|r| shape(&r, problem.layout.symmetry, run.solver.tolerance))
        .filter(all_finite);
    let mut status = SolveStatus::from(&outcome.stop);
    if status == SolveStatus::Converged {
        status = match &shape {
            None => SolveStatus::RecordFailed,
            // A converged residual means nothing if the series the shots start from is off.
            Some(s) if s.observables.pole_truncation > run.solver.tolerance => {
                SolveStatus::PoleSeriesInaccurate
            }
            // Nor one whose estimate finds the unknowns undetermined.
            Some(_)
                if held
                    .estimate
                    .is_some_and(|e| e.is_nan() || e > UNTRUSTED_ERROR) =>
            {
                SolveStatus::ErrorUntrusted
            }
            Some(_) => SolveStatus::Converged,
        };
    }
    let truncation = shape
        .as_ref()
        .map(|s| (s.observables.pole_offset, s.observables.pole_truncation));
    let hint = (status != SolveStatus::Converged).then(|| {
        hint(
            status,
            outcome.residual,
            outcome.last_failure.as_deref(),
            truncation,
            run,
            problem.layout.segments,
        )
    });
    let jacobian_condition = outcome.jacobian.as_ref().and_then(|j| match &held.factors {
        Some(factors) => crate::root::condition_estimate_factored(j, factors),
        None => crate::root::condition_estimate(j),
    });
    let linearized = outcome
        .jacobian
        .as_ref()
        .filter(|_| status == SolveStatus::Converged && problem.layout.parameter.is_none())
        .map(|jacobian| {
            Arc::new(Linearized {
                layout: problem.layout.clone(),
                scales: problem.scales,
                x: outcome.x.clone(),
                jacobian: jacobian.clone(),
                factors: held.factors.clone(),
                known,
            })
        });
    SolveReport {
        linearized,
        jacobian_condition,
        error_estimate: held
            .estimate
            .filter(|_| matches!(status, SolveStatus::Converged | SolveStatus::ErrorUntrusted)),
        status,
        segments: problem.layout.segments,
        continuation_steps: 0,
        continuation_parameter: None,
        continuation_folds: Vec::new(),
        iterations: outcome.iterations,
        residual: outcome.residual,
        rhs_evaluations: counts.work + record_work,
        residual_evaluations: counts.residuals,
        jacobian_evaluations: counts.linearizations,
        wall_seconds: started.elapsed().as_secs_f64(),
        dampings: outcome.dampings,
        residual_history: outcome.residual_history,
        shape,
        unknowns: outcome.x,
        hint,
    }
}

/// Solves one shape.
pub fn solve(run: &Run) -> SolveReport {
    let started = Instant::now();
    match continuation_start(run) {
        Some((start, parameter, what)) => by_continuation(run, &start, (parameter, &what), started),
        None => {
            let direct = solve_direct(run, started);
            match walk_start(run, &direct) {
                None => direct,
                Some(Walk::Ready(walk)) => by_walk(run, walk, direct, started),
                Some(Walk::FreeFailed(mut free, parameter)) => {
                    let why = format!(
                        "the walk from the free vesicle could not start: its solve did not converge: {}",
                        free.hint.as_deref().unwrap_or(free.status.describe())
                    );
                    // The walk to the scene never began: its parameter, and no folds of its
                    // own (the free solve's steps and work are counted: they were made).
                    free.continuation_parameter = Some(parameter);
                    free.continuation_folds.clear();
                    walk_failed(direct, free, why, started)
                }
            }
        }
    }
}

/// A walk to a scene whose direct solve failed (`walk_start`).
// Made once per solve that fails and moved once: its variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Walk {
    /// Its start.
    Ready(WalkStart),
    /// The free vesicle whose value it was to start from did not converge (its report), and
    /// the quantity the walk was to follow.
    FreeFailed(SolveReport, Parameter),
}

/// Where a walk to a scene whose direct solve failed starts.
struct WalkStart {
    /// The run to solve first: the scene with `parameter` at its free value.
    start: Run,
    /// The fixed quantity walked.
    parameter: Parameter,
    /// How messages name the walk.
    what: String,
    /// What finding the free value took (a solve of the free vesicle), if anything.
    counts: Counts,
}

/// For a scene that spindle starts itself (no `[guess]`), fixing the reduced volume and one
/// other quantity, whose direct solve Newton could not finish: the walk to it in that
/// quantity from its value on the free vesicle of the same reduced volume (`by_walk`).
///
/// For a pole force that value is zero, and the start is the free scene itself (solved as any
/// run is: for a free vesicle below its family's anchor, along the family). For a height,
/// length, pressure or tension, the free vesicle is solved first (to the path's tolerance,
/// `on_the_way`) and the scene with its value starts from its shape
/// (`guess::Guess::from_previous`), which solves it at once.
///
/// Every Newton failure of the direct solve sets it off, the iteration limit among them (the
/// direct solve of height `4.4` at `nu = 0.9` reaches the default 60 iterations; a limit the
/// config lowers counts alike). Not within `1e-3` of the sphere's reduced volume, which
/// leaves a pole force or a stretched height almost no room (the direct solve's hint says
/// so): there the walk is futile and slow (a force of 5 at `nu = 1 - 1e-10` on 64 segments:
/// 251 steps and 43 s to fail at `force = -0.23`).
fn walk_start(run: &Run, direct: &SolveReport) -> Option<Walk> {
    let newton_failed = matches!(
        direct.status,
        SolveStatus::MaxIterations
            | SolveStatus::LineSearchFailed
            | SolveStatus::SingularJacobian
            | SolveStatus::Stagnated
            | SolveStatus::StartFailed
    );
    if !newton_failed || !run.guess.is_default() || near_sphere(run).is_some() {
        return None;
    }
    let nu = run.scene.get(Quantity::ReducedVolume)?;
    let (q, value) = run
        .scene
        .fixed()
        .iter()
        .copied()
        .find(|&(q, _)| q != Quantity::ReducedVolume)?;
    let parameter = Parameter::Fixed(q);
    if q == Quantity::Force {
        // The free scene itself: nothing to walk (and no walk from its own failure, which
        // would start where it failed).
        if value == 0.0 {
            return None;
        }
        let start = Run {
            scene: run.scene.with(parameter, 0.0).ok()?,
            ..run.clone()
        };
        let what =
            "the continuation in the force from force = 0 (the direct solve did not converge)";
        return Some(Walk::Ready(WalkStart {
            start,
            parameter,
            what: what.to_string(),
            counts: Counts::default(),
        }));
    }
    let free_scene = crate::scene::Scene::new(
        &[(Quantity::ReducedVolume, nu), (Quantity::Force, 0.0)],
        run.scene.c0,
        run.scene.symmetry,
    )
    .ok()?;
    let free = solve(&on_the_way(&Run {
        scene: free_scene,
        ..run.clone()
    }));
    let (Some(shape), Some(previous)) = (free.converged_shape(), free.as_previous(run.scene.c0))
    else {
        return Some(Walk::FreeFailed(free, parameter));
    };
    let from = shape.observables.value(q);
    let start = Run {
        scene: run.scene.with(parameter, from).ok()?,
        // A guess: the start's solve neither walks again nor takes spindle's own start.
        guess: Guess::from_previous(Arc::new(previous)),
        ..run.clone()
    };
    let what = format!(
        "the continuation in the {parameter} from the free vesicle's {parameter} = {from:.6} (the direct solve did not converge)"
    );
    Some(Walk::Ready(WalkStart {
        start,
        parameter,
        what,
        counts: free.counts(),
    }))
}

/// A scene reached from its free value (`walk_start`) after the direct solve `direct` from
/// spindle's own start failed: the start is solved, and its quantity followed to the run's
/// ([`by_continuation`]). The direct attempt's work and the free solve's are counted in, and
/// a failure is reported on the direct solve's last iterate, naming the walk's reason and
/// the direct solve's.
///
/// # The start's reach
/// The spheroid start is built for the scene (for a force, its tension and length from it,
/// [`crate::guess`]), but Newton from it converges only near the free shape, and not over a
/// range that depends on the reduced volume: at `nu = 0.9` for forces `-1` to `10` and at
/// `15` and `16`, not at `12`, `14`, `18`, `20` nor `-2` (at `0.8` not at `10`); for heights
/// `1.3` to `4.3`, not from `4.4` on. The walks reach them (`force = 20` in 89 steps, height
/// `6` in 124). Where both converge they agree to the tolerance (`force = 16`), and the walk
/// lands on the shape the other ensemble finds (`force = 12` on the fixed height's from its
/// own start at the same height, `tests/thermodynamics.rs`), so the direct solve, ten times
/// cheaper, is tried first.
///
/// The walk passes folds in the parameter, and lands on the first shape along the branch
/// with the run's value; the report lists the folds (`continuation_folds`). Pulling at
/// `nu = 0.95`, the force rises to a barrier at `17.57`, where the tether forms, dips to
/// `17.43` and rises again: `force = 25` is the tether past both folds, the one shape of the
/// walked branch there (between the two folds three of its shapes share a force). A push on the
/// prolate (`nu = 0.9`, `force = -2`) folds at `-1.836` and `4.059` first and lands past
/// both, on a shape of higher energy (2.27 against 1.19 at zero force); the message of a
/// walk that does not arrive says at how many folds it turned and how near it came. A pull
/// grows a tether whose radius falls as `1 / force`: beyond about `force = 102` at `nu = 0.9`
/// its shots need more than [`MAX_SEGMENTS`] segments, and the walk stops there, saying so.
fn by_walk(run: &Run, walk: WalkStart, direct: SolveReport, started: Instant) -> SolveReport {
    let (mut report, arrived) = walked_to(run, &walk.start, (walk.parameter, &walk.what), started);
    report.add_counts(walk.counts);
    // A walk that arrived reports the run's own solve from where it landed, also when that
    // solve did not converge (its status and hint say why: a pole series not accurate to the
    // tolerance, say), rather than a walk that did not arrive.
    if arrived {
        report.add_counts(direct.counts());
        return report;
    }
    let why = report.hint.clone().unwrap_or_else(|| "no details".into());
    walk_failed(direct, report, why, started)
}

/// The report of a scene whose direct solve (`direct`) failed and whose walk (`walked`, with
/// `why`; the free vesicle's solve when the walk could not start) did not reach it: the
/// direct solve's last iterate, as the run's own scene's, with the walk's steps and folds,
/// both attempts' work counted and both reasons.
fn walk_failed(
    direct: SolveReport,
    walked: SolveReport,
    why: String,
    started: Instant,
) -> SolveReport {
    let hint = format!(
        "{why}; the direct solve from spindle's own start: {}",
        direct.hint.as_deref().unwrap_or(direct.status.describe())
    );
    let work = walked.counts();
    let mut report = SolveReport {
        status: SolveStatus::FamilyNotReached,
        hint: Some(hint),
        wall_seconds: started.elapsed().as_secs_f64(),
        continuation_steps: walked.continuation_steps,
        continuation_parameter: walked.continuation_parameter,
        continuation_folds: walked.continuation_folds,
        ..direct
    };
    report.add_counts(work);
    report
}

/// Solves a run on the mesh it asks for, or, when spindle chooses the mesh and the start
/// ([`coarse_first`]), first on [`COARSE_SEGMENTS`].
///
/// Eight segments ([`MIN_AUTO_SEGMENTS`]) are there for Newton's basin from a crude start
/// (`auto_segments`); on a shape that needs no more, the same start often converges on two
/// at a fraction of the cost (the default solve: 1.48M instructions against 2.47M): each
/// linearization integrates the variational equations over two segments instead of eight
/// (a segment takes at least one step), and factors a 13 x 13 Jacobian instead of 43 x 43.
/// The attempt is held to a clean convergence: full Newton steps only
/// (`min_damping = 1`: a step that fails Armijo's test ends it), at most
/// [`COARSE_ITERATIONS`], and a converged solve whose error estimate exceeds
/// [`crate::accuracy::HELD_SHARE`] of the tolerance (what the estimate is held to) or
/// whose Jacobian is ill-conditioned ([`SolveReport::ill_conditioned`], at the tolerance or
/// `1e-10` if finer) is not kept. Newton
/// converging at full steps from the start is in the basin of the root nearest it, the shape
/// the eight-segment solve finds too (`tests/coarse.rs` compares the two on every shape
/// `spindle validate` solves directly). Otherwise the run is solved on its own mesh from the
/// start, and the attempt's evaluations are counted in.
fn solve_direct(run: &Run, started: Instant) -> SolveReport {
    // A guess (the previous point of a family among them) is the caller's start.
    if !run.guess.is_default() {
        return solve_prepared(run, &prepare(run), started);
    }
    let scalars = StartScalars::of(run);
    let Some(coarse) = coarse_first(run, &scalars) else {
        return solve_prepared(run, &prepare_from(run, scalars), started);
    };
    let prepared = prepare_from(&coarse, scalars.clone());
    let settings = NewtonSettings {
        min_damping: 1.0,
        ..newton_settings(run)
    };
    let (outcome, last) = newton_recorded(
        &prepared,
        settings,
        COARSE_ITERATIONS.min(run.solver.max_iterations),
    );
    let mut counts = prepared.counts;
    counts += outcome.counts;
    let attempt = (outcome.stop == StopReason::Converged)
        .then(|| finish_recorded(run, &prepared.problem, (outcome, last), counts, started));
    let tolerance = run.solver.tolerance;
    // The condition is judged at the tolerance, or at the default 1e-10 if that is finer:
    // above it the bound `condition * tolerance` flags the eight-segment mesh alike (the
    // default shape's 489 at 1e-4 is 0.05) and cannot choose between the two.
    let judged = tolerance.min(crate::run::SolverSettings::default().tolerance);
    let kept = |r: &SolveReport| {
        r.converged()
            && !r.ill_conditioned(judged)
            && r.error_estimate
                .is_some_and(|e| crate::accuracy::held_to(e, tolerance))
    };
    let wasted = match attempt {
        Some(report) if kept(&report) => return report,
        Some(report) => report.counts(),
        None => counts,
    };
    let mut report = solve_prepared(run, &prepare_from(run, scalars), started);
    report.add_counts(wasted);
    report
}

/// The segments a solve from spindle's own start tries first, when its tension asks for no
/// more than [`MIN_AUTO_SEGMENTS`] (`solve_direct`).
pub const COARSE_SEGMENTS: usize = 2;

/// The iterations the attempt on [`COARSE_SEGMENTS`] may take (the default solve takes 7).
pub const COARSE_ITERATIONS: u64 = 12;

/// The run on [`COARSE_SEGMENTS`], if a solve of `run` from spindle's own start (no
/// `[guess]`, which [`solve_direct`] checks) with the start's `scalars` tries it first:
/// spindle chooses the segments, and the start's tension asks for the fewest.
fn coarse_first(run: &Run, scalars: &StartScalars) -> Option<Run> {
    if run.solver.segments.is_some() {
        return None;
    }
    let (length, tension) = scalars.length_and_tension();
    (auto_segments(length, tension) == MIN_AUTO_SEGMENTS).then(|| Run {
        solver: crate::run::SolverSettings {
            segments: Some(COARSE_SEGMENTS),
            ..run.solver
        },
        ..run.clone()
    })
}

/// Whether `segments` is a mesh spindle would solve `run` on when it chooses the segments
/// itself, for a start of this length and tension: the one [`auto_segments`] gives, or
/// [`COARSE_SEGMENTS`] where that is the fewest (`solve_direct`).
fn auto_mesh(segments: usize, length: f64, tension: f64) -> bool {
    let auto = auto_segments(length, tension);
    segments == auto || (segments == COARSE_SEGMENTS && auto == MIN_AUTO_SEGMENTS)
}

/// The problem a continuation from a converged solve of `run` walks on, and the solve's
/// unknowns there: the run's own mesh (the one [`prepare`] builds), the shape carried onto it
/// ([`ShootingProblem::refined`]) when the solve converged on [`COARSE_SEGMENTS`]. The coarse
/// mesh serves one solve near its start; a walk across shapes keeps the mesh chosen for
/// Newton's basin (on two segments a height slope along a force branch fell 1.3 % off the
/// branch's central differences). With the right-hand sides the carry took.
pub fn continuation_start_on(
    run: &Run,
    report: &SolveReport,
) -> Result<(ShootingProblem, DVector<f64>, u64), crate::shooting::ShootingError> {
    let problem = problem_for(run, report.segments);
    if run.solver.segments.is_some() {
        return Ok((problem, report.unknowns.clone(), 0));
    }
    let (length, tension) = StartScalars::of(run).length_and_tension();
    let own = auto_segments(length, tension);
    if report.segments == own || report.segments != COARSE_SEGMENTS {
        return Ok((problem, report.unknowns.clone(), 0));
    }
    problem.refined(&report.unknowns, own)
}

/// The problem a solve of `run` converged on, with its row scales when it reports them
/// ([`SolveReport::linearized`]): its unknowns evaluate on it as in the solve.
pub fn problem_of(run: &Run, report: &SolveReport) -> ShootingProblem {
    let problem = problem_for(run, report.segments);
    match &report.linearized {
        Some(linearized) => problem.with_scales(linearized.scales),
        None => problem,
    }
}

/// The run a solve reaches its scene from by continuation, the parameter it follows and how
/// messages name that path, if it takes one: the config's `guess.continue_from`; else, for a
/// free vesicle spindle starts itself, the curvature anchor beyond `|C0| = 2`, then the
/// family's anchor below it in `nu`.
fn continuation_start(run: &Run) -> Option<(Run, Parameter, String)> {
    let at = |parameter: Parameter, value: f64, guess: Guess| Run {
        scene: run
            .scene
            .with(parameter, value)
            .expect("checked by the config, or a free scene at an anchor"),
        guess,
        ..run.clone()
    };
    if let Some((parameter, from)) = run.guess.continue_from {
        let guess = Guess {
            continue_from: None,
            ..run.guess.clone()
        };
        let what = format!("the continuation from {parameter} = {from}");
        return Some((at(parameter, from, guess), parameter, what));
    }
    if let Some(anchor) = curvature_target(run) {
        let parameter = Parameter::SpontaneousCurvature;
        let what = format!("the continuation in C0 from its anchor C0 = {anchor}");
        return Some((at(parameter, anchor, run.guess.clone()), parameter, what));
    }
    let anchor = family_target(run)?;
    let parameter = Parameter::Fixed(Quantity::ReducedVolume);
    let what = format!(
        "the {} family from its anchor nu = {anchor}",
        family_name(run.family)
    );
    Some((at(parameter, anchor, run.guess.clone()), parameter, what))
}

/// The reduced volume down to which a free vesicle of `family` is solved directly from its
/// spheroid. The spheroid start holds the prolate family down to `nu = 0.58` (at `0.575` it
/// lands on a dumbbell with inverted poles) and the oblate one down to `0.63` (at `0.62` it
/// fails); the anchors keep `0.02` above those (`tests/family.rs`).
pub fn family_anchor(family: Family) -> f64 {
    match family {
        Family::Prolate => 0.60,
        Family::Oblate => 0.65,
    }
}

/// The largest spontaneous curvature a free vesicle is solved at directly from its spheroid:
/// beyond it the spheroid start fails at some reduced volumes (`C0 = 2.5` at `nu = 0.65`,
/// `C0 = 3` at `0.65` and `0.80`), and spindle solves at `C0 = +-2` and follows the family in
/// `C0` (`tests/hard_cases.rs`).
pub const CURVATURE_ANCHOR: f64 = 2.0;

/// For a free vesicle with `|C0|` beyond [`CURVATURE_ANCHOR`], started by spindle (no
/// `[guess]`): the anchor of its sign.
fn curvature_target(run: &Run) -> Option<f64> {
    let c0 = run.scene.c0;
    (started_free(run) && c0.abs() > CURVATURE_ANCHOR).then(|| CURVATURE_ANCHOR.copysign(c0))
}

/// For a free vesicle below its family's anchor, started by spindle (no `[guess]`): the
/// anchor.
fn family_target(run: &Run) -> Option<f64> {
    let nu = run.scene.get(Quantity::ReducedVolume)?;
    let anchor = family_anchor(run.family);
    (started_free(run) && nu < anchor).then_some(anchor)
}

/// A free vesicle (reduced volume and zero force fixed) that spindle starts itself.
fn started_free(run: &Run) -> bool {
    run.scene.get(Quantity::ReducedVolume).is_some()
        && run.scene.get(Quantity::Force) == Some(0.0)
        && run.guess.is_default()
}

/// Whether a branch point's shape touches itself, to the run's tolerance. The last shape is
/// kept (a point is asked about contact, then accepted, and may be recorded).
pub struct ContactWatch {
    /// Distances up to this count as contact.
    tolerance: f64,
    /// The last shape, by the unknowns it was recorded from.
    last: Option<(DVector<f64>, Shape)>,
    /// The right-hand sides its recordings took.
    pub work: u64,
}

impl ContactWatch {
    /// A watch with contact at distances up to `tolerance`.
    pub fn new(tolerance: f64) -> Self {
        Self {
            tolerance,
            last: None,
            work: 0,
        }
    }

    /// The shape of a branch point (`None` if it cannot be recorded: the integrator failed at
    /// the finest accuracy).
    pub fn shape_of(&mut self, point: &BranchPoint) -> Option<Shape> {
        if let Some((x, s)) = &self.last
            && *x == point.unknowns
        {
            return Some(s.clone());
        }
        let recorded = point.problem.record(&point.unknowns).ok()?;
        self.work += recorded.rhs_evaluations();
        let s = shape(&recorded, point.problem.layout.symmetry, self.tolerance);
        self.last = Some((point.unknowns.clone(), s.clone()));
        Some(s)
    }
}

impl Observer for ContactWatch {
    fn in_contact(&mut self, point: &BranchPoint) -> bool {
        self.shape_of(point)
            .is_some_and(|s| s.observables.self_contact)
    }
}

/// Consecutive folds in the walked parameter within [`DITHER_BAND`] of each other after
/// which a walk to a scene stops (`WalkWatch`).
pub const DITHER_FOLDS: usize = 4;

/// The relative width (`|max - min| / (1 + |value|)`) of the band [`DITHER_FOLDS`] folds must
/// lie in to stop a walk. The folds a walk passes on its way are far apart (the tether's
/// `17.570` and `17.434`, a squeeze's six between `1.295` and `4.3`); folds this close in a
/// row are noise: the walk is on a stretch where the parameter stalls (its slope along the
/// branch within the accuracy it is computed to) while the shape goes on changing, and it
/// cannot follow the parameter through. The whole contour's walk to `tension = -43.9` at
/// `nu = 0.7096` from the oblate family (`symmetry = "none"`, 39 segments) turned 34 times
/// within `1e-4` of `-11.3196` (its unknowns moving by 5 % over four of those folds) over 1242
/// steps (23 s) before it ended by self-contact; it is now stopped at the fifth fold, after
/// 608 steps (7 s). A branch that leaves such a stretch and goes on to the run's value is
/// given up with it: a trade for failures that end.
pub const DITHER_BAND: f64 = 1e-5;

/// The observer of a walk to a scene: self-contact ([`ContactWatch`]), and a walk whose
/// parameter stalls, turning back and forth at noise level ([`DITHER_FOLDS`] folds within
/// [`DITHER_BAND`]), which it stops.
struct WalkWatch {
    contact: ContactWatch,
    /// The parameter's values at the folds in it so far.
    folds: Vec<f64>,
    /// Where the walk was stopped for stalling, if it was.
    dithering: Option<f64>,
}

impl Observer for WalkWatch {
    fn in_contact(&mut self, point: &BranchPoint) -> bool {
        self.contact.in_contact(point)
    }

    fn accepted(&mut self, point: &BranchPoint) -> std::ops::ControlFlow<()> {
        if matches!(
            point.kind,
            continuation::PointKind::Fold(Monitored::Parameter(_))
        ) {
            self.folds.push(point.parameter);
            if let Some(last) = self
                .folds
                .len()
                .checked_sub(DITHER_FOLDS)
                .map(|k| &self.folds[k..])
            {
                let (lo, hi) = last
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                        (lo.min(v), hi.max(v))
                    });
                if hi - lo <= DITHER_BAND * (1.0 + point.parameter.abs()) {
                    self.dithering = Some(point.parameter);
                    return std::ops::ControlFlow::Break(());
                }
            }
        }
        std::ops::ControlFlow::Continue(())
    }
}

/// Solves `start` (the run's scene with `parameter` elsewhere), follows the branch in
/// `parameter` to the run's own value (through any folds in `parameter`, which the report
/// lists), and solves the run from the point landed there; `what` names the path in messages.
fn by_continuation(
    run: &Run,
    start: &Run,
    path: (Parameter, &str),
    started: Instant,
) -> SolveReport {
    walked_to(run, start, path, started).0
}

/// [`by_continuation`], and whether the walk arrived: `true` when it landed on the run's value
/// and the run was solved from there (whatever that solve's status), `false` when it never
/// began or stopped short.
fn walked_to(
    run: &Run,
    start: &Run,
    (parameter, what): (Parameter, &str),
    started: Instant,
) -> (SolveReport, bool) {
    let target = parameter.value_in(&run.scene).expect("the scene fixes it");
    let start = &on_the_way(start);
    let first = solve(start);
    if !first.converged() {
        let hint = format!(
            "{what}: its start did not converge: {}",
            first.hint.as_deref().unwrap_or("no details")
        );
        let report = SolveReport {
            hint: Some(hint),
            shape: None,
            linearized: None,
            wall_seconds: started.elapsed().as_secs_f64(),
            // The walk never began.
            continuation_parameter: Some(parameter),
            continuation_folds: Vec::new(),
            ..first
        };
        return (report, false);
    }
    let (problem, x, carried) = match continuation_start_on(start, &first) {
        Ok(on) => on,
        Err(e) => {
            let report = SolveReport {
                status: SolveStatus::RecordFailed,
                hint: Some(format!(
                    "{what}: its start could not be carried onto its mesh: {e}"
                )),
                shape: None,
                linearized: None,
                wall_seconds: started.elapsed().as_secs_f64(),
                continuation_parameter: Some(parameter),
                continuation_folds: Vec::new(),
                ..first
            };
            return (report, false);
        }
    };
    let settings = continuation::Settings::towards(parameter, target);
    let mut watch = WalkWatch {
        contact: ContactWatch::new(start.solver.tolerance),
        folds: Vec::new(),
        dithering: None,
    };
    let branch = continuation::continue_branch(&problem, &x, &settings, &start.solver, &mut watch);
    let steps = first.continuation_steps
        + branch
            .points
            .iter()
            .filter(|p| p.kind == continuation::PointKind::Step)
            .count();
    let mut counts = branch.counts;
    counts += first.counts();
    // The shapes recorded to watch for self-contact and the carry onto the walk's mesh.
    counts.work += watch.contact.work + carried;
    let landed = branch
        .points
        .last()
        .filter(|_| branch.stop == BranchStop::Target);
    let Some(point) = landed else {
        let end = branch.points.last().map_or(f64::NAN, |p| p.parameter);
        let why = match (branch.stop, watch.dithering) {
            (BranchStop::SelfContact, _) => format!(
                "{what} ends by self-contact at {parameter} = {end:.6}: it has no shape at {parameter} = {target}"
            ),
            (BranchStop::Interrupted, Some(at)) => format!(
                "{what} stalled at {parameter} = {at:.6} ({DITHER_FOLDS} folds in a row within {:.0e} of each other, relative: the shape goes on changing while the {parameter} hardly moves, and its folds are noise) and was stopped there",
                DITHER_BAND
            ),
            (other, _) => {
                let capped = branch.segments == MAX_SEGMENTS;
                format!(
                    "{what} stopped at {parameter} = {end:.6}: {}{}{}",
                    other.describe(),
                    branch
                        .message
                        .as_deref()
                        .map(|m| format!(" ({m})"))
                        .unwrap_or_default(),
                    if capped {
                        format!(
                            ", on {MAX_SEGMENTS} segments, the most spindle takes (shorter shots would be needed there)"
                        )
                    } else {
                        String::new()
                    }
                )
            }
        };
        let folds = parameter_folds(&branch.points);
        let why = format!(
            "{why}{}",
            folds_note(&branch.points, &folds, parameter, target)
        );
        let report = SolveReport {
            status: SolveStatus::FamilyNotReached,
            // The mesh the walk ended on, not its start's (which may have been two segments).
            segments: branch.segments,
            continuation_steps: steps,
            rhs_evaluations: counts.work,
            residual_evaluations: counts.residuals,
            jacobian_evaluations: counts.linearizations,
            wall_seconds: started.elapsed().as_secs_f64(),
            hint: Some(format!(
                "{why}; start elsewhere with [guess], or choose another shape.family"
            )),
            shape: None,
            jacobian_condition: None,
            error_estimate: None,
            linearized: None,
            // The run's own scene was never solved: no iterations, no residual of it.
            iterations: 0,
            residual: f64::INFINITY,
            dampings: Vec::new(),
            residual_history: Vec::new(),
            continuation_parameter: Some(parameter),
            continuation_folds: folds,
            ..first
        };
        return (report, false);
    };
    // The landed point is a solution of the target scene: Newton confirms it at once.
    let problem = problem_for(run, point.problem.layout.segments);
    let prepared = prepare_at(
        problem,
        point.square_unknowns(),
        newton_settings(run).coarsest,
    );
    let (outcome, last) =
        newton_recorded(&prepared, newton_settings(run), run.solver.max_iterations);
    counts += prepared.counts;
    counts += outcome.counts;
    let mut report = finish_recorded(run, &prepared.problem, (outcome, last), counts, started);
    report.continuation_steps = steps;
    report.continuation_parameter = Some(parameter);
    report.continuation_folds = parameter_folds(&branch.points);
    (report, true)
}

/// The parameter's values at a walk's folds in it, in order.
fn parameter_folds(points: &[BranchPoint]) -> Vec<f64> {
    points
        .iter()
        .filter(|p| {
            matches!(
                p.kind,
                continuation::PointKind::Fold(Monitored::Parameter(_))
            )
        })
        .map(|p| p.parameter)
        .collect()
}

/// For a walk that did not reach `target`: where it came nearest, if it turned back at folds
/// in the parameter (`folds`, [`parameter_folds`]) on the way (so that a walk ending far off, beyond the start even, says
/// that the branch never got closer); empty otherwise.
fn folds_note(points: &[BranchPoint], folds: &[f64], parameter: Parameter, target: f64) -> String {
    let folds = folds.len();
    let nearest = points
        .iter()
        .map(|p| p.parameter)
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()));
    match nearest {
        Some(nearest) if folds > 0 => format!(
            " (it turned back at {folds} fold{} in {parameter}, and came nearest to {target} at {parameter} = {nearest:.6})",
            if folds == 1 { "" } else { "s" }
        ),
        _ => String::new(),
    }
}

/// The tolerance a continuation that only leads to a run's scene walks at, when the run asks
/// for a finer one: the points on the way are not reported, and the point landed at the
/// scene is solved again at the run's own tolerance (from a residual of this size, one or two
/// Newton steps), so the walk's accuracy only has to keep its steps on the branch. Walking
/// at `1e-10` instead costs Table 1 row a (a tether reached from the prolate in the
/// pressure) four times as much for the same answer (`spindle bench`).
pub const PATH_TOLERANCE: f64 = 1e-6;

/// The start of a continuation that leads to a run's scene, at [`PATH_TOLERANCE`] if the run
/// asks for a finer tolerance, and with spindle's own integrator tolerance for it: a fixed
/// `solver.integrator_tolerance` is the landed point's, not the path's.
fn on_the_way(start: &Run) -> Run {
    let mut walk = start.clone();
    walk.solver.tolerance = walk.solver.tolerance.max(PATH_TOLERANCE);
    walk.solver.integrator_tolerance = None;
    walk
}

fn family_name(family: Family) -> &'static str {
    match family {
        Family::Prolate => "prolate",
        Family::Oblate => "oblate",
    }
}

/// Solves from a prepared problem and start (a continuation predictor, a converged shape fed
/// back, a start built by hand).
pub fn solve_prepared(run: &Run, prepared: &Prepared, started: Instant) -> SolveReport {
    let (outcome, last) =
        newton_recorded(prepared, newton_settings(run), run.solver.max_iterations);
    // The start's own integration (for the scales) counts too.
    let mut counts = prepared.counts;
    counts += outcome.counts;
    finish_recorded(run, &prepared.problem, (outcome, last), counts, started)
}

/// Solves from an explicit unknown vector on `problem` (whose row scales are replaced by
/// those of `x0`).
pub fn solve_from(run: &Run, problem: ShootingProblem, x0: DVector<f64>) -> SolveReport {
    let started = Instant::now();
    let prepared = prepare_at(problem, x0, newton_settings(run).coarsest);
    solve_prepared(run, &prepared, started)
}

/// The fixed reduced volume, if it is within `1e-3` of the sphere's.
fn near_sphere(run: &Run) -> Option<f64> {
    run.scene
        .get(Quantity::ReducedVolume)
        .filter(|nu| *nu > 1.0 - 1e-3)
}

fn hint(
    status: SolveStatus,
    residual: f64,
    failure: Option<&str>,
    truncation: Option<(f64, f64)>,
    run: &Run,
    segments: usize,
) -> String {
    let cause = failure
        .map(|f| format!(" (last failure: {f})"))
        .unwrap_or_default();
    // More segments help a shape under tension (see `auto_segments`), not the others.
    let (_, tension) = start_length_and_tension(run);
    let more_segments = if tension > 0.0 && segments < MAX_SEGMENTS {
        format!(
            ", or raise solver.segments (now {segments}; the start's tension {tension:.4} grows errors like exp({:.1} s))",
            tension.sqrt(),
        )
    } else {
        String::new()
    };
    // A walk from where the scene converges, named by the quantity to walk: a force, pressure
    // or tension if the scene fixes one (what grows the harder shape: Table 1's tethers are
    // walked in the pressure), else its fixed quantity other than the reduced volume.
    let fixed: Vec<Quantity> = run.scene.fixed().iter().map(|(q, _)| *q).collect();
    let multiplier =
        |q: &&Quantity| matches!(q, Quantity::Force | Quantity::Pressure | Quantity::Tension);
    let walk = fixed
        .iter()
        .find(multiplier)
        .or_else(|| fixed.iter().find(|q| **q != Quantity::ReducedVolume))
        .filter(|_| run.guess.continue_from.is_none())
        .map(|q| {
            format!(
                ", or walk to it: guess.continue_from = {{ {} = ... }} at a value where it converges",
                q.key()
            )
        })
        .unwrap_or_default();
    let closer =
        format!("start closer (guess.from = the --out directory of a nearby converged run{walk})");
    let what = match status {
        SolveStatus::Converged => String::new(),
        SolveStatus::RecordFailed => {
            "lower solver.tolerance or change solver.segments, and report the config if it persists".into()
        }
        // Its hint is written where it is detected.
        SolveStatus::FamilyNotReached => String::new(),
        SolveStatus::StartFailed => format!(
            "{}; give [guess] values closer to a solution (pole_slope, tension, pressure, length), or another profile",
            failure.unwrap_or("no details")
        ),
        SolveStatus::SingularJacobian => match near_sphere(run) {
            Some(nu) => format!(
                "reduced_volume = {} is so close to 1 that the fixed quantities hardly determine the shape (at nu = 1 the sphere is stationary with any tension); fix reduced_volume further from 1, or fix the tension or pressure instead",
                crate::display::show(nu)
            ),
            None => "the fixed quantities do not determine the shape here to first order (a bifurcation point, or a fold of the shapes in the fixed quantities); change a fixed value slightly, or follow the family through the fold with `spindle branch`".into(),
        },
        SolveStatus::Stagnated => {
            let window = newton_settings(run).stagnation_window;
            let room = match (near_sphere(run), run.scene.get(Quantity::Force)) {
                (Some(nu), Some(force)) if force != 0.0 => format!(
                    " (a reduced volume of {} leaves almost no room for a pole force of {})",
                    crate::display::show(nu),
                    crate::display::show(force)
                ),
                _ => String::new(),
            };
            format!(
                "over the last {window} iterations the residual fell by less than a quarter of what their Newton steps promise (it is {residual:.3e}){cause}; the fixed values may have no solution near this start{room}: check them, or {closer}{more_segments}"
            )
        }
        SolveStatus::LineSearchFailed => format!(
            "Newton stalled at residual {residual:.3e}{cause}; {closer}{more_segments}",
        ),
        SolveStatus::MaxIterations => format!(
            "solver.max_iterations = {} reached at residual {residual:.3e}{cause}; raise solver.max_iterations, or {closer}{more_segments}",
            run.solver.max_iterations
        ),
        SolveStatus::ErrorUntrusted => match near_sphere(run) {
            Some(nu) => format!(
                "reduced_volume = {} is so close to 1 that the fixed quantities hardly determine the shape (its Jacobian is nearly singular); fix reduced_volume further from 1, or fix the tension or pressure instead",
                crate::display::show(nu)
            ),
            None => format!(
                "the error estimate (error_estimate), made on a problem ten times more accurate, exceeds 1e-2: the fixed quantities hardly determine the shape here; lower solver.tolerance{more_segments}"
            ),
        },
        SolveStatus::PoleSeriesInaccurate => {
            let (s0, error) = truncation.unwrap_or((f64::NAN, f64::NAN));
            format!(
                "its truncation error at s0 = {s0:.3e} is about {error:.2e}, above the tolerance {:.0e}; lower solver.pole_offset, raise solver.series_order, or remove pole_offset to let spindle choose s0",
                run.solver.tolerance
            )
        }
    };
    format!("{}: {what}", status.describe())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_next_point_of_a_family_starts_from_the_previous_solve_at_no_linearization() {
        // On the default's own mesh of eight segments (a default solve converges on two,
        // `solve_direct`, where Broyden's rate from the previous point is slower).
        let eight = || {
            let mut run = crate::config::default_run();
            run.solver.segments = Some(8);
            run
        };
        let previous = solve(&eight());
        let next = |previous: PreviousShape, change: fn(&mut Run)| {
            let mut run = eight();
            run.scene = run
                .scene
                .with(Parameter::Fixed(Quantity::ReducedVolume), 0.89)
                .unwrap();
            run.guess = Guess::from_previous(Arc::new(previous));
            change(&mut run);
            solve(&run)
        };
        let with = next(previous.as_previous(0.0).unwrap(), |_| {});
        let contour = crate::guess::previous_from_shape(previous.converged_shape().unwrap(), 0.0);
        let without = next(contour, |_| {});
        assert!(with.converged() && without.converged());
        assert_eq!(with.jacobian_evaluations, 0, "{:?}", with.residual_history);
        assert!(without.jacobian_evaluations >= 1);
        // Newton's first step is the tangent predictor's: the start's residual is the change
        // of the reduced volume alone, and the first step takes it to the square of it.
        assert!((with.residual_history[0] - 0.01).abs() < 1e-9);
        assert!(with.residual_history[1] < 0.03 * 0.01);
        // The same shape, to the tolerance.
        let (a, b) = (&with.unknowns, &without.unknowns);
        assert_eq!(a.len(), b.len());
        for (u, v) in a.iter().zip(b.iter()) {
            assert!((u - v).abs() <= 1e-9 * v.abs().max(1.0), "{u} vs {v}");
        }
        // A start changed by the run, or another mesh, is not that point: built as usual.
        let guessed = next(previous.as_previous(0.0).unwrap(), |run| {
            run.guess.tension = Some(-5.0)
        });
        let meshed = next(previous.as_previous(0.0).unwrap(), |run| {
            run.solver.segments = Some(12)
        });
        for report in [guessed, meshed] {
            assert!(report.converged());
            assert!(report.jacobian_evaluations >= 1);
        }
        // Segments left to spindle take the previous point's mesh where it is spindle's own.
        assert_eq!(
            next(previous.as_previous(0.0).unwrap(), |run| run
                .solver
                .segments =
                None)
            .jacobian_evaluations,
            0
        );
        // A previous point on a mesh of its own does not fix the next one's where spindle
        // chooses it: the next is built on `auto_segments`' mesh (as a family whose tension
        // grows is carried to finer ones).
        let mut finer = crate::config::default_run();
        finer.solver.segments = Some(12);
        let on_twelve = solve(&finer);
        assert_eq!(on_twelve.segments, 12);
        let report = next(on_twelve.as_previous(0.0).unwrap(), |_| {});
        assert!(report.converged() && report.jacobian_evaluations >= 1);
        assert_eq!(report.segments, 8);
    }

    #[test]
    fn the_next_point_of_a_family_takes_its_first_residual_from_the_previous_chains() {
        // On eight segments, where the error estimate's correction moves the unknowns and the
        // output is recorded on the solve's own problem (its chains are the known ones).
        let eight = || {
            let mut run = crate::config::default_run();
            run.solver.segments = Some(8);
            run
        };
        let previous = solve(&eight());
        let shape = previous.as_previous(0.0).unwrap();
        let linearized = shape.linearized.as_ref().unwrap();
        assert!(linearized.known.is_some() && linearized.factors.is_some());
        // The same start with the residual and factors worked out anew.
        let mut bare = shape.clone();
        bare.linearized = Some(Arc::new(crate::shooting::Linearized {
            known: None,
            factors: None,
            ..(**linearized).clone()
        }));
        let next = |previous: PreviousShape, nu: f64| {
            let mut run = eight();
            run.scene = run
                .scene
                .with(Parameter::Fixed(Quantity::ReducedVolume), nu)
                .unwrap();
            run.guess = Guess::from_previous(Arc::new(previous));
            (run.clone(), solve(&run))
        };
        let ((run, known), (_, computed)) = (next(shape.clone(), 0.89), next(bare, 0.89));
        // The known residual is the one Newton would evaluate, bit for bit: the same
        // iterates, one residual fewer.
        assert!(known.converged());
        assert_eq!(known.unknowns, computed.unknowns);
        assert_eq!(known.residual_history, computed.residual_history);
        assert_eq!(
            known.residual_evaluations + 1,
            computed.residual_evaluations
        );
        let problem = prepare_nearby(&run).unwrap().problem;
        let direct = problem.evaluate(&linearized.x, problem.integrator.rtol, false);
        let from_chains = problem.residual_known(&linearized.x, linearized.known.as_ref().unwrap());
        assert_eq!(from_chains, Some(direct.unwrap().residual));
        // Another spontaneous curvature integrates differently: no residual from the chains.
        let mut bent = run.clone();
        bent.scene.c0 = 0.1;
        let problem = problem_for(&bent, 8).with_scales(linearized.scales);
        let known = linearized.known.as_ref().unwrap();
        assert_eq!(problem.residual_known(&linearized.x, known), None);
    }

    #[test]
    fn the_next_point_takes_its_first_residual_from_the_estimate_s_recording_too() {
        // The default converges on two segments with its estimate within the tolerance: its
        // output is the estimate's recording, on the refined problem, and the next point's
        // start residual comes from those chains, ten times more accurate than an evaluation.
        let previous = solve(&crate::config::default_run());
        let shape = previous.as_previous(0.0).unwrap();
        let linearized = shape.linearized.as_ref().unwrap();
        let known = linearized.known.as_ref().expect("the estimate's chains");
        let mut run = crate::config::default_run();
        run.scene = run
            .scene
            .with(Parameter::Fixed(Quantity::ReducedVolume), 0.89)
            .unwrap();
        run.guess = Guess::from_previous(Arc::new(shape.clone()));
        let problem = prepare_nearby(&run).unwrap().problem;
        assert_eq!(problem.residual_known(&linearized.x, known), None);
        let refined = crate::accuracy::refined(&problem);
        let from_chains = refined.residual_known(&linearized.x, known).unwrap();
        let direct = problem
            .evaluate(&linearized.x, problem.integrator.rtol, false)
            .unwrap()
            .residual;
        let gap = (&from_chains - &direct).amax();
        assert!(
            gap > 0.0 && gap <= 10.0 * problem.integrator.rtol,
            "{gap:e}"
        );
        // Taken as the start's: no residual evaluated before the first step.
        let report = solve(&run);
        assert!(report.converged());
        assert_eq!(report.residual_history[0], from_chains.amax());
    }

    #[test]
    fn the_previous_point_s_estimate_is_its_distance_to_a_finer_solve() {
        // From the previous point of the family Newton's final evaluations (on the refined
        // problem) miss once or hit: either way the estimate must still measure the error
        // against a solve of the same scene at 1e-13 on 16 segments, within a factor of 3.
        let previous = solve(&crate::config::default_run());
        let mut run = crate::config::default_run();
        run.scene = run
            .scene
            .with(Parameter::Fixed(Quantity::ReducedVolume), 0.89)
            .unwrap();
        let mut reference = run.clone();
        reference.solver.tolerance = 1e-13;
        reference.solver.segments = Some(16);
        let reference = solve(&reference);
        run.guess = Guess::from_previous(Arc::new(previous.as_previous(0.0).unwrap()));
        let report = solve(&run);
        assert!(report.converged() && reference.converged());
        let (error, _) = crate::bench::error(
            &report.converged_shape().unwrap().observables,
            &reference.converged_shape().unwrap().observables,
        );
        let estimate = report.error_estimate.unwrap();
        assert!(estimate <= run.solver.tolerance);
        assert!(
            (error / 3.0..=3.0 * error).contains(&estimate),
            "estimate {estimate:e}, error {error:e}"
        );
    }

    #[test]
    fn a_start_whose_pole_series_diverges_fails_at_once() {
        // A pole slope of 1e9 (beyond what a config accepts, but a library caller or a Newton
        // trial point can ask for it): the series is meaningless at every offset, and the
        // solve stops before integrating from it.
        let mut run = parse("[fixed]\nreduced_volume = 0.9\nforce = 10\n", "test").unwrap();
        run.guess.pole_slope = Some(1e9);
        let report = solve(&run);
        assert_eq!(report.status, SolveStatus::StartFailed);
        let hint = report.hint.unwrap();
        assert!(hint.contains("pole series does not converge"), "{hint}");
    }

    use crate::config::parse;

    fn run(text: &str) -> Run {
        parse(text, "test").expect("a valid config")
    }

    const PROLATE: &str = "[fixed]\nreduced_volume = 0.9\nforce = 0.0\n";

    #[test]
    fn a_converged_solve_reports_consistently() {
        let run = run(PROLATE);
        let report = solve(&run);
        assert!(report.converged());
        assert_eq!(report.status, SolveStatus::Converged);
        assert_eq!(report.hint, None);
        assert!(report.residual <= run.solver.tolerance);
        // One damping per accepted step, one residual at the start and after each step.
        assert_eq!(report.residual_history.len(), report.dampings.len() + 1);
        assert_eq!(report.iterations as usize, report.dampings.len());
        assert_eq!(report.residual_history.last(), Some(&report.residual));
        assert!(report.dampings.iter().all(|d| *d > 0.0 && *d <= 1.0));
        assert!(report.jacobian_evaluations >= 1 && report.rhs_evaluations > 0);
        let shape = report.converged_shape().expect("a converged shape");
        // README: the series is held at a tenth of the tolerance where s0 is chosen freely.
        assert!(shape.observables.pole_truncation <= run.solver.offset().tolerance);
        assert!(all_finite(shape));
        // The unknown vector is the iterate the shape was recorded from.
        assert_eq!(
            report.unknowns.len(),
            Layout::new(&run.scene, report.segments).dimension()
        );
    }

    #[test]
    fn a_continuation_walks_at_the_path_tolerance_and_lands_at_the_run_s() {
        // Table 1 row c, reached from the prolate by continuation in the pressure.
        let at = |tolerance: f64| {
            let mut r = run(include_str!("../configs/table1-c.toml"));
            r.solver.tolerance = tolerance;
            solve(&r)
        };
        let (walk, fine, finer) = (at(PATH_TOLERANCE), at(1e-10), at(1e-12));
        for report in [&walk, &fine, &finer] {
            assert!(report.converged(), "{:?}", report.hint);
        }
        // The same walk, whatever the run's tolerance below the path's...
        assert_eq!(walk.continuation_steps, fine.continuation_steps);
        assert_eq!(walk.continuation_steps, finer.continuation_steps);
        // ...and the landed point solved again to the run's: 1e-10 agrees with 1e-12 far
        // beyond what the walk's 1e-6 gives.
        let scalars = |r: &SolveReport| {
            let o = &r.converged_shape().expect("converged").observables;
            [o.length, o.tension, o.force, o.energy, o.height]
        };
        let gap = |a: &SolveReport, b: &SolveReport| {
            scalars(a)
                .iter()
                .zip(scalars(b))
                .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
                .fold(0.0, f64::max)
        };
        assert!(gap(&fine, &finer) < 1e-10, "{:e}", gap(&fine, &finer));
        assert!(gap(&walk, &finer) > 1e-10, "{:e}", gap(&walk, &finer));
        assert!(fine.residual <= 1e-10);
    }

    #[test]
    fn a_fixed_integrator_tolerance_is_the_landed_point_s_not_the_walk_s() {
        // Row c walked with spindle's own integrator whatever the run fixes: the same walk;
        // the landed point solved with Dop853 at the tolerance itself, not a tenth of it, is
        // still held to it by its estimate.
        let mut own = run(include_str!("../configs/table1-c.toml"));
        own.solver.tolerance = 1e-10;
        let mut coarse = own.clone();
        coarse.solver.integrator_tolerance = Some(1e-10);
        let (own, coarse) = (solve(&own), solve(&coarse));
        assert!(own.converged() && coarse.converged(), "{:?}", coarse.hint);
        assert_eq!(own.continuation_steps, coarse.continuation_steps);
        let estimate = coarse.error_estimate.expect("estimated");
        assert!(estimate <= 1e-10, "{estimate:e}");
        let (a, b) = (
            &own.converged_shape().unwrap().observables,
            &coarse.converged_shape().unwrap().observables,
        );
        for (x, y) in [
            (a.tension, b.tension),
            (a.pressure, b.pressure),
            (a.force, b.force),
        ] {
            assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0), "{x} against {y}");
        }
    }

    #[test]
    fn a_failed_walk_counts_each_attempt_once() {
        // A squeeze the walk from the free height does not reach (height 1.2 at nu = 0.9): the
        // report counts the direct solve, the free vesicle's solve and the walk, once each.
        let run = run("[fixed]\nreduced_volume = 0.9\nheight = 1.2\n");
        let started = Instant::now();
        let direct = solve_direct(&run, started);
        let Some(Walk::Ready(walk)) = walk_start(&run, &direct) else {
            panic!("a walk from the free height");
        };
        let free = walk.counts;
        let alone = by_continuation(&run, &walk.start, (walk.parameter, &walk.what), started);
        let report = by_walk(&run, walk, direct.clone(), started);
        assert_eq!(report.status, SolveStatus::FamilyNotReached);
        let mut expected = direct.counts();
        expected += free;
        expected += alone.counts();
        assert_eq!(report.counts(), expected);
        assert_eq!(report.continuation_steps, alone.continuation_steps);
        assert_eq!(report.continuation_folds, alone.continuation_folds);
    }

    #[test]
    fn a_walk_that_arrives_reports_the_scenes_own_solve() {
        // Height 4.4 at nu = 0.9 is walked to from the free height; with a pole offset the
        // series cannot hold to the tolerance, the solve there says so, not that the walk
        // fell short.
        let report = solve(&run(
            "[fixed]\nreduced_volume = 0.9\nheight = 4.4\n[solver]\npole_offset = 0.02\n",
        ));
        assert_eq!(report.status, SolveStatus::PoleSeriesInaccurate);
        assert!(report.continuation_steps > 0);
        assert_eq!(
            report.continuation_parameter,
            Some(Parameter::Fixed(Quantity::Height))
        );
        let hint = report.hint.unwrap();
        assert!(hint.contains("lower solver.pole_offset"), "{hint}");
    }

    #[test]
    fn a_residual_within_the_tolerance_with_an_undetermined_shape_is_not_converged() {
        // A reduced volume one rounding below the sphere's: the residual meets the tolerance,
        // but the estimate's relative error is in the hundreds (the reduced volume came out
        // 9e-10 off); at 1 - 1e-9 the same scene converges, its estimate 5e-10.
        let report = solve(&run(
            "[fixed]\nreduced_volume = 0.9999999999999999\nforce = 0\n",
        ));
        assert!(report.residual <= 1e-10);
        assert_eq!(report.status, SolveStatus::ErrorUntrusted);
        assert!(report.error_estimate.is_some_and(|e| e > UNTRUSTED_ERROR));
        let hint = report.hint.unwrap();
        assert!(hint.contains("fix reduced_volume further from 1"), "{hint}");
        let near = solve(&run("[fixed]\nreduced_volume = 0.999999999\nforce = 0\n"));
        assert!(near.converged(), "{:?}", near.hint);
        assert!(near.error_estimate.is_some_and(|e| e < 1e-8));
    }

    #[test]
    fn a_walk_whose_parameter_stalls_at_noise_level_folds_is_stopped() {
        let report = solve(&run(
            "[fixed]\nreduced_volume = 0.709584709872275\ntension = -43.9096295232622\n[shape]\nsymmetry = \"none\"\nfamily = \"oblate\"\n[solver]\nsegments = 39\n",
        ));
        assert_eq!(report.status, SolveStatus::FamilyNotReached);
        let folds = &report.continuation_folds;
        let last = &folds[folds.len() - DITHER_FOLDS..];
        let spread = last.iter().fold(0.0f64, |m, v| m.max((v - last[0]).abs()));
        assert!(spread <= DITHER_BAND * (1.0 + last[0].abs()), "{folds:?}");
        let hint = report.hint.unwrap();
        assert!(hint.contains("stalled at tension = -11.3196"), "{hint}");
    }

    #[test]
    fn a_walk_whose_free_vesicle_fails_names_the_scenes_quantity() {
        // Height 2.5 at nu = 0.45 from the oblate family, which ends by self-contact above
        // 0.45: the walk in the height never begins, and the report says it was that walk
        // (not the free vesicle's own walk in the reduced volume).
        let report = solve(&run(
            "[fixed]\nreduced_volume = 0.45\nheight = 2.5\n[shape]\nfamily = \"oblate\"\n",
        ));
        assert_eq!(report.status, SolveStatus::FamilyNotReached);
        assert_eq!(
            report.continuation_parameter,
            Some(Parameter::Fixed(Quantity::Height))
        );
        assert!(report.continuation_folds.is_empty());
        let hint = report.hint.unwrap();
        assert!(
            hint.contains("the walk from the free vesicle could not start"),
            "{hint}"
        );
    }

    #[test]
    fn a_failed_solve_names_the_quantity_to_walk_in() {
        // A tether pulled by force 60 at the length of the free prolate: the default start
        // cannot hold it, and no reduced volume is fixed to walk from the free vesicle.
        let report = solve(&run("[fixed]\nlength = 3.62\nforce = 60\n"));
        assert!(!report.converged() && report.continuation_steps == 0);
        let hint = report.hint.unwrap();
        assert!(
            hint.contains("guess.continue_from = { force = ... } at a value where it converges"),
            "{hint}"
        );
    }

    #[test]
    fn a_scene_without_a_nearby_solution_stagnates_fast() {
        // A pole force of 5 at nu = 1 - 1e-10 on the whole contour: the residual creeps from
        // 1e-2 to 6e-3 over 60 iterations and would run 1000 more (37 s before the test).
        let run = run(
            "[fixed]\nreduced_volume = 0.9999999999\nforce = 5\n[shape]\nsymmetry = \"none\"\n[solver]\nsegments = 64\nmax_iterations = 2000\n",
        );
        let report = solve(&run);
        assert_eq!(report.status, SolveStatus::Stagnated);
        assert!(report.iterations <= 24, "{} iterations", report.iterations);
        let hint = report.hint.as_deref().unwrap();
        assert!(hint.starts_with(StopReason::Stagnated.describe()), "{hint}");
        assert!(hint.contains("pole force of 5"), "{hint}");
        let json = crate::output::summary(&report, &run);
        assert_eq!(json["stop"], "stagnated");
    }

    #[test]
    fn a_converged_solve_reports_its_condition() {
        let report = solve(&run(PROLATE));
        let condition = report.jacobian_condition.expect("a Jacobian");
        // The free prolate on 8 segments: a few hundred (489 when measured).
        assert!((10.0..1e5).contains(&condition), "{condition:e}");
        assert!(!report.ill_conditioned(1e-10));
        assert!(report.ill_conditioned(1e-3));
        let json = crate::output::summary(&report, &run(PROLATE));
        assert_eq!(json["jacobian_condition"].as_f64(), Some(condition));
    }

    #[test]
    fn long_damped_phases_that_make_progress_are_not_stagnation() {
        // Two random scenes whose Newton creeps at lambda = 1/16 and 1/8 for 20 to 30
        // iterations before its fast phase (a window of 8 at half the promise stopped both).
        // The counts move by a step or two with Newton's evaluation accuracies (34 and 36
        // when this was written, 35 and 40 since), so a window is asserted: past the 20
        // damped steps, and below where a stagnating scene would have been stopped long since.
        for text in [
            "[membrane]\nspontaneous_curvature = 0.08262458818283758\n[fixed]\nreduced_volume = 0.9635027081719605\nlength = 3.658245322846635\n[solver]\ntolerance = 6.154544e-08\n",
            "[fixed]\nreduced_volume = 0.801785044877098\nlength = 7.562690318182501\n[solver]\ntolerance = 1.772288e-11\nsegments = 9\n",
        ] {
            let report = solve(&run(text));
            assert!(report.converged(), "{:?}: {:?}", report.status, report.hint);
            assert!(
                (25..=50).contains(&report.iterations),
                "{} iterations",
                report.iterations
            );
            assert!(report.dampings[..20].iter().all(|d| *d <= 0.25));
        }
    }

    #[test]
    fn a_singular_jacobian_says_why_once_and_mentions_nu_1_only_near_it() {
        let far = run("[fixed]\ntension = 1\npressure = -1\n");
        let near = run("[fixed]\nreduced_volume = 0.99999\ntension = 1\n");
        for (run, nu) in [(&far, false), (&near, true)] {
            let text = hint(SolveStatus::SingularJacobian, 1.0, None, None, run, 8);
            assert_eq!(text.matches("singular").count(), 1, "{text}");
            assert_eq!(text.contains("close to 1"), nu, "{text}");
            assert_eq!(text.contains("nu = 1"), nu, "{text}");
        }
    }

    #[test]
    fn the_iteration_limit_gives_a_report_not_a_shape() {
        // The default start needs several Newton steps; one is not enough.
        let run = run(&format!("{PROLATE}[solver]\nmax_iterations = 1\n"));
        assert_eq!(run.solver.max_iterations, 1);
        let report = solve(&run);
        assert!(!report.converged());
        assert_eq!(report.status, SolveStatus::MaxIterations);
        assert_eq!(report.iterations, 1);
        assert!(report.converged_shape().is_none());
        assert!(report.residual.is_finite() && report.residual > run.solver.tolerance);
        assert_eq!(report.residual_history.len(), report.dampings.len() + 1);
        assert_eq!(report.residual_history.last(), Some(&report.residual));
        let hint = report.hint.as_deref().expect("a failed solve has a hint");
        assert!(
            hint.starts_with(StopReason::MaxIterations.describe()),
            "{hint}"
        );
        assert!(hint.contains("solver.max_iterations = 1"), "{hint}");
        assert!(hint.contains("raise solver.max_iterations"), "{hint}");
        // The summary carries its status in snake case.
        let json = crate::output::summary(&report, &run);
        assert_eq!(json["stop"], "max_iterations");
        assert_eq!(json["converged"], false);
    }

    #[test]
    fn an_inaccurate_pole_series_is_not_converged() {
        // A fixed s0 = 0.04 with a three-term series: its truncation error (~ s0^4 up to
        // coefficients) is far above the tolerance 1e-10, whatever Newton does.
        let run = run(&format!(
            "{PROLATE}[solver]\ntolerance = 1e-10\nseries_order = 3\npole_offset = 0.04\n"
        ));
        let report = solve(&run);
        assert!(!report.converged());
        assert_eq!(report.status, SolveStatus::PoleSeriesInaccurate);
        assert!(report.converged_shape().is_none());
        let shape = report
            .shape
            .as_ref()
            .expect("the last iterate was recorded");
        assert_eq!(shape.observables.pole_offset, 0.04);
        assert!(shape.observables.pole_truncation > run.solver.tolerance);
        let hint = report.hint.as_deref().unwrap();
        assert!(hint.contains("s0 = 4.000e-2"), "{hint}");
        assert!(hint.contains("solver.pole_offset"), "{hint}");
    }

    #[test]
    fn an_unusable_start_fails_softly() {
        // solve_from with a start that is no shape: StartFailed, no residual, no shape.
        let run = run(PROLATE);
        let problem = prepare(&run).problem;
        let layout = problem.layout.clone();
        let x0 = DVector::from_element(layout.dimension(), f64::NAN);
        let report = solve_from(&run, problem, x0);
        assert!(!report.converged());
        assert_eq!(report.status, SolveStatus::StartFailed);
        assert_eq!(report.iterations, 0);
        assert!(
            !report.residual.is_finite(),
            "no residual at an unusable start"
        );
        assert!(report.residual_history.is_empty() && report.dampings.is_empty());
        assert!(report.shape.is_none() && report.converged_shape().is_none());
        let hint = report.hint.as_deref().unwrap();
        assert!(
            hint.starts_with(StopReason::StartFailed.describe()),
            "{hint}"
        );
        assert!(hint.contains("[guess]"), "{hint}");
    }
}
