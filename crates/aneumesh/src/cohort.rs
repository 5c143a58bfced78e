//! Cohort cases as typed requests: every case of a spec becomes the [`Request`] of an ordinary
//! single run, so a case folder's `command.txt` ([`Request::to_argv`]) rebuilds it byte for
//! byte and a Python user can build any case alone.

use crate::inputs::{read_points, read_table, read_text};
use crate::names::Named;
use crate::request::{Idealized, ModelRequest, Options, Patient, PatientSources, Request};
use crate::{Error, Result};
use aneumesh_cohort::{Case, Spec};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// One case of a cohort.
#[derive(Clone, Debug, PartialEq)]
pub struct CohortRequest {
    /// `case_0001` style, or the table's id.
    pub id: String,
    /// 0-based position in the cohort.
    pub index: usize,
    /// Every parameter of the case, in spec order.
    pub params: Vec<(String, f64)>,
    /// The single run that builds it.
    pub request: Request,
}

/// A parsed spec with what its cases need from files.
pub struct LoadedSpec {
    /// The spec.
    pub spec: Spec,
    /// The table of explicit cases, if the spec names one.
    pub table: Option<String>,
    /// The patient data of a patient cohort.
    pub base: Option<Patient>,
}

/// Reads a spec file, its table and its patient data (paths relative to the spec's folder).
pub fn load(spec_path: &Path) -> Result<LoadedSpec> {
    let text = read_text(spec_path, "spec")?;
    let spec =
        aneumesh_cohort::parse_spec(&text).map_err(|e| Error::Input(format!("spec = {}: {e}", spec_path.display())))?;
    let dir = spec_path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    let table = spec.table.as_deref().map(|t| read_text(&dir.join(t), "table")).transpose()?;
    let base = match &spec.base {
        Some(b) => {
            // Absolute, so a case's command.txt runs from any folder.
            let abs = |p: &str| {
                let p = dir.join(p);
                std::fs::canonicalize(&p).unwrap_or(p)
            };
            let (c, w, l) = (abs(&b.centerline), abs(&b.wall_area), abs(&b.lumen_area));
            let sources = PatientSources {
                centerline: c.display().to_string(),
                wall_area: w.display().to_string(),
                lumen_area: l.display().to_string(),
            };
            let mut p = Patient::new(
                read_points(&c, "centerline")?,
                read_table(&w, "wall_area")?,
                read_table(&l, "lumen_area")?,
                sources,
            );
            p.normal = b.normal;
            p.profile_axis = b.profile_axis;
            Some(p)
        }
        None => None,
    };
    Ok(LoadedSpec { spec, table, base })
}

/// Every case of a loaded spec, as requests.
pub fn requests(l: &LoadedSpec, preview: bool) -> Result<Vec<CohortRequest>> {
    let cases = aneumesh_cohort::cases(&l.spec, l.table.as_deref()).map_err(|e| Error::Input(format!("spec: {e}")))?;
    cases.iter().map(|c| request(l, c, preview)).collect()
}

/// [`load`] and [`requests`] in one call (previews as the spec asks).
pub fn requests_from_file(spec_path: &Path) -> Result<Vec<CohortRequest>> {
    let l = load(spec_path)?;
    requests(&l, l.spec.outputs.preview).map_err(|e| e.prefixed(&format!("spec = {}", spec_path.display())))
}

/// The request of one case: the base model with the case's parameters set, and the spec's
/// outputs as options.
pub fn request(l: &LoadedSpec, case: &Case, preview: bool) -> Result<CohortRequest> {
    let model = match &l.base {
        Some(base) => ModelRequest::Patient(patient_case(base, &case.params)?),
        None => ModelRequest::Idealized(idealized_case(&l.spec, &case.params)?),
    };
    let o = &l.spec.outputs;
    let options = Options {
        formats: (!o.formats.is_empty()).then(|| o.formats.clone()),
        volume: o.volume,
        binary: o.binary,
        wall_layers: o.wall_layers.unwrap_or(Options::default().wall_layers),
        edge_length: o.edge_length.unwrap_or(Options::default().edge_length),
        segments: o.segments,
        preview,
        preview_title: preview.then(|| case.id.clone()),
        // One thread per case: a cohort is parallel over cases, and files do not depend on it.
        threads: Some(1),
        ..Options::default()
    };
    Ok(CohortRequest {
        id: case.id.clone(),
        index: case.index,
        params: case.params.clone(),
        request: Request { model, options },
    })
}

fn idealized_case(spec: &Spec, params: &[(String, f64)]) -> Result<Idealized> {
    let mut obj: serde_json::Map<String, Value> = params.iter().map(|(k, v)| (k.clone(), Value::from(*v))).collect();
    obj.insert("regions".into(), Value::from(spec.outputs.regions.name()));
    crate::request::from_value(obj.into(), "parameters")
}

/// The base patient with a case's parameters (each one the patient flag of the same name).
fn patient_case(base: &Patient, params: &[(String, f64)]) -> Result<Patient> {
    let mut p = base.clone();
    for (k, v) in params {
        let v = *v;
        match k.as_str() {
            "wall_thickness" => p.wall_thickness = Some(v),
            "wall_area_scale" => p.wall_area_scale = v,
            "lumen_area_scale" => p.lumen_area_scale = v,
            "smooth" => p.smooth = Some(v.round().max(0.0) as usize),
            "ilt_angle" => p.ilt_angle = Some(v),
            "ilt_width" => p.ilt_width = Some(v),
            other => return Err(Error::Input(format!("parameters.{other}: not a parameter of a patient case"))),
        }
    }
    Ok(p)
}
