//! `aneumesh boolean` and `aneumesh cut`: mesh booleans of STL solids through the `csg` crate.
//!
//! Inputs are read whole, validated by the boolean (a defect, a self-intersection included,
//! names the input and its file), and the result is written through an `OutputSet`, so a failed
//! run writes nothing: the output's and the report's folders are checked before anything is
//! computed. Pieces of A carry face id 1, pieces of B 2, a cut's cap 3; the ASCII STL has one
//! solid per id ("a", "b", "cap"), and an empty result is the empty solid `solid empty_no_facets`
//! (binary: a header and a count of 0), both of which the STL reader reads back as empty.

use crate::args::{Command, CsgOutArgs};
use aneumesh::Error as Failure;
use aneumesh::Named;
use aneumesh_core::TriMesh;
use aneumesh_io::{OutputSet, Surface};
use csg::CsgError;
use glam::DVec3;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Instant;

const FACE_A: u32 = 1;
const FACE_B: u32 = 2;
const FACE_CAP: u32 = 3;

fn face_name(id: u32) -> String {
    match id {
        FACE_A => "a".into(),
        FACE_B => "b".into(),
        FACE_CAP => "cap".into(),
        _ => format!("face_{id}"),
    }
}

fn read(path: &Path, face: u32) -> Result<TriMesh, Failure> {
    let bytes = std::fs::read(path).map_err(|e| Failure::Input(format!("{}: cannot read: {e}", path.display())))?;
    let mut m = aneumesh_io::read::read_stl(&bytes)
        .map_err(|e| Failure::Input(format!("{}: not a valid STL: {e}", path.display())))?;
    m.face_ids.iter_mut().for_each(|f| *f = face);
    Ok(m)
}

/// Parses "x,y,z" for the field `name`.
fn vec3(name: &str, text: &str) -> Result<DVec3, Failure> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let bad = || Failure::Input(format!("{name} = {text:?}: give three finite numbers as x,y,z"));
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut v = [0.0; 3];
    for (x, p) in v.iter_mut().zip(parts) {
        *x = p.parse::<f64>().map_err(|_| bad())?;
        if !x.is_finite() {
            return Err(bad());
        }
    }
    Ok(DVec3::from_array(v))
}

/// Maps a boolean's error to the exit code convention; `inputs` names the inputs A and B
/// (argument and file; a cut has only A, its B being the plane's own prism).
fn failure(e: CsgError, inputs: &[(&str, &Path)]) -> Failure {
    let name = |input: &str| {
        let k = if input == "B" { 1 } else { 0 };
        match inputs.get(k) {
            Some((arg, file)) => format!("{} ({arg})", file.display()),
            None => format!("input {input}"),
        }
    };
    match e {
        CsgError::Invalid { input, problem } => Failure::Input(format!("{}: {problem}", name(input))),
        CsgError::SelfIntersecting { input, triangles: (i, j) } => Failure::Input(format!(
            "{}: the surface intersects itself: its triangles {i} and {j} cross (0-based, in file order); {}",
            name(input),
            csg::SELF_INTERSECTING_FIX
        )),
        CsgError::BadPlane(m) => Failure::Input(format!("cut plane (--origin, --normal): {m}")),
        CsgError::Robustness { input, defects } if input.len() == 1 => Failure::Geometry(format!(
            "{defects} triangles of {} could not be retriangulated consistently after rounding intersection points; perturb an input slightly and report the case",
            name(input)
        )),
        e @ CsgError::Robustness { .. } => Failure::Geometry(e.to_string()),
    }
}

pub fn run(cmd: &Command) -> Result<(), Failure> {
    let out_args = match cmd {
        Command::Boolean(a) => &a.output,
        Command::Cut(a) => &a.output,
        _ => unreachable!("only boolean and cut reach here"),
    };
    let pool = aneumesh::thread_pool(out_args.threads)?;
    pool.install(|| run_in_pool(cmd, out_args))
}

/// What a boolean or cut computed, for the file and the report.
struct Computed {
    result: csg::Boolean,
    inputs: Vec<serde_json::Value>,
    op_name: &'static str,
    t_read: f64,
    t_op: f64,
}

/// Reads the inputs and runs the boolean or the cut.
fn compute(cmd: &Command, t0: Instant) -> Result<Computed, Failure> {
    match cmd {
        Command::Boolean(a) => {
            let (ma, mb) = (read(&a.a, FACE_A)?, read(&a.b, FACE_B)?);
            let t_read = t0.elapsed().as_secs_f64();
            let t = Instant::now();
            let result = csg::boolean(&ma, &mb, a.op).map_err(|e| failure(e, &[("A", &a.a), ("B", &a.b)]))?;
            let t_op = t.elapsed().as_secs_f64();
            let inputs = vec![summary(&a.a, &ma), summary(&a.b, &mb)];
            Ok(Computed { result, inputs, op_name: a.op.name(), t_read, t_op })
        }
        Command::Cut(a) => {
            let origin = vec3("origin", &a.origin)?;
            let normal = vec3("normal", &a.normal)?;
            if normal.length_squared() == 0.0 {
                return Err(Failure::Input(format!("normal = {:?}: the normal must not be zero", a.normal)));
            }
            let m = read(&a.input, FACE_A)?;
            let t_read = t0.elapsed().as_secs_f64();
            let t = Instant::now();
            let result = csg::cut(&m, origin, normal, FACE_CAP).map_err(|e| failure(e, &[("INPUT", &a.input)]))?;
            let t_op = t.elapsed().as_secs_f64();
            Ok(Computed { result, inputs: vec![summary(&a.input, &m)], op_name: "cut", t_read, t_op })
        }
        _ => Err(Failure::Input("not a boolean or cut command".into())),
    }
}

/// The empty solid in ASCII STL. The name holds "facet" because the STL reader tells ASCII
/// from binary by `solid` at the start and "facet" in the text; it reads this back as empty.
const EMPTY_ASCII_STL: &str = "solid empty_no_facets\nendsolid empty_no_facets\n";

/// Where the files go: the output's folder and name, and the report's when there is one (in
/// the same commit when it shares the output's folder). Checked before any work, so that a bad
/// path fails before the boolean and leaves nothing written.
struct Targets {
    dir: PathBuf,
    name: String,
    report: Option<(PathBuf, String)>,
}

fn targets(o: &CsgOutArgs) -> Result<Targets, Failure> {
    let (dir, name) = split(&o.out, "out")?;
    let report = o.report.as_deref().map(|r| split(r, "report")).transpose()?;
    if let Some((rdir, rname)) = &report {
        if *rname == name && same_dir(rdir, &dir) {
            return Err(Failure::Input(format!(
                "report = {}: the report would overwrite the output {}; give it another path",
                o.report.as_deref().unwrap_or(Path::new("")).display(),
                o.out.display()
            )));
        }
    }
    writable(&dir, "out", &o.out)?;
    if let Some((rdir, _)) = &report {
        writable(rdir, "report", o.report.as_deref().unwrap_or(Path::new("")))?;
    }
    Ok(Targets { dir, name, report })
}

fn same_dir(a: &Path, b: &Path) -> bool {
    a == b || matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// Checks that a file can be written in `dir`: its nearest existing ancestor (the commit
/// creates the missing folders below it) must be a folder a file can be created in, which an
/// empty probe file, removed at once, shows. Names the argument `arg` and its value `path`.
fn writable(dir: &Path, arg: &str, path: &Path) -> Result<(), Failure> {
    let fail = |why: String| Failure::Io(format!("{arg} = {}: cannot write there: {why}", path.display()));
    let mut existing = dir;
    while !existing.exists() {
        match existing.parent() {
            Some(p) if !p.as_os_str().is_empty() => existing = p,
            _ => {
                existing = Path::new(".");
                break;
            }
        }
    }
    if !existing.is_dir() {
        return Err(fail(format!("{} is not a folder", existing.display())));
    }
    let probe = existing.join(format!(".aneumesh-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
        Err(e) => Err(fail(format!("{}: {e}", existing.display()))),
    }
}

fn run_in_pool(cmd: &Command, o: &CsgOutArgs) -> Result<(), Failure> {
    let t0 = Instant::now();
    let Targets { dir, name, report: report_target } = targets(o)?;
    let Computed { result, inputs, op_name, t_read, t_op } = compute(cmd, t0)?;
    let mesh = &result.mesh;
    let gids: Vec<u32> = (1..=mesh.positions.len() as u32).collect();
    let surface = Surface { name: "boolean", mesh, global_node_ids: &gids, face_name: &face_name };
    surface.validate().map_err(|e| Failure::Geometry(format!("result cannot be written: {e:?}")))?;
    let bytes = if o.binary {
        aneumesh_io::stl_binary(&surface)
    } else if mesh.triangles.is_empty() {
        Ok(EMPTY_ASCII_STL.as_bytes().to_vec())
    } else {
        aneumesh_io::stl_ascii(&surface, true).map(String::into_bytes)
    }
    .map_err(|e| Failure::Geometry(format!("result cannot be written: {e}")))?;
    let t_write = t0.elapsed().as_secs_f64();
    let mut files = OutputSet::new();
    files.add(&name, bytes);
    let report = json!({
        "units": "mm",
        "operation": op_name,
        "inputs": inputs,
        "output": {
            "path": o.out.display().to_string(),
            "triangles": mesh.triangles.len(),
            "vertices": mesh.positions.len(),
            "volume": mesh.signed_volume(),
            "empty": mesh.triangles.is_empty(),
            "triangles_from_a": result.provenance.iter().filter(|s| s.input == 0).count(),
            "triangles_from_b": result.provenance.iter().filter(|s| s.input == 1).count(),
        },
        "time_s": { "read": t_read, "boolean": t_op, "total_before_write": t_write },
    });
    let text = serde_json::to_string_pretty(&report).unwrap_or_default() + "\n";
    // The report goes in the same commit when it shares the output's folder, so both appear
    // together or neither does; elsewhere it is committed right after the mesh (its folder was
    // checked before the boolean).
    let mut later = None;
    if let Some((rdir, rname)) = report_target {
        if same_dir(&rdir, &dir) {
            files.add(&rname, text.into_bytes());
        } else {
            let mut s = OutputSet::new();
            s.add(&rname, text.into_bytes());
            later = Some((rdir, s));
        }
    }
    files.commit(&dir).map_err(|e| Failure::Io(format!("writing {}: {e}", o.out.display())))?;
    if let Some((rdir, s)) = later {
        s.commit(&rdir).map_err(|e| Failure::Io(format!("writing {}: {e}", rdir.display())))?;
    }
    if o.verbose {
        eprintln!(
            "{op_name}: {} triangles, volume {:.6} mm^3, boolean {:.3} s",
            mesh.triangles.len(),
            mesh.signed_volume(),
            t_op
        );
    }
    Ok(())
}

fn summary(path: &Path, m: &TriMesh) -> serde_json::Value {
    json!({ "path": path.display().to_string(), "triangles": m.triangles.len(), "volume": m.signed_volume() })
}

/// The folder and file name of an output path, the value of the argument `arg`.
fn split(path: &Path, arg: &str) -> Result<(PathBuf, String), Failure> {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .filter(|n| !n.is_empty() && *n != "." && *n != "..")
        .ok_or_else(|| Failure::Input(format!("{arg} = {}: give a file name", path.display())))?
        .to_string();
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).map(Path::to_path_buf).unwrap_or_else(|| ".".into());
    Ok((dir, name))
}
