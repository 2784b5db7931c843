//! Continuation benchmarks (issue targets on the 2-core machine: one step under 0.5 ms, the
//! whole Table 1 walk under 0.5 s, all of `spindle validate` under 5 s).
//! Run with `cargo bench --bench branch`.
//!
//! A step is measured as the difference of two walks along the free prolate family from
//! nu = 0.90 with a fixed step of 0.02: eleven steps and one (both include the start's
//! linearization), divided by ten.

use criterion::{Criterion, criterion_group, criterion_main};
use spindle::branch::follow;
use spindle::continuation::{self, Quiet, Settings};
use spindle::scene::{Parameter, Quantity};
use spindle::solve::{problem_for, solve};
use std::hint::black_box;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Duration;

fn steps(c: &mut Criterion) {
    let run = spindle::config::default_run();
    let start = solve(&run);
    assert!(start.converged());
    let problem = problem_for(&run, start.segments);
    for n in [1usize, 11] {
        let mut settings = Settings::towards(Parameter::Fixed(Quantity::ReducedVolume), 0.3);
        settings.max_points = n;
        settings.initial_step = 0.02;
        settings.max_step = 0.02;
        let walk = || {
            continuation::continue_branch(
                &problem,
                &start.unknowns,
                &settings,
                &run.solver,
                &mut Quiet,
            )
        };
        assert_eq!(
            walk().points.len(),
            n + 1,
            "{n} steps of 0.02 from nu = 0.90"
        );
        c.bench_function(
            &format!("free prolate family from nu = 0.90: {n} continuation steps of 0.02"),
            |b| b.iter(|| black_box(walk())),
        );
    }
}

fn walks(c: &mut Criterion) {
    let mut group = c.benchmark_group("whole");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    let run = spindle::config::load(Path::new("configs/table1-branch.toml")).expect("config");
    let settings = run.branch.clone().expect("a [branch] table");
    let report = follow(&run, &settings, &mut |_| ControlFlow::Continue(()));
    assert_eq!(report.stops().count(), 10);
    group.bench_function(
        "Table 1 walk (both arms, 10 stops, folds located, every shape recorded)",
        |b| b.iter(|| black_box(follow(&run, &settings, &mut |_| ControlFlow::Continue(())))),
    );
    assert!(spindle::validate::validate(&mut |_| {}).passed());
    group.bench_function("spindle validate (every check)", |b| {
        b.iter(|| black_box(spindle::validate::validate(&mut |_| {})))
    });
    group.finish();
}

criterion_group!(benches, steps, walks);
criterion_main!(benches);
