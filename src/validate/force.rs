//! The force relation three ways, and the tether law.
//!
//! 1. `eta` is the force ([`crate::conventions`]);
//! 2. the `ln s` coefficient `B` of the mean curvature near the pole, fitted on the integrated
//!    solution ([`crate::poles`]), gives `force = -2 B` (`F = -4 pi kappa (H_s r)` at the
//!    pole): checked against `eta` at every row of Table 1;
//! 3. thermodynamics: at fixed area and length `d(energy) = -(P/6) d(nu) + (force/4) d(height)`
//!    between neighbouring shapes of the walk (central differences in the pressure at every
//!    row), and at fixed area and volume `force = 4 d(energy)/d(height)` (central differences
//!    in the height at `nu = 0.9`).
//!
//! **The tether law.** A long tube of radius `R` has, per unit length, bending energy
//! `pi kappa / R`, tension `2 pi Sigma R` and pressure `pi P R^2`; stationary in `R` and in its
//! length, `1/R^2 = 2 Sigma + 2 P R` and `F / (2 pi kappa) = 1/(2R) + Sigma R + P R^2 / 2`
//! ([`tube_force`]). Without pressure that is the classical `force = sqrt(2 Sigma)`; to first
//! order in `P R / Sigma`, `force = sqrt(2 Sigma) + P / (4 Sigma)`, so on the inflated branch,
//! where `P -> -2 Sigma`, `1 - force / sqrt(2 Sigma)` falls like `Sigma^(-1/2)`. The walk is
//! continued past row (a) to `P = -10^4` and both statements are checked on the tethers.

use super::Check;
use crate::branch::{BranchReport, Point};
use crate::observables::Observables;
use crate::run::{Guess, Run};
use crate::scene::{Parameter, Quantity};
use crate::solve::solve;
use std::sync::Arc;

/// Row (a)'s branch continued to `P = -10^4`.
pub const TETHER_WALK: &str = "# Row (a) of Table 1, reached from row (d), continued to P = -10^4.
[fixed]
length = 3.619846757804
pressure = -2614
[guess]
continue_from = { pressure = 11.34 }
[branch]
parameter = \"pressure\"
to = -10000
stops = [-2614, -5000, -10000]
";

/// The force of a long tube under tension `sigma` and pressure `pressure` (module
/// documentation), and its radius.
pub fn tube_force(sigma: f64, pressure: f64) -> (f64, f64) {
    let mut r = 1.0 / (2.0 * sigma).sqrt();
    for _ in 0..100 {
        r = 1.0 / (2.0 * sigma + 2.0 * pressure * r).sqrt();
    }
    (1.0 / (2.0 * r) + sigma * r + 0.5 * pressure * r * r, r)
}

/// A solve of `run`'s scene with `parameter` moved by `delta`, from `point`'s shape, at a
/// tolerance of `1e-12`.
fn neighbour(run: &Run, point: &Point, parameter: Parameter, delta: f64) -> Option<Observables> {
    let value = parameter.value_in(&run.scene)?;
    let mut r = Run::new(run.scene.with(parameter, value + delta).ok()?);
    r.solver.tolerance = 1e-12;
    r.guess = Guess::from_previous(Arc::new(crate::guess::previous_from_shape(
        &point.shape,
        run.scene.c0,
    )));
    solve(&r).converged_shape().map(|s| s.observables.clone())
}

/// The checks of the force relation on the Table 1 walk, at fixed heights, and on the tethers.
pub fn checks(table1_run: &Run, walk: &BranchReport, tether: &BranchReport) -> Vec<Check> {
    let mut checks = Vec::new();
    let pressure = Parameter::Fixed(Quantity::Pressure);
    for (row, cells) in super::table1::paper() {
        let p: f64 = cells[2].parse().expect("a printed pressure");
        let case = format!("force-{row}");
        let Some(point) = walk.at_stop(p).next() else {
            checks.push(Check::missing(&case, "pole_fit"));
            continue;
        };
        let o = &point.shape.observables;
        // 2. The ln s coefficient of H on the integrated solution near the pole.
        let (a, params) = crate::poles::pole_of(o, table1_run.scene.c0, false);
        let fitted = crate::poles::fit_force(a, &params).map_or(f64::NAN, |f| f.force);
        checks.push(Check::new(
            (&case, "pole_fit"),
            fitted,
            (o.force, "eta, the force"),
            1e-5 * (1.0 + o.force.abs()),
        ));
        // 3. The identity between neighbouring shapes of the walk.
        let scene = table1_run.scene.with(pressure, p).expect("a row's scene");
        let at = Run::new(scene);
        let d = 1e-3 * (1.0 + p.abs() / 100.0);
        let (de, predicted) = match (
            neighbour(&at, point, pressure, -d),
            neighbour(&at, point, pressure, d),
        ) {
            (Some(lo), Some(hi)) => (
                hi.energy - lo.energy,
                -o.pressure / 6.0 * (hi.reduced_volume - lo.reduced_volume)
                    + o.force / 4.0 * (hi.height - lo.height),
            ),
            _ => (f64::NAN, 0.0),
        };
        checks.push(Check::new(
            (&case, "branch_identity"),
            de,
            (
                predicted,
                "-(P/6) dnu + (force/4) dh over P +- 1e-3 (1 + |P|/100)",
            ),
            1e-6 * de.abs() + 1e-13,
        ));
    }
    // force = 4 dE/dh at fixed area and volume.
    for h in [2.6, 3.2] {
        let case = format!("force-height-{h:.2}");
        let text =
            format!("[fixed]\nreduced_volume = 0.9\nheight = {h}\n[solver]\ntolerance = 1e-12\n");
        let solved = super::solved;
        let mid = solved(&text);
        let d = 1e-4;
        let derivative = match (
            solved(&text.replace(&format!("height = {h}"), &format!("height = {}", h - d))),
            solved(&text.replace(&format!("height = {h}"), &format!("height = {}", h + d))),
        ) {
            (Some(lo), Some(hi)) => 4.0 * (hi.energy - lo.energy) / (2.0 * d),
            _ => f64::NAN,
        };
        let force = mid.map_or(f64::NAN, |o| o.force);
        checks.push(Check::new(
            (&case, "force"),
            force,
            (
                derivative,
                "4 dE/dh at nu = 0.9 (central differences, h +- 1e-4)",
            ),
            1e-6 * (1.0 + force.abs()),
        ));
    }
    // The tether law on row (a) and beyond.
    for p in [-2614.0, -5000.0, -10000.0] {
        let case = format!("tether-{}", -p);
        let Some(point) = tether.at_stop(p).next() else {
            checks.push(Check::missing(&case, "tube_law"));
            continue;
        };
        let o = &point.shape.observables;
        let (tube, _) = tube_force(o.tension, o.pressure);
        checks.push(Check::new(
            (&case, "tube_law"),
            o.force,
            (
                tube,
                "the tube law with pressure, 1/(2R) + Sigma R + P R^2/2",
            ),
            1e-3 * tube.abs(),
        ));
        let plain = (2.0 * o.tension).sqrt();
        let first_order = -o.pressure / (4.0 * o.tension * plain);
        checks.push(Check::new(
            (&case, "1 - force/sqrt(2 Sigma)"),
            1.0 - o.force / plain,
            (
                first_order,
                "-P / (4 Sigma sqrt(2 Sigma)), the pressure's first-order term",
            ),
            0.05 * first_order.abs(),
        ));
    }
    checks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tube_law_without_pressure_is_the_classical_one() {
        for sigma in [10.0, 1328.6] {
            let (f, r) = tube_force(sigma, 0.0);
            assert!((f - (2.0 * sigma).sqrt()).abs() < 1e-12 * f);
            assert!((r - 1.0 / (2.0 * sigma).sqrt()).abs() < 1e-15);
        }
        // With pressure, to first order: sqrt(2 Sigma) + P / (4 Sigma).
        let (sigma, p) = (5000.0, -10.0);
        let (f, _) = tube_force(sigma, p);
        assert!((f - ((2.0 * sigma).sqrt() + p / (4.0 * sigma))).abs() < 1e-6);
    }
}
