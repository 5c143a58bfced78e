//! `aneumesh`: the command-line edge of the workspace. It parses arguments and input files,
//! calls the sweep, writes the files through `aneumesh-io`'s atomic output set, and maps errors
//! to exit codes (2 bad input, 1 geometry that cannot be built). Nothing is written unless the
//! whole run succeeded.

mod args;
mod boolean;
mod cohort;
mod config;
mod preview;
mod report;
mod solids;

use aneumesh_core::{FaceTag, Tolerances};
use aneumesh_io::{OutputSet, Surface};
use args::{Cli, Command, Common, Format, InterpArg, NormalArg, RegionsArg, VolumeArg};
use centerline::FrameMode;
use clap::Parser;
use std::process::ExitCode;
use std::time::Instant;
use sweep::cases::RegionSet;
use sweep::{Interp, LayerStack, Loft, Resolution, SweepError};

/// A failure, with the exit code it maps to.
#[derive(Debug)]
pub enum Failure {
    /// Bad usage or input: exit 2.
    Input(String),
    /// A geometry that cannot be built, or output that cannot be written: exit 1.
    Geometry(String),
}

impl From<SweepError> for Failure {
    fn from(e: SweepError) -> Self {
        match e {
            SweepError::Input { .. } => Failure::Input(e.to_string()),
            SweepError::Geometry(m) => Failure::Geometry(m),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(2)
        }
        Err(Failure::Geometry(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(1)
        }
    }
}

/// What a mode hands to the common part of the run.
pub struct Case {
    pub mode: &'static str,
    pub inputs: serde_json::Value,
    pub loft: Loft,
    pub stack: LayerStack,
    pub names: RegionSet,
    pub warnings: Vec<String>,
}

fn interp(a: InterpArg) -> Interp {
    match a {
        InterpArg::Pchip => Interp::Pchip,
        InterpArg::C2 => Interp::C2,
    }
}

/// A local pool of `threads` workers (rayon's default, one per core, when not given) rather than
/// the global one, so the thread count is exactly what was asked for.
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, Failure> {
    if threads == Some(0) {
        return Err(Failure::Input("threads = 0: give at least 1 thread".into()));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| Failure::Geometry(format!("cannot start {threads:?} worker threads: {e}")))
}

/// A preview's title: the one given, else the output folder's name.
pub fn preview_title(common: &Common) -> String {
    common.preview_title.clone().unwrap_or_else(|| {
        std::fs::canonicalize(&common.out)
            .unwrap_or(common.out.clone())
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    })
}

fn run(cli: Cli) -> Result<(), Failure> {
    let t0 = Instant::now();
    let tol = Tolerances::default();
    let (case, common) = match &cli.command {
        Command::Idealized(a) => (config::idealized_case(a, interp(a.common.interp))?, &a.common),
        Command::Sections(a) => match config::sections_input(a, interp(a.common.interp))? {
            config::Sections::Loft(case) => (*case, &a.common),
            config::Sections::Solids(input) => return solids::run(&input, &a.common, &tol),
        },
        Command::Patient(a) => (config::patient_case(a, interp(a.common.interp), &tol)?, &a.common),
        Command::Cohort(a) => return cohort::run(a),
        Command::Boolean(_) | Command::Cut(_) => return boolean::run(&cli.command),
        Command::Preview(a) => {
            if a.width < 64 || a.height < 64 || a.width > 8192 || a.height > 8192 {
                return Err(Failure::Input(format!(
                    "size = {}x{}: give a width and height between 64 and 8192 pixels",
                    a.width, a.height
                )));
            }
            let png = preview::from_case_dir(&a.case_dir, a.title.as_deref(), (a.width, a.height))?;
            let mut out = OutputSet::new();
            out.add("preview.png", png);
            out.commit(&a.case_dir).map_err(|e| Failure::Geometry(format!("writing {}: {e}", a.case_dir.display())))?;
            return Ok(());
        }
    };
    let mut case = case;
    apply_extensions(&mut case, common)?;
    let t_loft = t0.elapsed();
    let pool = thread_pool(common.threads)?;
    let produced = pool.install(|| produce(&case, common, &tol, t0, t_loft))?;
    produced
        .out
        .commit(&common.out)
        .map_err(|e| Failure::Geometry(format!("writing {}: {e}", common.out.display())))?;
    if common.verbose {
        report::print_summary(&produced.report, &common.out);
    }
    Ok(())
}

/// Everything one case writes, built in memory.
pub struct Produced {
    pub out: OutputSet,
    pub report: serde_json::Value,
    pub model: sweep::Model,
    /// The region surfaces, in the model's region order.
    pub meshes: Vec<aneumesh_core::TriMesh>,
}

/// Runs the pipeline of one case (sampling, optional volume mesh, encoding, report) without
/// touching the file system; the caller commits `out`.
pub fn produce(
    case: &Case,
    common: &Common,
    tol: &Tolerances,
    t0: Instant,
    t_loft: std::time::Duration,
) -> Result<Produced, Failure> {
    let res = resolution(common);
    let model = sweep::build_model(&case.loft, &case.stack, &res, tol)?;
    let t_sample = t0.elapsed();

    let volume_run = common.volume.is_some();
    let formats: Vec<Format> = common.formats.clone().unwrap_or_else(|| {
        if volume_run {
            vec![Format::Msh, Format::Vtu]
        } else {
            vec![Format::Stl, Format::Obj, Format::Vtk, Format::Vtp]
        }
    });
    if !volume_run {
        if let Some(f) = formats.iter().find(|f| matches!(f, Format::Msh | Format::Msh22 | Format::Vtu | Format::Inp)) {
            return Err(Failure::Input(format!("formats = {f}: a volume format needs --volume tet4|tet10|hex8")));
        }
    }
    let volume = match common.volume {
        Some(kind) => {
            let opts = volume_options(common, kind)?;
            Some(tetmesh::mesh_volume(&case.loft, &model, &opts)?)
        }
        None => None,
    };
    let t_volume = t0.elapsed();

    let mut out = OutputSet::new();
    let mut region_files = Vec::new();
    let mut stats = Vec::new();
    let face_name = |id: u32| FaceTag::from_id(id).map(|t| t.name()).unwrap_or_else(|| format!("face_{id}"));
    for i in 0..model.regions.len() {
        let (mesh, pool_ids) = model.region_mesh(i);
        let region = model.regions[i].region;
        let name = case.names.file_name(region);
        let gids: Vec<u32> = pool_ids.iter().map(|&v| v + 1).collect();
        let surface = Surface { name, mesh: &mesh, global_node_ids: &gids, face_name: &face_name };
        region_files.push(add_surface(&mut out, &surface, &formats, common, volume_run));
        stats.push(mesh);
    }
    let mut volume_files = Vec::new();
    if let Some(vm) = &volume {
        let region_name = |id: u32| sweep::cases::region_name(case.names, id);
        let names = aneumesh_io::volume::Names { region: &region_name, face: &face_name };
        // The mesher's output is checked before any writer runs, so a bug shows as an error
        // naming the problem, not as a panic in a writer.
        aneumesh_io::volume::validate(vm, &names).map_err(|e| Failure::Geometry(format!("volume mesh: {e}")))?;
        let mut seen = Vec::new();
        for f in &formats {
            if seen.contains(f) {
                continue;
            }
            seen.push(*f);
            match f {
                Format::Msh => out.add("mesh.msh", aneumesh_io::volume::msh41(vm, &names, common.binary)),
                Format::Msh22 => out.add("mesh_v22.msh", aneumesh_io::volume::msh22(vm, &names, common.binary)),
                Format::Inp => out.add("mesh.inp", aneumesh_io::volume::inp(vm, &names).into_bytes()),
                Format::Vtk => out.add("mesh.vtk", aneumesh_io::volume::vtk_volume(vm, common.binary)),
                Format::Vtu => {
                    out.add("mesh.vtu", aneumesh_io::volume::vtu(vm, common.binary).into_bytes());
                    volume_files.push("mesh.vtu".into());
                    for (id, text) in aneumesh_io::volume::face_vtps(vm, common.binary) {
                        let file = format!("mesh_{}.vtp", face_name(id));
                        out.add(&file, text.into_bytes());
                        volume_files.push(file);
                    }
                    continue;
                }
                _ => continue,
            }
            volume_files.push(out.file_names().last().unwrap().clone());
        }
    }
    let t_encode = t0.elapsed();
    let report = report::build(
        &case,
        &model,
        &stats,
        &region_files,
        volume.as_ref().map(|v| (v, volume_files.as_slice())),
        &res,
        &formats,
        [t_loft, t_sample, t_volume, t_encode],
    );
    let mut report = report;
    if common.preview {
        let title = preview_title(common);
        let surfaces: Vec<(String, aneumesh_core::TriMesh)> =
            model.regions.iter().zip(&stats).map(|(r, m)| (r.region.name().to_string(), m.clone())).collect();
        out.add("preview.png", preview::render(&title, &report, &surfaces, preview::DEFAULT_SIZE));
        report["preview"] = serde_json::json!("preview.png");
    }
    let text = serde_json::to_string_pretty(&report).expect("report serialises") + "\n";
    out.add("report.json", text.into_bytes());
    Ok(Produced { out, report, model, meshes: stats })
}

/// Encodes one region surface in each surface format of `formats` into `out` and returns the
/// file names. In a volume run `vtk` is the legacy volume mesh, so it is skipped here.
pub fn add_surface(
    out: &mut OutputSet,
    surface: &Surface,
    formats: &[Format],
    common: &Common,
    volume_run: bool,
) -> Vec<String> {
    let mut files = Vec::new();
    for f in formats {
        let bytes = match f {
            Format::Stl if common.stl_ascii => aneumesh_io::stl_ascii(surface, true).into_bytes(),
            Format::Stl => aneumesh_io::stl_binary(surface),
            Format::Obj => aneumesh_io::obj(surface).into_bytes(),
            Format::Vtk if !volume_run => aneumesh_io::vtk_legacy(surface).into_bytes(),
            Format::Vtp => aneumesh_io::vtp(surface, common.vtp_binary).into_bytes(),
            _ => continue,
        };
        let file = format!("{}.{f}", surface.name);
        if !files.contains(&file) {
            out.add(&file, bytes);
            files.push(file);
        }
    }
    files
}

/// Adds the flow extensions the flags ask for to the case's loft.
pub fn apply_extensions(case: &mut Case, c: &Common) -> Result<(), Failure> {
    if c.extend_inlet != 0.0 || c.extend_outlet != 0.0 {
        case.loft = case.loft.extend(c.extend_inlet, c.extend_outlet)?;
    }
    Ok(())
}

/// The sampling resolution from the flags.
pub fn resolution(common: &Common) -> Resolution {
    Resolution {
        edge_length: common.edge_length,
        segments: common.segments,
        chord_tol: common.chord_tol,
        // A volume mesh extrudes the cross-section from ring to ring; keeping rings within
        // three lumen spacings keeps its tetrahedra well shaped (ARCHITECTURE.md).
        max_aspect: common.volume.map(|_| 3.0),
        ilt_cutoff: common.ilt_cutoff,
        ..Resolution::default()
    }
}

/// The volume mesher's options from the flags.
fn volume_options(c: &Common, kind: VolumeArg) -> Result<tetmesh::VolumeOptions, Failure> {
    let element = match kind {
        VolumeArg::Tet4 => tetmesh::Element::Tet4,
        VolumeArg::Tet10 => tetmesh::Element::Tet10,
        VolumeArg::Hex8 => tetmesh::Element::Hex8,
    };
    // The growth and count are checked even without a first height: a value the user typed
    // must not be silently ignored.
    if !(c.bl_growth.is_finite() && c.bl_growth >= 1.0) {
        return Err(Failure::Input(format!("bl_growth = {}: the growth ratio must be at least 1", c.bl_growth)));
    }
    if c.bl_count == 0 {
        return Err(Failure::Input(
            "bl_count = 0: give at least 1 boundary layer, or leave --bl-first-height out".into(),
        ));
    }
    let boundary_layer = c.bl_first_height.map(|first_height| tetmesh::BoundaryLayer {
        first_height,
        growth: c.bl_growth,
        count: c.bl_count,
    });
    Ok(tetmesh::VolumeOptions {
        element,
        wall_layers: c.wall_layers,
        ilt_layers: c.ilt_layers,
        boundary_layer,
        edge_length: c.edge_length,
    })
}

/// Frame mode of a `--normal` choice.
pub fn frame_mode(n: NormalArg) -> FrameMode {
    match n {
        NormalArg::Tangent => FrameMode::RotationMinimising,
        NormalArg::Z => FrameMode::FixedZ,
    }
}

/// Region naming of a `--regions` choice.
pub fn region_set(r: RegionsArg) -> RegionSet {
    match r {
        RegionsArg::Layered => RegionSet::Layered,
        RegionsArg::Wall => RegionSet::Wall,
        RegionsArg::Aneupy => RegionSet::Aneupy,
    }
}

/// Checks shared by all modes that clap cannot express.
pub fn check_common(c: &Common) -> Result<(), Failure> {
    if !(c.edge_length.is_finite() && c.edge_length > 0.0) {
        return Err(Failure::Input(format!("edge_length = {}: must be a positive length in mm", c.edge_length)));
    }
    Ok(())
}
