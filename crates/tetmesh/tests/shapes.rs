//! Non-circular sections and eccentric thrombus: ellipses, Fourier series and contours, an
//! elliptic sac, a crescent thrombus (idealized and patient), on straight and curved
//! centerlines. Surfaces closed, oriented and free of self-intersections; rings exactly on the
//! given shapes; the analytic areas and volumes; no twist from a contour's start point or
//! direction; a thrombus present exactly where it is thick; conforming tet4, tet10 and hex8
//! volume meshes.

use aneumesh_core::intersect::find_self_intersections;
use aneumesh_core::{check_closed_oriented, FaceTag, Region, Tolerances};
use centerline::{Centerline, FrameMode};
use glam::{DVec2, DVec3};
use std::f64::consts::{PI, TAU};
use sweep::cases::{self, IdealizedParams, PatientInput, SacShape, SectionInput};
use sweep::section::crescent;
use sweep::{build_model, Interp, LayerStack, Loft, Model, Resolution, Shape, Station, SweepError};
use tetmesh::mesher::tet10_valid;
use tetmesh::{mesh_volume, Element, MeshError, VolumeOptions};

mod common;
use common::{arch_points, check_hexes, check_tets};

fn tol() -> Tolerances {
    Tolerances::default()
}

/// Every region closed, 2-manifold, outward, one component, free of self-intersections, and
/// its mesh volume within `rel` of the exact loft's.
fn check_surfaces(m: &Model, rel: f64) {
    for i in 0..m.regions().len() {
        let region = m.regions()[i].region;
        let (mesh, _) = m.region_mesh(i);
        let stats = check_closed_oriented(&mesh).unwrap_or_else(|e| panic!("{region:?}: {e}"));
        assert_eq!(stats.components, 1, "{region:?}");
        let hits = find_self_intersections(&mesh, 1);
        assert!(hits.is_empty(), "{region:?} self-intersects: {hits:?}");
        let lv = m.regions()[i].loft_volume;
        assert!((stats.volume - lv).abs() <= rel * lv, "{region:?}: mesh {} vs loft {lv}", stats.volume);
    }
}

/// Every vertex of every ring at a station lies on the station's shape: at the centre plus
/// r(theta_j) along ray j, in the section plane.
fn check_rings_on_shapes(loft: &Loft, m: &Model) {
    let n = m.segments();
    for st in loft.stations() {
        let k = m.rings().iter().position(|&s| s == st.s).unwrap_or_else(|| panic!("no ring at {}", st.name));
        let f = &m.frames()[k];
        for (b, &sb) in m.stack().boundaries().iter().enumerate() {
            for j in 0..n {
                let theta = TAU * j as f64 / n as f64;
                let want = st.center + st.boundaries[sb].radius_at(theta) * DVec2::new(theta.cos(), theta.sin());
                let p = m.positions()[m.vid(k, b, j) as usize] - f.origin;
                assert!(p.dot(f.tangent).abs() < 1e-9, "{} b{b} j{j}: off the section plane", st.name);
                let got = DVec2::new(p.dot(f.normal), p.dot(f.binormal));
                // A merged vertex sits on the boundary inside, which is at most the zero-thickness
                // tolerance away.
                assert!((got - want).length() < 1e-9, "{} b{b} j{j}: {got:?} vs {want:?}", st.name);
            }
        }
    }
}

fn straight(length: f64) -> Centerline {
    Centerline::straight(DVec3::ZERO, DVec3::new(0.0, 0.0, length)).unwrap()
}

fn stack(n: usize) -> LayerStack {
    let regions = match n {
        1 => vec![Region::Lumen],
        2 => vec![Region::Lumen, Region::Wall],
        _ => vec![Region::Lumen, Region::Ilt, Region::Wall],
    };
    LayerStack::new((0..n).collect(), regions).unwrap()
}

fn station(name: &str, s: f64, boundaries: Vec<Shape>) -> Station {
    Station { name: name.into(), s, center: DVec2::ZERO, boundaries }
}

fn offset(base: &Shape, by: f64) -> Shape {
    Shape::Offset { base: Box::new(base.clone()), by }
}

#[test]
fn ellipse_section_area_is_pi_a_b_to_the_chordal_tolerance() {
    let (a, b) = (12.0, 8.0);
    let e = Shape::Ellipse { a, b, rotation: 30f64.to_radians() };
    let wall = offset(&e, 1.5);
    let l = 40.0;
    let loft = Loft::new(
        straight(l),
        FrameMode::RotationMinimising,
        vec![station("in", 0.0, vec![e.clone(), wall.clone()]), station("out", l, vec![e.clone(), wall])],
        Interp::Pchip,
    )
    .unwrap();
    let mut deficits = Vec::new();
    for n in [64, 128] {
        let res = Resolution { segments: Some(n), ..Default::default() };
        let m = build_model(&loft, &stack(2), &res, &tol()).unwrap();
        check_surfaces(&m, 1e-2);
        check_rings_on_shapes(&loft, &m);
        let (lumen, _) = m.region_mesh(0);
        let cap = lumen.area_of(FaceTag::Inlet(Region::Lumen).id());
        // The polygon inscribed in the ellipse misses, per chord, at most the chord's length
        // times its sagitta (the largest gap between chord and arc along the ray).
        let bound: f64 = (0..n)
            .map(|j| {
                let (t0, t1) = (TAU * j as f64 / n as f64, TAU * (j + 1) as f64 / n as f64);
                let p = |t: f64| e.radius_at(t) * DVec2::new(t.cos(), t.sin());
                let chord = (p(t1) - p(t0)).length();
                let sag = (0..=16)
                    .map(|i| {
                        let t = t0 + (t1 - t0) * i as f64 / 16.0;
                        let u = DVec2::new(t.cos(), t.sin());
                        // Where the ray at t meets the chord.
                        let d = p(t1) - p(t0);
                        let w = p(t0).perp_dot(d) / u.perp_dot(d);
                        e.radius_at(t) - w
                    })
                    .fold(0.0, f64::max);
                chord * sag
            })
            .sum();
        let deficit = PI * a * b - cap;
        assert!(deficit > 0.0 && deficit <= bound, "n = {n}: pi a b - cap = {deficit}, bound {bound}");
        deficits.push(deficit);
        // A straight prism: the lumen's volume is its cap's area times the length, and the
        // exact loft's is pi a b L (the trapezoid rule around is exponentially accurate).
        assert!((lumen.signed_volume() - cap * l).abs() < 1e-9 * cap * l);
        assert!((m.regions()[0].loft_volume - PI * a * b * l).abs() < 1e-9 * PI * a * b * l);
        let wall_area = (PI * a * b - m.regions()[1].loft_volume / l).abs();
        assert!(wall_area > 0.0);
    }
    // Second order in the angular step.
    let order = (deficits[0] / deficits[1]).log2();
    assert!((1.9..2.1).contains(&order), "order {order}");
}

#[test]
fn fourier_and_contour_sections_sweep_onto_their_shapes() {
    // A Fourier lumen (mean 9, an ovalising and a triangular harmonic) at the inlet, a
    // star-shaped polygon contour in the middle, an ellipse at the outlet, each with a
    // 1.5 mm radial wall.
    let fourier = Shape::Fourier { r0: 9.0, cos: vec![0.0, 1.2, 0.4], sin: vec![0.3, 0.0, -0.2] };
    let contour = Shape::contour(
        &(0..40)
            .map(|i| {
                let t = TAU * i as f64 / 40.0;
                (10.0 + 1.5 * (3.0 * t).cos()) * DVec2::new(t.cos(), t.sin())
            })
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let ellipse = Shape::Ellipse { a: 10.0, b: 7.5, rotation: 0.3 };
    let loft = Loft::new(
        straight(60.0),
        FrameMode::RotationMinimising,
        vec![
            station("fourier", 0.0, vec![fourier.clone(), offset(&fourier, 1.5)]),
            station("contour", 30.0, vec![contour.clone(), offset(&contour, 1.5)]),
            station("ellipse", 60.0, vec![ellipse.clone(), offset(&ellipse, 1.5)]),
        ],
        Interp::Pchip,
    )
    .unwrap();
    assert!(!loft.is_round());
    let m = build_model(&loft, &stack(2), &Resolution::default(), &tol()).unwrap();
    check_surfaces(&m, 2e-3);
    check_rings_on_shapes(&loft, &m);
    // The wall is 1.5 mm thick along every ray, at every ring (thickness interpolates per
    // angle, and a constant is reproduced exactly).
    for k in 0..m.rings().len() {
        for j in 0..m.segments() {
            assert!((m.radius(k, 1, j) - m.radius(k, 0, j) - 1.5).abs() < 1e-12);
        }
    }
    let vm = mesh_volume(&loft, &m, &VolumeOptions::default()).unwrap();
    check_tets(&m, &vm);
}

#[test]
fn a_contour_start_point_and_direction_cannot_twist_the_loft() {
    let pts: Vec<DVec2> = (0..24)
        .map(|i| {
            let t = TAU * i as f64 / 24.0;
            DVec2::new(11.0 * t.cos(), 7.0 * t.sin())
        })
        .collect();
    let canonical = Shape::contour(&pts).unwrap();
    // The same outline, clockwise from another point, with the closing point repeated.
    let mut other = pts.clone();
    other.rotate_left(9);
    other.reverse();
    other.push(other[0]);
    let shuffled = Shape::contour(&other).unwrap();
    assert_eq!(shuffled, canonical);
    let loft = Loft::new(
        straight(30.0),
        FrameMode::RotationMinimising,
        vec![station("a", 0.0, vec![canonical.clone()]), station("b", 30.0, vec![shuffled])],
        Interp::Pchip,
    )
    .unwrap();
    let m = build_model(&loft, &stack(1), &Resolution::default(), &tol()).unwrap();
    // (The loft's volume is that of the exact contour, which the resampled rings cut at its
    // corners.)
    check_surfaces(&m, 2e-3);
    // Zero twist: vertex j of every ring has the same section-plane coordinates, so every
    // tube edge along the vessel is parallel to the axis.
    for k in 1..m.rings().len() {
        for j in 0..m.segments() {
            let (p, q) = (m.positions()[m.vid(0, 0, j) as usize], m.positions()[m.vid(k, 0, j) as usize]);
            assert!((p.truncate() - q.truncate()).length() < 1e-12, "ring {k} vertex {j}");
        }
    }
}

/// AneuPy's default with a 4 mm thrombus as a posterior crescent of 200 degrees.
fn eccentric() -> (Loft, LayerStack) {
    let p = IdealizedParams { wall_thickness_ilt: 4.0, ..Default::default() };
    let shape = SacShape { ilt_crescent: Some((PI, 200f64.to_radians())), ..SacShape::default() };
    let loft = cases::idealized_shaped(&p, &shape, Interp::Pchip).unwrap();
    (loft, cases::RegionSet::Wall.stack())
}

#[test]
fn eccentric_thrombus_exists_exactly_where_it_is_thick() {
    let (loft, stack) = eccentric();
    let m = build_model(&loft, &stack, &Resolution::default(), &tol()).unwrap();
    check_surfaces(&m, 1e-3);
    check_rings_on_shapes(&loft, &m);
    let n = m.segments();
    let width = 200f64.to_radians();
    // The sac station: the thrombus is 4 c(theta) thick on every ray, zero outside the crescent.
    let sac = loft.stations().iter().find(|s| s.name == "a5").unwrap();
    let k5 = m.rings().iter().position(|&s| s == sac.s).unwrap();
    let mut absent = 0;
    for j in 0..n {
        let theta = TAU * j as f64 / n as f64;
        let t = m.radius(k5, 1, j) - m.radius(k5, 0, j);
        assert!((t - 4.0 * crescent(theta, PI, width)).abs() < 1e-12, "ray {j}: {t}");
        assert_eq!(m.merged(k5, 1, j), t <= tol().zero_thickness, "ray {j}");
        absent += m.merged(k5, 1, j) as usize;
    }
    // Absent on the anterior 160 degrees, present on the posterior 200.
    assert!((absent as f64 / n as f64 - 160.0 / 360.0).abs() <= 1.5 / n as f64, "{absent} of {n}");
    // Everywhere: merged exactly where the thickness is zero.
    for k in 0..m.rings().len() {
        for j in 0..n {
            let t = m.radius(k, 1, j) - m.radius(k, 0, j);
            assert_eq!(m.merged(k, 1, j), t <= tol().zero_thickness, "ring {k} ray {j}");
        }
    }
    // The thrombus's surface: its lumen side is tagged lumen wall, its outer side ilt_wall; it
    // has no caps (it ends before both); where it ends it shares the lumen's vertices.
    let ilt = m.regions().iter().position(|r| r.region == Region::Ilt).unwrap();
    let (mesh, pool) = m.region_mesh(ilt);
    assert_eq!(mesh.face_id_set(), vec![FaceTag::LumenWall.id(), FaceTag::IltWall.id()]);
    let (_, lumen_pool) = m.region_mesh(0);
    let shared = pool.iter().filter(|v| lumen_pool.contains(v)).count();
    assert!(shared > 0 && shared < pool.len());
    // The lumen is offset inside the wall: its centroid at the sac lies towards theta = 0
    // (anterior), away from the crescent at pi.
    let c: DVec2 = (0..n)
        .map(|j| {
            let p = m.positions()[m.vid(k5, 0, j) as usize] - m.frames()[k5].origin;
            DVec2::new(p.dot(m.frames()[k5].normal), p.dot(m.frames()[k5].binormal))
        })
        .sum::<DVec2>()
        / n as f64;
    assert!(c.x > sac.center.x + 0.5, "{c:?}");
}

#[test]
fn eccentric_and_elliptic_volume_meshes_conform() {
    let (loft, stack) = eccentric();
    let res = Resolution { max_aspect: Some(3.0), ..Default::default() };
    let m = build_model(&loft, &stack, &res, &tol()).unwrap();
    let tets = mesh_volume(&loft, &m, &VolumeOptions::default()).unwrap();
    check_tets(&m, &tets);
    assert_eq!(tets.region_ids(), vec![1, 2, 6]);
    let quad = mesh_volume(&loft, &m, &VolumeOptions { element: Element::Tet10, ..Default::default() }).unwrap();
    for b in &quad.cells {
        for c in b.conn.chunks_exact(10) {
            let x: [DVec3; 10] = std::array::from_fn(|i| quad.nodes[c[i] as usize]);
            assert!(tet10_valid(&x));
        }
    }
    // Hexahedra cannot end a layer part of the way round; the error says what to use.
    match mesh_volume(&loft, &m, &VolumeOptions { element: Element::Hex8, ..Default::default() }) {
        Err(MeshError::Input { reason, .. }) => assert!(reason.contains("tet4"), "{reason}"),
        other => panic!("expected an input error, got {:?}", other.map(|v| v.cell_count())),
    }

    // An elliptic sac (and with the crescent on top): tets and hexes.
    let p = IdealizedParams { wall_thickness_ilt: 3.0, ..Default::default() };
    for crescent in [None, Some((0.5 * PI, 150f64.to_radians()))] {
        let shape = SacShape { ellipticity: 0.7, ellipse_angle: 0.4, ilt_crescent: crescent };
        let loft = cases::idealized_shaped(&p, &shape, Interp::Pchip).unwrap();
        let stack = cases::RegionSet::Layered.stack();
        let m = build_model(&loft, &stack, &res, &tol()).unwrap();
        check_surfaces(&m, 1e-3);
        check_rings_on_shapes(&loft, &m);
        let tets = mesh_volume(&loft, &m, &VolumeOptions::default()).unwrap();
        check_tets(&m, &tets);
        if crescent.is_none() {
            let hex = mesh_volume(&loft, &m, &VolumeOptions { element: Element::Hex8, ..Default::default() }).unwrap();
            check_hexes(&m, &hex);
        }
    }
}

#[test]
fn an_elliptic_sac_keeps_aneupys_areas() {
    let p = IdealizedParams::default();
    let q = 0.6;
    let shape = SacShape { ellipticity: q, ellipse_angle: 0.0, ilt_crescent: None };
    let loft = cases::idealized_shaped(&p, &shape, Interp::Pchip).unwrap();
    let round = cases::idealized(&p, Interp::Pchip).unwrap();
    for (st, rs) in loft.stations().iter().zip(round.stations()) {
        for (b, (shape, circle)) in st.boundaries.iter().zip(&rs.boundaries).enumerate() {
            if b == 1 {
                // The non-thrombus boundary has the circle's area exactly.
                assert!((shape.area() - circle.area()).abs() < 1e-9 * circle.area(), "{} b{b}", st.name);
            }
        }
    }
    // At the sac the axes are r / sqrt(q) along x and r sqrt(q) along y.
    let a5 = &loft.stations().iter().find(|s| s.name == "a5").unwrap().boundaries[1];
    assert!((a5.radius_at(0.0) - 12.0 / q.sqrt()).abs() < 1e-12);
    assert!((a5.radius_at(0.5 * PI) - 12.0 * q.sqrt()).abs() < 1e-12);
    assert!(matches!(SacShape { ellipticity: 1.5, ..SacShape::default() }.validate(), Err(SweepError::Input { .. })));
}

#[test]
fn patient_crescent_keeps_the_measured_lumen_area() {
    // A straight 80 mm vessel: outer radius 11 widening to 17, a 1 mm wall, and a lumen
    // radius 9.5 widening to 14, so a thrombus runs all along, into both caps.
    let rows = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        (0..=16).map(|i| i as f64 / 16.0).map(|x| (x, PI * f(x).powi(2))).collect()
    };
    let bump = |x: f64| (PI * x).sin().powi(2);
    let input = PatientInput {
        centerline: vec![DVec3::ZERO, DVec3::new(0.0, 0.0, 80.0)],
        smoothing: None,
        wall_area: rows(&|x| 11.0 + 6.0 * bump(x)),
        lumen_area: rows(&|x| 9.5 + 4.5 * bump(x)),
        frame: FrameMode::RotationMinimising,
        wall_thickness: Some(1.0),
        ilt_crescent: Some((0.0, 240f64.to_radians())),
        profile_axis: Default::default(),
    };
    let mut warnings = Vec::new();
    let (loft, stack) = cases::patient(&input, Interp::Pchip, &tol(), &mut warnings).unwrap();
    let mut crescents = 0;
    for st in loft.stations() {
        let x = st.s / 80.0;
        let want = PI * (9.5 + 4.5 * bump(x)).powi(2);
        let lumen = &st.boundaries[0];
        assert!((lumen.area() - want).abs() < 1e-9 * want, "{}: {} vs {want}", st.name, lumen.area());
        crescents += matches!(lumen, Shape::Crescent { .. }) as usize;
    }
    assert!(crescents > 8);
    let m = build_model(&loft, &stack, &Resolution { max_aspect: Some(3.0), ..Default::default() }, &tol()).unwrap();
    check_surfaces(&m, 1e-3);
    let v = mesh_volume(&loft, &m, &VolumeOptions::default()).unwrap();
    check_tets(&m, &v);
    // The depth formula against a direct quadrature of the thrombus area.
    let (r, w) = (15.0, 2.0);
    let d = cases::crescent_depth(r, 100.0, w).unwrap();
    let h = TAU / 20000.0;
    let area: f64 = (0..20000)
        .map(|j| {
            let t = j as f64 * h;
            0.5 * h * (r * r - (r - d * crescent(t, 0.0, w)).powi(2))
        })
        .sum();
    assert!((area - 100.0).abs() < 1e-9 * 100.0, "{area}");
    assert!(cases::crescent_depth(r, 5.0 / 16.0 * w * r * r * 1.01, w).is_none());
}

/// The aortic arch of curved.rs (a half circle of 30 mm radius of curvature) with elliptic
/// sections whose long axis (10 mm) lies along the binormal, out of the bend's plane.
fn elliptic_arch(rotation: f64, a: f64) -> Result<(Loft, Model), SweepError> {
    let pts = arch_points(0);
    let e = Shape::Ellipse { a, b: 7.0, rotation };
    let input: Vec<SectionInput> = pts
        .into_iter()
        .enumerate()
        .map(|(i, origin)| SectionInput {
            name: format!("arch{i:02}"),
            origin,
            normal: None,
            center: DVec2::ZERO,
            shapes: vec![e.clone(), offset(&e, 1.0)],
        })
        .collect();
    let (loft, stack) =
        cases::sections(&input, &[Region::Lumen, Region::Wall], FrameMode::RotationMinimising, Interp::Pchip)?;
    let model = build_model(&loft, &stack, &Resolution { max_aspect: Some(3.0), ..Default::default() }, &tol())?;
    Ok((loft, model))
}

#[test]
fn elliptic_arch_matches_pappus_and_meshes() {
    // Along the binormal (rotation 90 degrees from the frame normal, which is in the bend's
    // plane): the section reaches only 7 + 1 mm towards the centre of curvature.
    let (loft, m) = elliptic_arch(0.5 * PI, 10.0).unwrap();
    check_surfaces(&m, 1e-3);
    // Pappus: the section's centroid is on the centerline, so the solid inside the lumen wall
    // has volume pi a b times the centerline's length (30 pi).
    let l = 30.0 * PI;
    let pappus = PI * 10.0 * 7.0 * l;
    assert!((m.regions()[0].loft_volume - pappus).abs() < 1e-6 * pappus, "{}", m.regions()[0].loft_volume);
    let (lumen, _) = m.region_mesh(0);
    assert!((lumen.signed_volume() - pappus).abs() < 1e-3 * pappus);
    let v = mesh_volume(&loft, &m, &VolumeOptions::default()).unwrap();
    check_tets(&m, &v);
}

#[test]
fn the_fold_check_sees_which_way_an_ellipse_points() {
    // A 29 mm semi-axis plus the 1 mm wall reaches exactly the 30 mm radius of curvature when
    // it points into the bend (rotation 0: along the frame normal, in the bend's plane), and
    // only 8 mm when it points out of the plane.
    match elliptic_arch(0.0, 29.0) {
        Err(e @ SweepError::Fold { .. }) => assert!(e.to_string().contains("fold"), "{e}"),
        other => panic!("expected the fold error, got {:?}", other.map(|m| m.1.segments())),
    }
    let (_, m) = elliptic_arch(0.5 * PI, 29.0).unwrap();
    check_surfaces(&m, 2e-3);
}
