//! The library as a third party calls it: requests from JSON (the Python package's form),
//! typed results, errors of the right kind naming the field, and the solids pipeline's
//! provenance, conformity and tags.

use aneumesh::{build, Error, FrameMode, Idealized, ModelRequest, Options, Request};
use aneumesh_core::{check_closed_oriented, FaceTag, Region};
use std::collections::BTreeMap;

fn data(p: &str) -> String {
    format!("{}/../../data/{p}", env!("CARGO_MANIFEST_DIR"))
}

fn coarse() -> Options {
    Options { edge_length: 3.0, segments: Some(24), ..Options::default() }
}

#[test]
fn json_requests_take_aneupy_names_and_refuse_unknown_fields() {
    let r =
        Request::from_json(r#"{"mode": "idealized", "wall_thickness_ILT": 2, "radius_dilated": 15, "edge_length": 2}"#)
            .unwrap();
    let want = Idealized { wall_thickness_ilt: Some(2.0), radius_dilated: Some(15.0), ..Idealized::default() };
    assert_eq!(r.model, ModelRequest::Idealized(want));
    assert_eq!(r.options, Options { edge_length: 2.0, ..Options::default() });
    for (text, names) in [
        (r#"{"mode": "idealized", "radius_dilatd": 3}"#, "radius_dilatd"),
        (r#"{"mode": "idealized", "volume": "tet5"}"#, "tet5"),
        (r#"{"mode": "idealized", "edge_length": "x"}"#, "edge_length"),
        (r#"{"mode": "cylinder"}"#, "mode"),
        (r#"{"radius_dilated": 3}"#, "mode"),
        (
            r#"{"mode": "patient", "centerline": [[0, 0, 0]], "wall_area": "/nonexistent.txt", "lumen_area": []}"#,
            "wall_area",
        ),
        (r#"{"mode": "sections", "config": 3}"#, "config"),
        ("[1, 2]", "object"),
    ] {
        match Request::from_json(text) {
            Err(Error::Input(m)) => assert!(m.contains(names), "{text}: {m}"),
            other => panic!("{text}: {other:?}"),
        }
    }
}

#[test]
fn with_json_overrides_fields_and_keeps_the_rest() {
    let r = Request::from_json(r#"{"mode": "idealized", "x_shift": 2, "threads": 1}"#).unwrap();
    let v = r.with_json(r#"{"volume": "tet4", "y_shift": 1}"#).unwrap();
    let ModelRequest::Idealized(m) = &v.model else { panic!("{v:?}") };
    assert_eq!((m.x_shift, m.y_shift), (Some(2.0), Some(1.0)));
    assert_eq!((v.options.volume, v.options.threads), (Some(aneumesh::Element::Tet4), Some(1)));
    assert!(matches!(r.with_json(r#"{"wal_layers": 3}"#), Err(Error::Input(m)) if m.contains("wal_layers")));
}

#[test]
fn patient_arrays_and_paths_give_the_same_model() {
    let by_path = Request::from_json(&format!(
        r#"{{"mode": "patient", "centerline": "{}", "wall_area": "{}", "lumen_area": "{}", "normal": "z", "edge_length": 3}}"#,
        data("patient/centerline.txt"),
        data("patient/wall_area.txt"),
        data("patient/lumen_area.txt")
    ))
    .unwrap();
    let ModelRequest::Patient(p) = &by_path.model else { panic!() };
    assert_eq!(p.normal, FrameMode::FixedZ);
    let inline = serde_json::json!({
        "mode": "patient", "centerline": p.centerline, "wall_area": p.wall_area, "lumen_area": p.lumen_area,
        "normal": "z", "edge_length": 3,
    });
    let by_array = Request::from_json(&inline.to_string()).unwrap();
    let (a, b) = (build(&by_path).unwrap(), build(&by_array).unwrap());
    assert_eq!(a.surfaces().len(), b.surfaces().len());
    for (x, y) in a.surfaces().iter().zip(b.surfaces()) {
        assert_eq!(x.mesh.positions, y.mesh.positions);
        assert_eq!(x.mesh.triangles, y.mesh.triangles);
    }
    // Only the labels differ: the report records where the data came from.
    assert_eq!(b.report().inputs["centerline"], "<array>");
    assert_eq!(a.report().inputs["centerline"], data("patient/centerline.txt"));
}

#[test]
fn surfaces_volumes_and_report_agree() {
    let req = Request {
        model: ModelRequest::Idealized(Idealized { wall_thickness_ilt: Some(3.0), ..Idealized::default() }),
        options: coarse(),
    };
    let b = build(&req).unwrap();
    let names: Vec<&str> = b.surfaces().iter().map(|s| s.region.as_str()).collect();
    assert_eq!(names, ["lumen", "ilt", "intima", "media", "adventitia"]);
    for (s, r) in b.surfaces().iter().zip(&b.report().regions) {
        check_closed_oriented(&s.mesh).unwrap();
        assert_eq!(s.mesh.signed_volume(), r.volume);
        let exact = r.loft_volume.unwrap();
        assert!((r.volume - exact).abs() < 0.02 * exact, "{}: {} vs {exact}", r.region, r.volume);
        assert_eq!(s.global_node_ids.len(), s.mesh.positions.len());
    }
    // The files are what the report lists, plus report.json.
    let files: Vec<String> = b.files().into_iter().map(|(n, _)| n).collect();
    for r in &b.report().regions {
        for f in &r.files {
            assert!(files.contains(f), "{f}");
        }
    }
    assert_eq!(files.last().map(String::as_str), Some("report.json"));
    assert_eq!(b.files().last().unwrap().1, b.report_json().as_bytes());
    // The typed report reads back losslessly: the same tree as report.json read untyped.
    // (Not bit for bit the Report built: serde_json's default float parser may be an ulp off,
    // and turning on its exact parser would change how sections files are read.)
    let again: aneumesh::Report = serde_json::from_str(&b.report_json()).unwrap();
    let untyped: serde_json::Value = serde_json::from_str(&b.report_json()).unwrap();
    assert_eq!(serde_json::to_value(&again).unwrap(), untyped);
}

#[test]
fn errors_are_input_or_geometry() {
    let bad = Request {
        model: ModelRequest::Idealized(Idealized { radius_dilated: Some(-3.0), ..Idealized::default() }),
        options: coarse(),
    };
    assert!(matches!(build(&bad), Err(Error::Input(m)) if m.starts_with("radius_dilated = -3")));
    let no_threads = Request { options: Options { threads: Some(0), ..coarse() }, ..bad.clone() };
    assert!(matches!(build(&no_threads), Err(Error::Input(m)) if m.contains("threads")));
    let too_many = Request { options: Options { threads: Some(100_000), ..coarse() }, ..bad.clone() };
    assert!(matches!(build(&too_many), Err(Error::Input(m)) if m.contains("at most 1024")));
    // A tube of radius 15 around a bend of radius 10 folds: a geometry error, not a panic.
    let stations: Vec<serde_json::Value> = (0..5)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_2 * i as f64 / 4.0;
            serde_json::json!({"origin": [10.0 * a.cos(), 0.0, 10.0 * a.sin()], "radii": [15.0]})
        })
        .collect();
    let text = serde_json::json!({"stations": stations}).to_string();
    let fold =
        Request { model: ModelRequest::Sections(aneumesh::Sections { label: "fold".into(), text }), options: coarse() };
    assert!(matches!(build(&fold), Err(Error::Geometry(m)) if m.contains("fold")), "{:?}", build(&fold).err());
}

/// The solids pipeline on AneuPy's MakeCut sample: `wall = outer - lumen` and `lumen`.
#[test]
fn solids_are_tagged_from_provenance_and_conform() {
    let text = std::fs::read_to_string(data("sections/aneupy_makecut.json")).unwrap();
    let req = Request {
        model: ModelRequest::Sections(aneumesh::Sections { label: "makecut".into(), text }),
        options: coarse(),
    };
    let b = build(&req).unwrap();
    let r = b.report();
    let (lumen, wall) = (&r.regions[0], &r.regions[1]);
    assert_eq!((lumen.region.as_str(), wall.region.as_str()), ("lumen", "wall"));
    // Conformity: the lumen is evaluated through the wall's own boolean.
    assert_eq!(lumen.evaluated_as.as_deref(), Some("(outer & lumen)"));
    assert_eq!(lumen.rewritten_for_conformity, Some(true));
    assert_eq!(wall.evaluated_as.as_deref(), Some("(outer - lumen)"));
    // Inclusion-exclusion: the two regions fill the outer solid.
    let solids = r.solids.as_ref().unwrap();
    let outer = solids.iter().find(|s| s.name == "outer").unwrap();
    assert!((lumen.volume + wall.volume - outer.volume).abs() < 1e-9 * outer.volume);
    // Tags from provenance: the lumen's tube is the lumen wall, the wall's outside its outer wall,
    // the caps each region's own inlet and outlet.
    let tags = |i: usize| -> BTreeMap<u32, usize> {
        let mut m = BTreeMap::new();
        for &f in &b.surfaces()[i].mesh.face_ids {
            *m.entry(f).or_default() += 1;
        }
        m
    };
    let id = |t: FaceTag| t.id();
    let lumen_tags: Vec<u32> = tags(0).into_keys().collect();
    let wall_tags: Vec<u32> = tags(1).into_keys().collect();
    let mut want_lumen =
        vec![id(FaceTag::LumenWall), id(FaceTag::Inlet(Region::Lumen)), id(FaceTag::Outlet(Region::Lumen))];
    let mut want_wall = vec![
        id(FaceTag::LumenWall),
        id(FaceTag::OuterWall),
        id(FaceTag::Inlet(Region::Wall)),
        id(FaceTag::Outlet(Region::Wall)),
    ];
    want_lumen.sort_unstable();
    want_wall.sort_unstable();
    assert_eq!(lumen_tags, want_lumen);
    assert_eq!(wall_tags, want_wall);
    // The shared lumen wall is the same triangles in both regions, seen from both sides.
    let interface = &r.interfaces.as_ref().unwrap()[0];
    assert!(interface.conforming && interface.unmatched_triangles == 0, "{interface:?}");
    assert_eq!(interface.triangles, tags(0)[&id(FaceTag::LumenWall)]);
    assert_eq!(interface.triangles, tags(1)[&id(FaceTag::LumenWall)]);
    for s in b.surfaces() {
        check_closed_oriented(&s.mesh).unwrap();
    }
}

#[test]
fn the_volume_is_the_written_part() {
    let model = ModelRequest::Idealized(Idealized { wall_thickness_ilt: Some(3.0), ..Idealized::default() });
    let options = Options { volume: Some(aneumesh::Element::Tet4), wall_layers: 1, ..coarse() };
    let whole = build(&Request { model: model.clone(), options: options.clone() }).unwrap();
    let all = whole.volume().unwrap();
    let report = whole.report().volume_mesh.clone().flatten().unwrap();
    assert_eq!((all.nodes.len(), all.cell_count()), (report.nodes, report.cells));
    assert!(report.written.is_none());
    let solid_ids: Vec<u32> = [Region::Ilt, Region::Intima, Region::Media, Region::Adventitia].map(|r| r.id()).into();
    assert_eq!(all.region_ids(), [&[Region::Lumen.id()][..], &solid_ids].concat());

    let options = Options { volume_regions: Some("solid".into()), ..options };
    let solid = build(&Request { model, options }).unwrap();
    let part = solid.volume().unwrap();
    assert_eq!(part.region_ids(), solid_ids);
    assert_eq!(*part, all.restrict(&solid_ids).0);
    let vm = solid.report().volume_mesh.clone().flatten().unwrap();
    let written = vm.written.unwrap();
    assert_eq!((vm.nodes, vm.cells), (report.nodes, report.cells), "the report keeps the whole mesh");
    assert_eq!(written.regions, ["ilt", "intima", "media", "adventitia"]);
    assert_eq!(
        (part.nodes.len(), part.cell_count(), part.face_count()),
        (written.nodes, written.cells, written.tagged_faces)
    );
    assert!(written.cells < report.cells && written.nodes < report.nodes);
}
