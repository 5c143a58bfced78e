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
    /// A part of the name (between `/`s) is empty, `.` or `..`, or contains `\` or a NUL byte.
    ///
    /// How to fix: give a plain file name, or plain folder names and a file name joined by
    /// `/`; the directory is given to `commit`.
    NotPlain { name: String },
    /// A file of this name was added before (the second would silently replace the first), or
    /// the name is a folder of a file added before, or the reverse.
    ///
    /// How to fix: give every file of a run its own name (two regions with one name, say).
    Duplicate { name: String },
}

impl std::fmt::Display for FileNameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FileNameError::NotPlain { name } => {
                write!(f, "OutputSet::add: {name:?} is not a plain file name, nor plain names joined by `/`")
            }
            FileNameError::Duplicate { name } => {
                write!(f, "OutputSet::add: {name:?} was added twice, or as a file and a folder")
            }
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

    /// Adds a file, `file_name` relative to the directory given to [`OutputSet::commit`]:
    /// a plain name, or plain names joined by `/` for a file in sub-folders (an OpenFOAM case's
    /// `constant/polyMesh/points`), which `commit` creates.
    ///
    /// A name with a part that is empty, `.` or `..`, or contains `\` or a NUL byte, a name
    /// that was already added, and a name that is a folder of another file's (or the reverse)
    /// is refused: the file is not staged, and the first refusal is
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
        let plain = |p: &str| !p.is_empty() && p != "." && p != ".." && !p.contains(['\\', '\0']);
        if !file_name.split('/').all(plain) {
            return Err(FileNameError::NotPlain { name: file_name.to_string() });
        }
        // `a/b` beside `a` would need `a` to be a file and a folder at once.
        let nested = |outer: &str, inner: &str| inner.strip_prefix(outer).is_some_and(|r| r.starts_with('/'));
        if self.files.iter().any(|(n, _)| n == file_name || nested(n, file_name) || nested(file_name, n)) {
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
    /// This is the per-file commit into a folder shared with other files (a cohort's manifests,
    /// a preview added to a case); a whole run uses [`RunDir`], which also removes the files
    /// of an older run.
    ///
    /// Step 1 writes each file to a hidden temporary name
    /// (`.<name>.aneumesh-<host>-<pid>-<start>-<n>.tmp`; temporaries of dead writers found in
    /// `dir` are removed first)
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
        clean_stale_temps(dir);
        let seq = COMMIT_SEQ.fetch_add(1, Ordering::Relaxed);
        let tok = token();
        // A file in sub-folders is staged in its own folder, where its rename is atomic.
        let stage_name = |name: &str, kind: &str| {
            let (folder, base) = name.rsplit_once('/').unwrap_or(("", name));
            dir.join(folder).join(format!(".{base}.aneumesh-{tok}-{seq}.{kind}"))
        };

        // Step 1: write every temporary (sub-folders are created and stay on failure).
        let mut temps: Vec<PathBuf> = Vec::with_capacity(self.files.len());
        for (name, bytes) in &self.files {
            let tmp = stage_name(name, "tmp");
            if let Err(e) = create_parent(&tmp).and_then(|_| write_new(&tmp, bytes)) {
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

/// Creates the folder of `path` if it is missing (for files in sub-folders).
fn create_parent(path: &Path) -> io::Result<()> {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => fs::create_dir_all(p),
        _ => Ok(()),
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

/// Removes the hidden temporaries and backups of [`OutputSet::commit`] that dead writers left in
/// `dir`.
fn clean_stale_temps(dir: &Path) {
    let Ok(rd) = fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let Some(entry) = e.file_name().to_str().map(str::to_string) else { continue };
        if !entry.starts_with('.') {
            continue;
        }
        let Some(rest) = entry.rsplit_once(".aneumesh-").map(|(_, r)| r) else { continue };
        let Some(rest) = rest.strip_suffix(".tmp").or_else(|| rest.strip_suffix(".bak")) else { continue };
        let Some((tok, seq)) = rest.rsplit_once('-') else { continue };
        if seq.parse::<u64>().is_ok() && !may_be_alive(tok) {
            let _ = fs::remove_file(e.path());
        }
    }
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

// ---------------------------------------------------------------------------------------------
// One whole run in one directory.
// ---------------------------------------------------------------------------------------------

/// The file whose presence (with `"tool": "aneumesh"` in it) marks a directory as a run of
/// aneumesh, one that a later run into the same `--out` may replace.
pub const RUN_MARKER: &str = "report.json";

/// Files aneumesh may have added to a run folder beyond those its `report.json` names (a
/// cohort case's `params.json` and `command.txt`, `aneumesh preview`'s image).
const KNOWN_EXTRA: [&str; 4] = ["report.json", "params.json", "command.txt", "preview.png"];

/// The largest `report.json` read to decide whether a folder is a run of aneumesh.
const MARKER_MAX_BYTES: u64 = 256 << 20;

/// Why a directory cannot receive a whole run: it exists, is not empty and was not written by
/// aneumesh (or holds files aneumesh did not write). Carried as the inner error of an
/// `io::Error` of kind `AlreadyExists`; front ends report it as bad input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NotARunDir {
    /// The directory.
    pub dir: PathBuf,
    /// What is wrong with it.
    pub reason: String,
}

impl std::fmt::Display for NotARunDir {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.dir.display(), self.reason)
    }
}

impl std::error::Error for NotARunDir {}

/// Whether `e` says that the target directory belongs to someone else ([`NotARunDir`]).
pub fn is_not_a_run_dir(e: &io::Error) -> bool {
    e.get_ref().is_some_and(|i| i.is::<NotARunDir>())
}

/// The staging directories and set-aside old runs of this process that are not yet in place
/// or removed; a signal handler removes them ([`abandon_staged`]). The lock is held across the
/// renames that swap a run into place, so a handler never sees half a swap.
static STAGED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn staged() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    STAGED.lock().unwrap_or_else(|p| p.into_inner())
}

fn unregister(list: &mut Vec<PathBuf>, p: &Path) {
    list.retain(|q| q != p);
}

/// Removes every staging directory and set-aside old run of this process, for a signal
/// handler that is about to exit: waits for a swap in progress to finish, so the target holds
/// the old or the new run, and keeps the lock (nothing is staged after it). Returns how many
/// were removed.
pub fn abandon_staged() -> usize {
    let mut list = staged();
    let n = list.len();
    for p in list.drain(..) {
        // The main thread may be removing the same tree (an old run after the swap), and two
        // removals racing make one fail on entries the other took: retry until it is gone.
        for _ in 0..1000 {
            if fs::remove_dir_all(&p).is_ok() || fs::symlink_metadata(&p).is_err() {
                break;
            }
        }
    }
    std::mem::forget(list);
    n
}

/// This process, as it appears in the names of its staging directories: host, pid and start
/// time (clock ticks after boot), so a later run can tell a dead writer's leftovers (removed)
/// from a live one's (kept), also with pids reused in containers and on other hosts of a
/// shared file system. Only `[A-Za-z0-9_]` appear in each part.
fn token() -> &'static str {
    static TOKEN: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TOKEN.get_or_init(|| {
        let pid = std::process::id();
        format!("{}-{pid}-{}", host(), start_time(pid).unwrap_or(0))
    })
}

fn host() -> String {
    let raw = fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| fs::read_to_string("/etc/hostname"))
        .unwrap_or_default();
    let h: String = raw.trim().chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).take(64).collect();
    if h.is_empty() {
        "host".into()
    } else {
        h
    }
}

/// The start time of process `pid` from `/proc/<pid>/stat` (field 22), on Linux.
fn start_time(pid: u32) -> Option<u64> {
    let stat = fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces or parentheses.
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(19)?.parse().ok()
}

/// Whether the writer named by `host-pid-start` may still be running. Only a writer on this
/// host whose pid is gone (or was reused by a later process) is known to be dead; without
/// `/proc` nothing is.
fn may_be_alive(tok: &str) -> bool {
    let mut parts = tok.split('-');
    let (Some(h), Some(pid), Some(start), None) = (parts.next(), parts.next(), parts.next(), parts.next()) else {
        return true;
    };
    let (Ok(pid), Ok(start)) = (pid.parse::<u32>(), start.parse::<u64>()) else {
        return true;
    };
    if h != host() || !Path::new("/proc/self/stat").exists() {
        return true;
    }
    start_time(pid) == Some(start)
}

const TMP_TAG: &str = ".aneumesh-tmp-";
const OLD_TAG: &str = ".aneumesh-old-";

/// `<name>.aneumesh-tmp-<token>-<n>` or `<name>.aneumesh-old-<token>-<n>` of `target_name`:
/// the writer's token, and whether it is an old run set aside.
fn sibling_of(entry: &str, target_name: &str) -> Option<(String, bool)> {
    let rest = entry.strip_prefix(target_name)?;
    let (rest, old) = match (rest.strip_prefix(TMP_TAG), rest.strip_prefix(OLD_TAG)) {
        (Some(r), _) => (r, false),
        (_, Some(r)) => (r, true),
        _ => return None,
    };
    // token = host-pid-start, then -n.
    let (tok, n) = rest.rsplit_once('-')?;
    n.parse::<u64>().ok()?;
    Some((tok.to_string(), old))
}

/// Removes the staging directories and set-aside old runs that dead writers left beside
/// `target`, restoring a set-aside old run first when a kill left `target` missing between the
/// two renames of a swap. Best effort: what cannot be removed stays for a later run.
fn clean_stale_siblings(target: &Path) {
    let (Some(parent), Some(name)) = (target.parent(), target.file_name().and_then(|n| n.to_str())) else {
        return;
    };
    let Ok(rd) = fs::read_dir(if parent.as_os_str().is_empty() { Path::new(".") } else { parent }) else {
        return;
    };
    let mut dead_old = Vec::new();
    let mut dead_tmp = Vec::new();
    for e in rd.flatten() {
        let Some(entry) = e.file_name().to_str().map(str::to_string) else { continue };
        if let Some((tok, old)) = sibling_of(&entry, name) {
            if !may_be_alive(&tok) {
                if old {
                    dead_old.push(parent.join(&entry));
                } else {
                    dead_tmp.push(parent.join(&entry));
                }
            }
        }
    }
    dead_old.sort();
    if fs::symlink_metadata(target).is_err() {
        if let Some(old) = dead_old.pop() {
            let _ = fs::rename(&old, target);
        }
    }
    for p in dead_old.iter().chain(&dead_tmp) {
        let _ = fs::remove_dir_all(p);
    }
}

/// Every stale staging directory or set-aside old run of dead writers directly in `dir`
/// (any target name): what a cohort folder collects when its case writers are killed.
pub fn clean_stale_in(dir: &Path) {
    let Ok(rd) = fs::read_dir(dir) else { return };
    let mut targets = std::collections::BTreeSet::new();
    for e in rd.flatten() {
        let Some(entry) = e.file_name().to_str().map(str::to_string) else { continue };
        for tag in [TMP_TAG, OLD_TAG] {
            if let Some(i) = entry.find(tag) {
                targets.insert(entry[..i].to_string());
            }
        }
    }
    for t in targets {
        if !t.is_empty() {
            clean_stale_siblings(&dir.join(t));
        }
    }
}

/// Checks that `dir` may be replaced by a run: missing, an empty directory, or a run of
/// aneumesh (its [`RUN_MARKER`] says `"tool": "aneumesh"`) holding only files that run wrote.
fn check_replaceable(dir: &Path) -> io::Result<bool> {
    let meta = match fs::metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(with_context(e, format!("cannot inspect {}", dir.display()))),
    };
    let refuse = |reason: String| {
        Err(io::Error::new(io::ErrorKind::AlreadyExists, NotARunDir { dir: dir.to_path_buf(), reason }))
    };
    if !meta.is_dir() {
        return refuse("exists and is not a directory; remove it or choose another --out".into());
    }
    let mut entries = Vec::new();
    for e in fs::read_dir(dir).map_err(|e| with_context(e, format!("cannot list {}", dir.display())))? {
        let e = e.map_err(|e| with_context(e, format!("cannot list {}", dir.display())))?;
        entries
            .push((e.file_name().to_string_lossy().into_owned(), e.file_type().map(|t| t.is_file()).unwrap_or(false)));
    }
    if entries.is_empty() {
        return Ok(true);
    }
    let marker = dir.join(RUN_MARKER);
    let report = fs::metadata(&marker)
        .ok()
        .filter(|m| m.is_file() && m.len() <= MARKER_MAX_BYTES)
        .and_then(|_| fs::read(&marker).ok())
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .filter(|v| v.get("tool").and_then(|t| t.as_str()) == Some("aneumesh"));
    let Some(report) = report else {
        return refuse(format!(
            "is not empty and was not written by aneumesh (no {RUN_MARKER} of aneumesh in it); \
             aneumesh replaces only its own runs: choose another --out, or empty it"
        ));
    };
    let mut names = std::collections::BTreeSet::new();
    collect_strings(&report, &mut names);
    let ours = |n: &str, is_file: bool| {
        if is_file {
            KNOWN_EXTRA.contains(&n) || names.contains(n)
        } else {
            folder_is_ours(&dir.join(n), n, &names, 0)
        }
    };
    let mut foreign: Vec<&str> =
        entries.iter().filter(|(n, is_file)| !ours(n, *is_file)).map(|(n, _)| n.as_str()).collect();
    if !foreign.is_empty() {
        foreign.sort_unstable();
        let shown: Vec<&str> = foreign.iter().take(5).copied().collect();
        let more = if foreign.len() > 5 { format!(" and {} more", foreign.len() - 5) } else { String::new() };
        return refuse(format!(
            "holds an earlier run of aneumesh and also {} that it did not write ({}{more}); a new run \
             replaces the whole folder, so move them out first or choose another --out",
            if foreign.len() == 1 { "an entry" } else { "entries" },
            shown.join(", ")
        ));
    }
    Ok(true)
}

/// The deepest sub-folder of a run that [`folder_is_ours`] looks into (an OpenFOAM case's
/// `constant/polyMesh` is two deep).
const MAX_RUN_DEPTH: usize = 4;

/// Whether the sub-folder `path` (`rel` relative to the run) is a run's own: not empty, and
/// holding only files whose relative paths the report names and such folders. Links are
/// neither (never followed), and folders deeper than [`MAX_RUN_DEPTH`] are foreign.
fn folder_is_ours(path: &Path, rel: &str, names: &std::collections::BTreeSet<&str>, depth: usize) -> bool {
    if depth >= MAX_RUN_DEPTH {
        return false;
    }
    let Ok(rd) = fs::read_dir(path) else { return false };
    let mut any = false;
    for e in rd {
        let Ok(e) = e else { return false };
        let (Some(name), Ok(t)) = (e.file_name().to_str().map(str::to_string), e.file_type()) else { return false };
        let sub = format!("{rel}/{name}");
        let ok = if t.is_file() {
            names.contains(sub.as_str())
        } else {
            t.is_dir() && folder_is_ours(&e.path(), &sub, names, depth + 1)
        };
        if !ok {
            return false;
        }
        any = true;
    }
    any
}

fn collect_strings<'a>(v: &'a serde_json::Value, out: &mut std::collections::BTreeSet<&'a str>) {
    match v {
        serde_json::Value::String(s) => {
            // Files are named by their plain name (or a path whose last part is it); files in
            // sub-folders by their path relative to the run.
            out.insert(s.rsplit(['/', '\\']).next().unwrap_or(s));
            out.insert(s);
        }
        serde_json::Value::Array(a) => a.iter().for_each(|x| collect_strings(x, out)),
        serde_json::Value::Object(m) => m.values().for_each(|x| collect_strings(x, out)),
        _ => {}
    }
}

/// Removes `dir` if it is a run of aneumesh that holds only its own files (or an empty
/// folder), and returns whether it did; anything else is left alone (`Ok(false)`). The folder
/// is first renamed to a staging name, so a kill during the removal leaves a leftover that the
/// next run removes, never half a run under the folder's name.
pub fn remove_run(dir: &Path) -> io::Result<bool> {
    match check_replaceable(dir) {
        Ok(true) => {}
        Ok(false) => return Ok(false),
        Err(e) if is_not_a_run_dir(&e) => return Ok(false),
        Err(e) => return Err(e),
    }
    let target = absolute(dir)?;
    let name = target.file_name().unwrap_or_default().to_string_lossy().into_owned();
    let doomed =
        target.with_file_name(format!("{name}{TMP_TAG}{}-{}", token(), COMMIT_SEQ.fetch_add(1, Ordering::Relaxed)));
    {
        let mut list = staged();
        fs::rename(&target, &doomed).map_err(|e| with_context(e, format!("cannot remove {}", target.display())))?;
        list.push(doomed.clone());
    }
    let r = fs::remove_dir_all(&doomed);
    unregister(&mut staged(), &doomed);
    r.map(|_| true).map_err(|e| with_context(e, format!("cannot remove {}", target.display())))
}

/// A directory that is to receive one whole run, prepared before the run is computed.
///
/// [`RunDir::prepare`] removes what dead writers left beside the target, checks that the
/// target may be replaced (missing, empty, or an earlier run of aneumesh holding only its own
/// files; anything else is refused with an error of kind `AlreadyExists`, see
/// [`is_not_a_run_dir`]) and creates a staging directory beside it,
/// `<target>.aneumesh-tmp-<host>-<pid>-<start>-<n>`, so an unwritable location fails before
/// any computation. [`RunDir::commit`] writes every file into the staging directory, flushes
/// them, and swaps it with the target: on Linux in one `renameat2(RENAME_EXCHANGE)`, so the
/// target holds the old or the new run at every instant; elsewhere (or on a file system
/// without it) by renaming the old run aside (`<target>.aneumesh-old-...`) and the new one into
/// place, where a kill between the two renames leaves the target missing and the next run
/// restores the old one before anything else. The old run is then removed. Files of the old
/// run that the new one does not have are gone with it.
///
/// Dropping a prepared directory that was not committed removes its staging directory.
#[derive(Debug)]
pub struct RunDir {
    target: PathBuf,
    staging: PathBuf,
    done: bool,
}

impl RunDir {
    /// Prepares `dir` to receive a run (see [`RunDir`]).
    pub fn prepare(dir: &Path) -> io::Result<RunDir> {
        let target = absolute(dir)?;
        if target.parent().is_none() || target.file_name().is_none() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{}: a run needs a directory of its own (not the root)", dir.display()),
            ));
        }
        let parent = target.parent().unwrap_or(Path::new("/")).to_path_buf();
        fs::create_dir_all(&parent)
            .map_err(|e| with_context(e, format!("cannot create output directory {}", parent.display())))?;
        clean_stale_siblings(&target);
        check_replaceable(&target)?;
        let name = target.file_name().unwrap_or_default().to_string_lossy().into_owned();
        let seq = COMMIT_SEQ.fetch_add(1, Ordering::Relaxed);
        let staging = parent.join(format!("{name}{TMP_TAG}{}-{seq}", token()));
        {
            let mut list = staged();
            fs::create_dir(&staging)
                .map_err(|e| with_context(e, format!("cannot create a staging directory in {}", parent.display())))?;
            list.push(staging.clone());
        }
        Ok(RunDir { target, staging, done: false })
    }

    /// The target directory (absolute).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes `files` into the staging directory and swaps it into place (see [`RunDir`]).
    /// Returns the files' final paths, in the order they were added. On an error the target
    /// keeps the old run (or stays missing) and the staging directory is removed.
    pub fn commit(mut self, files: &OutputSet) -> io::Result<Vec<PathBuf>> {
        if let Some(e) = &files.refused {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, e.clone()));
        }
        for (name, bytes) in &files.files {
            let p = self.staging.join(name);
            // Each file is written under the staging list's lock: a signal handler that has
            // taken it (and keeps it) is never racing a write into the folder it removes, which
            // could otherwise leave a file behind in it after its last attempt.
            let _writing = staged();
            create_parent(&p)
                .and_then(|_| write_new(&p, bytes))
                .map_err(|e| with_context(e, format!("cannot write {}", p.display())))?;
        }
        sync_dir(&self.staging);
        // The target may have changed since `prepare` (another run into it): check again.
        check_replaceable(&self.target)?;
        self.swap()?;
        self.done = true;
        if let Some(parent) = self.target.parent() {
            sync_dir(parent);
        }
        Ok(files.files.iter().map(|(n, _)| self.target.join(n)).collect())
    }

    fn swap(&mut self) -> io::Result<()> {
        let mut list = staged();
        let exists = fs::symlink_metadata(&self.target).is_ok();
        if exists && exchange(&self.staging, &self.target).is_ok() {
            // The staging path now holds the old run: remove it (still registered, so a
            // signal handler would remove it too).
            drop(list);
            let _ = fs::remove_dir_all(&self.staging);
            unregister(&mut staged(), &self.staging);
            return Ok(());
        }
        let name = self.target.file_name().unwrap_or_default().to_string_lossy().into_owned();
        let old = self.staging.with_file_name(format!(
            "{name}{OLD_TAG}{}-{}",
            token(),
            COMMIT_SEQ.fetch_add(1, Ordering::Relaxed)
        ));
        let aside = if exists {
            match fs::rename(&self.target, &old) {
                Ok(()) => {
                    list.push(old.clone());
                    true
                }
                Err(e) if e.kind() == io::ErrorKind::NotFound => false,
                Err(e) => return Err(with_context(e, format!("cannot move the old {} aside", self.target.display()))),
            }
        } else {
            false
        };
        if let Err(e) = fs::rename(&self.staging, &self.target) {
            if aside && fs::rename(&old, &self.target).is_ok() {
                unregister(&mut list, &old);
            }
            return Err(with_context(e, format!("cannot move the new run into {}", self.target.display())));
        }
        unregister(&mut list, &self.staging);
        drop(list);
        if aside {
            let _ = fs::remove_dir_all(&old);
            unregister(&mut staged(), &old);
        }
        Ok(())
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_dir_all(&self.staging);
            unregister(&mut staged(), &self.staging);
        }
    }
}

/// `dir` made absolute (relative to the current directory) and with a symbolic link at its end
/// resolved, so the swap replaces the folder the link points to, not the link.
fn absolute(dir: &Path) -> io::Result<PathBuf> {
    if let Ok(m) = fs::symlink_metadata(dir) {
        if m.file_type().is_symlink() {
            return fs::canonicalize(dir).map_err(|e| with_context(e, format!("cannot resolve {}", dir.display())));
        }
    }
    let abs = if dir.is_absolute() { dir.to_path_buf() } else { std::env::current_dir()?.join(dir) };
    // Lexically drop `.` and resolve `..` against what precedes it (no link is followed).
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    Ok(out)
}

/// Exchanges two directories atomically (Linux `renameat2(RENAME_EXCHANGE)`).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use rustix::fs::{renameat_with, RenameFlags, CWD};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(io::Error::from)
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> io::Result<()> {
    Err(io::Error::new(io::ErrorKind::Unsupported, "no atomic exchange"))
}
