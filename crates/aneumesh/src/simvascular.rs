//! SimVascular projects: a path (`.pth`) and its segmentations (`.ctgr`) read into a
//! [`SimVascular`] request, and that request built as a loft.
//!
//! Why the path's own points. A segmentation's contours were drawn in the planes SimVascular
//! resliced the image in: normal to its path's tangent at each contour's path point. A spline
//! through the contour centres has other tangents, and real contours then sit off its normal
//! planes by more than a contour check allows. So the centerline interpolates the path points
//! (cut to the contours' span) and each contour is a section in its own plane, at its path
//! point; the loft passes through every contour.

use crate::cases::Case;
use crate::request::{Options, SimVascular, SvSection, Units};
use crate::{Error, Result};
use aneumesh_core::{Region, Tolerances};
use centerline::FrameMode;
use glam::{DVec2, DVec3};
use serde_json::json;
use std::path::Path;
use sweep::cases::{self, RegionSet, SectionInput};
use sweep::Shape;

/// Reads a path and its segmentations into a request (units `mm`, no wall).
pub fn read(path: &Path, segmentations: &Path) -> Result<SimVascular> {
    let pth = aneumesh_io::read_pth(&crate::inputs::read_bytes(path, "path")?)
        .map_err(|e| Error::Input(format!("path = {}: {e}", path.display())))?;
    let ctgr = aneumesh_io::read_ctgr(&crate::inputs::read_bytes(segmentations, "segmentations")?)
        .map_err(|e| Error::Input(format!("segmentations = {}: {e}", segmentations.display())))?;
    Ok(SimVascular {
        path_label: path.display().to_string(),
        segmentations_label: segmentations.display().to_string(),
        project: None,
        path_ids: pth.points.iter().map(|p| p.id).collect(),
        path_points: pth.points.iter().map(|p| p.pos.to_array()).collect(),
        contours: ctgr
            .contours
            .iter()
            .map(|c| SvSection {
                id: c.id,
                closed: c.closed,
                path_point: c.path_point.id,
                pos: c.path_point.pos.to_array(),
                tangent: c.path_point.tangent.to_array(),
                points: c.points.iter().map(|p| p.to_array()).collect(),
            })
            .collect(),
        units: Units::Mm,
        wall_thickness: None,
    })
}

/// Reads the one vessel of a project folder: `Paths/<name>.pth` and the contour group in
/// `Segmentations/*.ctgr` whose `path_name` is `<name>` (or, without one, whose file is
/// `<name>.ctgr`). Several vessels need the branch tree, which is not built yet.
pub fn read_project(dir: &Path) -> Result<SimVascular> {
    let list = |sub: &str, ext: &str| -> Result<Vec<std::path::PathBuf>> {
        let d = dir.join(sub);
        let entries = std::fs::read_dir(&d)
            .map_err(|e| Error::Input(format!("project = {}: cannot list {sub}/: {e}", dir.display())))?;
        let mut v: Vec<_> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == ext))
            .collect();
        v.sort();
        Ok(v)
    };
    let stem = |p: &Path| p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let paths = list("Paths", "pth")?;
    let mut vessels = Vec::new();
    for seg in list("Segmentations", "ctgr")? {
        let ctgr = aneumesh_io::read_ctgr(&crate::inputs::read_bytes(&seg, "segmentations")?)
            .map_err(|e| Error::Input(format!("segmentations = {}: {e}", seg.display())))?;
        let name = ctgr.path_name.clone().unwrap_or_else(|| stem(&seg));
        if let Some(p) = paths.iter().find(|p| stem(p) == name) {
            vessels.push((p.clone(), seg, name));
        }
    }
    match vessels.as_slice() {
        [(p, s, _)] => Ok(SimVascular { project: Some(dir.display().to_string()), ..read(p, s)? }),
        [] => Err(Error::Input(format!(
            "project = {}: no path in Paths/ has a contour group in Segmentations/ (matched by the group's path_name)",
            dir.display()
        ))),
        many => Err(Error::Input(format!(
            "project = {}: {} vessels ({}); one vessel can be built until branched models (the branch tree) exist. Give one with --path and --segmentations",
            dir.display(),
            many.len(),
            many.iter().map(|v| v.2.as_str()).collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// The loft of a SimVascular request.
pub fn case(v: &SimVascular, o: &Options) -> Result<Case> {
    let scale = v.units.to_mm();
    let path: Vec<DVec3> = v.path_points.iter().map(|p| DVec3::from_array(*p) * scale).collect();
    let (at, span) = contour_places(v, &path, scale)?;
    let on = &path[span.0..=span.1];
    let placed: Vec<SectionInput> = v
        .contours
        .iter()
        .zip(&at)
        .map(|(c, &k)| SectionInput {
            name: format!("contour {}", c.id),
            origin: path[k],
            normal: Some(DVec3::from_array(c.tangent)),
            center: DVec2::ZERO,
            shapes: Vec::new(),
        })
        .collect();
    let planes = cases::station_planes(&placed, Some(on), FrameMode::RotationMinimising).map_err(|e| prefixed(v, e))?;
    let mut input = Vec::with_capacity(placed.len());
    for ((c, sec), f) in v.contours.iter().zip(placed).zip(&planes.frames) {
        let (center, lumen) = section_shape(v, c, f, scale)?;
        let mut shapes = vec![lumen];
        if let Some(t) = v.wall_thickness {
            if !(t.is_finite() && t > 0.0) {
                return Err(Error::Input(format!("wall_thickness = {t}: must be a positive thickness in mm")));
            }
            shapes.push(Shape::Offset { base: Box::new(shapes[0].clone()), by: t });
        }
        input.push(SectionInput { center, shapes, ..sec });
    }
    let layers: &[Region] = if v.wall_thickness.is_some() { &[Region::Lumen, Region::Wall] } else { &[Region::Lumen] };
    let (loft, stack) = cases::sections_on(&input, layers, FrameMode::RotationMinimising, o.interp, Some(on))
        .map_err(|e| prefixed(v, e))?;
    let inputs = json!({
        "path": v.path_label,
        "segmentations": v.segmentations_label,
        "project": v.project,
        "units": crate::names::Named::name(v.units),
        "scale_to_mm": scale,
        "contours": v.contours.len(),
        "path_points": v.path_points.len(),
        "path_points_used": on.len(),
        "wall_thickness": v.wall_thickness,
    });
    Ok(Case { mode: "simvascular", inputs, loft, stack, names: RegionSet::Layered, warnings: Vec::new() })
}

fn prefixed(v: &SimVascular, e: sweep::SweepError) -> Error {
    Error::from(e).prefixed(&v.segmentations_label)
}

/// Each contour's index on the path (its path point, found by id and checked by position), in
/// increasing order, and the span of path indices from the first contour to the last.
fn contour_places(v: &SimVascular, path: &[DVec3], scale: f64) -> Result<(Vec<usize>, (usize, usize))> {
    if v.path_ids.len() != path.len() || path.len() < 2 {
        return Err(Error::Input(format!("path = {}: needs at least 2 path points with ids", v.path_label)));
    }
    if v.contours.len() < 2 {
        return Err(Error::Input(format!(
            "segmentations = {}: {} contours; a loft needs at least 2",
            v.segmentations_label,
            v.contours.len()
        )));
    }
    let size = path.iter().fold(0.0f64, |m, p| m.max((*p - path[0]).length()));
    let tol = 1e-6 * size + 1e-4;
    let mut at = Vec::with_capacity(v.contours.len());
    for c in &v.contours {
        let what = format!("segmentations = {}: contour {}", v.segmentations_label, c.id);
        let k = v.path_ids.iter().position(|&id| id == c.path_point).ok_or_else(|| {
            Error::Input(format!(
                "{what}: its path point {} is not on the path {} (ids {}..={})",
                c.path_point,
                v.path_label,
                v.path_ids[0],
                v.path_ids[v.path_ids.len() - 1]
            ))
        })?;
        let off = (DVec3::from_array(c.pos) * scale - path[k]).length();
        if off.is_nan() || off > tol {
            return Err(Error::Input(format!(
                "{what}: its path point {} lies {off:.4} mm from the path's point {} (allowed {tol:.4} mm); the segmentations belong to another path",
                c.path_point, c.path_point
            )));
        }
        if let Some(&prev) = at.last() {
            if k <= prev {
                return Err(Error::Input(format!(
                    "{what}: its path point {} does not come after the previous contour's; give one contour per path point, in path order",
                    c.path_point
                )));
            }
        }
        at.push(k);
    }
    let span = (at[0], at[at.len() - 1]);
    Ok((at, span))
}

/// A contour in its section plane: the plane's centre (the contour's area centroid, as an
/// offset from the path point) and the contour about it. Refused when it is open, off its plane
/// by more than `Tolerances::contour_plane` of its size, or not star-shaped about its centre.
fn section_shape(v: &SimVascular, c: &SvSection, f: &centerline::Frame, scale: f64) -> Result<(DVec2, Shape)> {
    let what = format!("segmentations = {}: contour {}", v.segmentations_label, c.id);
    if !c.closed {
        return Err(Error::Input(format!("{what}: closed = false; a section needs a closed contour")));
    }
    let mut flat = Vec::with_capacity(c.points.len());
    let mut off = Vec::with_capacity(c.points.len());
    for p in &c.points {
        let d = DVec3::from_array(*p) * scale - f.origin;
        flat.push(DVec2::new(d.dot(f.normal), d.dot(f.binormal)));
        off.push(d.dot(f.tangent));
    }
    let center = centroid(&flat).ok_or_else(|| Error::Input(format!("{what}: the contour encloses no area")))?;
    let rel: Vec<DVec2> = flat.iter().map(|q| *q - center).collect();
    let size = rel.iter().map(|q| q.length()).fold(0.0, f64::max);
    let limit = Tolerances::default().contour_plane * size;
    if let Some((i, d)) = off.iter().enumerate().find(|(_, d)| d.is_nan() || d.abs() > limit) {
        return Err(Error::Input(format!(
            "{what}: point {i} lies {d:.4} mm off the contour's plane (normal to its path point's tangent; allowed {limit:.4} mm, 2% of its size)"
        )));
    }
    let shape = Shape::contour(&rel).map_err(|e| Error::Input(format!("{what}: {e} (about its centroid)")))?;
    Ok((center, shape))
}

/// The area centroid of a closed polygon; `None` when its area is zero.
fn centroid(p: &[DVec2]) -> Option<DVec2> {
    let (mut a2, mut c) = (0.0, DVec2::ZERO);
    for i in 0..p.len() {
        let (u, w) = (p[i], p[(i + 1) % p.len()]);
        let cross = u.perp_dot(w);
        a2 += cross;
        c += (u + w) * cross;
    }
    (a2.abs() > 0.0 && a2.is_finite()).then(|| c / (3.0 * a2))
}
