//! A solve from spindle's own start tries two segments first (`solve::solve_direct`): where it
//! keeps them, it finds the shape the eight-segment solve finds, to the tolerance; where it
//! does not, it is the eight-segment solve, its attempt counted in.

mod common;

use common::{config, parse, root};
use spindle::run::{MIN_AUTO_SEGMENTS, Run};
use spindle::solve::{COARSE_SEGMENTS, SolveReport, solve};

/// The same run on the eight segments spindle would otherwise take.
fn on_eight(run: &Run) -> SolveReport {
    let mut eight = run.clone();
    eight.solver.segments = Some(MIN_AUTO_SEGMENTS);
    solve(&eight)
}

/// The largest relative difference of the reported scalars (`spindle bench`'s measure).
fn difference(a: &SolveReport, b: &SolveReport) -> f64 {
    spindle::bench::error(
        &a.converged_shape().unwrap().observables,
        &b.converged_shape().unwrap().observables,
    )
    .0
}

/// Free shapes over reduced volume, spontaneous curvature and symmetry, a pole force, and
/// every config of the repository that is a single solve.
fn scenes() -> Vec<(String, Run)> {
    let mut scenes = Vec::new();
    for nu in [0.6, 0.75, 0.85, 0.9, 0.95, 0.99, 0.995] {
        for c0 in [-2.0, 0.0, 1.0, 2.0] {
            for symmetry in ["mirror", "none"] {
                let text = format!(
                    "[membrane]\nspontaneous_curvature = {c0}\n[fixed]\nreduced_volume = {nu}\nforce = 0\n[shape]\nsymmetry = \"{symmetry}\"\n"
                );
                scenes.push((format!("nu {nu}, C0 {c0}, {symmetry}"), parse(&text)));
            }
        }
        let text = format!("[fixed]\nreduced_volume = {nu}\nforce = 1\n");
        scenes.push((format!("nu {nu}, force 1"), parse(&text)));
    }
    let mut names: Vec<String> = std::fs::read_dir(root().join("configs"))
        .unwrap()
        .filter_map(|e| {
            let path = e.unwrap().path();
            let name = path.file_stem()?.to_str()?.to_string();
            (path.extension()? == "toml").then_some(name)
        })
        .collect();
    names.sort();
    for name in names.into_iter().filter(|n| n != "map") {
        let run = config(&name);
        if run.branch.is_none() {
            scenes.push((format!("configs/{name}.toml"), run));
        }
    }
    scenes
}

#[test]
fn the_two_segment_solve_finds_the_eight_segment_shape_or_is_that_solve() {
    let (mut coarse, mut fell_back) = (0, 0);
    for (name, run) in scenes() {
        let report = solve(&run);
        let eight = on_eight(&run);
        if report.segments == COARSE_SEGMENTS {
            coarse += 1;
            assert!(report.converged() && eight.converged(), "{name}");
            let tolerance = run.solver.tolerance;
            let d = difference(&report, &eight);
            // Each within the tolerance of the exact shape (the error estimate holds it).
            assert!(d <= 3.0 * tolerance, "{name}: {d:e} apart");
            assert!(report.error_estimate.unwrap() <= tolerance, "{name}");
        } else if report.continuation_steps > 0 {
            // Reached by continuation from a start solved on two segments, walked on eight.
            assert!(report.converged() && eight.converged(), "{name}");
            let d = difference(&report, &eight);
            assert!(d <= 3.0 * run.solver.tolerance, "{name}: {d:e} apart");
        } else if report.segments == MIN_AUTO_SEGMENTS && run.solver.segments.is_none() {
            // Not kept, or not tried: the eight-segment solve itself.
            fell_back += 1;
            assert_eq!(report.status, eight.status, "{name}");
            assert_eq!(report.unknowns, eight.unknowns, "{name}");
            assert!(report.rhs_evaluations >= eight.rhs_evaluations, "{name}");
        }
    }
    assert!(coarse >= 40, "{coarse} scenes kept two segments");
    assert!(fell_back >= 5, "{fell_back} scenes solved on eight");
}

#[test]
fn a_failed_attempt_is_counted_in() {
    // At nu = 0.6 the two-segment attempt does not converge cleanly from the spheroid.
    let run = parse("[fixed]\nreduced_volume = 0.6\nforce = 0\n");
    let report = solve(&run);
    let eight = on_eight(&run);
    assert!(report.converged());
    assert_eq!(report.segments, MIN_AUTO_SEGMENTS);
    assert_eq!(report.unknowns, eight.unknowns);
    assert!(report.rhs_evaluations > eight.rhs_evaluations);
    assert!(report.jacobian_evaluations > eight.jacobian_evaluations);
}
