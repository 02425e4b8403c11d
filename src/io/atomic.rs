//! Output files that appear under their final name only when complete.
//!
//! Data goes to a hidden temporary file in the destination directory, which is renamed
//! onto the requested name by [`AtomicFile::commit`]. Dropping an uncommitted file (an
//! error, a panic unwinding) removes the temporary, so a failed run never leaves a
//! partial output under the requested name.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes temporaries of several outputs written at once by one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Every temporary name handed out, so an interrupt handler can delete what is still on
/// disk ([`remove_temporaries`]); renamed or removed ones are simply gone by then.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Delete every temporary output file of this process that still exists (for a SIGINT
/// handler: an interrupted run then leaves neither a partial output nor a hidden
/// temporary). Final outputs are never touched.
pub fn remove_temporaries() {
    let list = TEMPORARIES
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    for p in list.iter() {
        let _ = std::fs::remove_file(p);
    }
}

/// Temporary sibling `.NAME.tmp-PID-N` of `final_path` (`Err(final_path)` when it has no
/// file name).
pub fn temp_sibling(final_path: &Path) -> Result<PathBuf, PathBuf> {
    let name = final_path
        .file_name()
        .ok_or_else(|| final_path.to_path_buf())?;
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp_name = format!(
        ".{}.tmp-{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        n
    );
    let tmp = final_path.with_file_name(tmp_name);
    TEMPORARIES
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .push(tmp.clone());
    Ok(tmp)
}

/// Fsync the directory holding `path` (best effort: makes a rename durable on POSIX).
pub fn sync_parent_dir(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// A buffered output file committed by rename.
pub struct AtomicFile {
    final_path: PathBuf,
    temp_path: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Start writing `path` (through a temporary beside it).
    pub fn create(path: &Path) -> io::Result<AtomicFile> {
        let temp_path = temp_sibling(path).map_err(|p| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{} has no file name", p.display()),
            )
        })?;
        let file = File::create(&temp_path)?;
        Ok(AtomicFile {
            final_path: path.to_path_buf(),
            temp_path,
            writer: Some(BufWriter::with_capacity(1 << 20, file)),
        })
    }

    /// Flush, sync and rename onto the final name.
    pub fn commit(mut self) -> io::Result<()> {
        let w = self.writer.take().expect("AtomicFile committed twice");
        let done = (|| {
            let file = w.into_inner().map_err(|e| e.into_error())?;
            file.sync_all()?;
            drop(file);
            std::fs::rename(&self.temp_path, &self.final_path)
        })();
        match done {
            Ok(()) => {
                sync_parent_dir(&self.final_path);
                Ok(())
            }
            Err(e) => {
                let _ = std::fs::remove_file(&self.temp_path);
                Err(e)
            }
        }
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

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.temp_path);
        }
    }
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
}
