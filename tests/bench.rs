//! `spindle bench`: its rows, files and the prolate at every decade (what the rows say, not how
//! fast: speed is measured by the command itself, never asserted in a test).

mod common;

use common::spindle;
use serde_json::Value;
use std::path::Path;

/// The rows `spindle bench ARGS --json` prints (asserting it succeeded).
fn bench_rows(args: &[&str], dir: &Path) -> Vec<Value> {
    let args = [&["bench", "--json"][..], args].concat();
    let out = spindle(&args, dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Value = serde_json::from_slice(&out.stdout).unwrap();
    rows.as_array().unwrap().clone()
}

/// The free prolate's rows.
fn prolate(rows: &[Value]) -> Vec<&Value> {
    rows.iter()
        .filter(|r| r["case"] == "prolate-0.90")
        .collect()
}

#[test]
fn the_quick_bench_gives_every_decade_of_the_prolate_and_the_one_shot_row() {
    let tmp = tempfile::tempdir().unwrap();
    let rows = bench_rows(&["--quick", "--repeats", "1", "--out", "b"], tmp.path());
    let prolate = prolate(&rows);
    let tolerances: Vec<f64> = prolate
        .iter()
        .map(|r| r["tolerance"].as_f64().unwrap())
        .collect();
    assert_eq!(tolerances, spindle::bench::TOLERANCES);
    for r in &prolate {
        for key in ["seconds", "rhs_evaluations", "iterations", "error"] {
            assert!(
                r[key].as_f64().is_some_and(|x| x >= 0.0 && x.is_finite()),
                "{key}: {r}"
            );
        }
        assert_eq!(r["converged"], true);
    }
    // The reference is tighter than every point, so the error falls with the tolerance.
    let error = |t: f64| {
        prolate.iter().find(|r| r["tolerance"] == t).unwrap()["error"]
            .as_f64()
            .unwrap()
    };
    assert!(
        error(1e-12) < 1e-11 && error(1e-12) < error(1e-4),
        "{} {}",
        error(1e-12),
        error(1e-4)
    );
    let shot = rows.last().unwrap();
    assert_eq!(shot["case"], "one-shot");
    assert_eq!(shot["tolerance"], 1e-10);
    assert!(shot["seconds"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(tmp.path().join("b/work_precision.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + rows.len());
    assert!(
        std::fs::read_to_string(tmp.path().join("b/work_precision.svg"))
            .unwrap()
            .starts_with("<svg")
    );
}

#[test]
fn the_integrator_factor_runs_dop853_at_it_and_is_refused_outside_0_1() {
    // K = 1: Dop853 at each point's tolerance itself; the estimate still holds every
    // prolate point to its tolerance.
    let tmp = tempfile::tempdir().unwrap();
    let args = ["--quick", "--repeats", "1"];
    let rows = bench_rows(
        &[&args[..], &["--integrator-factor", "1"]].concat(),
        tmp.path(),
    );
    let prolate = prolate(&rows);
    assert_eq!(prolate.len(), spindle::bench::TOLERANCES.len());
    for r in &prolate {
        // Recorded in the row: Dop853 at the tolerance itself (above round-off).
        assert_eq!(r["integrator_tolerance"], r["tolerance"], "{r}");
        let (tolerance, error) = (r["tolerance"].as_f64().unwrap(), r["error"].as_f64());
        assert!(error.is_some_and(|e| e <= tolerance), "{r}");
    }
    // The factor reaches Dop853: the same points, integrated ten times coarser than
    // spindle's own, take fewer right-hand sides.
    let own_rows = bench_rows(&args, tmp.path());
    let own = self::prolate(&own_rows);
    let work = |rows: &[&Value]| -> u64 {
        rows.iter()
            .map(|r| r["rhs_evaluations"].as_u64().unwrap())
            .sum()
    };
    assert!(
        work(&prolate) < work(&own),
        "{} {}",
        work(&prolate),
        work(&own)
    );
    for bad in ["2", "0", "-0.1", "nan"] {
        let out = spindle(
            &[&["bench"][..], &args, &["--integrator-factor", bad]].concat(),
            tmp.path(),
        );
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("--integrator-factor") && stderr.contains("(0, 1]"),
            "{stderr}"
        );
    }
}
