//! The free prolate branch: row (d) of the paper, the default run, and the approach to the
//! sphere as nu -> 1, where the l = 2 mode turns neutral at Sigma = -6, P = +12.

mod common;
use common::{config, paper_row, parse, solved};
use spindle::config::default_run;

#[test]
fn default_run_is_row_d() {
    assert_eq!(default_run().scene, config("prolate-0.90").scene);
    assert_eq!(default_run().solver, config("prolate-0.90").solver);
    let (_, built_in) = solved(&default_run());
    let (_, from_file) = solved(&config("prolate-0.90"));
    assert_eq!(built_in, from_file);
    let paper = paper_row("d");
    let o = built_in;
    assert!((o.reduced_volume - 0.9).abs() < 1e-10);
    assert!(o.force == 0.0);
    // Row (d) agrees to a unit of its last printed digit: Sigma, h and E round to the printed
    // values; P = 11.3453 would round to 11.35, the paper prints 11.34.
    assert!(
        (o.pressure - paper.pressure).abs() < 0.01,
        "P {}",
        o.pressure
    );
    assert!(
        (o.tension - paper.tension).abs() < 0.005,
        "Sigma {}",
        o.tension
    );
    assert!((o.height - paper.height).abs() < 0.005, "h {}", o.height);
    assert!((o.energy - paper.energy).abs() < 0.005, "E {}", o.energy);
}

fn free(nu: f64) -> spindle::observables::Observables {
    solved(&parse(&format!(
        "[fixed]\nreduced_volume = {nu}\nforce = 0\n[solver]\ntolerance = 1e-12\n"
    )))
    .1
}

#[test]
fn free_prolate_approaches_sphere_limit() {
    // Near the sphere the prolate branch leaves the transcritical l = 2 bifurcation:
    // Sigma + 6 and P - 12 vanish like sqrt(1 - nu). Extrapolating in sqrt(1 - nu) from
    // nu = 1 - 1e-4 and 1 - 1e-5 gives the limits; their signs are those of row (d)
    // (Sigma < 0 < P), not those of the paper's sentence "-P/2 = Sigma = 6".
    let eps = [1e-3, 1e-4, 1e-5];
    let o: Vec<_> = eps.iter().map(|e| free(1.0 - e)).collect();
    for x in &o {
        assert!(x.tension < 0.0 && x.pressure > 0.0);
    }
    // sqrt scaling: each decade of 1 - nu divides the distance to the limit by sqrt(10).
    let ratio = (o[1].tension + 6.0) / (o[2].tension + 6.0);
    assert!((ratio / 10f64.sqrt() - 1.0).abs() < 0.05, "ratio {ratio}");
    let extrapolate = |a: f64, b: f64| {
        let (ra, rb) = (eps[1].sqrt(), eps[2].sqrt());
        (b * ra - a * rb) / (ra - rb)
    };
    let sigma = extrapolate(o[1].tension, o[2].tension);
    let pressure = extrapolate(o[1].pressure, o[2].pressure);
    assert!((sigma + 6.0).abs() < 2e-3, "Sigma -> {sigma}");
    assert!((pressure - 12.0).abs() < 2e-3, "P -> {pressure}");
    // ... and the branch meets the sphere: length -> pi, height -> 2, the deformation
    // growing like sqrt(1 - nu): (h - 2) / sqrt(1 - nu) is the same, 2.58, at 1e-4 and 1e-5.
    assert!((o[2].length - std::f64::consts::PI).abs() < 5e-3);
    let slope: Vec<f64> = o
        .iter()
        .zip(eps)
        .map(|(x, e)| (x.height - 2.0) / e.sqrt())
        .collect();
    assert!(
        (slope[1] - 2.58).abs() < 5e-3 && (slope[2] - 2.58).abs() < 5e-3,
        "{slope:?}"
    );
}

#[test]
fn exact_newton_converges_quadratically() {
    // Exact Newton (a Jacobian at every step: `NewtonSettings::with_tolerance`) on the
    // default solve's problem; the default takes Broyden steps between exact Jacobians
    // (`solve::newton_settings`, the next test).
    let run = default_run();
    let prepared = spindle::solve::prepare(&run);
    let report = spindle::root::solve(
        &prepared.problem,
        prepared.start.clone(),
        spindle::root::NewtonSettings::with_tolerance(run.solver.tolerance),
        run.solver.max_iterations,
    );
    assert!(report.converged());
    let r = &report.residual_history;
    assert!(r.len() >= 4, "{r:?}");
    // Each step at least squares the residual (up to a constant), down to the noise floor of
    // the integration (it runs at tolerance / 10 = 1e-11 at the end); the last step, from
    // about 5e-6 to about 5e-11, is the one in the quadratic regime.
    for w in r.windows(2) {
        if w[1] > 1e-12 {
            assert!(w[1] <= 10.0 * w[0] * w[0], "{r:?}");
        }
    }
    let n = r.len();
    assert!(r[n - 2] < 1e-4 && r[n - 1] <= 1e-10, "{r:?}");
    assert!(
        report.dampings.iter().all(|d| *d == 1.0),
        "{:?}",
        report.dampings
    );
}

#[test]
fn broyden_steps_reach_the_same_root_with_fewer_linearizations() {
    // The default solve's Newton with Broyden steps between exact Jacobians
    // (`NewtonSettings::broyden`), on the problem of a 1e-12 run (integrated at 1e-13) and
    // driven to a residual of 1e-13 so that both roots are pinned down: the same root as exact
    // Newton's, for fewer linearizations and more (cheap) residuals.
    let run = parse("[fixed]\nreduced_volume = 0.9\nforce = 0\n[solver]\ntolerance = 1e-12\n");
    let prepared = spindle::solve::prepare(&run);
    let newton = spindle::root::NewtonSettings::with_tolerance(1e-13);
    // The default solve's settings are these Broyden ones.
    let default = spindle::solve::newton_settings(&run);
    assert!(
        default.broyden && default.chord_contraction == 0.05,
        "{default:?}"
    );
    let solve = |settings| {
        spindle::root::solve(
            &prepared.problem,
            prepared.start.clone(),
            settings,
            run.solver.max_iterations,
        )
    };
    let exact = solve(newton);
    let broyden = solve(spindle::root::NewtonSettings {
        chord_contraction: 0.05,
        broyden: true,
        ..newton
    });
    assert!(
        exact.converged() && broyden.converged(),
        "{:?}",
        broyden.stop
    );
    assert!(broyden.residual <= 1e-13);
    let distance = exact
        .x
        .iter()
        .zip(broyden.x.iter())
        .map(|(a, b)| (a - b).abs() / a.abs().max(1.0))
        .fold(0.0, f64::max);
    assert!(distance <= 1e-12, "{distance:e}");
    assert!(
        broyden.counts.linearizations < exact.counts.linearizations,
        "{:?} vs {:?}",
        broyden.counts,
        exact.counts
    );
    assert!(broyden.counts.residuals > exact.counts.residuals);
    // Every step full (no damping), and each at least halved the residual (the Broyden ones
    // contract by far more; a weaker step brings an exact Jacobian back).
    assert!(broyden.dampings.iter().all(|d| *d == 1.0));
    let r = &broyden.residual_history;
    assert!(r.windows(2).all(|w| w[1] <= 0.5 * w[0]), "{r:?}");
}

#[test]
fn a_start_at_the_root_is_accepted_at_once() {
    // A converged shape fed back as the start (as a continuation corrector would) converges
    // without a Newton step, instead of failing its line search at round-off.
    let run = default_run();
    let (first, _) = solved(&run);
    let problem = spindle::solve::problem_for(&run, first.segments);
    let again = spindle::solve::solve_from(&run, problem, first.unknowns.clone());
    assert!(again.converged(), "{:?}", again.hint);
    assert_eq!(again.iterations, 0);
}
