//! What a run is asked to do, as plain data: the scene, where Newton starts, and the numerical
//! settings. Nothing here computes a shape; [`crate::config`] builds a [`Run`] from TOML,
//! [`crate::guess`] turns its [`Guess`] into a starting point and [`crate::solve`] runs it.

use crate::integrate::IntegratorSettings;
use crate::scene::{MAX_POLE_SLOPE, Parameter, Quantity, Scene};
use crate::series::OffsetRule;
use serde::Serialize;
use std::path::PathBuf;
use std::sync::Arc;

/// Numerical settings of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SolverSettings {
    /// Newton stops once every residual is at most this (the integrator and the pole series
    /// are held ten times tighter, so that the residual is not swamped by their errors).
    pub tolerance: f64,
    /// Shooting segments per chain (pole to matching point), or `None` to choose them from the
    /// start with [`auto_segments`] (and, along a branch, again as the tension grows).
    pub segments: Option<usize>,
    /// Newton iteration limit.
    pub max_iterations: u64,
    /// Highest (odd) power of `s` kept in the pole series of `psi`.
    pub series_order: usize,
    /// A fixed pole offset `s0`, overriding the automatic choice from the tolerance.
    pub pole_offset: Option<f64>,
    /// A fixed integrator tolerance (Dop853's `rtol = atol`, at most [`Self::tolerance`]: the
    /// residual cannot fall below the integrator's error), overriding a tenth of the tolerance;
    /// for studies of what the integrator's accuracy buys (`spindle bench
    /// --integrator-factor`). The error estimate still holds the solve to the tolerance, less
    /// surely above a tenth of it (at the tolerance itself it fell to a tenth of the error on
    /// Table 1 row f at `1e-6`; `validation/bench/integrator/k1.txt`).
    pub integrator_tolerance: Option<f64>,
}

/// The fewest segments [`auto_segments`] chooses (enough for every shape that is not under
/// a large tension).
pub const MIN_AUTO_SEGMENTS: usize = 8;
/// The largest number of segments per chain.
pub const MAX_SEGMENTS: usize = 128;

/// The finest integrator tolerance (Dop853 above round-off).
pub const MIN_INTEGRATOR_TOLERANCE: f64 = 1e-14;

/// Segments per chain for a shape of length `L` under tension `Sigma`, when the run does not
/// set them.
///
/// Under a large positive tension the shape equations are stiff: away from the axis the
/// linearised `psi`–`gamma` system has the growing mode `exp(sqrt(Sigma) s)` (from
/// `psi_ss ~ gamma psi / r`, `gamma ~ Sigma r`), so a shot amplifies its errors, and Newton's
/// linearisation loses its basin, by `exp(sqrt(Sigma) * span)`. Each chain covers `L / 2`;
/// choosing `m >= sqrt(Sigma) L / 4` holds every segment to two e-foldings. (Row (a) of Table
/// 1, `Sigma = 1329`: 33 segments; with 8, four times the span, Newton fails from the same
/// start, with 16 it needs 10 iterations.) At least [`MIN_AUTO_SEGMENTS`], at most
/// [`MAX_SEGMENTS`].
pub fn auto_segments(length: f64, tension: f64) -> usize {
    let e_foldings = length * tension.max(0.0).sqrt() / 4.0;
    // `as` saturates: NaN gives 0, infinity usize::MAX; the clamp does the rest.
    (e_foldings.ceil() as usize).clamp(MIN_AUTO_SEGMENTS, MAX_SEGMENTS)
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            segments: None,
            max_iterations: 60,
            series_order: 7,
            pole_offset: None,
            integrator_tolerance: None,
        }
    }
}

impl SolverSettings {
    /// Integrator tolerance: [`Self::integrator_tolerance`] if set, else a tenth of the Newton
    /// tolerance; kept above round-off.
    pub fn integrator(&self) -> IntegratorSettings {
        let tolerance = self.integrator_tolerance.unwrap_or(0.1 * self.tolerance);
        IntegratorSettings::with_tolerance(tolerance.max(MIN_INTEGRATOR_TOLERANCE))
    }

    /// Pole offset rule: the series' truncation estimate at most a tenth of the tolerance.
    pub fn offset(&self) -> OffsetRule {
        OffsetRule {
            series_order: self.series_order,
            tolerance: (0.1 * self.tolerance).max(1e-15),
            fixed: self.pole_offset,
            s_min: 1e-7,
            s_max: 0.1,
        }
    }

    /// The segments for a shape of length `length` and tension `tension`: the fixed number,
    /// or [`auto_segments`].
    pub fn segments_for(&self, length: f64, tension: f64) -> usize {
        self.segments
            .unwrap_or_else(|| auto_segments(length, tension))
    }
}

/// How the starting nodes are built.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// From a spheroid ([`crate::guess`]).
    Spheroid,
    /// By single shooting from the guessed scalars.
    Shooting,
    /// Interpolated from an earlier shape ([`Guess::previous`]).
    Previous,
}

/// Which family of shapes a run follows from the sphere: it picks the spheroid Newton starts
/// from, and for a free vesicle the family it reaches its reduced volume along
/// ([`crate::solve`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Elongated along the axis: prolate, then peanut, then a tube.
    #[default]
    Prolate,
    /// Flattened: oblate, then discocyte (dimpled poles).
    Oblate,
}

/// The largest magnitude of the starting scalar `key` of a [`Guess`] (`pole_slope`,
/// `pole_slope_south`, `eta`, `tension`, `pressure`, `length`), whether from `[guess]` or a
/// `guess.from` summary: the limits of the fixed quantities ([`Quantity::limit`]), and
/// [`MAX_POLE_SLOPE`]. `None` for another key.
pub fn start_limit(key: &str) -> Option<f64> {
    match key {
        "pole_slope" | "pole_slope_south" => Some(MAX_POLE_SLOPE),
        "eta" => Some(Quantity::Force.limit()),
        "tension" => Some(Quantity::Tension.limit()),
        "pressure" => Some(Quantity::Pressure.limit()),
        "length" => Some(Quantity::Length.limit()),
        _ => None,
    }
}

/// The config's `[guess]`: optional starting values of the scalars.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Guess {
    /// Pole slope `a` (north pole).
    pub pole_slope: Option<f64>,
    /// Pole slope at the south pole (`symmetry = "none"`).
    pub pole_slope_south: Option<f64>,
    /// `eta` (the force).
    pub eta: Option<f64>,
    /// Tension.
    pub tension: Option<f64>,
    /// Pressure.
    pub pressure: Option<f64>,
    /// Length.
    pub length: Option<f64>,
    /// Node profile (default: the previous shape if there is one, else the spheroid).
    pub profile: Option<Profile>,
    /// Where [`Self::previous`] was read from.
    pub from: Option<PathBuf>,
    /// An earlier shape to start from (its contour gives the nodes).
    #[serde(skip)]
    pub previous: Option<Arc<PreviousShape>>,
    /// Reach the scene by continuation: solve it first with this parameter at this value
    /// (from the rest of the guess), then follow the branch to the scene's own value.
    pub continue_from: Option<(Parameter, f64)>,
}

impl Guess {
    /// A start from an earlier shape: its contour gives the nodes, its scalars the starting
    /// values of the unknowns (what the scene fixes keeps the scene's value).
    pub fn from_previous(previous: Arc<PreviousShape>) -> Self {
        let mut guess = Guess {
            profile: Some(Profile::Previous),
            from: previous.source.clone(),
            previous: Some(previous),
            ..Guess::default()
        };
        guess.fill_from_previous();
        guess
    }

    /// Sets every scalar not given to the earlier shape's ([`Self::previous`]), if there is one.
    pub fn fill_from_previous(&mut self) {
        let Some(p) = &self.previous else {
            return;
        };
        self.pole_slope = self.pole_slope.or(Some(p.pole_slope));
        self.pole_slope_south = self.pole_slope_south.or(p.pole_slope_south);
        self.eta = self.eta.or(Some(p.eta));
        self.tension = self.tension.or(Some(p.tension));
        self.pressure = self.pressure.or(Some(p.pressure));
        self.length = self.length.or(Some(p.length));
    }

    /// Whether the run gives any starting value at all (else the start is spindle's own).
    pub fn is_default(&self) -> bool {
        *self == Guess::default()
    }
}

/// The dynamic state of a shape at arclength `s` from the north pole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Arclength from the north pole.
    pub s: f64,
    /// Tilt angle.
    pub psi: f64,
    /// `d psi / ds`.
    pub psi_s: f64,
    /// The multiplier function `gamma`.
    pub gamma: f64,
    /// Distance from the axis.
    pub r: f64,
}

/// A converged shape to start Newton from: its scalars and its state along the meridian, from
/// an earlier run's `--out` directory or from a shape in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct PreviousShape {
    /// The directory it was read from (`None` for a shape in memory).
    pub source: Option<PathBuf>,
    /// North pole slope.
    pub pole_slope: f64,
    /// South pole slope, if the shape has no mirror symmetry.
    pub pole_slope_south: Option<f64>,
    /// `eta`.
    pub eta: f64,
    /// Tension.
    pub tension: f64,
    /// Pressure.
    pub pressure: f64,
    /// Spontaneous curvature.
    pub c0: f64,
    /// Length.
    pub length: f64,
    /// The state along the meridian, in increasing arclength.
    pub samples: Vec<Sample>,
    /// The solve it came from, when it is in memory: its unknowns and last Jacobian, which
    /// start a scene nearby on the same mesh without a linearization
    /// ([`crate::solve::SolveReport::as_previous`]).
    pub linearized: Option<Arc<crate::shooting::Linearized>>,
}

/// The config's `[branch]`: a continuation from the run's shape.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchSettings {
    /// The quantity continued in (a fixed quantity of the scene, or the spontaneous curvature).
    pub parameter: Parameter,
    /// One arm per value: each follows the branch from the start until the parameter reaches it.
    pub to: Vec<f64>,
    /// Values of the parameter to land on exactly, on every arm.
    pub stops: Vec<f64>,
    /// Most steps per arm.
    pub max_points: usize,
    /// Largest step, in the scaled pseudo-arclength.
    pub max_step: f64,
    /// Smallest step: an arm whose step falls below it ends there.
    pub min_step: f64,
}

/// A complete, checked description of one solve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Run {
    /// What is fixed.
    pub scene: Scene,
    /// The family of shapes to follow.
    pub family: Family,
    /// Where Newton starts.
    pub guess: Guess,
    /// How hard it tries.
    pub solver: SolverSettings,
    /// A branch to follow from the shape (`spindle branch`).
    pub branch: Option<BranchSettings>,
}

impl Run {
    /// A run of `scene` with the default guess and settings.
    pub fn new(scene: Scene) -> Self {
        Self {
            scene,
            family: Family::default(),
            guess: Guess::default(),
            solver: SolverSettings::default(),
            branch: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_documented_ones() {
        // README "Config reference": tolerance 1e-10, segments from the start, 60 iterations,
        // order 7, s0 chosen automatically.
        let d = SolverSettings::default();
        assert_eq!(d.tolerance, 1e-10);
        assert_eq!(d.segments, None);
        assert_eq!(d.max_iterations, 60);
        assert_eq!(d.series_order, 7);
        assert_eq!(d.pole_offset, None);
        assert!(Guess::default().is_default());
    }

    #[test]
    fn auto_segments_follow_the_tension() {
        // No growing mode without positive tension: the minimum.
        assert_eq!(auto_segments(3.62, -5.1), MIN_AUTO_SEGMENTS);
        assert_eq!(auto_segments(3.62, 0.0), MIN_AUTO_SEGMENTS);
        // Two e-foldings of exp(sqrt(Sigma) s) per segment over a chain of L / 2:
        // sqrt(1328.64) * 3.62 / 4 = 32.99 -> 33.
        assert_eq!(auto_segments(3.62, 1328.64), 33);
        assert_eq!(auto_segments(3.62, 215.6), 14);
        assert_eq!(auto_segments(3.62, 1e9), MAX_SEGMENTS);
        assert_eq!(auto_segments(f64::NAN, 1.0), MIN_AUTO_SEGMENTS);
        assert_eq!(auto_segments(3.62, f64::INFINITY), MAX_SEGMENTS);
        let fixed = SolverSettings {
            segments: Some(5),
            ..SolverSettings::default()
        };
        assert_eq!(fixed.segments_for(3.62, 1328.64), 5);
        assert_eq!(SolverSettings::default().segments_for(3.62, 1328.64), 33);
    }

    #[test]
    fn integrator_runs_at_a_tenth_of_the_tolerance() {
        for tolerance in [1e-3, 1e-6, 1e-10, 1e-12] {
            let settings = SolverSettings {
                tolerance,
                ..SolverSettings::default()
            };
            let i = settings.integrator();
            assert_eq!(i, IntegratorSettings::with_tolerance(0.1 * tolerance));
        }
        // Kept above round-off: never tighter than 1e-14, however small the tolerance.
        for tolerance in [1e-14, 1e-16, 0.0] {
            let settings = SolverSettings {
                tolerance,
                ..SolverSettings::default()
            };
            assert_eq!(settings.integrator().rtol, 1e-14, "tolerance {tolerance}");
            assert_eq!(settings.integrator().atol, 1e-14, "tolerance {tolerance}");
        }
        // A fixed integrator tolerance overrides the tenth.
        let fixed = SolverSettings {
            integrator_tolerance: Some(1e-7),
            ..SolverSettings::default()
        };
        assert_eq!(fixed.integrator(), IntegratorSettings::with_tolerance(1e-7));
    }

    #[test]
    fn offset_rule_holds_the_series_to_a_tenth_of_the_tolerance() {
        let settings = SolverSettings {
            tolerance: 1e-8,
            series_order: 5,
            pole_offset: None,
            ..SolverSettings::default()
        };
        let rule = settings.offset();
        assert_eq!(rule.tolerance, 0.1 * 1e-8);
        assert_eq!(rule.series_order, 5);
        assert_eq!(rule.fixed, None);
        assert!(0.0 < rule.s_min && rule.s_min < rule.s_max);
        // A fixed offset is passed through untouched.
        let fixed = SolverSettings {
            pole_offset: Some(0.003),
            ..settings
        };
        assert_eq!(fixed.offset().fixed, Some(0.003));
        assert_eq!(fixed.offset().tolerance, rule.tolerance);
        // And the target never drops below 1e-15.
        let tiny = SolverSettings {
            tolerance: 1e-17,
            ..settings
        };
        assert_eq!(tiny.offset().tolerance, 1e-15);
    }
}
