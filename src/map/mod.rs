//! The spindle map (the paper's Section "Numerical mapping of spindle shapes"): free prolates
//! at a list of reduced volumes `nu0`, each continued at fixed area and length in the pressure
//! (inflating: `P` falling; on request also deflating), every shape classified
//! ([`classify()`]), and per branch every class boundary and every inflection of `Sigma(nu)` and
//! `P(nu)` located on the branch ([`locate`]).
//!
//! The map is a list of independent [`Job`]s: the free prolate family itself (walked in `nu`
//! from the largest `nu0` to the smallest, landing on each), then one branch per `nu0`. Each
//! job is one shooting problem and needs nothing from another, so jobs run on any number of
//! threads and any subset of them (a shard) on another machine; [`run_job`] is deterministic,
//! so its result does not depend on where it ran.
//!
//! Nothing here prints, writes files or knows the command line.

pub mod classify;
pub mod locate;

use crate::branch::{self, Point};
use crate::continuation::{BranchStop, PointKind};
use crate::observables::Shape;
use crate::run::{BranchSettings, Guess, Run, SolverSettings};
use crate::scene::{Parameter, Quantity, Scene, Symmetry};
use crate::solve::solve;
use classify::{Class, Classification, classify};
use locate::Boundary;
use serde::Serialize;
use std::ops::ControlFlow;
use std::sync::Arc;

/// The default pressure the inflating arms walk to.
pub const DEFAULT_INFLATE_TO: f64 = -3000.0;
/// The default tether radius (a tenth of `l_c`).
pub const DEFAULT_TETHER_RADIUS: f64 = 0.1;

/// What a map computes (the config's `[map]`, with its `[membrane]` and `[solver]`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapSettings {
    /// The reduced volumes of the free prolates the branches start from, ascending, distinct.
    pub nu0: Vec<f64>,
    /// The pressure each inflating arm walks to.
    pub inflate_to: f64,
    /// If set, each branch also deflates, to its start's pressure plus this.
    pub deflate_by: Option<f64>,
    /// A pulled, non-convex shape with its tip inflection below this radius is a tether.
    pub tether_radius: f64,
    /// Whether an inflating arm ends at its first tether (past it the shapes are all tethers).
    pub stop_at_tether: bool,
    /// Whether the free family is walked and classified (needs two `nu0` or more).
    pub family: bool,
    /// Most steps per arm.
    pub max_points: usize,
    /// Largest continuation step.
    pub max_step: f64,
    /// Smallest continuation step.
    pub min_step: f64,
    /// Spontaneous curvature.
    pub c0: f64,
    /// How each solve and step is done.
    pub solver: SolverSettings,
}

impl MapSettings {
    /// A map of `nu0` with the default settings.
    pub fn new(nu0: Vec<f64>) -> Self {
        Self {
            nu0,
            inflate_to: DEFAULT_INFLATE_TO,
            deflate_by: None,
            tether_radius: DEFAULT_TETHER_RADIUS,
            stop_at_tether: true,
            family: true,
            max_points: 2000,
            max_step: crate::continuation::DEFAULT_MAX_STEP,
            min_step: crate::continuation::DEFAULT_MIN_STEP,
            c0: 0.0,
            solver: SolverSettings::default(),
        }
    }

    /// The jobs of the map, in output order.
    pub fn jobs(&self) -> Vec<Job> {
        let family = (self.family && self.nu0.len() >= 2).then_some(Job::Family);
        family
            .into_iter()
            .chain(self.nu0.iter().map(|&nu| Job::Branch(nu)))
            .collect()
    }
}

/// One independent piece of a map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Job {
    /// The free prolate family from the largest `nu0` to the smallest.
    Family,
    /// The fixed-area, fixed-length branch through the free prolate at this `nu0`.
    Branch(f64),
}

impl Job {
    /// The `nu0` column of its rows (the family's rows carry their own reduced volume).
    pub fn nu0(self) -> Option<f64> {
        match self {
            Job::Family => None,
            Job::Branch(nu) => Some(nu),
        }
    }
}

/// The jobs (indices into `jobs`) of shard `k` of `n` (1-based): every `n`-th, starting at
/// `k - 1`, so that the cheap and the dear branches spread over the shards.
/// (None for `k` outside `1..=n`.)
pub fn shard(count: usize, k: usize, n: usize) -> Vec<usize> {
    if k == 0 || k > n {
        return Vec::new();
    }
    (0..count).filter(|i| i % n == k - 1).collect()
}

/// Which way an arm goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ArmKind {
    /// The free family in `nu`.
    Family,
    /// Pressure falling.
    Inflate,
    /// Pressure rising.
    Deflate,
}

impl ArmKind {
    /// Its name in outputs.
    pub fn key(self) -> &'static str {
        match self {
            ArmKind::Family => "family",
            ArmKind::Inflate => "inflate",
            ArmKind::Deflate => "deflate",
        }
    }
}

/// A classified shape of an arm.
#[derive(Clone, Debug)]
pub struct MapPoint {
    /// What it is on its branch.
    pub kind: PointKind,
    /// Pseudo-arclength from the arm's start.
    pub arclength: f64,
    /// The shape.
    pub shape: Shape,
    /// Its class.
    pub class: Classification,
    /// `dSigma/dnu` and `dP/dnu` along the branch (exact, from the tangent), where `nu` moves.
    pub slopes: Option<(f64, f64)>,
    /// `d^2 Sigma/dnu^2` and `d^2 P/dnu^2`: centred differences of the slopes over the
    /// point's neighbours on the arm (the located inflections are exact; these give the sign
    /// in between).
    pub curvatures: Option<(f64, f64)>,
}

/// How an arm ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ArmEnd {
    /// The reason, as [`BranchStop`]'s, or `"tether"`.
    pub stop: String,
    /// Details.
    pub message: Option<String>,
}

/// One arm of a job: its points in walk order and what was located on it.
#[derive(Clone, Debug)]
pub struct MapArm {
    /// Which way.
    pub kind: ArmKind,
    /// Every point, from the start.
    pub points: Vec<MapPoint>,
    /// Class boundaries, inflections and folds, in walk order.
    pub boundaries: Vec<Boundary>,
    /// How it ended.
    pub end: ArmEnd,
}

/// A finished job.
#[derive(Clone, Debug)]
pub struct JobResult {
    /// The job.
    pub job: Job,
    /// Its arms (none if its start could not be solved).
    pub arms: Vec<MapArm>,
    /// Why the start failed, if it did.
    pub failure: Option<String>,
}

/// Runs one job. `cancelled` is asked after every point; once it says yes the arm ends as
/// interrupted and no further arm starts.
pub fn run_job(
    job: Job,
    settings: &MapSettings,
    cancelled: &(dyn Fn() -> bool + Sync),
) -> JobResult {
    let mut result = JobResult {
        job,
        arms: Vec::new(),
        failure: None,
    };
    let (run, arms) = match start_of(job, settings) {
        Ok(start) => start,
        Err(e) => {
            result.failure = Some(e);
            return result;
        }
    };
    for (kind, branch) in arms {
        if cancelled() {
            break;
        }
        result
            .arms
            .push(walk_arm(&run, kind, &branch, settings, cancelled));
    }
    result
}

/// The run a job's arms start from, and its arms.
fn start_of(
    job: Job,
    settings: &MapSettings,
) -> Result<(Run, Vec<(ArmKind, BranchSettings)>), String> {
    let branch = |parameter, to: f64, stops: Vec<f64>| BranchSettings {
        parameter,
        to: vec![to],
        stops,
        max_points: settings.max_points,
        max_step: settings.max_step,
        min_step: settings.min_step,
    };
    let scene = |fixed: &[(Quantity, f64)]| {
        Scene::new(fixed, settings.c0, Symmetry::Mirror).map_err(|e| e.to_string())
    };
    let with_solver = |scene| Run {
        solver: settings.solver,
        ..Run::new(scene)
    };
    match job {
        Job::Family => {
            let top = *settings.nu0.last().ok_or("no nu0")?;
            let bottom = settings.nu0[0];
            let run = with_solver(scene(&[
                (Quantity::ReducedVolume, top),
                (Quantity::Force, 0.0),
            ])?);
            let stops = settings.nu0.clone();
            Ok((
                run,
                vec![(
                    ArmKind::Family,
                    branch(Parameter::Fixed(Quantity::ReducedVolume), bottom, stops),
                )],
            ))
        }
        Job::Branch(nu0) => {
            let free = with_solver(scene(&[
                (Quantity::ReducedVolume, nu0),
                (Quantity::Force, 0.0),
            ])?);
            let report = solve(&free);
            let Some(shape) = report.converged_shape() else {
                return Err(format!(
                    "the free prolate at nu0 = {nu0} did not converge: {}",
                    report.hint.as_deref().unwrap_or(report.status.describe())
                ));
            };
            let o = &shape.observables;
            let (length, pressure) = (o.length, o.pressure);
            if settings.inflate_to >= pressure {
                return Err(format!(
                    "map.inflate_to = {} is not below the free prolate's pressure {pressure} at nu0 = {nu0}: inflating lowers the pressure",
                    settings.inflate_to
                ));
            }
            let mut run = with_solver(scene(&[
                (Quantity::Length, length),
                (Quantity::Pressure, pressure),
            ])?);
            run.guess = Guess::from_previous(Arc::new(crate::guess::previous_from_shape(
                shape,
                settings.c0,
            )));
            let p = Parameter::Fixed(Quantity::Pressure);
            let mut arms = vec![(ArmKind::Inflate, branch(p, settings.inflate_to, Vec::new()))];
            if let Some(by) = settings.deflate_by {
                arms.push((ArmKind::Deflate, branch(p, pressure + by, Vec::new())));
            }
            Ok((run, arms))
        }
    }
}

/// Walks one arm, classifying each point as it comes, then locates what lies between them.
fn walk_arm(
    run: &Run,
    kind: ArmKind,
    settings_branch: &BranchSettings,
    settings: &MapSettings,
    cancelled: &(dyn Fn() -> bool + Sync),
) -> MapArm {
    let tolerance = settings.solver.tolerance;
    let mut reached_tether = false;
    let mut interrupted = false;
    // Every recorded point, classified as it comes (the one arm's points, in walk order).
    let mut classes: Vec<Classification> = Vec::new();
    let mut progress = |p: &Point| {
        if cancelled() {
            interrupted = true;
            return ControlFlow::Break(());
        }
        let c = classify(&p.shape, settings.c0, tolerance, settings.tether_radius);
        let tether = c.tether;
        classes.push(c);
        if settings.stop_at_tether && kind == ArmKind::Inflate && tether {
            reached_tether = true;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    };
    let report = branch::follow(run, settings_branch, &mut progress);
    let mut end = match report.arms.first() {
        Some(a) => ArmEnd {
            stop: stop_key(a.stop),
            message: a.message.clone(),
        },
        None => ArmEnd {
            stop: "solve_failed".to_string(),
            message: Some(format!(
                "the start did not converge: {}",
                report
                    .start
                    .hint
                    .as_deref()
                    .unwrap_or(report.start.status.describe())
            )),
        },
    };
    if reached_tether && !interrupted {
        end = ArmEnd {
            stop: "tether".to_string(),
            message: Some(format!(
                "a tether: the tip is thinner than map.tether_radius = {}",
                settings.tether_radius
            )),
        };
    }
    let walked = report.arm(0);
    if classes.len() != walked.len() {
        classes = walked
            .iter()
            .map(|p| classify(&p.shape, settings.c0, tolerance, settings.tether_radius))
            .collect();
    }
    let mut points: Vec<MapPoint> = walked
        .iter()
        .zip(classes)
        .map(|(p, class)| MapPoint {
            kind: p.kind,
            arclength: p.arclength,
            class,
            shape: p.shape.clone(),
            slopes: locate::slopes(&p.on_branch),
            curvatures: None,
        })
        .collect();
    if kind != ArmKind::Family {
        for i in 0..points.len() {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(points.len() - 1));
            let nu = |k: usize| points[k].shape.observables.reduced_volume;
            if let (Some(sa), Some(sb)) = (points[a].slopes, points[b].slopes)
                && a != b
                && nu(b) != nu(a)
            {
                let dnu = nu(b) - nu(a);
                points[i].curvatures = Some(((sb.0 - sa.0) / dnu, (sb.1 - sa.1) / dnu));
            }
        }
    }
    let boundaries = if interrupted {
        Vec::new()
    } else {
        locate::boundaries(&walked, &points, kind, settings)
    };
    MapArm {
        kind,
        points,
        boundaries,
        end,
    }
}

/// A branch stop's name in outputs (its serde name, as in `branch.json`).
pub fn stop_key(stop: BranchStop) -> String {
    serde_json::to_value(stop)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// For each class, the point of the arm in the middle of its longest stretch of that class
/// (by index), if the class occurs.
pub fn representatives(arm: &MapArm) -> Vec<(Class, &MapPoint)> {
    let mut out = Vec::new();
    for class in Class::ALL {
        let mut best: Option<(usize, usize)> = None;
        let mut start = None;
        for (i, p) in arm.points.iter().enumerate() {
            let here = p.class.class == class;
            match (here, start) {
                (true, None) => start = Some(i),
                (false, Some(s)) => {
                    if best.is_none_or(|(a, b)| i - s > b - a) {
                        best = Some((s, i));
                    }
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            let n = arm.points.len();
            if best.is_none_or(|(a, b)| n - s > b - a) {
                best = Some((s, n));
            }
        }
        if let Some((a, b)) = best {
            out.push((class, &arm.points[(a + b - 1) / 2]));
        }
    }
    out
}
