//! Issue 14: self-intersecting inputs are refused (where the result could see them), n-ary
//! unions and intersections give the pairwise results, and out-of-range coordinates are
//! refused rather than panicking.

use aneumesh_core::TriMesh;
use csg::nary::{intersect_all, union_all};
use csg::shapes::{cuboid, sphere};
use csg::{boolean, boolean_trusted, cut, CsgError, Op};
use glam::DVec3;

fn concat(a: &TriMesh, b: &TriMesh) -> TriMesh {
    let mut m = a.clone();
    let n = m.positions.len() as u32;
    m.positions.extend_from_slice(&b.positions);
    m.triangles.extend(b.triangles.iter().map(|t| t.map(|v| v + n)));
    m.face_ids.extend_from_slice(&b.face_ids);
    m
}

fn two_boxes() -> TriMesh {
    concat(&cuboid(DVec3::ZERO, DVec3::ONE, 1), &cuboid(DVec3::splat(0.5), DVec3::splat(1.5), 1))
}

#[test]
fn self_intersecting_inputs_are_refused_naming_the_input_and_two_triangles() {
    let c = cuboid(DVec3::new(2.0, 0.0, 0.0), DVec3::new(3.0, 1.0, 1.0), 2);
    // Without the check the union would count the overlap twice: 3.0 instead of 2.875.
    let unchecked = boolean_trusted(&two_boxes(), &c, Op::Union).unwrap();
    assert!((unchecked.mesh.signed_volume() - 3.0).abs() < 1e-12);
    match boolean(&c, &two_boxes(), Op::Union) {
        Err(CsgError::SelfIntersecting { input: "B", triangles: (i, j) }) => assert!(i < j && j >= 12),
        r => panic!("{r:?}"),
    }
    // c - B keeps B's pieces inside c only, and B lies outside c's box: nothing to see.
    let r = boolean(&c, &two_boxes(), Op::Difference).unwrap();
    assert!((r.mesh.signed_volume() - 1.0).abs() < 1e-12);
    let e = boolean(&two_boxes(), &c, Op::Union).unwrap_err();
    assert!(matches!(e, CsgError::SelfIntersecting { input: "A", .. }), "{e}");
    assert!(e.to_string().contains("input A intersects itself"), "{e}");
    let e = cut(&two_boxes(), DVec3::new(0.0, 0.0, 0.7), DVec3::Z, 3).unwrap_err();
    assert!(matches!(e, CsgError::SelfIntersecting { input: "A", .. }), "{e}");
}

#[test]
fn a_crossing_outside_what_the_op_keeps_is_accepted() {
    // B reaches x = 0.2 only; the second box (x >= 0.5) holds every crossing, and the
    // intersection drops all of it.
    let far = cuboid(DVec3::new(-1.0, 0.0, 0.0), DVec3::new(0.2, 1.0, 1.0), 2);
    let r = boolean(&two_boxes(), &far, Op::Intersection).unwrap();
    assert!((r.mesh.signed_volume() - 0.2).abs() < 1e-12);
    // B - A keeps A's pieces inside B only: the same.
    let r = boolean(&far, &two_boxes(), Op::Difference).unwrap();
    assert!((r.mesh.signed_volume() - 1.0).abs() < 1e-12);
    // A union sees everything.
    assert!(boolean(&two_boxes(), &far, Op::Union).is_err());
}

#[test]
fn disjoint_union_is_the_pairwise_boolean_up_to_vertex_numbering() {
    let a = sphere(DVec3::ZERO, 1.0, 12, 6, 1);
    let b = sphere(DVec3::new(5.0, 0.0, 0.0), 1.0, 12, 6, 2);
    let c = sphere(DVec3::new(10.0, 0.0, 0.0), 1.0, 12, 6, 3);
    let pairwise = boolean(&boolean(&a, &b, Op::Union).unwrap().mesh, &c, Op::Union).unwrap().mesh;
    let all = union_all(vec![a.clone(), b.clone(), c.clone()]).unwrap();
    // The same triangles (by corner coordinates) with the same face ids; only the vertex
    // numbering may differ (the boolean renumbers vertices in order of first use).
    let corners = |m: &TriMesh| {
        let mut v: Vec<_> = (0..m.triangles.len())
            .map(|t| (m.triangles[t].map(|i| m.positions[i as usize].to_array().map(f64::to_bits)), m.face_ids[t]))
            .collect();
        v.sort();
        v
    };
    assert_eq!(corners(&all), corners(&pairwise));
}

#[test]
fn many_term_unions_and_intersections_match_the_chain() {
    // A row of overlapping spheres (one group) and one far away (another group).
    let mut solids: Vec<TriMesh> =
        (0..6).map(|i| sphere(DVec3::new(1.5 * i as f64, 0.0, 0.0), 1.0, 16, 8, i)).collect();
    solids.push(cuboid(DVec3::new(40.0, 0.0, 0.0), DVec3::new(41.0, 1.0, 1.0), 9));
    let mut chain = solids[0].clone();
    for s in &solids[1..] {
        chain = boolean(&chain, s, Op::Union).unwrap().mesh;
    }
    let all = union_all(solids.clone()).unwrap();
    assert!(aneumesh_core::check_closed_oriented(&all).is_ok());
    assert!(aneumesh_core::intersect::find_self_intersections(&all, 1).is_empty());
    assert!((all.signed_volume() - chain.signed_volume()).abs() < 1e-9 * chain.signed_volume());
    // Intersections: three spheres that all meet, and a set whose boxes do not.
    let three: Vec<TriMesh> = solids[..3].to_vec();
    let i3 = intersect_all(three.clone()).unwrap();
    let pair = boolean(&boolean(&three[0], &three[1], Op::Intersection).unwrap().mesh, &three[2], Op::Intersection);
    assert_eq!(i3, pair.unwrap().mesh);
    assert!(intersect_all(solids.clone()).unwrap().triangles.is_empty());
    assert!(union_all(vec![]).unwrap().triangles.is_empty());
}

#[test]
fn coordinates_out_of_range_are_refused_not_a_panic() {
    let tiny = cuboid(DVec3::ZERO, DVec3::splat(1e-50), 1);
    assert!(matches!(cut(&tiny, DVec3::ZERO, DVec3::Z, 3), Err(CsgError::Invalid { input: "A", .. })));
    let huge = cuboid(DVec3::ZERO, DVec3::splat(1e150), 1);
    assert!(matches!(cut(&huge, DVec3::ZERO, DVec3::Z, 3), Err(CsgError::BadPlane(_))));
    assert!(matches!(boolean(&huge, &tiny, Op::Union), Err(CsgError::Invalid { .. })));
}
