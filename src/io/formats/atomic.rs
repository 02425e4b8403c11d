//! The one commit protocol of every output file: outputs appear under their final names
//! only when complete, all of a run's outputs together or none.
//!
//! 1. **Plan** ([`RunFiles`]): before any work, every file the run reads and every file it
//!    writes is registered. Each path is resolved by canonical path *and* device/inode, and
//!    an output equal to an input or to another output is refused, naming both (with the
//!    flag or key each came from). Every output's directory must exist and take a new file,
//!    and the outputs' estimated sizes must fit the free space of their file systems.
//! 2. **Write**: each output is written into a hidden temporary beside its target
//!    ([`TempFile`], or a [`TempDir`] for a directory that does not exist yet), named
//!    `.NAME.tmp-PID-N`. Temporaries grow as they are written; they are never pre-sized.
//! 3. **Stage**: a complete temporary is flushed and fsynced ([`TempFile::stage`]), giving
//!    a [`Staged`] output.
//! 4. **Commit** ([`commit_all`]): only once every output of the run is staged are they
//!    renamed onto their targets, one after the other, under a lock that a signal handler
//!    also takes ([`interrupt`]), so an interrupt sees either no output or all of them.
//!
//! Dropping a temporary or a staged output (an error, a panic unwinding) removes it.
//! [`interrupt`] (for SIGINT/SIGTERM/SIGHUP handlers) removes every temporary still on
//! disk. After a SIGKILL a temporary stays behind; it is recognisable by its name, and the
//! next run that writes the same target removes it once its owner process is gone
//! ([`remove_stale_temporaries`]).

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::math::budget::human_bytes;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// Distinguishes temporaries of several outputs written at once by one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The process's temporaries, for [`interrupt`].
struct Registry {
    /// Temporary files and directories handed out and not yet renamed or removed.
    temps: Vec<PathBuf>,
    /// Set by [`interrupt`]: no new temporary may be created.
    interrupted: bool,
    /// Targets renamed into place so far by [`commit_all`].
    committed: usize,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    temps: Vec::new(),
    interrupted: false,
    committed: 0,
});

fn registry() -> MutexGuard<'static, Registry> {
    REGISTRY
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn forget(path: &Path) {
    registry().temps.retain(|p| p != path);
}

/// Removes a temporary file or directory (best effort).
fn remove_temp(path: &Path) {
    if std::fs::remove_file(path).is_err() {
        let _ = std::fs::remove_dir_all(path);
    }
}

/// What [`interrupt`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interrupted {
    /// No output of this process had been renamed into place: nothing was written.
    NothingWritten,
    /// This many outputs had already been committed (a commit is never cut half-way).
    Committed(usize),
}

/// For a SIGINT/SIGTERM/SIGHUP handler: waits for a commit in progress to end, removes
/// every temporary of this process that still exists and refuses new ones. Final outputs
/// are never touched.
pub fn interrupt() -> Interrupted {
    let mut r = registry();
    r.interrupted = true;
    for p in r.temps.drain(..) {
        remove_temp(&p);
    }
    match r.committed {
        0 => Interrupted::NothingWritten,
        n => Interrupted::Committed(n),
    }
}

/// The prefix `.NAME.tmp-` of the temporaries of `final_path` (None without a file name).
fn temp_prefix(final_path: &Path) -> Option<String> {
    final_path
        .file_name()
        .map(|n| format!(".{}.tmp-", n.to_string_lossy()))
}

/// A new, registered temporary name `.NAME.tmp-PID-N` beside `final_path`
/// (`Err(final_path)` when it has no file name). Stale temporaries of the same target are
/// removed first ([`remove_stale_temporaries`]).
pub fn temp_sibling(final_path: &Path) -> Result<PathBuf, PathBuf> {
    let prefix = temp_prefix(final_path).ok_or_else(|| final_path.to_path_buf())?;
    remove_stale_temporaries(final_path);
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = final_path.with_file_name(format!("{prefix}{}-{n}", std::process::id()));
    registry().temps.push(tmp.clone());
    Ok(tmp)
}

/// Whether process `pid` is gone (so its temporaries are stale). A process that exists but
/// belongs to someone else (`EPERM`) counts as alive.
#[cfg(unix)]
fn process_gone(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: kill with signal 0 only checks whether the process exists.
    let r = unsafe { libc::kill(pid, 0) };
    r != 0 && io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH)
}

#[cfg(not(unix))]
fn process_gone(_pid: u32) -> bool {
    false
}

/// Removes the temporaries `.NAME.tmp-PID-N` of `final_path` left by processes that no
/// longer exist (a run killed by SIGKILL or a power cut). Temporaries of live processes,
/// this one included, are kept. Returns how many were removed.
pub fn remove_stale_temporaries(final_path: &Path) -> usize {
    let Some(prefix) = temp_prefix(final_path) else {
        return 0;
    };
    let dir = parent_dir(final_path);
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let Some((pid, n)) = rest.split_once('-') else {
            continue;
        };
        let (Ok(pid), true) = (pid.parse::<u32>(), n.bytes().all(|b| b.is_ascii_digit())) else {
            continue;
        };
        if pid != std::process::id() && process_gone(pid) {
            remove_temp(&e.path());
            removed += 1;
        }
    }
    removed
}

/// The directory holding `path` (`.` for a bare file name).
pub fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Fsync the directory holding `path` (best effort: makes a rename durable on POSIX).
pub fn sync_parent_dir(path: &Path) {
    if let Ok(d) = File::open(parent_dir(path)) {
        let _ = d.sync_all();
    }
}

/// A new temporary of `target`, made by `make` (create the file or directory) under the
/// registry lock, so that [`interrupt`] either sees it and removes it, or runs first and
/// no temporary is made.
fn new_temp<T>(
    target: &Path,
    make: impl FnOnce(&Path) -> io::Result<T>,
) -> io::Result<(PathBuf, T)> {
    let temp = temp_sibling(target).map_err(|p| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} has no file name", p.display()),
        )
    })?;
    let made = {
        let r = registry();
        if r.interrupted {
            Err(io::Error::new(
                io::ErrorKind::Interrupted,
                "interrupted: no new output",
            ))
        } else {
            make(&temp)
        }
    };
    match made {
        Ok(v) => Ok((temp, v)),
        Err(e) => {
            forget(&temp);
            Err(e)
        }
    }
}

/// A temporary file beside its target; removed on drop unless staged.
#[derive(Debug)]
pub struct TempFile {
    file: Option<File>,
    temp: PathBuf,
    target: PathBuf,
}

impl TempFile {
    /// Creates the temporary of `target` (read-write, new).
    pub fn create(target: &Path) -> io::Result<TempFile> {
        let (temp, file) = new_temp(target, |t| {
            OpenOptions::new()
                .read(true)
                .write(true)
                .create_new(true)
                .open(t)
        })?;
        Ok(TempFile {
            file: Some(file),
            temp,
            target: target.to_path_buf(),
        })
    }

    /// The open temporary.
    pub fn file(&self) -> &File {
        self.file.as_ref().expect("temporary open until staged")
    }

    /// The temporary's path.
    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// The final name.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Fsyncs and closes the complete temporary: ready for [`commit_all`].
    pub fn stage(mut self) -> io::Result<Staged> {
        let file = self.file.take().expect("temporary staged twice");
        file.sync_all()?;
        drop(file);
        Ok(Staged {
            temp: std::mem::take(&mut self.temp),
            target: std::mem::take(&mut self.target),
        })
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        self.file.take();
        if !self.temp.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.temp);
            forget(&self.temp);
        }
    }
}

/// A temporary directory standing for an output directory that does not exist yet
/// (e.g. `--plot DIR`): files are written into it under their final names and the whole
/// directory is renamed onto the target by [`commit_all`]. Removed on drop unless staged.
#[derive(Debug)]
pub struct TempDir {
    temp: PathBuf,
    target: PathBuf,
}

impl TempDir {
    /// Creates the temporary directory of `target`.
    pub fn create(target: &Path) -> io::Result<TempDir> {
        let (temp, ()) = new_temp(target, |t| std::fs::create_dir(t))?;
        Ok(TempDir {
            temp,
            target: target.to_path_buf(),
        })
    }

    /// The temporary directory.
    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// Writes (and fsyncs) file `name` inside the directory.
    pub fn write_file(&self, name: &str, bytes: &[u8]) -> io::Result<()> {
        let mut f = File::create(self.temp.join(name))?;
        f.write_all(bytes)?;
        f.sync_all()
    }

    /// The complete directory, ready for [`commit_all`].
    pub fn stage(mut self) -> io::Result<Staged> {
        if let Ok(d) = File::open(&self.temp) {
            let _ = d.sync_all();
        }
        Ok(Staged {
            temp: std::mem::take(&mut self.temp),
            target: std::mem::take(&mut self.target),
        })
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !self.temp.as_os_str().is_empty() {
            let _ = std::fs::remove_dir_all(&self.temp);
            forget(&self.temp);
        }
    }
}

/// A complete output (file or directory) under its temporary name, waiting to be renamed
/// onto its target by [`commit_all`]; removed on drop.
#[derive(Debug)]
#[must_use = "a staged output is removed when dropped: commit it (commit_all)"]
pub struct Staged {
    temp: PathBuf,
    target: PathBuf,
}

impl Staged {
    /// The final name.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Commits this output alone (see [`commit_all`]).
    pub fn commit(self) -> Result<(), CommitError> {
        commit_all(vec![self])
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.temp.as_os_str().is_empty() {
            remove_temp(&self.temp);
            forget(&self.temp);
        }
    }
}

/// Renames every staged output onto its target, after all of them were written. Renames
/// cannot be made one atomic step across files; they run back to back under the lock that
/// [`interrupt`] takes, so a signal waits for them. Should a rename still fail (the target
/// directory vanished, a directory now stands at a file's name), the outputs not yet
/// renamed are removed and the error names both lists.
pub fn commit_all(staged: Vec<Staged>) -> Result<(), CommitError> {
    let mut r = registry();
    if r.interrupted {
        return Err(CommitErrorKind::Interrupted.into());
    }
    let mut done: Vec<PathBuf> = Vec::new();
    let mut items = staged.into_iter();
    while let Some(mut s) = items.next() {
        let temp = std::mem::take(&mut s.temp);
        let target = std::mem::take(&mut s.target);
        match std::fs::rename(&temp, &target) {
            Ok(()) => {
                r.temps.retain(|p| p != &temp);
                r.committed += 1;
                sync_parent_dir(&target);
                done.push(target);
            }
            Err(source) => {
                remove_temp(&temp);
                r.temps.retain(|p| p != &temp);
                let mut not_written = vec![target.clone()];
                for mut rest in items {
                    let t = std::mem::take(&mut rest.temp);
                    remove_temp(&t);
                    r.temps.retain(|p| p != &t);
                    not_written.push(std::mem::take(&mut rest.target));
                }
                return Err(CommitErrorKind::Rename {
                    target,
                    source,
                    written: done,
                    not_written,
                }
                .into());
            }
        }
    }
    Ok(())
}

/// A buffered output file: written through a [`TempFile`], renamed by
/// [`commit`](Self::commit) (alone) or staged for [`commit_all`] with a run's other outputs.
pub struct AtomicFile {
    writer: Option<BufWriter<TempFile>>,
}

impl Write for TempFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.as_mut().expect("write after stage").write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.as_mut().expect("flush after stage").flush()
    }
}

impl AtomicFile {
    /// Starts writing `path` (through a temporary beside it).
    pub fn create(path: &Path) -> io::Result<AtomicFile> {
        Ok(AtomicFile {
            writer: Some(BufWriter::with_capacity(1 << 20, TempFile::create(path)?)),
        })
    }

    /// Flushes and fsyncs: the complete file, ready for [`commit_all`].
    pub fn stage(mut self) -> io::Result<Staged> {
        let w = self.writer.take().expect("AtomicFile staged twice");
        w.into_inner().map_err(|e| e.into_error())?.stage()
    }

    /// Flushes, fsyncs and renames onto the final name (an output written alone).
    pub fn commit(self) -> io::Result<()> {
        self.stage()?.commit().map_err(io::Error::other)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer.as_mut().expect("write after commit").write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.writer.as_mut().expect("flush after commit").flush()
    }
}

/// An output file could not be written: its destination names no file, or an operating-system
/// step on it (create, write, fsync, …) failed. Shared by every writer of `io::formats`.
#[derive(Debug, thiserror::Error)]
pub enum OutputFileError {
    /// The destination has no file name component.
    #[error("destination {path:?} has no file name")]
    NoFileName {
        /// The destination as given.
        path: PathBuf,
    },
    /// An operating-system I/O error.
    #[error("{op} {path:?}: {source}")]
    Io {
        /// What was being done (`"create"`, `"write"`, `"fsync"`…).
        op: &'static str,
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
}

impl OutputFileError {
    /// Refuses a destination without a file name (`/`, `..`), before anything is created.
    pub fn check_file_name(path: &Path) -> Result<(), OutputFileError> {
        match path.file_name() {
            Some(_) => Ok(()),
            None => Err(OutputFileError::NoFileName {
                path: path.to_path_buf(),
            }),
        }
    }

    /// `map_err` adaptor: the I/O error of step `op` on `path`.
    pub fn io<'a>(
        op: &'static str,
        path: &'a Path,
    ) -> impl FnOnce(io::Error) -> OutputFileError + 'a {
        move |source| OutputFileError::Io {
            op,
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Why a run's files were refused before it started, or why its outputs could not be
/// committed ([`CommitErrorKind`], boxed so that the errors that wrap it stay small).
/// Messages name the flag or key each path came from.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct CommitError(Box<CommitErrorKind>);

impl CommitError {
    /// What went wrong.
    pub fn kind(&self) -> &CommitErrorKind {
        &self.0
    }
}

impl From<CommitErrorKind> for CommitError {
    fn from(kind: CommitErrorKind) -> Self {
        CommitError(Box::new(kind))
    }
}

/// The cases of a [`CommitError`].
#[derive(Debug, thiserror::Error)]
pub enum CommitErrorKind {
    /// An input could not be found or read.
    #[error("{label} {path}: {source}")]
    Input {
        /// The flag or key naming the file.
        label: String,
        /// The path as given.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// An output is one of the run's inputs.
    #[error(
        "{label} {path} would overwrite an input of the run, {input_label} = {input} \
         (both are {resolved}); choose another output name"
    )]
    OutputIsInput {
        /// The output's flag.
        label: String,
        /// The output as given.
        path: PathBuf,
        /// The input's flag or key.
        input_label: String,
        /// The input as given.
        input: PathBuf,
        /// The file both resolve to.
        resolved: PathBuf,
    },
    /// Two outputs of the run are the same file.
    #[error("{label} {path} and {other_label} {other} are the same file ({resolved})")]
    OutputTwice {
        /// The later output's flag.
        label: String,
        /// The later output as given.
        path: PathBuf,
        /// The earlier output's flag.
        other_label: String,
        /// The earlier output as given.
        other: PathBuf,
        /// The file both resolve to.
        resolved: PathBuf,
    },
    /// An output's directory is missing, not a directory, or does not take a new file.
    #[error("{label} {path}: {reason}")]
    Unwritable {
        /// The output's flag.
        label: String,
        /// The output as given.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The outputs would not fit the free space of their file system.
    #[error(
        "not enough disk space in {dir}: the outputs ({labels}) need about {needed}, \
         {available} are free"
    )]
    NoSpace {
        /// A directory on the file system.
        dir: PathBuf,
        /// The outputs concerned.
        labels: String,
        /// Estimated size, human-readable.
        needed: String,
        /// Free space, human-readable.
        available: String,
    },
    /// A rename failed during the commit.
    #[error(
        "could not rename the finished output onto {target}: {source} (written: {}; not written: {})",
        list(written),
        list(not_written)
    )]
    Rename {
        /// The target that failed.
        target: PathBuf,
        /// The I/O error.
        source: io::Error,
        /// Targets renamed before the failure.
        written: Vec<PathBuf>,
        /// Targets not written (their temporaries are removed).
        not_written: Vec<PathBuf>,
    },
    /// The process is being interrupted: nothing more is committed.
    #[error("interrupted: no output written")]
    Interrupted,
}

fn list(paths: &[PathBuf]) -> String {
    if paths.is_empty() {
        return "none".into();
    }
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Where a path resolves to: its canonical path and, for an existing file, its device
/// and inode (hard links to one file share them).
#[derive(Debug, Clone)]
struct Identity {
    canonical: PathBuf,
    dev_ino: Option<(u64, u64)>,
}

impl Identity {
    fn same(&self, other: &Identity) -> bool {
        self.canonical == other.canonical
            || matches!((self.dev_ino, other.dev_ino), (Some(a), Some(b)) if a == b)
    }
}

#[cfg(unix)]
fn dev_ino(m: &std::fs::Metadata) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    Some((m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn dev_ino(_m: &std::fs::Metadata) -> Option<(u64, u64)> {
    None
}

fn identity_of_existing(path: &Path) -> io::Result<Identity> {
    let canonical = std::fs::canonicalize(path)?;
    let meta = std::fs::metadata(&canonical)?;
    Ok(Identity {
        canonical,
        dev_ino: dev_ino(&meta),
    })
}

/// One planned output.
#[derive(Debug)]
struct PlannedOutput {
    label: String,
    path: PathBuf,
    id: Identity,
    /// The existing directory the output is created in.
    dir: PathBuf,
    estimated_bytes: u64,
}

/// The files of one run: the inputs it reads and the outputs it writes, checked before any
/// work (see the [module docs](self)).
#[derive(Debug, Default)]
pub struct RunFiles {
    inputs: Vec<(String, PathBuf, Identity)>,
    outputs: Vec<PlannedOutput>,
}

impl RunFiles {
    /// An empty plan.
    pub fn new() -> RunFiles {
        RunFiles::default()
    }

    /// Registers an input file (`label`: the flag or key that names it, e.g. `--map` or
    /// `scenario.toml: disturbance.map`). It must exist.
    pub fn input(&mut self, label: &str, path: &Path) -> Result<(), CommitError> {
        let id = identity_of_existing(path).map_err(|source| CommitErrorKind::Input {
            label: label.to_string(),
            path: path.to_path_buf(),
            source,
        })?;
        if let Some(o) = self.outputs.iter().find(|o| o.id.same(&id)) {
            return Err(output_is_input(o, label, path, &id));
        }
        self.inputs
            .push((label.to_string(), path.to_path_buf(), id));
        Ok(())
    }

    /// Registers an output file of about `estimated_bytes`, refusing one that resolves to
    /// an input or to an output registered before, an existing directory, or a file whose
    /// directory is missing.
    pub fn output(
        &mut self,
        label: &str,
        path: &Path,
        estimated_bytes: u64,
    ) -> Result<(), CommitError> {
        let unwritable = |reason: String| CommitErrorKind::Unwritable {
            label: label.to_string(),
            path: path.to_path_buf(),
            reason,
        };
        let name = path
            .file_name()
            .ok_or_else(|| unwritable("the path has no file name".into()))?;
        let dir = parent_dir(path);
        if !dir.is_dir() {
            return Err(unwritable(format!("directory {} does not exist", dir.display())).into());
        }
        if path.is_dir() {
            return Err(unwritable("is a directory".into()).into());
        }
        let id = match identity_of_existing(path) {
            Ok(id) => id,
            Err(_) => {
                let canonical_dir = std::fs::canonicalize(dir)
                    .map_err(|e| unwritable(format!("directory {}: {e}", dir.display())))?;
                Identity {
                    canonical: canonical_dir.join(name),
                    dev_ino: None,
                }
            }
        };
        if let Some((l, p, i)) = self.inputs.iter().find(|(_, _, i)| i.same(&id)) {
            return Err(CommitErrorKind::OutputIsInput {
                label: label.to_string(),
                path: path.to_path_buf(),
                input_label: l.clone(),
                input: p.clone(),
                resolved: i.canonical.clone(),
            }
            .into());
        }
        if let Some(o) = self.outputs.iter().find(|o| o.id.same(&id)) {
            return Err(CommitErrorKind::OutputTwice {
                label: label.to_string(),
                path: path.to_path_buf(),
                other_label: o.label.clone(),
                other: o.path.clone(),
                resolved: id.canonical,
            }
            .into());
        }
        self.outputs.push(PlannedOutput {
            label: label.to_string(),
            path: path.to_path_buf(),
            dir: dir.to_path_buf(),
            id,
            estimated_bytes,
        });
        Ok(())
    }

    /// Registers an output directory (`--plot DIR`) and the files `names` it will hold
    /// (each about `estimated_bytes_each`). The directory may exist (the files are checked
    /// like outputs) or not (its parent must exist; it is created as a whole at commit).
    pub fn output_dir(
        &mut self,
        label: &str,
        dir: &Path,
        names: &[&str],
        estimated_bytes_each: u64,
    ) -> Result<(), CommitError> {
        if dir.exists() && !dir.is_dir() {
            return Err(CommitErrorKind::Unwritable {
                label: label.to_string(),
                path: dir.to_path_buf(),
                reason: "exists and is not a directory".into(),
            }
            .into());
        }
        if !dir.exists() {
            // The directory itself is the output until commit: nothing may collide with it.
            self.output(label, dir, estimated_bytes_each * names.len() as u64)?;
            return Ok(());
        }
        for n in names {
            self.output(label, &dir.join(n), estimated_bytes_each)?;
        }
        Ok(())
    }

    /// Checks that every output's directory takes a new file (a temporary is created and
    /// removed; stale temporaries of the target are removed) and that the estimated sizes
    /// fit the free space of each file system.
    pub fn check(&self) -> Result<(), CommitError> {
        for o in &self.outputs {
            TempFile::create(&o.path)
                .map(drop)
                .map_err(|e| CommitErrorKind::Unwritable {
                    label: o.label.clone(),
                    path: o.path.clone(),
                    reason: format!("cannot create a file in {}: {e}", o.dir.display()),
                })?;
        }
        self.check_space()
    }

    /// Replaces the size estimates of planned outputs (`(label, bytes)`, labels as
    /// registered) by ones known only after some of the work — a mesh's node and element
    /// counts, say — and checks again, before anything is written, that all outputs fit
    /// the free space of their file systems (free space is read anew; the directories are
    /// not probed again). Outputs registered with a lower bound at plan time get their
    /// real check here.
    ///
    /// Panics if no output is registered under a label: that is a bug of the caller.
    pub fn recheck_space(&mut self, estimates: &[(&str, u64)]) -> Result<(), CommitError> {
        for &(label, bytes) in estimates {
            let o = self
                .outputs
                .iter_mut()
                .find(|o| o.label == label)
                .unwrap_or_else(|| panic!("recheck_space: no output registered as {label}"));
            o.estimated_bytes = bytes;
        }
        self.check_space()
    }

    /// The estimated sizes, summed per file system, against its free space.
    fn check_space(&self) -> Result<(), CommitError> {
        let mut by_fs: Vec<(Option<u64>, &Path, u64, Vec<&str>)> = Vec::new();
        for o in &self.outputs {
            let dev = std::fs::metadata(&o.dir)
                .ok()
                .and_then(|m| dev_ino(&m))
                .map(|d| d.0);
            match by_fs.iter_mut().find(|f| f.0.is_some() && f.0 == dev) {
                Some(f) => {
                    f.2 = f.2.saturating_add(o.estimated_bytes);
                    f.3.push(&o.label);
                }
                None => by_fs.push((dev, &o.dir, o.estimated_bytes, vec![&o.label])),
            }
        }
        for (_, dir, needed, labels) in by_fs {
            if let Some(free) = free_bytes(dir)
                && needed > free
            {
                return Err(CommitErrorKind::NoSpace {
                    dir: dir.to_path_buf(),
                    labels: labels.join(", "),
                    needed: human_bytes(needed),
                    available: human_bytes(free),
                }
                .into());
            }
        }
        Ok(())
    }
}

fn output_is_input(o: &PlannedOutput, label: &str, path: &Path, id: &Identity) -> CommitError {
    CommitErrorKind::OutputIsInput {
        label: o.label.clone(),
        path: o.path.clone(),
        input_label: label.to_string(),
        input: path.to_path_buf(),
        resolved: id.canonical.clone(),
    }
    .into()
}

/// Free bytes for an unprivileged user on the file system of `dir` (None when unknown).
#[cfg(unix)]
fn free_bytes(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs writes into the zeroed struct; the path is NUL-terminated.
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::statvfs(c.as_ptr(), &mut s) };
    (r == 0).then(|| (s.f_bavail as u64).saturating_mul(s.f_frsize as u64))
}

#[cfg(not(unix))]
fn free_bytes(_dir: &Path) -> Option<u64> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn appears_only_on_commit_and_vanishes_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        let mut f = AtomicFile::create(&p).unwrap();
        writeln!(f, "a,b").unwrap();
        assert!(!p.exists());
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "a,b\n");

        let q = dir.path().join("never.csv");
        let mut g = AtomicFile::create(&q).unwrap();
        writeln!(g, "partial").unwrap();
        drop(g);
        assert!(!q.exists());
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "temporary left behind"
        );
    }

    #[test]
    fn all_or_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.txt"), dir.path().join("b.txt"));
        let mut fa = AtomicFile::create(&a).unwrap();
        fa.write_all(b"a").unwrap();
        let sa = fa.stage().unwrap();
        {
            let mut fb = AtomicFile::create(&b).unwrap();
            fb.write_all(b"b").unwrap();
            // b fails before it is staged: a must not appear either.
        }
        drop(sa);
        assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());

        let mut fa = AtomicFile::create(&a).unwrap();
        fa.write_all(b"a").unwrap();
        let mut fb = AtomicFile::create(&b).unwrap();
        fb.write_all(b"b").unwrap();
        let sb = fb.stage().unwrap();
        let plot = dir.path().join("plots");
        let d = TempDir::create(&plot).unwrap();
        d.write_file("x.svg", b"<svg/>").unwrap();
        commit_all(vec![fa.stage().unwrap(), sb, d.stage().unwrap()]).unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "b");
        assert_eq!(
            std::fs::read_to_string(plot.join("x.svg")).unwrap(),
            "<svg/>"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
    }

    #[test]
    fn outputs_equal_to_inputs_or_each_other_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("map.h5");
        std::fs::write(&input, b"x").unwrap();
        let link = dir.path().join("link.h5");
        std::fs::hard_link(&input, &link).unwrap();
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let mut f = RunFiles::new();
        f.input("--map", &input).unwrap();
        // Same file through another spelling, through a hard link, and through `..`.
        let e = f.output("--out", &link, 1).unwrap_err().to_string();
        assert!(e.contains("--out") && e.contains("--map"), "{e}");
        let dotted = sub.join("..").join("map.h5");
        assert!(matches!(
            f.output("--out", &dotted, 1)
                .as_ref()
                .map_err(CommitError::kind),
            Err(CommitErrorKind::OutputIsInput { .. })
        ));
        f.output("--out", &dir.path().join("o.h5"), 1).unwrap();
        let e = f
            .output("--vtk", &sub.join("../o.h5"), 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--vtk") && e.contains("--out"), "{e}");
        assert!(matches!(
            f.output("--csv", &dir.path().join("nodir/x.csv"), 1)
                .as_ref()
                .map_err(CommitError::kind),
            Err(CommitErrorKind::Unwritable { .. })
        ));
        assert!(matches!(
            f.output("--csv", &sub, 1)
                .as_ref()
                .map_err(CommitError::kind),
            Err(CommitErrorKind::Unwritable { .. })
        ));
        f.check().unwrap();
        let mut g = RunFiles::new();
        g.output("--out", &dir.path().join("big.h5"), u64::MAX / 2)
            .unwrap();
        assert!(matches!(
            g.check().as_ref().map_err(CommitError::kind),
            Err(CommitErrorKind::NoSpace { .. })
        ));
        assert!(std::fs::read_dir(dir.path()).unwrap().count() == 3);
    }

    #[test]
    fn a_late_estimate_is_checked_against_the_free_space() {
        let dir = tempfile::tempdir().unwrap();
        let Some(free) = free_bytes(dir.path()).filter(|&f| f > 1 << 20) else {
            return; // no free-space query on this platform, or a full disk
        };
        let (a, b) = (dir.path().join("a.h5"), dir.path().join("b.vtu"));
        let mut f = RunFiles::new();
        // Sizes unknown at plan time: registered as 0, the plan passes.
        f.output("--out", &a, 0).unwrap();
        f.output("--vtk", &b, 0).unwrap();
        f.check().unwrap();
        // Known later: each fits alone, together they do not (one file system); the
        // margins leave room for other writers changing the free space meanwhile.
        let half = free / 2 + free / 8;
        f.recheck_space(&[("--out", half)]).unwrap();
        match f
            .recheck_space(&[("--vtk", half)])
            .as_ref()
            .map_err(CommitError::kind)
        {
            Err(CommitErrorKind::NoSpace { labels, .. }) => assert_eq!(labels, "--out, --vtk"),
            other => panic!("expected NoSpace, got {other:?}"),
        }
        f.recheck_space(&[("--out", 1), ("--vtk", 1)]).unwrap();
        let e = f
            .recheck_space(&[("--vtk", u64::MAX / 2)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("not enough disk space") && e.contains("--vtk"),
            "{e}"
        );
        // Nothing was created by the checks.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    #[should_panic(expected = "no output registered as --mesh-out")]
    fn a_late_estimate_for_an_unplanned_output_is_a_bug() {
        let _ = RunFiles::new().recheck_space(&[("--mesh-out", 1)]);
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("map.h5");
        // A pid that cannot exist (above the kernel's pid_max limit of 2^22).
        let stale = dir.path().join(".map.h5.tmp-99999999-0");
        std::fs::write(&stale, b"partial").unwrap();
        let mine = dir
            .path()
            .join(format!(".map.h5.tmp-{}-77", std::process::id()));
        std::fs::write(&mine, b"mine").unwrap();
        let other = dir.path().join(".other.h5.tmp-99999999-0");
        std::fs::write(&other, b"x").unwrap();
        assert_eq!(remove_stale_temporaries(&target), 1);
        assert!(!stale.exists() && mine.exists() && other.exists());
    }
}
