//! Abaqus input (`.inp`): nodes, elements with one element set per region, one node set per
//! face tag, and element-based surfaces per face tag (and per side of an interface). CalculiX and most FE pre-processors read the same
//! keywords.

use super::owner::{sides_unchecked, FaceOwner};
use super::{block_starts, check_names, check_structure, is_plain_name, FaceSides, Names, VolumeError};
use crate::num::{push_f64_fit, push_int};
use aneumesh_core::{CellKind, VolumeMesh};
use std::collections::BTreeSet;

/// CalculiX reads the first 20 characters of each real in `*NODE` and ignores the rest, so no
/// real is longer (`push_f64_fit`: shortest round trip where it fits, which is always the case
/// for 0.1 <= |x| < 1e17, else the exponent form with as many digits as fit).
const REAL_WIDTH: usize = 20;

/// The Abaqus element type of hexahedra (`--inp-hex-type`). Tetrahedra and wedges have one
/// type each (C3D4, C3D10, C3D6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InpHexType {
    /// Incompatible modes (the default): full integration plus internal bending modes, free of
    /// the shear and volumetric locking of C3D8 in a nearly incompressible wall (nu = 0.45,
    /// where C3D8's nodal hoop stress is 1.6x and 0.43x Lame's at the inner and outer surface).
    #[default]
    C3d8i,
    /// Reduced integration (one point, hourglass control): cheap, no locking, needs a few
    /// elements through the thickness.
    C3d8r,
    /// Full integration, the plain trilinear brick: locks for nu near 0.5.
    C3d8,
}

impl aneumesh_core::Named for InpHexType {
    const FIELD: &'static str = "inp_hex_type";
    const NAMES: &'static [(&'static str, Self)] =
        &[("C3D8I", InpHexType::C3d8i), ("C3D8R", InpHexType::C3d8r), ("C3D8", InpHexType::C3d8)];
}

impl std::fmt::Display for InpHexType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(aneumesh_core::Named::name(*self))
    }
}

/// Abaqus element types. Their node orders equal ours: C3D4 and C3D8 are the usual right-handed
/// orders, C3D10's mid-edge nodes are 1-2, 2-3, 3-1, 1-4, 2-4, 3-4 (VTK's order, ours), and
/// C3D6's triangle 1-2-3 is counter-clockwise seen from 4-5-6 (Gmsh's prism, ours; VTK's wedge
/// is the one that differs).
/// C3D8I and C3D8R have C3D8's nodes and faces.
fn element_type(kind: CellKind, hex: InpHexType) -> &'static str {
    match kind {
        CellKind::Tet4 => "C3D4",
        CellKind::Tet10 => "C3D10",
        CellKind::Hex8 => aneumesh_core::Named::name(hex),
        CellKind::Wedge6 => "C3D6",
    }
}

/// Abaqus input:
///
/// * `*HEADING` with a one-line title naming the units (mm).
/// * `*NODE`: `<id>, x, y, z`, node id = index + 1, every real in at most 20 characters (the
///   width CalculiX reads): the shortest text that parses back to the same `f64` when that fits,
///   else the exponent form with as many digits as fit (at least 13 significant digits).
/// * `*ELEMENT, TYPE=C3D4|C3D10|<hex>|C3D6` per (region, kind) pair in ascending region id
///   then kind order, element id = global cell number + 1 (as the MSH element tags and
///   `GlobalElementID`), elements in global order within a block, `<hex>` the [`InpHexType`]
///   (C3D8I by default); then one
///   `*ELSET, ELSET=<region name>` per region listing its element ids, 16 per line.
/// * `*NSET, NSET=<face name>` per face tag id, ascending: the nodes of that tag's faces
///   (mid-edge nodes included), ascending, 16 per line, for `*BOUNDARY` conditions.
/// * `*SURFACE, NAME=<face name>, TYPE=ELEMENT` per face tag id, ascending, with one
///   `<element id>, S<n>` line per face in global face order: the face's owner cell and the
///   face number within it in Abaqus' numbering ([`super::cell_faces`] documents it). For an
///   interface face the owner is the cell of the inner region, so the surface's normal is the
///   face's own (out of the inner region), as a `*TIE` or contact definition expects.
/// * For an interface tag (a tag with cells on both sides of its faces), right after
///   `<face name>`: one `*SURFACE, NAME=<face name>_<region name>, TYPE=ELEMENT` per region on
///   either side, ascending region id, listing each face on that region's cell (the owner, or
///   the first cell in global order on the other side) in global face order. Each side's
///   normal points out of its own elements, so `*DSLOAD` with a positive pressure on
///   `lumen_wall_wall` pushes the wall outwards, and `lumen_wall_lumen` equals `lumen_wall`.
///
/// No materials, sections or steps: the file is the mesh part of an analysis, to be
/// `*INCLUDE`d.
///
/// # Errors
///
/// What [`super::validate`] finds.
pub fn inp(m: &VolumeMesh, names: &Names, hex: InpHexType) -> Result<String, VolumeError> {
    check_structure(m)?;
    check_names(m, names)?;
    let sides = sides_unchecked(m)?;
    inp_of(m, names, hex, &sides)
}

/// [`inp`] with the sides [`super::validate_sides`] found, so that a caller that validates
/// the mesh first does not find the owners twice.
///
/// # Errors
///
/// As [`inp`], or [`VolumeError::OwnerCount`] when `sides` are not those of `m`.
pub fn inp_with(m: &VolumeMesh, names: &Names, hex: InpHexType, sides: &FaceSides) -> Result<String, VolumeError> {
    check_structure(m)?;
    check_names(m, names)?;
    sides.check(m)?;
    inp_of(m, names, hex, &sides.0)
}

/// Requires the checks of [`inp_with`].
fn inp_of(
    m: &VolumeMesh,
    names: &Names,
    hex: InpHexType,
    sides: &[(FaceOwner, Option<FaceOwner>)],
) -> Result<String, VolumeError> {
    let mut out = String::with_capacity(256 + 72 * m.nodes.len() + 56 * m.cell_count());

    out.push_str("*HEADING\naneumesh volume mesh, units mm\n*NODE\n");
    for (i, p) in m.nodes.iter().enumerate() {
        push_int(&mut out, i + 1);
        for x in p.to_array() {
            out.push_str(", ");
            push_f64_fit(&mut out, x, REAL_WIDTH);
        }
        out.push('\n');
    }

    let mut groups: BTreeSet<(u32, CellKind)> = BTreeSet::new();
    for b in &m.cells {
        // Ids come in long runs, so a set update per run, not per cell.
        for (i, &id) in b.region.iter().enumerate() {
            if i == 0 || b.region[i - 1] != id {
                groups.insert((id, b.kind));
            }
        }
    }
    let starts = block_starts(m);
    // Element blocks carry no set; every region gets one explicit *ELSET listing its element
    // ids. `ELSET=` on *ELEMENT lines would be shorter, but readers disagree on it: Abaqus
    // accumulates a name repeated over blocks (a region of hexahedra and wedges), meshio keeps
    // the last block and can attach the set to another block of the same type. An explicit list
    // of global element ids means the same to all of them.
    for &(region, kind) in &groups {
        out.push_str("*ELEMENT, TYPE=");
        out.push_str(element_type(kind, hex));
        out.push('\n');
        for (b, &start) in m.cells.iter().zip(&starts).filter(|(b, _)| b.kind == kind) {
            for (i, (c, &id)) in b.conn.chunks_exact(kind.nodes()).zip(&b.region).enumerate() {
                if id != region {
                    continue;
                }
                push_int(&mut out, start + i + 1);
                for &v in c {
                    out.push_str(", ");
                    push_int(&mut out, v + 1);
                }
                out.push('\n');
            }
        }
    }

    let mut regions: Vec<u32> = groups.iter().map(|(r, _)| *r).collect();
    regions.dedup();
    for region in regions {
        out.push_str("*ELSET, ELSET=");
        out.push_str(&(names.region)(region));
        out.push('\n');
        let mut ids: Vec<usize> = Vec::new();
        for (b, &start) in m.cells.iter().zip(&starts) {
            ids.extend(b.region.iter().enumerate().filter(|(_, &id)| id == region).map(|(i, _)| start + i + 1));
        }
        ids.sort_unstable();
        push_id_lines(&mut out, &ids);
    }

    // One node set per face tag: every node of its faces (mid-edge nodes of quadratic faces
    // included), ascending, so that a deck can fix `wall_inlet` with *BOUNDARY.
    let mut marked = vec![false; m.nodes.len()];
    for id in m.face_ids() {
        out.push_str("*NSET, NSET=");
        out.push_str(&(names.face)(id));
        out.push('\n');
        push_id_lines(&mut out, &face_nodes(m, id, &mut marked));
    }

    // Surfaces: `<tag>` on the owners, and for an interface tag one `<tag>_<region>` per
    // region on either side, on that region's cells.
    let face_ids: Vec<u32> = m.faces.iter().flat_map(|b| b.face_id.iter().copied()).collect();
    let cell_region: Vec<u32> = m.cells.iter().flat_map(|b| b.region.iter().copied()).collect();
    let mut surfaces: Vec<(String, u32, Vec<FaceOwner>)> = Vec::new();
    for id in m.face_ids() {
        let mine: Vec<&(FaceOwner, Option<FaceOwner>)> =
            sides.iter().zip(&face_ids).filter(|(_, &f)| f == id).map(|(s, _)| s).collect();
        surfaces.push(((names.face)(id), id, mine.iter().map(|(o, _)| *o).collect()));
        if mine.iter().all(|(_, other)| other.is_none()) {
            continue; // a boundary tag: one side only
        }
        let region_of = |o: &FaceOwner| cell_region[o.cell as usize];
        let regions: BTreeSet<u32> = mine
            .iter()
            .flat_map(|(o, other)| std::iter::once(region_of(o)).chain(other.map(|x| region_of(&x))))
            .collect();
        for r in regions {
            let faces: Vec<FaceOwner> = mine
                .iter()
                .flat_map(|(o, other)| std::iter::once(*o).chain(*other))
                .filter(|o| region_of(o) == r)
                .collect();
            surfaces.push((format!("{}_{}", (names.face)(id), (names.region)(r)), id, faces));
        }
    }
    check_surface_names(&surfaces)?;
    for (name, _, faces) in &surfaces {
        out.push_str("*SURFACE, NAME=");
        out.push_str(name);
        out.push_str(", TYPE=ELEMENT\n");
        for o in faces {
            push_int(&mut out, o.cell + 1);
            out.push_str(", S");
            push_int(&mut out, o.side + 1);
            out.push('\n');
        }
    }
    Ok(out)
}

/// The 1-based ids of the nodes of the faces with `id`, ascending: marked, then the marked
/// range scanned (a face tag's nodes are numbered close together), with no sort.
/// `marked` is all `false` on entry and on return.
fn face_nodes(m: &VolumeMesh, id: u32, marked: &mut [bool]) -> Vec<usize> {
    let (mut lo, mut hi) = (usize::MAX, 0);
    for b in &m.faces {
        for (f, _) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id).filter(|(_, &f)| f == id) {
            for &v in f {
                marked[v as usize] = true;
                (lo, hi) = (lo.min(v as usize), hi.max(v as usize + 1));
            }
        }
    }
    let mut nodes = Vec::new();
    for (v, mark) in marked.iter_mut().enumerate().take(hi).skip(lo).filter(|(_, m)| **m) {
        *mark = false;
        nodes.push(v + 1);
    }
    nodes
}

/// Ids 16 per data line, the most Abaqus reads.
fn push_id_lines(out: &mut String, ids: &[usize]) {
    for line in ids.chunks(16) {
        for (i, id) in line.iter().enumerate() {
            if i > 0 {
                out.push_str(", ");
            }
            push_int(out, *id);
        }
        out.push('\n');
    }
}

/// The composed names `<tag>_<region>` must be plain names too, and no two surfaces may share
/// a name ignoring case (a face tag named like another's side surface).
fn check_surface_names(surfaces: &[(String, u32, Vec<FaceOwner>)]) -> Result<(), VolumeError> {
    let mut seen: Vec<(String, u32)> = Vec::with_capacity(surfaces.len());
    for (name, id, _) in surfaces {
        if !is_plain_name(name) {
            return Err(VolumeError::BadName { what: "surface", id: *id, name: name.clone() });
        }
        seen.push((name.to_ascii_lowercase(), *id));
    }
    seen.sort();
    for w in seen.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(VolumeError::DuplicateName { what: "surface", ids: (w[0].1, w[1].1), name: w[1].0.clone() });
        }
    }
    Ok(())
}
