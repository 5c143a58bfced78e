//! `vmtk` mode through the library: every VTK encoding of the same centerlines builds the same
//! model, the lumen passes through every radius of the chosen polyline times the scale, the
//! wall is its thickness outside it, and the JSON form reads the file as the CLI does.

use aneumesh::{build, Error, Request};
use aneumesh_core::check_closed_oriented;

fn fixture(name: &str) -> String {
    format!("{}/../io/tests/fixtures/vtp/{name}.vtp", env!("CARGO_MANIFEST_DIR"))
}

fn request(name: &str, extra: &str) -> Request {
    Request::from_json(&format!(r#"{{"mode": "vmtk", "centerlines": "{}", "edge_length": 0.5{extra}}}"#, fixture(name)))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn every_encoding_builds_the_same_model() {
    let reference = build(&request("ascii", "")).unwrap();
    for name in
        ["binary", "binary_zlib", "appended_raw", "appended_raw_zlib", "appended_base64_zlib", "binary_zlib_uint64"]
    {
        let b = build(&request(name, "")).unwrap();
        for (x, y) in reference.surfaces().iter().zip(b.surfaces()) {
            assert_eq!(x.mesh.positions, y.mesh.positions, "{name}");
            assert_eq!(x.mesh.triangles, y.mesh.triangles, "{name}");
        }
    }
}

#[test]
fn stations_carry_the_scaled_radii_and_the_wall() {
    let (points, radius, lines) =
        aneumesh::inputs::read_vmtk(std::path::Path::new(&fixture("binary_zlib")), aneumesh::VMTK_RADIUS_ARRAY, 0)
            .unwrap();
    assert_eq!(lines, 2);
    let b = build(&request("binary_zlib", r#", "line": 0, "radius_scale": 1.25, "wall_thickness": 0.1"#)).unwrap();
    let r = b.report();
    let loft = r.loft.as_ref().unwrap();
    let profile = r.profile.as_ref().unwrap();
    assert_eq!(loft.stations, points.len());
    for (i, &s) in loft.station_arc_lengths.iter().enumerate() {
        let k = profile.arc_length.iter().position(|&x| x == s).unwrap();
        let (lumen, outer) = (profile.radii[0][k], profile.radii[1][k]);
        assert!((lumen - 1.25 * radius[i]).abs() <= 1e-12 * lumen, "point {i}: {lumen} vs {}", 1.25 * radius[i]);
        assert!((outer - lumen - 0.1).abs() <= 1e-12, "point {i}: wall {}", outer - lumen);
    }
    let names: Vec<&str> = b.surfaces().iter().map(|s| s.region.as_str()).collect();
    assert_eq!(names, ["lumen", "wall"]);
    for s in b.surfaces() {
        check_closed_oriented(&s.mesh).unwrap();
    }
    assert!(r.warnings.iter().any(|w| w.contains("2 polylines")));
}

#[test]
fn bad_requests_name_the_field() {
    for (extra, field) in [
        (r#", "radius_array": "Radius""#, "radius_array"),
        (r#", "line": 5"#, "line"),
        (r#", "radius_scale": 0"#, "radius_scale"),
        (r#", "wall_thickness": -1"#, "wall_thickness"),
    ] {
        let r = Request::from_json(&format!(r#"{{"mode": "vmtk", "centerlines": "{}"{extra}}}"#, fixture("ascii")))
            .and_then(|r| build(&r).map(|_| ()));
        match r {
            Err(Error::Input(m)) => assert!(m.contains(field), "{extra}: {m}"),
            other => panic!("{extra}: {other:?}"),
        }
    }
}
