//! `read_pth` and `read_ctgr` against hand-written SimVascular files (every number checked,
//! unknown content skipped), against files written by `tests/validate/svfiles.py`
//! (`tests/fixtures/simvascular/gen.py`), and against broken input.

use aneumesh_io::{read_ctgr, read_pth, SvError};
use glam::DVec3;

fn fixture(name: &str) -> Vec<u8> {
    let path = format!("{}/tests/fixtures/simvascular/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// A path as SimVascular writes it, plus what it does not write: comments, unknown elements
/// and attributes (at every level), attributes in another order, an open/close `<pos>`, a
/// second timestep and a second path element (both ignored).
const PTH: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<format version="1.0"/>
<!-- written by hand -->
<path id="7" name="left_iliac" method="0" calculation_number="100" spacing="0" version="1.0" reslice_size="5" point_2D_display_size="" point_size="" extra="1">
    <future_element a="b"><point id="0" x="nan" y="0" z="0"/></future_element>
    <timestep id="0">
        <path_element method="0" calculation_number="100" spacing="0">
            <control_points>
                <point id="0" x="1" y="2" z="3"/>
            </control_points>
            <path_points>
                <path_point id="0">
                    <pos x="0.541399999999999" y="3.090000000000001" z="-6.3836"/>
                    <tangent x="0.0233709155110303" y="0.149994395941243" z="-0.988410583459322"/>
                    <rotation x="0" y="0.988680628866438" z="0.15003537617597"/>
                </path_point>
                <path_point id="1" note="unknown">
                    <rotation z="-1e-300" y="1.7976931348623157e308" x="-0"/>
                    <unknown><pos x="bad"/></unknown>
                    <pos   z = "3.5"  x="  1.25 " y="2.5" >  </pos>
                    <tangent y="0" x="1" z="0" w="9"></tangent>
                </path_point>
                <path_point id="5"><pos x="1e-7" y="-2.5E-12" z="123456789.125"/><tangent x="0" y="1" z="0"/><rotation x="0" y="0" z="1"/></path_point>
            </path_points>
        </path_element>
        <path_element method="0"><path_points><path_point id="9"><pos x="9" y="9" z="9"/><tangent x="1" y="0" z="0"/><rotation x="0" y="1" z="0"/></path_point></path_points></path_element>
    </timestep>
    <timestep id="1">
        <path_element><path_points><path_point id="0"><pos x="nan"/></path_point></path_points></path_element>
    </timestep>
</path>
"#;

#[test]
fn a_hand_written_path_reads_back_every_number() {
    let p = read_pth(PTH.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.name.as_deref(), Some("left_iliac"));
    assert_eq!(p.id, Some(7));
    let ids: Vec<u32> = p.points.iter().map(|q| q.id).collect();
    assert_eq!(ids, [0, 1, 5]);
    let a = &p.points[0];
    assert_eq!(a.pos, v(0.541399999999999, 3.090000000000001, -6.3836));
    assert_eq!(a.tangent, v(0.0233709155110303, 0.149994395941243, -0.988410583459322));
    assert_eq!(a.rotation, v(0.0, 0.988680628866438, 0.15003537617597));
    let b = &p.points[1];
    assert_eq!(b.pos, v(1.25, 2.5, 3.5));
    assert_eq!(b.tangent, v(1.0, 0.0, 0.0));
    assert_eq!(b.rotation, v(-0.0, 1.7976931348623157e308, -1e-300));
    assert!(b.rotation.x.is_sign_negative());
    let c = &p.points[2];
    assert_eq!(c.pos, v(1e-7, -2.5e-12, 123456789.125));
    assert_eq!((c.tangent, c.rotation), (DVec3::Y, DVec3::Z));
}

#[test]
fn a_path_without_name_or_format_element_reads() {
    let text = PTH.replace(r#" name="left_iliac""#, "").replace(r#"<format version="1.0"/>"#, "");
    let p = read_pth(text.as_bytes()).unwrap();
    assert_eq!((p.name, p.id, p.points.len()), (None, Some(7), 3));
}

const CTGR: &str = r#"<?xml version="1.0" encoding="UTF-8" ?>
<format version="1.0" />
<contourgroup path_name="aorta" path_id="1" reslice_size="5" point_2D_display_size="" point_size="" version="1.0">
    <timestep id="0">
        <lofting_parameters method="nurbs" sampling="60" sample_per_seg="12" use_linear_sample="1" linear_multiplier="10" use_fft="0" num_modes="20" u_degree="2" v_degree="2" u_knot_type="derivative" v_knot_type="average" u_parametric_type="centripetal" v_parametric_type="chord" />
        <contour id="0" type="Circle" method="Manual" closed="true" min_control_number="2" max_control_number="2" subdivision_type="2" subdivision_number="36" subdivision_spacing="0.078125">
            <path_point id="53">
                <pos x="-0.496708390733448" y="-0.637342150131502" z="9.976634539613102" />
                <tangent x="0.312028794788905" y="0.203973410826571" z="-0.927918573420296" />
                <rotation x="0" y="0.976681707525025" z="0.214692436257081" />
            </path_point>
            <control_points>
                <point id="0" x="-0.526773981109727" y="-0.615743971779011" z="9.971272133756429" />
                <point id="1" x="-1.09802020824281" y="0.351764418621315" z="9.99185660679359" />
            </control_points>
            <contour_points>
                <point id="0" x="-0.526774000547335" y="0.481804008507465" z="10.212533172898912" />
                <point id="1" x="-0.452298780809804" y="0.473879143410153" z="10.235834733956802" />
                <point id="2" x="-0.378186396762171" y="0.460645744024003" z="10.25784737262102" />
            </contour_points>
        </contour>
        <annotation text="skip me"><contour id="99"/></annotation>
        <contour closed="false" id="4" type="Polygon" future="x">
            <contour_points>
                <point x="1" y="2" z="3" id="0"></point>
                <!-- a comment between points -->
                <point id="1" x="4" y="5" z="6"/>
                <extra><point x="bad" y="0" z="0"/></extra>
                <point id="2" x="7" y="8" z="9"/>
                <point id="3" x="10" y="11" z="12"/>
            </contour_points>
            <contour_points><point x="100" y="0" z="0"/></contour_points>
            <path_point id="2"><pos x="0.5" y="0.25" z="0.125"/><tangent x="0" y="0" z="1"/><rotation x="1" y="0" z="0"/></path_point>
            <path_point id="3"><pos x="bad"/></path_point>
        </contour>
    </timestep>
    <timestep id="1"><contour id="0"/></timestep>
</contourgroup>
"#;

#[test]
fn a_hand_written_contour_group_reads_back_every_number() {
    let g = read_ctgr(CTGR.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((g.path_name.as_deref(), g.path_id), (Some("aorta"), Some(1)));
    assert_eq!(g.contours.len(), 2);
    let c = &g.contours[0];
    assert_eq!((c.id, c.closed, c.path_point.id), (0, true, 53));
    assert_eq!(c.path_point.pos, v(-0.496708390733448, -0.637342150131502, 9.976634539613102));
    assert_eq!(c.path_point.tangent, v(0.312028794788905, 0.203973410826571, -0.927918573420296));
    assert_eq!(c.path_point.rotation, v(0.0, 0.976681707525025, 0.214692436257081));
    assert_eq!(
        c.points,
        [
            v(-0.526774000547335, 0.481804008507465, 10.212533172898912),
            v(-0.452298780809804, 0.473879143410153, 10.235834733956802),
            v(-0.378186396762171, 0.460645744024003, 10.25784737262102),
        ]
    );
    let d = &g.contours[1];
    assert_eq!((d.id, d.closed, d.path_point.id), (4, false, 2));
    assert_eq!(d.path_point.pos, v(0.5, 0.25, 0.125));
    assert_eq!((d.path_point.tangent, d.path_point.rotation), (DVec3::Z, DVec3::X));
    assert_eq!(d.points, [v(1.0, 2.0, 3.0), v(4.0, 5.0, 6.0), v(7.0, 8.0, 9.0), v(10.0, 11.0, 12.0)]);
}

#[test]
fn a_negative_or_missing_path_id_is_none() {
    let g = read_ctgr(CTGR.replace(r#"path_id="1""#, r#"path_id="-1""#).as_bytes()).unwrap();
    assert_eq!(g.path_id, None);
    let g = read_ctgr(CTGR.replace(r#" path_name="aorta" path_id="1""#, "").as_bytes()).unwrap();
    assert_eq!((g.path_name, g.path_id), (None, None));
}

/// The numbers written as `attr="..."` on lines containing `<tag `, in file order: an
/// independent reading of the fixture's text.
fn scan(text: &str, tag: &str) -> Vec<DVec3> {
    let get = |line: &str, key: &str| -> f64 {
        let pat = format!(" {key}=\"");
        let start = line.find(&pat).unwrap() + pat.len();
        let end = start + line[start..].find('"').unwrap();
        line[start..end].parse().unwrap()
    };
    text.lines()
        .filter(|l| l.trim_start().starts_with(&format!("<{tag} ")))
        .map(|l| v(get(l, "x"), get(l, "y"), get(l, "z")))
        .collect()
}

/// Between `<open>` and `</open>` only.
fn section<'a>(text: &'a str, open: &str) -> Vec<&'a str> {
    text.split(&format!("<{open}>")).skip(1).map(|s| s.split(&format!("</{open}>")).next().unwrap()).collect()
}

#[test]
fn the_svfiles_bent_vessel_reads_back_exactly() {
    let bytes = fixture("bent.pth");
    let text = String::from_utf8(bytes.clone()).unwrap();
    let p = read_pth(&bytes).unwrap_or_else(|e| panic!("bent.pth: {e}"));
    assert_eq!((p.name.as_deref(), p.id, p.points.len()), (Some("aorta"), Some(1), 9));
    let body = section(&text, "path_points")[0];
    let (pos, tan, rot) = (scan(body, "pos"), scan(body, "tangent"), scan(body, "rotation"));
    for (i, q) in p.points.iter().enumerate() {
        assert_eq!(q.id, i as u32);
        // Bit for bit what the text says...
        assert_eq!((q.pos, q.tangent, q.rotation), (pos[i], tan[i], rot[i]), "path point {i}");
        // ...and what gen.py computed: a quarter arc of radius 20 with its Frenet-like frame.
        let t = std::f64::consts::FRAC_PI_2 * i as f64 / 8.0;
        assert!((q.pos - v(20.0 * (1.0 - t.cos()), 0.0, 20.0 * t.sin())).length() < 1e-12, "{i}");
        assert!((q.tangent - v(t.sin(), 0.0, t.cos())).length() < 1e-15, "{i}");
        assert!((q.rotation - v(t.cos(), 0.0, -t.sin())).length() < 1e-15, "{i}");
    }

    let bytes = fixture("bent.ctgr");
    let text = String::from_utf8(bytes.clone()).unwrap();
    let g = read_ctgr(&bytes).unwrap_or_else(|e| panic!("bent.ctgr: {e}"));
    assert_eq!((g.path_name.as_deref(), g.path_id, g.contours.len()), (Some("aorta"), Some(1), 3));
    let written = section(&text, "contour_points");
    for (k, (c, (at, r))) in g.contours.iter().zip([(0, 3.0), (4, 2.5), (8, 2.0)]).enumerate() {
        assert_eq!((c.id, c.closed, c.path_point.id), (k as u32, true, at));
        assert_eq!(c.path_point, p.points[at as usize], "contour {k} is drawn at its path point");
        assert_eq!(c.points, scan(written[k], "point"), "contour {k}");
        assert_eq!(c.points.len(), 16);
        for q in &c.points {
            let d = *q - c.path_point.pos;
            assert!((d.length() - r).abs() < 1e-12 && d.dot(c.path_point.tangent).abs() < 1e-12, "contour {k}");
        }
    }
}

fn pth_err(text: &str) -> SvError {
    match read_pth(text.as_bytes()) {
        Ok(p) => panic!("accepted: {p:?}"),
        Err(e) => e,
    }
}

fn ctgr_err(text: &str) -> SvError {
    match read_ctgr(text.as_bytes()) {
        Ok(g) => panic!("accepted: {g:?}"),
        Err(e) => e,
    }
}

/// `text` with the first `from` replaced by `to` (which must occur).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from}");
    text.replacen(from, to, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    1 + text[..text.find(needle).unwrap()].matches('\n').count()
}

#[test]
fn bad_coordinates_are_refused_naming_element_attribute_and_value() {
    let cases = [
        (r#"y="2.5" >"#, r#"y="2.5x" >"#, "attribute y is not a finite number", "\"2.5x\""),
        (r#"y="2.5" >"#, r#"y="NaN" >"#, "attribute y is not a finite number", "\"NaN\""),
        (r#"y="2.5" >"#, r#"y="inf" >"#, "attribute y is not a finite number", "\"inf\""),
        (r#"y="2.5" >"#, r#"y="1e999" >"#, "attribute y is not a finite number", "\"1e999\""),
        (r#"y="2.5" >"#, r#"y="" >"#, "attribute y is not a finite number", "\"\""),
    ];
    for (from, to, problem, value) in cases {
        let text = edit(PTH, from, to);
        let e = pth_err(&text);
        assert_eq!(e.element, "<pos> in <path_point id=\"1\">", "{e}");
        assert_eq!((e.problem.as_str(), e.value.as_deref()), (problem, Some(value)), "{e}");
        assert_eq!(e.line, line_of(&text, "<pos   z"), "{e}");
        assert_eq!(e.to_string(), format!("line {}: <pos> in <path_point id=\"1\">: {problem} ({value})", e.line));
    }
    let e = pth_err(&edit(PTH, r#"<tangent x="0" y="1" z="0"/>"#, r#"<tangent x="0" z="0"/>"#));
    assert_eq!(
        (e.element.as_str(), e.problem.as_str()),
        ("<tangent> in <path_point id=\"5\">", "the y attribute is missing")
    );

    let e = ctgr_err(&edit(CTGR, r#"<point id="2" x="7""#, r#"<point id="2" x="7,5""#));
    assert_eq!((e.element.as_str(), e.value.as_deref()), ("<point> in <contour id=\"4\">", Some("\"7,5\"")), "{e}");
    assert!(e.problem.contains("attribute x"), "{e}");
    let e = ctgr_err(&edit(CTGR, r#"<pos x="0.5" y="0.25""#, r#"<pos x="0.5" y="-inf""#));
    assert_eq!(e.element, "<pos> in <path_point id=\"2\">", "{e}");
    let e = ctgr_err(&edit(CTGR, r#"<point id="3" x="10" y="11" z="12"/>"#, r#"<point id="3" x="10" y="11"/>"#));
    assert_eq!(
        (e.element.as_str(), e.problem.as_str()),
        ("<point> in <contour id=\"4\">", "the z attribute is missing")
    );
}

#[test]
fn structural_defects_are_refused_naming_the_element() {
    // Duplicate path point id, reported at the second with the first's line.
    let e = pth_err(&edit(PTH, r#"<path_point id="5">"#, r#"<path_point id="0">"#));
    assert_eq!((e.element.as_str(), e.value.as_deref()), ("<path_point id=\"0\">", Some("\"0\"")), "{e}");
    assert!(
        e.problem.contains("duplicate")
            && e.problem.contains(&format!("line {}", line_of(PTH, "<path_point id=\"0\">")))
    );
    // A path point without its tangent, and one without an id.
    let text = edit(PTH, r#"<tangent y="0" x="1" z="0" w="9"></tangent>"#, "");
    let e = pth_err(&text);
    assert_eq!((e.element.as_str(), e.problem.as_str()), ("<path_point id=\"1\">", "missing <tangent>"), "{e}");
    assert_eq!(e.line, line_of(&text, "<path_point id=\"1\""));
    let e = pth_err(&edit(PTH, r#"<path_point id="5">"#, r#"<path_point>"#));
    assert_eq!((e.element.as_str(), e.problem.as_str()), ("<path_point>", "the id attribute is missing"));
    let e = pth_err(&edit(PTH, r#"<path_point id="5">"#, r#"<path_point id="-5">"#));
    assert_eq!((e.element.as_str(), e.value.as_deref()), ("<path_point>", Some("\"-5\"")));
    // No path points at all.
    let e = pth_err(
        r#"<format version="1.0"/><path id="1"><timestep id="0"><path_element><path_points/></path_element></timestep></path>"#,
    );
    assert_eq!(e.element, "<path>", "{e}");
    assert!(e.problem.contains("no <path_point>"), "{e}");

    // A contour without a path point, with too few points, and a group without contours.
    let pp2 = r#"<path_point id="2"><pos x="0.5" y="0.25" z="0.125"/><tangent x="0" y="0" z="1"/><rotation x="1" y="0" z="0"/></path_point>"#;
    let text = edit(&edit(CTGR, pp2, ""), r#"<path_point id="3"><pos x="bad"/></path_point>"#, "");
    let e = ctgr_err(&text);
    assert_eq!((e.element.as_str(), e.problem.as_str()), ("<contour id=\"4\">", "no <path_point> child"), "{e}");
    assert_eq!(e.line, line_of(&text, "<contour closed"));
    let e = ctgr_err(&edit(
        CTGR,
        r#"<point id="2" x="-0.378186396762171" y="0.460645744024003" z="10.25784737262102" />"#,
        "",
    ));
    assert_eq!((e.element.as_str(), e.value.as_deref()), ("<contour id=\"0\">", Some("\"2\"")), "{e}");
    assert!(e.problem.contains("fewer than 3"), "{e}");
    let e = ctgr_err(r#"<contourgroup path_name="a"><timestep id="0"><lofting_parameters/></timestep></contourgroup>"#);
    assert_eq!(e.element, "<contourgroup>", "{e}");
    assert!(e.problem.contains("no <contour>"), "{e}");
    let e = ctgr_err(&edit(CTGR, r#"closed="false""#, r#"closed="maybe""#));
    assert_eq!((e.element.as_str(), e.value.as_deref()), ("<contour id=\"4\">", Some("\"maybe\"")), "{e}");
    let e = ctgr_err(&edit(CTGR, r#"path_id="1""#, r#"path_id="one""#));
    assert_eq!((e.element.as_str(), e.value.as_deref()), ("<contourgroup>", Some("\"one\"")), "{e}");
}

#[test]
fn other_files_and_broken_xml_are_refused() {
    // The wrong kind of SimVascular file, another XML file, and no XML at all.
    let e = pth_err(CTGR);
    assert_eq!(e.element, "<contourgroup>", "{e}");
    assert!(e.problem.contains("not <path>") && e.problem.contains(".pth"), "{e}");
    assert_eq!(e.line, 3);
    let e = ctgr_err(PTH);
    assert_eq!(e.element, "<path>", "{e}");
    assert!(e.problem.contains("not <contourgroup>") && e.problem.contains(".ctgr"), "{e}");
    let e = pth_err(r#"<?xml version="1.0"?><VTKFile type="PolyData"><PolyData/></VTKFile>"#);
    assert_eq!(e.element, "<VTKFile>", "{e}");
    for text in ["", "   \n", "solid lumen\nendsolid\n", "<?xml version=\"1.0\"?>\n<format version=\"1.0\"/>\n"] {
        let e = pth_err(text);
        assert_eq!(e.element, "<path>", "{text:?}: {e}");
        assert!(e.problem.contains("no <path> element") && e.problem.contains(".pth"), "{e}");
        let e = ctgr_err(text);
        assert_eq!(e.element, "<contourgroup>", "{text:?}: {e}");
    }
    // XML that does not parse: mismatched, truncated, and broken attributes.
    let text = edit(PTH, "</path_point>\n                <path_point id=\"5\">", "</path_pt>\n<path_point id=\"5\">");
    let e = pth_err(&text);
    assert_eq!(e.element, "XML", "{e}");
    assert!(e.problem.contains("not well-formed"), "{e}");
    let e = pth_err(&PTH[..PTH.find("<path_point id=\"5\">").unwrap()]);
    assert_eq!(e.element, "XML", "{e}");
    assert!(e.problem.contains("truncated"), "{e}");
    let e = pth_err(&edit(PTH, r#"<pos x="1e-7""#, r#"<pos x=1e-7"#));
    assert_eq!(e.element, "<pos> in <path_point id=\"5\">", "{e}");
    assert!(e.problem.contains("malformed attribute"), "{e}");
    let e = ctgr_err(&edit(CTGR, r#"x="4" y="5""#, r#"x="&bogus;" y="5""#));
    assert_eq!(e.element, "<point> in <contour id=\"4\">", "{e}");
}

/// No input makes the readers panic: every prefix of the fixtures, and the fixtures with
/// bytes overwritten at many positions.
#[test]
fn damaged_files_never_panic() {
    for name in ["bent.pth", "bent.ctgr"] {
        let good = fixture(name);
        for n in 0..good.len() {
            let _ = read_pth(&good[..n]);
            let _ = read_ctgr(&good[..n]);
        }
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..3000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let mut bad = good.clone();
            let at = (state % bad.len() as u64) as usize;
            bad[at] = [b'<', b'>', b'"', b'/', b'&', 0xff, b'0', b'e', b' '][(state >> 40) as usize % 9];
            let _ = read_pth(&bad);
            let _ = read_ctgr(&bad);
        }
    }
}
