//! Volume mesh formats: Gmsh MSH 4.1 and 2.2, VTK XML UnstructuredGrid (`.vtu`) with one
//! PolyData file (`.vtp`) per tagged face as SimVascular and svMultiPhysics read them, legacy
//! VTK, Abaqus INP, and OpenFOAM's `constant/polyMesh`.
//!
//! Every writer is a pure function from a [`VolumeMesh`] to bytes, like the surface writers of
//! this crate, and prints `f64` values with the same shortest round-trip formatting, so the
//! same mesh gives byte-identical files on every run.
//!
//! # Numbering shared by all formats
//!
//! Nodes are numbered `1..=n` in mesh order. Cells are numbered `1..=c` in *global cell
//! order*: the cells of `m.cells[0]`, then those of `m.cells[1]`, and so on. That number is the
//! MSH element tag, the Abaqus element id and the VTK `GlobalElementID` alike, so a cell keeps
//! its number from one format to the next. Tagged faces follow the cells in MSH files
//! (`c + 1..`, in global face order: the faces of `m.faces[0]`, then `m.faces[1]`, ...).
//!
//! # The owner of a face
//!
//! The face VTPs (`GlobalElementID`) and the Abaqus `*SURFACE`s (`<element>, S<n>`) name a face
//! by the cell it belongs to. A face's *owner* is the cell that has the face among its own
//! faces with the same orientation, that is the cell the face normal points away from: for a
//! boundary face the one cell it bounds, for an interface face the cell of the inner region
//! (interfaces are oriented out of the region they enclose). [`face_owners`] finds the owners
//! by grouping the faces by their lowest corner and comparing corner tuples in one pass over
//! the cells, so it takes `O(c + f)` time (for bounded node degrees) and never depends on
//! floating point.
//!
//! # Node orders
//!
//! [`CellKind`] documents our orders. On export, `Tet10` becomes Gmsh's order (the last two
//! mid-edge nodes swap); Abaqus `C3D10` matches VTK's quadratic tet and `C3D6` matches Gmsh's
//! prism, which is our order. `Wedge6` is written unchanged to VTK files too: what VTK's code
//! treats as a positive wedge is Gmsh's orientation, whatever its documentation says (see
//! `vtk_order`), so the note on [`CellKind::Wedge6`] that writers convert does not apply.

use crate::default_face_name;
use aneumesh_core::{CellKind, FaceKind, Region, VolumeMesh};
use std::fmt;

mod foam;
mod inp;
pub mod mesh_complete;
mod msh;
mod owner;
mod vtk;

pub use foam::{foam, patch_type, FoamError, FOAM_FILES};
pub use inp::{inp, inp_with, InpHexType};
pub use msh::{msh22, msh41, msh41_with};
pub use owner::{cell_faces, face_owners, FaceOwner};
pub use vtk::{face_vtp, face_vtps, face_vtps_with, vtk_volume, vtu};

/// Names of region ids (Gmsh physical volumes, Abaqus `ELSET`s) and face tag ids (physical
/// surfaces, `*SURFACE`s). [`Names::STANDARD`] uses the names of [`Region`] and
/// [`aneumesh_core::FaceTag`].
#[derive(Clone, Copy)]
pub struct Names<'a> {
    pub region: &'a dyn Fn(u32) -> String,
    pub face: &'a dyn Fn(u32) -> String,
}

impl Names<'static> {
    /// [`default_region_name`] and [`crate::default_face_name`].
    pub const STANDARD: Names<'static> = Names { region: &default_region_name, face: &default_face_name };
}

/// The name of a region id as [`Region::name`] gives it, or `region_<id>` for an id that is
/// not a known region (so that a writer never fails on a region added later).
pub fn default_region_name(id: u32) -> String {
    match Region::from_id(id) {
        Some(r) => r.name().to_string(),
        None => format!("region_{id}"),
    }
}

/// Why a [`VolumeMesh`] cannot be written. Writers check the mesh first and return this; a
/// caller can also run [`validate`] on its own. Cell and face numbers are 0-based positions in
/// global cell and face order (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub enum VolumeError {
    /// A cell block's `conn` is not `kind.nodes() * region.len()` long.
    ///
    /// How to fix: push the nodes and the region id of a cell together.
    CellConnLength { block: usize, conn: usize, expected: usize },
    /// A face block's `conn` is not `kind.nodes() * face_id.len()` long.
    ///
    /// How to fix: push the nodes and the face id of a face together.
    FaceConnLength { block: usize, conn: usize, expected: usize },
    /// A cell refers to a node that does not exist.
    CellNodeOutOfRange { cell: usize, node: u32 },
    /// A face refers to a node that does not exist.
    FaceNodeOutOfRange { face: usize, node: u32 },
    /// A coordinate is NaN or infinite.
    ///
    /// How to fix: this is an upstream geometry failure; the mesh must be rejected earlier.
    NonFinite { node: usize },
    /// A region id is 0 or does not fit `Int32`.
    BadRegionId { cell: usize, id: u32 },
    /// A face id is 0 or does not fit `Int32`.
    BadFaceId { face: usize, id: u32 },
    /// More nodes, or more cells and faces together, than `Int32` ids (VTK, MSH 2.2) number.
    ///
    /// How to fix: no solver input of this project is that large; coarsen the mesh.
    TooLarge { what: &'static str, count: usize },
    /// The mesh has no cells.
    ///
    /// How to fix: write surfaces with the surface writers; volume formats need a volume.
    NoCells,
    /// A name is empty, longer than 80 characters, does not start with an ASCII letter, or has
    /// a character other than ASCII letters, digits and `_` (Abaqus and Gmsh both accept such
    /// names unquoted and unescaped).
    ///
    /// How to fix: use single words such as `lumen` or `lumen_inlet`, e.g. [`Names::STANDARD`].
    BadName { what: &'static str, id: u32, name: String },
    /// Two ids map to names that are equal ignoring ASCII case (Abaqus ignores case).
    ///
    /// How to fix: make the naming function injective.
    DuplicateName { what: &'static str, ids: (u32, u32), name: String },
    /// A face repeats a corner node.
    DegenerateFace { face: usize, face_id: u32 },
    /// No cell has this face (all of its corners, as one of its faces).
    ///
    /// How to fix: faces must be faces of the volume mesh's cells; this is a mesher bug.
    FaceNotOnCell { face: usize, face_id: u32, corners: Vec<u32> },
    /// The face is a face of a cell, but its normal points into that cell and no cell lies
    /// on the side it points away from: a boundary face oriented inwards.
    ///
    /// How to fix: reverse the face's corner order (boundary normals point out of the mesh,
    /// interface normals out of the inner region).
    FaceInward { face: usize, face_id: u32, cell: usize },
    /// A region's Gmsh physical volume id, [`aneumesh_core::GMSH_VOLUME_OFFSET`] + region id,
    /// equals a face id or does not fit `Int32` (MSH files only).
    ///
    /// How to fix: keep face ids below the offset (the standard tags are at most
    /// [`aneumesh_core::MAX_FACE_ID`]).
    GmshPhysicalId { region: u32, physical: u64 },
    /// [`face_vtps_with`] or [`inp_with`] got face sides that are not those of the mesh.
    ///
    /// How to fix: pass the sides [`validate_sides`] found for the same mesh.
    OwnerCount { owners: usize, faces: usize },
}

impl fmt::Display for VolumeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VolumeError::CellConnLength { block, conn, expected } => write!(
                f,
                "cell block {block} has {conn} node ids where its cell count needs {expected}; push each cell's nodes with its region id"
            ),
            VolumeError::FaceConnLength { block, conn, expected } => write!(
                f,
                "face block {block} has {conn} node ids where its face count needs {expected}; push each face's nodes with its face id"
            ),
            VolumeError::CellNodeOutOfRange { cell, node } => {
                write!(f, "cell {cell} refers to node {node}, which does not exist")
            }
            VolumeError::FaceNodeOutOfRange { face, node } => {
                write!(f, "face {face} refers to node {node}, which does not exist")
            }
            VolumeError::NonFinite { node } => write!(
                f,
                "node {node} has a NaN or infinite coordinate; the geometry stage produced an invalid mesh"
            ),
            VolumeError::BadRegionId { cell, id } => write!(
                f,
                "cell {cell} has region id {id}; region ids must be positive and fit in Int32"
            ),
            VolumeError::BadFaceId { face, id } => write!(
                f,
                "face {face} has face id {id}; face ids must be positive and fit in Int32"
            ),
            VolumeError::TooLarge { what, count } => write!(
                f,
                "{count} {what} exceed what Int32 ids can number; coarsen the mesh"
            ),
            VolumeError::NoCells => write!(
                f,
                "the volume mesh has no cells; volume formats need at least one cell"
            ),
            VolumeError::BadName { what, id, name } => write!(
                f,
                "{what} id {id} is named {name:?}; names must be 1 to 80 ASCII letters, digits or `_`, starting with a letter"
            ),
            VolumeError::DuplicateName { what, ids, name } => write!(
                f,
                "{what} ids {} and {} are both named {name:?} (ignoring case); names must be unique",
                ids.0, ids.1
            ),
            VolumeError::DegenerateFace { face, face_id } => write!(
                f,
                "face {face} (face id {face_id}) repeats a corner node"
            ),
            VolumeError::FaceNotOnCell { face, face_id, corners } => write!(
                f,
                "face {face} (face id {face_id}, corner nodes {corners:?}) is not a face of any cell; tagged faces must be faces of the mesh"
            ),
            VolumeError::FaceInward { face, face_id, cell } => write!(
                f,
                "face {face} (face id {face_id}) points into cell {cell} and no cell lies on its other side; reverse its corner order so that it points out of the mesh"
            ),
            VolumeError::OwnerCount { owners, faces } => write!(
                f,
                "face sides for {owners} faces were given for a mesh with {faces} tagged faces (or on cells it lacks); pass the sides found for this mesh"
            ),
            VolumeError::GmshPhysicalId { region, physical } => write!(
                f,
                "region {region}'s Gmsh physical volume id {physical} equals a face id or exceeds Int32; face ids must stay below {}",
                aneumesh_core::GMSH_VOLUME_OFFSET
            ),
        }
    }
}

impl std::error::Error for VolumeError {}

/// Checks everything the writers rely on: the structural checks every writer makes, the
/// names, and that every face has an owner cell (which [`face_vtp`] and [`inp`] need).
pub fn validate(m: &VolumeMesh, names: &Names) -> Result<(), VolumeError> {
    validate_sides(m, names).map(|_| ())
}

/// [`validate`], returning both sides of every tagged face (for [`face_vtps_with`] and
/// [`inp_with`], so that a caller that checks the mesh first finds them once).
pub fn validate_sides(m: &VolumeMesh, names: &Names) -> Result<FaceSides, VolumeError> {
    check_structure(m)?;
    check_names(m, names)?;
    owner::sides_and_crossing(m).map(|(sides, crossed)| FaceSides(sides, crossed))
}

/// Both sides of every tagged face of a mesh, in global face order: the owner, and the first
/// cell on the other side (`None` for a boundary face), as [`validate_sides`] finds them.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceSides(
    pub(crate) Vec<(FaceOwner, Option<FaceOwner>)>,
    /// Whether a cell has a tagged face's corners in a crossed order (see
    /// `owner::sides_and_crossing`), which [`msh41_with`] must then see for itself.
    pub(crate) bool,
);

impl FaceSides {
    /// The owner of each tagged face, in global face order.
    pub fn owners(&self) -> impl Iterator<Item = FaceOwner> + '_ {
        self.0.iter().map(|s| s.0)
    }

    /// Whether these are one per tagged face of `m`, on cells of `m` (the sides of another mesh
    /// would make a writer index out of range).
    pub(crate) fn check(&self, m: &VolumeMesh) -> Result<(), VolumeError> {
        let cells = m.cell_count() as u32;
        let fits = |o: &FaceOwner| o.cell < cells;
        if self.0.len() != m.face_count() || !self.0.iter().all(|(o, other)| fits(o) && other.as_ref().is_none_or(fits))
        {
            return Err(VolumeError::OwnerCount { owners: self.0.len(), faces: m.face_count() });
        }
        Ok(())
    }
}

/// Block lengths, node indices, coordinates, ids and sizes; everything but names and owners.
pub(crate) fn check_structure(m: &VolumeMesh) -> Result<(), VolumeError> {
    check_nodes(m)?;
    let n = m.nodes.len();
    let mut cell = 0;
    for (block, b) in m.cells.iter().enumerate() {
        let expected = b.kind.nodes() * b.region.len();
        if b.conn.len() != expected {
            return Err(VolumeError::CellConnLength { block, conn: b.conn.len(), expected });
        }
        if block_is_valid(&b.conn, &b.region, n) {
            cell += b.region.len(); // the common case, in one vectorized pass
            continue;
        }
        for (c, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.region) {
            if let Some(&node) = c.iter().find(|&&v| v as usize >= n) {
                return Err(VolumeError::CellNodeOutOfRange { cell, node });
            }
            if id == 0 || id > i32::MAX as u32 {
                return Err(VolumeError::BadRegionId { cell, id });
            }
            cell += 1;
        }
    }
    if cell == 0 {
        return Err(VolumeError::NoCells);
    }
    let face = check_faces(m)?;
    // MSH 2.2 numbers cells and faces together with `int` element ids.
    if cell + face > i32::MAX as usize {
        return Err(VolumeError::TooLarge { what: "cells and faces", count: cell + face });
    }
    Ok(())
}

/// The node count fits `Int32` and every coordinate is finite.
pub(crate) fn check_nodes(m: &VolumeMesh) -> Result<(), VolumeError> {
    let n = m.nodes.len();
    if n > i32::MAX as usize {
        return Err(VolumeError::TooLarge { what: "nodes", count: n });
    }
    if let Some(node) = m.nodes.iter().position(|p| !p.is_finite()) {
        return Err(VolumeError::NonFinite { node });
    }
    Ok(())
}

/// The face blocks' lengths, node indices, ids and corners; returns the face count.
pub(crate) fn check_faces(m: &VolumeMesh) -> Result<usize, VolumeError> {
    let n = m.nodes.len();
    let mut face = 0;
    for (block, b) in m.faces.iter().enumerate() {
        let expected = b.kind.nodes() * b.face_id.len();
        if b.conn.len() != expected {
            return Err(VolumeError::FaceConnLength { block, conn: b.conn.len(), expected });
        }
        let k = corner_count(b.kind);
        for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            if let Some(&node) = f.iter().find(|&&v| v as usize >= n) {
                return Err(VolumeError::FaceNodeOutOfRange { face, node });
            }
            if id == 0 || id > i32::MAX as u32 {
                return Err(VolumeError::BadFaceId { face, id });
            }
            let c = &f[..k];
            if (1..k).any(|i| c[..i].contains(&c[i])) {
                return Err(VolumeError::DegenerateFace { face, face_id: id });
            }
            face += 1;
        }
    }
    Ok(face)
}

/// Whether every node index of a block is below `n` and every id is a valid region or face id:
/// min and max folds the compiler vectorizes, where the per-cell search that names the first
/// defect costs a branch per value.
fn block_is_valid(conn: &[u32], ids: &[u32], n: usize) -> bool {
    let max_node = conn.iter().fold(0, |a, &v| a.max(v));
    let (lo, hi) = ids.iter().fold((u32::MAX, 0), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    (conn.is_empty() || (max_node as usize) < n) && (ids.is_empty() || (lo > 0 && hi <= i32::MAX as u32))
}

/// A name every target format accepts as it is: Abaqus labels (at most 80 characters, starting
/// with a letter, no commas or spaces) and Gmsh's quoted physical names (no quotes).
pub(crate) fn is_plain_name(name: &str) -> bool {
    let b = name.as_bytes();
    !b.is_empty()
        && b.len() <= 80
        && b[0].is_ascii_alphabetic()
        && b.iter().all(|&c| c.is_ascii_alphanumeric() || c == b'_')
}

pub(crate) fn check_names(m: &VolumeMesh, names: &Names) -> Result<(), VolumeError> {
    let check = |what: &'static str, ids: Vec<u32>, name_of: &dyn Fn(u32) -> String| {
        let mut seen: Vec<(String, u32)> = Vec::with_capacity(ids.len());
        for id in ids {
            let name = name_of(id);
            if !is_plain_name(&name) {
                return Err(VolumeError::BadName { what, id, name });
            }
            seen.push((name.to_ascii_lowercase(), id));
        }
        // Sorting by (name, id) puts equal names next to each other, lower id first.
        seen.sort();
        for w in seen.windows(2) {
            if w[0].0 == w[1].0 {
                return Err(VolumeError::DuplicateName { what, ids: (w[0].1, w[1].1), name: name_of(w[1].1) });
            }
        }
        Ok(())
    };
    check("region", m.region_ids(), names.region)?;
    check("face", m.face_ids(), names.face)
}

/// Corner nodes of a face: the nodes that define it (a `Tri6`'s mid-edge nodes are not).
pub(crate) fn corner_count(kind: FaceKind) -> usize {
    match kind {
        FaceKind::Tri3 | FaceKind::Tri6 => 3,
        FaceKind::Quad4 => 4,
    }
}

/// Permutation from our node order to Gmsh's: `gmsh[i] = ours[perm[i]]`.
pub(crate) fn gmsh_order(kind: CellKind) -> &'static [usize] {
    match kind {
        CellKind::Tet4 => &[0, 1, 2, 3],
        // VTK's mid-edge order (01, 12, 02, 03, 13, 23) against Gmsh's (01, 12, 02, 03, 23, 13).
        CellKind::Tet10 => &[0, 1, 2, 3, 4, 5, 6, 7, 9, 8],
        CellKind::Hex8 => &[0, 1, 2, 3, 4, 5, 6, 7],
        CellKind::Wedge6 => &[0, 1, 2, 3, 4, 5],
    }
}

/// Permutation from our node order to VTK's: `vtk[i] = ours[perm[i]]`.
pub(crate) fn vtk_order(kind: CellKind) -> &'static [usize] {
    match kind {
        CellKind::Tet4 => &[0, 1, 2, 3],
        CellKind::Tet10 => &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9],
        CellKind::Hex8 => &[0, 1, 2, 3, 4, 5, 6, 7],
        // The vtkWedge documentation says the normal of triangle 0-1-2 points away from 3-4-5,
        // the reverse of Gmsh's (and our) prism, and meshio converts accordingly. VTK's code
        // disagrees with its documentation: with our order, VTK 9.7's vtkCellValidator calls
        // the wedge valid, every face vtkWedge::GetFace returns points outward and
        // vtkCellSizeFilter gives a positive volume, while the documented order is flagged
        // WrongOrientation with all faces inward and a negative volume (checked by hand; the
        // vtk-examples project corrected the same mismatch for the quadratic wedge in 2025).
        // A solver reading VTK files goes by VTK's code, so wedges are written unchanged.
        CellKind::Wedge6 => &[0, 1, 2, 3, 4, 5],
    }
}

/// `(global index of the first cell of each block)`, for numbering cells in global order.
pub(crate) fn block_starts(m: &VolumeMesh) -> Vec<usize> {
    let mut start = 0;
    m.cells
        .iter()
        .map(|b| {
            let s = start;
            start += b.region.len();
            s
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use aneumesh_core::{CellBlock, DVec3, FaceBlock};

    fn tet() -> VolumeMesh {
        VolumeMesh {
            nodes: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            cells: vec![CellBlock { kind: CellKind::Tet4, conn: vec![0, 1, 2, 3], region: vec![1] }],
            faces: vec![FaceBlock { kind: FaceKind::Tri3, conn: vec![0, 2, 1], face_id: vec![11] }],
        }
    }

    #[test]
    fn validate_reports_each_defect() {
        let ok = Names::STANDARD;
        assert_eq!(validate(&tet(), &ok), Ok(()));

        let mut m = tet();
        m.cells[0].conn.pop();
        assert!(matches!(validate(&m, &ok), Err(VolumeError::CellConnLength { block: 0, conn: 3, expected: 4 })));

        let mut m = tet();
        m.cells[0].conn[2] = 4;
        assert_eq!(validate(&m, &ok), Err(VolumeError::CellNodeOutOfRange { cell: 0, node: 4 }));

        let mut m = tet();
        m.nodes[3].y = f64::NAN;
        assert_eq!(validate(&m, &ok), Err(VolumeError::NonFinite { node: 3 }));

        let mut m = tet();
        m.cells[0].region[0] = 0;
        assert!(matches!(validate(&m, &ok), Err(VolumeError::BadRegionId { .. })));

        let mut m = tet();
        m.faces[0].face_id[0] = u32::MAX;
        assert!(matches!(validate(&m, &ok), Err(VolumeError::BadFaceId { .. })));

        let mut m = tet();
        m.faces[0].conn = vec![0, 2, 2];
        assert!(matches!(validate(&m, &ok), Err(VolumeError::DegenerateFace { .. })));

        let mut m = tet();
        m.cells.clear();
        assert_eq!(validate(&m, &ok), Err(VolumeError::NoCells));

        // Reversed, the face points into its only cell.
        let mut m = tet();
        m.faces[0].conn = vec![0, 1, 2];
        assert_eq!(validate(&m, &ok), Err(VolumeError::FaceInward { face: 0, face_id: 11, cell: 0 }));

        // Three nodes that are no face of any cell.
        let mut m = tet();
        m.nodes.push(DVec3::ONE);
        m.faces[0].conn = vec![0, 1, 4];
        assert!(matches!(validate(&m, &ok), Err(VolumeError::FaceNotOnCell { .. })));

        let spaced: &dyn Fn(u32) -> String = &|_| "lumen wall".to_string();
        let names = Names { region: &default_region_name, face: spaced };
        assert!(matches!(validate(&tet(), &names), Err(VolumeError::BadName { what: "face", .. })));

        let mut m = tet();
        m.cells[0].conn.extend([0, 1, 3, 2]);
        m.cells[0].region.push(3);
        let same: &dyn Fn(u32) -> String = &|id| {
            if id == 1 {
                "Wall".into()
            } else {
                "wall".into()
            }
        };
        let names = Names { region: same, face: &default_face_name };
        assert!(matches!(check_names(&m, &names), Err(VolumeError::DuplicateName { what: "region", ids: (1, 3), .. })));
    }

    #[test]
    fn plain_names() {
        assert!(is_plain_name("lumen_inlet"));
        assert!(is_plain_name("region_12"));
        for bad in ["", "_x", "1a", "a b", "a\"b", "a,b", "é", &"a".repeat(81)] {
            assert!(!is_plain_name(bad), "{bad:?}");
        }
    }

    #[test]
    fn orders_are_involutive_permutations() {
        for kind in [CellKind::Tet4, CellKind::Tet10, CellKind::Hex8, CellKind::Wedge6] {
            for p in [gmsh_order(kind), vtk_order(kind)] {
                let mut s = p.to_vec();
                s.sort();
                assert_eq!(s, (0..kind.nodes()).collect::<Vec<_>>());
                // Every conversion swaps pairs, so applying one twice gives the identity.
                assert!((0..p.len()).all(|i| p[p[i]] == i));
            }
        }
    }
}
