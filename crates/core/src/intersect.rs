//! Self-intersection detection (see [`find_self_intersections`]).
//!
//! The search has two phases. The broad phase puts the triangles' axis-aligned bounding boxes
//! into a bounding-volume hierarchy (median split on the longest axis) and descends it against
//! itself, so the cost is O(n log n) plus the number of overlapping box pairs. The narrow phase
//! decides each candidate pair exactly: every geometric decision is the sign of `robust::orient3d`
//! or `robust::orient2d`, or a comparison of input coordinates, so there is no tolerance anywhere
//! and touching configurations (a vertex on a face, an edge on an edge) are decided correctly.
//! All those signs are taken in the one section "Exact predicates" below and nowhere else.
//!
//! The exact predicates are exact for any finite input whose products do not overflow or
//! underflow, which for coordinates in millimetres (|x| between 1e-100 and 1e100) is always so.
//!
//! Topology matters as well as geometry: two triangles of a mesh that share a vertex index
//! always meet at that vertex, and two that share an edge always meet along it. Those contacts
//! are the mesh's own structure, not intersections, so the narrow phase asks, for such pairs,
//! whether the triangles meet anywhere *else* (see the private `pair_intersects`).

use crate::bounds::Aabb;
use crate::mesh::TriMesh;
use glam::DVec3;
use robust::{Coord, Coord3D};

/// Pairs (i, j), i < j, of triangles that intersect other than along what they share
/// topologically (a common vertex index or a common edge). Sorted ascending, at most `limit`
/// pairs returned: the `limit` smallest pairs in that order. (The whole mesh is searched whatever
/// `limit` is; it bounds the size of the answer, not the work.)
///
/// Triangles are closed point sets: touching counts. Two triangles with distinct vertex indices
/// meet if they touch anywhere, even where their vertices have coincident positions. Two that
/// share one vertex index intersect if they meet anywhere other than that vertex; two that share
/// an edge intersect only if they fold onto each other (coplanar, on the same side of the edge).
/// Two triangles with the same three indices coincide and are reported.
///
/// Triangles that repeat a vertex index are skipped: they have no area and
/// [`crate::check_closed_oriented`] reports them as `RepeatedVertex`. Zero-area triangles with
/// three distinct indices are compared as the segments they are; for those that share a vertex
/// with their neighbour the answer is conservative (a pair may be reported where a degenerate
/// triangle only folds through the shared vertex), which is acceptable because the closedness
/// check rejects zero-area triangles anyway.
///
/// # Panics
/// If a triangle refers to a vertex index outside `mesh.positions` (the closedness check reports
/// that as `IndexOutOfRange`; run it first).
pub fn find_self_intersections(mesh: &TriMesh, limit: usize) -> Vec<(u32, u32)> {
    if limit == 0 || mesh.triangles.len() < 2 {
        return Vec::new();
    }
    let pos = &mesh.positions;
    let tris = &mesh.triangles;
    let geometry: Vec<Tri> =
        tris.iter().map(|t| Tri::new([pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]])).collect();
    let boxes: Vec<Aabb> = geometry.iter().map(|g| g.bounds).collect();
    let bvh = Bvh::build(&boxes);

    // The traversal meets the candidate pairs in tree order, not index order, so the findings
    // are sorted at the end and cut to `limit` there: that returns the `limit` smallest pairs
    // whatever the tree looks like. Findings are few on any mesh worth checking, so keeping
    // them all until then costs little.
    let mut found = Vec::new();
    bvh.for_each_overlapping_pair(&boxes, |i, j| {
        let (s, t) = (&tris[i as usize], &tris[j as usize]);
        if !repeats_index(s) && !repeats_index(t) && pair_intersects(s, &geometry[i as usize], t, &geometry[j as usize])
        {
            found.push((i, j));
        }
    });
    found.sort_unstable();
    found.truncate(limit);
    found
}

fn repeats_index(t: &[u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[2] == t[0]
}

// ---------------------------------------------------------------------------------------------
// Broad phase: a bounding-volume hierarchy over triangle boxes.
// ---------------------------------------------------------------------------------------------

/// Leaves hold at most this many triangles: small enough that a leaf rarely holds a box the
/// query misses, large enough that the tree stays shallow and cache friendly.
const LEAF_SIZE: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// For a leaf, the range `order[first..first + count]`; for an inner node `count == 0`,
    /// the left child is the next node and `first` is the index of the right child.
    first: u32,
    count: u32,
}

struct Bvh {
    nodes: Vec<Node>,
    /// Triangle indices, permuted so that every leaf's triangles are contiguous.
    order: Vec<u32>,
}

impl Bvh {
    fn build(boxes: &[Aabb]) -> Bvh {
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 1);
        // Twice the centre, lo + hi, orders the boxes just as the centre does without a division.
        let centres: Vec<DVec3> = boxes.iter().map(|b| b.lo + b.hi).collect();
        if !boxes.is_empty() {
            Self::build_node(boxes, &centres, &mut order, 0, &mut nodes);
        }
        Bvh { nodes, order }
    }

    /// Builds the subtree over `order[..]` (which starts at `offset` in the full order) and
    /// returns its node index. The split is at the median of the box centres along the longest
    /// axis of the centres' extent; ties are broken by triangle index so the tree depends only on
    /// the input. (The result of the search does not depend on the tree anyway, since the pairs
    /// are sorted, but a deterministic tree keeps the running time reproducible too.)
    fn build_node(boxes: &[Aabb], centres: &[DVec3], order: &mut [u32], offset: usize, nodes: &mut Vec<Node>) -> usize {
        let bounds = order.iter().map(|&t| boxes[t as usize]).reduce(Aabb::union).unwrap();
        let me = nodes.len();
        nodes.push(Node { bounds, first: offset as u32, count: order.len() as u32 });
        if order.len() <= LEAF_SIZE {
            return me;
        }
        let centre2 = |t: u32| centres[t as usize];
        let (clo, chi) =
            order.iter().fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), &t| {
                (lo.min(centre2(t)), hi.max(centre2(t)))
            });
        let extent = chi - clo;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&a, &b| centre2(a)[axis].total_cmp(&centre2(b)[axis]).then(a.cmp(&b)));
        let (left, right) = order.split_at_mut(mid);
        Self::build_node(boxes, centres, left, offset, nodes);
        let right_index = Self::build_node(boxes, centres, right, offset + mid, nodes);
        nodes[me].first = right_index as u32;
        nodes[me].count = 0;
        me
    }

    /// Calls `f(i, j)`, i < j, once for every pair of distinct triangles whose boxes overlap.
    ///
    /// This is the simultaneous descent of the tree against itself: a node is paired with
    /// itself (pairs inside it) and its two children are paired with each other (pairs across
    /// them); a pair of distinct nodes whose boxes are apart is dropped whole, otherwise the
    /// larger is split. Every unordered pair of triangles lies in exactly one pair of leaves
    /// reached this way, so no pair is reported twice, and each overlapping region of the mesh
    /// is visited once rather than once per triangle from the root.
    fn for_each_overlapping_pair(&self, boxes: &[Aabb], mut f: impl FnMut(u32, u32)) {
        if self.nodes.is_empty() {
            return;
        }
        let leaf = |n: &Node| &self.order[n.first as usize..(n.first + n.count) as usize];
        let mut stack = vec![(0usize, 0usize)];
        while let Some((x, y)) = stack.pop() {
            let (nx, ny) = (&self.nodes[x], &self.nodes[y]);
            if x == y {
                if nx.count == 0 {
                    let (l, r) = (x + 1, nx.first as usize);
                    stack.extend([(l, r), (r, r), (l, l)]);
                } else {
                    let ts = leaf(nx);
                    for (k, &i) in ts.iter().enumerate() {
                        for &j in &ts[k + 1..] {
                            if boxes[i as usize].overlaps(&boxes[j as usize]) {
                                f(i.min(j), i.max(j));
                            }
                        }
                    }
                }
                continue;
            }
            if !nx.bounds.overlaps(&ny.bounds) {
                continue;
            }
            match (nx.count == 0, ny.count == 0) {
                (false, false) => {
                    for &i in leaf(nx) {
                        for &j in leaf(ny) {
                            if boxes[i as usize].overlaps(&boxes[j as usize]) {
                                f(i.min(j), i.max(j));
                            }
                        }
                    }
                }
                // Split the inner node, or of two inner nodes the one with the larger box, so
                // the two sides of each test stay of similar size.
                (true, false) => stack.extend([(x + 1, y), (nx.first as usize, y)]),
                (false, true) => stack.extend([(x, y + 1), (x, ny.first as usize)]),
                (true, true) => {
                    if nx.bounds.extent_sum() >= ny.bounds.extent_sum() {
                        stack.extend([(x + 1, y), (nx.first as usize, y)]);
                    } else {
                        stack.extend([(x, y + 1), (x, ny.first as usize)]);
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Narrow phase: topology first, then exact geometry.
// ---------------------------------------------------------------------------------------------

/// A triangle's corner positions and the coordinate axis to drop to see it non-degenerate in
/// 2D (`None` when it has zero area). Computed once per triangle, not once per pair.
#[derive(Clone, Copy, Debug)]
struct Tri {
    p: [DVec3; 3],
    axis: Option<usize>,
    bounds: Aabb,
}

impl Tri {
    fn new(p: [DVec3; 3]) -> Tri {
        Tri { p, axis: projection_axis(p[0], p[1], p[2]), bounds: Aabb::of(&p) }
    }
}

/// Whether triangles `s` and `t` (vertex indices, with geometry `a` and `b`) intersect other than
/// along what they share topologically. Neither triangle repeats an index.
fn pair_intersects(s: &[u32; 3], a: &Tri, t: &[u32; 3], b: &Tri) -> bool {
    // shared[k] = Some(l) when s[k] == t[l].
    let mut shared = [None; 3];
    for k in 0..3 {
        shared[k] = (0..3).find(|&l| s[k] == t[l]);
    }
    match shared.iter().filter(|x| x.is_some()).count() {
        0 => triangles_intersect(a, b),
        1 => {
            // The triangles share vertex v. Each is star-shaped from v: every ray from v that
            // enters a triangle leaves it through the edge opposite v. So if the triangles share
            // a point x other than v, follow the ray from v through x; it stays in both
            // triangles until the first of the two opposite edges, and that exit point lies on
            // an opposite edge and in the other triangle. Conversely such a point is not v (v is
            // not on its own opposite edge). Hence: they meet elsewhere exactly when the edge
            // opposite v in one triangle meets the other triangle. This holds whether or not the
            // triangles are coplanar. (For a zero-area triangle v may lie on its opposite edge,
            // which makes the answer conservative, as documented on the public function.)
            let k = shared.iter().position(|x| x.is_some()).unwrap();
            let l = shared[k].unwrap();
            // Rotate both so the shared vertex comes first; rotation keeps orientations.
            let a = Tri { p: [a.p[k], a.p[(k + 1) % 3], a.p[(k + 2) % 3]], ..*a };
            let b = Tri { p: [b.p[l], b.p[(l + 1) % 3], b.p[(l + 2) % 3]], ..*b };
            // Exact box comparisons settle most neighbours in a regular mesh without a single
            // orientation: the edge opposite the shared vertex is usually far from the other
            // triangle (in a grid of quads it sits a whole row away).
            if !Aabb::of(&a.p[1..]).overlaps(&b.bounds) && !Aabb::of(&b.p[1..]).overlaps(&a.bounds) {
                return false;
            }
            if a.axis.is_none() || b.axis.is_none() {
                return segment_meets_triangle(a.p[1], a.p[2], &b.p) || segment_meets_triangle(b.p[1], b.p[2], &a.p);
            }
            meet_away_from_shared_vertex(&a, &b)
        }
        2 => {
            // The triangles share edge (u, w). If they are not coplanar their planes meet in the
            // line through u and w, and each triangle meets that line only along the edge, so
            // the edge is all they share. If they are coplanar they overlap beyond the edge
            // exactly when their third vertices lie strictly on the same side of it.
            let k = shared.iter().position(|x| x.is_none()).unwrap();
            let (u, w) = (a.p[(k + 1) % 3], a.p[(k + 2) % 3]);
            let l = (0..3).find(|&l| !s.contains(&t[l])).unwrap();
            folds_onto(u, w, a.p[k], b.p[l], a.axis.or(b.axis))
        }
        // The same three vertices: the triangles coincide, a duplicated face.
        _ => true,
    }
}

/// Whether two closed triangles share a point.
///
/// Two closed convex sets that meet share an extreme point of their intersection, and every
/// extreme point of the intersection of two triangles lies on an edge of one of them and in the
/// other (in the non-coplanar case the intersection is a segment of the planes' common line whose
/// ends are where that line leaves a triangle, through an edge; in the coplanar case the
/// intersection is a convex polygon bounded by pieces of the two triangles' edges). So the
/// triangles meet exactly when one of the six edges meets the other triangle.
///
/// The code below is that statement with the work shared out: each vertex's side of the other
/// triangle's plane is computed once, not once per edge. This matters because sweeps produce
/// many exactly coplanar quadruples (the four corners of every quad of a straight tube), and an
/// orientation that is exactly zero is the one case in which the adaptive predicate must run to
/// its last, exact stage, about ten times the cost of an easy sign.
fn triangles_intersect(a: &Tri, b: &Tri) -> bool {
    if !a.bounds.overlaps(&b.bounds) {
        return false;
    }
    if let Some(answer) = meet_in_flat_box_overlap(a, b) {
        return answer;
    }
    let (Some(xa), Some(xb)) = (a.axis, b.axis) else {
        return triangles_intersect_general(&a.p, &b.p);
    };
    let side_b = b.p.map(|q| orient3(a.p[0], a.p[1], a.p[2], q));
    if strictly_one_side(side_b) {
        return false;
    }
    if side_b == [0; 3] {
        return coplanar_triangles_meet(&a.p, &b.p, xa);
    }
    if let Some(answer) = touching_plane(&b.p, side_b, &a.p, xa) {
        return answer;
    }
    let side_a = a.p.map(|q| orient3(b.p[0], b.p[1], b.p[2], q));
    if strictly_one_side(side_a) {
        return false;
    }
    if let Some(answer) = touching_plane(&a.p, side_a, &b.p, xb) {
        return answer;
    }
    // Both triangles cross the other's plane, so the general edge tests decide.
    (0..3).any(|k| {
        let m = (k + 1) % 3;
        segment_meets_plane_triangle(a.p[k], a.p[m], side_a[k], side_a[m], &b.p, xb)
    }) || (0..3).any(|k| {
        let m = (k + 1) % 3;
        segment_meets_plane_triangle(b.p[k], b.p[m], side_b[k], side_b[m], &a.p, xa)
    })
}

/// Overlapping boxes whose common part is flat along some axis k (one box ends exactly where the
/// other begins, at x_k = c): every common point of the triangles lies in the plane x_k = c, and
/// since c is the extreme value of x_k for each triangle, each meets that plane in the convex
/// hull of its vertices that lie on it (a vertex, an edge or the whole triangle). Those hulls lie
/// in the plane, where dropping axis k is one-to-one, so the question is settled in 2D with
/// coordinate comparisons and `orient2d` alone. Grids of quads with rows in exactly parallel
/// planes (the straight parts of a sweep) make this the common case for neighbours that share no
/// vertex. `None` when the overlap is not flat.
fn meet_in_flat_box_overlap(a: &Tri, b: &Tri) -> Option<bool> {
    let (ab, bb) = (&a.bounds, &b.bounds);
    let axis = (0..3).find(|&k| ab.hi[k] == bb.lo[k] || bb.hi[k] == ab.lo[k])?;
    let c = if ab.hi[axis] == bb.lo[axis] { ab.hi[axis] } else { ab.lo[axis] };
    let on = |t: &Tri| {
        let mut pts = [DVec3::ZERO; 3];
        let mut n = 0;
        for p in t.p {
            if p[axis] == c {
                pts[n] = p;
                n += 1;
            }
        }
        (pts, n)
    };
    let ((pa, na), (pb, nb)) = (on(a), on(b));
    Some(hulls_meet_2d(&pa[..na], &pb[..nb], axis))
}

/// Whether the convex hulls of `p` and `q` (1 to 3 points each, coplanar, with `axis` one-to-one
/// on their plane) meet. Either the boundaries meet, which the edge pairs decide (a single point
/// is an edge of zero length, and the edges of three collinear points cover their hull), or one
/// hull lies inside the other, which is only possible inside a non-degenerate triangle and is
/// decided by one vertex of the other hull.
fn hulls_meet_2d(p: &[DVec3], q: &[DVec3], axis: usize) -> bool {
    let edges = |h: &[DVec3]| -> ([(DVec3, DVec3); 3], usize) {
        match h.len() {
            1 => ([(h[0], h[0]); 3], 1),
            2 => ([(h[0], h[1]); 3], 1),
            _ => ([(h[0], h[1]), (h[1], h[2]), (h[2], h[0])], 3),
        }
    };
    let ((ep, np), (eq, nq)) = (edges(p), edges(q));
    let boundaries_meet =
        ep[..np].iter().any(|&(p1, p2)| eq[..nq].iter().any(|&(q1, q2)| segments_meet_2d(p1, p2, q1, q2, axis)));
    let inside = |h: &[DVec3], x: DVec3| {
        h.len() == 3 && orient2(h[0], h[1], h[2], axis) != 0 && in_triangle_2d(x, h[0], h[1], h[2], axis)
    };
    boundaries_meet || inside(q, p[0]) || inside(p, q[0])
}

/// Non-degenerate triangles `a` and `b` whose first vertex is the same vertex v: whether they
/// meet anywhere other than v, that is (see [`pair_intersects`]) whether the edge opposite v in
/// one meets the other.
fn meet_away_from_shared_vertex(a: &Tri, b: &Tri) -> bool {
    let (xa, xb) = (a.axis.unwrap(), b.axis.unwrap());
    let [v, a1, a2] = a.p;
    let [_, b1, b2] = b.p;
    // v is on both planes, so these two signs place all of b relative to a's plane.
    let (sb1, sb2) = (orient3(v, a1, a2, b1), orient3(v, a1, a2, b2));
    if sb1 * sb2 > 0 {
        // b apart from v lies strictly on one side of a's plane.
        return false;
    }
    if sb1 == 0 && sb2 == 0 {
        // Coplanar: dropping a's axis is one-to-one on the common plane.
        return segment_meets_triangle_2d(a1, a2, v, b1, b2, xa) || segment_meets_triangle_2d(b1, b2, v, a1, a2, xa);
    }
    // One of b1, b2 on a's plane and the other strictly off it: b meets that plane only in its
    // edge from v to that vertex, so the question is whether that edge enters a's corner at v.
    if sb1 == 0 || sb2 == 0 {
        return in_corner_2d(v, a1, a2, if sb1 == 0 { b1 } else { b2 }, xa);
    }
    let (sa1, sa2) = (orient3(v, b1, b2, a1), orient3(v, b1, b2, a2));
    if sa1 * sa2 > 0 {
        return false;
    }
    if sa1 == 0 || sa2 == 0 {
        return in_corner_2d(v, b1, b2, if sa1 == 0 { a1 } else { a2 }, xb);
    }
    // Each crosses the other's plane: the planes' common line leaves v into both triangles or
    // into only one, which the edge-against-triangle tests decide.
    segment_meets_plane_triangle(a1, a2, sa1, sa2, &b.p, xb) || segment_meets_plane_triangle(b1, b2, sb1, sb2, &a.p, xa)
}

/// Coplanar non-degenerate triangles, `axis` keeping `a` non-degenerate: whether they meet. If no
/// edge of one meets an edge of the other, the boundaries are disjoint and the triangles either
/// are apart or one lies inside the other, which one vertex of each then decides.
fn coplanar_triangles_meet(a: &[DVec3; 3], b: &[DVec3; 3], axis: usize) -> bool {
    (0..3).any(|k| (0..3).any(|l| segments_meet_2d(a[k], a[(k + 1) % 3], b[l], b[(l + 1) % 3], axis)))
        || in_triangle_2d(a[0], b[0], b[1], b[2], axis)
        || in_triangle_2d(b[0], a[0], a[1], a[2], axis)
}

/// The definition of [`triangles_intersect`] taken literally, for triangles of which at least one
/// may have zero area: the six edges against the other triangle.
fn triangles_intersect_general(a: &[DVec3; 3], b: &[DVec3; 3]) -> bool {
    // Quick exact rejection: all of one triangle strictly on one side of the other's plane. For a
    // zero-area triangle every orientation is zero and this never rejects, which is right.
    let side = |plane: &[DVec3; 3], pts: &[DVec3; 3]| pts.map(|q| orient3(plane[0], plane[1], plane[2], q));
    if strictly_one_side(side(a, b)) || strictly_one_side(side(b, a)) {
        return false;
    }
    (0..3).any(|k| segment_meets_triangle(a[k], a[(k + 1) % 3], b))
        || (0..3).any(|k| segment_meets_triangle(b[k], b[(k + 1) % 3], a))
}

/// Triangle `t` with vertex sides `side` relative to the plane of triangle `plane` (non-degenerate
/// along `axis`), when `t` touches that plane without crossing it (no two opposite signs, not all
/// zero): then `t` meets the plane exactly in its one or two zero-side vertices, a point or an
/// edge lying in the plane, and whether that meets `plane` is a 2D question. `None` when `t`
/// crosses the plane.
fn touching_plane(t: &[DVec3; 3], side: [i32; 3], plane: &[DVec3; 3], axis: usize) -> Option<bool> {
    if side.contains(&1) && side.contains(&-1) {
        return None;
    }
    let [a, b, c] = *plane;
    let mut on = [DVec3::ZERO; 2];
    let mut n = 0;
    for k in 0..3 {
        if side[k] == 0 {
            on[n] = t[k];
            n += 1;
        }
    }
    // n is 1 or 2: the caller has handled all-zero (coplanar) and none-zero (strictly one side).
    Some(if n == 1 {
        in_triangle_2d(on[0], a, b, c, axis)
    } else {
        segment_meets_triangle_2d(on[0], on[1], a, b, c, axis)
    })
}

fn strictly_one_side(s: [i32; 3]) -> bool {
    (s[0] > 0 && s[1] > 0 && s[2] > 0) || (s[0] < 0 && s[1] < 0 && s[2] < 0)
}

/// Whether the closed segment `d e` meets the closed non-degenerate triangle `t`, given the
/// sides `od`, `oe` of `d` and `e` relative to the triangle's plane (signs of `orient3(t, .)`)
/// and an axis that keeps `t` non-degenerate.
fn segment_meets_plane_triangle(d: DVec3, e: DVec3, od: i32, oe: i32, t: &[DVec3; 3], axis: usize) -> bool {
    let [a, b, c] = *t;
    if od * oe > 0 {
        return false;
    }
    if od == 0 && oe == 0 {
        // Coplanar. Dropping `axis` keeps the triangle non-degenerate, so that projection is
        // one-to-one on the common plane and the 2D answer is the 3D answer.
        return segment_meets_triangle_2d(d, e, a, b, c, axis);
    }
    // The segment reaches the plane at exactly one point (it is not in the plane), which is on
    // the segment. That point is in the closed triangle exactly when the line d e passes on the
    // same side of all three edge lines: the three orientations below (the signs of the line's
    // Plücker products with the edges) are all >= 0 or all <= 0.
    let s0 = orient3(d, e, a, b);
    let s1 = orient3(d, e, b, c);
    if s0 * s1 < 0 {
        return false;
    }
    let s2 = orient3(d, e, c, a);
    !((s0 > 0 || s1 > 0 || s2 > 0) && (s0 < 0 || s1 < 0 || s2 < 0))
}

/// Whether the closed segment `d e` meets the closed triangle `t`, which may have zero area.
fn segment_meets_triangle(d: DVec3, e: DVec3, t: &[DVec3; 3]) -> bool {
    let [a, b, c] = *t;
    let Some(axis) = projection_axis(a, b, c) else {
        // A zero-area triangle is the union of its edges.
        return segments_meet(d, e, a, b) || segments_meet(d, e, b, c) || segments_meet(d, e, c, a);
    };
    segment_meets_plane_triangle(d, e, orient3(a, b, c, d), orient3(a, b, c, e), t, axis)
}

/// Whether closed segments `p1 p2` and `q1 q2` share a point, in 3D.
fn segments_meet(p1: DVec3, p2: DVec3, q1: DVec3, q2: DVec3) -> bool {
    if orient3(p1, p2, q1, q2) != 0 {
        return false;
    }
    // The four points are coplanar. Each coordinate projection can only merge points, so 3D
    // contact implies contact in all three projections; and at least one projection is
    // one-to-one on a plane through the four points, so contact in all three implies 3D contact.
    (0..3).all(|axis| segments_meet_2d(p1, p2, q1, q2, axis))
}

/// Coplanar triangles sharing the edge (u, w), with third vertices `a` and `b`: whether they
/// overlap beyond the edge.
///
/// If both are zero-area (all four points on one line) this answers no, although collinear
/// slivers could overlap beyond the edge; the closedness check rejects such triangles.
///
/// `axis` keeps one of the two triangles non-degenerate (`None` if both have zero area).
fn folds_onto(u: DVec3, w: DVec3, a: DVec3, b: DVec3, axis: Option<usize>) -> bool {
    if orient3(u, w, a, b) != 0 {
        return false;
    }
    // Project along an axis that keeps one of the triangles non-degenerate: one-to-one on the
    // common plane, so sides of the edge line are preserved. That triangle's sign is non-zero by
    // the choice of axis; the other's is zero only if it has zero area, and then it lies on the
    // edge's line, which the first meets only along the edge, so unequal signs rightly say no.
    let Some(axis) = axis else {
        return false;
    };
    orient2(u, w, a, axis) == orient2(u, w, b, axis)
}

/// 2D closed segment against closed triangle `a b c`, which is non-degenerate in the projection.
fn segment_meets_triangle_2d(d: DVec3, e: DVec3, a: DVec3, b: DVec3, c: DVec3, axis: usize) -> bool {
    let inside = |p: DVec3| in_triangle_2d(p, a, b, c, axis);
    // Whether `inside` counts the triangle's boundary does not matter to the result (boundary
    // contact is also found by the edge tests below); closed is simply the honest definition.
    inside(d)
        || inside(e)
        || segments_meet_2d(d, e, a, b, axis)
        || segments_meet_2d(d, e, b, c, axis)
        || segments_meet_2d(d, e, c, a, axis)
}

/// Whether the segment from `v` to `p` (p != v) meets the triangle `v a b`, non-degenerate in the
/// projection and coplanar with `p`, anywhere other than v: whether the direction from v to p
/// lies in the triangle's closed corner at v. The corner's angle is below a half turn, so that
/// is: not strictly beyond either of its sides. (The opposite ray along a side is beyond the
/// other side, so it is rightly rejected.)
fn in_corner_2d(v: DVec3, a: DVec3, b: DVec3, p: DVec3, axis: usize) -> bool {
    let o = orient2(v, a, b, axis);
    orient2(v, a, p, axis) * o >= 0 && orient2(v, p, b, axis) * o >= 0
}

/// Whether `p` lies in the closed triangle `a b c`, non-degenerate in the projection: on the
/// triangle's side of, or on, each of its edge lines.
fn in_triangle_2d(p: DVec3, a: DVec3, b: DVec3, c: DVec3, axis: usize) -> bool {
    let o = orient2(a, b, c, axis);
    orient2(a, b, p, axis) * o >= 0 && orient2(b, c, p, axis) * o >= 0 && orient2(c, a, p, axis) * o >= 0
}

/// 2D closed segment intersection (Cormen et al., "Introduction to Algorithms", 33.1): the
/// segments cross properly, or an endpoint of one lies on the other. Also right for segments of
/// zero length, where it reduces to point-on-segment and point-equals-point tests.
fn segments_meet_2d(p1: DVec3, p2: DVec3, q1: DVec3, q2: DVec3, axis: usize) -> bool {
    let d1 = orient2(q1, q2, p1, axis);
    let d2 = orient2(q1, q2, p2, axis);
    let d3 = orient2(p1, p2, q1, axis);
    let d4 = orient2(p1, p2, q2, axis);
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    (d1 == 0 && within_box(q1, q2, p1, axis))
        || (d2 == 0 && within_box(q1, q2, p2, axis))
        || (d3 == 0 && within_box(p1, p2, q1, axis))
        || (d4 == 0 && within_box(p1, p2, q2, axis))
}

/// For `p` collinear with `a b` in the projection: whether it lies on the closed segment, i.e.
/// inside the segment's bounding box in the projected coordinates (exact comparisons).
fn within_box(a: DVec3, b: DVec3, p: DVec3, axis: usize) -> bool {
    let (a, b, p) = (project(a, axis), project(b, axis), project(p, axis));
    a.0.min(b.0) <= p.0 && p.0 <= a.0.max(b.0) && a.1.min(b.1) <= p.1 && p.1 <= a.1.max(b.1)
}

// ---------------------------------------------------------------------------------------------
// Exact predicates: the only place where geometric signs are computed.
// ---------------------------------------------------------------------------------------------

/// Sign (-1, 0, 1) of `robust::orient3d(a, b, c, d)`: zero exactly when the four points are
/// coplanar. Only the sign is used and only relative to other calls, so its convention (positive
/// when `d` is below the plane of counter-clockwise `a b c`) does not matter here.
fn orient3(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> i32 {
    let c3 = |p: DVec3| Coord3D { x: p.x, y: p.y, z: p.z };
    sign(robust::orient3d(c3(a), c3(b), c3(c), c3(d)))
}

/// Sign of `robust::orient2d` of the three points with coordinate `axis` dropped: zero exactly
/// when the projections are collinear.
fn orient2(a: DVec3, b: DVec3, c: DVec3, axis: usize) -> i32 {
    let c2 = |p: DVec3| {
        let (x, y) = project(p, axis);
        Coord { x, y }
    };
    sign(robust::orient2d(c2(a), c2(b), c2(c)))
}

/// The coordinates left after dropping `axis`. Which of the two comes first does not matter:
/// a projected orientation is only ever compared with others taken in the same projection.
fn project(p: DVec3, axis: usize) -> (f64, f64) {
    match axis {
        0 => (p.y, p.z),
        1 => (p.z, p.x),
        _ => (p.x, p.y),
    }
}

/// An axis whose projection keeps triangle `a b c` non-degenerate, or `None` if it has zero area.
/// A triangle has positive area exactly when its normal is non-zero, that is when at least one of
/// its three coordinate projections has non-zero signed area.
///
/// The axis along which the floating-point normal is largest is tried first: it is almost always
/// non-zero exactly as well, and trying it first avoids exactly-zero projections (a triangle in
/// the plane x = 10 seen along y), which are the expensive case of `orient2d`. The float value
/// only orders the attempts; the answer rests on the exact signs.
fn projection_axis(a: DVec3, b: DVec3, c: DVec3) -> Option<usize> {
    let n = (b - a).cross(c - a).abs();
    let first = if n.x >= n.y && n.x >= n.z {
        0
    } else if n.y >= n.z {
        1
    } else {
        2
    };
    [first, (first + 1) % 3, (first + 2) % 3].into_iter().find(|&axis| orient2(a, b, c, axis) != 0)
}

fn sign(x: f64) -> i32 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    /// A mesh of unconnected triangles (each with its own three vertices).
    fn soup(tris: &[[DVec3; 3]]) -> TriMesh {
        let mut m = TriMesh::new();
        for t in tris {
            let base = m.positions.len() as u32;
            m.positions.extend_from_slice(t);
            m.push_triangle([base, base + 1, base + 2], 0);
        }
        m
    }

    fn pairs(m: &TriMesh) -> Vec<(u32, u32)> {
        find_self_intersections(m, usize::MAX)
    }

    /// Appends a UV sphere (`rings` latitude bands, `segs` longitudes, outward orientation) and
    /// returns the index of its first triangle.
    fn add_sphere(m: &mut TriMesh, centre: DVec3, r: f64, rings: u32, segs: u32) -> usize {
        use std::f64::consts::PI;
        let first_tri = m.triangles.len();
        let base = m.positions.len() as u32;
        m.positions.push(centre + v(0.0, 0.0, r));
        for i in 1..rings {
            let th = PI * i as f64 / rings as f64;
            for j in 0..segs {
                let ph = 2.0 * PI * j as f64 / segs as f64;
                m.positions.push(centre + r * v(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()));
            }
        }
        m.positions.push(centre + v(0.0, 0.0, -r));
        let south = base + 1 + (rings - 1) * segs;
        let ring = |i: u32, j: u32| base + 1 + (i - 1) * segs + (j % segs);
        for j in 0..segs {
            m.push_triangle([base, ring(1, j), ring(1, j + 1)], 0);
            m.push_triangle([south, ring(rings - 1, j + 1), ring(rings - 1, j)], 0);
        }
        for i in 1..rings - 1 {
            for j in 0..segs {
                m.push_triangle([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)], 0);
                m.push_triangle([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)], 0);
            }
        }
        first_tri
    }

    fn sphere(r: f64, rings: u32, segs: u32) -> TriMesh {
        let mut m = TriMesh::new();
        add_sphere(&mut m, DVec3::ZERO, r, rings, segs);
        m
    }

    /// Appends an open tube of radius `r` about the z axis through `(cx, cy)` from `z0` to `z1`:
    /// `bands + 1` rings of `segs` vertices, ring by ring.
    fn add_tube(m: &mut TriMesh, (cx, cy): (f64, f64), r: f64, (z0, z1): (f64, f64), bands: u32, segs: u32) {
        let base = m.positions.len() as u32;
        for i in 0..=bands {
            let z = z0 + (z1 - z0) * i as f64 / bands as f64;
            for j in 0..segs {
                let ph = std::f64::consts::TAU * j as f64 / segs as f64;
                m.positions.push(v(cx + r * ph.cos(), cy + r * ph.sin(), z));
            }
        }
        let id = |i: u32, j: u32| base + i * segs + j % segs;
        for i in 0..bands {
            for j in 0..segs {
                m.push_triangle([id(i, j), id(i, j + 1), id(i + 1, j + 1)], 0);
                m.push_triangle([id(i, j), id(i + 1, j + 1), id(i + 1, j)], 0);
            }
        }
    }

    #[test]
    fn crossing_triangles_intersect() {
        let m = soup(&[
            [v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(0.0, 2.0, 0.0)],
            [v(0.5, 0.5, -1.0), v(0.5, 0.5, 1.0), v(1.5, -1.0, 0.3)],
        ]);
        assert_eq!(pairs(&m), vec![(0, 1)]);
    }

    #[test]
    fn disjoint_triangles_do_not_intersect() {
        // Parallel planes, and a triangle beside another in the same plane.
        let m = soup(&[
            [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)],
            [v(0.0, 0.0, 1e-9), v(1.0, 0.0, 1e-9), v(0.0, 1.0, 1e-9)],
            [v(0.6, 0.6, 0.0), v(1.6, 0.6, 0.0), v(0.6, 1.6, 0.0)],
        ]);
        assert_eq!(pairs(&m), vec![]);
    }

    #[test]
    fn coplanar_overlapping_triangles_intersect() {
        let m = soup(&[
            [v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(0.0, 2.0, 0.0)],
            [v(0.5, 0.5, 0.0), v(3.0, 0.5, 0.0), v(0.5, 3.0, 0.0)],
            // Entirely inside the first, so no edges cross: found by the point-in-triangle test.
            [v(0.1, 0.1, 0.0), v(0.3, 0.1, 0.0), v(0.1, 0.3, 0.0)],
        ]);
        // The second and third are apart (x, y >= 0.5 against x, y <= 0.3).
        assert_eq!(pairs(&m), vec![(0, 1), (0, 2)]);
    }

    #[test]
    fn coplanar_triangles_touching_along_an_edge_with_distinct_indices_intersect() {
        // The same edge from the other side, but with its own vertex indices: touching counts.
        let m = soup(&[
            [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)],
            [v(1.0, 0.0, 0.0), v(0.0, 0.0, 0.0), v(0.3, -1.0, 0.0)],
        ]);
        assert_eq!(pairs(&m), vec![(0, 1)]);
        // Sharing the indices instead, it is an ordinary flat edge.
        let mut shared = m.clone();
        shared.triangles[1] = [1, 0, 5];
        assert_eq!(pairs(&shared), vec![]);
    }

    #[test]
    fn touching_at_a_point_counts_without_shared_indices() {
        let face = [v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(0.0, 2.0, 0.0)];
        // A vertex resting on the face.
        let on_face = soup(&[face, [v(0.5, 0.5, 0.0), v(0.5, 0.5, 1.0), v(1.0, 0.7, 1.0)]]);
        assert_eq!(pairs(&on_face), vec![(0, 1)]);
        // An edge crossing the face's edge x + y = 2 at the single point (1, 1, 0); the rest of
        // the second triangle meets the plane z = 0 where x + y > 2.
        let edges = soup(&[face, [v(1.0, -1.0, 1.0), v(1.0, 3.0, -1.0), v(5.0, 5.0, 5.0)]]);
        assert_eq!(pairs(&edges), vec![(0, 1)]);
        // Lifted off by a picometre: no contact, and no tolerance to swallow the gap.
        let z = 1e-12;
        let lifted = soup(&[face, [v(0.5, 0.5, z), v(0.5, 0.5, 1.0), v(1.0, 0.7, 1.0)]]);
        assert_eq!(pairs(&lifted), vec![]);
        let lifted_edges = soup(&[face, [v(1.0, -1.0, 1.0), v(1.0 + z, 3.0, -1.0), v(5.0, 5.0, 5.0)]]);
        assert_eq!(pairs(&lifted_edges), vec![]);
    }

    #[test]
    fn shared_vertex_pairs_intersect_only_away_from_the_vertex() {
        let mut m = TriMesh::new();
        m.positions = vec![
            v(0.0, 0.0, 0.0), // 0, shared
            v(2.0, 0.0, 0.0),
            v(0.0, 2.0, 0.0),
            v(1.0, 1.0, 1.0), // 3: second triangle goes up from the shared vertex
            v(-1.0, 1.0, 1.0),
            v(0.5, 0.5, -1.0), // 5: pierces the first triangle
            v(0.5, 0.5, 1.0),
            v(1.0, 0.2, 0.0), // 7: coplanar, inside the first triangle's wedge
            v(-1.0, -1.0, 0.0),
            v(-1.0, 0.0, 0.0), // 9: coplanar, touching only along the first's edge 0-2's line
        ];
        m.push_triangle([0, 1, 2], 0);
        m.push_triangle([0, 3, 4], 0); // only the shared vertex
        m.push_triangle([0, 5, 6], 0); // passes through the first triangle's interior
        m.push_triangle([0, 7, 8], 0); // coplanar, overlaps the first near the vertex
        m.push_triangle([0, 8, 9], 0); // coplanar, outside the first
        let found = pairs(&m);
        assert!(found.contains(&(0, 2)), "{found:?}");
        assert!(found.contains(&(0, 3)), "{found:?}");
        assert!(!found.contains(&(0, 1)), "{found:?}");
        assert!(!found.contains(&(0, 4)), "{found:?}");
        // 3 and 4 share the edge 0-8 and lie on opposite sides of it in their common plane.
        assert!(!found.contains(&(3, 4)), "{found:?}");
        // 1 and 2 share vertex 0 and cross away from it, at (0.5, 0.5, 0.5).
        assert!(found.contains(&(1, 2)), "{found:?}");
    }

    #[test]
    fn shared_vertex_with_a_coincident_second_position_intersects() {
        // Distinct indices 2 and 3 at the same position: the triangles meet there as well as at
        // the shared vertex 0.
        let mut m = TriMesh::new();
        m.positions = vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0), v(0.0, 1.0, 0.0), v(-1.0, 0.0, 1.0)];
        m.push_triangle([0, 1, 2], 0);
        m.push_triangle([0, 3, 4], 0);
        assert_eq!(pairs(&m), vec![(0, 1)]);
    }

    #[test]
    fn shared_edge_pairs_intersect_only_when_folded_onto_each_other() {
        let mut m = TriMesh::new();
        m.positions = vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.5, 1.0, 0.0),  // 2: third vertex of the base triangle
            v(0.5, -1.0, 0.0), // 3: flat neighbour across the edge
            v(0.5, 0.5, 0.7),  // 4: sharp but ordinary fold
            v(2.0, 0.2, 0.0),  // 5: coplanar on the same side: folded flat onto the base
        ];
        m.push_triangle([0, 1, 2], 0);
        m.push_triangle([1, 0, 3], 0);
        m.push_triangle([1, 0, 4], 0);
        m.push_triangle([1, 0, 5], 0);
        let found = pairs(&m);
        assert!(!found.contains(&(0, 1)) && !found.contains(&(0, 2)), "{found:?}");
        assert!(found.contains(&(0, 3)), "{found:?}");
        // 1 and 3 are on opposite sides in the plane: only the edge.
        assert!(!found.contains(&(1, 3)), "{found:?}");
        // 2 is not coplanar with 3, so they share only the edge.
        assert!(!found.contains(&(2, 3)), "{found:?}");
    }

    #[test]
    fn duplicated_face_is_reported_and_repeated_index_triangles_are_skipped() {
        let mut m = TriMesh::new();
        m.positions = vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0), v(0.2, 0.2, -1.0), v(0.2, 0.2, 1.0)];
        m.push_triangle([0, 1, 2], 0);
        m.push_triangle([0, 2, 1], 0);
        // A repeated index: skipped even though its segment 3-4 pierces both.
        m.push_triangle([3, 4, 4], 0);
        assert_eq!(pairs(&m), vec![(0, 1)]);
    }

    #[test]
    fn segment_contacts_are_decided_exactly() {
        let s = |a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]| {
            let p = |x: [f64; 3]| v(x[0], x[1], x[2]);
            let (a, b, c, d) = (p(a), p(b), p(c), p(d));
            let got = segments_meet(a, b, c, d);
            // The answer must not depend on the order of the segments or of their endpoints;
            // the eight orders also put each endpoint in each of the four argument slots.
            for (p1, p2, q1, q2) in [(a, b, c, d), (b, a, c, d), (a, b, d, c), (b, a, d, c)] {
                assert_eq!(got, segments_meet(p1, p2, q1, q2));
                assert_eq!(got, segments_meet(q1, q2, p1, p2));
            }
            got
        };
        let o = [0.0; 3];
        // A T-junction: one segment ends on the interior of the other (in the plane z = x).
        assert!(s([1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 0.0], [2.0, 1.0, 2.0]));
        // The same stopped just short, by one part in 2^40.
        let short = 1.0 - 2f64.powi(-40);
        assert!(!s([1.0, 0.0, 1.0], [1.0, short, 1.0], [0.0, 1.0, 0.0], [2.0, 1.0, 2.0]));
        // Proper crossing, and skew lines that miss.
        assert!(s(o, [2.0, 2.0, 2.0], [2.0, 0.0, 2.0], [0.0, 2.0, 0.0]));
        assert!(!s(o, [2.0, 2.0, 0.0], [2.0, 0.0, 1.0], [0.0, 2.0, 1.0]));
        // Collinear: overlapping, touching end to end, apart; parallel to an axis, so two of the
        // three projections squash them to points.
        assert!(s(o, [0.0, 0.0, 2.0], [0.0, 0.0, 1.0], [0.0, 0.0, 3.0]));
        assert!(s(o, [0.0, 0.0, 2.0], [0.0, 0.0, 2.0], [0.0, 0.0, 3.0]));
        assert!(!s(o, [0.0, 0.0, 2.0], [0.0, 0.0, 2.5], [0.0, 0.0, 3.0]));
        // Parallel and offset: coplanar, never meet, although every projection to a coordinate
        // plane but one overlaps them.
        assert!(!s(o, [0.0, 0.0, 2.0], [0.0, 1.0, 1.0], [0.0, 1.0, 3.0]));
        // Zero-length segments: a point on a segment, off it, and two equal points.
        assert!(s([0.0, 0.0, 1.0], [0.0, 0.0, 1.0], o, [0.0, 0.0, 2.0]));
        assert!(!s([0.0, 0.1, 1.0], [0.0, 0.1, 1.0], o, [0.0, 0.0, 2.0]));
        assert!(s([3.0, 1.0, 2.0], [3.0, 1.0, 2.0], [3.0, 1.0, 2.0], [3.0, 1.0, 2.0]));
    }

    #[test]
    fn cube_has_no_self_intersections() {
        let mut m = TriMesh::new();
        for i in 0..8 {
            m.positions.push(v((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64));
        }
        for q in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
            m.push_triangle([q[0], q[1], q[2]], 0);
            m.push_triangle([q[0], q[2], q[3]], 0);
        }
        assert!(crate::check_closed_oriented(&m).is_ok());
        assert_eq!(pairs(&m), vec![]);
    }

    #[test]
    fn fine_sphere_has_no_self_intersections() {
        let m = sphere(12.5, 48, 96);
        assert!(crate::check_closed_oriented(&m).is_ok());
        assert_eq!(pairs(&m), vec![]);
    }

    #[test]
    fn sphere_with_a_vertex_pushed_through_intersects() {
        let mut m = sphere(10.0, 16, 32);
        // A vertex near the north pole moved out beyond the south side: its fan of triangles
        // now pierces the southern cap.
        let k = 5;
        let p = m.positions[k];
        m.positions[k] = -1.5 * p;
        let found = pairs(&m);
        assert!(!found.is_empty());
        // Every finding involves one of the moved vertex's triangles.
        let moved: Vec<u32> =
            (0..m.triangles.len() as u32).filter(|&t| m.triangles[t as usize].contains(&(k as u32))).collect();
        assert!(found.iter().all(|(i, j)| moved.contains(i) || moved.contains(j)), "{found:?}");
        assert!(found.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn interpenetrating_spheres_intersect_and_separate_ones_do_not() {
        let mut m = TriMesh::new();
        add_sphere(&mut m, DVec3::ZERO, 5.0, 12, 24);
        let second = add_sphere(&mut m, v(6.0, 0.5, 0.2), 5.0, 12, 24) as u32;
        let found = pairs(&m);
        assert!(!found.is_empty());
        assert!(found.iter().all(|&(i, j)| i < second && j >= second), "{found:?}");

        let mut apart = TriMesh::new();
        add_sphere(&mut apart, DVec3::ZERO, 5.0, 12, 24);
        add_sphere(&mut apart, v(10.5, 0.0, 0.0), 5.0, 12, 24);
        assert_eq!(pairs(&apart), vec![]);
    }

    #[test]
    fn tubes_touching_at_duplicate_positions_are_flagged() {
        // End to end: the second tube starts on the first one's end ring, with its own indices.
        let (bands, segs) = (3, 16);
        let mut m = TriMesh::new();
        add_tube(&mut m, (0.0, 0.0), 1.0, (0.0, 1.0), bands, segs);
        let first_of_b = m.triangles.len() as u32;
        add_tube(&mut m, (0.0, 0.0), 1.0, (1.0, 2.0), bands, segs);
        let found = pairs(&m);
        assert!(!found.is_empty());
        assert!(found.iter().all(|&(i, j)| i < first_of_b && j >= first_of_b), "{found:?}");
        // Merging the duplicated ring into the first tube's end ring makes one clean tube.
        let mut merged = m.clone();
        let ring_a = bands * segs; // first vertex of tube A's end ring
        let ring_b = (bands + 1) * segs; // first vertex of tube B's start ring
        for t in merged.triangles.iter_mut() {
            for x in t.iter_mut() {
                if (ring_b..ring_b + segs).contains(x) {
                    *x = *x - ring_b + ring_a;
                }
            }
        }
        assert_eq!(pairs(&merged), vec![]);

        // Side by side: the second tube is the first mirrored in the plane x = -1, so the two
        // are tangent along the generator at angle pi, whose vertices coincide exactly (the
        // mirror image of x = -1 is -2 - x = -1 in floating point too).
        let mut side = TriMesh::new();
        add_tube(&mut side, (0.0, 0.0), 1.0, (0.0, 3.0), bands, segs);
        let (nv, first_of_b) = (side.positions.len() as u32, side.triangles.len() as u32);
        for k in 0..nv as usize {
            let p = side.positions[k];
            side.positions.push(v(-2.0 - p.x, p.y, p.z));
        }
        for k in 0..first_of_b as usize {
            let t = side.triangles[k];
            side.push_triangle([t[0] + nv, t[2] + nv, t[1] + nv], 0);
        }
        assert!(side.positions[..nv as usize].iter().any(|p| p.x == -1.0));
        let found = pairs(&side);
        assert!(!found.is_empty());
        assert!(found.iter().all(|&(i, j)| i < first_of_b && j >= first_of_b), "{found:?}");
    }

    #[test]
    fn limit_returns_the_smallest_pairs() {
        let mut m = TriMesh::new();
        add_sphere(&mut m, DVec3::ZERO, 5.0, 12, 24);
        add_sphere(&mut m, v(6.0, 0.5, 0.2), 5.0, 12, 24);
        let all = pairs(&m);
        assert!(all.len() > 3);
        assert_eq!(find_self_intersections(&m, 3), all[..3].to_vec());
        assert_eq!(find_self_intersections(&m, 0), vec![]);
    }

    // ---- Property tests against independent oracles -------------------------------------

    /// A small deterministic generator (xorshift64*), so the tests need no extra dependency and
    /// every run checks the same cases.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
    }

    /// Exact rational number over i128, kept reduced with a positive denominator. Only small
    /// integers enter (grid coordinates 0..=3), so nothing overflows.
    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Q(i128, i128);
    fn gcd(a: i128, b: i128) -> i128 {
        if b == 0 {
            a.abs()
        } else {
            gcd(b, a % b)
        }
    }
    impl Q {
        fn new(n: i128, d: i128) -> Q {
            let g = gcd(n, d).max(1) * d.signum();
            Q(n / g, d / g)
        }
        fn int(n: i128) -> Q {
            Q(n, 1)
        }
        fn add(self, o: Q) -> Q {
            Q::new(self.0 * o.1 + o.0 * self.1, self.1 * o.1)
        }
        fn mul(self, o: Q) -> Q {
            Q::new(self.0 * o.0, self.1 * o.1)
        }
        fn neg(self) -> Q {
            Q(-self.0, self.1)
        }
        fn div(self, o: Q) -> Q {
            Q::new(self.0 * o.1, self.1 * o.0)
        }
        fn sign(self) -> i128 {
            self.0.signum()
        }
    }

    /// Affine function `coef . x + c` of the four variables.
    type Affine = ([Q; 4], Q);

    /// Linear constraint `coef . x + c >= 0` (or `> 0` when strict) over four variables.
    #[derive(Clone, Debug)]
    struct Ineq {
        coef: [Q; 4],
        c: Q,
        strict: bool,
    }

    /// Exact feasibility of `{ x : eqs (coef . x + c == 0), ineqs }`: Gaussian elimination of the
    /// equalities, then Fourier-Motzkin elimination of the remaining variables. A textbook method
    /// with nothing in common with the orientation-based code under test.
    fn feasible(mut eqs: Vec<Affine>, mut ineqs: Vec<Ineq>) -> bool {
        while let Some((coef, c)) = eqs.pop() {
            let Some(k) = (0..4).find(|&k| coef[k].sign() != 0) else {
                if c.sign() != 0 {
                    return false;
                }
                continue;
            };
            // x_k = -(c + sum_{m != k} coef_m x_m) / coef_k; substitute into everything else.
            let subst = |row: &mut [Q; 4], rc: &mut Q| {
                let f = row[k].div(coef[k]);
                for m in 0..4 {
                    row[m] = row[m].add(f.mul(coef[m]).neg());
                }
                *rc = rc.add(f.mul(c).neg());
            };
            for (row, rc) in eqs.iter_mut() {
                subst(row, rc);
            }
            for q in ineqs.iter_mut() {
                subst(&mut q.coef, &mut q.c);
            }
        }
        for k in 0..4 {
            let (mut pos, mut neg, mut rest) = (vec![], vec![], vec![]);
            for q in ineqs {
                match q.coef[k].sign() {
                    1 => pos.push(q),
                    -1 => neg.push(q),
                    _ => rest.push(q),
                }
            }
            for p in &pos {
                for n in &neg {
                    // Scale both to coefficient +-1 on x_k and add: x_k cancels.
                    let (fp, fn_) = (Q::int(1).div(p.coef[k]), Q::int(1).div(n.coef[k].neg()));
                    let coef: [Q; 4] = std::array::from_fn(|m| p.coef[m].mul(fp).add(n.coef[m].mul(fn_)));
                    let c = p.c.mul(fp).add(n.c.mul(fn_));
                    rest.push(Ineq { coef, c, strict: p.strict || n.strict });
                }
            }
            ineqs = rest;
        }
        ineqs.iter().all(|q| if q.strict { q.c.sign() > 0 } else { q.c.sign() >= 0 })
    }

    fn qv(p: DVec3) -> [Q; 3] {
        [Q::int(p.x as i128), Q::int(p.y as i128), Q::int(p.z as i128)]
    }

    /// Points of triangle `a` are `a2 + l0 (a0 - a2) + l1 (a1 - a2)` and of `b` likewise with
    /// (m0, m1); variables x = (l0, l1, m0, m1). Returns the equalities "the points coincide",
    /// the barycentric inequalities, and the affine map from x to the common point.
    fn common_point_system(a: &[DVec3; 3], b: &[DVec3; 3]) -> (Vec<Affine>, Vec<Ineq>, [Affine; 3]) {
        let (a, b) = (a.map(qv), b.map(qv));
        let zero = Q::int(0);
        let mut point = [([zero; 4], zero); 3];
        let mut eqs = vec![];
        for d in 0..3 {
            let pa = [a[0][d].add(a[2][d].neg()), a[1][d].add(a[2][d].neg()), zero, zero];
            point[d] = (pa, a[2][d]);
            let coef = [pa[0], pa[1], b[0][d].add(b[2][d].neg()).neg(), b[1][d].add(b[2][d].neg()).neg()];
            eqs.push((coef, a[2][d].add(b[2][d].neg())));
        }
        let one = Q::int(1);
        let mut ineqs = vec![];
        for (i, j) in [(0, 1), (2, 3)] {
            let mut e = |coef: [Q; 4], c: Q| ineqs.push(Ineq { coef, c, strict: false });
            let mut ci = [zero; 4];
            ci[i] = one;
            e(ci, zero);
            let mut cj = [zero; 4];
            cj[j] = one;
            e(cj, zero);
            let mut cs = [zero; 4];
            cs[i] = one.neg();
            cs[j] = one.neg();
            e(cs, one);
        }
        (eqs, ineqs, point)
    }

    /// Oracle: do the closed triangles share a point at which `g . (x - o) > 0` for one of the
    /// given directions g? With no directions: do they share any point.
    fn oracle(a: &[DVec3; 3], b: &[DVec3; 3], o: DVec3, dirs: &[[i128; 3]]) -> bool {
        let (eqs, ineqs, point) = common_point_system(a, b);
        if dirs.is_empty() {
            return feasible(eqs, ineqs);
        }
        let oq = qv(o);
        dirs.iter().any(|g| {
            let zero = Q::int(0);
            let mut coef = [zero; 4];
            let mut c = zero;
            for d in 0..3 {
                let gd = Q::int(g[d]);
                for (cm, pm) in coef.iter_mut().zip(point[d].0) {
                    *cm = cm.add(gd.mul(pm));
                }
                c = c.add(gd.mul(point[d].1.add(oq[d].neg())));
            }
            let mut ineqs = ineqs.clone();
            ineqs.push(Ineq { coef, c, strict: true });
            feasible(eqs.clone(), ineqs)
        })
    }

    fn pair(s: &[u32; 3], a: [DVec3; 3], t: &[u32; 3], b: [DVec3; 3]) -> bool {
        pair_intersects(s, &Tri::new(a), t, &Tri::new(b))
    }

    fn grid_point(rng: &mut Rng, n: u64) -> DVec3 {
        v(rng.below(n) as f64, rng.below(n) as f64, rng.below(n) as f64)
    }

    fn zero_area(t: &[DVec3; 3]) -> bool {
        projection_axis(t[0], t[1], t[2]).is_none()
    }

    #[test]
    fn unshared_pairs_agree_with_an_exact_lp_oracle_on_a_coarse_grid() {
        // Coordinates in 0..=2 make coplanar, collinear, touching and coincident configurations
        // the common case rather than the exception, zero-area triangles included.
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..4000 {
            let a = [0; 3].map(|_| grid_point(&mut rng, 3));
            let b = [0; 3].map(|_| grid_point(&mut rng, 3));
            let expected = oracle(&a, &b, DVec3::ZERO, &[]);
            let got = pair(&[0, 1, 2], a, &[3, 4, 5], b);
            assert_eq!(got, expected, "a = {a:?}, b = {b:?}");
            // Symmetric, and independent of where each triangle's vertex list starts.
            assert_eq!(pair(&[0, 1, 2], b, &[3, 4, 5], a), expected);
            assert_eq!(pair(&[0, 1, 2], [a[1], a[2], a[0]], &[3, 4, 5], [b[2], b[1], b[0]]), expected);
            // The literal six-edge form, used as the fallback for zero-area triangles, must
            // agree on every case, not just on those that reach it.
            assert_eq!(triangles_intersect_general(&a, &b), expected);
            if expected {
                hits += 1
            } else {
                misses += 1
            }
        }
        // Both answers must be well represented or the comparison proves little.
        assert!(hits > 500 && misses > 500, "hits {hits}, misses {misses}");
    }

    #[test]
    fn shared_vertex_and_edge_pairs_agree_with_the_oracle() {
        let mut rng = Rng(0xD1B5_4A32_D192_ED03);
        let (mut vertex_cases, mut edge_cases, mut vertex_hits, mut edge_hits) = (0, 0, 0, 0);
        while vertex_cases < 2000 || edge_cases < 2000 {
            let a = [0; 3].map(|_| grid_point(&mut rng, 4));
            let mut b = [0; 3].map(|_| grid_point(&mut rng, 4));
            if zero_area(&a) {
                continue;
            }
            let edge = rng.below(2) == 1;
            b[0] = a[0];
            if edge {
                b[1] = a[1];
            }
            if zero_area(&b) {
                continue;
            }
            if edge {
                // Meeting beyond the edge 0-1 means a common point off the edge's line: some
                // direction g perpendicular to the edge with g . (x - a0) != 0. The three
                // cross products with the axes span the perpendicular plane.
                let d = a[1] - a[0];
                let dirs: Vec<[i128; 3]> = [DVec3::X, DVec3::Y, DVec3::Z]
                    .iter()
                    .map(|e| d.cross(*e))
                    .flat_map(|g| [g, -g])
                    .map(|g| [g.x as i128, g.y as i128, g.z as i128])
                    .collect();
                let expected = oracle(&a, &b, a[0], &dirs);
                let got = pair(&[0, 1, 2], a, &[0, 1, 3], b);
                assert_eq!(got, expected, "edge: a = {a:?}, b = {b:?}");
                assert_eq!(pair(&[0, 3, 1], [b[0], b[2], b[1]], &[1, 2, 0], [a[1], a[2], a[0]]), expected);
                edge_cases += 1;
                edge_hits += expected as usize;
            } else {
                let dirs: Vec<[i128; 3]> = (0..3)
                    .flat_map(|k| {
                        let mut g = [0; 3];
                        g[k] = 1;
                        [g, g.map(|x| -x)]
                    })
                    .collect();
                let expected = oracle(&a, &b, a[0], &dirs);
                let got = pair(&[0, 1, 2], a, &[0, 3, 4], b);
                assert_eq!(got, expected, "vertex: a = {a:?}, b = {b:?}");
                assert_eq!(pair(&[3, 4, 0], [b[1], b[2], b[0]], &[2, 0, 1], [a[2], a[0], a[1]]), expected);
                // The zero-area fallback's formula, on non-degenerate input where it is exact.
                let general = segment_meets_triangle(a[1], a[2], &b) || segment_meets_triangle(b[1], b[2], &a);
                assert_eq!(general, expected, "vertex, general: a = {a:?}, b = {b:?}");
                vertex_cases += 1;
                vertex_hits += expected as usize;
            }
        }
        assert!(vertex_hits > 200 && vertex_hits < 1800, "{vertex_hits}");
        assert!(edge_hits > 100 && edge_hits < 1900, "{edge_hits}");
    }

    #[test]
    fn broad_phase_finds_what_all_pairs_finds() {
        // A soup of random small triangles, many near-misses and many touching, checked against
        // the quadratic all-pairs loop with the same narrow phase.
        let mut rng = Rng(42);
        let mut m = TriMesh::new();
        for _ in 0..600 {
            let o = grid_point(&mut rng, 20);
            let base = m.positions.len() as u32;
            for _ in 0..3 {
                m.positions.push(o + grid_point(&mut rng, 3));
            }
            // Occasionally reuse an earlier vertex so shared-index cases are mixed in.
            let first = if base > 0 && rng.below(4) == 0 { rng.below(base as u64) as u32 } else { base };
            m.push_triangle([first, base + 1, base + 2], 0);
        }
        let mut brute = vec![];
        for i in 0..m.triangles.len() {
            for j in i + 1..m.triangles.len() {
                let (s, t) = (m.triangles[i], m.triangles[j]);
                if repeats_index(&s) || repeats_index(&t) {
                    continue;
                }
                let c = |t: [u32; 3]| t.map(|k| m.positions[k as usize]);
                if pair(&s, c(s), &t, c(t)) {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        assert!(brute.len() > 20, "{}", brute.len());
        assert_eq!(pairs(&m), brute);
    }

    #[test]
    fn large_meshes_are_clean_and_a_straight_tube_of_exact_coplanar_quads_too() {
        // 120 x 240 bands: about 57,000 triangles, sized to keep the debug-build run short.
        // (Measured in release on the 2-core development machine: a 200k-triangle curved tube
        // takes about 0.2 s, a 400k-triangle sphere about 0.5 s.)
        let m = sphere(20.0, 120, 240);
        assert!(m.triangles.len() > 50_000);
        assert_eq!(find_self_intersections(&m, 10), vec![]);
        // A straight tube: every quad's corners are exactly coplanar, as are whole columns of
        // quads, and rows lie in exactly parallel planes, so many orientations are exactly zero
        // and many boxes only touch; none of that is an intersection.
        let mut tube = TriMesh::new();
        add_tube(&mut tube, (0.0, 0.0), 10.0, (0.0, 60.0), 200, 64);
        assert_eq!(find_self_intersections(&tube, 10), vec![]);
    }
}
