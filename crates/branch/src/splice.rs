//! Step 4 of the crate docs: the aorta's sweep cut at the joint ring, the junction block's
//! layered tubes and outlet caps, and the checks on the result.

use crate::implicit::{Canal, Lumen};
use crate::tubes::{self, Grid, Layout, Node};
use crate::{BranchError, Branched, BranchedRegion, Iliacs, Summary, ANGLE_RANGE};
use aneumesh_core::{check_closed_oriented, Branch, FaceTag, TriMesh};
use glam::{DVec2, DVec3};
use sweep::caps::{triangulate_cap, CapInput};
use sweep::Model;

/// Relative agreement of radii, centres and directions over the aorta's end that makes it the
/// straight round tube the junction's implicit aorta is.
const STRAIGHT_TOL: f64 = 1e-9;

/// Ends the aorta of `model` in the bifurcation `iliacs` (crate docs), with rings about
/// `spacing` apart along the junction and the daughters.
pub fn attach(model: &Model, iliacs: &Iliacs, edge_length: f64) -> Result<Branched, BranchError> {
    let n = model.segments();
    if n % 4 != 0 {
        return Err(BranchError::input(
            "segments",
            n,
            "a bifurcation needs a multiple of 4 segments around (its triple points lie on rays n/4 and 3n/4)",
        ));
    }
    let last = model.rings().len() - 1;
    let frame = &model.frames()[last];
    let c = model.ring_centers()[last];
    let point = frame.origin + c.x * frame.normal + c.y * frame.binormal;
    let nb = model.stack().boundaries().len();
    let r_aorta = model.radius(last, 0, 0);
    let offsets: Vec<f64> = (0..nb).map(|b| model.radius(last, b, 0) - r_aorta).collect();
    let wall = offsets[nb - 1];
    let crotch = iliacs.crotch_radius.unwrap_or_else(|| crate::default_crotch_radius(wall, iliacs.radius));
    let iliacs = &Iliacs { crotch_radius: Some(crotch), ..iliacs.clone() };
    check_iliacs(iliacs, r_aorta, wall)?;
    // Rings through the junction as far apart as the rays around the narrower iliac (the
    // fillets curve both ways), along the straight iliacs at most three times the spacing
    // around (quads within an aspect of 3), and never more than the edge length.
    let around = std::f64::consts::TAU * iliacs.radius[0].min(iliacs.radius[1]) / n as f64;
    let spacing = edge_length.min(around);
    let straight_spacing = edge_length.min(3.0 * around);
    let directions = [0, 1].map(|i| {
        let (s, c) = iliacs.angle_deg[i].to_radians().sin_cos();
        let side = if i == 0 { 1.0 } else { -1.0 };
        (c * frame.tangent + side * s * frame.normal).normalize()
    });
    let lumen = lumen(point, frame.tangent, directions, r_aorta, wall, iliacs, model.rings()[last])?;
    // The roof's half-planes between the aorta and each daughter lean upstream by half the
    // daughter's angle, reaching R tan(angle / 2) above the point at the aorta's wall.
    let lean = iliacs.angle_deg.iter().map(|a| r_aorta * (0.5 * a.to_radians()).tan()).fold(0.0, f64::max);
    let k_joint = joint_ring(model, &lumen, last, lean + 2.0 * spacing)?;
    check_straight_end(model, k_joint, last)?;
    let straight_from = [0, 1].map(|i| straight_from(&lumen, point, directions[i], iliacs, i, frame.binormal, n));
    for (i, &blend) in straight_from.iter().enumerate() {
        let need = blend + straight_spacing;
        if iliacs.length[i] < need {
            return Err(BranchError::input(
                &side_field("iliac_length", i),
                short(iliacs.length[i]),
                format!(
                    "must be at least {} mm: the junction's blend reaches {} mm down the iliac",
                    short(need),
                    short(blend)
                ),
            ));
        }
    }
    let layout = Layout {
        point,
        tangent: frame.tangent,
        normal: frame.normal,
        binormal: frame.binormal,
        directions,
        radii: iliacs.radius,
        lengths: iliacs.length,
        straight_from,
        n,
        spacing,
        straight_spacing,
    };
    let joint: Vec<DVec3> = (0..n).map(|j| model.positions()[model.vid(k_joint, 0, j) as usize]).collect();
    let grid = tubes::build(&lumen, &layout, &joint).map_err(|e| BranchError::Geometry(e.0))?;
    let block = Block::new(model, &lumen, &grid, &offsets, k_joint)?;
    let (positions, regions) = block.assemble(model)?;
    let summary = Summary {
        point,
        directions,
        aorta_tangent: frame.tangent,
        radii: iliacs.radius,
        lengths: iliacs.length,
        joint_s: model.rings()[k_joint],
        aorta_radius: r_aorta,
        straight_from,
        wall_thickness: wall,
        crotch_radius: crotch,
        turn_length: lumen.turn_length,
        rings: [0, 1, 2].map(|t| grid.tubes[t].rings.len()),
    };
    let branched = Branched { positions, regions, summary };
    block.check_offsets(model)?;
    check(&branched)?;
    Ok(branched)
}

fn short(x: f64) -> String {
    sweep::model::short(x)
}

fn side_field(base: &str, i: usize) -> String {
    format!("{base}_{}", if i == 0 { "left" } else { "right" })
}

/// Inputs the junction cannot take (exit 2).
fn check_iliacs(iliacs: &Iliacs, r_aorta: f64, wall: f64) -> Result<(), BranchError> {
    for i in 0..2 {
        let r = iliacs.radius[i];
        if !(r.is_finite() && r > 0.0 && r <= r_aorta) {
            return Err(BranchError::input(
                &side_field("iliac_radius", i),
                short(r),
                format!(
                    "must be positive and at most the aorta's lumen radius at the bifurcation, {} mm",
                    short(r_aorta)
                ),
            ));
        }
        let a = iliacs.angle_deg[i];
        if !(ANGLE_RANGE.0..=ANGLE_RANGE.1).contains(&a) {
            return Err(BranchError::input(
                &side_field("iliac_angle", i),
                short(a),
                format!("the angle from the aortic axis must be {} to {} degrees", ANGLE_RANGE.0, ANGLE_RANGE.1),
            ));
        }
        let l = iliacs.length[i];
        if !(l.is_finite() && l > 0.0 && l <= sweep::loft::MAX_LENGTH) {
            return Err(BranchError::input(
                &side_field("iliac_length", i),
                short(l),
                format!("must be a positive length up to {} mm", sweep::loft::MAX_LENGTH),
            ));
        }
    }
    let rc = iliacs.crotch_radius.unwrap_or(f64::NAN);
    if !(rc.is_finite() && rc > wall && rc <= 4.0 * r_aorta) {
        return Err(BranchError::input(
            "crotch_radius",
            short(rc),
            format!(
                "must exceed the wall's total thickness, {} mm (the outer wall's rounding at the carina has radius crotch_radius minus it), and be at most 4 times the aorta's lumen radius, {} mm",
                short(wall),
                short(4.0 * r_aorta)
            ),
        ));
    }
    Ok(())
}

/// The two canals (aorta with each daughter). Each spine leaves the aorta's axis a length l
/// before the point and joins the daughter's axis l after it; l starts at twice the aorta's
/// radius and grows until the turn leaves room for the wall on its inner side (its concave
/// radius at least 1.5 times the wall's thickness, and a tenth of the radius).
fn lumen(
    point: DVec3,
    t: DVec3,
    d: [DVec3; 2],
    r_aorta: f64,
    wall: f64,
    iliacs: &Iliacs,
    s_end: f64,
) -> Result<Lumen, BranchError> {
    let need = 1.5 * wall.max(0.1 * r_aorta);
    let far = point - (s_end + 20.0 * r_aorta) * t;
    let canal = |i: usize, l: f64| {
        let end = point + (iliacs.length[i] + 2.0 * r_aorta) * d[i];
        Canal::new(far, point - l * t, point + l * d[i], end, r_aorta, iliacs.radius[i])
    };
    let mut l = 2.0 * r_aorta;
    for _ in 0..12 {
        let canals = [canal(0, l), canal(1, l)];
        if canals.iter().all(|c| c.concave_radius() >= need) {
            let crotch_radius = iliacs.crotch_radius.unwrap_or(f64::NAN);
            return Ok(Lumen { canals, crotch_radius, scale: r_aorta, turn_length: l });
        }
        l *= 1.25;
    }
    Err(BranchError::Geometry(format!(
        "the aorta's turn into the iliacs leaves no room for a {} mm wall on its inner side within {} mm of the bifurcation; give a smaller angle or thinner walls",
        short(wall),
        short(l)
    )))
}

/// The last ring of the aorta at least `clearance` before its end (the junction's roof leans
/// upstream) whose lumen-wall points are the aorta's own tube, bit for bit, for the lumen.
fn joint_ring(model: &Model, lumen: &Lumen, last: usize, clearance: f64) -> Result<usize, BranchError> {
    let end = model.rings()[last];
    let n = model.segments();
    let own = |k: usize| {
        (0..n).all(|j| {
            let p = model.positions()[model.vid(k, 0, j) as usize];
            lumen.value(p) == lumen.canals[0].straight(p, true)
        })
    };
    (0..last).rev().find(|&k| end - model.rings()[k] >= clearance && own(k)).ok_or_else(|| {
        BranchError::input(
            "iliacs",
            "true",
            format!(
                "the aorta is too short for the junction: it needs a straight, round end of more than {} mm",
                short(clearance)
            ),
        )
    })
}

/// The aorta from the joint ring to its end must be the straight round tube the implicit
/// aorta is: the same frame, centre, radii on every ray, and layers present all round or not.
fn check_straight_end(model: &Model, k_joint: usize, last: usize) -> Result<(), BranchError> {
    let n = model.segments();
    let nb = model.stack().boundaries().len();
    let f = &model.frames()[last];
    let r = model.radius(last, nb - 1, 0);
    for k in k_joint..=last {
        let g = &model.frames()[k];
        let s = model.rings()[k];
        let bad = |what: &str| {
            BranchError::input(
                "iliacs",
                "true",
                format!(
                    "the aorta must be a straight, round tube from s = {} mm to its end ({} mm) to join the iliacs, but {what} at s = {} mm; lengthen the distal neck",
                    short(model.rings()[k_joint]),
                    short(model.rings()[last]),
                    short(s)
                ),
            )
        };
        if (g.tangent - f.tangent).length() > STRAIGHT_TOL || (g.normal - f.normal).length() > STRAIGHT_TOL {
            return Err(bad("the centerline bends"));
        }
        if (model.ring_centers()[k] - model.ring_centers()[last]).length() > STRAIGHT_TOL * r {
            return Err(bad("the section centre moves"));
        }
        for b in 0..nb {
            let r0 = model.radius(last, b, 0);
            if (0..n).any(|j| (model.radius(k, b, j) - r0).abs() > STRAIGHT_TOL * r) {
                return Err(bad("a layer's radius changes"));
            }
            let m = model.merged(last, b, 0);
            if (0..n).any(|j| model.merged(k, b, j) != m) {
                return Err(bad("a layer (the thrombus) is still present"));
            }
        }
    }
    Ok(())
}

/// The arc length from the bifurcation point beyond which daughter i's wall is its own exact
/// tube: on every ray the lumen's value is the tube's own, bit for bit.
fn straight_from(lumen: &Lumen, point: DVec3, d: DVec3, iliacs: &Iliacs, i: usize, binormal: DVec3, n: usize) -> f64 {
    let e1 = binormal.cross(d).normalize();
    let r = iliacs.radius[i];
    let canal = &lumen.canals[i];
    let clear = |s: f64| {
        (0..n).all(|j| {
            let (sn, cs) = (std::f64::consts::TAU * j as f64 / n as f64).sin_cos();
            let p = point + s * d + r * (cs * e1 + sn * binormal);
            lumen.value(p) == canal.straight(p, false)
        })
    };
    let step = 0.05 * r;
    let mut s = step;
    // Down a daughter that diverges from the others the blend only recedes.
    while !clear(s) && s < iliacs.length[i] {
        s += step;
    }
    s
}

/// The junction block's vertices on every boundary: the joint ring's are the sweep's, the
/// new ones the lumen grid's points moved along the normal by each boundary's offset.
struct Block<'a> {
    grid: &'a Grid,
    k_joint: usize,
    /// Per boundary: the index of its distinct offset (boundaries whose layer is absent share
    /// the one inside).
    distinct: Vec<usize>,
    /// Offset positions of the new points: `points[i * nd + d]`.
    points: Vec<DVec3>,
    base: u32,
}

impl<'a> Block<'a> {
    fn new(
        model: &Model,
        lumen: &Lumen,
        grid: &'a Grid,
        offsets: &[f64],
        k_joint: usize,
    ) -> Result<Block<'a>, BranchError> {
        let nb = offsets.len();
        let mut distinct = vec![0usize; nb];
        let mut offs = vec![0.0];
        for b in 1..nb {
            let merged = model.merged(k_joint, b, 0);
            distinct[b] = distinct[b - 1] + usize::from(!merged);
            if !merged {
                offs.push(offsets[b]);
            }
        }
        let carried = crate::walls::offsets(lumen, &grid.points, &grid.exact_normals, &offs[1..]);
        let mut points = Vec::with_capacity(grid.points.len() * offs.len());
        for (i, p) in grid.points.iter().enumerate() {
            points.push(*p);
            points.extend_from_slice(&carried[i * (offs.len() - 1)..(i + 1) * (offs.len() - 1)]);
        }
        let base = u32::try_from(model.positions().len())
            .ok()
            .filter(|b| (*b as usize).checked_add(points.len()).is_some_and(|t| t < u32::MAX as usize))
            .ok_or_else(|| BranchError::Geometry("more vertices than 32-bit ids hold".into()))?;
        Ok(Block { grid, k_joint, distinct, points, base })
    }

    fn nd(&self) -> usize {
        self.distinct[self.distinct.len() - 1] + 1
    }

    fn id(&self, model: &Model, node: Node, b: usize) -> u32 {
        match node {
            Node::Joint(j) => model.vid(self.k_joint, b, j),
            Node::New(i) => self.base + (i * self.nd() + self.distinct[b]) as u32,
        }
    }

    /// The innermost boundary that coincides with b in the block (its tag is the surface's).
    fn owner(&self, b: usize) -> usize {
        (0..=b).find(|&o| self.distinct[o] == self.distinct[b]).unwrap_or(b)
    }

    /// Boundary b's tube triangles over every tube, outward (rays counter-clockwise about each
    /// tube's direction, rings downstream), split as the sweep splits its quads.
    fn tube_triangles(&self, model: &Model, b: usize) -> Vec<[u32; 3]> {
        let n = model.segments();
        let mut out = Vec::new();
        for tube in &self.grid.tubes {
            for w in tube.rings.windows(2) {
                for j in 0..n {
                    let (a, bb, c, d) = (w[0][j], w[0][(j + 1) % n], w[1][(j + 1) % n], w[1][j]);
                    let quad = if j + 1 == n { [[a, bb, d], [bb, c, d]] } else { [[a, bb, c], [a, c, d]] };
                    out.extend(quad.iter().map(|t| t.map(|nd| self.id(model, nd, b))));
                }
            }
        }
        out
    }

    /// The whole branched model: the sweep's triangles up to the joint and the block's.
    fn assemble(&self, model: &Model) -> Result<(Vec<DVec3>, Vec<BranchedRegion>), BranchError> {
        let tags: Vec<FaceTag> = (0..self.distinct.len())
            .map(|b| model.stack().boundary_tag(b))
            .collect::<Result<_, _>>()
            .map_err(|e| BranchError::Geometry(e.to_string()))?;
        let keep = self.kept_by_ring(model);
        let mut positions = model.positions().to_vec();
        positions.extend_from_slice(&self.points);
        let mut regions = Vec::new();
        for surface in model.regions() {
            let ri = model.stack().regions().iter().position(|&r| r == surface.region).unwrap_or(0);
            let mut triangles = Vec::new();
            let mut face_ids = Vec::new();
            for (t, &f) in surface.triangles.iter().zip(&surface.face_ids) {
                if f != FaceTag::Outlet(surface.region).id() && t.iter().all(|&v| keep[v as usize]) {
                    triangles.push(*t);
                    face_ids.push(f);
                }
            }
            let junction_from = triangles.len();
            let (hi, lo) = (ri, ri.checked_sub(1));
            let absent = lo.is_some_and(|lo| self.distinct[lo] == self.distinct[hi]);
            if !absent {
                let outer_tag = tags[self.owner(hi)].id();
                for t in self.tube_triangles(model, hi) {
                    triangles.push(t);
                    face_ids.push(outer_tag);
                }
                if let Some(lo) = lo {
                    let inner_tag = tags[self.owner(lo)].id();
                    for t in self.tube_triangles(model, lo) {
                        triangles.push([t[0], t[2], t[1]]);
                        face_ids.push(inner_tag);
                    }
                }
                for (i, branch) in Branch::ALL.into_iter().enumerate() {
                    let tag = FaceTag::BranchOutlet(surface.region, branch).id();
                    self.outlet_cap(model, i, (lo, hi), &mut positions, &mut triangles)?;
                    face_ids.resize(triangles.len(), tag);
                }
            }
            regions.push(BranchedRegion { region: surface.region, triangles, face_ids, junction_from });
        }
        Ok(compact(positions, regions))
    }

    /// Which pool vertices of the sweep the branched model keeps: grid vertices of rings up to
    /// the joint and every vertex not on the grid (the inlet caps' interior points; the outlet
    /// cap's go with its triangles, which are dropped by tag).
    fn kept_by_ring(&self, model: &Model) -> Vec<bool> {
        let mut keep = vec![true; model.positions().len() + self.points.len()];
        let n = model.segments();
        let nb = self.distinct.len();
        for k in self.k_joint + 1..model.rings().len() {
            for b in 0..nb {
                for j in 0..n {
                    keep[model.vid(k, b, j) as usize] = false;
                }
            }
        }
        keep
    }

    /// Daughter i's outlet cap of the region between boundaries lo and hi: a disk for the
    /// lumen, an annulus for a layer. Its rings are exact circles in the outlet plane.
    fn outlet_cap(
        &self,
        model: &Model,
        i: usize,
        (lo, hi): (Option<usize>, usize),
        positions: &mut Vec<DVec3>,
        triangles: &mut Vec<[u32; 3]>,
    ) -> Result<(), BranchError> {
        let ring = &self.grid.tubes[1 + i].rings[self.grid.tubes[1 + i].rings.len() - 1];
        let (centre, e1, e2) = self.grid.outlets[i];
        let plane = |b: usize| -> (Vec<DVec2>, Vec<u32>) {
            let pts = ring
                .iter()
                .map(|&nd| {
                    let p = self.position(model, nd, b) - centre;
                    DVec2::new(p.dot(e1), p.dot(e2))
                })
                .collect();
            (pts, ring.iter().map(|&nd| self.id(model, nd, b)).collect())
        };
        let outer = plane(hi);
        let inner = lo.map(plane);
        let cap = triangulate_cap(
            &CapInput {
                center: DVec2::ZERO,
                outer: (&outer.0, &outer.1),
                inner: inner.as_ref().map(|(p, ids)| (&p[..], &ids[..])),
            },
            positions.len() as u32,
        )
        .map_err(|e| BranchError::Geometry(format!("the outlet cap of the {} iliac: {e}", side_name(i))))?;
        positions.extend(cap.new_points.iter().map(|p| centre + p.x * e1 + p.y * e2));
        // Counter-clockwise about e1 x e2, the daughter's direction: outward at its outlet.
        triangles.extend(cap.triangles);
        Ok(())
    }

    /// Every block triangle of every wall boundary must face as its lumen-wall triangle does:
    /// where the offset exceeds the concave radius (the carina with too small a crotch radius)
    /// it would turn over, and the layers would cross.
    fn check_offsets(&self, model: &Model) -> Result<(), BranchError> {
        let n = model.segments();
        let normal = |t: [Node; 3], b: usize| {
            let p = t.map(|nd| self.position(model, nd, b));
            (p[1] - p[0]).cross(p[2] - p[0])
        };
        for tube in &self.grid.tubes {
            for w in tube.rings.windows(2) {
                for j in 0..n {
                    let t = [w[0][j], w[0][(j + 1) % n], w[1][(j + 1) % n]];
                    let n0 = normal(t, 0);
                    for b in 1..self.distinct.len() {
                        if normal(t, b).dot(n0) <= 0.0 {
                            let at = self.position(model, t[0], 0);
                            return Err(BranchError::Geometry(format!(
                                "the wall offset by {} mm turns over near ({:.3}, {:.3}, {:.3}), where the lumen wall curves more tightly than that; give a larger crotch radius or thinner walls",
                                short((self.position(model, t[0], b) - at).length()),
                                at.x,
                                at.y,
                                at.z
                            )));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    fn position(&self, model: &Model, nd: Node, b: usize) -> DVec3 {
        match nd {
            Node::Joint(j) => model.positions()[model.vid(self.k_joint, b, j) as usize],
            Node::New(i) => self.points[i * self.nd() + self.distinct[b]],
        }
    }
}

fn side_name(i: usize) -> &'static str {
    if i == 0 {
        "left"
    } else {
        "right"
    }
}

/// Drops the pool vertices no region uses and renumbers the rest in pool order.
fn compact(positions: Vec<DVec3>, mut regions: Vec<BranchedRegion>) -> (Vec<DVec3>, Vec<BranchedRegion>) {
    let mut map = vec![u32::MAX; positions.len()];
    for r in &regions {
        for t in &r.triangles {
            for &v in t {
                map[v as usize] = 0;
            }
        }
    }
    let mut kept = Vec::new();
    for (v, m) in map.iter_mut().enumerate() {
        if *m == 0 {
            *m = kept.len() as u32;
            kept.push(positions[v]);
        }
    }
    for r in &mut regions {
        for t in &mut r.triangles {
            *t = t.map(|v| map[v as usize]);
        }
    }
    (kept, regions)
}

/// The checks of the crate docs: every region closed and oriented; every offset triangle of
/// the block turned as its lumen triangle (no fold where the normals converge); the outermost
/// surface free of self-intersections. Only the junction's part of that surface is searched:
/// the sweep proved the aorta's own, and the two parts meet only at the joint ring, the block
/// lying downstream of it.
fn check(b: &Branched) -> Result<(), BranchError> {
    use rayon::prelude::*;
    b.regions.par_iter().try_for_each(|r| {
        let mesh = TriMesh::from_pool(&b.positions, &r.triangles, &r.face_ids);
        check_closed_oriented(&mesh).map(|_| ()).map_err(|e| {
            BranchError::Geometry(format!("the {} region did not come out closed and oriented: {e}", r.region.name()))
        })
    })?;
    if let Some(outer) = b.regions.last() {
        let (from, tris, ids) = (outer.junction_from, &outer.triangles, &outer.face_ids);
        let mesh = TriMesh::from_pool(&b.positions, &tris[from..], &ids[from..]);
        let hits = aneumesh_core::intersect::find_self_intersections(&mesh, 1);
        if let Some(&(t, u)) = hits.first() {
            let at = mesh.positions[mesh.triangles[t as usize][0] as usize];
            return Err(BranchError::Geometry(format!(
                "the {} region's surface meets itself near ({:.3}, {:.3}, {:.3}) (triangles {t} and {u}): the daughters overlap or a wall folds; give a larger angle, smaller iliac radii or a larger crotch radius",
                outer.region.name(),
                at.x,
                at.y,
                at.z
            )));
        }
    }
    Ok(())
}
