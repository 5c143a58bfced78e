//! Boundary representations of the layered solids: vertices, edges on curves, faces on
//! surfaces bounded by loops of oriented edges, one closed shell per solid. The writers
//! (`step`, `iges`) serialise this structure; `layer_solid` builds it for one region of a loft.

use crate::nurbs::{Curve, Surface};
use crate::tube::{Plane, Tube};
use glam::{DVec3, DVec4};

/// An edge: a curve from vertex `start` to vertex `end` (equal for a closed ring), and its
/// curves in the parameter planes of the faces that use it (x, y homogeneous, z = 0), on the
/// 3D curve's own parameter, so an importer need not project them (OpenCASCADE's projections
/// are approximations, which its mass properties then inherit). A seam has two on one face:
/// the one of its forward use first.
#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    pub curve: Curve,
    pub start: usize,
    pub end: usize,
    pub pcurves: Vec<(usize, Curve)>,
}

/// The straight parameter-plane curve from `p0` at `t0` to `p1` at `t1`.
fn line2(p0: (f64, f64), p1: (f64, f64), t0: f64, t1: f64) -> Curve {
    Curve {
        degree: 1,
        knots: vec![t0, t0, t1, t1],
        control: vec![DVec4::new(p0.0, p0.1, 0.0, 1.0), DVec4::new(p1.0, p1.1, 0.0, 1.0)],
    }
}

/// A curve lying in `plane`, in the plane's coordinates (x along `x_dir`, y along
/// `normal x x_dir`): the homogeneous control points projected, which is exact.
fn in_plane(c: &Curve, plane: &Plane) -> Curve {
    let y = plane.normal.cross(plane.x_dir);
    let control = c
        .control
        .iter()
        .map(|h| {
            let d = h.truncate() - plane.origin * h.w;
            DVec4::new(d.dot(plane.x_dir), d.dot(y), 0.0, h.w)
        })
        .collect();
    Curve { degree: c.degree, knots: c.knots.clone(), control }
}

/// The geometry a face lies on.
#[derive(Clone, Debug, PartialEq)]
pub enum FaceGeometry {
    /// A B-spline surface (rational where its weights are not all 1).
    Nurbs(Surface),
    /// A plane whose `normal` is the face's outward normal.
    Plane(Plane),
}

/// A face: its geometry, whether its outward normal is the geometry's own normal (for a
/// B-spline surface, `S_u x S_v`), and its loops of (edge, forward) pairs, the outer loop first.
/// Loops run counter-clockwise seen from outside the solid.
#[derive(Clone, Debug, PartialEq)]
pub struct Face {
    pub geometry: FaceGeometry,
    pub same_sense: bool,
    pub loops: Vec<Vec<(usize, bool)>>,
}

/// One closed solid.
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    pub name: String,
    pub vertices: Vec<DVec3>,
    pub edges: Vec<Edge>,
    pub faces: Vec<Face>,
}

impl Solid {
    /// Checks that every edge is used exactly twice, once in each direction (a closed,
    /// oriented shell), and that every index is in range.
    pub fn check_closed(&self) -> Result<(), String> {
        let mut uses = vec![(0usize, 0usize); self.edges.len()];
        for face in &self.faces {
            for (e, forward) in face.loops.iter().flatten() {
                let u = uses.get_mut(*e).ok_or_else(|| format!("edge {e} of {} does not exist", self.name))?;
                if *forward {
                    u.0 += 1;
                } else {
                    u.1 += 1;
                }
            }
        }
        if let Some(e) = uses.iter().position(|&u| u != (1, 1)) {
            return Err(format!(
                "edge {e} of {} is used {:?} times (forward, reversed), not once each",
                self.name, uses[e]
            ));
        }
        if let Some(e) = self.edges.iter().position(|e| e.start >= self.vertices.len() || e.end >= self.vertices.len())
        {
            return Err(format!("edge {e} of {} has a vertex that does not exist", self.name));
        }
        Ok(())
    }
}

/// The solid between tube `inner` (none for the lumen) and tube `outer`, over the knots `a` to
/// `b`. Where the two tubes' rows coincide at an end (a layer that starts or ends there with
/// zero thickness all round) the faces meet in that ring and the end has no cap; otherwise the
/// end is a planar face in the section plane (a disk for the lumen, an annulus for a layer).
///
/// The tubes' natural normal `S_u x S_v` points inwards (u along the vessel, v counter-clockwise
/// about it), so the outer face is reversed and the inner one is not.
pub fn layer_solid(name: &str, outer: &Tube, inner: Option<&Tube>, a: usize, b: usize) -> Solid {
    let mut s = Solid { name: name.to_string(), vertices: Vec::new(), edges: Vec::new(), faces: Vec::new() };
    let o = outer.surface(a, b);
    let (oa, ob, os) = tube_edges(&mut s, &o);
    let inner_edges = inner.map(|t| {
        let i = t.surface(a, b);
        let pinched = [t.rows[a] == outer.rows[a], t.rows[b] == outer.rows[b]];
        let (ia, ib, is) = tube_edges_sharing(&mut s, &i, [pinched[0].then_some(oa), pinched[1].then_some(ob)]);
        (i, ia, ib, is, pinched)
    });
    let (ua, ub) = (outer.u[a], outer.u[b]);
    let (v0, v1) = o.domain().1;
    // The outer face, reversed: its loop runs clockwise in (u, v), so the seam's forward use is
    // the one at v1.
    tube_pcurves(&mut s, [oa, ob, os], (ua, ub), (v0, v1), false);
    s.faces.push(Face {
        geometry: FaceGeometry::Nurbs(o),
        same_sense: false,
        loops: vec![vec![(oa, true), (os, true), (ob, false), (os, false)]],
    });
    let mut cap_a = vec![vec![(oa, false)]];
    let mut cap_b = vec![vec![(ob, true)]];
    let mut rings_a = vec![oa];
    let mut rings_b = vec![ob];
    let mut pinched = [false, false];
    if let Some((i, ia, ib, is, p)) = inner_edges {
        tube_pcurves(&mut s, [ia, ib, is], (ua, ub), i.domain().1, true);
        s.faces.push(Face {
            geometry: FaceGeometry::Nurbs(i),
            same_sense: true,
            loops: vec![vec![(is, true), (ib, true), (is, false), (ia, false)]],
        });
        cap_a.push(vec![(ia, true)]);
        cap_b.push(vec![(ib, false)]);
        rings_a.push(ia);
        rings_b.push(ib);
        pinched = p;
    }
    let pa = outer.planes[a];
    if !pinched[0] {
        let plane = Plane { normal: -pa.normal, ..pa };
        cap(&mut s, plane, &rings_a, cap_a);
    }
    if !pinched[1] {
        cap(&mut s, outer.planes[b], &rings_b, cap_b);
    }
    s
}

/// The parameter-plane curves of a tube face's rings (lines u = const) and seam (lines v = v0
/// and v = v1), for the face about to be added. `natural` says whether the face keeps the
/// surface's orientation (its loop counter-clockwise in (u, v), the seam forward at v0).
fn tube_pcurves(s: &mut Solid, [ea, eb, seam]: [usize; 3], (ua, ub): (f64, f64), (v0, v1): (f64, f64), natural: bool) {
    let f = s.faces.len();
    s.edges[ea].pcurves.push((f, line2((ua, v0), (ua, v1), v0, v1)));
    s.edges[eb].pcurves.push((f, line2((ub, v0), (ub, v1), v0, v1)));
    let (first, second) = if natural { (v0, v1) } else { (v1, v0) };
    s.edges[seam].pcurves.push((f, line2((ua, first), (ub, first), ua, ub)));
    s.edges[seam].pcurves.push((f, line2((ua, second), (ub, second), ua, ub)));
}

/// Adds a planar cap bounded by `rings` (their loops given), with the rings' curves in its
/// plane.
fn cap(s: &mut Solid, plane: Plane, rings: &[usize], loops: Vec<Vec<(usize, bool)>>) {
    let f = s.faces.len();
    for &e in rings {
        let pc = in_plane(&s.edges[e].curve, &plane);
        s.edges[e].pcurves.push((f, pc));
    }
    s.faces.push(Face { geometry: FaceGeometry::Plane(plane), same_sense: true, loops });
}

/// The two end rings and the seam of a tube face, with their vertices: (ring at a, ring at b,
/// seam).
fn tube_edges(s: &mut Solid, surf: &Surface) -> (usize, usize, usize) {
    tube_edges_sharing(s, surf, [None, None])
}

/// [`tube_edges`], reusing the given ring edges (and their vertices) where the tube meets
/// another in them.
fn tube_edges_sharing(s: &mut Solid, surf: &Surface, shared: [Option<usize>; 2]) -> (usize, usize, usize) {
    let ring = |s: &mut Solid, last: bool, shared: Option<usize>| -> (usize, usize) {
        if let Some(e) = shared {
            return (e, s.edges[e].start);
        }
        let curve = surf.end_ring(last);
        s.vertices.push(curve.eval(curve.domain().0));
        let v = s.vertices.len() - 1;
        s.edges.push(Edge { curve, start: v, end: v, pcurves: Vec::new() });
        (s.edges.len() - 1, v)
    };
    let (ea, va) = ring(s, false, shared[0]);
    let (eb, vb) = ring(s, true, shared[1]);
    s.edges.push(Edge { curve: surf.seam(), start: va, end: vb, pcurves: Vec::new() });
    (ea, eb, s.edges.len() - 1)
}
