//! Prints the paper's Table 1 next to spindle's values, as a markdown table (README.md,
//! "Reproducing the paper"). Run from the repository root:
//! `cargo run --release --example table1`.

use spindle::config;
use spindle::solve::solve;
use std::path::Path;

fn main() {
    let table = std::fs::read_to_string("validation/table1/paper.csv")
        .expect("run from the repository root");
    println!("| row | nu | E_b/(8 pi kappa) | P | Sigma | h0 | F l/(2 pi kappa) | Newton its |");
    println!("|---|---|---|---|---|---|---|---|");
    for line in table.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let row = f[0];
        if row.ends_with("tolerance") {
            continue;
        }
        let path = format!("configs/table1-{row}.toml");
        let run = config::load(Path::new(&path)).expect("config");
        let report = solve(&run);
        let Some(shape) = report.converged_shape() else {
            println!("| {row} | not converged: {:?} |", report.hint);
            continue;
        };
        let o = &shape.observables;
        let ours = [
            o.reduced_volume,
            o.energy,
            o.pressure,
            o.tension,
            o.height,
            o.force,
        ];
        let cells: Vec<String> = ours
            .iter()
            .zip(&f[1..])
            .map(|(x, paper)| format!("{x:.4} ({paper})"))
            .collect();
        println!("| {row} | {} | {} |", cells.join(" | "), report.iterations);
    }
    println!();
    println!("spindle's value first, the paper's printed value in parentheses.");
}
