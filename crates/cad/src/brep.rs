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
/// `b`, each tube's side split into one face per interval between consecutive knots of `splits`
/// (indices strictly between a and b, increasing), so that neighbouring solids split at the same
/// knots have bit-identical faces where they touch. Where the two tubes' rows coincide at an end
/// (a layer that starts or ends there with zero thickness all round) the faces meet in that ring
/// and the end has no cap; otherwise the end is a planar face in the section plane (a disk for
/// the lumen, an annulus for a layer).
///
/// The tubes' natural normal `S_u x S_v` points inwards (u along the vessel, v counter-clockwise
/// about it), so the outer faces are reversed and the inner ones are not.
pub fn layer_solid(name: &str, outer: &Tube, inner: Option<&Tube>, a: usize, b: usize, splits: &[usize]) -> Solid {
    let mut s = Solid { name: name.to_string(), vertices: Vec::new(), edges: Vec::new(), faces: Vec::new() };
    let mut knots = vec![a];
    knots.extend(splits.iter().copied().filter(|&k| a < k && k < b));
    knots.push(b);
    let o_rings = tube_faces(&mut s, outer, &knots, &[], false);
    let mut pinched = [false, false];
    let mut i_rings = Vec::new();
    if let Some(t) = inner {
        pinched = [t.rows[a] == outer.rows[a], t.rows[b] == outer.rows[b]];
        let shared: Vec<Option<usize>> = knots
            .iter()
            .enumerate()
            .map(|(n, _)| match n {
                0 if pinched[0] => Some(o_rings[0]),
                n if n + 1 == knots.len() && pinched[1] => Some(o_rings[n]),
                _ => None,
            })
            .collect();
        i_rings = tube_faces(&mut s, t, &knots, &shared, true);
    }
    let last = knots.len() - 1;
    let mut cap_a = vec![vec![(o_rings[0], false)]];
    let mut cap_b = vec![vec![(o_rings[last], true)]];
    let mut rings_a = vec![o_rings[0]];
    let mut rings_b = vec![o_rings[last]];
    if inner.is_some() {
        cap_a.push(vec![(i_rings[0], true)]);
        cap_b.push(vec![(i_rings[last], false)]);
        rings_a.push(i_rings[0]);
        rings_b.push(i_rings[last]);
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

/// Adds the faces of `tube` between consecutive `knots`, with a ring edge at every knot (reusing
/// `shared[n]` where given, with its vertex) and a seam per face; returns the ring edges. A face
/// that keeps the surface's orientation (`natural`, the inner side of a layer) has its loop
/// counter-clockwise in (u, v); a reversed one (the outer side) clockwise.
fn tube_faces(s: &mut Solid, tube: &Tube, knots: &[usize], shared: &[Option<usize>], natural: bool) -> Vec<usize> {
    let rings: Vec<usize> = knots
        .iter()
        .enumerate()
        .map(|(n, &k)| {
            if let Some(e) = shared.get(n).copied().flatten() {
                return e;
            }
            let curve = tube.ring(k);
            s.vertices.push(curve.eval(curve.domain().0));
            let v = s.vertices.len() - 1;
            s.edges.push(Edge { curve, start: v, end: v, pcurves: Vec::new() });
            s.edges.len() - 1
        })
        .collect();
    for n in 0..knots.len() - 1 {
        let surf = tube.surface(knots[n], knots[n + 1]);
        let (ea, eb) = (rings[n], rings[n + 1]);
        let (va, vb) = (s.edges[ea].start, s.edges[eb].start);
        s.edges.push(Edge { curve: surf.seam(), start: va, end: vb, pcurves: Vec::new() });
        let seam = s.edges.len() - 1;
        tube_pcurves(s, [ea, eb, seam], (tube.u[knots[n]], tube.u[knots[n + 1]]), surf.domain().1, natural);
        let loops = if natural {
            vec![vec![(seam, true), (eb, true), (seam, false), (ea, false)]]
        } else {
            vec![vec![(ea, true), (seam, true), (eb, false), (seam, false)]]
        };
        s.faces.push(Face { geometry: FaceGeometry::Nurbs(surf), same_sense: natural, loops });
    }
    rings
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tube::tests_cyl;

    /// The cylinder of radius 2 scaled radially by `f` at every row.
    fn scaled(f: &[f64]) -> Tube {
        let mut t = tests_cyl();
        for (k, row) in t.rows.iter_mut().enumerate() {
            for p in row.iter_mut() {
                (p.x, p.y) = (p.x * f[k], p.y * f[k]);
            }
        }
        t
    }

    #[test]
    fn a_layer_is_closed_with_annular_caps_or_shared_rings() {
        let outer = tests_cyl();
        let inner = scaled(&[0.5, 0.5, 0.5]);
        let s = layer_solid("wall", &outer, Some(&inner), 0, 2, &[1]);
        s.check_closed().unwrap();
        // Two faces per tube (split at knot 1) and two annuli of two loops each.
        assert_eq!(s.faces.len(), 6);
        assert_eq!(s.faces.iter().filter(|f| f.loops.len() == 2).count(), 2);
        // A layer of zero thickness at both ends closes on its end rings: no caps.
        let pinched = scaled(&[1.0, 0.5, 1.0]);
        let s = layer_solid("ilt", &outer, Some(&pinched), 0, 2, &[]);
        s.check_closed().unwrap();
        assert_eq!(s.faces.len(), 2);
        assert!(s.faces.iter().all(|f| matches!(f.geometry, FaceGeometry::Nurbs(_))));
        // Every edge has a parameter curve on each face using it.
        for e in &s.edges {
            assert_eq!(e.pcurves.len(), 2);
        }
    }

    #[test]
    fn check_closed_finds_an_open_shell() {
        let mut s = layer_solid("lumen", &tests_cyl(), None, 0, 2, &[]);
        s.faces.pop();
        assert!(s.check_closed().unwrap_err().contains("used"));
    }
}
