//! `report.json` as a type: what was built, measured on the output (volumes, areas,
//! descriptors, layer thicknesses), how the loft relates to the input stations, and timings.
//! The same [`Report`] feeds the file, the cohort manifest and the preview.
//!
//! The file's bytes: the report goes through `serde_json::Value`, whose maps keep keys sorted,
//! and numbers print shortest-round-trip, so the file is deterministic apart from
//! `timings_ms`. A number that is not finite is written `null` (as an absent `Option`).

use crate::cases::Case;
use crate::request::Format;
use aneumesh_core::{FaceTag, TriMesh, VolumeMesh};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::time::Duration;
use sweep::{Model, Resolution};

/// The whole report of one run. Fields that only one kind of run has are absent in the others
/// (`solids` and `interfaces` for sections with solids; `descriptors`, `layers`, `profile`,
/// `loft`, `flow_extensions` and `volume_mesh` for lofted models).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the README documents report.json key by key
pub struct Report {
    pub tool: String,
    pub version: String,
    pub units: String,
    pub mode: String,
    pub inputs: Value,
    pub resolution: ResolutionReport,
    pub regions: Vec<RegionReport>,
    pub total_volume: f64,
    pub vertices_shared_pool: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub descriptors: Option<Descriptors>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layers: Option<Vec<LayerReport>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<ProfileReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loft: Option<LoftReport>,
    /// Present (possibly null) for lofted models.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "double_option")]
    pub flow_extensions: Option<Option<FlowExtensions>>,
    /// Present (possibly null) for lofted models.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "double_option")]
    pub volume_mesh: Option<Option<VolumeMeshReport>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solids: Option<Vec<SolidReport>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interfaces: Option<Vec<InterfaceReport>>,
    /// The iliac bifurcation of a branched model (`--iliacs`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bifurcation: Option<BifurcationReport>,
    pub warnings: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preview: Option<String>,
    /// Milliseconds per phase; the only part that changes between runs.
    pub timings_ms: BTreeMap<String, f64>,
}

/// `Option<Option<T>>` as "absent / null / value".
mod double_option {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<T: Serialize, S: Serializer>(v: &Option<Option<T>>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(inner) => inner.serialize(s),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(d: D) -> Result<Option<Option<T>>, D::Error> {
        Option::<T>::deserialize(d).map(Some)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct ResolutionReport {
    pub edge_length: f64,
    pub segments: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rings: Option<usize>,
    pub chord_tol: Option<f64>,
    pub interpolation: String,
    pub formats: Vec<String>,
}

/// One region's surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct RegionReport {
    /// File stem.
    pub name: String,
    /// Region name (`lumen`, `wall`, ...).
    pub region: String,
    pub id: u32,
    pub volume: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loft_volume: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volume_error_relative: Option<f64>,
    pub area: f64,
    pub triangles: usize,
    pub vertices: usize,
    pub faces: Vec<FaceReport>,
    pub files: Vec<String>,
    // Sections with solids only:
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expression: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluated_as: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rewritten_for_conformity: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub caps: Option<Vec<Value>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rim_splits_removed: Option<usize>,
    // CAD files (step, iges) of lofted models only: `exact` or `interpolated`, and the largest
    // distance measured between the files' surfaces and the exact loft.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cad_kind: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cad_max_deviation_mm: Option<f64>,
}

/// The iliac bifurcation: where it is, how it was built, and each branch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the README documents report.json key by key
pub struct BifurcationReport {
    pub point: [f64; 3],
    pub angle_between_deg: f64,
    pub joint_arc_length: f64,
    pub aorta_radius: f64,
    pub crotch_radius: f64,
    pub turn_length: f64,
    pub wall_thickness: f64,
    pub lumen_wall_max_normal_angle_deg: f64,
    pub branches: Vec<BranchReport>,
}

/// One daughter branch of a bifurcation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct BranchReport {
    pub name: String,
    pub direction: [f64; 3],
    pub angle_from_aorta_deg: f64,
    pub radius: f64,
    pub length: f64,
    pub outlet_center: [f64; 3],
    pub outlet_lumen_area: f64,
}

/// One face tag of a region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct FaceReport {
    pub id: u32,
    pub name: Option<String>,
    pub area: f64,
    pub triangles: usize,
}

impl FaceReport {
    /// Every face tag of `mesh`, with `name` naming each id.
    pub fn all(mesh: &TriMesh, name: &dyn Fn(u32) -> Option<String>) -> Vec<FaceReport> {
        mesh.face_id_set()
            .into_iter()
            .map(|id| FaceReport {
                id,
                name: name(id),
                area: mesh.area_of(id),
                triangles: mesh.face_ids.iter().filter(|&&f| f == id).count(),
            })
            .collect()
    }
}

/// Shape descriptors measured on the outer wall.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Descriptors {
    pub measured_on: String,
    pub d_max: Option<f64>,
    pub d_max_arc_length: Option<f64>,
    pub d_pn: Option<f64>,
    pub d_dn: Option<f64>,
    pub l_aaa: Option<f64>,
    pub r_posterior: Option<f64>,
    pub r_anterior: Option<f64>,
    pub beta: Option<f64>,
    pub gamma: Option<f64>,
    pub chi: Option<f64>,
}

/// Thickness of one layer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct LayerReport {
    pub region: String,
    /// The thinnest positive thickness on the grid's rays; `None` (null) where the layer is
    /// absent everywhere.
    pub min_thickness: Option<f64>,
    pub max_thickness: f64,
    pub present_on_rings: usize,
}

/// Radius of each boundary along the vessel (equivalent radii where sections are not round).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct ProfileReport {
    pub arc_length: Vec<f64>,
    pub boundaries: Vec<String>,
    pub radii: Vec<Vec<f64>>,
    pub radii_are: String,
}

/// How the exact loft relates to the stations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct LoftReport {
    pub stations: usize,
    pub station_arc_lengths: Vec<f64>,
    pub interpolation: String,
    pub exact_through_stations: bool,
    pub boundaries: Vec<LoftBoundary>,
    pub centerline_length: f64,
    pub rings_include_every_station: bool,
}

/// Per boundary: deviation at the stations, excursion between them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct LoftBoundary {
    pub boundary: usize,
    pub max_station_deviation: f64,
    pub max_excursion_between_stations: f64,
    pub excursion_arc_length: f64,
}

/// Where the vessel proper lies on a loft with flow extensions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct FlowExtensions {
    pub vessel_arc_lengths: [f64; 2],
    pub inlet_length: f64,
    pub outlet_length: f64,
}

/// Counts, volumes and quality of the volume mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct VolumeMeshReport {
    pub nodes: usize,
    pub cells: usize,
    pub cell_blocks: Vec<CellBlockReport>,
    pub tagged_faces: usize,
    pub face_ids: Vec<u32>,
    pub total_volume: f64,
    pub thresholds: Thresholds,
    pub regions: Vec<VolumeRegionReport>,
    /// Elements through each wall layer from the inside out, asked and used (fewer in a layer
    /// too thin for them against its edges; absent from reports of older versions).
    #[serde(default)]
    pub wall_layers: Vec<WallLayerReport>,
    pub files: Vec<String>,
    /// With `volume_regions`: the part the volume files hold (absent without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub written: Option<WrittenVolumeReport>,
}

/// A wall layer's elements through its thickness: `wall_layers` (`elements_asked`), and the
/// count used (`elements`), fewer where the layer's smallest thickness (`min_thickness`, null
/// for a layer absent everywhere) is less than that many elements of 0.4 times the longest
/// edge on its boundaries (`longest_edge`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct WallLayerReport {
    pub name: String,
    pub elements_asked: usize,
    pub elements: usize,
    pub min_thickness: Option<f64>,
    pub longest_edge: f64,
}

/// The regions written with `volume_regions`, and the counts of the written mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct WrittenVolumeReport {
    pub regions: Vec<String>,
    pub nodes: usize,
    pub cells: usize,
    pub tagged_faces: usize,
    pub face_ids: Vec<u32>,
}

/// The report of the written part `w` of the volume mesh, regions `keep`.
pub(crate) fn written_volume(w: &VolumeMesh, keep: &[u32], names: sweep::cases::RegionSet) -> WrittenVolumeReport {
    WrittenVolumeReport {
        regions: keep.iter().map(|&id| sweep::cases::region_name(names, id)).collect(),
        nodes: w.nodes.len(),
        cells: w.cell_count(),
        tagged_faces: w.face_count(),
        face_ids: w.face_ids(),
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct CellBlockReport {
    pub kind: String,
    pub cells: usize,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Thresholds {
    pub min_dihedral_deg: f64,
    pub min_radius_ratio: f64,
    pub min_scaled_jacobian: f64,
}

/// Quality of one region's cells.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct VolumeRegionReport {
    pub id: u32,
    pub name: String,
    pub cells: usize,
    pub volume: f64,
    pub min_cell_volume: f64,
    pub tets: usize,
    pub min_dihedral_deg: Option<f64>,
    pub dihedral_q01_deg: Option<f64>,
    pub dihedral_q05_deg: Option<f64>,
    pub dihedral_median_deg: Option<f64>,
    pub min_radius_ratio: Option<f64>,
    pub radius_ratio_q01: Option<f64>,
    pub radius_ratio_median: Option<f64>,
    pub tets_below_dihedral: usize,
    pub tets_below_radius_ratio: usize,
    pub hexes_and_wedges: usize,
    pub min_scaled_jacobian: Option<f64>,
    pub below_scaled_jacobian: usize,
}

/// One solid of a sections file with solids.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct SolidReport {
    pub name: String,
    pub stations: usize,
    pub volume: f64,
    pub loft_volume: f64,
    pub volume_error_relative: f64,
    pub triangles: usize,
    pub segments: usize,
    pub rings: usize,
    /// The solid's equivalent radius along its arc length (what the preview plots).
    pub profile: SolidProfile,
}

/// Equivalent radius of a solid along its rings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct SolidProfile {
    pub arc_length: Vec<f64>,
    pub radii: Vec<f64>,
}

/// A shared surface between two boolean-built regions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct InterfaceReport {
    pub regions: [String; 2],
    pub face: String,
    pub id: u32,
    pub triangles: usize,
    pub unmatched_triangles: usize,
    pub conforming: bool,
}

/// `x` when finite (the report's `null` otherwise).
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Milliseconds, rounded to microseconds.
pub fn ms(d: Duration) -> f64 {
    (d.as_secs_f64() * 1e6).round() / 1e3
}

impl Report {
    /// The bytes of report.json.
    pub fn to_json(&self) -> String {
        // Through Value: its maps sort keys, which is the file's documented order.
        let v = serde_json::to_value(self).unwrap_or(Value::Null);
        serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
    }

    /// The flat per-case figures of a cohort manifest.
    pub fn manifest_values(&self) -> Vec<(String, Value)> {
        let mut v = Vec::new();
        let d = self.descriptors.as_ref();
        let desc = |f: fn(&Descriptors) -> Option<f64>| d.and_then(f).map_or(Value::Null, Value::from);
        v.push(("d_max".to_string(), desc(|d| d.d_max)));
        v.push(("l_aaa".to_string(), desc(|d| d.l_aaa)));
        v.push(("d_pn".to_string(), desc(|d| d.d_pn)));
        v.push(("d_dn".to_string(), desc(|d| d.d_dn)));
        v.push(("beta".to_string(), desc(|d| d.beta)));
        v.push(("gamma".to_string(), desc(|d| d.gamma)));
        v.push(("chi".to_string(), desc(|d| d.chi)));
        v.push(("total_volume".into(), Value::from(self.total_volume)));
        for r in &self.regions {
            v.push((format!("volume_{}", r.region), Value::from(r.volume)));
            v.push((format!("triangles_{}", r.region), Value::from(r.triangles)));
        }
        if let Some(Some(vm)) = &self.volume_mesh {
            v.push(("nodes".into(), Value::from(vm.nodes)));
            v.push(("cells".into(), Value::from(vm.cells)));
            let min = |f: fn(&VolumeRegionReport) -> Option<f64>| {
                vm.regions.iter().filter_map(f).fold(f64::INFINITY, f64::min)
            };
            let null_if_none = |x: f64| finite(x).map_or(Value::Null, Value::from);
            v.push(("min_dihedral_deg".into(), null_if_none(min(|r| r.min_dihedral_deg))));
            v.push(("min_radius_ratio".into(), null_if_none(min(|r| r.min_radius_ratio))));
        }
        v
    }
}

/// Everything the lofted pipeline measured, for [`layered`].
pub(crate) struct Measured<'a> {
    pub case: &'a Case,
    pub model: &'a Model,
    pub surfaces: &'a [crate::RegionSurface],
    pub files: &'a [Vec<String>],
    pub volume: Option<(&'a VolumeMesh, &'a [String])>,
    pub res: &'a Resolution,
    pub formats: &'a [Format],
    /// Elapsed at the end of inputs and loft, sampling, volume mesh, encoding.
    pub times: [Duration; 4],
}

/// The report of a lofted model.
pub(crate) fn layered(m: &Measured) -> crate::Result<Report> {
    let (case, model) = (m.case, m.model);
    let face_name = |id: u32| FaceTag::from_id(id).map(|t| t.name());
    let regions: Vec<RegionReport> = m
        .surfaces
        .iter()
        .map(|s| &s.mesh)
        .enumerate()
        .map(|(i, mesh)| {
            let r = &model.regions()[i];
            let volume = mesh.signed_volume();
            RegionReport {
                name: case.names.file_name(r.region).to_string(),
                region: r.region.name().to_string(),
                id: r.region.id(),
                volume,
                loft_volume: Some(r.loft_volume),
                volume_error_relative: Some((volume - r.loft_volume) / r.loft_volume),
                area: mesh.area(),
                triangles: mesh.triangles.len(),
                vertices: mesh.positions.len(),
                faces: FaceReport::all(mesh, &face_name),
                files: m.files[i].clone(),
                expression: None,
                evaluated_as: None,
                rewritten_for_conformity: None,
                caps: None,
                rim_splits_removed: None,
                cad_kind: None,
                cad_max_deviation_mm: None,
            }
        })
        .collect();
    let t = m.times;
    let volume_mesh = m.volume.map(|(v, f)| volume_section(case, v, f)).transpose()?;
    Ok(Report {
        tool: "aneumesh".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        units: "mm".into(),
        mode: case.mode.into(),
        inputs: case.inputs.clone(),
        resolution: ResolutionReport {
            edge_length: m.res.edge_length,
            segments: Some(model.segments()),
            rings: Some(model.rings().len()),
            chord_tol: m.res.chord_tol,
            interpolation: format!("{:?}", case.loft.interp()).to_lowercase(),
            formats: m.formats.iter().map(|f| f.to_string()).collect(),
        },
        total_volume: m.surfaces.iter().map(|s| s.mesh.signed_volume()).sum(),
        regions,
        vertices_shared_pool: model.positions().len(),
        descriptors: Some(descriptors(model)),
        layers: Some(layers(model)),
        profile: Some(profile(model)),
        loft: Some(loft_section(case, model)),
        flow_extensions: Some(case.loft.vessel().map(|(a, b)| FlowExtensions {
            vessel_arc_lengths: [a, b],
            inlet_length: a,
            outlet_length: case.loft.length() - b,
        })),
        volume_mesh: Some(volume_mesh),
        solids: None,
        interfaces: None,
        bifurcation: None,
        warnings: warnings(case),
        preview: None,
        timings_ms: BTreeMap::from([
            ("inputs_and_loft".to_string(), ms(t[0])),
            ("sampling_and_regions".to_string(), ms(t[1] - t[0])),
            ("volume_mesh".to_string(), ms(t[2] - t[1])),
            ("encoding".to_string(), ms(t[3] - t[2])),
        ]),
    })
}

fn descriptors(model: &Model) -> Descriptors {
    let d = sweep::descriptors::descriptors(model);
    Descriptors {
        measured_on: "outer_wall".into(),
        d_max: finite(d.d_max),
        d_max_arc_length: finite(d.s_d_max),
        d_pn: finite(d.d_pn),
        d_dn: finite(d.d_dn),
        l_aaa: finite(d.l_aaa),
        r_posterior: finite(d.r_posterior),
        r_anterior: finite(d.r_anterior),
        beta: finite(d.beta),
        gamma: finite(d.gamma),
        chi: finite(d.chi),
    }
}

fn layers(model: &Model) -> Vec<LayerReport> {
    let nb = model.stack().boundaries().len();
    (1..nb)
        .map(|b| {
            // Thickness on every grid ray (one per ring for a round model); a ring counts as
            // having the layer when any of its rays does.
            let rays = if model.is_round() { 1 } else { model.segments() };
            let t = |k: usize, j: usize| model.radius(k, b, j) - model.radius(k, b - 1, j);
            let present: Vec<f64> = (0..model.rings().len())
                .flat_map(|k| (0..rays).map(move |j| (k, j)))
                .map(|(k, j)| t(k, j))
                .filter(|&x| x > 0.0)
                .collect();
            let rings_with = (0..model.rings().len()).filter(|&k| (0..rays).any(|j| t(k, j) > 0.0)).count();
            LayerReport {
                region: model.stack().regions()[b].name().to_string(),
                min_thickness: present.iter().copied().reduce(f64::min),
                max_thickness: present.iter().copied().fold(0.0, f64::max),
                present_on_rings: rings_with,
            }
        })
        .collect()
}

fn profile(model: &Model) -> ProfileReport {
    let nb = model.stack().boundaries().len();
    ProfileReport {
        arc_length: model.rings().to_vec(),
        boundaries: (0..nb).map(|b| model.stack().boundary_tag(b).map(|t| t.name()).unwrap_or_default()).collect(),
        radii: (0..nb).map(|b| (0..model.rings().len()).map(|k| model.equivalent_radius(k, b)).collect()).collect(),
        radii_are: if model.is_round() {
            "radii"
        } else {
            "equivalent radii, sqrt(area / pi), of non-circular sections"
        }
        .into(),
    }
}

/// The case's warnings, and where the C2 option's thickness had to be clamped at zero (it
/// rings below zero next to a layer that ends; PCHIP never does).
fn warnings(case: &Case) -> Vec<String> {
    let mut w = case.warnings.clone();
    for (j, s) in case.loft.clamped_thickness(4000) {
        w.push(format!(
            "the C2 interpolant of the layer outside boundary {j} dips below zero thickness (first at arc length {s:.3} mm); it was clamped to zero there, which is only C0. Use the default pchip to avoid it"
        ));
    }
    w
}

/// Counts, volumes and quality of the volume mesh, per region.
fn volume_section(case: &Case, v: &VolumeMesh, files: &[String]) -> crate::Result<VolumeMeshReport> {
    let t = tetmesh::quality::Thresholds::default();
    let q = tetmesh::quality::quality(v, &t)?;
    let regions = q
        .iter()
        .map(|r| VolumeRegionReport {
            id: r.region,
            name: sweep::cases::region_name(case.names, r.region),
            cells: r.cells,
            volume: r.volume,
            min_cell_volume: r.min_volume,
            tets: r.tets,
            min_dihedral_deg: finite(r.min_dihedral),
            dihedral_q01_deg: finite(r.dihedral_q01),
            dihedral_q05_deg: finite(r.dihedral_q05),
            dihedral_median_deg: finite(r.dihedral_median),
            min_radius_ratio: finite(r.min_radius_ratio),
            radius_ratio_q01: finite(r.radius_ratio_q01),
            radius_ratio_median: finite(r.radius_ratio_median),
            tets_below_dihedral: r.below_dihedral,
            tets_below_radius_ratio: r.below_radius_ratio,
            hexes_and_wedges: r.hexes_wedges,
            min_scaled_jacobian: finite(r.min_scaled_jacobian),
            below_scaled_jacobian: r.below_scaled_jacobian,
        })
        .collect();
    Ok(VolumeMeshReport {
        nodes: v.nodes.len(),
        cells: v.cell_count(),
        cell_blocks: v
            .cells
            .iter()
            .map(|b| CellBlockReport { kind: format!("{:?}", b.kind).to_lowercase(), cells: b.region.len() })
            .collect(),
        tagged_faces: v.face_count(),
        face_ids: v.face_ids(),
        total_volume: tetmesh::quality::total_volume(v)?,
        thresholds: Thresholds {
            min_dihedral_deg: t.min_dihedral_deg,
            min_radius_ratio: t.min_radius_ratio,
            min_scaled_jacobian: t.min_scaled_jacobian,
        },
        regions,
        wall_layers: Vec::new(),
        files: files.to_vec(),
        written: None,
    })
}

/// How the exact loft relates to the stations, per boundary: the largest deviation from the
/// given radius at the stations (round-off only) and the largest excursion outside the range
/// of the two neighbouring stations between them (0 for the shape-preserving default, which
/// is where it differs from AneuPy's approximating B-spline fit, which passes near but not
/// through the sections and dips below equal neighbours).
fn loft_section(case: &Case, model: &Model) -> LoftReport {
    let loft = &case.loft;
    let nb = loft.boundary_count();
    let mut per_boundary = Vec::new();
    // A round loft is the same at every angle; another is checked on 16 rays.
    let angles: Vec<f64> =
        if loft.is_round() { vec![0.0] } else { (0..16).map(|j| std::f64::consts::TAU * j as f64 / 16.0).collect() };
    // The interpolants of those rays, built once (the table's angle j is 2 pi j / 16).
    let table = loft.table(16);
    let at_s = |s: f64| -> Vec<Vec<f64>> { (0..angles.len()).map(|j| table.radii(s, j)).collect() };
    let stations: Vec<Vec<Vec<f64>>> = loft.stations().iter().map(|st| at_s(st.s)).collect();
    let between: Vec<Vec<(f64, Vec<Vec<f64>>)>> = loft
        .stations()
        .windows(2)
        .map(|w| {
            (1..32)
                .map(|k| {
                    let s = w[0].s + (w[1].s - w[0].s) * k as f64 / 32.0;
                    (s, at_s(s))
                })
                .collect()
        })
        .collect();
    for b in 0..nb {
        let mut at_station: f64 = 0.0;
        let mut excursion: f64 = 0.0;
        let mut where_s = 0.0;
        for (i, st) in loft.stations().iter().enumerate() {
            for (ai, &a) in angles.iter().enumerate() {
                let r = st.boundaries[b].radius_at(a);
                at_station = at_station.max((stations[i][ai][b] - r).abs());
                if i + 1 < loft.stations().len() {
                    let rn = loft.stations()[i + 1].boundaries[b].radius_at(a);
                    let (lo, hi) = (r.min(rn), r.max(rn));
                    for (s, radii) in &between[i] {
                        let v = radii[ai][b];
                        let e = (lo - v).max(v - hi).max(0.0);
                        if e > excursion {
                            excursion = e;
                            where_s = *s;
                        }
                    }
                }
            }
        }
        per_boundary.push(LoftBoundary {
            boundary: b,
            max_station_deviation: at_station,
            max_excursion_between_stations: excursion,
            excursion_arc_length: where_s,
        });
    }
    LoftReport {
        stations: loft.stations().len(),
        station_arc_lengths: loft.stations().iter().map(|s| s.s).collect(),
        interpolation: format!("{:?}", loft.interp()).to_lowercase(),
        exact_through_stations: true,
        boundaries: per_boundary,
        centerline_length: loft.length(),
        rings_include_every_station: model.rings().len() >= loft.stations().len(),
    }
}
