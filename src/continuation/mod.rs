//! Pseudo-arclength continuation (Keller) of the shooting system in one parameter.
//!
//! A branch is the curve of solutions `F(x, lambda) = 0` of a scene whose fixed quantity (or
//! spontaneous curvature) `lambda` is released into one more unknown
//! ([`crate::shooting::Layout::released`]): `n` residual rows for `n + 1` unknowns
//! `y = (x, lambda)`. From a point `y_k` with unit tangent `t_k` (the null vector of the
//! `n x (n + 1)` Jacobian, [`predictor`]), a step of size `h`
//!
//! 1. **predicts** `y_k + h t_k`,
//! 2. **corrects** it onto the branch with Newton on `F = 0` closed by the arclength condition
//!    `<t_k, y - y_k> = h` ([`corrector`]), starting with chord steps on the Jacobian of `y_k`,
//!    so that a fold in `lambda` is passed, not hit;
//! 3. linearizes the new point once (its Jacobian gives the next tangent, oriented along
//!    `t_k`, and the slopes of the watched quantities, [`fold`]); a step whose corrector fails,
//!    or whose tangent turns by more than 60 degrees, is halved and tried again
//!    ([`step`]); one halved below the minimum ends the branch.
//!
//! Between two points the branch is the cubic Hermite curve through them: it predicts the
//! trial points of everything located in between, each corrected onto the branch:
//! **stops** (the parameter equal to a given value, solved with the condition
//! `lambda = value`), the **target**, **folds** (a sign change of `dq/ds` for the parameter,
//! the reduced volume, the height or the force, located by [`fold::locate`]) and **self-contact**
//! (when the caller's [`Observer::in_contact`] says the new point touches itself, bisected to
//! the last point that does not). Every point goes to [`Observer::accepted`] in branch order as
//! soon as it is known, and the outcome holds them all with the reason the branch ended.
//!
//! Under a growing tension the segments are refined on the way (when the run leaves them to
//! spindle): once [`crate::run::auto_segments`] asks for more than the mesh has, the point is
//! carried to a mesh a quarter finer than asked ([`ShootingProblem::refined`]).
//!
//! Nothing here prints, reads files or knows the command line.

pub mod corrector;
pub mod fold;
pub mod predictor;
pub mod step;

use crate::root::Counts;
use crate::run::{MAX_SEGMENTS, SolverSettings, auto_segments};
use crate::scene::Parameter;
use crate::shooting::{ShootingProblem, residual};
use corrector::{Condition, correct};
use fold::{Monitored, Reading};
use nalgebra::{DMatrix, DVector};
use predictor::{Hermite, Metric};
use serde::Serialize;
use std::ops::ControlFlow;
use std::sync::Arc;
use step::StepControl;

/// The largest step by default, in the scaled pseudo-arclength ([`predictor::Metric`]).
pub const DEFAULT_MAX_STEP: f64 = 0.1;
/// The smallest step by default.
pub const DEFAULT_MIN_STEP: f64 = 1e-6;
/// The first step.
pub const DEFAULT_INITIAL_STEP: f64 = 0.01;
/// The cosine of the largest turn of the tangent over one step (60 degrees).
const MIN_TURN_COSINE: f64 = 0.5;

/// What a branch does.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The parameter.
    pub parameter: Parameter,
    /// Stop once the parameter reaches this value (landing on it exactly); the branch starts
    /// towards it.
    pub target: f64,
    /// Values of the parameter to land on exactly, each time the branch crosses them.
    pub stops: Vec<f64>,
    /// Most steps.
    pub max_points: usize,
    /// Largest step.
    pub max_step: f64,
    /// Smallest step: a step halved below it ends the branch.
    pub min_step: f64,
    /// The first step.
    pub initial_step: f64,
    /// Newton iterations a corrector may take before its step is halved.
    pub max_corrector_iterations: u64,
}

impl Settings {
    /// A continuation in `parameter` towards `target`, with the default steps.
    pub fn towards(parameter: Parameter, target: f64) -> Self {
        Self {
            parameter,
            target,
            stops: Vec::new(),
            max_points: 2000,
            max_step: DEFAULT_MAX_STEP,
            min_step: DEFAULT_MIN_STEP,
            initial_step: DEFAULT_INITIAL_STEP,
            max_corrector_iterations: 10,
        }
    }
}

/// What a point of a branch is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PointKind {
    /// The point the branch starts from.
    Start,
    /// A continuation step.
    Step,
    /// The parameter at a stop value.
    Stop(f64),
    /// A fold in a watched quantity.
    Fold(Monitored),
    /// The parameter at the target.
    Target,
    /// The last point before the shape touches itself.
    Contact,
}

/// A point of a branch.
#[derive(Clone, Debug)]
pub struct BranchPoint {
    /// What it is.
    pub kind: PointKind,
    /// Scaled pseudo-arclength from the start of the branch.
    pub arclength: f64,
    /// The parameter's value (for the force, `eta`).
    pub parameter: f64,
    /// The shooting problem it solves (its mesh and row scales), with the parameter released.
    pub problem: Arc<ShootingProblem>,
    /// The unknowns `(x, lambda)`.
    pub unknowns: DVector<f64>,
    /// The unit tangent.
    pub tangent: DVector<f64>,
    /// The watched quantities with their slopes.
    pub readings: Vec<Reading>,
    /// Corrector iterations that found it (0 for the start).
    pub iterations: u64,
}

impl BranchPoint {
    /// The unknowns of the square problem at this parameter value (the shape as a solve of
    /// that scene would have it): `x` without `lambda`.
    pub fn square_unknowns(&self) -> DVector<f64> {
        self.unknowns.rows(0, self.unknowns.len() - 1).into_owned()
    }

    /// The reading of `quantity`, if it is watched.
    pub fn reading(&self, quantity: Monitored) -> Option<&Reading> {
        self.readings.iter().find(|r| r.quantity == quantity)
    }
}

/// Why a branch ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BranchStop {
    /// The parameter reached the target.
    Target,
    /// A step was halved below the minimum.
    MinStep,
    /// The shape touched itself.
    SelfContact,
    /// The most steps were taken.
    MaxPoints,
    /// A point could not be solved (a stop value, a finer mesh, the start).
    SolveFailed,
    /// The observer asked to stop (an interrupt).
    Interrupted,
}

impl BranchStop {
    /// A short explanation for users.
    pub fn describe(self) -> &'static str {
        match self {
            BranchStop::Target => "the parameter reached its target",
            BranchStop::MinStep => "the step fell below its minimum",
            BranchStop::SelfContact => "the shape touches itself",
            BranchStop::MaxPoints => "the most points were computed",
            BranchStop::SolveFailed => "a point could not be solved",
            BranchStop::Interrupted => "interrupted",
        }
    }
}

/// A whole branch.
#[derive(Clone, Debug)]
pub struct BranchOutcome {
    /// Every point, in branch order.
    pub points: Vec<BranchPoint>,
    /// Why it ended.
    pub stop: BranchStop,
    /// Details for the stops that need them.
    pub message: Option<String>,
    /// The evaluations made.
    pub counts: Counts,
    /// The segments per chain of the mesh the walk was on when it ended (a point carried to
    /// a finer mesh is not emitted again, so the last point's may be coarser).
    pub segments: usize,
}

/// What the caller does with the points of a branch as they come.
pub trait Observer {
    /// Whether the shape at `point` touches itself (the branch ends before it does).
    fn in_contact(&mut self, _point: &BranchPoint) -> bool {
        false
    }

    /// Every point, in branch order, once it is final. `Break` ends the branch there
    /// ([`BranchStop::Interrupted`]).
    fn accepted(&mut self, _point: &BranchPoint) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// An observer that does nothing.
pub struct Quiet;

impl Observer for Quiet {}

/// A point on the branch with everything the next step needs.
#[derive(Clone, Debug)]
struct Anchor {
    /// The problem with this point's row scales.
    problem: Arc<ShootingProblem>,
    y: DVector<f64>,
    /// `F(y)` with those scales.
    residual: DVector<f64>,
    /// `dF/dy`, `n x (n + 1)`.
    jacobian: DMatrix<f64>,
    tangent: DVector<f64>,
    metric: Metric,
    readings: Vec<Reading>,
    iterations: u64,
    /// The corrector's residuals that found it.
    residuals: Vec<f64>,
}

/// How a trial point is predicted.
#[derive(Clone, Copy)]
enum Prediction<'a> {
    /// Along the tangent of the point it starts from.
    Tangent,
    /// On the curve through the step's two points.
    Between(&'a Hermite),
    /// On the curve through the previous step's two points, extended by the new step.
    Beyond(&'a Hermite),
}

/// How a new point's tangent is oriented.
#[derive(Clone, Copy)]
enum Along<'a> {
    /// The parameter moves towards the target (the start of a branch).
    Direction,
    /// Along a tangent of the same point (carried from another mesh).
    Tangent(&'a DVector<f64>),
    /// Along the tangent of the point before, whose secant is the fallback.
    After(&'a Anchor),
}

/// Something located between two points of a step.
#[derive(Clone, Debug)]
enum Event {
    Stop(f64),
    Target(f64),
    Fold(Monitored, Box<Anchor>),
}

/// Continues the converged shape `x0` of the square problem `start` in `settings.parameter`.
pub fn continue_branch<O: Observer>(
    start: &ShootingProblem,
    x0: &DVector<f64>,
    settings: &Settings,
    solver: &SolverSettings,
    observer: &mut O,
) -> BranchOutcome {
    let mut walker = Walker {
        settings,
        solver,
        watched: Vec::new(),
        observer,
        counts: Counts::default(),
        points: Vec::new(),
        arclength: 0.0,
        sign: 1.0,
        segments: start.layout.segments,
    };
    let Some((layout, lambda0)) = start.layout.released(settings.parameter) else {
        return walker.finish(
            BranchStop::SolveFailed,
            Some(format!(
                "the scene does not fix {}, so a branch cannot follow it",
                settings.parameter
            )),
        );
    };
    walker.watched = fold::monitored(&layout, settings.parameter);
    walker.sign = if settings.target < lambda0 { -1.0 } else { 1.0 };
    let mesh = ShootingProblem::new(layout, start.offset, start.integrator);
    let y0 = x0.clone().insert_row(x0.len(), lambda0);
    walker.walk(mesh, y0)
}

/// The stretch of a branch between two of its consecutive points, for locating what happens
/// between them after the walk (a caller's own events): [`Section::at`] solves the point at
/// any pseudo-arclength `sigma` in `(0, span)` from the first, predicted on the cubic Hermite
/// curve through the two (or along the first's tangent, if they lie on different meshes) and
/// corrected onto the branch with the arclength condition `<t_a, y - y_a> = sigma`, exactly
/// as the walk corrects its own trial points.
pub struct Section<'a> {
    settings: Settings,
    solver: &'a SolverSettings,
    watched: Vec<Monitored>,
    arclength: f64,
    from: Anchor,
    curve: Option<Hermite>,
    span: f64,
}

impl<'a> Section<'a> {
    /// The section from `a` to `b` (consecutive points of one branch, `b` further along),
    /// linearizing `a` once.
    pub fn new(
        a: &BranchPoint,
        b: &BranchPoint,
        solver: &'a SolverSettings,
    ) -> Result<Self, String> {
        let watched: Vec<Monitored> = a.readings.iter().map(|r| r.quantity).collect();
        let Some(Monitored::Parameter(parameter)) = watched.first().copied() else {
            return Err("the point carries no reading of its parameter".to_string());
        };
        let settings = Settings::towards(parameter, b.parameter);
        let mut quiet = Quiet;
        let mut walker = Walker {
            settings: &settings,
            solver,
            watched: watched.clone(),
            observer: &mut quiet,
            counts: Counts::default(),
            points: Vec::new(),
            arclength: a.arclength,
            sign: 1.0,
            segments: a.problem.layout.segments,
        };
        let mesh = a.problem.as_ref().clone();
        let from = walker.anchor(
            &mesh,
            a.unknowns.clone(),
            Along::Tangent(&a.tangent),
            a.iterations,
        )?;
        let curve = (a.unknowns.len() == b.unknowns.len()).then(|| {
            Hermite::new(
                &from.y,
                &from.tangent,
                &b.unknowns,
                &b.tangent,
                &from.metric,
            )
        });
        let span = curve
            .as_ref()
            .map_or(b.arclength - a.arclength, Hermite::span);
        Ok(Section {
            settings,
            solver,
            watched,
            arclength: a.arclength,
            from,
            curve,
            span,
        })
    }

    /// The pseudo-arclength from the first point to the second, in the first's metric.
    pub fn span(&self) -> f64 {
        self.span
    }

    /// The point of the branch at pseudo-arclength `sigma` from the first. A trial that fails
    /// with the chord corrector (mostly one it cannot bring to the tolerance in its
    /// iterations; also a tangent that turned or a point that cannot be linearized, which the
    /// second try meets again) is corrected again with exact Newton steps from the same
    /// predictor (a walk would shorten its step instead; a trial has no other way): at
    /// tolerance `1e-12` the map's `nu0 = 0.46` branch has trials whose chord corrector stalls
    /// at `1e-11` after its ten iterations.
    pub fn at(&self, sigma: f64) -> Result<BranchPoint, String> {
        let mut quiet = Quiet;
        let mut walker = self.walker(&mut quiet);
        let prediction = || match &self.curve {
            Some(c) => Prediction::Between(c),
            None => Prediction::Tangent,
        };
        let anchor = match walker.at_arclength(&self.from, sigma, prediction()) {
            Ok(anchor) => anchor,
            Err(_) => {
                let exact = corrector::exact_settings(self.solver.tolerance);
                walker.at_arclength_by(&self.from, sigma, prediction(), exact)?
            }
        };
        Ok(walker.point(&anchor, PointKind::Step, sigma))
    }

    fn walker<'w>(&'w self, observer: &'w mut Quiet) -> Walker<'w, Quiet> {
        Walker {
            settings: &self.settings,
            solver: self.solver,
            watched: self.watched.clone(),
            observer,
            counts: Counts::default(),
            points: Vec::new(),
            arclength: self.arclength,
            sign: 1.0,
            segments: self.from.problem.layout.segments,
        }
    }
}

struct Walker<'a, O> {
    settings: &'a Settings,
    solver: &'a SolverSettings,
    watched: Vec<Monitored>,
    observer: &'a mut O,
    counts: Counts,
    points: Vec<BranchPoint>,
    /// Pseudo-arclength of the current point.
    arclength: f64,
    /// The direction of the parameter at the start.
    sign: f64,
    /// The segments per chain of the mesh the walk is on.
    segments: usize,
}

impl<O: Observer> Walker<'_, O> {
    fn finish(self, stop: BranchStop, message: Option<String>) -> BranchOutcome {
        BranchOutcome {
            points: self.points,
            stop,
            message,
            counts: self.counts,
            segments: self.segments,
        }
    }

    /// The point `y` on the mesh `mesh`, linearized: its row scales, Jacobian, tangent
    /// (oriented `along`) and readings. Where the Jacobian has no one-dimensional null space (a
    /// branch point), the secant from the point before stands in for the tangent.
    fn anchor(
        &mut self,
        mesh: &ShootingProblem,
        y: DVector<f64>,
        along: Along,
        iterations: u64,
    ) -> Result<Anchor, String> {
        let finest = mesh.integrator.rtol;
        let integrated = mesh
            .integrate(&y, finest, true)
            .map_err(|e| e.to_string())?;
        self.counts.linearizations += 1;
        self.counts.work += integrated.rhs_evaluations;
        let scales = residual::component_scales(&integrated.point, &integrated.chains);
        let problem = mesh.clone().with_scales(scales);
        let (f, jacobian) = problem.assemble(&integrated);
        let jacobian = jacobian.expect("integrated with derivatives");
        let metric = Metric::at(&problem, &y);
        let (previous, before) = match along {
            Along::Direction => (None, None),
            Along::Tangent(t) => (Some(t), None),
            Along::After(a) => (Some(&a.tangent), Some(&a.y)),
        };
        let tangent = predictor::tangent(&jacobian, &metric, previous, self.sign)
            .or_else(|| before.and_then(|b| predictor::secant(b, &y, &metric)))
            .ok_or_else(|| "the branch has no tangent here (a branch point?)".to_string())?;
        let readings = fold::read(&problem, &integrated, &tangent, &self.watched);
        Ok(Anchor {
            problem: Arc::new(problem),
            residual: f,
            y,
            jacobian,
            tangent,
            metric,
            readings,
            iterations,
            residuals: Vec::new(),
        })
    }

    fn point(&self, anchor: &Anchor, kind: PointKind, sigma: f64) -> BranchPoint {
        BranchPoint {
            kind,
            arclength: self.arclength + sigma,
            parameter: anchor.y[anchor.y.len() - 1],
            problem: anchor.problem.clone(),
            unknowns: anchor.y.clone(),
            tangent: anchor.tangent.clone(),
            readings: anchor.readings.clone(),
            iterations: anchor.iterations,
        }
    }

    /// Hands a point to the observer and keeps it.
    fn emit(&mut self, anchor: &Anchor, kind: PointKind, sigma: f64) -> ControlFlow<()> {
        let point = self.point(anchor, kind, sigma);
        let flow = self.observer.accepted(&point);
        self.points.push(point);
        flow
    }

    /// `Stop(value)` if `value` is a stop, else `kind`.
    fn stop_or(&self, value: f64, kind: PointKind) -> PointKind {
        if self.settings.stops.contains(&value) {
            PointKind::Stop(value)
        } else {
            kind
        }
    }

    fn newton(&self) -> crate::root::NewtonSettings {
        corrector::settings(self.solver.tolerance)
    }

    /// The point at pseudo-arclength `sigma` from `from` along its tangent, predicted by
    /// `curve` (or the tangent itself).
    fn at_arclength(
        &mut self,
        from: &Anchor,
        sigma: f64,
        curve: Prediction,
    ) -> Result<Anchor, String> {
        let newton = self.newton();
        self.at_arclength_by(from, sigma, curve, newton)
    }

    /// [`Self::at_arclength`] with Newton's settings `newton`.
    fn at_arclength_by(
        &mut self,
        from: &Anchor,
        sigma: f64,
        curve: Prediction,
        newton: crate::root::NewtonSettings,
    ) -> Result<Anchor, String> {
        let condition = Condition::arclength(&from.y, &from.tangent, &from.metric, sigma);
        let predictor = match curve {
            Prediction::Between(c) => c.at(sigma),
            Prediction::Beyond(c) => {
                // The point of the extended curve that meets the arclength condition.
                let row = from.metric.lower(&from.tangent);
                let along = |u: f64| row.dot(&(c.at(u) - &from.y)) - sigma;
                let (mut u0, mut u1) = (c.span(), c.span() + sigma);
                let (mut f0, mut f1) = (along(u0), along(u1));
                for _ in 0..8 {
                    if f1.abs() <= 1e-14 || f1 == f0 {
                        break;
                    }
                    let u2 = u1 - f1 * (u1 - u0) / (f1 - f0);
                    (u0, f0) = (u1, f1);
                    u1 = u2;
                    f1 = along(u1);
                }
                c.at(u1)
            }
            Prediction::Tangent => &from.y + &from.tangent * sigma,
        };
        let corrected = correct(
            &from.problem,
            &condition,
            predictor,
            &from.jacobian,
            newton,
            self.settings.max_corrector_iterations,
        );
        match corrected {
            Ok(c) => {
                self.counts += c.counts;
                let mesh = from.problem.as_ref().clone();
                let mut anchor = self.anchor(&mesh, c.y, Along::After(from), c.iterations)?;
                anchor.residuals = c.residuals;
                let turn = from.metric.dot(&from.tangent, &anchor.tangent)
                    / from.metric.norm(&anchor.tangent);
                if turn < MIN_TURN_COSINE {
                    return Err(format!(
                        "the tangent turned by {:.0} degrees",
                        turn.acos().to_degrees()
                    ));
                }
                Ok(anchor)
            }
            Err(f) => {
                self.counts += f.counts;
                Err(f.reason)
            }
        }
    }

    /// The point where the parameter is `value`, between `from` and `to`, predicted by
    /// `curve` at `sigma`.
    fn land(
        &mut self,
        (from, to): (&Anchor, &Anchor),
        curve: &Hermite,
        sigma: f64,
        value: f64,
    ) -> Result<Anchor, String> {
        let near = if sigma <= 0.5 * curve.span() {
            from
        } else {
            to
        };
        let corrected = correct(
            &near.problem,
            &Condition::Value { value },
            curve.at(sigma),
            &near.jacobian,
            corrector::exact_settings(self.solver.tolerance),
            self.settings.max_corrector_iterations,
        );
        match corrected {
            Ok(c) => {
                self.counts += c.counts;
                let mesh = near.problem.as_ref().clone();
                let landed = self.anchor(&mesh, c.y, Along::After(from), c.iterations)?;
                let condition = Condition::Value { value };
                let (y, counts) = corrector::polish(
                    &landed.problem,
                    &condition,
                    &landed.y,
                    (&landed.residual, &landed.jacobian),
                    self.solver.tolerance,
                );
                self.counts += counts;
                if y == landed.y {
                    return Ok(landed);
                }
                // The reported point's readings and residual are those of the polished one.
                self.anchor(&mesh, y, Along::After(from), c.iterations)
            }
            Err(f) => {
                self.counts += f.counts;
                Err(format!(
                    "{} = {value} could not be solved: {}",
                    self.settings.parameter, f.reason
                ))
            }
        }
    }

    /// For a step from `from` to `to` that ends in contact: whether the contact comes before
    /// the target (if the step crosses it), judged at the point of the step where the target
    /// lies; beyond the target the branch ends anyway.
    fn contact_before_target(&mut self, from: &Anchor, to: &Anchor) -> bool {
        let target = self.settings.target;
        let last = from.y.len() - 1;
        let (a, b) = (from.y[last], to.y[last]);
        if (a - target) * (b - target) > 0.0 {
            return true;
        }
        let curve = Hermite::new(&from.y, &from.tangent, &to.y, &to.tangent, &from.metric);
        let Some(sigma) = curve.crossing(last, target) else {
            return true;
        };
        match self.at_arclength(from, sigma, Prediction::Between(&curve)) {
            Ok(at_target) => {
                let point = self.point(&at_target, PointKind::Step, sigma);
                self.observer.in_contact(&point)
            }
            Err(_) => true,
        }
    }

    /// The last point before the shape touches itself, between `from` (clear) and `to` (in
    /// contact), by bisection in the pseudo-arclength to `1e-8` of the step.
    fn last_clear(&mut self, from: &Anchor, h: f64) -> (Anchor, f64) {
        let (mut lo, mut hi) = (0.0, h);
        let mut clear: Option<(Anchor, f64)> = None;
        while hi - lo > 1e-8 * h {
            let mid = 0.5 * (lo + hi);
            match self.at_arclength(from, mid, Prediction::Tangent) {
                Ok(a) => {
                    let point = self.point(&a, PointKind::Step, mid);
                    if self.observer.in_contact(&point) {
                        hi = mid;
                    } else {
                        lo = mid;
                        clear = Some((a, mid));
                    }
                }
                Err(_) => hi = mid,
            }
        }
        clear.unwrap_or_else(|| (from.clone(), 0.0))
    }

    /// Everything the step from `from` to `to` (pseudo-arclength `h` along `curve`) crosses,
    /// in branch order: the folds first, then the stops and the target on each piece between
    /// the parameter's own folds (where it turns, a value can be crossed twice in one step).
    fn events(&mut self, from: &Anchor, to: &Anchor, curve: &Hermite) -> Vec<(f64, Event)> {
        let mut events = self.folds(from, to, curve);
        let last = from.y.len() - 1;
        let mut pieces = vec![(0.0, from.y[last])];
        for (sigma, event) in &events {
            if let Event::Fold(Monitored::Parameter(_), anchor) = event {
                pieces.push((*sigma, anchor.y[last]));
            }
        }
        pieces.push((curve.span(), to.y[last]));
        let crossings = |v: f64| {
            pieces.windows(2).filter_map(move |w| {
                let ((s0, a), (s1, b)) = (w[0], w[1]);
                let crossed = (a - v) * (b - v) < 0.0 || (b == v && a != v);
                crossed.then(|| {
                    curve
                        .crossing_in(last, v, (s0, s1))
                        .unwrap_or_else(|| s0 + (s1 - s0) * (v - a) / (b - a))
                })
            })
        };
        let mut crossed: Vec<(f64, Event)> = Vec::new();
        for &v in &self.settings.stops {
            if v != self.settings.target {
                // (the target is landed on as the target)
                crossed.extend(crossings(v).map(|sigma| (sigma, Event::Stop(v))));
            }
        }
        let t = self.settings.target;
        crossed.extend(crossings(t).map(|sigma| (sigma, Event::Target(t))));
        events.extend(crossed);
        events.sort_by(|x, y| x.0.total_cmp(&y.0));
        events
    }

    /// The folds of the watched quantities in the step from `from` to `to`, each located.
    fn folds(&mut self, from: &Anchor, to: &Anchor, curve: &Hermite) -> Vec<(f64, Event)> {
        let h = curve.span();
        let mut events = Vec::new();
        let noise = 1e3 * from.problem.integrator.rtol;
        for quantity in fold::turning(&from.readings, &to.readings) {
            let slope_of = |a: &Anchor| {
                a.readings
                    .iter()
                    .find(|r| r.quantity == quantity)
                    .map_or(0.0, |r| r.slope)
            };
            let mut trials: Vec<(f64, Anchor)> = Vec::new();
            let located = fold::locate(
                |sigma| {
                    let anchor = self.at_arclength(from, sigma, Prediction::Between(curve))?;
                    let slope = slope_of(&anchor);
                    trials.push((sigma, anchor));
                    Ok::<f64, String>(slope)
                },
                (slope_of(from), slope_of(to)),
                h,
                noise,
            );
            // A fold that cannot be located is still reported, at the better of its ends.
            let (sigma, anchor) = match located {
                Ok((sigma, _)) => match trials.into_iter().find(|(s, _)| *s == sigma) {
                    Some(trial) => trial,
                    None => (
                        sigma,
                        if sigma == 0.0 {
                            from.clone()
                        } else {
                            to.clone()
                        },
                    ),
                },
                Err(_) => {
                    if slope_of(from).abs() <= slope_of(to).abs() {
                        (0.0, from.clone())
                    } else {
                        (h, to.clone())
                    }
                }
            };
            events.push((sigma, Event::Fold(quantity, Box::new(anchor))));
        }
        events
    }

    /// The number of segments the point needs, if more than its mesh has.
    fn finer_mesh(&self, anchor: &Anchor) -> Option<usize> {
        if self.solver.segments.is_some() {
            return None;
        }
        let point = anchor.problem.layout.decode(&anchor.y);
        let tension = point
            .params
            .sigma
            .max(0.5 * point.params.eta * point.params.eta);
        let wanted = auto_segments(point.length, tension);
        let current = anchor.problem.layout.segments;
        (wanted > current && current < MAX_SEGMENTS)
            .then(|| (wanted + wanted.div_ceil(4)).min(MAX_SEGMENTS))
    }

    /// The point of `anchor` on a mesh of `segments` segments.
    fn refine(&mut self, anchor: &Anchor, segments: usize) -> Result<Anchor, String> {
        let (mesh, y, work) = anchor
            .problem
            .refined(&anchor.y, segments)
            .map_err(|e| e.to_string())?;
        self.counts.work += work;
        // The old tangent carried onto the new mesh orients the new one: the refined point a
        // small way along it, less the refined point.
        let eps = 1e-6;
        let (_, ahead, work) = anchor
            .problem
            .refined(&(&anchor.y + &anchor.tangent * eps), segments)
            .map_err(|e| e.to_string())?;
        self.counts.work += work;
        let reference = (ahead - &y) / eps;
        let mut refined = self.anchor(&mesh, y, Along::Tangent(&reference), anchor.iterations)?;
        if refined.residual.amax() > self.solver.tolerance {
            let value = refined.y[refined.y.len() - 1];
            let corrected = correct(
                &refined.problem,
                &Condition::Value { value },
                refined.y.clone(),
                &refined.jacobian,
                self.newton(),
                self.settings.max_corrector_iterations,
            );
            let corrected = match corrected {
                Ok(c) => c,
                Err(f) => {
                    self.counts += f.counts;
                    return Err(f.reason);
                }
            };
            self.counts += corrected.counts;
            let tangent = refined.tangent.clone();
            refined = self.anchor(
                &mesh,
                corrected.y,
                Along::Tangent(&tangent),
                anchor.iterations,
            )?;
        }
        Ok(refined)
    }

    fn walk(mut self, mesh: ShootingProblem, y0: DVector<f64>) -> BranchOutcome {
        let mut current = match self.anchor(&mesh, y0, Along::Direction, 0) {
            Ok(a) => a,
            Err(e) => return self.finish(BranchStop::SolveFailed, Some(e)),
        };
        let lambda0 = current.y[current.y.len() - 1];
        // A point is one point: landing on a stop value is reported as the stop, also at the
        // start or the target.
        let start_kind = self.stop_or(lambda0, PointKind::Start);
        if self.emit(&current, start_kind, 0.0).is_break() {
            return self.finish(BranchStop::Interrupted, None);
        }
        if self.settings.target == lambda0 {
            return self.finish(BranchStop::Target, None);
        }
        let s = self.settings;
        let mut control = StepControl::new(s.initial_step, s.min_step, s.max_step);
        let mut steps = 0;
        // The curve of the last step, which predicts the next one.
        let mut last_curve: Option<Hermite> = None;
        loop {
            if steps >= s.max_points {
                return self.finish(BranchStop::MaxPoints, None);
            }
            let h = control.step;
            let prediction = match &last_curve {
                Some(c) if h <= 2.0 * c.span() => Prediction::Beyond(c),
                _ => Prediction::Tangent,
            };
            let next = match self.at_arclength(&current, h, prediction) {
                Ok(next) => next,
                Err(e) => {
                    last_curve = None;
                    if !control.failed() {
                        let message = format!(
                            "at {} = {}: {e}",
                            s.parameter,
                            current.y[current.y.len() - 1]
                        );
                        return self.finish(BranchStop::MinStep, Some(message));
                    }
                    continue;
                }
            };
            let history = next.residuals.clone();
            let contact = {
                let point = self.point(&next, PointKind::Step, h);
                self.observer.in_contact(&point) && self.contact_before_target(&current, &next)
            };
            let (end, end_sigma) = if contact {
                self.last_clear(&current, h)
            } else {
                (next, h)
            };
            let curve = Hermite::new(
                &current.y,
                &current.tangent,
                &end.y,
                &end.tangent,
                &current.metric,
            );
            for (sigma, event) in self.events(&current, &end, &curve) {
                let (anchor, kind, last) = match event {
                    Event::Fold(quantity, anchor) => (*anchor, PointKind::Fold(quantity), false),
                    Event::Stop(v) | Event::Target(v) => {
                        let target = matches!(event, Event::Target(_));
                        let kind = match target {
                            true => self.stop_or(v, PointKind::Target),
                            false => PointKind::Stop(v),
                        };
                        match self.land((&current, &end), &curve, sigma, v) {
                            Ok(a) => (a, kind, target),
                            Err(e) => return self.finish(BranchStop::SolveFailed, Some(e)),
                        }
                    }
                };
                if self.emit(&anchor, kind, sigma).is_break() {
                    return self.finish(BranchStop::Interrupted, None);
                }
                if last {
                    return self.finish(BranchStop::Target, None);
                }
            }
            let kind = if contact {
                PointKind::Contact
            } else {
                PointKind::Step
            };
            if self.emit(&end, kind, end_sigma).is_break() {
                return self.finish(BranchStop::Interrupted, None);
            }
            if contact {
                return self.finish(BranchStop::SelfContact, None);
            }
            self.arclength += end_sigma;
            steps += 1;
            control.accepted(&history);
            last_curve = Some(curve);
            current = end;
            if let Some(segments) = self.finer_mesh(&current) {
                last_curve = None;
                match self.refine(&current, segments) {
                    Ok(refined) => {
                        current = refined;
                        self.segments = segments;
                    }
                    Err(e) => {
                        let message = format!("{segments} segments: {e}");
                        return self.finish(BranchStop::SolveFailed, Some(message));
                    }
                }
            }
        }
    }
}
