//! Bad input reaches no panic: every public entry point refuses it with an error that names the
//! field, the value and the limit. Sizes are refused from an estimate, before anything of that
//! size is allocated (each of these would otherwise ask for gigabytes or overflow).

use aneumesh_core::{Region, Tolerances};
use centerline::{Centerline, FrameMode};
use glam::{DVec2, DVec3};
use sweep::cases::{self, IdealizedParams, RegionSet};
use sweep::model::{grid_size, MAX_SEGMENTS, MAX_VERTICES};
use sweep::section::circles;
use sweep::{build_model, Interp, LayerStack, Loft, Resolution, Shape, Station, SweepError};

fn loft() -> Loft {
    cases::idealized(&IdealizedParams::default(), Interp::Pchip).unwrap()
}

/// The error's field and its message, which must mention every one of `words`.
fn input_error(r: Result<impl std::fmt::Debug, SweepError>, field: &str, words: &[&str]) {
    match r {
        Err(e @ SweepError::Input { .. }) => {
            assert!(e.is_input());
            let text = e.to_string();
            let SweepError::Input { field: f, .. } = e else { unreachable!() };
            assert_eq!(f, field, "{text}");
            for w in words {
                assert!(text.contains(w), "{text:?} should mention {w:?}");
            }
        }
        other => panic!("{field}: expected an input error, got {other:?}"),
    }
}

fn build(res: Resolution) -> Result<sweep::Model, SweepError> {
    build_model(&loft(), &RegionSet::Layered.stack(), &res, &Tolerances::default())
}

#[test]
fn resolution_fields_are_checked() {
    let d = Resolution::default();
    input_error(build(Resolution { edge_length: f64::NAN, ..d }), "edge_length", &["positive"]);
    input_error(build(Resolution { segments: Some(2), ..d }), "segments", &["100000"]);
    input_error(build(Resolution { chord_tol: Some(-1.0), ..d }), "chord_tol", &["positive"]);
    input_error(build(Resolution { min_segments: usize::MAX, ..d }), "min_segments", &["100000"]);
    input_error(build(Resolution { along_tol_factor: 0.0, ..d }), "along_tol_factor", &["positive"]);
    input_error(build(Resolution { max_aspect: Some(0.0), ..d }), "max_aspect", &["positive"]);
    input_error(build(Resolution { ilt_cutoff: f64::INFINITY, ..d }), "ilt_cutoff", &["positive"]);
}

#[test]
fn huge_resolutions_are_refused_from_an_estimate() {
    let d = Resolution::default();
    // Segments around: from the edge length, the chordal tolerance, or given.
    input_error(build(Resolution { edge_length: 1e-300, ..d }), "edge_length", &["segments around", "100000"]);
    input_error(build(Resolution { chord_tol: Some(1e-300), ..d }), "chord_tol", &["segments around", "100000"]);
    // Rings along: 100 mm at 1e-6 mm steps is 1e8 rings.
    input_error(
        build(Resolution { edge_length: 1e-6, segments: Some(8), ..d }),
        "edge_length",
        &["vertices", &MAX_VERTICES.to_string(), "larger edge_length"],
    );
    input_error(
        build(Resolution { along_tol_factor: 1e-20, segments: Some(8), ..d }),
        "along_tol_factor",
        &["vertices", "larger along_tol_factor"],
    );
    input_error(
        build(Resolution { max_aspect: Some(1e-9), segments: Some(8), ..d }),
        "max_aspect",
        &["vertices", "larger max_aspect"],
    );
    // The caps of 100000 segments alone would be 1e9 points each.
    input_error(build(Resolution { segments: Some(MAX_SEGMENTS), ..d }), "segments", &["vertices", "fewer segments"]);
    // grid_size itself checks the same.
    input_error(
        grid_size(&loft(), &RegionSet::Layered.stack(), &Resolution { edge_length: 1e-6, segments: Some(8), ..d }),
        "edge_length",
        &["vertices"],
    );
    // A fine but reasonable grid still builds.
    assert!(build(Resolution { edge_length: 4.0, segments: Some(1024), ..d }).is_ok());
}

#[test]
fn layer_stacks_are_checked_against_the_loft() {
    let res = Resolution { edge_length: 4.0, segments: Some(16), ..Default::default() };
    let t = Tolerances::default();
    let check = |stack: LayerStack, field: &str, words: &[&str]| {
        input_error(build_model(&loft(), &stack, &res, &t), field, words);
        input_error(grid_size(&loft(), &stack, &res), field, words);
    };
    use Region::*;
    check(LayerStack { boundaries: vec![], regions: vec![] }, "layers", &["at least one"]);
    check(LayerStack { boundaries: vec![0, 4], regions: vec![Lumen] }, "layers", &["1 regions for 2 boundaries"]);
    check(LayerStack { boundaries: vec![0, 4], regions: vec![Wall, Lumen] }, "layers", &["lumen"]);
    check(LayerStack { boundaries: vec![0, 4], regions: vec![Lumen, Lumen] }, "layers", &["twice"]);
    check(
        LayerStack { boundaries: vec![0, 7], regions: vec![Lumen, Wall] },
        "stack.boundaries",
        &["boundary 7", "5 boundaries"],
    );
    check(LayerStack { boundaries: vec![4, 0], regions: vec![Lumen, Wall] }, "stack.boundaries", &["increase"]);
    check(LayerStack { boundaries: vec![0, 1, 4], regions: vec![Lumen, Media, Ilt] }, "layers", &["not a vessel wall"]);
    // boundary_tag on a boundary the stack does not have.
    let s = RegionSet::Wall.stack();
    assert!(matches!(s.boundary_tag(7), Err(SweepError::Input { .. })));
}

#[test]
fn absurd_flow_extensions_are_refused() {
    input_error(loft().extend(1e300, 0.0), "extend_inlet", &["limit", "shorter"]);
    input_error(loft().extend(0.0, 1e9), "extend_outlet", &["limit"]);
    assert!(loft().extend(2.0, 3.0).is_ok());
}

#[test]
fn hand_made_contours_are_refused_by_the_loft() {
    let cl = Centerline::straight(DVec3::ZERO, DVec3::new(0.0, 0.0, 10.0)).unwrap();
    let st =
        |s: f64, shape: Shape| Station { name: format!("at {s}"), s, center: DVec2::ZERO, boundaries: vec![shape] };
    let broken = Shape::Contour { points: vec![DVec2::X, DVec2::Y], angles: vec![0.0] };
    let r = Loft::new(
        cl.clone(),
        FrameMode::RotationMinimising,
        vec![st(0.0, broken), st(10.0, circles(&[1.0]).remove(0))],
        Interp::Pchip,
    );
    input_error(r, "at 0.radii[0]", &["contour"]);
    let wrapped = Shape::Offset { base: Box::new(Shape::Contour { points: vec![], angles: vec![] }), by: 1.0 };
    let r = Loft::new(
        cl,
        FrameMode::RotationMinimising,
        vec![st(0.0, circles(&[1.0]).remove(0)), st(10.0, wrapped)],
        Interp::Pchip,
    );
    input_error(r, "at 10.radii[0]", &["at least 3"]);
}

#[test]
fn tables_of_zero_angles_do_not_divide_by_zero() {
    let shape = cases::SacShape { ellipticity: 0.7, ..Default::default() };
    let l = cases::idealized_shaped(&IdealizedParams::default(), &shape, Interp::Pchip).unwrap();
    let t = l.table(0);
    assert_eq!(t.angles(), 1);
    let mut out = Vec::new();
    t.ring(10.0, 0, &mut out);
    assert_eq!(out.len(), 5);
    t.outer_ring(10.0, 0, &mut out);
    assert_eq!(out.len(), 1);
}
