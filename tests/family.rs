//! Free vesicles follow their family: without a `[guess]`, `solve` reaches a reduced volume
//! below the family's anchor by continuation along the family from the anchor, so the prolate
//! (default) and the oblate family come out wherever they exist, and the oblate one says where
//! it ends.

mod common;
use common::{parse, solved};
use spindle::observables::Observables;
use spindle::run::Family;
use spindle::solve::{SolveStatus, family_anchor, solve};

fn free(nu: f64, family: &str, extra: &str) -> String {
    format!("[fixed]\nreduced_volume = {nu}\nforce = 0\n[shape]\nfamily = \"{family}\"\n{extra}")
}

/// The shape from a direct solve off the family's spheroid (no continuation).
fn direct(nu: f64, family: &str) -> Observables {
    let (report, o) = solved(&parse(&free(
        nu,
        family,
        "[guess]\nprofile = \"spheroid\"\n",
    )));
    assert_eq!(report.continuation_steps, 0);
    o
}

fn along(nu: f64, family: &str) -> (usize, Observables) {
    let (report, o) = solved(&parse(&free(nu, family, "")));
    (report.continuation_steps, o)
}

fn same(a: &Observables, b: &Observables, what: &str) {
    for (name, x, y) in [
        ("energy", a.energy, b.energy),
        ("pressure", a.pressure, b.pressure),
        ("tension", a.tension, b.tension),
        ("height", a.height, b.height),
        ("length", a.length, b.length),
    ] {
        assert!(
            (x - y).abs() < 1e-8 * (1.0 + x.abs()),
            "{what}: {name} {x} vs {y}"
        );
    }
}

#[test]
fn the_free_prolate_at_0_55_is_the_elongated_prolate() {
    // The direct start lands on a dumbbell with inverted poles (energy 3.16, height 2.26);
    // the family continues to the elongated prolate, lower in energy and twice as tall.
    let (steps, o) = along(0.55, "prolate");
    assert!(steps > 0, "reached by continuation");
    assert!((o.reduced_volume - 0.55).abs() < 1e-9);
    assert!((o.energy - 2.356_78).abs() < 1e-5, "energy {}", o.energy);
    assert!(o.height > 5.0, "height {}", o.height);
    assert!(o.force.abs() < 1e-12 && !o.self_contact);
    let dumbbell = direct_wrong_branch();
    assert!(dumbbell.energy > 3.0 && dumbbell.height < 2.5);
}

/// What the spheroid start gives at 0.55: another stationary shape, not the prolate.
fn direct_wrong_branch() -> Observables {
    solved(&parse(&free(
        0.55,
        "prolate",
        "[guess]\nprofile = \"spheroid\"\n",
    )))
    .1
}

#[test]
fn the_anchors_are_where_the_spheroid_start_still_finds_the_family() {
    assert_eq!(family_anchor(Family::Prolate), 0.60);
    assert_eq!(family_anchor(Family::Oblate), 0.65);
    // 0.02 below each anchor the direct start still lands on the family the continuation
    // follows, so the anchors hold a margin.
    let (steps, continued) = along(0.58, "prolate");
    assert!(steps > 0);
    same(&direct(0.58, "prolate"), &continued, "prolate at 0.58");
    let (steps, continued) = along(0.63, "oblate");
    assert!(steps > 0);
    same(&direct(0.63, "oblate"), &continued, "oblate at 0.63");
    // At and above the anchors a free vesicle is one direct solve.
    for (nu, family) in [
        (0.6, "prolate"),
        (0.9, "prolate"),
        (0.65, "oblate"),
        (0.99, "oblate"),
    ] {
        let (steps, _) = along(nu, family);
        assert_eq!(steps, 0, "{family} at {nu}");
    }
}

#[test]
fn the_oblate_family_is_flat_and_ends_where_its_poles_meet() {
    let (_, o) = along(0.55, "oblate");
    assert!(
        o.height < 0.2 && o.height > 0.05,
        "a discocyte: height {}",
        o.height
    );
    assert!(o.pole_slope < 0.0, "dimpled poles");
    // Below nu = 0.5027 the poles have met: no oblate shape, and the report says where.
    let report = solve(&parse(&free(0.45, "oblate", "")));
    assert_eq!(report.status, SolveStatus::FamilyNotReached);
    assert_eq!(report.iterations, 0, "the scene itself was not solved");
    assert!(report.residual.is_infinite() && report.residual_history.is_empty());
    let hint = report.hint.unwrap();
    assert!(
        hint.contains("ends by self-contact at reduced_volume = 0.5026"),
        "{hint}"
    );
}

#[test]
fn the_prolate_family_reaches_low_reduced_volumes_as_a_tube() {
    // Below 0.4 the prolate is a tube with round ends, approaching the cylinder of radius
    // rho = 2 nu / 3, for which P = 2 / rho^3 and Sigma = -3 / (2 rho^2) (area 4 pi).
    let (_, o) = along(0.3, "prolate");
    let rho: f64 = 2.0 * 0.3 / 3.0;
    assert!(
        (o.pressure * rho.powi(3) / 2.0 - 1.0).abs() < 1e-3,
        "P = {}",
        o.pressure
    );
    assert!(
        (o.tension * rho * rho / -1.5 - 1.0).abs() < 1e-3,
        "Sigma = {}",
        o.tension
    );
}
