//! Spec and table parsing: the documented example, defaults, and one test per rejection, each
//! checking that the message names the field (and the value where there is one).

use aneumesh_cohort::*;

const EXAMPLE: &str = r#"{
  "mode": "idealized",
  "count": 50,
  "design": "lhs",
  "seed": 1,
  "parameters": {
    "radius_dilated": {"uniform": [10, 25]},
    "wall_thickness_ILT": {"normal": {"mean": 3, "sd": 1.5, "min": 0, "max": 8}},
    "x_shift": {"uniform": [0, 6]},
    "length": 120
  },
  "outputs": {"formats": ["stl", "vtp", "msh"], "volume": "tet4", "edge_length": 1.0,
              "segments": null, "regions": "layered", "preview": false, "wall_layers": 2}
}"#;

#[test]
fn the_documented_example_parses() {
    let s = parse_spec(EXAMPLE).unwrap();
    assert_eq!(s.mode, Mode::Idealized);
    assert_eq!(s.count, Some(50));
    assert_eq!(s.design, Design::Lhs);
    assert_eq!(s.seed, 1);
    // Parameters keep the order of the file, not an alphabetical one.
    let names: Vec<&str> = s.parameters.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["radius_dilated", "wall_thickness_ILT", "x_shift", "length"]);
    assert_eq!(s.parameters[0].1, Param::Uniform { lo: 10.0, hi: 25.0 });
    assert_eq!(s.parameters[1].1, Param::Normal { mean: 3.0, sd: 1.5, min: 0.0, max: 8.0 });
    assert_eq!(s.parameters[3].1, Param::Fixed(120.0));
    assert_eq!(s.sampled_dims(), 3);
    assert_eq!(s.outputs.formats, [Format::Stl, Format::Vtp, Format::Msh]);
    assert_eq!(s.outputs.volume, Some(Element::Tet4));
    assert_eq!(s.outputs.edge_length, Some(1.0));
    assert_eq!(s.outputs.segments, None);
    assert_eq!(s.outputs.regions, RegionSet::Layered);
    assert!(!s.outputs.preview);
    assert_eq!(s.outputs.wall_layers, Some(2));
    assert!(s.base.is_none() && s.table.is_none());
}

#[test]
fn defaults_fill_what_is_left_out() {
    let s = parse_spec(r#"{"mode": "idealized", "count": 3}"#).unwrap();
    assert_eq!(s.design, Design::Lhs);
    assert_eq!(s.seed, 0);
    assert!(s.parameters.is_empty());
    assert_eq!(s.outputs, Outputs::default());
    let c = cases(&s, None).unwrap();
    assert_eq!(c.len(), 3);
    assert!(c.iter().all(|c| c.params.is_empty()));
}

#[test]
fn patient_spec_with_base() {
    let s = parse_spec(
        r#"{"mode": "patient", "count": 8, "design": "sobol",
            "base": {"centerline": "data/cl.txt", "wall_area": "data/wall.txt", "lumen_area": "data/lumen.txt", "normal": "z"},
            "parameters": {"wall_thickness": {"uniform": [1, 2.5]}, "wall_area_scale": {"normal": {"mean": 1, "sd": 0.1, "min": 0.8, "max": 1.2}},
                           "lumen_area_scale": 1.0, "smooth": {"uniform": [6, 12]}}}"#,
    )
    .unwrap();
    let b = s.base.as_ref().unwrap();
    assert_eq!(b.centerline, "data/cl.txt");
    assert_eq!(b.normal, FrameMode::FixedZ);
    let c = cases(&s, None).unwrap();
    for case in &c {
        let smooth = case.params.iter().find(|(n, _)| n == "smooth").unwrap().1;
        assert!(smooth.fract() == 0.0 && (6.0..=12.0).contains(&smooth), "{smooth}");
        let scale = case.params[1].1;
        assert!((0.8..=1.2).contains(&scale));
    }
}

/// Parses `text`, expects an error, and checks that its message contains every `needle`.
fn rejects(text: &str, needles: &[&str]) {
    let e = parse_spec(text).expect_err(text);
    let msg = e.to_string();
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} should contain {n:?}");
    }
}

#[test]
fn rejects_each_error_naming_the_field() {
    let idealized = |params: &str| format!(r#"{{"mode": "idealized", "count": 5, "parameters": {{{params}}}}}"#);
    // Unknown keys, at every level.
    rejects(r#"{"mode": "idealized", "count": 5, "colour": 1}"#, &["colour", "unknown key", "parameters"]);
    rejects(
        r#"{"mode": "idealized", "count": 5, "outputs": {"format": ["stl"]}}"#,
        &["outputs.format", "did you mean `formats`"],
    );
    rejects(
        &idealized(r#""length": {"normal": {"mean": 1, "sd": 1, "min": 0, "max": 2, "median": 1}}"#),
        &["parameters.length.normal.median"],
    );
    // Unknown parameter names for the mode, with a spelling hint.
    rejects(
        &idealized(r#""colour": 3"#),
        &["parameters.colour", "not a parameter of idealized mode", "radius_dilated"],
    );
    rejects(&idealized(r#""wall_thickness_ilt": 3"#), &["did you mean `wall_thickness_ILT`"]);
    rejects(
        r#"{"mode": "patient", "count": 2, "base": {"centerline": "a", "wall_area": "b", "lumen_area": "c"}, "parameters": {"length": 100}}"#,
        &["parameters.length", "patient mode", "wall_area_scale"],
    );
    // Distributions.
    rejects(
        &idealized(r#""radius_dilated": {"uniform": [20, 12]}"#),
        &["parameters.radius_dilated.uniform = [20, 12]", "lo must not exceed hi", "[12, 20]"],
    );
    rejects(
        &idealized(r#""x_shift": {"normal": {"mean": 0, "sd": 0, "min": -1, "max": 1}}"#),
        &["parameters.x_shift.normal.sd = 0", "positive"],
    );
    rejects(&idealized(r#""x_shift": {"normal": {"mean": 0, "sd": -2, "min": -1, "max": 1}}"#), &["sd = -2"]);
    rejects(
        &idealized(r#""x_shift": {"normal": {"mean": 0, "sd": 1, "min": 1, "max": 1}}"#),
        &["parameters.x_shift.normal.min = 1", "less than max"],
    );
    rejects(
        &idealized(r#""x_shift": {"normal": {"mean": 0, "sd": 1, "min": -1}}"#),
        &["parameters.x_shift.normal.max", "missing"],
    );
    rejects(
        &idealized(r#""x_shift": {"normal": {"mean": 0, "sd": 1, "min": 50, "max": 60}}"#),
        &["parameters.x_shift.normal", "no probability"],
    );
    rejects(&idealized(r#""x_shift": {"uniform": [0]}"#), &["parameters.x_shift.uniform", "[lo, hi]"]);
    rejects(&idealized(r#""x_shift": {"beta": [1, 2]}"#), &["parameters.x_shift", "uniform"]);
    rejects(&idealized(r#""x_shift": "4""#), &["parameters.x_shift", "expected a number"]);
    rejects(&idealized(r#""x_shift": {"uniform": ["a", 1]}"#), &["parameters.x_shift.uniform[0]", "expected a number"]);
    // Non-finite numbers: JSON has no NaN or infinity, and a literal past f64 overflows.
    rejects(&idealized(r#""x_shift": 1e999"#), &["spec", "JSON"]);
    rejects(&idealized(r#""x_shift": NaN"#), &["spec", "JSON"]);
    // Physical ranges.
    rejects(
        &idealized(r#""radius_dilated": {"uniform": [-1, 20]}"#),
        &["parameters.radius_dilated.uniform", "lo must be positive"],
    );
    rejects(&idealized(r#""length": 0"#), &["parameters.length = 0", "positive"]);
    rejects(
        &idealized(r#""wall_thickness_media": {"normal": {"mean": 1, "sd": 1, "min": -0.5, "max": 2}}"#),
        &["normal.min = -0.5", "zero or positive"],
    );
    rejects(
        r#"{"mode": "patient", "count": 2, "base": {"centerline": "a", "wall_area": "b", "lumen_area": "c"}, "parameters": {"smooth": 5.5}}"#,
        &["parameters.smooth = 5.5", "whole number"],
    );
    rejects(
        r#"{"mode": "patient", "count": 2, "base": {"centerline": "a", "wall_area": "b", "lumen_area": "c"}, "parameters": {"smooth": {"uniform": [2, 8]}}}"#,
        &["parameters.smooth.uniform", "at least 4"],
    );
    // Count, mode, design, seed.
    rejects(r#"{"mode": "idealized", "count": 0}"#, &["count = 0", "at least one case"]);
    rejects(r#"{"mode": "idealized", "count": -3}"#, &["count = -3", "whole number"]);
    rejects(r#"{"mode": "idealized", "count": 2.5}"#, &["count = 2.5"]);
    rejects(r#"{"mode": "idealized", "count": 5000000}"#, &["count = 5000000", "at most"]);
    rejects(r#"{"mode": "idealized"}"#, &["count", "missing"]);
    rejects(r#"{"count": 5}"#, &["mode", "missing"]);
    rejects(r#"{"mode": "ideal", "count": 5}"#, &["mode = \"ideal\"", "idealized, patient"]);
    rejects(r#"{"mode": "idealized", "count": 5, "design": "halton"}"#, &["design = \"halton\"", "random, lhs, sobol"]);
    rejects(r#"{"mode": "idealized", "count": 5, "seed": "x"}"#, &["seed", "whole number"]);
    // Base and mode.
    rejects(r#"{"mode": "patient", "count": 5}"#, &["base", "missing"]);
    rejects(
        r#"{"mode": "patient", "count": 5, "base": {"centerline": "a", "wall_area": "b"}}"#,
        &["base.lumen_area", "missing"],
    );
    rejects(
        r#"{"mode": "patient", "count": 5, "base": {"centerline": "a", "wall_area": "b", "lumen_area": "c", "normal": "x"}}"#,
        &["base.normal = \"x\""],
    );
    rejects(
        r#"{"mode": "idealized", "count": 5, "base": {"centerline": "a", "wall_area": "b", "lumen_area": "c"}}"#,
        &["base", "only patient mode"],
    );
    // Outputs.
    rejects(
        r#"{"mode": "idealized", "count": 5, "outputs": {"formats": ["stl", "ply"]}}"#,
        &["outputs.formats[1] = \"ply\"", "stl, obj"],
    );
    rejects(
        r#"{"mode": "idealized", "count": 5, "outputs": {"formats": ["msh"]}}"#,
        &["outputs.formats = \"msh\"", "volume mesh format"],
    );
    rejects(
        r#"{"mode": "idealized", "count": 5, "outputs": {"volume": "tet5"}}"#,
        &["outputs.volume = \"tet5\"", "tet4, tet10, hex8"],
    );
    rejects(
        r#"{"mode": "idealized", "count": 5, "outputs": {"edge_length": 0}}"#,
        &["outputs.edge_length = 0", "positive"],
    );
    rejects(r#"{"mode": "idealized", "count": 5, "outputs": {"segments": 2}}"#, &["outputs.segments = 2"]);
    rejects(r#"{"mode": "idealized", "count": 5, "outputs": {"wall_layers": 0}}"#, &["outputs.wall_layers = 0"]);
    rejects(
        r#"{"mode": "idealized", "count": 5, "outputs": {"preview": "yes"}}"#,
        &["outputs.preview", "true or false"],
    );
    // Table against parameters and design.
    rejects(r#"{"mode": "idealized", "table": "c.csv", "parameters": {"length": 1}}"#, &["parameters", "table"]);
    rejects(r#"{"mode": "idealized", "table": "c.csv", "design": "lhs"}"#, &["design", "table"]);
    // Syntax and duplicates.
    rejects(r#"{"mode": "idealized", "count": 5,}"#, &["spec", "not valid JSON", "line 1"]);
    rejects(r#"{"mode": "idealized", "count": 5, "count": 6}"#, &["duplicate key `count`"]);
    rejects(&idealized(r#""length": 1, "length": 2"#), &["duplicate key `length`"]);
    rejects("[1, 2]", &["spec", "expected an object"]);
}

#[test]
fn validate_catches_a_spec_built_in_code() {
    let mut s = parse_spec(r#"{"mode": "idealized", "count": 5, "parameters": {"length": 100}}"#).unwrap();
    s.parameters.push(("length".into(), Param::Fixed(90.0)));
    let e = validate(&s).unwrap_err();
    assert!(e.to_string().contains("parameters.length: given twice"), "{e}");
    assert!(cases(&s, None).is_err());
}

#[test]
fn table_parsing() {
    let t = parse_table("length, radius_dilated\n100, 12\n# a comment\n\n120,14.5\r\n").unwrap();
    assert_eq!(
        t,
        vec![
            ("case_1".to_string(), vec![("length".to_string(), 100.0), ("radius_dilated".to_string(), 12.0)]),
            ("case_2".to_string(), vec![("length".to_string(), 120.0), ("radius_dilated".to_string(), 14.5)]),
        ]
    );
    // An id column anywhere, quoted cells, a byte-order mark.
    let t = parse_table("\u{feff}radius_dilated,\"id\",x_shift\n12,p001,\"4\"\n13, \"p-2.b\" ,-1e0\n").unwrap();
    assert_eq!(t[0].0, "p001");
    assert_eq!(t[1], ("p-2.b".to_string(), vec![("radius_dilated".to_string(), 13.0), ("x_shift".to_string(), -1.0)]));
    // Default ids are padded to the width of the row count.
    let body: String = (0..12).map(|i| format!("{}\n", 10 + i)).collect();
    let t = parse_table(&format!("radius_dilated\n{body}")).unwrap();
    assert_eq!(t[0].0, "case_01");
    assert_eq!(t[11].0, "case_12");

    let fails = |csv: &str, needles: &[&str]| {
        let msg = parse_table(csv).expect_err(csv).to_string();
        for n in needles {
            assert!(msg.contains(n), "{msg:?} should contain {n:?}");
        }
    };
    fails("", &["table", "empty"]);
    fails("length\n", &["no cases"]);
    fails("length,length\n1,2\n", &["column 2", "twice"]);
    fails(",length\n0,1\n", &["column 1", "index=False"]);
    fails("length,radius_dilated\n1\n", &["table line 2", "1 cells", "2 columns"]);
    fails("length\nabc\n", &["table line 2, column length = \"abc\"", "not a number"]);
    fails("length\nNaN\n", &["column length", "finite"]);
    fails("length\n\"1\n", &["line 2", "not closed"]);
    fails("id,length\na,1\na,2\n", &["table line 3, column id = \"a\"", "twice"]);
    fails("id,length\n../up,1\n", &["column id", "folder"]);
    fails("id\na\n", &["names no parameter"]);
    fails("length\n,\n", &["table line 2"]);
}

#[test]
fn table_cases_check_names_values_and_count() {
    let spec = parse_spec(r#"{"mode": "idealized", "table": "cases.csv"}"#).unwrap();
    let c = cases(&spec, Some("id,radius_dilated,length\nsmall,10,90\nlarge,20,110\n")).unwrap();
    assert_eq!(c.len(), 2);
    assert_eq!(
        c[1],
        Case { index: 1, id: "large".into(), params: vec![("radius_dilated".into(), 20.0), ("length".into(), 110.0)] }
    );

    let msg = cases(&spec, Some("radius\n10\n")).unwrap_err().to_string();
    assert!(msg.contains("table case case_1, column radius") && msg.contains("radius_dilated"), "{msg}");
    let msg = cases(&spec, Some("radius_dilated\n-10\n")).unwrap_err().to_string();
    assert!(msg.contains("column radius_dilated = -10") && msg.contains("positive"), "{msg}");
    let msg = cases(&spec, None).unwrap_err().to_string();
    assert!(msg.contains("table = \"cases.csv\""), "{msg}");

    let counted = parse_spec(r#"{"mode": "idealized", "table": "cases.csv", "count": 3}"#).unwrap();
    let msg = cases(&counted, Some("length\n1\n2\n")).unwrap_err().to_string();
    assert!(msg.contains("count = 3") && msg.contains("2 cases"), "{msg}");
    assert_eq!(cases(&counted, Some("length\n1\n2\n3\n")).unwrap().len(), 3);

    let sampled = parse_spec(r#"{"mode": "idealized", "count": 3}"#).unwrap();
    assert!(cases(&sampled, Some("length\n1\n")).unwrap_err().to_string().contains("table"));
}

#[test]
fn spec_hash_ignores_formatting_but_not_content() {
    let a = parse_spec(EXAMPLE).unwrap();
    let reformatted: String = EXAMPLE.split_whitespace().collect::<Vec<_>>().join(" ");
    let b = parse_spec(&reformatted).unwrap();
    assert_eq!(spec_hash(&a, None), spec_hash(&b, None));
    let mut c = a.clone();
    c.seed = 2;
    assert_ne!(spec_hash(&a, None), spec_hash(&c, None));
    let t = parse_spec(r#"{"mode": "idealized", "table": "t.csv"}"#).unwrap();
    assert_eq!(spec_hash(&t, Some("length\n1\n")), spec_hash(&t, Some("length\r\n1\r\n")));
    assert_ne!(spec_hash(&t, Some("length\n1\n")), spec_hash(&t, Some("length\n2\n")));
    assert_eq!(spec_hash(&a, None).len(), 16);
}

#[test]
fn case_ids_are_padded_to_the_count() {
    assert_eq!(case_id(0, 5), "case_1");
    assert_eq!(case_id(0, 50), "case_01");
    assert_eq!(case_id(49, 50), "case_50");
    assert_eq!(case_id(6, 1000), "case_0007");
    assert_eq!(case_id(999, 1000), "case_1000");
}

/// `base.profile_axis` chooses AneuPy's z rule for every case; absent, it is the arc-length
/// rule and the spec's hash is the one it had before the key existed.
#[test]
fn patient_base_profile_axis() {
    let spec = |extra: &str| {
        format!(
            r#"{{"mode": "patient", "count": 2,
                "base": {{"centerline": "cl.txt", "wall_area": "w.txt", "lumen_area": "l.txt"{extra}}},
                "parameters": {{"wall_thickness": 1.5}}}}"#
        )
    };
    let plain = parse_spec(&spec("")).unwrap();
    assert_eq!(plain.base.as_ref().unwrap().profile_axis, ProfileAxis::ArcLength);
    let z = parse_spec(&spec(r#", "profile_axis": "z""#)).unwrap();
    assert_eq!(z.base.as_ref().unwrap().profile_axis, ProfileAxis::Z);
    assert_ne!(spec_hash(&plain, None), spec_hash(&z, None));
    let explicit = parse_spec(&spec(r#", "profile_axis": "arc-length""#)).unwrap();
    assert_eq!(spec_hash(&plain, None), spec_hash(&explicit, None));
    let e = parse_spec(&spec(r#", "profile_axis": "height""#)).unwrap_err().to_string();
    assert!(e.contains("base.profile_axis") && e.contains("arc-length, z"), "{e}");
}
