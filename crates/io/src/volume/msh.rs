//! Gmsh MSH 4.1 (FEniCSx, Gmsh itself) and MSH 2.2 (MFEM, OpenFOAM's gmshToFoam), ASCII and
//! binary, following the "MSH file format" chapter of the Gmsh reference manual.
//!
//! Both carry every face tag as a physical surface, physical tag = face id, and every region as
//! a physical volume, physical tag = [`GMSH_VOLUME_OFFSET`] + region id (lumen 1001, wall
//! 1006, ...: never a face id, so clients that name zones by number alone, such as
//! `gmshToFoam`, keep them apart; see [`aneumesh_core::tags`]), each named by [`Names`]. Interface faces (the lumen wall, layer
//! interfaces) are written as surface elements like boundary faces; they lie inside the mesh.

use super::owner::{for_each_match, Anchored, Corners};
use super::{block_starts, check_names, check_structure, corner_count, gmsh_order, Names, VolumeError};
use crate::num::{push_f64, push_int};
use aneumesh_core::{CellKind, FaceKind, VolumeMesh, GMSH_VOLUME_OFFSET};
use glam::DVec3;
use std::collections::BTreeMap;

/// The Gmsh physical volume id of a region id.
fn volume_physical(region: u32) -> u64 {
    GMSH_VOLUME_OFFSET as u64 + region as u64
}

/// Every region's physical id fits `int` and equals no face id.
fn check_physical_ids(m: &VolumeMesh) -> Result<(), VolumeError> {
    let faces = m.face_ids();
    for region in m.region_ids() {
        let physical = volume_physical(region);
        if physical > i32::MAX as u64 || faces.binary_search(&(physical as u32)).is_ok() {
            return Err(VolumeError::GmshPhysicalId { region, physical });
        }
    }
    Ok(())
}

/// Gmsh element type numbers.
fn cell_type(kind: CellKind) -> i32 {
    match kind {
        CellKind::Tet4 => 4,
        CellKind::Tet10 => 11,
        CellKind::Hex8 => 5,
        CellKind::Wedge6 => 6,
    }
}

fn face_type(kind: FaceKind) -> i32 {
    match kind {
        FaceKind::Tri3 => 2,
        FaceKind::Tri6 => 9,
        FaceKind::Quad4 => 3,
    }
}

/// Bytes of an MSH file. The sections' keywords and counts are text in both encodings; the
/// values in between are text separated by spaces, one record per line, or little-endian
/// binary with no separators at all. Writers call the same methods for both, so the two
/// encodings hold the very same values by construction.
struct Out {
    buf: Vec<u8>,
    binary: bool,
    /// Whether the next ASCII value starts a line (and so needs no separating space).
    at_line_start: bool,
}

impl Out {
    fn new(binary: bool, capacity: usize) -> Out {
        Out { buf: Vec::with_capacity(capacity), binary, at_line_start: true }
    }

    /// Text written as is in both encodings (keywords, counts of MSH 2.2, names).
    fn text(&mut self, s: &str) {
        self.buf.extend_from_slice(s.as_bytes());
        self.at_line_start = s.ends_with('\n');
    }

    fn ascii_value(&mut self, write: impl FnOnce(&mut Vec<u8>)) {
        if !self.at_line_start {
            self.buf.push(b' ');
        }
        write(&mut self.buf);
        self.at_line_start = false;
    }

    /// A C `int` (4 bytes).
    fn int(&mut self, v: i32) {
        if self.binary {
            self.buf.extend_from_slice(&v.to_le_bytes());
        } else {
            self.ascii_value(|s| push_int(s, v));
        }
    }

    /// A `size_t`, 8 bytes as the header's data-size field says.
    fn size(&mut self, v: u64) {
        if self.binary {
            self.buf.extend_from_slice(&v.to_le_bytes());
        } else {
            self.ascii_value(|s| push_int(s, v));
        }
    }

    fn real(&mut self, v: f64) {
        if self.binary {
            self.buf.extend_from_slice(&v.to_le_bytes());
        } else {
            self.ascii_value(|s| push_f64(s, v));
        }
    }

    /// Ends a record: a newline in ASCII, nothing in binary.
    fn end_record(&mut self) {
        if !self.binary {
            self.buf.push(b'\n');
            self.at_line_start = true;
        }
    }

    /// Closes a section whose body may be binary. Gmsh puts a newline between binary data and
    /// the closing keyword, and its readers expect one.
    fn end_section(&mut self, keyword: &str) {
        if self.binary {
            self.buf.push(b'\n');
        }
        self.text(keyword);
        self.text("\n");
    }

    /// `$MeshFormat` with the version, file type (0 ASCII, 1 binary) and data size (8, the
    /// size of `size_t` and `double` here); binary files add the `int` 1 by which readers
    /// detect the byte order.
    fn mesh_format(&mut self, version: &str) {
        self.text("$MeshFormat\n");
        self.text(version);
        self.text(if self.binary { " 1 8\n" } else { " 0 8\n" });
        if self.binary {
            self.buf.extend_from_slice(&1i32.to_le_bytes());
            self.text("\n");
        }
        self.text("$EndMeshFormat\n");
    }

    /// `$PhysicalNames`, text in both encodings: dimension, tag and quoted name per line,
    /// surfaces (dimension 2) before volumes (3), as Gmsh orders them.
    fn physical_names(&mut self, m: &VolumeMesh, names: &Names) {
        let regions = m.region_ids();
        let faces = m.face_ids();
        self.text("$PhysicalNames\n");
        let mut s = String::new();
        push_int(&mut s, regions.len() + faces.len());
        s.push('\n');
        for (dim, ids, name_of) in [(2, &faces, names.face), (3, &regions, names.region)] {
            for &id in ids {
                push_int(&mut s, dim);
                s.push(' ');
                push_int(&mut s, if dim == 3 { volume_physical(id) } else { id as u64 });
                s.push_str(" \"");
                s.push_str(&name_of(id));
                s.push_str("\"\n");
            }
        }
        self.text(&s);
        self.text("$EndPhysicalNames\n");
    }
}

/// One element block of MSH 4.1: the cells of one (region, kind) pair or the faces of one
/// (face id, kind) pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Group {
    dim: i32,
    /// The region or face id: entity tag and physical tag.
    tag: u32,
    ty: i32,
}

/// The element blocks ordered by (dimension, id, element type), surfaces first as Gmsh writes
/// its files, each with its element count.
fn groups(m: &VolumeMesh) -> Vec<(Group, usize)> {
    let mut counts: BTreeMap<Group, usize> = BTreeMap::new();
    // Ids come in long runs (a block's cells of one region), so each run is counted first and
    // added to the map once, instead of one map update per element.
    let mut count_runs = |dim: i32, ty: i32, ids: &[u32]| {
        let mut rest = ids;
        while let Some(&id) = rest.first() {
            let run = rest.iter().take_while(|&&x| x == id).count();
            *counts.entry(Group { dim, tag: id, ty }).or_default() += run;
            rest = &rest[run..];
        }
    };
    for b in &m.faces {
        count_runs(2, face_type(b.kind), &b.face_id);
    }
    for b in &m.cells {
        count_runs(3, cell_type(b.kind), &b.region);
    }
    counts.into_iter().collect()
}

/// Calls `f(element tag, nodes in Gmsh order)` for every element of group `g`, in global order.
/// Element tags: cells `1..=c` in global cell order, then faces in global face order.
///
/// Each call scans the blocks of the group's kind; a mesh has a handful of groups per kind, so
/// this costs a few cheap passes instead of a sorted copy of every element.
fn for_each_element(m: &VolumeMesh, g: Group, mut f: impl FnMut(u64, &[u32])) {
    let mut nodes = [0u32; 10];
    if g.dim == 3 {
        for (b, start) in m.cells.iter().zip(block_starts(m)) {
            if cell_type(b.kind) != g.ty {
                continue;
            }
            let perm = gmsh_order(b.kind);
            let k = b.kind.nodes();
            for (i, (c, &id)) in b.conn.chunks_exact(k).zip(&b.region).enumerate() {
                if id == g.tag {
                    for (slot, &p) in nodes.iter_mut().zip(perm) {
                        *slot = c[p];
                    }
                    f((start + i) as u64 + 1, &nodes[..k]);
                }
            }
        }
    } else {
        let mut tag = m.cell_count() as u64;
        for b in &m.faces {
            let matches = face_type(b.kind) == g.ty;
            for (face, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
                tag += 1;
                // Gmsh's triangle, quadratic triangle and quad orders equal ours.
                if matches && id == g.tag {
                    f(tag, face);
                }
            }
        }
    }
}

/// A geometric entity: (dimension, tag).
type Entity = (i32, u32);

/// Gmsh MSH 4.1, ASCII (`binary == false`) or binary.
///
/// * `$PhysicalNames`: `2 <face id> "<name>"` per face tag, `3 <region id> "<name>"` per region.
/// * `$Entities`: the hierarchy of `Topology`: discrete points and curves where the face tags
///   meet (no physical tag), one discrete surface per face id (entity and physical tag = face
///   id) bounded by its curves, one discrete volume per region id (entity tag = region id,
///   physical tag = [`GMSH_VOLUME_OFFSET`] + region id) bounded by its surfaces with
///   orientation signs, each with its bounding box.
/// * `$Nodes`: every node once, node tag = index + 1, classified on its lowest-dimensional
///   entity as Gmsh does: a point, else a curve (the corners and mid-edge nodes of its feature
///   edges), else the surface of the lowest face id among the faces using it, else the volume
///   of the lowest region id among the cells using it (a node nothing uses: the lowest
///   region's volume). The elements of an entity therefore use only nodes of the entity and
///   of its boundary, so Gmsh can extract a region, save it and reuse the mesh without
///   `reclassifyNodes()`. No line or point elements are written.
/// * `$Elements`: one block per (entity, element type): triangles 2, quadratic triangles 9,
///   quads 3, tets 4, quadratic tets 11 (mid-edge nodes in Gmsh's order), hexahedra 5,
///   prisms 6. Element tags are the global cell numbers `1..=c` for cells (equal to
///   `GlobalElementID` and the Abaqus element ids) and `c + 1..` for faces in global face order.
///
/// The binary variant (file type 1, data size 8) writes the same values as little-endian
/// `int`, `size_t` (8 bytes) and `double`, as the manual specifies for 4.1; `$PhysicalNames`
/// stays text in both.
///
/// # Errors
///
/// What the structural checks and the name checks of [`super::validate`] find.
pub fn msh41(m: &VolumeMesh, names: &Names, binary: bool) -> Result<Vec<u8>, VolumeError> {
    check_structure(m)?;
    check_names(m, names)?;
    check_physical_ids(m)?;
    let mut out = Out::new(binary, 256 + 64 * m.nodes.len() + 48 * m.cell_count());
    out.mesh_format("4.1");
    out.physical_names(m, names);
    let t = topology(m);
    entities41(&mut out, m, &t);
    nodes41(&mut out, m, &t);
    elements41(&mut out, m);
    Ok(out.buf)
}

/// The entity hierarchy of an MSH 4.1 file, derived from the tagged faces alone, as Gmsh's
/// own `createTopology` would build it:
///
/// * a *surface* per face id (entity tag = face id);
/// * a *curve* per chain of *feature edges* (entity tags `1..`): a corner edge of the tagged
///   faces is a feature edge unless exactly two faces of one face id share it; its *key* is the
///   set of face ids of the faces sharing it, and a chain runs through nodes where exactly two
///   feature edges of one key meet;
/// * a *point* (entity tags `1..`) at every other node of a feature edge (where three or more
///   feature edges or two keys meet, or a chain ends), and at the lowest node of a closed chain
///   that has none, so that every curve has a begin and an end point;
/// * a *volume* per region id (entity tag = region id).
///
/// Surfaces are bounded by the curves whose key holds their face id, curves by their end
/// points (begin tag positive, end tag negative, as Gmsh writes them; a closed curve has the
/// same point at both ends), volumes by the surfaces of the tagged faces of their cells, with
/// sign +1 where the face normal points out of the region and -1 where it points in.
struct Topology {
    /// Node of each point entity (tag = index + 1).
    points: Vec<u32>,
    /// Each curve entity (tag = index + 1): begin and end point tags and the curve's nodes.
    curves: Vec<Curve>,
    /// Bounding curve tags of each surface, in the order of `m.face_ids()`.
    surface_curves: Vec<Vec<i32>>,
    /// Signed bounding surface tags of each volume, in the order of `m.region_ids()`.
    volume_surfaces: Vec<Vec<i32>>,
    /// The entity each node is classified on.
    node_entity: Vec<Entity>,
}

struct Curve {
    begin: u32,
    end: u32,
    nodes: Vec<u32>,
}

const NO_NODE: u32 = u32::MAX;

/// A corner edge of a tagged face: (lower node, higher node, face id, mid-edge node or
/// `NO_NODE`).
type FaceEdge = (u32, u32, u32, u32);

/// The corner edges of every tagged face, sorted: a counting sort by the lower node, then a
/// sort of each node's few edges (linear time, where one sort of them all is `n log n`).
fn sorted_edges(m: &VolumeMesh) -> Vec<FaceEdge> {
    let mut edges: Vec<FaceEdge> = Vec::with_capacity(3 * m.face_count());
    for b in &m.faces {
        let k = corner_count(b.kind);
        for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            for i in 0..k {
                let (a, c) = (f[i], f[(i + 1) % k]);
                // A Tri6's mid-edge nodes follow its corners, edge i first (Gmsh's order too).
                let mid = if b.kind == FaceKind::Tri6 { f[3 + i] } else { NO_NODE };
                edges.push((a.min(c), a.max(c), id, mid));
            }
        }
    }
    let mut start = vec![0usize; m.nodes.len() + 1];
    for e in &edges {
        start[e.0 as usize + 1] += 1;
    }
    for v in 0..m.nodes.len() {
        start[v + 1] += start[v];
    }
    let mut sorted = vec![(0, 0, 0, 0); edges.len()];
    let mut fill = start.clone();
    for e in edges {
        sorted[fill[e.0 as usize]] = e;
        fill[e.0 as usize] += 1;
    }
    for w in start.windows(2).filter(|w| w[1] - w[0] > 1) {
        sorted[w[0]..w[1]].sort_unstable();
    }
    sorted
}

fn topology(m: &VolumeMesh) -> Topology {
    let n = m.nodes.len();
    let faces = m.face_ids();
    let regions = m.region_ids();

    // Feature edges and their keys.
    let edges = sorted_edges(m);
    let mut keys: BTreeMap<Vec<u32>, u32> = BTreeMap::new();
    // (a, b, mid, key index) of each feature edge, in node order.
    let mut feature: Vec<(u32, u32, u32, u32)> = Vec::new();
    let mut key_ids: Vec<Vec<u32>> = Vec::new();
    let mut rest = &edges[..];
    while let Some(&(a, b, _, mid)) = rest.first() {
        let len = rest.iter().take_while(|e| (e.0, e.1) == (a, b)).count();
        let group = &rest[..len];
        rest = &rest[len..];
        if len == 2 && group[0].2 == group[1].2 {
            continue;
        }
        let mut key: Vec<u32> = group.iter().map(|e| e.2).collect();
        key.dedup(); // sorted by the edge sort
        let next = keys.len() as u32;
        let k = *keys.entry(key.clone()).or_insert_with(|| {
            key_ids.push(key);
            next
        });
        feature.push((a, b, mid, k));
    }

    // Incident feature edges per node (CSR), and the points.
    let mut start = vec![0usize; n + 1];
    for &(a, b, _, _) in &feature {
        start[a as usize + 1] += 1;
        start[b as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut incident = vec![0u32; start[n]];
    for (e, &(a, b, _, _)) in feature.iter().enumerate() {
        for v in [a, b] {
            incident[fill[v as usize]] = e as u32;
            fill[v as usize] += 1;
        }
    }
    let around = |v: u32| &incident[start[v as usize]..start[v as usize + 1]];
    let mut point_of: Vec<u32> = vec![0; n]; // point tag, 0 = none
    let mut points: Vec<u32> = Vec::new();
    for v in 0..n as u32 {
        let inc = around(v);
        if inc.is_empty() {
            continue;
        }
        let key = feature[inc[0] as usize].3;
        if inc.len() != 2 || inc.iter().any(|&e| feature[e as usize].3 != key) {
            points.push(v);
            point_of[v as usize] = points.len() as u32;
        }
    }

    // Curves: chains of feature edges between points.
    let mut curve_of_edge = vec![u32::MAX; feature.len()];
    let mut curves: Vec<Curve> = Vec::new();
    let mut stack: Vec<u32> = Vec::new();
    for first in 0..feature.len() {
        if curve_of_edge[first] != u32::MAX {
            continue;
        }
        let c = curves.len() as u32;
        curve_of_edge[first] = c;
        stack.push(first as u32);
        let mut ends: Vec<u32> = Vec::new();
        let mut nodes: Vec<u32> = Vec::new();
        while let Some(e) = stack.pop() {
            let (a, b, mid, _) = feature[e as usize];
            if mid != NO_NODE {
                nodes.push(mid);
            }
            for v in [a, b] {
                nodes.push(v);
                if point_of[v as usize] != 0 {
                    ends.push(point_of[v as usize]);
                    continue;
                }
                for &x in around(v) {
                    if curve_of_edge[x as usize] == u32::MAX {
                        curve_of_edge[x as usize] = c;
                        stack.push(x);
                    }
                }
            }
        }
        nodes.sort_unstable();
        nodes.dedup();
        let (begin, end) = if ends.is_empty() {
            // A closed chain through no point: its lowest node becomes one.
            let v = nodes.iter().copied().find(|&v| around(v).len() == 2).unwrap_or(nodes[0]);
            points.push(v);
            point_of[v as usize] = points.len() as u32;
            (points.len() as u32, points.len() as u32)
        } else {
            ends.sort_unstable();
            (ends[0], *ends.last().unwrap_or(&ends[0]))
        };
        curves.push(Curve { begin, end, nodes });
    }

    let mut surface_curves: Vec<Vec<i32>> = vec![Vec::new(); faces.len()];
    // Every edge of a curve has the curve's key.
    let mut curve_key = vec![0u32; curves.len()];
    for (e, &c) in curve_of_edge.iter().enumerate() {
        curve_key[c as usize] = feature[e].3;
    }
    for (c, &k) in curve_key.iter().enumerate() {
        for id in &key_ids[k as usize] {
            if let Ok(i) = faces.binary_search(id) {
                surface_curves[i].push(c as i32 + 1);
            }
        }
    }

    // Node classification, lowest dimension first.
    let mut node_entity: Vec<Option<Entity>> = vec![None; n];
    for (p, &v) in points.iter().enumerate() {
        node_entity[v as usize] = Some((0, p as u32 + 1));
    }
    for (c, curve) in curves.iter().enumerate() {
        for &v in &curve.nodes {
            node_entity[v as usize].get_or_insert((1, c as u32 + 1));
        }
    }
    // The lowest (dimension, id) of the faces and cells using each node, packed into a `u64`
    // so that a plain `min` (which the compiler keeps branch-free) picks a face over a cell.
    let pack = |dim: u64, id: u32| dim << 32 | id as u64;
    let mut lowest: Vec<u64> = vec![u64::MAX; n];
    for b in &m.faces {
        for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            for &v in f {
                lowest[v as usize] = lowest[v as usize].min(pack(2, id));
            }
        }
    }
    for b in &m.cells {
        for (c, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.region) {
            for &v in c {
                lowest[v as usize] = lowest[v as usize].min(pack(3, id));
            }
        }
    }
    let lowest = lowest.iter().map(|&x| (x != u64::MAX).then_some(((x >> 32) as i32, x as u32)));
    // check_structure guarantees a cell, hence a region.
    let fallback = (3, regions[0]);
    let node_entity: Vec<Entity> = node_entity.iter().zip(lowest).map(|(e, l)| e.or(l).unwrap_or(fallback)).collect();

    Topology { points, curves, surface_curves, volume_surfaces: volume_surfaces(m, &faces, &regions), node_entity }
}

/// The signed bounding surfaces of each region: every cell face that is a tagged face adds
/// the face id to the cell's region, +1 if the face has the cell's orientation (its normal
/// points out of the cell), -1 if not; the first match decides a sign, in the order of (cell in
/// global order, local face, the face's corners, face id).
fn volume_surfaces(m: &VolumeMesh, faces: &[u32], regions: &[u32]) -> Vec<Vec<i32>> {
    let a = Anchored::new(m);
    // The first match of each (region, face id), by index into both id lists.
    type First = (u32, u8, Corners, i32);
    let mut first: Vec<Option<First>> = vec![None; regions.len() * faces.len()];
    let index = |ids: &[u32], id: u32| ids.binary_search(&id).unwrap_or(0); // every id is listed
    let face_index: Vec<usize> = a.face_ids.iter().map(|&id| index(faces, id)).collect();
    let mut last_region = (u32::MAX, 0);
    for_each_match(m, &a, |x| {
        if last_region.0 != x.region {
            last_region = (x.region, index(regions, x.region));
        }
        let f = x.face as usize;
        let key = (x.cell, x.side, a.corners[f], if x.orient == Some(true) { 1 } else { -1 });
        let slot = &mut first[last_region.1 * faces.len() + face_index[f]];
        if slot.is_none_or(|s| (s.0, s.1, s.2) > (key.0, key.1, key.2)) {
            *slot = Some(key);
        }
    });
    let row = |r: usize| &first[r * faces.len()..(r + 1) * faces.len()];
    (0..regions.len())
        .map(|r| row(r).iter().zip(faces).filter_map(|(s, &id)| s.map(|s| s.3 * id as i32)).collect())
        .collect()
}

/// `$Entities` of MSH 4.1: the points, curves, surfaces and volumes of [`Topology`], each with
/// its bounding box (a point its coordinates), physical tag (surfaces and volumes) and
/// bounding entities.
fn entities41(out: &mut Out, m: &VolumeMesh, t: &Topology) {
    let regions = m.region_ids();
    let faces = m.face_ids();
    let empty = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let mut face_box = vec![empty; faces.len()];
    let mut region_box = vec![empty; regions.len()];
    let grow = |bx: &mut (DVec3, DVec3), nodes: &[u32]| {
        for &v in nodes {
            bx.0 = bx.0.min(m.nodes[v as usize]);
            bx.1 = bx.1.max(m.nodes[v as usize]);
        }
    };
    // The id lists hold every id of the mesh, so the searches find them all.
    for b in &m.faces {
        for (f, id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            if let Ok(i) = faces.binary_search(id) {
                grow(&mut face_box[i], f);
            }
        }
    }
    for b in &m.cells {
        for (c, id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.region) {
            if let Ok(i) = regions.binary_search(id) {
                grow(&mut region_box[i], c);
            }
        }
    }
    out.text("$Entities\n");
    for count in [t.points.len(), t.curves.len(), faces.len(), regions.len()] {
        out.size(count as u64);
    }
    out.end_record();
    for (p, &v) in t.points.iter().enumerate() {
        out.int(p as i32 + 1);
        for x in m.nodes[v as usize].to_array() {
            out.real(x);
        }
        out.size(0); // no physical tag
        out.end_record();
    }
    let write = |out: &mut Out, tag: i32, (lo, hi): (DVec3, DVec3), physical: Option<i32>, bounds: &[i32]| {
        out.int(tag);
        for x in lo.to_array().into_iter().chain(hi.to_array()) {
            out.real(x);
        }
        out.size(physical.is_some() as u64);
        if let Some(p) = physical {
            out.int(p);
        }
        out.size(bounds.len() as u64);
        for &b in bounds {
            out.int(b);
        }
        out.end_record();
    };
    for (c, curve) in t.curves.iter().enumerate() {
        let mut bx = empty;
        grow(&mut bx, &curve.nodes);
        write(out, c as i32 + 1, bx, None, &[curve.begin as i32, -(curve.end as i32)]);
    }
    for (i, &id) in faces.iter().enumerate() {
        write(out, id as i32, face_box[i], Some(id as i32), &t.surface_curves[i]);
    }
    for (i, &id) in regions.iter().enumerate() {
        write(out, id as i32, region_box[i], Some(volume_physical(id) as i32), &t.volume_surfaces[i]);
    }
    out.end_section("$EndEntities");
}

/// The nodes of each entity of `t.node_entity`: (entity, node) pairs sorted by entity
/// (points, curves, surfaces, volumes, as Gmsh orders its blocks), then node. A counting sort
/// by the entity's rank among every entity the topology has, in linear time.
fn classify_nodes(m: &VolumeMesh, t: &Topology) -> Vec<(Entity, u32)> {
    let (faces, regions) = (m.face_ids(), m.region_ids());
    let (p, c) = (t.points.len(), t.curves.len());
    let rank = |(dim, tag): Entity| -> usize {
        let search = |ids: &[u32]| ids.binary_search(&tag).unwrap_or(0); // every id is listed
        match dim {
            0 => tag as usize - 1,
            1 => p + tag as usize - 1,
            2 => p + c + search(&faces),
            _ => p + c + faces.len() + search(&regions),
        }
    };
    let mut start = vec![0usize; p + c + faces.len() + regions.len() + 1];
    let ranks: Vec<usize> = t.node_entity.iter().map(|&e| rank(e)).collect();
    for &r in &ranks {
        start[r + 1] += 1;
    }
    for i in 1..start.len() {
        start[i] += start[i - 1];
    }
    let mut by_entity: Vec<(Entity, u32)> = vec![((0, 0), 0); ranks.len()];
    for (v, (&r, &e)) in ranks.iter().zip(&t.node_entity).enumerate() {
        by_entity[start[r]] = (e, v as u32);
        start[r] += 1;
    }
    by_entity
}

/// `$Nodes` of MSH 4.1: one block per entity of `classify_nodes`, node tags then coordinates.
fn nodes41(out: &mut Out, m: &VolumeMesh, t: &Topology) {
    let by_entity = classify_nodes(m, t);
    let mut blocks: Vec<(Entity, &[(Entity, u32)])> = Vec::new();
    let mut rest = &by_entity[..];
    while let Some(&(e, _)) = rest.first() {
        let len = rest.iter().take_while(|x| x.0 == e).count();
        blocks.push((e, &rest[..len]));
        rest = &rest[len..];
    }
    let n = m.nodes.len() as u64;
    out.text("$Nodes\n");
    out.size(blocks.len() as u64);
    out.size(n);
    out.size(1.min(n));
    out.size(n);
    out.end_record();
    for ((dim, tag), members) in blocks {
        out.int(dim);
        out.int(tag as i32);
        out.int(0); // no parametric coordinates
        out.size(members.len() as u64);
        out.end_record();
        for &(_, v) in members {
            out.size(v as u64 + 1);
            out.end_record();
        }
        for &(_, v) in members {
            for x in m.nodes[v as usize].to_array() {
                out.real(x);
            }
            out.end_record();
        }
    }
    out.end_section("$EndNodes");
}

/// `$Elements` of MSH 4.1: one block per (entity, element type) of `groups`.
fn elements41(out: &mut Out, m: &VolumeMesh) {
    let groups = groups(m);
    let total: usize = groups.iter().map(|g| g.1).sum();
    out.text("$Elements\n");
    out.size(groups.len() as u64);
    out.size(total as u64);
    out.size(1.min(total as u64));
    out.size(total as u64);
    out.end_record();
    for &(g, count) in &groups {
        out.int(g.dim);
        out.int(g.tag as i32);
        out.int(g.ty);
        out.size(count as u64);
        out.end_record();
        for_each_element(m, g, |tag, nodes| {
            out.size(tag);
            for &v in nodes {
                out.size(v as u64 + 1);
            }
            out.end_record();
        });
    }
    out.end_section("$EndElements");
}

/// Gmsh MSH 2.2, ASCII (`binary == false`) or binary, the version MFEM and gmshToFoam read.
///
/// * `$PhysicalNames` as in [`msh41`].
/// * `$Nodes`: node number = index + 1.
/// * `$Elements`: the cells in global cell order (element numbers `1..=c`, equal to
///   `GlobalElementID`), then the faces in global face order (`c + 1..`), each with two tags:
///   the physical tag (face id, or [`GMSH_VOLUME_OFFSET`] + region id for cells) and the
///   elementary tag (the face or region id).
///
/// The binary variant keeps the counts as text and writes each run of consecutive elements of
/// one type as a header (`int` type, count, number of tags: 2) followed by the elements as
/// `int`s (number, physical, elementary, nodes); nodes are an `int` number and three
/// `double`s, all little-endian.
///
/// # Errors
///
/// What the structural checks and the name checks of [`super::validate`] find.
pub fn msh22(m: &VolumeMesh, names: &Names, binary: bool) -> Result<Vec<u8>, VolumeError> {
    check_structure(m)?;
    check_names(m, names)?;
    check_physical_ids(m)?;
    let mut out = Out::new(binary, 256 + 64 * m.nodes.len() + 48 * m.cell_count());
    out.mesh_format("2.2");
    out.physical_names(m, names);

    out.text("$Nodes\n");
    out.text(&format!("{}\n", m.nodes.len()));
    for (i, p) in m.nodes.iter().enumerate() {
        out.int(i as i32 + 1);
        for x in p.to_array() {
            out.real(x);
        }
        out.end_record();
    }
    out.end_section("$EndNodes");

    // Cells in global order, then faces; in binary, each block is one run of one type (a
    // header may announce fewer elements than there are of its type, so consecutive blocks of
    // one kind need not be merged).
    out.text("$Elements\n");
    out.text(&format!("{}\n", m.cell_count() + m.face_count()));
    let mut number = 0i32;
    let runs = m
        .cells
        .iter()
        .map(|b| (true, cell_type(b.kind), b.kind.nodes(), gmsh_order(b.kind), &b.conn, &b.region))
        .chain(m.faces.iter().map(|b| {
            let identity: &[usize] = &[0, 1, 2, 3, 4, 5];
            (false, face_type(b.kind), b.kind.nodes(), identity, &b.conn, &b.face_id)
        }));
    for (is_cell, ty, k, perm, conn, ids) in runs {
        if ids.is_empty() {
            continue;
        }
        if binary {
            out.int(ty);
            out.int(ids.len() as i32);
            out.int(2);
        }
        for (e, &id) in conn.chunks_exact(k).zip(ids) {
            number += 1;
            out.int(number);
            if !binary {
                out.int(ty);
                out.int(2);
            }
            out.int(if is_cell { volume_physical(id) as i32 } else { id as i32 });
            out.int(id as i32);
            for &p in &perm[..k] {
                out.int(e[p] as i32 + 1);
            }
            out.end_record();
        }
    }
    out.end_section("$EndElements");
    Ok(out.buf)
}
