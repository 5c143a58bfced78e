//! Shared checks for the boolean tests: one `check` helper that asserts every output guarantee.
#![allow(dead_code)]

use aneumesh_core::intersect::find_self_intersections;
use aneumesh_core::{check_closed_oriented, TriMesh};
use csg::{boolean, orient3, Boolean, Op};
use glam::DVec3;

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Every guarantee of a boolean's output: closed, manifold, outward (or empty), no
/// self-intersections other than between copies of a split touching point, no zero-area
/// triangles, provenance consistent (face id of the source, corners in the source's plane up to
/// the rounding of constructed points). Returns the volume (0 for an empty result).
pub fn check_output(out: &Boolean, a: &TriMesh, b: &TriMesh, what: &str) -> f64 {
    let m = &out.mesh;
    assert_eq!(out.provenance.len(), m.triangles.len(), "{what}: provenance length");
    assert_eq!(m.face_ids.len(), m.triangles.len(), "{what}: face ids length");
    if m.triangles.is_empty() {
        assert!(m.positions.is_empty(), "{what}: an empty result has no vertices");
        return 0.0;
    }
    let volume = check_solid(m, what);
    let scale = m.bounds().map(|(lo, hi)| (hi - lo).length()).unwrap();
    for (t, (tri, src)) in m.triangles.iter().zip(&out.provenance).enumerate() {
        let input = if src.input == 0 { a } else { b };
        assert_eq!(m.face_ids[t], input.face_ids[src.face as usize], "{what}: face id of triangle {t}");
        let st = input.triangles[src.face as usize].map(|v| input.positions[v as usize]);
        let n = (st[1] - st[0]).cross(st[2] - st[0]).normalize();
        for &v in tri {
            let p = m.positions[v as usize];
            let exact_on = orient3(st[0], st[1], st[2], p) == 0;
            let d = (p - st[0]).dot(n).abs();
            assert!(exact_on || d <= 1e-12 * scale, "{what}: triangle {t} corner {v} is {d} off its source plane");
        }
    }
    volume
}

/// Closed, manifold, outward, no zero-area triangles, and no self-intersections except between
/// triangles that touch only at copies of a split touching point. Returns the volume.
pub fn check_solid(m: &TriMesh, what: &str) -> f64 {
    let stats = check_closed_oriented(m).unwrap_or_else(|e| panic!("{what}: output not closed/oriented: {e}"));
    let hits = find_self_intersections(m, 20);
    for &(i, j) in &hits {
        // Copies of one touching point are distinct vertices with equal coordinates; triangles
        // meeting only there are the documented exception.
        let (s, t) = (m.triangles[i as usize], m.triangles[j as usize]);
        let touching_copy =
            s.iter().any(|&u| t.iter().any(|&v| u != v && m.positions[u as usize] == m.positions[v as usize]));
        assert!(touching_copy, "{what}: self-intersection between triangles {i} and {j}");
    }
    stats.volume
}

/// Runs all three operations, checks each output and inclusion-exclusion; returns the volumes
/// (union, difference, intersection).
pub fn all_ops(a: &TriMesh, b: &TriMesh, what: &str) -> (f64, f64, f64) {
    let va = a.signed_volume();
    let vb = b.signed_volume();
    let u = check_output(&boolean(a, b, Op::Union).unwrap(), a, b, &format!("{what} union"));
    let d = check_output(&boolean(a, b, Op::Difference).unwrap(), a, b, &format!("{what} difference"));
    let i = check_output(&boolean(a, b, Op::Intersection).unwrap(), a, b, &format!("{what} intersection"));
    let scale = va.abs().max(vb.abs());
    assert!((u + i - va - vb).abs() <= 1e-9 * scale, "{what}: inclusion-exclusion {u} + {i} != {va} + {vb}");
    assert!((d + i - va).abs() <= 1e-9 * scale, "{what}: (A - B) + (A n B) = {} != A = {va}", d + i);
    (u, d, i)
}

pub fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// The sorted exact corners of every triangle of `out` that is a piece of input `input`.
pub fn pieces_of(out: &Boolean, input: u8) -> Vec<[[u64; 3]; 3]> {
    let m = &out.mesh;
    let mut k: Vec<[[u64; 3]; 3]> = (0..m.triangles.len())
        .filter(|&t| out.provenance[t].input == input)
        .map(|t| {
            let mut c = m.triangles[t].map(|u| m.positions[u as usize].to_array().map(|x| (x + 0.0).to_bits()));
            c.sort_unstable();
            c
        })
        .collect();
    k.sort_unstable();
    k
}
