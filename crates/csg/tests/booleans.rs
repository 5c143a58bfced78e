//! Booleans of generated solids with known answers: every output passes the full check
//! (`common::check_output`), inclusion-exclusion holds, and volumes match analytic values where
//! the geometry gives them exactly (boxes, polygonal prisms).

mod common;
use common::*;
use csg::shapes::*;
use csg::{boolean, cut, Op};
use glam::{DMat3, DVec3};

fn unit_box(lo: DVec3, hi: DVec3) -> aneumesh_core::TriMesh {
    cuboid(lo, hi, 1)
}

fn assert_vol(got: f64, want: f64, what: &str) {
    if want == 0.0 {
        assert_eq!(got, 0.0, "{what}");
    } else {
        assert!(rel(got, want) < 1e-9, "{what}: volume {got}, expected {want}");
    }
}

#[test]
fn overlapping_boxes_in_general_position() {
    let a = unit_box(v(0., 0., 0.), v(2., 2., 2.));
    let b = unit_box(v(1., 1., 1.), v(3., 3., 3.));
    let (u, d, i) = all_ops(&a, &b, "boxes");
    assert_vol(u, 15.0, "union");
    assert_vol(d, 7.0, "difference");
    assert_vol(i, 1.0, "intersection");
}

#[test]
fn crossing_tubes_at_several_angles() {
    let a = tube(24, 8, 5.0, -20.0, 20.0, 1);
    let vt = tube_volume(24, 5.0, 40.0);
    for deg in [90.0f64, 60.0, 30.0] {
        let b =
            transformed(&tube(20, 10, 4.0, -20.0, 20.0, 4), DMat3::from_rotation_x(deg.to_radians()), v(0.5, 0.0, 0.0));
        let (u, d, i) = all_ops(&a, &b, &format!("tubes at {deg} degrees"));
        assert!(i > 0.0 && i < b.signed_volume() && u > vt && d < vt, "{deg}: {u} {d} {i}");
    }
}

#[test]
fn nested_tubes_with_shared_coplanar_caps() {
    // Radii in ratio 2 make the inner rim vertices lie exactly on the outer cap's fan spokes;
    // ratio 10 : 7 puts them a rounding error to either side: both must work.
    for (n, r_in) in [(16, 5.0), (16, 7.0), (24, 7.0)] {
        let outer = tube(n, 6, 10.0, 0.0, 30.0, 1);
        let inner = tube(n, 9, r_in, 0.0, 30.0, 4);
        let (vo, vi) = (tube_volume(n, 10.0, 30.0), tube_volume(n, r_in, 30.0));
        let (u, d, i) = all_ops(&outer, &inner, &format!("nested n {n} r {r_in}"));
        assert_vol(u, vo, "outer u inner");
        assert_vol(d, vo - vi, "outer - inner (annular tube)");
        assert_vol(i, vi, "outer n inner");
        // Inner minus outer is empty; the result is an empty mesh, not an error.
        let e = boolean(&inner, &outer, Op::Difference).unwrap();
        assert!(e.mesh.triangles.is_empty() && e.provenance.is_empty());
    }
}

#[test]
fn nested_tubes_annulus_keeps_cap_tags() {
    let outer = tube(16, 4, 10.0, 0.0, 30.0, 1);
    let inner = tube(16, 4, 5.0, 0.0, 30.0, 4);
    let out = boolean(&outer, &inner, Op::Difference).unwrap();
    check_output(&out, &outer, &inner, "annulus");
    // The annulus caps come from the outer caps (ids 2, 3), the bore from the inner wall (4).
    let ids = out.mesh.face_id_set();
    assert_eq!(ids, vec![1, 2, 3, 4]);
    let cap_area = out.mesh.area_of(2);
    let want = tube_volume(16, 10.0, 1.0) - tube_volume(16, 5.0, 1.0);
    assert!(rel(cap_area, want) < 1e-12, "{cap_area} vs {want}");
}

#[test]
fn coincident_walls_of_boxes() {
    // B shares the planes y = 0, y = 2, z = 0, z = 2 with A over half of A's area.
    let a = unit_box(v(0., 0., 0.), v(2., 2., 2.));
    let b = unit_box(v(1., 0., 0.), v(3., 2., 2.));
    let (u, d, i) = all_ops(&a, &b, "coincident walls");
    assert_vol(u, 12.0, "union");
    assert_vol(d, 4.0, "difference");
    assert_vol(i, 4.0, "intersection");
    // A box and itself translated along a face by an amount that is not a vertex spacing.
    let b = unit_box(v(0.3, 0., 0.), v(2.3, 2., 2.));
    let (u, d, i) = all_ops(&a, &b, "translated copy");
    assert_vol(u, 9.2, "union");
    assert_vol(d, 1.2, "difference");
    assert_vol(i, 6.8, "intersection");
    // Coincident walls with opposite normals inside a union: B's slab is glued on A's face
    // and also shares A's side planes.
    let b = unit_box(v(2., 0., 0.), v(3., 2., 1.));
    let (u, d, i) = all_ops(&a, &b, "glued slab");
    assert_vol(u, 10.0, "union");
    assert_vol(d, 8.0, "difference");
    assert_vol(i, 0.0, "intersection");
}

#[test]
fn touching_solids() {
    let a = unit_box(v(0., 0., 0.), v(1., 1., 1.));
    // Face contact, whole face and part of a face.
    for b in [unit_box(v(1., 0., 0.), v(2., 1., 1.)), unit_box(v(1., 0.25, 0.5), v(2., 1.5, 1.5))] {
        let vb = b.signed_volume();
        let (u, d, i) = all_ops(&a, &b, "face contact");
        assert_vol(u, 1.0 + vb, "union");
        assert_vol(d, 1.0, "difference");
        assert_vol(i, 0.0, "intersection");
    }
    // Vertex contact and edge contact: the union keeps two solids that touch.
    for b in [unit_box(v(1., 1., 1.), v(2., 2., 2.)), unit_box(v(1., 1., 0.), v(2., 2., 1.))] {
        let (u, d, i) = all_ops(&a, &b, "vertex or edge contact");
        assert_vol(u, 2.0, "union");
        assert_vol(d, 1.0, "difference");
        assert_vol(i, 0.0, "intersection");
    }
    // A vertex of B on the interior of A's face, and B's edge across A's face.
    let tip = aneumesh_core::TriMesh {
        positions: vec![v(0.5, 0.4, 1.0), v(0.2, 0.2, 2.0), v(0.8, 0.3, 2.0), v(0.5, 0.9, 2.0)],
        triangles: vec![[0, 2, 1], [0, 3, 2], [0, 1, 3], [1, 2, 3]],
        face_ids: vec![2; 4],
    };
    let vt = tip.signed_volume();
    assert!(vt > 0.0);
    let (u, _, i) = all_ops(&a, &tip, "vertex on face");
    assert_vol(u, 1.0 + vt, "union");
    assert_vol(i, 0.0, "intersection");
}

#[test]
fn sphere_on_a_tube() {
    let t = tube(32, 4, 5.0, 0.0, 20.0, 1);
    let vt = tube_volume(32, 5.0, 20.0);
    // Resting on the top cap, pole on the cap's centre vertex: vertex contact.
    let s = sphere(v(0., 0., 23.0), 3.0, 16, 8, 4);
    let vs = s.signed_volume();
    let (u, d, i) = all_ops(&t, &s, "sphere resting on the cap");
    assert_vol(u, vt + vs, "union");
    assert_vol(d, vt, "difference");
    assert_vol(i, 0.0, "intersection");
    // Sunk into the cap, and pushed into the side wall off-centre.
    for c in [v(0.3, -0.2, 21.5), v(6.5, 0.7, 10.3)] {
        let s = sphere(c, 3.0, 16, 8, 4);
        let (u, d, i) = all_ops(&t, &s, "sphere sunk in");
        assert!(i > 0.0 && i < vs && rel(u + i, vt + vs) < 1e-9 && d < vt);
    }
}

#[test]
fn disjoint_nested_and_identical_solids() {
    let a = unit_box(v(0., 0., 0.), v(4., 4., 4.));
    let far = unit_box(v(5., 0., 0.), v(6., 1., 1.));
    let (u, d, i) = all_ops(&a, &far, "disjoint");
    assert_vol(u, 65.0, "union");
    assert_vol(d, 64.0, "difference");
    assert_vol(i, 0.0, "intersection");
    let inner = unit_box(v(1., 1., 1.), v(2., 3., 2.));
    let (u, d, i) = all_ops(&a, &inner, "one inside the other");
    assert_vol(u, 64.0, "union");
    assert_vol(d, 62.0, "difference (a box with a cavity)");
    assert_vol(i, 2.0, "intersection");
    let (u, d, i) = all_ops(&inner, &a, "reversed roles");
    assert_vol(u, 64.0, "union");
    assert_vol(d, 0.0, "difference");
    assert_vol(i, 2.0, "intersection");
    let t = tube(12, 3, 2.0, 0.0, 5.0, 1);
    let (u, d, i) = all_ops(&t, &t, "identical");
    let vt = tube_volume(12, 2.0, 5.0);
    assert_vol(u, vt, "A u A = A");
    assert_vol(d, 0.0, "A - A = empty");
    assert_vol(i, vt, "A n A = A");
    let same = boolean(&t, &t, Op::Union).unwrap();
    assert_eq!(same.mesh.triangles.len(), t.triangles.len());
}

#[test]
fn empty_operands_and_results() {
    let a = unit_box(v(0., 0., 0.), v(1., 1., 1.));
    let e = aneumesh_core::TriMesh::new();
    let u = boolean(&a, &e, Op::Union).unwrap();
    assert_vol(check_output(&u, &a, &e, "A u empty"), 1.0, "A u empty");
    let i = boolean(&a, &e, Op::Intersection).unwrap();
    assert!(i.mesh.triangles.is_empty() && i.mesh.positions.is_empty());
    let d = boolean(&e, &a, Op::Difference).unwrap();
    assert!(d.mesh.triangles.is_empty());
}

#[test]
fn invalid_inputs_are_named() {
    let a = unit_box(v(0., 0., 0.), v(1., 1., 1.));
    let mut open = a.clone();
    open.triangles.pop();
    open.face_ids.pop();
    let err = boolean(&a, &open, Op::Union).unwrap_err().to_string();
    assert!(err.contains("input B") && err.contains("edge"), "{err}");
    let mut nan = a.clone();
    nan.positions[3].x = f64::NAN;
    let err = boolean(&nan, &a, Op::Union).unwrap_err().to_string();
    assert!(err.contains("input A") && err.contains("vertex 3"), "{err}");
    let mut inward = a.clone();
    for t in &mut inward.triangles {
        t.swap(1, 2);
    }
    assert!(boolean(&a, &inward, Op::Union).unwrap_err().to_string().contains("input B"));
}

#[test]
fn plane_cut_keeps_the_side_opposite_the_normal_and_caps_it() {
    let t = tube(16, 5, 10.0, 0.0, 30.0, 1);
    for (z, normal) in [(12.0, DVec3::Z), (12.0, -DVec3::Z), (7.5, DVec3::Z)] {
        let out = cut(&t, v(0., 0., z), normal, 9).unwrap();
        let vol = check_solid(&out.mesh, "cut");
        // Pieces of the tube keep their tags; everything else is the cap.
        for (s, f) in out.provenance.iter().zip(&out.mesh.face_ids) {
            assert_eq!(*f, if s.input == 0 { t.face_ids[s.face as usize] } else { 9 });
        }
        let kept = if normal.z > 0.0 { z } else { 30.0 - z };
        assert_vol(vol, tube_volume(16, 10.0, kept), "cut volume");
        let cap = out.mesh.area_of(9);
        assert!(rel(cap, tube_volume(16, 10.0, 1.0)) < 1e-12, "cap area {cap}");
    }
    // An oblique cut through a box: the plane x + y + z = 1.5 halves the unit cube.
    let b = unit_box(v(0., 0., 0.), v(1., 1., 1.));
    let out = cut(&b, v(0.5, 0.5, 0.5), v(1., 1., 1.), 9).unwrap();
    let vol = check_solid(&out.mesh, "oblique cut");
    assert!(rel(vol, 0.5) < 1e-12, "{vol}");
    assert!(cut(&b, v(0., 0., 0.), DVec3::ZERO, 9).is_err());
}
