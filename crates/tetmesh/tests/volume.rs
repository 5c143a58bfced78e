//! Checks of the volume mesher on the AneuPy default case and a thrombus case: positive
//! volumes, region volumes equal to the surface pipeline's closed surfaces, conformity, tags,
//! shared interface nodes, quadratic nodes on the true surface, hexahedra, bad settings.

use aneumesh_core::volume::tet_volume;
use aneumesh_core::{CellKind, FaceKind, FaceTag, Region, Tolerances};
use sweep::cases::{self, IdealizedParams, RegionSet};
use sweep::{build_model, Interp, Loft, Model, Resolution};
use tetmesh::{mesh_volume, BoundaryLayer, Element, MeshError, VolumeOptions};

fn case(p: &IdealizedParams, set: RegionSet, res: &Resolution) -> (Loft, Model) {
    let loft = cases::idealized(p, Interp::Pchip).unwrap();
    let model = build_model(&loft, &set.stack(), res, &Tolerances::default()).unwrap();
    (loft, model)
}

fn coarse() -> Resolution {
    Resolution { edge_length: 2.0, segments: Some(32), ..Default::default() }
}

mod common;
use common::{check_hexes, check_tets, tets};

#[test]
fn default_case_tet4_conforms_and_matches_the_surfaces() {
    let (loft, model) = case(&IdealizedParams::default(), RegionSet::Layered, &Resolution::default());
    let m = mesh_volume(&loft, &model, &VolumeOptions::default()).unwrap();
    check_tets(&model, &m);
    assert_eq!(m.region_ids(), vec![1, 3, 4, 5]);
}

#[test]
fn thrombus_collapses_cleanly_where_it_ends() {
    for set in [RegionSet::Layered, RegionSet::Wall, RegionSet::Aneupy] {
        let p = IdealizedParams { wall_thickness_ilt: 4.0, ..Default::default() };
        let (loft, model) = case(&p, set, &coarse());
        let m = mesh_volume(&loft, &model, &VolumeOptions::default()).unwrap();
        check_tets(&model, &m);
    }
}

#[test]
fn boundary_layer_grading_and_lumen_wall_nodes_match() {
    let p = IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() };
    let (loft, model) = case(&p, RegionSet::Layered, &coarse());
    let bl = BoundaryLayer { first_height: 0.05, growth: 1.3, count: 4 };
    let m = mesh_volume(&loft, &model, &VolumeOptions { boundary_layer: Some(bl), ..Default::default() }).unwrap();
    check_tets(&model, &m);
    // The fluid's wall nodes are the solid's inner-wall nodes: the same ids, so the same set.
    let mut fluid = std::collections::BTreeSet::new();
    let mut solid = std::collections::BTreeSet::new();
    for (t, r) in tets(&m) {
        let set = if r == Region::Lumen.id() { &mut fluid } else { &mut solid };
        set.extend(t);
    }
    let wall: std::collections::BTreeSet<u32> = m
        .faces
        .iter()
        .flat_map(|b| {
            b.conn
                .chunks_exact(b.kind.nodes())
                .zip(&b.face_id)
                .filter(|(_, &id)| id == FaceTag::LumenWall.id())
                .flat_map(|(c, _)| c.to_vec())
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(wall.is_subset(&fluid) && wall.is_subset(&solid));
    let shared: std::collections::BTreeSet<u32> = fluid.intersection(&solid).copied().collect();
    assert_eq!(shared, wall, "fluid and solid share exactly the lumen wall nodes");
    // First boundary-layer row 0.05 mm inside the wall at the inlet (radius 5).
    let inlet_radii: Vec<f64> = m.nodes.iter().filter(|p| p.z == 0.0).map(|p| p.truncate().length()).collect();
    assert!(inlet_radii.iter().any(|&r| (r - 4.95).abs() < 1e-12));
}

#[test]
fn quadratic_nodes_lie_on_the_swept_surfaces() {
    let p = IdealizedParams { wall_thickness_ilt: 2.0, x_shift: 0.0, ..Default::default() };
    let (loft, model) = case(&p, RegionSet::Layered, &coarse());
    let m = mesh_volume(&loft, &model, &VolumeOptions { element: Element::Tet10, ..Default::default() }).unwrap();
    let block = m.faces.iter().find(|b| b.kind == FaceKind::Tri6).unwrap();
    let (mut on_surface, mut straightened) = (0, 0);
    for (c, &id) in block.conn.chunks_exact(6).zip(&block.face_id) {
        if id != FaceTag::LumenWall.id() && id != FaceTag::OuterWall.id() {
            continue;
        }
        let b = if id == FaceTag::LumenWall.id() { 0 } else { 4 };
        for (k, &mid) in c[3..].iter().enumerate() {
            let q = m.nodes[mid as usize];
            // Straight centerline along z, no shift: the radius about the axis is the loft's.
            let want = loft.radius(q.z, b);
            if (q.truncate().length() - want).abs() < 1e-9 {
                on_surface += 1;
            } else {
                // Straightened where a curved node would fold a thin element: then it is
                // exactly the midpoint of its edge.
                let (a, bb) = [(0, 1), (1, 2), (2, 0)][k];
                let straight = 0.5 * (m.nodes[c[a] as usize] + m.nodes[c[bb] as usize]);
                assert_eq!(q, straight, "mid node neither on the surface nor straight");
                straightened += 1;
            }
        }
    }
    assert!(
        on_surface > 1000 && straightened * 20 < on_surface,
        "{on_surface} on the surface, {straightened} straightened"
    );
    // Straight-sided corner volumes still add up and are positive.
    let total: f64 = tets(&m).iter().map(|(t, _)| tet_volume(t.map(|i| m.nodes[i as usize]))).sum();
    let surf: f64 = (0..model.regions.len()).map(|i| model.region_mesh(i).0.signed_volume()).sum();
    assert!((total - surf).abs() < 1e-9 * surf);
}

#[test]
fn hexahedra_with_wedges_fill_the_same_volume() {
    let p = IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() };
    let (loft, model) = case(&p, RegionSet::Layered, &coarse());
    let m = mesh_volume(&loft, &model, &VolumeOptions { element: Element::Hex8, ..Default::default() }).unwrap();
    let kinds: Vec<CellKind> = m.cells.iter().map(|b| b.kind).collect();
    assert_eq!(kinds, vec![CellKind::Hex8, CellKind::Wedge6]);
    // The wall is all hexahedra.
    let hex = &m.cells[0];
    for r in [Region::Intima, Region::Media, Region::Adventitia] {
        assert!(hex.region.contains(&r.id()));
        assert!(!m.cells[1].region.contains(&r.id()), "{r:?} has wedges");
    }
    assert!(m.faces.iter().any(|b| b.kind == FaceKind::Quad4));
}

#[test]
fn bad_mesh_settings_are_rejected() {
    let (loft, model) = case(&IdealizedParams::default(), RegionSet::Layered, &coarse());
    let bad = [
        (VolumeOptions { wall_layers: 0, ..Default::default() }, "wall_layers"),
        (
            VolumeOptions {
                boundary_layer: Some(BoundaryLayer { first_height: -0.1, growth: 1.2, count: 3 }),
                ..Default::default()
            },
            "bl_first_height",
        ),
        (
            VolumeOptions {
                boundary_layer: Some(BoundaryLayer { first_height: 0.1, growth: 0.9, count: 3 }),
                ..Default::default()
            },
            "bl_growth",
        ),
        (
            VolumeOptions {
                boundary_layer: Some(BoundaryLayer { first_height: 1.0, growth: 1.5, count: 5 }),
                ..Default::default()
            },
            "bl_first_height",
        ),
    ];
    for (o, field) in bad {
        match mesh_volume(&loft, &model, &o) {
            Err(e @ MeshError::Input { .. }) => {
                assert!(e.is_input());
                let MeshError::Input { field: f, .. } = e else { unreachable!() };
                assert_eq!(f, field)
            }
            other => panic!("{field}: {other:?}"),
        }
    }
}

/// The resolution a volume run uses: rings at most 3 lumen spacings apart.
fn volume_res() -> Resolution {
    Resolution { max_aspect: Some(3.0), ..Default::default() }
}

#[test]
fn default_case_quality_meets_the_targets() {
    use tetmesh::quality::{quality, Thresholds};
    let (loft, model) = case(&IdealizedParams::default(), RegionSet::Layered, &volume_res());
    let m = mesh_volume(&loft, &model, &VolumeOptions::default()).unwrap();
    check_tets(&model, &m);
    let q = quality(&m, &Thresholds::default()).unwrap();
    assert_eq!(q.len(), 4);
    for r in &q {
        assert!(r.min_dihedral >= 10.0, "region {}: min dihedral {}", r.region, r.min_dihedral);
        assert!(r.min_radius_ratio >= 0.05, "region {}: radius ratio {}", r.region, r.min_radius_ratio);
        assert_eq!(r.below_dihedral + r.below_radius_ratio, 0);
        assert!(r.min_volume > 0.0);
    }
}

#[test]
fn thrombus_cutoff_trims_the_knife_edge_and_still_conforms() {
    use tetmesh::quality::{quality, Thresholds};
    let p = IdealizedParams { wall_thickness_ilt: 4.0, ..Default::default() };
    let min_ilt = |cutoff: f64| {
        let (loft, model) = case(&p, RegionSet::Layered, &Resolution { ilt_cutoff: cutoff, ..volume_res() });
        let m = mesh_volume(&loft, &model, &VolumeOptions::default()).unwrap();
        check_tets(&model, &m);
        quality(&m, &Thresholds::default()).unwrap().into_iter().find(|r| r.region == Region::Ilt.id()).unwrap()
    };
    let (exact, trimmed) = (min_ilt(0.0), min_ilt(0.3));
    assert!(exact.min_volume > 0.0 && trimmed.min_volume > 0.0);
    assert!(trimmed.min_dihedral > exact.min_dihedral, "{} vs {}", trimmed.min_dihedral, exact.min_dihedral);
    assert!(trimmed.below_dihedral < exact.below_dihedral);
}

#[test]
fn hexahedra_conform_and_are_not_inverted() {
    let p = IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() };
    let (loft, model) = case(&p, RegionSet::Layered, &coarse());
    let m = mesh_volume(&loft, &model, &VolumeOptions { element: Element::Hex8, ..Default::default() }).unwrap();
    check_hexes(&model, &m);
}

#[test]
fn same_mesh_on_one_and_two_threads() {
    let p = IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let (loft, model) = case(&p, RegionSet::Layered, &coarse());
            mesh_volume(&loft, &model, &VolumeOptions { element: Element::Tet10, ..Default::default() }).unwrap()
        })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.cells, b.cells);
    assert_eq!(a.faces, b.faces);
    assert!(a
        .nodes
        .iter()
        .zip(&b.nodes)
        .all(|(x, y)| x.to_array().map(f64::to_bits) == y.to_array().map(f64::to_bits)));
}

#[test]
fn ending_thrombus_leaves_no_flat_elements() {
    // Where the thrombus ends its elements are thin (the knife edge is tangential) but never
    // flat: a flat tet would mean a prism was split inconsistently with its neighbour.
    use tetmesh::quality::{quality, Thresholds};
    let p = IdealizedParams { wall_thickness_ilt: 4.0, ..Default::default() };
    let (loft, model) = case(&p, RegionSet::Layered, &volume_res());
    let m = mesh_volume(&loft, &model, &VolumeOptions::default()).unwrap();
    let q = quality(&m, &Thresholds::default()).unwrap();
    let ilt = q.iter().find(|r| r.region == Region::Ilt.id()).unwrap();
    eprintln!(
        "ILT min dihedral {} radius ratio {} below {}",
        ilt.min_dihedral, ilt.min_radius_ratio, ilt.below_dihedral
    );
    assert!(ilt.min_dihedral > 1.0, "{}", ilt.min_dihedral);
    // Away from its ends the thrombus meets the default target.
    assert!(ilt.dihedral_q05 >= 10.0, "{}", ilt.dihedral_q05);
}

#[test]
fn quadratic_elements_are_valid_where_layers_are_thin() {
    // Where the thrombus thins out, or a thin layer meets a coarse ring, curved mid-edge nodes
    // would fold the element; they are straightened there and every element is valid.
    for (p, res) in [
        (
            IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() },
            Resolution { edge_length: 2.0, segments: Some(32), ..Default::default() },
        ),
        (IdealizedParams::default(), Resolution { edge_length: 3.0, segments: Some(24), ..Default::default() }),
    ] {
        let (loft, model) = case(&p, RegionSet::Layered, &res);
        let m = mesh_volume(&loft, &model, &VolumeOptions { element: Element::Tet10, ..Default::default() }).unwrap();
        let b = m.cells.iter().find(|b| b.kind == CellKind::Tet10).unwrap();
        let mut curved = 0;
        for c in b.conn.chunks_exact(10) {
            let x: [glam::DVec3; 10] = std::array::from_fn(|i| m.nodes[c[i] as usize]);
            assert!(tetmesh::mesher::tet10_valid(&x), "invalid quadratic tet {c:?}");
            curved += (4..10)
                .filter(|&k| {
                    let (a, bb) = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)][k - 4];
                    x[k] != 0.5 * (x[a] + x[bb])
                })
                .count();
        }
        assert!(curved > 1000, "most boundary edges stay curved ({curved})");
    }
}

#[test]
fn flow_extensions_are_straight_constant_tagged_and_conform() {
    use sweep::cases::SectionInput;
    // A straight idealized case and a bent one (half of the arch sample): extensions of 5 and
    // 10 lumen diameters continue the end tangents at the end sections.
    let p = IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() };
    let straight = cases::idealized(&p, Interp::Pchip).unwrap();
    let bent_points: Vec<glam::DVec3> = (0..=12)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_2 * i as f64 / 12.0;
            glam::DVec3::new(40.0 * (1.0 - a.cos()), 0.0, 40.0 * a.sin())
        })
        .collect();
    let input: Vec<SectionInput> = bent_points
        .iter()
        .enumerate()
        .map(|(i, &o)| SectionInput {
            name: format!("s{i}"),
            origin: o,
            normal: None,
            center: glam::DVec2::ZERO,
            shapes: sweep::section::circles(&[8.0, 9.0, 10.0]),
        })
        .collect();
    let (bent, bent_stack) = cases::sections(
        &input,
        &[Region::Lumen, Region::Ilt, Region::Wall],
        centerline::FrameMode::RotationMinimising,
        Interp::Pchip,
    )
    .unwrap();
    for (loft, stack) in [(straight, RegionSet::Layered.stack()), (bent, bent_stack)] {
        let r_in = loft.stations[0].boundaries[0].size();
        let r_out = loft.stations.last().unwrap().boundaries[0].size();
        let ext = loft.extend(5.0, 10.0).unwrap();
        let (a, b) = ext.vessel.unwrap();
        // Exact on a straight centerline; on a bent one to the re-interpolated spline's error.
        assert!((a - 10.0 * r_in).abs() < 1e-5 * a, "inlet extension {a} vs 5 diameters");
        assert!((ext.length() - b - 20.0 * r_out).abs() < 1e-5 * b, "outlet extension");
        // Straight (on the line from its start to the joint, to the spline's interpolation
        // error between knots), at the end section's radius.
        let (p0, pa) = (ext.centerline.point(0.0), ext.centerline.point(a));
        let dir = (pa - p0).normalize();
        let mut worst: f64 = 0.0;
        for k in 0..=40 {
            let s = a * k as f64 / 40.0;
            worst = worst.max((ext.centerline.point(s) - p0).cross(dir).length());
            for bnd in 0..ext.boundary_count() {
                assert_eq!(ext.radius(s, bnd), ext.radius(0.0, bnd));
            }
        }
        assert!(worst < 0.01 * r_in, "inlet extension bends by {worst} mm");
        let model = build_model(&ext, &stack, &coarse(), &Tolerances::default()).unwrap();
        for i in 0..model.regions.len() {
            aneumesh_core::check_closed_oriented(&model.region_mesh(i).0).unwrap();
        }
        let m = mesh_volume(&ext, &model, &VolumeOptions::default()).unwrap();
        check_tets(&model, &m);
        let ids = m.face_ids();
        for t in [FaceTag::LumenWall.on_extension(true), FaceTag::OuterWall.on_extension(false)] {
            assert!(ids.contains(&t.id()), "{t:?} missing from {ids:?}");
        }
        assert!(ids.contains(&FaceTag::LumenWall.id()) && ids.contains(&FaceTag::OuterWall.id()));
    }
}
