//! `spindle pole`: the order of the pole series against the integrated solution on solved
//! shapes, the fitted `ln s` coefficients of `H` and `c1` against the series', and the command's
//! files and failures.

mod common;

use common::{config, root, solved, spindle};
use spindle::poles::report::{PoleReport, poles_of};

/// The reports of `configs/<name>.toml`'s solved poles, with the error table at `order`.
fn reports(name: &str, order: usize) -> Vec<PoleReport> {
    let run = config(name);
    let (report, _) = solved(&run);
    let shape = report.converged_shape().unwrap();
    poles_of(
        shape,
        run.scene.symmetry,
        run.scene.c0,
        run.solver.series_order,
        order,
    )
    .unwrap()
}

/// Where the error is above the reference's floor and `s <= 5e-3`, the observed order matches
/// the first dropped term's slope to 0.03, and that term is `s^(K+2)` in `psi`, `s^(K+1)` in
/// `psi_s`, with logarithms exactly when `eta != 0`. Some order is read in every column but
/// `r`'s (whose error is `s^(K+4)`, at the floor at small `s`). The margin: the terms after the
/// first dropped one are `s^2` smaller, and an error just above the floor (100 times the
/// reference's tolerance) still carries up to 1% of the reference's own error, which moves a
/// slope over a factor of 2 to 2.5 in `s` by up to about 0.02. (At `1e-2` row c's `psi_s` error
/// passes near a zero of its first dropped term, where the next term moves the slope by 0.07.)
fn assert_order(p: &PoleReport, order: usize, with_logs: bool) {
    let t = &p.errors;
    assert_eq!(t.order, order);
    assert_eq!(t.leading[0].map(|l| l.0), Some(order + 2), "{t:?}");
    assert_eq!(t.leading[1].map(|l| l.0), Some(order + 1), "{t:?}");
    assert_eq!(t.leading[0].map(|l| l.1 > 0), Some(with_logs), "{t:?}");
    let gap = t.worst_order_gap(5e-3).expect("orders read");
    assert!(gap < 0.03, "order {order}: gap {gap}: {t:?}");
    for c in [0, 1, 2, 4] {
        let read = (0..t.s.len())
            .filter(|&i| t.observed[i][c].is_some())
            .count();
        assert!(read >= 4, "column {c}: {read} orders read: {t:?}");
    }
}

#[test]
fn the_free_prolate_shows_whole_orders_and_no_log_coefficient() {
    // eta = 0: the dropped terms are pure powers, so the observed orders are whole numbers
    // (to 0.03 at s <= 5e-3, the margin of `assert_order`), K + 2 in psi and K + 1 in psi_s; the fitted ln s coefficients
    // vanish to 1e-12.
    for order in [1, 3] {
        let poles = reports("prolate-0.90", order);
        assert_eq!(poles.len(), 1);
        let p = &poles[0];
        assert_order(p, order, false);
        let t = &p.errors;
        for (i, row) in t.observed.iter().enumerate() {
            if t.s[i] <= 5e-3 {
                if let Some(o) = row[0] {
                    assert!((o - (order + 2) as f64).abs() < 0.03, "psi: {o}");
                }
                if let Some(o) = row[1] {
                    assert!((o - (order + 1) as f64).abs() < 0.03, "psi_s: {o}");
                }
            }
        }
        for f in &p.fits {
            assert_eq!(f.series_log, 0.0);
            assert!(f.fitted_log.abs() < 1e-12, "{f:?}");
            assert!(
                (f.fitted_constant - f.series_constant).abs() < 1e-11,
                "{f:?}"
            );
        }
    }
}

#[test]
fn row_c_shows_the_log_corrected_order_and_its_log_coefficients() {
    // Table 1 row c, eta = 5.26: the series values of the ln s coefficients are -eta/2 in H
    // and +eta/2 in c1; the fits on the integrated solution match them to 1e-8 (relative to
    // eta); the observed orders follow the log-corrected slope, below K + 2 in psi.
    for order in [1, 3] {
        let poles = reports("table1-c", order);
        let p = &poles[0];
        let eta = p.params.eta;
        assert!((eta - 5.26).abs() < 0.01, "{eta}");
        assert_order(p, order, true);
        let [h, c1] = p.fits;
        assert!((h.series_log + eta / 2.0).abs() < 1e-14 * eta);
        assert!((c1.series_log - eta / 2.0).abs() < 1e-14 * eta);
        for f in [h, c1] {
            assert!(
                (f.fitted_log - f.series_log).abs() < 1e-8 * eta,
                "{f:?} against eta {eta}"
            );
        }
        // r_sss = -psi_s^2 - psi psi_ss + ... = -(A + B L)^2 - B (a + B L) + O(s^2 ln^4 s)
        // with B = -eta/2, A = a - eta/2 (module poles::report): -366 at s = 1e-4, to 1e-4.
        let pr = &p.profile;
        let (b, l) = (-eta / 2.0, pr.s[0].ln());
        let near = -(p.a + b + b * l).powi(2) - b * (p.a + b * l);
        assert!(
            (pr.r_sss[0] - near).abs() < 1e-4 * near.abs(),
            "{} against {near}",
            pr.r_sss[0]
        );
    }
}

#[test]
fn an_asymmetric_shape_has_both_poles() {
    let poles = reports("asymmetric", 1);
    assert_eq!(
        poles.iter().map(|p| p.pole).collect::<Vec<_>>(),
        ["north", "south"]
    );
    assert!((poles[0].a - poles[1].a).abs() > 0.1);
    for p in &poles {
        assert_order(p, 1, false);
    }
}

#[test]
fn the_command_writes_its_files_and_json() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = root().join("configs/table1-c.toml");
    let out = spindle(
        &["pole", cfg.to_str().unwrap(), "--json", "--out", "p"],
        tmp.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pole = &v["poles"][0];
    assert_eq!(pole["pole"], "north");
    assert_eq!(pole["errors"]["order"], 1);
    assert_eq!(pole["errors"]["rows"].as_array().unwrap().len(), 10);
    assert!(pole["fits"]["c1"]["fitted_log"].as_f64().unwrap() > 2.6);
    for name in ["pole.csv", "pole.svg", "pole.json"] {
        assert!(tmp.path().join("p").join(name).is_file(), "{name}");
    }
    let csv = std::fs::read_to_string(tmp.path().join("p/pole.csv")).unwrap();
    assert!(csv.starts_with("pole,s,H,c1,r_sss\n"));
    assert_eq!(
        csv.lines().count(),
        1 + spindle::poles::report::PROFILE_POINTS
    );
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("p/pole.json")).unwrap())
            .unwrap();
    assert!(index["files"]["pole.csv"].is_object(), "{index}");
    // The text form: the heading and one table per pole.
    let text = spindle(&["pole", cfg.to_str().unwrap()], tmp.path());
    assert!(text.status.success());
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.contains("north pole: a = "), "{text}");
    assert!(
        text.contains("first dropped terms: psi s^3 ln^2 s"),
        "{text}"
    );
}

#[test]
fn the_command_fails_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    // Unusable input: exit 2 with a message, nothing written.
    std::fs::write(tmp.path().join("bad.toml"), "[fixed]\nlength = \"long\"\n").unwrap();
    let out = spindle(&["pole", "bad.toml", "--out", "p"], tmp.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(!String::from_utf8_lossy(&out.stderr).is_empty());
    assert!(!tmp.path().join("p/pole.json").exists());
    let out = spindle(&["pole", "missing.toml"], tmp.path());
    assert_eq!(out.status.code(), Some(2));
    let cfg = root().join("configs/prolate-0.90.toml");
    let out = spindle(&["pole", cfg.to_str().unwrap(), "--order", "7"], tmp.path());
    assert_eq!(out.status.code(), Some(2));
    // Not converged: exit 1, said so, nothing written.
    let text = std::fs::read_to_string(&cfg).unwrap() + "max_iterations = 1\n";
    std::fs::write(tmp.path().join("short.toml"), text).unwrap();
    let out = spindle(&["pole", "short.toml", "--out", "q"], tmp.path());
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("not converged"));
    assert!(!tmp.path().join("q/pole.json").exists());
}
