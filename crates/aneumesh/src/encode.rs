//! Encoding a run's files in parallel. Every writer call is a [`Job`] on the current rayon
//! pool (the files of different regions and formats are independent), and the files are added
//! to the [`OutputSet`] in the jobs' order afterwards, so the files, their order, the report
//! and the first error are those of a serial run on any thread count.
//!
//! A job builds its writer's [`Surface`] or [`Names`] itself because both hold a `&dyn Fn`,
//! which cannot be shared between threads; what the jobs capture (meshes, ids, options, the
//! naming scheme) can.

use crate::error::writing;
use crate::pipeline::face_name;
use crate::request::{Format, Options};
use crate::{Error, Result};
use aneumesh_core::{TriMesh, VolumeMesh};
use aneumesh_io::volume::{FaceSides, Names, VolumeError};
use aneumesh_io::{OutputSet, Surface, SurfaceError};
use rayon::prelude::*;
use std::sync::{Arc, OnceLock};
use sweep::cases::RegionSet;

/// The mesh check's verdict: both sides of every tagged face, or what is wrong.
type Sides = std::result::Result<FaceSides, VolumeError>;

/// The files one job makes, each with its name, in the order they are to be added.
pub(crate) type Files = Vec<(String, Vec<u8>)>;

/// One writer's work, run on some thread of the pool.
pub(crate) type Job<'a> = Box<dyn FnOnce() -> Result<Files> + Send + 'a>;

/// Runs every job of every group on the pool and returns each group's results in job order.
pub(crate) fn run(groups: Vec<Vec<Job>>) -> Vec<Vec<Result<Files>>> {
    let sizes: Vec<usize> = groups.iter().map(Vec::len).collect();
    let jobs: Vec<Job> = groups.into_iter().flatten().collect();
    let results: Vec<Result<Files>> = jobs.into_par_iter().map(|job| job()).collect();
    let mut results = results.into_iter();
    sizes.iter().map(|&n| results.by_ref().take(n).collect()).collect()
}

/// Adds the files of `results` to `out` in order and returns their names, or the first error
/// in order (a serial run would have stopped there).
pub(crate) fn add(out: &mut OutputSet, results: Vec<Result<Files>>) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for files in results {
        for (name, bytes) in files? {
            out.add(&name, bytes);
            names.push(name);
        }
    }
    Ok(names)
}

/// One region surface in each surface format of `formats`, a job per file. In a volume run
/// `vtk` is the legacy volume mesh, so it is skipped here.
pub(crate) fn surface_jobs<'a>(
    name: &'a str,
    mesh: &'a TriMesh,
    global_node_ids: &'a [u32],
    formats: &[Format],
    o: &'a Options,
    volume_run: bool,
) -> Vec<Job<'a>> {
    type Encode = fn(&Surface, &Options) -> std::result::Result<Vec<u8>, SurfaceError>;
    let mut jobs: Vec<Job> = Vec::new();
    let mut files: Vec<String> = Vec::new();
    for f in formats {
        let encode: Encode = match f {
            Format::Stl if o.stl_ascii => |s, _| aneumesh_io::stl_ascii(s, true).map(String::into_bytes),
            Format::Stl => |s, _| aneumesh_io::stl_binary(s),
            Format::Obj => |s, _| aneumesh_io::obj(s).map(String::into_bytes),
            Format::Vtk if !volume_run => |s, _| aneumesh_io::vtk_legacy(s).map(String::into_bytes),
            Format::Vtp => |s, o| aneumesh_io::vtp(s, o.vtp_binary).map(String::into_bytes),
            _ => continue,
        };
        let file = format!("{name}.{f}");
        if files.contains(&file) {
            continue;
        }
        files.push(file.clone());
        jobs.push(Box::new(move || {
            let surface = Surface { name, mesh, global_node_ids, face_name: &face_name };
            let bytes = encode(&surface, o).map_err(|e| writing(&file)(&e))?;
            Ok(vec![(file, bytes)])
        }));
    }
    jobs
}

/// The volume mesh in each volume format of `formats`, a job per writer, after a first job
/// that checks the mesher's output, so a bug shows as an error naming the problem.
///
/// The check finds both sides of every tagged face, which MSH 4.1, the face VTPs and the INP
/// need too: whichever of these jobs runs first finds them, once, and the others wait for them
/// (a pure function of the mesh, so the files are the same either way).
pub(crate) fn volume_jobs<'a>(vm: &'a VolumeMesh, set: RegionSet, formats: &[Format], o: &'a Options) -> Vec<Job<'a>> {
    let sides: Arc<OnceLock<Sides>> = Arc::new(OnceLock::new());
    let first = sides.clone();
    let mut jobs: Vec<Job> = vec![Box::new(move || {
        validated(&first, vm, set).as_ref().map_err(|e| Error::Geometry(format!("volume mesh: {e}")))?;
        Ok(Vec::new())
    })];
    let mut seen = Vec::new();
    for f in formats {
        if seen.contains(f) {
            continue;
        }
        seen.push(*f);
        match f {
            Format::Msh => {
                let sides = sides.clone();
                jobs.push(one("mesh.msh", set, move |n| {
                    let sides = validated(&sides, vm, set).as_ref().map_err(|e| e.clone())?;
                    aneumesh_io::volume::msh41_with(vm, n, o.binary, sides)
                }))
            }
            Format::Msh22 => jobs.push(one("mesh_v22.msh", set, move |n| aneumesh_io::volume::msh22(vm, n, o.binary))),
            Format::Inp => {
                let sides = sides.clone();
                jobs.push(one("mesh.inp", set, move |n| {
                    let sides = validated(&sides, vm, set).as_ref().map_err(|e| e.clone())?;
                    aneumesh_io::volume::inp_with(vm, n, o.inp_hex_type, sides).map(String::into_bytes)
                }))
            }
            Format::Vtk => jobs.push(one("mesh.vtk", set, move |_| aneumesh_io::volume::vtk_volume(vm, o.binary))),
            Format::Vtu => {
                jobs.push(one("mesh.vtu", set, move |_| {
                    aneumesh_io::volume::vtu(vm, o.binary).map(String::into_bytes)
                }));
                let sides = sides.clone();
                jobs.push(Box::new(move || {
                    let faces = validated(&sides, vm, set)
                        .as_ref()
                        .map_err(|e| e.clone())
                        .and_then(|sides| aneumesh_io::volume::face_vtps_with(vm, sides, o.binary))
                        .map_err(|e| writing("mesh_*.vtp")(&e))?;
                    Ok(faces
                        .into_iter()
                        .map(|(id, text)| (format!("mesh_{}.vtp", face_name(id)), text.into_bytes()))
                        .collect())
                }));
            }
            Format::MeshComplete => jobs.push(Box::new(move || crate::regions::mesh_complete(vm, o.binary))),
            Format::Foam => jobs.push(Box::new(move || {
                with_names(set, |n| aneumesh_io::volume::foam(vm, n, o.binary))
                    .map_err(|e| writing("constant/polyMesh")(&e))
            })),
            _ => {}
        }
    }
    jobs
}

/// A job writing one volume file with the run's region and face names.
fn one<'a>(
    file: &'static str,
    set: RegionSet,
    write: impl FnOnce(&Names) -> std::result::Result<Vec<u8>, VolumeError> + Send + 'a,
) -> Job<'a> {
    Box::new(move || {
        let bytes = with_names(set, write).map_err(|e| writing(file)(&e))?;
        Ok(vec![(file.to_string(), bytes)])
    })
}

/// The mesh check's verdict, found by the first job to ask.
fn validated<'c>(cell: &'c OnceLock<Sides>, vm: &VolumeMesh, set: RegionSet) -> &'c Sides {
    cell.get_or_init(|| with_names(set, |names| aneumesh_io::volume::validate_sides(vm, names)))
}

fn with_names<T>(set: RegionSet, f: impl FnOnce(&Names) -> T) -> T {
    let region_name = |id: u32| sweep::cases::region_name(set, id);
    f(&Names { region: &region_name, face: &face_name })
}
