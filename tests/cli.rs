//! The `spindle` binary: default run, JSON, output files, non-convergence, bad input, and the
//! README's synopsis of its subcommands.

mod common;
use common::spindle;
use std::process::Command;

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn solve_without_a_config_runs_the_default() {
    let dir = tempfile::tempdir().unwrap();
    let out = spindle(&["solve"], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("built-in default"), "{stdout}");
    assert!(stdout.contains("converged"), "{stdout}");
    assert!(stdout.contains("11.345261"), "{stdout}");
}

#[test]
fn json_has_every_required_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = spindle(&["solve", "--json"], dir.path());
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in [
        "converged",
        "reduced_volume",
        "length",
        "height",
        "pressure",
        "tension",
        "force",
        "eta",
        "pole_slope",
        "energy",
        "hamiltonian_max",
        "residual",
        "iterations",
        "rhs_evaluations",
        "wall_seconds",
        "config",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["converged"], true);
    assert!((v["reduced_volume"].as_f64().unwrap() - 0.9).abs() < 1e-10);
    // The config leaves the segments to spindle (null); the report says how many it used:
    // the default converges on the two a solve from spindle's own start tries first.
    assert_eq!(v["config"]["solver"]["segments"], serde_json::Value::Null);
    assert_eq!(v["segments"], 2);
    // The solve's own estimate of its error: within the tolerance it asked for (1e-10).
    let estimate = v["error_estimate"].as_f64().expect("an error estimate");
    assert!(estimate > 0.0 && estimate <= 1e-10, "{estimate:e}");
}

#[test]
fn out_writes_summary_and_whole_contour() {
    let dir = tempfile::tempdir().unwrap();
    let config = common::root().join("configs/table1-c.toml");
    let out = spindle(
        &["solve", config.to_str().unwrap(), "--out", "result"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let result = dir.path().join("result");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(result.join("summary.json")).unwrap())
            .unwrap();
    let length = summary["length"].as_f64().unwrap();
    let height = summary["height"].as_f64().unwrap();
    let csv = std::fs::read_to_string(result.join("contour.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("s,r,z,psi,psi_s,gamma,c1,c2,mean_curvature")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 50);
    assert!(rows.iter().flatten().all(|x: &f64| x.is_finite()));
    // North pole to south pole, in increasing s, r > 0, z from the height down to zero.
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]));
    assert!(rows.iter().all(|r| r[1] > 0.0));
    let (first, last) = (&rows[0], rows.last().unwrap());
    assert!(first[0] < 0.01 && (length - last[0]) < 0.01);
    assert!((first[2] - height).abs() < 1e-3 && last[2].abs() < 1e-3);
    // psi starts near 0 and ends near pi (at s0 a spindle's psi ~ -(eta/2) s0 ln s0 ~ 0.09).
    assert!(first[3].abs() < 0.2 && (last[3] - std::f64::consts::PI).abs() < 0.2);
    // mean curvature = -(c1 + c2)/2
    for r in &rows {
        assert!((r[8] + 0.5 * (r[6] + r[7])).abs() < 1e-12 * (1.0 + r[8].abs()));
    }
    // No temporary files are left behind.
    let names: Vec<_> = std::fs::read_dir(&result)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

#[test]
fn non_convergence_exits_nonzero_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("hard.toml");
    std::fs::write(
        &config,
        "[fixed]\nreduced_volume = 0.9\nforce = 0\n[solver]\nmax_iterations = 1\n",
    )
    .unwrap();
    let out = spindle(
        &[
            "solve",
            config.to_str().unwrap(),
            "--out",
            "never/made/here",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("not converged"), "{stderr}");
    assert!(stderr.contains("residual"), "{stderr}");
    assert!(!dir.path().join("never").exists());
    // --json still prints one object, saying so.
    let out = spindle(&["solve", config.to_str().unwrap(), "--json"], dir.path());
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["converged"], false);
    assert!(v["hint"].as_str().unwrap().contains("iteration limit"));
    assert!(
        v.get("energy").is_none(),
        "no observables for an unconverged shape"
    );
}

#[test]
fn bad_input_exits_with_a_message_naming_field_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "[fixed]\nreduced_volume = 1.5\nforce = 0\n",
            "fixed.reduced_volume",
            ":2:",
        ),
        ("[fixed]\nreduced_volume = 0.9\n", "exactly two", ":1:"),
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 0\nspeed = 2\n",
            "speed",
            ":4:1:",
        ),
        ("[fixed]\nlength = 0\npressure = 1\n", "fixed.length", ":2:"),
        (
            "[fixed]\nreduced_volume = 'x'\nforce = 0\n",
            "reduced_volume",
            ":2:18:",
        ),
    ];
    for (i, (body, field, line)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, body).unwrap();
        let out = spindle(
            &["solve", path.to_str().unwrap(), "--out", "never"],
            dir.path(),
        );
        assert_eq!(out.status.code(), Some(2), "case {i}");
        let stderr = text(&out.stderr);
        assert!(stderr.contains(field), "case {i}: {stderr}");
        assert!(stderr.contains(line), "case {i}: {stderr}");
        assert!(!stderr.contains("panicked"), "case {i}: {stderr}");
        assert!(out.stdout.is_empty(), "case {i}");
    }
    assert!(!dir.path().join("never").exists());
    // A missing file is an error too, naming the path.
    let out = spindle(&["solve", "no-such.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("no-such.toml"));
}

#[test]
fn a_bad_out_path_is_refused_before_the_solve() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "x").unwrap();
    let out = spindle(&["solve", "--json", "--out", "afile"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    // Nothing on stdout: a pipeline never sees a result with a failing exit code.
    assert!(out.stdout.is_empty(), "{}", text(&out.stdout));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("afile") && stderr.contains("not a directory"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("afile")).unwrap(),
        "x"
    );
}

#[test]
fn stdout_failures_are_errors_and_a_closed_pipe_is_not() {
    let dir = tempfile::tempdir().unwrap();
    if let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") {
        let out = Command::new(env!("CARGO_BIN_EXE_spindle"))
            .arg("solve")
            .current_dir(dir.path())
            .stdout(full)
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(2));
        let stderr = text(&out.stderr);
        assert!(
            stderr.contains("cannot write to standard output"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    // A reader that has gone away before the output is written: the read end of the pipe is
    // closed before the child starts, so its write fails with EPIPE.
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_spindle"))
        .arg("solve")
        .current_dir(dir.path())
        .stdout(writer)
        .output()
        .expect("runs");
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        !stderr.contains("panicked") && !stderr.contains("cannot write"),
        "{stderr}"
    );
}

/// The subcommands `spindle --help` lists (its `Commands:` section, without `help`).
fn subcommands(dir: &std::path::Path) -> Vec<String> {
    let out = spindle(&["--help"], dir);
    assert!(out.status.success());
    text(&out.stdout)
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|name| name != "help")
        .collect()
}

#[test]
fn the_readme_synopsis_lists_every_subcommand_and_flag_the_help_has() {
    let dir = tempfile::tempdir().unwrap();
    let readme = std::fs::read_to_string(common::root().join("README.md")).unwrap();
    // The first code block under "## Commands": one `spindle NAME ...` line per subcommand.
    let synopsis: Vec<&str> = readme
        .split("## Commands")
        .nth(1)
        .and_then(|s| s.split("```sh").nth(1))
        .and_then(|s| s.split("```").next())
        .expect("a ```sh block under ## Commands")
        .lines()
        .filter(|l| l.starts_with("spindle "))
        .collect();
    let listed: Vec<String> = synopsis
        .iter()
        .map(|l| l.split_whitespace().nth(1).unwrap().to_string())
        .collect();
    assert_eq!(
        listed,
        subcommands(dir.path()),
        "README synopsis against --help"
    );
    for line in synopsis {
        let name = line.split_whitespace().nth(1).unwrap();
        let out = spindle(&[name, "--help"], dir.path());
        let help = text(&out.stdout);
        let listed: Vec<&str> = line
            .split(|c: char| c.is_whitespace() || "[]|".contains(c))
            .filter(|w| w.starts_with("--"))
            .collect();
        for flag in &listed {
            assert!(
                help.contains(&format!("{flag} ")) || help.contains(&format!("{flag}\n")),
                "`spindle {name} --help` has no {flag}"
            );
        }
        // And every flag the help lists (its option lines) is in the synopsis.
        for flag in help
            .lines()
            .filter_map(|l| l.split_whitespace().find(|w| w.starts_with("--")))
            .map(|w| w.trim_end_matches(','))
            .filter(|w| *w != "--help" && *w != "--version")
        {
            assert!(
                listed.contains(&flag),
                "the README synopsis of `spindle {name}` lacks {flag}"
            );
        }
    }
}
