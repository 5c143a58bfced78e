//! Every volume writer, read back with an independent reader written here and compared with
//! the mesh it came from: counts, names, tags, exact coordinates, node orders (checked by
//! geometry, not by repeating the writer's permutation tables) and face owners.

mod common;
#[path = "common/volume_fixtures.rs"]
mod fixtures;

use aneumesh_core::{CellKind, DVec3, FaceKind, VolumeMesh};
use aneumesh_io::default_face_name;
use aneumesh_io::volume::InpHexType;
use aneumesh_io::volume::{
    default_region_name, face_owners, face_vtp, face_vtps, inp, msh22, msh41, validate, vtk_volume, vtu, Names,
    VolumeError,
};
use common::{base64_decode, read_vtp, Values};
use fixtures::*;
use std::collections::BTreeMap;

const NAMES: Names<'static> = Names::STANDARD;

// ---------------------------------------------------------------------------------------------
// Facts about the fixtures, computed the simple way.
// ---------------------------------------------------------------------------------------------

/// Expected `$PhysicalNames`: faces (dimension 2) then regions (3), ascending ids.
fn expected_physical(m: &VolumeMesh) -> Vec<(i32, i32, String)> {
    let mut v = Vec::new();
    for id in m.face_ids() {
        v.push((2, id as i32, default_face_name(id)));
    }
    for id in m.region_ids() {
        v.push((3, 1000 + id as i32, default_region_name(id)));
    }
    v
}

fn pos(m: &VolumeMesh, v: u32) -> DVec3 {
    m.nodes[v as usize]
}

/// Whether the face with `corners` (in its own order) points away from `cell`: the cell is on
/// the face's inner side.
fn points_away_from(m: &VolumeMesh, corners: &[u32], kind: CellKind, cell: &[u32]) -> bool {
    let p: Vec<DVec3> = corners.iter().map(|&v| pos(m, v)).collect();
    let c = centroid(m, &cell[..corners_of(kind)]);
    polygon_normal(&p).dot(centroid(m, corners) - c) > 0.0
}

/// Checks that mid-edge node `4 + k` of a quadratic tet sits on edge `edges[k]`: the fixture
/// shifts every mid-edge node by the same small offset from its edge's midpoint.
fn check_mid_edge_nodes(p: &[DVec3], edges: &[(usize, usize)]) {
    let shift = DVec3::new(1e-3, -2e-3, 5e-4);
    for (k, &(a, b)) in edges.iter().enumerate() {
        let expected = (p[a] + p[b]) * 0.5 + shift;
        assert!((p[4 + k] - expected).length() < 1e-9, "mid-edge node {} is not on edge {a}-{b}", 4 + k);
    }
}

const VTK_TET10_EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)];
/// Gmsh's 10-node tet: edges 0-1, 1-2, 2-0, 3-0, 3-2, 3-1 (its manual's node-ordering figure).
const GMSH_TET10_EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1)];

/// +1 if the wedge's triangle 0-1-2 is counter-clockwise seen from triangle 3-4-5 (Gmsh, and
/// what VTK's code treats as a positive wedge), -1 if clockwise (what the vtkWedge
/// documentation describes; VTK 9.7's cell validator calls that WrongOrientation).
fn wedge_handedness(p: &[DVec3]) -> f64 {
    let bottom = (p[0] + p[1] + p[2]) / 3.0;
    let top = (p[3] + p[4] + p[5]) / 3.0;
    (p[1] - p[0]).cross(p[2] - p[0]).dot(top - bottom).signum()
}

#[test]
fn fixtures_are_valid_and_cover_the_cases() {
    for (name, m) in fixtures() {
        assert_eq!(validate(&m, &NAMES), Ok(()), "{name}");
        let faces = global_faces(&m);
        // Each fixture has an interface (id 1) and at least two boundary tags.
        assert!(faces.iter().any(|f| f.1 == 1), "{name}: no interface");
        assert!(m.face_ids().len() >= 3, "{name}");
        assert_eq!(m.region_ids(), vec![1, 3], "{name}");
        // Boundary plus interface faces: a closed tet box has 12 boundary triangles.
        if name.starts_with("cube") {
            assert_eq!(faces.len(), 12 + 2, "{name}");
        }
    }
    let hw = hex_wedge();
    let wedge = &hw.cells[1].conn;
    let p: Vec<DVec3> = wedge.iter().map(|&v| pos(&hw, v)).collect();
    assert_eq!(wedge_handedness(&p), 1.0, "the fixture wedge must be in Gmsh order");
    let kinds: Vec<FaceKind> = hw.faces.iter().map(|b| b.kind).collect();
    assert!(kinds.contains(&FaceKind::Tri3) && kinds.contains(&FaceKind::Quad4));
}

// ---------------------------------------------------------------------------------------------
// MSH 4.1
// ---------------------------------------------------------------------------------------------

#[derive(Debug, PartialEq)]
struct Entity41 {
    tag: i32,
    bbox: [f64; 6],
    physical: Vec<i32>,
    bounds: Vec<i32>,
}

/// (dim, entity tag, parametric, node tags, coordinates)
type NodeBlock = (i32, i32, i32, Vec<u64>, Vec<[f64; 3]>);
/// (dim, entity tag, element type, [(element tag, node tags)])
type ElementBlock = (i32, i32, i32, Vec<(u64, Vec<u64>)>);
/// (id, nodes) of an element
type Element = (u64, Vec<u64>);

#[derive(Debug, PartialEq)]
struct Msh41 {
    physical: Vec<(i32, i32, String)>,
    /// Points, curves, surfaces, volumes.
    entities: [Vec<Entity41>; 4],
    /// (blocks, nodes, min tag, max tag)
    node_header: [u64; 4],
    node_blocks: Vec<NodeBlock>,
    element_header: [u64; 4],
    element_blocks: Vec<ElementBlock>,
}

/// Nodes per element of a Gmsh element type.
fn gmsh_nodes(ty: i32) -> usize {
    match ty {
        2 => 3,
        3 => 4,
        4 => 4,
        5 => 8,
        6 => 6,
        9 => 6,
        11 => 10,
        _ => panic!("unexpected element type {ty}"),
    }
}

fn parse_physical_names(text: &str) -> Vec<(i32, i32, String)> {
    let mut lines = text.lines();
    let n: usize = lines.next().unwrap().parse().unwrap();
    let v: Vec<(i32, i32, String)> = lines
        .map(|l| {
            let (head, name) = l.split_once(" \"").expect("quoted name");
            let name = name.strip_suffix('"').expect("closing quote");
            let mut w = head.split(' ');
            let dim = w.next().unwrap().parse().unwrap();
            let tag = w.next().unwrap().parse().unwrap();
            assert!(w.next().is_none());
            (dim, tag, name.to_string())
        })
        .collect();
    assert_eq!(v.len(), n);
    v
}

/// The text between `start` and `end` markers, and what follows.
fn section<'a>(s: &'a [u8], start: &str, end: &str) -> (&'a [u8], &'a [u8]) {
    assert!(
        s.starts_with(start.as_bytes()),
        "expected {start:?} at {:?}",
        String::from_utf8_lossy(&s[..s.len().min(40)])
    );
    let body = &s[start.len()..];
    let at = body.windows(end.len()).position(|w| w == end.as_bytes()).unwrap_or_else(|| panic!("no {end:?}"));
    (&body[..at], &body[at + end.len()..])
}

/// A strict ASCII MSH 4.1 reader: every count must match what follows.
fn read_msh41_ascii(bytes: &[u8]) -> Msh41 {
    let (fmt, rest) = section(bytes, "$MeshFormat\n", "$EndMeshFormat\n");
    assert_eq!(fmt, b"4.1 0 8\n");
    let (names, rest) = section(rest, "$PhysicalNames\n", "$EndPhysicalNames\n");
    let physical = parse_physical_names(std::str::from_utf8(names).unwrap());

    let (ent, rest) = section(rest, "$Entities\n", "$EndEntities\n");
    let ent = std::str::from_utf8(ent).unwrap();
    let mut lines = ent.lines();
    let counts: Vec<usize> = lines.next().unwrap().split(' ').map(|x| x.parse().unwrap()).collect();
    assert_eq!(counts.len(), 4);
    let mut entities: [Vec<Entity41>; 4] = Default::default();
    for _ in 0..counts[0] {
        let w: Vec<&str> = lines.next().unwrap().split(' ').collect();
        assert_eq!(w.len(), 5, "a point: tag, x, y, z, no physical tag");
        let xyz = [1, 2, 3].map(|i| w[i].parse::<f64>().unwrap());
        assert_eq!(w[4], "0");
        let bbox = [xyz[0], xyz[1], xyz[2], xyz[0], xyz[1], xyz[2]];
        entities[0].push(Entity41 { tag: w[0].parse().unwrap(), bbox, physical: vec![], bounds: vec![] });
    }
    for dim in 1..4 {
        for _ in 0..counts[dim] {
            let w: Vec<&str> = lines.next().unwrap().split(' ').collect();
            let tag = w[0].parse().unwrap();
            let bbox = [1, 2, 3, 4, 5, 6].map(|i| w[i].parse::<f64>().unwrap());
            let np: usize = w[7].parse().unwrap();
            let physical = w[8..8 + np].iter().map(|x| x.parse().unwrap()).collect();
            let nb: usize = w[8 + np].parse().unwrap();
            let bounds: Vec<i32> = w[9 + np..].iter().map(|x| x.parse().unwrap()).collect();
            assert_eq!(bounds.len(), nb);
            entities[dim].push(Entity41 { tag, bbox, physical, bounds });
        }
    }
    assert!(lines.next().is_none());

    let (nodes, rest) = section(rest, "$Nodes\n", "$EndNodes\n");
    let text = std::str::from_utf8(nodes).unwrap();
    let mut lines = text.lines();
    let ints = |l: &str| -> Vec<u64> { l.split(' ').map(|x| x.parse().unwrap()).collect() };
    let h = ints(lines.next().unwrap());
    let node_header = [h[0], h[1], h[2], h[3]];
    let mut node_blocks = Vec::new();
    for _ in 0..h[0] {
        let b = ints(lines.next().unwrap());
        let k = b[3] as usize;
        let tags = (0..k).map(|_| lines.next().unwrap().parse().unwrap()).collect();
        let xyz = (0..k)
            .map(|_| {
                let w: Vec<f64> = lines.next().unwrap().split(' ').map(|x| x.parse().unwrap()).collect();
                [w[0], w[1], w[2]]
            })
            .collect();
        node_blocks.push((b[0] as i32, b[1] as i32, b[2] as i32, tags, xyz));
    }
    assert!(lines.next().is_none());

    let (elements, rest) = section(rest, "$Elements\n", "$EndElements\n");
    assert!(rest.is_empty(), "nothing after $EndElements");
    let text = std::str::from_utf8(elements).unwrap();
    let mut lines = text.lines();
    let h = ints(lines.next().unwrap());
    let element_header = [h[0], h[1], h[2], h[3]];
    let mut element_blocks = Vec::new();
    for _ in 0..h[0] {
        let b = ints(lines.next().unwrap());
        let ty = b[2] as i32;
        let els = (0..b[3])
            .map(|_| {
                let w = ints(lines.next().unwrap());
                assert_eq!(w.len(), 1 + gmsh_nodes(ty));
                (w[0], w[1..].to_vec())
            })
            .collect();
        element_blocks.push((b[0] as i32, b[1] as i32, ty, els));
    }
    assert!(lines.next().is_none());
    Msh41 { physical, entities, node_header, node_blocks, element_header, element_blocks }
}

/// Little-endian binary reader.
struct Bin<'a> {
    s: &'a [u8],
}

impl<'a> Bin<'a> {
    fn take(&mut self, n: usize) -> &'a [u8] {
        assert!(self.s.len() >= n, "binary data ended early");
        let (a, b) = self.s.split_at(n);
        self.s = b;
        a
    }
    fn expect(&mut self, text: &str) {
        let got = self.take(text.len());
        assert_eq!(String::from_utf8_lossy(got), text, "expected {text:?} in the binary file");
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take(8).try_into().unwrap())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take(8).try_into().unwrap())
    }
    /// Text up to and including `end`.
    fn text_until(&mut self, end: &str) -> &'a str {
        let at = self.s.windows(end.len()).position(|w| w == end.as_bytes()).unwrap();
        let t = std::str::from_utf8(&self.s[..at]).unwrap();
        self.take(at + end.len());
        t
    }
}

fn read_msh41_binary(bytes: &[u8]) -> Msh41 {
    let mut b = Bin { s: bytes };
    b.expect("$MeshFormat\n4.1 1 8\n");
    assert_eq!(b.i32(), 1, "endianness check");
    b.expect("\n$EndMeshFormat\n$PhysicalNames\n");
    let physical = parse_physical_names(b.text_until("$EndPhysicalNames\n"));
    b.expect("$Entities\n");
    let counts = [b.u64(), b.u64(), b.u64(), b.u64()];
    let mut entities: [Vec<Entity41>; 4] = Default::default();
    for _ in 0..counts[0] {
        let tag = b.i32();
        let xyz = [b.f64(), b.f64(), b.f64()];
        assert_eq!(b.u64(), 0, "points carry no physical tag");
        let bbox = [xyz[0], xyz[1], xyz[2], xyz[0], xyz[1], xyz[2]];
        entities[0].push(Entity41 { tag, bbox, physical: vec![], bounds: vec![] });
    }
    for dim in 1..4 {
        for _ in 0..counts[dim] {
            let tag = b.i32();
            let bbox = [(); 6].map(|_| b.f64());
            let np = b.u64();
            let physical = (0..np).map(|_| b.i32()).collect();
            let nb = b.u64();
            let bounds = (0..nb).map(|_| b.i32()).collect();
            entities[dim].push(Entity41 { tag, bbox, physical, bounds });
        }
    }
    b.expect("\n$EndEntities\n$Nodes\n");
    let node_header = [b.u64(), b.u64(), b.u64(), b.u64()];
    let mut node_blocks = Vec::new();
    for _ in 0..node_header[0] {
        let (dim, tag, param) = (b.i32(), b.i32(), b.i32());
        let k = b.u64();
        let tags = (0..k).map(|_| b.u64()).collect();
        let xyz = (0..k).map(|_| [b.f64(), b.f64(), b.f64()]).collect();
        node_blocks.push((dim, tag, param, tags, xyz));
    }
    b.expect("\n$EndNodes\n$Elements\n");
    let element_header = [b.u64(), b.u64(), b.u64(), b.u64()];
    let mut element_blocks = Vec::new();
    for _ in 0..element_header[0] {
        let (dim, tag, ty) = (b.i32(), b.i32(), b.i32());
        let k = b.u64();
        let els = (0..k)
            .map(|_| {
                let t = b.u64();
                (t, (0..gmsh_nodes(ty)).map(|_| b.u64()).collect())
            })
            .collect();
        element_blocks.push((dim, tag, ty, els));
    }
    b.expect("\n$EndElements\n");
    assert!(b.s.is_empty());
    Msh41 { physical, entities, node_header, node_blocks, element_header, element_blocks }
}

fn gmsh_cell_type(kind: CellKind) -> i32 {
    match kind {
        CellKind::Tet4 => 4,
        CellKind::Tet10 => 11,
        CellKind::Hex8 => 5,
        CellKind::Wedge6 => 6,
    }
}

fn gmsh_face_type(kind: FaceKind) -> i32 {
    match kind {
        FaceKind::Tri3 => 2,
        FaceKind::Tri6 => 9,
        FaceKind::Quad4 => 3,
    }
}

/// Gmsh node order back to ours, derived from the element's geometry rather than from a
/// permutation table: the mid-edge nodes of a quadratic tet are reordered to VTK's edges, and
/// the check that they sit on those edges is the test.
fn gmsh_to_ours(m: &VolumeMesh, kind: CellKind, nodes: &[u32]) -> Vec<u32> {
    let p: Vec<DVec3> = nodes.iter().map(|&v| pos(m, v)).collect();
    match kind {
        CellKind::Tet10 => {
            check_mid_edge_nodes(&p, &GMSH_TET10_EDGES);
            // VTK edge k is Gmsh edge gmsh_of[k] (the same node pair, maybe reversed).
            let mut out = nodes[..4].to_vec();
            for &(a, b) in &VTK_TET10_EDGES {
                let k = GMSH_TET10_EDGES.iter().position(|&(c, d)| (c, d) == (a, b) || (d, c) == (a, b)).unwrap();
                out.push(nodes[4 + k]);
            }
            out
        }
        CellKind::Wedge6 => {
            assert_eq!(wedge_handedness(&p), 1.0, "Gmsh prisms are counter-clockwise");
            nodes.to_vec()
        }
        _ => nodes.to_vec(),
    }
}

/// Checks a parsed MSH 4.1 file against the mesh it was written from.
fn check_msh41(m: &VolumeMesh, f: &Msh41) {
    assert_eq!(f.physical, expected_physical(m));
    // One surface entity per face id, one volume per region id, each with its physical tag.
    for (dim, ids) in [(2, m.face_ids()), (3, m.region_ids())] {
        let tags: Vec<i32> = f.entities[dim].iter().map(|e| e.tag).collect();
        assert_eq!(tags, ids.iter().map(|&i| i as i32).collect::<Vec<_>>());
        for e in &f.entities[dim] {
            assert_eq!(e.physical, vec![if dim == 3 { 1000 + e.tag } else { e.tag }]);
            assert!(e.bbox[0] <= e.bbox[3] && e.bbox[1] <= e.bbox[4] && e.bbox[2] <= e.bbox[5]);
        }
    }

    // Points and curves are numbered 1.., carry no physical tag; curves have a begin point
    // (positive) and an end point (negative).
    for dim in 0..2 {
        for (i, e) in f.entities[dim].iter().enumerate() {
            assert_eq!(e.tag, i as i32 + 1);
            assert!(e.physical.is_empty());
            if dim == 1 {
                assert_eq!(e.bounds.len(), 2, "curve {}: {:?}", e.tag, e.bounds);
                assert!(e.bounds[0] > 0 && e.bounds[1] < 0);
                assert!(e.bounds.iter().all(|b| f.entities[0].iter().any(|p| p.tag == b.abs())));
            }
        }
    }
    for e in &f.entities[2] {
        assert!(e.bounds.iter().all(|&b| b > 0 && f.entities[1].iter().any(|c| c.tag == b)));
    }
    for e in &f.entities[3] {
        assert!(!e.bounds.is_empty());
        assert!(e.bounds.iter().all(|b| f.entities[2].iter().any(|s| s.tag == b.abs())));
    }
    // The closure of each entity: the entity and everything below it.
    let closure = |dim: usize, tag: i32| -> Vec<(i32, i32)> {
        let mut out = vec![(dim as i32, tag)];
        let mut i = 0;
        while i < out.len() {
            let (d, t) = out[i];
            if d > 0 {
                let e = f.entities[d as usize].iter().find(|e| e.tag == t).unwrap();
                for b in &e.bounds {
                    if !out.contains(&(d - 1, b.abs())) {
                        out.push((d - 1, b.abs()));
                    }
                }
            }
            i += 1;
        }
        out
    };
    let mut node_entity = vec![(0, 0); m.nodes.len()];
    for (dim, tag, _, tags, _) in &f.node_blocks {
        for &t in tags {
            node_entity[t as usize - 1] = (*dim, *tag);
        }
    }
    for (dim, tag, _, els) in &f.element_blocks {
        let cl = closure(*dim as usize, *tag);
        for (t, nodes) in els {
            for &v in nodes {
                let e = node_entity[v as usize - 1];
                assert!(cl.contains(&e), "element {t} of ({dim}, {tag}) uses node {v} of {e:?}, outside {cl:?}");
            }
        }
    }

    // Every node exactly once, exact coordinates, in a block of an existing entity.
    let n = m.nodes.len() as u64;
    assert_eq!(f.node_header, [f.node_blocks.len() as u64, n, 1, n]);
    let mut seen = vec![false; m.nodes.len()];
    for (dim, tag, param, tags, xyz) in &f.node_blocks {
        assert_eq!(*param, 0);
        assert!(f.entities[*dim as usize].iter().any(|e| e.tag == *tag));
        assert_eq!(tags.len(), xyz.len());
        for (&t, p) in tags.iter().zip(xyz) {
            assert!(!seen[t as usize - 1], "node {t} written twice");
            seen[t as usize - 1] = true;
            assert_eq!(*p, pos(m, t as u32 - 1).to_array(), "node {t}");
        }
    }
    assert!(seen.iter().all(|&s| s), "some node is missing");

    // Elements: cells carry their global number, faces follow; blocks per (entity, type).
    let cells = global_cells(m);
    let faces = global_faces(m);
    let total = (cells.len() + faces.len()) as u64;
    assert_eq!(f.element_header, [f.element_blocks.len() as u64, total, 1, total]);
    let mut found = vec![false; total as usize];
    let mut keys = Vec::new();
    for (dim, tag, ty, els) in &f.element_blocks {
        keys.push((*dim, *tag, *ty));
        for (t, nodes) in els {
            let i = *t as usize - 1;
            assert!(!found[i], "element tag {t} twice");
            found[i] = true;
            let nodes: Vec<u32> = nodes.iter().map(|&v| v as u32 - 1).collect();
            if *dim == 3 {
                let (kind, region, conn) = &cells[i];
                assert_eq!((*tag, *ty), (*region as i32, gmsh_cell_type(*kind)));
                assert_eq!(&gmsh_to_ours(m, *kind, &nodes), conn, "cell {i}");
            } else {
                assert_eq!(*dim, 2);
                let (kind, id, conn) = &faces[i - cells.len()];
                assert_eq!((*tag, *ty), (*id as i32, gmsh_face_type(*kind)));
                assert_eq!(&nodes, conn);
            }
        }
    }
    assert!(found.iter().all(|&x| x));
    let mut sorted_keys = keys.clone();
    sorted_keys.sort();
    sorted_keys.dedup();
    assert_eq!(keys, sorted_keys, "one block per (entity, type), in order");
}

#[test]
fn msh41_ascii_reads_back() {
    for (name, m) in fixtures() {
        let bytes = msh41(&m, &NAMES, false).unwrap();
        let f = read_msh41_ascii(&bytes);
        check_msh41(&m, &f);
        // Counts per element type, spelled out once for the tet fixture.
        if name == "cube_tets" {
            let count = |ty| -> usize { f.element_blocks.iter().filter(|b| b.2 == ty).map(|b| b.3.len()).sum() };
            assert_eq!((count(4), count(2)), (6, 14));
            assert_eq!(
                f.physical,
                vec![
                    (2, 1, "lumen_wall".to_string()),
                    (2, 5, "outer_wall".to_string()),
                    (2, 11, "lumen_inlet".to_string()),
                    (3, 1001, "lumen".to_string()),
                    (3, 1003, "intima".to_string()),
                ]
            );
        }
    }
}

#[test]
fn msh41_binary_decodes_to_the_ascii_content() {
    for (name, m) in fixtures() {
        let ascii = read_msh41_ascii(&msh41(&m, &NAMES, false).unwrap());
        let binary = read_msh41_binary(&msh41(&m, &NAMES, true).unwrap());
        assert_eq!(binary, ascii, "{name}");
    }
}

#[test]
fn msh41_classifies_each_node_on_its_lowest_entity() {
    for (name, m) in fixtures() {
        let f = read_msh41_ascii(&msh41(&m, &NAMES, false).unwrap());
        let cells = global_cells(&m);
        let faces = global_faces(&m);
        assert!(!f.entities[0].is_empty() && !f.entities[1].is_empty(), "{name}: points and curves");
        for (dim, tag, _, tags, _) in &f.node_blocks {
            for &t in tags {
                let v = t as u32 - 1;
                let on_face = faces.iter().filter(|x| x.2.contains(&v)).map(|x| x.1).min();
                match (*dim, on_face) {
                    // A node of no tagged face lies in the lowest region using it.
                    (3, None) => {
                        let lowest = cells.iter().filter(|c| c.2.contains(&v)).map(|c| c.1).min().unwrap();
                        assert_eq!(*tag as u32, lowest, "{name}: node {t}");
                    }
                    (3, Some(_)) => panic!("{name}: node {t} of a tagged face on a volume"),
                    (2, Some(id)) => assert_eq!(*tag as u32, id, "{name}: node {t}"),
                    (0 | 1, Some(_)) => {}
                    _ => panic!("{name}: node {t} on ({dim}, {tag})"),
                }
            }
        }
        // Each volume is bounded by the face ids of its cells' faces, with +1 where it owns
        // them: the interface (1) is oriented out of region 1 and into region 3.
        let vol = |r: i32| f.entities[3].iter().find(|e| e.tag == r).unwrap().bounds.clone();
        assert!(vol(1).contains(&1) && vol(3).contains(&-1), "{name}: {:?} {:?}", vol(1), vol(3));
    }
}

// ---------------------------------------------------------------------------------------------
// MSH 2.2
// ---------------------------------------------------------------------------------------------

#[derive(Debug, PartialEq)]
struct Msh22 {
    physical: Vec<(i32, i32, String)>,
    nodes: Vec<(i32, [f64; 3])>,
    /// (number, type, tags, nodes)
    elements: Vec<(i32, i32, Vec<i32>, Vec<i32>)>,
}

fn read_msh22_ascii(bytes: &[u8]) -> Msh22 {
    let (fmt, rest) = section(bytes, "$MeshFormat\n", "$EndMeshFormat\n");
    assert_eq!(fmt, b"2.2 0 8\n");
    let (names, rest) = section(rest, "$PhysicalNames\n", "$EndPhysicalNames\n");
    let physical = parse_physical_names(std::str::from_utf8(names).unwrap());
    let (nodes, rest) = section(rest, "$Nodes\n", "$EndNodes\n");
    let mut lines = std::str::from_utf8(nodes).unwrap().lines();
    let n: usize = lines.next().unwrap().parse().unwrap();
    let nodes: Vec<(i32, [f64; 3])> = lines
        .map(|l| {
            let w: Vec<&str> = l.split(' ').collect();
            assert_eq!(w.len(), 4);
            (w[0].parse().unwrap(), [1, 2, 3].map(|i| w[i].parse().unwrap()))
        })
        .collect();
    assert_eq!(nodes.len(), n);
    let (els, rest) = section(rest, "$Elements\n", "$EndElements\n");
    assert!(rest.is_empty());
    let mut lines = std::str::from_utf8(els).unwrap().lines();
    let n: usize = lines.next().unwrap().parse().unwrap();
    let elements: Vec<(i32, i32, Vec<i32>, Vec<i32>)> = lines
        .map(|l| {
            let w: Vec<i32> = l.split(' ').map(|x| x.parse().unwrap()).collect();
            let nt = w[2] as usize;
            let tags = w[3..3 + nt].to_vec();
            let nodes = w[3 + nt..].to_vec();
            assert_eq!(nodes.len(), gmsh_nodes(w[1]));
            (w[0], w[1], tags, nodes)
        })
        .collect();
    assert_eq!(elements.len(), n);
    Msh22 { physical, nodes, elements }
}

fn read_msh22_binary(bytes: &[u8]) -> Msh22 {
    let mut b = Bin { s: bytes };
    b.expect("$MeshFormat\n2.2 1 8\n");
    assert_eq!(b.i32(), 1);
    b.expect("\n$EndMeshFormat\n$PhysicalNames\n");
    let physical = parse_physical_names(b.text_until("$EndPhysicalNames\n"));
    b.expect("$Nodes\n");
    let n: usize = b.text_until("\n").parse().unwrap();
    let nodes = (0..n).map(|_| (b.i32(), [b.f64(), b.f64(), b.f64()])).collect();
    b.expect("\n$EndNodes\n$Elements\n");
    let n: usize = b.text_until("\n").parse().unwrap();
    let mut elements = Vec::new();
    while elements.len() < n {
        let (ty, count, nt) = (b.i32(), b.i32(), b.i32());
        assert!(count > 0);
        for _ in 0..count {
            let id = b.i32();
            let tags = (0..nt).map(|_| b.i32()).collect();
            let nodes = (0..gmsh_nodes(ty)).map(|_| b.i32()).collect();
            elements.push((id, ty, tags, nodes));
        }
    }
    assert_eq!(elements.len(), n, "headers announce more elements than counted");
    b.expect("\n$EndElements\n");
    assert!(b.s.is_empty());
    Msh22 { physical, nodes, elements }
}

fn check_msh22(m: &VolumeMesh, f: &Msh22) {
    assert_eq!(f.physical, expected_physical(m));
    assert_eq!(f.nodes.len(), m.nodes.len());
    for (i, (id, p)) in f.nodes.iter().enumerate() {
        assert_eq!(*id as usize, i + 1);
        assert_eq!(*p, m.nodes[i].to_array());
    }
    let cells = global_cells(m);
    let faces = global_faces(m);
    assert_eq!(f.elements.len(), cells.len() + faces.len());
    for (i, (id, ty, tags, nodes)) in f.elements.iter().enumerate() {
        assert_eq!(*id as usize, i + 1, "elements numbered in file order");
        let nodes: Vec<u32> = nodes.iter().map(|&v| v as u32 - 1).collect();
        if i < cells.len() {
            let (kind, region, conn) = &cells[i];
            assert_eq!(*ty, gmsh_cell_type(*kind));
            assert_eq!(*tags, vec![1000 + *region as i32, *region as i32], "physical and elementary tag");
            assert_eq!(&gmsh_to_ours(m, *kind, &nodes), conn);
        } else {
            let (kind, fid, conn) = &faces[i - cells.len()];
            assert_eq!(*ty, gmsh_face_type(*kind));
            assert_eq!(*tags, vec![*fid as i32; 2]);
            assert_eq!(&nodes, conn);
        }
    }
}

#[test]
fn msh22_ascii_and_binary_read_back() {
    for (name, m) in fixtures() {
        let ascii = read_msh22_ascii(&msh22(&m, &NAMES, false).unwrap());
        check_msh22(&m, &ascii);
        let binary = read_msh22_binary(&msh22(&m, &NAMES, true).unwrap());
        assert_eq!(binary, ascii, "{name}");
    }
}

// ---------------------------------------------------------------------------------------------
// VTU
// ---------------------------------------------------------------------------------------------

#[derive(Debug, PartialEq)]
enum Arr {
    F64(Vec<f64>),
    I64(Vec<i64>),
    I32(Vec<i32>),
    U8(Vec<u8>),
}

struct Vtu {
    piece: BTreeMap<String, String>,
    /// (section, name) -> (type, components, values)
    arrays: BTreeMap<(String, String), (String, usize, Arr)>,
}

fn xml_attrs(s: &str) -> BTreeMap<String, String> {
    let mut map = BTreeMap::new();
    let mut rest = s;
    while let Some(eq) = rest.find("=\"") {
        let key = rest[..eq].trim().to_string();
        let after = &rest[eq + 2..];
        let end = after.find('"').unwrap();
        map.insert(key, after[..end].to_string());
        rest = &after[end + 1..];
    }
    map
}

/// Reads a VTU: checks the element nesting and decodes every `DataArray` (ASCII, or base64
/// with a `UInt64` byte-count header), `UInt8` included.
fn read_vtu(text: &str) -> Vtu {
    assert!(text.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""));
    let mut stack: Vec<String> = Vec::new();
    let mut piece = BTreeMap::new();
    let mut arrays = BTreeMap::new();
    let mut pos = 0;
    while let Some(open) = text[pos..].find('<') {
        let start = pos + open;
        let end = start + text[start..].find('>').unwrap();
        let inner = &text[start + 1..end];
        pos = end + 1;
        if inner.starts_with('?') {
            continue;
        }
        if let Some(name) = inner.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name));
            continue;
        }
        let (name, rest) = inner.split_once(' ').unwrap_or((inner, ""));
        let a = xml_attrs(rest);
        if name == "Piece" {
            piece = a.clone();
        }
        if name == "DataArray" {
            let body_end = pos + text[pos..].find("</DataArray>").unwrap();
            let body = &text[pos..body_end];
            let ty = a["type"].clone();
            let values = match a["format"].as_str() {
                "ascii" => {
                    let w = body.split_whitespace();
                    match ty.as_str() {
                        "Float64" => Arr::F64(w.map(|x| x.parse().unwrap()).collect()),
                        "Int64" => Arr::I64(w.map(|x| x.parse().unwrap()).collect()),
                        "Int32" => Arr::I32(w.map(|x| x.parse().unwrap()).collect()),
                        "UInt8" => Arr::U8(w.map(|x| x.parse().unwrap()).collect()),
                        _ => panic!("type {ty}"),
                    }
                }
                "binary" => {
                    let bytes = base64_decode(body.trim());
                    let len = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
                    let d = &bytes[8..];
                    assert_eq!(len, d.len());
                    match ty.as_str() {
                        "Float64" => {
                            Arr::F64(d.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect())
                        }
                        "Int64" => {
                            Arr::I64(d.chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect())
                        }
                        "Int32" => {
                            Arr::I32(d.chunks_exact(4).map(|c| i32::from_le_bytes(c.try_into().unwrap())).collect())
                        }
                        "UInt8" => Arr::U8(d.to_vec()),
                        _ => panic!("type {ty}"),
                    }
                }
                f => panic!("format {f}"),
            };
            let comps = a.get("NumberOfComponents").map_or(1, |c| c.parse().unwrap());
            let key = (stack.last().unwrap().clone(), a["Name"].clone());
            assert!(arrays.insert(key, (ty, comps, values)).is_none());
        }
        if !rest.ends_with('/') {
            stack.push(name.to_string());
        }
    }
    assert!(stack.is_empty());
    Vtu { piece, arrays }
}

/// VTK's node order back to ours, checked by geometry.
fn vtk_to_ours(m: &VolumeMesh, kind: CellKind, nodes: &[u32]) -> Vec<u32> {
    let p: Vec<DVec3> = nodes.iter().map(|&v| pos(m, v)).collect();
    match kind {
        CellKind::Tet10 => {
            check_mid_edge_nodes(&p, &VTK_TET10_EDGES);
            nodes.to_vec()
        }
        CellKind::Wedge6 => {
            assert_eq!(wedge_handedness(&p), 1.0, "VTK's positive wedge is counter-clockwise");
            nodes.to_vec()
        }
        _ => nodes.to_vec(),
    }
}

fn vtk_cell_type(kind: CellKind) -> u8 {
    match kind {
        CellKind::Tet4 => 10,
        CellKind::Tet10 => 24,
        CellKind::Hex8 => 12,
        CellKind::Wedge6 => 13,
    }
}

/// Checks cell arrays (from a VTU or a legacy file) against the mesh.
fn check_cells(
    m: &VolumeMesh,
    points: &[f64],
    cells_nodes: &[Vec<i64>],
    types: &[u8],
    region: &[i32],
    gid: &[i32],
    nid: &[i32],
) {
    let flat: Vec<f64> = m.nodes.iter().flat_map(|p| p.to_array()).collect();
    assert_eq!(points, flat.as_slice());
    let cells = global_cells(m);
    assert_eq!(cells_nodes.len(), cells.len());
    for (i, (kind, r, conn)) in cells.iter().enumerate() {
        assert_eq!(types[i], vtk_cell_type(*kind));
        assert_eq!(region[i], *r as i32);
        assert_eq!(gid[i], i as i32 + 1);
        let nodes: Vec<u32> = cells_nodes[i].iter().map(|&v| v as u32).collect();
        assert_eq!(&vtk_to_ours(m, *kind, &nodes), conn, "cell {i}");
    }
    assert_eq!(nid, (1..=m.nodes.len() as i32).collect::<Vec<_>>().as_slice());
}

fn check_vtu(m: &VolumeMesh, v: &Vtu) {
    assert_eq!(v.piece["NumberOfPoints"], m.nodes.len().to_string());
    assert_eq!(v.piece["NumberOfCells"], m.cell_count().to_string());
    let get = |s: &str, n: &str| &v.arrays[&(s.to_string(), n.to_string())];
    let (ty, comps, Arr::F64(points)) = get("Points", "Points") else { panic!("Points must be Float64") };
    assert_eq!((ty.as_str(), *comps), ("Float64", 3));
    let Arr::I64(conn) = &get("Cells", "connectivity").2 else { panic!("connectivity must be Int64") };
    let Arr::I64(offsets) = &get("Cells", "offsets").2 else { panic!("offsets must be Int64") };
    let Arr::U8(types) = &get("Cells", "types").2 else { panic!("types must be UInt8") };
    let Arr::I32(region) = &get("CellData", "ModelRegionID").2 else { panic!("ModelRegionID must be Int32") };
    let Arr::I32(gid) = &get("CellData", "GlobalElementID").2 else { panic!("GlobalElementID must be Int32") };
    let Arr::I32(nid) = &get("PointData", "GlobalNodeID").2 else { panic!("GlobalNodeID must be Int32") };
    let mut start = 0;
    let cells: Vec<Vec<i64>> = offsets
        .iter()
        .map(|&end| {
            let c = conn[start..end as usize].to_vec();
            start = end as usize;
            c
        })
        .collect();
    assert_eq!(start, conn.len());
    check_cells(m, points, &cells, types, region, gid, nid);
    assert_eq!(v.arrays.len(), 7, "no arrays beyond the documented ones");
}

#[test]
fn vtu_ascii_and_binary_read_back() {
    for (name, m) in fixtures() {
        let ascii = read_vtu(&vtu(&m, false).unwrap());
        let binary = read_vtu(&vtu(&m, true).unwrap());
        check_vtu(&m, &ascii);
        check_vtu(&m, &binary);
        for (k, a) in &ascii.arrays {
            assert_eq!(&binary.arrays[k].2, &a.2, "{name} {k:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Face VTPs
// ---------------------------------------------------------------------------------------------

#[test]
fn face_vtps_point_to_the_owner_cell() {
    for (name, m) in fixtures() {
        let cells = global_cells(&m);
        let faces = global_faces(&m);
        let all = face_vtps(&m, false).unwrap();
        assert_eq!(all.iter().map(|f| f.0).collect::<Vec<_>>(), m.face_ids());
        for (id, text) in all {
            assert_eq!(text, face_vtp(&m, id, false).unwrap());
            let ascii = read_vtp(&text);
            let binary = read_vtp(&face_vtp(&m, id, true).unwrap());
            for (a, b) in ascii.arrays.iter().zip(&binary.arrays) {
                assert_eq!((&a.name, &a.values), (&b.name, &b.values));
            }
            let mine: Vec<&(FaceKind, u32, Vec<u32>)> = faces.iter().filter(|f| f.1 == id).collect();
            let Values::I32(gnid) = &ascii.array("PointData", "GlobalNodeID").values else { panic!() };
            let Values::F64(points) = &ascii.array("Points", "Points").values else { panic!() };
            let Values::I64(conn) = &ascii.array("Polys", "connectivity").values else { panic!() };
            let Values::I64(offsets) = &ascii.array("Polys", "offsets").values else { panic!() };
            let Values::I32(mfid) = &ascii.array("CellData", "ModelFaceID").values else { panic!() };
            let Values::I32(geid) = &ascii.array("CellData", "GlobalElementID").values else { panic!() };
            assert_eq!(ascii.piece_attrs["NumberOfPolys"], mine.len().to_string());
            assert_eq!(ascii.piece_attrs["NumberOfPoints"], gnid.len().to_string());
            // Points are the volume nodes their GlobalNodeID names, ascending and unique.
            assert!(gnid.windows(2).all(|w| w[0] < w[1]));
            for (i, &g) in gnid.iter().enumerate() {
                assert_eq!(points[3 * i..3 * i + 3], pos(&m, g as u32 - 1).to_array());
            }
            assert_eq!(mfid, &vec![id as i32; mine.len()]);
            let mut start = 0;
            for (k, (kind, _, nodes)) in mine.iter().enumerate() {
                let end = offsets[k] as usize;
                let corners: Vec<u32> = conn[start..end].iter().map(|&l| gnid[l as usize] as u32 - 1).collect();
                start = end;
                // Polygons keep the face's corners and their order (Tri6 -> its 3 corners).
                assert_eq!(corners, face_corners(*kind, nodes), "{name} face {id}/{k}");
                let (ckind, region, cnodes) = &cells[geid[k] as usize - 1];
                assert!(
                    corners.iter().all(|v| cnodes.contains(v)),
                    "{name}: GlobalElementID {} does not contain face {k} of {id}",
                    geid[k]
                );
                assert!(
                    points_away_from(&m, &corners, *ckind, cnodes),
                    "{name}: the owner of face {k} of {id} is on the wrong side"
                );
                if id == 1 {
                    assert_eq!(*region, 1, "an interface's owner is in the inner region");
                }
            }
        }
    }
}

#[test]
fn face_vtp_of_an_absent_id_is_empty_but_valid() {
    let m = cube_tets();
    let v = read_vtp(&face_vtp(&m, 99, false).unwrap());
    assert_eq!(v.piece_attrs["NumberOfPoints"], "0");
    assert_eq!(v.piece_attrs["NumberOfPolys"], "0");
}

#[test]
fn owners_match_the_face_order_of_the_mesh() {
    let m = hex_wedge();
    let owners = face_owners(&m).unwrap();
    let faces = global_faces(&m);
    let cells = global_cells(&m);
    assert_eq!(owners.len(), faces.len());
    for (o, (kind, id, nodes)) in owners.iter().zip(&faces) {
        let (ckind, region, cnodes) = &cells[o.cell as usize];
        // The side is Abaqus' face number: its node set is the face's corners.
        let set: Vec<u32> = abaqus_faces(*ckind)[o.side as usize].iter().map(|&i| cnodes[i - 1]).collect();
        assert_eq!(sorted(set), sorted(face_corners(*kind, nodes)));
        if *id == 1 {
            assert_eq!((*ckind, *region), (CellKind::Hex8, 1));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Abaqus INP
// ---------------------------------------------------------------------------------------------

struct Inp {
    heading: Vec<String>,
    nodes: Vec<(u64, [f64; 3])>,
    /// (TYPE, ELSET, [(id, nodes)])
    elements: Vec<(String, String, Vec<Element>)>,
    /// (NAME, [(element id, face number)])
    surfaces: Vec<(String, Vec<(u64, usize)>)>,
    /// (ELSET, [element id])
    elsets: Vec<(String, Vec<u64>)>,
    /// (NSET, [node id])
    nsets: Vec<(String, Vec<u64>)>,
}

fn keyword_params(line: &str) -> (String, BTreeMap<String, String>) {
    let mut parts = line.split(',').map(str::trim);
    let kw = parts.next().unwrap().to_ascii_uppercase();
    let params = parts
        .map(|p| {
            let (k, v) = p.split_once('=').expect("KEY=VALUE");
            (k.trim().to_ascii_uppercase(), v.trim().to_string())
        })
        .collect();
    (kw, params)
}

fn read_inp(text: &str) -> Inp {
    let mut inp =
        Inp { heading: vec![], nodes: vec![], elements: vec![], surfaces: vec![], elsets: vec![], nsets: vec![] };
    let mut current = String::new();
    for line in text.lines() {
        assert!(line.len() <= 256, "Abaqus lines are at most 256 characters");
        assert!(!line.trim().is_empty(), "no blank lines");
        if line.starts_with('*') {
            let (kw, p) = keyword_params(line);
            match kw.as_str() {
                "*HEADING" | "*NODE" => assert!(p.is_empty()),
                "*ELEMENT" => {
                    assert_eq!(p.len(), 1, "element blocks carry only TYPE; sets are explicit");
                    inp.elements.push((p["TYPE"].clone(), String::new(), vec![]));
                }
                "*ELSET" => {
                    assert_eq!(p.len(), 1);
                    inp.elsets.push((p["ELSET"].clone(), vec![]));
                }
                "*NSET" => {
                    assert_eq!(p.len(), 1);
                    inp.nsets.push((p["NSET"].clone(), vec![]));
                }
                "*SURFACE" => {
                    assert_eq!(p["TYPE"], "ELEMENT");
                    inp.surfaces.push((p["NAME"].clone(), vec![]));
                }
                _ => panic!("unexpected keyword {kw}"),
            }
            current = kw;
            continue;
        }
        let w: Vec<&str> = line.split(',').map(str::trim).collect();
        match current.as_str() {
            "*HEADING" => inp.heading.push(line.to_string()),
            "*NODE" => {
                assert_eq!(w.len(), 4);
                assert!(w[1..].iter().all(|x| x.len() <= 20), "CalculiX reads 20 characters per real: {line}");
                inp.nodes.push((w[0].parse().unwrap(), [1, 2, 3].map(|i| w[i].parse().unwrap())));
            }
            "*ELEMENT" => {
                assert!(w.len() <= 16, "at most 16 entries per data line");
                let ids: Vec<u64> = w.iter().map(|x| x.parse().unwrap()).collect();
                inp.elements.last_mut().unwrap().2.push((ids[0], ids[1..].to_vec()));
            }
            "*ELSET" => {
                assert!(w.len() <= 16, "at most 16 entries per data line");
                let ids = w.iter().map(|x| x.parse::<u64>().unwrap());
                inp.elsets.last_mut().unwrap().1.extend(ids);
            }
            "*NSET" => {
                assert!(w.len() <= 16, "at most 16 entries per data line");
                let ids = w.iter().map(|x| x.parse::<u64>().unwrap());
                inp.nsets.last_mut().unwrap().1.extend(ids);
            }
            "*SURFACE" => {
                assert_eq!(w.len(), 2);
                let side = w[1].strip_prefix('S').expect("S<n>").parse().unwrap();
                inp.surfaces.last_mut().unwrap().1.push((w[0].parse().unwrap(), side));
            }
            _ => panic!("data line before any keyword"),
        }
    }
    // Name every element block after the set its elements are in (each block is of one region).
    let set_of = |id: u64| inp.elsets.iter().find(|(_, ids)| ids.contains(&id)).map(|(n, _)| n.clone());
    let names: Vec<String> =
        inp.elements.iter().map(|(_, _, els)| els.first().and_then(|e| set_of(e.0)).unwrap_or_default()).collect();
    for ((_, elset, els), name) in inp.elements.iter_mut().zip(names) {
        for e in els.iter() {
            assert_eq!(set_of(e.0).as_deref(), Some(name.as_str()), "a block mixes sets");
        }
        *elset = name;
    }
    let listed: usize = inp.elsets.iter().map(|(_, ids)| ids.len()).sum();
    assert_eq!(listed, inp.elements.iter().map(|e| e.2.len()).sum::<usize>(), "every element in exactly one set");
    inp
}

fn abaqus_type(kind: CellKind) -> &'static str {
    match kind {
        CellKind::Tet4 => "C3D4",
        CellKind::Tet10 => "C3D10",
        CellKind::Hex8 => "C3D8I", // the default InpHexType
        CellKind::Wedge6 => "C3D6",
    }
}

#[test]
fn inp_reads_back_with_correct_surfaces() {
    for (name, m) in fixtures() {
        let f = read_inp(&inp(&m, &NAMES, InpHexType::default()).unwrap());
        assert_eq!(f.heading.len(), 1);
        assert!(f.heading[0].contains("mm"));
        assert_eq!(f.nodes.len(), m.nodes.len());
        for (i, (id, p)) in f.nodes.iter().enumerate() {
            assert_eq!((*id as usize, *p), (i + 1, m.nodes[i].to_array()));
        }

        // Elements: global ids, our node order (Abaqus' orders equal ours), ELSET = region.
        let cells = global_cells(&m);
        let mut seen = vec![false; cells.len()];
        let mut blocks = Vec::new();
        for (ty, elset, els) in &f.elements {
            blocks.push((elset.clone(), ty.clone()));
            for (id, nodes) in els {
                let i = *id as usize - 1;
                assert!(!seen[i]);
                seen[i] = true;
                let (kind, region, conn) = &cells[i];
                assert_eq!(ty, abaqus_type(*kind));
                assert_eq!(elset, &default_region_name(*region));
                let nodes: Vec<u32> = nodes.iter().map(|&v| v as u32 - 1).collect();
                assert_eq!(&nodes, conn);
                let p: Vec<DVec3> = nodes.iter().map(|&v| pos(&m, v)).collect();
                match kind {
                    // C3D10: mid-edge nodes 1-2, 2-3, 3-1, 1-4, 2-4, 3-4 (Abaqus' manual).
                    CellKind::Tet10 => check_mid_edge_nodes(&p, &[(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]),
                    // C3D6: the isoparametric wedge of Abaqus' manual, face 1-2-3 at r = -1
                    // counter-clockwise seen from 4-5-6.
                    CellKind::Wedge6 => assert_eq!(wedge_handedness(&p), 1.0),
                    _ => {}
                }
            }
        }
        assert!(seen.iter().all(|&s| s));
        if name == "hex_wedge" {
            let b: Vec<(&str, &str)> = blocks.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
            assert_eq!(b, [("lumen", "C3D8I"), ("intima", "C3D6")]);
        }
        if name == "cube_tets" {
            let sizes: Vec<usize> = f.elements.iter().map(|e| e.2.len()).collect();
            assert_eq!(sizes, [3, 3]);
        }

        // Node sets: one per face id, ascending, named as the tag: the nodes of its faces.
        let faces = global_faces(&m);
        let ids = m.face_ids();
        assert_eq!(f.nsets.len(), ids.len());
        for ((sname, nodes), id) in f.nsets.iter().zip(&ids) {
            assert_eq!(sname, &default_face_name(*id));
            let mut want: Vec<u64> =
                faces.iter().filter(|x| x.1 == *id).flat_map(|x| x.2.iter().map(|&v| v as u64 + 1)).collect();
            want.sort_unstable();
            want.dedup();
            assert_eq!(nodes, &want, "{name}: NSET {sname}");
        }

        // Surfaces: one per face id, ascending; line k is the k-th face of that id, named by
        // an element and an Abaqus face number whose node set is the face's corners, on the
        // side the face normal points away from.
        let region_names: Vec<String> = m.region_ids().into_iter().map(default_region_name).collect();
        let (own, by_side): (Vec<_>, Vec<_>) =
            f.surfaces.iter().partition(|(n, _)| ids.iter().any(|&id| default_face_name(id) == *n));
        assert_eq!(own.len(), ids.len());
        // Side surfaces `<tag>_<region>` of interfaces: each face of the tag on that region's
        // element, its normal pointing out of that element.
        let mut interfaces = 0;
        for (sname, lines) in &by_side {
            let (id, region) = ids
                .iter()
                .find_map(|&id| {
                    let rest = sname.strip_prefix(&format!("{}_", default_face_name(id)))?;
                    let r = m.region_ids().into_iter().find(|&r| default_region_name(r) == rest)?;
                    Some((id, r))
                })
                .unwrap_or_else(|| panic!("{name}: surface {sname} is neither a tag nor <tag>_<region>"));
            assert!(region_names.contains(&default_region_name(region)));
            let mine: Vec<_> = faces.iter().filter(|x| x.1 == id).collect();
            assert_eq!(lines.len(), mine.len(), "{name}: {sname} covers the interface");
            for ((el, side), (kind, _, nodes)) in lines.iter().zip(mine) {
                let (ckind, r, cnodes) = &cells[*el as usize - 1];
                assert_eq!(*r, region, "{name}: {sname} on another region's element");
                let table = abaqus_faces(*ckind);
                let set: Vec<u32> = table[side - 1].iter().map(|&i| cnodes[i - 1]).collect();
                let corners = face_corners(*kind, nodes);
                assert_eq!(sorted(set.clone()), sorted(corners.clone()), "{name}: {el}, S{side}");
                // Abaqus lists its faces with the normal into the element: reversed, outward.
                let mut outward: Vec<u32> = set.clone();
                outward.reverse();
                assert!(points_away_from(&m, &outward, *ckind, cnodes), "{name}: {sname} {el} S{side}");
            }
            interfaces += 1;
        }
        if name == "cube_tets" || name == "hex_wedge" {
            assert!(interfaces >= 2, "{name}: an interface has a surface per side");
        }
        for ((sname, lines), id) in own.iter().zip(&ids) {
            assert_eq!(sname, &default_face_name(*id));
            let mine: Vec<_> = faces.iter().filter(|x| x.1 == *id).collect();
            assert_eq!(lines.len(), mine.len());
            for ((el, side), (kind, _, nodes)) in lines.iter().zip(mine) {
                let (ckind, region, cnodes) = &cells[*el as usize - 1];
                let table = abaqus_faces(*ckind);
                assert!((1..=table.len()).contains(side), "S{side} on {ckind:?}");
                let set: Vec<u32> = table[side - 1].iter().map(|&i| cnodes[i - 1]).collect();
                let corners = face_corners(*kind, nodes);
                assert_eq!(sorted(set), sorted(corners.clone()), "{name}: {el}, S{side}");
                assert!(points_away_from(&m, &corners, *ckind, cnodes));
                if *id == 1 {
                    assert_eq!(*region, 1);
                }
            }
        }
    }
}

#[test]
fn inp_hex_type_names_the_hexahedra_only() {
    use aneumesh_core::Named;
    let m = hex_wedge();
    for (name, hex) in InpHexType::NAMES {
        let text = inp(&m, &NAMES, *hex).unwrap();
        let types: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("*ELEMENT, TYPE=")).collect();
        assert_eq!(types, [*name, "C3D6"]);
        // Nothing else changes: C3D8I and C3D8R share C3D8's nodes and faces.
        let c3d8 = inp(&m, &NAMES, InpHexType::C3d8).unwrap();
        assert_eq!(text.replace(&format!("TYPE={name}\n"), "TYPE=C3D8\n"), c3d8);
    }
    assert_eq!(InpHexType::default().name(), "C3D8I");
}

#[test]
fn writers_refuse_a_face_that_is_not_on_the_mesh() {
    let mut m = cube_tets();
    // Corners 0, 3 and 5 of the box: no tet has all three.
    m.faces[0].conn[..3].copy_from_slice(&[0, 3, 5]);
    for e in [inp(&m, &NAMES, InpHexType::default()).err(), face_vtp(&m, 1, false).err(), face_vtps(&m, true).err()] {
        let e = e.expect("refused");
        assert!(matches!(e, VolumeError::FaceNotOnCell { .. }));
        assert!(e.to_string().contains("is not a face of any cell"), "{e}");
    }
}

#[test]
fn msh_refuses_names_readers_would_split() {
    let spaced: &dyn Fn(u32) -> String = &|id| format!("face {id}");
    let names = Names { region: &default_region_name, face: spaced };
    for e in [
        msh41(&cube_tets(), &names, false).err(),
        msh22(&cube_tets(), &names, true).err(),
        inp(&cube_tets(), &names, InpHexType::default()).err(),
    ] {
        assert!(e.expect("refused").to_string().contains("names must be 1 to 80"));
    }
}

#[test]
fn every_volume_writer_refuses_a_broken_mesh() {
    let mut m = cube_tets();
    m.cells[0].conn.pop();
    let structural = |e: Option<VolumeError>| assert!(matches!(e, Some(VolumeError::CellConnLength { .. })), "{e:?}");
    for binary in [false, true] {
        structural(msh41(&m, &NAMES, binary).err());
        structural(msh22(&m, &NAMES, binary).err());
        structural(vtu(&m, binary).err());
        structural(vtk_volume(&m, binary).err());
        structural(face_vtp(&m, 1, binary).err());
        structural(face_vtps(&m, binary).err());
    }
    structural(inp(&m, &NAMES, InpHexType::default()).err());
    let mut m = cube_tets();
    m.nodes[0].x = f64::NAN;
    assert_eq!(vtu(&m, false).err(), Some(VolumeError::NonFinite { node: 0 }));
    m.cells.clear();
    assert_eq!(msh41(&m, &NAMES, false).err(), Some(VolumeError::NonFinite { node: 0 }));
    let mut m = cube_tets();
    m.cells.clear();
    assert_eq!(msh22(&m, &NAMES, false).err(), Some(VolumeError::NoCells));
}

// ---------------------------------------------------------------------------------------------
// Legacy VTK
// ---------------------------------------------------------------------------------------------

#[derive(Debug, PartialEq)]
struct LegacyGrid {
    points: Vec<f64>,
    cells: Vec<Vec<i64>>,
    types: Vec<u8>,
    region: Vec<i32>,
    gid: Vec<i32>,
    nid: Vec<i32>,
}

/// Reads a legacy UNSTRUCTURED_GRID, ASCII or BINARY (big-endian values after each keyword
/// line, then a newline).
fn read_vtk_grid(bytes: &[u8]) -> LegacyGrid {
    struct Cur<'a> {
        s: &'a [u8],
        binary: bool,
    }
    impl Cur<'_> {
        fn line(&mut self) -> String {
            let at = self.s.iter().position(|&c| c == b'\n').unwrap();
            let l = std::str::from_utf8(&self.s[..at]).unwrap().to_string();
            self.s = &self.s[at + 1..];
            l
        }
        fn token(&mut self) -> String {
            while self.s[0].is_ascii_whitespace() {
                self.s = &self.s[1..];
            }
            let end = self.s.iter().position(|c| c.is_ascii_whitespace()).unwrap_or(self.s.len());
            let t = std::str::from_utf8(&self.s[..end]).unwrap().to_string();
            self.s = &self.s[end..];
            t
        }
        /// The rest of the current text line, which must be empty, in ASCII mode.
        fn end_ascii_block(&mut self) {
            assert_eq!(self.s[0], b'\n', "values must end their line");
            self.s = &self.s[1..];
        }
        fn f64s(&mut self, n: usize) -> Vec<f64> {
            let v = if self.binary {
                let v = self.s[..8 * n].chunks_exact(8).map(|c| f64::from_be_bytes(c.try_into().unwrap())).collect();
                self.s = &self.s[8 * n..];
                assert_eq!(self.line(), "", "binary block ends with a newline");
                v
            } else {
                let v = (0..n).map(|_| self.token().parse().unwrap()).collect();
                self.end_ascii_block();
                v
            };
            v
        }
        fn i32s(&mut self, n: usize) -> Vec<i32> {
            if self.binary {
                let v = self.s[..4 * n].chunks_exact(4).map(|c| i32::from_be_bytes(c.try_into().unwrap())).collect();
                self.s = &self.s[4 * n..];
                assert_eq!(self.line(), "", "binary block ends with a newline");
                v
            } else {
                let v = (0..n).map(|_| self.token().parse().unwrap()).collect();
                self.end_ascii_block();
                v
            }
        }
    }
    let mut c = Cur { s: bytes, binary: false };
    assert_eq!(c.line(), "# vtk DataFile Version 3.0");
    assert!(c.line().contains("mm"));
    c.binary = match c.line().as_str() {
        "ASCII" => false,
        "BINARY" => true,
        other => panic!("{other}"),
    };
    assert_eq!(c.line(), "DATASET UNSTRUCTURED_GRID");
    let w = c.line();
    let n: usize = w.strip_prefix("POINTS ").unwrap().strip_suffix(" double").unwrap().parse().unwrap();
    let points = c.f64s(3 * n);
    let w = c.line();
    let w: Vec<&str> = w.split(' ').collect();
    assert_eq!(w[0], "CELLS");
    let (nc, size): (usize, usize) = (w[1].parse().unwrap(), w[2].parse().unwrap());
    let flat = c.i32s(size);
    let mut cells = Vec::new();
    let mut i = 0;
    while i < flat.len() {
        let k = flat[i] as usize;
        cells.push(flat[i + 1..i + 1 + k].iter().map(|&v| v as i64).collect());
        i += 1 + k;
    }
    assert_eq!(cells.len(), nc);
    assert_eq!(c.line(), format!("CELL_TYPES {nc}"));
    let types = c.i32s(nc).into_iter().map(|t| t as u8).collect();
    assert_eq!(c.line(), format!("CELL_DATA {nc}"));
    assert_eq!(c.line(), "SCALARS ModelRegionID int 1");
    assert_eq!(c.line(), "LOOKUP_TABLE default");
    let region = c.i32s(nc);
    assert_eq!(c.line(), "FIELD FieldData 1");
    assert_eq!(c.line(), format!("GlobalElementID 1 {nc} int"));
    let gid = c.i32s(nc);
    assert_eq!(c.line(), format!("POINT_DATA {n}"));
    assert_eq!(c.line(), "SCALARS GlobalNodeID int 1");
    assert_eq!(c.line(), "LOOKUP_TABLE default");
    let nid = c.i32s(n);
    assert!(c.s.is_empty());
    LegacyGrid { points, cells, types, region, gid, nid }
}

#[test]
fn legacy_vtk_ascii_and_binary_read_back() {
    for (name, m) in fixtures() {
        let ascii = read_vtk_grid(&vtk_volume(&m, false).unwrap());
        let g = &ascii;
        check_cells(&m, &g.points, &g.cells, &g.types, &g.region, &g.gid, &g.nid);
        let binary = read_vtk_grid(&vtk_volume(&m, true).unwrap());
        assert_eq!(binary, ascii, "{name}");
    }
}

// ---------------------------------------------------------------------------------------------
// Determinism and scale
// ---------------------------------------------------------------------------------------------

#[test]
fn every_writer_is_deterministic() {
    // Each fixture built twice (separate allocations, same content) gives the same bytes.
    for ((_, m), (_, m2)) in fixtures().into_iter().zip(fixtures()) {
        for binary in [false, true] {
            assert_eq!(msh41(&m, &NAMES, binary).unwrap(), msh41(&m2, &NAMES, binary).unwrap());
            assert_eq!(msh22(&m, &NAMES, binary).unwrap(), msh22(&m2, &NAMES, binary).unwrap());
            assert_eq!(vtu(&m, binary).unwrap(), vtu(&m2, binary).unwrap());
            assert_eq!(vtk_volume(&m, binary).unwrap(), vtk_volume(&m2, binary).unwrap());
            assert_eq!(face_vtps(&m, binary).unwrap(), face_vtps(&m2, binary).unwrap());
        }
        assert_eq!(inp(&m, &NAMES, InpHexType::default()).unwrap(), inp(&m2, &NAMES, InpHexType::default()).unwrap());
    }
    // A pinned ASCII MSH 4.1 header: a format change must be deliberate.
    let text = String::from_utf8(msh41(&cube_tets(), &NAMES, false).unwrap()).unwrap();
    assert!(text.starts_with("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n5\n2 1 \"lumen_wall\"\n"));
    // Two points, four curves, three surfaces, two volumes; region 3 lies behind the interface.
    assert!(text.contains("$Entities\n2 4 3 2\n"));
    assert!(text.contains(" 1 1003 3 -1 5 11\n$EndEntities\n"));
}

/// A grid of 6-tet cubes, big enough that a quadratic owner search would show, checked
/// against brute force on a sample.
#[test]
fn owners_on_a_larger_mesh() {
    let n = 8u32;
    let idx = |i: u32, j: u32, k: u32| i + (n + 1) * (j + (n + 1) * k);
    let mut m = VolumeMesh::default();
    for k in 0..=n {
        for j in 0..=n {
            for i in 0..=n {
                m.nodes.push(DVec3::new(i as f64, j as f64, k as f64 * 0.5));
            }
        }
    }
    let mut conn = Vec::new();
    let mut region = Vec::new();
    let perms: [[u32; 3]; 6] = [[2, 1, 4], [1, 2, 4], [1, 4, 2], [4, 1, 2], [2, 4, 1], [4, 2, 1]];
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let corner = |b: u32| idx(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
                for p in perms {
                    let mut t = [corner(0), corner(p[0]), corner(p[0] | p[1]), corner(7)];
                    let q = t.map(|v| m.nodes[v as usize]);
                    if (q[1] - q[0]).cross(q[2] - q[0]).dot(q[3] - q[0]) < 0.0 {
                        t.swap(1, 2);
                    }
                    conn.extend(t);
                    region.push(if i < n / 2 { 1 } else { 3 });
                }
            }
        }
    }
    m.cells.push(aneumesh_core::CellBlock { kind: CellKind::Tet4, conn, region });
    tag_faces(&mut m, 1, 1, &|c| if c.z == 0.0 { 11 } else { 5 });
    let owners = face_owners(&m).unwrap();
    let faces = global_faces(&m);
    let cells = global_cells(&m);
    assert_eq!(owners.len(), faces.len());
    assert!(faces.len() > 700);
    for (fi, (o, (kind, id, nodes))) in owners.iter().zip(&faces).enumerate().step_by(7) {
        let corners = face_corners(*kind, nodes);
        // Brute force: the lowest-numbered cell containing the corners on the inner side.
        let expected = cells
            .iter()
            .position(|(ck, _, cn)| corners.iter().all(|v| cn.contains(v)) && points_away_from(&m, &corners, *ck, cn))
            .unwrap();
        assert_eq!(o.cell as usize, expected, "face {fi} (id {id})");
    }
}

/// The sides the mesh check finds give the very files the writers make on their own, and the
/// sides of another mesh are refused, not indexed out of range.
#[test]
fn shared_sides_give_the_same_files() {
    use aneumesh_io::volume::{face_vtps_with, inp_with, msh41_with, validate_sides};
    for m in [cube_tets(), hex_wedge(), cube_tet10(), hex_wedge_and_a_crossed_hex()] {
        let sides = validate_sides(&m, &NAMES).unwrap();
        assert_eq!(sides.owners().collect::<Vec<_>>(), face_owners(&m).unwrap());
        for binary in [false, true] {
            assert_eq!(msh41_with(&m, &NAMES, binary, &sides).unwrap(), msh41(&m, &NAMES, binary).unwrap());
        }
        for hex in [InpHexType::C3d8i, InpHexType::C3d8] {
            assert_eq!(inp_with(&m, &NAMES, hex, &sides).unwrap(), inp(&m, &NAMES, hex).unwrap());
        }
        for binary in [false, true] {
            assert_eq!(face_vtps_with(&m, &sides, binary).unwrap(), face_vtps(&m, binary).unwrap());
        }
    }
    // The same mesh less one tagged face: one side too few.
    let m = cube_tets();
    let mut fewer = m.clone();
    let last = fewer.faces.last_mut().unwrap();
    last.conn.truncate(last.conn.len() - last.kind.nodes());
    last.face_id.pop();
    let other = validate_sides(&fewer, &NAMES).unwrap();
    assert!(matches!(inp_with(&m, &NAMES, InpHexType::C3d8i, &other), Err(VolumeError::OwnerCount { .. })));
    assert!(matches!(face_vtps_with(&m, &other, false), Err(VolumeError::OwnerCount { .. })));
    assert!(matches!(msh41_with(&m, &NAMES, false, &other), Err(VolumeError::OwnerCount { .. })));
}

/// [`hex_wedge`] and a hexahedron (region 4) beyond its x = 0 face (face 11) whose local face
/// there has the face's corners in a crossed order: a match the sides leave out, but which
/// gives region 4 its bounding surface 11 in MSH 4.1.
fn hex_wedge_and_a_crossed_hex() -> VolumeMesh {
    let mut m = hex_wedge();
    let b = m.faces.iter().find(|b| b.face_id.contains(&11)).unwrap();
    let i = b.face_id.iter().position(|&id| id == 11).unwrap();
    let f = b.conn[4 * i..4 * i + 4].to_vec();
    let n = m.nodes.len() as u32;
    for &v in &f {
        m.nodes.push(m.nodes[v as usize] - DVec3::new(1.0, 0.0, 0.0));
    }
    // Local face 0 of a hexahedron is (0, 3, 2, 1): here f0, f3, f1, f2, neither the face's
    // cyclic order nor its reverse.
    let hex = [f[0], f[2], f[1], f[3], n, n + 1, n + 2, n + 3];
    m.cells.push(aneumesh_core::CellBlock { kind: CellKind::Hex8, conn: hex.to_vec(), region: vec![4] });
    m
}
