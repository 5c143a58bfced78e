//! Issue 13: an `ilt_cutoff` the user gives is used as given in volume runs, 0 included; only
//! without one do volume runs trim the thrombus below a tenth of the edge length.

use aneumesh::report::Report;
use aneumesh::{build, Request};

fn report(extra: &str) -> Report {
    let config = format!("{}/../../data/idealized/ilt.json", env!("CARGO_MANIFEST_DIR"));
    let json = format!(
        r#"{{"mode": "idealized", "config": "{config}", "volume": "tet4", "edge_length": 2, "formats": ["msh"]{extra}}}"#
    );
    let req = Request::from_json(&json).unwrap_or_else(|e| panic!("{json}: {e}"));
    build(&req).unwrap_or_else(|e| panic!("{json}: {e}")).report().clone()
}

/// The volume mesh's (thrombus, intima) volumes and the thrombus's minimum dihedral angle.
fn thrombus(r: &Report) -> (f64, f64, f64) {
    let vm = r.volume_mesh.as_ref().and_then(|v| v.as_ref()).expect("a volume mesh");
    let region = |name: &str| vm.regions.iter().find(|g| g.name == name).unwrap_or_else(|| panic!("no {name}"));
    let (ilt, intima) = (region("ilt"), region("intima"));
    (ilt.volume, intima.volume, ilt.min_dihedral_deg.unwrap())
}

#[test]
fn a_given_cutoff_is_used_as_given_in_volume_runs() {
    let default = thrombus(&report(""));
    let tenth = thrombus(&report(r#", "ilt_cutoff": 0.2"#));
    let zero = thrombus(&report(r#", "ilt_cutoff": 0"#));
    let small = thrombus(&report(r#", "ilt_cutoff": 0.05"#));
    // The default is a tenth of the 2 mm edge length: the very same mesh as 0.2 given.
    assert_eq!(default, tenth);
    // A smaller cut-off given keeps more of the thrombus's thin edge, 0 all of it; what the
    // thrombus keeps the intima's inner surface gives up, so their sum stays.
    assert!(zero.0 > small.0 && small.0 > default.0, "thrombus volumes {zero:?} {small:?} {default:?}");
    for v in [zero, small] {
        assert!(((v.0 + v.1) - (default.0 + default.1)).abs() < 1e-6 * (default.0 + default.1));
    }
    // The knife edge kept is what the default trims against: its slivers are back.
    assert!(zero.2 < 5.0 && default.2 > 9.0, "dihedral angles {} and {}", zero.2, default.2);
}
