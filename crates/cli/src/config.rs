//! Reading each mode's inputs: flags, JSON files and text files, into the sweep's typed inputs.
//! Every failure names the file or field and the value.

use crate::args::{IdealizedArgs, PatientArgs, SectionsArgs};
use crate::{check_common, frame_mode, region_set, Case, Failure};
use aneumesh_core::{Region, Tolerances};
use centerline::FrameMode;
use glam::{DVec2, DVec3};
use serde::Deserialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::Path;
use sweep::cases::{self, IdealizedParams, PatientInput, RegionSet, SectionInput};
use sweep::{Interp, Shape};

fn read(path: &Path, what: &str) -> Result<String, Failure> {
    std::fs::read_to_string(path)
        .map_err(|e| Failure::Input(format!("{what} = {}: cannot be read: {e}", path.display())))
}

/// AneuPy's parameter file, keys exactly as AneuPy writes them. Unknown keys are an error: a
/// misspelt key silently falling back to a default is how wrong models get simulated.
#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct IdealizedFile {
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
    // aneumesh's own additions (AneuPy's files never have them).
    sac_ellipticity: Option<f64>,
    sac_ellipse_angle: Option<f64>,
    ilt_angle: Option<f64>,
    ilt_width: Option<f64>,
}

/// The crescent of an eccentric thrombus from its flags (degrees) as radians, or `None` for a
/// concentric one; a width without an angle is an error rather than silently ignored.
fn crescent(angle: Option<f64>, width: Option<f64>) -> Result<Option<(f64, f64)>, Failure> {
    match (angle, width) {
        (None, None) => Ok(None),
        (None, Some(w)) => Err(Failure::Input(format!(
            "ilt_width = {w}: an eccentric thrombus also needs --ilt-angle, the direction of its thickest part"
        ))),
        (Some(a), w) => Ok(Some((a.to_radians(), w.unwrap_or(180.0).to_radians()))),
    }
}

fn parse_json<T: for<'de> Deserialize<'de>>(path: &Path, text: &str) -> Result<T, Failure> {
    serde_json::from_str(text).map_err(|e| Failure::Input(format!("config = {}: {e}", path.display())))
}

pub fn idealized_case(a: &IdealizedArgs, interp: Interp) -> Result<Case, Failure> {
    check_common(&a.common)?;
    let file: IdealizedFile = match &a.config {
        Some(p) => parse_json(p, &read(p, "config")?)?,
        None => IdealizedFile::default(),
    };
    let d = IdealizedParams::default();
    // Flags override the file, the file overrides AneuPy's defaults. An explicit 0 is a 0
    // (AneuPy's own scripts treat 0 as "use the default").
    let pick = |flag: Option<f64>, file: Option<f64>, default: f64| flag.or(file).unwrap_or(default);
    let p = IdealizedParams {
        length: pick(a.length, file.length, d.length),
        radius_nondilated: pick(a.radius_nondilated, file.radius_nondilated, d.radius_nondilated),
        radius_dilated: pick(a.radius_dilated, file.radius_dilated, d.radius_dilated),
        wall_thickness_intima: pick(a.wall_thickness_intima, file.wall_thickness_intima, d.wall_thickness_intima),
        wall_thickness_media: pick(a.wall_thickness_media, file.wall_thickness_media, d.wall_thickness_media),
        wall_thickness_adventitia: pick(
            a.wall_thickness_adventitia,
            file.wall_thickness_adventitia,
            d.wall_thickness_adventitia,
        ),
        wall_thickness_ilt: pick(a.wall_thickness_ilt, file.wall_thickness_ilt, d.wall_thickness_ilt),
        x_shift: pick(a.x_shift, file.x_shift, d.x_shift),
        y_shift: pick(a.y_shift, file.y_shift, d.y_shift),
    };
    let by_descriptors = [a.d_max, a.l_aaa, a.d_pn, a.d_dn, a.beta, a.gamma, a.chi].iter().any(Option::is_some);
    let names = region_set(a.regions);
    let shape = cases::SacShape {
        ellipticity: a.sac_ellipticity.or(file.sac_ellipticity).unwrap_or(1.0),
        ellipse_angle: a.sac_ellipse_angle.or(file.sac_ellipse_angle).unwrap_or(0.0).to_radians(),
        ilt_crescent: crescent(a.crescent.ilt_angle.or(file.ilt_angle), a.crescent.ilt_width.or(file.ilt_width))?,
    };
    if by_descriptors {
        if !shape.is_default() {
            return Err(Failure::Input(
                "sac_ellipticity / ilt_angle: shapes by descriptors are circular with a concentric thrombus; give radii to use an elliptic sac or an eccentric thrombus".into(),
            ));
        }
        return descriptor_case(a, &file, &p, interp, names);
    }
    let loft = cases::idealized_shaped(&p, &shape, interp)?;
    // The resolved values, not the file they came from, so a cohort case and its rerun from the
    // case folder's params.json report the same inputs.
    let inputs = json!({
        "length": p.length,
        "radius_nondilated": p.radius_nondilated,
        "radius_dilated": p.radius_dilated,
        "wall_thickness_intima": p.wall_thickness_intima,
        "wall_thickness_media": p.wall_thickness_media,
        "wall_thickness_adventitia": p.wall_thickness_adventitia,
        "wall_thickness_ILT": p.wall_thickness_ilt,
        "x_shift": p.x_shift,
        "y_shift": p.y_shift,
        "sac_ellipticity": shape.ellipticity,
        "sac_ellipse_angle": shape.ellipse_angle.to_degrees(),
        "ilt_angle": shape.ilt_crescent.map(|c| c.0.to_degrees()),
        "ilt_width": shape.ilt_crescent.map(|c| c.1.to_degrees()),
        "regions": format!("{:?}", a.regions).to_lowercase(),
    });
    Ok(Case { mode: "idealized", inputs, loft, stack: names.stack(), names, warnings: Vec::new() })
}

/// `idealized` with descriptors (D_max, L_AAA, necks, beta, gamma, chi) instead of radii: the
/// sac is solved so that the descriptors measured on the mesh are the requested ones.
fn descriptor_case(
    a: &IdealizedArgs,
    file: &IdealizedFile,
    p: &IdealizedParams,
    interp: Interp,
    names: RegionSet,
) -> Result<Case, Failure> {
    // Radii and shifts describe the same thing as the descriptors; both at once is ambiguous.
    for (field, flag, key) in [
        ("radius_nondilated", a.radius_nondilated, file.radius_nondilated),
        ("radius_dilated", a.radius_dilated, file.radius_dilated),
        ("x_shift", a.x_shift, file.x_shift),
        ("y_shift", a.y_shift, file.y_shift),
    ] {
        if let Some(v) = flag.or(key) {
            return Err(Failure::Input(format!(
                "{field} = {v}: give either radii and shifts or descriptors (d_max, l_aaa, d_pn, d_dn, beta, gamma, chi), not both"
            )));
        }
    }
    let mut req = sweep::by_descriptors::DescriptorRequest {
        d_max: a.d_max,
        l_aaa: a.l_aaa,
        d_pn: a.d_pn,
        d_dn: a.d_dn,
        beta: a.beta,
        gamma: a.gamma,
        chi: a.chi,
        length: p.length,
        wall_thickness_intima: p.wall_thickness_intima,
        wall_thickness_media: p.wall_thickness_media,
        wall_thickness_adventitia: p.wall_thickness_adventitia,
        wall_thickness_ilt: p.wall_thickness_ilt,
    };
    // Without an explicit length the model grows to hold the requested sac and its necks.
    if a.length.or(file.length).is_none() {
        let r = sweep::by_descriptors::resolve(&req)?;
        req.length = req.length.max(sweep::by_descriptors::min_length(&r).ceil());
    }
    let res = crate::resolution(&a.common);
    let (loft, r) = sweep::by_descriptors::sac_from_descriptors(&req, interp, &res)?;
    let inputs = json!({
        "by_descriptors": {
            "requested": {"d_max": a.d_max, "l_aaa": a.l_aaa, "d_pn": a.d_pn, "d_dn": a.d_dn, "beta": a.beta, "gamma": a.gamma, "chi": a.chi},
            "resolved": {"d_max": r.d_max, "l_aaa": r.l_aaa, "d_pn": r.d_pn, "d_dn": r.d_dn, "beta": r.beta, "gamma": r.gamma(), "chi": r.chi()},
        },
        "length": req.length,
        "wall_thickness_intima": p.wall_thickness_intima,
        "wall_thickness_media": p.wall_thickness_media,
        "wall_thickness_adventitia": p.wall_thickness_adventitia,
        "wall_thickness_ILT": p.wall_thickness_ilt,
        "regions": format!("{:?}", a.regions).to_lowercase(),
    });
    Ok(Case { mode: "idealized", inputs, loft, stack: names.stack(), names, warnings: Vec::new() })
}

/// The sections file (format documented in the README).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SectionsFile {
    /// "tangent" (default) or "z".
    frame: Option<String>,
    /// "pchip" (default) or "c2"; the --interp flag wins when given explicitly as c2.
    interpolation: Option<String>,
    /// Region names, one per radius, from the lumen outwards.
    layers: Option<Vec<String>>,
    /// One loft of nested layer boundaries (absent when `solids` is given).
    #[serde(default)]
    stations: Vec<StationJson>,
    /// Named solids, each its own list of stations lofted alone (AneuPy's MakeCut workflow).
    solids: Option<BTreeMap<String, Vec<StationJson>>>,
    /// Output region name -> expression over solid names (`+`, `-`, `&`, parentheses).
    regions: Option<BTreeMap<String, String>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct StationJson {
    name: Option<String>,
    origin: [f64; 3],
    normal: Option<[f64; 3]>,
    center: Option<[f64; 2]>,
    /// One entry per layer boundary: a number (a circle's radius) or a shape object.
    radii: Vec<serde_json::Value>,
}

/// One boundary of a sections file: a number is a circle's radius; an object is one of
/// {"circle": r}, {"ellipse": [a, b], "rotation": degrees}, {"fourier": {"r0": r, "cos": [...],
/// "sin": [...]}}, {"contour": [[u, v], ...]} (mm in the section plane about its centre) or
/// {"offset": t}, the boundary inside moved out by t along the rays.
/// How a station maps a 3D point into its section plane: in-plane coordinates about the
/// section centre, and the distance off the plane.
type ToPlane<'a> = &'a dyn Fn(DVec3) -> (DVec2, f64);

fn parse_shape(
    v: &serde_json::Value,
    field: &str,
    inner: Option<&Shape>,
    plane: Option<ToPlane>,
) -> Result<Shape, Failure> {
    let bad = |why: &str| Failure::Input(format!("{field} = {v}: {why}"));
    let num = |x: &serde_json::Value, what: &str| {
        x.as_f64().ok_or_else(|| bad(&format!("{what} must be a number of millimetres")))
    };
    if let Some(r) = v.as_f64() {
        return Ok(Shape::Circle { radius: r });
    }
    let obj = v
        .as_object()
        .ok_or_else(|| bad("give a radius or a shape object (circle, ellipse, fourier, contour, offset)"))?;
    let allowed: &[&str] = if obj.contains_key("ellipse") { &["ellipse", "rotation"] } else { &[] };
    let kind = ["circle", "ellipse", "fourier", "contour3d", "contour", "offset"]
        .into_iter()
        .find(|k| obj.contains_key(*k))
        .ok_or_else(|| bad("unknown shape; use circle, ellipse, fourier, contour, contour3d or offset"))?;
    if let Some(k) = obj.keys().find(|k| k.as_str() != kind && !allowed.contains(&k.as_str())) {
        return Err(bad(&format!("unknown key {k:?} for a {kind}")));
    }
    let x = &obj[kind];
    match kind {
        "circle" => Ok(Shape::Circle { radius: num(x, "the radius")? }),
        "ellipse" => {
            let ab = x.as_array().filter(|a| a.len() == 2).ok_or_else(|| bad("ellipse takes [a, b], its semi-axes"))?;
            let rotation = obj.get("rotation").map(|r| num(r, "rotation (degrees)")).transpose()?.unwrap_or(0.0);
            let (a, b) = (num(&ab[0], "a")?, num(&ab[1], "b")?);
            if !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0 && rotation.is_finite()) {
                return Err(bad("the semi-axes must be positive and the rotation finite"));
            }
            Ok(Shape::Ellipse { a, b, rotation: rotation.to_radians() })
        }
        "fourier" => {
            let f = x.as_object().ok_or_else(|| bad("fourier takes {\"r0\": r, \"cos\": [...], \"sin\": [...]}"))?;
            if let Some(k) = f.keys().find(|k| !["r0", "cos", "sin"].contains(&k.as_str())) {
                return Err(bad(&format!("unknown fourier key {k:?}; use r0, cos, sin")));
            }
            let list = |k: &str| -> Result<Vec<f64>, Failure> {
                match f.get(k) {
                    None => Ok(Vec::new()),
                    Some(a) => a
                        .as_array()
                        .ok_or_else(|| bad(&format!("{k} must be a list of coefficients")))?
                        .iter()
                        .map(|c| num(c, k))
                        .collect(),
                }
            };
            let r0 = num(f.get("r0").ok_or_else(|| bad("fourier needs r0, the mean radius"))?, "r0")?;
            let (mut cos, mut sin) = (list("cos")?, list("sin")?);
            let m = cos.len().max(sin.len());
            cos.resize(m, 0.0);
            sin.resize(m, 0.0);
            if !cos.iter().chain(&sin).chain([&r0]).all(|c| c.is_finite()) {
                return Err(bad("every coefficient must be finite"));
            }
            Ok(Shape::Fourier { r0, cos, sin })
        }
        "contour" => {
            let pts = x
                .as_array()
                .ok_or_else(|| bad("contour takes a list of [u, v] points"))?
                .iter()
                .map(|p| match p.as_array().map(|a| a.as_slice()) {
                    Some([u, v]) => Ok(DVec2::new(num(u, "u")?, num(v, "v")?)),
                    _ => Err(bad("each contour point is [u, v] in mm")),
                })
                .collect::<Result<Vec<_>, _>>()?;
            Shape::contour(&pts).map_err(|e| Failure::Input(format!("{field}: {e}")))
        }
        "contour3d" => {
            let to_plane = plane.expect("stations with 3D contours get their section planes");
            let pts = x
                .as_array()
                .ok_or_else(|| bad("contour3d takes a list of [x, y, z] points"))?
                .iter()
                .map(|p| match p.as_array().map(|a| a.as_slice()) {
                    Some([a, b, c]) => Ok(to_plane(DVec3::new(num(a, "x")?, num(b, "y")?, num(c, "z")?))),
                    _ => Err(bad("each contour3d point is [x, y, z] in mm")),
                })
                .collect::<Result<Vec<_>, _>>()?;
            let size = pts.iter().map(|(q, _)| q.length()).fold(0.0, f64::max);
            let limit = Tolerances::default().contour_plane * size;
            if let Some((i, (_, d))) = pts.iter().enumerate().find(|(_, (_, d))| !(d.abs() <= limit)) {
                return Err(Failure::Input(format!(
                    "{field}: contour3d point {i} lies {d:.4} mm off the section plane (allowed {limit:.4} mm, 2% of the contour's size). Sections are perpendicular to the centerline through the stations' origins; put the origin on the vessel's axis at this contour, or give in-plane coordinates with \"contour\""
                )));
            }
            let flat: Vec<DVec2> = pts.iter().map(|(q, _)| *q).collect();
            Shape::contour(&flat).map_err(|e| Failure::Input(format!("{field}: {e}")))
        }
        _ => {
            let by = num(x, "the offset")?;
            let base =
                inner.ok_or_else(|| bad("the lumen (first boundary) cannot be an offset of the one inside it"))?;
            if !(by.is_finite() && by >= 0.0) {
                return Err(bad("the offset must be zero or a positive thickness in mm"));
            }
            Ok(match base {
                Shape::Circle { radius } => Shape::Circle { radius: radius + by },
                b => Shape::Offset { base: Box::new(b.clone()), by },
            })
        }
    }
}

fn region_by_name(n: &str) -> Option<Region> {
    Region::ALL.into_iter().find(|r| r.name() == n || r.aneupy_name() == n)
}

/// The stations of one loft; `list` names them in messages ("stations", "solids.outer").
fn parse_stations(stations: &[StationJson], list: &str, frame: FrameMode) -> Result<Vec<SectionInput>, Failure> {
    // 3D contours are taken into their section planes, which the centerline through the
    // origins fixes; the loft later builds the same centerline and frames from the same origins.
    let has_3d = stations.iter().any(|s| s.radii.iter().any(|v| v.get("contour3d").is_some()));
    let frames = if has_3d && stations.len() >= 2 && stations.iter().all(|s| s.origin.iter().all(|c| c.is_finite())) {
        let origins: Vec<DVec3> = stations.iter().map(|s| DVec3::from_array(s.origin)).collect();
        Some(cases::station_frames(&origins, frame)?.2)
    } else if has_3d {
        return Err(Failure::Input(format!(
            "{list}: 3D contours need at least 2 stations with finite origins to place their section planes"
        )));
    } else {
        None
    };
    stations
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let name = s.name.clone().unwrap_or_else(|| format!("{list}[{i}]"));
            let center = s.center.map(DVec2::from_array).unwrap_or(DVec2::ZERO);
            let to_plane = |p: DVec3| {
                let f = &frames.as_ref().expect("frames exist for 3D contours")[i];
                let d = p - f.origin;
                (DVec2::new(d.dot(f.normal), d.dot(f.binormal)) - center, d.dot(f.normal.cross(f.binormal)))
            };
            let mut shapes: Vec<Shape> = Vec::with_capacity(s.radii.len());
            for (b, v) in s.radii.iter().enumerate() {
                let plane: Option<ToPlane> = if frames.is_some() { Some(&to_plane) } else { None };
                let shape = parse_shape(v, &format!("{name}.radii[{b}]"), shapes.last(), plane)?;
                shapes.push(shape);
            }
            Ok(SectionInput {
                name,
                origin: DVec3::from_array(s.origin),
                normal: s.normal.map(DVec3::from_array),
                center: s.center.map(DVec2::from_array).unwrap_or(DVec2::ZERO),
                shapes,
            })
        })
        .collect()
}

/// What a sections file describes: one loft of nested layers, or named solids combined by
/// expressions (built by `crate::solids`).
pub enum Sections {
    Loft(Box<Case>),
    Solids(crate::solids::SolidsInput),
}

pub fn sections_input(a: &SectionsArgs, mut interp: Interp) -> Result<Sections, Failure> {
    check_common(&a.common)?;
    let text = read(&a.config, "config")?;
    let f: SectionsFile = parse_json(&a.config, &text)?;
    let frame = match f.frame.as_deref() {
        None | Some("tangent") => FrameMode::RotationMinimising,
        Some("z") => FrameMode::FixedZ,
        Some(o) => return Err(Failure::Input(format!("frame = {o:?}: use \"tangent\" or \"z\""))),
    };
    match f.interpolation.as_deref() {
        None | Some("pchip") => {}
        Some("c2") => interp = Interp::C2,
        Some(o) => return Err(Failure::Input(format!("interpolation = {o:?}: use \"pchip\" or \"c2\""))),
    }
    if f.solids.is_some() || f.regions.is_some() {
        return solids_input(a, f, frame, interp).map(Sections::Solids);
    }
    let input = parse_stations(&f.stations, "stations", frame)?;
    let nr = input.first().map_or(0, |s| s.shapes.len());
    let layers = match &f.layers {
        Some(names) => names
            .iter()
            .map(|n| {
                region_by_name(n).ok_or_else(|| {
                    Failure::Input(format!(
                        "layers: unknown region {n:?}; use lumen, ilt, intima, media, adventitia or wall"
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?,
        None => cases::default_layers(nr),
    };
    let (loft, stack) = cases::sections(&input, &layers, frame, interp)?;
    let inputs = json!({
        "config": a.config.display().to_string(),
        "frame": if frame == FrameMode::FixedZ { "z" } else { "tangent" },
        "layers": layers.iter().map(|r| r.name()).collect::<Vec<_>>(),
        "stations": input.len(),
    });
    Ok(Sections::Loft(Box::new(Case {
        mode: "sections",
        inputs,
        loft,
        stack,
        names: RegionSet::Layered,
        warnings: Vec::new(),
    })))
}

/// The `solids` and `regions` of a sections file, checked for what can be checked before any
/// loft is built (the expressions are parsed by `crate::solids`).
fn solids_input(
    a: &SectionsArgs,
    f: SectionsFile,
    frame: FrameMode,
    interp: Interp,
) -> Result<crate::solids::SolidsInput, Failure> {
    let (Some(solids), Some(regions)) = (f.solids, f.regions) else {
        return Err(Failure::Input(
            "solids / regions: give both, the named solids and the regions built from them (e.g. \"wall\": \"outer - lumen\")".into(),
        ));
    };
    if !f.stations.is_empty() {
        return Err(Failure::Input(
            "stations: give either stations (one loft of nested layers) or solids and regions, not both".into(),
        ));
    }
    if let Some(l) = &f.layers {
        return Err(Failure::Input(format!(
            "layers = {l:?}: with solids the regions are named by the \"regions\" object; remove \"layers\""
        )));
    }
    if solids.is_empty() || regions.is_empty() {
        return Err(Failure::Input(format!(
            "{} = {{}}: give at least one entry",
            if solids.is_empty() { "solids" } else { "regions" }
        )));
    }
    let solids = solids
        .iter()
        .map(|(name, stations)| Ok((name.clone(), parse_stations(stations, &format!("solids.{name}"), frame)?)))
        .collect::<Result<Vec<_>, Failure>>()?;
    let regions = regions
        .into_iter()
        .map(|(name, expr)| {
            let region = Region::ALL.into_iter().find(|r| r.name() == name).ok_or_else(|| {
                Failure::Input(format!(
                    "regions.{name}: unknown region {name:?}; use lumen, ilt, intima, media, adventitia or wall"
                ))
            })?;
            Ok((region, expr))
        })
        .collect::<Result<Vec<_>, Failure>>()?;
    Ok(crate::solids::SolidsInput { config: a.config.display().to_string(), frame, interp, solids, regions })
}

fn parse_table(path: &Path, what: &str, cols: usize) -> Result<Vec<Vec<f64>>, Failure> {
    let text = read(path, what)?;
    centerline::text::parse_columns(&text, cols)
        .map_err(|e| Failure::Input(format!("{what} = {}: {e}", path.display())))
}

pub fn patient_case(a: &PatientArgs, interp: Interp, tol: &Tolerances) -> Result<Case, Failure> {
    check_common(&a.common)?;
    let text = read(&a.centerline, "centerline")?;
    let points = centerline::text::parse_points(&text)
        .map_err(|e| Failure::Input(format!("centerline = {}: {e}", a.centerline.display())))?;
    for (field, v) in [("wall_area_scale", a.wall_area_scale), ("lumen_area_scale", a.lumen_area_scale)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Failure::Input(format!("{field} = {v}: must be a positive factor")));
        }
    }
    let pairs = |rows: Vec<Vec<f64>>, scale: f64| rows.into_iter().map(|r| (r[0], r[1] * scale)).collect::<Vec<_>>();
    let wall = pairs(parse_table(&a.wall_area, "wall_area", 2)?, a.wall_area_scale);
    let lumen = pairs(parse_table(&a.lumen_area, "lumen_area", 2)?, a.lumen_area_scale);
    let input = PatientInput {
        centerline: points,
        smoothing: a.smooth,
        wall_area: wall,
        lumen_area: lumen,
        frame: frame_mode(a.normal),
        wall_thickness: a.wall_thickness,
        ilt_crescent: crescent(a.crescent.ilt_angle, a.crescent.ilt_width)?,
    };
    let mut warnings = Vec::new();
    let (loft, stack) = cases::patient(&input, interp, tol, &mut warnings)?;
    let inputs = json!({
        "centerline": a.centerline.display().to_string(),
        "centerline_points": input.centerline.len(),
        "wall_area": a.wall_area.display().to_string(),
        "lumen_area": a.lumen_area.display().to_string(),
        "normal": if input.frame == FrameMode::FixedZ { "z" } else { "tangent" },
        "wall_thickness": a.wall_thickness,
        "ilt_angle": a.crescent.ilt_angle,
        "ilt_width": input.ilt_crescent.map(|c| c.1.to_degrees()),
        "smooth": a.smooth,
        "wall_area_scale": a.wall_area_scale,
        "lumen_area_scale": a.lumen_area_scale,
        "length_mapping": "length column scaled so its maximum equals the centerline arc length",
    });
    Ok(Case { mode: "patient", inputs, loft, stack, names: RegionSet::Layered, warnings })
}
