//! The file-system side of outputs: a set of files written into a directory as one unit, an
//! index that lists them, the lock that serialises writers, and bounded reads.
//!
//! # The guarantee
//!
//! A `--out` directory holds a **set**: data files (`contour.csv`, `shape.svg`, ...) and an
//! **index**, a JSON object (`summary.json`, `branch.json`, `report.json`) that lists every data
//! file with its size and SHA-256 and carries the set's `run_id`. [`write_set`]
//!
//! 1. takes the directory's lock (`.spindle.lock`, an advisory lock the system drops when its
//!    holder dies), so that two writers into one directory take turns;
//! 2. removes what an earlier, killed writer left (hidden temporaries `.*.spindle-tmp-*`);
//! 3. writes every file under a hidden temporary name, then renames the data files into place
//!    and the index last. A rename is atomic: every name holds a whole file at every moment.
//!
//! So a kill at any moment leaves the old set, the new set, or new data files beside the old
//! index, whose sizes and checksums then do not match; never a truncated file under a final
//! name. Readers ([`read_set`]) accept a directory only when its index parses and every file it
//! lists matches, so a mixed set is refused, never read. On an error (not a kill) the old
//! files are put back. Nothing but the set's own files, their hidden temporaries and the lock
//! is ever created or removed in the directory; the directories a run creates are removed again
//! only while they are empty.

use serde_json::{Value, json};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The most bytes spindle reads from any one input file (a config, an index, a contour):
/// 16 MiB, far above anything it writes (a contour of 128 segments is under 2 MiB).
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// Set by [`cancel_waits`].
static CANCELLED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Ends every wait for a directory's lock, now and later, with an error of kind
/// `Interrupted` (a signal handler's way to stop a write queued behind another run's).
pub fn cancel_waits() {
    CANCELLED.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// The lock file of an output directory.
pub const LOCK_NAME: &str = ".spindle.lock";

/// What marks a temporary name (`.<name>.spindle-tmp-<kind>-<tag>`).
const TEMP_MARK: &str = ".spindle-tmp-";

/// The name a write's journal is a temporary of.
const JOURNAL: &str = "set";

/// Reads at most [`MAX_INPUT_BYTES`] of `path`; a larger input (or an endless one, such as
/// `/dev/zero`) is an error of kind `FileTooLarge`, read no further.
pub fn read_capped(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    File::open(path)?
        .take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!(
                "larger than {} MiB, the most spindle reads from one file",
                MAX_INPUT_BYTES >> 20
            ),
        ));
    }
    Ok(bytes)
}

/// `path` without its `.` components and trailing separators (`nest/y/.` is `nest/y`), as
/// `mkdir -p` reads it; empty means the working directory.
pub fn normalized(path: &Path) -> PathBuf {
    let p: PathBuf = path.components().collect();
    if p.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        p
    }
}

/// Why outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The solve did not converge; nothing is written.
    #[error("the solve did not converge; no output written")]
    NotConverged,
    /// The output path exists and is not a directory.
    #[error("cannot write into {0}: it exists and is not a directory; choose another --out path")]
    NotADirectory(PathBuf),
    /// The output path is a symbolic link to nothing.
    #[error(
        "cannot write into {0}: it is a symbolic link to a missing target; remove the link or create its target"
    )]
    DanglingLink(PathBuf),
    /// A directory is where an output file should go.
    #[error(
        "cannot write {0}: a directory of that name is in the way; remove it or choose another --out path"
    )]
    InTheWay(PathBuf),
    /// A file system error.
    #[error("cannot write {path}: {error}")]
    Io {
        /// The path being written.
        path: PathBuf,
        /// The I/O error (in the message, so that no chain repeats it).
        error: std::io::Error,
    },
    /// The write stopped at an injected failure point, as if the process had been killed
    /// there (tests of the guarantee only).
    #[error("stopped at failure point {0}")]
    Killed(usize),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError {
    let path = path.to_path_buf();
    move |error| OutputError::Io { path, error }
}

/// Makes sure [`write_set`] can put the files `names` into `dir`: creates it if missing (as
/// `mkdir -p` would), refuses a path that is a file, a dangling link, or a directory that holds
/// a directory under an output file's name, and checks that a file can be created in it. The
/// CLI calls it before solving, so a bad `--out` costs no solve. Returns what it created, for
/// [`Prepared::undo`].
pub fn prepare(dir: &Path, names: &[&str]) -> Result<Prepared, OutputError> {
    let dir = normalized(dir);
    if dir.symlink_metadata().is_ok() && !dir.exists() {
        return Err(OutputError::DanglingLink(dir));
    }
    if dir.exists() && !dir.is_dir() {
        return Err(OutputError::NotADirectory(dir));
    }
    // The directories create_dir_all is about to make, innermost first.
    let created: Vec<PathBuf> = dir
        .ancestors()
        .take_while(|a| !a.as_os_str().is_empty() && a.symlink_metadata().is_err())
        .map(Path::to_path_buf)
        .collect();
    let prepared = Prepared { created };
    if let Err(e) = std::fs::create_dir_all(&dir) {
        prepared.undo();
        return Err(io(&dir)(e));
    }
    for name in names {
        let target = dir.join(name);
        if target.is_dir() {
            prepared.undo();
            return Err(OutputError::InTheWay(target));
        }
    }
    let probe = temporary(&dir, "writable", "probe", &tag());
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
            return Err(io(&dir)(e));
        }
    }
    Ok(prepared)
}

/// The directories [`prepare`] created.
#[derive(Clone, Debug, Default)]
#[must_use = "undo it when nothing is written"]
pub struct Prepared {
    /// Innermost first.
    created: Vec<PathBuf>,
}

impl Prepared {
    /// Removes the directories `prepare` created, innermost first, while they are empty:
    /// never anything that was there before, never a file, never a directory another run has
    /// put something into since. The innermost one is removed under its lock, so a writer
    /// that is about to fill it waits, then makes it again.
    pub fn undo(&self) {
        for d in &self.created {
            if d.symlink_metadata().is_err() {
                continue; // never made (creation stopped short of it), or gone already
            }
            if !remove_if_empty(d) {
                break;
            }
        }
    }
}

/// Removes the directory `dir` if it holds nothing (or only a lock no one holds); whether it
/// is gone.
fn remove_if_empty(dir: &Path) -> bool {
    let only_lock = |dir: &Path| {
        std::fs::read_dir(dir).is_ok_and(|entries| {
            entries
                .filter_map(Result::ok)
                .all(|e| e.file_name() == LOCK_NAME)
        })
    };
    if !only_lock(dir) {
        return false;
    }
    match DirLock::try_acquire(dir) {
        Some(lock) if only_lock(dir) => {
            lock.release();
            std::fs::remove_dir(dir).is_ok()
        }
        Some(lock) => {
            lock.release();
            false
        }
        // Someone holds it: they are writing here.
        None => false,
    }
}

/// The advisory lock on an output directory, held while a set is written.
pub struct DirLock {
    file: File,
    path: PathBuf,
}

impl DirLock {
    /// Waits for the lock of `dir` (creating `dir` and the lock file if missing), polling so
    /// that [`cancel_waits`] can end the wait.
    pub fn acquire(dir: &Path) -> std::io::Result<Self> {
        let mut missing = 0;
        loop {
            std::fs::create_dir_all(dir)?;
            let (file, path) = match Self::open(dir) {
                Ok(opened) => opened,
                // Another run removed the (empty) directory between the two calls: again.
                Err(e) if e.kind() == std::io::ErrorKind::NotFound && missing < 8 => {
                    missing += 1;
                    continue;
                }
                Err(e) => return Err(e),
            };
            loop {
                match file.try_lock() {
                    Ok(()) => break,
                    Err(std::fs::TryLockError::WouldBlock) => {
                        if CANCELLED.load(std::sync::atomic::Ordering::SeqCst) {
                            return Err(std::io::Error::new(
                                std::io::ErrorKind::Interrupted,
                                "stopped while waiting for another run to finish writing here",
                            ));
                        }
                        std::thread::sleep(std::time::Duration::from_millis(5));
                    }
                    Err(std::fs::TryLockError::Error(e)) => return Err(e),
                }
            }
            if let Some(lock) = Self::still_linked(file, path) {
                return Ok(lock);
            }
            // The lock file was removed while we waited (its holder cleaned up): again.
        }
    }

    /// The lock of `dir` if no one holds it.
    fn try_acquire(dir: &Path) -> Option<Self> {
        let (file, path) = Self::open(dir).ok()?;
        file.try_lock().ok()?;
        Self::still_linked(file, path)
    }

    fn open(dir: &Path) -> std::io::Result<(File, PathBuf)> {
        let path = dir.join(LOCK_NAME);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)?;
        Ok((file, path))
    }

    /// The lock, if the locked file is still the one at `path` (a holder removes the lock file
    /// before it lets go, and a waiter then holds a lock on a file no one else can see).
    fn still_linked(file: File, path: PathBuf) -> Option<Self> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let held = file.metadata().ok()?;
            let now = path.metadata().ok()?;
            if (held.dev(), held.ino()) != (now.dev(), now.ino()) {
                return None;
            }
        }
        Some(Self { file, path })
    }

    /// Lets go as a killed holder does: the lock file stays (the next writer takes it over).
    fn abandon(self) {
        drop(self.file);
    }

    /// Removes the lock file, then lets go.
    pub fn release(self) {
        #[cfg(unix)]
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// A temporary name for `name` (which may sit in a subdirectory of `dir`): hidden, marked,
/// and unique to this write.
fn temporary(dir: &Path, name: &str, kind: &str, tag: &str) -> PathBuf {
    let path = dir.join(name);
    let file = path
        .file_name()
        .map_or_else(|| name.to_string(), |f| f.to_string_lossy().into_owned());
    path.with_file_name(format!(".{file}{TEMP_MARK}{kind}-{tag}"))
}

/// Process id and a per-process counter: concurrent writes never share a temporary name.
fn tag() -> String {
    static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    format!("{}-{n}", std::process::id())
}

/// A new run id: 16 hex digits from the clock, the process and a randomly keyed hash.
pub fn run_id() -> String {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    h.write_u128(nanos);
    h.write_u32(std::process::id());
    h.write(tag().as_bytes());
    format!("{:016x}", h.finish())
}

/// The hex SHA-256 of `bytes`.
pub fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// What the index records of one data file.
fn entry(name: &str, text: &str) -> Value {
    let mut e = json!({ "bytes": text.len(), "sha256": sha256(text.as_bytes()) });
    if name.ends_with(".csv") {
        e["rows"] = json!(text.lines().count().saturating_sub(1));
    }
    e
}

/// A set of files to write into one directory: the data files (names relative to it, in
/// subdirectories too) and the index, a JSON object to which [`write_set`] adds `run_id` and
/// `files` (each data file's `bytes`, `sha256` and, for a CSV, its data `rows`).
#[derive(Clone, Debug)]
pub struct FileSet {
    /// `(name, text)` of every data file.
    pub files: Vec<(String, String)>,
    /// The index's name.
    pub index: String,
    /// The index's content, an object.
    pub object: Value,
    /// The set's run id, if it is to be this one (a set that must come out byte for byte the
    /// same each time, such as a map's, derives it from its content); else a new one.
    pub run_id: Option<String>,
}

impl FileSet {
    /// Every name the set writes, the index last.
    pub fn names(&self) -> Vec<&str> {
        self.files
            .iter()
            .map(|(n, _)| n.as_str())
            .chain([self.index.as_str()])
            .collect()
    }

    /// The index text with the run id and the manifest of the data files.
    fn index_text(&self, run_id: &str) -> String {
        let mut object = self.object.clone();
        let files: serde_json::Map<String, Value> = self
            .files
            .iter()
            .map(|(n, t)| (n.clone(), entry(n, t)))
            .collect();
        if let Some(map) = object.as_object_mut() {
            map.insert("run_id".into(), json!(run_id));
            map.insert("files".into(), Value::Object(files));
        }
        serde_json::to_string_pretty(&object).expect("serialisable") + "\n"
    }
}

/// Writes `set` into `dir` (created if missing) as one unit; see the module's guarantee.
pub fn write_set(dir: &Path, set: &FileSet) -> Result<(), OutputError> {
    write_set_until(dir, set, None)
}

/// [`write_set`], stopped dead before its file operation number `kill` (counting from 0):
/// what a kill at that moment leaves, for tests of the guarantee.
#[doc(hidden)]
pub fn write_set_killed_at(dir: &Path, set: &FileSet, kill: usize) -> Result<(), OutputError> {
    write_set_until(dir, set, Some(kill))
}

fn write_set_until(dir: &Path, set: &FileSet, kill: Option<usize>) -> Result<(), OutputError> {
    let dir = normalized(dir);
    let prepared = prepare(&dir, &set.names())?;
    let mut tx = Transaction::new(&dir, kill);
    tx.step()?;
    let lock = DirLock::acquire(&dir).map_err(io(&dir))?;
    let result = tx.run(set);
    match result {
        Ok(()) => {
            lock.release();
            Ok(())
        }
        Err(OutputError::Killed(k)) => {
            // Dead: the lock goes as with the process, nothing is cleaned up.
            lock.abandon();
            Err(OutputError::Killed(k))
        }
        Err(e) => {
            tx.roll_back();
            lock.release();
            prepared.undo();
            Err(e)
        }
    }
}

/// The file operations of one [`write_set`], undone on failure.
struct Transaction {
    dir: PathBuf,
    tag: String,
    /// The failure point, if one is injected.
    kill: Option<usize>,
    /// File operations so far.
    steps: usize,
    /// `(temporary, target)` of every staged file, the index last.
    staged: Vec<(PathBuf, PathBuf)>,
    /// `(target, backup)` of every existing target kept aside.
    backups: Vec<(PathBuf, PathBuf)>,
    /// Targets already replaced by their staged file.
    placed: Vec<PathBuf>,
    /// Subdirectories this write created, innermost first.
    made: Vec<PathBuf>,
    /// The journal, once written.
    staged_journal: Option<PathBuf>,
}

impl Transaction {
    /// A write into `dir` that has done nothing yet, stopped dead at `kill` if given.
    fn new(dir: &Path, kill: Option<usize>) -> Self {
        Self {
            dir: dir.to_path_buf(),
            tag: tag(),
            kill,
            steps: 0,
            staged: Vec::new(),
            backups: Vec::new(),
            placed: Vec::new(),
            made: Vec::new(),
            staged_journal: None,
        }
    }

    /// Counts a file operation, and stops dead at the injected failure point.
    fn step(&mut self) -> Result<(), OutputError> {
        let k = self.steps;
        self.steps += 1;
        match self.kill {
            Some(kill) if kill == k => Err(OutputError::Killed(k)),
            _ => Ok(()),
        }
    }

    fn run(&mut self, set: &FileSet) -> Result<(), OutputError> {
        let run_id = set.run_id.clone().unwrap_or_else(run_id);
        let index = set.index_text(&run_id);
        let files: Vec<(&str, &str)> = set
            .files
            .iter()
            .map(|(n, t)| (n.as_str(), t.as_str()))
            .chain([(set.index.as_str(), index.as_str())])
            .collect();
        // Where the files go: the directory and its subdirectories, made as needed.
        let mut places = vec![self.dir.clone()];
        for (name, _) in &files {
            let parent = self.dir.join(name).parent().map(Path::to_path_buf);
            if let Some(p) = parent.filter(|p| !places.contains(p)) {
                places.push(p);
            }
        }
        for place in places.clone().iter().skip(1) {
            let missing: Vec<PathBuf> = place
                .ancestors()
                .take_while(|a| *a != self.dir && a.symlink_metadata().is_err())
                .map(Path::to_path_buf)
                .collect();
            if !missing.is_empty() {
                self.step()?;
                std::fs::create_dir_all(place).map_err(io(place))?;
                self.made.splice(0..0, missing);
            }
        }
        // What killed writers left: the files a write placed before it died without its index
        // (its journal lists them), then every temporary.
        for orphan in self.orphans(&set.index) {
            self.step()?;
            let _ = std::fs::remove_file(orphan);
        }
        // Every subdirectory too: an earlier set may have had one this set does not write into.
        let mut swept = places.clone();
        if let Ok(entries) = std::fs::read_dir(&self.dir) {
            swept.extend(
                entries
                    .filter_map(Result::ok)
                    .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
                    .map(|e| e.path())
                    .filter(|p| !places.contains(p)),
            );
        }
        for place in &swept {
            let leftovers: Vec<PathBuf> = std::fs::read_dir(place)
                .map_err(io(place))?
                .filter_map(Result::ok)
                .filter(|e| e.file_name().to_string_lossy().contains(TEMP_MARK))
                .map(|e| e.path())
                .collect();
            for path in leftovers {
                self.step()?;
                let _ = std::fs::remove_file(path);
            }
        }
        let stale = self.stale(set);
        for (name, text) in &files {
            let tmp = temporary(&self.dir, name, "partial", &self.tag);
            let target = self.dir.join(name);
            self.step()?;
            self.staged.push((tmp.clone(), target.clone()));
            std::fs::write(&tmp, text).map_err(io(&target))?;
        }
        // The journal: what this write is about to place and to remove, for the next writer to
        // finish if this one dies part-way.
        let journal = temporary(&self.dir, JOURNAL, "journal", &self.tag);
        self.step()?;
        let place: Vec<&str> = files.iter().map(|(n, _)| *n).collect();
        let remove: Vec<String> = stale
            .iter()
            .filter_map(|p| p.strip_prefix(&self.dir).ok())
            .map(|p| p.to_string_lossy().into_owned())
            .collect();
        let text = json!({ "run_id": run_id, "place": place, "remove": remove }).to_string();
        std::fs::write(&journal, text).map_err(io(&journal))?;
        self.staged_journal = Some(journal.clone());
        self.commit()?;
        // Files the old index listed that this set does not have: no index lists them now.
        for path in stale {
            self.step()?;
            let _ = std::fs::remove_file(path);
        }
        self.step()?;
        let _ = std::fs::remove_file(journal);
        self.staged_journal = None;
        self.step()
    }

    /// The files that writes which died part-way (their journals are left) placed or meant to
    /// remove, and that neither this write's index nor the dead write's own index (the last
    /// file its journal places: `summary.json` of a killed `solve` beside a `branch`) lists.
    /// A dead write whose index was placed finished its set: of it, only the stale files it
    /// meant to remove are removed.
    fn orphans(&self, index: &str) -> Vec<PathBuf> {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return Vec::new();
        };
        let listed_by = |index: &str| -> Vec<String> {
            read_capped(&self.dir.join(index))
                .ok()
                .and_then(|b| serde_json::from_slice::<Value>(&b).ok())
                .and_then(|v| v.get("files").and_then(Value::as_object).cloned())
                .map(|m| m.keys().cloned().collect())
                .unwrap_or_default()
        };
        let listed = listed_by(index);
        let journal_prefix = format!(".{JOURNAL}{TEMP_MARK}journal-");
        let mut orphans = Vec::new();
        for e in entries.filter_map(Result::ok) {
            if !e.file_name().to_string_lossy().starts_with(&journal_prefix) {
                continue;
            }
            let journal: Value = read_capped(&e.path())
                .ok()
                .and_then(|b| serde_json::from_slice(&b).ok())
                .unwrap_or_default();
            let names_in = |keys: &[&str]| -> Vec<String> {
                keys.iter()
                    .filter_map(|k| journal.get(*k).and_then(Value::as_array))
                    .flatten()
                    .filter_map(|n| n.as_str().map(str::to_string))
                    .collect()
            };
            let own_index = journal
                .get("place")
                .and_then(Value::as_array)
                .and_then(|p| p.last())
                .and_then(Value::as_str)
                .filter(|n| is_plain(n))
                .unwrap_or(index)
                .to_string();
            let own_id = journal.get("run_id").and_then(Value::as_str);
            let finished = read_capped(&self.dir.join(&own_index))
                .ok()
                .and_then(|b| serde_json::from_slice::<Value>(&b).ok())
                .is_some_and(|v| {
                    own_id.is_some() && v.get("run_id").and_then(Value::as_str) == own_id
                });
            // A finished set keeps what it placed; what it meant to remove (the stale files of
            // the set before it) goes either way.
            let names = if finished {
                names_in(&["remove"])
            } else {
                names_in(&["place", "remove"])
            };
            let own_listed = listed_by(&own_index);
            orphans.extend(
                names
                    .into_iter()
                    .filter(|n| {
                        n != index
                            && *n != own_index
                            && !listed.contains(n)
                            && !own_listed.contains(n)
                            && is_plain(n)
                    })
                    .map(|n| self.dir.join(n))
                    .filter(|p| p.is_file()),
            );
        }
        orphans
    }

    /// The data files the directory's current index lists that `set` does not write (the
    /// contours of an earlier, longer branch), if that index is one spindle wrote.
    fn stale(&self, set: &FileSet) -> Vec<PathBuf> {
        let Ok(bytes) = read_capped(&self.dir.join(&set.index)) else {
            return Vec::new();
        };
        let Ok(old) = serde_json::from_slice::<Value>(&bytes) else {
            return Vec::new();
        };
        let names = set.names();
        old.get("files")
            .and_then(Value::as_object)
            .map(|listed| {
                listed
                    .keys()
                    .filter(|n| !names.contains(&n.as_str()) && is_plain(n))
                    .map(|n| self.dir.join(n))
                    .filter(|p| p.is_file())
                    .collect()
            })
            .unwrap_or_default()
    }

    fn commit(&mut self) -> Result<(), OutputError> {
        let staged = self.staged.clone();
        // Keep each old target under a second name (a hard link, or a copy where links are
        // not supported); the target itself stays in place until a rename replaces it, so
        // at every moment both names hold a whole file.
        for (_, target) in &staged {
            if target.symlink_metadata().is_ok() {
                let name = target.file_name().expect("a file name").to_string_lossy();
                let backup = temporary(
                    target.parent().expect("in the directory"),
                    &name,
                    "old",
                    &self.tag,
                );
                self.step()?;
                std::fs::hard_link(target, &backup)
                    .or_else(|_| std::fs::copy(target, &backup).map(|_| ()))
                    .map_err(|e| {
                        let _ = std::fs::remove_file(&backup);
                        io(target)(e)
                    })?;
                self.backups.push((target.clone(), backup));
            }
        }
        // The data files, then the index: the rename of the index is the commit.
        for (tmp, target) in &staged {
            self.step()?;
            std::fs::rename(tmp, target).map_err(io(target))?;
            self.placed.push(target.clone());
        }
        let backups = std::mem::take(&mut self.backups);
        for (_, backup) in &backups {
            self.step()?;
            let _ = std::fs::remove_file(backup);
        }
        Ok(())
    }

    /// Puts the old targets back over the new ones (or removes a new one that had no old
    /// one), removes every staged and backup file, and the subdirectories this write made.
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
        if let Some(journal) = self.staged_journal.take() {
            let _ = std::fs::remove_file(journal);
        }
        for d in self.made.drain(..) {
            let _ = std::fs::remove_dir(d);
        }
    }
}

/// Whether `name` is a plain relative path (no `..`, no root), inside the directory.
fn is_plain(name: &str) -> bool {
    Path::new(name)
        .components()
        .all(|c| matches!(c, std::path::Component::Normal(_)))
}

/// Why a set could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// A file could not be read.
    #[error("cannot read {path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message, so that no chain repeats it).
        error: std::io::Error,
    },
    /// A file is not what spindle writes.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A data file is not the one its index lists.
    #[error(
        "{path} does not belong to {index} (its {what} differs from what the index records): the run that wrote them was stopped part-way, or another program changed the directory; write it again"
    )]
    Mismatch {
        /// The data file.
        path: PathBuf,
        /// The index.
        index: PathBuf,
        /// `size` or `SHA-256`.
        what: &'static str,
    },
}

/// A set read back and checked: its index, and the bytes of each data file it lists.
#[derive(Clone, Debug)]
pub struct ReadSet {
    /// The index object.
    pub index: Value,
    /// Each listed data file's bytes, by name.
    pub files: BTreeMap<String, Vec<u8>>,
}

/// Reads the set of `dir` whose index is `index`: the index, then every data file it lists,
/// each checked against its recorded size and SHA-256 (so a set mixed from two runs, or a
/// file changed since, is refused). Each file is read once, at most [`MAX_INPUT_BYTES`].
pub fn read_set(dir: &Path, index: &str) -> Result<ReadSet, ReadError> {
    let index_path = dir.join(index);
    // Only regular files (after links): a FIFO would block, a device need not end.
    let read = |path: &Path| {
        let regular = std::fs::metadata(path).and_then(|m| {
            if m.is_file() {
                Ok(())
            } else {
                Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    "not a regular file (a device, a pipe or a directory)",
                ))
            }
        });
        regular
            .and_then(|()| read_capped(path))
            .map_err(|error| ReadError::Io {
                path: path.to_path_buf(),
                error,
            })
    };
    let bad = |message: String| ReadError::Format {
        path: index_path.clone(),
        message,
    };
    let value: Value =
        serde_json::from_slice(&read(&index_path)?).map_err(|e| bad(format!("not JSON: {e}")))?;
    let listed = value
        .get("files")
        .and_then(Value::as_object)
        .filter(|_| value.get("run_id").is_some_and(Value::is_string))
        .ok_or_else(|| {
            bad("no \"run_id\" and \"files\": not the index of a set spindle wrote (an older spindle's? write it again)".into())
        })?;
    let mut files = BTreeMap::new();
    for (name, entry) in listed {
        let path = dir.join(name);
        if !is_plain(name) {
            return Err(bad(format!("lists a file outside the directory: {name:?}")));
        }
        let bytes = read(&path)?;
        let mismatch = |what| ReadError::Mismatch {
            path: path.clone(),
            index: index_path.clone(),
            what,
        };
        if entry.get("bytes").and_then(Value::as_u64) != Some(bytes.len() as u64) {
            return Err(mismatch("size"));
        }
        if entry.get("sha256").and_then(Value::as_str) != Some(sha256(&bytes).as_str()) {
            return Err(mismatch("SHA-256"));
        }
        files.insert(name.clone(), bytes);
    }
    Ok(ReadSet {
        index: value,
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names in `dir`, sorted, hidden ones too.
    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .expect("readable")
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// A set of two data files (one in a subdirectory) whose every byte says `tag`.
    fn set(tag: &str, contours: usize) -> FileSet {
        let mut files = vec![("data.csv".to_string(), format!("x,y\n{tag},{tag}\n"))];
        for i in 0..contours {
            files.push((format!("contours/{i}.csv"), format!("c\n{tag}-{i}\n")));
        }
        FileSet {
            run_id: None,
            files,
            index: "index.json".to_string(),
            object: json!({ "tag": tag }),
        }
    }

    /// The tag of the set `dir` holds, if a reader accepts it; the files it read must all
    /// carry that tag.
    fn accepted(dir: &Path) -> Option<String> {
        let read = read_set(dir, "index.json").ok()?;
        let tag = read.index["tag"].as_str().expect("a tag").to_string();
        for (name, bytes) in &read.files {
            let text = String::from_utf8(bytes.clone()).unwrap();
            assert!(text.contains(&tag), "{name} of another set: {text}");
        }
        Some(tag)
    }

    fn temporaries(dir: &Path) -> Vec<String> {
        let mut found: Vec<String> = entries(dir)
            .into_iter()
            .filter(|n| n.contains(TEMP_MARK))
            .collect();
        if dir.join("contours").is_dir() {
            found.extend(
                entries(&dir.join("contours"))
                    .into_iter()
                    .filter(|n| n.contains(TEMP_MARK)),
            );
        }
        found
    }

    #[test]
    fn a_kill_at_any_moment_leaves_the_old_set_the_new_set_or_nothing_a_reader_accepts() {
        // For every file operation of a write, from an empty directory and over an earlier
        // set: stop dead there, read, then write again and read.
        for earlier in [false, true] {
            let mut k = 0;
            loop {
                let tmp = tempfile::tempdir().expect("a temporary directory");
                let dir = tmp.path().join("out");
                if earlier {
                    write_set(&dir, &set("old", 3)).unwrap();
                }
                let killed = write_set_killed_at(&dir, &set("new", 2), k);
                let seen = accepted(&dir);
                match &killed {
                    Err(OutputError::Killed(at)) => {
                        assert_eq!(*at, k);
                        let allowed: &[&str] = if earlier { &["old", "new"] } else { &["new"] };
                        if let Some(tag) = &seen {
                            assert!(allowed.contains(&tag.as_str()), "kill at {k}: {tag}");
                        }
                    }
                    Ok(()) => assert_eq!(seen.as_deref(), Some("new")),
                    Err(e) => panic!("kill at {k}: {e}"),
                }
                // The next write takes over the lock and cleans up after the dead one.
                write_set(&dir, &set("next", 1)).unwrap();
                assert_eq!(accepted(&dir).as_deref(), Some("next"), "after kill at {k}");
                assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
                assert!(!dir.join(LOCK_NAME).exists());
                // Only the files of the set are left (the stale contours are gone).
                assert_eq!(entries(&dir), ["contours", "data.csv", "index.json"]);
                assert_eq!(entries(&dir.join("contours")), ["0.csv"]);
                if killed.is_ok() {
                    assert!(k > 10, "the write has more steps than {k}");
                    break;
                }
                k += 1;
            }
        }
    }

    #[test]
    fn a_failed_commit_restores_the_old_files() {
        // An earlier set is in place; the second staged file vanishes before its rename, so
        // the commit fails half-way: the first new file must be taken out again and the old
        // files restored, with no temporary or backup file left.
        let tmp = tempfile::tempdir().expect("a temporary directory");
        std::fs::write(tmp.path().join("a.csv"), "old a").unwrap();
        std::fs::write(tmp.path().join("b.json"), "old b").unwrap();
        let mut tx = Transaction::new(tmp.path(), None);
        let first = temporary(tmp.path(), "a.csv", "partial", &tx.tag);
        std::fs::write(&first, "new a").unwrap();
        tx.staged.push((first, tmp.path().join("a.csv")));
        let missing = temporary(tmp.path(), "b.json", "partial", &tx.tag);
        tx.staged.push((missing, tmp.path().join("b.json")));
        assert!(tx.commit().is_err(), "the second rename fails");
        tx.roll_back();
        assert_eq!(entries(tmp.path()), ["a.csv", "b.json"]);
        let read = |name: &str| std::fs::read_to_string(tmp.path().join(name)).unwrap();
        assert_eq!(read("a.csv"), "old a");
        assert_eq!(read("b.json"), "old b");
    }

    #[test]
    fn concurrent_writers_take_turns_and_every_read_is_one_whole_set() {
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let dir = tmp.path().join("out");
        std::thread::scope(|scope| {
            for w in 0..3 {
                let dir = dir.clone();
                scope.spawn(move || {
                    for i in 0..20 {
                        let name = format!("w{w}-{i}");
                        write_set(&dir, &set(&name, 1 + (i % 3))).unwrap();
                    }
                });
            }
            let dir = dir.clone();
            scope.spawn(move || {
                // A reader alongside: it may be refused, never handed a mixed set.
                for _ in 0..200 {
                    let _ = accepted(&dir);
                }
            });
        });
        assert!(accepted(&dir).is_some());
        assert!(temporaries(&dir).is_empty());
        assert!(!dir.join(LOCK_NAME).exists());
    }

    #[test]
    fn prepare_undoes_exactly_what_it_created() {
        let tmp = tempfile::tempdir().expect("a temporary directory");
        std::fs::create_dir(tmp.path().join("kept")).unwrap();
        let prepared = prepare(&tmp.path().join("kept/a/b/c"), &["x"]).unwrap();
        assert!(tmp.path().join("kept/a/b/c").is_dir());
        prepared.undo();
        // a, b and c are gone; kept, which was there before, is not.
        assert_eq!(entries(tmp.path()), ["kept"]);
        assert!(entries(&tmp.path().join("kept")).is_empty());
        // A directory that already existed is never removed.
        prepare(&tmp.path().join("kept"), &["x"]).unwrap().undo();
        assert_eq!(entries(tmp.path()), ["kept"]);
        // Nor one another run has put something into since.
        let prepared = prepare(&tmp.path().join("kept/d"), &["x"]).unwrap();
        std::fs::write(tmp.path().join("kept/d/theirs"), "").unwrap();
        prepared.undo();
        assert_eq!(entries(&tmp.path().join("kept/d")), ["theirs"]);
    }

    #[test]
    fn a_path_that_cannot_be_made_leaves_nothing_behind() {
        // The last component is too long for the file system: a and b, made on the way, are
        // removed again.
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let long = "n".repeat(300);
        let dir = tmp.path().join("a/b").join(&long);
        assert!(matches!(prepare(&dir, &["x"]), Err(OutputError::Io { .. })));
        assert!(entries(tmp.path()).is_empty(), "{:?}", entries(tmp.path()));
    }

    #[test]
    fn dots_in_the_path_are_read_as_mkdir_p_reads_them() {
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let kept = prepare(&tmp.path().join("nest/y/."), &["x"]).unwrap();
        assert!(tmp.path().join("nest/y").is_dir());
        drop(kept);
        assert_eq!(normalized(Path::new("nest/y/.")), PathBuf::from("nest/y"));
        assert_eq!(normalized(Path::new("./")), PathBuf::from("."));
    }

    #[cfg(unix)]
    #[test]
    fn a_dangling_link_is_named_as_such() {
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let link = tmp.path().join("out");
        std::os::unix::fs::symlink(tmp.path().join("missing"), &link).unwrap();
        let e = prepare(&link, &["x"]).unwrap_err();
        assert!(matches!(e, OutputError::DanglingLink(_)), "{e}");
        assert!(e.to_string().contains("symbolic link to a missing target"));
    }

    #[test]
    fn a_directory_being_written_is_not_removed_by_a_failing_run() {
        // A run that made the directory fails while another holds the directory's lock (it
        // is writing there): the directory stays.
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let dir = tmp.path().join("out");
        let prepared = prepare(&dir, &["x"]).unwrap();
        let lock = DirLock::acquire(&dir).unwrap();
        prepared.undo();
        assert!(dir.is_dir(), "removed under another run's lock");
        lock.release();
        prepared.undo();
        assert!(!dir.exists());
    }

    #[test]
    fn reads_are_capped() {
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let big = tmp.path().join("big");
        let f = File::create(&big).unwrap();
        f.set_len(MAX_INPUT_BYTES + 1).unwrap();
        let e = read_capped(&big).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::FileTooLarge);
        f.set_len(MAX_INPUT_BYTES).unwrap();
        assert_eq!(read_capped(&big).unwrap().len() as u64, MAX_INPUT_BYTES);
        #[cfg(unix)]
        assert!(read_capped(Path::new("/dev/zero")).is_err());
    }

    /// A set of another kind (another index, other data files), as `solve` is to `branch`.
    fn other(tag: &str) -> FileSet {
        FileSet {
            run_id: None,
            files: vec![("shape.csv".to_string(), format!("s\n{tag}\n"))],
            index: "summary.json".to_string(),
            object: json!({ "tag": tag }),
        }
    }

    #[test]
    fn a_dead_writer_of_another_kind_never_costs_a_finished_set_its_files() {
        for killed_at in [None, Some(usize::MAX)] {
            let tmp = tempfile::tempdir().expect("a temporary directory");
            let dir = tmp.path().join("out");
            // A finished set of the other kind whose journal was left (killed just after its
            // commit), or a journal naming it from a write that never placed anything.
            write_set(&dir, &other("solve")).unwrap();
            let journal = match killed_at {
                None => {
                    json!({ "run_id": read_set(&dir, "summary.json").unwrap().index["run_id"], "place": ["shape.csv", "summary.json"], "remove": [] })
                }
                Some(_) => {
                    json!({ "run_id": "dead", "place": ["shape.csv", "summary.json"], "remove": [] })
                }
            };
            std::fs::write(
                dir.join(format!(".{JOURNAL}{TEMP_MARK}journal-1-0")),
                journal.to_string(),
            )
            .unwrap();
            write_set(&dir, &set("branch", 1)).unwrap();
            // Both sets read whole; the journal is gone.
            assert_eq!(accepted(&dir).as_deref(), Some("branch"));
            let solve = read_set(&dir, "summary.json").expect("the other set, whole");
            assert_eq!(solve.index["tag"], "solve");
            assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
        }
    }

    #[test]
    fn temporaries_are_cleaned_in_subdirectories_the_new_set_does_not_use() {
        let tmp = tempfile::tempdir().expect("a temporary directory");
        let dir = tmp.path().join("out");
        write_set(&dir, &set("old", 2)).unwrap();
        let left = [
            ".3.csv.spindle-tmp-partial-1-0",
            ".5.csv.spindle-tmp-old-1-0",
        ];
        for name in left {
            std::fs::write(dir.join("contours").join(name), "x").unwrap();
        }
        // The new set has no contours: the old ones go (stale), and so do the temporaries.
        write_set(&dir, &set("new", 0)).unwrap();
        assert_eq!(accepted(&dir).as_deref(), Some("new"));
        assert!(
            entries(&dir.join("contours")).is_empty(),
            "{:?}",
            entries(&dir.join("contours"))
        );
    }
}
