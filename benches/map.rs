//! The spindle map benchmark (issue target on the 2-core machine: the full map of
//! `configs/map.toml`, 28 branches and the free family, written with `--out`, in under a
//! minute). Run with `cargo bench --bench map`.
//!
//! It does what `spindle map configs/map.toml --out DIR` does: every job on rayon's threads
//! (one per core), the set assembled from their text and written into a fresh directory; and
//! the same on one thread, for the parallel speed-up.

use criterion::{Criterion, criterion_group, criterion_main};
use rayon::prelude::*;
use spindle::map::{MapSettings, run_job};
use spindle::output::map::{config_of, job_output, map_set};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn whole_map(settings: &MapSettings, threads: usize) -> spindle::output::FileSet {
    let jobs = settings.jobs();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("threads");
    let outputs: Vec<_> = pool.install(|| {
        (0..jobs.len())
            .into_par_iter()
            .map(|i| job_output(i, &run_job(jobs[i], settings, &|| false)))
            .collect()
    });
    map_set(&config_of(settings), None, &outputs)
}

fn map(c: &mut Criterion) {
    let settings = spindle::config::load_map(Path::new("configs/map.toml")).expect("config");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut group = c.benchmark_group("map");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(30));
    let set = whole_map(&settings, cores);
    assert_eq!(set.object["jobs"].as_array().unwrap().len(), 29);
    group.bench_function(
        format!("configs/map.toml, computed and written ({cores} threads)"),
        |b| {
            b.iter(|| {
                let dir = tempfile::tempdir().unwrap();
                let set = whole_map(&settings, cores);
                spindle::output::write_set(dir.path(), &set).unwrap();
                black_box(set)
            })
        },
    );
    group.bench_function("configs/map.toml, computed (1 thread)", |b| {
        b.iter(|| black_box(whole_map(&settings, 1)))
    });
    group.finish();
}

criterion_group!(benches, map);
criterion_main!(benches);
