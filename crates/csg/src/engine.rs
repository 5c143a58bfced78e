//! The boolean's steps 3 to 6 (after validation and the narrow phase): the point table,
//! retriangulation, patch classification, selection and assembly. See the crate documentation
//! for the overview; each function below says which step it is.

use crate::narrow::{all_pairs, index, kind, Key, PairOut, Simp, KIND_E, KIND_F, KIND_V, NONE};
use crate::predicates::{orient2, orient2_value, orient3, orient3_value, orient_yz_perturbed};
use crate::prepare::{Prepared, TriGeom};
use crate::retri::{retriangulate, Retri, Work};
use crate::{Boolean, CsgError, Op, Source};
use aneumesh_core::TriMesh;
use glam::DVec3;
use rayon::prelude::*;

/// The shared point pool: A's vertices (ids `0..na`), B's (`na..na + nb`, except those that
/// coincide with a vertex of A, which use A's id), then the constructed intersection points.
struct Pool {
    pos: Vec<DVec3>,
    /// For every point id, the simplex of A containing it, or `NONE`.
    in_a: Vec<Simp>,
    /// For every point id, the simplex of B containing it, or `NONE`.
    in_b: Vec<Simp>,
    na: u32,
    nb: u32,
    /// Global id of each vertex of B.
    bmap: Vec<u32>,
    keys: Vec<Key>,
    key_ids: Vec<u32>,
}

impl Pool {
    fn id(&self, k: &Key) -> u32 {
        self.key_ids[self.keys.binary_search(k).expect("every segment end is a recorded point")]
    }
}

/// Coordinates of a named point, computed from the name alone (so the same name always gives
/// the same bits). Edges are taken in their canonical direction, lower vertex id first.
fn construct(k: &Key, a: &Prepared, b: &Prepared) -> DVec3 {
    let edge = |p: &Prepared, e: u32| {
        let [u, v] = p.edges[e as usize];
        (p.mesh.positions[u as usize], p.mesh.positions[v as usize])
    };
    match (kind(k.0), kind(k.1)) {
        (KIND_V, _) => a.mesh.positions[index(k.0) as usize],
        (_, KIND_V) => b.mesh.positions[index(k.1) as usize],
        (KIND_E, KIND_F) => {
            let (p, q) = edge(a, index(k.0));
            edge_plane(p, q, &b.tris[index(k.1) as usize])
        }
        (KIND_F, KIND_E) => {
            let (p, q) = edge(b, index(k.1));
            edge_plane(p, q, &a.tris[index(k.0) as usize])
        }
        (KIND_E, KIND_E) => {
            let (p, q) = edge(a, index(k.0));
            let (r, s) = edge(b, index(k.1));
            // Interpolated along the edge `along` picks, whichever input it is of, so that
            // A op B and B op' A build the very same point (a & b and b - a share a's pieces).
            if along((p, q), (r, s)) {
                edge_edge(p, q, r, s)
            } else {
                edge_edge(r, s, p, q)
            }
        }
        _ => unreachable!("two triangles' interiors never name a point"),
    }
}

/// Where segment `p q` crosses the plane of `t`, by the ratio of the two (accurately rounded)
/// tetrahedron volumes; the ratio is clamped to the segment, which the exact tests guarantee.
fn edge_plane(p: DVec3, q: DVec3, t: &TriGeom) -> DVec3 {
    let dp = orient3_value(t.p[0], t.p[1], t.p[2], p);
    let dq = orient3_value(t.p[0], t.p[1], t.p[2], q);
    let s = (dp / (dp - dq)).clamp(0.0, 1.0);
    p + (q - p) * s
}

/// Whether the crossing of two coplanar edges is interpolated along the first: along the
/// shorter one (the point's rounding error grows with the length it is interpolated over),
/// ties by the edges' exact coordinates. Only the two edges decide, not which input each is
/// of, so swapping the operands of a boolean gives the same bits.
fn along(e: (DVec3, DVec3), f: (DVec3, DVec3)) -> bool {
    let (le, lf) = ((e.1 - e.0).length_squared(), (f.1 - f.0).length_squared());
    if le != lf {
        return le < lf;
    }
    let bits = |(p, q): (DVec3, DVec3)| [p, q].map(|x| x.to_array().map(|c| (c + 0.0).to_bits()));
    bits(e) <= bits(f)
}

/// Where segment `p q` crosses the coplanar segment `r s`, in the projection that keeps their
/// common plane best conditioned.
fn edge_edge(p: DVec3, q: DVec3, r: DVec3, s: DVec3) -> DVec3 {
    let n = (q - p).cross(s - r).abs();
    let axis = if n.x >= n.y && n.x >= n.z {
        0
    } else if n.y >= n.z {
        1
    } else {
        2
    };
    let dp = orient2_value(r, s, p, axis);
    let dq = orient2_value(r, s, q, axis);
    let t = if dp == dq { 0.5 } else { (dp / (dp - dq)).clamp(0.0, 1.0) };
    p + (q - p) * t
}

/// Step 3b: the point table. Names are sorted, so ids depend only on the inputs.
fn build_pool(a: &Prepared, b: &Prepared, pairs: &[PairOut]) -> Pool {
    let na = a.mesh.positions.len() as u32;
    let nb = b.mesh.positions.len() as u32;
    let mut keys: Vec<Key> = pairs.iter().flat_map(|p| p.points.iter().copied()).collect();
    keys.par_sort_unstable();
    keys.dedup();
    let mut bmap: Vec<u32> = (na..na + nb).collect();
    for k in &keys {
        if kind(k.0) == KIND_V && kind(k.1) == KIND_V {
            bmap[index(k.1) as usize] = index(k.0);
        }
    }
    let mut pos: Vec<DVec3> = a.mesh.positions.iter().chain(&b.mesh.positions).copied().collect();
    let mut in_a: Vec<Simp> = (0..na).map(|i| i as u64).chain((0..nb).map(|_| NONE)).collect();
    let mut in_b: Vec<Simp> = (0..na).map(|_| NONE).chain((0..nb).map(|j| j as u64)).collect();
    let constructed: Vec<DVec3> = keys
        .par_iter()
        .map(|k| if kind(k.0) != KIND_V && kind(k.1) != KIND_V { construct(k, a, b) } else { DVec3::ZERO })
        .collect();
    let mut key_ids = Vec::with_capacity(keys.len());
    for (k, c) in keys.iter().zip(constructed) {
        let id = if kind(k.0) == KIND_V {
            let id = index(k.0);
            in_b[id as usize] = k.1;
            id
        } else if kind(k.1) == KIND_V {
            let id = bmap[index(k.1) as usize];
            in_a[id as usize] = k.0;
            id
        } else {
            pos.push(c);
            in_a.push(k.0);
            in_b.push(k.1);
            (pos.len() - 1) as u32
        };
        key_ids.push(id);
    }
    // A constructed point can round to exactly the coordinates of another point (an edge of B
    // crossing an edge of A a rounding error away from B's vertex). Two points at the same
    // coordinates cannot be told apart by any later step, so they are merged into the lower id
    // (an input vertex when there is one), which inherits the lower-dimensional of the two
    // simplices on each side: that is where the merged point lies topologically. This is an
    // identification by equal coordinates, not a tolerance. A point at the coordinates of a
    // constructed one lies within rounding of both surfaces, so it is a corner of a triangle of
    // some pair (which named it) or constructed itself: only those are compared.
    let first_new = (na + nb) as usize;
    let mut rep: Vec<u32> = (0..pos.len() as u32).collect();
    if pos.len() > first_new {
        let mut order: Vec<u32> = pairs
            .iter()
            .flat_map(|p| {
                let (va, vb) = (a.tris[p.ta as usize].v, b.tris[p.tb as usize].v);
                va.into_iter().chain(vb.map(|v| bmap[v as usize]))
            })
            .chain(first_new as u32..pos.len() as u32)
            .collect();
        order.par_sort_unstable();
        order.dedup();
        let bits = |i: u32| pos[i as usize].to_array().map(f64::to_bits);
        order.par_sort_unstable_by(|&x, &y| bits(x).cmp(&bits(y)).then(x.cmp(&y)));
        let mut i = 0;
        while i < order.len() {
            let mut j = i + 1;
            while j < order.len() && bits(order[j]) == bits(order[i]) {
                j += 1;
            }
            if j - i > 1 && order[i + 1..j].iter().any(|&x| x as usize >= first_new) {
                let r = order[i];
                for &x in &order[i + 1..j] {
                    if x as usize >= first_new {
                        rep[x as usize] = r;
                        let lower =
                            |s: Simp, t: Simp| if t != NONE && (s == NONE || kind(t) < kind(s)) { t } else { s };
                        in_a[r as usize] = lower(in_a[r as usize], in_a[x as usize]);
                        in_b[r as usize] = lower(in_b[r as usize], in_b[x as usize]);
                    }
                }
            }
            i = j;
        }
        for id in key_ids.iter_mut() {
            *id = rep[*id as usize];
        }
    }
    Pool { pos, in_a, in_b, na, nb, bmap, keys, key_ids }
}

/// A coplanar partner: (triangle of this input, triangle of the other, orientation sign).
type Partner = (u32, u32, i8);

/// One input's side of the work: which of its triangles are retriangulated and how.
struct Side {
    /// For each input triangle, the index into `retri` or `u32::MAX` when untouched.
    slot: Vec<u32>,
    retri: Vec<Retri>,
    /// Node (output candidate triangle) range of each input triangle.
    node_start: Vec<u32>,
    nodes: Vec<[u32; 3]>,
    node_src: Vec<u32>,
    /// Coplanar partners, sorted.
    partners: Vec<Partner>,
}

enum Item {
    Edge(u8, u32),
    Interior(u32),
    Segment(u32, u32),
}

/// Step 4: retriangulates every triangle of one input that has points on it, in parallel, with
/// results in triangle order.
fn make_works(p: &Prepared, pool: &Pool, pairs: &[PairOut], is_a: bool) -> (Vec<(u32, Work)>, Vec<Partner>) {
    let map = |v: u32| if is_a { v } else { pool.bmap[v as usize] };
    let mut items: Vec<(u32, Item)> = Vec::new();
    for (k, &id) in pool.keys.iter().zip(&pool.key_ids) {
        let s = if is_a { k.0 } else { k.1 };
        match kind(s) {
            KIND_E => {
                for &(t, l) in &p.edge_uses[index(s) as usize] {
                    items.push((t, Item::Edge(l, id)));
                }
            }
            KIND_F => items.push((index(s), Item::Interior(id))),
            _ => {}
        }
    }
    let mut partners = Vec::new();
    for r in pairs {
        let (t, o, segs) = if is_a { (r.ta, r.tb, &r.seg_a) } else { (r.tb, r.ta, &r.seg_b) };
        for s in segs {
            items.push((t, Item::Segment(pool.id(&s[0]), pool.id(&s[1]))));
        }
        if r.coplanar != 0 {
            partners.push((t, o, r.coplanar));
        }
    }
    partners.sort_unstable();
    items.sort_by_key(|(t, _)| *t);

    // Group the items of each triangle into a work description.
    let mut works: Vec<(u32, Work)> = Vec::new();
    let mut i = 0;
    while i < items.len() {
        let t = items[i].0;
        let g = &p.tris[t as usize];
        let mut w = Work {
            corners: g.v.map(map),
            on_edge: [vec![], vec![], vec![]],
            interior: vec![],
            segments: vec![],
            axis: g.axis,
        };
        while i < items.len() && items[i].0 == t {
            match items[i].1 {
                Item::Edge(l, id) => w.on_edge[l as usize].push(id),
                Item::Interior(id) => w.interior.push(id),
                Item::Segment(u, v) => w.segments.push([u.min(v), u.max(v)]),
            }
            i += 1;
        }
        let corners = w.corners;
        for (l, pts) in w.on_edge.iter_mut().enumerate() {
            pts.sort_unstable();
            pts.dedup();
            pts.retain(|x| !corners.contains(x));
            // Order along the edge from its lower-id end (the same order from both triangles of
            // the edge), ties by id, then reversed when this triangle runs the other way.
            let [lo, hi] = p.edges[g.e[l] as usize];
            let (plo, phi) = (p.mesh.positions[lo as usize], p.mesh.positions[hi as usize]);
            let d = phi - plo;
            pts.sort_by(|&x, &y| {
                let tx = (pool.pos[x as usize] - plo).dot(d);
                let ty = (pool.pos[y as usize] - plo).dot(d);
                tx.total_cmp(&ty).then(x.cmp(&y))
            });
            if g.v[l] != lo {
                pts.reverse();
            }
        }
        // Merged points (see `build_pool`) may now coincide with a corner or sit both on an edge
        // and inside: a corner stays a corner, a point on an edge is not also interior.
        let on_any: Vec<u32> = w.on_edge.iter().flatten().copied().collect();
        w.interior.retain(|x| !corners.contains(x) && !on_any.contains(x));
        w.interior.sort_unstable();
        w.interior.dedup();
        w.segments.retain(|s| s[0] != s[1]);
        // Segments along the triangle's own boundary are already chain pieces.
        let edges_of = |id: u32, w: &Work| -> u8 {
            let mut m = 0u8;
            for k in 0..3 {
                if w.corners[k] == id {
                    m |= (1 << k) | (1 << ((k + 2) % 3));
                }
                if w.on_edge[k].contains(&id) {
                    m |= 1 << k;
                }
            }
            m
        };
        let segs: Vec<[u32; 2]> =
            w.segments.iter().copied().filter(|s| edges_of(s[0], &w) & edges_of(s[1], &w) == 0).collect();
        w.segments = segs;
        w.segments.sort_unstable();
        w.segments.dedup();
        if w.on_edge.iter().all(|e| e.is_empty()) && w.interior.is_empty() {
            // Only segments along its own edges (between its corners): nothing to split.
            continue;
        }
        works.push((t, w));
    }
    (works, partners)
}

/// Step 4b: points that the retriangulation of some triangle would see closer together than
/// [`merge_distance`] (relative to the inputs' size), at least one of them constructed, are
/// merged, as exactly coincident ones already were (see `build_pool`). Rounding a constructed
/// point moves it by a few ulps; two points that close in one triangle (an edge of B passing a
/// rounding error away from a vertex of A) could otherwise end up in the wrong order in the
/// triangle's 2D projection. Returns whether anything was merged.
fn merge_close_points(pool: &mut Pool, works: &[&(u32, Work)], scale: f64) -> bool {
    let first_new = (pool.na + pool.nb) as usize;
    let limit = merge_distance() * scale;
    let mut pairs: Vec<(u32, u32)> = works
        .par_iter()
        .flat_map_iter(|(_, w)| {
            let pts: Vec<u32> =
                w.corners.iter().chain(w.on_edge.iter().flatten()).chain(&w.interior).copied().collect();
            let mut found = Vec::new();
            for (i, &x) in pts.iter().enumerate() {
                for &y in &pts[i + 1..] {
                    if x != y
                        && (x as usize >= first_new || y as usize >= first_new)
                        && (pool.pos[x as usize] - pool.pos[y as usize]).abs().max_element() <= limit
                    {
                        found.push((x.min(y), x.max(y)));
                    }
                }
            }
            found
        })
        .collect();
    if pairs.is_empty() {
        return false;
    }
    pairs.sort_unstable();
    pairs.dedup();
    let mut dsu = Dsu((0..pool.pos.len() as u32).collect());
    for &(x, y) in &pairs {
        // An input vertex never merges into another input vertex: only constructed points move.
        let (rx, ry) = (dsu.find(x), dsu.find(y));
        if (rx as usize) < first_new && (ry as usize) < first_new {
            continue;
        }
        dsu.union(rx, ry);
    }
    let lower = |s: Simp, t: Simp| if t != NONE && (s == NONE || kind(t) < kind(s)) { t } else { s };
    for x in first_new..pool.pos.len() {
        let r = dsu.find(x as u32) as usize;
        if r != x {
            pool.in_a[r] = lower(pool.in_a[r], pool.in_a[x]);
            pool.in_b[r] = lower(pool.in_b[r], pool.in_b[x]);
        }
    }
    for id in pool.key_ids.iter_mut() {
        *id = dsu.find(*id);
    }
    true
}

/// The crate's one tolerance, relative to the inputs' size (the largest absolute coordinate):
/// `aneumesh_core::Tolerances::boolean_snap`, documented there with the pipeline's other
/// tolerances. It is the snap distance of the narrow phase (a vertex this close to a plane, an
/// edge line or a vertex of the other input lies on it; see `narrow::pair`), and rounded
/// constructed points closer than this are merged (see `merge_close_points`).
pub fn merge_distance() -> f64 {
    aneumesh_core::Tolerances::default().boolean_snap
}

/// Step 4c: retriangulates every triangle that has points on it, in parallel, with results in
/// triangle order, and lists the candidate output triangles (nodes).
fn build_side(
    p: &Prepared,
    pool: &Pool,
    works: Vec<(u32, Work)>,
    partners: Vec<Partner>,
    is_a: bool,
) -> Result<Side, CsgError> {
    let map = |v: u32| if is_a { v } else { pool.bmap[v as usize] };
    let retri: Vec<Retri> = works.par_iter().map(|(_, w)| retriangulate(w, &pool.pos)).collect();
    let defects: u32 = retri.iter().map(|r| r.defects).sum();
    if defects > 0 {
        return Err(CsgError::Robustness { defects, input: if is_a { "A" } else { "B" } });
    }
    let mut slot = vec![u32::MAX; p.tris.len()];
    for (i, (t, _)) in works.iter().enumerate() {
        slot[*t as usize] = i as u32;
    }
    let mut node_start = Vec::with_capacity(p.tris.len() + 1);
    let mut nodes = Vec::with_capacity(p.tris.len());
    let mut node_src = Vec::with_capacity(p.tris.len());
    for (t, g) in p.tris.iter().enumerate() {
        node_start.push(nodes.len() as u32);
        if slot[t] == u32::MAX {
            nodes.push(g.v.map(map));
            node_src.push(t as u32);
        } else {
            for tri in &retri[slot[t] as usize].tris {
                nodes.push(*tri);
                node_src.push(t as u32);
            }
        }
    }
    node_start.push(nodes.len() as u32);
    Ok(Side { slot, retri, node_start, nodes, node_src, partners })
}

struct Dsu(Vec<u32>);

impl Dsu {
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = p;
            x = p;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            // The smaller root wins, so roots depend only on the inputs.
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi as usize] = lo;
        }
    }
}

/// How a node (candidate output triangle) relates to the other solid.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Class {
    Outside,
    Inside,
    /// Lies on the other's surface, normals agreeing.
    OnSame,
    /// Lies on the other's surface, normals opposite.
    OnOpposite,
}

/// Step 5: classifies every node of one side against the other input.
fn classify(p: &Prepared, other: &Prepared, side: &Side, pool: &Pool, cuts: &[(u32, u32)], is_a: bool) -> Vec<Class> {
    let n = side.nodes.len();
    let in_other = if is_a { &pool.in_b } else { &pool.in_a };
    // Coplanar coincident pieces first: a node lies on a coplanar partner triangle exactly when
    // all three of its corners lie in that partner's closed triangle (the partner is convex, and
    // its edges are constraints, so no node straddles them). Decided on the points' names alone.
    let mut class: Vec<Option<Class>> = vec![None; n];
    let in_closure = |s: Simp, t: &TriGeom, ti: u32| match kind(s) {
        KIND_V => t.v.contains(&index(s)),
        KIND_E => t.e.contains(&index(s)),
        KIND_F => index(s) == ti,
        _ => false,
    };
    let mut i = 0;
    while i < side.partners.len() {
        let t = side.partners[i].0;
        let mut j = i;
        while j < side.partners.len() && side.partners[j].0 == t {
            j += 1;
        }
        for node in side.node_start[t as usize]..side.node_start[t as usize + 1] {
            let corners = side.nodes[node as usize];
            for &(_, o, sign) in &side.partners[i..j] {
                let og = &other.tris[o as usize];
                if corners.iter().all(|&c| {
                    let s = in_other[c as usize];
                    s != NONE && in_closure(s, og, o)
                }) {
                    class[node as usize] = Some(if sign > 0 { Class::OnSame } else { Class::OnOpposite });
                    break;
                }
            }
        }
        i = j;
    }

    // Patches: nodes joined across edges that are not intersection segments.
    let mut dsu = Dsu((0..n as u32).collect());
    let is_cut = |u: u32, v: u32| {
        in_other[u as usize] != NONE
            && in_other[v as usize] != NONE
            && cuts.binary_search(&(u.min(v), u.max(v))).is_ok()
    };
    for (t, r) in side.slot.iter().enumerate() {
        if *r != u32::MAX {
            let base = side.node_start[t];
            for &(x, y) in &side.retri[*r as usize].unions {
                if class[(base + x) as usize].is_none() && class[(base + y) as usize].is_none() {
                    dsu.union(base + x, base + y);
                }
            }
        }
    }
    let map = |v: u32| if is_a { v } else { pool.bmap[v as usize] };
    // The sub-triangles along edge k of triangle t, in chain order: the triangle itself when it
    // was not retriangulated (one piece), else its retriangulation's list. Returned as a slice
    // plus the node offset, so the loop over every edge of the input allocates nothing.
    let subs = |t: u32, k: u8| -> (&[u32], u32) {
        let s = side.slot[t as usize];
        if s == u32::MAX {
            (&[0], side.node_start[t as usize])
        } else {
            (&side.retri[s as usize].edge_sub[k as usize], side.node_start[t as usize])
        }
    };
    for (uses, ends) in p.edge_uses.iter().zip(&p.edges) {
        let [(t1, k1), (t2, k2)] = *uses;
        let (sub1, base1) = subs(t1, k1);
        let (sub2, base2) = subs(t2, k2);
        if sub1.len() != sub2.len() {
            continue;
        }
        let m = sub1.len();
        for j in 0..m {
            let (n1, n2) = (base1 + sub1[j], base2 + sub2[m - 1 - j]);
            if class[n1 as usize].is_some() || class[n2 as usize].is_some() {
                continue;
            }
            // The piece's end ids: the edge's own ends when it is one piece, else the edge the
            // two sub-triangles share.
            let piece = if m == 1 {
                Some((map(ends[0]), map(ends[1])))
            } else {
                shared_edge(side.nodes[n1 as usize], side.nodes[n2 as usize])
            };
            let cut = match piece {
                Some((u, v)) => is_cut(u, v),
                None => true,
            };
            if !cut {
                dsu.union(n1, n2);
            }
        }
    }

    // One exact inside test per patch: from a vertex of this input that is not on the other
    // surface if the patch has one, else from a sub-triangle's centroid.
    let own_vertex = |v: u32| {
        if is_a {
            v < pool.na && pool.in_b[v as usize] == NONE
        } else {
            v >= pool.na && v < pool.na + pool.nb && pool.in_a[v as usize] == NONE
        }
    };
    let mut verdict: Vec<Option<bool>> = vec![None; n];
    let mut tried_centroid = vec![false; n];
    for pass in 0..2 {
        for node in 0..n as u32 {
            if class[node as usize].is_some() {
                continue;
            }
            let root = dsu.find(node);
            if verdict[root as usize].is_some() {
                continue;
            }
            let tri = side.nodes[node as usize];
            let q = if pass == 0 {
                match tri.iter().find(|&&v| own_vertex(v)) {
                    Some(&v) => pool.pos[v as usize],
                    None => continue,
                }
            } else {
                tried_centroid[root as usize] = true;
                (pool.pos[tri[0] as usize] + pool.pos[tri[1] as usize] + pool.pos[tri[2] as usize]) / 3.0
            };
            if let Some(w) = winding(q, other) {
                verdict[root as usize] = Some(w > 0);
            }
        }
    }
    let _ = tried_centroid;
    (0..n)
        .map(|node| {
            class[node].unwrap_or_else(|| {
                let root = dsu.find(node as u32);
                // A patch whose every test point lay exactly on the other surface has no area off
                // it; calling it outside is as good as any answer and keeps the output closed
                // only if the test was wrong, so it is counted by the caller's checks.
                if verdict[root as usize].unwrap_or(false) {
                    Class::Inside
                } else {
                    Class::Outside
                }
            })
        })
        .collect()
}

fn shared_edge(a: [u32; 3], b: [u32; 3]) -> Option<(u32, u32)> {
    let mut common = a.iter().copied().filter(|v| b.contains(v));
    match (common.next(), common.next(), common.next()) {
        (Some(u), Some(v), None) => Some((u, v)),
        _ => None,
    }
}

/// Winding number of the closed surface `o` about `q`, by a ray from `q` along +x perturbed
/// symbolically (see [`orient_yz_perturbed`]), so the ray never passes through an edge or a
/// vertex and every decision is exact. `None` when `q` lies on the surface.
fn winding(q: DVec3, o: &Prepared) -> Option<i32> {
    let mut w = 0;
    for (t, bx) in o.tris.iter().zip(&o.boxes) {
        if bx.hi.x < q.x || bx.lo.y > q.y || bx.hi.y < q.y || bx.lo.z > q.z || bx.hi.z < q.z {
            continue;
        }
        let [a, b, c] = t.p;
        // The sign of the triangle's normal's x component; zero for triangles parallel to the
        // ray, which the perturbed ray never meets.
        let nx = orient2(a, b, c, 0);
        if nx == 0 {
            continue;
        }
        if orient_yz_perturbed(a, b, q) != nx
            || orient_yz_perturbed(b, c, q) != nx
            || orient_yz_perturbed(c, a, q) != nx
        {
            continue;
        }
        // orient3 is -n.(q - a): the plane lies ahead of q (at larger x) exactly when its sign
        // equals that of n.x.
        let s = orient3(a, b, c, q);
        if s == 0 {
            return None;
        }
        if s == nx {
            w += nx as i32;
        }
    }
    Some(w)
}

/// Steps 2 to 6 on validated inputs.
pub fn run(a: &Prepared, b: &Prepared, op: Op) -> Result<Boolean, CsgError> {
    // Steps 2 and 3: pairs and their symbolic points.
    let scale = [a, b]
        .iter()
        .filter_map(|p| p.mesh.bounds())
        .map(|(lo, hi)| lo.abs().max(hi.abs()).max_element())
        .fold(f64::MIN_POSITIVE, f64::max);
    let pairs = all_pairs(a, b, merge_distance() * scale);
    let pool = build_pool(a, b, &pairs);
    // Step 4.
    let mut pool = pool;
    let (mut wa, mut wb) = rayon::join(|| make_works(a, &pool, &pairs, true), || make_works(b, &pool, &pairs, false));
    let all: Vec<&(u32, Work)> = wa.0.iter().chain(&wb.0).collect();
    if merge_close_points(&mut pool, &all, scale) {
        (wa, wb) = rayon::join(|| make_works(a, &pool, &pairs, true), || make_works(b, &pool, &pairs, false));
    }
    // A constructed point may round to a coordinate below what the 2D triangulation accepts
    // (spade: 1.8e-43) only for inputs near that range: refused, not a panic.
    let tiny = pool.pos.iter().filter(|p| p.to_array().iter().any(|&x| x != 0.0 && x.abs() < 1e-42)).count();
    if tiny > 0 {
        return Err(CsgError::Robustness { input: "the result", defects: tiny as u32 });
    }
    let mut cuts: Vec<(u32, u32)> = pairs
        .iter()
        .flat_map(|r| r.seg_a.iter().chain(&r.seg_b))
        .map(|s| {
            let (u, v) = (pool.id(&s[0]), pool.id(&s[1]));
            (u.min(v), u.max(v))
        })
        .collect();
    cuts.retain(|(u, v)| u != v);
    cuts.par_sort_unstable();
    cuts.dedup();
    let (sa, sb) = rayon::join(|| build_side(a, &pool, wa.0, wa.1, true), || build_side(b, &pool, wb.0, wb.1, false));
    let (sa, sb) = (sa?, sb?);
    // Step 5.
    let (ca, cb) = rayon::join(|| classify(a, b, &sa, &pool, &cuts, true), || classify(b, a, &sb, &pool, &cuts, false));
    // Step 6: selection. Coincident pieces are kept once, from A: where the normals agree the
    // solids lie on the same side, so the face bounds the union and the intersection and not
    // the difference; where they are opposite the solids touch from both sides, so the face is
    // interior to the union, bounds no volume of the intersection, and bounds the difference.
    let keep_a = |c: Class| match c {
        Class::Outside => matches!(op, Op::Union | Op::Difference),
        Class::Inside => matches!(op, Op::Intersection),
        Class::OnSame => matches!(op, Op::Union | Op::Intersection),
        Class::OnOpposite => matches!(op, Op::Difference),
    };
    let keep_b = |c: Class| match c {
        Class::Outside => matches!(op, Op::Union),
        Class::Inside => matches!(op, Op::Intersection | Op::Difference),
        Class::OnSame | Class::OnOpposite => false,
    };
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let mut provenance: Vec<Source> = Vec::new();
    for (node, c) in ca.iter().enumerate() {
        if keep_a(*c) {
            tris.push(sa.nodes[node]);
            provenance.push(Source { input: 0, face: sa.node_src[node] });
        }
    }
    let reverse = matches!(op, Op::Difference);
    for (node, c) in cb.iter().enumerate() {
        if keep_b(*c) {
            let t = sb.nodes[node];
            tris.push(if reverse { [t[0], t[2], t[1]] } else { t });
            provenance.push(Source { input: 1, face: sb.node_src[node] });
        }
    }
    let mut pos = pool.pos;
    let on_both: Vec<bool> = pool.in_a.iter().zip(&pool.in_b).map(|(x, y)| *x != NONE && *y != NONE).collect();
    // Pairing by angle first, by source where that leaves an edge used more than twice. Only
    // triangles with a corner on both surfaces are changed, so only they are kept for the retry.
    let marked = |v: u32| on_both[v as usize];
    let kept: Vec<(usize, [u32; 3])> =
        tris.iter().enumerate().filter(|(_, t)| t.iter().any(|&v| marked(v))).map(|(i, t)| (i, *t)).collect();
    let n_pos = pos.len();
    split_pinches(&mut tris, &provenance, &mut pos, &on_both, true);
    if overused_edge(&tris, &on_both) {
        for &(i, t) in &kept {
            tris[i] = t;
        }
        pos.truncate(n_pos);
        split_pinches(&mut tris, &provenance, &mut pos, &on_both, false);
    }
    verify_near_curves(&tris, &pos, &on_both)?;
    let face_ids: Vec<u32> = provenance
        .iter()
        .map(|s| if s.input == 0 { a.mesh.face_ids[s.face as usize] } else { b.mesh.face_ids[s.face as usize] })
        .collect();
    let mesh = TriMesh::from_pool(&pos, &tris, &face_ids);
    Ok(Boolean { mesh, provenance })
}

type HalfUse = (u64, bool, u8, u32, u8);

/// Pairs the forward uses (lower id to higher) of one edge with its backward uses so that each
/// pair bounds one wedge of solid. With one use each that is the only pairing. With more (two
/// solids touching along the edge, or a wedge of one reaching the other's face), the uses are
/// ordered by angle about the edge: a forward triangle's outward normal points towards
/// increasing angle (right-handed about the edge direction), so its solid lies just below its
/// angle and it pairs with the use just before it, which is backward in a consistent
/// configuration. The angles are computed in floating point; coincident faces, the only ties,
/// have already been reduced to one copy by the selection.
fn pair_edge_uses<'h>(
    fwd: &[&'h HalfUse],
    bwd: &[&'h HalfUse],
    tris: &[[u32; 3]],
    pos: &[DVec3],
) -> Vec<(&'h HalfUse, &'h HalfUse)> {
    if fwd.len() == 1 && bwd.len() == 1 {
        return vec![(fwd[0], bwd[0])];
    }
    if fwd.len() == bwd.len() && !fwd.is_empty() {
        let key = fwd[0].0;
        let (u, v) = ((key >> 32) as usize, (key & 0xFFFF_FFFF) as usize);
        let d = pos[v] - pos[u];
        let r1 = d.normalize().any_orthonormal_vector();
        let r2 = d.normalize().cross(r1);
        let angle = |h: &HalfUse| {
            let t = tris[h.3 as usize];
            let w = t[(h.4 as usize + 2) % 3];
            let e = pos[w as usize] - pos[u];
            e.dot(r2).atan2(e.dot(r1))
        };
        let mut all: Vec<(f64, &HalfUse)> = fwd.iter().chain(bwd).map(|h| (angle(h), *h)).collect();
        all.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(y.1)));
        let n = all.len();
        let pairs: Vec<_> = (0..n).filter(|&i| all[i].1 .1).map(|i| (all[i].1, all[(i + n - 1) % n].1)).collect();
        if pairs.iter().all(|(_, b)| !b.1) {
            return pairs;
        }
    }
    // Not a consistent configuration (only possible after a defect upstream): pair in order so
    // the closedness check reports the problem.
    fwd.iter().zip(bwd).map(|(f, b)| (*f, *b)).collect()
}

/// The other pairing of an edge's uses: A's with A's and B's with B's, as if the solids had been
/// pulled apart by an infinitesimal amount along the edge. Used where pairing by angle leaves a
/// pinch that vertex copies cannot separate.
fn pair_by_source<'h>(fwd: &[&'h HalfUse], bwd: &[&'h HalfUse]) -> Vec<(&'h HalfUse, &'h HalfUse)> {
    let mut used = vec![false; bwd.len()];
    let mut out = Vec::new();
    for f in fwd {
        let pick = (0..bwd.len()).find(|&m| !used[m] && bwd[m].2 == f.2).or_else(|| (0..bwd.len()).find(|&m| !used[m]));
        if let Some(m) = pick {
            used[m] = true;
            out.push((*f, bwd[m]));
        }
    }
    out
}

/// Step 6c: an invariant check of the output where it can go wrong. Away from the intersection
/// curves the output is made of input triangles (or exact sub-triangles of them) and inherits
/// the inputs' validity; every triangle that has a point on both surfaces as a corner is checked
/// here: each of its edges used once in each direction, and no two of them intersecting (by
/// `find_self_intersections`, exact) except where they touch only at copies of a split point. A
/// failure is reported as [`CsgError::Robustness`] instead of returning a mesh that is not valid.
fn verify_near_curves(tris: &[[u32; 3]], pos: &[DVec3], on_both: &[bool]) -> Result<(), CsgError> {
    let near = |v: u32| (v as usize) >= on_both.len() || on_both[v as usize];
    let band: Vec<[u32; 3]> = tris.iter().copied().filter(|t| t.iter().any(|&v| near(v))).collect();
    let mut half: Vec<(u64, bool)> = Vec::new();
    for tri in &band {
        for k in 0..3 {
            let (u, v) = (tri[k], tri[(k + 1) % 3]);
            if near(u) && near(v) {
                half.push((((u.min(v) as u64) << 32) | u.max(v) as u64, u < v));
            }
        }
    }
    half.sort_unstable();
    let mut bad = 0u32;
    let mut i = 0;
    while i < half.len() {
        let mut j = i;
        while j < half.len() && half[j].0 == half[i].0 {
            j += 1;
        }
        if j - i != 2 || half[i].1 == half[i + 1].1 {
            bad += 1;
        }
        i = j;
    }
    if bad == 0 && !band.is_empty() {
        let faces = vec![1; band.len()];
        let sub = TriMesh::from_pool(pos, &band, &faces);
        for (x, y) in aneumesh_core::intersect::find_self_intersections(&sub, 64) {
            let (s, t) = (sub.triangles[x as usize], sub.triangles[y as usize]);
            let at_copy =
                s.iter().any(|&u| t.iter().any(|&v| u != v && sub.positions[u as usize] == sub.positions[v as usize]));
            if !at_copy {
                bad += 1;
            }
        }
    }
    if bad > 0 {
        return Err(CsgError::Robustness { input: "the result", defects: bad });
    }
    Ok(())
}

/// Whether an edge at a marked point is still used by more than two triangles.
fn overused_edge(tris: &[[u32; 3]], on_both: &[bool]) -> bool {
    let marked = |v: u32| (v as usize) < on_both.len() && on_both[v as usize];
    let mut keys: Vec<u64> = Vec::new();
    for tri in tris {
        for k in 0..3 {
            let (u, v) = (tri[k], tri[(k + 1) % 3]);
            // Copies made by the split are appended beyond `on_both`: they count as marked.
            if marked(u) || marked(v) || u as usize >= on_both.len() || v as usize >= on_both.len() {
                keys.push(((u.min(v) as u64) << 32) | u.max(v) as u64);
            }
        }
    }
    keys.sort_unstable();
    keys.windows(3).any(|w| w[0] == w[2])
}

/// Step 6b: where the two inputs only touch (at a vertex, along an edge), the kept triangles of
/// both meet at a point or an edge without sharing a surface there. Such points are given one
/// copy per fan of triangles around them, and an edge used by more than two triangles is paired
/// up by angle (see `pair_edge_uses`), so the output is edge- and
/// vertex-manifold; the copies have the same coordinates. Only points on both surfaces can be
/// such pinches, so only their triangles are examined.
fn split_pinches(tris: &mut [[u32; 3]], prov: &[Source], pos: &mut Vec<DVec3>, on_both: &[bool], by_angle: bool) {
    let marked = |v: u32| (v as usize) < on_both.len() && on_both[v as usize];
    // Half-edges touching a marked point: (undirected key, direction, triangle, corner).
    let mut half: Vec<HalfUse> = Vec::new();
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            let (u, v) = (tri[k], tri[(k + 1) % 3]);
            if marked(u) || marked(v) {
                let key = ((u.min(v) as u64) << 32) | u.max(v) as u64;
                half.push((key, u < v, prov[t].input, t as u32, k as u8));
            }
        }
    }
    if half.is_empty() {
        return;
    }
    half.sort_unstable();
    let tris_ro: &[[u32; 3]] = tris;
    // Corner union-find: corner (t, k) is the use of tri[k] by triangle t.
    let mut dsu = Dsu((0..(tris.len() * 3) as u32).collect());
    let corner = |t: u32, k: u8| t * 3 + k as u32;
    let mut i = 0;
    while i < half.len() {
        let mut j = i;
        while j < half.len() && half[j].0 == half[i].0 {
            j += 1;
        }
        // Forward (lower id to higher) and backward uses, both sorted by (source, triangle).
        let fwd: Vec<_> = half[i..j].iter().filter(|h| h.1).collect();
        let bwd: Vec<_> = half[i..j].iter().filter(|h| !h.1).collect();
        let pairs = if by_angle { pair_edge_uses(&fwd, &bwd, tris_ro, pos) } else { pair_by_source(&fwd, &bwd) };
        for (f, b) in pairs {
            // Triangle f runs u -> v at corners kf, kf + 1; b runs v -> u at kb, kb + 1.
            let (tf, kf) = (f.3, f.4);
            let (tb, kb) = (b.3, b.4);
            dsu.union(corner(tf, kf), corner(tb, (kb + 1) % 3));
            dsu.union(corner(tf, (kf + 1) % 3), corner(tb, kb));
        }
        i = j;
    }
    // For each marked point, the first fan (lowest corner) keeps the id, others get copies.
    let mut corners_of: Vec<(u32, u32, u32)> = Vec::new();
    for (t, tri) in tris.iter().enumerate() {
        for (k, &v) in tri.iter().enumerate() {
            if marked(v) {
                let c = corner(t as u32, k as u8);
                corners_of.push((v, dsu.find(c), c));
            }
        }
    }
    corners_of.sort_unstable();
    let mut i = 0;
    while i < corners_of.len() {
        let v = corners_of[i].0;
        let mut j = i;
        while j < corners_of.len() && corners_of[j].0 == v {
            j += 1;
        }
        let mut roots: Vec<(u32, u32)> = corners_of[i..j].iter().map(|c| (c.1, c.2)).collect();
        // Fans ordered by their lowest corner.
        let mut firsts: Vec<(u32, u32)> = Vec::new();
        roots.sort_by_key(|r| r.1);
        for &(r, c) in &roots {
            if !firsts.iter().any(|f| f.0 == r) {
                firsts.push((r, c));
            }
        }
        if firsts.len() > 1 {
            for &(r, _) in &firsts[1..] {
                let copy = pos.len() as u32;
                pos.push(pos[v as usize]);
                for &(r2, c) in &roots {
                    if r2 == r {
                        tris[(c / 3) as usize][(c % 3) as usize] = copy;
                    }
                }
            }
        }
        i = j;
    }
}
