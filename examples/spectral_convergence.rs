//! Error of the spectral solver against the shooting solver as the degree N grows:
//! `cargo run --release --example spectral_convergence -- configs/prolate-0.90.toml`.
//! Prints one row per N = 15, 25, ..., 125 with the relative differences in P, Sigma, L,
//! height, energy and the force (absolute).
use spindle::spectral::{self, SpectralSettings, Start};
use std::path::Path;

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or("configs/prolate-0.90.toml".into());
    let run = spindle::config::load(Path::new(&path)).expect("a valid config");
    let report = spindle::solve::solve(&run);
    let shape = report
        .converged_shape()
        .expect("the shooting solve converges");
    let o = &shape.observables;
    println!(
        "# {path}: shooting P {} Sigma {} L {} h {} E {} eta {}",
        o.pressure, o.tension, o.length, o.height, o.energy, o.eta
    );
    println!(
        "{:>4} {:>11} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "N",
        "status",
        "P",
        "Sigma",
        "L",
        "height",
        "energy",
        "eta",
        "fi_sprd",
        "eta_fit",
        "S_max",
        "resid"
    );
    let start = Start::from_shape(shape).expect("a usable contour");
    let spheroid = std::env::args().any(|a| a == "--spheroid");
    for n in (15..=125).step_by(10) {
        let start = if spheroid {
            Start::prolate()
        } else {
            start.clone()
        };
        let rep = spectral::solve(&run.scene, &SpectralSettings::with_nodes(n), &start)
            .expect("valid settings");
        let s = &rep.shape.observables;
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
        println!(
            "{:>4} {:>11} {:9.2e} {:9.2e} {:9.2e} {:9.2e} {:9.2e} {:9.2e} {:9.2e} {:9.2e} {:9.2e} {:9.2e}",
            n,
            format!("{:?}", rep.status),
            rel(s.pressure, o.pressure),
            rel(s.tension, o.tension),
            rel(s.length, o.length),
            rel(s.height, o.height),
            rel(s.energy, o.energy),
            (s.eta - o.eta).abs(),
            s.first_integral_spread,
            s.eta_pole_fit.map_or(f64::NAN, |e| (e - o.eta).abs()),
            s.shape_residual_max,
            rep.residual,
        );
    }
}
