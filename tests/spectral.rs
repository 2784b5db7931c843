//! The spectral solver against exact solutions and against the shooting solver.
//!
//! Error-vs-N tables: `cargo run --release --example spectral_convergence -- CONFIG.toml`.

use spindle::scene::{Quantity, Scene, Symmetry};
use spindle::spectral::{self, SpectralSettings, Start, Status, system};
use std::path::Path;

fn shooting(path: &str) -> spindle::observables::Shape {
    let run = spindle::config::load(Path::new(path)).expect("a valid config");
    let report = spindle::solve::solve(&run);
    report
        .converged_shape()
        .expect("the shooting solve converges")
        .clone()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn the_unit_sphere_is_an_exact_solution() {
    // r = sin s, z = 1 + cos s on the nodes, L = pi, P = sphere_pressure(Sigma, C0): every row
    // of the collocation system vanishes to round-off (measured 1.7e-10 at N = 24, whose
    // fourth derivatives amplify round-off by ~N^4 = 3e5: bound 1e-9), for several tensions
    // and C0.
    let n = 24;
    let grid = system::Grid::new(n);
    let s = grid.arclength(std::f64::consts::PI);
    let r: Vec<f64> = s.iter().map(|s| s.sin()).collect();
    let z: Vec<f64> = s.iter().map(|s| 1.0 + s.cos()).collect();
    for (sigma, c0) in [(3.0, 0.0), (-6.0, 0.0), (1.5, 0.5), (-2.0, -1.25)] {
        let p = spindle::conventions::sphere_pressure(sigma, c0);
        let scene = Scene::new(
            &[(Quantity::Tension, sigma), (Quantity::Pressure, p)],
            c0,
            Symmetry::None,
        )
        .expect("a valid scene");
        let layout = system::Layout::new(&scene, n);
        let x = layout.pack(&r, &z, [std::f64::consts::PI, p, sigma, 0.0]);
        let (f, _) = system::residual(&grid, &layout, &x);
        assert!(f.amax() < 1e-9, "Sigma {sigma}, C0 {c0}: {:e}", f.amax());
        let shape = spectral::observe::shape(&grid, &layout, &x);
        let s_max = shape.observables.shape_residual_max;
        assert!(s_max < 1e-7, "Sigma {sigma}, C0 {c0}: S {s_max:e}");
        assert!((shape.observables.energy - (1.0 - c0 / 2.0).powi(2)).abs() < 1e-12);
        assert!((shape.observables.reduced_volume - 1.0).abs() < 1e-12);
        // The opposite pressure sign leaves the shape equation's residual |2P| (a wrong
        // sign is visible here, and would converge to another shape, not fail).
        if p != 0.0 {
            let wrong = Scene::new(
                &[(Quantity::Tension, sigma), (Quantity::Pressure, -p)],
                c0,
                Symmetry::None,
            )
            .unwrap();
            let lw = system::Layout::new(&wrong, n);
            let xw = lw.pack(&r, &z, [std::f64::consts::PI, -p, sigma, 0.0]);
            let sw = spectral::observe::shape(&grid, &lw, &xw);
            assert!((sw.observables.shape_residual_max - 2.0 * p.abs()).abs() < 1e-8);
        }
    }
}

#[test]
fn the_sphere_is_found_from_a_spheroid() {
    // Tension 3 and pressure -6 fixed: Newton from a prolate spheroid of aspect 1.2 finds
    // the unit sphere (L = pi, height 2, nu = 1, energy 1) to 1e-10.
    let scene = Scene::new(
        &[(Quantity::Tension, 3.0), (Quantity::Pressure, -6.0)],
        0.0,
        Symmetry::None,
    )
    .unwrap();
    let report = spectral::solve(&scene, &SpectralSettings::with_nodes(24), &Start::prolate())
        .expect("valid settings");
    assert_eq!(
        report.status,
        Status::Converged,
        "{:?}",
        report.residual_history
    );
    let o = &report.shape.observables;
    assert!(
        (o.length - std::f64::consts::PI).abs() < 1e-10,
        "{}",
        o.length
    );
    assert!((o.height - 2.0).abs() < 1e-10);
    assert!((o.reduced_volume - 1.0).abs() < 1e-10);
    assert!((o.energy - 1.0).abs() < 1e-10);
    assert!(o.eta.abs() < 1e-10);
}

#[test]
fn the_free_prolate_agrees_with_shooting_to_1e_9() {
    // configs/prolate-0.90.toml (Table 1 row d), solved by the spectral solver from a
    // prolate spheroid (not from the shooting shape) at N = 45: P, Sigma, L, height and
    // energy agree with the shooting solver (tolerance 1e-10) to 1e-9 relative.
    // Measured (example spectral_convergence): 6e-5 at N = 15, 1e-7 at 25, 5e-11 at 35;
    // from N = 35 to 115 all five within 3e-10 (the shooting side's own accuracy: its
    // energy differs from a 1e-13 solve by 2.6e-11).
    let shape = shooting("configs/prolate-0.90.toml");
    let o = &shape.observables;
    let run = spindle::config::load(Path::new("configs/prolate-0.90.toml")).unwrap();
    let report = spectral::solve(
        &run.scene,
        &SpectralSettings::with_nodes(45),
        &Start::prolate(),
    )
    .expect("valid settings");
    assert_eq!(
        report.status,
        Status::Converged,
        "{:?}",
        report.residual_history
    );
    let s = &report.shape.observables;
    for (name, a, b) in [
        ("pressure", s.pressure, o.pressure),
        ("tension", s.tension, o.tension),
        ("length", s.length, o.length),
        ("height", s.height, o.height),
        ("energy", s.energy, o.energy),
    ] {
        assert!(rel(a, b) < 1e-9, "{name}: {a} vs {b}, {:e}", rel(a, b));
    }
    assert_eq!(s.force, 0.0);
    assert!((s.reduced_volume - 0.9).abs() < 1e-12);
    assert!((s.area - 4.0 * std::f64::consts::PI).abs() < 1e-12);
    // The fourth-order equation, not collocated as such, holds to 1e-6 at the nodes, and the
    // first integral is constant over the middle half to 1e-8.
    assert!(s.shape_residual_max < 1e-6, "{:e}", s.shape_residual_max);
    assert!(
        s.first_integral_spread < 1e-8,
        "{:e}",
        s.first_integral_spread
    );
    // A smooth shape: the pole fit of the curvature sees no force (|eta| < 2e-3).
    let (north, south) = (s.eta_pole_fit.unwrap(), s.eta_pole_fit_south.unwrap());
    assert!(north.abs() < 2e-3 && south.abs() < 2e-3);
}

#[test]
fn the_free_prolate_converges_spectrally() {
    // The error in the tension falls by at least 100 per 10 nodes from N = 15 to 35
    // (measured 7.4e-5, 1.1e-7, 4e-11).
    let o = shooting("configs/prolate-0.90.toml").observables;
    let run = spindle::config::load(Path::new("configs/prolate-0.90.toml")).unwrap();
    let errors: Vec<f64> = [15, 25, 35]
        .iter()
        .map(|&n| {
            let rep = spectral::solve(
                &run.scene,
                &SpectralSettings::with_nodes(n),
                &Start::prolate(),
            )
            .unwrap();
            assert_eq!(rep.status, Status::Converged, "N = {n}");
            rel(rep.shape.observables.tension, o.tension)
        })
        .collect();
    assert!(
        errors[1] < errors[0] / 100.0 && errors[2] < errors[1] / 100.0,
        "{errors:?}"
    );
}

/// Table 1 rows with a pole force (fixed length and pressure): the spectral solution from
/// the shooting shape at N = 75 and N = 125, with the relative error of the tension and
/// the absolute error of eta against shooting.
fn eta_row(path: &str) -> [(f64, f64); 2] {
    let shape = shooting(path);
    let o = &shape.observables;
    let run = spindle::config::load(Path::new(path)).unwrap();
    let start = Start::from_shape(&shape).unwrap();
    [75, 125].map(|n| {
        let rep = spectral::solve(&run.scene, &SpectralSettings::with_nodes(n), &start).unwrap();
        assert_eq!(rep.status, Status::Converged, "{path} N = {n}");
        let s = &rep.shape.observables;
        assert_eq!(s.length, o.length);
        assert_eq!(s.pressure, o.pressure);
        (rel(s.tension, o.tension), (s.eta - o.eta).abs())
    })
}

#[test]
fn table1_row_c_converges_algebraically() {
    // Row c, eta = 5.26: measured tension error 3.1e-4 at N = 75 and 8.0e-5 at N = 125
    // (order ~2.7, the s^2 ln s pole term), eta error 8.2e-2 and 3.0e-2 (order ~2).
    // Stated accuracy at N = 75: tension 1e-3 relative, eta 0.15 absolute; and the error
    // must fall between N = 75 and 125 by more than (125/75)^2 = 2.8 for the tension.
    let [(t75, e75), (t125, e125)] = eta_row("configs/table1-c.toml");
    assert!(t75 < 1e-3 && e75 < 0.15, "{t75:e} {e75:e}");
    assert!(t125 < t75 / 2.8, "{t75:e} -> {t125:e}");
    assert!(e125 < e75, "{e75:e} -> {e125:e}");
}

#[test]
fn table1_rows_d_e_i_agree_within_the_stated_accuracy_at_n_75() {
    // Fixed length and pressure, started from the shooting shape. Stated (measured) accuracy
    // at N = 75, relative for the tension, height and energy, absolute for eta:
    //   d (eta = 7e-4):  3.8e-9, 6.3e-9, 5.2e-9, 5.2e-7  -> bounds 1e-7, 1e-7, 1e-7, 1e-5
    //   e (eta = -1.02): 8.2e-4, 7.0e-4, 1.2e-5, 3.7e-2  -> bounds 2e-3, 2e-3, 2e-3, 0.1
    //   i (eta = -4.25): 3.1e-5, 4.0e-4, 8.2e-4, 0.11    -> bounds 2e-3, 2e-3, 2e-3, 0.2
    for (row, bound, eta_bound) in [("d", 1e-7, 1e-5), ("e", 2e-3, 0.1), ("i", 2e-3, 0.2)] {
        let path = format!("configs/table1-{row}.toml");
        let shape = shooting(&path);
        let o = &shape.observables;
        let run = spindle::config::load(Path::new(&path)).unwrap();
        let start = Start::from_shape(&shape).unwrap();
        let rep = spectral::solve(&run.scene, &SpectralSettings::default(), &start).unwrap();
        assert_eq!(rep.status, Status::Converged, "row {row}");
        let s = &rep.shape.observables;
        for (name, a, b) in [
            ("tension", s.tension, o.tension),
            ("height", s.height, o.height),
            ("energy", s.energy, o.energy),
        ] {
            assert!(rel(a, b) < bound, "row {row} {name}: {a} vs {b}");
        }
        assert!(
            (s.eta - o.eta).abs() < eta_bound,
            "row {row}: eta {} vs {}",
            s.eta,
            o.eta
        );
    }
}

#[test]
fn bad_settings_are_errors_not_panics() {
    let run = spindle::config::default_run();
    for settings in [
        SpectralSettings::with_nodes(3),
        SpectralSettings {
            tolerance: -1.0,
            ..SpectralSettings::default()
        },
        SpectralSettings {
            max_iterations: 0,
            ..SpectralSettings::default()
        },
    ] {
        assert!(matches!(
            spectral::solve(&run.scene, &settings, &Start::prolate()),
            Err(spectral::SpectralError::Settings(_))
        ));
    }
    // An iteration limit of one step is a report with its status, not an error.
    let short = SpectralSettings {
        max_iterations: 1,
        ..SpectralSettings::with_nodes(25)
    };
    let rep = spectral::solve(&run.scene, &short, &Start::prolate()).unwrap();
    assert_eq!(rep.status, Status::MaxIterations);
    assert_eq!(rep.iterations, 1);
    assert!(rep.residual > short.tolerance);
}

#[test]
fn poles_clustered_by_a_tanh_map_gain_on_a_point_force_shape() {
    // Table 1 row c (eta = 5.26) at N = 85 from the shooting shape (validation/spectral/
    // poles.md): the plain nodes err by 2.2e-4 in Sigma and 5.8e-2 in eta, the tanh(1) map
    // by 2.2e-5 and 1.3e-2. Pinned: a gain of at least 4 in Sigma and 2.5 in eta. (The map
    // keeps the convergence algebraic; beta = 1.5 stalls at the round-off floor.)
    let shape = shooting("configs/table1-c.toml");
    let run = spindle::config::load(Path::new("configs/table1-c.toml")).unwrap();
    let start = Start::from_shape(&shape).unwrap();
    let o = &shape.observables;
    let err = |map| {
        let settings = SpectralSettings {
            map,
            ..SpectralSettings::with_nodes(85)
        };
        let rep = spectral::solve(&run.scene, &settings, &start).unwrap();
        assert!(rep.converged(), "{map:?}: {:?}", rep.status);
        let s = &rep.shape.observables;
        (rel(s.tension, o.tension), (s.eta - o.eta).abs())
    };
    let (plain_sigma, plain_eta) = err(spectral::NodeMap::Chebyshev);
    let (map_sigma, map_eta) = err(spectral::NodeMap::Tanh(1.0));
    assert!(
        plain_sigma > 1e-4 && plain_eta > 3e-2,
        "{plain_sigma:e} {plain_eta:e}"
    );
    assert!(
        map_sigma < plain_sigma / 4.0,
        "{map_sigma:e} vs {plain_sigma:e}"
    );
    assert!(map_eta < plain_eta / 2.5, "{map_eta:e} vs {plain_eta:e}");
}

#[test]
fn a_solve_at_its_round_off_floor_is_converged_not_out_of_iterations() {
    // The free vesicle with C0 = 1: Newton reaches the collocation's round-off floor
    // (1e-14 N^4, 3e-7 at N = 75) above the tolerance 1e-11, where steps no longer halve the
    // residual; it used to creep there until max_iterations and report a failure.
    let run = spindle::config::load(Path::new("configs/spontaneous-curvature.toml")).unwrap();
    let report = spectral::solve(&run.scene, &SpectralSettings::default(), &Start::prolate())
        .expect("starts");
    assert_eq!(report.status, Status::Converged, "{:?}", report.residual);
    assert!(report.iterations < 20, "{}", report.iterations);
    let reference = shooting("configs/spontaneous-curvature.toml");
    let o = &report.shape.observables;
    assert!(rel(o.tension, reference.observables.tension) < 1e-7);
    assert!(rel(o.pressure, reference.observables.pressure) < 1e-7);
}
