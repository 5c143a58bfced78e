//! Bench harness for the text writers (`cargo bench -p aneumesh-io --bench write`): builds the
//! AneuPy default case's region surfaces and its default tet4 volume mesh once, then times
//! every text writer on one thread and prints bytes, the least CPU time of the thread over the repetitions and MB/s
//! (10^6 bytes per CPU second: per core, whatever else the machine runs). A plain harness (no criterion) keeps the build light on 2 cores; the whole
//! CLI run is timed by `scripts/bench-write.py`.
//!
//! `ANEUMESH_BENCH_EDGE` sets the edge length in mm (default 1, the CLI's default) and
//! `ANEUMESH_BENCH_REPS` the repetitions per writer (default 5); `ANEUMESH_BENCH_ONLY=msh` times
//! only the writers whose name contains `msh`.

use aneumesh_core::{Tolerances, TriMesh, VolumeMesh};
use aneumesh_io::volume::{self, InpHexType, Names};
use aneumesh_io::{default_face_name, Surface};
use std::time::Instant;
use sweep::cases::{self, IdealizedParams, RegionSet};
use sweep::{build_model, Interp, Resolution};

fn env_or<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// The default case: every region surface with its pool ids, and the default volume mesh.
fn default_case(edge_length: f64) -> (Vec<(String, TriMesh, Vec<u32>)>, VolumeMesh) {
    let loft = cases::idealized(&IdealizedParams::default(), Interp::Pchip).expect("the default case builds");
    let res = Resolution { edge_length, ..Default::default() };
    let model = build_model(&loft, &RegionSet::Layered.stack(), &res, &Tolerances::default()).expect("model");
    let surfaces = (0..model.regions().len())
        .map(|i| {
            let (mesh, pool) = model.region_mesh(i);
            let name = model.regions()[i].region.name().to_string();
            (name, mesh, pool.iter().map(|&v| v + 1).collect())
        })
        .collect();
    let opts = tetmesh::VolumeOptions { edge_length, ..Default::default() };
    let vm = tetmesh::mesh_volume(&loft, &model, &opts).expect("the default volume meshes");
    (surfaces, vm)
}

/// Seconds this thread has run on a CPU (Linux), so that figures per core hold on a machine
/// shared with other work; wall time elsewhere.
#[cfg(target_os = "linux")]
fn cpu_seconds(_: &Instant) -> f64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

#[cfg(not(target_os = "linux"))]
fn cpu_seconds(wall: &Instant) -> f64 {
    wall.elapsed().as_secs_f64()
}

/// The least CPU seconds of `reps` runs of `f` (the run least disturbed by other work on a
/// shared machine, whose other threads slow this one through shared caches and cores), and the
/// bytes one run produces.
fn time(reps: usize, mut f: impl FnMut() -> usize) -> (usize, f64) {
    let mut bytes = 0;
    let origin = Instant::now();
    let times: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let t = cpu_seconds(&origin);
            bytes = f();
            cpu_seconds(&origin) - t
        })
        .collect();
    (bytes, times.into_iter().fold(f64::INFINITY, f64::min))
}

/// Times writer `name` unless `ANEUMESH_BENCH_ONLY` names others (to profile one writer).
fn row(name: &str, reps: usize, f: impl FnMut() -> usize) {
    if std::env::var("ANEUMESH_BENCH_ONLY").is_ok_and(|only| !name.contains(&only)) {
        return;
    }
    let (bytes, secs) = time(reps, f);
    println!("{name:<28} {:>12} {:>10.1} {:>10.0}", bytes, secs * 1e3, bytes as f64 / secs / 1e6);
}

fn main() {
    let edge = env_or("ANEUMESH_BENCH_EDGE", 1.0);
    let reps = env_or("ANEUMESH_BENCH_REPS", 5);
    let (regions, vm) = default_case(edge);
    let surfaces: Vec<Surface> = regions
        .iter()
        .map(|(name, mesh, gids)| Surface { name, mesh, global_node_ids: gids, face_name: &default_face_name })
        .collect();
    let tris: usize = regions.iter().map(|r| r.1.triangles.len()).sum();
    println!(
        "default case, edge {edge} mm: {} surfaces, {tris} triangles; volume {} nodes, {} cells; best of {reps}",
        surfaces.len(),
        vm.nodes.len(),
        vm.cell_count()
    );
    println!("{:<28} {:>12} {:>10} {:>10}", "writer (all surfaces)", "bytes", "ms", "MB/s");
    let all = |f: &dyn Fn(&Surface) -> usize| surfaces.iter().map(f).sum::<usize>();
    row("stl ascii", reps, || all(&|s| aneumesh_io::stl_ascii(s, true).unwrap().len()));
    row("stl binary", reps, || all(&|s| aneumesh_io::stl_binary(s).unwrap().len()));
    row("obj", reps, || all(&|s| aneumesh_io::obj(s).unwrap().len()));
    row("vtk legacy", reps, || all(&|s| aneumesh_io::vtk_legacy(s).unwrap().len()));
    row("vtp ascii", reps, || all(&|s| aneumesh_io::vtp(s, false).unwrap().len()));
    row("vtp base64", reps, || all(&|s| aneumesh_io::vtp(s, true).unwrap().len()));
    println!("{:<28} {:>12} {:>10} {:>10}", "writer (volume)", "bytes", "ms", "MB/s");
    let n = &Names::STANDARD;
    // The CLI finds the faces' sides once, in its check of the mesh, and MSH 4.1, the face VTPs
    // and the INP use them; the `own sides` rows find them themselves, and the last row is the
    // check.
    let sides = volume::validate_sides(&vm, n).unwrap();
    row("msh 4.1 ascii", reps, || volume::msh41_with(&vm, n, false, &sides).unwrap().len());
    row("msh 4.1 binary", reps, || volume::msh41_with(&vm, n, true, &sides).unwrap().len());
    row("msh 4.1 ascii, own sides", reps, || volume::msh41(&vm, n, false).unwrap().len());
    row("msh 2.2 ascii", reps, || volume::msh22(&vm, n, false).unwrap().len());
    row("vtu ascii", reps, || volume::vtu(&vm, false).unwrap().len());
    row("vtu base64", reps, || volume::vtu(&vm, true).unwrap().len());
    let faces = |binary| volume::face_vtps_with(&vm, &sides, binary).unwrap().iter().map(|f| f.1.len()).sum();
    row("face vtps ascii", reps, || faces(false));
    row("face vtps base64", reps, || faces(true));
    let own = |binary| volume::face_vtps(&vm, binary).unwrap().iter().map(|f| f.1.len()).sum();
    row("face vtps ascii, own sides", reps, || own(false));
    row("vtk legacy volume ascii", reps, || volume::vtk_volume(&vm, false).unwrap().len());
    row("vtk legacy volume binary", reps, || volume::vtk_volume(&vm, true).unwrap().len());
    row("inp", reps, || volume::inp_with(&vm, n, InpHexType::default(), &sides).unwrap().len());
    row("inp, own sides", reps, || volume::inp(&vm, n, InpHexType::default()).unwrap().len());
    row("face sides (mesh check)", reps, || volume::validate_sides(&vm, n).map(|_| 0).unwrap());
}
