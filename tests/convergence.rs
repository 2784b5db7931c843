//! spindle's numbers are converged: refining the tolerance, the shooting segments, the pole
//! series order and the pole offset moves the Table 1 observables by far less than the
//! digits in which they differ from the paper (every row of Table 1), and the pole series order and
//! offset leave the answer unchanged within the tolerance.

mod common;
use common::{config, solved};
use spindle::observables::Observables;
use spindle::run::Run;

fn observables(run: &Run) -> Observables {
    solved(run).1
}

fn close(a: &Observables, b: &Observables, rel: f64, what: &str) {
    for (name, x, y) in [
        ("nu", a.reduced_volume, b.reduced_volume),
        ("energy", a.energy, b.energy),
        ("tension", a.tension, b.tension),
        ("height", a.height, b.height),
        ("force", a.force, b.force),
        ("pole slope", a.pole_slope, b.pole_slope),
    ] {
        assert!(
            (x - y).abs() <= rel * (1.0 + x.abs()),
            "{what}, {name}: {x:.14} vs {y:.14}"
        );
    }
}

fn refined(run: &Run, tolerance: f64, segments: usize, order: usize) -> Run {
    let mut r = run.clone();
    r.solver.tolerance = tolerance;
    r.solver.segments = Some(segments);
    r.solver.series_order = order;
    r
}

#[test]
fn table_rows_are_converged() {
    for row in ["a", "b", "c", "d", "e", "f", "g", "h", "i", "j"] {
        let run = config(&format!("table1-{row}"));
        let (report, base) = solved(&run);
        let fine = observables(&refined(&run, 1e-12, 2 * report.segments, 5));
        close(
            &base,
            &fine,
            1e-9,
            &format!("row {row}: tolerance, segments, order"),
        );
    }
    // The paper's row (b) prints Sigma = 215.0 and 2 Fbar = 22.02; spindle's converged values
    // differ by far more than the refinement moves them.
    let b = observables(&refined(&config("table1-b"), 1e-12, 16, 7));
    assert!((b.tension - 215.589).abs() < 1e-3, "{}", b.tension);
    assert!((b.force - 21.950).abs() < 1e-3, "{}", b.force);
}

#[test]
fn pole_offset_does_not_move_the_answer() {
    let run = config("table1-c");
    let auto = solved(&run);
    let s0 = auto.1.pole_offset;
    for factor in [0.25, 0.5] {
        let mut r = run.clone();
        r.solver.pole_offset = Some(s0 * factor);
        close(&auto.1, &observables(&r), 5e-10, &format!("s0 x {factor}"));
    }
    // A one-term series (psi = a s - (eta/2) s ln s) close enough to the pole agrees too; a
    // fixed offset too far out for the series is refused as not converged.
    let mut r = run.clone();
    r.solver.series_order = 1;
    r.solver.pole_offset = Some(3e-7);
    close(
        &auto.1,
        &observables(&r),
        1e-10,
        "one-term series at s0 = 3e-7",
    );
    r.solver.pole_offset = Some(1e-5);
    let report = spindle::solve::solve(&r);
    assert!(!report.converged());
    assert_eq!(
        report.status,
        spindle::solve::SolveStatus::PoleSeriesInaccurate
    );
    assert!(report.hint.unwrap().contains("pole_offset"));
}

#[test]
fn a_fixed_offset_too_far_out_under_a_large_force_is_reported_as_such() {
    // Row (a), force 51: a five-term series at s0 = 0.01 is far off (the s ln s terms grow
    // with eta), yet Newton converges; the run is refused with the offset named, not as an
    // unusable start.
    let mut r = config("table1-a");
    r.solver.series_order = 5;
    r.solver.pole_offset = Some(0.01);
    let report = spindle::solve::solve(&r);
    assert_eq!(
        report.status,
        spindle::solve::SolveStatus::PoleSeriesInaccurate
    );
    assert!(report.hint.unwrap().contains("solver.pole_offset"));
}
