//! What `spindle validate` writes: its JSON object, and with `--out` `REPORT.md` and its
//! figures (the energy diagram in the manner of the paper's Fig. 3, pressure and tension
//! against the reduced volume, the ten shapes of Table 1, the tether law).

use super::FileSet;
use super::plot::{self, Marker, MarkerKind, Panel, Series};
use crate::branch::{BranchReport, Point};
use crate::continuation::fold::Monitored;
use crate::validate::{Check, Validation, force, table1};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The files of `spindle validate --out`, their index (the object of `--json`) last.
pub const FILES: [&str; 6] = [
    "REPORT.md",
    "energy_diagram.svg",
    "pressure_tension.svg",
    "shapes.svg",
    "tether.svg",
    "report.json",
];

/// `{"checks": [...], "passed": ...}`.
pub fn json(v: &Validation) -> Value {
    json!({
        "checks": v.checks,
        "passed": v.passed(),
        "wall_seconds": v.wall_seconds,
        "spindle_version": env!("CARGO_PKG_VERSION"),
    })
}

/// Every file of `--out`: the report and its figures, indexed by `report.json` (the checks,
/// as `--json` prints them).
pub fn files(v: &Validation) -> FileSet {
    FileSet {
        run_id: None,
        files: vec![
            ("REPORT.md".to_string(), report(v)),
            ("energy_diagram.svg".to_string(), energy_diagram(v)),
            ("pressure_tension.svg".to_string(), pressure_tension(v)),
            ("shapes.svg".to_string(), shapes(v)),
            ("tether.svg".to_string(), tether(v)),
        ],
        index: "report.json".to_string(),
        object: json(v),
    }
}

fn curve(points: &[&Point], f: impl Fn(&Point) -> (f64, f64)) -> Vec<(f64, f64)> {
    points.iter().map(|p| f(p)).collect()
}

/// The rows of Table 1 on the walk: letter and point.
fn rows(walk: &BranchReport) -> Vec<(String, &Point)> {
    table1::paper()
        .into_iter()
        .filter_map(|(row, cells)| {
            let p: f64 = cells[2].parse().ok()?;
            walk.at_stop(p).next().map(|point| (row, point))
        })
        .collect()
}

fn energy_diagram(v: &Validation) -> String {
    let nu_e = |p: &Point| {
        (
            p.shape.observables.reduced_volume,
            p.shape.observables.energy,
        )
    };
    let series = vec![
        Series::new(
            "fixed length, inflated (P falling: spindle, tethers)",
            curve(&v.table1.arm(0), nu_e),
            2,
        ),
        Series::new(
            "fixed length, deflated (P rising: lobes)",
            curve(&v.table1.arm(1), nu_e),
            1,
        ),
        Series::new("free prolate family", curve(&v.family.arm(0), nu_e), 3),
    ];
    let mut markers: Vec<Marker> = rows(&v.table1)
        .into_iter()
        .map(|(row, p)| Marker {
            label: format!("({row})"),
            at: nu_e(p),
            kind: MarkerKind::Stop,
        })
        .collect();
    markers.extend(
        v.table1
            .folds()
            .filter(|(_, _, q)| *q == Monitored::ReducedVolume)
            .map(|(_, p, _)| Marker {
                label: String::new(),
                at: nu_e(p),
                kind: MarkerKind::Fold,
            }),
    );
    plot::line_svg(
        "Bending energy against reduced volume (cf. the paper's Fig. 3); folds in nu circled",
        ("reduced volume nu", "E_b / (8 pi kappa)"),
        &series,
        &markers,
    )
}

fn pressure_tension(v: &Validation) -> String {
    let half_p = |p: &Point| {
        (
            p.shape.observables.reduced_volume,
            0.5 * p.shape.observables.pressure,
        )
    };
    let sigma = |p: &Point| {
        (
            p.shape.observables.reduced_volume,
            p.shape.observables.tension,
        )
    };
    let panel = |title: &str, points: Vec<&Point>, family: bool| {
        let mut series = vec![
            Series::new("P / 2", curve(&points, half_p), 0),
            Series::new("Sigma", curve(&points, sigma), 1),
        ];
        if family {
            let free = v.family.arm(0);
            series.push(Series::new("P / 2, free prolate", curve(&free, half_p), 4));
            series.push(Series::new("Sigma, free prolate", curve(&free, sigma), 5));
        }
        let markers = rows(&v.table1)
            .into_iter()
            .filter(|(_, p)| points.iter().any(|q| std::ptr::eq(*q, *p)))
            .flat_map(|(row, p)| {
                [half_p(p), sigma(p)].map(|at| Marker {
                    label: format!("({row})"),
                    at,
                    kind: MarkerKind::Stop,
                })
            })
            .collect();
        Panel {
            title: title.to_string(),
            x_label: "reduced volume nu".into(),
            y_label: "P / 2, Sigma".into(),
            series,
            markers,
            bands: Vec::new(),
            levels: Vec::new(),
        }
    };
    plot::panels_svg(&[
        panel(
            "Fixed length, inflated: pressure and tension",
            v.table1.arm(0),
            false,
        ),
        panel(
            "Fixed length, deflated, and the free prolate family",
            v.table1.arm(1),
            true,
        ),
    ])
}

fn shapes(v: &Validation) -> String {
    let shapes: Vec<(String, &crate::observables::Shape)> = rows(&v.table1)
        .into_iter()
        .map(|(row, p)| {
            let o = &p.shape.observables;
            (
                format!("({row}) nu = {:.3}, P = {}", o.reduced_volume, o.pressure),
                &p.shape,
            )
        })
        .collect();
    plot::shapes_svg("The shapes of Table 1, from one walk", &shapes, 5)
}

fn tether(v: &Validation) -> String {
    let points: Vec<&Point> = v
        .tether
        .arm(0)
        .into_iter()
        .filter(|p| p.shape.observables.tension > 100.0)
        .collect();
    let o = |p: &Point| p.shape.observables.clone();
    let deviation = |p: &Point| {
        let o = o(p);
        (o.tension, 1.0 - o.force / (2.0 * o.tension).sqrt())
    };
    let first_order = |p: &Point| {
        let o = o(p);
        (
            o.tension,
            -o.pressure / (4.0 * o.tension * (2.0 * o.tension).sqrt()),
        )
    };
    let tube = |p: &Point| {
        let o = o(p);
        (
            o.tension,
            1.0 - force::tube_force(o.tension, o.pressure).0 / (2.0 * o.tension).sqrt(),
        )
    };
    plot::line_svg(
        "The tether law: how the force approaches sqrt(2 Sigma)",
        ("tension Sigma", "1 - force / sqrt(2 Sigma)"),
        &[
            Series::new("spindle", curve(&points, deviation), 0),
            Series::new("tube with pressure", curve(&points, tube), 1),
            Series::new(
                "-P / (4 Sigma sqrt(2 Sigma))",
                curve(&points, first_order),
                2,
            ),
        ],
        &[],
    )
}

/// A difference for the tables (`-` where the shape is missing).
pub fn difference(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2e}")
    } else {
        "-".into()
    }
}

/// A number for the tables: six decimals in a readable range, else four significant digits;
/// `-` for a missing (non-finite) value.
pub fn number(x: f64) -> String {
    if !x.is_finite() {
        "-".into()
    } else if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.6}")
    } else {
        format!("{x:.4e}")
    }
}

fn check_table(out: &mut String, checks: &[&Check]) {
    let _ = writeln!(
        out,
        "| case | quantity | paper | computed | reference | difference | tolerance | pass |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for c in checks {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} ({}) | {} | {:.1e} | {} |",
            c.case,
            c.quantity,
            c.paper.map_or("".to_string(), number),
            number(c.computed),
            number(c.reference),
            c.against,
            difference(c.difference()),
            c.tolerance,
            if c.pass { "yes" } else { "**no**" }
        );
    }
}

fn report(v: &Validation) -> String {
    let mut s = String::new();
    let passed = v.checks.iter().filter(|c| c.pass).count();
    let _ = writeln!(s, "# spindle validate\n");
    let _ = writeln!(
        s,
        "Written by `spindle validate --out validation/report` (spindle {}): **{passed} of {} checks pass**. \
         Every number below comes from that command; `spindle validate --json` prints the checks.\n",
        env!("CARGO_PKG_VERSION"),
        v.checks.len()
    );
    let _ = writeln!(s, "## Table 1 as one walk\n");
    let _ = writeln!(
        s,
        "`configs/table1-branch.toml`: the fixed-area, fixed-length branch through the free prolate at \
         nu = 0.90, inflated to P = -2614 and deflated to P = 98.34, {} points, landing on every row's \
         pressure. spindle's value first, the paper's printed value in parentheses; every cell is \
         checked at the printed precision, or against spindle's converged value where \
         `validation/table1/differences.csv` documents that the paper differs.\n",
        v.table1.points.len()
    );
    let _ = writeln!(
        s,
        "| row | nu | E_b/(8 pi kappa) | P | Sigma | h0 | force | segments | min_gap |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    let paper = table1::paper();
    for (row, p) in rows(&v.table1) {
        let o = &p.shape.observables;
        let cells = &paper
            .iter()
            .find(|(r, _)| *r == row)
            .expect("a paper row")
            .1;
        let _ = writeln!(
            s,
            "| {row} | {:.4} ({}) | {:.4} ({}) | {} ({}) | {:.4} ({}) | {:.4} ({}) | {:.4} ({}) | {} | {:.4} |",
            o.reduced_volume,
            cells[0],
            o.energy,
            cells[1],
            o.pressure,
            cells[2],
            o.tension,
            cells[3],
            o.height,
            cells[4],
            o.force,
            cells[5],
            p.segments,
            o.min_gap
        );
    }
    let _ = writeln!(
        s,
        "\nThe folds found on the walk, each located (not bracketed):\n"
    );
    let _ = writeln!(s, "| fold in | P | nu | E_b/(8 pi kappa) | h0 | force |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (_, p, q) in v.table1.folds() {
        let o = &p.shape.observables;
        let _ = writeln!(
            s,
            "| {} | {:.5} | {:.6} | {:.6} | {:.6} | {:.6} |",
            q.key(),
            p.parameter,
            o.reduced_volume,
            o.energy,
            o.height,
            o.force
        );
    }
    let _ = writeln!(
        s,
        "\n![energy diagram](energy_diagram.svg)\n\n![pressure and tension](pressure_tension.svg)\n\n![shapes](shapes.svg)\n"
    );
    let _ = writeln!(s, "## The free prolate family\n");
    let _ = writeln!(
        s,
        "`configs/prolate-family.toml`: from nu = 0.9999 to 0.2 at zero force ({} points). Each shape \
         is checked against independent computations: the pressure against -6 dE/dnu (central \
         differences of solves), the tension against the dilation identity Sigma = -P nu / 2, energy, \
         length and height against a direct solve at tolerance 1e-12. The family has no end by \
         self-contact: below nu = 0.4 it is a tube with round ends that tends to the cylinder of radius \
         2 nu / 3 (P nu^3 -> 27/4).\n",
        v.family.points.len()
    );
    let _ = writeln!(s, "## The force relation and the tether law\n");
    let _ = writeln!(
        s,
        "Three ways: `eta`; the `ln s` coefficient of the mean curvature fitted on the integrated \
         solution near the pole (`force = -2 B`); thermodynamics between neighbouring shapes of the walk \
         (`dE = -(P/6) dnu + (force/4) dh`) and along heights at fixed volume (`force = 4 dE/dh`). On \
         the inflated side the force approaches `sqrt(2 Sigma)` as a tube under tension and pressure \
         predicts (`1/R^2 = 2 Sigma + 2 P R`, `force = 1/(2R) + Sigma R + P R^2/2`): the deviation \
         `1 - force/sqrt(2 Sigma)` is the pressure's first-order term `-P/(4 Sigma sqrt(2 Sigma))`, \
         which falls like `Sigma^(-1/2)` as `P -> -2 Sigma`. The tether walk continues row (a) to \
         P = -10^4:\n"
    );
    let _ = writeln!(
        s,
        "| P | Sigma | force | sqrt(2 Sigma) | 1 - force/sqrt(2 Sigma) | tube law | (force - tube)/force | neck radius (min_gap) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for (_, p, _) in v.tether.stops() {
        let o = &p.shape.observables;
        let plain = (2.0 * o.tension).sqrt();
        let (tube, _) = force::tube_force(o.tension, o.pressure);
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.6} | {:.6} | {:.3e} | {:.6} | {:.1e} | {:.5} |",
            o.pressure,
            o.tension,
            o.force,
            plain,
            1.0 - o.force / plain,
            tube,
            (o.force - tube) / o.force,
            o.min_gap
        );
    }
    let _ = writeln!(s, "\n![tether law](tether.svg)\n");
    let _ = writeln!(s, "## Every check\n");
    let all: Vec<&Check> = v.checks.iter().collect();
    check_table(&mut s, &all);
    s
}
