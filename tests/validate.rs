//! `spindle validate`: every check passes, with the case names and fields the README documents.

use std::process::Command;

#[test]
fn validate_passes_with_every_documented_case() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(["validate", "--json", "--out", "report"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["passed"], true);
    let checks = v["checks"].as_array().unwrap();
    let has = |case: &str, quantity: &str| {
        checks
            .iter()
            .any(|c| c["case"] == case && c["quantity"] == quantity)
    };
    for row in ["a", "b", "c", "d", "e", "f", "g", "h", "i", "j"] {
        for q in [
            "reduced_volume",
            "energy",
            "pressure",
            "tension",
            "height",
            "force",
        ] {
            assert!(has(&format!("table1-{row}"), q), "table1-{row} {q}");
        }
        assert!(has(&format!("force-{row}"), "pole_fit"));
        assert!(has(&format!("force-{row}"), "branch_identity"));
    }
    for nu in [
        "0.9999", "0.99", "0.95", "0.90", "0.85", "0.80", "0.75", "0.70", "0.65",
    ] {
        for q in ["pressure", "tension", "energy", "length", "height"] {
            assert!(has(&format!("prolate-{nu}"), q), "prolate-{nu} {q}");
        }
    }
    assert!(has("tether-10000", "tube_law"));
    for c in checks {
        for key in ["case", "quantity", "paper", "computed", "tolerance", "pass"] {
            assert!(c.get(key).is_some(), "{key} missing in {c}");
        }
        assert_eq!(c["pass"], true, "{c}");
    }
    // A Table 1 cell carries the paper's printed value; the prolate family has none.
    let cell = checks
        .iter()
        .find(|c| c["case"] == "table1-c" && c["quantity"] == "force")
        .unwrap();
    assert_eq!(cell["paper"], 5.26);
    assert!((cell["computed"].as_f64().unwrap() - 5.2576).abs() < 1e-4);
    let report = dir.path().join("report");
    let md = std::fs::read_to_string(report.join("REPORT.md")).unwrap();
    assert!(md.contains("checks pass") && md.contains("energy_diagram.svg"));
    for figure in ["energy_diagram", "pressure_tension", "shapes", "tether"] {
        let svg = std::fs::read_to_string(report.join(format!("{figure}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{figure}");
    }
}
