//! `spindle check` on contours whose verdict is known: a spectral shape (stationary), the same
//! perturbed by hand (flagged), a point-force shape sampled coarsely (its force recovered),
//! spindle's own contour.csv (stationary), and each kind of unusable input (exit 2 with its
//! message).

mod common;

use serde_json::Value;
use spindle::spectral::{self, SpectralSettings, Start};
use std::path::Path;

fn write(dir: &Path, name: &str, rows: &[(f64, f64, f64)], with_s: bool) -> String {
    let mut text = String::from(if with_s { "s,r,z\n" } else { "r,z\n" });
    for (s, r, z) in rows {
        if with_s {
            text += &format!("{s:e},{r:e},{z:e}\n");
        } else {
            text += &format!("{r:e},{z:e}\n");
        }
    }
    std::fs::write(dir.join(name), text).expect("written");
    name.to_string()
}

fn check_json(dir: &Path, name: &str) -> (i32, Value) {
    let out = common::spindle(&["check", name, "--json"], dir);
    let code = out.status.code().expect("exited");
    let json = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!("{e}: {}", String::from_utf8_lossy(&out.stderr));
    });
    (code, json)
}

/// The free prolate at nu = 0.90 by the spectral solver (N = 75): its nodes, pole to pole.
fn spectral_prolate() -> Vec<(f64, f64, f64)> {
    let run = common::config("prolate-0.90");
    let report = spectral::solve(&run.scene, &SpectralSettings::default(), &Start::prolate())
        .expect("starts");
    assert!(report.converged());
    report.shape.nodes.iter().map(|p| (p.s, p.r, p.z)).collect()
}

#[test]
fn a_spectral_shape_is_stationary_and_a_perturbed_one_is_flagged() {
    let dir = tempfile::tempdir().expect("tempdir");
    let nodes = spectral_prolate();
    // Without s, south pole first: the check must turn it and compute the arclength.
    let reversed: Vec<_> = nodes.iter().rev().copied().collect();
    let name = write(dir.path(), "spectral.csv", &reversed, false);
    let (code, json) = check_json(dir.path(), &name);
    assert_eq!(code, 0, "{json}");
    assert_eq!(json["stationary"], true);
    assert_eq!(json["reversed"], true);
    assert_eq!(
        json["resolved_at"],
        serde_json::json!(["reduced_volume", "height"])
    );
    // Measured: distance 1.9e-6 (the tolerance is 1e-4); the free prolate's force is 0 and
    // the re-solve reproduces it.
    let distance = json["distance"].as_f64().unwrap();
    assert!(distance < 1e-5, "{distance}");
    assert!(json["resolve"]["force"].as_f64().unwrap().abs() < 1e-5);
    assert!(
        json["force"].as_f64().unwrap().abs() < 1e-3,
        "{}",
        json["force"]
    );
    for key in [
        "shape_residual_max",
        "hamiltonian_max",
        "energy",
        "reduced_volume",
    ] {
        assert!(json[key].is_number(), "{key}");
    }
    // A bump of relative size 1e-3 in r: the re-solve lands about that far away.
    let length = nodes[nodes.len() - 1].0;
    let bumped: Vec<_> = nodes
        .iter()
        .map(|&(s, r, z)| {
            let x = s / length;
            (
                s,
                r * (1.0 + 1e-3 * (4.0 * std::f64::consts::PI * x).sin()),
                z,
            )
        })
        .collect();
    let name = write(dir.path(), "bumped.csv", &bumped, true);
    let (code, json) = check_json(dir.path(), &name);
    assert_eq!(code, 1, "{json}");
    assert_eq!(json["stationary"], false);
    let distance = json["distance"].as_f64().unwrap();
    assert!(distance > 1e-4, "{distance}");
}

#[test]
fn the_exact_sphere_is_stationary_for_every_spontaneous_curvature() {
    // At reduced volume 1 the scene of fixed reduced volume and height is degenerate (the
    // sphere is stationary at every tension): the check re-solves it at a fixed tension and
    // the pressure that makes the unit sphere stationary.
    let dir = tempfile::tempdir().expect("tempdir");
    let n = 200;
    let rows: Vec<_> = (0..=n)
        .map(|i| {
            let t = std::f64::consts::PI * i as f64 / n as f64;
            (t, 2.0 * t.sin(), 2.0 * t.cos())
        })
        .collect();
    let name = write(dir.path(), "sphere.csv", &rows, false);
    for c0 in ["0", "0.5", "-1.5"] {
        let out = common::spindle(&["check", &name, "--json", "--c0", c0], dir.path());
        assert_eq!(out.status.code(), Some(0), "C0 = {c0}");
        let json: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(json["stationary"], true, "{json}");
        assert_eq!(
            json["resolved_at"],
            serde_json::json!(["tension", "pressure"])
        );
        assert!(json["distance"].as_f64().unwrap() < 1e-5, "{json}");
        // Scaled to l_c = 1 from the measured area: the unit sphere.
        assert!((json["resolve"]["height"].as_f64().unwrap() - 2.0).abs() < 1e-9);
        assert!(json["differences"].get("tension").is_none(), "{json}");
    }
    let text = String::from_utf8(common::spindle(&["check", &name], dir.path()).stdout).unwrap();
    assert!(text.contains("re-solved as the sphere"), "{text}");
    // The pole and an inner point written twice (as where two mesh pieces meet): dropped.
    let mut repeated = rows.clone();
    repeated.insert(0, rows[0]);
    repeated.insert(101, rows[100]);
    let name = write(dir.path(), "repeated.csv", &repeated, false);
    let (code, json) = check_json(dir.path(), &name);
    assert_eq!(code, 0, "{json}");
    assert_eq!(json["repeats_dropped"], 2, "{json}");
    assert_eq!(json["points"], 203, "the file's count: {json}");
    // Messages count points as the file does, repeats included: the bad radius is at the
    // file's point 150.
    let mut bad = repeated.clone();
    bad[149].1 = -1.0;
    let name = write(dir.path(), "bad.csv", &bad, false);
    let out = common::spindle(&["check", &name], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("point 150: r = -1"), "{stderr}");
    // A coarse sphere (17 samples) measures nu = 1 - 1.0e-6, just outside the band, where
    // the fixed reduced volume and height fail: it is re-solved as the sphere.
    let coarse: Vec<_> = (0..=16)
        .map(|i| {
            let t = std::f64::consts::PI * i as f64 / 16.0;
            (t, t.sin(), t.cos())
        })
        .collect();
    let name = write(dir.path(), "coarse.csv", &coarse, false);
    let (code, json) = check_json(dir.path(), &name);
    assert_eq!(code, 0, "{json}");
    assert_eq!(
        json["resolved_at"],
        serde_json::json!(["tension", "pressure"])
    );
    assert!(
        json["reduced_volume"].as_f64().unwrap() < 1.0 - 1e-6,
        "{json}"
    );
}

#[test]
fn a_coarsely_sampled_point_force_shape_gives_back_its_force() {
    // Table 1 row c (force 5.2576) sampled at 60 points, poles included: the recorded
    // samples nearest to 58 evenly spaced arclengths (the recorded ones follow the
    // integrator's steps, which are not a user's sampling).
    let run = common::config("table1-c");
    let (report, o) = common::solved(&run);
    let shape = report.converged_shape().unwrap();
    let contour = &shape.contour;
    let mut rows = vec![(0.0, 0.0, o.height)];
    for k in 0..58 {
        let s = (k as f64 + 0.5) / 58.0 * o.length;
        let p = contour
            .iter()
            .min_by(|a, b| (a.s - s).abs().total_cmp(&(b.s - s).abs()))
            .unwrap();
        rows.push((p.s, p.r, p.z));
    }
    rows.push((o.length, 0.0, 0.0));
    assert_eq!(rows.len(), 60);
    let dir = tempfile::tempdir().expect("tempdir");
    let name = write(dir.path(), "row-c.csv", &rows, true);
    let (code, json) = check_json(dir.path(), &name);
    assert_eq!(code, 0, "{json}");
    let resolved = json["resolve"]["force"].as_f64().unwrap();
    // The re-solve's force, relative error below 1e-4 (measured 2.7e-5: from the reduced
    // volume the 60 samples give).
    assert!(
        (resolved - o.force).abs() < 1e-4 * o.force,
        "{resolved} vs {}",
        o.force
    );
    // The equator estimate from the contour alone: within 1e-3 (measured 1.8e-5 with these
    // samples, 0.4% with every k-th recorded step).
    let equator = json["force"].as_f64().unwrap();
    assert!((equator - o.force).abs() < 1e-3 * o.force, "{equator}");
}

#[test]
fn unusable_contours_exit_2_with_their_message() {
    let dir = tempfile::tempdir().expect("tempdir");
    let circle = |n: usize| -> Vec<(f64, f64, f64)> {
        (0..=n)
            .map(|k| {
                let s = std::f64::consts::PI * k as f64 / n as f64;
                (s, s.sin(), 1.0 + s.cos())
            })
            .collect()
    };
    let mut cases: Vec<(String, &str)> = Vec::new();
    std::fs::write(dir.path().join("header.csv"), "x,y\n1,2\n").unwrap();
    cases.push(("header.csv".into(), "does not name both columns r and z"));
    std::fs::write(dir.path().join("word.csv"), "r,z\n0,1\nzero,1\n").unwrap();
    cases.push(("word.csv".into(), "is not a number"));
    cases.push((
        write(dir.path(), "few.csv", &circle(5), true),
        "fewer than the 12",
    ));
    let mut nan = String::from("r,z\n");
    for (_, r, z) in circle(20) {
        nan += &format!("{r},{z}\n");
    }
    nan += "NaN,0\n";
    std::fs::write(dir.path().join("nan.csv"), nan).unwrap();
    cases.push(("nan.csv".into(), "r is not finite"));
    let half: Vec<_> = circle(40).into_iter().take(25).collect();
    cases.push((
        write(dir.path(), "open.csv", &half, false),
        "the contour is open",
    ));
    // Down the outside, back up inside across it, then down to the south pole.
    let mut crossing = Vec::new();
    let corners = [(0.0, 2.0), (1.0, 1.0), (0.6, 1.8), (0.9, 0.5), (0.0, 0.0)];
    for w in corners.windows(2) {
        for k in 0..6 {
            let u = k as f64 / 6.0;
            let p = (
                w[0].0 + u * (w[1].0 - w[0].0),
                w[0].1 + u * (w[1].1 - w[0].1),
            );
            crossing.push((0.0, p.0, p.1));
        }
    }
    crossing.push((0.0, 0.0, 0.0));
    cases.push((
        write(dir.path(), "crossing.csv", &crossing, false),
        "crosses itself",
    ));
    // The pole dropped and the first point repeated just off the axis: no parabola joins
    // the end to the axis (this hung the fit before it was refused).
    let mut repeated: Vec<_> = circle(200).into_iter().skip(1).collect();
    repeated.insert(0, (0.0, repeated[0].1, repeated[0].2 + 1e-3));
    cases.push((
        write(dir.path(), "repeated.csv", &repeated, false),
        "must leave the axis",
    ));
    // Out along z = 0 and back: no volume (its area is twice a disc's).
    let flat: Vec<_> = (0..=20)
        .chain((0..20).rev())
        .map(|k| (0.0, k as f64 / 20.0, 0.0))
        .collect();
    cases.push((
        write(dir.path(), "flat.csv", &flat, false),
        "encloses no volume",
    ));
    let mut args: Vec<(String, Vec<&str>)> = cases.into_iter().map(|(n, m)| (n, vec![m])).collect();
    // A scale that puts the contour out of range (this hung the fit too).
    let unit = write(dir.path(), "unit.csv", &circle(40), false);
    args.push((unit, vec!["out of range", "--scale", "1e-300"]));
    for (name, rest) in args {
        let (message, extra) = (rest[0], &rest[1..]);
        let mut argv = vec!["check", name.as_str()];
        argv.extend_from_slice(extra);
        let out = common::spindle(&argv, dir.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name} {extra:?}: {stderr}");
        assert!(stderr.contains(message), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    }
}

#[test]
fn spindles_own_contours_are_stationary() {
    // What `spindle solve --out` writes, pole caps included: the default prolate (its first
    // sample at the pole offset would be 6 % of the largest radius from the axis, beyond the
    // 2 % the checker joins), a pulled shape, C0 = 1 (checked with its C0) and the
    // asymmetric pear.
    let dir = tempfile::tempdir().unwrap();
    let root = common::root();
    for (config, c0) in [
        ("prolate-0.90", "0"),
        ("fixed-force", "0"),
        ("spontaneous-curvature", "1"),
        ("asymmetric", "1.5"),
    ] {
        let path = root.join(format!("configs/{config}.toml"));
        let out = common::spindle(
            &["solve", path.to_str().unwrap(), "--out", config],
            dir.path(),
        );
        assert!(
            out.status.success(),
            "{config}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let contour = format!("{config}/contour.csv");
        let out = common::spindle(&["check", &contour, "--c0", c0, "--json"], dir.path());
        let json: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(out.status.code(), Some(0), "{config}: {json}");
        assert_eq!(json["stationary"], true, "{config}");
        assert!(
            json["distance"].as_f64().unwrap() < 1e-5,
            "{config}: {json}"
        );
    }
}
