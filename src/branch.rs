//! One branch as a job: the run's shape (solved as `spindle solve` would), then one
//! continuation arm per target of its `[branch]`, every point recorded with the observables
//! of a solve. Nothing here prints or writes; [`follow`] hands each point to a callback as it
//! comes (for a progress bar, or to stop early) and returns them all.

use crate::continuation::fold::{Monitored, Reading};
use crate::continuation::{self, BranchPoint, BranchStop, Observer, PointKind};
use crate::observables::Shape;
use crate::root::Counts;
use crate::run::{BranchSettings, Run};
use crate::scene::Parameter;
use crate::solve::{ContactWatch, SolveReport, solve};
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
    /// Observables and contour.
    pub shape: Shape,
    /// The point as the continuation has it (the released unknowns, the tangent, the
    /// problem, the watched quantities' readings): for locating what lies between two
    /// points afterwards ([`continuation::Section`]).
    pub on_branch: BranchPoint,
}

impl Point {
    /// The reading of a watched quantity at this point: its value and slope along the arm.
    pub fn reading(&self, quantity: Monitored) -> Option<&Reading> {
        self.on_branch.reading(quantity)
    }

    /// The unknowns of the square problem of the point's scene (the run's scene with the
    /// parameter at its value) on `segments` segments: a start for a solve there.
    pub fn unknowns(&self) -> DVector<f64> {
        self.on_branch.square_unknowns()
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
    /// Why the branch ended (`None` if the start could not be solved): an interrupt if there
    /// was one, else self-contact if an arm ended so, else the first arm's other reason for
    /// not reaching its target, else [`BranchStop::Target`].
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

    /// The points of arm `i` in the order of its own walk, from the start (which the first arm
    /// owns) outwards.
    pub fn arm(&self, i: usize) -> Vec<&Point> {
        let mut first: Vec<&Point> = self.points.iter().filter(|p| p.arm == 0).collect();
        if first.first().is_some_and(|p| p.arclength < 0.0) {
            // The first of two arms runs backwards in branch order.
            first.reverse();
        }
        if i == 0 {
            return first;
        }
        let start = first.first().filter(|p| p.arclength == 0.0).copied();
        start
            .into_iter()
            .chain(self.points.iter().filter(|p| p.arm == i))
            .collect()
    }

    /// Every point that landed on `value` (each crossing of it), in branch order.
    pub fn at_stop(&self, value: f64) -> impl Iterator<Item = &Point> {
        self.stops().filter(move |s| s.2 == value).map(|s| s.1)
    }
}

/// Records the shape of every point an arm passes, and tells the walk where shapes touch.
struct Recorder<'a> {
    watch: ContactWatch,
    arm: usize,
    sign: f64,
    points: Vec<Point>,
    progress: &'a mut dyn FnMut(&Point) -> ControlFlow<()>,
}

impl Observer for Recorder<'_> {
    fn in_contact(&mut self, point: &BranchPoint) -> bool {
        self.watch.in_contact(point)
    }

    fn accepted(&mut self, point: &BranchPoint) -> ControlFlow<()> {
        // A point's shape was integrated at every step already; it fails to record only if the
        // integrator fails at the finest accuracy, and is then left out.
        let Some(shape) = self.watch.shape_of(point) else {
            return ControlFlow::Continue(());
        };
        let recorded = Point {
            kind: point.kind,
            arm: self.arm,
            arclength: self.sign * point.arclength,
            parameter: point.parameter,
            segments: point.problem.layout.segments,
            iterations: point.iterations,
            shape,
            on_branch: point.clone(),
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
    let (problem, x) = match crate::solve::continuation_start_on(run, &report.start) {
        Ok((problem, x, carried)) => {
            report.start.add_counts(crate::root::Counts {
                work: carried,
                ..Default::default()
            });
            (problem, x)
        }
        Err(e) => {
            report.start.status = crate::solve::SolveStatus::RecordFailed;
            report.start.hint = Some(format!(
                "the converged start could not be carried onto the branch's mesh: {e}"
            ));
            report.wall_seconds = started.elapsed().as_secs_f64();
            return report;
        }
    };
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
            watch: ContactWatch::new(run.solver.tolerance),
            arm,
            sign: if two_arms && arm == 0 { -1.0 } else { 1.0 },
            points: Vec::new(),
            progress: &mut *progress,
        };
        let outcome =
            continuation::continue_branch(&problem, &x, &continuation, &run.solver, &mut recorder);
        // The shapes the recorder made to watch for self-contact are work of the arm too.
        let mut counts = outcome.counts;
        counts.work += recorder.watch.work;
        let mut points = recorder.points;
        if arm > 0 && points.first().is_some_and(|p| p.arclength == 0.0) {
            // The start (a stop, if it sits on one) belongs to the first arm.
            points.remove(0);
        }
        report.arms.push(Arm {
            target,
            stop: outcome.stop,
            message: outcome.message,
            points: points.iter().filter(|p| p.arclength != 0.0).count(),
            counts,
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
    report.stop = Some(overall(report.arms.iter().map(|a| a.stop)));
    report.wall_seconds = started.elapsed().as_secs_f64();
    report
}

/// How a branch ended, from how its arms did: an interrupt first (the user stopped it), then
/// self-contact (the branch has no further physical shapes), then the first other failure.
fn overall(stops: impl Iterator<Item = BranchStop> + Clone) -> BranchStop {
    let any = |s: BranchStop| stops.clone().any(|t| t == s);
    if any(BranchStop::Interrupted) {
        BranchStop::Interrupted
    } else if any(BranchStop::SelfContact) {
        BranchStop::SelfContact
    } else {
        stops
            .clone()
            .find(|s| *s != BranchStop::Target)
            .unwrap_or(BranchStop::Target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interrupt_outranks_self_contact_which_outranks_other_ends() {
        use BranchStop::*;
        let of = |s: &[BranchStop]| overall(s.iter().copied());
        assert_eq!(of(&[Target, Target]), Target);
        assert_eq!(of(&[MinStep, SelfContact]), SelfContact);
        assert_eq!(of(&[SelfContact, Interrupted]), Interrupted);
        assert_eq!(of(&[Target, MaxPoints]), MaxPoints);
        assert_eq!(of(&[SolveFailed, MinStep]), SolveFailed);
    }
}
