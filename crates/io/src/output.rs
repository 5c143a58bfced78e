//! Atomic staging of the files of one run.

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The files of one run, collected in memory and written together by [`OutputSet::commit`].
///
/// Files are committed in the order they were added, and [`OutputSet::file_names`] lists them
/// in that order.
#[derive(Clone, Debug, Default)]
pub struct OutputSet {
    files: Vec<(String, Vec<u8>)>,
}

/// Tells apart the temporaries of commits running at the same time in one process (tests, or
/// a library user writing several cases in parallel); the process id separates processes.
static COMMIT_SEQ: AtomicU64 = AtomicU64::new(0);

impl OutputSet {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a file, `file_name` relative to the directory given to [`OutputSet::commit`].
    ///
    /// # Panics
    ///
    /// If `file_name` is empty, `.` or `..`, contains a path separator (`/` or `\`) or a NUL
    /// byte, or was already added. These are bugs in the caller, which builds names from
    /// region names and extensions, not user input; a duplicate would otherwise mean one
    /// region's file silently replaces another's. Names differing only in case are accepted,
    /// although they collide on case-insensitive file systems.
    pub fn add(&mut self, file_name: &str, bytes: Vec<u8>) {
        assert!(
            !file_name.is_empty() && file_name != "." && file_name != ".." && !file_name.contains(['/', '\\', '\0']),
            "OutputSet::add: {file_name:?} is not a plain file name (no directories allowed)"
        );
        assert!(!self.files.iter().any(|(n, _)| n == file_name), "OutputSet::add: {file_name:?} was added twice");
        self.files.push((file_name.to_string(), bytes));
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
    pub fn commit(&self, dir: &Path) -> io::Result<Vec<PathBuf>> {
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
