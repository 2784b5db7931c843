//! The `[map]` table of a `spindle map` config, and what such a config may not have.

use super::raw::{RawConfig, RawMap};
use super::{Checker, ConfigError};
use crate::display::show;
use crate::map::MapSettings;
use crate::run::Family;
use crate::scene::Symmetry;

/// The most branches one map may hold.
pub const MAX_BRANCHES: usize = 1000;

impl Checker<'_> {
    /// A map config: `[map]`, `[membrane]` and `[solver]` only.
    pub(super) fn check_map(&self, raw: RawConfig) -> Result<MapSettings, ConfigError> {
        for (present, table, why) in [
            (
                raw.fixed.is_some(),
                "fixed",
                "each branch fixes the length and pressure of its free prolate",
            ),
            (
                raw.guess.is_some(),
                "guess",
                "each branch starts from its free prolate",
            ),
            (
                raw.branch.is_some(),
                "branch",
                "the map walks its own branches",
            ),
            (
                raw.spectral.is_some(),
                "spectral",
                "the map solves by shooting only",
            ),
        ] {
            if present {
                return Err(self.invalid(
                    self.line_of_table(table),
                    table,
                    format!("a map config has no [{table}] ({why}): remove it, or run `spindle solve`/`spindle branch` on this file"),
                ));
            }
        }
        let Some(m) = raw.map else {
            return Err(self.invalid(
                1,
                "map",
                "no [map] table: add one, e.g.\n[map]\nnu0 = [0.72, 0.80, 0.90]",
            ));
        };
        let c0 = self.membrane(raw.membrane.unwrap_or_default())?;
        let (symmetry, family) = self.shape(raw.shape.unwrap_or_default())?;
        if symmetry != Symmetry::Mirror || family != Family::Prolate {
            return Err(self.invalid(
                self.line_of_table("shape"),
                "shape",
                "the map follows the prolate family with mirror symmetry (the paper's): remove [shape]",
            ));
        }
        let solver = self.solver(&raw.solver.unwrap_or_default())?;
        let mut settings = MapSettings::new(self.nu0(&m)?);
        settings.c0 = c0;
        settings.solver = solver;
        if let Some(x) = self.number("map.inflate_to", &m.inflate_to, |x| {
            (!(x < 0.0 && x >= -crate::scene::Quantity::Pressure.limit())).then(|| {
                format!("{} must be negative (inflating lowers the pressure below the free prolates', which are positive) and at least -1e12", show(x))
            })
        })? {
            settings.inflate_to = x;
        }
        settings.deflate_by = self.number("map.deflate_by", &m.deflate_by, |x| {
            (!(x > 0.0 && x <= 1e6)).then(|| {
                format!("{} must be a positive pressure rise, at most 1e6 (the deflating arm walks from each free prolate's pressure P0 to P0 + deflate_by)", show(x))
            })
        })?;
        if let Some(x) = self.number("map.tether_radius", &m.tether_radius, |x| {
            (!(x > 0.0 && x < 1.0)).then(|| {
                format!(
                    "{} must lie in (0, 1): a radius in units of l_c, below the sphere's",
                    show(x)
                )
            })
        })? {
            settings.tether_radius = x;
        }
        if let Some(b) = &m.stop_at_tether {
            settings.stop_at_tether = *b.get_ref();
        }
        if let Some(b) = &m.family {
            settings.family = *b.get_ref();
        }
        if let Some(n) = self.integer("map.max_points", &m.max_points, |n| {
            (!(1..=100_000).contains(&n)).then(|| format!("{n} must lie in 1..=100000"))
        })? {
            settings.max_points = n as usize;
        }
        if let Some(x) = self.number("map.max_step", &m.max_step, |x| {
            (!(x > 0.0 && x <= 10.0)).then(|| format!("{} must lie in (0, 10]", show(x)))
        })? {
            settings.max_step = x;
        }
        let max_step = settings.max_step;
        settings.min_step = self
            .number("map.min_step", &m.min_step, |x| {
                (!(x > 0.0 && x < max_step)).then(|| {
                    format!(
                        "{} must be positive and below map.max_step = {}",
                        show(x),
                        show(max_step)
                    )
                })
            })?
            .unwrap_or(settings.min_step.min(0.5 * max_step));
        Ok(settings)
    }

    /// `map.nu0` and `map.nu0_range`, merged, sorted and checked.
    fn nu0(&self, m: &RawMap) -> Result<Vec<f64>, ConfigError> {
        let table = self.line_of_table("map");
        let mut values: Vec<(f64, usize, &str)> = Vec::new();
        if let Some(list) = &m.nu0 {
            let line = self.line_of(list.span().start);
            values.extend(list.get_ref().iter().map(|v| (*v, line, "map.nu0")));
        }
        if let Some(range) = &m.nu0_range {
            let line = self.line_of(range.span().start);
            let r = range.get_ref();
            let bad = |message: String| Err(self.invalid(line, "map.nu0_range", message));
            if !(r.from.is_finite() && r.to.is_finite() && r.step.is_finite())
                || r.step <= 0.0
                || r.to < r.from
            {
                return bad(format!(
                    "{{ from = {}, to = {}, step = {} }} is no range: give from <= to and a positive step",
                    show(r.from),
                    show(r.to),
                    show(r.step)
                ));
            }
            let steps = ((r.to - r.from) / r.step + 1e-9).floor();
            if steps.is_nan() || steps >= MAX_BRANCHES as f64 {
                return bad(format!(
                    "{} values: a map holds at most {MAX_BRANCHES} branches; use a larger step",
                    show(steps + 1.0)
                ));
            }
            let count = steps as usize + 1;
            // Each value rounded to 12 digits, so that 0.46 + 13 * 0.02 is 0.72.
            values.extend((0..count).map(|k| {
                let v = r.from + k as f64 * r.step;
                ((v * 1e12).round() / 1e12, line, "map.nu0_range")
            }));
        }
        if values.is_empty() {
            return Err(self.invalid(
                table,
                "map.nu0",
                "give the reduced volumes of the free prolates to start from: nu0 = [0.72, 0.9] or nu0_range = { from = 0.46, to = 0.98, step = 0.02 }",
            ));
        }
        for &(v, line, field) in &values {
            if !(v > 0.0 && v < 1.0) {
                return Err(self.invalid(
                    line,
                    field,
                    format!("{} is not a reduced volume of a free prolate: each must lie in (0, 1) (at 1 the vesicle is a sphere)", show(v)),
                ));
            }
        }
        let mut nu: Vec<f64> = values.iter().map(|v| v.0).collect();
        nu.sort_by(f64::total_cmp);
        nu.dedup();
        if nu.len() > MAX_BRANCHES {
            return Err(self.invalid(
                table,
                "map.nu0",
                format!(
                    "{} values: a map holds at most {MAX_BRANCHES} branches",
                    nu.len()
                ),
            ));
        }
        Ok(nu)
    }
}
