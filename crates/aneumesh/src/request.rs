//! Typed requests: what to build (one of the modes) and how (the options every mode shares).
//!
//! A request is plain data with no files and no argument vector: the CLI fills it from flags
//! and files, the Python package from keyword arguments (through [`Request::from_json`]), a
//! cohort from a spec. [`Request::to_argv`] turns it back into the CLI's flags, which is how a
//! cohort case folder's `command.txt` is written; the CLI's tests check that parsing those flags
//! gives back the same request.
//!
//! Field names are the CLI's long flags with `-` written `_`; AneuPy's spellings are accepted
//! as aliases (`wall_thickness_ILT`).

use crate::names::{serde_formats, serde_named, serde_named_opt};
use crate::{Error, Result};
pub use aneumesh_io::volume::InpHexType;
pub use aneumesh_io::Format;
use centerline::FrameMode;
use serde::{Deserialize, Serialize};
use sweep::cases::{ProfileAxis, RegionSet};
use sweep::Interp;
use tetmesh::Element;

/// One model to build, and how.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// The mode and its inputs.
    pub model: ModelRequest,
    /// Sampling, meshing and output options.
    pub options: Options,
}

/// The mode of a request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelRequest {
    /// AneuPy's nine parameters, or shape descriptors.
    Idealized(Idealized),
    /// Manual sections (a sections file's JSON).
    Sections(Sections),
    /// A patient's centerline and area profiles.
    Patient(Patient),
    /// A VMTK centerline with its radius array.
    Vmtk(Vmtk),
    /// A SimVascular path and its segmentations.
    #[serde(rename = "simvascular")]
    SimVascular(SimVascular),
}

impl ModelRequest {
    /// The mode's name, as the CLI's subcommand.
    pub fn mode(&self) -> &'static str {
        match self {
            ModelRequest::Idealized(_) => "idealized",
            ModelRequest::Sections(_) => "sections",
            ModelRequest::Patient(_) => "patient",
            ModelRequest::Vmtk(_) => "vmtk",
            ModelRequest::SimVascular(_) => "simvascular",
        }
    }
}

/// `idealized`: AneuPy's parameters (unset ones take AneuPy's defaults), or a sac by
/// descriptors when any of `d_max` ... `chi` is set. Lengths in mm, angles in degrees.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(missing_docs)] // each field is the CLI flag of the same name, documented there
pub struct Idealized {
    pub length: Option<f64>,
    pub radius_nondilated: Option<f64>,
    pub radius_dilated: Option<f64>,
    pub wall_thickness_intima: Option<f64>,
    pub wall_thickness_media: Option<f64>,
    pub wall_thickness_adventitia: Option<f64>,
    #[serde(alias = "wall_thickness_ILT")]
    pub wall_thickness_ilt: Option<f64>,
    pub x_shift: Option<f64>,
    pub y_shift: Option<f64>,
    pub d_max: Option<f64>,
    pub l_aaa: Option<f64>,
    pub d_pn: Option<f64>,
    pub d_dn: Option<f64>,
    pub beta: Option<f64>,
    pub gamma: Option<f64>,
    pub chi: Option<f64>,
    pub sac_ellipticity: Option<f64>,
    pub sac_ellipse_angle: Option<f64>,
    pub ilt_angle: Option<f64>,
    pub ilt_width: Option<f64>,
    /// Which regions to write.
    #[serde(with = "serde_named")]
    pub regions: RegionSet,
    /// The iliac bifurcation at the aorta's end (`--iliacs`); `None` for the unbranched tube.
    /// (Boxed: most requests have none.)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iliacs: Option<Box<IliacsRequest>>,
}

/// `--iliacs` and its options: two common iliacs in the plane of x and the axis (the left one
/// towards +x), starting where the aorta ends. Unset values take the defaults below; a side's
/// own value overrides the shared one. Lengths in mm, angles in degrees.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IliacsRequest {
    /// Lumen radius at the iliacs' origin (default 0.7 x `radius_nondilated`).
    pub iliac_radius: Option<f64>,
    /// The left iliac's own radius.
    pub iliac_radius_left: Option<f64>,
    /// The right iliac's own radius.
    pub iliac_radius_right: Option<f64>,
    /// The full angle between the two iliac axes (default 50).
    pub iliac_angle: Option<f64>,
    /// The left iliac's angle from the aortic axis (default half of `iliac_angle`).
    pub iliac_angle_left: Option<f64>,
    /// The right iliac's angle from the aortic axis (default half of `iliac_angle`).
    pub iliac_angle_right: Option<f64>,
    /// Length of each iliac from the bifurcation point along its axis (default 40).
    pub iliac_length: Option<f64>,
    /// Radius of the rounding at the carina (default: the wall's thickness plus a quarter of
    /// the smaller iliac radius).
    pub crotch_radius: Option<f64>,
}

/// The default iliac radius as a share of the aorta's lumen radius at the necks.
pub const ILIAC_RADIUS_SHARE: f64 = 0.7;
/// The default full angle between the iliacs (degrees) and their length (mm).
pub const ILIAC_ANGLE: f64 = 50.0;
pub const ILIAC_LENGTH: f64 = 40.0;

impl IliacsRequest {
    /// The values as (flag name, value) pairs, in flag order.
    pub fn values(&self) -> [(&'static str, Option<f64>); 8] {
        [
            ("iliac_radius", self.iliac_radius),
            ("iliac_radius_left", self.iliac_radius_left),
            ("iliac_radius_right", self.iliac_radius_right),
            ("iliac_angle", self.iliac_angle),
            ("iliac_angle_left", self.iliac_angle_left),
            ("iliac_angle_right", self.iliac_angle_right),
            ("iliac_length", self.iliac_length),
            ("crotch_radius", self.crotch_radius),
        ]
    }

    /// The junction's parameters, with the defaults filled in; `neck_radius` is the aorta's
    /// lumen radius at the necks.
    pub fn resolve(&self, neck_radius: f64) -> branch::Iliacs {
        let r = self.iliac_radius.unwrap_or(ILIAC_RADIUS_SHARE * neck_radius);
        let half = 0.5 * self.iliac_angle.unwrap_or(ILIAC_ANGLE);
        let l = self.iliac_length.unwrap_or(ILIAC_LENGTH);
        branch::Iliacs {
            radius: [self.iliac_radius_left.unwrap_or(r), self.iliac_radius_right.unwrap_or(r)],
            angle_deg: [self.iliac_angle_left.unwrap_or(half), self.iliac_angle_right.unwrap_or(half)],
            length: [l, l],
            crotch_radius: self.crotch_radius,
        }
    }
}

impl Idealized {
    /// The parameters as (flag name, value) pairs, in flag order; `None` where unset.
    pub fn values(&self) -> [(&'static str, Option<f64>); 20] {
        [
            ("length", self.length),
            ("radius_nondilated", self.radius_nondilated),
            ("radius_dilated", self.radius_dilated),
            ("wall_thickness_intima", self.wall_thickness_intima),
            ("wall_thickness_media", self.wall_thickness_media),
            ("wall_thickness_adventitia", self.wall_thickness_adventitia),
            ("wall_thickness_ilt", self.wall_thickness_ilt),
            ("x_shift", self.x_shift),
            ("y_shift", self.y_shift),
            ("d_max", self.d_max),
            ("l_aaa", self.l_aaa),
            ("d_pn", self.d_pn),
            ("d_dn", self.d_dn),
            ("beta", self.beta),
            ("gamma", self.gamma),
            ("chi", self.chi),
            ("sac_ellipticity", self.sac_ellipticity),
            ("sac_ellipse_angle", self.sac_ellipse_angle),
            ("ilt_angle", self.ilt_angle),
            ("ilt_width", self.ilt_width),
        ]
    }

    /// Fills the parameters not yet set from AneuPy's parameter JSON
    /// (`Params_Idealized_Automatic.json`, keys exactly as AneuPy writes them, plus aneumesh's
    /// shape keys). Unknown keys are an error: a misspelt key silently falling back to a
    /// default is how wrong models get simulated. `label` names the file in messages.
    pub fn fill_from_aneupy_json(&mut self, text: &str, label: &str) -> Result<()> {
        #[derive(Deserialize, Default)]
        #[serde(deny_unknown_fields)]
        struct File {
            length: Option<f64>,
            radius_nondilated: Option<f64>,
            radius_dilated: Option<f64>,
            wall_thickness_intima: Option<f64>,
            wall_thickness_media: Option<f64>,
            wall_thickness_adventitia: Option<f64>,
            #[serde(rename = "wall_thickness_ILT")]
            wall_thickness_ilt: Option<f64>,
            x_shift: Option<f64>,
            y_shift: Option<f64>,
            sac_ellipticity: Option<f64>,
            sac_ellipse_angle: Option<f64>,
            ilt_angle: Option<f64>,
            ilt_width: Option<f64>,
        }
        let f: File = serde_json::from_str(text).map_err(|e| Error::Input(format!("config = {label}: {e}")))?;
        let fill = |mine: &mut Option<f64>, theirs: Option<f64>| *mine = mine.or(theirs);
        fill(&mut self.length, f.length);
        fill(&mut self.radius_nondilated, f.radius_nondilated);
        fill(&mut self.radius_dilated, f.radius_dilated);
        fill(&mut self.wall_thickness_intima, f.wall_thickness_intima);
        fill(&mut self.wall_thickness_media, f.wall_thickness_media);
        fill(&mut self.wall_thickness_adventitia, f.wall_thickness_adventitia);
        fill(&mut self.wall_thickness_ilt, f.wall_thickness_ilt);
        fill(&mut self.x_shift, f.x_shift);
        fill(&mut self.y_shift, f.y_shift);
        fill(&mut self.sac_ellipticity, f.sac_ellipticity);
        fill(&mut self.sac_ellipse_angle, f.sac_ellipse_angle);
        fill(&mut self.ilt_angle, f.ilt_angle);
        fill(&mut self.ilt_width, f.ilt_width);
        Ok(())
    }
}

/// `sections`: the text of a sections file (format in the README) and a label for it (its
/// path, which the report records).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sections {
    /// Where the sections came from (a path, or `<dict>`), recorded in the report.
    pub label: String,
    /// The sections JSON.
    pub text: String,
}

/// `patient`: a centerline (mm) and the outer-wall and lumen area profiles (rows of arc length
/// in mm and area in mm^2), with labels for the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)] // the flags of the same names document them
pub struct Patient {
    pub centerline: Vec<[f64; 3]>,
    pub wall_area: Vec<[f64; 2]>,
    pub lumen_area: Vec<[f64; 2]>,
    /// Where the three inputs came from (paths, or `<array>`), recorded in the report and used
    /// by [`Request::to_argv`].
    pub sources: PatientSources,
    #[serde(with = "serde_named")]
    pub normal: FrameMode,
    pub wall_thickness: Option<f64>,
    pub smooth: Option<usize>,
    pub wall_area_scale: f64,
    pub lumen_area_scale: f64,
    pub ilt_angle: Option<f64>,
    pub ilt_width: Option<f64>,
    /// What the profiles' length column is read against: arc length (default) or, as AneuPy
    /// does, the z coordinate of each centerline point.
    #[serde(with = "serde_named")]
    pub profile_axis: ProfileAxis,
}

/// `vmtk`: one polyline of a VMTK centerlines file (`vmtkcenterlines`, VTK XML PolyData) and
/// the radius array along it; the lumen radius at each point is the array's value times
/// `radius_scale`, and a wall of `wall_thickness` may be put outside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)] // the flags of the same names document them
pub struct Vmtk {
    /// Where the centerlines came from (a path), recorded in the report and used by
    /// [`Request::to_argv`].
    pub label: String,
    /// The chosen polyline's points (mm) and the radius array's values at them.
    pub centerline: Vec<[f64; 3]>,
    pub radius: Vec<f64>,
    /// How many polylines the file has (the report says which one was used).
    pub lines: usize,
    pub line: usize,
    pub radius_array: String,
    pub radius_scale: f64,
    #[serde(with = "serde_named")]
    pub normal: FrameMode,
    pub wall_thickness: Option<f64>,
}

/// `simvascular`: a SimVascular path (`.pth`) and its contour group (`.ctgr`), as read from the
/// files, in the files' `units`. The centerline is the path's own points; each contour is a
/// section in its own plane (normal to its path point's tangent) at its path point; a wall of
/// `wall_thickness` mm may be put outside the lumen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)] // the flags of the same names document them
pub struct SimVascular {
    /// Where the files came from (paths), recorded in the report and used by
    /// [`Request::to_argv`]; `project` is the project folder when the files were found in one.
    pub path_label: String,
    pub segmentations_label: String,
    pub project: Option<String>,
    /// The path's points: SimVascular's ids and positions, in file order.
    pub path_ids: Vec<u32>,
    pub path_points: Vec<[f64; 3]>,
    pub contours: Vec<SvSection>,
    #[serde(with = "serde_named")]
    pub units: Units,
    pub wall_thickness: Option<f64>,
}

/// One contour of a SimVascular contour group: its path point (id, position and tangent, as
/// the file gives them) and its closed curve's 3D points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct SvSection {
    pub id: u32,
    pub closed: bool,
    pub path_point: u32,
    pub pos: [f64; 3],
    pub tangent: [f64; 3],
    pub points: Vec<[f64; 3]>,
}

/// The length unit of imported files; aneumesh converts to millimetres.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Units {
    /// Millimetres (no scaling).
    #[default]
    Mm,
    /// Centimetres (SimVascular's models often are): scaled by 10.
    Cm,
}

impl Units {
    /// The factor that takes a length in these units to millimetres.
    pub fn to_mm(self) -> f64 {
        match self {
            Units::Mm => 1.0,
            Units::Cm => 10.0,
        }
    }
}

impl aneumesh_core::Named for Units {
    const FIELD: &'static str = "units";
    const NAMES: &'static [(&'static str, Self)] = &[("mm", Units::Mm), ("cm", Units::Cm)];
}

/// VMTK's name of the radius array of `vmtkcenterlines`.
pub const VMTK_RADIUS_ARRAY: &str = "MaximumInscribedSphereRadius";

/// Labels of a patient's three inputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct PatientSources {
    pub centerline: String,
    pub wall_area: String,
    pub lumen_area: String,
}

impl Patient {
    /// A patient request with the CLI's defaults for everything but the data.
    pub fn new(
        centerline: Vec<[f64; 3]>,
        wall_area: Vec<[f64; 2]>,
        lumen_area: Vec<[f64; 2]>,
        sources: PatientSources,
    ) -> Patient {
        Patient {
            centerline,
            wall_area,
            lumen_area,
            sources,
            normal: FrameMode::RotationMinimising,
            wall_thickness: None,
            smooth: None,
            wall_area_scale: 1.0,
            lumen_area_scale: 1.0,
            ilt_angle: None,
            ilt_width: None,
            profile_axis: ProfileAxis::ArcLength,
        }
    }
}

/// What every mode shares: sampling, the volume mesh, formats, threads, the preview. Defaults
/// are the CLI's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(missing_docs)] // each field is the CLI flag of the same name, documented there
pub struct Options {
    /// `None`: surfaces stl, obj, vtk, vtp; with a volume mesh msh, vtu.
    #[serde(with = "serde_formats")]
    pub formats: Option<Vec<Format>>,
    #[serde(with = "serde_named_opt")]
    pub volume: Option<Element>,
    /// `fluid`, `solid` or a comma list of region names: the regions the volume formats write.
    pub volume_regions: Option<String>,
    pub wall_layers: usize,
    pub ilt_layers: Option<usize>,
    pub bl_first_height: Option<f64>,
    pub bl_growth: f64,
    pub bl_count: usize,
    pub binary: bool,
    pub stl_ascii: bool,
    pub vtp_binary: bool,
    #[serde(with = "serde_named")]
    pub inp_hex_type: InpHexType,
    pub edge_length: f64,
    pub segments: Option<usize>,
    pub chord_tol: Option<f64>,
    pub extend_inlet: f64,
    pub extend_outlet: f64,
    /// `None`: the default, a tenth of the edge length in volume runs and 0 otherwise; a given
    /// cut-off, 0 included, is used as given.
    pub ilt_cutoff: Option<f64>,
    #[serde(with = "serde_named")]
    pub interp: Interp,
    /// Worker threads (`None`: one per core). Files are identical for any count.
    pub threads: Option<usize>,
    pub preview: bool,
    pub preview_title: Option<String>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            formats: None,
            volume: None,
            volume_regions: None,
            wall_layers: 2,
            ilt_layers: None,
            bl_first_height: None,
            bl_growth: 1.2,
            bl_count: 5,
            binary: false,
            stl_ascii: false,
            vtp_binary: false,
            inp_hex_type: InpHexType::C3d8i,
            edge_length: 1.0,
            segments: None,
            chord_tol: None,
            extend_inlet: 0.0,
            extend_outlet: 0.0,
            ilt_cutoff: None,
            interp: Interp::Pchip,
            threads: None,
            preview: false,
            preview_title: None,
        }
    }
}

impl Options {
    /// The formats to write: the given ones, or the defaults of a surface or volume run.
    pub fn formats(&self) -> Vec<Format> {
        self.formats.clone().unwrap_or_else(|| {
            if self.volume.is_some() {
                vec![Format::Msh, Format::Vtu]
            } else {
                vec![Format::Stl, Format::Obj, Format::Vtk, Format::Vtp]
            }
        })
    }
}

/// Fields of a JSON object that are options (the keys of `Options` as serde writes them).
fn option_keys() -> Vec<String> {
    match serde_json::to_value(Options::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

impl Request {
    /// A request from one flat JSON object, the form of the Python package's keyword arguments:
    /// `{"mode": "idealized" | "sections" | "patient" | "vmtk", ...}` with the mode's fields and
    /// the options side by side, named as the CLI's flags with `_`. Patient data are arrays of
    /// rows or paths; a sections `config` is an object or a path; an idealized `config` (or
    /// `config_file`) is a path to AneuPy's JSON, whose values the given fields override; vmtk's
    /// `centerlines` is the path of the .vtp file. Reading those paths is the only file access
    /// of the library outside [`crate::Build::write`].
    pub fn from_json(text: &str) -> Result<Request> {
        let mut obj = parse_object(text)?;
        let mode = match obj.remove("mode") {
            Some(serde_json::Value::String(m)) => m,
            Some(v) => return Err(Error::Input(format!("mode = {v}: use {MODES}"))),
            None => return Err(Error::Input(format!("mode: missing; use {MODES}"))),
        };
        let (model_fields, option_fields) = split_options(obj);
        let options: Options = from_value(option_fields.into(), "options")?;
        let model = crate::inputs::model_from_json(&mode, model_fields)?;
        Ok(Request { model, options })
    }

    /// This request with the fields of a flat JSON object (no `mode`) set or overridden:
    /// how Python's `Model.volume_mesh(kind, **options)` asks for the same model with a mesh.
    pub fn with_json(&self, text: &str) -> Result<Request> {
        let obj = parse_object(text)?;
        let (model_fields, option_fields) = split_options(obj);
        let mut options = match serde_json::to_value(&self.options) {
            Ok(serde_json::Value::Object(m)) => m,
            _ => return Err(Error::Input("options: cannot be represented as JSON".into())),
        };
        options.extend(option_fields);
        let options: Options = from_value(options.into(), "options")?;
        let model = if model_fields.is_empty() {
            self.model.clone()
        } else {
            crate::inputs::model_with_json(&self.model, model_fields)?
        };
        Ok(Request { model, options })
    }

    /// The CLI's arguments that rebuild this request, after the program name and before
    /// `--out`: the subcommand, then every value that differs from the CLI's default, in flag
    /// order. Numbers are written shortest-round-trip, so parsing them gives the same bits.
    pub fn to_argv(&self) -> Vec<String> {
        let mut a = vec![self.model.mode().to_string()];
        crate::argv::model(&mut a, &self.model);
        crate::argv::options(&mut a, &self.options);
        a
    }
}

/// The modes of a JSON request, for messages.
pub(crate) const MODES: &str = "\"idealized\", \"sections\", \"patient\", \"vmtk\" or \"simvascular\"";

fn parse_object(text: &str) -> Result<serde_json::Map<String, serde_json::Value>> {
    match serde_json::from_str(text) {
        Ok(serde_json::Value::Object(m)) => Ok(m),
        Ok(v) => Err(Error::Input(format!("request = {v}: give an object of named values"))),
        Err(e) => Err(Error::Input(format!("request: {e}"))),
    }
}

type Fields = serde_json::Map<String, serde_json::Value>;

/// Splits an object into the mode's fields and the options.
fn split_options(obj: Fields) -> (Fields, Fields) {
    let keys = option_keys();
    obj.into_iter().partition(|(k, _)| !keys.contains(k))
}

/// Deserializes `v`. serde's messages do not say which field a wrong value was given for, so
/// on failure each field of an object is tried alone, and the message names the first one that
/// fails, with its value (`edge_length = "x": invalid type: ...`); `what` names the whole.
pub(crate) fn from_value<T: for<'de> Deserialize<'de>>(v: serde_json::Value, what: &str) -> Result<T> {
    serde_json::from_value::<T>(v.clone()).map_err(|e| {
        let culprit = v.as_object().and_then(|m| {
            m.iter().find_map(|(k, x)| {
                let alone = serde_json::Value::Object([(k.clone(), x.clone())].into_iter().collect());
                serde_json::from_value::<T>(alone).err().map(|e| format!("{k} = {x}: {e}"))
            })
        });
        Error::Input(culprit.unwrap_or_else(|| format!("{what}: {e}")))
    })
}
