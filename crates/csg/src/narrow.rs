//! Steps 2 and 3: candidate pairs from the broad phase, and the exact narrow phase that turns
//! each pair of triangles (one of A, one of B) into symbolic intersection points and segments.
//!
//! A point where the two surfaces meet is named, not measured: by the pair (simplex of A,
//! simplex of B) whose relative interiors contain it, each simplex a vertex, an edge or a
//! triangle. Two points with the same name are the same point, so every pair of triangles that
//! finds a point (an edge of A crossing a triangle of B is found from both triangles of that
//! edge) finds the very same one, and the coordinates are computed once from the name alone.
//! The names only ever combine an edge with a triangle, two edges or anything with a vertex:
//! two triangles' interiors never meet in a single point.
//!
//! Every decision uses the exact predicates; which simplex contains a point is read off the
//! signs (zero means on an edge line or at a vertex), so touching configurations get exact names.

use crate::bvh::{Aabb, Bvh};
use crate::predicates::{line_side, orient3_value, snapped_sign};
use crate::prepare::{Prepared, TriGeom};
use glam::DVec3;
use rayon::prelude::*;

/// A simplex of one input, packed: kind in the top two bits, index below.
pub type Simp = u64;
pub const KIND_V: u64 = 0;
pub const KIND_E: u64 = 1;
pub const KIND_F: u64 = 2;
/// No simplex (a vertex of one input that does not lie on the other).
pub const NONE: Simp = u64::MAX;

pub fn sv(i: u32) -> Simp {
    i as u64
}
pub fn se(i: u32) -> Simp {
    (KIND_E << 62) | i as u64
}
pub fn sf(i: u32) -> Simp {
    (KIND_F << 62) | i as u64
}
pub fn kind(s: Simp) -> u64 {
    s >> 62
}
pub fn index(s: Simp) -> u32 {
    (s & ((1 << 62) - 1)) as u32
}

/// The name of an intersection point: (simplex of A, simplex of B).
pub type Key = (Simp, Simp);

/// What one pair of triangles contributes.
#[derive(Debug)]
pub struct PairOut {
    pub ta: u32,
    pub tb: u32,
    pub points: Vec<Key>,
    /// Segments to be kept as constraint edges in `ta`'s retriangulation.
    pub seg_a: Vec<[Key; 2]>,
    /// Segments to be kept as constraint edges in `tb`'s retriangulation.
    pub seg_b: Vec<[Key; 2]>,
    /// For coplanar triangles that overlap with positive area: 1 when their normals agree, -1
    /// when they are opposite; 0 otherwise.
    pub coplanar: i8,
}

/// All pairs (ta, tb) of intersecting or touching triangles, with what each contributes, in
/// ascending (ta, tb) order whatever the number of threads. `tol` is the snap distance (see
/// [`pair`]); boxes are widened by it so that pairs which touch only after snapping are found.
pub fn all_pairs(a: &Prepared, b: &Prepared, tol: f64) -> Vec<PairOut> {
    if a.tris.is_empty() || b.tris.is_empty() {
        return Vec::new();
    }
    let grow = DVec3::splat(tol);
    let bounds = |boxes: &[Aabb]| {
        let b = boxes.par_iter().copied().reduce(|| boxes[0], Aabb::union);
        Aabb { lo: b.lo - grow, hi: b.hi + grow }
    };
    // Only B's triangles within A's bounds can meet A: the tree is built over those alone.
    let abox = bounds(&a.boxes);
    let ids: Vec<u32> =
        (0..b.tris.len() as u32).into_par_iter().filter(|&t| b.boxes[t as usize].overlaps(&abox)).collect();
    let bvh = Bvh::build(&b.boxes, ids);
    let Some(total) = bvh.bounds() else {
        return Vec::new();
    };
    let per_a: Vec<Vec<PairOut>> = (0..a.tris.len() as u32)
        .into_par_iter()
        .map(|ta| {
            let mut cands = Vec::new();
            let bx = a.boxes[ta as usize];
            let q = Aabb { lo: bx.lo - grow, hi: bx.hi + grow };
            if q.overlaps(&total) {
                bvh.query(&b.boxes, &q, |tb| cands.push(tb));
            }
            cands.sort_unstable();
            let mut out = Vec::new();
            let mut seen: Vec<Key> = Vec::new();
            for tb in cands {
                match pair(&a.tris[ta as usize], ta, &b.tris[tb as usize], tb, tol) {
                    None => {}
                    Some(Contact::Full(p)) => out.push(p),
                    // A pair that meets in one point contributes only that point's name, so
                    // once per triangle of A is enough: the fans of two caps sharing a centre
                    // touch there in every pair of their triangles.
                    Some(Contact::Point(k)) if !seen.contains(&k) => {
                        seen.push(k);
                        out.push(PairOut {
                            ta,
                            tb,
                            points: vec![k],
                            seg_a: Vec::new(),
                            seg_b: Vec::new(),
                            coplanar: 0,
                        });
                    }
                    Some(Contact::Point(_)) => {}
                }
            }
            out
        })
        .collect();
    per_a.into_iter().flatten().collect()
}

/// What a pair of triangles has in common: one named point, or points and segments.
enum Contact {
    Point(Key),
    Full(PairOut),
}

/// Coplanar triangles with a corner at the same coordinates whose other corners lie strictly
/// outside one of the other's edge lines through that corner meet in that corner alone (the
/// line separates them). Decided with the very signs the general test would use to locate those
/// corners, so the two never disagree; it is the common case of two fans with one centre, which
/// would otherwise cost the full coplanar test for every pair of their triangles.
fn only_shared_corner(a: &TriGeom, b: &TriGeom, tol: f64) -> Option<Key> {
    for i in 0..3 {
        for j in 0..3 {
            if a.p[i] != b.p[j] {
                continue;
            }
            let c = a.p[i];
            let (a1, a2) = (a.p[(i + 1) % 3], a.p[(i + 2) % 3]);
            let (b1, b2) = (b.p[(j + 1) % 3], b.p[(j + 2) % 3]);
            // The interior of a is on side `a.ccw` of its edges c -> a1 and a2 -> c.
            let outside_a =
                |x0: DVec3, x1: DVec3| [b1, b2].iter().all(|&x| line_side(x0, x1, x, a.axis, tol) == -a.ccw);
            let outside_b =
                |x0: DVec3, x1: DVec3| [a1, a2].iter().all(|&x| line_side(x0, x1, x, b.axis, tol) == -b.ccw);
            if outside_a(c, a1) || outside_a(a2, c) || outside_b(c, b1) || outside_b(b2, c) {
                return Some((sv(a.v[i]), sv(b.v[j])));
            }
            return None;
        }
    }
    None
}

fn one_side(s: [i8; 3]) -> bool {
    (s[0] > 0 && s[1] > 0 && s[2] > 0) || (s[0] < 0 && s[1] < 0 && s[2] < 0)
}

/// The simplex of triangle `t` (index `ti`) containing a point, from the three signs of the point
/// against its edge lines (`s[i]` for the edge from corner i to corner i + 1): `None` when the
/// signs are mixed (outside), the face when none is zero, an edge when one is, and the corner
/// shared by the two edges when two are.
fn locate_from_signs(s: [i8; 3], t: &TriGeom, ti: u32) -> Option<Simp> {
    if s.contains(&1) && s.contains(&-1) {
        return None;
    }
    match (s[0] == 0, s[1] == 0, s[2] == 0) {
        (false, false, false) => Some(sf(ti)),
        (true, false, false) => Some(se(t.e[0])),
        (false, true, false) => Some(se(t.e[1])),
        (false, false, true) => Some(se(t.e[2])),
        (true, true, false) => Some(sv(t.v[1])),
        (false, true, true) => Some(sv(t.v[2])),
        (true, false, true) => Some(sv(t.v[0])),
        // All three zero only for a triangle narrower than the snap distance everywhere, which
        // has no interior to speak of; the point is left to the neighbouring triangles.
        (true, true, true) => None,
    }
}

/// Where the segment `p q`, which crosses the plane of `t` at one interior point (its ends lie
/// beyond the snap distance on either side), meets `t`: the signs of the line's Plücker products
/// with the three edges, each snapped to zero when the crossing point lies within `tol` of that
/// edge's line. The product is `orient3(p, q, tk, tm)`, which equals
/// `((tk - x) x (tm - x)) . (q - p)` for the crossing point x, that is |tm - tk| times the
/// distance of x from the edge line times the component of `q - p` along the unit normal; the
/// threshold is that with the distance replaced by `tol`. The ends are put in a canonical order
/// first, so both triangles of an edge of the other input decide alike.
fn crossing(p: DVec3, q: DVec3, t: &TriGeom, ti: u32, tol: f64) -> Option<Simp> {
    let (p, q) = if (p.x, p.y, p.z) <= (q.x, q.y, q.z) { (p, q) } else { (q, p) };
    let d = q - p;
    let along = (d.dot(t.n) / t.n.length()).abs();
    let s = [0, 1, 2].map(|k| {
        let (tk, tm) = (t.p[k], t.p[(k + 1) % 3]);
        let (u, w) = (tk - p, tm - p);
        let fast = -d.cross(u).dot(w);
        let err = 1e-14 * d.abs().max_element() * u.abs().max_element() * w.abs().max_element();
        snapped_sign(fast, err, tol * (tm - tk).length() * along, || orient3_value(p, q, tk, tm))
    });
    locate_from_signs(s, t, ti)
}

/// Where point `x`, lying in the plane of `t` within the snap distance, lies in `t`, in `t`'s
/// projection, with the edge lines widened by `tol` (see `line_side`).
fn locate_2d(x: DVec3, t: &TriGeom, ti: u32, tol: f64) -> Option<Simp> {
    let s = [0, 1, 2].map(|k| line_side(t.p[k], t.p[(k + 1) % 3], x, t.axis, tol));
    locate_from_signs(s, t, ti)
}

/// Whether segments `p1 p2` and `q1 q2`, lying in one plane, cross at a point interior to both
/// (not within `tol` of either's line at the other's ends). The p's are compared with the line of
/// the q's in projection `axis_p`, the q's with the line of the p's in `axis_q`: the axes of the
/// triangles the ends are located in, so these signs are the ones the locations used.
fn edges_cross(p1: DVec3, p2: DVec3, q1: DVec3, q2: DVec3, axis_p: usize, axis_q: usize, tol: f64) -> bool {
    let d1 = line_side(q1, q2, p1, axis_p, tol);
    let d2 = line_side(q1, q2, p2, axis_p, tol);
    if d1 * d2 >= 0 {
        return false;
    }
    let d3 = line_side(p1, p2, q1, axis_q, tol);
    let d4 = line_side(p1, p2, q2, axis_q, tol);
    d3 * d4 < 0
}

/// One candidate pair. Every sign is exact except that it is zero when the point concerned lies
/// within `tol` (the snap distance, `Tolerances::boolean_snap` times the inputs' size) of the plane, line
/// or point it is compared with. That is what makes faces which coincide only up to rounding
/// (copies rotated or translated together) coincide for the boolean: a vertex of one input that
/// rounding put 1e-16 off a face of the other is on it, two faces whose corners are all on each
/// other's planes are coplanar and decided in 2D, and an edge lying in the other triangle's plane
/// meets it where it crosses its edges in that plane, not where a nearly parallel Plücker product
/// says. Outside the snap band every sign is the exact one.
fn pair(a: &TriGeom, ta: u32, b: &TriGeom, tb: u32, tol: f64) -> Option<Contact> {
    let sb = b.p.map(|q| a.side(q, tol));
    if one_side(sb) {
        return None;
    }
    let sa = a.p.map(|q| b.side(q, tol));
    if one_side(sa) {
        return None;
    }
    let mut out = PairOut { ta, tb, points: Vec::new(), seg_a: Vec::new(), seg_b: Vec::new(), coplanar: 0 };
    if sb == [0; 3] && sa == [0; 3] {
        if let Some(k) = only_shared_corner(a, b, tol) {
            return Some(Contact::Point(k));
        }
        coplanar(a, ta, b, tb, tol, &mut out);
        return (!out.points.is_empty()).then_some(Contact::Full(out));
    }
    // The edge (if any) of one triangle that lies in the other's plane: the common part is then
    // where that edge meets the other triangle, found in the other's plane.
    let edge_in_plane = |s: [i8; 3]| (0..3).find(|&k| s[k] == 0 && s[(k + 1) % 3] == 0 && s[(k + 2) % 3] != 0);
    let a_edge_in_b = edge_in_plane(sa);
    let b_edge_in_a = edge_in_plane(sb);
    // The triangles' common part lies on the line where their planes meet and is a segment or a
    // point. Its ends lie on the boundary of one triangle and in the other, so they are among the
    // points collected here: each edge of one triangle that crosses the other's plane, at the
    // simplex of the other where it crosses, and each vertex lying on the other's plane, where it
    // lies in the other. Every point found lies in both triangles, and away from the ends the
    // common segment meets neither boundary (a segment through a convex triangle touches its
    // boundary only at its ends, unless it runs along an edge, and then it only reaches vertices
    // or crossings at its ends too), so at most two distinct names come out.
    let mut pts: Vec<Key> = Vec::with_capacity(4);
    for k in 0..3 {
        let m = (k + 1) % 3;
        if sa[k] * sa[m] < 0 && b_edge_in_a.is_none() {
            if let Some(s) = crossing(a.p[k], a.p[m], b, tb, tol) {
                pts.push((se(a.e[k]), s));
            }
        }
        if sa[k] == 0 {
            if let Some(s) = locate_2d(a.p[k], b, tb, tol) {
                pts.push((sv(a.v[k]), s));
            }
        }
        if sb[k] * sb[m] < 0 && a_edge_in_b.is_none() {
            if let Some(s) = crossing(b.p[k], b.p[m], a, ta, tol) {
                pts.push((s, se(b.e[k])));
            }
        }
        if sb[k] == 0 {
            if let Some(s) = locate_2d(b.p[k], a, ta, tol) {
                pts.push((s, sv(b.v[k])));
            }
        }
    }
    // An edge of B in A's plane: the edges of A crossing B's plane cross it on that edge's
    // line, so whether they meet B is whether they cross that edge, decided in A's plane (and
    // the other way round).
    if let Some(l) = b_edge_in_a {
        let (q1, q2) = (b.p[l], b.p[(l + 1) % 3]);
        for k in 0..3 {
            if edges_cross(a.p[k], a.p[(k + 1) % 3], q1, q2, a.axis, a.axis, tol) {
                pts.push((se(a.e[k]), se(b.e[l])));
            }
        }
    }
    if let Some(k) = a_edge_in_b {
        let (p1, p2) = (a.p[k], a.p[(k + 1) % 3]);
        for l in 0..3 {
            if edges_cross(p1, p2, b.p[l], b.p[(l + 1) % 3], b.axis, b.axis, tol) {
                pts.push((se(a.e[k]), se(b.e[l])));
            }
        }
    }
    pts.sort_unstable();
    pts.dedup();
    match pts.len() {
        0 => return None,
        1 => return Some(Contact::Point(pts[0])),
        2 => {
            out.seg_a.push([pts[0], pts[1]]);
            out.seg_b.push([pts[0], pts[1]]);
        }
        // Impossible by the argument above; kept loud in debug builds, and in release the
        // points are still inserted so the meshes stay conforming.
        _ => debug_assert!(false, "{} intersection points for a non-coplanar pair {ta} {tb}: {pts:?}", pts.len()),
    }
    out.points = pts;
    Some(Contact::Full(out))
}

/// Coplanar triangles (every corner of each within the snap distance of the other's plane):
/// their common part is a convex polygon whose corners are vertices of one lying in the other
/// and proper crossings of an edge of one with an edge of the other. The pieces of B's edges
/// inside `ta` become constraints of `ta`, and A's edges inside `tb` of `tb`. A point of one is
/// located in the other in the other's projection, as the non-coplanar pairs do, so every pair
/// that locates a point decides alike.
fn coplanar(a: &TriGeom, ta: u32, b: &TriGeom, tb: u32, tol: f64, out: &mut PairOut) {
    let mut pts: Vec<Key> = Vec::with_capacity(6);
    for k in 0..3 {
        if let Some(s) = locate_2d(a.p[k], b, tb, tol) {
            pts.push((sv(a.v[k]), s));
        }
        if let Some(s) = locate_2d(b.p[k], a, ta, tol) {
            pts.push((s, sv(b.v[k])));
        }
    }
    for k in 0..3 {
        let (p1, p2) = (a.p[k], a.p[(k + 1) % 3]);
        for l in 0..3 {
            let (q1, q2) = (b.p[l], b.p[(l + 1) % 3]);
            if edges_cross(p1, p2, q1, q2, b.axis, a.axis, tol) {
                pts.push((se(a.e[k]), se(b.e[l])));
            }
        }
    }
    pts.sort_unstable();
    pts.dedup();
    if pts.len() >= 3 {
        // Three distinct points of a convex polygon of two triangles' common part span positive
        // area (they cannot be collinear: collinear common parts have at most two corners).
        // The normals of (nearly) coplanar triangles are (nearly) parallel or opposite.
        out.coplanar = if a.n.dot(b.n) > 0.0 { 1 } else { -1 };
    }
    // Each edge of one triangle meets the other (a convex set) in a segment whose ends are among
    // the points: those whose simplex on that side is the edge or one of its end vertices.
    let on_edge = |s: Simp, t: &TriGeom, k: usize| s == se(t.e[k]) || s == sv(t.v[k]) || s == sv(t.v[(k + 1) % 3]);
    for l in 0..3 {
        let m: Vec<Key> = pts.iter().copied().filter(|p| on_edge(p.1, b, l)).collect();
        if m.len() == 2 {
            out.seg_a.push([m[0], m[1]]);
        }
    }
    for k in 0..3 {
        let m: Vec<Key> = pts.iter().copied().filter(|p| on_edge(p.0, a, k)).collect();
        if m.len() == 2 {
            out.seg_b.push([m[0], m[1]]);
        }
    }
    out.points = pts;
}
