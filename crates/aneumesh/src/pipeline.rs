//! The pipeline of one request: inputs to loft, sampling, the optional volume mesh, encoding
//! into every requested format, the report and the preview, all in memory. Nothing here
//! touches a file; [`Build::write`] commits the files atomically.

use crate::budget;
use crate::cases::Case;
use crate::encode;
use crate::report::{self, Report};
use crate::request::{Format, ModelRequest, Options, Request};
use crate::{Error, Result};
use aneumesh_core::{FaceTag, Tolerances, TriMesh, VolumeMesh};
use aneumesh_io::OutputSet;
use rayon::prelude::*;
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

    /// The volume mesh, when the request asked for one: the mesh the volume files hold, so with
    /// `volume_regions` only the selected regions (`VolumeMesh::restrict`: their cells on nodes
    /// renumbered in their old order). The report's `volume_mesh` describes the whole mesh, and
    /// its `written` part this one.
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
            crate::sections::Sections::Solids(input) => {
                if let Some(f) = o.formats().into_iter().find(|f| matches!(f, Format::Step | Format::Iges)) {
                    return Err(Error::Input(format!(
                        "formats = {f}: sections with solids are combined by mesh booleans, and their trimmed B-reps are not exported; CAD files (step, iges) are written for lofted models (idealized, patient, vmtk, simvascular, and sections without solids)"
                    )));
                }
                return crate::solids::build(&input, o, &tol, t0);
            }
        },
    };
    let iliacs = match &req.model {
        ModelRequest::Idealized(p) => p.iliacs.as_deref(),
        _ => None,
    };
    if iliacs.is_some() {
        crate::branched::check_options(o, &o.formats())?;
    }
    let case = apply_extensions(case, o)?;
    let t_loft = t0.elapsed();
    layered(&case, iliacs, o, &tol, t0, t_loft)
}

/// Checks shared by all modes that the types cannot express.
fn check_options(o: &Options) -> Result<()> {
    if !(o.edge_length.is_finite() && o.edge_length > 0.0) {
        return Err(Error::Input(format!("edge_length = {}: must be a positive length in mm", o.edge_length)));
    }
    // Lengths of the options are bounded as the model's are (sweep::loft::MIN_LENGTH and
    // MAX_LENGTH): a micrometre edge asks for more than any memory, a 10 m one is a typo.
    let (lo, hi) = (sweep::loft::MIN_LENGTH, sweep::loft::MAX_LENGTH);
    if !(lo..=hi).contains(&o.edge_length) {
        return Err(Error::Input(format!(
            "edge_length = {}: must be between {lo} and {hi} mm",
            sweep::model::short(o.edge_length)
        )));
    }
    for (field, v) in [("chord_tol", o.chord_tol), ("bl_first_height", o.bl_first_height)] {
        if let Some(v) = v.filter(|v| v.is_finite() && *v > hi) {
            return Err(Error::Input(format!("{field} = {}: must be at most {hi} mm", sweep::model::short(v))));
        }
    }
    if let Some(c) = o.ilt_cutoff.filter(|c| c.is_finite() && *c > hi) {
        return Err(Error::Input(format!("ilt_cutoff = {}: must be at most {hi} mm", sweep::model::short(c))));
    }
    Ok(())
}

/// Refuses a run whose memory estimate exceeds the budget (`budget`), before the model is
/// sampled: the sweep's grid (rings x segments x boundaries, `sweep::model::grid_estimate`,
/// plus a bifurcation's junction block, `branched::vertices_estimate`)
/// and, for a volume run, the mesher's cell count (`tetmesh::estimate_size`: layers,
/// sublayers, boundary-layer rows, element kind), at the bytes per vertex and per cell measured
/// in `budget`. The message names the option that asks for most of it.
fn check_memory(
    case: &Case,
    iliacs: Option<&crate::request::IliacsRequest>,
    o: &Options,
    res: &Resolution,
    volume: Option<&tetmesh::VolumeOptions>,
) -> Result<()> {
    use sweep::model::count;
    let grid = sweep::model::grid_estimate(&case.loft, &case.stack, res)?;
    let junction = iliacs.map_or(0.0, |il| crate::branched::vertices_estimate(il, case, &grid, o));
    crate::branched::check_size(junction, o)?;
    let vertices = grid.vertices() + junction;
    let surface = vertices * budget::SURFACE_BYTES_PER_VERTEX;
    let (field, value, fix) = if o.segments.is_some() {
        ("segments", grid.segments.to_string(), "give fewer segments")
    } else if let Some(t) = o.chord_tol.filter(|_| grid.around == "chord_tol" || grid.along == "chord_tol") {
        ("chord_tol", sweep::model::short(t), "give a larger chord_tol")
    } else {
        ("edge_length", sweep::model::short(o.edge_length), "give a larger edge_length (or a smaller model)")
    };
    let mut estimate = budget::Estimate {
        bytes: surface,
        what: format!(
            "{} surface vertices: {} rings of {} segments on {} boundaries",
            count(vertices.round()),
            grid.rings,
            grid.segments,
            grid.boundaries
        ),
        field,
        value,
        fix,
    };
    if let Some(v) = volume {
        let ilt = ilt_layers_estimate(case, v);
        let size = tetmesh::estimate_size(v, case.stack.regions(), ilt, grid.rings, grid.segments)?;
        let cells = size.cells * budget::cell_bytes(v.element);
        estimate.bytes += cells;
        estimate.what += &format!(
            ", and {} {} cells on {} rows",
            count(size.cells.round()),
            crate::names::Named::name(v.element),
            size.rows
        );
        // The layer option adding most rows, when those outweigh the core disk (n / 10 rows'
        // worth of nodes) and the cells the surfaces.
        let rows = [
            ("wall_layers", v.wall_layers, size.wall_rows, "give fewer wall_layers"),
            ("ilt_layers", ilt, size.ilt_rows, "give fewer ilt_layers"),
            ("bl_count", size.bl_rows, size.bl_rows, "give fewer boundary layers (bl_count)"),
        ];
        if let Some(r) = rows.iter().max_by_key(|r| r.2) {
            if cells > surface && r.2 as f64 > grid.segments as f64 / 10.0 {
                (estimate.field, estimate.value, estimate.fix) = (r.0, r.1.to_string(), r.3);
            }
        }
    }
    estimate.bytes = estimate.bytes * budget::SLACK + budget::FIXED_BYTES;
    budget::check(&estimate, &budget::Budget::system())
}

/// [`check_memory`] of a case at the options' resolution and volume mesh, for a case checked
/// before the pipeline gets it (the descriptor solve's first loft).
pub(crate) fn check_case_memory(case: &Case, o: &Options) -> Result<()> {
    let volume = o.volume.map(|kind| volume_options(o, kind)).transpose()?;
    check_memory(case, None, o, &resolution(o), volume.as_ref())
}

/// The elements through the thrombus the mesher will use, estimated from the stations before
/// the model is sampled (their largest thickness bounds the sampled one's: the default
/// interpolant does not overshoot): the given count or the graded default, never more than the
/// grading uses (see [`useful_ilt_layers`]).
fn ilt_layers_estimate(case: &Case, v: &tetmesh::VolumeOptions) -> usize {
    let Some(b) = case.stack.regions().iter().position(|&r| r == aneumesh_core::Region::Ilt) else {
        return 1;
    };
    let (inner, outer) = (case.stack.boundaries()[b - 1], case.stack.boundaries()[b]);
    let t_max = case
        .loft
        .stations()
        .iter()
        .map(|st| st.boundaries[outer].radius_range().1 - st.boundaries[inner].radius_range().0)
        .fold(0.0, f64::max);
    let useful = useful_ilt_layers(t_max, v.edge_length).min(tetmesh::mesher::MAX_LAYERS);
    v.ilt_layers.map_or(useful, |m| m.min(useful))
}

/// The most elements through a thrombus at most `t_max` thick that change the mesh: the
/// mesher grades its sublayers with the local thickness t, ceil(t / edge_length) of them where
/// that is fewer than asked for, the rows beyond merging into its outer surface. So any count
/// above max(2, ceil(t_max / edge_length)) (the graded default) builds the same mesh as that
/// count, after allocating every row first (100,000 took 7.2 GB for the mesh of 2): such a
/// count is clamped to it, with a warning in the report. Counts above
/// `tetmesh::mesher::MAX_LAYERS` are refused outright, as typos.
fn useful_ilt_layers(t_max: f64, edge_length: f64) -> usize {
    let m = (t_max / edge_length).ceil();
    if m.is_finite() && m < tetmesh::mesher::MAX_LAYERS as f64 {
        (m as usize).max(2)
    } else {
        tetmesh::mesher::MAX_LAYERS
    }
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
        // Raised in volume runs, against slivers where a thrombus thins out (`accuracy`).
        ilt_cutoff: crate::accuracy::ilt_cutoff(o),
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
    if o.volume == Some(tetmesh::Element::Tet10) && formats.contains(&Format::Foam) {
        return Err(Error::Input(
            "formats = foam with volume = tet10: OpenFOAM meshes are linear polyhedra, so a quadratic tetrahedron cannot be one; use --volume tet4 or hex8 for foam".into(),
        ));
    }
    Ok(formats)
}

/// The lofted pipeline: sampling (ended in the iliac bifurcation when asked), optional volume
/// mesh, encoding, report, preview.
fn layered(
    case: &Case,
    iliacs: Option<&crate::request::IliacsRequest>,
    o: &Options,
    tol: &Tolerances,
    t0: Instant,
    t_loft: Duration,
) -> Result<Build> {
    let res = resolution(o);
    let mut volume_opts = o.volume.map(|kind| volume_options(o, kind)).transpose()?;
    check_memory(case, iliacs, o, &res, volume_opts.as_ref())?;
    let mut warnings = Vec::new();
    let model = crate::accuracy::sample(case, o, &res, tol, &mut warnings)?;
    let t_sample = t0.elapsed();
    let formats = formats(o)?;
    if let Some(v) = volume_opts.as_mut() {
        if let (Some(m), Some(t)) = (v.ilt_layers, tetmesh::ilt_thickness(&model)) {
            let useful = useful_ilt_layers(t, v.edge_length);
            if m > useful {
                warnings.push(format!(
                    "ilt_layers = {m}: the thrombus is at most {t:.4} mm thick, so at edge_length {} its elements are graded down to {useful} (the rows beyond merge into its outer surface); {useful} used, which builds the same mesh",
                    sweep::model::short(v.edge_length)
                ));
                v.ilt_layers = Some(useful);
            }
        }
    }
    let volume = match &volume_opts {
        Some(v) => Some(tetmesh::mesh_volume(&case.loft, &model, v)?),
        None => None,
    };
    let wall_layers = volume_opts.as_ref().map(|v| crate::wall_layers::wall_layers(&model, v.wall_layers, case.names));
    if let Some((_, lowered)) = &wall_layers {
        warnings.extend(lowered.iter().cloned());
    }
    let t_volume = t0.elapsed();

    let mut out = OutputSet::new();
    let (branched, surfaces) = match iliacs {
        Some(il) => {
            let (b, s) = crate::branched::surfaces(case, &model, il, o)?;
            (Some(b), s)
        }
        None => (None, region_surfaces(case, &model)),
    };
    // `volume_regions`: the part every volume format writes (the report keeps the whole).
    let written = match &volume {
        Some(vm) => crate::regions::written(o.volume_regions.as_deref(), vm, case.names)?,
        None => None,
    };
    // Every file of every region and the volume formats are encoded at once, then added in
    // the serial order: regions in turn, then the volume files.
    let volume_run = o.volume.is_some();
    let mut groups: Vec<Vec<encode::Job>> = surfaces
        .iter()
        .map(|s| encode::surface_jobs(&s.name, &s.mesh, &s.global_node_ids, &formats, o, volume_run))
        .collect();
    if let Some(vm) = &volume {
        groups.push(encode::volume_jobs(written.as_ref().map_or(vm, |w| &w.0), case.names, &formats, o));
    }
    let mut results = encode::run(groups).into_iter();
    let mut region_files = Vec::new();
    for _ in &surfaces {
        region_files.push(encode::add(&mut out, results.next().unwrap_or_default())?);
    }
    let volume_files = encode::add(&mut out, results.next().unwrap_or_default())?;
    let cad =
        if crate::cad::wanted(&formats) { crate::cad::add(&mut out, case, &model, &formats)? } else { Vec::new() };
    for (files, c) in region_files.iter_mut().zip(&cad) {
        files.extend(c.files.iter().cloned());
    }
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
    report.warnings.extend(warnings);
    if let Some(b) = &branched {
        crate::branched::amend(&mut report, b, &surfaces);
    }
    if let (Some((w, keep)), Some(Some(vr))) = (&written, report.volume_mesh.as_mut()) {
        vr.written = Some(report::written_volume(w, keep, case.names));
    }
    if let (Some((counts, _)), Some(Some(vr))) = (wall_layers, report.volume_mesh.as_mut()) {
        vr.wall_layers = counts;
    }
    for (r, c) in report.regions.iter_mut().zip(&cad) {
        r.cad_kind = Some(c.kind.to_string());
        r.cad_max_deviation_mm = Some(c.max_deviation_mm);
    }
    if o.preview {
        let title = o.preview_title.clone().unwrap_or_default();
        let png = crate::preview::render(&title, &report, &surfaces, crate::preview::DEFAULT_SIZE);
        out.add("preview.png", png);
        report.preview = Some("preview.png".into());
    }
    report.warnings.extend(ignored_option_warnings(o, &formats, &report));
    report.warnings.extend(crate::accuracy::volume_error_warnings(&report.regions));
    out.add("report.json", report.to_json().into_bytes());
    // The build's volume is what the volume files hold (the report keeps the whole mesh's
    // counts and quality), so the Python package returns the CLI's mesh.
    let volume = written.map(|w| w.0).or(volume);
    Ok(Build { report, surfaces, volume, out })
}

/// The sampled model's region surfaces, with `GlobalNodeID`s from its pool.
fn region_surfaces(case: &Case, model: &sweep::Model) -> Vec<RegionSurface> {
    (0..model.regions().len())
        .into_par_iter()
        .map(|i| {
            let (mesh, pool_ids) = model.region_mesh(i);
            let region = model.regions()[i].region;
            let global_node_ids: Vec<u32> = pool_ids.iter().map(|&v| v + 1).collect();
            let name = case.names.file_name(region).to_string();
            RegionSurface { name, region: region.name().to_string(), mesh, global_node_ids }
        })
        .collect()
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
            if let Some(r) = &o.volume_regions {
                ignored.push(format!("volume_regions = {r}"));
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
                    "volume = {}: formats = {} holds no volume format, so the volume mesh is built (report.json has its quality) but not written; add msh, msh22, vtu, inp, mesh-complete or vtk to write it",
                    crate::Named::name(kind),
                    names.join(",")
                ));
            }
        }
    }
    if let Some(c) = o.ilt_cutoff.filter(|&c| c > 0.0) {
        if let Some(l) = report.layers.iter().flatten().find(|l| l.region == "ilt" && l.max_thickness <= c) {
            w.push(format!(
                "ilt_cutoff = {} mm is not below the thrombus's largest thickness ({} mm): the thrombus is left out everywhere and the lumen meets the wall; give a smaller ilt_cutoff to keep it",
                crate::short(c),
                crate::short(l.max_thickness)
            ));
        }
    }
    w
}

/// Encodes one region surface in each surface format of `formats` into `out` (the formats in
/// parallel, see [`encode`]) and returns the file names. In a volume run `vtk` is the legacy
/// volume mesh, so it is skipped here.
pub(crate) fn add_surface(
    out: &mut OutputSet,
    (name, mesh, global_node_ids): (&str, &TriMesh, &[u32]),
    formats: &[Format],
    o: &Options,
    volume_run: bool,
) -> Result<Vec<String>> {
    let jobs = encode::surface_jobs(name, mesh, global_node_ids, formats, o, volume_run);
    let results = encode::run(vec![jobs]).into_iter().next().unwrap_or_default();
    encode::add(out, results)
}
