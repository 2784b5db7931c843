//! Where a default solve's time goes: 200 solves of the free prolate at nu = 0.90, for a
//! profiler, e.g.
//!
//! ```sh
//! cargo build --release --example profile_solve
//! valgrind --tool=callgrind --callgrind-out-file=cg.out target/release/examples/profile_solve
//! callgrind_annotate --inclusive=yes cg.out | head -80
//! ```
//!
//! (instruction counts: repeatable whatever else the machine is doing).

fn main() {
    let run = spindle::config::default_run();
    for _ in 0..200 {
        std::hint::black_box(spindle::solve::solve(&run));
    }
}
