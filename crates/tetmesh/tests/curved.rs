//! Strongly curved centerlines: an aortic arch (a half circle of 30 mm radius of curvature with
//! a 12 mm lumen and three wall layers) and an S (two opposite bends of 40 mm with a thrombus
//! that ends before both caps), the shapes of data/sections/arch.json and s_curve.json.
//!
//! Surfaces closed, oriented and free of self-intersections; sections perpendicular to the
//! centerline in the rotation-minimising frame; volumes against Pappus's theorem; conforming
//! tet4 and hex8 volume meshes; and the fold check on both sides of the radius of curvature.

use aneumesh_core::intersect::find_self_intersections;
use aneumesh_core::{check_closed_oriented, FaceTag, Region, Tolerances};
use centerline::{Centerline, FrameMode};
use glam::{DVec2, DVec3};
use std::f64::consts::PI;
use sweep::cases::{self, SectionInput};
use sweep::{build_model, Interp, LayerStack, Loft, Model, Resolution, Shape, Station, SweepError};
use tetmesh::{mesh_volume, Element, VolumeOptions};

mod common;
use common::{arch_points, check_hexes, check_tets};
use tetmesh::quality::{quality, Thresholds};

const ARCH_RADII: [f64; 4] = [12.0, 12.5, 13.0, 13.5];
const ARCH_LAYERS: [Region; 4] = [Region::Lumen, Region::Intima, Region::Media, Region::Adventitia];

/// The arch as manual sections (what `aneumesh sections` builds from data/sections/arch.json
/// when `legs` is 0), every station with the same radii.
fn arch(radii: [f64; 4], legs: usize) -> (Loft, LayerStack) {
    let input: Vec<SectionInput> = arch_points(legs)
        .into_iter()
        .enumerate()
        .map(|(i, origin)| SectionInput {
            name: format!("arch{i:02}"),
            origin,
            normal: None,
            center: DVec2::ZERO,
            shapes: sweep::section::circles(&radii),
        })
        .collect();
    cases::sections(&input, &ARCH_LAYERS, FrameMode::RotationMinimising, Interp::Pchip).unwrap()
}

/// data/sections/s_curve.json: a quarter bend of radius 40 from the origin (tangent +z) to
/// (40, 0, 40), then the opposite quarter bend to (80, 0, 80), 25 stations; lumen, thrombus and
/// wall at radii [9 - t, 9, 10] with a thrombus t that is zero on the first and last two
/// stations and a sin^2 bump of 1 mm between.
fn s_curve() -> (Loft, LayerStack) {
    let mut pts: Vec<(f64, f64)> = (0..=12)
        .map(|i| {
            let a = 0.5 * PI * i as f64 / 12.0;
            (40.0 * (1.0 - a.cos()), 40.0 * a.sin())
        })
        .collect();
    pts.extend((1..=12).map(|i| {
        let b = 0.5 * PI * i as f64 / 12.0;
        (40.0 + 40.0 * b.sin(), 80.0 - 40.0 * b.cos())
    }));
    let m = pts.len();
    let input: Vec<SectionInput> = pts
        .iter()
        .enumerate()
        .map(|(i, &(x, z))| {
            let t = if i <= 1 || i >= m - 2 { 0.0 } else { (PI * (i - 1) as f64 / (m - 3) as f64).sin().powi(2) };
            SectionInput {
                name: format!("s{i:02}"),
                origin: DVec3::new(x, 0.0, z),
                normal: None,
                center: DVec2::ZERO,
                shapes: sweep::section::circles(&[9.0 - t, 9.0, 10.0]),
            }
        })
        .collect();
    cases::sections(&input, &[Region::Lumen, Region::Ilt, Region::Wall], FrameMode::RotationMinimising, Interp::Pchip)
        .unwrap()
}

/// The resolution of a volume run: rings at most 3 lumen spacings apart.
fn volume_res() -> Resolution {
    Resolution { max_aspect: Some(3.0), ..Default::default() }
}

fn coarse() -> Resolution {
    Resolution { edge_length: 2.0, segments: Some(32), ..Default::default() }
}

/// Every region closed, 2-manifold, outward and free of self-intersections; returns
/// (region, mesh volume, loft volume) per region.
fn check_surfaces(m: &Model) -> Vec<(Region, f64, f64)> {
    (0..m.regions().len())
        .map(|i| {
            let region = m.regions()[i].region;
            let (mesh, _) = m.region_mesh(i);
            let stats = check_closed_oriented(&mesh).unwrap_or_else(|e| panic!("{region:?}: {e}"));
            assert_eq!(stats.components, 1, "{region:?}");
            let hits = find_self_intersections(&mesh, 1);
            assert!(hits.is_empty(), "{region:?} self-intersects: {hits:?}");
            (region, stats.volume, m.regions()[i].loft_volume)
        })
        .collect()
}

/// Sections perpendicular to the centerline, in its rotation-minimising frame. Both test
/// centerlines lie in the xz plane, where that frame does not turn about the tangent: the
/// binormal stays +y (the start frame's) all along, through the S's inflection too, where the
/// Frenet normal flips. Every ring vertex lies in its section plane on its circle.
fn check_sections(loft: &Loft, m: &Model) {
    let cl = loft.centerline();
    for (k, (f, &s)) in m.frames().iter().zip(m.rings()).enumerate() {
        assert!((f.origin - cl.point(s)).length() < 1e-9, "ring {k}: origin off the centerline");
        assert!(f.tangent.dot(cl.tangent(s)) > 1.0 - 1e-12, "ring {k}: section not perpendicular to the centerline");
        assert!(f.normal.dot(f.tangent).abs() < 1e-12 && (f.normal.length() - 1.0).abs() < 1e-12);
        assert!(
            f.binormal.dot(DVec3::Y) > 1.0 - 1e-12,
            "ring {k} at s = {s}: the frame twisted, binormal {:?}",
            f.binormal
        );
        assert_eq!(m.ring_centers()[k], DVec2::ZERO);
        for b in 0..m.stack().boundaries().len() {
            let r = m.radius(k, b, 0);
            for j in 0..m.segments() {
                let d = m.positions()[m.vid(k, b, j) as usize] - f.origin;
                assert!(d.dot(f.tangent).abs() < 1e-9, "ring {k} boundary {b}: vertex {j} out of the section plane");
                assert!(
                    (d.length() - r).abs() < 1e-9 * r,
                    "ring {k} boundary {b}: vertex {j} at {} not {r}",
                    d.length()
                );
            }
        }
    }
    // Every station is a ring with the given radii.
    for st in loft.stations() {
        let k = m.rings().iter().position(|&s| s == st.s).unwrap_or_else(|| panic!("no ring at station {}", st.name));
        for (b, shape) in st.boundaries.iter().enumerate() {
            assert!((m.radius(k, b, 0) - shape.size()).abs() <= 1e-12 * shape.size(), "{} b{b}", st.name);
        }
    }
}

#[test]
fn arch_surfaces_are_closed_and_match_pappus() {
    let (loft, stack) = arch(ARCH_RADII, 0);
    let m = build_model(&loft, &stack, &Resolution::default(), &Tolerances::default()).unwrap();
    let got = check_surfaces(&m);
    assert_eq!(got.iter().map(|g| g.0).collect::<Vec<_>>(), ARCH_LAYERS.to_vec());
    // Pappus: a section of area A whose centroid is on the centerline sweeps A times the
    // centerline's length. The spline through the 25 points is within 1e-7 of the half circle.
    let l = loft.length();
    assert!((l - 30.0 * PI).abs() < 1e-7 * l, "{l}");
    for (b, (region, mesh_v, loft_v)) in got.iter().enumerate() {
        let inner = if b == 0 { 0.0 } else { ARCH_RADII[b - 1] };
        let pappus = PI * (ARCH_RADII[b].powi(2) - inner * inner) * l;
        assert!((loft_v - pappus).abs() < 1e-6 * pappus, "{region:?}: loft {loft_v} vs Pappus {pappus}");
        assert!((mesh_v - pappus).abs() < 1e-3 * pappus, "{region:?}: mesh {mesh_v} vs Pappus {pappus}");
    }
    // The regions tile the outer solid: their volumes add up to the outer wall's.
    let outer = LayerStack::new(vec![3], vec![Region::Lumen]).unwrap();
    let solid = build_model(&loft, &outer, &Resolution::default(), &Tolerances::default()).unwrap();
    let total: f64 = got.iter().map(|g| g.1).sum();
    let want = solid.region_mesh(0).0.signed_volume();
    assert!((total - want).abs() < 1e-9 * want, "{total} vs {want}");
    check_sections(&loft, &m);
}

#[test]
fn arch_volume_meshes_conform() {
    let (loft, stack) = arch(ARCH_RADII, 0);
    let model = build_model(&loft, &stack, &volume_res(), &Tolerances::default()).unwrap();
    for (region, v, lv) in check_surfaces(&model) {
        assert!((v - lv).abs() < 1e-3 * lv, "{region:?}: {v} vs {lv}");
    }
    check_sections(&loft, &model);
    let m = mesh_volume(&loft, &model, &VolumeOptions::default()).unwrap();
    check_tets(&model, &m);
    assert_eq!(m.region_ids(), vec![1, 3, 4, 5]);
    for r in quality(&m, &Thresholds::default()).unwrap() {
        assert!(r.min_volume > 0.0 && r.min_dihedral > 5.0, "region {}: {r:?}", r.region);
    }
    let hex = mesh_volume(&loft, &model, &VolumeOptions { element: Element::Hex8, ..Default::default() }).unwrap();
    check_hexes(&model, &hex);
}

#[test]
fn s_curve_surfaces_volumes_and_frames() {
    let (loft, stack) = s_curve();
    let m = build_model(&loft, &stack, &Resolution::default(), &Tolerances::default()).unwrap();
    let got = check_surfaces(&m);
    assert_eq!(got.iter().map(|g| g.0).collect::<Vec<_>>(), vec![Region::Lumen, Region::Ilt, Region::Wall]);
    // Section centres on the centerline: each solid inside boundary b has volume
    // integral of pi r_b(s)^2 ds (Pappus, piecewise), here by composite Simpson.
    let l = loft.length();
    let area_integral = |b: usize| {
        let n = 20_000;
        let h = l / n as f64;
        (0..=n)
            .map(|i| {
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * PI * loft.radius(i as f64 * h, b).powi(2)
            })
            .sum::<f64>()
            * h
            / 3.0
    };
    let inside: Vec<f64> = (0..3).map(area_integral).collect();
    for (b, (region, mesh_v, loft_v)) in got.iter().enumerate() {
        let want = inside[b] - if b == 0 { 0.0 } else { inside[b - 1] };
        assert!((loft_v - want).abs() < 1e-6 * want, "{region:?}: loft {loft_v} vs {want}");
        assert!((mesh_v - want).abs() < 1e-3 * want, "{region:?}: mesh {mesh_v} vs {want}");
    }
    // The thrombus ends before both caps: no caps of its own, knife edges on the lumen wall.
    let ilt = &m.regions()[1];
    let mut ids: Vec<u32> = ilt.face_ids.clone();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids, vec![FaceTag::LumenWall.id(), FaceTag::IltWall.id()]);
    let (s1, s_last) = (loft.stations()[1].s, loft.stations()[loft.stations().len() - 2].s);
    let k1 = m.rings().iter().position(|&s| s == s1).unwrap();
    let k2 = m.rings().iter().position(|&s| s == s_last).unwrap();
    for k in (0..=k1).chain(k2..m.rings().len()) {
        assert_eq!(m.vid(k, 0, 0), m.vid(k, 1, 0), "ring {k}: the thrombus must be absent");
    }
    assert!(m.vid(k1 + 1, 0, 0) != m.vid(k1 + 1, 1, 0));
    check_sections(&loft, &m);
    // The rotation-minimising frame does not flip at the inflection, the Frenet normal does:
    // it points along the frame normal in the first bend and against it in the second.
    let cl = loft.centerline();
    let frenet = |k: usize| cl.curvature_normal(m.rings()[k]).dot(m.frames()[k].normal);
    let (q1, q3) = (m.rings().len() / 4, 3 * m.rings().len() / 4);
    assert!(frenet(q1) > 0.999 && frenet(q3) < -0.999, "{} {}", frenet(q1), frenet(q3));
}

#[test]
fn s_curve_volume_meshes_conform() {
    let (loft, stack) = s_curve();
    let model = build_model(&loft, &stack, &volume_res(), &Tolerances::default()).unwrap();
    check_surfaces(&model);
    let m = mesh_volume(&loft, &model, &VolumeOptions::default()).unwrap();
    check_tets(&model, &m);
    assert_eq!(m.region_ids(), vec![1, 2, 6]);
    let hex = mesh_volume(&loft, &model, &VolumeOptions { element: Element::Hex8, ..Default::default() }).unwrap();
    check_hexes(&model, &hex);
}

/// The numbers in a message, in order.
fn numbers(msg: &str) -> Vec<f64> {
    msg.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter_map(|w| w.trim_matches('.').parse::<f64>().ok())
        .collect()
}

/// The first number after `key` in `msg`.
fn number_after(msg: &str, key: &str) -> f64 {
    let at = msg.find(key).unwrap_or_else(|| panic!("{key:?} not in {msg:?}"));
    numbers(&msg[at + key.len()..])[0]
}

#[test]
fn fold_check_fires_exactly_where_the_outer_layer_reaches_the_radius_of_curvature() {
    // The layered arch with only its outermost boundary moved onto the largest curvature of
    // the interpolated centerline (1/kappa_max is close to, not exactly, 30 mm): just inside
    // it builds, just outside it is refused. Without legs the maximum is at the ends; with
    // straight legs it is past the junction, inside the centerline.
    for legs in [0, 4] {
        let cl = arch(ARCH_RADII, legs).0.centerline().clone();
        let (s_max, k_max) = cl.max_curvature(0.0, cl.length());
        let rho = 1.0 / k_max;
        assert!(rho > 25.0 && rho < 30.0, "legs {legs}: {rho}");
        let with_outer = |r: f64| {
            let (loft, stack) = arch([12.0, 12.5, 13.0, r], legs);
            build_model(&loft, &stack, &coarse(), &Tolerances::default())
        };
        let inside = with_outer(rho * (1.0 - 1e-5))
            .unwrap_or_else(|e| panic!("legs {legs}: just inside the radius of curvature: {e}"));
        check_surfaces(&inside);
        let r = rho * (1.0 + 1e-5);
        match with_outer(r) {
            Err(e @ SweepError::Fold { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("fold"), "{msg}");
                // The arc length named (to 3 decimals) is where the curvature is largest (s = 0 or L
                // when the maximum is at both ends).
                let s = number_after(&msg, "arc length");
                assert!(
                    (cl.curvature(s) - k_max).abs() < 1e-4 * k_max,
                    "legs {legs}: named s = {s}, maximum at {s_max}: {msg}"
                );
                if legs > 0 {
                    assert!((s - s_max).abs() < 2e-3, "legs {legs}: {s} vs {s_max}");
                }
                // Both radii, to the three decimals it prints.
                let nums = numbers(&msg);
                for (what, want) in [("outer radius", r), ("radius of curvature", rho)] {
                    assert!(nums.iter().any(|x| (x - want).abs() <= 6e-4), "legs {legs}: {what} {want} not in {msg:?}");
                }
            }
            Err(other) => panic!("legs {legs}: expected a geometry error, got {other:?}"),
            Ok(_) => panic!("legs {legs}: outer radius {r} > radius of curvature {rho} was accepted"),
        }
    }
}

#[test]
fn folding_is_real_beyond_the_radius_of_curvature() {
    // The check is not conservative: with it switched off, an outer wall 5% beyond the radius
    // of curvature really folds (the adventitia's surface cuts itself on the inner side of the
    // bend: the global overlap check, which decides exactly, finds it as two parts of the sweep
    // that meet), while one just inside it is a valid solid at the default resolution.
    let cl = arch(ARCH_RADII, 0).0.centerline().clone();
    let rho = 1.0 / cl.max_curvature(0.0, cl.length()).1;
    let off = Tolerances { fold_margin: -1e9, ..Default::default() };
    let (loft, stack) = arch([12.0, 12.5, 13.0, 1.05 * rho], 0);
    match build_model(&loft, &stack, &coarse(), &off) {
        Err(SweepError::Overlap { .. }) => {}
        Ok(m) => {
            let outer = m.regions().iter().position(|r| r.region == Region::Adventitia).unwrap();
            let (mesh, _) = m.region_mesh(outer);
            assert!(
                !find_self_intersections(&mesh, 1).is_empty(),
                "a sweep beyond the radius of curvature did not fold"
            );
        }
        Err(e) => panic!("expected a fold, got {e}"),
    }
    let (loft, stack) = arch([12.0, 12.5, 13.0, rho * (1.0 - 1e-5)], 0);
    let m = build_model(&loft, &stack, &Resolution::default(), &Tolerances::default()).unwrap();
    check_surfaces(&m);
}

fn tube(cl: &Centerline, radius: f64) -> Loft {
    let l = cl.length();
    let st = |name: &str, s: f64| Station {
        name: name.into(),
        s,
        center: DVec2::ZERO,
        boundaries: vec![Shape::Circle { radius }],
    };
    Loft::new(cl.clone(), FrameMode::RotationMinimising, vec![st("in", 0.0), st("out", l)], Interp::Pchip).unwrap()
}

#[test]
fn fold_check_sees_a_curvature_peak_between_samples() {
    // A bend whose largest curvature (1/31.556 mm at s = 70.93) lies between the sampled arc
    // lengths: a tube 0.15% wider than the radius of curvature there is accepted.
    let pts = [
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, 40.0),
        DVec3::new(5.0, 0.0, 70.0),
        DVec3::new(30.0, 0.0, 90.0),
        DVec3::new(60.0, 0.0, 95.0),
    ];
    let cl = Centerline::interpolate(&pts).unwrap();
    let k_max = cl.max_curvature(0.0, cl.length()).1;
    let stack = LayerStack::new(vec![0], vec![Region::Lumen]).unwrap();
    let got = build_model(&tube(&cl, 1.0015 / k_max), &stack, &Resolution::default(), &Tolerances::default());
    assert!(
        matches!(got, Err(ref e @ SweepError::Fold { .. }) if e.to_string().contains("fold")),
        "accepted a tube beyond the radius of curvature"
    );
}

#[test]
fn chord_tolerance_bounds_the_deviation_along_a_bend() {
    let (loft, stack) = arch(ARCH_RADII, 0);
    let tol = 0.001;
    let m =
        build_model(&loft, &stack, &Resolution { chord_tol: Some(tol), ..Default::default() }, &Tolerances::default())
            .unwrap();
    let cl = loft.centerline();
    let b = stack.boundaries().len() - 1;
    let mut worst: f64 = 0.0;
    for k in 0..m.rings().len() - 1 {
        for j in 0..m.segments() {
            let id = |k: usize| m.vid(k, b, j) as usize;
            let p = 0.5 * (m.positions()[id(k)] + m.positions()[id(k + 1)]);
            // Foot of p on the centerline (its section), by Newton steps on (p - C(s)) . T(s).
            let g = |s: f64| (p - cl.point(s)).dot(cl.tangent(s));
            let mut s = 0.5 * (m.rings()[k] + m.rings()[k + 1]);
            for _ in 0..20 {
                let d = (g(s + 1e-6) - g(s - 1e-6)) / 2e-6;
                s -= g(s) / d;
            }
            worst = worst.max(((p - cl.point(s)).length() - loft.radius(s, b)).abs());
        }
    }
    assert!(worst <= tol * 1.01, "mid-edge points along deviate {worst} mm from the outer wall (chord_tol {tol})");
}
