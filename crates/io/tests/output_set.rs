//! `OutputSet`: all files or none, and nothing left behind under a temporary name.

use aneumesh_io::{FileNameError, OutputSet};
use std::fs;
use std::path::{Path, PathBuf};

/// A fresh, empty directory for one test under Cargo's per-target scratch space.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("aneumesh-io-output-set").join(test);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// The names in `dir`, sorted; temporaries and backups would show up as dot files.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    names
}

fn set(files: &[(&str, &[u8])]) -> OutputSet {
    let mut s = OutputSet::new();
    for (name, bytes) in files {
        s.add(name, bytes.to_vec());
    }
    s
}

#[test]
fn file_names_keep_insertion_order() {
    let s = set(&[("b.vtp", b"1"), ("a.stl", b"2"), ("c.obj", b"3")]);
    assert_eq!(s.file_names(), ["b.vtp", "a.stl", "c.obj"]);
}

#[test]
fn commit_writes_every_file_and_creates_the_directory() {
    let root = scratch("writes_all");
    let dir = root.join("nested").join("out");
    let s = set(&[("lumen.vtp", b"<VTKFile/>"), ("wall.stl", b"solid wall\nendsolid wall\n")]);
    let paths = s.commit(&dir).unwrap();
    assert_eq!(paths, [dir.join("lumen.vtp"), dir.join("wall.stl")]);
    assert_eq!(fs::read(&paths[0]).unwrap(), b"<VTKFile/>");
    assert_eq!(fs::read(&paths[1]).unwrap(), b"solid wall\nendsolid wall\n");
    assert_eq!(listing(&dir), ["lumen.vtp", "wall.stl"]);
    fs::remove_dir_all(&root).unwrap();
}

#[test]
fn empty_set_only_creates_the_directory() {
    let root = scratch("empty");
    let dir = root.join("out");
    assert_eq!(OutputSet::new().commit(&dir).unwrap(), Vec::<PathBuf>::new());
    assert!(dir.is_dir());
    assert!(listing(&dir).is_empty());
    fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_regular_file_in_the_way_fails_and_leaves_nothing() {
    let root = scratch("blocked_dir");
    let blocker = root.join("out");
    fs::write(&blocker, b"not a directory").unwrap();
    for target in [blocker.clone(), blocker.join("sub")] {
        let s = set(&[("lumen.stl", b"x"), ("wall.stl", b"y")]);
        let err = s.commit(&target).unwrap_err();
        assert!(err.to_string().contains("cannot create output directory"), "{err}");
        assert_eq!(listing(&root), ["out"], "no temporary may be left behind");
        assert_eq!(fs::read(&blocker).unwrap(), b"not a directory");
    }
    fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_failing_rename_undoes_the_earlier_ones() {
    // A directory named like the last file makes its rename fail after the first two files
    // are already in place: the new one must go again and the replaced one get its old bytes.
    let dir = scratch("rename_fails");
    fs::write(dir.join("lumen.stl"), b"old lumen").unwrap();
    fs::create_dir(dir.join("wall.vtp")).unwrap();
    let s = set(&[("lumen.stl", b"new lumen"), ("fresh.obj", b"new"), ("wall.vtp", b"new wall")]);
    let err = s.commit(&dir).unwrap_err();
    assert!(err.to_string().contains("wall.vtp"), "{err}");
    assert_eq!(listing(&dir), ["lumen.stl", "wall.vtp"]);
    assert_eq!(fs::read(dir.join("lumen.stl")).unwrap(), b"old lumen");
    assert!(dir.join("wall.vtp").is_dir());
    assert!(listing(&dir.join("wall.vtp")).is_empty());
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_second_commit_replaces_the_files_of_the_first() {
    let dir = scratch("recommit");
    set(&[("lumen.vtp", b"first"), ("wall.vtp", b"first wall")]).commit(&dir).unwrap();
    set(&[("lumen.vtp", b"second run")]).commit(&dir).unwrap();
    assert_eq!(fs::read(dir.join("lumen.vtp")).unwrap(), b"second run");
    // Files the second run did not write are not its business.
    assert_eq!(fs::read(dir.join("wall.vtp")).unwrap(), b"first wall");
    assert_eq!(listing(&dir), ["lumen.vtp", "wall.vtp"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn commits_from_several_threads_do_not_collide() {
    // The same file names in one directory at once: each commit's temporaries are distinct,
    // so every commit succeeds and the file holds one complete version.
    let dir = scratch("threads");
    let versions: Vec<Vec<u8>> = (0..8).map(|i| vec![b'a' + i; 1000]).collect();
    std::thread::scope(|scope| {
        for v in &versions {
            let dir = &dir;
            scope.spawn(move || {
                let mut s = OutputSet::new();
                s.add("lumen.stl", v.clone());
                s.commit(dir).unwrap();
            });
        }
    });
    assert!(versions.contains(&fs::read(dir.join("lumen.stl")).unwrap()));
    assert_eq!(listing(&dir), ["lumen.stl"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn duplicate_names_fail_the_commit_and_write_nothing() {
    let root = scratch("duplicate");
    let dir = root.join("out");
    let s = set(&[("lumen.stl", b"a"), ("lumen.stl", b"b"), ("wall.stl", b"c")]);
    assert_eq!(s.refused(), Some(&FileNameError::Duplicate { name: "lumen.stl".into() }));
    // The first file keeps its bytes; later good files are still staged.
    assert_eq!(s.get("lumen.stl"), Some(&b"a"[..]));
    assert_eq!(s.file_names(), ["lumen.stl", "wall.stl"]);
    let e = s.commit(&dir).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
    assert!(e.to_string().contains("was added twice"), "{e}");
    let inner = e.get_ref().and_then(|i| i.downcast_ref::<FileNameError>());
    assert_eq!(inner, Some(&FileNameError::Duplicate { name: "lumen.stl".into() }));
    assert!(!dir.exists(), "a refused set must not even create the directory");
    fs::remove_dir_all(&root).unwrap();
}

#[test]
fn names_with_directories_are_refused() {
    for bad in
        ["", ".", "..", "sub/../lumen.stl", "sub/./a", "sub//a", "sub/", "..\\lumen.stl", "/abs.stl", "nul\0.stl"]
    {
        let mut s = OutputSet::new();
        assert_eq!(s.try_add(bad, vec![]), Err(FileNameError::NotPlain { name: bad.into() }), "{bad:?}");
        s.add(bad, vec![]);
        assert!(s.file_names().is_empty());
        let e = s.refused().unwrap().to_string();
        assert!(e.contains("not a plain file name, nor plain names joined by"), "{e}");
        let dir = scratch("not_plain").join("out");
        assert_eq!(s.commit(&dir).unwrap_err().kind(), std::io::ErrorKind::InvalidInput);
        assert!(!dir.exists());
    }
    let mut s = OutputSet::new();
    assert_eq!(s.try_add("lumen.stl", vec![]), Ok(()));
    assert_eq!(s.try_add("lumen.stl", vec![]), Err(FileNameError::Duplicate { name: "lumen.stl".into() }));
    // try_add keeps nothing for commit.
    assert!(s.refused().is_none());
}

/// Files in sub-folders (an OpenFOAM case): created by both commits, never beside a file of
/// the folder's name, and an earlier run's sub-folders are its own when its report names their
/// files.
#[test]
fn files_in_sub_folders() {
    use aneumesh_io::{is_not_a_run_dir, RunDir};
    let mut s = OutputSet::new();
    assert_eq!(s.try_add("constant/polyMesh/points", vec![]), Ok(()));
    for clash in ["constant", "constant/polyMesh", "constant/polyMesh/points/x"] {
        assert_eq!(s.try_add(clash, vec![]), Err(FileNameError::Duplicate { name: clash.into() }), "{clash}");
    }
    assert_eq!(s.try_add("constant/polyMeshes", vec![]), Ok(()));

    let root = scratch("sub_folders");
    let dir = root.join("out");
    let paths = set(&[("a/b/c.txt", b"abc"), ("d.txt", b"d")]).commit(&dir).unwrap();
    assert_eq!(paths, [dir.join("a/b/c.txt"), dir.join("d.txt")]);
    assert_eq!(fs::read(dir.join("a/b/c.txt")).unwrap(), b"abc");
    assert_eq!(listing(&dir.join("a/b")), ["c.txt"], "no temporary left in the sub-folder");

    let run = root.join("run");
    let report = "{\"tool\": \"aneumesh\", \"files\": [\"constant/polyMesh/points\", \"system/controlDict\"]}";
    let mut first = set(&[("constant/polyMesh/points", b"old"), ("system/controlDict", b"old")]);
    first.add("report.json", report.as_bytes().to_vec());
    RunDir::prepare(&run).unwrap().commit(&first).unwrap();
    assert_eq!(fs::read(run.join("constant/polyMesh/points")).unwrap(), b"old");
    // The earlier run's sub-folders hold only its files: replaceable, and replaced whole.
    let mut second = set(&[("lumen.stl", b"new")]);
    second.add("report.json", b"{\"tool\": \"aneumesh\", \"files\": [\"lumen.stl\"]}".to_vec());
    RunDir::prepare(&run).unwrap().commit(&first).unwrap();
    fs::write(run.join("constant/polyMesh/mine"), b"user").unwrap();
    let e = RunDir::prepare(&run).unwrap_err();
    assert!(is_not_a_run_dir(&e) && e.to_string().contains("constant"), "{e}");
    fs::remove_file(run.join("constant/polyMesh/mine")).unwrap();
    // A file of the same name as a run's file but in another folder is not the run's.
    fs::write(run.join("system/points"), b"user").unwrap();
    assert!(is_not_a_run_dir(&RunDir::prepare(&run).unwrap_err()));
    fs::remove_file(run.join("system/points")).unwrap();
    RunDir::prepare(&run).unwrap().commit(&second).unwrap();
    assert_eq!(listing(&run), ["lumen.stl", "report.json"]);
    fs::remove_dir_all(&root).unwrap();
}

/// `RunDir`: a run replaces an earlier run whole, never a folder aneumesh did not write, and
/// leaves nothing beside the target.
#[test]
fn run_dir_replaces_a_run_whole_and_refuses_foreign_folders() {
    use aneumesh_io::{is_not_a_run_dir, RunDir};
    let root = scratch("run_dir");
    let dir = root.join("out");
    let report = |files: &str| format!("{{\"tool\": \"aneumesh\", \"regions\": [{{\"files\": [{files}]}}]}}");
    let mut first = set(&[("ilt.stl", b"old ilt"), ("lumen.stl", b"old lumen")]);
    first.add("report.json", report("\"ilt.stl\", \"lumen.stl\"").into_bytes());
    RunDir::prepare(&dir).unwrap().commit(&first).unwrap();
    assert_eq!(listing(&dir), ["ilt.stl", "lumen.stl", "report.json"]);
    let mut second = set(&[("wall.stl", b"new wall")]);
    second.add("report.json", report("\"wall.stl\"").into_bytes());
    let prepared = RunDir::prepare(&dir).unwrap();
    assert_eq!(listing(&root).len(), 2, "the staging folder exists beside the target");
    prepared.commit(&second).unwrap();
    assert_eq!(listing(&dir), ["report.json", "wall.stl"]);
    assert_eq!(listing(&root), ["out"]);
    // Dropped unused: the staging folder goes.
    drop(RunDir::prepare(&dir).unwrap());
    assert_eq!(listing(&root), ["out"]);
    // A file the user added makes the folder not replaceable.
    fs::write(dir.join("notes.txt"), b"mine").unwrap();
    let e = RunDir::prepare(&dir).unwrap_err();
    assert!(is_not_a_run_dir(&e) && e.to_string().contains("notes.txt"), "{e}");
    // A folder without aneumesh's report.json is refused too.
    let foreign = root.join("foreign");
    fs::create_dir(&foreign).unwrap();
    fs::write(foreign.join("report.json"), b"{\"tool\": \"other\"}").unwrap();
    assert!(is_not_a_run_dir(&RunDir::prepare(&foreign).unwrap_err()));
    assert_eq!(listing(&root), ["foreign", "out"]);
    // remove_run removes a run of aneumesh, never anything else.
    assert!(!aneumesh_io::remove_run(&foreign).unwrap());
    fs::remove_file(dir.join("notes.txt")).unwrap();
    assert!(aneumesh_io::remove_run(&dir).unwrap());
    assert_eq!(listing(&root), ["foreign"]);
    fs::remove_dir_all(&root).unwrap();
}

/// Files in folders (`mesh/fluid/...`): written by both commits, and a run holding them is
/// replaced whole, unless a folder holds a file its report does not name.
#[test]
fn runs_with_folders_are_written_and_replaced() {
    use aneumesh_io::{is_not_a_run_dir, RunDir};
    let root = scratch("folders");
    let dir = root.join("out");
    let mut run = set(&[("mesh/fluid/mesh-complete.mesh.vtu", b"vtu"), ("mesh/fluid/mesh-surfaces/a.vtp", b"a")]);
    let report = "{\"tool\": \"aneumesh\", \"files\": [\"mesh/fluid/mesh-complete.mesh.vtu\", \"mesh/fluid/mesh-surfaces/a.vtp\"]}";
    run.add("report.json", report.as_bytes().to_vec());
    RunDir::prepare(&dir).unwrap().commit(&run).unwrap();
    assert_eq!(fs::read(dir.join("mesh/fluid/mesh-surfaces/a.vtp")).unwrap(), b"a");
    // The earlier run is ours, folders and all: replaced.
    RunDir::prepare(&dir).unwrap().commit(&run).unwrap();
    assert_eq!(listing(&dir), ["mesh", "report.json"]);
    // A file the report does not name, deep in a folder, makes the folder foreign.
    fs::write(dir.join("mesh/fluid/mesh-surfaces/notes.txt"), b"mine").unwrap();
    let e = RunDir::prepare(&dir).unwrap_err();
    assert!(is_not_a_run_dir(&e) && e.to_string().contains("mesh"), "{e}");
    // The per-file commit makes the folders too.
    let shared = root.join("shared");
    set(&[("a/b/c.txt", b"c")]).commit(&shared).unwrap();
    assert_eq!(fs::read(shared.join("a/b/c.txt")).unwrap(), b"c");
    assert_eq!(listing(&shared.join("a/b")), ["c.txt"]);
    fs::remove_dir_all(&root).unwrap();
}
