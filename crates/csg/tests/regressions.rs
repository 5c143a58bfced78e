//! Every failure found by the fuzz and property tests (or while writing the others) and fixed,
//! kept as a named test with the smallest input that showed it.

mod common;
use common::*;
use csg::shapes::*;
use csg::{boolean, Op};
use glam::DVec3;

fn tetra(p: [[f64; 3]; 4]) -> aneumesh_core::TriMesh {
    let p: Vec<DVec3> = p.iter().map(|q| DVec3::from_array(*q)).collect();
    let vol = (p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0]));
    let mut m = aneumesh_core::TriMesh { positions: p, ..Default::default() };
    let (a, b) = if vol > 0.0 { (1, 2) } else { (2, 1) };
    m.push_triangle([0, b, a], 1);
    m.push_triangle([0, a, 3], 2);
    m.push_triangle([0, 3, b], 3);
    m.push_triangle([a, b, 3], 4);
    m
}

/// Fuzz seed 20: an edge of B lies in a face of A with B's wedge inside A, so A - B has four
/// triangles on that edge. Pairing them by source (A with A) left a pinch vertex copies cannot
/// separate; they are now paired by angle about the edge, one pair per wedge of solid.
#[test]
fn regression_wedge_edge_lying_in_a_face() {
    let a = tetra([[3., 2., 1.], [3., 1., 0.], [2., 0., 2.], [2., 0., 1.]]);
    let b = tetra([[3., 1., 1.], [1., 1., 2.], [1., 0., 1.], [2., 0., 0.]]);
    all_ops(&a, &b, "seed 20");
}

/// Fuzz seed 505: the configuration where pairing by angle leaves the pinch and pairing by
/// source separates it; both are tried, in that order.
#[test]
fn regression_pinch_separated_by_source_pairing() {
    let a = tetra([[3., 3., 0.], [3., 0., 3.], [0., 1., 2.], [3., 1., 3.]]);
    let b = tetra([[1., 1., 3.], [3., 1., 2.], [2., 1., 2.], [0., 3., 1.]]);
    all_ops(&a, &b, "seed 505");
}

/// Nested tubes with radii 10 and 7: an inner rim edge crosses an outer cap spoke a rounding
/// error from the inner vertex, and the constructed crossing rounded to exactly the vertex's
/// coordinates. spade merged the two and the triangle lost a point; such points are now merged
/// by the boolean itself (equal coordinates), consistently for every triangle that has them.
#[test]
fn regression_crossing_rounds_onto_a_vertex() {
    let outer = tube(16, 2, 10.0, 0.0, 30.0, 1);
    let inner = tube(16, 2, 7.0, 0.0, 30.0, 4);
    let (_, d, _) = all_ops(&outer, &inner, "nested 10 / 7");
    assert!(rel(d, tube_volume(16, 10.0, 30.0) - tube_volume(16, 7.0, 30.0)) < 1e-9);
}

/// The same with 24 sides: the crossing rounded to one ulp beside the vertex, on the far side
/// of the triangle's edge, so the boundary chain crossed itself in 2D. Fixed by merging
/// constructed points within `csg::merge_distance()` of another point of the same triangle.
#[test]
fn regression_crossing_one_ulp_beside_a_vertex() {
    let outer = tube(24, 2, 10.0, 0.0, 30.0, 1);
    let inner = tube(24, 2, 7.0, 0.0, 30.0, 4);
    let (u, d, i) = all_ops(&outer, &inner, "nested 24 sides");
    let (vo, vi) = (tube_volume(24, 10.0, 30.0), tube_volume(24, 7.0, 30.0));
    assert!(rel(u, vo) < 1e-9 && rel(d, vo - vi) < 1e-9 && rel(i, vi) < 1e-9);
}

/// Two boxes touching along an edge: the union has four triangles on that edge and the edge's
/// end vertices are pinches, split into one copy per solid.
#[test]
fn regression_edge_contact_union_is_two_manifold_solids() {
    let a = cuboid(v(0., 0., 0.), v(1., 1., 1.), 1);
    let b = cuboid(v(1., 1., 0.), v(2., 2., 1.), 2);
    let out = boolean(&a, &b, Op::Union).unwrap();
    let vol = check_output(&out, &a, &b, "edge contact");
    assert!(rel(vol, 2.0) < 1e-12);
    // 8 + 8 corners, the two on the shared edge duplicated rather than shared.
    assert_eq!(out.mesh.positions.len(), 16);
}

/// The rotation the rotated-box regressions use: generic, so faces that are coplanar before it
/// are coplanar only up to rounding after it.
fn generic_rotation() -> glam::DMat3 {
    glam::DMat3::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7)
}

/// Checks all three operations on two grid boxes rotated together against the exact volumes.
fn rotated_boxes(la: DVec3, ha: DVec3, lb: DVec3, hb: DVec3, what: &str) {
    let r = generic_rotation();
    let shift = v(12.5, -3.25, 40.0);
    let a = csg::shapes::transformed(&cuboid(la, ha, 1), r, shift);
    let b = csg::shapes::transformed(&cuboid(lb, hb, 2), r, shift);
    let vol = |lo: DVec3, hi: DVec3| {
        let d = (hi - lo).max(DVec3::ZERO);
        d.x * d.y * d.z
    };
    let (va, vb, vi) = (vol(la, ha), vol(lb, hb), vol(la.max(lb), ha.min(hb)));
    let (u, d, i) = all_ops(&a, &b, what);
    for (got, want, op) in [(u, va + vb - vi, "union"), (d, va - vi, "difference"), (i, vi, "intersection")] {
        assert!((got - want).abs() <= 1e-9 * va.max(vb), "{what} {op}: {got} != {want}");
    }
}

/// Rotated grid seed 502: a slab [2, 3] x [0, 4] x [0, 4] through the bottom face of the box
/// [0, 4] x [0, 4] x [2, 4], sharing its top and two side faces. After the rotation the shared
/// faces were 1e-16 apart and crossed at angles of 1e-16, and every operation was refused with
/// `CsgError::Robustness`; vertices and faces within the snap distance now coincide exactly for
/// every predicate.
#[test]
fn regression_rotated_slab_through_a_face_with_shared_faces() {
    rotated_boxes(v(0., 0., 2.), v(4., 4., 4.), v(2., 0., 0.), v(3., 4., 4.), "seed 502");
}

/// Rotated grid seed 522: a box inside another touching its top face from inside (coincident
/// faces with the same normal), where the rotated corners of the inner box lay a rounding error
/// above or below the outer face.
#[test]
fn regression_rotated_box_touching_a_face_from_inside() {
    rotated_boxes(v(0., 0., 0.), v(4., 3., 2.), v(1., 1., 1.), v(3., 2., 2.), "seed 522");
}

/// Rotated grid seed 540: two boxes sharing two corners, the edge between them and parts of four
/// faces.
#[test]
fn regression_rotated_boxes_sharing_a_corner_and_faces() {
    rotated_boxes(v(1., 0., 0.), v(2., 3., 4.), v(1., 0., 0.), v(3., 1., 4.), "seed 540");
}

/// Rotated grid seed 525: a box touching another's face from outside (opposite normals) whose
/// top face lies in the plane of the other's top face without overlapping it.
#[test]
fn regression_rotated_box_touching_a_face_from_outside() {
    rotated_boxes(v(0., 0., 0.), v(3., 2., 2.), v(1., 2., 1.), v(2., 3., 2.), "seed 525");
}

/// The sections' crossing tubes at 80 segments: an edge of one tube crossed the other's cap
/// plane on a cap edge, an edge x edge point. Its coordinates were interpolated along A's
/// edge, so `a & b` (along a's cap edge) and `b - a` (along b's tube edge) rounded it apart and
/// the lumen | wall interface did not conform. Here an edge of the tetrahedron, in the plane
/// x = y, crosses the box's top face on its diagonal (0, 0, 1)-(1, 1, 1): both booleans must
/// cut the box into the very same pieces, whichever operand it is.
#[test]
fn regression_edge_edge_point_does_not_depend_on_operand_order() {
    let a = cuboid(v(0., 0., 0.), v(1., 1., 1.), 1);
    let b = tetra([[0.1, 0.1, 0.3], [0.7, 0.7, 1.9], [0.9, 0.2, 0.4], [0.2, 0.8, 0.5]]);
    let and = boolean(&a, &b, Op::Intersection).unwrap();
    let minus = boolean(&b, &a, Op::Difference).unwrap();
    check_output(&and, &a, &b, "a & b");
    check_output(&minus, &b, &a, "b - a");
    // The diagonal is cut twice: where the edge crosses it (edge x edge) and where it leaves the
    // tetrahedron through a face (edge x face).
    let on_diagonal = and.mesh.positions.iter().filter(|p| p.z == 1.0 && p.x == p.y && p.x > 0.0 && p.x < 1.0);
    assert_eq!(on_diagonal.count(), 2, "two constructed points on the diagonal");
    let (from_and, from_minus) = (pieces_of(&and, 0), pieces_of(&minus, 1));
    assert!(!from_and.is_empty());
    assert_eq!(from_and, from_minus, "a's pieces inside b differ between a & b and b - a");
    all_ops(&a, &b, "edge x edge, a op b");
    all_ops(&b, &a, "edge x edge, b op a");
}
