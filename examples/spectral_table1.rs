//! The paper's Table 1 at its N = 75: for every row, the shooting value, the spectral value
//! at N = 75 (started from the shooting shape), the paper's printed value, and whether the
//! printed digits are those N = 75 gives. Markdown on stdout;
//! `validation/spectral/make.sh` writes it to `validation/spectral/table1_n75.md`.
//!
//! A cell of the paper is classified with `u` the unit of its last printed digit:
//! - `=` : shooting rounds to the printed value (`|shooting - paper| <= u/2`), and so does
//!   N = 75: nothing to explain;
//! - `=s`: shooting rounds to it, N = 75 does not (the printed digit is better than our
//!   N = 75);
//! - `N75`: shooting does not round to it, N = 75 does (`|spectral - paper| <= u/2`): the
//!   discretisation error of N = 75 explains the printed digit;
//! - `no`: neither does: N = 75's error does not explain it (the printed value differs from
//!   both by more than half a unit); `(towards)` when N = 75's error has the sign of
//!   `paper - shooting`, `(away)` otherwise.
//!
//! Nothing is tuned: the spectral solver runs at N = 75 with its default settings.
use spindle::crossval::{StartKind, solve_spectral};
use spindle::spectral::SpectralSettings;
use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let paper = std::fs::read_to_string(root.join("validation/table1/paper.csv")).unwrap();
    let mut lines = paper.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let columns = ["nu", "energy", "tension", "height", "force"];
    println!(
        "| row | quantity | shooting | spectral N = 75 | N = 75 error | paper | paper - shooting | verdict |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let mut counts = std::collections::BTreeMap::new();
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let row = cells[0];
        let path = root.join(format!("configs/table1-{row}.toml"));
        let run = spindle::config::load(&path).unwrap();
        let shooting = spindle::solve::solve(&run);
        let Some(shape) = shooting.converged_shape() else {
            println!("| {row} | (shooting did not converge) | | | | | | |");
            continue;
        };
        let start = StartKind::Shooting.start(Some(shape)).unwrap();
        let spectral = solve_spectral(&run, &SpectralSettings::with_nodes(75), &start).unwrap();
        if !spectral.converged() {
            println!(
                "| {row} | (spectral N = 75 did not converge: {:?}, max F {:.1e}) | | | | | | |",
                spectral.report.status, spectral.report.residual
            );
            continue;
        }
        let (t, s) = (&shape.observables, &spectral.shape.observables);
        for column in columns {
            let k = header.iter().position(|h| *h == column).unwrap();
            let printed = cells[k];
            let p: f64 = printed.parse().unwrap();
            let decimals = printed.split('.').nth(1).map_or(0, str::len);
            let half = 0.5 * 10f64.powi(-(decimals as i32));
            let (tv, sv) = match column {
                "nu" => (t.reduced_volume, s.reduced_volume),
                "energy" => (t.energy, s.energy),
                "tension" => (t.tension, s.tension),
                "height" => (t.height, s.height),
                _ => (t.force, s.force),
            };
            let shooting_ok = (tv - p).abs() <= half * (1.0 + 1e-12);
            let spectral_ok = (sv - p).abs() <= half * (1.0 + 1e-12);
            let verdict = match (shooting_ok, spectral_ok) {
                (true, true) => "=",
                (true, false) => "=s",
                (false, true) => "N75",
                // Does N = 75 at least move the value towards the printed one?
                (false, false) if (sv - tv) * (p - tv) > 0.0 => "no (towards)",
                (false, false) => "no (away)",
            };
            *counts.entry(verdict).or_insert(0) += 1;
            println!(
                "| {row} | {column} | {tv:.6} | {sv:.6} | {:+.1e} | {printed} | {:+.2} u | {verdict} |",
                sv - tv,
                (p - tv) / (2.0 * half)
            );
        }
    }
    println!();
    let summary: Vec<String> = counts.iter().map(|(k, v)| format!("`{k}` {v}")).collect();
    println!("Cells: {}.", summary.join(", "));
}
