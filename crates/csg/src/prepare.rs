//! Step 1: validation of an input and the topology every later step uses (edge ids, the two
//! triangles of each edge, each triangle's edges, projection axes and boxes).

use crate::bvh::Aabb;
use crate::predicates::projection_axis;
use crate::CsgError;
use aneumesh_core::{check_closed_oriented, TriMesh};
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
    if mesh.triangles.is_empty() {
        // An empty mesh is the empty solid: a valid operand (the result of an earlier empty
        // boolean, for instance).
        return Ok(Prepared { mesh, tris: vec![], edges: vec![], edge_uses: vec![], boxes: vec![] });
    }
    check_closed_oriented(mesh).map_err(|e| CsgError::Invalid {
        input: which,
        problem: format!(
            "{e}; a boolean needs a closed, edge- and vertex-manifold, outward-oriented surface with no zero-area triangles"
        ),
    })?;

    // Edges by sorting the undirected edge keys of all triangle sides: deterministic ids, and the
    // closedness check above guarantees each key occurs exactly twice.
    let mut sides: Vec<(u64, u32)> = mesh
        .triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, tri)| {
            (0..3).map(move |k| {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                (((a.min(b) as u64) << 32) | a.max(b) as u64, (t * 3 + k) as u32)
            })
        })
        .collect();
    sides.par_sort_unstable();
    let n_edges = sides.len() / 2;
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
    let tris: Vec<Option<TriGeom>> = mesh
        .triangles
        .par_iter()
        .zip(tri_edges.par_iter())
        .map(|(t, e)| {
            let p = t.map(|v| mesh.positions[v as usize]);
            projection_axis(p[0], p[1], p[2]).map(|axis| TriGeom { v: *t, e: *e, p, axis })
        })
        .collect();
    // The closedness check compares a floating-point area with zero; exactly collinear corners
    // can still give a rounded cross product that is not zero, so the exact test is repeated.
    if let Some(t) = tris.iter().position(|t| t.is_none()) {
        return Err(CsgError::Invalid {
            input: which,
            problem: format!(
                "triangle {t} has exactly collinear corners (zero area); remove or collapse it before the boolean"
            ),
        });
    }
    let tris: Vec<TriGeom> = tris.into_iter().map(Option::unwrap).collect();
    let boxes = tris.iter().map(|t| Aabb::of(&t.p)).collect();
    Ok(Prepared { mesh, tris, edges, edge_uses, boxes })
}
