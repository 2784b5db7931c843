//! `spindle spectral` and `spindle crossval`: the two solvers agree on the free prolate to
//! 1e-9 and on Table 1 rows c, d, e and i within the spectral side's achievable accuracy
//! (the rule of `spindle::crossval`); the command's keys, exit codes and config errors.

use serde_json::Value;
use spindle::crossval::{QUANTITIES, StartKind, crossval};
use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn spindle(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("spindle runs")
}

#[test]
fn the_free_prolate_agrees_to_1e_9() {
    let (run, settings) =
        spindle::config::load_spectral(&root().join("configs/prolate-0.90.toml")).unwrap();
    assert_eq!(settings.nodes, 75);
    let c = crossval(&run, &settings, StartKind::Shooting).unwrap();
    assert!(c.agree, "{}", c.reason);
    for r in c.rows.iter().filter(|r| r.judged) {
        assert!(r.error <= 1e-9, "{}: {:e}", r.quantity, r.error);
    }
    // Spectral convergence: from N = 35 on every judged error is below 1e-9 (the round-off
    // of fourth derivatives grows like N^4 and reaches a few 1e-9 at N = 125).
    for p in c.sweep.iter().filter(|p| (35..=95).contains(&p.nodes)) {
        assert!(p.converged, "N = {}", p.nodes);
        assert!(
            p.max_error.unwrap() <= 1e-9,
            "N = {}: {:?}",
            p.nodes,
            p.max_error
        );
    }
}

#[test]
fn table1_rows_c_d_e_i_agree_within_the_achievable_accuracy() {
    for row in ["c", "d", "e", "i"] {
        let path = root().join(format!("configs/table1-{row}.toml"));
        let (run, settings) = spindle::config::load_spectral(&path).unwrap();
        let c = crossval(&run, &settings, StartKind::Shooting).unwrap();
        assert!(c.agree, "row {row}: {}", c.reason);
        assert_eq!(c.rows.len(), QUANTITIES.len());
        for r in c.rows.iter().filter(|r| r.judged) {
            let limit = r.achievable.expect("judged rows have a limit");
            assert!(
                r.error <= limit,
                "row {row} {}: {:e} > {limit:e}",
                r.quantity,
                r.error
            );
            // The limit is the spectral side's, not a blanket: below 1e-2 everywhere
            // except the force, which converges slowest.
            if r.quantity != "force" {
                assert!(limit < 1e-2, "row {row} {}: {limit:e}", r.quantity);
            }
        }
    }
}

#[test]
fn spectral_json_has_the_keys_of_solve_json() {
    let solve = spindle(&["solve", "configs/prolate-0.90.toml", "--json"]);
    assert!(solve.status.success());
    let spectral = spindle(&["spectral", "configs/prolate-0.90.toml", "--json"]);
    assert!(
        spectral.status.success(),
        "{}",
        String::from_utf8_lossy(&spectral.stderr)
    );
    let a: Value = serde_json::from_slice(&solve.stdout).unwrap();
    let b: Value = serde_json::from_slice(&spectral.stdout).unwrap();
    for key in a.as_object().unwrap().keys() {
        assert!(b.get(key).is_some(), "spectral --json lacks {key}");
    }
    assert_eq!(b["solver"], "spectral");
    assert_eq!(b["nodes"], 75);
    assert_eq!(b["converged"], true);
    assert_eq!(b["config"]["spectral"]["nodes"], 75);
    for key in ["pressure", "tension", "energy", "length", "height"] {
        let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
        assert!(
            (x - y).abs() <= 1e-8 * x.abs().max(1.0),
            "{key}: {x} vs {y}"
        );
    }
}

#[test]
fn spectral_out_writes_the_files_of_solve() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let out = spindle(&[
        "spectral",
        "configs/prolate-0.90.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["contour.csv", "shape.svg", "summary.json"]);
    // The directory is a start `guess.from` reads, as a solve's is.
    let back = spindle::output::read_previous(&dir).expect("a readable set");
    assert_eq!(back.samples.len(), 76);
}

#[test]
fn crossval_exits_0_when_they_agree_and_1_on_another_shape() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("cv");
    let out = spindle(&[
        "crossval",
        "configs/prolate-0.90.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("AGREE"), "{text}");
    for name in ["crossval.csv", "crossval.svg", "crossval.json"] {
        assert!(dir.join(name).is_file(), "{name}");
    }
    let csv = std::fs::read_to_string(dir.join("crossval.csv")).unwrap();
    assert_eq!(csv.lines().count(), 13, "a header and N = 15, ..., 125");
    // The spectral side started from an oblate spheroid finds the oblate stationary shape
    // of the same scene (nu = 0.9, force 0): a real disagreement, exit 1.
    let out = spindle(&[
        "crossval",
        "configs/prolate-0.90.toml",
        "--start",
        "oblate",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["agree"], false);
    let energy = v["quantities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|q| q["quantity"] == "energy")
        .unwrap();
    assert_eq!(energy["agrees"], false);
    assert!(energy["spectral"].as_f64().unwrap() > energy["shooting"].as_f64().unwrap());
}

#[test]
fn spectral_table_errors_are_clear() {
    let base = "[fixed]\nreduced_volume = 0.9\nforce = 0\n";
    let err = |extra: &str| {
        spindle::config::parse_spectral(&format!("{base}{extra}"), "t.toml")
            .unwrap_err()
            .to_string()
    };
    let m = err("[spectral]\nnodes = 5\n");
    assert!(
        m.contains("t.toml:5: spectral.nodes") && m.contains("8..=400"),
        "{m}"
    );
    assert!(err("[spectral]\nnodes = 401\n").contains("8..=400"));
    let m = err("[spectral]\nnodes = 75.5\n");
    assert!(m.contains("whole number"), "{m}");
    let m = err("[spectral]\nnode = 75\n");
    assert!(m.contains("node"), "{m}");
    let m = spindle::config::parse_spectral(&format!("spectral = 3\n{base}"), "t.toml")
        .unwrap_err()
        .to_string();
    assert!(m.contains("not a table"), "{m}");
    // The default, a value, and `solve` reading the same file: checked, then ignored.
    let (_, s) = spindle::config::parse_spectral(base, "t.toml").unwrap();
    assert_eq!(s.nodes, 75);
    let text = format!("{base}[spectral]\nnodes = 45\n");
    let (run, s) = spindle::config::parse_spectral(&text, "t.toml").unwrap();
    assert_eq!(s.nodes, 45);
    assert_eq!(spindle::config::parse(&text, "t.toml").unwrap(), run);
    assert!(spindle::config::parse(&format!("{base}[spectral]\nnodes = 5\n"), "t.toml").is_err());
    // A map config may not have it.
    let m = spindle::config::parse_map("[map]\nnu0 = [0.9]\n[spectral]\nnodes = 75\n", "m.toml")
        .unwrap_err()
        .to_string();
    assert!(m.contains("[spectral]"), "{m}");
}
