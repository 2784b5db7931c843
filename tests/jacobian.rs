//! The assembled Jacobian (variational equations, pole-series derivatives, the length column,
//! the matching rows) against central differences of the residual, for every kind of scene:
//! free (mirror), fixed length and pressure (`eta` unknown, log terms), fixed height,
//! spontaneous curvature, and the whole contour (`symmetry = "none"`).
//!
//! The point is a converged shape moved off the root, so that every row is exercised away
//! from zero. The integrator runs at 1e-13 and the pole offset is held fixed, so that the
//! differences are smooth in the unknowns.

mod common;
use common::{config, solved};
use nalgebra::DVector;
use spindle::integrate::IntegratorSettings;

fn check(name: &str) {
    let run = config(name);
    let (report, observables) = solved(&run);
    let mut problem = spindle::solve::problem_for(&run, report.segments);
    problem.offset.fixed = Some(observables.pole_offset);
    problem.integrator = IntegratorSettings::with_tolerance(1e-13);
    // Off the root by a deterministic, component-dependent amount.
    let x = DVector::from_iterator(
        report.unknowns.len(),
        report
            .unknowns
            .iter()
            .enumerate()
            .map(|(i, v)| v + 1e-3 * (1.0 + v.abs()) * (0.37 * i as f64).sin()),
    );
    let tol = problem.integrator.rtol;
    let lin = problem
        .evaluate(&x, tol, true)
        .expect("the Jacobian evaluates");
    let residual = problem
        .evaluate(&x, tol, false)
        .expect("the residual evaluates")
        .residual;
    let apply = |y: &DVector<f64>| problem.evaluate(y, tol, false).unwrap().residual;
    assert!(
        (&lin.residual - &residual).amax() < 1e-12,
        "{name}: residual with and without the Jacobian differ"
    );
    assert!(residual.amax() > 1e-6, "{name}: the point is off the root");
    let mut worst: f64 = 0.0;
    for j in 0..x.len() {
        let h = 1e-5 * (1.0 + x[j].abs());
        let (mut plus, mut minus) = (x.clone(), x.clone());
        plus[j] += h;
        minus[j] -= h;
        let fd = (apply(&plus) - apply(&minus)) / (2.0 * h);
        let column = lin.jacobian.as_ref().unwrap().column(j);
        let scale = 1.0 + fd.amax();
        worst = worst.max((column - &fd).amax() / scale);
    }
    assert!(
        worst < 1e-7,
        "{name}: Jacobian and central differences differ by {worst:e} (relative to the column)"
    );
}

#[test]
fn free_prolate() {
    check("prolate-0.90");
}

#[test]
fn spindle_with_unknown_force() {
    check("table1-c");
}

#[test]
fn fixed_height() {
    check("fixed-height");
}

#[test]
fn spontaneous_curvature() {
    check("spontaneous-curvature");
}

#[test]
fn whole_contour_without_symmetry() {
    check("asymmetric");
}
