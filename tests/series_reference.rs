//! The pole series against an independent derivation: `validation/series_reference/` holds a
//! sympy derivation of the same local expansion (from the shape equations alone, not from
//! spindle's code) and its coefficients for four parameter sets, with and without pole force
//! and spontaneous curvature. Every coefficient both carry must agree, and so must the values.

use serde_json::Value;
use spindle::series::{LogSeries, expand};

fn reference() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/validation/series_reference/pole_series_reference.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect("reference file")).unwrap()
}

fn close(x: f64, y: f64, what: &str) {
    assert!(
        (x - y).abs() <= 1e-12 * (1.0 + x.abs().max(y.abs())),
        "{what}: spindle {x:e} vs reference {y:e}"
    );
}

#[test]
fn coefficients_and_values_agree_with_sympy() {
    let r = reference();
    let exact = &r["exact_orders_available"];
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    for (n, case) in cases.iter().enumerate() {
        let p = &case["params"];
        let get = |k: &str| p[k].as_f64().unwrap();
        let e = expand(
            get("a"),
            get("eta"),
            get("sigma"),
            get("pressure"),
            get("c0"),
            7,
        );
        let series: [(&str, &LogSeries<f64>); 7] = [
            ("psi", &e.psi),
            ("gamma", &e.gamma),
            ("r", &e.r),
            ("z", &e.z),
            ("area", &e.area),
            ("volume", &e.volume),
            ("energy", &e.energy),
        ];
        for (name, ours) in series {
            let top = (exact[name].as_u64().unwrap() as usize).min(ours.order());
            let theirs = case["coefficients"][name].as_array().unwrap();
            let mut seen = 0;
            for entry in theirs {
                let (k, j) = (
                    entry["k"].as_u64().unwrap() as usize,
                    entry["j"].as_u64().unwrap() as usize,
                );
                if k > top {
                    continue;
                }
                close(
                    ours.coeff(k, j),
                    entry["c"].as_f64().unwrap(),
                    &format!("case {n} {name} s^{k} ln^{j} s"),
                );
                seen += 1;
            }
            // Nothing of ours within those orders is missing from the reference.
            let ours_nonzero = (0..=top)
                .map(|k| {
                    (0..=spindle::series::logseries::MAX_LOG)
                        .filter(|&j| ours.coeff(k, j).abs() > 1e-14)
                        .count()
                })
                .sum::<usize>();
            assert!(
                ours_nonzero <= seen,
                "case {n} {name}: {ours_nonzero} terms, reference {seen}"
            );
        }
        for s in ["0.01", "0.05"] {
            let values = &case["values_maximal"][s];
            let x: f64 = s.parse().unwrap();
            close(
                e.psi.eval(x),
                values["psi"].as_f64().unwrap(),
                &format!("case {n} psi({s})"),
            );
            close(
                e.gamma.eval(x),
                values["gamma"].as_f64().unwrap(),
                &format!("case {n} gamma({s})"),
            );
        }
    }
}

#[test]
fn log_powers_match_the_reference() {
    // The highest power of ln s at each order: psi s^3 ln^2 s (not ln^3: those cancel),
    // gamma s^3 ln^3 s, r s^3 ln^2 s, ...
    let r = reference();
    // Generic parameters (pole force and spontaneous curvature both non-zero).
    let e = expand(2.0, 5.26, 23.6, -42.11, -0.8, 7);
    for (name, ours) in [
        ("psi", &e.psi),
        ("gamma", &e.gamma),
        ("r", &e.r),
        ("z", &e.z),
    ] {
        for (k, degree) in r["max_log_power"][name].as_object().unwrap() {
            let k: usize = k.parse().unwrap();
            if k <= ours.order() {
                // The highest power whose coefficient is not round-off (the s^3 ln^3 s terms
                // of psi cancel exactly, which leaves ~1e-16 in floating point).
                let row: Vec<f64> = (0..=spindle::series::logseries::MAX_LOG)
                    .map(|j| ours.coeff(k, j).abs())
                    .collect();
                let scale = row.iter().cloned().fold(0.0, f64::max);
                let top = row.iter().rposition(|c| *c > 1e-12 * scale);
                assert_eq!(
                    top,
                    Some(degree.as_u64().unwrap() as usize),
                    "{name} at s^{k}"
                );
            }
        }
    }
}
