//! The spectral solver's accuracy at the poles of point-force shapes, plain Chebyshev nodes
//! against nodes clustered at the poles by a tanh map: writes `validation/spectral/poles.md`
//! (`cargo run --release --example spectral_poles > validation/spectral/poles.md`, or
//! `validation/spectral/make.sh`). Rows c and a of the paper's Table 1, N = 45..125, started
//! from the shooting shape; the errors are against the shooting solver.
use spindle::spectral::{self, NodeMap, SpectralSettings, Start, cheb};
use std::path::Path;

const MAPS: [NodeMap; 3] = [NodeMap::Chebyshev, NodeMap::Tanh(1.0), NodeMap::Tanh(1.5)];

fn name(map: NodeMap) -> String {
    match map {
        NodeMap::Chebyshev => "Chebyshev".into(),
        NodeMap::Tanh(b) => format!("tanh {b}"),
    }
}

/// Node spacing in arclength at arclength `s`: the interval of the mapped nodes holding it.
fn spacing(n: usize, map: NodeMap, length: f64, s: f64) -> f64 {
    let (x, _, _) = cheb::mapped(n, map);
    let sj: Vec<f64> = x.iter().map(|x| 0.5 * length * (1.0 - x)).collect();
    sj.windows(2)
        .find(|w| w[0] <= s && s <= w[1])
        .map_or(f64::NAN, |w| w[1] - w[0])
}

fn main() {
    println!("# Spectral accuracy at the poles of point-force shapes\n");
    println!(
        "Written by validation/spectral/make.sh (cargo run --release --example spectral_poles)."
    );
    println!(
        "Spectral (r, z) collocation at degree N started from the shooting shape, on the plain"
    );
    println!(
        "Chebyshev nodes and on nodes clustered at both poles by x = tanh(beta xi)/tanh(beta)"
    );
    println!("(`SpectralSettings::map = NodeMap::Tanh(beta)`; pole spacing 1/cosh^2(beta) of the");
    println!("plain one: 0.42 at beta = 1, 0.18 at 1.5). Errors against the shooting solver:");
    println!(
        "relative in Sigma, height and energy, absolute in eta, at the last iterate; Newton: steps"
    );
    println!("and status (`LineSearchFailed`: stopped above the round-off floor).\n");
    for row in ["c", "a"] {
        let path = format!("configs/table1-{row}.toml");
        let run = spindle::config::load(Path::new(&path)).expect("a valid config");
        let report = spindle::solve::solve(&run);
        let shape = report
            .converged_shape()
            .expect("the shooting solve converges");
        let o = &shape.observables;
        println!("## Row {row} (`{path}`)\n");
        println!(
            "Shooting: Sigma = {:.6}, height = {:.6}, energy = {:.6}, eta = {:.4}.\n",
            o.tension, o.height, o.energy, o.eta
        );
        if row == "a" {
            // The tether: the tube radius R is its waist, the least r at a local minimum of
            // the sampled r in the first quarter (the tube also bulges near the pole, where
            // cos psi vanishes too: the least |cos psi| alone picks either); the tube ends
            // (the flare) where r first exceeds 2 R.
            let c = &shape.contour;
            let q = c
                .windows(3)
                .filter(|w| w[1].s < 0.25 * o.length && w[0].r > w[1].r && w[1].r < w[2].r)
                .map(|w| &w[1])
                .min_by(|a, b| a.r.total_cmp(&b.r))
                .expect("a waist in the first quarter");
            let flare = c
                .iter()
                .find(|p| p.s > q.s && p.r > 2.0 * q.r)
                .map_or(f64::NAN, |p| p.s);
            println!(
                "The tether: tube radius R = {:.4} (its waist, at s = {:.4}, |cos psi| = {:.1e} there); \
                 the tube runs from the pole to the flare at s = {:.4} (r = 2R), of L = {:.4}.\n",
                q.r,
                q.s,
                q.psi.cos().abs(),
                flare,
                o.length
            );
            println!("| N | map | spacing at s = R | spacing at the flare | nodes in the tube |");
            println!("|---|---|---|---|---|");
            for n in [45, 75, 125] {
                for map in MAPS {
                    let (x, _, _) = cheb::mapped(n, map);
                    let inside = x
                        .iter()
                        .filter(|x| 0.5 * o.length * (1.0 - **x) <= flare)
                        .count();
                    println!(
                        "| {n} | {} | {:.4} | {:.4} | {inside} |",
                        name(map),
                        spacing(n, map, o.length, q.r),
                        spacing(n, map, o.length, flare)
                    );
                }
            }
            println!();
        }
        println!("| N | map | Sigma | height | energy | eta | Newton |");
        println!("|---|---|---|---|---|---|---|");
        let start = Start::from_shape(shape).expect("a usable contour");
        for n in (45..=125).step_by(20) {
            for map in MAPS {
                let settings = SpectralSettings {
                    map,
                    ..SpectralSettings::with_nodes(n)
                };
                let rep = spectral::solve(&run.scene, &settings, &start).expect("valid settings");
                let s = &rep.shape.observables;
                let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
                println!(
                    "| {n} | {} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {} {:?} |",
                    name(map),
                    rel(s.tension, o.tension),
                    rel(s.height, o.height),
                    rel(s.energy, o.energy),
                    (s.eta - o.eta).abs(),
                    rep.iterations,
                    rep.status
                );
            }
        }
        println!();
    }
    println!("{FINDINGS}");
}

const FINDINGS: &str = "## Findings

Why algebraic: with eta != 0 the shape has z = z0 + (eta/4) s^2 ln s + ... at each pole
(and r, psi the series' s^k ln^j s terms), H diverges like -(eta/2) ln s, and the collocated
r S needs the fourth derivative of z, which is (eta/4)(-2/s^2): a polynomial on any nodes
approximates it only algebraically. Row c: Sigma errs by 1.6e-3 at N = 45 and 8.0e-5 at
125 (order 2.9), eta by 0.20 and 0.030 (order 1.9).

Row a, the tether: a tube of radius R = 0.0185 runs from each pole to s = 0.23, and eta = 51
(2 Fbar) is the tube's force balance, set by its curvature 1/(2R) = 27. The plain nodes'
spacing at s = R is 0.022 at N = 45 (wider than the tube), 0.011 at N = 75 and 0.0063 at
N = 125, and the flare where the tube meets the body (r from R to 2R within about 0.07 of
arclength) is crossed by 0.063, 0.038, 0.022: one to three nodes. Until the spacing is well
below R the error is pre-asymptotic and not monotone: eta errs by 35 (70 %) at N = 45, 8.4
at 65, 9.9 at 85 and 3.5 (7 %) at 125; Sigma by 2.3e-2, 2.7e-4, 1.3e-3, 2.0e-4; Newton needs
40 to 44 steps at N = 85..125. The tube is the finest scale, finer than the node spacing at
the paper's N = 75, and it sits where the s^2 ln s singularity is, so both cost accuracy at
once.

What works: the tanh map with beta = 1 (pole spacing 0.42 of the plain one, middle 1.31
coarser). Row c at N = 125: Sigma 2.7e-5 against 8.0e-5 (3x), height 8.6e-8 against 1.2e-5,
energy 5.6e-5 against 8.9e-5, eta 4.9e-3 against 3.0e-2 (6x); at N = 85 Sigma 10x and eta
4.5x. Row a at N = 125: Sigma 8.6e-6 against 2.0e-4 (23x), height 2.4e-5 against 9.4e-5,
energy 2.6e-4 against 9.6e-4, eta 1.7 against 3.5 (2x), in fewer Newton steps (tests/
spectral.rs pins the row c gain at N = 85). What does not: the convergence stays algebraic
(the map only moves the constant: g'(1) != 0, the s^2 ln s type is unchanged), and the Sigma
and energy errors of row c level off near 3e-5 and 6e-5 under the map; a stronger map
(beta = 1.5, pole spacing 0.18) amplifies the round-off of the fourth-derivative matrix by
about (1/0.18)^4 = 1000 and Newton stalls above the floor at N >= 65 (LineSearchFailed, errors
1e-3 and worse). Not tried here: subtracting the known singular part (eta/4) s^2 ln(s/L) -
(eta/4) (L - s)^2 ln((L - s)/L) from z (ln(s/L) is analytic at the other pole, so no cutoff
is needed), which removes the leading singularity rather than resolving it and needs the
eta and L columns of the Jacobian through every z-derivative.";
