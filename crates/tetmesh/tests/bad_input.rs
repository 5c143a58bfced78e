//! Bad options and mismatched inputs reach no panic: `mesh_volume` refuses them with an error
//! naming the option, the value and the limit, sizes from an estimate made before anything of
//! that size is allocated.

use aneumesh_core::{Region, Tolerances};
use centerline::{Centerline, FrameMode};
use glam::{DVec2, DVec3};
use std::error::Error;
use sweep::cases::{self, IdealizedParams, RegionSet};
use sweep::section::circles;
use sweep::{build_model, Interp, LayerStack, Loft, Model, Resolution, Station};
use tetmesh::mesher::{MAX_LAYERS, MAX_NODES};
use tetmesh::{mesh_volume, BoundaryLayer, Element, MeshError, VolumeOptions};

fn thrombus_case(res: &Resolution) -> (Loft, Model) {
    let p = IdealizedParams { wall_thickness_ilt: 4.0, ..Default::default() };
    let loft = cases::idealized(&p, Interp::Pchip).unwrap();
    let model = build_model(&loft, &RegionSet::Layered.stack(), res, &Tolerances::default()).unwrap();
    (loft, model)
}

fn coarse() -> Resolution {
    Resolution { edge_length: 4.0, segments: Some(16), ..Default::default() }
}

fn input_error(r: Result<aneumesh_core::VolumeMesh, MeshError>, field: &str, words: &[&str]) {
    match r {
        Err(e @ MeshError::Input { .. }) => {
            assert!(e.is_input());
            let text = e.to_string();
            let MeshError::Input { field: f, .. } = e else { unreachable!() };
            assert_eq!(f, field, "{text}");
            for w in words {
                assert!(text.contains(w), "{text:?} should mention {w:?}");
            }
        }
        Err(other) => panic!("{field}: expected an input error, got {other}"),
        Ok(m) => panic!("{field}: expected an input error, got a mesh of {} cells", m.cell_count()),
    }
}

#[test]
fn layer_counts_and_edge_length_are_bounded() {
    let (loft, model) = thrombus_case(&coarse());
    let o = VolumeOptions::default();
    let limit = MAX_LAYERS.to_string();
    input_error(mesh_volume(&loft, &model, &VolumeOptions { wall_layers: usize::MAX, ..o }), "wall_layers", &[&limit]);
    input_error(mesh_volume(&loft, &model, &VolumeOptions { ilt_layers: Some(1 << 40), ..o }), "ilt_layers", &[&limit]);
    let bl = BoundaryLayer { first_height: 1e-3, growth: 1.0, count: usize::MAX };
    input_error(mesh_volume(&loft, &model, &VolumeOptions { boundary_layer: Some(bl), ..o }), "bl_count", &[&limit]);
    input_error(mesh_volume(&loft, &model, &VolumeOptions { edge_length: 0.0, ..o }), "edge_length", &["positive"]);
    input_error(
        mesh_volume(&loft, &model, &VolumeOptions { edge_length: f64::NAN, ..o }),
        "edge_length",
        &["positive"],
    );
    // A positive but tiny edge length asks for millions of elements through the 4 mm thrombus.
    input_error(
        mesh_volume(&loft, &model, &VolumeOptions { edge_length: 1e-9, ..o }),
        "edge_length",
        &["thrombus", &limit, "ilt_layers"],
    );
}

#[test]
fn huge_meshes_are_refused_from_an_estimate() {
    // 2048 segments: the core disk is about 4e5 nodes a ring, over two hundred rings.
    let (loft, model) = thrombus_case(&Resolution { edge_length: 0.5, segments: Some(2048), ..Default::default() });
    let o = VolumeOptions { ilt_layers: Some(2), ..Default::default() };
    input_error(mesh_volume(&loft, &model, &o), "segments", &["nodes", &MAX_NODES.to_string()]);
    // Many rows on a moderate grid: the boundary layers are what asks for the nodes. (Wall
    // layers no longer can: a count beyond what fits the layer's thickness against its edges
    // is lowered to that, `tetmesh::layers`, as the test below shows.)
    let (loft, model) = thrombus_case(&Resolution { edge_length: 1.0, segments: Some(1024), ..Default::default() });
    let bl = BoundaryLayer { first_height: 1e-4, growth: 1.0, count: MAX_LAYERS };
    input_error(mesh_volume(&loft, &model, &VolumeOptions { boundary_layer: Some(bl), ..o }), "bl_count", &["nodes"]);
}

#[test]
fn wall_layers_beyond_what_fits_build_the_mesh_of_the_count_that_fits() {
    // 1 mm layers against 2 mm edges: one element of at least 0.4 times the edge fits, so any
    // larger count, up to the limit, builds the very mesh of one, and the 6 mm thrombus keeps
    // its own count (the rule is for wall layers only).
    let (loft, model) = thrombus_case(&Resolution { edge_length: 2.0, segments: Some(32), ..Default::default() });
    let one = mesh_volume(&loft, &model, &VolumeOptions { wall_layers: 1, edge_length: 2.0, ..Default::default() });
    let many =
        mesh_volume(&loft, &model, &VolumeOptions { wall_layers: MAX_LAYERS, edge_length: 2.0, ..Default::default() });
    let (one, many) = (one.unwrap(), many.unwrap());
    assert_eq!(one.nodes, many.nodes);
    assert_eq!(one.cells, many.cells);
    // On a grid fine enough for two, two are kept.
    let (_, model) = thrombus_case(&Resolution { edge_length: 1.0, ..Default::default() });
    for b in 2..model.stack().boundaries().len() {
        assert_eq!(tetmesh::layers::wall_sublayers(&model, b, 2), 2, "boundary {b}");
        assert_eq!(tetmesh::layers::wall_sublayers(&model, b, 5), 2, "boundary {b}");
    }
}

#[test]
fn a_loft_that_is_not_the_models_is_refused_for_curved_nodes() {
    // The model of a 100 mm vessel meshed with a 10 mm loft: quadratic nodes need frames half
    // way between the rings, which the short centerline does not have.
    let (_, model) = thrombus_case(&coarse());
    let cl = Centerline::straight(DVec3::ZERO, DVec3::new(0.0, 0.0, 10.0)).unwrap();
    let st = |s: f64| Station {
        name: format!("{s}"),
        s,
        center: DVec2::ZERO,
        boundaries: circles(&[5.0, 5.0, 6.0, 7.0, 8.0]),
    };
    let short = Loft::new(cl, FrameMode::RotationMinimising, vec![st(0.0), st(10.0)], Interp::Pchip).unwrap();
    match mesh_volume(&short, &model, &VolumeOptions { element: Element::Tet10, ..Default::default() }) {
        Err(e @ MeshError::Frames(_)) => {
            assert!(!e.is_input());
            assert!(e.source().is_some());
            assert!(e.to_string().contains("outside the centerline"), "{e}");
        }
        other => panic!("expected a frames error, got {:?}", other.map(|m| m.cell_count())),
    }
}

#[test]
fn stack_errors_keep_the_sweeps_cause() {
    // A stack whose tags the sweep refuses never gets as far as a model, but the mesher's error
    // type carries the sweep's when it meets one.
    let e = MeshError::from(
        LayerStack::new(vec![0, 1], vec![Region::Lumen, Region::Wall]).unwrap().boundary_tag(5).unwrap_err(),
    );
    assert!(e.is_input() && e.source().is_some());
}
