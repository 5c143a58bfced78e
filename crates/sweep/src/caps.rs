//! End caps: disks (the lumen's inlet and outlet) and annuli (each layer's), triangulated with
//! spade's constrained Delaunay triangulation. The cap's boundary rings are the tube's end rings
//! themselves (the same vertex ids), so caps and tubes share every boundary vertex and nested
//! caps share their common rings.
//!
//! Interior points are laid on rings spaced like the boundary's edges, so that cap triangles
//! are close to equilateral instead of the needle fans a boundary-only triangulation of a
//! circle gives. Sections need not be circles: the rings follow the boundaries' radial shape
//! (each interior ring is at a fixed fraction of the local gap between the inner and outer
//! boundary along the ray), and where the gap narrows, as where an eccentric thrombus thins
//! out, the rings that no longer fit are left out there. Where the gap is zero the two
//! boundaries share their vertices, and the annulus is a crescent.

use glam::DVec2;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
use std::collections::HashSet;
use std::f64::consts::TAU;

/// A cap to triangulate, in its section plane's coordinates. Ring point j lies at angle
/// 2 pi j / n from the centre, as the sampling grid puts it.
pub struct CapInput<'a> {
    pub center: DVec2,
    /// Outer ring: plane points and their vertex ids, in increasing angle.
    pub outer: (&'a [DVec2], &'a [u32]),
    /// Inner ring for an annulus, `None` for a disk. Where it coincides with the outer ring
    /// (the same vertex id) its point must be the same too.
    pub inner: Option<(&'a [DVec2], &'a [u32])>,
}

/// The triangulated cap: new interior points (to be appended to the vertex pool, ids assigned
/// from `first_new_id` in order) and triangles, counter-clockwise in the plane coordinates.
pub struct CapOutput {
    pub new_points: Vec<DVec2>,
    pub triangles: Vec<[u32; 3]>,
}

/// A ring's distance from the centre at any angle, linear in angle between its points (only
/// interior points are placed with it, so the exact shape between the points is not needed).
fn radial(center: DVec2, pts: &[DVec2]) -> impl Fn(f64) -> f64 + '_ {
    let n = pts.len();
    move |a: f64| {
        let x = a.rem_euclid(TAU) / TAU * n as f64;
        let j = (x.floor() as usize).min(n - 1);
        let f = x - j as f64;
        (1.0 - f) * (pts[j] - center).length() + f * (pts[(j + 1) % n] - center).length()
    }
}

pub fn triangulate_cap(cap: &CapInput, first_new_id: u32) -> CapOutput {
    let n = cap.outer.0.len();
    let r_out = radial(cap.center, cap.outer.0);
    let zero = |_: f64| 0.0;
    let r_in: Box<dyn Fn(f64) -> f64 + '_> = match cap.inner {
        Some((pts, _)) => Box::new(radial(cap.center, pts)),
        None => Box::new(zero),
    };
    let angle = |j: usize| TAU * j as f64 / n as f64;
    let mean_outer = (0..n).map(|j| r_out(angle(j))).sum::<f64>() / n as f64;
    let edge = TAU * mean_outer / n as f64;
    // Ring spacing of an equilateral lattice with edge `edge` is edge * sqrt(3) / 2.
    let ring_step = edge * 0.866_025_403_784_438_6;
    // Interior rings that fit in the gap at angle a.
    let fit = |a: f64| ((((r_out(a) - r_in(a)) / ring_step).round() as isize) - 1).max(0) as usize;
    let rings = (0..n).map(|j| fit(angle(j))).max().unwrap_or(0);
    let mut new_points = Vec::new();
    for i in 1..=rings {
        // The ring's mean radius sets its point count, so points stay about an edge apart.
        let rho = (0..n)
            .map(|j| {
                let a = angle(j);
                r_in(a) + (r_out(a) - r_in(a)) * i as f64 / (fit(a).max(i) + 1) as f64
            })
            .sum::<f64>()
            / n as f64;
        let count = ((TAU * rho / edge).round() as usize).max(3);
        let offset = if i % 2 == 1 { std::f64::consts::PI / count as f64 } else { 0.0 };
        for k in 0..count {
            let a = offset + TAU * k as f64 / count as f64;
            let m = fit(a);
            if i > m {
                continue;
            }
            let r = r_in(a) + (r_out(a) - r_in(a)) * i as f64 / (m + 1) as f64;
            new_points.push(cap.center + r * DVec2::new(a.cos(), a.sin()));
        }
    }
    if cap.inner.is_none() {
        new_points.push(cap.center);
    }

    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> = ConstrainedDelaunayTriangulation::new();
    // Handle index (spade numbers vertices in insertion order) -> pool id.
    let mut ids: Vec<u32> = Vec::new();
    let add_ring = |cdt: &mut Cdt, ids: &mut Vec<u32>, pts: &[DVec2], vids: &[u32]| {
        let hs: Vec<FixedVertexHandle> = pts.iter().zip(vids).map(|(p, &id)| insert(cdt, ids, *p, id)).collect();
        for k in 0..hs.len() {
            cdt.add_constraint(hs[k], hs[(k + 1) % hs.len()]);
        }
    };
    add_ring(&mut cdt, &mut ids, cap.outer.0, cap.outer.1);
    if let Some((pts, vids)) = cap.inner {
        add_ring(&mut cdt, &mut ids, pts, vids);
    }
    for (k, p) in new_points.iter().enumerate() {
        insert(&mut cdt, &mut ids, *p, first_new_id + k as u32);
    }

    // Which faces are the cap. The triangulation covers the convex hull; the cap is what lies
    // left of the outer ring and right of the inner one, both running counter-clockwise. That is
    // decided by topology, not by testing points against polygons: spade's faces are
    // counter-clockwise, so a face holding the ring edge u -> v lies on its left and one holding
    // v -> u on its right. (A centroid test misjudges the slivers between a contour's
    // collinear ring points.) Faces with no ring edge take the side of their neighbours across
    // edges that are not ring edges.
    let ring_edges = |ring: &[u32]| -> HashSet<(u32, u32)> {
        (0..ring.len()).map(|j| (ring[j], ring[(j + 1) % ring.len()])).collect()
    };
    let outer_edges = ring_edges(cap.outer.1);
    let inner_edges = cap.inner.map(|(_, v)| ring_edges(v)).unwrap_or_default();
    let id_of = |h: FixedVertexHandle| ids[h.index()];
    let faces: Vec<_> = cdt.fixed_inner_faces().collect();
    // 1 inside, 0 outside, u8::MAX not yet known.
    let mut side = vec![u8::MAX; cdt.all_faces().len()];
    let mut queue = Vec::new();
    for &f in &faces {
        let face = cdt.face(f);
        let mut verdict: Option<bool> = None;
        for e in face.adjacent_edges() {
            let (u, v) = (id_of(e.from().fix()), id_of(e.to().fix()));
            let mut judge = |ok: bool| verdict = Some(verdict.unwrap_or(true) && ok);
            if outer_edges.contains(&(u, v)) {
                judge(true);
            }
            if outer_edges.contains(&(v, u)) {
                judge(false);
            }
            if inner_edges.contains(&(u, v)) {
                judge(false);
            }
            if inner_edges.contains(&(v, u)) {
                judge(true);
            }
        }
        if let Some(inside) = verdict {
            side[f.index()] = inside as u8;
            queue.push(f);
        }
    }
    while let Some(f) = queue.pop() {
        for e in cdt.face(f).adjacent_edges() {
            let (u, v) = (id_of(e.from().fix()), id_of(e.to().fix()));
            let ring = [(u, v), (v, u)].iter().any(|k| outer_edges.contains(k) || inner_edges.contains(k));
            if ring {
                continue;
            }
            if let Some(g) = e.rev().face().as_inner() {
                if side[g.fix().index()] == u8::MAX {
                    side[g.fix().index()] = side[f.index()];
                    queue.push(g.fix());
                }
            }
        }
    }
    let mut triangles = Vec::new();
    for &f in &faces {
        if side[f.index()] == 1 {
            let v = cdt.face(f).vertices();
            triangles.push([id_of(v[0].fix()), id_of(v[1].fix()), id_of(v[2].fix())]);
        }
    }
    CapOutput { new_points, triangles }
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

fn insert(cdt: &mut Cdt, ids: &mut Vec<u32>, p: DVec2, id: u32) -> FixedVertexHandle {
    let h = cdt.insert(Point2::new(p.x, p.y)).expect("cap points are finite");
    let idx = h.index();
    if idx >= ids.len() {
        ids.resize(idx + 1, u32::MAX);
    }
    ids[idx] = id;
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: usize, r: f64, first: u32) -> (Vec<DVec2>, Vec<u32>) {
        let pts = (0..n)
            .map(|j| {
                let a = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
                DVec2::new(1.0 + r * a.cos(), -2.0 + r * a.sin())
            })
            .collect();
        (pts, (first..first + n as u32).collect())
    }

    fn area(tris: &[[u32; 3]], pos: &dyn Fn(u32) -> DVec2) -> f64 {
        tris.iter()
            .map(|t| {
                let (a, b, c) = (pos(t[0]), pos(t[1]), pos(t[2]));
                0.5 * (b - a).perp_dot(c - a)
            })
            .sum()
    }

    #[test]
    fn disk_covers_the_polygon_ccw_with_good_triangles() {
        let n = 64;
        let (pts, ids) = ring(n, 5.0, 0);
        let cap = CapInput { center: DVec2::new(1.0, -2.0), outer: (&pts, &ids), inner: None };
        let out = triangulate_cap(&cap, n as u32);
        let all: Vec<DVec2> = pts.iter().chain(&out.new_points).copied().collect();
        let pos = |i: u32| all[i as usize];
        let polygon_area = 0.5 * n as f64 * 25.0 * (2.0 * std::f64::consts::PI / n as f64).sin();
        let a = area(&out.triangles, &pos);
        assert!((a - polygon_area).abs() < 1e-9 * polygon_area, "{a} vs {polygon_area}");
        for t in &out.triangles {
            let (p, q, r) = (pos(t[0]), pos(t[1]), pos(t[2]));
            let signed = 0.5 * (q - p).perp_dot(r - p);
            assert!(signed > 0.0);
            // Minimum angle above 20 degrees: no needles.
            for (u, v, w) in [(p, q, r), (q, r, p), (r, p, q)] {
                let ang = (v - u).angle_to(w - u).abs().to_degrees();
                assert!(ang > 20.0, "angle {ang}");
            }
        }
        // Every boundary edge is used by exactly one triangle.
        for j in 0..n as u32 {
            let e = (j, (j + 1) % n as u32);
            let uses = out.triangles.iter().filter(|t| (0..3).any(|k| (t[k], t[(k + 1) % 3]) == e)).count();
            assert_eq!(uses, 1);
        }
    }

    #[test]
    fn annulus_area_and_boundary_use() {
        let n = 48;
        let (op, oi) = ring(n, 6.0, 0);
        let (ip, ii) = ring(n, 4.0, n as u32);
        let cap = CapInput { center: DVec2::new(1.0, -2.0), outer: (&op, &oi), inner: Some((&ip, &ii)) };
        let out = triangulate_cap(&cap, 2 * n as u32);
        let all: Vec<DVec2> = op.iter().chain(&ip).chain(&out.new_points).copied().collect();
        let pos = |i: u32| all[i as usize];
        let s = (2.0 * std::f64::consts::PI / n as f64).sin();
        let expected = 0.5 * n as f64 * (36.0 - 16.0) * s;
        let a = area(&out.triangles, &pos);
        assert!((a - expected).abs() < 1e-9 * expected);
        // Inner ring edges are used in reverse (the hole is on their left).
        for j in 0..n as u32 {
            let e = (n as u32 + (j + 1) % n as u32, n as u32 + j);
            assert!(out.triangles.iter().any(|t| (0..3).any(|k| (t[k], t[(k + 1) % 3]) == e)));
        }
    }
}
