use spindle::scene::{Quantity, Scene, Symmetry};
use spindle::solve::{Run, solve};
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let nu = args.first().copied().unwrap_or(0.9);
    let scene = Scene::new(
        &[(Quantity::ReducedVolume, nu), (Quantity::Force, 0.0)],
        0.0,
        Symmetry::Mirror,
    )
    .unwrap();
    let run = Run::new(scene);
    let t = std::time::Instant::now();
    let r = solve(&run);
    println!(
        "{:?} converged={} stop={:?} iters={} residual={:e} rhs={} res={} jac={} damp={:?} hint={:?}",
        t.elapsed(),
        r.converged,
        r.stop,
        r.iterations,
        r.residual,
        r.rhs_evaluations,
        r.residual_evaluations,
        r.jacobian_evaluations,
        r.dampings,
        r.hint
    );
    if let Some(s) = &r.shape {
        println!("{:#?}", s.observables);
        println!("{} contour points", s.contour.len());
    }
    println!("x = {:?}", r.unknowns.as_slice());
}
