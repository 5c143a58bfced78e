//! Step 4: retriangulation of one intersected triangle with its intersection points and
//! segments as constraints, by spade's constrained Delaunay triangulation in the projection
//! along the triangle's dominant axis.
//!
//! The triangle's boundary is given as three chains (corner, the points on that edge in
//! canonical order, next corner), all constrained, so the sub-triangles along an edge are the
//! same edge pieces the neighbouring triangle sees. Rounded intersection points may sit a hair
//! inside an edge's line; the triangles spade then builds between the chain and its convex
//! hull are outside the boundary and are dropped by a flood fill from the hull.

use crate::predicates::{orient2, project};
use glam::DVec3;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// One triangle to retriangulate.
pub struct Work {
    /// Corner point ids, in the input's (outward, counter-clockwise) order.
    pub corners: [u32; 3],
    /// Points on edge k (corner k to corner k + 1), already ordered from corner k.
    pub on_edge: [Vec<u32>; 3],
    pub interior: Vec<u32>,
    /// Constraint segments (point ids) that are not along the triangle's boundary.
    pub segments: Vec<[u32; 2]>,
    pub axis: usize,
}

/// The sub-triangles and how they connect.
pub struct Retri {
    /// Outward oriented, global point ids.
    pub tris: Vec<[u32; 3]>,
    /// Pairs of local sub-triangle indices adjacent across an edge that is not a constraint.
    pub unions: Vec<(u32, u32)>,
    /// For each edge k, the local sub-triangle on each chain piece, in chain order.
    pub edge_sub: [Vec<u32>; 3],
    /// Points that could not be inserted as distinct vertices (they rounded onto another point in
    /// the projection) or constraints that had to be split at a crossing of rounded constraints.
    /// Zero in every case the tests cover; counted so that a failure is reported, not hidden.
    pub defects: u32,
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

pub fn retriangulate(w: &Work, pos: &[DVec3]) -> Retri {
    let axis = w.axis;
    let [c0, c1, c2] = w.corners.map(|c| pos[c as usize]);
    // Spade's faces are counter-clockwise in 2D; when the projection mirrors the triangle, its
    // sub-triangles are reversed to keep the input's outward orientation.
    let flip = orient2(c0, c1, c2, axis) < 0;
    let mut cdt = Cdt::new();
    let mut ids: Vec<u32> = Vec::new();
    let mut defects = 0;
    let insert = |cdt: &mut Cdt, ids: &mut Vec<u32>, defects: &mut u32, id: u32| -> FixedVertexHandle {
        let (x, y) = project(pos[id as usize], axis);
        let h = cdt.insert(Point2::new(x, y)).expect("finite coordinates in spade's range");
        if h.index() == ids.len() {
            ids.push(id);
        } else if ids[h.index()] != id {
            *defects += 1;
        }
        h
    };
    let mut chain: Vec<u32> = Vec::new();
    let mut chain_edge: Vec<(u32, u32, usize, usize)> = Vec::new();
    for k in 0..3 {
        chain.push(w.corners[k]);
        chain.extend_from_slice(&w.on_edge[k]);
        let start = chain.len() - w.on_edge[k].len() - 1;
        for j in 0..=w.on_edge[k].len() {
            let u = chain[start + j];
            let v = if j == w.on_edge[k].len() { w.corners[(k + 1) % 3] } else { chain[start + j + 1] };
            chain_edge.push((u.min(v), u.max(v), k, j));
        }
    }
    let handles: Vec<FixedVertexHandle> =
        chain.iter().map(|&id| insert(&mut cdt, &mut ids, &mut defects, id)).collect();
    for i in 0..handles.len() {
        let (h1, h2) = (handles[i], handles[(i + 1) % handles.len()]);
        if h1 == h2 {
            continue;
        }
        if cdt.can_add_constraint(h1, h2) {
            cdt.add_constraint(h1, h2);
        } else {
            defects += 1;
        }
    }
    let mut handle_of: Vec<(u32, FixedVertexHandle)> = chain.iter().copied().zip(handles.iter().copied()).collect();
    for &id in &w.interior {
        let h = insert(&mut cdt, &mut ids, &mut defects, id);
        handle_of.push((id, h));
    }
    for s in &w.segments {
        let find = |id: u32| handle_of.iter().find(|(i, _)| *i == id).map(|(_, h)| *h);
        let (Some(h1), Some(h2)) = (find(s[0]), find(s[1])) else {
            defects += 1;
            continue;
        };
        if h1 == h2 {
            continue;
        }
        if cdt.can_add_constraint(h1, h2) {
            cdt.add_constraint(h1, h2);
        } else {
            // Two constraints that meet only at an end in exact arithmetic can cross once their
            // points are rounded. Splitting creates a point the other mesh does not have, so
            // it is counted as a defect (the caller reports it); the constraint is skipped.
            defects += 1;
        }
    }
    if ids.len() < cdt.num_vertices() {
        defects += 1;
    }

    // Faces outside the boundary chain: reachable from the convex hull without crossing a
    // constraint edge.
    let nf = cdt.num_inner_faces();
    let mut outside = vec![false; nf + 1];
    let mut stack = Vec::new();
    for f in cdt.inner_faces() {
        for e in f.adjacent_edges() {
            if e.rev().face().is_outer() && !e.is_constraint_edge() && !outside[f.fix().index()] {
                outside[f.fix().index()] = true;
                stack.push(f.fix());
            }
        }
    }
    while let Some(fh) = stack.pop() {
        let f = cdt.face(fh);
        for e in f.adjacent_edges() {
            if e.is_constraint_edge() {
                continue;
            }
            if let Some(g) = e.rev().face().as_inner() {
                if !outside[g.fix().index()] {
                    outside[g.fix().index()] = true;
                    stack.push(g.fix());
                }
            }
        }
    }
    let mut local = vec![u32::MAX; nf + 1];
    let mut tris = Vec::new();
    for f in cdt.inner_faces() {
        if outside[f.fix().index()] {
            continue;
        }
        local[f.fix().index()] = tris.len() as u32;
        let v = f.vertices().map(|h| ids.get(h.fix().index()).copied().unwrap_or(u32::MAX));
        tris.push(if flip { [v[0], v[2], v[1]] } else { v });
    }
    let mut unions = Vec::new();
    let mut edge_sub: [Vec<u32>; 3] = [
        vec![u32::MAX; w.on_edge[0].len() + 1],
        vec![u32::MAX; w.on_edge[1].len() + 1],
        vec![u32::MAX; w.on_edge[2].len() + 1],
    ];
    for f in cdt.inner_faces() {
        let me = local[f.fix().index()];
        if me == u32::MAX {
            continue;
        }
        for e in f.adjacent_edges() {
            let [u, v] = [e.from(), e.to()].map(|h| ids.get(h.fix().index()).copied().unwrap_or(u32::MAX));
            if let Some(&(_, _, k, j)) = chain_edge.iter().find(|c| c.0 == u.min(v) && c.1 == u.max(v)) {
                edge_sub[k][j] = me;
                continue;
            }
            if e.is_constraint_edge() {
                continue;
            }
            if let Some(g) = e.rev().face().as_inner() {
                let other = local[g.fix().index()];
                if other != u32::MAX && me < other {
                    unions.push((me, other));
                }
            }
        }
    }
    if edge_sub.iter().any(|s| s.contains(&u32::MAX)) || tris.iter().any(|t| t.contains(&u32::MAX)) {
        defects += 1;
    }
    Retri { tris, unions, edge_sub, defects }
}
