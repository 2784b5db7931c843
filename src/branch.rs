//! One branch as a job: the run's shape (solved as `spindle solve` would), then one
//! continuation arm per target of its `[branch]`, every point recorded with the observables
//! of a solve. Nothing here prints or writes; [`follow`] hands each point to a callback as it
//! comes (for a progress bar, or to stop early) and returns them all.

use crate::continuation::fold::{Monitored, Reading};
use crate::continuation::{self, BranchPoint, BranchStop, Observer, PointKind};
use crate::observables::{Shape, shape};
use crate::root::Counts;
use crate::run::{BranchSettings, Run};
use crate::scene::Parameter;
use crate::solve::{SolveReport, solve};
use nalgebra::DVector;
use std::ops::ControlFlow;
use std::time::Instant;

/// A recorded point of a branch.
#[derive(Clone, Debug)]
pub struct Point {
    /// What it is.
    pub kind: PointKind,
    /// The arm it belongs to (0 for the start).
    pub arm: usize,
    /// Scaled pseudo-arclength from the start, negative along the first of two arms.
    pub arclength: f64,
    /// The parameter's value.
    pub parameter: f64,
    /// Shooting segments per chain.
    pub segments: usize,
    /// Corrector iterations that found it.
    pub iterations: u64,
    /// The watched quantities with their slopes along the arm.
    pub readings: Vec<Reading>,
    /// The unknowns of the square problem of the point's scene (the run's scene with the
    /// parameter at its value) on `segments` segments: a start for a solve there.
    pub unknowns: DVector<f64>,
    /// Observables and contour.
    pub shape: Shape,
}

impl Point {
    /// The reading of a watched quantity at this point.
    pub fn reading(&self, quantity: Monitored) -> Option<&Reading> {
        self.readings.iter().find(|r| r.quantity == quantity)
    }
}

/// How one arm ended.
#[derive(Clone, Debug)]
pub struct Arm {
    /// Its target.
    pub target: f64,
    /// Why it ended.
    pub stop: BranchStop,
    /// Details.
    pub message: Option<String>,
    /// Its points (the start not counted).
    pub points: usize,
    /// The evaluations it made.
    pub counts: Counts,
}

/// A whole branch.
#[derive(Clone, Debug)]
pub struct BranchReport {
    /// The parameter.
    pub parameter: Parameter,
    /// The solve of the run's own scene, where the arms start.
    pub start: SolveReport,
    /// Every point in branch order: the first arm backwards, the start, the second arm.
    pub points: Vec<Point>,
    /// The arms in the order of `[branch] to`.
    pub arms: Vec<Arm>,
    /// Why the branch ended: [`BranchStop::Target`] if every arm reached its target, else the
    /// first other reason (`None` if the start could not be solved).
    pub stop: Option<BranchStop>,
    /// Wall-clock time.
    pub wall_seconds: f64,
}

impl BranchReport {
    /// The folds, in branch order.
    pub fn folds(&self) -> impl Iterator<Item = (usize, &Point, Monitored)> {
        self.points
            .iter()
            .enumerate()
            .filter_map(|(i, p)| match p.kind {
                PointKind::Fold(q) => Some((i, p, q)),
                _ => None,
            })
    }

    /// The points landed on a stop value, in branch order.
    pub fn stops(&self) -> impl Iterator<Item = (usize, &Point, f64)> {
        self.points
            .iter()
            .enumerate()
            .filter_map(|(i, p)| match p.kind {
                PointKind::Stop(v) => Some((i, p, v)),
                _ => None,
            })
    }

    /// Every point that landed on `value` (each crossing of it), in branch order.
    pub fn at_stop(&self, value: f64) -> impl Iterator<Item = &Point> {
        self.stops().filter(move |s| s.2 == value).map(|s| s.1)
    }
}

/// Records the shape of every point an arm passes, and tells the walk where shapes touch.
struct Recorder<'a> {
    tolerance: f64,
    arm: usize,
    sign: f64,
    points: Vec<Point>,
    progress: &'a mut dyn FnMut(&Point) -> ControlFlow<()>,
    /// The last shape recorded, by its unknowns (a point is asked about contact, then
    /// accepted).
    last: Option<(DVector<f64>, Shape)>,
}

impl Recorder<'_> {
    fn shape_of(&mut self, point: &BranchPoint) -> Option<Shape> {
        if let Some((x, s)) = &self.last {
            if *x == point.unknowns {
                return Some(s.clone());
            }
        }
        let recorded = point.problem.record(&point.unknowns).ok()?;
        let s = shape(&recorded, point.problem.layout.symmetry, self.tolerance);
        self.last = Some((point.unknowns.clone(), s.clone()));
        Some(s)
    }
}

impl Observer for Recorder<'_> {
    fn in_contact(&mut self, point: &BranchPoint) -> bool {
        self.shape_of(point)
            .is_some_and(|s| s.observables.self_contact)
    }

    fn accepted(&mut self, point: &BranchPoint) -> ControlFlow<()> {
        // A point's shape was integrated at every step already; it fails to record only if the
        // integrator fails at the finest accuracy, and is then left out.
        let Some(shape) = self.shape_of(point) else {
            return ControlFlow::Continue(());
        };
        let recorded = Point {
            kind: point.kind,
            arm: self.arm,
            arclength: self.sign * point.arclength,
            parameter: point.parameter,
            segments: point.problem.layout.segments,
            iterations: point.iterations,
            readings: point.readings.clone(),
            unknowns: point.square_unknowns(),
            shape,
        };
        let flow = (self.progress)(&recorded);
        self.points.push(recorded);
        flow
    }
}

/// Follows the branch of `run` (which must have a `[branch]`): its start as `spindle solve`
/// would solve it, then each arm in turn. `progress` sees every point as it is recorded and may
/// stop the walk (the report then ends with [`BranchStop::Interrupted`]).
pub fn follow(
    run: &Run,
    settings: &BranchSettings,
    progress: &mut dyn FnMut(&Point) -> ControlFlow<()>,
) -> BranchReport {
    let started = Instant::now();
    let start = solve(run);
    let mut report = BranchReport {
        parameter: settings.parameter,
        points: Vec::new(),
        arms: Vec::new(),
        stop: None,
        wall_seconds: 0.0,
        start,
    };
    if !report.start.converged() {
        report.wall_seconds = started.elapsed().as_secs_f64();
        return report;
    }
    let problem = crate::solve::problem_for(run, report.start.segments);
    let two_arms = settings.to.len() > 1;
    let mut arms_points: Vec<Vec<Point>> = Vec::new();
    for (arm, &target) in settings.to.iter().enumerate() {
        let continuation = continuation::Settings {
            stops: settings.stops.clone(),
            max_points: settings.max_points,
            max_step: settings.max_step,
            min_step: settings.min_step,
            initial_step: continuation::DEFAULT_INITIAL_STEP
                .clamp(settings.min_step, settings.max_step),
            ..continuation::Settings::towards(settings.parameter, target)
        };
        let mut recorder = Recorder {
            tolerance: run.solver.tolerance,
            arm,
            sign: if two_arms && arm == 0 { -1.0 } else { 1.0 },
            points: Vec::new(),
            progress: &mut *progress,
            last: None,
        };
        let outcome = continuation::continue_branch(
            &problem,
            &report.start.unknowns,
            &continuation,
            &run.solver,
            &mut recorder,
        );
        let mut points = recorder.points;
        if arm > 0 {
            // The start (and a stop at its value) belongs to the first arm.
            points.retain(|p| p.arclength != 0.0);
        }
        report.arms.push(Arm {
            target,
            stop: outcome.stop,
            message: outcome.message,
            points: points.iter().filter(|p| p.arclength != 0.0).count(),
            counts: outcome.counts,
        });
        arms_points.push(points);
        if outcome.stop == BranchStop::Interrupted {
            break;
        }
    }
    // With one arm the points run from the start; with two, the first arm backwards to the
    // start, then the second.
    for (arm, points) in arms_points.into_iter().enumerate() {
        if two_arms && arm == 0 {
            report.points.extend(points.into_iter().rev());
        } else {
            report.points.extend(points);
        }
    }
    report.stop = Some(
        report
            .arms
            .iter()
            .map(|a| a.stop)
            .find(|s| *s != BranchStop::Target)
            .unwrap_or(BranchStop::Target),
    );
    report.wall_seconds = started.elapsed().as_secs_f64();
    report
}
