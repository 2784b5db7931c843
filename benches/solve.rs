//! Work benchmarks: whole solves from the default guess (the free prolate at nu = 0.90,
//! tolerance 1e-10), a spindle from its config (reached by continuation), and single shots.
//! Run with `cargo bench --bench solve`.

use criterion::{Criterion, criterion_group, criterion_main};
use spindle::config;
use spindle::integrate::{IntegratorSettings, shoot, shoot_variational};
use spindle::model::Parameters;
use spindle::model::variational::{extended_rhs, initial_sensitivity, pack};
use spindle::series::{OffsetRule, pole_start, pole_start_value};
use spindle::solve::solve;
use std::hint::black_box;
use std::path::Path;

fn solves(c: &mut Criterion) {
    let prolate = config::default_run();
    assert!(solve(&prolate).converged());
    c.bench_function(
        "solve free prolate nu=0.90 tol=1e-10 (default guess)",
        |b| b.iter(|| black_box(solve(black_box(&prolate)))),
    );
    // From a continuation predictor: the previous point of the family, 0.01 away in nu, with
    // its unknowns and last Jacobian (`SolveReport::as_previous`).
    let next = spindle::bench::next_on_family(&solve(&prolate));
    assert!(solve(&next).converged());
    c.bench_function(
        "solve free prolate nu=0.89 from the converged nu=0.90 (continuation predictor)",
        |b| b.iter(|| black_box(solve(black_box(&next)))),
    );
    let spindle_c = config::load(Path::new("configs/table1-c.toml")).expect("config");
    assert!(solve(&spindle_c).converged());
    c.bench_function(
        "solve Table 1 row c (spindle, from its config: continuation from P = 11.34)",
        |b| b.iter(|| black_box(solve(black_box(&spindle_c)))),
    );
}

fn kernels(c: &mut Criterion) {
    // The converged free prolate at nu = 0.90.
    let p = Parameters {
        eta: 0.0,
        sigma: -5.105367638721652,
        pressure: 11.345261419381458,
        c0: 0.0,
    };
    let (a, length) = (1.6303109701839156, 3.619846757803933);
    let rule = OffsetRule {
        series_order: 7,
        tolerance: 1e-11,
        fixed: None,
        s_min: 1e-7,
        s_max: 0.1,
    };
    let settings = IntegratorSettings::with_tolerance(1e-10);
    let (s0, y0, _truncation) = pole_start_value(a, &p, &rule);
    c.bench_function("one pole-to-equator shot (8 states, 1e-10)", |b| {
        b.iter(|| black_box(shoot(&p, y0, s0, length / 2.0, &settings).unwrap()))
    });
    let ext = pack(&y0, &initial_sensitivity());
    c.bench_function(
        "one pole-to-equator shot with variational equations (1e-10)",
        |b| {
            b.iter(|| {
                black_box(
                    shoot_variational(extended_rhs, &p, ext, s0, length / 2.0, &settings).unwrap(),
                )
            })
        },
    );
    c.bench_function(
        "pole series start with derivatives (order 7, force fixed at 0)",
        |b| b.iter(|| black_box(pole_start(black_box(a), &p, &rule, false))),
    );
    c.bench_function(
        "pole series start with derivatives (order 7, eta unknown: log terms)",
        |b| b.iter(|| black_box(pole_start(black_box(a), &p, &rule, true))),
    );
}

criterion_group!(benches, solves, kernels);
criterion_main!(benches);
