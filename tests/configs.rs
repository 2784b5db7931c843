//! Every config shipped in `configs/` parses, converges, and keeps the Hamiltonian at zero
//! along the whole solution (it is conserved by the equations and zero at the poles).

mod common;

#[test]
fn every_config_converges_with_zero_hamiltonian() {
    let dir = common::root().join("configs");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 16, "{names:?}");
    for path in names {
        if path.file_stem().is_some_and(|n| n == "map") {
            // A map's config, not a solve's (tests/map.rs).
            spindle::config::load_map(&path).unwrap_or_else(|e| panic!("{e}"));
            continue;
        }
        let run = spindle::config::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let report = spindle::solve::solve(&run);
        assert!(report.converged(), "{}: {:?}", path.display(), report.hint);
        let shape = report.converged_shape().unwrap();
        let o = &shape.observables;
        // Ham is conserved to the integrator's accuracy along each segment, and its jumps at
        // the nodes are bounded by the converged residual.
        assert!(
            o.hamiltonian_max < 10.0 * run.solver.tolerance,
            "{}: max |Ham| = {:e}",
            path.display(),
            o.hamiltonian_max
        );
        assert!(o.pole_truncation <= run.solver.tolerance);
        assert!((o.area / (4.0 * std::f64::consts::PI) - 1.0).abs() < 1e-9);
        assert!(report.residual <= run.solver.tolerance);
    }
}
