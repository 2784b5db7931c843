//! The faults a script running thousands of solves meets (issue 7): killed and concurrent
//! writers, readers handed a mixed set, input without end, exit codes, directories, signals and
//! messages. Each test runs the real binary.

mod common;
use common::spindle;
use serde_json::Value;
use spindle::output::files::{LOCK_NAME, read_set};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[&str], dir: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Writes `name` in `dir` and returns its path.
fn config(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

const FREE_090: &str = "[fixed]\nreduced_volume = 0.90\nforce = 0.0\n";
const FREE_085: &str = "[fixed]\nreduced_volume = 0.85\nforce = 0.0\n";
const SET: [&str; 3] = ["summary.json", "contour.csv", "shape.svg"];

/// Every entry of `dir`, sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// The bytes of each file of a set in `dir` (absent files left out).
fn snapshot(dir: &Path) -> Vec<Option<Vec<u8>>> {
    SET.iter()
        .map(|n| std::fs::read(dir.join(n)).ok())
        .collect()
}

/// A config that starts from `from` (guess.from), its solve's output, and its exit code.
fn start_from(work: &Path, from: &Path) -> Output {
    let text = format!(
        "{FREE_085}[guess]\nfrom = \"{}\"\n",
        from.display().to_string().replace('\\', "/")
    );
    let cfg = config(work, "from.toml", &text);
    spindle(&["solve", cfg.to_str().unwrap()], work)
}

#[test]
fn a_mixed_pair_is_refused_by_guess_from() {
    let work = tempfile::tempdir().unwrap();
    let a = config(work.path(), "a.toml", FREE_090);
    let b = config(work.path(), "b.toml", FREE_085);
    for (cfg, out) in [(&a, "A"), (&b, "B")] {
        let run = spindle(&["solve", cfg.to_str().unwrap(), "--out", out], work.path());
        assert!(run.status.success(), "{}", stderr(&run));
    }
    // Each set on its own is a valid start.
    assert!(
        start_from(work.path(), &work.path().join("A"))
            .status
            .success()
    );
    // B's contour beside A's summary, as a kill between two renames used to leave.
    std::fs::copy(
        work.path().join("B/contour.csv"),
        work.path().join("A/contour.csv"),
    )
    .unwrap();
    let out = start_from(work.path(), &work.path().join("A"));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let message = stderr(&out);
    assert!(message.contains("guess.from"), "{message}");
    assert!(
        message.contains("contour.csv does not belong to"),
        "{message}"
    );
    assert!(message.contains("write it again"), "{message}");
    // A summary without a manifest (an older spindle's, or a hand-made pair) is refused too.
    let summary = work.path().join("B/summary.json");
    let mut v: Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("files");
    std::fs::write(&summary, serde_json::to_vec(&v).unwrap()).unwrap();
    let out = start_from(work.path(), &work.path().join("B"));
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("not the index of a set"),
        "{}",
        stderr(&out)
    );
}

/// Which run each file of a set in `dir` comes from: `old` is the set as it was before the
/// killed run, whose files are byte for byte those of `new` but for the summary (its run id and
/// timings differ from run to run; its reduced volume does not).
fn origins(
    dir: &Path,
    old: &[Option<Vec<u8>>],
    new: &[Option<Vec<u8>>],
) -> Vec<Option<&'static str>> {
    snapshot(dir)
        .iter()
        .enumerate()
        .map(|(i, file)| {
            let bytes = file.as_ref()?;
            if Some(bytes) == old[i].as_ref() {
                return Some("old");
            }
            let is_new = if SET[i] == "summary.json" {
                let v: Value = serde_json::from_slice(bytes).expect("a summary is whole or absent");
                (v["reduced_volume"].as_f64().unwrap() - 0.85).abs() < 1e-9
            } else {
                Some(bytes) == new[i].as_ref()
            };
            assert!(is_new, "{} is neither the old nor the new one", SET[i]);
            Some("new")
        })
        .collect()
}

/// What a reader makes of `dir` after a killed write: the old set, the new one, or a refusal;
/// never a set mixed from the two.
fn check_killed(dir: &Path, old: &[Option<Vec<u8>>], new: &[Option<Vec<u8>>]) -> &'static str {
    let from = origins(dir, old, new);
    match read_set(dir, "summary.json") {
        Ok(set) => {
            let listed: Vec<&'static str> = SET
                .iter()
                .zip(&from)
                .filter(|(name, _)| **name == "summary.json" || set.files.contains_key(**name))
                .map(|(name, origin)| origin.unwrap_or_else(|| panic!("{name} listed but absent")))
                .collect();
            assert!(
                listed.iter().all(|o| *o == listed[0]),
                "the reader accepted a mixed set: {listed:?}"
            );
            listed[0]
        }
        Err(_) => "refused",
    }
}

#[test]
fn a_killed_writer_leaves_the_old_set_the_new_set_or_one_a_reader_refuses() {
    let work = tempfile::tempdir().unwrap();
    let a = config(work.path(), "a.toml", FREE_090);
    let b = config(work.path(), "b.toml", FREE_085);
    let out = work.path().join("out");
    let write = |cfg: &Path| {
        spindle(
            &["solve", cfg.to_str().unwrap(), "--out", "out"],
            work.path(),
        )
    };
    // The new set, written whole, for reference; and how long one write of it takes.
    let started = Instant::now();
    assert!(write(&b).status.success());
    let whole = started.elapsed();
    let new = snapshot(&out);
    // SIGKILL at moments spread over the whole run, each time over a fresh old set.
    let mut seen = std::collections::BTreeMap::new();
    for k in 0..40u32 {
        assert!(write(&a).status.success());
        let old = snapshot(&out);
        let mut child = spawn(&["solve", b.to_str().unwrap(), "--out", "out"], work.path());
        std::thread::sleep(whole * k / 30);
        let _ = child.kill();
        let _ = child.wait();
        *seen.entry(check_killed(&out, &old, &new)).or_insert(0) += 1;
    }
    // Killed before it wrote anything, the first run leaves the old set (whether later kills
    // land before, in or after the write depends on the machine's load).
    eprintln!("after a kill the reader found: {seen:?}");
    assert!(seen.contains_key("old"), "{seen:?}");
    // The next run clears whatever the killed ones left: only the set remains.
    assert!(write(&b).status.success());
    assert_eq!(entries(&out), ["contour.csv", "shape.svg", "summary.json"]);
    let set = read_set(&out, "summary.json").expect("the set just written");
    assert_eq!(Some(&set.files["contour.csv"]), new[1].as_ref());
}

#[test]
fn concurrent_writers_to_one_directory_leave_one_whole_set() {
    let work = tempfile::tempdir().unwrap();
    let a = config(work.path(), "a.toml", FREE_090);
    let b = config(work.path(), "b.toml", FREE_085);
    let runs: Vec<Child> = (0..6)
        .map(|i| {
            let cfg = if i % 2 == 0 { &a } else { &b };
            spawn(
                &["solve", cfg.to_str().unwrap(), "--out", "out"],
                work.path(),
            )
        })
        .collect();
    for run in runs {
        let out = run.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let out = work.path().join("out");
    assert_eq!(entries(&out), ["contour.csv", "shape.svg", "summary.json"]);
    let set = read_set(&out, "summary.json").expect("one whole set");
    assert_eq!(set.files.len(), 2);
    assert!(!out.join(LOCK_NAME).exists());
}

#[cfg(unix)]
#[test]
fn input_without_end_is_refused_at_16_mib() {
    let work = tempfile::tempdir().unwrap();
    let out = spindle(&["solve", "/dev/zero"], work.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("16 MiB"), "{}", stderr(&out));
    // A guess.from summary that is a link to /dev/zero, or a pipe no one writes to: only
    // regular files are read from a --out directory.
    let prior = work.path().join("prior");
    std::fs::create_dir(&prior).unwrap();
    std::os::unix::fs::symlink("/dev/zero", prior.join("summary.json")).unwrap();
    let out = start_from(work.path(), &prior);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("guess.from"), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("not a regular file"),
        "{}",
        stderr(&out)
    );
    std::fs::remove_file(prior.join("summary.json")).unwrap();
    let fifo = std::ffi::CString::new(prior.join("summary.json").to_str().unwrap()).unwrap();
    // SAFETY: mkfifo(3) with a valid, NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(fifo.as_ptr(), 0o600) }, 0);
    let out = start_from(work.path(), &prior);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("not a regular file"),
        "{}",
        stderr(&out)
    );
    // A long config is read in linear time: 80 000 unknown top-level keys, refused at once.
    let keys: String = (0..80_000).map(|i| format!("k{i} = 1\n")).collect();
    let cfg = config(work.path(), "long.toml", &keys);
    let started = Instant::now();
    let out = spindle(&["solve", cfg.to_str().unwrap()], work.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "{:?}",
        started.elapsed()
    );
}

#[test]
fn arrays_dates_and_huge_keys_get_short_plain_messages() {
    let work = tempfile::tempdir().unwrap();
    let refused = |text: &str| {
        let cfg = config(work.path(), "bad.toml", text);
        let out = spindle(&["solve", cfg.to_str().unwrap()], work.path());
        assert_eq!(out.status.code(), Some(2), "{text:.60}");
        let message = stderr(&out);
        for internal in ["Raw", "struct", "f64", "$__toml", "panicked"] {
            assert!(!message.contains(internal), "{message}");
        }
        message
    };
    let m = refused(&format!("solver = [1e-10, 8, 60]\n{FREE_090}"));
    assert!(m.contains("solver: is an array, not a table"), "{m}");
    let m = refused(&format!("membrane = [1.0]\n{FREE_090}"));
    assert!(m.contains("membrane: is an array, not a table"), "{m}");
    let m = refused(&format!("{FREE_090}[solver]\ntolerance = 1979-05-27\n"));
    assert!(m.contains("solver.tolerance: is a date"), "{m}");
    let m = refused(&format!("{FREE_090}[solver]\ntolerance = \"tight\"\n"));
    assert!(m.contains("solver.tolerance"), "{m}");
    // A 5 MB key is quoted as a short excerpt, not echoed.
    let m = refused(&format!("{FREE_090}{} = 1\n", "k".repeat(5_000_000)));
    assert!(m.len() < 1000, "{} bytes of message", m.len());
}

#[cfg(unix)]
#[test]
fn exit_codes_follow_the_rule() {
    let work = tempfile::tempdir().unwrap();
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full")
    };
    let good = config(work.path(), "good.toml", FREE_090);
    // The files are the result: a full stdout beside --out is a warning, exit 0.
    let out = Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(["solve", good.to_str().unwrap(), "--out", "out"])
        .current_dir(work.path())
        .stdout(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(read_set(&work.path().join("out"), "summary.json").is_ok());
    // Not converged stays not converged (1), whatever happens to stdout.
    let stuck = config(
        work.path(),
        "stuck.toml",
        &format!("{FREE_090}[solver]\nmax_iterations = 1\n"),
    );
    let out = Command::new(env!("CARGO_BIN_EXE_spindle"))
        .args(["solve", stuck.to_str().unwrap()])
        .current_dir(work.path())
        .stdout(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    // Values no shape can have are input errors (2) naming the field, not failed solves.
    for (text, field) in [
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 1e308\n",
            "fixed.force",
        ),
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 1\n[solver]\npole_offset = 1e-300\n",
            "solver.pole_offset",
        ),
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 0\n[membrane]\nspontaneous_curvature = -1e9\n",
            "membrane.spontaneous_curvature",
        ),
        (
            "[fixed]\nreduced_volume = 0.9\nforce = 0\n[guess]\ntension = 1e300\n",
            "guess.tension",
        ),
    ] {
        let cfg = config(work.path(), "range.toml", text);
        let out = spindle(&["solve", cfg.to_str().unwrap()], work.path());
        assert_eq!(out.status.code(), Some(2), "{text}: {}", stderr(&out));
        assert!(
            stderr(&out).contains(&format!("{field}: ")),
            "{}",
            stderr(&out)
        );
        assert!(
            !stderr(&out).contains("[guess] values closer"),
            "{}",
            stderr(&out)
        );
    }
    // A guess.from summary with a negative length is refused as input.
    let summary = work.path().join("out/summary.json");
    let text = std::fs::read_to_string(&summary).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["length"] = Value::from(-1.0);
    std::fs::write(&summary, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let out = start_from(work.path(), &work.path().join("out"));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("length"), "{}", stderr(&out));
}

#[test]
fn directories_are_made_only_as_needed_and_removed_only_if_made_and_empty() {
    let work = tempfile::tempdir().unwrap();
    let good = config(work.path(), "good.toml", FREE_090);
    let stuck = config(
        work.path(),
        "stuck.toml",
        &format!("{FREE_090}[solver]\nmax_iterations = 1\n"),
    );
    // A name too long for the file system: refused before anything is made.
    let long = format!("a/b/{}", "n".repeat(300));
    let out = spindle(
        &["solve", good.to_str().unwrap(), "--out", &long],
        work.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(!work.path().join("a").exists());
    // `nest/y/.` is `nest/y`, as for mkdir -p.
    let out = spindle(
        &["solve", good.to_str().unwrap(), "--out", "nest/y/."],
        work.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(read_set(&work.path().join("nest/y"), "summary.json").is_ok());
    // A failed solve removes the directories it made, and nothing else.
    std::fs::create_dir(work.path().join("kept")).unwrap();
    let out = spindle(
        &["solve", stuck.to_str().unwrap(), "--out", "kept/new/deeper"],
        work.path(),
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(work.path().join("kept").is_dir());
    assert!(!work.path().join("kept/new").exists());
    // ... and never the files of an earlier run in the directory.
    let out = spindle(
        &["solve", stuck.to_str().unwrap(), "--out", "nest/y"],
        work.path(),
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(read_set(&work.path().join("nest/y"), "summary.json").is_ok());
}

/// Sends `signal` to `child` once `ready` holds and `after` more has passed, and returns its
/// exit code.
#[cfg(unix)]
fn signalled(
    child: Child,
    signal: i32,
    ready: impl Fn() -> bool,
    after: Duration,
) -> (Option<i32>, String) {
    let started = Instant::now();
    while !ready() {
        assert!(started.elapsed() < Duration::from_secs(30), "never ready");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(after);
    let pid = i32::try_from(child.id()).unwrap();
    // SAFETY: kill(2) with the pid of a child this test started and has not reaped.
    assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
    let out = child.wait_with_output().unwrap();
    (out.status.code(), stderr(&out))
}

#[cfg(unix)]
#[test]
fn sigint_and_sigterm_during_validate_clean_up_and_exit_130_and_143() {
    let work = tempfile::tempdir().unwrap();
    for (signal, code) in [(libc::SIGTERM, 143), (libc::SIGINT, 130)] {
        let child = spawn(&["validate", "--out", "new/dir"], work.path());
        // Once the output directory exists the job is under way (validate runs for a second
        // or two), and its handler installed.
        let made = || work.path().join("new/dir").is_dir();
        let (status, message) = signalled(child, signal, made, Duration::from_millis(200));
        assert_eq!(status, Some(code), "{message}");
        assert!(!message.contains("panicked"), "{message}");
        assert!(
            !work.path().join("new").exists(),
            "{:?}",
            entries(work.path())
        );
    }
}

/// Holds the lock of `dir` as a writer would, until dropped.
fn hold_lock(dir: &Path) -> std::fs::File {
    std::fs::create_dir_all(dir).unwrap();
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.join(LOCK_NAME))
        .unwrap();
    file.lock().unwrap();
    file
}

#[cfg(unix)]
#[test]
fn a_signal_ends_a_wait_for_another_runs_lock() {
    let work = tempfile::tempdir().unwrap();
    let good = config(work.path(), "good.toml", FREE_090);
    let busy = work.path().join("busy");
    let lock = hold_lock(&busy);
    // The solve takes milliseconds, then waits for the lock this test holds.
    for (signal, code) in [(libc::SIGTERM, 143), (libc::SIGINT, 130)] {
        let child = spawn(
            &["solve", good.to_str().unwrap(), "--out", "busy"],
            work.path(),
        );
        let (status, message) = signalled(child, signal, || true, Duration::from_millis(800));
        assert_eq!(status, Some(code), "{message}");
        assert_eq!(entries(&busy), [LOCK_NAME], "nothing written");
    }
    // A branch writes what it has on a first signal, but not past another run's lock.
    let walk = config(
        work.path(),
        "walk.toml",
        "[fixed]\nreduced_volume = 0.95\nforce = 0.0\n[branch]\nparameter = \"reduced_volume\"\nto = 0.9\n",
    );
    let child = spawn(
        &["branch", walk.to_str().unwrap(), "--out", "busy"],
        work.path(),
    );
    let (status, message) = signalled(child, libc::SIGINT, || true, Duration::from_millis(1500));
    assert_eq!(status, Some(130), "{message}");
    assert!(message.contains("nothing written"), "{message}");
    assert_eq!(entries(&busy), [LOCK_NAME]);
    drop(lock);
    // Once the lock is free, a write goes through.
    let out = spindle(
        &["solve", good.to_str().unwrap(), "--out", "busy"],
        work.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
}

#[cfg(unix)]
#[test]
fn sigint_during_a_branch_writes_the_points_so_far() {
    let work = tempfile::tempdir().unwrap();
    // A slow walk: steps of at most 2e-4 in nu, seconds in all.
    let walk = config(
        work.path(),
        "walk.toml",
        "[fixed]\nreduced_volume = 0.9999\nforce = 0.0\n[branch]\nparameter = \"reduced_volume\"\nto = 0.3\nmax_step = 0.0002\nmax_points = 100000\n",
    );
    let child = spawn(
        &["branch", walk.to_str().unwrap(), "--out", "walk"],
        work.path(),
    );
    let made = || work.path().join("walk").is_dir();
    let (status, message) = signalled(child, libc::SIGINT, made, Duration::from_millis(500));
    assert_eq!(status, Some(130), "{message}");
    let set = read_set(&work.path().join("walk"), "branch.json").expect("the points so far");
    assert_eq!(set.index["stop"], "interrupted");
    let rows = String::from_utf8_lossy(&set.files["branch.csv"])
        .lines()
        .count();
    assert!(rows > 2, "{rows} rows");
}

#[cfg(unix)]
#[test]
fn messages_say_what_happened_which_field_and_what_to_do() {
    let work = tempfile::tempdir().unwrap();
    let solve = |text: &str, extra: &[&str]| {
        let cfg = config(work.path(), "m.toml", text);
        let mut args = vec!["solve", cfg.to_str().unwrap()];
        args.extend_from_slice(extra);
        spindle(&args, work.path())
    };
    // guess.from keeps the system's reason.
    std::fs::write(work.path().join("afile"), "x").unwrap();
    let out = start_from(work.path(), &work.path().join("afile/x"));
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("Not a directory"), "{}", stderr(&out));
    // An empty guess.from is not the config's own directory.
    let out = solve(&format!("{FREE_090}[guess]\nfrom = \"\"\n"), &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("guess.from: is empty"),
        "{}",
        stderr(&out)
    );
    // --out on a dangling link says so.
    std::os::unix::fs::symlink(work.path().join("missing"), work.path().join("dangling")).unwrap();
    let out = solve(FREE_090, &["--out", "dangling"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("symbolic link to a missing target"),
        "{}",
        stderr(&out)
    );
    // Numbers as a person writes them.
    let out = solve(&format!("{FREE_090}[solver]\ntolerance = 1e-20\n"), &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("1e-20 is outside"),
        "{}",
        stderr(&out)
    );
    assert!(!stderr(&out).contains("0.0000000"), "{}", stderr(&out));
    let out = solve("[fixed]\nreduced_volume = 0.9\nforce = -0.0\n", &["--json"]);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        !stdout.contains("-0.0,") && !stdout.contains("-0,"),
        "{stdout:.300}"
    );
    let out = solve("[fixed]\nreduced_volume = 0.9\nforce = -0.0\n", &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("force = 0 "), "{stdout}");
    assert!(!stdout.contains("-0"), "{stdout}");
}

#[test]
fn a_scene_that_cannot_be_reached_stagnates_within_a_few_iterations() {
    // 1043 iterations and 37 s before: the residual creeps at 1e-2 .. 4e-3.
    let work = tempfile::tempdir().unwrap();
    let cfg = config(
        work.path(),
        "stuck.toml",
        "[fixed]\nreduced_volume = 0.9999999999\nforce = 5\n[shape]\nsymmetry = \"none\"\n[solver]\nsegments = 64\nmax_iterations = 2000\n",
    );
    let out = spindle(&["solve", cfg.to_str().unwrap(), "--json"], work.path());
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let v: Value = serde_json::from_slice(&out.stdout).expect("a JSON summary");
    assert_eq!(v["stop"], "stagnated");
    assert!(
        v["iterations"].as_u64().unwrap() <= 24,
        "{}",
        v["iterations"]
    );
    assert!(
        stderr(&out).contains("the residual stagnated"),
        "{}",
        stderr(&out)
    );
    assert!(
        stderr(&out).contains("no solution near this start"),
        "{}",
        stderr(&out)
    );
}
