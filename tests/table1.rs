//! The paper's Table 1: every row from its config, compared with the printed values within
//! the tolerances of `validation/table1/paper.csv`; the sign of the force pinned.

mod common;
use common::{config, paper_table, solved};

fn tolerances() -> (common::PaperRow, common::PaperRow) {
    let table = paper_table();
    let find = |name: &str| table.iter().find(|r| r.shape == name).unwrap().clone();
    (find("abs_tolerance"), find("rel_tolerance"))
}

fn check(shape: &str) -> spindle::observables::Observables {
    let (abs, rel) = tolerances();
    let paper = common::paper_row(shape);
    let (report, ours) = solved(&config(&format!("table1-{shape}")));
    let columns = [
        ("nu", ours.reduced_volume, paper.nu, abs.nu, rel.nu),
        ("energy", ours.energy, paper.energy, abs.energy, rel.energy),
        (
            "pressure",
            ours.pressure,
            paper.pressure,
            abs.pressure,
            rel.pressure,
        ),
        (
            "tension",
            ours.tension,
            paper.tension,
            abs.tension,
            rel.tension,
        ),
        ("height", ours.height, paper.height, abs.height, rel.height),
        ("force", ours.force, paper.force, abs.force, rel.force),
    ];
    for (name, value, printed, a, r) in columns {
        let bound = a + r * printed.abs();
        assert!(
            (value - printed).abs() <= bound,
            "row {shape}, {name}: spindle {value:.6} vs paper {printed} (tolerance {bound})"
        );
    }
    // Every solution keeps the Hamiltonian at zero.
    assert!(
        ours.hamiltonian_max < 1e-8,
        "row {shape}: |Ham| = {:e}",
        ours.hamiltonian_max
    );
    assert!(report.residual <= 1e-10);
    ours
}

#[test]
fn row_b_tethered_spindle() {
    let o = check("b");
    assert!(o.force > 20.0, "tensile: {}", o.force);
}

#[test]
fn row_c_spindle_has_a_tensile_force() {
    let o = check("c");
    // The pin: a spindle pulled at its poles, force about +5.26.
    assert!((o.force - 5.26).abs() < 0.01, "force {}", o.force);
    assert!(o.pressure < 0.0, "inflated: P = p_ex - p_in < 0");
}

#[test]
fn row_d_is_the_free_prolate() {
    let o = check("d");
    // P is printed rounded (11.34), so the force is small but not zero.
    assert!(o.force.abs() < 1e-3);
}

#[test]
fn row_e_dimpled_shape_has_a_compressive_force() {
    let o = check("e");
    assert!(o.force < -1.0, "compressive: {}", o.force);
    assert!(o.pole_slope < 0.0, "dimpled pole: psi < 0 near the pole");
}

#[test]
fn row_i_after_the_folds() {
    let o = check("i");
    assert!(o.force < -4.0);
}

#[test]
fn rows_a_f_g_h_j() {
    for shape in ["a", "f", "g", "h", "j"] {
        check(shape);
    }
}
