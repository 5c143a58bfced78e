//! Branched models: the aorta's sampled model ended in the iliac bifurcation
//! (`branch::attach`), whose regions are the surfaces every surface format writes, and the
//! report's `bifurcation` section. Volume meshes and CAD files of branched models are not
//! built yet, and are refused before any work.

use crate::pipeline::RegionSurface;
use crate::report::{BifurcationReport, BranchReport, Report};
use crate::request::{Format, IliacsRequest, Options};
use crate::{Error, Result};
use aneumesh_core::{Branch, FaceTag, Region, TriMesh};
use sweep::Model;

/// Refuses what a branched run cannot do yet (exit 2, before the model is sampled).
pub(crate) fn check_options(o: &Options, formats: &[Format]) -> Result<()> {
    if let Some(kind) = o.volume {
        return Err(Error::Input(format!(
            "volume = {} with iliacs: volume meshes of branched models are not built yet; write the surfaces (stl, obj, vtk, vtp) or leave --iliacs out",
            crate::Named::name(kind)
        )));
    }
    if let Some(f) = formats.iter().find(|f| matches!(f, Format::Step | Format::Iges)) {
        return Err(Error::Input(format!(
            "formats = {f} with iliacs: CAD files are written for unbranched lofts; the junction is an implicit surface, so write stl, obj, vtk or vtp"
        )));
    }
    if o.extend_outlet != 0.0 {
        return Err(Error::Input(format!(
            "extend_outlet = {} with iliacs: the aorta ends in the bifurcation; lengthen the iliacs (--iliac-length) instead",
            crate::short(o.extend_outlet)
        )));
    }
    Ok(())
}

/// The junction block's vertices, estimated before the aorta is sampled, for the memory
/// budget: the grid's segments around on every boundary, on rings as `branch::attach` spaces
/// them: the rays around the narrower iliac through the blends (about 8 aorta radii of them
/// over the three tubes, measured 6 to 7), up to three times that along the two straight
/// iliacs, never more than the edge length.
pub(crate) fn vertices_estimate(
    iliacs: &IliacsRequest,
    case: &crate::cases::Case,
    grid: &sweep::model::GridSize,
    o: &Options,
) -> f64 {
    let neck = case.loft.stations()[0].boundaries[case.stack.boundaries()[0]].size();
    let il = iliacs.resolve(neck);
    let n = grid.segments as f64;
    let r_min = il.radius[0].min(il.radius[1]).max(f64::MIN_POSITIVE);
    let around = std::f64::consts::TAU * r_min / n;
    let (blend, straight) = (o.edge_length.min(around), o.edge_length.min(3.0 * around));
    let length = il.length[0].max(il.length[1]);
    let rings = 8.0 * neck / blend + 2.0 * length / straight;
    rings * n * grid.boundaries as f64
}

/// The most junction vertices a branched run takes: the implicit lumen is evaluated some
/// thousand times per vertex, so a junction much finer than this would run for minutes
/// (2 million at about an edge length of 0.3 mm with the default iliacs).
pub const MAX_JUNCTION_VERTICES: f64 = 2e6;

/// Refuses a junction estimated above [`MAX_JUNCTION_VERTICES`] (exit 2), naming the edge
/// length.
pub(crate) fn check_size(estimate: f64, o: &Options) -> Result<()> {
    if estimate > MAX_JUNCTION_VERTICES {
        return Err(Error::Input(format!(
            "edge_length = {} with iliacs: the junction and the iliacs would have about {} vertices, more than the {} a branched model takes for now; give a larger edge_length or shorter iliacs",
            crate::short(o.edge_length),
            sweep::model::count(estimate.round()),
            sweep::model::count(MAX_JUNCTION_VERTICES)
        )));
    }
    Ok(())
}

/// The bifurcation on the sampled aorta, and its region surfaces (in the model's region order,
/// `GlobalNodeID`s from the branched pool).
pub(crate) fn surfaces(
    case: &crate::cases::Case,
    model: &Model,
    iliacs: &IliacsRequest,
    o: &Options,
) -> Result<(branch::Branched, Vec<RegionSurface>)> {
    let resolved = iliacs.resolve(model.radius(0, 0, 0));
    let b = branch::attach(model, &resolved, o.edge_length)?;
    let surfaces = b
        .regions
        .iter()
        .map(|r| {
            let mesh = TriMesh::from_pool(&b.positions, &r.triangles, &r.face_ids);
            RegionSurface {
                name: case.names.file_name(r.region).to_string(),
                region: r.region.name().to_string(),
                mesh,
                global_node_ids: pool_ids(&r.triangles).into_iter().map(|v| v + 1).collect(),
            }
        })
        .collect();
    Ok((b, surfaces))
}

/// The pool id of each vertex of `TriMesh::from_pool`'s mesh (vertices in order of first use).
fn pool_ids(triangles: &[[u32; 3]]) -> Vec<u32> {
    let mut seen = std::collections::HashSet::new();
    triangles.iter().flatten().copied().filter(|v| seen.insert(*v)).collect()
}

/// The report of a branched run: the regions' volumes are the branched surfaces' (no exact
/// loft volume describes them), the descriptors, layers and profile the aorta's, plus the
/// junction's section.
pub(crate) fn amend(report: &mut Report, b: &branch::Branched, surfaces: &[RegionSurface]) {
    for r in &mut report.regions {
        r.loft_volume = None;
        r.volume_error_relative = None;
    }
    report.vertices_shared_pool = b.positions.len();
    let s = &b.summary;
    let lumen = surfaces.iter().find(|x| x.region == Region::Lumen.name()).map(|x| &x.mesh);
    let branches = Branch::ALL
        .into_iter()
        .enumerate()
        .map(|(i, branch)| {
            let d = s.directions[i];
            BranchReport {
                name: branch.name().to_string(),
                direction: d.to_array(),
                angle_from_aorta_deg: d.angle_between(s.aorta_tangent).to_degrees(),
                radius: s.radii[i],
                length: s.lengths[i],
                outlet_center: (s.point + s.lengths[i] * d).to_array(),
                outlet_lumen_area: lumen.map_or(0.0, |m| m.area_of(FaceTag::BranchOutlet(Region::Lumen, branch).id())),
            }
        })
        .collect();
    report.bifurcation = Some(BifurcationReport {
        point: s.point.to_array(),
        angle_between_deg: s.directions[0].angle_between(s.directions[1]).to_degrees(),
        joint_arc_length: s.joint_s,
        aorta_radius: s.aorta_radius,
        crotch_radius: s.crotch_radius,
        turn_length: s.turn_length,
        wall_thickness: s.wall_thickness,
        lumen_wall_max_normal_angle_deg: lumen.map_or(0.0, max_normal_angle_deg),
        branches,
    });
}

/// The largest angle between the normals of two lumen-wall triangles that share an edge: the
/// smoothness of the lumen wall at the written resolution.
pub(crate) fn max_normal_angle_deg(m: &TriMesh) -> f64 {
    let wall = FaceTag::LumenWall.id();
    let mut edges = std::collections::HashMap::new();
    let mut worst: f64 = 0.0;
    for (t, tri) in m.triangles.iter().enumerate() {
        if m.face_ids[t] != wall {
            continue;
        }
        let p = tri.map(|v| m.positions[v as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        for k in 0..3 {
            let (a, c) = (tri[k], tri[(k + 1) % 3]);
            if let Some(other) = edges.insert((a.min(c), a.max(c)), n) {
                worst = worst.max(n.angle_between(other));
            }
        }
    }
    worst.to_degrees()
}
