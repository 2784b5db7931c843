use spindle::scene::{Quantity, Scene, Symmetry};
use spindle::solve::{Run, solve};
fn main() {
    let scene = Scene::new(
        &[(Quantity::ReducedVolume, 0.9), (Quantity::Force, 0.0)],
        0.0,
        Symmetry::Mirror,
    )
    .unwrap();
    let mut run = Run::new(scene);
    run.solver.segments = std::env::args().nth(1).map_or(4, |s| s.parse().unwrap());
    let n = 200;
    let t = std::time::Instant::now();
    let mut rhs = 0;
    for _ in 0..n {
        let r = solve(&run);
        assert!(r.converged);
        rhs = r.rhs_evaluations;
    }
    println!("{:?} per solve, rhs {}", t.elapsed() / n, rhs);
}
