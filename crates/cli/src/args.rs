//! Command-line arguments. Every length is in millimetres.

use aneumesh::{
    Element, Error, Format, FrameMode, InpHexType, Interp, ModelRequest, Named, Options, ProfileAxis, RegionSet,
    Request,
};
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};

/// A clap parser for one of the library's named choices (the same spellings everywhere).
fn choice<T: Named + Send + Sync>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(T::NAMES.iter().map(|(n, _)| *n))
        .map(|s| T::NAMES.iter().find(|(n, _)| *n == s).map_or(T::NAMES[0].1, |(_, v)| *v))
}

#[derive(Parser, Debug)]
#[command(
    name = "aneumesh",
    version,
    about = "Simulation-ready geometry of abdominal aortic aneurysms: closed, conforming, tagged layer surfaces and volume meshes, one case or a cohort. All lengths in millimetres.",
    long_about = "Builds the lumen, thrombus (ILT) and wall layers of an abdominal aortic aneurysm as closed, \
conforming, tagged surfaces, and optionally one conforming, tagged volume mesh of all of them, from AneuPy's \
idealized parameters or shape descriptors, manual sections, or a patient's centerline and area profiles; \
or a whole cohort of such models. All lengths are in millimetres, areas in mm^2.\n\nExit codes: 0 success, 2 bad usage or \
input (also a --out that exists, is not empty and is not an earlier run of aneumesh), 1 a geometry \
that cannot be built, 3 an output that cannot be written (I/O). On failure no output file is written. \
A cohort exits 1 when any case failed (2 when every failure is bad input), with a summary on stderr.\n\n\
--out is one whole run: the run is written into a staging folder beside it and swapped into place, \
so the folder holds exactly the old or the new run at every moment (files of an older model are gone); \
leftovers of killed runs are removed by the next run into the same folder."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Idealized AAA from AneuPy's nine parameters (flags, or --config with AneuPy's JSON; flags override the file).
    Idealized(IdealizedArgs),
    /// Loft manual cross-sections, in the order listed, from a JSON file (format in the README).
    Sections(SectionsArgs),
    /// Patient-specific model from a centerline and wall-area / lumen-area profiles.
    Patient(PatientArgs),
    /// A vessel from a VMTK centerlines file (vmtkcenterlines' VTK XML PolyData) and its radius array.
    Vmtk(VmtkArgs),
    /// A vessel from a SimVascular path (.pth) and its segmentations (.ctgr), or a project folder with one vessel.
    #[command(name = "simvascular")]
    SimVascular(SimVascularArgs),
    /// A population of models from a spec (ranges, distributions or a table; random, Latin hypercube or Sobol), in parallel, optionally one shard of it.
    Cohort(CohortArgs),
    /// Render preview.png of a finished case folder (needs its report.json and STL surfaces).
    Preview(PreviewArgs),
    /// Union, difference or intersection of two closed STL solids (exact predicates; output closed, manifold, oriented).
    Boolean(BooleanArgs),
    /// Cut a closed STL solid by a plane, keeping the side opposite to the normal, and cap the cut.
    Cut(CutArgs),
}

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct CohortArgs {
    #[command(subcommand)]
    pub action: Option<CohortAction>,
    /// Cohort spec JSON (format in the README).
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// Output directory: one folder per case, the manifest and the contact sheet.
    #[arg(long, short, default_value = "cohort")]
    pub out: PathBuf,
    /// Run only the K-th of N disjoint slices, "K/N" (default: the Slurm array variables when set, else all cases).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Write a preview.png per case and a contact sheet (also set by the spec's outputs.preview).
    #[arg(long)]
    pub preview: bool,
    /// Worker threads (cases run in parallel; default: all cores). Files are identical for any count.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Progress lines and a summary on stderr when not on a terminal (a terminal gets a progress bar).
    #[arg(long, short)]
    pub verbose: bool,
}

#[derive(Subcommand, Debug)]
pub enum CohortAction {
    /// Join the per-shard manifests of a cohort folder into manifest.json and manifest.csv.
    Merge(MergeArgs),
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The cohort folder (its manifest.shard-*.json are merged unless manifests are given).
    #[arg(long, short, default_value = "cohort")]
    pub out: PathBuf,
    /// Shard manifests to merge (default: every manifest.shard-*.json in --out).
    pub manifests: Vec<PathBuf>,
    /// Merge even when cases are missing (a shard not run yet, or case folders absent from
    /// --out); without it both are refused (exit 2). The merged meta.missing lists missing cases.
    #[arg(long)]
    pub allow_missing: bool,
}

#[derive(Args, Debug)]
pub struct PreviewArgs {
    /// A case folder written by aneumesh (report.json plus STL surfaces).
    pub case_dir: PathBuf,
    /// Image width and height in pixels.
    #[arg(long, default_value_t = 1200)]
    pub width: u32,
    #[arg(long, default_value_t = 600)]
    pub height: u32,
    /// Title printed on the image (default: the folder's name).
    #[arg(long)]
    pub title: Option<String>,
}

#[derive(Args, Debug)]
pub struct IdealizedArgs {
    /// AneuPy parameter JSON (its Params_Idealized_Automatic.json is accepted unchanged).
    #[arg(long, alias = "config_file", value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Total length along z [mm] (default 100).
    #[arg(long, allow_negative_numbers = true)]
    pub length: Option<f64>,
    /// Lumen radius at the necks [mm] (default 5).
    #[arg(long = "radius-nondilated", alias = "radius_nondilated", allow_negative_numbers = true)]
    pub radius_nondilated: Option<f64>,
    /// Radius of the sac, without thrombus [mm] (default 12).
    #[arg(long = "radius-dilated", alias = "radius_dilated", allow_negative_numbers = true)]
    pub radius_dilated: Option<f64>,
    /// Intima thickness [mm] (default 1; 0 removes the layer).
    #[arg(long = "wall-thickness-intima", alias = "wall_thickness_intima", allow_negative_numbers = true)]
    pub wall_thickness_intima: Option<f64>,
    /// Media thickness [mm] (default 1).
    #[arg(long = "wall-thickness-media", alias = "wall_thickness_media", allow_negative_numbers = true)]
    pub wall_thickness_media: Option<f64>,
    /// Adventitia thickness [mm] (default 1).
    #[arg(long = "wall-thickness-adventitia", alias = "wall_thickness_adventitia", allow_negative_numbers = true)]
    pub wall_thickness_adventitia: Option<f64>,
    /// Thrombus (ILT) thickness at the sac [mm] (default 0: no thrombus).
    #[arg(
        long = "wall-thickness-ilt",
        aliases = ["wall_thickness_ILT", "wall_thickness_ilt", "wall-thickness-ILT"],
        allow_negative_numbers = true
    )]
    pub wall_thickness_ilt: Option<f64>,
    /// Sac offset along x [mm] (default 4).
    #[arg(long = "x-shift", alias = "x_shift", allow_negative_numbers = true)]
    pub x_shift: Option<f64>,
    /// Sac offset along y [mm] (default 0).
    #[arg(long = "y-shift", alias = "y_shift", allow_negative_numbers = true)]
    pub y_shift: Option<f64>,
    /// Shape by descriptors instead of radii: largest outer sac diameter D_max [mm].
    #[arg(long = "d-max", alias = "d_max", allow_negative_numbers = true)]
    pub d_max: Option<f64>,
    /// Dilated length L_AAA [mm] (where the outer diameter exceeds the neck's by 1%).
    #[arg(long = "l-aaa", alias = "l_aaa", allow_negative_numbers = true)]
    pub l_aaa: Option<f64>,
    /// Proximal neck outer diameter D_pn [mm] (default 20 when nothing else fixes it).
    #[arg(long = "d-pn", alias = "d_pn", allow_negative_numbers = true)]
    pub d_pn: Option<f64>,
    /// Distal neck outer diameter [mm] (default D_pn).
    #[arg(long = "d-dn", alias = "d_dn", allow_negative_numbers = true)]
    pub d_dn: Option<f64>,
    /// Asymmetry beta = r/R at the widest section, in (0, 1] (default 1, symmetric).
    #[arg(long, allow_negative_numbers = true)]
    pub beta: Option<f64>,
    /// Aspect gamma = D_max / L_AAA.
    #[arg(long, allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// Dilation chi = D_max / D_pn.
    #[arg(long, allow_negative_numbers = true)]
    pub chi: Option<f64>,
    /// Elliptic sac: minor / major axis ratio at the widest section, in (0, 1] (default 1: circular; areas stay AneuPy's).
    #[arg(long = "sac-ellipticity", alias = "sac_ellipticity", allow_negative_numbers = true)]
    pub sac_ellipticity: Option<f64>,
    /// Direction of the sac's major axis [degrees from x towards y] (default 0).
    #[arg(long = "sac-ellipse-angle", alias = "sac_ellipse_angle", allow_negative_numbers = true)]
    pub sac_ellipse_angle: Option<f64>,
    #[command(flatten)]
    pub crescent: CrescentArgs,
    /// Boxed: the subcommands' arguments are one enum, and this group would make it large.
    #[command(flatten)]
    pub iliacs: Box<IliacArgs>,
    /// Which regions to write: layered (lumen, ilt, intima, media, adventitia), wall (lumen, ilt,
    /// wall) or aneupy (AneuPy's solids: aneurysm_fluid, aneurysm_intima_ILT, media_solid,
    /// adventitia_solid).
    #[arg(long, value_parser = choice::<RegionSet>(), default_value = "layered")]
    pub regions: RegionSet,
    #[command(flatten)]
    pub common: Common,
}

/// The iliac bifurcation at the aorta's end.
#[derive(Args, Debug)]
pub struct IliacArgs {
    /// End the aorta in the iliac bifurcation at z = length: two common iliacs in the x-z plane, the left one towards +x, with the aorta's wall layers (surface formats only for now).
    #[arg(long)]
    pub iliacs: bool,
    /// Lumen radius of both iliacs at their origin [mm] (default 0.7 x radius_nondilated; needs --iliacs).
    #[arg(long = "iliac-radius", alias = "iliac_radius", allow_negative_numbers = true)]
    pub iliac_radius: Option<f64>,
    /// The left iliac's own radius [mm].
    #[arg(long = "iliac-radius-left", alias = "iliac_radius_left", allow_negative_numbers = true)]
    pub iliac_radius_left: Option<f64>,
    /// The right iliac's own radius [mm].
    #[arg(long = "iliac-radius-right", alias = "iliac_radius_right", allow_negative_numbers = true)]
    pub iliac_radius_right: Option<f64>,
    /// Full angle between the two iliac axes [degrees] (default 50).
    #[arg(long = "iliac-angle", alias = "iliac_angle", allow_negative_numbers = true)]
    pub iliac_angle: Option<f64>,
    /// The left iliac's angle from the aortic axis [degrees, 5 to 80] (default half of --iliac-angle).
    #[arg(long = "iliac-angle-left", alias = "iliac_angle_left", allow_negative_numbers = true)]
    pub iliac_angle_left: Option<f64>,
    /// The right iliac's angle from the aortic axis [degrees, 5 to 80] (default half of --iliac-angle).
    #[arg(long = "iliac-angle-right", alias = "iliac_angle_right", allow_negative_numbers = true)]
    pub iliac_angle_right: Option<f64>,
    /// Length of each iliac from the bifurcation point along its axis [mm] (default 40).
    #[arg(long = "iliac-length", alias = "iliac_length", allow_negative_numbers = true)]
    pub iliac_length: Option<f64>,
    /// Radius of the rounding at the carina [mm], more than the wall's total thickness (default: the wall's thickness plus a quarter of the smaller iliac radius).
    #[arg(long = "crotch-radius", alias = "crotch_radius", allow_negative_numbers = true)]
    pub crotch_radius: Option<f64>,
}

impl IliacArgs {
    /// The request's iliacs: `None` without `--iliacs`, and an error for an iliac option
    /// given without it (it would silently change nothing).
    fn request(&self) -> Result<Option<Box<aneumesh::IliacsRequest>>, Error> {
        let r = aneumesh::IliacsRequest {
            iliac_radius: self.iliac_radius,
            iliac_radius_left: self.iliac_radius_left,
            iliac_radius_right: self.iliac_radius_right,
            iliac_angle: self.iliac_angle,
            iliac_angle_left: self.iliac_angle_left,
            iliac_angle_right: self.iliac_angle_right,
            iliac_length: self.iliac_length,
            crotch_radius: self.crotch_radius,
        };
        if self.iliacs {
            return Ok(Some(Box::new(r)));
        }
        match r.values().iter().find(|(_, v)| v.is_some()) {
            Some((k, _)) => Err(Error::Input(format!("{k}: needs --iliacs (it shapes the iliac bifurcation)"))),
            None => Ok(None),
        }
    }
}

/// An eccentric thrombus (both modes that have one).
#[derive(Args, Debug)]
pub struct CrescentArgs {
    /// Eccentric thrombus: the direction of its thickest part [degrees from the section frame's normal, x for idealized] (default: concentric).
    #[arg(long = "ilt-angle", alias = "ilt_angle", allow_negative_numbers = true)]
    pub ilt_angle: Option<f64>,
    /// Angular width of the eccentric thrombus's crescent [degrees, up to 360] (default 180; needs --ilt-angle).
    #[arg(long = "ilt-width", alias = "ilt_width", allow_negative_numbers = true)]
    pub ilt_width: Option<f64>,
}

#[derive(Args, Debug)]
pub struct SectionsArgs {
    /// Sections JSON (format in the README).
    #[arg(long, value_name = "FILE")]
    pub config: PathBuf,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Args, Debug)]
pub struct PatientArgs {
    /// Centerline: one `x, y, z` point per line [mm] (comma or whitespace separated, `#` comments).
    #[arg(long, alias = "centerline_file", value_name = "FILE")]
    pub centerline: PathBuf,
    /// Outer-wall area profile: `length, area` per line [mm, mm^2].
    #[arg(long = "wall-area", alias = "wall_area_file", value_name = "FILE")]
    pub wall_area: PathBuf,
    /// Lumen area profile: `length, area` per line [mm, mm^2].
    #[arg(long = "lumen-area", alias = "lumen_area_file", value_name = "FILE")]
    pub lumen_area: PathBuf,
    /// Section orientation: perpendicular to the centerline (rotation-minimising frame) or horizontal (AneuPy's default).
    #[arg(long, value_parser = choice::<FrameMode>(), default_value = "tangent")]
    pub normal: FrameMode,
    /// Wall thickness inside the measured outer wall [mm]; without it the model is lumen + thrombus.
    #[arg(long = "wall-thickness", allow_negative_numbers = true)]
    pub wall_thickness: Option<f64>,
    /// Fit the centerline by a least-squares cubic B-spline with this many control points (for noisy data).
    #[arg(long, value_name = "CONTROL_POINTS")]
    pub smooth: Option<usize>,
    /// What the profiles' length column is read against: arc length along the centerline (a
    /// station at every row), or z, AneuPy's rule (a station at every centerline point, its
    /// radius read at the z of its centre, linear between rows and extrapolated beyond them).
    /// Both scale the column so that its maximum is the centerline's length.
    #[arg(long, value_parser = choice::<ProfileAxis>(), default_value = "arc-length")]
    pub profile_axis: ProfileAxis,
    /// Multiply every wall area by this factor (for cohorts of patient-based variations).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub wall_area_scale: f64,
    /// Multiply every lumen area by this factor.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub lumen_area_scale: f64,
    #[command(flatten)]
    pub crescent: CrescentArgs,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Args, Debug)]
pub struct SimVascularArgs {
    /// The vessel's path (Paths/<name>.pth): its path points are the centerline.
    #[arg(long, value_name = "FILE", requires = "segmentations", conflicts_with = "project")]
    pub path: Option<PathBuf>,
    /// The path's contour group (Segmentations/<name>.ctgr): each contour is a section in its own plane.
    #[arg(long, value_name = "FILE", requires = "path")]
    pub segmentations: Option<PathBuf>,
    /// A SimVascular project folder: its Paths/*.pth and Segmentations/*.ctgr, matched by name (one vessel).
    #[arg(long, value_name = "DIR", required_unless_present = "path")]
    pub project: Option<PathBuf>,
    /// The files' length unit; centimetres are scaled by 10 (outputs are in mm).
    #[arg(long, value_parser = choice::<aneumesh::Units>(), default_value = "mm")]
    pub units: aneumesh::Units,
    /// A wall of this thickness outside the lumen [mm]; without it the model is the lumen alone.
    #[arg(long = "wall-thickness", allow_negative_numbers = true)]
    pub wall_thickness: Option<f64>,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Args, Debug)]
pub struct VmtkArgs {
    /// VMTK centerlines (.vtp, VTK XML PolyData as vmtkcenterlines writes it: ascii, binary or appended, zlib or not) [mm].
    #[arg(long, value_name = "FILE")]
    pub centerlines: PathBuf,
    /// The point array that holds the lumen radius.
    #[arg(long, default_value = aneumesh::VMTK_RADIUS_ARRAY)]
    pub radius_array: String,
    /// Multiply the radius array by this factor (the inscribed sphere underestimates an elliptic lumen).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub radius_scale: f64,
    /// Which polyline of the file (0 = the first); one vessel until branched models exist.
    #[arg(long, default_value_t = 0)]
    pub line: usize,
    /// Section orientation: perpendicular to the centerline (rotation-minimising frame) or horizontal.
    #[arg(long, value_parser = choice::<FrameMode>(), default_value = "tangent")]
    pub normal: FrameMode,
    /// A wall of this thickness outside the lumen [mm]; without it the model is the lumen alone.
    #[arg(long = "wall-thickness", allow_negative_numbers = true)]
    pub wall_thickness: Option<f64>,
    #[command(flatten)]
    pub common: Common,
}

#[derive(Args, Debug)]
pub struct Common {
    /// Output directory (created if missing).
    #[arg(long, short, default_value = "out")]
    pub out: PathBuf,
    /// Formats to write, comma separated. Surfaces: stl, obj, vtk, vtp (default: all four);
    /// CAD solids of a loft: step (one per region and model.step), iges.
    /// With --volume: msh (Gmsh 4.1), msh22 (Gmsh 2.2), vtu (mesh.vtu plus one mesh_<face>.vtp
    /// per tagged face), inp (Abaqus), foam (OpenFOAM constant/polyMesh, in metres), vtk
    /// (legacy volume), mesh-complete (SimVascular / svMultiPhysics folders mesh/fluid,
    /// mesh/solid), and stl, obj, vtp for the region surfaces too (default: msh,vtu).
    #[arg(long, value_delimiter = ',', value_parser = choice::<Format>())]
    pub formats: Option<Vec<Format>>,
    /// Build a conforming volume mesh of all regions: linear tets, quadratic tets (mid-edge
    /// nodes on the true surfaces) or hexahedra (wedges where the grid closes).
    #[arg(long, value_parser = choice::<Element>())]
    pub volume: Option<Element>,
    /// Regions the volume formats write: fluid (the lumen), solid (every other region) or a
    /// comma list of region names (lumen,ilt,wall, ...); default all.
    #[arg(long, requires = "volume")]
    pub volume_regions: Option<String>,
    /// Elements through the thickness of each wall layer, at most: a layer thinner than that
    /// many elements of 0.4 times its longest edge gets fewer, at least 1 (needs --volume;
    /// refused without it).
    #[arg(long, default_value_t = 2, requires = "volume")]
    pub wall_layers: usize,
    /// Elements through the thrombus (default: one per edge length of its largest thickness, at least 2).
    #[arg(long, requires = "volume")]
    pub ilt_layers: Option<usize>,
    /// Lumen boundary layer: height of the first layer at the wall [mm] (enables the boundary layer).
    #[arg(long, allow_negative_numbers = true, requires = "volume")]
    pub bl_first_height: Option<f64>,
    /// Lumen boundary layer: growth ratio of successive layers (at least 1).
    #[arg(long, default_value_t = 1.2, allow_negative_numbers = true, requires = "bl_first_height")]
    pub bl_growth: f64,
    /// Lumen boundary layer: number of layers.
    #[arg(long, default_value_t = 5, requires = "bl_first_height")]
    pub bl_count: usize,
    /// Binary variants of the volume formats (msh, msh22, vtu, vtk, foam).
    #[arg(long)]
    pub binary: bool,
    /// ASCII STL (one solid per face tag, as snappyHexMesh reads patches) instead of binary.
    #[arg(long)]
    pub stl_ascii: bool,
    /// Binary (base64) VTP arrays instead of ASCII.
    #[arg(long)]
    pub vtp_binary: bool,
    /// Abaqus element type of hexahedra in mesh.inp: incompatible modes (no volumetric locking
    /// of a nearly incompressible wall), reduced integration, or the full-integration brick.
    #[arg(long, value_parser = choice::<InpHexType>(), default_value = "C3D8I")]
    pub inp_hex_type: InpHexType,
    /// Target edge length along and around the vessel [mm]; around, at least 112 segments at 1 mm and below, 112 / edge length above it, down to 16 (the report warns when a region's volume is then more than 0.1% off).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub edge_length: f64,
    /// Segments around (overrides the edge length around).
    #[arg(long)]
    pub segments: Option<usize>,
    /// Largest chordal deviation from the exact loft [mm].
    #[arg(long, allow_negative_numbers = true)]
    pub chord_tol: Option<f64>,
    /// Straight flow extension before the inlet, in lumen diameters (tangent-continuing; its
    /// surfaces are tagged <surface>_inlet_extension).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub extend_inlet: f64,
    /// Straight flow extension after the outlet, in lumen diameters (<surface>_outlet_extension).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub extend_outlet: f64,
    /// Treat thrombus thinner than this [mm] as absent at a ring (trims the thin knife edge where it ends). Default: a tenth of the edge length in volume runs (against slivers where the thrombus thins out), 0 (keep all) otherwise; a value given, 0 included, is used as given in every run.
    #[arg(long, allow_negative_numbers = true)]
    pub ilt_cutoff: Option<f64>,
    /// Interpolation of sections between stations: shape-preserving C1 (no overshoot) or C2 natural cubic.
    #[arg(long, value_parser = choice::<Interp>(), default_value = "pchip")]
    pub interp: Interp,
    /// Worker threads (default: all cores). Output is identical for any count.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print a summary to stderr.
    #[arg(long, short)]
    pub verbose: bool,
    /// Also write preview.png: the model with its wall cut away and the radius profiles.
    #[arg(long)]
    pub preview: bool,
    /// Title of the preview (default: the output folder's name).
    #[arg(long)]
    pub preview_title: Option<String>,
}

/// Options shared by `boolean` and `cut`.
#[derive(Args, Debug)]
pub struct CsgOutArgs {
    /// Output STL file. ASCII with full f64 precision and one solid per source ("a", "b", "cap") unless --binary.
    #[arg(long, short, value_name = "FILE")]
    pub out: PathBuf,
    /// Write binary STL (coordinates rounded to f32 by the format) instead of ASCII.
    #[arg(long)]
    pub binary: bool,
    /// Also write a JSON report: volumes [mm^3], triangle counts, time [s].
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Worker threads (default: all cores). The output is identical for any count.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print a summary on stderr.
    #[arg(long, short)]
    pub verbose: bool,
}

#[derive(Args, Debug)]
pub struct BooleanArgs {
    /// First solid, A (STL, binary or ASCII; closed and outward oriented). Lengths in mm.
    pub a: PathBuf,
    /// Second solid, B.
    pub b: PathBuf,
    /// The operation: union, difference (A - B) or intersection.
    #[arg(long, value_parser = choice::<csg::Op>())]
    pub op: csg::Op,
    #[command(flatten)]
    pub output: CsgOutArgs,
}

#[derive(Args, Debug)]
pub struct CutArgs {
    /// The solid to cut (STL, closed and outward oriented). Lengths in mm.
    pub input: PathBuf,
    /// A point of the cut plane, "x,y,z" [mm].
    #[arg(long, allow_negative_numbers = true)]
    pub origin: String,
    /// The plane's normal, "x,y,z": it points at the part that is removed.
    #[arg(long, allow_negative_numbers = true)]
    pub normal: String,
    #[command(flatten)]
    pub output: CsgOutArgs,
}

/// The request of a single-run subcommand (idealized, sections, patient), with its common
/// flags (for `--out` and `--verbose`). Input files are read here.
pub fn request(c: &Command) -> Result<(Request, &Common), Error> {
    let (model, common) = match c {
        Command::Idealized(a) => (ModelRequest::Idealized(idealized(a)?), &a.common),
        Command::Sections(a) => {
            let text = aneumesh::inputs::read_text(&a.config, "config")?;
            (ModelRequest::Sections(aneumesh::Sections { label: a.config.display().to_string(), text }), &a.common)
        }
        Command::Patient(a) => (ModelRequest::Patient(patient(a)?), &a.common),
        Command::Vmtk(a) => (ModelRequest::Vmtk(vmtk(a)?), &a.common),
        Command::SimVascular(a) => (ModelRequest::SimVascular(simvascular(a)?), &a.common),
        _ => return Err(Error::Input("not a single-run subcommand".into())),
    };
    Ok((Request { model, options: options(common) }, common))
}

fn idealized(a: &IdealizedArgs) -> Result<aneumesh::Idealized, Error> {
    let mut m = aneumesh::Idealized {
        length: a.length,
        radius_nondilated: a.radius_nondilated,
        radius_dilated: a.radius_dilated,
        wall_thickness_intima: a.wall_thickness_intima,
        wall_thickness_media: a.wall_thickness_media,
        wall_thickness_adventitia: a.wall_thickness_adventitia,
        wall_thickness_ilt: a.wall_thickness_ilt,
        x_shift: a.x_shift,
        y_shift: a.y_shift,
        d_max: a.d_max,
        l_aaa: a.l_aaa,
        d_pn: a.d_pn,
        d_dn: a.d_dn,
        beta: a.beta,
        gamma: a.gamma,
        chi: a.chi,
        sac_ellipticity: a.sac_ellipticity,
        sac_ellipse_angle: a.sac_ellipse_angle,
        ilt_angle: a.crescent.ilt_angle,
        ilt_width: a.crescent.ilt_width,
        regions: a.regions,
        iliacs: a.iliacs.request()?,
    };
    // Flags override the file, the file overrides AneuPy's defaults.
    if let Some(p) = &a.config {
        let (text, label) = (aneumesh::inputs::read_text(p, "config")?, p.display().to_string());
        m.fill_from_aneupy_json(aneumesh::inputs::json_object(&text, "config", &label)?, &label)?;
    }
    Ok(m)
}

fn patient(a: &PatientArgs) -> Result<aneumesh::Patient, Error> {
    let label = |p: &Path| p.display().to_string();
    let mut p = aneumesh::Patient::new(
        aneumesh::inputs::read_points(&a.centerline, "centerline")?,
        aneumesh::inputs::read_table(&a.wall_area, "wall_area")?,
        aneumesh::inputs::read_table(&a.lumen_area, "lumen_area")?,
        aneumesh::PatientSources {
            centerline: label(&a.centerline),
            wall_area: label(&a.wall_area),
            lumen_area: label(&a.lumen_area),
        },
    );
    p.normal = a.normal;
    p.wall_thickness = a.wall_thickness;
    p.smooth = a.smooth;
    p.wall_area_scale = a.wall_area_scale;
    p.lumen_area_scale = a.lumen_area_scale;
    p.ilt_angle = a.crescent.ilt_angle;
    p.ilt_width = a.crescent.ilt_width;
    p.profile_axis = a.profile_axis;
    Ok(p)
}

fn simvascular(a: &SimVascularArgs) -> Result<aneumesh::SimVascular, Error> {
    let read = match (&a.project, &a.path, &a.segmentations) {
        (Some(dir), _, _) => aneumesh::simvascular::read_project(dir)?,
        (None, Some(p), Some(s)) => aneumesh::simvascular::read(p, s)?,
        _ => return Err(Error::Input("give --path and --segmentations, or --project".into())),
    };
    Ok(aneumesh::SimVascular { units: a.units, wall_thickness: a.wall_thickness, ..read })
}

fn vmtk(a: &VmtkArgs) -> Result<aneumesh::Vmtk, Error> {
    let (centerline, radius, lines) = aneumesh::inputs::read_vmtk(&a.centerlines, &a.radius_array, a.line)?;
    Ok(aneumesh::Vmtk {
        label: a.centerlines.display().to_string(),
        centerline,
        radius,
        lines,
        line: a.line,
        radius_array: a.radius_array.clone(),
        radius_scale: a.radius_scale,
        normal: a.normal,
        wall_thickness: a.wall_thickness,
    })
}

/// The library's options from the common flags. A preview without a title is titled with the
/// output folder's name.
fn options(c: &Common) -> Options {
    let preview_title = match (&c.preview_title, c.preview) {
        (Some(t), _) => Some(t.clone()),
        (None, true) => Some(
            std::fs::canonicalize(&c.out)
                .unwrap_or(c.out.clone())
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        ),
        (None, false) => None,
    };
    Options {
        formats: c.formats.clone(),
        volume: c.volume,
        volume_regions: c.volume_regions.clone(),
        wall_layers: c.wall_layers,
        ilt_layers: c.ilt_layers,
        bl_first_height: c.bl_first_height,
        bl_growth: c.bl_growth,
        bl_count: c.bl_count,
        binary: c.binary,
        stl_ascii: c.stl_ascii,
        vtp_binary: c.vtp_binary,
        inp_hex_type: c.inp_hex_type,
        edge_length: c.edge_length,
        segments: c.segments,
        chord_tol: c.chord_tol,
        extend_inlet: c.extend_inlet,
        extend_outlet: c.extend_outlet,
        ilt_cutoff: c.ilt_cutoff,
        interp: c.interp,
        threads: c.threads,
        preview: c.preview,
        preview_title,
    }
}

#[cfg(test)]
mod tests {
    //! `command.txt` is `Request::to_argv`: parsing it must give back the very request.
    use super::*;

    fn data(p: &str) -> String {
        format!("{}/../../data/{p}", env!("CARGO_MANIFEST_DIR"))
    }

    /// Parses `aneumesh <argv> --out o` and converts it as a run would.
    fn parse(argv: &[String]) -> Request {
        let mut full = vec!["aneumesh".to_string()];
        full.extend(argv.iter().cloned());
        full.extend(["--out".to_string(), "o".to_string()]);
        let cli = Cli::try_parse_from(&full).unwrap_or_else(|e| panic!("{full:?}: {e}"));
        request(&cli.command).unwrap_or_else(|e| panic!("{full:?}: {e}")).0
    }

    fn round_trip(r: &Request) {
        let argv = r.to_argv();
        assert_eq!(&parse(&argv), r, "argv {argv:?}");
    }

    /// Options that differ from every default, so every flag is written and read.
    fn unusual_options() -> Options {
        Options {
            formats: Some(vec![Format::Msh22, Format::Inp, Format::Stl]),
            volume: Some(Element::Tet10),
            volume_regions: Some("ilt,wall".into()),
            wall_layers: 3,
            ilt_layers: Some(4),
            bl_first_height: Some(0.05),
            bl_growth: 1.1,
            bl_count: 7,
            binary: true,
            stl_ascii: true,
            vtp_binary: true,
            inp_hex_type: InpHexType::C3d8r,
            edge_length: 0.1 + 0.2,
            segments: Some(48),
            chord_tol: Some(1e-3),
            extend_inlet: 2.5,
            extend_outlet: -0.0,
            ilt_cutoff: Some(0.25),
            interp: Interp::C2,
            threads: Some(3),
            preview: true,
            preview_title: Some("a case, with spaces".into()),
        }
    }

    #[test]
    fn idealized_requests_round_trip() {
        round_trip(&Request { model: ModelRequest::Idealized(Default::default()), options: Options::default() });
        let every = aneumesh::Idealized {
            length: Some(123.25),
            radius_nondilated: Some(std::f64::consts::PI),
            radius_dilated: Some(17.0),
            wall_thickness_intima: Some(0.0),
            wall_thickness_media: Some(1e-7),
            wall_thickness_adventitia: Some(0.7),
            wall_thickness_ilt: Some(3.0),
            x_shift: Some(-4.5),
            y_shift: Some(1.0 / 3.0),
            d_max: Some(50.0),
            l_aaa: Some(60.0),
            d_pn: Some(20.0),
            d_dn: Some(21.0),
            beta: Some(0.8),
            gamma: Some(0.9),
            chi: Some(2.5),
            sac_ellipticity: Some(0.7),
            sac_ellipse_angle: Some(-30.0),
            ilt_angle: Some(45.0),
            ilt_width: Some(239.99999999999997),
            regions: RegionSet::Aneupy,
            iliacs: Some(Box::new(aneumesh::IliacsRequest {
                iliac_radius: Some(3.25),
                iliac_radius_left: Some(3.0),
                iliac_radius_right: None,
                iliac_angle: Some(60.0),
                iliac_angle_left: None,
                iliac_angle_right: Some(35.0),
                iliac_length: Some(45.5),
                crotch_radius: Some(4.0),
            })),
        };
        round_trip(&Request { model: ModelRequest::Idealized(every), options: unusual_options() });
        let with_defaults = aneumesh::Idealized { iliacs: Some(Default::default()), ..Default::default() };
        round_trip(&Request { model: ModelRequest::Idealized(with_defaults), options: Options::default() });
        // A cut-off of 0 given is not the default (a volume run would raise the default).
        let zero = Options { ilt_cutoff: Some(0.0), volume: Some(Element::Tet4), ..Options::default() };
        round_trip(&Request { model: ModelRequest::Idealized(Default::default()), options: zero.clone() });
        assert!(Request { model: ModelRequest::Idealized(Default::default()), options: zero }
            .to_argv()
            .windows(2)
            .any(|w| w == ["--ilt-cutoff", "0"]));
    }

    #[test]
    fn patient_and_sections_requests_round_trip() {
        let (c, w, l) = (data("patient/centerline.txt"), data("patient/wall_area.txt"), data("patient/lumen_area.txt"));
        let read = |p: &str| aneumesh::inputs::read_table(Path::new(p), "t").unwrap();
        let mut p = aneumesh::Patient::new(
            aneumesh::inputs::read_points(Path::new(&c), "c").unwrap(),
            read(&w),
            read(&l),
            aneumesh::PatientSources { centerline: c.clone(), wall_area: w.clone(), lumen_area: l.clone() },
        );
        round_trip(&Request { model: ModelRequest::Patient(p.clone()), options: Options::default() });
        p.normal = FrameMode::FixedZ;
        p.wall_thickness = Some(1.5);
        p.smooth = Some(12);
        p.wall_area_scale = 1.1;
        p.lumen_area_scale = 0.9;
        p.ilt_angle = Some(-20.0);
        p.ilt_width = Some(200.0);
        p.profile_axis = ProfileAxis::Z;
        round_trip(&Request { model: ModelRequest::Patient(p), options: unusual_options() });
        for s in ["sections/arch.json", "sections/aneupy_makecut.json"] {
            let path = data(s);
            let text = std::fs::read_to_string(&path).unwrap();
            let model = ModelRequest::Sections(aneumesh::Sections { label: path, text });
            round_trip(&Request { model, options: Options { segments: Some(32), ..Options::default() } });
        }
    }

    #[test]
    fn vmtk_requests_round_trip() {
        let path = format!("{}/../io/tests/fixtures/vtp/appended_raw_zlib.vtp", env!("CARGO_MANIFEST_DIR"));
        for (line, array, scale, wall) in
            [(0, aneumesh::VMTK_RADIUS_ARRAY, 1.0, None), (1, "MaximumInscribedSphereRadius", 0.9, Some(1.5))]
        {
            let (centerline, radius, lines) = aneumesh::inputs::read_vmtk(Path::new(&path), array, line).unwrap();
            let v = aneumesh::Vmtk {
                label: path.clone(),
                centerline,
                radius,
                lines,
                line,
                radius_array: array.to_string(),
                radius_scale: scale,
                normal: FrameMode::RotationMinimising,
                wall_thickness: wall,
            };
            round_trip(&Request { model: ModelRequest::Vmtk(v), options: unusual_options() });
        }
    }

    #[test]
    fn simvascular_requests_round_trip() {
        let fixture = |f: &str| format!("{}/../io/tests/fixtures/simvascular/{f}", env!("CARGO_MANIFEST_DIR"));
        let read =
            aneumesh::simvascular::read(Path::new(&fixture("bent.pth")), Path::new(&fixture("bent.ctgr"))).unwrap();
        round_trip(&Request { model: ModelRequest::SimVascular(read.clone()), options: Options::default() });
        let v = aneumesh::SimVascular { units: aneumesh::Units::Cm, wall_thickness: Some(0.2), ..read };
        round_trip(&Request { model: ModelRequest::SimVascular(v), options: unusual_options() });
    }

    #[test]
    fn cohort_cases_round_trip() {
        for spec in ["cohort/idealized_lhs.json", "cohort/patient_variations.json"] {
            let cases = aneumesh::cohort::requests_from_file(Path::new(&data(spec))).unwrap();
            assert!(cases.len() >= 10, "{spec}: {} cases", cases.len());
            for c in &cases {
                round_trip(&c.request);
            }
        }
    }
}
