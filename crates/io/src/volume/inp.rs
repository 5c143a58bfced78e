//! Abaqus input (`.inp`): nodes, elements with one element set per region, and one
//! element-based surface per face tag. CalculiX and most FE pre-processors read the same
//! keywords.

use super::owner::owners_unchecked;
use super::{block_starts, check_names, check_structure, Names, VolumeError};
use crate::num::{push_f64, push_int};
use aneumesh_core::{CellKind, VolumeMesh};
use std::collections::BTreeSet;

/// Abaqus element types. Their node orders equal ours: C3D4 and C3D8 are the usual right-handed
/// orders, C3D10's mid-edge nodes are 1-2, 2-3, 3-1, 1-4, 2-4, 3-4 (VTK's order, ours), and
/// C3D6's triangle 1-2-3 is counter-clockwise seen from 4-5-6 (Gmsh's prism, ours; VTK's wedge
/// is the one that differs).
fn element_type(kind: CellKind) -> &'static str {
    match kind {
        CellKind::Tet4 => "C3D4",
        CellKind::Tet10 => "C3D10",
        CellKind::Hex8 => "C3D8",
        CellKind::Wedge6 => "C3D6",
    }
}

/// Abaqus input:
///
/// * `*HEADING` with a one-line title naming the units (mm).
/// * `*NODE`: `<id>, x, y, z`, node id = index + 1.
/// * `*ELEMENT, TYPE=C3D4|C3D10|C3D8|C3D6` per (region, kind) pair in ascending region id
///   then kind order, element id = global cell number + 1 (as the MSH element tags and
///   `GlobalElementID`), elements in global order within a block; then one
///   `*ELSET, ELSET=<region name>` per region listing its element ids, 16 per line.
/// * `*SURFACE, NAME=<face name>, TYPE=ELEMENT` per face tag id, ascending, with one
///   `<element id>, S<n>` line per face in global face order: the face's owner cell and the
///   face number within it in Abaqus' numbering ([`super::cell_faces`] documents it). For an
///   interface face the owner is the cell of the inner region, so the surface's normal is the
///   face's own (out of the inner region), as a `*TIE` or contact definition expects; the
///   outer region's side is the same face of its neighbouring cell.
///
/// No materials, sections or steps: the file is the mesh part of an analysis, to be
/// `*INCLUDE`d.
///
/// # Errors
///
/// What [`super::validate`] finds.
pub fn inp(m: &VolumeMesh, names: &Names) -> Result<String, VolumeError> {
    check_structure(m)?;
    check_names(m, names)?;
    let owners = owners_unchecked(m)?;
    let mut out = String::with_capacity(256 + 72 * m.nodes.len() + 56 * m.cell_count());

    out.push_str("*HEADING\naneumesh volume mesh, units mm\n*NODE\n");
    for (i, p) in m.nodes.iter().enumerate() {
        push_int(&mut out, i + 1);
        for x in p.to_array() {
            out.push_str(", ");
            push_f64(&mut out, x);
        }
        out.push('\n');
    }

    let mut groups: BTreeSet<(u32, CellKind)> = BTreeSet::new();
    for b in &m.cells {
        for &id in &b.region {
            groups.insert((id, b.kind));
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
        out.push_str(element_type(kind));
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
        // Abaqus reads at most 16 entries per data line.
        for line in ids.chunks(16) {
            for (i, id) in line.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                push_int(&mut out, *id);
            }
            out.push('\n');
        }
    }

    let face_ids: Vec<u32> = m.faces.iter().flat_map(|b| b.face_id.iter().copied()).collect();
    for id in m.face_ids() {
        out.push_str("*SURFACE, NAME=");
        out.push_str(&(names.face)(id));
        out.push_str(", TYPE=ELEMENT\n");
        for (owner, _) in owners.iter().zip(&face_ids).filter(|(_, &f)| f == id) {
            push_int(&mut out, owner.cell + 1);
            out.push_str(", S");
            push_int(&mut out, owner.side + 1);
            out.push('\n');
        }
    }
    Ok(out)
}
