//! `read_vtp` against files written by the real VTK (`tests/fixtures/vtp/gen_vtp.py`, PyPI
//! `vtk` 9.7, `vtkXMLPolyDataWriter` in every data mode), and against broken input.

use aneumesh_io::{read_vtp, PolyData};
use std::f64::consts::PI;

fn fixture(name: &str) -> Vec<u8> {
    let path = format!("{}/tests/fixtures/vtp/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn read(name: &str) -> PolyData {
    read_vtp(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

const MODES: [&str; 11] = [
    "binary.vtp",
    "binary_zlib.vtp",
    "binary_zlib_uint64.vtp",
    "appended_raw.vtp",
    "appended_raw_zlib.vtp",
    "appended_raw_uint64.vtp",
    "appended_base64.vtp",
    "appended_base64_zlib.vtp",
    "default.vtp",
    "ascii_float32.vtp",
    "binary_float32.vtp",
];

/// The ASCII file holds what gen_vtp.py computed, independently of any binary decoding.
#[test]
fn ascii_file_holds_the_generated_centerline() {
    let p = read("ascii.vtp");
    assert_eq!(p.points.len(), 18);
    let first: Vec<u32> = (0..10).collect();
    let second: Vec<u32> = [4].into_iter().chain(10..18).collect();
    assert_eq!(p.lines, vec![first, second]);
    for i in 0..10 {
        let t = i as f64 / 9.0;
        let want = [t.sin() * 1.1, 0.1 * i as f64, t.cos() / 3.0];
        let got = p.points[i].to_array();
        for k in 0..3 {
            assert!((got[k] - want[k]).abs() < 1e-15, "point {i}: {got:?} vs {want:?}");
        }
    }
    let names: Vec<&str> = p.point_arrays.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["MaximumInscribedSphereRadius", "FrenetTangent"]);
    let r = p.point_array("MaximumInscribedSphereRadius").unwrap();
    assert_eq!(r.components, 1);
    assert_eq!(r.values.len(), 18);
    for i in 0..10 {
        // Python evaluates 1/3 + 0.01*i*pi in the same IEEE operations, and VTK prints 17 digits.
        assert_eq!(r.values[i], 1.0 / 3.0 + 0.01 * i as f64 * PI, "radius {i}");
    }
    for i in 0..8 {
        assert_eq!(r.values[10 + i], 0.25 - 0.013 * i as f64 / 3.0, "radius {}", 10 + i);
    }
    let tangent = p.point_array("FrenetTangent").unwrap();
    assert_eq!((tangent.components, tangent.values.len()), (3, 54));
    // A Float32 value comes back as the f32 nearest to what was written, widened.
    assert_eq!(tangent.values[1], 0.1f32 as f64);
    assert_eq!(tangent.values[53], 1e-3f32 as f64);

    let cells: Vec<(&str, Vec<f64>)> = p.cell_arrays.iter().map(|a| (a.name.as_str(), a.values.clone())).collect();
    assert_eq!(cells, [("CenterlineIds", vec![-1.0, 0.0]), ("GroupIds", vec![5.0, 8.0]), ("Blanking", vec![0.0, 1.0])]);
}

#[test]
fn every_writer_mode_reads_like_ascii() {
    let ascii = read("ascii.vtp");
    for name in MODES {
        let p = read(name);
        if name.contains("float32") {
            // Float32 points: the same coordinates narrowed to f32 and widened back.
            let narrowed: Vec<_> = ascii.points.iter().map(|q| q.as_vec3().as_dvec3()).collect();
            assert_eq!(p.points, narrowed, "{name}");
            assert_eq!(
                (&p.lines, &p.point_arrays, &p.cell_arrays),
                (&ascii.lines, &ascii.point_arrays, &ascii.cell_arrays),
                "{name}"
            );
        } else {
            assert_eq!(p, ascii, "{name}");
        }
    }
}

#[test]
fn compressed_fixtures_really_use_several_blocks_and_uint64_headers() {
    // Guards the fixtures themselves: a regenerated file must still exercise these paths.
    let zlib = String::from_utf8_lossy(&fixture("binary_zlib_uint64.vtp")).into_owned();
    assert!(zlib.contains("header_type=\"UInt64\"") && zlib.contains("vtkZLibDataCompressor"));
    let raw = String::from_utf8_lossy(&fixture("appended_raw_zlib.vtp")).into_owned();
    assert!(raw.contains("encoding=\"raw\"") && raw.contains("vtkZLibDataCompressor"));
    // Points are 432 bytes in 64-byte blocks: the inline header starts with 7 blocks.
    let points = zlib.split("Name=\"Points\"").nth(1).unwrap();
    let b64 = points.split('>').nth(1).unwrap().trim();
    assert!(b64.starts_with("BwAAAAAAAABAAAAAAAAAADAAAAAAAAAA"), "{}", &b64[..40]);
}

#[test]
fn aneumesh_surface_vtp_is_not_a_centerline() {
    use aneumesh_core::{DVec3, TriMesh};
    let m = TriMesh { positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y], triangles: vec![[0, 1, 2]], face_ids: vec![1] };
    let s = aneumesh_io::Surface {
        name: "lumen",
        mesh: &m,
        global_node_ids: &[1, 2, 3],
        face_name: &aneumesh_io::default_face_name,
    };
    for binary in [false, true] {
        let e = read_vtp(aneumesh_io::vtp(&s, binary).unwrap().as_bytes()).unwrap_err();
        assert_eq!(e.element, "<Piece>");
        assert!(e.to_string().contains("NumberOfPolys=\"1\""), "{e}");
        assert!(e.to_string().contains("not a centerline"), "{e}");
    }
}

fn closing_position(bytes: &[u8]) -> usize {
    let find = |pat: &[u8]| bytes.windows(pat.len()).rposition(|w| w == pat);
    find(b"</AppendedData>").or_else(|| find(b"</VTKFile>")).unwrap()
}

#[test]
fn truncated_files_are_errors() {
    for name in MODES.iter().chain(&["ascii.vtp"]) {
        let bytes = fixture(name);
        let end = closing_position(&bytes);
        for len in (0..end).step_by(7).chain(end - 3..end) {
            assert!(read_vtp(&bytes[..len]).is_err(), "{name} cut to {len} bytes was accepted");
        }
    }
}

#[test]
fn corrupted_bytes_never_panic() {
    for name in MODES.iter().chain(&["ascii.vtp"]) {
        let bytes = fixture(name);
        for at in (0..bytes.len()).step_by(3) {
            for v in [0u8, b'9', 0xFF, b'<'] {
                let mut b = bytes.clone();
                b[at] = v;
                let _ = read_vtp(&b);
            }
        }
    }
}

fn replace(bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
    let s = String::from_utf8(bytes.to_vec()).unwrap();
    assert!(s.contains(from), "{from}");
    s.replacen(from, to, 1).into_bytes()
}

fn error_of(bytes: &[u8]) -> String {
    read_vtp(bytes).unwrap_err().to_string()
}

/// The index of the first appended byte, after `<AppendedData encoding="raw">` and `_`.
fn appended_start(bytes: &[u8]) -> usize {
    let tag = b"<AppendedData encoding=\"raw\">";
    let at = bytes.windows(tag.len()).position(|w| w == tag).unwrap() + tag.len();
    at + bytes[at..].iter().position(|&c| c == b'_').unwrap() + 1
}

#[test]
fn lying_sizes_are_reported_with_the_array() {
    // Appended raw: the radius array starts at offset 0 with its UInt32 byte count (144).
    let raw = fixture("appended_raw.vtp");
    let marker = appended_start(&raw);
    assert_eq!(raw[marker..marker + 4], 144u32.to_le_bytes());
    for lie in [u32::MAX, 145, 136, 0] {
        let mut b = raw.clone();
        b[marker..marker + 4].copy_from_slice(&lie.to_le_bytes());
        let e = error_of(&b);
        assert!(e.contains("MaximumInscribedSphereRadius") && e.contains("PointData"), "{e}");
    }

    // Compressed: a block count far beyond the data.
    let z = fixture("appended_raw_zlib.vtp");
    let marker = appended_start(&z);
    let mut b = z.clone();
    b[marker..marker + 4].copy_from_slice(&0x4000_0000u32.to_le_bytes());
    let e = error_of(&b);
    assert!(e.contains("MaximumInscribedSphereRadius"), "{e}");

    // Huge declared counts are refused without allocating.
    let e =
        error_of(&replace(&fixture("binary.vtp"), "NumberOfPoints=\"18\"", "NumberOfPoints=\"4000000000000000000\""));
    assert!(e.contains("Points") && e.contains("bytes"), "{e}");
    let e = error_of(&replace(&fixture("ascii.vtp"), "NumberOfLines=\"2\"", "NumberOfLines=\"3\""));
    assert!(e.contains("offsets") && e.contains("3 expected"), "{e}");
}

#[test]
fn malformed_declarations_are_named() {
    let ascii = fixture("ascii.vtp");
    let cases = [
        ("type=\"Int32\" Name=\"CenterlineIds\"", "type=\"String\" Name=\"CenterlineIds\"", "CenterlineIds"),
        ("byte_order=\"LittleEndian\"", "byte_order=\"Middle\"", "byte_order"),
        ("header_type=\"UInt32\"", "header_type=\"UInt16\"", "header_type"),
        ("type=\"PolyData\"", "type=\"UnstructuredGrid\"", "PolyData"),
        ("-1 0", "-1 x", "CenterlineIds"),
        ("          0 1\n", "          0 256\n", "Blanking"),
        ("10 19", "10 18", "offsets"),
        ("11 12 13", "11 12 18", "connectivity"),
        ("<Points>", "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\"/>", "Points"),
    ];
    for (from, to, needle) in cases {
        let e = error_of(&replace(&ascii, from, to));
        assert!(e.contains(needle), "{to}: {e}");
    }
    let binary = fixture("binary.vtp");
    let e = error_of(&replace(&binary, "format=\"binary\" RangeMin=\"5\"", "format=\"binary\" RangeMin=\"5\">*"));
    assert!(e.contains("GroupIds") && e.contains("'*'"), "{e}");
    let zlib = replace(&fixture("binary_zlib.vtp"), "vtkZLibDataCompressor", "vtkLZ4DataCompressor");
    assert!(error_of(&zlib).contains("vtkLZ4DataCompressor"));
    assert!(read_vtp(b"").is_err());
    assert!(read_vtp(b"<VTKFile type=\"PolyData\"></VTKFile>").unwrap_err().to_string().contains("Piece"));
}

/// VTK writes the machine's byte order; a big-endian file (as from a PowerPC) is read too.
#[test]
fn big_endian_appended_raw() {
    let mut data = Vec::new();
    let mut push = |bytes: Vec<u8>| -> usize {
        let at = data.len();
        data.extend((bytes.len() as u32).to_be_bytes());
        data.extend(bytes);
        at
    };
    let pts: Vec<u8> = [1.5f64, -2.0, 3.25, 0.1, 0.2, 0.3].iter().flat_map(|x| x.to_be_bytes()).collect();
    let p = push(pts);
    let c = push([0i32, 1].iter().flat_map(|x| x.to_be_bytes()).collect());
    let o = push(2i32.to_be_bytes().to_vec());
    let r = push([-7i16, 300].iter().flat_map(|x| x.to_be_bytes()).collect());
    let mut f = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"BigEndian\">\n<PolyData>\
         <Piece NumberOfPoints=\"2\" NumberOfLines=\"1\"><PointData>\
         <DataArray type=\"Int16\" Name=\"r\" format=\"appended\" offset=\"{r}\"/></PointData>\
         <Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{p}\"/></Points>\
         <Lines><DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"{c}\"/>\
         <DataArray type=\"Int32\" Name=\"offsets\" format=\"appended\" offset=\"{o}\"/></Lines>\
         </Piece></PolyData>\n<AppendedData encoding=\"raw\">\n_"
    )
    .into_bytes();
    f.extend(&data);
    f.extend(b"\n</AppendedData>\n</VTKFile>\n");
    let pd = read_vtp(&f).unwrap();
    assert_eq!(pd.points, vec![glam::DVec3::new(1.5, -2.0, 3.25), glam::DVec3::new(0.1, 0.2, 0.3)]);
    assert_eq!(pd.lines, vec![vec![0, 1]]);
    assert_eq!(pd.point_arrays[0].values, vec![-7.0, 300.0]);
}
