//! The paper's Table 1: every row from its config, compared with the printed values at the
//! printed precision (half a unit of the last printed digit), except the cells listed with
//! spindle's converged value in `validation/table1/differences.csv`; the sign of the force
//! pinned.

mod common;
use common::{config, root, solved};
use spindle::observables::Observables;

const COLUMNS: [&str; 6] = ["nu", "energy", "pressure", "tension", "height", "force"];

/// Data lines of a CSV file under `validation/table1/`, split into trimmed fields.
fn csv(name: &str) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(root().join("validation/table1").join(name))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| l.split(',').map(|f| f.trim().to_string()).collect())
        .collect()
}

/// Half a unit of the last printed digit ("1328.5" -> 0.05, "-2614" -> 0.5).
fn half_unit(printed: &str) -> f64 {
    let decimals = printed.split_once('.').map_or(0, |(_, d)| d.len());
    0.5 * 10f64.powi(-(decimals as i32))
}

fn values(o: &Observables) -> [f64; 6] {
    [
        o.reduced_volume,
        o.energy,
        o.pressure,
        o.tension,
        o.height,
        o.force,
    ]
}

fn check(shape: &str) -> Observables {
    let paper = csv("paper.csv")
        .into_iter()
        .find(|r| r[0] == shape)
        .unwrap_or_else(|| panic!("no row {shape}"));
    let differences = csv("differences.csv");
    let (report, ours) = solved(&config(&format!("table1-{shape}")));
    for ((value, printed), column) in values(&ours).into_iter().zip(&paper[1..]).zip(COLUMNS) {
        let number: f64 = printed.parse().unwrap();
        let half = half_unit(printed);
        let listed = differences.iter().find(|d| d[0] == shape && d[1] == column);
        match listed {
            None => assert!(
                (value - number).abs() <= half,
                "row {shape}, {column}: spindle {value:.6} vs paper {printed}: outside the printed precision and not listed in differences.csv"
            ),
            Some(d) => {
                // A listed difference is real (outside the printed precision), and spindle's
                // value is the one recorded (converged to 1e-9, tests/convergence.rs).
                assert_eq!(d[2], *printed, "differences.csv: row {shape}, {column}");
                assert!(
                    (value - number).abs() > half,
                    "row {shape}, {column}: {value} is within the printed precision of {printed}: remove it from differences.csv"
                );
                let units: f64 = d[4].parse().unwrap();
                assert!(
                    ((value - number) / (2.0 * half) - units).abs() <= 0.005,
                    "row {shape}, {column}: differences.csv says {units} printed units"
                );
                let recorded: f64 = d[3].parse().unwrap();
                assert!(
                    (value - recorded).abs() <= 1e-8 * (1.0 + recorded.abs()),
                    "row {shape}, {column}: spindle {value:.10e} vs recorded {recorded:.10e}"
                );
            }
        }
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
fn every_listed_difference_is_a_cell_of_the_table() {
    let rows: Vec<String> = csv("paper.csv").into_iter().map(|r| r[0].clone()).collect();
    for d in csv("differences.csv") {
        assert!(
            rows.contains(&d[0]) && COLUMNS.contains(&d[1].as_str()),
            "{d:?}"
        );
    }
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
