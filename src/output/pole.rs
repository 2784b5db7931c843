//! What `spindle pole` prints and writes: the tables of [`crate::poles::report`] as text and
//! JSON, and with `--out` `pole.csv` (`H`, `c1`, `r_sss` against `s`, per pole), `pole.svg`
//! (those against `log10 s`) and `pole.json`, the set's index.

use super::FileSet;
use super::plot::{self, Panel, Series};
use crate::poles::report::{COMPONENTS, PoleReport};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The files of `spindle pole --out`, the index last.
pub const FILES: [&str; 3] = ["pole.csv", "pole.svg", "pole.json"];

/// `s^k ln^j s` written out.
fn term(k: usize, j: usize) -> String {
    let s = match k {
        0 => String::new(),
        1 => "s".to_string(),
        k => format!("s^{k}"),
    };
    let l = match j {
        0 => String::new(),
        1 => "ln s".to_string(),
        j => format!("ln^{j} s"),
    };
    match (s.is_empty(), l.is_empty()) {
        (true, true) => "1".to_string(),
        (false, false) => format!("{s} {l}"),
        _ => s + &l,
    }
}

/// The tables, one block per pole, after the heading line `heading`.
pub fn table(heading: &str, poles: &[PoleReport]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{heading}");
    for p in poles {
        let q = &p.params;
        let _ = writeln!(
            s,
            "\n{} pole: a = {:.12}, eta = {:.12}, sigma = {:.9}, P = {:.9}, C0 = {}",
            p.pole, p.a, q.eta, q.sigma, q.pressure, q.c0
        );
        let _ = writeln!(
            s,
            "series (order {} in psi; z relative to the pole), non-zero coefficients:",
            p.series_order
        );
        let _ = writeln!(
            s,
            "  {:<14} {:>19} {:>19} {:>19} {:>19}",
            "term", "psi", "gamma", "r", "z"
        );
        for c in &p.coefficients {
            let v = c.values.map(|x| {
                if x == 0.0 {
                    "0".to_string()
                } else {
                    format!("{x:.12e}")
                }
            });
            let _ = writeln!(
                s,
                "  {:<14} {:>19} {:>19} {:>19} {:>19}",
                term(c.k, c.j),
                v[0],
                v[1],
                v[2],
                v[3]
            );
        }
        let t = &p.errors;
        let _ = writeln!(
            s,
            "|series - integrated| at series order {} (order: observed slope from the row above / the first dropped term's; * = at the reference's floor):",
            t.order
        );
        let _ = write!(s, "  {:>7}", "s");
        for (name, _) in COMPONENTS {
            let _ = write!(s, " {name:>9} {:>9}", "order");
        }
        let _ = writeln!(s);
        for i in 0..t.s.len() {
            let _ = write!(s, "  {:>7.0e}", t.s[i]);
            for c in 0..COMPONENTS.len() {
                let mark = if t.at_floor[i][c] { "*" } else { " " };
                let order = match (t.observed[i][c], t.expected[i][c]) {
                    (Some(o), Some(e)) => format!("{o:.2}/{e:.2}"),
                    (None, Some(e)) if i > 0 => format!("-/{e:.2}"),
                    _ => String::new(),
                };
                let _ = write!(s, " {:>8.1e}{mark} {order:>9}", t.error[i][c]);
            }
            let _ = writeln!(s);
        }
        let leading: Vec<String> = COMPONENTS
            .iter()
            .zip(&t.leading)
            .map(|((name, _), l)| match l {
                Some((m, j)) => format!("{name} {}", term(*m, *j)),
                None => format!("{name} -"),
            })
            .collect();
        let _ = writeln!(s, "  first dropped terms: {}", leading.join(", "));
        let (lo, hi) = p.fits[0].range;
        let _ = writeln!(
            s,
            "near-pole fits (a0 + b ln s + s^2(..) + s^4(..), 40 points, s in [{lo:.1e}, {hi:.1e}]) against the series:"
        );
        let _ = writeln!(
            s,
            "  {:<3} {:>19} {:>19} {:>10} {:>19} {:>19} {:>10}",
            "", "b fitted", "b series", "difference", "a0 fitted", "a0 series", "misfit"
        );
        for f in &p.fits {
            let _ = writeln!(
                s,
                "  {:<3} {:>19.12} {:>19.12} {:>10.1e} {:>19.12} {:>19.12} {:>10.1e}",
                f.quantity,
                f.fitted_log,
                f.series_log,
                f.fitted_log - f.series_log,
                f.fitted_constant,
                f.series_constant,
                f.misfit
            );
        }
        let pr = &p.profile;
        let n = pr.s.len();
        if n > 0 {
            let _ = writeln!(
                s,
                "r_sss: {:.9} at s = {:.0e}, {:.9} at s = {:.0e}",
                pr.r_sss[0],
                pr.s[0],
                pr.r_sss[n - 1],
                pr.s[n - 1]
            );
        }
    }
    s
}

/// One pole as JSON.
fn pole_json(p: &PoleReport) -> Value {
    let t = &p.errors;
    let rows: Vec<Value> = (0..t.s.len())
        .map(|i| {
            let mut row = json!({ "s": t.s[i] });
            for (c, (name, _)) in COMPONENTS.iter().enumerate() {
                row[*name] = json!({
                    "error": t.error[i][c],
                    "at_floor": t.at_floor[i][c],
                    "observed_order": t.observed[i][c],
                    "expected_order": t.expected[i][c],
                });
            }
            row
        })
        .collect();
    let leading: serde_json::Map<String, Value> = COMPONENTS
        .iter()
        .zip(&t.leading)
        .map(|((name, _), l)| {
            (
                name.to_string(),
                l.map_or(Value::Null, |(m, j)| json!({ "k": m, "j": j })),
            )
        })
        .collect();
    let fits: serde_json::Map<String, Value> = p
        .fits
        .iter()
        .map(|f| {
            (
                f.quantity.to_string(),
                json!({
                    "fitted_log": f.fitted_log,
                    "series_log": f.series_log,
                    "fitted_constant": f.fitted_constant,
                    "series_constant": f.series_constant,
                    "range": [f.range.0, f.range.1],
                    "misfit": f.misfit,
                }),
            )
        })
        .collect();
    json!({
        "pole": p.pole,
        "a": p.a,
        "eta": p.params.eta,
        "sigma": p.params.sigma,
        "pressure": p.params.pressure,
        "c0": p.params.c0,
        "series_order": p.series_order,
        "coefficients": p.coefficients.iter().map(|c| json!({
            "k": c.k, "j": c.j,
            "psi": c.values[0], "gamma": c.values[1], "r": c.values[2], "z": c.values[3],
        })).collect::<Vec<_>>(),
        "errors": { "order": t.order, "first_dropped": leading, "rows": rows },
        "fits": fits,
    })
}

/// The object `--json` prints.
pub fn object(config: &str, poles: &[PoleReport]) -> Value {
    json!({
        "config": config,
        "poles": poles.iter().map(pole_json).collect::<Vec<_>>(),
    })
}

/// `pole.csv`: `pole,s,H,c1,r_sss`.
pub fn csv(poles: &[PoleReport]) -> String {
    let mut out = String::from("pole,s,H,c1,r_sss\n");
    for p in poles {
        let pr = &p.profile;
        for i in 0..pr.s.len() {
            let _ = writeln!(
                out,
                "{},{:e},{:e},{:e},{:e}",
                p.pole, pr.s[i], pr.h[i], pr.c1[i], pr.r_sss[i]
            );
        }
    }
    out
}

/// `pole.svg`: `H` and `c1`, and `r_sss`, against `log10 s`, one line per pole.
pub fn svg(title: &str, poles: &[PoleReport]) -> String {
    let line = |p: &PoleReport, values: &[f64]| -> Vec<(f64, f64)> {
        p.profile
            .s
            .iter()
            .zip(values)
            .map(|(s, v)| (s.log10(), *v))
            .collect()
    };
    let mut curvatures = Vec::new();
    let mut third = Vec::new();
    for (i, p) in poles.iter().enumerate() {
        curvatures.push(Series::new(
            &format!("H ({})", p.pole),
            line(p, &p.profile.h),
            2 * i,
        ));
        curvatures.push(Series::new(
            &format!("c1 ({})", p.pole),
            line(p, &p.profile.c1),
            2 * i + 1,
        ));
        third.push(Series::new(p.pole, line(p, &p.profile.r_sss), i));
    }
    let panel = |t: &str, y: &str, series: Vec<Series>| Panel {
        title: t.to_string(),
        x_label: "log10 s".to_string(),
        y_label: y.to_string(),
        series,
        markers: Vec::new(),
        bands: Vec::new(),
        levels: Vec::new(),
    };
    plot::panels_svg(&[
        panel(
            &format!("{title}: curvatures near the pole (straight lines: ln s terms)"),
            "H, c1",
            curvatures,
        ),
        panel("r_sss near the pole", "r_sss", third),
    ])
}

/// The set of `spindle pole --out`.
pub fn files(config: &str, title: &str, poles: &[PoleReport]) -> FileSet {
    let mut object = object(config, poles);
    object["spindle_version"] = json!(env!("CARGO_PKG_VERSION"));
    FileSet {
        files: vec![
            ("pole.csv".into(), csv(poles)),
            ("pole.svg".into(), svg(title, poles)),
        ],
        index: "pole.json".into(),
        object,
        run_id: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terms_are_written_out() {
        assert_eq!(term(0, 0), "1");
        assert_eq!(term(1, 1), "s ln s");
        assert_eq!(term(3, 2), "s^3 ln^2 s");
        assert_eq!(term(0, 1), "ln s");
    }
}
