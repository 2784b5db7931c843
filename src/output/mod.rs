//! Everything a run writes: the JSON summary (also printed by `spindle solve --json`), the
//! contour CSV and the figures ([`plot`]). Files are written whole or not at all: each goes
//! to a temporary name in the target directory and is renamed into place once all are
//! complete, and nothing is written for a solve that did not converge.

pub mod branch;
pub mod plot;
pub mod validate;

use crate::observables::Shape;
use crate::run::{PreviousShape, Run, Sample};
use crate::solve::SolveReport;
use serde::Serialize;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Why outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The solve did not converge; nothing is written.
    #[error("the solve did not converge; no output written")]
    NotConverged,
    /// The output path exists and is not a directory.
    #[error("cannot write into {0}: it exists and is not a directory; choose another --out path")]
    NotADirectory(PathBuf),
    /// A directory is where an output file should go.
    #[error(
        "cannot write {0}: a directory of that name is in the way; remove it or choose another --out path"
    )]
    InTheWay(PathBuf),
    /// A file system error.
    #[error("cannot write {path}")]
    Io {
        /// The path being written.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// Why an earlier run's output could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// A file could not be read.
    #[error("cannot read {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A file is not what spindle writes.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Reads `summary.json` and `contour.csv` from the `--out` directory of a converged run.
pub fn read_previous(dir: &Path) -> Result<PreviousShape, ReadError> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path)
            .map(|text| (path.clone(), text))
            .map_err(|source| ReadError::Io { path, source })
    };
    let (summary_path, summary_text) = read("summary.json")?;
    let bad = |path: &Path, message: String| ReadError::Format {
        path: path.to_path_buf(),
        message,
    };
    let summary: Value = serde_json::from_str(&summary_text)
        .map_err(|e| bad(&summary_path, format!("not JSON: {e}")))?;
    let number = |key: &str| {
        summary
            .get(key)
            .and_then(Value::as_f64)
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                bad(
                    &summary_path,
                    format!("no finite number \"{key}\" (is it the summary of a converged run?)"),
                )
            })
    };
    let c0 = summary
        .pointer("/config/scene/c0")
        .and_then(Value::as_f64)
        .unwrap_or(0.0);
    let (contour_path, contour_text) = read("contour.csv")?;
    let mut lines = contour_text.lines();
    if lines.next().map(str::trim) != Some(CONTOUR_COLUMNS) {
        return Err(bad(
            &contour_path,
            format!("the header must be {CONTOUR_COLUMNS}"),
        ));
    }
    let mut contour = Vec::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| bad(&contour_path, format!("line {}: {e}", i + 2)))?;
        if v.len() != 9 || !v.iter().all(|x| x.is_finite()) {
            return Err(bad(
                &contour_path,
                format!("line {}: expected 9 finite numbers", i + 2),
            ));
        }
        contour.push(Sample {
            s: v[0],
            psi: v[3],
            psi_s: v[4],
            gamma: v[5],
            r: v[1],
        });
    }
    if contour.len() < 4 || contour.windows(2).any(|w| w[1].s <= w[0].s) {
        return Err(bad(
            &contour_path,
            "needs at least four rows in increasing s".into(),
        ));
    }
    Ok(PreviousShape {
        source: Some(dir.to_path_buf()),
        pole_slope: number("pole_slope")?,
        pole_slope_south: summary.get("pole_slope_south").and_then(Value::as_f64),
        eta: number("eta")?,
        tension: number("tension")?,
        pressure: number("pressure")?,
        c0,
        length: number("length")?,
        samples: contour,
    })
}

/// The CSV columns, in order.
pub const CONTOUR_COLUMNS: &str = "s,r,z,psi,psi_s,gamma,c1,c2,mean_curvature";

/// The summary of a solve as one JSON object: the report, the observables of a converged
/// shape, and the resolved run.
pub fn summary(report: &SolveReport, run: &Run) -> Value {
    let mut object = json!({
        "converged": report.converged(),
        "stop": report.status,
        "segments": report.segments,
        "continuation_steps": report.continuation_steps,
        "residual": finite_or_null(report.residual),
        "iterations": report.iterations,
        "rhs_evaluations": report.rhs_evaluations,
        "residual_evaluations": report.residual_evaluations,
        "jacobian_evaluations": report.jacobian_evaluations,
        "wall_seconds": report.wall_seconds,
        "newton_dampings": report.dampings,
        "residual_history": report.residual_history,
    });
    let map = object.as_object_mut().expect("an object");
    if let Some(hint) = &report.hint {
        map.insert("hint".into(), json!(hint));
    }
    if let Some(shape) = report.converged_shape() {
        if let Value::Object(fields) = to_value(&shape.observables) {
            map.extend(fields);
        }
        map.insert("contour_points".into(), json!(shape.contour.len()));
    }
    map.insert("config".into(), to_value(run));
    map.insert("spindle_version".into(), json!(env!("CARGO_PKG_VERSION")));
    object
}

pub(crate) fn to_value<T: Serialize>(value: &T) -> Value {
    serde_json::to_value(value).unwrap_or(Value::Null)
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// The contour as CSV text, full precision.
pub fn contour_csv(shape: &Shape) -> String {
    let mut out = String::with_capacity(shape.contour.len() * 200);
    out.push_str(CONTOUR_COLUMNS);
    out.push('\n');
    for p in &shape.contour {
        let _ = writeln!(
            out,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            p.s, p.r, p.z, p.psi, p.psi_s, p.gamma, p.c1, p.c2, p.mean_curvature
        );
    }
    out
}

/// The files `spindle solve --out` writes.
pub const SOLVE_FILES: [&str; 3] = ["contour.csv", "summary.json", "shape.svg"];

/// Makes sure [`write_files`] can put the files `names` into `dir`: creates it if missing,
/// refuses a path that is a file or a directory that holds a directory under an output file's
/// name, and checks that a file can be created in it. The CLI calls it before solving, so a
/// bad `--out` costs no solve. Returns what it created, for [`Prepared::undo`].
pub fn prepare(dir: &Path, names: &[&str]) -> Result<Prepared, OutputError> {
    if dir.exists() && !dir.is_dir() {
        return Err(OutputError::NotADirectory(dir.to_path_buf()));
    }
    // The directories create_dir_all is about to make, outermost last.
    let created: Vec<PathBuf> = dir
        .ancestors()
        .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
        .map(Path::to_path_buf)
        .collect();
    let prepared = Prepared { created };
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| OutputError::Io { path, source }
    };
    if let Err(e) = std::fs::create_dir_all(dir) {
        prepared.undo();
        return Err(io(dir)(e));
    }
    for name in names {
        let target = dir.join(name);
        if target.is_dir() {
            return Err(OutputError::InTheWay(target));
        }
    }
    let probe = Transaction::new(dir).temporary("probe", "writable");
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
        }
        Err(e) => {
            prepared.undo();
            return Err(io(dir)(e));
        }
    }
    Ok(prepared)
}

/// The directories [`prepare`] created.
#[derive(Debug, Default)]
#[must_use = "undo it when nothing is written"]
pub struct Prepared {
    /// Innermost first.
    created: Vec<PathBuf>,
}

impl Prepared {
    /// Removes the directories `prepare` created, innermost first, as long as they are empty
    /// (never anything that was there before, never a file).
    pub fn undo(&self) {
        for d in &self.created {
            if std::fs::remove_dir(d).is_err() {
                break;
            }
        }
    }
}

/// Writes `summary.json`, `contour.csv` and `shape.svg` of a converged solve into `dir`
/// (created if missing), or nothing; see [`write_files`].
pub fn write(dir: &Path, report: &SolveReport, run: &Run) -> Result<(), OutputError> {
    let shape = report.converged_shape().ok_or(OutputError::NotConverged)?;
    let summary = serde_json::to_string_pretty(&summary(report, run)).expect("serialisable") + "\n";
    let files = [
        ("contour.csv".to_string(), contour_csv(shape)),
        ("summary.json".to_string(), summary),
        (
            "shape.svg".to_string(),
            plot::shape_svg(shape, &describe_scene(run)),
        ),
    ];
    write_files(dir, &files)
}

/// A one-line description of a run's scene, for figure titles.
pub fn describe_scene(run: &Run) -> String {
    let fixed: Vec<String> = run
        .scene
        .fixed()
        .iter()
        .map(|(q, v)| format!("{q} = {v}"))
        .collect();
    let c0 = if run.scene.c0 == 0.0 {
        String::new()
    } else {
        format!(", C0 = {}", run.scene.c0)
    };
    format!("{}{c0}", fixed.join(", "))
}

/// Writes `files` (names relative to `dir`, in subdirectories too) into `dir` (created if
/// missing), all or nothing.
///
/// Every file is staged under a temporary name first. Existing targets are then kept under a
/// second name, the staged files renamed over them (atomically), and the second names
/// removed; if any step fails, what was done is undone (old files restored, staged ones
/// removed), so `dir` holds either the old set or the new set. A crash between two renames can
/// leave new files beside old ones, never a missing or partial file.
pub fn write_files(dir: &Path, files: &[(String, String)]) -> Result<(), OutputError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| OutputError::Io { path, source }
    };
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    let mut prepared = prepare(dir, &names)?;
    // Subdirectories the files go into, made like the directory itself (and undone with it).
    for name in &names {
        if let Some(parent) = Path::new(name)
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
        {
            let sub = dir.join(parent);
            let made: Vec<PathBuf> = sub
                .ancestors()
                .take_while(|a| *a != dir && !a.exists())
                .map(Path::to_path_buf)
                .collect();
            if let Err(e) = std::fs::create_dir_all(&sub) {
                prepared.created.splice(0..0, made);
                prepared.undo();
                return Err(io(&sub)(e));
            }
            prepared.created.splice(0..0, made);
        }
    }
    let mut tx = Transaction::new(dir);
    for (name, text) in files {
        let tmp = tx.temporary(name, "partial");
        if let Err(e) = std::fs::write(&tmp, text) {
            let _ = std::fs::remove_file(&tmp);
            tx.roll_back();
            prepared.undo();
            return Err(io(&dir.join(name))(e));
        }
        tx.staged.push((tmp, dir.join(name)));
    }
    tx.commit().map_err(|(path, e)| {
        prepared.undo();
        io(&path)(e)
    })
}

/// The file moves of one [`write_files`], undone on failure.
struct Transaction {
    dir: PathBuf,
    tag: String,
    /// `(temporary, target)` of every staged file.
    staged: Vec<(PathBuf, PathBuf)>,
    /// `(target, backup)` of every existing target moved aside.
    backups: Vec<(PathBuf, PathBuf)>,
    /// Targets already replaced by their staged file.
    placed: Vec<PathBuf>,
}

impl Transaction {
    fn new(dir: &Path) -> Self {
        // Process id and a per-process counter: concurrent writes never share a name.
        static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Self {
            dir: dir.to_path_buf(),
            tag: format!("{}-{n}", std::process::id()),
            staged: Vec::new(),
            backups: Vec::new(),
            placed: Vec::new(),
        }
    }

    /// A temporary name beside `name` (in its subdirectory, if it has one).
    fn temporary(&self, name: &str, kind: &str) -> PathBuf {
        self.dir.join(format!("{name}.{kind}-{}", self.tag))
    }

    fn commit(mut self) -> Result<(), (PathBuf, std::io::Error)> {
        let staged = self.staged.clone();
        // Keep each old target under a second name (a hard link, or a copy where links are
        // not supported); the target itself stays in place until a rename replaces it, so
        // at every moment both names hold a whole file.
        for (_, target) in &staged {
            if target.symlink_metadata().is_ok() {
                let name = target.file_name().expect("a file name").to_string_lossy();
                let backup = self.temporary(&name, "old");
                let kept = std::fs::hard_link(target, &backup)
                    .or_else(|_| std::fs::copy(target, &backup).map(|_| ()));
                if let Err(e) = kept {
                    let _ = std::fs::remove_file(&backup);
                    self.roll_back();
                    return Err((target.clone(), e));
                }
                self.backups.push((target.clone(), backup));
            }
        }
        for (tmp, target) in &staged {
            if let Err(e) = std::fs::rename(tmp, target) {
                self.roll_back();
                return Err((target.clone(), e));
            }
            self.placed.push(target.clone());
        }
        for (_, backup) in &self.backups {
            let _ = std::fs::remove_file(backup);
        }
        Ok(())
    }

    /// Puts the old targets back over the new ones (or removes a new one that had no old
    /// one), and removes every staged and backup file.
    fn roll_back(&mut self) {
        for target in self.placed.drain(..) {
            match self.backups.iter().position(|(t, _)| *t == target) {
                Some(i) => {
                    let (_, backup) = self.backups.swap_remove(i);
                    let _ = std::fs::rename(backup, &target);
                }
                None => {
                    let _ = std::fs::remove_file(&target);
                }
            }
        }
        for (_, backup) in self.backups.drain(..) {
            let _ = std::fs::remove_file(backup);
        }
        for (tmp, _) in self.staged.drain(..) {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observables::all_finite;
    use crate::solve::solve;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A fresh, empty directory under the system's temporary directory, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(name: &str) -> Self {
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let path = std::env::temp_dir().join(format!(
                "spindle-output-test-{}-{n}-{name}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&path);
            std::fs::create_dir_all(&path).expect("a temporary directory");
            Self(path)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// The names in `dir`, sorted.
    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .expect("readable")
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// The unit sphere with spontaneous curvature 0.5 (stationary at P = -2 Sigma + 2 C0 -
    /// C0^2), so that `c0` has something to be read back.
    const SPHERE_C0: &str = "[membrane]\nspontaneous_curvature = 0.5\n\
        [fixed]\ntension = 2.0\npressure = -3.25\n\
        [guess]\npole_slope = 1.2\nlength = 3.0\n[solver]\ntolerance = 1e-12\n";

    fn solved(text: &str) -> (SolveReport, Run) {
        let run = crate::config::parse(text, "test").expect("a valid config");
        let report = solve(&run);
        assert!(report.converged(), "{:?}", report.hint);
        (report, run)
    }

    fn not_converged() -> (SolveReport, Run) {
        let run = crate::config::parse(
            "[fixed]\nreduced_volume = 0.9\nforce = 0\n[solver]\nmax_iterations = 1\n",
            "test",
        )
        .expect("a valid config");
        let report = solve(&run);
        assert!(!report.converged());
        (report, run)
    }

    #[test]
    fn finite_or_null_keeps_numbers_and_drops_the_rest() {
        assert_eq!(finite_or_null(1.5), json!(1.5));
        assert_eq!(finite_or_null(-0.0), json!(-0.0));
        assert_eq!(finite_or_null(f64::MAX), json!(f64::MAX));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(finite_or_null(bad), Value::Null, "{bad}");
        }
    }

    #[test]
    fn summary_of_a_failed_start_has_a_null_residual_and_no_nan() {
        // A start that cannot be integrated leaves the residual infinite; the summary says null.
        let (_, run) = not_converged();
        let problem = crate::solve::prepare(&run).problem;
        let x0 = nalgebra::DVector::from_element(problem.layout.dimension(), f64::NAN);
        let mut report = crate::solve::solve_from(&run, problem, x0);
        assert_eq!(report.status, crate::solve::SolveStatus::StartFailed);
        assert!(!report.residual.is_finite());
        // Non-finite numbers elsewhere come out as null too.
        report.residual_history.push(f64::NAN);
        report.wall_seconds = f64::INFINITY;
        let value = summary(&report, &run);
        assert_eq!(value["residual"], Value::Null);
        assert_eq!(value["stop"], "start_failed");
        assert_eq!(value["residual_history"], json!([Value::Null]));
        assert_eq!(value["wall_seconds"], Value::Null);
        let text = serde_json::to_string_pretty(&value).unwrap();
        for word in ["NaN", "nan", "inf"] {
            assert!(!text.contains(word), "{word} in {text}");
        }
        // And it is valid JSON.
        let back: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back["converged"], false);
    }

    #[test]
    fn summary_of_a_failed_solve_has_no_observables() {
        let (report, run) = not_converged();
        let value = summary(&report, &run);
        assert_eq!(value["converged"], false);
        assert_eq!(value["stop"], "max_iterations");
        assert_eq!(value["residual"], json!(report.residual));
        assert!(
            value["hint"]
                .as_str()
                .unwrap()
                .contains("solver.max_iterations")
        );
        for absent in [
            "energy",
            "reduced_volume",
            "height",
            "force",
            "contour_points",
        ] {
            assert!(
                value.get(absent).is_none(),
                "{absent} reported without a shape"
            );
        }
        assert!(value["config"].is_object());
        assert_eq!(value["spindle_version"], env!("CARGO_PKG_VERSION"));
    }

    #[test]
    fn summary_of_a_converged_solve_has_the_schema() {
        let (report, run) = solved(SPHERE_C0);
        let shape = report.converged_shape().unwrap();
        let value = summary(&report, &run);
        assert_eq!(value["converged"], true);
        assert_eq!(value["stop"], "converged");
        assert!(value.get("hint").is_none());
        for key in [
            "residual",
            "residual_history",
            "iterations",
            "newton_dampings",
            "rhs_evaluations",
            "residual_evaluations",
            "jacobian_evaluations",
            "wall_seconds",
            "reduced_volume",
            "area",
            "length",
            "height",
            "pressure",
            "tension",
            "force",
            "eta",
            "pole_slope",
            "pole_slope_south",
            "energy",
            "hamiltonian_max",
            "pole_offset",
            "pole_offset_south",
            "pole_truncation",
            "tension_split",
            "contour_points",
            "config",
            "spindle_version",
        ] {
            assert!(value.get(key).is_some(), "{key} missing");
        }
        // Mirror symmetry: the south-pole fields are null, not absent.
        assert_eq!(value["pole_slope_south"], Value::Null);
        assert_eq!(value["tension_split"], Value::Null);
        assert_eq!(value["contour_points"], json!(shape.contour.len()));
        assert_eq!(value["energy"], json!(shape.observables.energy));
        assert_eq!(value["config"]["scene"]["c0"], json!(0.5));
        // A converged shape reports every observable as a number: none became null.
        for key in [
            "residual",
            "wall_seconds",
            "reduced_volume",
            "area",
            "length",
            "height",
            "pressure",
            "tension",
            "force",
            "eta",
            "pole_slope",
            "energy",
            "hamiltonian_max",
            "pole_offset",
            "pole_truncation",
        ] {
            assert!(value[key].is_number(), "{key} = {}", value[key]);
        }
    }

    #[test]
    fn write_creates_both_files_and_nothing_else() {
        let (report, run) = solved(SPHERE_C0);
        let shape = report.converged_shape().unwrap();
        let tmp = TempDir::new("write");
        let dir = tmp.0.join("nested/out"); // created on demand
        write(&dir, &report, &run).expect("written");
        assert_eq!(entries(&dir), ["contour.csv", "shape.svg", "summary.json"]);

        let csv = std::fs::read_to_string(dir.join("contour.csv")).unwrap();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next(),
            Some("s,r,z,psi,psi_s,gamma,c1,c2,mean_curvature")
        );
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), shape.contour.len());
        assert!(rows.iter().all(|r| r.split(',').count() == 9));

        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        assert!(text.ends_with('\n'));
        let written: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(written["converged"], true);
        assert_eq!(written["contour_points"], json!(shape.contour.len()));
        assert_eq!(written["stop"], "converged");
        // The same object as `summary` (floats to within serde_json's parsing, <= 1 ulp).
        let expected = summary(&report, &run);
        for key in ["energy", "height", "length", "pressure", "tension", "eta"] {
            let (a, b) = (
                written[key].as_f64().unwrap(),
                expected[key].as_f64().unwrap(),
            );
            assert!(
                (a - b).abs() <= 2.0 * f64::EPSILON * b.abs(),
                "{key}: {a} vs {b}"
            );
        }
        assert_eq!(written["config"], expected["config"]);

        // Writing again replaces the files in place, still without leftovers.
        write(&dir, &report, &run).expect("rewritten");
        assert_eq!(entries(&dir), ["contour.csv", "shape.svg", "summary.json"]);
    }

    #[test]
    fn an_unconverged_solve_writes_nothing() {
        let (report, run) = not_converged();
        let tmp = TempDir::new("unconverged");
        let dir = tmp.0.join("out");
        assert!(matches!(
            write(&dir, &report, &run),
            Err(OutputError::NotConverged)
        ));
        assert!(!dir.exists(), "not even the directory");
    }

    #[test]
    fn a_target_that_is_a_file_is_an_error_and_leaves_nothing() {
        let (report, run) = solved(SPHERE_C0);
        let tmp = TempDir::new("file-target");
        let target = tmp.0.join("out");
        std::fs::write(&target, "not a directory").unwrap();
        match write(&target, &report, &run) {
            Err(OutputError::NotADirectory(path)) => assert_eq!(path, target),
            other => panic!("expected an I/O error, got {other:?}"),
        }
        assert_eq!(entries(&tmp.0), ["out"]);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "not a directory");
    }

    #[test]
    fn a_failed_commit_restores_the_old_files() {
        // An earlier pair is in place; the second staged file vanishes before its rename, so
        // the commit fails half-way: the first new file must be taken out again and both
        // old files restored, with no temporary or backup file left.
        let tmp = TempDir::new("commit");
        std::fs::write(tmp.0.join("contour.csv"), "old contour").unwrap();
        std::fs::write(tmp.0.join("summary.json"), "old summary").unwrap();
        let mut tx = Transaction::new(&tmp.0);
        let first = tx.temporary("contour.csv", "partial");
        std::fs::write(&first, "new contour").unwrap();
        tx.staged.push((first, tmp.0.join("contour.csv")));
        let missing = tx.temporary("summary.json", "partial");
        tx.staged.push((missing, tmp.0.join("summary.json")));
        let (path, _) = tx.commit().expect_err("the second rename fails");
        assert_eq!(path, tmp.0.join("summary.json"));
        assert_eq!(entries(&tmp.0), ["contour.csv", "summary.json"]);
        let read = |name: &str| std::fs::read_to_string(tmp.0.join(name)).unwrap();
        assert_eq!(read("contour.csv"), "old contour");
        assert_eq!(read("summary.json"), "old summary");
    }

    #[test]
    fn a_directory_in_the_way_is_an_error_and_leaves_nothing() {
        // contour.csv is taken by a (non-empty) directory: refused before anything is
        // written, and the directory is left alone.
        let (report, run) = solved(SPHERE_C0);
        let tmp = TempDir::new("in-the-way");
        std::fs::create_dir(tmp.0.join("contour.csv")).unwrap();
        std::fs::write(tmp.0.join("contour.csv/keep"), "").unwrap();
        match write(&tmp.0, &report, &run) {
            Err(OutputError::InTheWay(path)) => assert_eq!(path, tmp.0.join("contour.csv")),
            other => panic!("expected InTheWay, got {other:?}"),
        }
        assert_eq!(entries(&tmp.0), ["contour.csv"]);
        assert_eq!(entries(&tmp.0.join("contour.csv")), ["keep"]);
    }

    #[test]
    fn prepare_undoes_exactly_what_it_created() {
        let tmp = TempDir::new("prepare");
        std::fs::create_dir(tmp.0.join("kept")).unwrap();
        let prepared = prepare(&tmp.0.join("kept/a/b/c"), &SOLVE_FILES).unwrap();
        assert!(tmp.0.join("kept/a/b/c").is_dir());
        prepared.undo();
        // a, b and c are gone; kept, which was there before, is not.
        assert_eq!(entries(&tmp.0), ["kept"]);
        assert!(entries(&tmp.0.join("kept")).is_empty());
        // A directory that already existed is never removed.
        prepare(&tmp.0.join("kept"), &SOLVE_FILES).unwrap().undo();
        assert_eq!(entries(&tmp.0), ["kept"]);
    }

    #[test]
    fn a_rewrite_replaces_both_files() {
        let (report, run) = solved(SPHERE_C0);
        let tmp = TempDir::new("rewrite");
        std::fs::write(tmp.0.join("contour.csv"), "old contour").unwrap();
        std::fs::write(tmp.0.join("summary.json"), "old summary").unwrap();
        write(&tmp.0, &report, &run).unwrap();
        assert_eq!(
            entries(&tmp.0),
            ["contour.csv", "shape.svg", "summary.json"]
        );
        let csv = std::fs::read_to_string(tmp.0.join("contour.csv")).unwrap();
        assert!(csv.starts_with(CONTOUR_COLUMNS));
    }

    #[test]
    fn read_previous_reads_back_what_write_wrote() {
        let (report, run) = solved(SPHERE_C0);
        let shape = report.converged_shape().unwrap();
        assert!(all_finite(shape));
        let o = &shape.observables;
        let tmp = TempDir::new("roundtrip");
        write(&tmp.0, &report, &run).unwrap();
        let back = read_previous(&tmp.0).expect("readable");
        assert_eq!(back.source.as_deref(), Some(tmp.0.as_path()));
        // JSON floats parse back to within an ulp (serde_json without float_roundtrip).
        let close = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON * b.abs();
        for (name, a, b) in [
            ("pole_slope", back.pole_slope, o.pole_slope),
            ("eta", back.eta, o.eta),
            ("tension", back.tension, o.tension),
            ("pressure", back.pressure, o.pressure),
            ("length", back.length, o.length),
        ] {
            assert!(close(a, b), "{name}: {a} vs {b}");
        }
        assert_eq!(back.c0, 0.5);
        assert_eq!(back.pole_slope_south, None);
        // The CSV is written at full precision: the contour comes back bit for bit, and it is
        // the start an in-memory shape gives.
        let in_memory = crate::guess::previous_from_shape(shape, 0.5);
        assert_eq!(back.samples, in_memory.samples);
    }

    #[test]
    fn read_previous_refuses_what_spindle_does_not_write() {
        let tmp = TempDir::new("refuse");
        assert!(matches!(read_previous(&tmp.0), Err(ReadError::Io { .. })));
        // A summary without observables (a failed run) is not a start.
        let (report, run) = not_converged();
        let text = serde_json::to_string(&summary(&report, &run)).unwrap();
        std::fs::write(tmp.0.join("summary.json"), text).unwrap();
        let header = format!("{CONTOUR_COLUMNS}\n");
        let rows = "0.1,0.1,2,0.1,1,0,-1,-1,1\n0.2,0.2,2,0.2,1,0,-1,-1,1\n\
                    0.3,0.3,2,0.3,1,0,-1,-1,1\n0.4,0.4,2,0.4,1,0,-1,-1,1\n";
        std::fs::write(tmp.0.join("contour.csv"), format!("{header}{rows}")).unwrap();
        match read_previous(&tmp.0) {
            Err(ReadError::Format { path, message }) => {
                assert_eq!(path, tmp.0.join("summary.json"));
                assert!(message.contains("converged run"), "{message}");
            }
            other => panic!("expected a format error, got {other:?}"),
        }
        // A contour with another header, or out of order, is refused.
        let (report, run) = solved(SPHERE_C0);
        write(&tmp.0, &report, &run).unwrap();
        std::fs::write(tmp.0.join("contour.csv"), format!("s,r,z\n{rows}")).unwrap();
        assert!(matches!(
            read_previous(&tmp.0),
            Err(ReadError::Format { .. })
        ));
        let reversed: String = rows.lines().rev().map(|l| format!("{l}\n")).collect();
        std::fs::write(tmp.0.join("contour.csv"), format!("{header}{reversed}")).unwrap();
        assert!(matches!(
            read_previous(&tmp.0),
            Err(ReadError::Format { .. })
        ));
        std::fs::write(tmp.0.join("contour.csv"), format!("{header}{rows}")).unwrap();
        assert!(read_previous(&tmp.0).is_ok());
    }
}
