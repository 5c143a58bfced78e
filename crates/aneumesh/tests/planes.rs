//! Sections in given planes (a station's `"normal"`) and on a given centerline (the file's
//! `"centerline"`), checked against shapes known in closed form: a cylinder cut obliquely
//! everywhere is still the cylinder, so its exact loft volume is pi r^2 L and every surface
//! vertex lies at r from the axis.

use aneumesh::{build, Error, ModelRequest, Options, Request, Sections};
use aneumesh_core::check_closed_oriented;
use serde_json::json;

fn request(file: serde_json::Value) -> Request {
    Request {
        model: ModelRequest::Sections(Sections { label: "<test>".into(), text: file.to_string() }),
        options: Options { edge_length: 1.5, segments: Some(64), ..Options::default() },
    }
}

/// A cylinder of radius r along z from 0 to `len`, every section in the plane tilted by `phi`
/// about x: there the cylinder's section is an ellipse of semi-axes r (along x) and r / cos phi.
fn oblique_cylinder(r: f64, len: f64, phi: f64, stations: usize) -> serde_json::Value {
    let normal = [0.0, -phi.sin(), phi.cos()];
    let st: Vec<_> = (0..stations)
        .map(|i| {
            let z = len * i as f64 / (stations - 1) as f64;
            json!({"origin": [0.0, 0.0, z], "normal": normal, "radii": [{"ellipse": [r, r / phi.cos()]}]})
        })
        .collect();
    json!({ "stations": st })
}

#[test]
fn an_oblique_cut_cylinder_is_the_cylinder() {
    let (r, len, phi) = (8.0, 60.0, 25f64.to_radians());
    let b = build(&request(oblique_cylinder(r, len, phi, 4))).unwrap_or_else(|e| panic!("{e}"));
    let lumen = &b.surfaces()[0];
    check_closed_oriented(&lumen.mesh).unwrap();
    // The exact loft volume: pi r^2 times the axial distance between the parallel end planes.
    let report = b.report();
    let region = &report.regions[0];
    let exact = std::f64::consts::PI * r * r * len;
    let loft = region.loft_volume.unwrap();
    assert!((loft - exact).abs() < 1e-7 * exact, "loft volume {loft} vs {exact}");
    // Every vertex on the cylinder, caps included (their rims are tube vertices, their inner
    // points inside): tube vertices at r from the axis to round-off.
    let mut on_wall = 0;
    for p in &lumen.mesh.positions {
        let d = (p.x * p.x + p.y * p.y).sqrt();
        assert!(d <= r * (1.0 + 1e-9), "vertex {p:?} outside the cylinder");
        if (d - r).abs() < 1e-9 * r {
            on_wall += 1;
        }
    }
    assert!(on_wall > lumen.mesh.positions.len() / 2, "{on_wall} of {} on the wall", lumen.mesh.positions.len());
    // The caps lie in the tilted end planes.
    let n = glam::DVec3::new(0.0, -phi.sin(), phi.cos());
    let heights: Vec<f64> = lumen.mesh.positions.iter().map(|p| p.dot(n)).collect();
    let lo = heights.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = heights.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(lo.abs() < 1e-9 && (hi - len * phi.cos()).abs() < 1e-9, "end planes at {lo}, {hi}");
    let volume = lumen.mesh.signed_volume();
    assert!((volume - exact).abs() < 0.01 * exact, "mesh volume {volume} vs {exact}");
    assert!(report.inputs["given_planes"] == json!(4), "{}", report.inputs);
}

#[test]
fn agreeing_normals_change_nothing() {
    // A straight centerline along z (the centre moves in the plane instead), so the
    // perpendicular plane's normal is z, and a normal that says so changes nothing.
    let plain = json!({"stations": [
        {"origin": [0, 0, 0], "radii": [10, 12]},
        {"origin": [0, 0, 50], "center": [0, 5], "radii": [14, 16]},
        {"origin": [0, 0, 100], "radii": [10, 12]}]});
    let mut with = plain.clone();
    with["stations"][0]["normal"] = json!([0, 0, 1]);
    with["stations"][1]["normal"] = json!([0, 0, 2.5]);
    let a = build(&request(plain)).unwrap();
    let b = build(&request(with)).unwrap();
    assert!(a.surfaces()[1].mesh.positions == b.surfaces()[1].mesh.positions, "the same surfaces");
    assert!(b.report().inputs.get("given_planes").is_none());
}

#[test]
fn a_contour_in_its_own_plane_is_accepted_there() {
    // A circle of radius 9 drawn in a plane tilted by 30 degrees: far off the perpendicular
    // plane (refused without its normal), exact in its own.
    let phi = 30f64.to_radians();
    let (e1, e2) = (glam::DVec3::X, glam::DVec3::new(0.0, phi.cos(), phi.sin()));
    let ring: Vec<[f64; 3]> = (0..40)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 40.0;
            (glam::DVec3::new(0.0, 0.0, 40.0) + 9.0 * (a.cos() * e1 + a.sin() * e2)).to_array()
        })
        .collect();
    let mut file = json!({"stations": [
        {"origin": [0, 0, 0], "radii": [9]},
        {"origin": [0, 0, 40], "radii": [{"contour3d": ring}]},
        {"origin": [0, 0, 80], "radii": [9]}]});
    match build(&request(file.clone())) {
        Err(Error::Input(m)) => assert!(m.contains("off the section plane"), "{m}"),
        other => panic!("expected the off-plane refusal, got {:?}", other.err()),
    }
    file["stations"][1]["normal"] = json!([0.0, -phi.sin(), phi.cos()]);
    let b = build(&request(file)).unwrap_or_else(|e| panic!("{e}"));
    check_closed_oriented(&b.surfaces()[0].mesh).unwrap();
    // The surface passes through every contour point (the contour's vertices are on the rays
    // of the grid only approximately, so compare with the contour's chordal error).
    let lumen = &b.surfaces()[0].mesh;
    let n = e1.cross(e2);
    let near: Vec<_> =
        lumen.positions.iter().filter(|p| (**p - glam::DVec3::new(0.0, 0.0, 40.0)).dot(n).abs() < 1e-9).collect();
    assert!(near.len() >= 32, "a ring in the contour's plane ({} vertices)", near.len());
    for p in near {
        let d = (*p - glam::DVec3::new(0.0, 0.0, 40.0)).length();
        assert!((d - 9.0).abs() < 9.0 * (1.0 - (std::f64::consts::PI / 40.0).cos()) + 1e-9, "radius {d}");
    }
}

#[test]
fn crossing_and_steep_planes_are_refused() {
    let mut file = oblique_cylinder(8.0, 60.0, 10f64.to_radians(), 4);
    file["stations"][1]["normal"] = json!([0.0, 0.6, 0.8]);
    file["stations"][2]["normal"] = json!([0.0, -0.6, 0.8]);
    file["stations"][2]["origin"] = json!([0.0, 0.0, 21.0]);
    match build(&request(file)) {
        Err(Error::Geometry(m)) => assert!(m.contains("section planes cross"), "{m}"),
        other => panic!("expected the crossing refusal, got {:?}", other.err()),
    }
    let mut steep = oblique_cylinder(8.0, 60.0, 10f64.to_radians(), 4);
    steep["stations"][3]["normal"] = json!([0.0, 1.0, 0.3]);
    match build(&request(steep)) {
        Err(Error::Input(m)) => assert!(m.contains("stations[3].normal") && m.contains("at most 60"), "{m}"),
        other => panic!("expected the steep-plane refusal, got {:?}", other.err()),
    }
}

/// Points of a quarter circle of radius `big` in the x-z plane, from (0, 0, 0) towards +x.
fn arc(big: f64, n: usize) -> Vec<[f64; 3]> {
    (0..=n)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_2 * i as f64 / n as f64;
            [big * (1.0 - a.cos()), 0.0, big * a.sin()]
        })
        .collect()
}

#[test]
fn stations_follow_a_given_centerline() {
    // Two stations only, at the ends of a bent path: without the path the vessel would be
    // straight; with it the lumen follows the arc.
    let big = 60.0;
    let path = arc(big, 24);
    let file = json!({"centerline": path, "stations": [
        {"origin": path[0], "radii": [6, 7.5]},
        {"origin": path[24], "radii": [6, 7.5]}]});
    let b = build(&request(file)).unwrap_or_else(|e| panic!("{e}"));
    let lumen = &b.surfaces()[0].mesh;
    check_closed_oriented(lumen).unwrap();
    // Every vertex of the lumen's tube is within the chordal error of the torus of tube radius 6
    // about the arc (centre (big, *, 0)).
    let mut worst: f64 = 0.0;
    for p in &lumen.positions {
        let rho = ((p.x - big).powi(2) + p.z * p.z).sqrt();
        let d = ((rho - big).powi(2) + p.y * p.y).sqrt();
        worst = worst.max(d - 6.0);
    }
    assert!(worst < 0.05, "lumen reaches {worst} mm outside the torus");
    assert_eq!(b.report().inputs["centerline_points"], json!(25));
    // A station away from the path is refused, naming it.
    let off = json!({"centerline": path, "stations": [
        {"origin": path[0], "radii": [6]},
        {"name": "mid", "origin": [30.0, 5.0, 40.0], "radii": [6]},
        {"origin": path[24], "radii": [6]}]});
    match build(&request(off)) {
        Err(Error::Input(m)) => assert!(m.contains("mid.origin") && m.contains("from the given centerline"), "{m}"),
        other => panic!("expected the off-path refusal, got {:?}", other.err()),
    }
}
