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
//! # integrator_tolerance = 1e-9 # fixes Dop853's rtol = atol (default: tolerance / 10)
//! ```

mod map;
pub mod raw;
mod spectral;
mod tables;

pub use spectral::NODES_RANGE;

use crate::display::show;
use crate::run::Run;
use raw::RawConfig;
use std::path::Path;
use toml::Spanned;

/// A config that cannot be used, with what to change.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {path}: {error}")]
    Read {
        /// The path given.
        path: String,
        /// The I/O error (in the message, so that no chain repeats it).
        error: std::io::Error,
    },
    /// Not valid TOML, or an unknown key, or a value of the wrong type.
    #[error("{origin}: {message}")]
    Syntax {
        /// File name.
        origin: String,
        /// The TOML parser's message in the config's terms (the origin has line and column).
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

/// Reads and checks a config file (at most [`crate::output::files::MAX_INPUT_BYTES`]).
pub fn load(path: &Path) -> Result<Run, ConfigError> {
    let text = read_text(path)?;
    Checker {
        text: &text,
        origin: &path.display().to_string(),
        base: path.parent(),
    }
    .check_text()
}

/// A config file's text (at most [`crate::output::files::MAX_INPUT_BYTES`], UTF-8).
fn read_text(path: &Path) -> Result<String, ConfigError> {
    let read = |error| ConfigError::Read {
        path: path.display().to_string(),
        error,
    };
    let bytes = crate::output::files::read_capped(path).map_err(read)?;
    String::from_utf8(bytes).map_err(|_| {
        read(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "not UTF-8 text (a TOML config is text)",
        ))
    })
}

/// Reads a scene config with its `[spectral]` settings (`spindle spectral`, `spindle
/// crossval`): the run [`load`] gives and the spectral solver's settings (defaults without a
/// `[spectral]` table).
pub fn load_spectral(path: &Path) -> Result<(Run, crate::spectral::SpectralSettings), ConfigError> {
    let text = read_text(path)?;
    Checker {
        text: &text,
        origin: &path.display().to_string(),
        base: path.parent(),
    }
    .check_text_spectral()
}

/// [`load_spectral`] of a config's text; `origin` names it in errors.
pub fn parse_spectral(
    text: &str,
    origin: &str,
) -> Result<(Run, crate::spectral::SpectralSettings), ConfigError> {
    Checker {
        text,
        origin,
        base: None,
    }
    .check_text_spectral()
}

/// Reads and checks the config of a map (`spindle map`): a `[map]` table, with `[membrane]` and
/// `[solver]`; no `[fixed]`, `[guess]`, `[branch]` or `[spectral]` (the map builds its own scenes).
pub fn load_map(path: &Path) -> Result<crate::map::MapSettings, ConfigError> {
    let text = read_text(path)?;
    parse_map(&text, &path.display().to_string())
}

/// Checks the text of a map config; `origin` names it in messages.
pub fn parse_map(text: &str, origin: &str) -> Result<crate::map::MapSettings, ConfigError> {
    let checker = Checker {
        text,
        origin,
        base: None,
    };
    let raw = checker.raw()?;
    checker.check_map(raw)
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
        self.check_text_spectral().map(|(run, _)| run)
    }

    /// [`Self::check_text`] with the `[spectral]` table's settings (checked by both).
    fn check_text_spectral(&self) -> Result<(Run, crate::spectral::SpectralSettings), ConfigError> {
        let raw = self.raw()?;
        if raw.map.is_some() {
            return Err(self.invalid(
                self.line_of_table("map"),
                "map",
                "a [map] table is for `spindle map`, which builds its own scenes: run `spindle map` on this file, or remove [map]",
            ));
        }
        let spectral = self.spectral(raw.spectral.as_ref())?;
        Ok((self.check(raw)?, spectral))
    }

    fn raw(&self) -> Result<RawConfig, ConfigError> {
        // Two passes: the document as TOML values, to refuse what serde would take in silence
        // (an array where a table belongs sets fields by position) and what it would name in
        // Rust terms (a date); then the typed mirror.
        let document = toml::de::DeTable::parse(self.text).map_err(|e| self.syntax(&e, None))?;
        self.check_kinds(document.get_ref())?;
        let raw: RawConfig = toml::from_str(self.text).map_err(|e| {
            let field = e
                .span()
                .and_then(|s| key_at(document.get_ref(), s.start, ""));
            self.syntax(&e, field)
        })?;
        Ok(raw)
    }

    /// A TOML or serde error as a message in the config's terms, with its line and a short
    /// excerpt of it (never the whole of a huge line).
    fn syntax(&self, e: &toml::de::Error, field: Option<String>) -> ConfigError {
        let start = e.span().map_or(0, |s| s.start.min(self.text.len()));
        let line = self.line_of(start);
        let line_start = self.text[..start].rfind('\n').map_or(0, |i| i + 1);
        let column = self.text[line_start..start].chars().count() + 1;
        let text = self.text[line_start..].lines().next().unwrap_or("");
        let field = field
            .map(|f| format!("{}: ", crate::display::excerpt(&f)))
            .unwrap_or_default();
        let mut message = format!(
            "{field}{}\n  | {}",
            friendly(e.message()),
            crate::display::excerpt(text.trim_end())
        );
        if e.message().starts_with("invalid type") {
            message.push_str(
                "\n(numbers are written without quotes, e.g. reduced_volume = 0.9; words in quotes, e.g. symmetry = \"none\")",
            );
        }
        ConfigError::Syntax {
            origin: format!("{}:{line}:{column}", self.origin),
            message,
        }
    }

    /// The kinds of the document's values: each table of the config a table, and no date or
    /// time anywhere.
    fn check_kinds(&self, document: &toml::de::DeTable<'_>) -> Result<(), ConfigError> {
        use toml::de::DeValue;
        for (key, value) in document {
            let name = key.get_ref().as_ref();
            // (The line is counted only for an error: counting it for every key of a long
            // file would take time quadratic in its length.)
            if TABLES.contains(&name) && !matches!(value.get_ref(), DeValue::Table(_)) {
                return Err(self.invalid(
                    self.line_of(key.span().start),
                    &crate::display::excerpt(name),
                    format!(
                        "is {}, not a table: write [{name}] on a line of its own, with one key = value per line below it",
                        kind(value.get_ref())
                    ),
                ));
            }
            self.no_dates(name, value)?;
        }
        Ok(())
    }

    fn no_dates(
        &self,
        path: &str,
        value: &Spanned<toml::de::DeValue<'_>>,
    ) -> Result<(), ConfigError> {
        use toml::de::DeValue;
        match value.get_ref() {
            DeValue::Datetime(_) => Err(self.invalid(
                self.line_of(value.span().start),
                &crate::display::excerpt(path),
                "is a date or time, which no setting takes: write a number (e.g. 0.9) or a word in quotes",
            )),
            DeValue::Table(t) => t.iter().try_for_each(|(k, v)| {
                self.no_dates(&format!("{path}.{}", k.get_ref().as_ref()), v)
            }),
            DeValue::Array(a) => a.iter().try_for_each(|v| self.no_dates(path, v)),
            _ => Ok(()),
        }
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
            message: crate::display::shorten_quotes(&message.into()),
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
        let x = *v.get_ref() + 0.0; // -0.0 is 0
        if !x.is_finite() {
            return Err(self.invalid(line, field, format!("{} is not a finite number", show(x))));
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

    /// Checks every table in turn; each checker names its own fields.
    fn check(&self, raw: RawConfig) -> Result<Run, ConfigError> {
        let c0 = self.membrane(raw.membrane.unwrap_or_default())?;
        let (symmetry, family) = self.shape(raw.shape.unwrap_or_default())?;
        let scene = self.scene(raw.fixed, c0, symmetry)?;
        let guess = self.guess(raw.guess.unwrap_or_default(), &scene)?;
        let raw_solver = raw.solver.unwrap_or_default();
        let solver = self.solver(&raw_solver)?;
        let branch = self.branch(raw.branch, &scene)?;
        let run = Run {
            scene,
            family,
            guess,
            solver,
            branch,
        };
        self.pole_offset_fits(&raw_solver, &run)?;
        Ok(run)
    }
}

/// The tables of a config.
const TABLES: [&str; 8] = [
    "membrane", "fixed", "shape", "guess", "solver", "branch", "map", "spectral",
];

/// What a TOML value is, in words.
fn kind(value: &toml::de::DeValue<'_>) -> &'static str {
    use toml::de::DeValue;
    match value {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) | DeValue::Float(_) => "a number",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

/// A serde message in the config's terms: no Rust type names, and quoted input cut short.
/// The dotted key of the innermost value that spans `offset` in `table`, if any (a
/// `[table]`'s own span is its header, so its keys are searched whatever its span).
fn key_at(table: &toml::de::DeTable<'_>, offset: usize, prefix: &str) -> Option<String> {
    use toml::de::DeValue;
    table.iter().find_map(|(key, value)| {
        let name = format!("{prefix}{}", key.get_ref().as_ref());
        let span = value.span();
        let here = span.start <= offset && offset < span.end.max(span.start + 1);
        match value.get_ref() {
            DeValue::Table(inner) => {
                key_at(inner, offset, &format!("{name}.")).or_else(|| here.then_some(name))
            }
            _ => here.then_some(name),
        }
    })
}

fn friendly(message: &str) -> String {
    let mut m = message.to_string();
    for (from, to) in [
        ("expected f64", "expected a number"),
        ("expected i64", "expected a whole number"),
        ("` as i128", "`, too large"),
        ("` as u128", "`, too large"),
        ("expected a string", "expected a word in quotes"),
        ("expected a sequence", "expected a list such as [1, 2]"),
        (
            "expected a map",
            "expected a table such as { pressure = 11.34 }",
        ),
        (
            "data did not match any variant of untagged enum OneOrMany",
            "expected a number or a list of numbers, such as 98.34 or [-2614, 98.34]",
        ),
    ] {
        m = m.replace(from, to);
    }
    // `struct RawSolver` and the like.
    while let Some(i) = m.find("struct Raw") {
        let name = i + "struct ".len();
        let end = m[name..]
            .find(|c: char| !c.is_alphanumeric())
            .map_or(m.len(), |j| name + j);
        m.replace_range(i..end, "a table");
    }
    crate::display::shorten_quotes(&m)
}

/// Accepts any finite number.
fn any(_: f64) -> Option<String> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Quantity;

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
        assert!(text.contains("t.toml:4:"), "{text}");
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
