//! Where a default solve's time goes: `count` solves (200 unless given) of a config (the
//! built-in free prolate at nu = 0.90 unless given), for a profiler, e.g.
//!
//! ```sh
//! cargo build --release --example profile_solve
//! valgrind --tool=callgrind --callgrind-out-file=cg.out \
//!     target/release/examples/profile_solve configs/prolate-0.90.toml 20
//! callgrind_annotate --inclusive=yes cg.out | head -80
//! ```
//!
//! (instruction counts: repeatable whatever else the machine is doing). With `shots` as the
//! config, `count` plain pole-to-equator shots instead (`spindle::bench::one_shot_seconds`,
//! which solves the default once first): two counts give the instructions of one shot. With
//! `previous`, `count` solves of the free prolate at `nu = 0.89` from the converged `0.90`
//! (`spindle::bench::next_on_family`: the previous point of the family with its Jacobian, as
//! the benches time it).
//! With `residual` or `jacobian`, `count` evaluations of the default shape's shooting residual
//! (with its Jacobian) at its converged unknowns, to the accuracy given third (the finest, the
//! integrator's `1e-11`, unless given): what a linearization costs against a residual
//! (`solve::JACOBIAN_COST`), on the segments `SEGS` names in the environment if set.

fn main() {
    let mut args = std::env::args().skip(1);
    let config = args.next();
    let count: usize = args
        .next()
        .map(|n| n.parse().expect("a count"))
        .unwrap_or(200);
    if config.as_deref() == Some("shots") {
        std::hint::black_box(spindle::bench::one_shot_seconds(count));
        return;
    }
    if let Some(which @ ("residual" | "jacobian")) = config.as_deref() {
        let mut run = spindle::config::default_run();
        if let Ok(n) = std::env::var("SEGS") {
            run.solver.segments = Some(n.parse().expect("a count"));
        }
        let report = spindle::solve::solve(&run);
        let problem = spindle::solve::problem_of(&run, &report);
        let accuracy: f64 = args
            .next()
            .map(|a| a.parse().expect("an accuracy"))
            .unwrap_or(problem.integrator.rtol);
        for _ in 0..count {
            let evaluation = problem.evaluate(&report.unknowns, accuracy, which == "jacobian");
            std::hint::black_box(evaluation.expect("the converged shape integrates"));
        }
        return;
    }
    if config.as_deref() == Some("previous") {
        let next =
            spindle::bench::next_on_family(&spindle::solve::solve(&spindle::config::default_run()));
        for _ in 0..count {
            std::hint::black_box(spindle::solve::solve(&next));
        }
        return;
    }
    let run = match config {
        Some(path) => spindle::config::load(std::path::Path::new(&path)).expect("a config"),
        None => spindle::config::default_run(),
    };
    for _ in 0..count {
        std::hint::black_box(spindle::solve::solve(&run));
    }
}
