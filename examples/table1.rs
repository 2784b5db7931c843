//! The paper's Table 1 next to spindle's values. Run from the repository root:
//!
//! * `cargo run --release --example table1`: a markdown table (README.md, "Reproducing the
//!   paper"), spindle's value first, the paper's printed value in parentheses, and how many
//!   continuation steps from row (d) each row's config took (`guess.continue_from`), then how
//!   far the walk of `configs/table1-branch.toml` lands from those single-row solves;
//! * `cargo run --release --example table1 -- --differences`: the cells where spindle's
//!   converged value lies outside the paper's printed precision (more than half a unit of its
//!   last printed digit away), as CSV; this is `validation/table1/differences.csv`, which
//!   `tests/table1.rs` checks.

use spindle::branch::follow;
use spindle::config;
use spindle::guess::previous_from_shape;
use spindle::run::Guess;
use spindle::solve::solve;
use std::ops::ControlFlow;
use std::path::Path;
use std::sync::Arc;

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
    // Each row's name and printed pressure (the walk's stops).
    let mut rows: Vec<(String, f64)> = Vec::new();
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
        rows.push((row.to_string(), f[3].parse().expect("a pressure")));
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
        println!();
        walk_against(&rows);
    }
}

/// Walks `configs/table1-branch.toml` and re-solves the shape it lands on at each row's
/// pressure on its own (the row's config, Newton from that shape's contour, half as many
/// segments again, tolerance 1e-12, no continuation); prints the largest difference, relative
/// to `1 + |value|`.
fn walk_against(rows: &[(String, f64)]) {
    let run = config::load(Path::new("configs/table1-branch.toml")).expect("config");
    let settings = run.branch.clone().expect("a [branch] table");
    let report = follow(&run, &settings, &mut |_| ControlFlow::Continue(()));
    let mut worst = (0.0f64, String::new());
    for (row, pressure) in rows {
        let pressure = *pressure;
        let Some(point) = report.at_stop(pressure).next() else {
            println!("the walk did not land on row {row} (P = {pressure})");
            return;
        };
        let mut single =
            config::load(Path::new(&format!("configs/table1-{row}.toml"))).expect("config");
        single.guess = Guess::from_previous(Arc::new(previous_from_shape(&point.shape, 0.0)));
        single.solver.tolerance = 1e-12;
        single.solver.segments = Some(point.segments + point.segments.div_ceil(2));
        let Some(shape) = solve(&single).shape else {
            println!("row {row}: the re-solve from the walk's shape did not converge");
            return;
        };
        let (w, s) = (&point.shape.observables, &shape.observables);
        for (name, a, b) in [
            ("nu", w.reduced_volume, s.reduced_volume),
            ("energy", w.energy, s.energy),
            ("tension", w.tension, s.tension),
            ("height", w.height, s.height),
            ("force", w.force, s.force),
            ("pole slope", w.pole_slope, s.pole_slope),
        ] {
            let d = (a - b).abs() / (1.0 + b.abs());
            if d >= worst.0 {
                worst = (d, format!("row {row}, {name}"));
            }
        }
    }
    println!(
        "configs/table1-branch.toml ({} points) lands on every row; re-solved on their own \
         (Newton from the landed shape, 1.5x the segments, tolerance 1e-12), the rows differ \
         by at most {:.1e} relative to 1 + |value| ({})",
        report.points.len(),
        worst.0,
        worst.1
    );
}
