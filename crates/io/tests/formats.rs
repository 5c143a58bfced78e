//! Every writer, read back with an independent reader and compared with the mesh it came from.

mod common;

use aneumesh_core::{check_closed_oriented, DVec3, TriMesh};
use aneumesh_io::{default_face_name, obj, stl_ascii, stl_binary, vtk_legacy, vtp, Surface};
use common::*;

/// The fixtures, each with the region name and global node ids it is written with.
fn cases() -> Vec<(&'static str, TriMesh, Vec<u32>)> {
    vec![("lumen", cube(), cube_global_ids()), ("wall", tetrahedron(), TET_GLOBAL_IDS.to_vec())]
}

fn surface<'a>(name: &'a str, mesh: &'a TriMesh, ids: &'a [u32]) -> Surface<'a> {
    Surface { name, mesh, global_node_ids: ids, face_name: &default_face_name }
}

/// The face tags of `m` in ascending id order, each with its triangles in mesh order: the order
/// grouped formats promise, computed here the simple way.
fn expected_groups(m: &TriMesh) -> Vec<(u32, Vec<usize>)> {
    let mut ids = m.face_ids.clone();
    ids.sort();
    ids.dedup();
    ids.into_iter().map(|id| (id, (0..m.triangles.len()).filter(|&t| m.face_ids[t] == id).collect())).collect()
}

fn corners(m: &TriMesh, t: usize) -> [[f64; 3]; 3] {
    m.triangles[t].map(|v| m.positions[v as usize].to_array())
}

fn flat_points(m: &TriMesh) -> Vec<f64> {
    m.positions.iter().flat_map(|p| p.to_array()).collect()
}

#[test]
fn fixtures_are_closed_and_outward() {
    for (name, m, ids) in cases() {
        let stats = check_closed_oriented(&m).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(stats.volume > 0.0);
        assert_eq!(ids.len(), m.positions.len());
        assert!(surface(name, &m, &ids).validate().is_ok());
    }
    // The grouping tests only mean something if mesh order is not already tag order.
    let c = cube();
    assert!(c.face_ids.windows(2).any(|w| w[0] > w[1]));
}

#[test]
fn stl_binary_has_exact_layout_and_f32_vertices() {
    for (name, m, ids) in cases() {
        let bytes = stl_binary(&surface(name, &m, &ids)).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * m.triangles.len());
        let stl = read_stl_binary(&bytes);
        assert_eq!(stl.count as usize, m.triangles.len());

        let text = format!("aneumesh {name} mm");
        assert_eq!(&stl.header[..text.len()], text.as_bytes());
        assert!(stl.header[text.len()..].iter().all(|&b| b == 0), "header padding must be zero");

        for (t, (n, v, attr)) in stl.facets.iter().enumerate() {
            assert_eq!(*attr, 0);
            for (k, corner) in corners(&m, t).iter().enumerate() {
                // Bit-exact: the file holds the nearest f32 of each f64 coordinate.
                assert_eq!(v[k].map(f32::to_bits), corner.map(|x| (x as f32).to_bits()));
            }
            let n = DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
            assert!((n.length() - 1.0).abs() < 1e-6, "{name} facet {t}: |n| = {}", n.length());
            assert!(points_outward(&m, t, n), "{name} facet {t}: normal points inwards");
            assert!((n - normal(&m, t)).length() < 1e-6);
        }
    }
}

#[test]
fn stl_binary_header_cuts_long_names_at_a_character_boundary() {
    let m = tetrahedron();
    let name = "é".repeat(50); // 100 bytes: does not fit in 80 with the prefix
    let bytes = stl_binary(&surface(&name, &m, &TET_GLOBAL_IDS)).unwrap();
    let header = &bytes[..80];
    let used = header.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    let text = std::str::from_utf8(&header[..used]).expect("header must stay valid UTF-8");
    assert!(text.starts_with("aneumesh éé"));
    assert!(used >= 79, "the header should be filled as far as whole characters allow");
    assert_eq!(read_stl_binary(&bytes).count, 4);
}

#[test]
fn stl_ascii_single_solid_round_trips_exactly() {
    for (name, m, ids) in cases() {
        let solids = read_stl_ascii(&stl_ascii(&surface(name, &m, &ids), false).unwrap());
        assert_eq!(solids.len(), 1);
        assert_eq!(solids[0].name, name);
        assert_eq!(solids[0].facets.len(), m.triangles.len());
        for (t, (n, v)) in solids[0].facets.iter().enumerate() {
            assert_eq!(*v, corners(&m, t), "{name} facet {t}: f64 coordinates must round-trip");
            let n = DVec3::from_array(*n);
            assert!((n.length() - 1.0).abs() < 1e-12);
            assert!(points_outward(&m, t, n));
            assert!((n - normal(&m, t)).length() < 1e-12);
        }
    }
}

#[test]
fn stl_ascii_per_face_solids_are_one_per_tag_in_id_order() {
    for (name, m, ids) in cases() {
        let solids = read_stl_ascii(&stl_ascii(&surface(name, &m, &ids), true).unwrap());
        let groups = expected_groups(&m);
        assert_eq!(solids.len(), groups.len());
        for (solid, (id, tris)) in solids.iter().zip(&groups) {
            assert_eq!(solid.name, default_face_name(*id));
            assert_eq!(solid.facets.len(), tris.len());
            for ((_, v), &t) in solid.facets.iter().zip(tris) {
                assert_eq!(*v, corners(&m, t));
            }
        }
    }
    // The same expectation written out by hand for the cube: ten wall and two inlet facets.
    let m = cube();
    let ids = cube_global_ids();
    let solids = read_stl_ascii(&stl_ascii(&surface("lumen", &m, &ids), true).unwrap());
    let summary: Vec<(&str, usize)> = solids.iter().map(|s| (s.name.as_str(), s.facets.len())).collect();
    assert_eq!(summary, [("lumen_wall", 10), ("lumen_inlet", 2)]);
}

#[test]
fn obj_reads_back_with_tobj() {
    for (name, m, ids) in cases() {
        let text = obj(&surface(name, &m, &ids)).unwrap();
        // One index per corner, and faces kept as written so a non-triangle would show.
        let options = tobj::LoadOptions { triangulate: false, ..tobj::GPU_LOAD_OPTIONS };
        let (models, _materials) =
            tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| Err(tobj::LoadError::OpenFileFailed))
                .expect("tobj must parse the OBJ");

        // tobj makes one model per group (the `o` line only names the first, empty, one).
        let groups = expected_groups(&m);
        let names: Vec<String> = models.iter().map(|md| md.name.clone()).collect();
        let expected: Vec<String> = groups.iter().map(|(id, _)| default_face_name(*id)).collect();
        assert_eq!(names, expected);

        let mut distinct = std::collections::BTreeSet::new();
        for (model, (_, tris)) in models.iter().zip(&groups) {
            let mesh = &model.mesh;
            assert!(mesh.face_arities.is_empty(), "every face must be a triangle");
            assert_eq!(mesh.indices.len(), 3 * tris.len());
            for (k, &t) in tris.iter().enumerate() {
                for (c, corner) in corners(&m, t).iter().enumerate() {
                    let i = mesh.indices[3 * k + c] as usize;
                    // tobj parses into f32 (its `use_f64` feature is off), so compare to f32
                    // precision; the exact f64 round trip is checked by `obj_is_exact`.
                    let p: [f32; 3] = mesh.positions[3 * i..3 * i + 3].try_into().unwrap();
                    for (a, b) in p.iter().zip(corner) {
                        let tol = 2.0 * f32::EPSILON as f64 * b.abs();
                        assert!((*a as f64 - b).abs() <= tol, "{name}: {a} vs {b}");
                    }
                    distinct.insert(p.map(f32::to_bits));
                }
            }
        }
        assert_eq!(distinct.len(), m.positions.len(), "{name}: every vertex is used once");
    }
}

#[test]
fn obj_is_exact() {
    for (name, m, ids) in cases() {
        let text = obj(&surface(name, &m, &ids)).unwrap();
        assert!(text.starts_with("# aneumesh surface"));
        assert!(text.contains("units mm"));
        let o = read_obj(&text);
        assert_eq!(o.objects, [name]);
        let positions: Vec<[f64; 3]> = m.positions.iter().map(|p| p.to_array()).collect();
        assert_eq!(o.vertices, positions);
        let groups = expected_groups(&m);
        assert_eq!(o.groups.len(), groups.len());
        for ((gname, faces), (id, tris)) in o.groups.iter().zip(&groups) {
            assert_eq!(*gname, default_face_name(*id));
            let expected: Vec<[u64; 3]> = tris.iter().map(|&t| m.triangles[t].map(|v| v as u64 + 1)).collect();
            assert_eq!(*faces, expected);
        }
    }
}

#[test]
fn vtk_legacy_round_trips_exactly() {
    for (name, m, ids) in cases() {
        let v = read_vtk_legacy(&vtk_legacy(&surface(name, &m, &ids)).unwrap());
        assert_eq!(v.title, format!("aneumesh {name} surface, units mm"));
        assert_eq!(v.points, flat_points(&m));
        let polys: Vec<Vec<i64>> = m.triangles.iter().map(|t| t.iter().map(|&i| i as i64).collect()).collect();
        assert_eq!(v.polygons, polys);

        let face: Vec<i64> = m.face_ids.iter().map(|&f| f as i64).collect();
        let elem: Vec<i64> = (1..=m.triangles.len() as i64).collect();
        let node: Vec<i64> = ids.iter().map(|&g| g as i64).collect();
        assert_eq!(v.cell_scalars.keys().collect::<Vec<_>>(), ["GlobalElementID", "ModelFaceID"]);
        assert_eq!(v.cell_scalars["ModelFaceID"], face);
        assert_eq!(v.cell_scalars["GlobalElementID"], elem);
        assert_eq!(v.point_scalars.keys().collect::<Vec<_>>(), ["GlobalNodeID"]);
        assert_eq!(v.point_scalars["GlobalNodeID"], node);
    }
}

/// Checks the structure and every array of a VTP against the mesh; `format` is the one every
/// array must declare.
fn check_vtp(v: &Vtp, m: &TriMesh, ids: &[u32], format: &str) {
    let attr = |map: &std::collections::BTreeMap<String, String>, k: &str| map[k].clone();
    assert_eq!(attr(&v.file_attrs, "type"), "PolyData");
    assert_eq!(attr(&v.file_attrs, "version"), "1.0");
    assert_eq!(attr(&v.file_attrs, "byte_order"), "LittleEndian");
    assert_eq!(attr(&v.file_attrs, "header_type"), "UInt64");
    assert_eq!(attr(&v.piece_attrs, "NumberOfPoints"), m.positions.len().to_string());
    assert_eq!(attr(&v.piece_attrs, "NumberOfPolys"), m.triangles.len().to_string());
    for k in ["NumberOfVerts", "NumberOfLines", "NumberOfStrips"] {
        assert_eq!(attr(&v.piece_attrs, k), "0");
    }

    assert_eq!(v.arrays.len(), 6);
    assert!(v.arrays.iter().all(|a| a.format == format));

    let points = v.array("Points", "Points");
    assert_eq!((points.ty.as_str(), points.components), ("Float64", 3));
    assert_eq!(points.values, Values::F64(flat_points(m)));

    let conn = v.array("Polys", "connectivity");
    assert_eq!((conn.ty.as_str(), conn.components), ("Int64", 1));
    let flat: Vec<i64> = m.triangles.iter().flatten().map(|&i| i as i64).collect();
    assert_eq!(conn.values, Values::I64(flat));
    let offsets = v.array("Polys", "offsets");
    assert_eq!(offsets.ty, "Int64");
    let expected: Vec<i64> = (1..=m.triangles.len() as i64).map(|t| 3 * t).collect();
    assert_eq!(offsets.values, Values::I64(expected));

    let face = v.array("CellData", "ModelFaceID");
    assert_eq!(face.ty, "Int32");
    let expected: Vec<i32> = m.face_ids.iter().map(|&f| f as i32).collect();
    assert_eq!(face.values, Values::I32(expected));
    let elem = v.array("CellData", "GlobalElementID");
    assert_eq!(elem.ty, "Int32");
    let expected: Vec<i32> = (1..=m.triangles.len() as i32).collect();
    assert_eq!(elem.values, Values::I32(expected));

    let node = v.array("PointData", "GlobalNodeID");
    assert_eq!(node.ty, "Int32");
    let expected: Vec<i32> = ids.iter().map(|&g| g as i32).collect();
    assert_eq!(node.values, Values::I32(expected));
}

#[test]
fn vtp_ascii_round_trips_exactly() {
    for (name, m, ids) in cases() {
        let text = vtp(&surface(name, &m, &ids), false).unwrap();
        check_vtp(&read_vtp(&text), &m, &ids, "ascii");
    }
}

#[test]
fn vtp_binary_decodes_to_the_ascii_arrays() {
    for (name, m, ids) in cases() {
        let s = surface(name, &m, &ids);
        let binary = read_vtp(&vtp(&s, true).unwrap());
        check_vtp(&binary, &m, &ids, "binary");
        let ascii = read_vtp(&vtp(&s, false).unwrap());
        assert_eq!(binary.arrays.len(), ascii.arrays.len());
        for (b, a) in binary.arrays.iter().zip(&ascii.arrays) {
            assert_eq!((&b.section, &b.name, &b.ty), (&a.section, &a.name, &a.ty));
            assert_eq!(b.values, a.values, "{}/{}", b.section, b.name);
        }
    }
}

#[test]
fn tiny_coordinates_use_the_exponent_form() {
    // 1e-7 in `{}` form is 0.0000001; the shorter `1e-7` must be chosen, and parse back exactly
    // (checked by the round-trip tests above).
    let m = cube();
    let ids = cube_global_ids();
    let s = surface("lumen", &m, &ids);
    for text in [vtk_legacy(&s).unwrap(), vtp(&s, false).unwrap(), obj(&s).unwrap(), stl_ascii(&s, false).unwrap()] {
        assert!(text.contains(" 1e-7\n"));
        assert!(!text.contains("0.0000001"));
    }
}

#[test]
fn output_is_deterministic() {
    for (name, m, ids) in cases() {
        let copy = m.clone();
        let a = surface(name, &m, &ids);
        let b = surface(name, &copy, &ids);
        assert_eq!(stl_binary(&a).unwrap(), stl_binary(&b).unwrap());
        for per_face in [false, true] {
            assert_eq!(stl_ascii(&a, per_face).unwrap(), stl_ascii(&b, per_face).unwrap());
        }
        assert_eq!(obj(&a).unwrap(), obj(&b).unwrap());
        assert_eq!(vtk_legacy(&a).unwrap(), vtk_legacy(&b).unwrap());
        for binary in [false, true] {
            assert_eq!(vtp(&a, binary).unwrap(), vtp(&b, binary).unwrap());
        }
        assert_eq!(stl_binary(&a).unwrap(), stl_binary(&a).unwrap());
        assert_eq!(vtp(&a, true).unwrap(), vtp(&a, true).unwrap());
    }
}

/// The complete OBJ and legacy VTK of the tetrahedron, so that any change to the layout shows
/// up in review. The numbers are the shortest round-trip forms of the fixture's f64 values.
#[test]
fn tetrahedron_golden_files() {
    let m = tetrahedron();
    let s = surface("wall", &m, &TET_GLOBAL_IDS);
    let expected_obj = "\
# aneumesh surface wall, units mm
# 4 vertices, 4 triangles, 3 face tags
o wall
v 0.1 1e-7 123.456
v 10.5 0.25 123.456
v 0.3 7.75 124
v 3.3 2.2 130.123456789
g lumen_wall
f 1 2 4
f 2 3 4
g lumen_inlet
f 1 3 2
g lumen_outlet
f 3 1 4
";
    assert_eq!(obj(&s).unwrap(), expected_obj);

    let expected_vtk = "\
# vtk DataFile Version 3.0
aneumesh wall surface, units mm
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 4 double
0.1 1e-7 123.456
10.5 0.25 123.456
0.3 7.75 124
3.3 2.2 130.123456789
CELLS 4 16
3 0 1 3
3 0 2 1
3 1 2 3
3 2 0 3
CELL_TYPES 4
5
5
5
5
CELL_DATA 4
SCALARS ModelFaceID int 1
LOOKUP_TABLE default
1 11 1 12
FIELD FieldData 1
GlobalElementID 1 4 int
1 2 3 4
POINT_DATA 4
SCALARS GlobalNodeID int 1
LOOKUP_TABLE default
7 3 12 5
";
    assert_eq!(vtk_legacy(&s).unwrap(), expected_vtk);
}
