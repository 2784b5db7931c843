//! Continuation along branches: the paper's Table 1 as one walk (every row landed on and equal
//! to its single-row solve), folds located (not bracketed), the thermodynamic identity along
//! the branch, and the command with its files and its interrupt.

mod common;
use common::{config, root, solved};
use nalgebra::DMatrix;
use spindle::branch::{BranchReport, Point, follow};
use spindle::continuation::BranchStop;
use spindle::continuation::fold::Monitored;
use spindle::run::Run;
use spindle::scene::{Quantity, Scene, Symmetry};
use spindle::shooting::Layout;
use std::ops::ControlFlow;
use std::process::Command;
use std::sync::OnceLock;

/// The Table 1 walk, once for all tests here.
fn walk() -> &'static (Run, BranchReport) {
    static WALK: OnceLock<(Run, BranchReport)> = OnceLock::new();
    WALK.get_or_init(|| {
        let run = config("table1-branch");
        let settings = run.branch.clone().expect("a [branch] table");
        let report = follow(&run, &settings, &mut |_| ControlFlow::Continue(()));
        (run, report)
    })
}

const ROWS: [(&str, f64); 10] = [
    ("a", -2614.0),
    ("b", -412.9),
    ("c", -42.11),
    ("d", 11.34),
    ("e", 27.6),
    ("f", 37.6),
    ("g", 42.6),
    ("h", 51.34),
    ("i", 73.34),
    ("j", 98.34),
];

/// The row's own scene solved afresh from the walk's shape at `point`: tolerance 1e-12, on
/// half as many segments again, with no continuation (Newton from the contour alone).
fn resolved(row: &str, point: &Point) -> spindle::observables::Observables {
    let mut run = config(&format!("table1-{row}"));
    run.guess = from_shape(point);
    run.solver.tolerance = 1e-12;
    run.solver.segments = Some(point.segments + point.segments.div_ceil(2));
    solved(&run).1
}

/// A Newton start from the shape of a branch point (C0 = 0).
fn from_shape(point: &Point) -> spindle::run::Guess {
    let previous = spindle::guess::previous_from_shape(&point.shape, 0.0);
    spindle::run::Guess::from_previous(std::sync::Arc::new(previous))
}

#[test]
fn every_row_of_table_1_comes_out_of_one_walk_as_a_solution_of_its_scene() {
    // Each landed shape, re-solved on its own (a finer mesh, a tighter tolerance, Newton
    // from its contour, no walk), is the same shape.
    let (_, report) = walk();
    assert_eq!(report.stop, Some(BranchStop::Target), "{:?}", report.arms);
    assert_eq!(report.stops().count(), 10);
    for (row, pressure) in ROWS {
        let landed: Vec<&Point> = report.at_stop(pressure).collect();
        assert_eq!(
            landed.len(),
            1,
            "row {row}: the branch crosses P = {pressure} once"
        );
        let w = &landed[0].shape.observables;
        // The row's own config (`spindle solve configs/table1-<row>.toml`), which walks there
        // from row (d) too, gives the same shape.
        let (_, config_solve) = solved(&config(&format!("table1-{row}")));
        assert!(
            (w.energy - config_solve.energy).abs() <= 1e-9 * (1.0 + config_solve.energy.abs())
                && (w.force - config_solve.force).abs() <= 1e-9 * (1.0 + config_solve.force.abs()),
            "row {row}: walk and config solve differ"
        );
        let single = resolved(row, landed[0]);
        for (name, a, b) in [
            ("nu", w.reduced_volume, single.reduced_volume),
            ("energy", w.energy, single.energy),
            ("tension", w.tension, single.tension),
            ("height", w.height, single.height),
            ("force", w.force, single.force),
            ("pole slope", w.pole_slope, single.pole_slope),
        ] {
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                "row {row}, {name}: walk {a:.12} vs re-solved {b:.12}"
            );
        }
        assert_eq!(w.pressure, pressure);
        assert!(!w.self_contact, "row {row}");
    }
    // The tether rows were walked to on finer meshes than the start's 8 segments.
    let a = report.at_stop(-2614.0).next().unwrap();
    assert!(a.segments > 30, "{} segments at row a", a.segments);
}

/// The `(length, nu)` square Jacobian at a branch point of the `(length, P)` walk: singular
/// where `nu` turns along the branch (a fold in `nu` is where fixing `nu` instead of `P` no
/// longer determines the shape).
fn smallest_singular_ratio(p: &Point) -> f64 {
    let o = &p.shape.observables;
    let fixed = |q: Quantity, v: f64| {
        Scene::new(
            &[(Quantity::Length, o.length), (q, v)],
            0.0,
            Symmetry::Mirror,
        )
        .unwrap()
    };
    let by_pressure = Layout::new(&fixed(Quantity::Pressure, o.pressure), p.segments);
    let mut point = by_pressure.decode(&p.unknowns());
    let run = Run::new(fixed(Quantity::ReducedVolume, o.reduced_volume));
    let problem = spindle::solve::problem_for(&run, p.segments);
    point.target_volume = Some(o.reduced_volume);
    let x = problem.layout.encode(&point);
    let j: DMatrix<f64> = problem
        .evaluate(&x, problem.integrator.rtol, true)
        .unwrap()
        .jacobian
        .unwrap();
    let sv = j.singular_values();
    sv.min() / sv.max()
}

#[test]
fn the_three_folds_in_nu_on_the_deflated_side_are_located() {
    let (_, report) = walk();
    let folds: Vec<(usize, &Point)> = report
        .folds()
        .filter(|(_, _, q)| *q == Monitored::ReducedVolume)
        .map(|(i, p, _)| (i, p))
        .collect();
    let pressures: Vec<f64> = folds.iter().map(|(_, p)| p.parameter).collect();
    assert_eq!(folds.len(), 3, "{pressures:?}");
    // Where: P = 42.70 (the least nu of the branch, 0.4483), 74.62 (a local maximum, 0.8532)
    // and 87.68 (a local minimum, 0.8011).
    for ((_, p), (pressure, nu)) in folds.iter().zip([
        (42.70116, 0.448299),
        (74.62232, 0.853226),
        (87.67549, 0.801145),
    ]) {
        assert!((p.parameter - pressure).abs() < 1e-4, "P = {}", p.parameter);
        assert!((p.shape.observables.reduced_volume - nu).abs() < 1e-6);
        assert!(p.parameter > 11.34, "on the deflated side");
    }
    for (i, p) in &folds {
        // Located: dnu/ds vanishes there to the accuracy of the tangent (1e-8), four to seven
        // orders below its value at the neighbouring points of the branch.
        let slope = |q: &Point| q.reading(Monitored::ReducedVolume).unwrap().slope;
        let (before, after) = (&report.points[i - 1], &report.points[i + 1]);
        assert!(slope(p).abs() < 1e-8, "dnu/ds = {:e} at the fold", slope(p));
        assert!(slope(before).abs().min(slope(after).abs()) > 1e-4);
        // ... nu is extremal there ...
        let nu = |q: &Point| q.shape.observables.reduced_volume;
        assert!((nu(p) - nu(before)) * (nu(p) - nu(after)) > 0.0);
        // ... and, independently of the continuation, the square system with nu fixed is
        // singular there but not at the neighbours.
        let at_fold = smallest_singular_ratio(p);
        let nearby = smallest_singular_ratio(before).min(smallest_singular_ratio(after));
        assert!(
            at_fold < 1e-3 * nearby,
            "sigma_min/sigma_max {at_fold:e} at the fold, {nearby:e} beside it"
        );
    }
}

#[test]
fn energy_follows_the_thermodynamic_identity_along_the_branch() {
    // At fixed area and length, neighbouring stationary shapes obey
    // d(energy) = -(P/6) d(nu) + (force/4) d(height). At every row of the walk, the shapes at
    // P +- 1e-3 (1 + |P| / 100) (solved from the row's own shape) check it by central
    // differences.
    let (run, report) = walk();
    for (row, pressure) in ROWS {
        let p = report.at_stop(pressure).next().unwrap();
        let o = &p.shape.observables;
        let at = |dp: f64| {
            let scene = run
                .scene
                .with(
                    spindle::scene::Parameter::Fixed(Quantity::Pressure),
                    pressure + dp,
                )
                .unwrap();
            let mut r = Run::new(scene);
            r.solver.tolerance = 1e-12;
            r.guess = from_shape(p);
            solved(&r).1
        };
        let d = 1e-3 * (1.0 + pressure.abs() / 100.0);
        let (lo, hi) = (at(-d), at(d));
        let de = hi.energy - lo.energy;
        let predicted = -o.pressure / 6.0 * (hi.reduced_volume - lo.reduced_volume)
            + o.force / 4.0 * (hi.height - lo.height);
        assert!(
            (de - predicted).abs() < 1e-6 * de.abs().max(1e-6),
            "row {row}: dE = {de:e}, identity {predicted:e}"
        );
    }
}

#[test]
fn the_free_prolate_family_runs_from_near_the_sphere_to_a_tube() {
    let run = config("prolate-family");
    let settings = run.branch.clone().unwrap();
    let report = follow(&run, &settings, &mut |_| ControlFlow::Continue(()));
    assert_eq!(report.stop, Some(BranchStop::Target));
    // Every landed nu agrees with a direct solve of the family at it (from its spheroid, above
    // the anchor, by the family's own continuation below).
    for nu in [0.99, 0.9, 0.7, 0.5] {
        let p = report.at_stop(nu).next().expect("landed");
        let (_, direct) = solved(&common::parse(&format!(
            "[fixed]\nreduced_volume = {nu}\nforce = 0\n"
        )));
        let w = &p.shape.observables;
        assert!((w.energy - direct.energy).abs() < 1e-9 * (1.0 + direct.energy));
        assert!((w.height - direct.height).abs() < 1e-9 * (1.0 + direct.height));
        assert!(w.force == 0.0 && !w.self_contact);
    }
    // No fold in nu: the family is monotone, and the height grows all the way.
    assert_eq!(
        report
            .folds()
            .filter(|(_, _, q)| *q == Monitored::Parameter(settings.parameter))
            .count(),
        0
    );
}

fn spindle(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("runs")
}

#[test]
fn the_branch_command_prints_json_and_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let config = root().join("configs/table1-branch.toml");
    let out = spindle(
        &[
            "branch",
            config.to_str().unwrap(),
            "--json",
            "--out",
            "walk",
            "--contours",
            "5",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["stop"], "target");
    let points = v["points"].as_array().unwrap();
    let folds = v["folds"].as_array().unwrap();
    let stops = v["stops"].as_array().unwrap();
    assert_eq!(stops.len(), 10);
    assert!(folds.len() >= 3);
    // Every point holds the scalars of `solve --json`; folds say what turns, stops where.
    for p in points {
        for key in [
            "reduced_volume",
            "energy",
            "pressure",
            "tension",
            "height",
            "force",
            "min_gap",
            "self_contact",
        ] {
            assert!(p.get(key).is_some(), "{key} missing");
        }
    }
    assert!(folds.iter().all(|f| f["in"].is_string()));
    assert!(stops.iter().all(|s| s["stop_value"].is_number()));
    assert!(folds.iter().any(|f| f["in"] == "reduced_volume"));
    let walk = dir.path().join("walk");
    let csv = std::fs::read_to_string(walk.join("branch.csv")).unwrap();
    assert_eq!(csv.lines().count(), points.len() + 1);
    assert!(csv.starts_with("index,kind,arm,arclength,parameter,stop_value,in,segments"));
    assert!(csv.lines().next().unwrap().contains("c1_min,c1_max"));
    let folds_csv = std::fs::read_to_string(walk.join("folds.csv")).unwrap();
    assert_eq!(folds_csv.lines().count(), folds.len() + 1);
    let svg = std::fs::read_to_string(walk.join("branch.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("fold in reduced_volume"));
    // Five points spread along the branch and the ten stops (the ends are stops).
    let contours = std::fs::read_dir(walk.join("contours")).unwrap().count();
    assert!((10..=15).contains(&contours), "{contours} contours");
}

#[test]
fn a_config_without_a_branch_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let config = root().join("configs/prolate-0.90.toml");
    let out = spindle(&["branch", config.to_str().unwrap()], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no [branch] table"));
}

#[test]
fn an_interrupt_keeps_the_points_computed_so_far() {
    // A long walk (tiny steps) is interrupted with SIGINT: it exits 130 and writes what it
    // has, marked as interrupted.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("slow.toml"),
        "[fixed]\nreduced_volume = 0.95\nforce = 0\n\
         [branch]\nparameter = \"reduced_volume\"\nto = 0.3\nmax_step = 1e-4\nmax_points = 100000\n",
    )
    .unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(["branch", "slow.toml", "--out", "partial"])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(400));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("partial/branch.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(v["stop"], "interrupted");
    let n = v["points"].as_array().unwrap().len();
    assert!(n > 1, "{n} points kept");
    let csv = std::fs::read_to_string(dir.path().join("partial/branch.csv")).unwrap();
    assert_eq!(csv.lines().count(), n + 1);
}

#[test]
fn a_branch_in_the_spontaneous_curvature_lands_on_the_direct_solve() {
    // C0 has no variational column (its Jacobian column is a central difference): the walk
    // from C0 = 0 both ways lands on the free vesicle with C0 = 1 of its config.
    let run = common::parse(
        "[fixed]\nreduced_volume = 0.9\nforce = 0\n\
         [branch]\nparameter = \"spontaneous_curvature\"\nto = [-1.5, 1.5]\nstops = [-1, 1]\n",
    );
    let settings = run.branch.clone().unwrap();
    let report = follow(&run, &settings, &mut |_| ControlFlow::Continue(()));
    assert_eq!(report.stop, Some(BranchStop::Target));
    let walked = &report
        .at_stop(1.0)
        .next()
        .expect("landed")
        .shape
        .observables;
    let (_, direct) = solved(&config("spontaneous-curvature"));
    for (name, a, b) in [
        ("energy", walked.energy, direct.energy),
        ("pressure", walked.pressure, direct.pressure),
        ("tension", walked.tension, direct.tension),
        ("height", walked.height, direct.height),
    ] {
        assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{name}: {a} vs {b}");
    }
}

/// `dq/dparameter` from the readings at each interior point of the first arm, against the
/// central difference of its neighbours: the slopes the fold location relies on are those of
/// the branch (relative error within `tol`, where the branch is not flat).
fn readings_follow_the_branch(run: &Run, quantity: Monitored, parameter: Monitored, tol: f64) {
    let settings = run.branch.clone().unwrap();
    let report = follow(run, &settings, &mut |_| ControlFlow::Continue(()));
    let arm: Vec<&Point> = report.points.iter().filter(|p| p.arm <= 1).collect();
    assert!(arm.len() >= 5, "{} points", arm.len());
    let value = |p: &Point, m: Monitored| p.reading(m).unwrap().value;
    let slope = |p: &Point, m: Monitored| p.reading(m).unwrap().slope;
    let mut compared = 0;
    for w in arm.windows(3) {
        let dp = value(w[2], parameter) - value(w[0], parameter);
        let difference = (value(w[2], quantity) - value(w[0], quantity)) / dp;
        let reading = slope(w[1], quantity) / slope(w[1], parameter);
        if difference.abs() > 1e-3 {
            compared += 1;
            assert!(
                (reading - difference).abs() < tol * difference.abs(),
                "{}: reading {reading:e} vs difference {difference:e} at {}",
                quantity.key(),
                w[1].parameter
            );
        }
    }
    assert!(compared >= 3, "{compared} slopes compared");
}

#[test]
fn the_height_slope_along_a_spontaneous_curvature_branch_is_that_of_the_branch() {
    // C0 enters the Jacobian through a difference column; the height reading must still be
    // the derivative along the branch.
    let run = common::parse(
        "[fixed]\nreduced_volume = 0.9\nforce = 0\n\
         [branch]\nparameter = \"spontaneous_curvature\"\nto = 1.0\nmax_step = 0.05\n",
    );
    let c0 = Monitored::Parameter(spindle::scene::Parameter::SpontaneousCurvature);
    readings_follow_the_branch(&run, Monitored::Height, c0, 1e-2);
}

#[test]
fn the_height_slope_along_a_force_branch_is_that_of_the_branch() {
    let run = common::parse(
        "[fixed]\nreduced_volume = 0.9\nforce = 0\n\
         [branch]\nparameter = \"force\"\nto = 2.0\nmax_step = 0.05\n",
    );
    let force = Monitored::Parameter(spindle::scene::Parameter::Fixed(Quantity::Force));
    readings_follow_the_branch(&run, Monitored::Height, force, 1e-2);
}

#[test]
fn each_arm_runs_from_the_shared_start_outwards() {
    let (_, report) = walk();
    assert_eq!(report.arms.len(), 2);
    let (first, second) = (report.arm(0), report.arm(1));
    assert_eq!(first.len() + second.len() - 1, report.points.len());
    for arm in [&first, &second] {
        assert_eq!(arm[0].arclength, 0.0, "an arm starts at the start");
        assert!(
            arm.windows(2)
                .all(|w| w[1].arclength.abs() > w[0].arclength.abs())
        );
    }
    assert!(first[1..].iter().all(|p| p.arclength < 0.0));
    assert!(second[1..].iter().all(|p| p.arclength > 0.0));
}

#[test]
fn a_stop_crossed_twice_in_one_step_where_the_parameter_folds_is_landed_on_twice() {
    // Along the fixed-length branch, nu has a maximum 0.8532264 near row (i). A branch in nu
    // from row (i) crosses 0.8532259 on its way up and again on its way down, both within
    // one step of the walk: both crossings are stops, on either side of the fold.
    let dir = tempfile::tempdir().unwrap();
    let row_i = root().join("configs/table1-i.toml");
    let out = spindle(
        &["solve", row_i.to_str().unwrap(), "--out", "row-i"],
        dir.path(),
    );
    assert!(out.status.success());
    let config = dir.path().join("nu.toml");
    std::fs::write(
        &config,
        "[fixed]\nlength = 3.619846757804\nreduced_volume = 0.8525\n\
         [shape]\nsymmetry = \"mirror\"\n[guess]\nfrom = \"row-i\"\n\
         [branch]\nparameter = \"reduced_volume\"\nto = 0.86\nstops = [0.8532259]\n\
         max_points = 6\n",
    )
    .unwrap();
    let run = spindle::config::load(&config).unwrap();
    let report = follow(&run, run.branch.as_ref().unwrap(), &mut |_| {
        ControlFlow::Continue(())
    });
    let nu_fold = Monitored::Parameter(spindle::scene::Parameter::Fixed(Quantity::ReducedVolume));
    let kinds: Vec<String> = report
        .points
        .iter()
        .map(|p| format!("{:?}", p.kind))
        .collect();
    let i = report
        .points
        .iter()
        .position(|p| p.kind == spindle::continuation::PointKind::Fold(nu_fold))
        .unwrap_or_else(|| panic!("no fold in nu: {kinds:?}"));
    let stop = spindle::continuation::PointKind::Stop(0.8532259);
    let (before, fold, after) = (
        &report.points[i - 1],
        &report.points[i],
        &report.points[i + 1],
    );
    assert!(before.kind == stop && after.kind == stop, "{kinds:?}");
    let pressure = |p: &Point| p.shape.observables.pressure;
    assert!(pressure(before) < pressure(fold) && pressure(fold) < pressure(after));
    for p in [before, after] {
        assert!((p.shape.observables.reduced_volume - 0.8532259).abs() < 1e-9);
    }
}

#[test]
fn options_that_shape_files_are_refused_without_them_and_a_mirror_has_no_south_slope() {
    let dir = tempfile::tempdir().unwrap();
    let config = root().join("configs/table1-branch.toml");
    let config = config.to_str().unwrap();
    for (args, says) in [
        (
            vec!["branch", config, "--contours", "3"],
            "--contours 3 writes",
        ),
        (
            vec!["branch", config, "--plot", "height"],
            "--plot height draws",
        ),
        (
            vec!["branch", config, "--plot", "pole_slope_south", "--out", "w"],
            "mirror-symmetric",
        ),
    ] {
        let out = spindle(&args, dir.path());
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{err}");
    }
    assert!(!dir.path().join("w").exists());
}
