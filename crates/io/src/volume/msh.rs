//! Gmsh MSH 4.1 (FEniCSx, Gmsh itself) and MSH 2.2 (MFEM, OpenFOAM's gmshToFoam), ASCII and
//! binary, following the "MSH file format" chapter of the Gmsh reference manual.
//!
//! Both carry every region as a physical volume and every face tag as a physical surface,
//! physical tag = our id, named by [`Names`]. Interface faces (the lumen wall, layer
//! interfaces) are written as surface elements like boundary faces; they lie inside the mesh.

use super::{block_starts, check_names, check_structure, gmsh_order, Names, VolumeError};
use crate::num::{push_f64, push_int};
use aneumesh_core::{CellKind, FaceKind, VolumeMesh};
use glam::DVec3;
use std::collections::BTreeMap;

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
    scratch: String,
}

impl Out {
    fn new(binary: bool, capacity: usize) -> Out {
        Out { buf: Vec::with_capacity(capacity), binary, at_line_start: true, scratch: String::with_capacity(32) }
    }

    /// Text written as is in both encodings (keywords, counts of MSH 2.2, names).
    fn text(&mut self, s: &str) {
        self.buf.extend_from_slice(s.as_bytes());
        self.at_line_start = s.ends_with('\n');
    }

    fn ascii_value(&mut self, write: impl FnOnce(&mut String)) {
        if !self.at_line_start {
            self.buf.push(b' ');
        }
        self.scratch.clear();
        write(&mut self.scratch);
        self.buf.extend_from_slice(self.scratch.as_bytes());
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
                push_int(&mut s, id);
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
    for b in &m.faces {
        for &id in &b.face_id {
            let g = Group { dim: 2, tag: id, ty: face_type(b.kind) };
            *counts.entry(g).or_default() += 1;
        }
    }
    for b in &m.cells {
        for &id in &b.region {
            let g = Group { dim: 3, tag: id, ty: cell_type(b.kind) };
            *counts.entry(g).or_default() += 1;
        }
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
/// * `$Entities`: one discrete surface per face id and one discrete volume per region id, entity
///   tag = our id, each with its bounding box, its one physical tag, and no bounding entities
///   (the format allows discrete entities without a topology; Gmsh, meshio and FEniCSx read
///   them).
/// * `$Nodes`: every node once, node tag = index + 1, in the block of the volume entity of the
///   lowest region id among the cells that use it; a node no cell uses goes to the surface
///   entity of the lowest face id using it, or else to the lowest region's volume.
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
    let groups = groups(m);
    let regions = m.region_ids();
    let faces = m.face_ids();
    let mut out = Out::new(binary, 256 + 64 * m.nodes.len() + 48 * m.cell_count());

    out.mesh_format("4.1");
    out.physical_names(m, names);

    // Bounding boxes of the entities: of the nodes of their elements (one pass over both).
    let empty = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let mut face_box = vec![empty; faces.len()];
    let mut region_box = vec![empty; regions.len()];
    let grow = |bx: &mut (DVec3, DVec3), nodes: &[u32]| {
        for &v in nodes {
            bx.0 = bx.0.min(m.nodes[v as usize]);
            bx.1 = bx.1.max(m.nodes[v as usize]);
        }
    };
    for b in &m.faces {
        for (f, id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            let i = faces.binary_search(id).expect("face_ids() lists every id");
            grow(&mut face_box[i], f);
        }
    }
    for b in &m.cells {
        for (c, id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.region) {
            let i = regions.binary_search(id).expect("region_ids() lists every id");
            grow(&mut region_box[i], c);
        }
    }
    out.text("$Entities\n");
    for count in [0, 0, faces.len(), regions.len()] {
        out.size(count as u64);
    }
    out.end_record();
    for (ids, boxes) in [(&faces, &face_box), (&regions, &region_box)] {
        for (&id, &(lo, hi)) in ids.iter().zip(boxes) {
            out.int(id as i32);
            for x in lo.to_array().into_iter().chain(hi.to_array()) {
                out.real(x);
            }
            out.size(1);
            out.int(id as i32);
            out.size(0); // no bounding entities
            out.end_record();
        }
    }
    out.end_section("$EndEntities");

    // Node classification: (dimension, entity tag) per node; dimension 3 sorts after 2, so the
    // blocks come out surfaces first, as the elements do.
    let mut entity: Vec<Option<Entity>> = vec![None; m.nodes.len()];
    for b in &m.cells {
        for (c, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.region) {
            for &v in c {
                let e = &mut entity[v as usize];
                if !matches!(*e, Some((_, t)) if t <= id) {
                    *e = Some((3, id));
                }
            }
        }
    }
    for b in &m.faces {
        for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            for &v in f {
                let e = &mut entity[v as usize];
                if !matches!(*e, Some((d, t)) if d == 3 || t <= id) {
                    *e = Some((2, id));
                }
            }
        }
    }
    // check_structure guarantees a cell, hence a region.
    let fallback = (3, regions[0]);
    let mut by_entity: Vec<(Entity, u32)> =
        entity.iter().enumerate().map(|(v, e)| (e.unwrap_or(fallback), v as u32)).collect();
    by_entity.sort_unstable();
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
    Ok(out.buf)
}

/// Gmsh MSH 2.2, ASCII (`binary == false`) or binary, the version MFEM and gmshToFoam read.
///
/// * `$PhysicalNames` as in [`msh41`].
/// * `$Nodes`: node number = index + 1.
/// * `$Elements`: the cells in global cell order (element numbers `1..=c`, equal to
///   `GlobalElementID`), then the faces in global face order (`c + 1..`), each with two tags:
///   the physical tag and the elementary tag, both our region or face id.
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
    let runs =
        m.cells.iter().map(|b| (cell_type(b.kind), b.kind.nodes(), gmsh_order(b.kind), &b.conn, &b.region)).chain(
            m.faces.iter().map(|b| {
                let identity: &[usize] = &[0, 1, 2, 3, 4, 5];
                (face_type(b.kind), b.kind.nodes(), identity, &b.conn, &b.face_id)
            }),
        );
    for (ty, k, perm, conn, ids) in runs {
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
            out.int(id as i32);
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
