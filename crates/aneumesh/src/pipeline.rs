//! The pipeline of one request: inputs to loft, sampling, the optional volume mesh, encoding
//! into every requested format, the report and the preview, all in memory. Nothing here
//! touches a file; [`Build::write`] commits the files atomically.

use crate::cases::Case;
use crate::error::writing;
use crate::report::{self, Report};
use crate::request::{Format, ModelRequest, Options, Request};
use crate::{Error, Result};
use aneumesh_core::{FaceTag, Tolerances, TriMesh, VolumeMesh};
use aneumesh_io::{OutputSet, Surface};
use std::path::Path;
use std::time::{Duration, Instant};
use sweep::Resolution;

/// One region's closed surface, as written to its files.
#[derive(Clone, Debug)]
pub struct RegionSurface {
    /// File stem (`lumen`, `aneurysm_fluid`, ...).
    pub name: String,
    /// Region name (`lumen`, `ilt`, `wall`, ...).
    pub region: String,
    /// Vertices (mm), triangles and one face tag id per triangle.
    pub mesh: TriMesh,
    /// `GlobalNodeID` of each vertex: 1-based ids in the model-wide vertex pool, so interface
    /// vertices carry the same id in both regions.
    pub global_node_ids: Vec<u32>,
}

/// Everything one request built: surfaces, the optional volume mesh, the report, and every
/// file's bytes.
#[derive(Debug)]
pub struct Build {
    report: Report,
    surfaces: Vec<RegionSurface>,
    volume: Option<VolumeMesh>,
    out: OutputSet,
}

impl Build {
    pub(crate) fn new(
        report: Report,
        surfaces: Vec<RegionSurface>,
        volume: Option<VolumeMesh>,
        out: OutputSet,
    ) -> Build {
        Build { report, surfaces, volume, out }
    }

    /// The report (what `report.json` holds).
    pub fn report(&self) -> &Report {
        &self.report
    }

    /// The bytes of `report.json`.
    pub fn report_json(&self) -> String {
        self.report.to_json()
    }

    /// The region surfaces, lumen first, outwards.
    pub fn surfaces(&self) -> &[RegionSurface] {
        &self.surfaces
    }

    /// The volume mesh, when the request asked for one.
    pub fn volume(&self) -> Option<&VolumeMesh> {
        self.volume.as_ref()
    }

    /// Every file of the run, name and bytes, in the order they are written.
    pub fn files(&self) -> Vec<(String, &[u8])> {
        self.out.file_names().into_iter().filter_map(|n| self.out.get(&n).map(|b| (n.clone(), b))).collect()
    }

    /// Adds a file to the run (a cohort adds `params.json` and `command.txt`).
    pub fn add_file(&mut self, name: &str, bytes: Vec<u8>) {
        self.out.add(name, bytes);
    }

    /// Writes the run into `dir` as one whole: `dir` ends up holding exactly this run's files,
    /// or (on any failure) what it held before. See [`OutDir`]: a `dir` that exists, is not
    /// empty and is not an earlier run of aneumesh is refused as bad input. The files' bytes are
    /// written from where they are, not copied first (the Python package's `Model.write` keeps
    /// the build for later use).
    pub fn write(&self, dir: &Path) -> Result<()> {
        self.write_to(OutDir::prepare(dir)?)
    }

    /// [`Build::write`] into a directory prepared before the build (so an unwritable or foreign
    /// `--out` fails before the computation).
    pub fn write_to(&self, dir: OutDir) -> Result<()> {
        let shown = dir.0.target().display().to_string();
        dir.0.commit(&self.out).map(|_| ()).map_err(|e| io_error(e, &shown))
    }

    /// [`Build::write`], returning the report.
    pub fn into_write(self, dir: &Path) -> Result<Report> {
        self.write(dir)?;
        Ok(self.report)
    }

    /// [`Build::write_to`], returning the report.
    pub fn into_write_to(self, dir: OutDir) -> Result<Report> {
        self.write_to(dir)?;
        Ok(self.report)
    }
}

/// An output directory prepared for one whole run (`aneumesh_io::RunDir`): leftovers of
/// killed runs beside it removed (and an old run restored if a kill left the folder missing),
/// the folder checked (missing, empty, or an earlier run of aneumesh that holds only its own
/// files), and a staging directory created beside it. Dropping it unused removes the staging
/// directory.
#[derive(Debug)]
pub struct OutDir(aneumesh_io::RunDir);

impl OutDir {
    /// Prepares `dir`. A folder that is not aneumesh's is `Error::Input`; one that cannot be
    /// created or written is `Error::Io`.
    pub fn prepare(dir: &Path) -> Result<OutDir> {
        aneumesh_io::RunDir::prepare(dir).map(OutDir).map_err(|e| io_error(e, &dir.display().to_string()))
    }
}

fn io_error(e: std::io::Error, dir: &str) -> Error {
    if aneumesh_io::is_not_a_run_dir(&e) {
        Error::Input(format!("out = {e}"))
    } else {
        Error::Io(format!("writing {dir}: {e}"))
    }
}

/// The most worker threads a request may ask for.
pub const MAX_THREADS: usize = 1024;

/// A local pool of `threads` workers (rayon's default, one per core, when not given) rather
/// than the global one, so the thread count is exactly what was asked for.
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(Error::Input("threads = 0: give at least 1 thread".into()));
    }
    // Each worker is an OS thread with its own stack: a typo such as 100000 would take minutes
    // to start and gain nothing, so the count is refused past what any machine can use.
    if let Some(n) = threads.filter(|&n| n > MAX_THREADS) {
        return Err(Error::Input(format!("threads = {n}: give at most {MAX_THREADS} threads")));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Geometry(format!("cannot start {threads:?} worker threads: {e}")))
}

/// Builds a request: the whole pipeline, on a pool of the request's thread count.
pub fn build(req: &Request) -> Result<Build> {
    thread_pool(req.options.threads)?.install(|| build_here(req))
}

/// [`build`] on the current rayon pool (a cohort runs its cases on its own pool).
pub fn build_here(req: &Request) -> Result<Build> {
    let t0 = Instant::now();
    let tol = Tolerances::default();
    let o = &req.options;
    check_options(o)?;
    let case = match &req.model {
        ModelRequest::Idealized(p) => crate::cases::idealized(p, o)?,
        ModelRequest::Patient(p) => crate::cases::patient(p, o, &tol)?,
        ModelRequest::Vmtk(v) => crate::cases::vmtk(v, o)?,
        ModelRequest::SimVascular(v) => crate::simvascular::case(v, o)?,
        ModelRequest::Sections(s) => match crate::sections::parse(s, o.interp)? {
            crate::sections::Sections::Loft(case) => *case,
            crate::sections::Sections::Solids(input) => return crate::solids::build(&input, o, &tol, t0),
        },
    };
    let case = apply_extensions(case, o)?;
    let t_loft = t0.elapsed();
    layered(&case, o, &tol, t0, t_loft)
}

/// Checks shared by all modes that the types cannot express.
fn check_options(o: &Options) -> Result<()> {
    if !(o.edge_length.is_finite() && o.edge_length > 0.0) {
        return Err(Error::Input(format!("edge_length = {}: must be a positive length in mm", o.edge_length)));
    }
    Ok(())
}

/// Adds the flow extensions the options ask for to the case's loft.
fn apply_extensions(mut case: Case, o: &Options) -> Result<Case> {
    if o.extend_inlet != 0.0 || o.extend_outlet != 0.0 {
        case.loft = case.loft.extend(o.extend_inlet, o.extend_outlet)?;
    }
    Ok(case)
}

/// The sampling resolution of the options.
pub fn resolution(o: &Options) -> Resolution {
    Resolution {
        edge_length: o.edge_length,
        segments: o.segments,
        chord_tol: o.chord_tol,
        // A volume mesh extrudes the cross-section from ring to ring; keeping rings within
        // three lumen spacings keeps its tetrahedra well shaped (ARCHITECTURE.md).
        max_aspect: o.volume.map(|_| 3.0),
        ilt_cutoff: o.ilt_cutoff,
        ..Resolution::default()
    }
}

/// The volume mesher's options.
fn volume_options(o: &Options, element: tetmesh::Element) -> Result<tetmesh::VolumeOptions> {
    // The growth and count are checked even without a first height: a value the user typed
    // must not be silently ignored.
    if !(o.bl_growth.is_finite() && o.bl_growth >= 1.0) {
        return Err(Error::Input(format!("bl_growth = {}: the growth ratio must be at least 1", o.bl_growth)));
    }
    if o.bl_count == 0 {
        return Err(Error::Input(
            "bl_count = 0: give at least 1 boundary layer, or leave --bl-first-height out".into(),
        ));
    }
    let boundary_layer = o.bl_first_height.map(|first_height| tetmesh::BoundaryLayer {
        first_height,
        growth: o.bl_growth,
        count: o.bl_count,
    });
    Ok(tetmesh::VolumeOptions {
        element,
        wall_layers: o.wall_layers,
        ilt_layers: o.ilt_layers,
        boundary_layer,
        edge_length: o.edge_length,
    })
}

/// A face tag's name (`face_<id>` for an id no tag has).
pub(crate) fn face_name(id: u32) -> String {
    FaceTag::from_id(id).map(|t| t.name()).unwrap_or_else(|| format!("face_{id}"))
}

/// The formats of a run, refusing volume formats without a volume mesh.
fn formats(o: &Options) -> Result<Vec<Format>> {
    let formats = o.formats();
    if o.volume.is_none() {
        if let Some(f) = formats.iter().find(|f| f.is_volume_only()) {
            return Err(Error::Input(format!("formats = {f}: a volume format needs --volume tet4|tet10|hex8")));
        }
    }
    Ok(formats)
}

/// The lofted pipeline: sampling, optional volume mesh, encoding, report, preview.
fn layered(case: &Case, o: &Options, tol: &Tolerances, t0: Instant, t_loft: Duration) -> Result<Build> {
    let res = resolution(o);
    let model = sweep::build_model(&case.loft, &case.stack, &res, tol)?;
    let t_sample = t0.elapsed();
    let formats = formats(o)?;
    let volume = match o.volume {
        Some(kind) => Some(tetmesh::mesh_volume(&case.loft, &model, &volume_options(o, kind)?)?),
        None => None,
    };
    let t_volume = t0.elapsed();

    let mut out = OutputSet::new();
    let mut region_files = Vec::new();
    let mut surfaces = Vec::new();
    for i in 0..model.regions().len() {
        let (mesh, pool_ids) = model.region_mesh(i);
        let region = model.regions()[i].region;
        let name = case.names.file_name(region);
        let gids: Vec<u32> = pool_ids.iter().map(|&v| v + 1).collect();
        let surface = Surface { name, mesh: &mesh, global_node_ids: &gids, face_name: &face_name };
        region_files.push(add_surface(&mut out, &surface, &formats, o, o.volume.is_some())?);
        surfaces.push(RegionSurface {
            name: name.to_string(),
            region: region.name().to_string(),
            mesh,
            global_node_ids: gids,
        });
    }
    let volume_files = match &volume {
        Some(vm) => add_volume(&mut out, vm, case, &formats, o)?,
        None => Vec::new(),
    };
    let t_encode = t0.elapsed();
    let mut report = report::layered(&report::Measured {
        case,
        model: &model,
        surfaces: &surfaces,
        files: &region_files,
        volume: volume.as_ref().map(|v| (v, volume_files.as_slice())),
        res: &res,
        formats: &formats,
        times: [t_loft, t_sample, t_volume, t_encode],
    })?;
    if o.preview {
        let title = o.preview_title.clone().unwrap_or_default();
        let png = crate::preview::render(&title, &report, &surfaces, crate::preview::DEFAULT_SIZE);
        out.add("preview.png", png);
        report.preview = Some("preview.png".into());
    }
    report.warnings.extend(ignored_option_warnings(o, &formats, &report));
    out.add("report.json", report.to_json().into_bytes());
    Ok(Build { report, surfaces, volume, out })
}

/// Warnings for options that a run takes but that change nothing or not what they seem to: the
/// CLI refuses the clear conflicts before (volume options without `--volume`, boundary-layer
/// options without `--bl-first-height`); a library request (JSON, Python) gets them here, in
/// `report.warnings`.
fn ignored_option_warnings(o: &Options, formats: &[Format], report: &Report) -> Vec<String> {
    let d = Options::default();
    let mut w = Vec::new();
    match o.volume {
        None => {
            let mut ignored = Vec::new();
            if o.wall_layers != d.wall_layers {
                ignored.push(format!("wall_layers = {}", o.wall_layers));
            }
            if let Some(n) = o.ilt_layers {
                ignored.push(format!("ilt_layers = {n}"));
            }
            if let Some(h) = o.bl_first_height {
                ignored.push(format!("bl_first_height = {}", crate::short(h)));
            }
            if !ignored.is_empty() {
                w.push(format!("{} ignored: they set up the volume mesh, and no volume was asked for (volume: tet4, tet10 or hex8)", ignored.join(", ")));
            }
        }
        Some(kind) => {
            if o.bl_first_height.is_none() && (o.bl_count != d.bl_count || o.bl_growth != d.bl_growth) {
                w.push(format!(
                    "bl_count = {}, bl_growth = {} ignored: the boundary layer is made only with bl_first_height",
                    o.bl_count,
                    crate::short(o.bl_growth)
                ));
            }
            if !formats.iter().any(|f| f.is_volume_only() || *f == Format::Vtk) {
                let names: Vec<String> = formats.iter().map(|f| f.to_string()).collect();
                w.push(format!(
                    "volume = {}: formats = {} holds no volume format, so the volume mesh is built (report.json has its quality) but not written; add msh, msh22, vtu, inp or vtk to write it",
                    crate::Named::name(kind),
                    names.join(",")
                ));
            }
        }
    }
    if o.ilt_cutoff > 0.0 {
        if let Some(l) = report.layers.iter().flatten().find(|l| l.region == "ilt" && l.max_thickness <= o.ilt_cutoff) {
            w.push(format!(
                "ilt_cutoff = {} mm is not below the thrombus's largest thickness ({} mm): the thrombus is left out everywhere and the lumen meets the wall; give a smaller ilt_cutoff to keep it",
                crate::short(o.ilt_cutoff),
                crate::short(l.max_thickness)
            ));
        }
    }
    w
}

/// Encodes the volume mesh in each volume format of `formats` into `out` and returns the file
/// names. The mesher's output is checked before any writer runs, so a bug shows as an error
/// naming the problem.
fn add_volume(
    out: &mut OutputSet,
    vm: &VolumeMesh,
    case: &Case,
    formats: &[Format],
    o: &Options,
) -> Result<Vec<String>> {
    let region_name = |id: u32| sweep::cases::region_name(case.names, id);
    let names = aneumesh_io::volume::Names { region: &region_name, face: &face_name };
    aneumesh_io::volume::validate(vm, &names).map_err(|e| Error::Geometry(format!("volume mesh: {e}")))?;
    let mut files = Vec::new();
    let mut seen = Vec::new();
    for f in formats {
        if seen.contains(f) {
            continue;
        }
        seen.push(*f);
        let (name, bytes) = match f {
            Format::Msh => ("mesh.msh", aneumesh_io::volume::msh41(vm, &names, o.binary)),
            Format::Msh22 => ("mesh_v22.msh", aneumesh_io::volume::msh22(vm, &names, o.binary)),
            Format::Inp => ("mesh.inp", aneumesh_io::volume::inp(vm, &names).map(String::into_bytes)),
            Format::Vtk => ("mesh.vtk", aneumesh_io::volume::vtk_volume(vm, o.binary)),
            Format::Vtu => {
                let vtu = aneumesh_io::volume::vtu(vm, o.binary).map_err(|e| writing("mesh.vtu")(&e))?;
                out.add("mesh.vtu", vtu.into_bytes());
                files.push("mesh.vtu".to_string());
                let faces = aneumesh_io::volume::face_vtps(vm, o.binary).map_err(|e| writing("mesh_*.vtp")(&e))?;
                for (id, text) in faces {
                    let file = format!("mesh_{}.vtp", face_name(id));
                    out.add(&file, text.into_bytes());
                    files.push(file);
                }
                continue;
            }
            _ => continue,
        };
        out.add(name, bytes.map_err(|e| writing(name)(&e))?);
        files.push(name.to_string());
    }
    Ok(files)
}

/// Encodes one region surface in each surface format of `formats` into `out` and returns the
/// file names. In a volume run `vtk` is the legacy volume mesh, so it is skipped here.
pub(crate) fn add_surface(
    out: &mut OutputSet,
    surface: &Surface,
    formats: &[Format],
    o: &Options,
    volume_run: bool,
) -> Result<Vec<String>> {
    let mut files = Vec::new();
    for f in formats {
        let bytes = match f {
            Format::Stl if o.stl_ascii => aneumesh_io::stl_ascii(surface, true).map(String::into_bytes),
            Format::Stl => aneumesh_io::stl_binary(surface),
            Format::Obj => aneumesh_io::obj(surface).map(String::into_bytes),
            Format::Vtk if !volume_run => aneumesh_io::vtk_legacy(surface).map(String::into_bytes),
            Format::Vtp => aneumesh_io::vtp(surface, o.vtp_binary).map(String::into_bytes),
            _ => continue,
        };
        let file = format!("{}.{f}", surface.name);
        let bytes = bytes.map_err(|e| writing(&file)(&e))?;
        if !files.contains(&file) {
            out.add(&file, bytes);
            files.push(file);
        }
    }
    Ok(files)
}
