//! Step 1: validation of an input (the checks of `aneumesh_core::check_closed_oriented`, done on
//! the sorted edge list the topology needs anyway) and the topology every later step uses (edge ids, the two
//! triangles of each edge, each triangle's edges, projection axes and boxes).

use crate::bvh::Aabb;
use crate::CsgError;
use aneumesh_core::TriMesh;
use glam::DVec3;
use rayon::prelude::*;

/// One input triangle: vertex ids, edge ids (edge k joins `v[k]` and `v[(k + 1) % 3]`), corner
/// positions and an axis whose projection keeps it non-degenerate.
#[derive(Clone, Copy, Debug)]
pub struct TriGeom {
    pub v: [u32; 3],
    pub e: [u32; 3],
    pub p: [DVec3; 3],
    pub axis: usize,
    /// When all three corners share coordinate k (the triangle lies in the plane x_k = c, as
    /// the caps and boxes of a model usually do): (k, sign of the normal's k component). Then
    /// the side of a point is a comparison of its k coordinate with c, not an orientation,
    /// which matters because an exactly coplanar orientation is the slowest case of the
    /// adaptive predicate.
    pub flat: Option<(u8, i8)>,
    /// The normal `(p[1] - p[0]) x (p[2] - p[0])` rounded to f64 (its length and error bound
    /// are recomputed where needed, which is cheaper than storing them for every triangle).
    pub n: DVec3,
    /// The sign of the triangle's orientation in its projection (`orient2` of its corners along
    /// `axis`, never zero): the side of each edge line that the interior lies on.
    pub ccw: i8,
}

impl TriGeom {
    /// The triangle's geometry; `ccw` is zero when its corners are exactly collinear (no
    /// projection keeps it non-degenerate), which validation rejects. The axis of the largest
    /// floating-point normal component is tried first; only exact signs decide.
    pub fn new(v: [u32; 3], e: [u32; 3], p: [DVec3; 3]) -> TriGeom {
        let (d1, d2) = (p[1] - p[0], p[2] - p[0]);
        let n = d1.cross(d2);
        let m = n.abs();
        let first = if m.x >= m.y && m.x >= m.z {
            0
        } else if m.y >= m.z {
            1
        } else {
            2
        };
        let (axis, ccw) = [first, (first + 1) % 3, (first + 2) % 3]
            .into_iter()
            .map(|axis| (axis, crate::predicates::orient2(p[0], p[1], p[2], axis)))
            .find(|&(_, s)| s != 0)
            .unwrap_or((first, 0));
        // A triangle in the plane x_k = c has a rounded normal along e_k exactly (the other two
        // components are products with exact zeros), so its projection axis is k.
        let flat = (p[0][axis] == p[1][axis] && p[1][axis] == p[2][axis]).then_some((axis as u8, ccw));
        TriGeom { v, e, p, axis, flat, n, ccw }
    }

    /// A bound on the rounding error of each component of `n`: each is a difference of two
    /// products of rounded differences, off by at most a few ulps of |d1| |d2|, bounded generously.
    pub fn n_err(&self) -> f64 {
        1e-15 * (self.p[1] - self.p[0]).abs().max_element() * (self.p[2] - self.p[0]).abs().max_element()
    }

    /// The sign of `predicates::orient3(p[0], p[1], p[2], q)` (positive below the plane), snapped
    /// to zero when `q` lies within `tol` of the triangle's plane. By a comparison when the
    /// triangle lies in an axis plane (orient3 is `-n.(q - p[0])`, and `n = n_k e_k` there); else
    /// by the rounded normal with an error bound, falling back to the exact predicate only when
    /// the rounded value cannot decide (see `snapped_sign`).
    pub fn side(&self, q: DVec3, tol: f64) -> i8 {
        use crate::predicates::{orient3_value, sign, snapped_sign};
        match self.flat {
            Some((k, s)) => {
                let d = q[k as usize] - self.p[0][k as usize];
                if d.abs() <= tol {
                    0
                } else {
                    -s * sign(d)
                }
            }
            None => {
                let w = q - self.p[0];
                let fast = -self.n.dot(w);
                let thr = tol * self.n.length();
                let err = (self.n_err() + 1e-15 * self.n.abs().max_element()) * w.abs().element_sum();
                snapped_sign(fast, err, thr, || orient3_value(self.p[0], self.p[1], self.p[2], q))
            }
        }
    }
}

pub struct Prepared<'a> {
    pub mesh: &'a TriMesh,
    pub tris: Vec<TriGeom>,
    /// Endpoints of each edge, lower vertex id first (the canonical direction used wherever an
    /// edge's points are ordered or constructed, so both triangles of an edge agree bit for bit).
    pub edges: Vec<[u32; 2]>,
    /// The two (triangle, local edge index) uses of each edge.
    pub edge_uses: Vec<[(u32, u8); 2]>,
    pub boxes: Vec<Aabb>,
}

/// The smallest non-zero coordinate magnitude an input may have.
pub const MIN_COORD: f64 = 1e-40;
/// The largest coordinate magnitude an input may have.
pub const MAX_COORD: f64 = 1e30;

/// Validates `mesh` (named `which` in messages) and builds its topology.
pub fn prepare<'a>(mesh: &'a TriMesh, which: &'static str) -> Result<Prepared<'a>, CsgError> {
    if mesh.face_ids.len() != mesh.triangles.len() {
        return Err(CsgError::Invalid {
            input: which,
            problem: format!(
                "{} face ids for {} triangles; push triangles with TriMesh::push_triangle, which keeps them in step",
                mesh.face_ids.len(),
                mesh.triangles.len()
            ),
        });
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(CsgError::Invalid {
            input: which,
            problem: format!(
                "vertex {i} has a non-finite coordinate {:?}; remove NaN or infinite values upstream",
                mesh.positions[i]
            ),
        });
    }
    // The retriangulation's 2D coordinates are the input's (spade accepts magnitudes from
    // 1.8e-43 to 3.4e38, and 0); a cut's prism is a few times the input's size.
    if let Some((i, x)) = mesh
        .positions
        .iter()
        .enumerate()
        .flat_map(|(i, p)| p.to_array().map(|x| (i, x)))
        .find(|&(_, x)| x != 0.0 && !(MIN_COORD..=MAX_COORD).contains(&x.abs()))
    {
        return Err(CsgError::Invalid {
            input: which,
            problem: format!(
                "vertex {i} has the coordinate {x:e}, outside the range booleans compute in (0, or magnitudes from {MIN_COORD:e} to {MAX_COORD:e} mm); rescale the input"
            ),
        });
    }
    if mesh.triangles.is_empty() {
        // An empty mesh is the empty solid: a valid operand (the result of an earlier empty
        // boolean, for instance).
        return Ok(Prepared { mesh, tris: vec![], edges: vec![], edge_uses: vec![], boxes: vec![] });
    }
    let invalid = |problem: String| {
        CsgError::Invalid {
        input: which,
        problem: format!(
            "{problem}; a boolean needs a closed, edge- and vertex-manifold, outward-oriented surface with no zero-area triangles"
        ),
    }
    };
    let nv = mesh.positions.len() as u32;
    for (i, t) in mesh.triangles.iter().enumerate() {
        if t.iter().any(|&v| v >= nv) {
            return Err(invalid(format!("triangle {i} refers to a vertex that does not exist")));
        }
        if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
            return Err(invalid(format!("triangle {i} repeats a vertex")));
        }
    }
    let sides = sorted_sides(&mesh.triangles, mesh.positions.len());
    // The same checks as `aneumesh_core::check_closed_oriented`, on the sorted sides (which the
    // topology needs anyway) rather than a hash map: every undirected edge used exactly twice,
    // in opposite directions.
    let n_edges = sides.len() / 2;
    let direction = |s: u32| {
        let t = &mesh.triangles[(s / 3) as usize];
        t[(s % 3) as usize] < t[((s % 3 + 1) % 3) as usize]
    };
    let mut i = 0;
    while i < sides.len() {
        let mut j = i + 1;
        while j < sides.len() && sides[j].0 == sides[i].0 {
            j += 1;
        }
        let (a, b) = ((sides[i].0 >> 32) as u32, sides[i].0 as u32);
        if j - i != 2 {
            return Err(invalid(format!(
                "edge {a}-{b} is used by {} triangles (a closed 2-manifold needs exactly 2)",
                j - i
            )));
        }
        if direction(sides[i].1) == direction(sides[i + 1].1) {
            return Err(invalid(format!("triangles on edge {a}-{b} are inconsistently oriented")));
        }
        i = j;
    }
    let mut edges = Vec::with_capacity(n_edges);
    let mut edge_uses = Vec::with_capacity(n_edges);
    let mut tri_edges = vec![[0u32; 3]; mesh.triangles.len()];
    for (e, pair) in sides.chunks_exact(2).enumerate() {
        debug_assert_eq!(pair[0].0, pair[1].0);
        let key = pair[0].0;
        edges.push([(key >> 32) as u32, key as u32]);
        let use_of = |s: u32| (s / 3, (s % 3) as u8);
        edge_uses.push([use_of(pair[0].1), use_of(pair[1].1)]);
        for &(_, s) in pair {
            tri_edges[(s / 3) as usize][(s % 3) as usize] = e as u32;
        }
    }
    // Vertex-manifold: the triangles around each vertex form one fan. Corners (triangle, k) of
    // the same vertex are joined across each edge; a vertex whose corners end in two sets is a
    // pinch point.
    let mut dsu: Vec<u32> = (0..(mesh.triangles.len() * 3) as u32).collect();
    fn find(d: &mut [u32], mut x: u32) -> u32 {
        while d[x as usize] != x {
            let p = d[d[x as usize] as usize];
            d[x as usize] = p;
            x = p;
        }
        x
    }
    for pair in sides.chunks_exact(2) {
        let (s1, s2) = (pair[0].1, pair[1].1);
        let next = |s: u32| s / 3 * 3 + (s % 3 + 1) % 3;
        // s1 runs u -> v from corner s1 to next(s1); s2 runs v -> u.
        for (x, y) in [(s1, next(s2)), (next(s1), s2)] {
            let (rx, ry) = (find(&mut dsu, x), find(&mut dsu, y));
            dsu[rx.max(ry) as usize] = rx.min(ry);
        }
    }
    let mut fan_of = vec![u32::MAX; mesh.positions.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for (k, &v) in tri.iter().enumerate() {
            let r = find(&mut dsu, (t * 3 + k) as u32);
            if fan_of[v as usize] == u32::MAX {
                fan_of[v as usize] = r;
            } else if fan_of[v as usize] != r {
                return Err(invalid(format!("vertex {v} joins separate fans of triangles (pinch point)")));
            }
        }
    }
    let tris: Vec<TriGeom> = mesh
        .triangles
        .par_iter()
        .zip(tri_edges.par_iter())
        .map(|(t, e)| TriGeom::new(*t, *e, t.map(|v| mesh.positions[v as usize])))
        .collect();
    // The closedness check compares a floating-point area with zero; exactly collinear corners
    // can still give a rounded cross product that is not zero, so the exact test is repeated.
    if let Some(t) = tris.iter().position(|t| t.ccw == 0) {
        return Err(CsgError::Invalid {
            input: which,
            problem: format!(
                "triangle {t} has exactly collinear corners (zero area); remove or collapse it before the boolean"
            ),
        });
    }
    // Outward: positive enclosed volume (summed about the first vertex; only the sign matters,
    // and a closed surface's volume does not depend on the reference point). The triple product
    // (p0 - o) . ((p1 - o) x (p2 - o)) equals (p0 - o) . n.
    let o = mesh.positions[mesh.triangles[0][0] as usize];
    let volume: f64 = tris.par_iter().map(|t| (t.p[0] - o).dot(t.n)).sum::<f64>() / 6.0;
    // NaN (a non-finite sum) is rejected too.
    if volume.is_nan() || volume <= 0.0 {
        return Err(invalid(format!("enclosed volume {volume} is not positive: normals point inwards")));
    }
    let boxes = tris.par_iter().map(|t| Aabb::of(&t.p)).collect();
    Ok(Prepared { mesh, tris, edges, edge_uses, boxes })
}

/// The sides (edge key, side index `3 t + k`) of all triangles, sorted by key, then side: the
/// key is (lower vertex id, higher vertex id) packed in a u64. A counting sort on the lower id
/// (the key's high half), scattering straight from the triangles, followed by sorting each
/// vertex's handful of entries: several times faster than a comparison sort of the whole list,
/// with the same result.
fn sorted_sides(triangles: &[[u32; 3]], n_vertices: usize) -> Vec<(u64, u32)> {
    let mut start = vec![0u32; n_vertices + 1];
    for t in triangles {
        for k in 0..3 {
            start[t[k].min(t[(k + 1) % 3]) as usize + 1] += 1;
        }
    }
    for v in 0..n_vertices {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut out = vec![(0u64, 0u32); triangles.len() * 3];
    for (i, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let slot = &mut fill[a.min(b) as usize];
            out[*slot as usize] = (((a.min(b) as u64) << 32) | a.max(b) as u64, (i * 3 + k) as u32);
            *slot += 1;
        }
    }
    for v in 0..n_vertices {
        let bucket = &mut out[start[v] as usize..start[v + 1] as usize];
        if bucket.len() > 1 {
            bucket.sort_unstable();
        }
    }
    out
}
