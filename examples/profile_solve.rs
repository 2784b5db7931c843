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
//! which solves the default once first): two counts give the instructions of one shot.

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
    let run = match config {
        Some(path) => spindle::config::load(std::path::Path::new(&path)).expect("a config"),
        None => spindle::config::default_run(),
    };
    for _ in 0..count {
        std::hint::black_box(spindle::solve::solve(&run));
    }
}
