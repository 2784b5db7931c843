//! Issue 8's speed targets as criterion measures them, in plain shots: the free prolate at
//! `nu = 0.90` to tolerance `1e-10` from the default start (target: 12 shots), and from the
//! previous point of its family, `nu = 0.89` from the converged `0.90` (target: 5).
//! Run with `cargo bench --bench targets`.
//!
//! The targets are ratios so that the machine's load cancels, but the medians of two
//! benchmarks (`cargo bench --bench solve`, the solve's and the shot's) are taken seconds
//! apart, and on a shared machine the load moves between them: three runs in a row gave a
//! default solve of 13.4, 11.9 and 14.2 shots. Here every sample is counted in shots timed
//! right after it: criterion's measurement ([`InShots`]) times the sample's batch of solves,
//! then runs the unit shot ([`spindle::bench::UnitShot`]) for as long again, and reports the
//! batch in those shots. Criterion then reports shots per solve (`time` in its output is in
//! that unit), from samples each made under the same load as the shots it is divided by.

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use spindle::bench::UnitShot;
use spindle::config;
use spindle::solve::solve;
use std::hint::black_box;
use std::time::Instant;

/// A measurement in plain shots: a batch's wall time over the mean time of the unit shots run
/// right after it, for at least as long as the batch.
struct InShots {
    shot: UnitShot,
}

impl Measurement for InShots {
    type Intermediate = Instant;
    type Value = f64;

    fn start(&self) -> Instant {
        Instant::now()
    }

    fn end(&self, started: Instant) -> f64 {
        let batch = started.elapsed().as_secs_f64();
        batch / self.shot.seconds_for(batch)
    }

    fn add(&self, a: &f64, b: &f64) -> f64 {
        a + b
    }

    fn zero(&self) -> f64 {
        0.0
    }

    fn to_f64(&self, value: &f64) -> f64 {
        *value
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        &Shots
    }
}

/// Values in shots, unscaled.
struct Shots;

impl ValueFormatter for Shots {
    fn scale_values(&self, _typical: f64, _values: &mut [f64]) -> &'static str {
        "shots"
    }

    fn scale_throughputs(
        &self,
        _typical: f64,
        _: &Throughput,
        _values: &mut [f64],
    ) -> &'static str {
        "shots"
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "shots"
    }
}

fn targets(c: &mut Criterion<InShots>) {
    let prolate = config::default_run();
    let previous = solve(&prolate);
    assert!(previous.converged());
    c.bench_function(
        "default solve, free prolate nu=0.90 tol=1e-10 (target 12)",
        |b| b.iter(|| black_box(solve(black_box(&prolate)))),
    );
    // The previous point of the family, 0.01 away in nu, with its unknowns and last Jacobian.
    let next = spindle::bench::next_on_family(&previous);
    assert!(solve(&next).converged());
    c.bench_function("nu=0.89 from the converged nu=0.90 (target 5)", |b| {
        b.iter(|| black_box(solve(black_box(&next))))
    });
}

fn in_shots() -> Criterion<InShots> {
    Criterion::default().with_measurement(InShots {
        shot: UnitShot::new(),
    })
}

criterion_group! {
    name = benches;
    config = in_shots();
    targets = targets
}
criterion_main!(benches);
