//! Every shape reports how close its meridian comes to itself (`min_gap`) and whether it
//! touches (`self_contact`): a converged shape that passes through itself solves the equations
//! but is no vesicle, and `spindle solve` says so with exit code 3.

mod common;
use common::{config, parse, solved};
use std::process::Command;

/// A converged shape whose meridian crosses itself (found by a new user's random config: its
/// reduced volume is negative).
const CROSSING: &str = "[fixed]\nlength = 4.0975\nheight = 0.41976\n\
    [guess]\neta = 0.62\npressure = 19.56\nprofile = \"shooting\"\n[solver]\nsegments = 39\n";

#[test]
fn a_shape_that_passes_through_itself_is_flagged() {
    let (_, o) = solved(&parse(CROSSING));
    assert!(o.reduced_volume < 0.0, "nu = {}", o.reduced_volume);
    assert!(o.self_contact);
    assert_eq!(o.min_gap, 0.0);
}

#[test]
fn shapes_clear_of_themselves_are_not_flagged() {
    // The free prolate: convex, so its gap is the distance of its poles, the height.
    let (_, o) = solved(&config("prolate-0.90"));
    assert!(!o.self_contact);
    assert!(
        (o.min_gap - o.height).abs() < 1e-12,
        "{} vs {}",
        o.min_gap,
        o.height
    );
    // Row (a): the tether's narrowest radius, about 0.02 (the paper's thin neck).
    let (_, a) = solved(&config("table1-a"));
    assert!(!a.self_contact);
    assert!(a.min_gap > 0.015 && a.min_gap < 0.025, "{}", a.min_gap);
    // Row (g), near self-contact: its lobes come within 0.02 of each other, still clear.
    let (_, g) = solved(&config("table1-g"));
    assert!(!g.self_contact);
    assert!(g.min_gap > 0.01 && g.min_gap < 0.03, "{}", g.min_gap);
}

#[test]
fn solve_writes_a_self_touching_shape_but_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("crossing.toml");
    std::fs::write(&path, CROSSING).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(["solve", path.to_str().unwrap(), "--json", "--out", "result"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("touches itself"), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["converged"], true);
    assert_eq!(v["self_contact"], true);
    assert!(
        dir.path().join("result/contour.csv").exists(),
        "written all the same"
    );
}
