//! The sections file format (documented in the README): stations of one loft of nested layer
//! boundaries, or named solids combined by expressions. Every failure names the field and the
//! value.

use crate::cases::Case;
use crate::request::Sections as SectionsRequest;
use crate::{Error, Result};
use aneumesh_core::{Region, Tolerances};
use centerline::FrameMode;
use glam::{DVec2, DVec3};
use serde::Deserialize;
use serde_json::json;
use std::collections::BTreeMap;
use sweep::cases::{self, RegionSet, SectionInput};
use sweep::{Interp, Shape};

/// The sections file (format documented in the README).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SectionsFile {
    /// "tangent" (default) or "z".
    frame: Option<String>,
    /// The vessel's path as points in mm; without it the centerline runs through the origins.
    centerline: Option<Vec<[f64; 3]>>,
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

/// How a station maps a 3D point into its section plane: in-plane coordinates about the
/// section centre, and the distance off the plane.
type ToPlane<'a> = &'a dyn Fn(DVec3) -> (DVec2, f64);

/// One boundary's JSON value and its field, for messages.
struct ShapeField<'a> {
    v: &'a serde_json::Value,
    field: &'a str,
}

impl ShapeField<'_> {
    fn bad(&self, why: &str) -> Error {
        Error::Input(format!("{} = {}: {why}", self.field, self.v))
    }

    fn num(&self, x: &serde_json::Value, what: &str) -> Result<f64> {
        x.as_f64().ok_or_else(|| self.bad(&format!("{what} must be a number of millimetres")))
    }

    /// `[[a, b], ...]` points of `n` numbers each, named `names` in messages.
    fn points(&self, x: &serde_json::Value, kind: &str, names: &[&str]) -> Result<Vec<Vec<f64>>> {
        let form = format!("[{}]", names.join(", "));
        x.as_array()
            .ok_or_else(|| self.bad(&format!("{kind} takes a list of {form} points")))?
            .iter()
            .map(|p| match p.as_array() {
                Some(a) if a.len() == names.len() => a.iter().zip(names).map(|(c, n)| self.num(c, n)).collect(),
                _ => Err(self.bad(&format!("each {kind} point is {form} in mm"))),
            })
            .collect()
    }
}

/// One boundary of a sections file: a number is a circle's radius; an object is one of
/// {"circle": r}, {"ellipse": [a, b], "rotation": degrees}, {"fourier": {"r0": r, "cos": [...],
/// "sin": [...]}}, {"contour": [[u, v], ...]} (mm in the section plane about its centre),
/// {"contour3d": [[x, y, z], ...]} (mm, projected into the section plane) or {"offset": t}, the
/// boundary inside moved out by t along the rays.
fn parse_shape(v: &serde_json::Value, field: &str, inner: Option<&Shape>, plane: Option<ToPlane>) -> Result<Shape> {
    let f = ShapeField { v, field };
    if let Some(r) = v.as_f64() {
        return Ok(Shape::Circle { radius: r });
    }
    let obj = v
        .as_object()
        .ok_or_else(|| f.bad("give a radius or a shape object (circle, ellipse, fourier, contour, offset)"))?;
    let allowed: &[&str] = if obj.contains_key("ellipse") { &["ellipse", "rotation"] } else { &[] };
    let kind = ["circle", "ellipse", "fourier", "contour3d", "contour", "offset"]
        .into_iter()
        .find(|k| obj.contains_key(*k))
        .ok_or_else(|| f.bad("unknown shape; use circle, ellipse, fourier, contour, contour3d or offset"))?;
    if let Some(k) = obj.keys().find(|k| k.as_str() != kind && !allowed.contains(&k.as_str())) {
        return Err(f.bad(&format!("unknown key {k:?} for a {kind}")));
    }
    let x = &obj[kind];
    match kind {
        "circle" => Ok(Shape::Circle { radius: f.num(x, "the radius")? }),
        "ellipse" => ellipse(&f, x, obj.get("rotation")),
        "fourier" => fourier(&f, x),
        "contour" => {
            let pts: Vec<DVec2> = f.points(x, "contour", &["u", "v"])?.iter().map(|p| DVec2::new(p[0], p[1])).collect();
            Shape::contour(&pts).map_err(|e| Error::Input(format!("{field}: {e}")))
        }
        "contour3d" => contour3d(&f, x, plane),
        _ => offset(&f, x, inner),
    }
}

fn ellipse(f: &ShapeField, x: &serde_json::Value, rotation: Option<&serde_json::Value>) -> Result<Shape> {
    let ab = x.as_array().filter(|a| a.len() == 2).ok_or_else(|| f.bad("ellipse takes [a, b], its semi-axes"))?;
    let rotation = rotation.map(|r| f.num(r, "rotation (degrees)")).transpose()?.unwrap_or(0.0);
    let (a, b) = (f.num(&ab[0], "a")?, f.num(&ab[1], "b")?);
    if !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0 && rotation.is_finite()) {
        return Err(f.bad("the semi-axes must be positive and the rotation finite"));
    }
    Ok(Shape::Ellipse { a, b, rotation: rotation.to_radians() })
}

fn fourier(f: &ShapeField, x: &serde_json::Value) -> Result<Shape> {
    let o = x.as_object().ok_or_else(|| f.bad("fourier takes {\"r0\": r, \"cos\": [...], \"sin\": [...]}"))?;
    if let Some(k) = o.keys().find(|k| !["r0", "cos", "sin"].contains(&k.as_str())) {
        return Err(f.bad(&format!("unknown fourier key {k:?}; use r0, cos, sin")));
    }
    let list = |k: &str| -> Result<Vec<f64>> {
        match o.get(k) {
            None => Ok(Vec::new()),
            Some(a) => a
                .as_array()
                .ok_or_else(|| f.bad(&format!("{k} must be a list of coefficients")))?
                .iter()
                .map(|c| f.num(c, k))
                .collect(),
        }
    };
    let r0 = f.num(o.get("r0").ok_or_else(|| f.bad("fourier needs r0, the mean radius"))?, "r0")?;
    let (mut cos, mut sin) = (list("cos")?, list("sin")?);
    let m = cos.len().max(sin.len());
    cos.resize(m, 0.0);
    sin.resize(m, 0.0);
    if !cos.iter().chain(&sin).chain([&r0]).all(|c| c.is_finite()) {
        return Err(f.bad("every coefficient must be finite"));
    }
    Ok(Shape::Fourier { r0, cos, sin })
}

/// A 3D contour taken into its section plane, refused where a point lies off the plane by more
/// than `Tolerances::contour_plane` of the contour's size.
fn contour3d(f: &ShapeField, x: &serde_json::Value, plane: Option<ToPlane>) -> Result<Shape> {
    let to_plane = plane.ok_or_else(|| f.bad("3D contours need the stations' section planes"))?;
    let pts: Vec<(DVec2, f64)> =
        f.points(x, "contour3d", &["x", "y", "z"])?.iter().map(|p| to_plane(DVec3::new(p[0], p[1], p[2]))).collect();
    let size = pts.iter().map(|(q, _)| q.length()).fold(0.0, f64::max);
    let limit = Tolerances::default().contour_plane * size;
    if let Some((i, (_, d))) = pts.iter().enumerate().find(|(_, (_, d))| d.is_nan() || d.abs() > limit) {
        return Err(Error::Input(format!(
            "{}: contour3d point {i} lies {d:.4} mm off the section plane (allowed {limit:.4} mm, 2% of the contour's size). Sections are perpendicular to the centerline through the stations' origins; put the origin on the vessel's axis at this contour, or give in-plane coordinates with \"contour\"",
            f.field
        )));
    }
    let flat: Vec<DVec2> = pts.iter().map(|(q, _)| *q).collect();
    Shape::contour(&flat).map_err(|e| Error::Input(format!("{}: {e}", f.field)))
}

fn offset(f: &ShapeField, x: &serde_json::Value, inner: Option<&Shape>) -> Result<Shape> {
    let by = f.num(x, "the offset")?;
    let base = inner.ok_or_else(|| f.bad("the lumen (first boundary) cannot be an offset of the one inside it"))?;
    if !(by.is_finite() && by >= 0.0) {
        return Err(f.bad("the offset must be zero or a positive thickness in mm"));
    }
    Ok(match base {
        Shape::Circle { radius } => Shape::Circle { radius: radius + by },
        b => Shape::Offset { base: Box::new(b.clone()), by },
    })
}

fn region_by_name(n: &str) -> Option<Region> {
    Region::ALL.into_iter().find(|r| r.name() == n || r.aneupy_name() == n)
}

/// The stations of one loft; `list` names them in messages ("stations", "solids.outer").
/// `path` is the file's given centerline, if any.
fn parse_stations(
    stations: &[StationJson],
    list: &str,
    frame: FrameMode,
    path: Option<&[DVec3]>,
) -> Result<Vec<SectionInput>, Error> {
    let name = |i: usize, s: &StationJson| s.name.clone().unwrap_or_else(|| format!("{list}[{i}]"));
    // 3D contours are taken into their section planes, which the centerline and the normals
    // fix; the loft later builds the same centerline and frames from the same stations.
    let has_3d = stations.iter().any(|s| s.radii.iter().any(|v| v.get("contour3d").is_some()));
    let frames = if has_3d && stations.len() >= 2 && stations.iter().all(|s| s.origin.iter().all(|c| c.is_finite())) {
        let placed: Vec<SectionInput> = stations
            .iter()
            .enumerate()
            .map(|(i, s)| SectionInput {
                name: name(i, s),
                origin: DVec3::from_array(s.origin),
                normal: s.normal.map(DVec3::from_array),
                center: DVec2::ZERO,
                shapes: Vec::new(),
            })
            .collect();
        Some(cases::station_planes(&placed, path, frame)?.frames)
    } else if has_3d {
        return Err(Error::Input(format!(
            "{list}: 3D contours need at least 2 stations with finite origins to place their section planes"
        )));
    } else {
        None
    };
    stations
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let name = name(i, s);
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
                center,
                shapes,
            })
        })
        .collect()
}

/// The file's centerline: at least two finite points.
fn path_points(f: &SectionsFile) -> Result<Option<Vec<DVec3>>> {
    let Some(pts) = &f.centerline else { return Ok(None) };
    if pts.len() < 2 || pts.iter().any(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(Error::Input(format!(
            "centerline = {} points: give at least 2 points [x, y, z] in mm, all finite",
            pts.len()
        )));
    }
    Ok(Some(pts.iter().map(|p| DVec3::from_array(*p)).collect()))
}

/// What a sections file describes: one loft of nested layers, or named solids combined by
/// expressions (built by `crate::solids`).
pub enum Sections {
    /// One loft of nested layer boundaries.
    Loft(Box<Case>),
    /// Named solids combined by expressions.
    Solids(crate::solids::SolidsInput),
}

/// Parses a sections request; `interp` is the options' interpolation, which the file's
/// `"interpolation": "c2"` overrides.
pub fn parse(a: &SectionsRequest, mut interp: Interp) -> Result<Sections> {
    let f: SectionsFile =
        serde_json::from_str(&a.text).map_err(|e| Error::Input(format!("config = {}: {e}", a.label)))?;
    let frame = match f.frame.as_deref() {
        None | Some("tangent") => FrameMode::RotationMinimising,
        Some("z") => FrameMode::FixedZ,
        Some(o) => return Err(Error::Input(format!("frame = {o:?}: use \"tangent\" or \"z\""))),
    };
    match f.interpolation.as_deref() {
        None | Some("pchip") => {}
        Some("c2") => interp = Interp::C2,
        Some(o) => return Err(Error::Input(format!("interpolation = {o:?}: use \"pchip\" or \"c2\""))),
    }
    if f.solids.is_some() || f.regions.is_some() {
        return solids_input(a, f, frame, interp).map(Sections::Solids);
    }
    let path = path_points(&f)?;
    let input = parse_stations(&f.stations, "stations", frame, path.as_deref())?;
    let nr = input.first().map_or(0, |s| s.shapes.len());
    let layers = match &f.layers {
        Some(names) => names
            .iter()
            .map(|n| {
                region_by_name(n).ok_or_else(|| {
                    Error::Input(format!(
                        "layers: unknown region {n:?}; use lumen, ilt, intima, media, adventitia or wall"
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?,
        None => cases::default_layers(nr),
    };
    let (loft, stack) = cases::sections_on(&input, &layers, frame, interp, path.as_deref())?;
    let mut inputs = json!({
        "config": a.label,
        "frame": if frame == FrameMode::FixedZ { "z" } else { "tangent" },
        "layers": layers.iter().map(|r| r.name()).collect::<Vec<_>>(),
        "stations": input.len(),
    });
    if let Some(p) = &path {
        inputs["centerline_points"] = json!(p.len());
    }
    if let Some(t) = loft.tilts() {
        inputs["given_planes"] = json!(t.at_stations().iter().filter(|w| **w != DVec2::ZERO).count());
    }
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
    a: &SectionsRequest,
    f: SectionsFile,
    frame: FrameMode,
    interp: Interp,
) -> Result<crate::solids::SolidsInput, Error> {
    let (Some(solids), Some(regions)) = (f.solids, f.regions) else {
        return Err(Error::Input(
            "solids / regions: give both, the named solids and the regions built from them (e.g. \"wall\": \"outer - lumen\")".into(),
        ));
    };
    if !f.stations.is_empty() {
        return Err(Error::Input(
            "stations: give either stations (one loft of nested layers) or solids and regions, not both".into(),
        ));
    }
    if f.centerline.is_some() {
        return Err(Error::Input(
            "centerline: a given centerline places the stations of one loft; each solid's stations make their own centerline, so remove it".into(),
        ));
    }
    if let Some(l) = &f.layers {
        return Err(Error::Input(format!(
            "layers = {l:?}: with solids the regions are named by the \"regions\" object; remove \"layers\""
        )));
    }
    if solids.is_empty() || regions.is_empty() {
        return Err(Error::Input(format!(
            "{} = {{}}: give at least one entry",
            if solids.is_empty() { "solids" } else { "regions" }
        )));
    }
    let solids = solids
        .iter()
        .map(|(name, stations)| Ok((name.clone(), parse_stations(stations, &format!("solids.{name}"), frame, None)?)))
        .collect::<Result<Vec<_>, Error>>()?;
    let regions = regions
        .into_iter()
        .map(|(name, expr)| {
            let region = Region::ALL.into_iter().find(|r| r.name() == name).ok_or_else(|| {
                Error::Input(format!(
                    "regions.{name}: unknown region {name:?}; use lumen, ilt, intima, media, adventitia or wall"
                ))
            })?;
            Ok((region, expr))
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(crate::solids::SolidsInput { config: a.label.clone(), frame, interp, solids, regions })
}
