//! The force relation checked against thermodynamics: with area and volume fixed, the
//! stationary shapes of E_b - F h satisfy F = dE_b/dh. In spindle's units (energy =
//! E_b/(8 pi kappa), force = F l_c/(2 pi kappa)) that reads force = 4 d(energy)/dh. This pins
//! both the sign convention (tensile positive) and F = 2 pi kappa eta.

mod common;
use common::{parse, solved};
use spindle::observables::Observables;

fn at_height(h: f64) -> Observables {
    solved(&parse(&format!(
        "[fixed]\nreduced_volume = 0.9\nheight = {h}\n[solver]\ntolerance = 1e-12\n"
    )))
    .1
}

#[test]
fn force_is_the_derivative_of_energy_with_height() {
    for h in [2.6, 3.2] {
        let d = 1e-4;
        let (lo, mid, hi) = (at_height(h - d), at_height(h), at_height(h + d));
        let derivative = 4.0 * (hi.energy - lo.energy) / (2.0 * d);
        assert!(
            (mid.force - derivative).abs() < 1e-6 * (1.0 + mid.force.abs()),
            "h = {h}: force {} vs 4 dE/dh {derivative}",
            mid.force
        );
    }
    // Pulled beyond the free height (2.86) the force is tensile, pushed below compressive.
    assert!(at_height(3.2).force > 0.0);
    assert!(at_height(2.6).force < 0.0);
}

/// The fixed-height solve at `pulled`'s height, from its own start, holds `pulled`'s force
/// and energy.
fn the_height_ensemble_agrees(pulled: &Observables) {
    let held = at_height(pulled.height);
    assert!((held.force - pulled.force).abs() < 1e-8, "{}", held.force);
    assert!((held.energy - pulled.energy).abs() < 1e-10);
}

/// A solve reached by a walk in `key` that passed no fold in it.
fn walked_without_folds(report: &spindle::solve::SolveReport, key: &str) {
    assert!(report.continuation_steps > 0, "{report:?}");
    assert_eq!(report.continuation_parameter.map(|p| p.key()), Some(key));
    assert!(
        report.continuation_folds.is_empty(),
        "{:?}",
        report.continuation_folds
    );
}

#[test]
fn fixed_force_and_fixed_height_ensembles_agree() {
    let pulled = solved(&common::config("fixed-force")).1;
    assert_eq!(pulled.force, 2.0);
    the_height_ensemble_agrees(&pulled);
}

#[test]
fn energy_changes_along_the_fixed_length_branch() {
    // Neighbouring stationary shapes of E_b + Sigma A + P V - F h at fixed area obey
    // dE_b = -P dV + F dh, i.e. d(energy) = -(P/6) d(nu) + (force/4) dh, whatever is held
    // fixed to select them (here the length, stepping the pressure around row c).
    let at = |p: f64| {
        solved(&parse(&format!(
            "[fixed]\nlength = 3.619846757804\npressure = {p}\n[guess]\npole_slope = -0.919\neta = 5.258\ntension = 23.58\nprofile = \"shooting\"\n[solver]\ntolerance = 1e-12\nsegments = 8\n"
        )))
        .1
    };
    let d = 1e-3;
    let (lo, mid, hi) = (at(-42.11 - d), at(-42.11), at(-42.11 + d));
    let de = hi.energy - lo.energy;
    let predicted = -mid.pressure / 6.0 * (hi.reduced_volume - lo.reduced_volume)
        + mid.force / 4.0 * (hi.height - lo.height);
    assert!(
        (de - predicted).abs() < 1e-6 * de.abs(),
        "dE = {de:e}, predicted {predicted:e}"
    );
}

/// A vesicle pulled hard at its poles grows tethers, whose force balance is
/// `F = 2 pi sqrt(2 kappa Sigma)`, i.e. `force = sqrt(2 Sigma)` in spindle's units. At
/// `force = 10` the tether relation holds to a fraction of a percent (the body of the
/// vesicle carries the rest); the solve starts from the default, whose tension is taken from
/// the same relation.
#[test]
fn a_strongly_pulled_vesicle_obeys_the_tether_relation() {
    let (_, o) = common::solved(&common::parse(
        "[fixed]\nreduced_volume = 0.9\nforce = 10\n",
    ));
    let tether = 0.5 * o.force * o.force;
    assert!(
        (o.tension / tether - 1.0).abs() < 0.01,
        "Sigma = {}",
        o.tension
    );
}

/// Fixed forces that the default start reaches at `nu = 0.90` (README, "Config reference"):
/// pushing a little, and pulling up to a long tether, each solved directly (no walk).
#[test]
fn fixed_forces_from_the_default_start() {
    for force in [-1.0, 2.0, 5.0, 10.0, 15.0] {
        let (report, o) = common::solved(&common::parse(&format!(
            "[fixed]\nreduced_volume = 0.9\nforce = {force}\n"
        )));
        assert_eq!(report.continuation_steps, 0, "force {force}");
        assert_eq!(o.force, force);
        assert!((o.reduced_volume - 0.9).abs() < 1e-9);
    }
}

/// A fixed force whose direct solve fails from the default start (`force = 12` at
/// `nu = 0.90` stagnates) is walked from zero force by spindle itself (`solve::by_walk`),
/// and lands on the shape the fixed-height ensemble finds at its height from its own
/// default start: the same force and energy, by another path entirely.
#[test]
fn a_force_the_start_cannot_reach_is_walked_from_zero_force() {
    let text = "[fixed]\nreduced_volume = 0.9\nforce = 12\n[solver]\ntolerance = 1e-12\n";
    let (report, pulled) = common::solved(&common::parse(text));
    walked_without_folds(&report, "force");
    assert_eq!(pulled.force, 12.0);
    the_height_ensemble_agrees(&pulled);
}

/// Where the direct solve converges, the walk from zero force lands on the same shape
/// (`f = 16` at `nu = 0.90`, which converges directly between forces that do not): the
/// direct solve, tried first, is the family's shape.
#[test]
fn the_direct_solve_of_a_force_is_the_shape_the_walk_from_zero_force_lands_on() {
    let at = |guess: &str| {
        common::solved(&common::parse(&format!(
            "[fixed]\nreduced_volume = 0.9\nforce = 16\n{guess}[solver]\ntolerance = 1e-12\n"
        )))
    };
    let (direct, d) = at("");
    let (walked, w) = at("[guess]\ncontinue_from = { force = 0 }\n");
    assert_eq!(direct.continuation_steps, 0);
    assert!(walked.continuation_steps > 0);
    for (a, b) in [
        (d.energy, w.energy),
        (d.height, w.height),
        (d.tension, w.tension),
    ] {
        assert!((a - b).abs() < 1e-9 * b.abs(), "{a} against {b}");
    }
}

/// A height the default start cannot reach (`6` at `nu = 0.90`, a tether) is walked in the
/// height from the free vesicle's (`2.86`), and a fixed force of the shape's own (`29.02`,
/// solved however spindle reaches it: today by the walk from zero force) lands on the same
/// shape: two ensembles.
#[test]
fn a_height_the_start_cannot_reach_is_walked_from_the_free_height() {
    let solve = |fixed: &str| {
        common::solved(&common::parse(&format!(
            "[fixed]\nreduced_volume = 0.9\n{fixed}\n[solver]\ntolerance = 1e-12\n"
        )))
    };
    let (report, held) = solve("height = 6");
    walked_without_folds(&report, "height");
    let (_, pulled) = solve(&format!("force = {:?}", held.force));
    assert!((pulled.height - 6.0).abs() < 1e-8, "{}", pulled.height);
    assert!((pulled.energy - held.energy).abs() < 1e-9 * held.energy);
}

/// The walks in a tension and a pressure from the free vesicle's (`nu = 0.7`, where the
/// direct solves of `tension = 100` and `pressure = -200` fail) land on shapes that hold
/// them at the scene's reduced volume, with the Hamiltonian conserved along them (a
/// stationary shape's first integral).
#[test]
fn walks_in_a_tension_and_a_pressure_land_on_the_shapes_that_hold_them() {
    for (fixed, value) in [("tension", 100.0), ("pressure", -200.0)] {
        let (report, walked) = common::solved(&common::parse(&format!(
            "[fixed]\nreduced_volume = 0.7\n{fixed} = {value}\n"
        )));
        walked_without_folds(&report, fixed);
        assert!((walked.reduced_volume - 0.7).abs() < 1e-9);
        let held = if fixed == "tension" {
            walked.tension
        } else {
            walked.pressure
        };
        assert!((held - value).abs() < 1e-9 * value.abs(), "{fixed}: {held}");
        assert!(
            walked.hamiltonian_max < 1e-8,
            "{fixed}: {}",
            walked.hamiltonian_max
        );
    }
}
