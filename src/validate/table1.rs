//! Table 1 from one walk, against the paper's printed digits (`validation/table1/paper.csv`),
//! or against spindle's converged value where `validation/table1/differences.csv` documents
//! that the paper differs.

use super::Check;
use crate::branch::BranchReport;
use crate::observables::Observables;

/// The paper's Table 1 as transcribed.
pub const PAPER: &str = include_str!("../../validation/table1/paper.csv");
/// The cells where the paper differs from spindle's converged value, with that value.
pub const DIFFERENCES: &str = include_str!("../../validation/table1/differences.csv");

/// The table's columns, as `validation/table1/paper.csv` names them, with spindle's names.
pub const COLUMNS: [(&str, &str); 6] = [
    ("nu", "reduced_volume"),
    ("energy", "energy"),
    ("pressure", "pressure"),
    ("tension", "tension"),
    ("height", "height"),
    ("force", "force"),
];

/// The data lines of a CSV text (comments and the header skipped), split into fields.
pub fn rows(text: &str) -> Vec<Vec<&str>> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| l.split(',').map(str::trim).collect())
        .collect()
}

/// Half a unit of the last printed digit (`"1328.5"` -> 0.05, `"-2614"` -> 0.5).
pub fn half_unit(printed: &str) -> f64 {
    let decimals = printed.split_once('.').map_or(0, |(_, d)| d.len());
    0.5 * 10f64.powi(-(decimals as i32))
}

fn value(o: &Observables, column: &str) -> f64 {
    match column {
        "nu" => o.reduced_volume,
        "energy" => o.energy,
        "pressure" => o.pressure,
        "tension" => o.tension,
        "height" => o.height,
        "force" => o.force,
        _ => f64::NAN,
    }
}

/// The paper's rows: letter, and the printed cells by column.
pub fn paper() -> Vec<(String, Vec<String>)> {
    rows(PAPER)
        .into_iter()
        .map(|r| {
            (
                r[0].to_string(),
                r[1..].iter().map(|s| s.to_string()).collect(),
            )
        })
        .collect()
}

/// Every cell of Table 1 from the walk.
pub fn checks(walk: &BranchReport) -> Vec<Check> {
    let differences = rows(DIFFERENCES);
    let mut checks = Vec::new();
    for (row, cells) in paper() {
        let pressure: f64 = cells[2].parse().expect("a printed pressure");
        let landed = walk.at_stop(pressure).next().map(|p| &p.shape.observables);
        let case = format!("table1-{row}");
        for ((column, name), printed) in COLUMNS.iter().zip(&cells) {
            let paper: f64 = printed.parse().expect("a printed number");
            let computed = landed.map_or(f64::NAN, |o| value(o, column));
            let listed = differences.iter().find(|d| d[0] == row && d[1] == *column);
            let mut check = match listed {
                Some(d) => {
                    let recorded: f64 = d[3].parse().expect("a recorded value");
                    Check::new(
                        (&case, name),
                        computed,
                        (
                            recorded,
                            "spindle's converged value (the paper differs: differences.csv)",
                        ),
                        1e-8 * (1.0 + recorded.abs()),
                    )
                }
                None => Check::new(
                    (&case, name),
                    computed,
                    (paper, "the paper, at its printed precision"),
                    half_unit(printed),
                ),
            };
            check.paper = Some(paper);
            checks.push(check);
        }
        // The paper's shapes are vesicles: none touches itself.
        let contact = landed.map_or(f64::NAN, |o| f64::from(u8::from(o.self_contact)));
        checks.push(Check::new(
            (&case, "self_contact"),
            contact,
            (0.0, "a shape clear of itself (1 would be contact)"),
            0.0,
        ));
    }
    checks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_tables_are_complete() {
        let paper = paper();
        assert_eq!(paper.len(), 10);
        assert!(paper.iter().all(|(_, cells)| cells.len() == 6));
        assert_eq!(half_unit("1328.5"), 0.05);
        assert_eq!(half_unit("-2614"), 0.5);
        let differences = rows(DIFFERENCES);
        assert_eq!(differences.len(), 16);
        for d in &differences {
            assert!(COLUMNS.iter().any(|(c, _)| *c == d[1]), "{d:?}");
            assert!(d[3].parse::<f64>().is_ok());
        }
    }
}
