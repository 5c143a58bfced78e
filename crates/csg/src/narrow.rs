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

use crate::bvh::Bvh;
use crate::predicates::{orient2, orient3};
use crate::prepare::{Prepared, TriGeom};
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
/// ascending (ta, tb) order whatever the number of threads.
pub fn all_pairs(a: &Prepared, b: &Prepared) -> Vec<PairOut> {
    if a.tris.is_empty() || b.tris.is_empty() {
        return Vec::new();
    }
    let bvh = Bvh::build(&b.boxes);
    let total = bvh.bounds().unwrap();
    (0..a.tris.len() as u32)
        .into_par_iter()
        .flat_map_iter(|ta| {
            let mut cands = Vec::new();
            if a.boxes[ta as usize].overlaps(&total) {
                bvh.query(&b.boxes, &a.boxes[ta as usize], |tb| cands.push(tb));
            }
            cands.sort_unstable();
            cands.into_iter().filter_map(move |tb| pair(&a.tris[ta as usize], ta, &b.tris[tb as usize], tb))
        })
        .collect()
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
        // All three zero only for a zero-area triangle, which validation rejects.
        (true, true, true) => None,
    }
}

/// Where the segment `p q`, which crosses the plane of `t` at one interior point, meets `t`:
/// the signs of the line's Plücker products with the three edges (zero exactly when the
/// crossing lies on that edge's line).
fn crossing(p: glam::DVec3, q: glam::DVec3, t: &TriGeom, ti: u32) -> Option<Simp> {
    let s = [orient3(p, q, t.p[0], t.p[1]), orient3(p, q, t.p[1], t.p[2]), orient3(p, q, t.p[2], t.p[0])];
    locate_from_signs(s, t, ti)
}

/// Where point `x`, coplanar with `t`, lies in `t`, in a projection (`axis`) that is one-to-one
/// on their plane.
fn locate_2d(x: glam::DVec3, t: &TriGeom, ti: u32, axis: usize) -> Option<Simp> {
    let s = [orient2(t.p[0], t.p[1], x, axis), orient2(t.p[1], t.p[2], x, axis), orient2(t.p[2], t.p[0], x, axis)];
    locate_from_signs(s, t, ti)
}

fn pair(a: &TriGeom, ta: u32, b: &TriGeom, tb: u32) -> Option<PairOut> {
    let sb = b.p.map(|q| a.side(q));
    if one_side(sb) {
        return None;
    }
    let mut out = PairOut { ta, tb, points: Vec::new(), seg_a: Vec::new(), seg_b: Vec::new(), coplanar: 0 };
    if sb == [0; 3] {
        coplanar(a, ta, b, tb, &mut out);
        return (!out.points.is_empty()).then_some(out);
    }
    let sa = a.p.map(|q| b.side(q));
    if one_side(sa) {
        return None;
    }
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
        if sa[k] * sa[m] < 0 {
            if let Some(s) = crossing(a.p[k], a.p[m], b, tb) {
                pts.push((se(a.e[k]), s));
            }
        }
        if sa[k] == 0 {
            if let Some(s) = locate_2d(a.p[k], b, tb, b.axis) {
                pts.push((sv(a.v[k]), s));
            }
        }
        if sb[k] * sb[m] < 0 {
            if let Some(s) = crossing(b.p[k], b.p[m], a, ta) {
                pts.push((s, se(b.e[k])));
            }
        }
        if sb[k] == 0 {
            if let Some(s) = locate_2d(b.p[k], a, ta, a.axis) {
                pts.push((s, sv(b.v[k])));
            }
        }
    }
    pts.sort_unstable();
    pts.dedup();
    match pts.len() {
        0 => return None,
        1 => {}
        2 => {
            out.seg_a.push([pts[0], pts[1]]);
            out.seg_b.push([pts[0], pts[1]]);
        }
        // Impossible by the argument above; kept loud in debug builds, and in release the
        // points are still inserted so the meshes stay conforming.
        _ => debug_assert!(false, "{} intersection points for a non-coplanar pair {ta} {tb}: {pts:?}", pts.len()),
    }
    out.points = pts;
    Some(out)
}

/// Coplanar triangles: their common part is a convex polygon whose corners are vertices of one
/// lying in the other and proper crossings of an edge of one with an edge of the other. The
/// pieces of B's edges inside `ta` become constraints of `ta`, and A's edges inside `tb` of `tb`.
fn coplanar(a: &TriGeom, ta: u32, b: &TriGeom, tb: u32, out: &mut PairOut) {
    // Dropping `a`'s axis keeps `a` non-degenerate, hence is one-to-one on the common plane and
    // keeps `b` non-degenerate too.
    let axis = a.axis;
    let mut pts: Vec<Key> = Vec::with_capacity(6);
    for k in 0..3 {
        if let Some(s) = locate_2d(a.p[k], b, tb, axis) {
            pts.push((sv(a.v[k]), s));
        }
        if let Some(s) = locate_2d(b.p[k], a, ta, axis) {
            pts.push((s, sv(b.v[k])));
        }
    }
    for k in 0..3 {
        let (p1, p2) = (a.p[k], a.p[(k + 1) % 3]);
        for l in 0..3 {
            let (q1, q2) = (b.p[l], b.p[(l + 1) % 3]);
            let d1 = orient2(q1, q2, p1, axis);
            let d2 = orient2(q1, q2, p2, axis);
            if d1 * d2 >= 0 {
                continue;
            }
            let d3 = orient2(p1, p2, q1, axis);
            let d4 = orient2(p1, p2, q2, axis);
            if d3 * d4 < 0 {
                pts.push((se(a.e[k]), se(b.e[l])));
            }
        }
    }
    pts.sort_unstable();
    pts.dedup();
    if pts.len() >= 3 {
        // Three distinct points of a convex polygon of two triangles' common part span positive
        // area (they cannot be collinear: collinear common parts have at most two corners).
        let same = orient2(a.p[0], a.p[1], a.p[2], axis) == orient2(b.p[0], b.p[1], b.p[2], axis);
        out.coplanar = if same { 1 } else { -1 };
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
