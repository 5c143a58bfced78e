//! Data-driven checks of the surface pipeline: every region closed and oriented, volumes
//! against the exact loft, stations reproduced, interfaces shared, determinism, and the
//! errors of impossible inputs.

use aneumesh_core::{check_closed_oriented, FaceTag, Region, Tolerances, TriMesh};
use centerline::{Centerline, FrameMode};
use glam::{DVec2, DVec3};
use sweep::cases::{self, IdealizedParams, RegionSet, SectionInput};
use sweep::{build_model, Interp, LayerStack, Loft, Model, Resolution, Shape, Station, SweepError};

fn model(p: &IdealizedParams, set: RegionSet, res: &Resolution) -> Model {
    let loft = cases::idealized(p, Interp::Pchip).unwrap();
    build_model(&loft, &set.stack(), res, &Tolerances::default()).unwrap()
}

/// Check helper: every region closed, 2-manifold, outward; returns (region, mesh volume, loft volume).
fn check_all(m: &Model) -> Vec<(Region, f64, f64)> {
    (0..m.regions.len())
        .map(|i| {
            let (mesh, _) = m.region_mesh(i);
            let stats = check_closed_oriented(&mesh).unwrap_or_else(|e| panic!("{:?}: {e}", m.regions[i].region));
            let hits = aneumesh_core::intersect::find_self_intersections(&mesh, 1);
            assert!(hits.is_empty(), "{:?} self-intersects: {hits:?}", m.regions[i].region);
            (m.regions[i].region, stats.volume, m.regions[i].loft_volume)
        })
        .collect()
}

fn outer_solid(p: &IdealizedParams, res: &Resolution) -> TriMesh {
    let loft = cases::idealized(p, Interp::Pchip).unwrap();
    let stack = LayerStack { boundaries: vec![4], regions: vec![Region::Lumen] };
    let m = build_model(&loft, &stack, res, &Tolerances::default()).unwrap();
    m.region_mesh(0).0
}

#[test]
fn default_case_regions_are_closed_and_match_the_loft() {
    let p = IdealizedParams::default();
    let res = Resolution::default();
    let m = model(&p, RegionSet::Layered, &res);
    let got = check_all(&m);
    let names: Vec<Region> = got.iter().map(|g| g.0).collect();
    // No thrombus by default: AneuPy's four solids' worth of regions.
    assert_eq!(names, vec![Region::Lumen, Region::Intima, Region::Media, Region::Adventitia]);
    for (r, v, lv) in &got {
        let rel = (v - lv).abs() / lv;
        assert!(rel < 1e-3, "{r:?}: mesh volume {v} vs loft {lv} ({rel})");
    }
    // Regions tile the outer solid exactly: same vertices, planar caps.
    let sum: f64 = got.iter().map(|g| g.1).sum();
    let outer = outer_solid(&p, &res).signed_volume();
    assert!((sum - outer).abs() < 1e-9 * outer, "{sum} vs {outer}");
}

#[test]
fn thrombus_case_has_an_ilt_region_only_where_it_is_thick() {
    let p = IdealizedParams { wall_thickness_ilt: 4.0, ..Default::default() };
    let m = model(&p, RegionSet::Layered, &Resolution::default());
    let got = check_all(&m);
    assert_eq!(got[1].0, Region::Ilt);
    let ilt = &m.regions[1];
    // AneuPy thins the lumen only at stations 4, 5, 6, so the thrombus lies strictly between
    // the stations at z = 30 and z = 70.
    for t in &ilt.triangles {
        for &v in t {
            let z = m.positions[v as usize].z;
            assert!(z >= 30.0 - 1e-9 && z <= 70.0 + 1e-9, "ILT vertex at z = {z}");
        }
    }
    // The thrombus has no caps, and meets the intima on the ilt_intima tag.
    let ids: Vec<u32> = TriMesh::from_pool(&m.positions, &ilt.triangles, &ilt.face_ids).face_id_set();
    assert_eq!(ids, vec![FaceTag::LumenWall.id(), FaceTag::IltIntima.id()]);
    let intima = TriMesh::from_pool(&m.positions, &m.regions[2].triangles, &m.regions[2].face_ids);
    assert_eq!(
        intima.face_id_set(),
        vec![1, 2, 3, FaceTag::Inlet(Region::Intima).id(), FaceTag::Outlet(Region::Intima).id()]
    );
    for (r, v, lv) in &got {
        assert!((v - lv).abs() / lv < 1e-3, "{r:?}: {v} vs {lv}");
    }
}

#[test]
fn region_sets_partition_the_same_solid() {
    let p = IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() };
    let res = Resolution { edge_length: 2.0, min_segments: 32, ..Default::default() };
    let outer = outer_solid(&p, &res).signed_volume();
    for set in [RegionSet::Layered, RegionSet::Wall, RegionSet::Aneupy] {
        let m = model(&p, set, &res);
        let sum: f64 = check_all(&m).iter().map(|g| g.1).sum();
        assert!((sum - outer).abs() < 1e-9 * outer, "{set:?}: {sum} vs {outer}");
    }
}

#[test]
fn interfaces_share_vertices() {
    let p = IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() };
    let m = model(&p, RegionSet::Layered, &Resolution { edge_length: 2.0, min_segments: 32, ..Default::default() });
    let tagged = |ri: usize, tag: FaceTag| -> Vec<u32> {
        let r = &m.regions[ri];
        let mut v: Vec<u32> =
            r.triangles.iter().zip(&r.face_ids).filter(|(_, &f)| f == tag.id()).flat_map(|(t, _)| *t).collect();
        v.sort();
        v.dedup();
        v
    };
    // The lumen wall seen from the fluid is exactly the union of what the solids see.
    let fluid = tagged(0, FaceTag::LumenWall);
    let mut solid: Vec<u32> = [tagged(1, FaceTag::LumenWall), tagged(2, FaceTag::LumenWall)].concat();
    solid.sort();
    solid.dedup();
    assert_eq!(fluid, solid);
    assert_eq!(tagged(2, FaceTag::IntimaMedia), tagged(3, FaceTag::IntimaMedia));
    assert_eq!(tagged(3, FaceTag::MediaAdventitia), tagged(4, FaceTag::MediaAdventitia));
}

#[test]
fn every_station_is_reproduced_exactly() {
    let p = IdealizedParams { x_shift: 5.0, wall_thickness_ilt: 2.0, ..Default::default() };
    for interp in [Interp::Pchip, Interp::C2] {
        let loft = cases::idealized(&p, interp).unwrap();
        for st in &loft.stations {
            for (b, shape) in st.boundaries.iter().enumerate() {
                let r = shape.size();
                assert!((loft.radius(st.s, b) - r).abs() <= 1e-9 * r, "{} b{b}", st.name);
            }
            assert!((loft.center(st.s) - st.center).length() <= 1e-12);
        }
    }
    // The mesh has a ring at every station, with vertices on the given circle.
    let m = model(&p, RegionSet::Layered, &Resolution::default());
    let loft = cases::idealized(&p, Interp::Pchip).unwrap();
    for st in &loft.stations {
        let k = m.rings.iter().position(|&s| s == st.s).expect("ring at station");
        for b in 0..5 {
            let c = DVec3::new(st.center.x, st.center.y, st.s);
            for j in 0..m.segments {
                let v = m.positions[m.vid(k, b, j) as usize];
                let r = (v - c).length();
                let want = st.boundaries[b].size();
                assert!((r - want).abs() <= 1e-9 * want, "{} b{b}: {r} vs {want}", st.name);
            }
        }
    }
}

#[test]
fn volume_converges_at_second_order() {
    let p = IdealizedParams::default();
    let mut errs = Vec::new();
    for (h, n) in [(2.0, 32), (1.0, 64), (0.5, 128)] {
        let m = model(&p, RegionSet::Layered, &Resolution { edge_length: h, segments: Some(n), ..Default::default() });
        let (mesh, _) = m.region_mesh(0);
        errs.push((mesh.signed_volume() - m.regions[0].loft_volume).abs() / m.regions[0].loft_volume);
    }
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(order > 1.8 && order < 2.3, "order {order} from {errs:?}");
    }
}

#[test]
fn same_output_on_one_and_two_threads() {
    let p = IdealizedParams { wall_thickness_ilt: 2.0, ..Default::default() };
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| model(&p, RegionSet::Layered, &Resolution::default()))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.positions.len(), b.positions.len());
    assert!(a
        .positions
        .iter()
        .zip(&b.positions)
        .all(|(x, y)| x.to_array().map(f64::to_bits) == y.to_array().map(f64::to_bits)));
    assert_eq!(a.regions, b.regions);
}

#[test]
fn aneupy_manual_example_keeps_its_necks() {
    // AneuPy's own manual example: its smoothing fit dips to 4.36 mm between stations of 4.5.
    let z = [0., 10., 20., 30., 50., 70., 80., 90., 100.];
    let outer = [5., 5., 5., 7., 12.5, 7., 5., 5., 5.];
    let inner = [4.5, 4.5, 4.5, 6.7, 10.3, 6.7, 4.5, 4.5, 4.5];
    let input: Vec<SectionInput> = (0..9)
        .map(|i| SectionInput {
            name: format!("s{i}"),
            origin: DVec3::new(0., 0., z[i]),
            normal: Some(DVec3::Z),
            center: DVec2::ZERO,
            shapes: sweep::section::circles(&[inner[i], outer[i]]),
        })
        .collect();
    let (loft, stack) =
        cases::sections(&input, &[Region::Lumen, Region::Wall], FrameMode::RotationMinimising, Interp::Pchip).unwrap();
    for k in 0..=400 {
        let s = 100.0 * k as f64 / 400.0;
        let r = loft.radius(s, 0);
        if s <= 20.0 || s >= 80.0 {
            assert!((r - 4.5).abs() < 1e-12, "lumen {r} at {s}");
            assert!((loft.radius(s, 1) - 5.0).abs() < 1e-12);
        }
        assert!(r >= 4.5 - 1e-12 && r <= 10.3 + 1e-12);
    }
    let m = build_model(&loft, &stack, &Resolution::default(), &Tolerances::default()).unwrap();
    check_all(&m);
}

fn arc_loft(bend_radius: f64, tube_radius: f64) -> Loft {
    // A half circle of the given radius in the xz plane.
    let pts: Vec<DVec3> = (0..=24)
        .map(|i| {
            let a = std::f64::consts::PI * i as f64 / 24.0;
            DVec3::new(bend_radius * (1.0 - a.cos()), 0.0, bend_radius * a.sin())
        })
        .collect();
    let cl = Centerline::interpolate(&pts).unwrap();
    let l = cl.length();
    let st = |name: &str, s: f64| Station {
        name: name.into(),
        s,
        center: DVec2::ZERO,
        boundaries: vec![Shape::Circle { radius: tube_radius }],
    };
    Loft::new(cl, FrameMode::RotationMinimising, vec![st("in", 0.0), st("out", l)], Interp::Pchip).unwrap()
}

#[test]
fn curved_tube_matches_pappus() {
    let loft = arc_loft(30.0, 12.0);
    let stack = LayerStack { boundaries: vec![0], regions: vec![Region::Lumen] };
    let m = build_model(&loft, &stack, &Resolution::default(), &Tolerances::default()).unwrap();
    let (mesh, _) = m.region_mesh(0);
    check_closed_oriented(&mesh).unwrap();
    assert!(aneumesh_core::intersect::find_self_intersections(&mesh, 1).is_empty());
    // Pappus: section area times the length of the path of its centroid.
    let pappus = std::f64::consts::PI * 144.0 * loft.length();
    assert!((m.regions[0].loft_volume - pappus).abs() / pappus < 1e-6, "{} vs {pappus}", m.regions[0].loft_volume);
    assert!((mesh.signed_volume() - pappus).abs() / pappus < 1e-3);
}

#[test]
fn fold_check_fires_exactly_at_the_radius_of_curvature() {
    let stack = LayerStack { boundaries: vec![0], regions: vec![Region::Lumen] };
    let res = Resolution { edge_length: 2.0, segments: Some(32), ..Default::default() };
    // The interpolated half circle's curvature is close to, not exactly, 1/30; ask the
    // centerline for its largest value and test on both sides of it.
    let cl = arc_loft(30.0, 1.0).centerline;
    let (_, kmax) = cl.max_curvature(0.0, cl.length());
    let rho = 1.0 / kmax;
    assert!(build_model(&arc_loft(30.0, rho * 0.98), &stack, &res, &Tolerances::default()).is_ok());
    match build_model(&arc_loft(30.0, rho * 1.02), &stack, &res, &Tolerances::default()) {
        Err(e @ SweepError::Fold { .. }) => {
            assert!(!e.is_input());
            let m = e.to_string();
            assert!(m.contains("fold") && m.contains("radius of curvature"), "{m}")
        }
        other => panic!("expected a fold error, got {other:?}"),
    }
}

#[test]
fn impossible_inputs_name_the_field() {
    let bad = [
        (IdealizedParams { length: -5.0, ..Default::default() }, "length"),
        (IdealizedParams { radius_dilated: f64::NAN, ..Default::default() }, "radius_dilated"),
        (IdealizedParams { wall_thickness_media: -1.0, ..Default::default() }, "wall_thickness_media"),
        (IdealizedParams { wall_thickness_ilt: 12.0, ..Default::default() }, "wall_thickness_ILT"),
        (IdealizedParams { x_shift: f64::INFINITY, ..Default::default() }, "x_shift"),
    ];
    for (p, field) in bad {
        match cases::idealized(&p, Interp::Pchip) {
            Err(SweepError::Input { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected an input error, got {other:?}"),
        }
    }
}

#[test]
fn zero_thickness_layer_is_left_out() {
    let p = IdealizedParams { wall_thickness_media: 0.0, ..Default::default() };
    let m = model(&p, RegionSet::Layered, &Resolution { edge_length: 2.0, min_segments: 32, ..Default::default() });
    let got = check_all(&m);
    assert_eq!(got.iter().map(|g| g.0).collect::<Vec<_>>(), vec![Region::Lumen, Region::Intima, Region::Adventitia]);
}

#[test]
fn sampled_surface_is_the_nurbs_sweep() {
    // The loft's profiles in B-spline form and its sections as rational circles: the sampled
    // vertices must be the NURBS surface's points to round-off.
    use sweep::nurbs::NurbsCurve;
    let p = IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() };
    let loft = cases::idealized(&p, Interp::Pchip).unwrap();
    let splines: Vec<NurbsCurve> =
        loft.profile_hermites().iter().map(|(_, h)| NurbsCurve::from_hermite(&h.x, &h.y, &h.d).unwrap()).collect();
    let m = build_model(&loft, &RegionSet::Layered.stack(), &Resolution::default(), &Tolerances::default()).unwrap();
    for (k, &s) in m.rings.iter().enumerate() {
        // Boundary radii from the B-splines: the outer size minus the thicknesses outside.
        let (cu, cv, outer) = (splines[0].eval_scalar(s), splines[1].eval_scalar(s), splines[2].eval_scalar(s));
        let mut r = vec![outer; 5];
        for b in (0..4).rev() {
            r[b] = r[b + 1] - splines[3 + b].eval_scalar(s).max(0.0);
        }
        let f = &m.frames[k];
        let centre = f.origin + cu * f.normal + cv * f.binormal;
        for b in 0..5 {
            let circle = NurbsCurve::circle(centre, f.normal, f.binormal, r[b]);
            for j in (0..m.segments).step_by(7) {
                let theta = 2.0 * std::f64::consts::PI * j as f64 / m.segments as f64;
                let q = circle.eval(NurbsCurve::circle_param_for_angle(theta));
                let v = m.positions[m.vid(k, b, j) as usize];
                assert!((q - v).length() < 1e-9, "ring {k} boundary {b} angle {j}: {q} vs {v}");
            }
        }
    }
}

#[test]
fn descriptors_of_the_default_case_are_analytic() {
    // Outer wall: neck radius 5 + 3, sac 12 + 3 offset by x_shift 4 from the axis.
    let m = model(&IdealizedParams::default(), RegionSet::Layered, &Resolution::default());
    let d = sweep::descriptors::descriptors(&m);
    assert!((d.d_max - 30.0).abs() < 1e-9 && (d.d_pn - 16.0).abs() < 1e-9 && (d.d_dn - 16.0).abs() < 1e-9);
    assert!((d.s_d_max - 50.0).abs() < 1e-9);
    assert!((d.r_anterior - 19.0).abs() < 1e-9 && (d.r_posterior - 11.0).abs() < 1e-9);
    assert!((d.beta - 11.0 / 19.0).abs() < 1e-9 && (d.chi - 30.0 / 16.0).abs() < 1e-9);
    // The sac lies between the stations at z = 30 and 70; the 1% onset threshold trims a
    // little from each shoulder.
    assert!(d.l_aaa > 36.0 && d.l_aaa < 40.0, "{}", d.l_aaa);
    assert!((d.gamma - 30.0 / d.l_aaa).abs() < 1e-12);
}
