//! The paper's Table 1 next to spindle's values. Run from the repository root:
//!
//! * `cargo run --release --example table1`: a markdown table (README.md, "Reproducing the
//!   paper"), spindle's value first, the paper's printed value in parentheses, and how many
//!   continuation steps from row (d) each row's config took (`guess.continue_from`);
//! * `cargo run --release --example table1 -- --differences`: the cells where spindle's
//!   converged value lies outside the paper's printed precision (more than half a unit of its
//!   last printed digit away), as CSV; this is `validation/table1/differences.csv`, which
//!   `tests/table1.rs` checks.

use spindle::config;
use spindle::solve::solve;
use std::path::Path;

const COLUMNS: [&str; 6] = ["nu", "energy", "pressure", "tension", "height", "force"];

/// Half a unit of the last printed digit of `printed` ("1328.5" -> 0.05, "-2614" -> 0.5).
fn half_unit(printed: &str) -> f64 {
    let decimals = printed.split_once('.').map_or(0, |(_, d)| d.len());
    0.5 * 10f64.powi(-(decimals as i32))
}

fn main() {
    let differences = std::env::args().any(|a| a == "--differences");
    let table = std::fs::read_to_string("validation/table1/paper.csv")
        .expect("run from the repository root");
    if differences {
        println!(
            "# Cells of Table 1 where spindle's converged value lies more than half a unit of the"
        );
        println!(
            "# paper's last printed digit away. Written by: cargo run --release --example table1 -- --differences"
        );
        println!(
            "# units = (spindle - paper) / (unit of the last printed digit). Checked by tests/table1.rs."
        );
        println!("shape,column,paper,spindle,units");
    } else {
        println!(
            "| row | nu | E_b/(8 pi kappa) | P | Sigma | h0 | F l/(2 pi kappa) | continuation steps |"
        );
        println!("|---|---|---|---|---|---|---|---|");
    }
    for line in table.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let row = f[0];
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
        if differences {
            for ((x, printed), column) in ours.iter().zip(&f[1..]).zip(COLUMNS) {
                let paper: f64 = printed.parse().expect("a number");
                let half = half_unit(printed);
                if (x - paper).abs() > half {
                    let units = (x - paper) / (2.0 * half);
                    println!("{row},{column},{printed},{x:.9e},{units:.2}");
                }
            }
        } else {
            let cells: Vec<String> = ours
                .iter()
                .zip(&f[1..])
                .map(|(x, paper)| format!("{x:.4} ({paper})"))
                .collect();
            println!(
                "| {row} | {} | {} |",
                cells.join(" | "),
                report.continuation_steps
            );
        }
    }
    if !differences {
        println!();
        println!("spindle's value first, the paper's printed value in parentheses.");
    }
}
