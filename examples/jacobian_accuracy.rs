//! How accurate the shooting Jacobian is when the variational equations are integrated to a
//! coarse accuracy: on the default shape's solution, on the two segments its solve converges on
//! and on eight, for accuracies from `1e-3` to `1e-10`,
//! the right-hand sides spent and `||J^-1 (J_acc - J)||_F` against the Jacobian at `1e-13`
//! (the factor by which a Newton step with `J_acc` contracts besides the quadratic term).
//! The figures behind `solve::JACOBIAN_ACCURACY`:
//! `cargo run --release --example jacobian_accuracy`.

fn main() {
    for segments in [2, 8] {
        let mut run = spindle::config::default_run();
        run.solver.segments = Some(segments);
        let report = spindle::solve::solve(&run);
        let problem = spindle::solve::problem_of(&run, &report);
        let x = &report.unknowns;
        let exact = problem
            .evaluate(x, 1e-13, true)
            .expect("the default shape integrates")
            .jacobian
            .expect("asked for");
        let lu = exact.clone().lu();
        println!("{segments} segments");
        println!("accuracy  rhs  max|dJ|/max|J|  ||J^-1 dJ||_F");
        for accuracy in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-10] {
            let e = problem
                .evaluate(x, accuracy, true)
                .expect("the default shape integrates");
            let d = e.jacobian.expect("asked for") - &exact;
            let relative = lu
                .solve(&d)
                .expect("the default Jacobian is regular")
                .norm();
            println!(
                "{accuracy:8.0e}  {:3}  {:14.2e}  {relative:13.2e}",
                e.rhs_evaluations,
                d.amax() / exact.amax()
            );
        }
    }
}
