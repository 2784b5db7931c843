//! Natural-parameter sweep in the pressure along the paper's fixed-length branch, each solve
//! started from the previous one's unknowns. Prints the scalars at every step.
//! Usage: cargo run --release --example sweep -- P_START P_END STEPS [SEGMENTS] [TARGETS...]
//! Targets are printed in full (they are passed through exactly).
use spindle::guess::starting_point;
use spindle::scene::{Quantity, Scene, Symmetry};
use spindle::shooting::{Layout, ShootingProblem};
use spindle::solve::{Run, solve_from};
use std::time::Instant;

const LENGTH: f64 = 3.619846757804;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let p0: f64 = args[0].parse().unwrap();
    let p1: f64 = args[1].parse().unwrap();
    let steps: usize = args[2].parse().unwrap();
    let segments: usize = args.get(3).map_or(4, |s| s.parse().unwrap());
    let targets: Vec<f64> = args.iter().skip(4).map(|s| s.parse().unwrap()).collect();
    let mut list: Vec<(f64, bool)> = (0..=steps)
        .map(|k| (p0 + (p1 - p0) * k as f64 / steps as f64, false))
        .collect();
    list.extend(targets.iter().map(|t| (*t, true)));
    list.sort_by(|a, b| {
        if p1 > p0 {
            a.0.partial_cmp(&b.0).unwrap()
        } else {
            b.0.partial_cmp(&a.0).unwrap()
        }
    });
    let mut x: Option<nalgebra::DVector<f64>> = None;
    for (p, is_target) in list {
        let scene = Scene::new(
            &[(Quantity::Length, LENGTH), (Quantity::Pressure, p)],
            0.0,
            Symmetry::Mirror,
        )
        .unwrap();
        let mut run = Run::new(scene.clone());
        run.solver.segments = segments;
        let layout = Layout::new(&scene, segments);
        let problem =
            ShootingProblem::new(layout.clone(), run.solver.offset(), run.solver.integrator());
        let x0 = x.clone().unwrap_or_else(|| {
            layout.encode(&starting_point(&scene, &run.guess, &layout, &problem))
        });
        let r = solve_from(&run, problem, x0, Instant::now());
        if !r.converged {
            println!(
                "P = {p}: not converged ({:?}, residual {:e})",
                r.stop, r.residual
            );
            break;
        }
        let o = &r.shape.as_ref().unwrap().observables;
        if is_target {
            println!(
                "TARGET P = {p} nu = {:.10} E = {:.10} Sigma = {:.10} h = {:.10} force = {:.10} pole_slope = {:.10} iters {}",
                o.reduced_volume,
                o.energy,
                o.tension,
                o.height,
                o.force,
                o.pole_slope,
                r.iterations
            );
        }
        println!(
            "P = {p:.4} nu = {:.5} E = {:.4} Sigma = {:.4} h = {:.4} force = {:.4} a = {:.6} eta = {:.6} iters {}",
            o.reduced_volume,
            o.energy,
            o.tension,
            o.height,
            o.force,
            o.pole_slope,
            o.eta,
            r.iterations
        );
        x = Some(r.unknowns.clone());
    }
}
