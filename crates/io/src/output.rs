//! Atomic staging of the files of one run.

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The files of one run, collected in memory and written together by [`OutputSet::commit`].
///
/// Files are committed in the order they were added, and [`OutputSet::file_names`] lists them
/// in that order. A file that cannot be added (see [`OutputSet::add`]) is not staged; the set
/// remembers the first such refusal and [`OutputSet::commit`] reports it without writing
/// anything, so a bad name never leaves half a run on disk.
#[derive(Clone, Debug, Default)]
pub struct OutputSet {
    files: Vec<(String, Vec<u8>)>,
    refused: Option<FileNameError>,
}

/// Why a file was not added to an [`OutputSet`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FileNameError {
    /// The name is empty, `.` or `..`, or contains a path separator (`/` or `\`) or a NUL byte.
    ///
    /// How to fix: give a plain file name; the directory is given to `commit`.
    NotPlain { name: String },
    /// A file of this name was added before; the second would silently replace the first.
    ///
    /// How to fix: give every file of a run its own name (two regions with one name, say).
    Duplicate { name: String },
}

impl std::fmt::Display for FileNameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FileNameError::NotPlain { name } => {
                write!(f, "OutputSet::add: {name:?} is not a plain file name (no directories allowed)")
            }
            FileNameError::Duplicate { name } => write!(f, "OutputSet::add: {name:?} was added twice"),
        }
    }
}

impl std::error::Error for FileNameError {}

/// Tells apart the temporaries of commits running at the same time in one process (tests, or
/// a library user writing several cases in parallel); the process id separates processes.
static COMMIT_SEQ: AtomicU64 = AtomicU64::new(0);

impl OutputSet {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a file, `file_name` relative to the directory given to [`OutputSet::commit`].
    ///
    /// A name that is empty, `.` or `..`, contains a path separator (`/` or `\`) or a NUL
    /// byte, or was already added is refused: the file is not staged, and the first refusal is
    /// kept for [`OutputSet::commit`] to report (and [`OutputSet::refused`] to show). A
    /// duplicate would otherwise mean one region's file silently replaces another's. Names
    /// differing only in case are accepted, although they collide on case-insensitive file
    /// systems. Use [`OutputSet::try_add`] to see a refusal at once.
    pub fn add(&mut self, file_name: &str, bytes: Vec<u8>) {
        if let Err(e) = self.try_add(file_name, bytes) {
            self.refused.get_or_insert(e);
        }
    }

    /// [`OutputSet::add`], returning a refusal instead of keeping it for `commit`.
    pub fn try_add(&mut self, file_name: &str, bytes: Vec<u8>) -> Result<(), FileNameError> {
        if file_name.is_empty() || file_name == "." || file_name == ".." || file_name.contains(['/', '\\', '\0']) {
            return Err(FileNameError::NotPlain { name: file_name.to_string() });
        }
        if self.files.iter().any(|(n, _)| n == file_name) {
            return Err(FileNameError::Duplicate { name: file_name.to_string() });
        }
        self.files.push((file_name.to_string(), bytes));
        Ok(())
    }

    /// The first file that [`OutputSet::add`] refused, if any.
    pub fn refused(&self) -> Option<&FileNameError> {
        self.refused.as_ref()
    }

    /// The bytes staged under `file_name`, if any (a cohort reuses a case's preview for its
    /// contact sheet without reading it back from disk).
    pub fn get(&self, file_name: &str) -> Option<&[u8]> {
        self.files.iter().find(|(n, _)| n == file_name).map(|(_, b)| b.as_slice())
    }

    /// The names added so far, in the order they were added.
    pub fn file_names(&self) -> Vec<String> {
        self.files.iter().map(|(n, _)| n.clone()).collect()
    }

    /// Writes every file into `dir` (created with its parents if missing) and returns their
    /// paths, in the order the files were added.
    ///
    /// Step 1 writes each file to a hidden temporary name (`.<name>.aneumesh-<pid>-<n>.tmp`)
    /// in `dir` itself, because a rename is only atomic within one file system, and flushes it
    /// to disk. Step 2, reached only when every write succeeded, renames the temporaries over
    /// their final names. Readers therefore see each file either old or complete, never
    /// partly written.
    ///
    /// On failure nothing new is left behind: in step 1 the temporaries are removed; in step 2
    /// (a rename failing, e.g. because a directory has the target's name) the files renamed so
    /// far are taken back, new ones removed and replaced ones restored from a hard-link backup
    /// taken just before their rename. On a file system without hard links a replaced file
    /// cannot be restored and keeps its new content; the error is still returned.
    ///
    /// If [`OutputSet::add`] refused a file, nothing is written (not even the directory) and
    /// the error has kind `InvalidInput` and the [`FileNameError`] as its inner error.
    ///
    /// The set is only read, so a caller that keeps it (the Python package's `Model.write`)
    /// writes without copying the files first.
    pub fn commit(&self, dir: &Path) -> io::Result<Vec<PathBuf>> {
        if let Some(e) = &self.refused {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, e.clone()));
        }
        fs::create_dir_all(dir)
            .map_err(|e| with_context(e, format!("cannot create output directory {}", dir.display())))?;
        let seq = COMMIT_SEQ.fetch_add(1, Ordering::Relaxed);
        let pid = std::process::id();
        let stage_name = |name: &str, kind: &str| dir.join(format!(".{name}.aneumesh-{pid}-{seq}.{kind}"));

        // Step 1: write every temporary.
        let mut temps: Vec<PathBuf> = Vec::with_capacity(self.files.len());
        for (name, bytes) in &self.files {
            let tmp = stage_name(name, "tmp");
            if let Err(e) = write_new(&tmp, bytes) {
                remove_all(&temps);
                return Err(with_context(e, format!("cannot write {}", tmp.display())));
            }
            temps.push(tmp);
        }

        // Step 2: rename them into place, remembering how to undo each rename.
        struct Done {
            target: PathBuf,
            existed: bool,
            backup: Option<PathBuf>,
        }
        let mut done: Vec<Done> = Vec::with_capacity(self.files.len());
        for (i, (name, _)) in self.files.iter().enumerate() {
            let target = dir.join(name);
            let existed = fs::symlink_metadata(&target).is_ok();
            let backup = if existed {
                let b = stage_name(name, "bak");
                fs::hard_link(&target, &b).ok().map(|_| b)
            } else {
                None
            };
            if let Err(e) = fs::rename(&temps[i], &target) {
                if let Some(b) = &backup {
                    let _ = fs::remove_file(b);
                }
                // Undo in reverse order; errors are ignored because the original error is
                // the one worth reporting and there is nothing better to do on a second one.
                for d in done.iter().rev() {
                    match &d.backup {
                        Some(b) => {
                            let _ = fs::rename(b, &d.target);
                        }
                        None if !d.existed => {
                            let _ = fs::remove_file(&d.target);
                        }
                        None => {}
                    }
                }
                remove_all(&temps[i..]);
                return Err(with_context(e, format!("cannot move {} into place", target.display())));
            }
            done.push(Done { target, existed, backup });
        }
        for d in &done {
            if let Some(b) = &d.backup {
                let _ = fs::remove_file(b);
            }
        }
        sync_dir(dir);
        Ok(done.into_iter().map(|d| d.target).collect())
    }
}

/// Creates `path` (failing if it exists, so a foreign file is never clobbered), writes `bytes`
/// and flushes them to disk, so that a crash after the rename cannot leave an empty file under
/// the final name. Removes the file again if anything after its creation fails.
fn write_new(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = OpenOptions::new().write(true).create_new(true).open(path)?;
    let r = f.write_all(bytes).and_then(|_| f.sync_all());
    if r.is_err() {
        drop(f);
        let _ = fs::remove_file(path);
    }
    r
}

fn remove_all(paths: &[PathBuf]) {
    for p in paths {
        let _ = fs::remove_file(p);
    }
}

/// Makes the renames durable. Best effort: the files are already in place, so a failure here
/// must not turn a successful run into a reported failure.
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// Keeps the error kind (callers match on it) while saying which path failed.
fn with_context(e: io::Error, what: String) -> io::Error {
    io::Error::new(e.kind(), format!("{what}: {e}"))
}
