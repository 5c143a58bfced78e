//! Clean-up after booleans of solids that share coplanar end caps: the vertices a boolean
//! added on straight rims are removed ([`remove_rim_splits`]) in every region at once, so that
//! touching regions stay conforming. The caller says what the booleans' input triangles were
//! ([`Sources`]): which are end caps, and where they lie.

use aneumesh_core::{Tolerances, TriMesh};
use glam::{DVec2, DVec3};
use std::collections::{BTreeMap, BTreeSet, HashSet};

/// The input triangles of the booleans, by source id (the face id every input triangle was
/// given, which the booleans carry to each piece).
#[derive(Clone, Debug, Default)]
pub struct Sources {
    /// The corners of each source triangle.
    pub corners: Vec<[DVec3; 3]>,
    /// For an end-cap triangle, the caller's id of its cap kind (pieces of caps of different
    /// kinds are never merged); `None` for a tube triangle.
    pub cap: Vec<Option<u32>>,
    /// Every vertex of the inputs: these are never removed.
    pub points: Vec<DVec3>,
}

/// The quality of a triangle: 4 sqrt(3) area / sum of squared edge lengths, 1 for equilateral,
/// 0 for degenerate.
pub fn triangle_quality(p: [DVec3; 3]) -> f64 {
    let area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
    let sq = (p[1] - p[0]).length_squared() + (p[2] - p[1]).length_squared() + (p[0] - p[2]).length_squared();
    4.0 * 3f64.sqrt() * area / sq
}

/// Exact bits of a point, with -0.0 read as 0.0, so that equal points have equal keys.
pub fn point_bits(p: DVec3) -> [u64; 3] {
    [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()]
}

/// A triangle of a region being edited: corners and source id (the face id before tagging),
/// `None` once it has been replaced.
type LiveTriangle = Option<([u32; 3], u32)>;

/// The triangles (corners, source id) that replace one split vertex's fan in one region.
type RimPlan = Vec<([u32; 3], u32)>;

/// One region during `remove_rim_splits`: its triangles and, per vertex, the live triangles
/// around it.
struct RimWork {
    tris: Vec<LiveTriangle>,
    star: Vec<Vec<usize>>,
}

/// Step 5: removes the vertices the booleans added on straight rims, in every region at once.
///
/// Where solids share coplanar end caps, a boolean cuts the lumen's rim (the edge between its
/// cap and its tube) wherever an edge of the other solid's cap crosses it, and splits the tube
/// triangle at the rim to match. Such a split vertex P is not needed: its triangles lie in two
/// planes only, the cap's and its one source tube triangle's, and P lies on the straight rim
/// edge between its two neighbours along the rim. In each plane the triangles around P form a
/// fan whose outer chain, closed by the straight edge through P, bounds the same polygon without
/// P, so the fan is replaced by a triangulation of that chain (`triangulate_chain`). Without this
/// the cap's boundary keeps the splits (308 edges instead of 112 on the sample, down to 1/170 of
/// the ring's edge), and no triangulation of the cap that keeps them can avoid slivers.
///
/// Vertices are visited in the order of their exact coordinates. A vertex is removed only if it
/// qualifies in every region that has it, and the triangulation of its tube chain depends only on
/// the chain's points and the source triangle's plane, so a tube piece on an interface (the lumen
/// wall, seen from the lumen and from the wall) is replaced by the same triangles on both sides
/// and the interface stays conforming. Vertices of the input solids are never removed. Returns
/// the number of vertices removed from each region.
pub fn remove_rim_splits(meshes: &mut [TriMesh], src: &Sources, tol: &Tolerances) -> Vec<usize> {
    let input: HashSet<[u64; 3]> = src.points.iter().map(|&p| point_bits(p)).collect();
    let size = meshes.iter().flat_map(|m| m.positions.iter()).map(|p| p.abs().max_element()).fold(0.0f64, f64::max);
    // The narrow phase snaps within this distance; a constructed point that far from the rim's
    // line is on it.
    let near = tol.boolean_snap * size.max(1.0);
    let mut work: Vec<RimWork> = meshes
        .iter()
        .map(|m| {
            let mut star = vec![Vec::new(); m.positions.len()];
            for (t, tri) in m.triangles.iter().enumerate() {
                for &v in tri {
                    star[v as usize].push(t);
                }
            }
            RimWork { tris: m.triangles.iter().zip(&m.face_ids).map(|(&t, &f)| Some((t, f))).collect(), star }
        })
        .collect();
    let mut candidates: BTreeMap<[u64; 3], Vec<(usize, u32)>> = BTreeMap::new();
    for (r, m) in meshes.iter().enumerate() {
        for (v, &p) in m.positions.iter().enumerate() {
            let key = point_bits(p);
            if !input.contains(&key) {
                candidates.entry(key).or_default().push((r, v as u32));
            }
        }
    }
    let mut removed = vec![0; meshes.len()];
    for copies in candidates.values() {
        // A point a boolean split into copies in one region (touching solids) is left alone.
        if (1..copies.len()).any(|k| copies[..k].iter().any(|c| c.0 == copies[k].0)) {
            continue;
        }
        let plans: Option<Vec<RimPlan>> =
            copies.iter().map(|&(r, v)| rim_split_plan(&meshes[r], &work[r], v, src, near)).collect();
        let Some(plans) = plans else { continue };
        for (&(r, v), plan) in copies.iter().zip(plans) {
            let w = &mut work[r];
            for t in std::mem::take(&mut w.star[v as usize]) {
                let (tri, _) = w.tris[t].take().expect("a live triangle");
                for u in tri {
                    w.star[u as usize].retain(|&s| s != t);
                }
            }
            for (tri, g) in plan {
                let t = w.tris.len();
                w.tris.push(Some((tri, g)));
                for u in tri {
                    w.star[u as usize].push(t);
                }
            }
            removed[r] += 1;
        }
    }
    for (m, w) in meshes.iter_mut().zip(&work) {
        let (triangles, face_ids): (Vec<[u32; 3]>, Vec<u32>) = w.tris.iter().flatten().copied().unzip();
        *m = TriMesh::from_pool(&m.positions, &triangles, &face_ids);
    }
    removed
}

/// The triangles (with source ids) that replace vertex `v`'s fan in one region, or `None` when
/// `v` is not a split vertex on a straight rim (see `remove_rim_splits`).
fn rim_split_plan(m: &TriMesh, w: &RimWork, v: u32, src: &Sources, near: f64) -> Option<RimPlan> {
    let star = &w.star[v as usize];
    if star.len() < 4 {
        return None;
    }
    let is_cap = |g: u32| src.cap[g as usize].is_some();
    // The fan around v: the corner after v -> (the corner after that, triangle).
    let mut next: BTreeMap<u32, (u32, usize)> = BTreeMap::new();
    let mut tube_source = None;
    for &t in star {
        let (tri, g) = w.tris[t].expect("a live triangle");
        let k = tri.iter().position(|&u| u == v)?;
        if next.insert(tri[(k + 1) % 3], (tri[(k + 2) % 3], t)).is_some() {
            return None;
        }
        if !is_cap(g) {
            if tube_source.is_some_and(|s| s != g) {
                return None;
            }
            tube_source = Some(g);
        }
    }
    let tube_source = tube_source?;
    // One cycle through every triangle of the star (a disk around v).
    let start = *next.keys().next()?;
    let mut order = Vec::with_capacity(star.len());
    let mut at = start;
    for _ in 0..star.len() {
        let &(b, t) = next.get(&at)?;
        order.push((at, b, t));
        at = b;
    }
    if at != start {
        return None;
    }
    let cap_of = |k: usize| is_cap(w.tris[order[k].2].expect("a live triangle").1);
    let n = order.len();
    let changes: Vec<usize> = (0..n).filter(|&k| cap_of(k) != cap_of((k + n - 1) % n)).collect();
    if changes.len() != 2 {
        return None;
    }
    let pos = |u: u32| m.positions[u as usize];
    let p = pos(v);
    let mut out = Vec::new();
    let mut rim = Vec::new();
    for run in 0..2 {
        let (from, to) = (changes[run], changes[(run + 1) % 2]);
        let len = (to + n - from) % n;
        let tris: Vec<(u32, u32, usize)> = (0..len).map(|j| order[(from + j) % n]).collect();
        let chain: Vec<u32> = std::iter::once(tris[0].0).chain(tris.iter().map(|x| x.1)).collect();
        rim.push((chain[0], chain[chain.len() - 1]));
        let sources: BTreeSet<u32> = tris.iter().map(|x| w.tris[x.2].expect("a live triangle").1).collect();
        let g = *sources.iter().next().expect("a run has triangles");
        // The run's plane is its source triangle's: every point of the run must lie on it.
        let [a, b, c] = src.corners[g as usize];
        let normal = (b - a).cross(c - a).normalize_or_zero();
        if normal == DVec3::ZERO || chain.iter().any(|&u| normal.dot(pos(u) - p).abs() > near) {
            return None;
        }
        // The pieces of one cap may come from several solids' coplanar caps; they must all be
        // one kind of cap, facing the same way.
        if cap_of(from) {
            let face = |g: u32| {
                let [a, b, c] = src.corners[g as usize];
                (src.cap[g as usize], (b - a).cross(c - a).dot(normal) > 0.0)
            };
            if sources.iter().any(|&h| face(h) != face(g)) {
                return None;
            }
        } else if g != tube_source {
            return None;
        }
        // Whether the region's triangles face along the source's normal: the fan's area vector
        // says, far from zero.
        let area: DVec3 = tris.iter().map(|&(x, y, _)| (pos(x) - p).cross(pos(y) - p)).sum();
        let along = area.dot(normal) > 0.0;
        out.extend(triangulate_chain(m, &chain, normal, along)?.into_iter().map(|t| (t, g)));
    }
    // Both runs end at the same two rim neighbours, and v lies on the straight edge between them.
    let (a, b) = rim[0];
    if rim[1] != (b, a) {
        return None;
    }
    let (pa, pb) = (pos(a), pos(b));
    let d = pb - pa;
    let t = (p - pa).dot(d) / d.length_squared();
    if !(t > 0.0 && t < 1.0) || (p - (pa + t * d)).length() > near {
        return None;
    }
    Some(out)
}

/// A 2D frame (e1, e2) of the plane with unit normal `normal`: e1 from the axis least aligned
/// with the normal, e2 = normal x e1, so that counter-clockwise in the frame is counter-clockwise
/// seen from the side the normal points to, and a plane normal to an axis gets that plane's own
/// axes (then u e1 + v e2 leaves the third coordinate alone).
pub fn plane_frame(normal: DVec3) -> (DVec3, DVec3) {
    let a = normal.abs();
    let axis = if a.x <= a.y && a.x <= a.z {
        0
    } else if a.y <= a.z {
        1
    } else {
        2
    };
    let e1 = (DVec3::AXES[axis] - normal * normal[axis]).normalize();
    (e1, normal.cross(e1))
}

/// Triangulates the polygon `chain` (closed by its last-to-first edge) in the plane with unit
/// normal `normal`, by ear clipping. `along` says whether the chain runs counter-clockwise seen
/// from the side `normal` points to; the triangles come out in the chain's own orientation.
///
/// The result depends only on the polygon's points, not on where its list starts nor on which
/// way it runs: the chain is turned counter-clockwise about `normal`, each step clips the valid
/// ear of best quality (ties broken by the tip's exact coordinates), and the triangles are turned
/// back. So the same fan seen from two regions (an interface, listed in opposite orders) gets the
/// same triangles. Returns `None` when some step finds no valid ear (a nearly degenerate fan,
/// which is then left as it is).
fn triangulate_chain(m: &TriMesh, chain: &[u32], normal: DVec3, along: bool) -> Option<Vec<[u32; 3]>> {
    let mut poly: Vec<u32> = chain.to_vec();
    if !along {
        poly.reverse();
    }
    let (e1, e2) = plane_frame(normal);
    let flat = |u: u32| {
        let q = m.positions[u as usize];
        DVec2::new(q.dot(e1), q.dot(e2))
    };
    let orient = |a: DVec2, b: DVec2, c: DVec2| (b - a).perp_dot(c - a);
    let mut out = Vec::new();
    while poly.len() >= 3 {
        let k = poly.len();
        let mut best: Option<(f64, [u64; 3], usize)> = None;
        for i in 0..k {
            let (u, x, y) = (poly[(i + k - 1) % k], poly[i], poly[(i + 1) % k]);
            let (a, b, c) = (flat(u), flat(x), flat(y));
            if orient(a, b, c) <= 0.0 {
                continue;
            }
            // No other corner of the polygon in the ear or on its sides.
            let blocked = poly.iter().filter(|&&z| z != u && z != x && z != y).any(|&z| {
                let q = flat(z);
                orient(a, b, q) >= 0.0 && orient(b, c, q) >= 0.0 && orient(c, a, q) >= 0.0
            });
            if blocked {
                continue;
            }
            let q = triangle_quality([u, x, y].map(|z| m.positions[z as usize]));
            let key = point_bits(m.positions[x as usize]);
            if best.is_none_or(|(bq, bk, _)| q > bq || (q == bq && key < bk)) {
                best = Some((q, key, i));
            }
        }
        let (_, _, i) = best?;
        let tri = [poly[(i + k - 1) % k], poly[i], poly[(i + 1) % k]];
        out.push(if along { tri } else { [tri[0], tri[2], tri[1]] });
        poly.remove(i);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::tube;
    use crate::{boolean, Op};
    use aneumesh_core::check_closed_oriented;

    /// Each triangle's face id becomes its global source id; returns the sources.
    fn number(meshes: &mut [&mut TriMesh]) -> Sources {
        let mut src = Sources::default();
        for m in meshes.iter_mut() {
            for (t, f) in m.face_ids.iter_mut().enumerate() {
                let tri = m.triangles[t];
                src.corners.push(tri.map(|u| m.positions[u as usize]));
                // tube(): face 1 is the wall, 2 and 3 the caps.
                src.cap.push((*f != 1).then_some(*f));
                *f = (src.corners.len() - 1) as u32;
            }
            src.points.extend_from_slice(&m.positions);
        }
        src
    }

    /// The sorted exact corners of every triangle whose source is in `ids`.
    fn keys(m: &TriMesh, ids: std::ops::Range<u32>) -> Vec<[[u64; 3]; 3]> {
        let mut k: Vec<[[u64; 3]; 3]> = (0..m.triangles.len())
            .filter(|&t| ids.contains(&m.face_ids[t]))
            .map(|t| {
                let mut c = m.triangles[t].map(|u| point_bits(m.positions[u as usize]));
                c.sort_unstable();
                c
            })
            .collect();
        k.sort_unstable();
        k
    }

    /// Two coaxial tubes sharing their cap planes, as a lumen inside a wall: the outer tube's cap
    /// fan cuts the inner tube's rims, and the clean-up takes those cuts out again in both regions
    /// alike, keeping volumes, closedness and the shared interface.
    #[test]
    fn rim_splits_of_coplanar_caps_are_removed_in_both_regions() {
        let (mut outer, mut inner) = (tube(12, 1, 2.0, 0.0, 1.0, 1), tube(7, 1, 1.0, 0.0, 1.0, 1));
        let src = number(&mut [&mut outer, &mut inner]);
        let lumen = boolean(&outer, &inner, Op::Intersection).unwrap().mesh;
        let wall = boolean(&outer, &inner, Op::Difference).unwrap().mesh;
        let on_rim = |m: &TriMesh| {
            m.positions
                .iter()
                .filter(|p| (p.z == 0.0 || p.z == 1.0) && (p.truncate().length() - 1.0).abs() < 0.2)
                .count()
        };
        let (split_lumen, split_wall) = (on_rim(&lumen), on_rim(&wall));
        assert!(split_lumen > 14, "the booleans split the rims ({split_lumen} rim points)");
        let mut meshes = vec![lumen, wall];
        let before: Vec<f64> = meshes.iter().map(TriMesh::signed_volume).collect();
        let removed = remove_rim_splits(&mut meshes, &src, &Tolerances::default());
        assert_eq!(removed, vec![split_lumen - 14, split_wall - 14], "each region keeps the 2 x 7 input rim points");
        for (m, v) in meshes.iter().zip(before) {
            check_closed_oriented(m).unwrap();
            assert!((m.signed_volume() - v).abs() <= 1e-12 * v, "{} vs {v}", m.signed_volume());
            assert_eq!(on_rim(m), 14);
        }
        // The inner tube's pieces are the same triangles in both regions.
        let inner_ids = (outer.triangles.len() as u32)..(src.corners.len() as u32);
        let inner_wall_ids: Vec<u32> = inner_ids.clone().filter(|&g| src.cap[g as usize].is_none()).collect();
        let (lo, hi) = (inner_wall_ids[0], inner_wall_ids[inner_wall_ids.len() - 1] + 1);
        assert_eq!(keys(&meshes[0], lo..hi), keys(&meshes[1], lo..hi));
        assert!(!keys(&meshes[0], lo..hi).is_empty());
    }
}
