//! Issue 13, parts 5 and 6: no slivers in thin layers at default settings, and an edge length
//! that sizes the mesh. Every case is built through the library as a user builds it, and the
//! report's per-region quality is what is checked.

use aneumesh::report::Report;
use aneumesh::{build, Request};

fn data(p: &str) -> String {
    format!("{}/../../data/{p}", env!("CARGO_MANIFEST_DIR"))
}

fn report(json: &str) -> Report {
    let req = Request::from_json(json).unwrap_or_else(|e| panic!("{json}: {e}"));
    build(&req).unwrap_or_else(|e| panic!("{json}: {e}")).report().clone()
}

/// The smallest dihedral angle (degrees) and radius ratio of every region of the case's volume
/// mesh must be at least 10 degrees and 0.05, the report's own thresholds, with no tet below.
fn assert_no_slivers(label: &str, json: &str) {
    assert_no_slivers_but(label, json, None)
}

/// As [`assert_no_slivers`], every region but `except`.
fn assert_no_slivers_but(label: &str, json: &str, except: Option<&str>) {
    let r = report(json);
    let vm = r.volume_mesh.flatten().unwrap_or_else(|| panic!("{label}: no volume mesh"));
    assert_eq!((vm.thresholds.min_dihedral_deg, vm.thresholds.min_radius_ratio), (10.0, 0.05));
    for g in vm.regions.iter().filter(|g| Some(g.name.as_str()) != except) {
        let (d, q) = (g.min_dihedral_deg.unwrap(), g.min_radius_ratio.unwrap());
        assert!(d >= 10.0 && g.tets_below_dihedral == 0, "{label}: {} reaches {d:.2} degrees", g.name);
        assert!(q >= 0.05 && g.tets_below_radius_ratio == 0, "{label}: {} reaches radius ratio {q:.3}", g.name);
    }
}

fn idealized(config: Option<&str>, extra: &str) -> String {
    let config = config.map_or(String::new(), |c| format!(r#""config": "{}", "#, data(c)));
    format!(r#"{{"mode": "idealized", {config}"volume": "tet4"{extra}}}"#)
}

#[test]
fn aneupy_sample_thin_layers_have_no_slivers() {
    // Intima 0.5, media 0.3, adventitia 0.7 mm: the media reached 6.6 degrees in two sublayers.
    assert_no_slivers("aneupy", &idealized(Some("idealized/aneupy_params.json"), ""));
    assert_no_slivers("aneupy tet10", &idealized(Some("idealized/aneupy_params.json"), "").replace("tet4", "tet10"));
    // A boundary layer is anisotropic by request (0.1 mm against 0.84 mm edges, about 5
    // degrees in the lumen); the wall layers around it must stay free of slivers.
    assert_no_slivers_but(
        "aneupy with a boundary layer",
        &idealized(Some("idealized/aneupy_params.json"), r#", "bl_first_height": 0.1"#),
        Some("lumen"),
    );
}

#[test]
fn thrombus_and_its_thin_walls_have_no_slivers() {
    // The thrombus thinning out reached 2.2 degrees, its 0.5 mm media 8.8.
    assert_no_slivers("ilt", &idealized(Some("idealized/ilt.json"), ""));
}

#[test]
fn default_elliptic_and_sections_cases_have_no_slivers() {
    assert_no_slivers("default", &idealized(None, ""));
    assert_no_slivers_but(
        "default with a boundary layer",
        &idealized(None, r#", "bl_first_height": 0.1"#),
        Some("lumen"),
    );
    assert_no_slivers("elliptic sac", &idealized(None, r#", "sac_ellipticity": 0.7"#));
    let ellipse = format!(r#"{{"mode": "sections", "config": "{}", "volume": "tet4"}}"#, data("sections/ellipse.json"));
    assert_no_slivers("ellipse sections", &ellipse);
}

#[test]
fn a_coarser_edge_length_makes_fewer_segments_and_cells() {
    let at = |h: f64| report(&idealized(None, &format!(r#", "edge_length": {h}"#)));
    let (fine, coarse) = (at(1.0), at(2.0));
    let cells = |r: &Report| r.volume_mesh.clone().flatten().unwrap().cells;
    // The default keeps its 112 segments around; twice the edge length halves them (the floor
    // scales as 112 / edge_length), and the rings along too, so the core's cells drop by ~8.
    assert_eq!((fine.resolution.segments, coarse.resolution.segments), (Some(112), Some(56)));
    assert!(coarse.resolution.rings.unwrap() * 3 < fine.resolution.rings.unwrap() * 2);
    let ratio = cells(&fine) as f64 / cells(&coarse) as f64;
    assert!(ratio > 6.0, "edge length 2 has only {ratio:.2} times fewer cells than 1");
    // The default meets the 0.1% volume accuracy without a warning; the coarse mesh's polygons
    // lose more and the report says so.
    let warns = |r: &Report| r.warnings.iter().filter(|w| w.contains("off the exact loft's")).count();
    assert!(fine.regions.iter().all(|g| g.volume_error_relative.unwrap().abs() < 1e-3));
    assert_eq!(warns(&fine), 0, "{:?}", fine.warnings);
    assert!(coarse.regions.iter().any(|g| g.volume_error_relative.unwrap().abs() > 1e-3));
    assert_eq!(warns(&coarse), coarse.regions.iter().filter(|g| g.volume_error_relative.unwrap().abs() > 1e-3).count());
}

#[test]
fn segments_follow_the_edge_length_down_to_the_minimum() {
    let at = |h: f64| report(&format!(r#"{{"mode": "idealized", "edge_length": {h}}}"#)).resolution.segments.unwrap();
    let counts: Vec<usize> = [0.5, 1.0, 2.0, 4.0, 20.0].iter().map(|&h| at(h)).collect();
    // 2 pi 15 mm / 0.5 mm rounded up to a multiple of 8 at 0.5; the floor 112 / h above 1 mm,
    // down to 16.
    assert_eq!(counts, vec![192, 112, 56, 32, 16]);
}
