//! Configs in two layers: [`raw`] mirrors the TOML (unknown keys refused), and [`parse`] checks
//! it into a typed [`Run`], naming the field, the line and the fix for anything wrong. Solver
//! modules never see serde or TOML.
//!
//! ```toml
//! [membrane]
//! spontaneous_curvature = 0.0   # C0 in 1/l_c
//!
//! [fixed]                       # exactly two of: reduced_volume, force, length,
//! reduced_volume = 0.90         #   height, pressure, tension
//! force = 0.0
//!
//! [shape]
//! symmetry = "mirror"           # or "none"
//!
//! [guess]                       # optional Newton start
//! pole_slope = 1.63             # also: pole_slope_south, eta, tension, pressure, length,
//! profile = "spheroid"          #   profile = "spheroid" | "shooting" | "previous",
//! # from = "runs/nearby"        #   from = an earlier run's --out directory
//!
//! [solver]
//! tolerance = 1e-10             # Newton stops at max |residual| <= tolerance
//! # segments = 8                # per pole-to-matching-point chain (default: from the start)
//! max_iterations = 60
//! series_order = 7              # highest odd power of s kept in the pole series
//! # pole_offset = 0.01          # fixes s0 instead of choosing it from the tolerance
//! ```

pub mod raw;

use crate::run::{Guess, MAX_SEGMENTS, Profile, Run, SolverSettings, auto_segments};
use crate::scene::{Quantity, Scene, SceneError, Symmetry};
use crate::series::pole::MAX_SERIES_ORDER;
use raw::RawConfig;
use std::path::Path;
use toml::Spanned;

/// A config that cannot be used, with what to change.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {path}")]
    Read {
        /// The path given.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Not valid TOML, or an unknown key, or a value of the wrong type.
    #[error("{origin}: {message}")]
    Syntax {
        /// File name.
        origin: String,
        /// The TOML parser's message, with line and column.
        message: String,
    },
    /// A value out of range, or a combination that cannot be solved.
    #[error("{origin}:{line}: {field}: {message}")]
    Invalid {
        /// File name.
        origin: String,
        /// 1-based line of the offending entry.
        line: usize,
        /// The offending field, as `table.key`.
        field: String,
        /// What is wrong and how to fix it.
        message: String,
    },
}

/// Reads and checks a config file.
pub fn load(path: &Path) -> Result<Run, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: path.display().to_string(),
        source,
    })?;
    Checker {
        text: &text,
        origin: &path.display().to_string(),
        base: path.parent(),
    }
    .check_text()
}

/// The built-in default run: the free prolate vesicle at `nu = 0.90`.
pub fn default_run() -> Run {
    parse(DEFAULT_CONFIG, "<built-in default>").expect("the built-in default is valid")
}

/// The text of the built-in default.
pub const DEFAULT_CONFIG: &str = r#"# The free prolate vesicle at reduced volume 0.90 (the paper's Table 1, row d).
[membrane]
spontaneous_curvature = 0.0

[fixed]
reduced_volume = 0.90
force = 0.0

[shape]
symmetry = "mirror"

[solver]
tolerance = 1e-10
"#;

/// Checks config text; `origin` names it in messages, and `guess.from` is taken relative to
/// the working directory.
pub fn parse(text: &str, origin: &str) -> Result<Run, ConfigError> {
    Checker {
        text,
        origin,
        base: None,
    }
    .check_text()
}

struct Checker<'a> {
    text: &'a str,
    origin: &'a str,
    /// Directory that relative paths in the config are taken from.
    base: Option<&'a Path>,
}

impl Checker<'_> {
    fn check_text(&self) -> Result<Run, ConfigError> {
        let raw: RawConfig = toml::from_str(self.text).map_err(|e| {
            let line = e.span().map_or(1, |span| self.line_of(span.start));
            let mut message = e.to_string().trim_end().to_string();
            if e.message().starts_with("invalid type") {
                message.push_str(
                    "\n(numbers are written without quotes, e.g. reduced_volume = 0.9; words in quotes, e.g. symmetry = \"none\")",
                );
            }
            ConfigError::Syntax {
                origin: format!("{}:{line}", self.origin),
                message,
            }
        })?;
        self.check(raw)
    }

    fn line_of(&self, offset: usize) -> usize {
        self.text[..offset.min(self.text.len())]
            .bytes()
            .filter(|b| *b == b'\n')
            .count()
            + 1
    }

    /// Line of a table header such as `[fixed]`, or 1.
    fn line_of_table(&self, table: &str) -> usize {
        let header = format!("[{table}]");
        self.text
            .lines()
            .position(|l| l.trim_start().starts_with(&header))
            .map_or(1, |i| i + 1)
    }

    fn invalid(&self, line: usize, field: &str, message: impl Into<String>) -> ConfigError {
        ConfigError::Invalid {
            origin: self.origin.to_string(),
            line,
            field: field.to_string(),
            message: message.into(),
        }
    }

    /// A finite number passing `check`.
    fn number(
        &self,
        field: &str,
        value: &Option<Spanned<f64>>,
        check: impl Fn(f64) -> Option<String>,
    ) -> Result<Option<f64>, ConfigError> {
        let Some(v) = value else { return Ok(None) };
        let line = self.line_of(v.span().start);
        let x = *v.get_ref();
        if !x.is_finite() {
            return Err(self.invalid(line, field, format!("{x} is not a finite number")));
        }
        match check(x) {
            Some(message) => Err(self.invalid(line, field, message)),
            None => Ok(Some(x)),
        }
    }

    fn integer(
        &self,
        field: &str,
        value: &Option<Spanned<i64>>,
        check: impl Fn(i64) -> Option<String>,
    ) -> Result<Option<i64>, ConfigError> {
        let Some(v) = value else { return Ok(None) };
        let line = self.line_of(v.span().start);
        match check(*v.get_ref()) {
            Some(message) => Err(self.invalid(line, field, message)),
            None => Ok(Some(*v.get_ref())),
        }
    }

    fn check(&self, raw: RawConfig) -> Result<Run, ConfigError> {
        let any = |_: f64| None;
        let positive = |x: f64| (x <= 0.0).then(|| format!("{x} must be positive"));

        let membrane = raw.membrane.unwrap_or_default();
        let c0 = self
            .number(
                "membrane.spontaneous_curvature",
                &membrane.spontaneous_curvature,
                any,
            )?
            .unwrap_or(0.0);

        let shape = raw.shape.unwrap_or_default();
        let symmetry = match &shape.symmetry {
            None => Symmetry::Mirror,
            Some(s) => match s.get_ref().as_str() {
                "mirror" => Symmetry::Mirror,
                "none" => Symmetry::None,
                other => {
                    return Err(self.invalid(
                        self.line_of(s.span().start),
                        "shape.symmetry",
                        format!("\"{other}\" is not a symmetry: use \"mirror\" or \"none\""),
                    ));
                }
            },
        };

        let raw_fixed_missing = raw.fixed.is_none();
        let fixed = raw.fixed.unwrap_or_default();
        let entries = [
            (Quantity::ReducedVolume, &fixed.reduced_volume),
            (Quantity::Force, &fixed.force),
            (Quantity::Length, &fixed.length),
            (Quantity::Height, &fixed.height),
            (Quantity::Pressure, &fixed.pressure),
            (Quantity::Tension, &fixed.tension),
        ];
        let line_of_fixed = |q: Quantity| {
            entries
                .iter()
                .find(|(p, _)| *p == q)
                .and_then(|(_, v)| v.as_ref())
                .map(|v| self.line_of(v.span().start))
        };
        let mut values = Vec::new();
        for (q, v) in entries {
            if let Some(x) = self.number(&format!("fixed.{q}"), v, any)? {
                values.push((q, x));
            }
        }
        let scene = Scene::new(&values, c0, symmetry).map_err(|e| {
            let fixed_line = self.line_of_table("fixed");
            if raw_fixed_missing {
                return self.invalid(
                    1,
                    "fixed",
                    "the config has no [fixed] table: add one with exactly two of reduced_volume, force, length, height, pressure, tension",
                );
            }
            let (line, field) = match &e {
                SceneError::WrongCount { .. } => (fixed_line, "fixed".to_string()),
                SceneError::NotFinite { field, .. } => (fixed_line, field.clone()),
                SceneError::ReducedVolume(_) => (
                    line_of_fixed(Quantity::ReducedVolume).unwrap_or(fixed_line),
                    "fixed.reduced_volume".into(),
                ),
                SceneError::NotPositive { field, .. } => {
                    let q = Quantity::ALL
                        .into_iter()
                        .find(|q| q.key() == *field)
                        .unwrap_or(Quantity::Length);
                    (
                        line_of_fixed(q).unwrap_or(fixed_line),
                        format!("fixed.{field}"),
                    )
                }
                SceneError::Degenerate(_) | SceneError::Impossible(_) => (
                    line_of_fixed(Quantity::ReducedVolume).unwrap_or(fixed_line),
                    "fixed".into(),
                ),
                SceneError::Duplicate(_) => (fixed_line, "fixed".into()),
                SceneError::TooShort(_) => (
                    line_of_fixed(Quantity::Length).unwrap_or(fixed_line),
                    "fixed.length".into(),
                ),
            };
            self.invalid(line, &field, e.to_string())
        })?;

        let g = raw.guess.unwrap_or_default();
        let profile = match &g.profile {
            None => None,
            Some(p) => Some(match p.get_ref().as_str() {
                "spheroid" => Profile::Spheroid,
                "shooting" => Profile::Shooting,
                "previous" => Profile::Previous,
                other => {
                    return Err(self.invalid(
                        self.line_of(p.span().start),
                        "guess.profile",
                        format!("\"{other}\" is not a profile: use \"spheroid\", \"shooting\" or \"previous\""),
                    ));
                }
            }),
        };
        let previous = match &g.from {
            None => None,
            Some(dir) => {
                let path = Path::new(dir.get_ref());
                let path = match self.base {
                    Some(base) if path.is_relative() => base.join(path),
                    _ => path.to_path_buf(),
                };
                let shape = crate::output::read_previous(&path).map_err(|e| {
                    self.invalid(
                        self.line_of(dir.span().start),
                        "guess.from",
                        format!(
                            "{e}; point it at the --out directory of a converged `spindle solve`"
                        ),
                    )
                })?;
                Some(std::sync::Arc::new(shape))
            }
        };
        if profile == Some(Profile::Previous) && previous.is_none() {
            let p = g.profile.as_ref().expect("set");
            return Err(self.invalid(
                self.line_of(p.span().start),
                "guess.profile",
                "profile = \"previous\" needs guess.from, the --out directory of an earlier run",
            ));
        }
        let mut guess = Guess {
            pole_slope: self.number("guess.pole_slope", &g.pole_slope, any)?,
            pole_slope_south: self.number("guess.pole_slope_south", &g.pole_slope_south, any)?,
            eta: self.number("guess.eta", &g.eta, any)?,
            tension: self.number("guess.tension", &g.tension, any)?,
            pressure: self.number("guess.pressure", &g.pressure, any)?,
            length: self.number("guess.length", &g.length, positive)?,
            profile,
            from: previous.as_ref().and_then(|p| p.source.clone()),
            previous: previous.clone(),
        };
        // Unset scalars come from the earlier run.
        if let Some(p) = &previous {
            guess.pole_slope = guess.pole_slope.or(Some(p.pole_slope));
            if symmetry == Symmetry::None {
                guess.pole_slope_south = guess
                    .pole_slope_south
                    .or(p.pole_slope_south)
                    .or(Some(p.pole_slope));
            }
            guess.eta = guess.eta.or(Some(p.eta));
            guess.tension = guess.tension.or(Some(p.tension));
            guess.pressure = guess.pressure.or(Some(p.pressure));
            guess.length = guess.length.or(Some(p.length));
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
        if let Some(v) = &g.length {
            if *v.get_ref() <= crate::conventions::MIN_LENGTH {
                return Err(self.invalid(
                    self.line_of(v.span().start),
                    "guess.length",
                    format!(
                        "{} is shorter than any closed shape of area 4 pi (2 sqrt 2 = 2.828427); raise it, or leave it out to start from the spheroid's length",
                        v.get_ref()
                    ),
                ));
            }
        }
        if guess.pole_slope_south.is_some() && symmetry == Symmetry::Mirror {
            let v = g.pole_slope_south.as_ref().expect("checked");
            return Err(self.invalid(
                self.line_of(v.span().start),
                "guess.pole_slope_south",
                "only a contour without mirror symmetry has a separate south pole slope: remove it or set shape.symmetry = \"none\"",
            ));
        }

        let s = raw.solver.unwrap_or_default();
        let defaults = SolverSettings::default();
        let solver = SolverSettings {
            tolerance: self
                .number("solver.tolerance", &s.tolerance, |x| {
                    (!(1e-13..=1e-3).contains(&x)).then(|| {
                        format!("{x} is outside [1e-13, 1e-3]: double precision cannot resolve a smaller residual, and a larger one is not a shape")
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
                (x <= 0.0).then(|| format!("{x} must be positive (and at most 0.25 sqrt(2) / segments)"))
            })?,
        };
        // Every closed shape of area 4 pi has L >= 2 sqrt 2, so the first shooting node lies at
        // s >= sqrt(2) / segments; a fixed offset must stay well inside that first segment.
        if let Some(s0) = solver.pole_offset {
            let segments = solver.segments.unwrap_or_else(|| {
                let (length, tension) = crate::guess::start_length_and_tension(&scene, &guess);
                auto_segments(length, tension)
            });
            let bound = 0.125 * crate::conventions::MIN_LENGTH / segments as f64;
            if s0 > bound {
                let v = s.pole_offset.as_ref().expect("set");
                return Err(self.invalid(
                    self.line_of(v.span().start),
                    "solver.pole_offset",
                    if s.segments.is_some() {
                        format!(
                            "{s0} reaches too far into the first of {segments} segments: it must be at most {bound:.4} (a quarter of the shortest possible first segment); lower it or use fewer segments",
                        )
                    } else {
                        format!(
                            "{s0} reaches too far into the first of the {segments} segments chosen for this start's tension: it must be at most {bound:.4} (a quarter of the shortest possible first segment); lower it, or set solver.segments to fewer",
                        )
                    },
                ));
            }
        }
        if solver.series_order == 1 && solver.pole_offset.is_none() {
            return Err(self.invalid(
                self.line_of_table("solver"),
                "solver.series_order",
                "a one-term series (psi = a s - (eta/2) s ln s) is accurate only very close to the pole: set solver.pole_offset explicitly (a few 1e-7 for a tolerance of 1e-10), or use series_order >= 3",
            ));
        }
        Ok(Run {
            scene,
            guess,
            solver,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn invalid(text: &str) -> (usize, String, String) {
        match parse(text, "test.toml") {
            Err(ConfigError::Invalid {
                line,
                field,
                message,
                ..
            }) => (line, field, message),
            other => panic!("expected an invalid-config error, got {other:?}"),
        }
    }

    #[test]
    fn default_is_the_free_prolate() {
        let run = default_run();
        assert_eq!(run.scene.get(Quantity::ReducedVolume), Some(0.9));
        assert_eq!(run.scene.get(Quantity::Force), Some(0.0));
        assert_eq!(run.solver.tolerance, 1e-10);
        assert_eq!(run.solver.segments, None);
    }

    #[test]
    fn unknown_keys_are_refused_with_their_line() {
        let err = parse(
            "[fixed]\nreduced_volume = 0.9\nforce = 0\nvolume = 3\n",
            "t.toml",
        )
        .unwrap_err();
        let text = err.to_string();
        assert!(text.contains("line 4"), "{text}");
        assert!(text.contains("volume"), "{text}");
    }

    #[test]
    fn out_of_range_values_name_field_and_line() {
        let (line, field, message) = invalid("[fixed]\nforce = 0.0\nreduced_volume = 1.2\n");
        assert_eq!((line, field.as_str()), (3, "fixed.reduced_volume"));
        assert!(message.contains("(0, 1]"));
        let (line, field, _) = invalid("[fixed]\nlength = -1\npressure = 3\n");
        assert_eq!((line, field.as_str()), (2, "fixed.length"));
        let (_, field, _) =
            invalid("[fixed]\nforce = 0\nreduced_volume = 0.9\n[solver]\nsegments = 0\n");
        assert_eq!(field, "solver.segments");
    }

    #[test]
    fn wrong_count_points_at_the_fixed_table() {
        let (line, field, message) = invalid("# comment\n[fixed]\nreduced_volume = 0.9\n");
        assert_eq!((line, field.as_str()), (2, "fixed"));
        assert!(message.contains("exactly two"));
        let (_, _, message) = invalid("[fixed]\nreduced_volume = 0.9\nforce = 0\nheight = 2\n");
        assert!(message.contains("3 quantities"));
    }

    #[test]
    fn nan_is_refused() {
        let (_, field, message) = invalid("[fixed]\nreduced_volume = nan\nforce = 0\n");
        assert_eq!(field, "fixed.reduced_volume");
        assert!(message.contains("finite"));
    }
}
