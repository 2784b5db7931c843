//! The hard cases of shooting (issue 8), each from its config alone (`spindle bench --hard`
//! prints this table): tethers, shapes near self-contact, the sphere's bifurcation, large
//! spontaneous curvature, a large pole force; and the basin of attraction of the free prolate.

use spindle::bench::{BASIN_FACTORS, basin, hard, hard_cases};

#[test]
fn every_hard_case_converges_to_the_shape_it_should() {
    for case in hard_cases() {
        let r = hard(&case);
        assert!(r.converged, "{}: {r:?}", case.name);
        assert!(
            r.residual <= case.run.solver.tolerance,
            "{}: {r:?}",
            case.name
        );
        assert!(r.hamiltonian_max.unwrap() < 1e-9, "{}: {r:?}", case.name);
        assert_eq!(r.self_contact, Some(false), "{}: {r:?}", case.name);
        let height = r.height.unwrap();
        match case.name {
            // The prolate near the sphere, height 2 + 2.58 sqrt(1 - nu) (README, Conventions),
            // not the sphere (height 2) it bifurcates from.
            "sphere-0.999" | "sphere-0.9999" => {
                let nu = case
                    .run
                    .scene
                    .get(spindle::scene::Quantity::ReducedVolume)
                    .unwrap();
                let prolate = 2.0 + 2.58 * (1.0 - nu).sqrt();
                assert!(
                    (height - prolate).abs() < 0.02 * (prolate - 2.0),
                    "{}: {height}",
                    case.name
                );
            }
            // Tethers: the neck thins as the tension grows.
            "tether-2614" => assert!((r.min_gap.unwrap() - 0.0185).abs() < 1e-3),
            "tether-10000" => assert!(r.min_gap.unwrap() < 0.0095, "{r:?}"),
            "tether-40000" => assert!(r.min_gap.unwrap() < 0.005, "{r:?}"),
            // Near self-contact: the poles (rows f, g) almost touch.
            "contact-f" => assert!(height < 0.17),
            "contact-g" => assert!(r.min_gap.unwrap() < 0.02),
            // Its direct solve fails; the walk from zero force reaches it.
            "force-20" => assert!(r.continuation_steps > 0, "{r:?}"),
            _ => {}
        }
    }
}

#[test]
fn a_large_positive_spontaneous_curvature_follows_its_family_from_c0_2() {
    // C0 = 3 fails from the spheroid; spindle solves at C0 = 2 and continues, and C0 = -3,
    // which converges from the spheroid too, lands on the same shape either way.
    let cases = hard_cases();
    let find = |name: &str| cases.iter().find(|c| c.name == name).unwrap();
    let r = hard(find("c0+3-0.80"));
    assert!(r.converged && r.continuation_steps > 0, "{r:?}");
    let through = spindle::solve::solve(&find("c0-3-0.80").run);
    let mut direct_run = find("c0-3-0.80").run.clone();
    direct_run.guess.profile = Some(spindle::run::Profile::Spheroid);
    let direct = spindle::solve::solve(&direct_run);
    assert!(direct.converged() && direct.continuation_steps == 0);
    let e = |r: &spindle::solve::SolveReport| r.converged_shape().unwrap().observables.energy;
    assert!(
        (e(&through) - e(&direct)).abs() < 1e-8,
        "{} {}",
        e(&through),
        e(&direct)
    );
}

#[test]
fn the_free_prolate_converges_to_itself_from_starts_ten_percent_off() {
    let rows = basin();
    assert_eq!(rows.len(), 5 * BASIN_FACTORS.len());
    for r in &rows {
        // Every scalar 0.9 to 1.5 times its value, one at a time or all at once.
        if (0.9..=1.5).contains(&r.factor) {
            assert!(r.converged && r.same_shape, "{r:?}");
        }
        // The multipliers and the pole slope from half to twice their values.
        if r.quantity != "length" && r.quantity != "all" {
            assert!(r.same_shape, "{r:?}");
        }
    }
}

#[test]
fn the_thinnest_tether_pulls_with_the_force_of_its_tube() {
    // P = -4e4 on row (a)'s branch: a neck under 0.005, 128 segments (the cap) and a
    // condition of about 5e9, yet the force is the tube law's with pressure to 1e-3
    // (the check `spindle validate` makes up to P = -1e4).
    let cases = hard_cases();
    let case = cases.iter().find(|c| c.name == "tether-40000").unwrap();
    let report = spindle::solve::solve(&case.run);
    let o = &report.converged_shape().expect("converged").observables;
    assert!(o.min_gap < 0.005, "{}", o.min_gap);
    let (tube, radius) = spindle::validate::force::tube_force(o.tension, o.pressure);
    assert!(
        (o.force - tube).abs() < 1e-3 * tube,
        "{} against {tube}",
        o.force
    );
    assert!(
        (o.min_gap / radius - 1.0).abs() < 0.1,
        "{} against {radius}",
        o.min_gap
    );
    assert!(report.error_estimate.is_some_and(|e| e <= 1e-10));
}

#[test]
fn a_walk_from_the_free_vesicle_passes_folds_and_lists_them() {
    let solve = |text: &str| spindle::solve::solve(&spindle::config::parse(text, "walk").unwrap());
    // Pulled at nu = 0.95, the force rises to the barrier where the tether forms (17.57),
    // dips (17.43) and rises again: force 25, which the direct solve misses, is the tether
    // past both folds, under the tube's tension (force^2 / 2) and thinning as 1 / force.
    let pulled = solve("[fixed]\nreduced_volume = 0.95\nforce = 25\n");
    let o = &pulled.converged_shape().expect("converged").observables;
    assert_eq!(
        pulled.continuation_parameter,
        Some(spindle::scene::Parameter::Fixed(
            spindle::scene::Quantity::Force
        ))
    );
    match pulled.continuation_folds.as_slice() {
        [barrier, dip] => assert!(
            17.0 < *dip && dip < barrier && *barrier < 18.0,
            "{barrier} {dip}"
        ),
        other => panic!("{other:?}"),
    }
    // (The body carries the rest: 4.1 % of the tension, 3.4 % of the radius, measured.)
    assert!(
        (o.tension / (0.5 * 25.0 * 25.0) - 1.0).abs() < 0.1,
        "{}",
        o.tension
    );
    assert!((25.0 * o.min_gap - 1.0).abs() < 0.15, "{}", o.min_gap);
    assert!(!o.self_contact);
    // Pushed at nu = 0.9: the branch folds at -1.836 and 4.059 before it first meets -2.
    let pushed = solve("[fixed]\nreduced_volume = 0.9\nforce = -2\n");
    let o = &pushed.converged_shape().expect("converged").observables;
    assert_eq!(o.force, -2.0);
    assert!(!o.self_contact);
    assert_eq!(pulled.continuation_parameter, pushed.continuation_parameter);
    // Past the folds, on a sheet of higher energy than the free prolate's (1.19).
    assert!(o.energy > 2.0, "{}", o.energy);
    match pushed.continuation_folds.as_slice() {
        [a, b] => assert!(
            (a + 1.836).abs() < 1e-3 && (b - 4.059).abs() < 1e-3,
            "{a} {b}"
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_walk_the_branch_does_not_finish_says_why_and_what_was_tried() {
    // The peanut at nu = 0.5 pushed with force -2: the direct solve fails, and the walk from
    // zero force turns back at four folds, nearest at -1.739, and ends by self-contact.
    let run =
        spindle::config::parse("[fixed]\nreduced_volume = 0.5\nforce = -2\n", "push").unwrap();
    let report = spindle::solve::solve(&run);
    assert_eq!(
        report.status,
        spindle::solve::SolveStatus::FamilyNotReached,
        "{report:?}"
    );
    assert!(report.converged_shape().is_none() && report.continuation_steps > 0);
    assert_eq!(
        report.continuation_parameter,
        Some(spindle::scene::Parameter::Fixed(
            spindle::scene::Quantity::Force
        ))
    );
    assert_eq!(
        report.continuation_folds.len(),
        4,
        "{:?}",
        report.continuation_folds
    );
    assert!((report.continuation_folds[0] + 1.739).abs() < 1e-3);
    let hint = report.hint.unwrap();
    for said in [
        "the continuation in the force from force = 0",
        "ends by self-contact",
        "turned back at 4 folds in force, and came nearest to -2 at force = -1.739",
        "the direct solve from spindle's own start",
    ] {
        assert!(hint.contains(said), "{said}: {hint}");
    }
}

#[test]
fn a_walk_that_needs_more_segments_than_spindle_takes_says_so() {
    // A pull of 60 on the peanut (nu = 0.55): its tether needs shorter shots than 128
    // segments give, and the walk stops near 49.2 on the cap.
    let run =
        spindle::config::parse("[fixed]\nreduced_volume = 0.55\nforce = 60\n", "pull").unwrap();
    let report = spindle::solve::solve(&run);
    assert_eq!(report.status, spindle::solve::SolveStatus::FamilyNotReached);
    // (The report is the direct solve's last iterate, on its own mesh; the hint is the walk's.)
    let hint = report.hint.unwrap();
    assert!(
        hint.contains(
            "on 128 segments, the most spindle takes (shorter shots would be needed there)"
        ),
        "{hint}"
    );
}

#[test]
fn a_walk_from_the_free_vesicle_is_not_taken_from_a_guess_nor_near_the_sphere() {
    // Both direct solves fail (force 12 at nu = 0.9 from a guessed tension; force 20 at
    // nu = 0.9995), and neither walks: a guess is the config's own start, and so close to the
    // sphere a pole force has almost no room.
    for text in [
        "[fixed]\nreduced_volume = 0.9\nforce = 12\n[guess]\ntension = 50\n",
        "[fixed]\nreduced_volume = 0.9995\nforce = 20\n",
    ] {
        let report = spindle::solve::solve(&spindle::config::parse(text, "no walk").unwrap());
        assert!(!report.converged(), "{text}");
        assert_ne!(
            report.status,
            spindle::solve::SolveStatus::FamilyNotReached,
            "{text}"
        );
        assert_eq!(report.continuation_steps, 0, "{text}");
        assert!(report.continuation_parameter.is_none() && report.continuation_folds.is_empty());
    }
}
