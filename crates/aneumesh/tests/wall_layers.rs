//! Issue 13: a wall layer given fewer elements than `wall_layers` asks is reported, with the
//! count asked, the count used and why, and report.json lists every wall layer's count.

use aneumesh::report::Report;
use aneumesh::{build, Request};

fn report(extra: &str) -> Report {
    let json = format!(
        r#"{{"mode": "idealized", "wall_thickness_intima": 1.5, "wall_thickness_media": 0.3, "volume": "tet4", "edge_length": 1.5, "formats": ["msh"]{extra}}}"#
    );
    let req = Request::from_json(&json).unwrap_or_else(|e| panic!("{json}: {e}"));
    build(&req).unwrap_or_else(|e| panic!("{json}: {e}")).report().clone()
}

fn cells(r: &Report, name: &str) -> usize {
    let vm = r.volume_mesh.as_ref().and_then(|v| v.as_ref()).expect("a volume mesh");
    vm.regions.iter().find(|g| g.name == name).unwrap_or_else(|| panic!("no {name}")).cells
}

#[test]
fn a_layer_given_fewer_elements_is_reported() {
    let two = report(r#", "wall_layers": 2"#);
    let layers = &two.volume_mesh.as_ref().and_then(|v| v.as_ref()).unwrap().wall_layers;
    let counts: Vec<(&str, usize, usize)> =
        layers.iter().map(|l| (l.name.as_str(), l.elements_asked, l.elements)).collect();
    // 1.5 mm against edges of about 1.4 mm hold two elements of at least 0.4 edges, 0.3 mm one.
    assert_eq!(counts, [("intima", 2, 2), ("media", 2, 1), ("adventitia", 2, 2)]);
    let media = &layers[1];
    assert!((media.min_thickness.unwrap() - 0.3).abs() < 1e-9, "{media:?}");
    assert!(media.min_thickness.unwrap() < 2.0 * 0.4 * media.longest_edge, "{media:?}");
    let lowered: Vec<&String> = two.warnings.iter().filter(|w| w.starts_with("wall_layers")).collect();
    assert_eq!(lowered.len(), 1, "{:?}", two.warnings);
    for part in
        ["wall_layers = 2", "the media gets 1 element through its thickness, not 2", "0.3 mm thick", "0.4 times"]
    {
        assert!(lowered[0].contains(part), "{part:?} not in {:?}", lowered[0]);
    }
    // The mesh has the counts reported: against one element per layer, the intima and the
    // adventitia have twice the cells, the media the same.
    let one = report(r#", "wall_layers": 1"#);
    assert_eq!(cells(&two, "intima"), 2 * cells(&one, "intima"));
    assert_eq!(cells(&two, "adventitia"), 2 * cells(&one, "adventitia"));
    assert_eq!(cells(&two, "media"), cells(&one, "media"));
    assert!(one.warnings.iter().all(|w| !w.starts_with("wall_layers")), "{:?}", one.warnings);
    let layers = &one.volume_mesh.as_ref().and_then(|v| v.as_ref()).unwrap().wall_layers;
    assert!(layers.iter().all(|l| (l.elements_asked, l.elements) == (1, 1)), "{layers:?}");
}
