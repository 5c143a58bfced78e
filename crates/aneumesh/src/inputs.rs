//! Reading the files a request can name (the front ends' one shared reader), and the JSON form
//! of each mode's fields (see [`crate::Request::from_json`]).

use crate::names::Named;
use crate::request::{from_value, Idealized, ModelRequest, Patient, PatientSources, Sections};
use crate::{Error, Result};
use serde::Deserialize;
use serde_json::Value;
use std::path::Path;

/// The largest input file read (1 GiB): more is refused rather than read until memory runs out
/// (`/dev/zero` named as a centerline, a wrong file).
pub const MAX_INPUT_BYTES: u64 = 1 << 30;

/// The text of the file `path`, the value of field `what`. A UTF-8 byte order mark at its start
/// is dropped (editors on Windows write one).
pub fn read_text(path: &Path, what: &str) -> Result<String> {
    let bytes = read_bytes(path, what)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::Input(format!(
            "{what} = {}: cannot be read: not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// The bytes of the file `path`; `what` names it in messages. Directories and devices are
/// refused, and so is a file (or pipe) of more than [`MAX_INPUT_BYTES`].
pub fn read_bytes(path: &Path, what: &str) -> Result<Vec<u8>> {
    use std::io::Read;
    let fail = |why: String| Error::Input(format!("{what} = {}: cannot be read: {why}", path.display()));
    let meta = std::fs::metadata(path).map_err(|e| fail(e.to_string()))?;
    let kind = meta.file_type();
    if kind.is_dir() {
        return Err(fail("is a directory; give a file".into()));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_char_device() || kind.is_block_device() || kind.is_socket() {
            return Err(fail("is a device, not a file; give a regular file (or a pipe)".into()));
        }
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(fail(format!("is {} bytes, more than the limit of {MAX_INPUT_BYTES} (1 GiB)", meta.len())));
    }
    let file = std::fs::File::open(path).map_err(|e| fail(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes).map_err(|e| fail(e.to_string()))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(fail(format!("holds more than the limit of {MAX_INPUT_BYTES} bytes (1 GiB)")));
    }
    Ok(bytes)
}

/// `text` if it is a JSON object (after white space); AneuPy's parameter files are objects of
/// named parameters, and a positional array would silently depend on the order of fields.
pub fn json_object<'a>(text: &'a str, what: &str, label: &str) -> Result<&'a str> {
    match text.trim_start().chars().next() {
        Some('{') => Ok(text),
        Some('[') => Err(Error::Input(format!(
            "{what} = {label}: is a JSON array; give an object of named parameters, e.g. {{\"radius_dilated\": 15}} (positional arrays are not accepted)"
        ))),
        _ => Ok(text),
    }
}

/// Centerline points (`x, y, z` per line, mm) from the file `path`.
pub fn read_points(path: &Path, what: &str) -> Result<Vec<[f64; 3]>> {
    parse_points(&read_text(path, what)?).map_err(|e| e.prefixed(&format!("{what} = {}", path.display())))
}

/// `length, area` rows (mm, mm^2) from the file `path`.
pub fn read_table(path: &Path, what: &str) -> Result<Vec<[f64; 2]>> {
    parse_table(&read_text(path, what)?).map_err(|e| e.prefixed(&format!("{what} = {}", path.display())))
}

/// Centerline points from text: one `x, y, z` per line (comma or whitespace separated, `#`
/// comments).
pub fn parse_points(text: &str) -> Result<Vec<[f64; 3]>> {
    let pts = centerline::text::parse_points(text).map_err(|e| Error::Input(e.to_string()))?;
    Ok(pts.into_iter().map(|p| p.to_array()).collect())
}

/// Two-column rows from text (`length, area` per line).
pub fn parse_table(text: &str) -> Result<Vec<[f64; 2]>> {
    let rows = centerline::text::parse_columns(text, 2).map_err(|e| Error::Input(e.to_string()))?;
    Ok(rows.into_iter().map(|r| [r[0], r[1]]).collect())
}

type Fields = serde_json::Map<String, Value>;

/// The model of a flat JSON request (everything but `mode` and the options).
pub(crate) fn model_from_json(mode: &str, mut f: Fields) -> Result<ModelRequest> {
    match mode {
        "idealized" => {
            let config = f.remove("config").or_else(|| f.remove("config_file"));
            let mut m: Idealized = from_value(f.into(), "idealized")?;
            if let Some(c) = config {
                let path =
                    c.as_str().ok_or_else(|| Error::Input(format!("config = {c}: give the path of AneuPy's JSON")))?;
                let text = read_text(Path::new(path), "config")?;
                m.fill_from_aneupy_json(json_object(&text, "config", path)?, path)?;
            }
            Ok(ModelRequest::Idealized(m))
        }
        "sections" => {
            let config = f
                .remove("config")
                .ok_or_else(|| Error::Input("config: missing; give the sections as an object or a path".into()))?;
            if let Some(k) = f.keys().next() {
                return Err(Error::Input(format!("sections: unknown field `{k}`; give `config` and options")));
            }
            Ok(ModelRequest::Sections(match config {
                Value::String(path) => Sections { text: read_text(Path::new(&path), "config")?, label: path },
                Value::Object(_) => Sections { label: "<dict>".into(), text: config.to_string() },
                v => return Err(Error::Input(format!("config = {v}: give the sections as an object or a path"))),
            }))
        }
        "patient" => patient_from_json(f).map(ModelRequest::Patient),
        "vmtk" => vmtk_from_json(f).map(ModelRequest::Vmtk),
        "simvascular" => simvascular_from_json(f).map(ModelRequest::SimVascular),
        m => Err(Error::Input(format!("mode = {m:?}: use {}", crate::request::MODES))),
    }
}

/// `model` with the fields of `f` set or overridden.
pub(crate) fn model_with_json(model: &ModelRequest, f: Fields) -> Result<ModelRequest> {
    let mut base = match serde_json::to_value(model) {
        Ok(Value::Object(mut m)) => match m.remove(model.mode()) {
            Some(Value::Object(inner)) => inner,
            _ => Fields::new(),
        },
        _ => Fields::new(),
    };
    match model {
        ModelRequest::Sections(_) => model_from_json("sections", f),
        ModelRequest::Idealized(_) => {
            base.extend(f);
            model_from_json("idealized", base)
        }
        ModelRequest::Patient(_) => {
            base.extend(f);
            model_from_json("patient", base)
        }
        ModelRequest::Vmtk(v) => {
            // The file's data are re-read when the file or its line or array change.
            let keep = ["label", "centerline", "radius", "lines"];
            let rereads = f.contains_key("centerlines") || f.contains_key("line") || f.contains_key("radius_array");
            if !rereads {
                base.extend(f);
                return crate::request::from_value(base.into(), "vmtk").map(ModelRequest::Vmtk);
            }
            base.retain(|k, _| !keep.contains(&k.as_str()));
            base.insert("centerlines".into(), Value::from(v.label.clone()));
            base.extend(f);
            model_from_json("vmtk", base)
        }
        ModelRequest::SimVascular(v) => {
            // The files are re-read when another path, segmentation or project is given.
            if !["path", "segmentations", "project"].iter().any(|k| f.contains_key(*k)) {
                base.extend(f);
                return crate::request::from_value(base.into(), "simvascular").map(ModelRequest::SimVascular);
            }
            let mut fields = Fields::new();
            match &v.project {
                Some(p) => fields.insert("project".into(), Value::from(p.clone())),
                None => {
                    fields.insert("path".into(), Value::from(v.path_label.clone()));
                    fields.insert("segmentations".into(), Value::from(v.segmentations_label.clone()))
                }
            };
            fields.insert("units".into(), Value::from(v.units.name()));
            fields.insert("wall_thickness".into(), serde_json::to_value(v.wall_thickness).unwrap_or(Value::Null));
            if f.contains_key("project") {
                fields.remove("path");
                fields.remove("segmentations");
            } else if f.contains_key("path") || f.contains_key("segmentations") {
                fields.remove("project");
            }
            fields.extend(f);
            model_from_json("simvascular", fields)
        }
    }
}

/// Rows given inline or as a path.
fn rows<T: serde::de::DeserializeOwned>(
    v: Option<Value>,
    what: &str,
    n: usize,
    read: fn(&Path, &str) -> Result<Vec<T>>,
) -> Result<(Vec<T>, String)> {
    match v {
        Some(Value::String(path)) => Ok((read(Path::new(&path), what)?, path)),
        Some(v @ Value::Array(_)) => Ok((from_value(v, what)?, "<array>".into())),
        Some(v) => Err(Error::Input(format!("{what} = {v}: give rows of {n} numbers or a path"))),
        None => Err(Error::Input(format!("{what}: missing; give rows of {n} numbers or a path"))),
    }
}

fn patient_from_json(mut f: Fields) -> Result<Patient> {
    let given_sources: Option<PatientSources> = f.remove("sources").map(|v| from_value(v, "sources")).transpose()?;
    let (centerline, c_src) = rows(f.remove("centerline"), "centerline", 3, read_points)?;
    let (wall_area, w_src) = rows(f.remove("wall_area"), "wall_area", 2, read_table)?;
    let (lumen_area, l_src) = rows(f.remove("lumen_area"), "lumen_area", 2, read_table)?;
    let sources = given_sources.unwrap_or(PatientSources { centerline: c_src, wall_area: w_src, lumen_area: l_src });
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Rest {
        #[serde(default, with = "crate::names::serde_named_opt")]
        normal: Option<centerline::FrameMode>,
        wall_thickness: Option<f64>,
        smooth: Option<usize>,
        wall_area_scale: Option<f64>,
        lumen_area_scale: Option<f64>,
        ilt_angle: Option<f64>,
        ilt_width: Option<f64>,
        #[serde(default, with = "crate::names::serde_named_opt")]
        profile_axis: Option<sweep::cases::ProfileAxis>,
    }
    let r: Rest = from_value(f.into(), "patient")?;
    let mut p = Patient::new(centerline, wall_area, lumen_area, sources);
    p.normal = r.normal.unwrap_or(p.normal);
    p.wall_thickness = r.wall_thickness;
    p.smooth = r.smooth;
    p.wall_area_scale = r.wall_area_scale.unwrap_or(1.0);
    p.lumen_area_scale = r.lumen_area_scale.unwrap_or(1.0);
    p.ilt_angle = r.ilt_angle;
    p.ilt_width = r.ilt_width;
    p.profile_axis = r.profile_axis.unwrap_or_default();
    Ok(p)
}

/// One polyline of a VMTK centerlines file and the named point array along it: (points,
/// radius values, number of polylines in the file).
pub fn read_vmtk(path: &Path, radius_array: &str, line: usize) -> Result<(Vec<[f64; 3]>, Vec<f64>, usize)> {
    let what = format!("centerlines = {}", path.display());
    let bytes = read_bytes(path, "centerlines")?;
    let data = aneumesh_io::read_vtp(&bytes).map_err(|e| Error::Input(format!("{what}: {e}")))?;
    let lines = data.lines.len();
    let ids = data
        .lines
        .get(line)
        .ok_or_else(|| Error::Input(format!("line = {line}: {what} has {lines} polylines (numbered from 0)")))?;
    let names: Vec<&str> = data.point_arrays.iter().map(|a| a.name.as_str()).collect();
    let array = data.point_arrays.iter().find(|a| a.name == radius_array).ok_or_else(|| {
        Error::Input(format!(
            "radius_array = {radius_array:?}: {what} has no such point array (it has: {})",
            names.join(", ")
        ))
    })?;
    if array.components != 1 {
        return Err(Error::Input(format!(
            "radius_array = {radius_array:?}: has {} components; a radius has one",
            array.components
        )));
    }
    let mut points = Vec::with_capacity(ids.len());
    let mut radius = Vec::with_capacity(ids.len());
    for &i in ids {
        let (Some(p), Some(&r)) = (data.points.get(i as usize), array.values.get(i as usize)) else {
            return Err(Error::Input(format!("{what}: line {line} names point {i}, which the file does not have")));
        };
        points.push(p.to_array());
        radius.push(r);
    }
    Ok((points, radius, lines))
}

fn vmtk_from_json(mut f: Fields) -> Result<crate::request::Vmtk> {
    let label = match f.remove("centerlines") {
        Some(Value::String(p)) => p,
        Some(v) => {
            return Err(Error::Input(format!("centerlines = {v}: give the path of a VMTK centerlines file (.vtp)")))
        }
        None => {
            return Err(Error::Input("centerlines: missing; give the path of a VMTK centerlines file (.vtp)".into()))
        }
    };
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Rest {
        radius_array: Option<String>,
        line: Option<usize>,
        radius_scale: Option<f64>,
        #[serde(default, with = "crate::names::serde_named_opt")]
        normal: Option<centerline::FrameMode>,
        wall_thickness: Option<f64>,
    }
    let r: Rest = from_value(f.into(), "vmtk")?;
    let radius_array = r.radius_array.unwrap_or_else(|| crate::request::VMTK_RADIUS_ARRAY.to_string());
    let line = r.line.unwrap_or(0);
    let (centerline, radius, lines) = read_vmtk(Path::new(&label), &radius_array, line)?;
    Ok(crate::request::Vmtk {
        label,
        centerline,
        radius,
        lines,
        line,
        radius_array,
        radius_scale: r.radius_scale.unwrap_or(1.0),
        normal: r.normal.unwrap_or(centerline::FrameMode::RotationMinimising),
        wall_thickness: r.wall_thickness,
    })
}

fn simvascular_from_json(mut f: Fields) -> Result<crate::request::SimVascular> {
    let mut take = |k: &str| -> Result<Option<String>> {
        match f.remove(k) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(p)) => Ok(Some(p)),
            Some(v) => Err(Error::Input(format!("{k} = {v}: give a path"))),
        }
    };
    let (path, segs, project) = (take("path")?, take("segmentations")?, take("project")?);
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Rest {
        #[serde(default, with = "crate::names::serde_named_opt")]
        units: Option<crate::request::Units>,
        wall_thickness: Option<f64>,
    }
    let r: Rest = from_value(f.into(), "simvascular")?;
    let read = match (path, segs, project) {
        (None, None, Some(dir)) => crate::simvascular::read_project(Path::new(&dir))?,
        (Some(p), Some(s), None) => crate::simvascular::read(Path::new(&p), Path::new(&s))?,
        _ => {
            return Err(Error::Input(
                "simvascular: give either path and segmentations (a .pth and its .ctgr) or project (a SimVascular project folder)"
                    .into(),
            ))
        }
    };
    Ok(crate::request::SimVascular { units: r.units.unwrap_or_default(), wall_thickness: r.wall_thickness, ..read })
}
