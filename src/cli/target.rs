//! Output targets: every file or folder a subcommand writes (`run -o`,
//! `lmi -o`, `simulate --csv/--plot`) goes through here, so that nothing a
//! user has is lost and no output is ever half written.
//!
//! - A **folder target** is accepted only when it does not exist, is empty,
//!   or is a folder syncc wrote of the same kind: its marker file
//!   [`MARKER`] names the folder's schema and lists its files, and the
//!   folder holds nothing else. A file, a project folder or a report with
//!   extra files is refused (`sync::cli::target_*`) and left untouched.
//! - A **file target** may replace an existing regular file, except an input
//!   of the run or a `.sync` source. A device or FIFO (`/dev/null`,
//!   `/dev/stdout`) is written directly.
//! - Everything is first written (and `fsync`ed) into a **staging** entry
//!   beside the target, `.NAME.syncc-staging-PID-N`; only when it is
//!   complete does it replace the target: a file by `rename`, a folder by
//!   `renameat2(RENAME_EXCHANGE)` on Linux (one atomic step: the target is
//!   always the old or the new complete folder), then the old tree is
//!   removed. Elsewhere, or on a file system without the exchange, the
//!   fallback is two renames (target to `.NAME.syncc-old-PID-N`, staging to
//!   target), and a run killed between them is repaired by the next one.
//! - **Locks** (`flock`, advisory): the staging entry is locked by its
//!   writer for its whole life (the staging folder through its marker), so a
//!   stale one — its process is dead, whatever its PID says now — is one
//!   whose lock is free. Creating a staging entry and committing one happen
//!   under a short lock on the target's parent folder; under it syncc
//!   re-checks the target, repairs an interrupted fallback and removes stale
//!   staging entries of the same target. Concurrent runs on one target thus
//!   compute in parallel, commit one after the other (a later one waits,
//!   saying so), and the target ends as the complete output of the last.
//!   Without `flock` (not Unix, or a file system that refuses it) nothing
//!   is locked and stale entries are left alone.
//!
//! `rustix` gives `renameat2` and `flock` as safe functions; it is already
//! in the dependency tree (through `tempfile`), where `nix` would add a crate.

use super::error::{CliError, MAX_NAMED_ENTRIES};
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The marker file of every folder syncc writes: the folder's schema on the
/// first line, then the name of each file syncc wrote, one a line.
pub const MARKER: &str = ".syncc-report";

/// What a folder target holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FolderKind {
    /// The report of `syncc run` (schema [`super::run::REPORT_SCHEMA`]).
    Report,
    /// The SDPA files of `syncc lmi --format sdpa -o DIR`.
    Sdpa,
}

impl FolderKind {
    /// The schema written on the marker's first line.
    pub fn schema(self) -> &'static str {
        match self {
            FolderKind::Report => super::run::REPORT_SCHEMA,
            FolderKind::Sdpa => "syncc-sdpa/1",
        }
    }

    /// What the option expects, for messages.
    fn noun(self) -> &'static str {
        match self {
            FolderKind::Report => "a report folder",
            FolderKind::Sdpa => "a folder of SDPA files",
        }
    }

    /// Whether `name` is a file this kind of folder held before folders had
    /// a marker (syncc 0.1 wrote none).
    fn is_legacy_file(self, name: &str) -> bool {
        let sdpa = name
            .strip_suffix(".dat-s")
            .and_then(|stem| stem.rsplit_once(".stage"))
            .is_some_and(|(_, k)| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()));
        match self {
            FolderKind::Sdpa => sdpa,
            FolderKind::Report => {
                sdpa || [
                    "report.md",
                    "report.json",
                    "lmi.txt",
                    "lmi.json",
                    "sync-error.svg",
                    "trajectories.csv",
                    "timings.txt",
                ]
                .contains(&name)
            }
        }
    }
}

/// How a target is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shape {
    /// A folder, staged and swapped in.
    Folder(FolderKind),
    /// A regular file, staged and renamed over.
    File,
    /// An existing device, FIFO or socket, written directly.
    Stream,
}

/// A checked output path.
#[derive(Clone, Debug)]
pub struct Target {
    /// The path as the user gave it (for messages).
    shown: String,
    /// The absolute path, symbolic links resolved where it exists.
    path: PathBuf,
    shape: Shape,
}

/// What is at a folder target now.
enum FolderState {
    /// Nothing: the staging folder is renamed into place.
    Absent,
    /// An empty folder or one syncc wrote: it is swapped out and removed.
    Replaceable,
}

impl Target {
    /// A folder target, checked now (before any work) and again when the
    /// output is committed.
    pub fn folder(given: &str, kind: FolderKind) -> Result<Target, CliError> {
        let path = resolve(given)?;
        if let Ok(cwd) = std::env::current_dir() {
            if fs::symlink_metadata(&path).is_ok() && cwd.starts_with(&path) {
                return Err(CliError::TargetContainsCwd {
                    path: given.to_owned(),
                });
            }
        }
        let target = Target {
            shown: given.to_owned(),
            path,
            shape: Shape::Folder(kind),
        };
        target.folder_state(kind)?;
        Ok(target)
    }

    /// A file target; `inputs` are the files the run reads, which it may
    /// not replace.
    pub fn file<'a>(
        given: &str,
        inputs: impl IntoIterator<Item = &'a str>,
    ) -> Result<Target, CliError> {
        let path = resolve(given)?;
        let shape = match fs::metadata(&path) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => Shape::File,
            Err(e) => return Err(CliError::write(Path::new(given), &e)),
            Ok(m) if m.is_dir() => {
                return Err(CliError::TargetKind {
                    path: given.to_owned(),
                    found: "a folder",
                    expected: "a file",
                })
            }
            Ok(m) if m.is_file() => Shape::File,
            Ok(_) => Shape::Stream,
        };
        if shape == Shape::File && fs::symlink_metadata(&path).is_ok() {
            let is_input = inputs
                .into_iter()
                .any(|input| fs::canonicalize(input).is_ok_and(|p| p == path));
            if is_input {
                return Err(CliError::TargetIsSource {
                    path: given.to_owned(),
                    what: "an input of this run",
                });
            }
            if path.extension().is_some_and(|e| e == "sync") {
                return Err(CliError::TargetIsSource {
                    path: given.to_owned(),
                    what: "a `.sync` source file",
                });
            }
        }
        Ok(Target {
            shown: given.to_owned(),
            path,
            shape,
        })
    }

    /// The path as given.
    pub fn shown(&self) -> &str {
        &self.shown
    }

    /// Whether two targets are the same path.
    pub fn same_path(&self, other: &Target) -> bool {
        self.path == other.path
    }

    fn parent(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("/"))
    }

    fn name(&self) -> String {
        self.path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    fn write_error(&self, e: &io::Error) -> CliError {
        CliError::write(Path::new(&self.shown), e)
    }

    /// Checks what a folder target holds now.
    fn folder_state(&self, kind: FolderKind) -> Result<FolderState, CliError> {
        let metadata = match fs::symlink_metadata(&self.path) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(FolderState::Absent),
            Err(e) => return Err(self.write_error(&e)),
            Ok(m) => m,
        };
        if !metadata.is_dir() {
            return Err(CliError::TargetKind {
                path: self.shown.clone(),
                found: if metadata.is_file() {
                    "a file"
                } else {
                    "not a folder"
                },
                expected: kind.noun(),
            });
        }
        let entries = list(&self.path).map_err(|e| self.write_error(&e))?;
        if entries.is_empty() {
            return Ok(FolderState::Replaceable);
        }
        let marker = entries.iter().find(|e| e.name == MARKER && !e.is_dir);
        let listed = match marker {
            Some(_) => {
                let text = fs::read_to_string(self.path.join(MARKER)).unwrap_or_default();
                let mut lines = text.lines();
                let schema = lines.next().unwrap_or_default();
                if schema_kind(schema) != schema_kind(kind.schema())
                    || schema_kind(schema).is_empty()
                {
                    return Err(CliError::TargetKind {
                        path: self.shown.clone(),
                        found: "a folder syncc wrote for another purpose",
                        expected: kind.noun(),
                    });
                }
                let files: Vec<&str> = lines.collect();
                let extra: Vec<String> = entries
                    .iter()
                    .filter(|e| {
                        e.name != MARKER
                            && if e.is_dir {
                                !listed_folder(&self.path, &e.name, &files)
                            } else {
                                !files.contains(&e.name.as_str())
                            }
                    })
                    .map(Entry::shown)
                    .collect();
                if extra.is_empty() {
                    return Ok(FolderState::Replaceable);
                }
                Some(extra)
            }
            None => None,
        };
        if let Some(extra) = listed {
            let more = extra.len().saturating_sub(MAX_NAMED_ENTRIES);
            return Err(CliError::TargetModified {
                path: self.shown.clone(),
                extra: extra.into_iter().take(MAX_NAMED_ENTRIES).collect(),
                more,
            });
        }
        if is_legacy(&self.path, &entries, kind) {
            return Ok(FolderState::Replaceable);
        }
        Err(CliError::TargetOccupied {
            path: self.shown.clone(),
            found: entries
                .iter()
                .take(MAX_NAMED_ENTRIES)
                .map(Entry::shown)
                .collect(),
            more: entries.len().saturating_sub(MAX_NAMED_ENTRIES),
        })
    }

    /// Creates the target's parent folders and a locked staging folder
    /// beside the target; stale staging entries of the target are removed.
    pub fn stage_folder(&self) -> Result<FolderStaging, CliError> {
        let Shape::Folder(kind) = self.shape else {
            return Err(CliError::Internal {
                message: format!("`{}` is not a folder target", self.shown),
            });
        };
        let parent_lock = self.lock_parent()?;
        let dir = self.parent().join(staging_name(&self.name(), "staging"));
        let marker = fs::create_dir(&dir)
            .and_then(|()| File::create(dir.join(MARKER)))
            .map_err(|e| self.write_error(&e))?;
        let staging = FolderStaging {
            target: self.clone(),
            kind,
            dir,
            marker,
            files: Vec::new(),
            committed: false,
            schema: None,
            sealed: false,
        };
        // A file system without `flock` leaves it unlocked: then no other
        // run takes it for stale either (see `is_stale`).
        if let Ok(false) = sys::try_lock(&staging.marker) {
            return Err(CliError::Internal {
                message: "a fresh staging folder is locked by someone else".to_owned(),
            });
        }
        drop(parent_lock);
        Ok(staging)
    }

    /// A writer for a file target: a locked staging file beside it, or the
    /// device itself.
    pub fn stage_file(&self) -> Result<FileStaging, CliError> {
        match self.shape {
            Shape::Stream => {
                let file = fs::OpenOptions::new()
                    .write(true)
                    .open(&self.shown)
                    .map_err(|e| self.write_error(&e))?;
                Ok(FileStaging {
                    target: self.clone(),
                    staging: None,
                    out: StagedWriter::new(file, Path::new(&self.shown)),
                })
            }
            Shape::File => {
                let parent_lock = self.lock_parent()?;
                let path = self.parent().join(staging_name(&self.name(), "staging"));
                let file = File::create(&path).map_err(|e| self.write_error(&e))?;
                let locked = sys::try_lock(&file).unwrap_or(true);
                drop(parent_lock);
                let staging = FileStaging {
                    target: self.clone(),
                    out: StagedWriter::new(file, Path::new(&self.shown)),
                    staging: Some(path),
                };
                if !locked {
                    return Err(CliError::Internal {
                        message: "a fresh staging file is locked by someone else".to_owned(),
                    });
                }
                Ok(staging)
            }
            Shape::Folder(_) => Err(CliError::Internal {
                message: format!("`{}` is a folder target", self.shown),
            }),
        }
    }

    /// Creates the parent folders, locks the parent, repairs an interrupted
    /// fallback replacement and removes stale staging entries.
    fn lock_parent(&self) -> Result<ParentLock, CliError> {
        let parent = self.parent();
        fs::create_dir_all(parent).map_err(|e| CliError::write(parent, &e))?;
        let lock = ParentLock::acquire(parent)?;
        self.recover_and_clean();
        Ok(lock)
    }

    /// Under the parent lock: puts back a target that a killed fallback
    /// replacement left renamed away, then removes every other leftover.
    fn recover_and_clean(&self) {
        let prefix = format!(".{}.syncc-", self.name());
        let Ok(entries) = fs::read_dir(self.parent()) else {
            return;
        };
        let mut leftovers: Vec<(PathBuf, bool)> = entries
            .filter_map(Result::ok)
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                let rest = name.strip_prefix(&prefix)?.to_owned();
                Some((e.path(), rest.starts_with("old-")))
            })
            .collect();
        leftovers.sort();
        for (path, old) in leftovers {
            if old {
                if fs::symlink_metadata(&self.path).is_err()
                    && fs::rename(&path, &self.path).is_ok()
                {
                    continue;
                }
                remove_any(&path);
            } else if is_stale(&path) {
                remove_any(&path);
            }
        }
    }
}

/// Whether the folder `name` of `dir` holds files the marker lists
/// (`lmi/problem1.stage1.dat-s`) and nothing else.
fn listed_folder(dir: &Path, name: &str, files: &[&str]) -> bool {
    let prefix = format!("{name}/");
    let Ok(entries) = list(&dir.join(name)) else {
        return false;
    };
    files.iter().any(|f| f.starts_with(&prefix))
        && entries
            .iter()
            .all(|e| !e.is_dir && files.contains(&format!("{prefix}{}", e.name).as_str()))
}

/// The part of a schema before its version: `syncc-report` of
/// `syncc-report/1`.
fn schema_kind(schema: &str) -> &str {
    schema.split('/').next().unwrap_or_default()
}

/// One entry of a folder.
struct Entry {
    name: String,
    is_dir: bool,
}

impl Entry {
    /// The name, folders with a trailing `/`.
    fn shown(&self) -> String {
        if self.is_dir {
            format!("{}/", self.name)
        } else {
            self.name.clone()
        }
    }
}

/// The entries of a folder, sorted by name.
fn list(dir: &Path) -> io::Result<Vec<Entry>> {
    let mut entries = Vec::new();
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        entries.push(Entry {
            name: entry.file_name().to_string_lossy().into_owned(),
            is_dir: entry.file_type().is_ok_and(|t| t.is_dir()),
        });
    }
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(entries)
}

/// A folder of this kind written before folders had a marker: only the
/// files syncc writes, and for a report a `report.json` of the schema.
fn is_legacy(dir: &Path, entries: &[Entry], kind: FolderKind) -> bool {
    if !entries
        .iter()
        .all(|e| !e.is_dir && kind.is_legacy_file(&e.name))
    {
        return false;
    }
    match kind {
        FolderKind::Sdpa => true,
        FolderKind::Report => File::open(dir.join("report.json"))
            .ok()
            .and_then(|f| {
                serde_json::from_reader::<_, serde_json::Value>(io::BufReader::new(f)).ok()
            })
            .is_some_and(|v| {
                v["schema"]
                    .as_str()
                    .is_some_and(|s| schema_kind(s) == "syncc-report")
            }),
    }
}

/// The absolute path of `given`, symbolic links resolved where it exists.
fn resolve(given: &str) -> Result<PathBuf, CliError> {
    let unnamed = || CliError::TargetUnnamed {
        path: given.to_owned(),
    };
    let path = Path::new(given);
    let resolved = match fs::symlink_metadata(path) {
        Ok(_) => match fs::canonicalize(path) {
            Ok(p) => p,
            // A link the kernel resolves but no path names (`/dev/stdout`
            // on a pipe: `/proc/self/fd/1` -> `pipe:[...]`).
            Err(_) if fs::metadata(path).is_ok() => {
                std::path::absolute(path).map_err(|e| CliError::write(path, &e))?
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                return Err(CliError::TargetKind {
                    path: given.to_owned(),
                    found: "a broken symbolic link",
                    expected: "a path that exists or does not",
                })
            }
            Err(e) => return Err(CliError::write(path, &e)),
        },
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            let name = path.file_name().ok_or_else(unnamed)?;
            let parent = path
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let parent = fs::canonicalize(parent)
                .or_else(|_| std::path::absolute(parent))
                .map_err(|e| CliError::write(path, &e))?;
            parent.join(name)
        }
        Err(e) => return Err(CliError::write(path, &e)),
    };
    if resolved.file_name().is_none() || resolved.parent().is_none() {
        return Err(unnamed());
    }
    Ok(resolved)
}

/// `.NAME.syncc-WHAT-PID-N`, unique within the process.
fn staging_name(name: &str, what: &str) -> String {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    format!(".{name}.syncc-{what}-{}-{n}", std::process::id())
}

/// Whether a staging entry's writer is gone: its lock (the folder's marker,
/// or the file itself) is free, or a folder has no marker yet (which only a
/// writer that died while creating it leaves: creation is under the parent
/// lock).
fn is_stale(path: &Path) -> bool {
    if !sys::HAS_LOCKS {
        return false;
    }
    let lock_file = if path.is_dir() {
        path.join(MARKER)
    } else {
        path.to_path_buf()
    };
    match File::open(&lock_file) {
        Ok(f) => sys::try_lock(&f).unwrap_or(false),
        Err(e) => e.kind() == io::ErrorKind::NotFound,
    }
}

/// Removes a file or a folder tree, ignoring failures (a leftover that
/// cannot be removed now is stale and removed by a later run).
fn remove_any(path: &Path) {
    let _ = match fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => fs::remove_dir_all(path),
        Ok(_) => fs::remove_file(path),
        Err(_) => Ok(()),
    };
}

/// `fsync` on a folder, so renames in it are durable; ignored where
/// folders cannot be opened.
fn sync_dir(dir: &Path) {
    if let Ok(f) = File::open(dir) {
        let _ = f.sync_all();
    }
}

/// The exclusive lock on a target's parent folder, held while staging
/// entries are created and while a target is replaced.
struct ParentLock {
    _file: Option<File>,
}

impl ParentLock {
    fn acquire(parent: &Path) -> Result<ParentLock, CliError> {
        let file = match File::open(parent) {
            Ok(f) => f,
            // A folder that cannot be opened for reading cannot be locked;
            // go on without (the commit still never mixes two outputs).
            Err(_) => return Ok(ParentLock { _file: None }),
        };
        match sys::try_lock(&file) {
            Ok(true) => {}
            Ok(false) => {
                super::stdout::eprint(&format!(
                    "note: waiting for another syncc writing in `{}`\n",
                    parent.display()
                ));
                sys::lock(&file).map_err(|e| CliError::write(parent, &e))?;
            }
            // A file system without `flock` (some network ones): go on
            // unlocked, as where the folder cannot be opened.
            Err(_) => return Ok(ParentLock { _file: None }),
        }
        Ok(ParentLock { _file: Some(file) })
    }
}

/// A file being written into a staging entry (or a device): buffered, and
/// it remembers its first error, so that a sink that only reports a string
/// still leads to the write error.
pub struct StagedWriter {
    out: BufWriter<File>,
    path: PathBuf,
    error: Option<io::Error>,
}

impl StagedWriter {
    fn new(file: File, path: &Path) -> StagedWriter {
        StagedWriter {
            out: BufWriter::with_capacity(64 * 1024, file),
            path: path.to_path_buf(),
            error: None,
        }
    }

    /// The write error met so far, as a CLI error.
    pub fn failure(&self) -> Option<CliError> {
        self.error.as_ref().map(|e| CliError::write(&self.path, e))
    }

    /// Writes `contents` to the end and completes the file (flush,
    /// `fsync`) on a thread of its own while the caller goes on.
    pub fn write_beside(mut self, contents: Vec<u8>) -> Completions {
        Completions(vec![Batch::start(Box::new(move || {
            // A write error is kept in the writer and returned by `finish`.
            let _ = self.write_all(&contents);
            vec![self.finish()]
        }))])
    }

    /// Flushes and `fsync`s; the first error met, if any.
    fn finish(&mut self) -> Result<(), CliError> {
        if self.error.is_none() {
            if let Err(e) = self
                .out
                .flush()
                .and_then(|()| self.out.get_ref().sync_all())
            {
                // A device (a pipe, /dev/null) cannot be synced: only real
                // write errors count.
                if self.out.get_ref().metadata().is_ok_and(|m| m.is_file())
                    || e.kind() != io::ErrorKind::InvalidInput
                {
                    self.error = Some(e);
                }
            }
        }
        match self.failure() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn record<T>(&mut self, result: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &result {
            if self.error.is_none() {
                self.error = Some(match e.raw_os_error() {
                    Some(code) => io::Error::from_raw_os_error(code),
                    None => io::Error::new(e.kind(), e.to_string()),
                });
            }
        }
        result
    }
}

impl Write for StagedWriter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let result = self.out.write(buf);
        self.record(result)
    }

    fn flush(&mut self) -> io::Result<()> {
        let result = self.out.flush();
        self.record(result)
    }
}

/// The most files [`FolderStaging::write_beside`] completes at once.
const PARALLEL_SYNCS: usize = 8;

/// Files being completed (flushed, `fsync`ed) while their writer goes on
/// ([`FolderStaging::write_beside`]); [`Completions::wait`] waits for them.
pub struct Completions(Vec<Batch>);

/// Some of the files of [`Completions`], completed one after the other on a
/// thread of their own, or already completed on the caller's thread (when
/// no thread can be had).
enum Batch {
    Running(std::thread::JoinHandle<Vec<Result<(), CliError>>>),
    Done(Vec<Result<(), CliError>>),
}

/// What a [`Batch`] does: complete its files, each one's outcome in order.
type BatchJob = Box<dyn FnOnce() -> Vec<Result<(), CliError>> + Send>;

impl Completions {
    /// Starts completing `writers` on up to [`PARALLEL_SYNCS`] threads.
    fn start(mut writers: Vec<StagedWriter>) -> Completions {
        let per_thread = writers.len().div_ceil(PARALLEL_SYNCS).max(1);
        let mut batches = Vec::new();
        while !writers.is_empty() {
            let rest = writers.split_off(per_thread.min(writers.len()));
            let mut files = std::mem::replace(&mut writers, rest);
            batches.push(Batch::start(Box::new(move || {
                files.iter_mut().map(StagedWriter::finish).collect()
            })));
        }
        Completions(batches)
    }

    /// Waits for every file; the first error in the files' order.
    pub fn wait(self) -> Result<(), CliError> {
        let results: Vec<Result<(), CliError>> = self
            .0
            .into_iter()
            .flat_map(|batch| match batch {
                Batch::Running(handle) => handle
                    .join()
                    .unwrap_or_else(|p| std::panic::resume_unwind(p)),
                Batch::Done(results) => results,
            })
            .collect();
        results.into_iter().collect()
    }
}

impl Batch {
    /// Runs `job` on a new thread, or here where none can be had.
    fn start(job: BatchJob) -> Batch {
        // The job goes to the thread once it runs, so that a failed spawn
        // leaves it here.
        let (send, receive) = std::sync::mpsc::sync_channel::<BatchJob>(1);
        let spawned = std::thread::Builder::new()
            .name("syncc-fsync".to_owned())
            .spawn(move || receive.recv().map(|job| job()).unwrap_or_default());
        match spawned {
            Ok(handle) => match send.send(job) {
                Ok(()) => Batch::Running(handle),
                Err(std::sync::mpsc::SendError(job)) => Batch::Done(job()),
            },
            Err(_) => Batch::Done(job()),
        }
    }
}

/// A folder being staged beside its target; removed unless committed.
pub struct FolderStaging {
    target: Target,
    kind: FolderKind,
    dir: PathBuf,
    marker: File,
    files: Vec<String>,
    committed: bool,
    /// The marker's schema when it is not the kind's (a summarised report).
    schema: Option<&'static str>,
    /// Whether the marker is written ([`FolderStaging::seal`]).
    sealed: bool,
}

impl FolderStaging {
    /// A new file `name` in the staging folder, to stream into; hand it
    /// back to [`FolderStaging::finish`].
    pub fn create(&mut self, name: &str) -> Result<StagedWriter, CliError> {
        let shown = Path::new(&self.target.shown).join(name);
        if self.sealed {
            return Err(CliError::Internal {
                message: format!("`{}` created after its folder's marker", shown.display()),
            });
        }
        if let Some(folder) = Path::new(name)
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
        {
            fs::create_dir_all(self.dir.join(folder)).map_err(|e| CliError::write(&shown, &e))?;
        }
        let file = File::create(self.dir.join(name)).map_err(|e| CliError::write(&shown, &e))?;
        self.files.push(name.to_owned());
        Ok(StagedWriter::new(file, &shown))
    }

    /// Completes a file from [`FolderStaging::create`].
    pub fn finish(&mut self, mut file: StagedWriter) -> Result<(), CliError> {
        file.finish()
    }

    /// Writes `schema` on the marker's first line instead of the kind's (a
    /// summarised report, `syncc-report/2`).
    pub fn set_schema(&mut self, schema: &'static str) {
        self.schema = Some(schema);
    }

    /// Writes a whole file into the staging folder.
    pub fn write(&mut self, name: &str, contents: &[u8]) -> Result<(), CliError> {
        let mut file = self.create(name)?;
        let _ = file.write_all(contents);
        self.finish(file)
    }

    /// Writes whole files into the staging folder, then completes them and
    /// `streamed` (files from [`FolderStaging::create`] written to the
    /// end) together ([`FolderStaging::write_beside`], waited for). The
    /// first error in the order `streamed`, then `files`, is returned.
    pub fn write_all(
        &mut self,
        files: &[(String, Vec<u8>)],
        streamed: Vec<StagedWriter>,
    ) -> Result<(), CliError> {
        self.write_beside(files, streamed)?.wait()
    }

    /// Writes whole files into the staging folder and starts completing
    /// them and `streamed` while the caller goes on: each is flushed and
    /// `fsync`ed on a thread of its own (at most [`PARALLEL_SYNCS`] at
    /// once), so that waiting for the disk overlaps instead of queueing one
    /// file after the other.
    pub fn write_beside(
        &mut self,
        files: &[(String, Vec<u8>)],
        streamed: Vec<StagedWriter>,
    ) -> Result<Completions, CliError> {
        let mut writers = streamed;
        for (name, contents) in files {
            let mut file = self.create(name)?;
            // A write error is kept in the writer and returned by `finish`.
            let _ = file.write_all(contents);
            writers.push(file);
        }
        Ok(Completions::start(writers))
    }

    /// Writes the marker, listing every file created so far, and `fsync`s
    /// it and the staging folder (its entries are complete) now, once the
    /// last file is created while the files are still being written, so
    /// that [`FolderStaging::commit`] is left with the swap; no file can be
    /// created afterwards.
    pub fn seal(&mut self) -> Result<(), CliError> {
        if self.sealed {
            return Ok(());
        }
        self.files.sort();
        let mut manifest = format!("{}\n", self.schema.unwrap_or(self.kind.schema()));
        for name in &self.files {
            manifest.push_str(name);
            manifest.push('\n');
        }
        self.marker
            .write_all(manifest.as_bytes())
            .and_then(|()| self.marker.sync_all())
            .map_err(|e| self.target.write_error(&e))?;
        sync_dir(&self.dir);
        self.sealed = true;
        Ok(())
    }

    /// Writes the marker (unless [`FolderStaging::seal`]ed) and replaces the
    /// target by the staged folder.
    pub fn commit(mut self) -> Result<(), CliError> {
        self.commit_with(sys::exchange)
    }

    fn commit_with(
        &mut self,
        exchange: fn(&Path, &Path) -> io::Result<bool>,
    ) -> Result<(), CliError> {
        let target = self.target.clone();
        let error = |e: &io::Error| target.write_error(e);
        self.seal()?;
        let _lock = target.lock_parent()?;
        match target.folder_state(self.kind)? {
            FolderState::Absent => fs::rename(&self.dir, &target.path).map_err(|e| error(&e))?,
            FolderState::Replaceable => {
                if exchange(&self.dir, &target.path).map_err(|e| error(&e))? {
                    // The old tree is now at the staging path.
                    remove_any(&self.dir);
                } else {
                    let old = target.parent().join(staging_name(&target.name(), "old"));
                    fs::rename(&target.path, &old).map_err(|e| error(&e))?;
                    if let Err(e) = fs::rename(&self.dir, &target.path) {
                        let _ = fs::rename(&old, &target.path);
                        return Err(error(&e));
                    }
                    remove_any(&old);
                }
            }
        }
        self.committed = true;
        sync_dir(target.parent());
        Ok(())
    }
}

impl Drop for FolderStaging {
    fn drop(&mut self) {
        if !self.committed {
            remove_any(&self.dir);
        }
    }
}

/// A file target being written; the staging file is removed unless
/// committed.
pub struct FileStaging {
    target: Target,
    staging: Option<PathBuf>,
    out: StagedWriter,
}

impl FileStaging {
    /// The writer to stream into.
    pub fn writer(&mut self) -> &mut StagedWriter {
        &mut self.out
    }

    /// Writes `contents` and commits.
    pub fn write_all_and_commit(mut self, contents: &[u8]) -> Result<(), CliError> {
        let _ = self.out.write_all(contents);
        self.commit()
    }

    /// Replaces the target by the staged file (keeping the mode of a file
    /// it replaces).
    pub fn commit(mut self) -> Result<(), CliError> {
        self.out.finish()?;
        let Some(staging) = self.staging.take() else {
            return Ok(());
        };
        let target = &self.target;
        let result = (|| {
            let _lock = target.lock_parent()?;
            match fs::symlink_metadata(&target.path) {
                Ok(m) if m.is_file() => {
                    let _ = fs::set_permissions(&staging, m.permissions());
                }
                Ok(_) => {
                    return Err(CliError::TargetKind {
                        path: target.shown.clone(),
                        found: "no longer a regular file",
                        expected: "a file",
                    })
                }
                Err(_) => {}
            }
            fs::rename(&staging, &target.path).map_err(|e| target.write_error(&e))?;
            sync_dir(target.parent());
            Ok(())
        })();
        if result.is_err() {
            remove_any(&staging);
        }
        result
    }
}

impl Drop for FileStaging {
    fn drop(&mut self) {
        if let Some(path) = &self.staging {
            remove_any(path);
        }
    }
}

/// The platform's locks and atomic exchange.
#[cfg(unix)]
mod sys {
    use std::fs::File;
    use std::io;
    use std::path::Path;

    /// Whether [`try_lock`] really locks.
    pub const HAS_LOCKS: bool = true;

    /// Takes an exclusive `flock` if it is free; `false` if it is held.
    pub fn try_lock(file: &File) -> io::Result<bool> {
        use rustix::fs::{flock, FlockOperation};
        match flock(file, FlockOperation::NonBlockingLockExclusive) {
            Ok(()) => Ok(true),
            Err(e) if e == rustix::io::Errno::WOULDBLOCK => Ok(false),
            Err(e) => Err(e.into()),
        }
    }

    /// Waits for an exclusive `flock`.
    pub fn lock(file: &File) -> io::Result<()> {
        use rustix::fs::{flock, FlockOperation};
        flock(file, FlockOperation::LockExclusive).map_err(Into::into)
    }

    /// Swaps two paths atomically (`renameat2(RENAME_EXCHANGE)`); `false`
    /// when the file system or kernel cannot, so the caller falls back.
    #[cfg(any(target_os = "linux", target_os = "android"))]
    pub fn exchange(a: &Path, b: &Path) -> io::Result<bool> {
        use rustix::fs::{renameat_with, RenameFlags, CWD};
        use rustix::io::Errno;
        match renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE) {
            Ok(()) => Ok(true),
            Err(e) if e == Errno::INVAL || e == Errno::NOSYS || e == Errno::NOTSUP => Ok(false),
            Err(e) => Err(e.into()),
        }
    }

    /// No atomic exchange here: the caller falls back to two renames.
    #[cfg(not(any(target_os = "linux", target_os = "android")))]
    pub fn exchange(_: &Path, _: &Path) -> io::Result<bool> {
        Ok(false)
    }
}

/// Without `flock`: no locks (concurrent runs are not serialised and stale
/// entries are never removed), no exchange (two renames).
#[cfg(not(unix))]
mod sys {
    use std::fs::File;
    use std::io;
    use std::path::Path;

    /// Whether [`try_lock`] really locks.
    pub const HAS_LOCKS: bool = false;

    /// Nothing to lock: always "acquired".
    pub fn try_lock(_: &File) -> io::Result<bool> {
        Ok(true)
    }

    pub fn lock(_: &File) -> io::Result<()> {
        Ok(())
    }

    pub fn exchange(_: &Path, _: &Path) -> io::Result<bool> {
        Ok(false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("syncc-target-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        list(dir)
            .map(|entries| entries.iter().map(Entry::shown).collect())
            .unwrap_or_default()
    }

    fn text(path: &Path) -> String {
        fs::read_to_string(path).unwrap_or_default()
    }

    fn report_at(dir: &Path, contents: &str) -> Target {
        let target = Target::folder(&dir.to_string_lossy(), FolderKind::Report)
            .unwrap_or_else(|e| panic!("{e}"));
        let mut staging = target.stage_folder().unwrap_or_else(|e| panic!("{e}"));
        staging
            .write("report.md", contents.as_bytes())
            .unwrap_or_else(|e| panic!("{e}"));
        staging.commit().unwrap_or_else(|e| panic!("{e}"));
        target
    }

    #[test]
    fn a_report_is_replaced_and_its_marker_lists_its_files() {
        let dir = scratch("replace");
        let report = dir.join("report");
        report_at(&report, "old");
        report_at(&report, "new");
        assert_eq!(text(&report.join("report.md")), "new");
        assert_eq!(text(&report.join(MARKER)), "syncc-report/1\nreport.md\n");
        assert_eq!(names(&dir), ["report/"]);
        let _ = fs::remove_dir_all(dir);
    }

    #[test]
    fn files_completed_beside_are_in_the_committed_report() {
        let dir = scratch("beside");
        let report = dir.join("report");
        let target = Target::folder(&report.to_string_lossy(), FolderKind::Report)
            .unwrap_or_else(|e| panic!("{e}"));
        let mut staging = target.stage_folder().unwrap_or_else(|e| panic!("{e}"));
        let streamed = staging
            .create("trajectories.csv")
            .unwrap_or_else(|e| panic!("{e}"));
        let page = staging
            .create("report.md")
            .unwrap_or_else(|e| panic!("{e}"));
        let files = [("lmi.txt".to_owned(), b"lmi".to_vec())];
        let lmi = staging
            .write_beside(&files, Vec::new())
            .unwrap_or_else(|e| panic!("{e}"));
        staging.seal().unwrap_or_else(|e| panic!("{e}"));
        assert!(staging.create("late.txt").is_err());
        let written = [
            lmi,
            page.write_beside(b"page".to_vec()),
            streamed.write_beside(b"t,x".to_vec()),
        ]
        .into_iter()
        .try_for_each(Completions::wait);
        written.unwrap_or_else(|e| panic!("{e}"));
        staging.commit().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(text(&report.join("report.md")), "page");
        assert_eq!(text(&report.join("lmi.txt")), "lmi");
        assert_eq!(text(&report.join("trajectories.csv")), "t,x");
        assert_eq!(
            text(&report.join(MARKER)),
            "syncc-report/1\nlmi.txt\nreport.md\ntrajectories.csv\n"
        );
        let _ = fs::remove_dir_all(dir);
    }

    #[test]
    fn the_fallback_without_exchange_replaces_too() {
        let dir = scratch("fallback");
        let report = dir.join("report");
        let target = report_at(&report, "old");
        let mut staging = target.stage_folder().unwrap_or_else(|e| panic!("{e}"));
        staging
            .write("report.md", b"new")
            .unwrap_or_else(|e| panic!("{e}"));
        staging
            .commit_with(|_, _| Ok(false))
            .unwrap_or_else(|e| panic!("{e}"));
        drop(staging);
        assert_eq!(text(&report.join("report.md")), "new");
        assert_eq!(names(&dir), ["report/"]);
        let _ = fs::remove_dir_all(dir);
    }

    #[test]
    fn a_fallback_killed_between_its_renames_is_repaired() {
        let dir = scratch("repair");
        let report = dir.join("report");
        let target = report_at(&report, "old");
        // The state a kill between the fallback's two renames leaves.
        let moved = dir.join(".report.syncc-old-999999-0");
        fs::rename(&report, &moved).unwrap_or_else(|e| panic!("{e}"));
        fs::create_dir(dir.join(".report.syncc-staging-999999-1"))
            .unwrap_or_else(|e| panic!("{e}"));
        drop(target.lock_parent().unwrap_or_else(|e| panic!("{e}")));
        assert_eq!(text(&report.join("report.md")), "old");
        assert_eq!(names(&dir), ["report/"]);
        let _ = fs::remove_dir_all(dir);
    }

    #[test]
    fn stale_staging_is_removed_and_live_staging_kept() {
        let dir = scratch("stale");
        let report = dir.join("report");
        let stale = dir.join(".report.syncc-staging-999999-0");
        fs::create_dir(&stale).unwrap_or_else(|e| panic!("{e}"));
        fs::write(stale.join(MARKER), "").unwrap_or_else(|e| panic!("{e}"));
        let live = dir.join(".report.syncc-staging-999999-1");
        fs::create_dir(&live).unwrap_or_else(|e| panic!("{e}"));
        let held = File::create(live.join(MARKER)).unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(sys::try_lock(&held), Ok(true)));
        let other = dir.join(".other.syncc-staging-999999-2");
        fs::create_dir(&other).unwrap_or_else(|e| panic!("{e}"));
        report_at(&report, "new");
        assert_eq!(
            names(&dir),
            [
                ".other.syncc-staging-999999-2/",
                ".report.syncc-staging-999999-1/",
                "report/"
            ]
        );
        drop(held);
        report_at(&report, "newer");
        assert_eq!(names(&dir), [".other.syncc-staging-999999-2/", "report/"]);
        let _ = fs::remove_dir_all(dir);
    }

    #[test]
    fn an_unfinished_staging_folder_is_removed_when_dropped() {
        let dir = scratch("dropped");
        let target = Target::folder(&dir.join("report").to_string_lossy(), FolderKind::Report)
            .unwrap_or_else(|e| panic!("{e}"));
        let mut staging = target.stage_folder().unwrap_or_else(|e| panic!("{e}"));
        staging
            .write("report.md", b"half")
            .unwrap_or_else(|e| panic!("{e}"));
        drop(staging);
        assert!(names(&dir).is_empty(), "{:?}", names(&dir));
        let _ = fs::remove_dir_all(dir);
    }

    #[test]
    fn what_a_folder_target_accepts() {
        let dir = scratch("accepts");
        let path = |name: &str| dir.join(name).to_string_lossy().into_owned();
        let check = |name: &str, kind| Target::folder(&path(name), kind).map(|_| ());
        fs::create_dir(dir.join("empty")).unwrap_or_else(|e| panic!("{e}"));
        assert!(check("empty", FolderKind::Report).is_ok());
        assert!(check("absent", FolderKind::Report).is_ok());

        fs::create_dir_all(dir.join("project/src")).unwrap_or_else(|e| panic!("{e}"));
        fs::write(dir.join("project/thesis.tex"), "x").unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(
            check("project", FolderKind::Report),
            Err(CliError::TargetOccupied { found, more: 0, .. }) if found == ["src/", "thesis.tex"]
        ));

        fs::write(dir.join("file"), "x").unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(
            check("file", FolderKind::Report),
            Err(CliError::TargetKind {
                found: "a file",
                ..
            })
        ));

        report_at(&dir.join("report"), "r");
        fs::write(dir.join("report/notes.txt"), "mine").unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(
            check("report", FolderKind::Report),
            Err(CliError::TargetModified { extra, .. }) if extra == ["notes.txt"]
        ));
        fs::remove_file(dir.join("report/notes.txt")).unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(
            check("report", FolderKind::Sdpa),
            Err(CliError::TargetKind { .. })
        ));

        // A report of syncc 0.1 (no marker).
        fs::create_dir(dir.join("legacy")).unwrap_or_else(|e| panic!("{e}"));
        fs::write(
            dir.join("legacy/report.json"),
            r#"{"schema": "syncc-report/1"}"#,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        fs::write(dir.join("legacy/arm1.stage2.dat-s"), "").unwrap_or_else(|e| panic!("{e}"));
        assert!(check("legacy", FolderKind::Report).is_ok());
        fs::write(dir.join("legacy/report.json"), "{}").unwrap_or_else(|e| panic!("{e}"));
        assert!(check("legacy", FolderKind::Report).is_err());
        assert!(matches!(
            Target::folder("/", FolderKind::Report),
            Err(CliError::TargetUnnamed { .. })
        ));
        let _ = fs::remove_dir_all(dir);
    }

    #[test]
    fn a_file_target_refuses_inputs_and_sources_and_keeps_the_mode() {
        let dir = scratch("files");
        let input = dir.join("in.txt");
        fs::write(&input, "input").unwrap_or_else(|e| panic!("{e}"));
        let shown = input.to_string_lossy().into_owned();
        assert!(matches!(
            Target::file(&shown, [shown.as_str()]),
            Err(CliError::TargetIsSource { .. })
        ));
        let source = dir.join("other.sync");
        fs::write(&source, "").unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(
            Target::file(&source.to_string_lossy(), []),
            Err(CliError::TargetIsSource { .. })
        ));
        assert!(matches!(
            Target::file(&dir.to_string_lossy(), []),
            Err(CliError::TargetKind {
                found: "a folder",
                ..
            })
        ));
        let out = dir.join("out.csv");
        fs::write(&out, "old").unwrap_or_else(|e| panic!("{e}"));
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            fs::set_permissions(&out, fs::Permissions::from_mode(0o640))
                .unwrap_or_else(|e| panic!("{e}"));
        }
        let target = Target::file(&out.to_string_lossy(), []).unwrap_or_else(|e| panic!("{e}"));
        let staging = target.stage_file().unwrap_or_else(|e| panic!("{e}"));
        staging
            .write_all_and_commit(b"new")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(text(&out), "new");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = fs::metadata(&out).map(|m| m.permissions().mode() & 0o777);
            assert!(matches!(mode, Ok(0o640)), "{mode:?}");
        }
        assert_eq!(names(&dir), ["in.txt", "other.sync", "out.csv"]);
        let _ = fs::remove_dir_all(dir);
    }
}
