//! Gmsh MSH 4.1 (FEniCSx, Gmsh itself) and MSH 2.2 (MFEM, OpenFOAM's gmshToFoam), ASCII and
//! binary, following the "MSH file format" chapter of the Gmsh reference manual.
//!
//! Both carry every face tag as a physical surface, physical tag = face id, and every region as
//! a physical volume, physical tag = [`GMSH_VOLUME_OFFSET`] + region id (lumen 1001, wall
//! 1006, ...: never a face id, so clients that name zones by number alone, such as
//! `gmshToFoam`, keep them apart; see [`aneumesh_core::tags`]), each named by [`Names`]. Interface faces (the lumen wall, layer
//! interfaces) are written as surface elements like boundary faces; they lie inside the mesh.

use super::owner::{for_each_match, Anchored, Corners, Sides, NONE};
use super::{block_starts, check_names, check_structure, corner_count, gmsh_order, FaceSides, Names, VolumeError};
use crate::num::{push_f64, push_int};
use aneumesh_core::{CellKind, FaceKind, VolumeMesh, GMSH_VOLUME_OFFSET};
use glam::DVec3;
use std::collections::BTreeMap;

/// The Gmsh physical volume id of a region id.
fn volume_physical(region: u32) -> u64 {
    GMSH_VOLUME_OFFSET as u64 + region as u64
}

/// Every region's physical id fits `int` and equals no face id.
fn check_physical_ids(faces: &[u32], regions: &[u32]) -> Result<(), VolumeError> {
    for &region in regions {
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
///
/// Values are laid out in a [`Chunk`] on the stack and reach the file a chunk at a time: one
/// copy of kilobytes instead of a `memcpy` call per value (from `itoa`'s buffer to the file),
/// which took a fifth of the time of MSH 4.1.
struct Out {
    buf: Vec<u8>,
    chunk: Chunk,
    /// The text of node tag `v + 1` at `v` (see [`Out::node_tags`]), empty if not made.
    node_text: Vec<u64>,
    binary: bool,
    /// Whether the next ASCII value starts a line (and so needs no separating space).
    at_line_start: bool,
}

/// Bytes of a [`Chunk`].
const CHUNK: usize = 16384;
/// Room one value may take in a chunk: a separator and 20 digits, a sign, a `double`'s at
/// most 24 characters ([`push_f64`]), 8 binary bytes (and the 8 bytes
/// [`Chunk::decimal`] stores whatever the digits), or a newline.
const VALUE_ROOM: usize = 32;

/// The file's next bytes, not yet appended to it.
struct Chunk {
    bytes: [u8; CHUNK],
    len: usize,
}

impl crate::num::Sink for Chunk {
    fn put(&mut self, s: &str) {
        self.bytes[self.len..self.len + s.len()].copy_from_slice(s.as_bytes());
        self.len += s.len();
    }
}

impl Chunk {
    #[inline]
    fn byte(&mut self, b: u8) {
        self.bytes[self.len] = b;
        self.len += 1;
    }

    #[inline]
    fn le_bytes<const N: usize>(&mut self, b: [u8; N]) {
        self.bytes[self.len..self.len + N].copy_from_slice(&b);
        self.len += N;
    }

    /// `v` in decimal, the bytes of `{}` (and of `itoa`). Inlined into the loops over values,
    /// where the chunk's length then stays in a register.
    #[inline(always)]
    fn decimal(&mut self, v: u64) {
        match u32::try_from(v) {
            // Every node and element tag of a mesh of up to 100 million of them: the eight
            // digits stored at once, the leading zeros then dropped.
            Ok(short) if short < 100_000_000 => self.word(digits_word(short)),
            _ => self.long_decimal(v),
        }
    }

    /// The digits of a [`digits_word`]: its bytes up to the last nonzero one (a digit's
    /// highest bit is bit 5 of its byte, so the bits used round up to the bytes used).
    #[inline(always)]
    fn word(&mut self, word: u64) {
        let len = (64 - word.leading_zeros() as usize).div_ceil(8);
        self.le_bytes(word.to_le_bytes());
        self.len -= 8 - len;
    }

    #[cold]
    #[inline(never)]
    fn long_decimal(&mut self, v: u64) {
        push_int(self, v);
    }
}

/// The decimal digits of `v < 10^8` as the ASCII bytes of a little-endian `u64`, first digit
/// in the lowest byte, the bytes above the last digit zero.
#[inline(always)]
fn digits_word(v: u32) -> u64 {
    let len = (v | 1).ilog10() as usize + 1;
    eight_digits(v) >> (8 * (8 - len))
}

/// The eight decimal digits of `v < 10^8`, leading zeros included, as the ASCII bytes of a
/// little-endian `u64` (the first digit in the lowest byte). Integer arithmetic on lanes of
/// one word (SWAR): the word is split into two lanes of four digits, each into two of two
/// digits, each into its tens and ones. The constants divide exactly in the lanes' ranges
/// (`x * 10486 >> 20 = x / 100` for `x < 10^4`, `x * 103 >> 10 = x / 10` for `x < 100`), and
/// no lane's product reaches the next lane; the tests compare with `itoa`.
fn eight_digits(v: u32) -> u64 {
    let v = u64::from(v);
    let four = (v / 10_000) | (v % 10_000) << 32;
    let hundreds = ((four * 10_486) >> 20) & (0x7f << 32 | 0x7f);
    let two = (four - 100 * hundreds) << 16 | hundreds;
    let tens = ((two * 103) >> 10) & (0xf << 48 | 0xf << 32 | 0xf << 16 | 0xf);
    ((two - 10 * tens) << 8 | tens) + 0x3030_3030_3030_3030
}

impl Out {
    fn new(binary: bool, capacity: usize) -> Out {
        let chunk = Chunk { bytes: [0; CHUNK], len: 0 };
        Out { buf: Vec::with_capacity(capacity), chunk, node_text: Vec::new(), binary, at_line_start: true }
    }

    /// In ASCII, makes the text of the node tags `1..=n` once (when they have at most eight
    /// digits): the element records print each node tag several times, and reading a word is
    /// cheaper than making its digits again.
    fn node_tags(&mut self, n: usize) {
        if !self.binary && n < 100_000_000 {
            self.node_text = (1..=n as u32).map(digits_word).collect();
        }
    }

    /// Appends the chunk to the file.
    fn flush(&mut self) {
        self.buf.extend_from_slice(&self.chunk.bytes[..self.chunk.len]);
        self.chunk.len = 0;
    }

    /// Room for `values` more values in the chunk (at most `CHUNK / VALUE_ROOM`).
    #[inline]
    fn room(&mut self, values: usize) -> &mut Chunk {
        if self.chunk.len + values * VALUE_ROOM > CHUNK {
            self.flush();
        }
        &mut self.chunk
    }

    /// The file's bytes.
    fn finish(mut self) -> Vec<u8> {
        self.flush();
        self.buf
    }

    /// Text written as is in both encodings (keywords, counts of MSH 2.2, names).
    fn text(&mut self, s: &str) {
        self.flush();
        self.buf.extend_from_slice(s.as_bytes());
        self.at_line_start = s.ends_with('\n');
    }

    /// The separator an ASCII value needs, and room for the value.
    #[inline]
    fn ascii_value(&mut self) -> &mut Chunk {
        let first = std::mem::replace(&mut self.at_line_start, false);
        let chunk = self.room(1);
        if !first {
            chunk.byte(b' ');
        }
        chunk
    }

    /// A C `int` (4 bytes).
    #[inline]
    fn int(&mut self, v: i32) {
        if self.binary {
            self.room(1).le_bytes(v.to_le_bytes());
        } else {
            let chunk = self.ascii_value();
            if v < 0 {
                chunk.byte(b'-');
            }
            chunk.decimal(u64::from(v.unsigned_abs()));
        }
    }

    /// A `size_t`, 8 bytes as the header's data-size field says.
    #[inline]
    fn size(&mut self, v: u64) {
        if self.binary {
            self.room(1).le_bytes(v.to_le_bytes());
        } else {
            self.ascii_value().decimal(v);
        }
    }

    #[inline]
    fn real(&mut self, v: f64) {
        if self.binary {
            self.room(1).le_bytes(v.to_le_bytes());
        } else {
            push_f64(self.ascii_value(), v);
        }
    }

    /// A record of `size_t`s: `first`, then each of `nodes` plus one (node tags), as
    /// [`Out::size`] each and [`Out::end_record`] would write them, with one test of the
    /// chunk's room for the whole record (at most 10 nodes).
    #[inline(always)]
    fn tags_record(&mut self, first: u64, nodes: &[u32]) {
        let binary = self.binary;
        let at_line_start = std::mem::replace(&mut self.at_line_start, true);
        let chunk = self.room(nodes.len() + 2);
        if binary {
            chunk.le_bytes(first.to_le_bytes());
            for &v in nodes {
                chunk.le_bytes((u64::from(v) + 1).to_le_bytes());
            }
            return;
        }
        if !at_line_start {
            chunk.byte(b' ');
        }
        chunk.decimal(first);
        let (chunk, text) = (&mut self.chunk, &self.node_text);
        for &v in nodes {
            chunk.byte(b' ');
            match text.get(v as usize) {
                Some(&word) => chunk.word(word),
                None => chunk.decimal(u64::from(v) + 1),
            }
        }
        chunk.byte(b'\n');
    }

    /// Ends a record: a newline in ASCII, nothing in binary.
    #[inline]
    fn end_record(&mut self) {
        if !self.binary {
            self.room(1).byte(b'\n');
            self.at_line_start = true;
        }
    }

    /// Closes a section whose body may be binary. Gmsh puts a newline between binary data and
    /// the closing keyword, and its readers expect one.
    fn end_section(&mut self, keyword: &str) {
        if self.binary {
            self.text("\n");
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
            self.room(1).le_bytes(1i32.to_le_bytes());
            self.text("\n");
        }
        self.text("$EndMeshFormat\n");
    }

    /// `$PhysicalNames`, text in both encodings: dimension, tag and quoted name per line,
    /// surfaces (dimension 2) before volumes (3), as Gmsh orders them.
    fn physical_names(&mut self, faces: &[u32], regions: &[u32], names: &Names) {
        self.text("$PhysicalNames\n");
        let mut s = String::new();
        push_int(&mut s, regions.len() + faces.len());
        s.push('\n');
        for (dim, ids, name_of) in [(2, faces, names.face), (3, regions, names.region)] {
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

/// A run of consecutive elements of one block with one id: the block (of cells or faces), its
/// first element in the block and the element count.
#[derive(Clone, Copy)]
struct Run {
    block: usize,
    first: usize,
    len: usize,
}

/// The element blocks ordered by (dimension, id, element type), surfaces first as Gmsh writes
/// its files, each with its runs in global order. Ids come in long runs (a block's cells of
/// one region), so the elements of a group are found from its runs, in one pass over the ids
/// instead of one per group.
fn groups(m: &VolumeMesh) -> Vec<(Group, Vec<Run>)> {
    let mut runs: BTreeMap<Group, Vec<Run>> = BTreeMap::new();
    let mut add_runs = |dim: i32, ty: i32, block: usize, ids: &[u32]| {
        let mut first = 0;
        while let Some(&id) = ids.get(first) {
            let len = ids[first..].iter().take_while(|&&x| x == id).count();
            runs.entry(Group { dim, tag: id, ty }).or_default().push(Run { block, first, len });
            first += len;
        }
    };
    for (i, b) in m.faces.iter().enumerate() {
        add_runs(2, face_type(b.kind), i, &b.face_id);
    }
    for (i, b) in m.cells.iter().enumerate() {
        add_runs(3, cell_type(b.kind), i, &b.region);
    }
    runs.into_iter().collect()
}

/// Calls `f(element tag, nodes in Gmsh order)` for every element of the runs of a group, in
/// global order. Element tags: cells `1..=c` in global cell order, then faces in global face
/// order.
fn for_each_element(m: &VolumeMesh, g: Group, runs: &[Run], mut f: impl FnMut(u64, &[u32])) {
    let mut nodes = [0u32; 10];
    let (starts, offset) = if g.dim == 3 {
        (block_starts(m), 0)
    } else {
        let mut start = 0;
        let starts = m
            .faces
            .iter()
            .map(|b| {
                start += b.face_id.len();
                start - b.face_id.len()
            })
            .collect();
        (starts, m.cell_count())
    };
    for r in runs {
        let (kind_nodes, conn, perm) = if g.dim == 3 {
            let b = &m.cells[r.block];
            (b.kind.nodes(), &b.conn, gmsh_order(b.kind))
        } else {
            // Gmsh's triangle, quadratic triangle and quad orders equal ours.
            let b = &m.faces[r.block];
            (b.kind.nodes(), &b.conn, &[0, 1, 2, 3, 4, 5][..b.kind.nodes()])
        };
        let tag = (offset + starts[r.block] + r.first) as u64 + 1;
        let elements = conn[r.first * kind_nodes..(r.first + r.len) * kind_nodes].chunks_exact(kind_nodes);
        let identity = perm.iter().enumerate().all(|(i, &p)| i == p);
        for (i, c) in elements.enumerate() {
            if identity {
                f(tag + i as u64, c);
            } else {
                for (slot, &p) in nodes.iter_mut().zip(perm) {
                    *slot = c[p];
                }
                f(tag + i as u64, &nodes[..kind_nodes]);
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
    msh41_of(m, names, binary, None)
}

/// [`msh41`] with the sides of the tagged faces that [`super::validate_sides`] found for the
/// same mesh: the regions' bounding surfaces are read off them instead of found again, so a
/// caller that checks the mesh first does not match faces to cells twice. The bytes equal
/// [`msh41`]'s.
///
/// # Errors
///
/// As [`msh41`], or [`VolumeError::OwnerCount`] when `sides` are not those of `m`.
pub fn msh41_with(m: &VolumeMesh, names: &Names, binary: bool, sides: &FaceSides) -> Result<Vec<u8>, VolumeError> {
    msh41_of(m, names, binary, Some(sides))
}

fn msh41_of(m: &VolumeMesh, names: &Names, binary: bool, sides: Option<&FaceSides>) -> Result<Vec<u8>, VolumeError> {
    check_structure(m)?;
    check_names(m, names)?;
    let (faces, regions) = (m.face_ids(), m.region_ids());
    check_physical_ids(&faces, &regions)?;
    if let Some(sides) = sides {
        sides.check(m)?;
    }
    let mut out = Out::new(binary, 256 + 64 * m.nodes.len() + 48 * m.cell_count());
    out.mesh_format("4.1");
    out.physical_names(&faces, &regions, names);
    // Sides that left out a crossed match do not tell every region's surfaces (never seen).
    let t = topology(m, faces, regions, sides.filter(|s| !s.1).map(|s| &s.0[..]));
    entities41(&mut out, m, &t);
    nodes41(&mut out, m, &t);
    out.node_tags(m.nodes.len());
    elements41(&mut out, m);
    Ok(out.finish())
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
    /// Bounding box of each region, in the order of `m.region_ids()`.
    region_box: Vec<BoundingBox>,
    /// `m.face_ids()` and `m.region_ids()`, found once.
    faces: Vec<u32>,
    regions: Vec<u32>,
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

/// The corner edges of every tagged face, sorted: a counting sort by the lower node straight
/// from the faces (counted, then placed), then a sort of each node's few edges (linear time,
/// where one sort of them all is `n log n`; no list of the edges in face order either, whose
/// fresh pages cost as much as the sort).
fn sorted_edges(m: &VolumeMesh) -> Vec<FaceEdge> {
    let each_edge = |f: &mut dyn FnMut(FaceEdge)| {
        for b in &m.faces {
            let k = corner_count(b.kind);
            for (face, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
                for i in 0..k {
                    let (a, c) = (face[i], face[(i + 1) % k]);
                    // A Tri6's mid-edge nodes follow its corners, edge i first (Gmsh's order too).
                    let mid = if b.kind == FaceKind::Tri6 { face[3 + i] } else { NO_NODE };
                    f((a.min(c), a.max(c), id, mid));
                }
            }
        }
    };
    let mut start = vec![0usize; m.nodes.len() + 1];
    each_edge(&mut |e| start[e.0 as usize + 1] += 1);
    for v in 0..m.nodes.len() {
        start[v + 1] += start[v];
    }
    let mut sorted = vec![(0, 0, 0, 0); start[m.nodes.len()]];
    let mut fill = start.clone();
    each_edge(&mut |e| {
        sorted[fill[e.0 as usize]] = e;
        fill[e.0 as usize] += 1;
    });
    for w in start.windows(2).filter(|w| w[1] - w[0] > 1) {
        sorted[w[0]..w[1]].sort_unstable();
    }
    sorted
}

/// [`Topology`] of `m` with its face and region ids, and the faces' sides if known.
fn topology(m: &VolumeMesh, faces: Vec<u32>, regions: Vec<u32>, sides: Option<&[Sides]>) -> Topology {
    let n = m.nodes.len();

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
    // The lowest face id of the faces using each node wins over any region.
    let mut lowest_face: Vec<u32> = vec![u32::MAX; n];
    for b in &m.faces {
        for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            for &v in f {
                lowest_face[v as usize] = lowest_face[v as usize].min(id);
            }
        }
    }
    let cells = cell_regions(m, &regions);
    let below = |lowest: u32, dim: i32| (lowest != u32::MAX).then_some((dim, lowest));
    // check_structure guarantees a cell, hence a region.
    let fallback = (3, regions[0]);
    let node_entity: Vec<Entity> = (0..n)
        .map(|v| node_entity[v].or(below(lowest_face[v], 2)).or(below(cells.lowest[v], 3)).unwrap_or(fallback))
        .collect();

    let vs = match sides {
        Some(sides) => volume_surfaces_from_sides(m, &faces, &regions, sides),
        None => volume_surfaces(m, &faces, &regions),
    };
    Topology {
        points,
        curves,
        surface_curves,
        volume_surfaces: vs,
        node_entity,
        region_box: cells.boxes,
        faces,
        regions,
    }
}

/// A bounding box (low and high corner); [`EMPTY_BOX`] holds nothing.
type BoundingBox = (DVec3, DVec3);
const EMPTY_BOX: BoundingBox = (DVec3::INFINITY, DVec3::NEG_INFINITY);

fn grow(bx: &mut BoundingBox, p: DVec3) {
    bx.0 = bx.0.min(p);
    bx.1 = bx.1.max(p);
}

/// What the cells say of the nodes: the lowest region id of the cells using each node
/// (`u32::MAX` for none), and each region's bounding box (in the order of `regions`).
struct CellRegions {
    lowest: Vec<u32>,
    boxes: Vec<BoundingBox>,
}

/// [`CellRegions`] from one pass over the cells per 8 regions (a mesh has a handful): each
/// node gets a bit per region using it (a byte per node, which stays in cache), and the boxes
/// grow by the nodes, in node order, so that every node counts once per region instead of once
/// per cell using it.
fn cell_regions(m: &VolumeMesh, regions: &[u32]) -> CellRegions {
    let n = m.nodes.len();
    let mut lowest = vec![u32::MAX; n];
    let mut boxes = vec![EMPTY_BOX; regions.len()];
    let mut mask = vec![0u8; n];
    for first in (0..regions.len()).step_by(8) {
        let chunk = &regions[first..regions.len().min(first + 8)];
        mask.fill(0);
        for b in &m.cells {
            let k = b.kind.nodes();
            let mut rest = (&b.region[..], &b.conn[..]);
            // Cells come in long runs of one region: one search per run.
            while let Some(&id) = rest.0.first() {
                let run = rest.0.iter().take_while(|&&x| x == id).count();
                let (conn, later) = rest.1.split_at(run * k);
                if let Ok(r) = chunk.binary_search(&id) {
                    for &v in conn {
                        mask[v as usize] |= 1 << r;
                    }
                }
                rest = (&rest.0[run..], later);
            }
        }
        for (v, &bits) in mask.iter().enumerate().filter(|(_, &bits)| bits != 0) {
            if lowest[v] == u32::MAX {
                lowest[v] = chunk[bits.trailing_zeros() as usize];
            }
            let mut rest = bits;
            while rest != 0 {
                grow(&mut boxes[first + rest.trailing_zeros() as usize], m.nodes[v]);
                rest &= rest - 1;
            }
        }
    }
    CellRegions { lowest, boxes }
}

/// The signed bounding surfaces of each region: every cell face that is a tagged face adds
/// the face id to the cell's region, +1 if the face has the cell's orientation (its normal
/// points out of the cell), -1 if not; the first match decides a sign, in the order of (cell in
/// global order, local face, the face's corners, face id).
fn volume_surfaces(m: &VolumeMesh, faces: &[u32], regions: &[u32]) -> Vec<Vec<i32>> {
    let a = Anchored::new(m);
    let mut first = FirstMatches::new(faces, regions);
    let face_index: Vec<usize> = a.face_ids.iter().map(|&id| index(faces, id)).collect();
    let mut last_region = (u32::MAX, 0);
    for_each_match(m, &a, |x| {
        if last_region.0 != x.region {
            last_region = (x.region, index(regions, x.region));
        }
        let f = x.face as usize;
        let sign = if x.orient == Some(true) { 1 } else { -1 };
        first.offer(last_region.1, face_index[f], (x.cell, x.side, a.corners[f], sign));
    });
    first.surfaces()
}

/// [`volume_surfaces`] from the sides [`super::validate_sides`] found. The first match of a
/// (region, face id) pair is the first side of one of its faces: a face's later matches on
/// the same side have the same corners and later cells, so they never come first.
fn volume_surfaces_from_sides(m: &VolumeMesh, faces: &[u32], regions: &[u32], sides: &[Sides]) -> Vec<Vec<i32>> {
    let starts = block_starts(m);
    let region_of = |cell: u32| {
        let b = starts.partition_point(|&s| s <= cell as usize) - 1;
        m.cells[b].region[cell as usize - starts[b]]
    };
    let mut first = FirstMatches::new(faces, regions);
    let corner_lists = m.faces.iter().flat_map(|b| {
        let k = corner_count(b.kind);
        b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id).map(move |(f, &id)| {
            let mut corners = [NONE; 4];
            corners[..k].copy_from_slice(&f[..k]);
            (corners, id)
        })
    });
    for ((corners, id), &(owner, other)) in corner_lists.zip(sides) {
        for (side, sign) in [(Some(owner), 1), (other, -1)] {
            if let Some(o) = side {
                first.offer(index(regions, region_of(o.cell)), index(faces, id), (o.cell, o.side, corners, sign));
            }
        }
    }
    first.surfaces()
}

/// The index of `id` in a sorted id list that holds it.
fn index(ids: &[u32], id: u32) -> usize {
    ids.binary_search(&id).unwrap_or(0)
}

/// A match of a tagged face on a cell: (cell, local face, the face's corners, sign).
type Match = (u32, u8, Corners, i32);

/// The first match of each (region, face id) pair, by index into both id lists.
struct FirstMatches<'a> {
    faces: &'a [u32],
    regions: usize,
    first: Vec<Option<Match>>,
}

impl<'a> FirstMatches<'a> {
    fn new(faces: &'a [u32], regions: &[u32]) -> Self {
        FirstMatches { faces, regions: regions.len(), first: vec![None; regions.len() * faces.len()] }
    }

    fn offer(&mut self, region: usize, face: usize, key: Match) {
        let slot = &mut self.first[region * self.faces.len() + face];
        if slot.is_none_or(|s| (s.0, s.1, s.2) > (key.0, key.1, key.2)) {
            *slot = Some(key);
        }
    }

    /// Each region's signed face ids, ascending by id.
    fn surfaces(&self) -> Vec<Vec<i32>> {
        let row = |r: usize| &self.first[r * self.faces.len()..(r + 1) * self.faces.len()];
        (0..self.regions)
            .map(|r| row(r).iter().zip(self.faces).filter_map(|(s, &id)| s.map(|s| s.3 * id as i32)).collect())
            .collect()
    }
}

/// `$Entities` of MSH 4.1: the points, curves, surfaces and volumes of [`Topology`], each with
/// its bounding box (a point its coordinates), physical tag (surfaces and volumes) and
/// bounding entities.
fn entities41(out: &mut Out, m: &VolumeMesh, t: &Topology) {
    let (faces, regions) = (&t.faces, &t.regions);
    let mut face_box = vec![EMPTY_BOX; faces.len()];
    // The id list holds every id of the mesh, so the searches find them all.
    for b in &m.faces {
        for (f, id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            if let Ok(i) = faces.binary_search(id) {
                f.iter().for_each(|&v| grow(&mut face_box[i], m.nodes[v as usize]));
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
        let mut bx = EMPTY_BOX;
        curve.nodes.iter().for_each(|&v| grow(&mut bx, m.nodes[v as usize]));
        write(out, c as i32 + 1, bx, None, &[curve.begin as i32, -(curve.end as i32)]);
    }
    for (i, &id) in faces.iter().enumerate() {
        write(out, id as i32, face_box[i], Some(id as i32), &t.surface_curves[i]);
    }
    for (i, &id) in regions.iter().enumerate() {
        write(out, id as i32, t.region_box[i], Some(volume_physical(id) as i32), &t.volume_surfaces[i]);
    }
    out.end_section("$EndEntities");
}

/// The nodes of each entity of `t.node_entity`: (entity, node) pairs sorted by entity
/// (points, curves, surfaces, volumes, as Gmsh orders its blocks), then node. A counting sort
/// by the entity's rank among every entity the topology has, in linear time.
fn classify_nodes(t: &Topology) -> Vec<(Entity, u32)> {
    let (faces, regions) = (&t.faces, &t.regions);
    let (p, c) = (t.points.len(), t.curves.len());
    let rank = |(dim, tag): Entity| -> usize {
        let search = |ids: &[u32]| ids.binary_search(&tag).unwrap_or(0); // every id is listed
        match dim {
            0 => tag as usize - 1,
            1 => p + tag as usize - 1,
            2 => p + c + search(faces),
            _ => p + c + faces.len() + search(regions),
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
    let by_entity = classify_nodes(t);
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
    let count = |runs: &[Run]| runs.iter().map(|r| r.len).sum::<usize>();
    let total: usize = groups.iter().map(|g| count(&g.1)).sum();
    out.text("$Elements\n");
    out.size(groups.len() as u64);
    out.size(total as u64);
    out.size(1.min(total as u64));
    out.size(total as u64);
    out.end_record();
    for (g, runs) in &groups {
        out.int(g.dim);
        out.int(g.tag as i32);
        out.int(g.ty);
        out.size(count(runs) as u64);
        out.end_record();
        for_each_element(m, *g, runs, |tag, nodes| out.tags_record(tag, nodes));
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
    let (faces, regions) = (m.face_ids(), m.region_ids());
    check_physical_ids(&faces, &regions)?;
    let mut out = Out::new(binary, 256 + 64 * m.nodes.len() + 48 * m.cell_count());
    out.mesh_format("2.2");
    out.physical_names(&faces, &regions, names);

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
    Ok(out.finish())
}

#[cfg(test)]
mod tests {
    use super::*;
    use aneumesh_core::CellBlock;

    fn xorshift(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    /// The ASCII text of what `write` writes.
    fn ascii(write: impl FnOnce(&mut Out)) -> String {
        let mut out = Out::new(false, 0);
        write(&mut out);
        String::from_utf8(out.finish()).unwrap()
    }

    #[test]
    fn decimals_equal_itoa() {
        let check = |v: u64| {
            let mut chunk = Chunk { bytes: [0; CHUNK], len: 0 };
            chunk.decimal(v);
            assert_eq!(&chunk.bytes[..chunk.len], itoa::Buffer::new().format(v).as_bytes(), "{v}");
        };
        (0..2_000_000).for_each(check);
        for p in 0..20 {
            let ten = 10u64.pow(p);
            [ten - 1, ten, ten + 1, 2 * ten - 1, 5 * ten, 9 * ten + 9].into_iter().for_each(check);
        }
        [99_999_999, 100_000_000, u32::MAX as u64, u32::MAX as u64 + 1, u64::MAX].into_iter().for_each(check);
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..1_000_000 {
            let x = xorshift(&mut state);
            check(x % 100_000_000);
            check(x >> (x % 64));
        }
    }

    #[test]
    fn values_and_records_as_text() {
        assert_eq!(
            ascii(|o| [i32::MIN, -1, 0, 7, i32::MAX].into_iter().for_each(|v| o.int(v))),
            "-2147483648 -1 0 7 2147483647"
        );
        assert_eq!(ascii(|o| [0, 10, u64::MAX].into_iter().for_each(|v| o.size(v))), "0 10 18446744073709551615");
        assert_eq!(ascii(|o| [0.5, -1e-7, 123.456].into_iter().for_each(|v| o.real(v))), "0.5 -1e-7 123.456");
        assert_eq!(
            ascii(|o| o.tags_record(99_999_999, &[0, 9, 99_999_999, u32::MAX])),
            "99999999 1 10 100000000 4294967296\n"
        );
        // Records that cross many chunks: the same text as value by value.
        let long = ascii(|o| {
            for i in 0..10_000u32 {
                o.tags_record(u64::from(i) + 1, &[i, i * 7, i * 400_009]);
            }
        });
        let expected: String =
            (0..10_000u64).map(|i| format!("{} {} {} {}\n", i + 1, i + 1, i * 7 + 1, i * 400_009 + 1)).collect();
        assert!(long == expected, "the records differ");
        // The same with the node tags' text made once.
        let with_text = ascii(|o| {
            o.node_tags(5_000);
            for i in 0..10_000u32 {
                o.tags_record(u64::from(i) + 1, &[i, i * 7, i * 400_009]);
            }
        });
        assert!(with_text == expected, "the records differ with the node tags' text");
        assert_eq!(
            ascii(|o| {
                o.node_tags(12);
                o.tags_record(1, &[0, 8, 9, 11, 12, u32::MAX])
            }),
            "1 1 9 10 12 13 4294967296\n"
        );
    }

    /// Tets on random nodes in blocks of runs, each run of one to three cells with an id of
    /// `ids`: nodes shared by cells of several regions, and nodes no cell uses.
    fn tets_of_regions(ids: &[u32]) -> VolumeMesh {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut coordinate = || (xorshift(&mut state) % 20_001) as f64 * 0.01 - 100.0;
        let nodes: Vec<DVec3> = (0..400).map(|_| DVec3::new(coordinate(), coordinate(), coordinate())).collect();
        let mut cells = Vec::new();
        for block in ids.chunks(7) {
            let mut conn = Vec::new();
            let mut region = Vec::new();
            for (i, &id) in block.iter().enumerate() {
                for c in 0..(i % 3 + 1) {
                    let base = (xorshift(&mut state) % 395) as u32;
                    conn.extend([base, base + 1, base + 2, base + 3 + (c as u32 % 2)]);
                    region.push(id);
                }
            }
            cells.push(CellBlock { kind: CellKind::Tet4, conn, region });
        }
        VolumeMesh { nodes, cells, faces: Vec::new() }
    }

    #[test]
    fn cell_regions_equal_a_pass_per_cell() {
        // 20 regions (three passes of 8), ids out of order, repeated in separate runs.
        let ids: Vec<u32> = (0..60).map(|i| (i * 7 % 20) as u32 * 3 + 1).collect();
        let m = tets_of_regions(&ids);
        let regions = m.region_ids();
        let cells = cell_regions(&m, &regions);
        let mut lowest = vec![u32::MAX; m.nodes.len()];
        let mut boxes = vec![EMPTY_BOX; regions.len()];
        for b in &m.cells {
            for (c, &id) in b.conn.chunks_exact(4).zip(&b.region) {
                let r = regions.binary_search(&id).unwrap();
                for &v in c {
                    lowest[v as usize] = lowest[v as usize].min(id);
                    grow(&mut boxes[r], m.nodes[v as usize]);
                }
            }
        }
        assert_eq!(cells.lowest, lowest);
        assert_eq!(cells.boxes, boxes);
        assert!(lowest.contains(&u32::MAX), "a node no cell uses");
    }
}
