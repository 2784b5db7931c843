//! One checker per table of the config: each turns its serde mirror into typed values and
//! names its own fields, lines and fixes.

use super::raw::{RawBranch, RawFixed, RawGuess, RawMembrane, RawShape, RawSolver};
use super::{Checker, ConfigError, any};
use crate::display::show;
use crate::run::{
    BranchSettings, Family, Guess, MAX_SEGMENTS, MIN_INTEGRATOR_TOLERANCE, PreviousShape, Profile,
    Run, SolverSettings, auto_segments, start_limit,
};
use crate::scene::{Parameter, Quantity, Scene, SceneError, Symmetry};
use crate::series::pole::MAX_SERIES_ORDER;
use std::path::Path;
use std::sync::Arc;
use toml::Spanned;

/// The smallest fixed pole offset.
pub const MIN_POLE_OFFSET: f64 = 1e-12;

/// A check that a starting scalar is within its [`start_limit`].
fn limited(key: &str) -> impl Fn(f64) -> Option<String> {
    let limit = start_limit(key).expect("a starting scalar");
    move |x| {
        (x.abs() > limit).then(|| {
            format!(
                "{} is out of range: spindle accepts magnitudes up to {} (see README, input limits)",
                show(x),
                show(limit)
            )
        })
    }
}

impl Checker<'_> {
    /// `[membrane]`: the spontaneous curvature (default 0).
    pub(super) fn membrane(&self, membrane: RawMembrane) -> Result<f64, ConfigError> {
        Ok(self
            .number(
                "membrane.spontaneous_curvature",
                &membrane.spontaneous_curvature,
                any,
            )?
            .unwrap_or(0.0))
    }

    /// A word of `table.key` (a `what`) that must be one of `choices`, each with its value.
    pub(super) fn choice<T: Copy>(
        &self,
        (field, what): (&str, &str),
        value: &Option<Spanned<String>>,
        choices: &[(&str, T)],
    ) -> Result<Option<T>, ConfigError> {
        let Some(v) = value else { return Ok(None) };
        match choices.iter().find(|(word, _)| *word == v.get_ref()) {
            Some((_, t)) => Ok(Some(*t)),
            None => {
                let words: Vec<String> = choices.iter().map(|(w, _)| format!("\"{w}\"")).collect();
                let list = match words.split_last() {
                    Some((last, [])) => last.clone(),
                    Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
                    None => String::new(),
                };
                Err(self.invalid(
                    self.line_of(v.span().start),
                    field,
                    format!("\"{}\" is not a {what}: use {list}", v.get_ref()),
                ))
            }
        }
    }

    /// `[shape]`: the symmetry (default mirror) and the family (default prolate).
    pub(super) fn shape(&self, shape: RawShape) -> Result<(Symmetry, Family), ConfigError> {
        let symmetry = self
            .choice(
                ("shape.symmetry", "symmetry"),
                &shape.symmetry,
                &[("mirror", Symmetry::Mirror), ("none", Symmetry::None)],
            )?
            .unwrap_or(Symmetry::Mirror);
        let family = self
            .choice(
                ("shape.family", "family"),
                &shape.family,
                &[("prolate", Family::Prolate), ("oblate", Family::Oblate)],
            )?
            .unwrap_or_default();
        Ok((symmetry, family))
    }

    /// `[fixed]`: exactly two quantities, checked as a [`Scene`], each error at its line.
    pub(super) fn scene(
        &self,
        fixed: Option<RawFixed>,
        c0: f64,
        symmetry: Symmetry,
    ) -> Result<Scene, ConfigError> {
        let missing = fixed.is_none();
        let fixed = fixed.unwrap_or_default();
        let entries = [
            (Quantity::ReducedVolume, &fixed.reduced_volume),
            (Quantity::Force, &fixed.force),
            (Quantity::Length, &fixed.length),
            (Quantity::Height, &fixed.height),
            (Quantity::Pressure, &fixed.pressure),
            (Quantity::Tension, &fixed.tension),
        ];
        let fixed_line = self.line_of_table("fixed");
        let line_of = |q: Quantity| {
            entries
                .iter()
                .find(|(p, _)| *p == q)
                .and_then(|(_, v)| v.as_ref())
                .map_or(fixed_line, |v| self.line_of(v.span().start))
        };
        let mut values = Vec::new();
        for (q, v) in entries {
            if let Some(x) = self.number(&format!("fixed.{q}"), v, any)? {
                values.push((q, x));
            }
        }
        Scene::new(&values, c0, symmetry).map_err(|e| {
            if missing {
                return self.invalid(
                    1,
                    "fixed",
                    "the config has no [fixed] table: add one with exactly two of reduced_volume, force, length, height, pressure, tension",
                );
            }
            let (line, field) = match &e {
                SceneError::WrongCount { .. } | SceneError::Duplicate(_) => {
                    (fixed_line, "fixed".to_string())
                }
                SceneError::NotFinite { field, .. } => (fixed_line, field.clone()),
                SceneError::OutOfRange { field, .. } => {
                    let line = Quantity::ALL
                        .into_iter()
                        .find(|q| field.strip_prefix("fixed.") == Some(q.key()))
                        .map_or_else(|| self.line_of_table("membrane"), line_of);
                    (line, field.clone())
                }
                SceneError::ReducedVolume(_) => (
                    line_of(Quantity::ReducedVolume),
                    "fixed.reduced_volume".into(),
                ),
                SceneError::NotPositive { field, .. } => {
                    let q = Quantity::ALL
                        .into_iter()
                        .find(|q| q.key() == *field)
                        .unwrap_or(Quantity::Length);
                    (line_of(q), format!("fixed.{field}"))
                }
                SceneError::Degenerate(_) | SceneError::Impossible(_) => {
                    (line_of(Quantity::ReducedVolume), "fixed".into())
                }
                SceneError::TooShort(_) => (line_of(Quantity::Length), "fixed.length".into()),
            };
            // The scene's messages name their field ("fixed.force = 1e308 is ..."); the
            // config's name it before the colon already.
            let text = e.to_string();
            let key = field.rsplit('.').next().unwrap_or(&field);
            let text = [format!("{field} = "), format!("{key} = ")]
                .iter()
                .find_map(|prefix| text.strip_prefix(prefix.as_str()))
                .map_or_else(|| text.clone(), str::to_string);
            self.invalid(line, &field, text)
        })
    }

    /// `guess.from`: an earlier run's `--out` directory, relative to the config's.
    fn previous(
        &self,
        from: &Option<Spanned<String>>,
    ) -> Result<Option<Arc<PreviousShape>>, ConfigError> {
        let Some(dir) = from else { return Ok(None) };
        if dir.get_ref().trim().is_empty() {
            return Err(self.invalid(
                self.line_of(dir.span().start),
                "guess.from",
                "is empty; give the --out directory of an earlier `spindle solve` (relative to this config), or remove the line",
            ));
        }
        let path = Path::new(dir.get_ref());
        let path = match self.base {
            Some(base) if path.is_relative() => base.join(path),
            _ => path.to_path_buf(),
        };
        let shape = crate::output::read_previous(&path).map_err(|e| {
            self.invalid(
                self.line_of(dir.span().start),
                "guess.from",
                format!("{e}; point it at the --out directory of a converged `spindle solve`"),
            )
        })?;
        Ok(Some(Arc::new(shape)))
    }

    /// `[guess]`: starting values, none of them for a quantity the scene fixes.
    pub(super) fn guess(&self, g: RawGuess, scene: &Scene) -> Result<Guess, ConfigError> {
        let positive = |x: f64| (x <= 0.0).then(|| format!("{} must be positive", show(x)));
        let profile = self.choice(
            ("guess.profile", "profile"),
            &g.profile,
            &[
                ("spheroid", Profile::Spheroid),
                ("shooting", Profile::Shooting),
                ("previous", Profile::Previous),
            ],
        )?;
        let previous = self.previous(&g.from)?;
        if profile == Some(Profile::Previous) && previous.is_none() {
            let p = g.profile.as_ref().expect("set");
            return Err(self.invalid(
                self.line_of(p.span().start),
                "guess.profile",
                "profile = \"previous\" needs guess.from, the --out directory of an earlier run",
            ));
        }
        let mut guess = Guess {
            pole_slope: self.number("guess.pole_slope", &g.pole_slope, limited("pole_slope"))?,
            pole_slope_south: self.number(
                "guess.pole_slope_south",
                &g.pole_slope_south,
                limited("pole_slope_south"),
            )?,
            eta: self.number("guess.eta", &g.eta, limited("eta"))?,
            tension: self.number("guess.tension", &g.tension, limited("tension"))?,
            pressure: self.number("guess.pressure", &g.pressure, limited("pressure"))?,
            length: self.number("guess.length", &g.length, |x| {
                positive(x).or_else(|| limited("length")(x))
            })?,
            profile,
            from: previous.as_ref().and_then(|p| p.source.clone()),
            previous: previous.clone(),
            continue_from: self.continue_from(&g.continue_from, scene)?,
        };
        // Unset scalars come from the earlier run (a mirror-symmetric one has one pole slope).
        guess.fill_from_previous();
        if previous.is_some() && scene.symmetry == Symmetry::None {
            guess.pole_slope_south = guess.pole_slope_south.or(guess.pole_slope);
        }
        // A guess for a fixed quantity would be silently ignored: refuse it instead.
        for (field, raw_value, fixed) in [
            ("guess.eta", &g.eta, Quantity::Force),
            ("guess.tension", &g.tension, Quantity::Tension),
            ("guess.pressure", &g.pressure, Quantity::Pressure),
            ("guess.length", &g.length, Quantity::Length),
        ] {
            if let (Some(v), Some(value)) = (raw_value, scene.get(fixed)) {
                return Err(self.invalid(
                    self.line_of(v.span().start),
                    field,
                    format!(
                        "fixed.{fixed} = {value} already fixes it: remove {field}, which would be ignored"
                    ),
                ));
            }
        }
        if let Some(v) = &g.length
            && *v.get_ref() <= crate::conventions::MIN_LENGTH
        {
            return Err(self.invalid(
                self.line_of(v.span().start),
                "guess.length",
                format!(
                    "{} is shorter than any closed shape of area 4 pi (2 sqrt 2 = 2.828427); raise it, or leave it out to start from the spheroid's length",
                    show(*v.get_ref())
                ),
            ));
        }
        if scene.symmetry == Symmetry::Mirror {
            if let Some(v) = &g.pole_slope_south {
                return Err(self.invalid(
                    self.line_of(v.span().start),
                    "guess.pole_slope_south",
                    "only a contour without mirror symmetry has a separate south pole slope: remove it or set shape.symmetry = \"none\"",
                ));
            }
            // A whole-contour start for a mirror-symmetric solve: its south slope goes unused.
            guess.pole_slope_south = None;
        }
        Ok(guess)
    }

    /// A parameter of `scene` named by `key` at `field`'s `line`: one of its fixed quantities
    /// or the spontaneous curvature.
    fn parameter_of(
        &self,
        (field, line): (&str, usize),
        key: &str,
        scene: &Scene,
    ) -> Result<Parameter, ConfigError> {
        let fixed: Vec<&str> = scene.fixed().iter().map(|(q, _)| q.key()).collect();
        let list = format!("{} or spontaneous_curvature", fixed.join(", "));
        match Parameter::from_key(key) {
            Some(p) if p.value_in(scene).is_some() => Ok(p),
            Some(_) => Err(self.invalid(
                line,
                field,
                format!("{key} is not fixed in [fixed], so nothing can follow it: use {list}"),
            )),
            None => Err(self.invalid(
                line,
                field,
                format!("\"{key}\" is not a quantity: use {list}"),
            )),
        }
    }

    /// A value `value` of `parameter` that `scene` can take, checked as a scene.
    fn value_of(
        &self,
        (field, line): (&str, usize),
        parameter: Parameter,
        value: f64,
        scene: &Scene,
    ) -> Result<f64, ConfigError> {
        if !value.is_finite() {
            return Err(self.invalid(
                line,
                field,
                format!("{} is not a finite number", show(value)),
            ));
        }
        scene
            .with(parameter, value)
            .map(|_| value)
            .map_err(|e| self.invalid(line, field, e.to_string()))
    }

    /// `guess.continue_from = { quantity = value }`.
    fn continue_from(
        &self,
        raw: &Option<Spanned<std::collections::BTreeMap<String, f64>>>,
        scene: &Scene,
    ) -> Result<Option<(Parameter, f64)>, ConfigError> {
        let Some(table) = raw else { return Ok(None) };
        let line = self.line_of(table.span().start);
        let field = "guess.continue_from";
        let entries: Vec<(&String, &f64)> = table.get_ref().iter().collect();
        let [(key, value)] = entries[..] else {
            return Err(self.invalid(
                line,
                field,
                "give exactly one quantity and the value to start from, e.g. continue_from = { pressure = 11.34 }",
            ));
        };
        let parameter = self.parameter_of((field, line), key, scene)?;
        let value = self.value_of((field, line), parameter, *value, scene)?;
        if Some(value) == parameter.value_in(scene) {
            return Err(self.invalid(
                line,
                field,
                format!("{parameter} = {} is the scene's own value: remove continue_from, or start from another value", show(value)),
            ));
        }
        Ok(Some((parameter, value)))
    }

    /// `[branch]`: the parameter, its targets (one arm each, on opposite sides of the start's
    /// value when there are two), the stops and the steps.
    pub(super) fn branch(
        &self,
        raw: Option<RawBranch>,
        scene: &Scene,
    ) -> Result<Option<BranchSettings>, ConfigError> {
        let Some(b) = raw else { return Ok(None) };
        let table = self.line_of_table("branch");
        let Some(key) = &b.parameter else {
            return Err(self.invalid(
                table,
                "branch.parameter",
                "name the quantity to follow: one of the [fixed] ones, or spontaneous_curvature",
            ));
        };
        let at =
            |field: &'static str, span: std::ops::Range<usize>| (field, self.line_of(span.start));
        let parameter =
            self.parameter_of(at("branch.parameter", key.span()), key.get_ref(), scene)?;
        let start = parameter.value_in(scene).expect("checked");
        let Some(to) = &b.to else {
            return Err(self.invalid(
                table,
                "branch.to",
                format!(
                    "give the value of {parameter} to stop at (or two, one each way from {start})"
                ),
            ));
        };
        let where_to = at("branch.to", to.span());
        let targets = to.get_ref().values();
        let mut checked = Vec::new();
        for t in &targets {
            let t = self.value_of(where_to, parameter, *t, scene)?;
            if t == start {
                return Err(self.invalid(
                    where_to.1,
                    "branch.to",
                    format!(
                        "{} is the start's own {parameter}: choose a value to walk to",
                        show(t)
                    ),
                ));
            }
            checked.push(t);
        }
        match checked[..] {
            [_] => {}
            [a, b] if (a - start) * (b - start) < 0.0 => {}
            [_, _] => {
                return Err(self.invalid(
                    where_to.1,
                    "branch.to",
                    format!("two targets walk both ways from the start ({parameter} = {start}): one must lie below it and one above"),
                ));
            }
            _ => {
                return Err(self.invalid(
                    where_to.1,
                    "branch.to",
                    "give one target, or two (one each way from the start)",
                ));
            }
        }
        let mut stops = Vec::new();
        if let Some(list) = &b.stops {
            let where_stops = at("branch.stops", list.span());
            for v in list.get_ref() {
                stops.push(self.value_of(where_stops, parameter, *v, scene)?);
            }
        }
        let max_points = self
            .integer("branch.max_points", &b.max_points, |n| {
                (!(1..=100_000).contains(&n)).then(|| format!("{n} must lie in 1..=100000"))
            })?
            .map_or(2000, |n| n as usize);
        let max_step = self
            .number("branch.max_step", &b.max_step, |x| {
                (!(x > 0.0 && x <= 10.0)).then(|| format!("{} must lie in (0, 10]", show(x)))
            })?
            .unwrap_or(crate::continuation::DEFAULT_MAX_STEP);
        let min_step = self
            .number("branch.min_step", &b.min_step, |x| {
                (!(x > 0.0 && x < max_step)).then(|| {
                    format!(
                        "{} must be positive and below branch.max_step = {}",
                        show(x),
                        show(max_step)
                    )
                })
            })?
            .unwrap_or(crate::continuation::DEFAULT_MIN_STEP.min(0.5 * max_step));
        Ok(Some(BranchSettings {
            parameter,
            to: checked,
            stops,
            max_points,
            max_step,
            min_step,
        }))
    }

    /// `[solver]`: tolerance, segments, iterations, series order, pole offset and integrator
    /// tolerance.
    pub(super) fn solver(&self, s: &RawSolver) -> Result<SolverSettings, ConfigError> {
        let defaults = SolverSettings::default();
        let solver = SolverSettings {
            tolerance: self
                .number("solver.tolerance", &s.tolerance, |x| {
                    (!(1e-13..=1e-3).contains(&x)).then(|| {
                        format!("{} is outside [1e-13, 1e-3]: double precision cannot resolve a smaller residual, and a larger one is not a shape", show(x))
                    })
                })?
                .unwrap_or(defaults.tolerance),
            segments: self
                .integer("solver.segments", &s.segments, |n| {
                    (!(1..=MAX_SEGMENTS as i64).contains(&n))
                        .then(|| format!("{n} must lie in 1..={MAX_SEGMENTS}"))
                })?
                .map(|n| n as usize),
            max_iterations: self
                .integer("solver.max_iterations", &s.max_iterations, |n| {
                    (!(1..=10_000).contains(&n)).then(|| format!("{n} must lie in 1..=10000"))
                })?
                .map_or(defaults.max_iterations, |n| n as u64),
            series_order: self
                .integer("solver.series_order", &s.series_order, |n| {
                    (n < 1 || n > MAX_SERIES_ORDER as i64 || n % 2 == 0).then(|| {
                        format!("{n} must be one of 1, 3, 5, 7 (odd, at most {MAX_SERIES_ORDER}: the pole series of psi has odd powers of s only)")
                    })
                })?
                .map_or(defaults.series_order, |n| n as usize),
            pole_offset: self.number("solver.pole_offset", &s.pole_offset, |x| {
                (x < MIN_POLE_OFFSET).then(|| {
                    format!(
                        "{} is below {}: the integrator's first step from the pole would underflow; use a pole offset of at least {} (and at most 0.25 sqrt(2) / segments)",
                        show(x),
                        show(MIN_POLE_OFFSET),
                        show(MIN_POLE_OFFSET)
                    )
                })
            })?,
            integrator_tolerance: self.number(
                "solver.integrator_tolerance",
                &s.integrator_tolerance,
                |x| {
                    (x.is_nan() || x < MIN_INTEGRATOR_TOLERANCE).then(|| {
                        format!(
                            "{} is below {}: Dop853 would work under round-off (leave it out for a tenth of solver.tolerance)",
                            show(x),
                            show(MIN_INTEGRATOR_TOLERANCE)
                        )
                    })
                },
            )?,
        };
        if let Some(rho) = solver.integrator_tolerance
            && rho > solver.tolerance
        {
            return Err(self.invalid(
                s.integrator_tolerance.as_ref().map_or(0, |v| self.line_of(v.span().start)),
                "solver.integrator_tolerance",
                format!(
                    "{} is above solver.tolerance = {}: Newton's residual cannot fall below the integrator's error; set it at most the tolerance, or leave it out for a tenth of it",
                    show(rho),
                    show(solver.tolerance)
                ),
            ));
        }
        if solver.series_order == 1 && solver.pole_offset.is_none() {
            return Err(self.invalid(
                self.line_of_table("solver"),
                "solver.series_order",
                "a one-term series (psi = a s - (eta/2) s ln s) is accurate only very close to the pole: set solver.pole_offset explicitly (a few 1e-7 for a tolerance of 1e-10), or use series_order >= 3",
            ));
        }
        Ok(solver)
    }

    /// A fixed pole offset must stay well inside the first segment of the run's start.
    pub(super) fn pole_offset_fits(&self, s: &RawSolver, run: &Run) -> Result<(), ConfigError> {
        let Some(s0) = run.solver.pole_offset else {
            return Ok(());
        };
        // Every closed shape of area 4 pi has L >= 2 sqrt 2, so the first shooting node lies at
        // s >= sqrt(2) / segments; a fixed offset must stay well inside that first segment.
        let segments = run.solver.segments.unwrap_or_else(|| {
            let (length, tension) = crate::guess::start_length_and_tension(run);
            auto_segments(length, tension)
        });
        let bound = 0.125 * crate::conventions::MIN_LENGTH / segments as f64;
        if s0 <= bound {
            return Ok(());
        }
        let v = s.pole_offset.as_ref().expect("set");
        let (which, fix) = if s.segments.is_some() {
            (
                format!("the first of {segments} segments"),
                "lower it or use fewer segments",
            )
        } else {
            (
                format!("the first of the {segments} segments chosen for this start's tension"),
                "lower it, or set solver.segments to fewer",
            )
        };
        Err(self.invalid(
            self.line_of(v.span().start),
            "solver.pole_offset",
            format!(
                "{s0} reaches too far into {which}: it must be at most {bound:.4} (a quarter of the shortest possible first segment); {fix}",
            ),
        ))
    }
}
