//! A natural-parameter sweep in the pressure along the paper's fixed-length branch (the
//! meridional length of the free prolate at nu = 0.90), each solve started from the previous
//! one's unknowns. It is how the deflated branch of Table 1 (rows e to j) was walked through
//! its folds in nu, and where the four-digit guesses of configs/table1-*.toml come from.
//!
//! Usage: cargo run --release --example sweep -- P_START P_END STEPS [SEGMENTS [TARGET...]]
//! Every step prints its observables; the TARGET pressures (also solved exactly) print with
//! ten digits.

use nalgebra::DVector;
use spindle::guess::starting_point;
use spindle::run::Run;
use spindle::scene::{Quantity, Scene, Symmetry};
use spindle::shooting::{Layout, ShootingProblem};
use spindle::solve::solve_from;
use std::process::ExitCode;

const LENGTH: f64 = 3.619846757804;

fn main() -> ExitCode {
    let args: Vec<f64> = match std::env::args().skip(1).map(|a| a.parse()).collect() {
        Ok(v) => v,
        Err(e) => {
            eprintln!("sweep: arguments must be numbers ({e})");
            return ExitCode::from(2);
        }
    };
    if args.len() < 3 || args[2] < 1.0 {
        eprintln!("usage: sweep P_START P_END STEPS [SEGMENTS [TARGET...]]");
        return ExitCode::from(2);
    }
    let (p0, p1, steps) = (args[0], args[1], args[2] as usize);
    let segments = args.get(3).map_or(8, |s| *s as usize);
    let mut pressures: Vec<(f64, bool)> = (0..=steps)
        .map(|k| (p0 + (p1 - p0) * k as f64 / steps as f64, false))
        .chain(args.iter().skip(4).map(|t| (*t, true)))
        .collect();
    let direction = (p1 - p0).signum();
    pressures.sort_by(|a, b| (direction * a.0).total_cmp(&(direction * b.0)));

    let mut previous: Option<DVector<f64>> = None;
    for (pressure, target) in pressures {
        let scene = Scene::new(
            &[(Quantity::Length, LENGTH), (Quantity::Pressure, pressure)],
            0.0,
            Symmetry::Mirror,
        )
        .expect("a valid scene");
        let mut run = Run::new(scene.clone());
        run.solver.segments = Some(segments);
        let layout = Layout::new(&scene, segments);
        let problem =
            ShootingProblem::new(layout.clone(), run.solver.offset(), run.solver.integrator());
        let x0 = previous.clone().unwrap_or_else(|| {
            layout.encode(&starting_point(&scene, &run.guess, &layout, &problem))
        });
        let report = solve_from(&run, problem, x0);
        let Some(shape) = report.converged_shape() else {
            eprintln!(
                "P = {pressure}: not converged: {}",
                report.hint.unwrap_or_default()
            );
            return ExitCode::from(1);
        };
        let o = &shape.observables;
        let digits = if target { 10 } else { 4 };
        println!(
            "{}P = {pressure:.4} nu = {:.d$} E = {:.d$} Sigma = {:.d$} h = {:.d$} force = {:.d$} pole_slope = {:.d$} ({} iterations)",
            if target { "TARGET " } else { "" },
            o.reduced_volume,
            o.energy,
            o.tension,
            o.height,
            o.force,
            o.pole_slope,
            report.iterations,
            d = digits
        );
        previous = Some(report.unknowns.clone());
    }
    ExitCode::SUCCESS
}
