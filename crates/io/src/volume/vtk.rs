//! VTK volume formats: XML UnstructuredGrid (`.vtu`), one XML PolyData (`.vtp`) per tagged
//! face, and the legacy `UNSTRUCTURED_GRID`.
//!
//! The arrays are the ones SimVascular and svMultiPhysics read: on the volume `ModelRegionID`
//! (the region of each cell), `GlobalElementID` (1-based global cell number) and
//! `GlobalNodeID` (1-based node number); on a face file `ModelFaceID`, `GlobalNodeID` (the
//! volume's node number, so a face node is found in the volume) and `GlobalElementID` (the
//! volume cell that owns the face, see [`super::FaceOwner`]).
//!
//! The XML array writer mirrors the surface VTP writer of [`crate::vtp`] (same layout, same
//! `UInt64` headers and base64 binary), extended by the `UInt8` cell types and by ASCII rows of
//! varying length (one cell per row).

use super::owner::owners_unchecked;
use super::{check_faces, check_nodes, check_structure, corner_count, vtk_order, FaceOwner, FaceSides, VolumeError};
use crate::num::push_int;
use crate::vtkdata::{data_array, push_row, vtk_file_open, Rows, Value, ROW};
use aneumesh_core::{CellBlock, CellKind, VolumeMesh};

/// VTK cell type numbers.
fn vtk_type(kind: CellKind) -> u8 {
    match kind {
        CellKind::Tet4 => 10,   // VTK_TETRA
        CellKind::Tet10 => 24,  // VTK_QUADRATIC_TETRA
        CellKind::Hex8 => 12,   // VTK_HEXAHEDRON
        CellKind::Wedge6 => 13, // VTK_WEDGE
    }
}

/// The cell arrays of the whole mesh, converted once to the types written, so that every
/// encoding is built from the very same values.
struct CellArrays {
    points: Vec<f64>,
    connectivity: Vec<i64>,
    offsets: Vec<i64>,
    types: Vec<u8>,
    region: Vec<i32>,
    global_element_id: Vec<i32>,
    global_node_id: Vec<i32>,
}

impl CellArrays {
    /// Requires [`check_structure`]: every id and count fits `i32`.
    fn new(m: &VolumeMesh) -> CellArrays {
        let c = m.cell_count();
        let mut a = CellArrays {
            points: m.nodes.iter().flat_map(|p| p.to_array()).collect(),
            connectivity: Vec::with_capacity(m.cells.iter().map(|b| b.conn.len()).sum()),
            offsets: Vec::with_capacity(c),
            types: Vec::with_capacity(c),
            region: Vec::with_capacity(c),
            global_element_id: (1..=c as i32).collect(),
            global_node_id: (1..=m.nodes.len() as i32).collect(),
        };
        for b in &m.cells {
            let perm = vtk_order(b.kind);
            for (cell, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.region) {
                a.connectivity.extend(perm.iter().map(|&p| cell[p] as i64));
                a.offsets.push(a.connectivity.len() as i64);
                a.types.push(vtk_type(b.kind));
                a.region.push(id as i32);
            }
        }
        a
    }
}

/// VTK XML UnstructuredGrid (`VTKFile` version 1.0, `LittleEndian`, `header_type="UInt64"`):
/// `Points` `Float64`; `Cells` `connectivity` and `offsets` `Int64` and `types` `UInt8`
/// (10 tet, 24 quadratic tet, 12 hexahedron, 13 wedge; node orders as VTK's code defines them,
/// which for the wedge is our order, see the module docs of [`super`]); `CellData`
/// `ModelRegionID` and `GlobalElementID` (`1..=c` in global cell order) and `PointData`
/// `GlobalNodeID` (`1..=n`), all `Int32`. Cells only: the tagged faces go to [`face_vtp`]
/// files.
///
/// `binary == true` writes `format="binary"` arrays (inline base64, as [`crate::vtp`]).
///
/// # Errors
///
/// What the structural checks of [`super::validate`] find.
pub fn vtu(m: &VolumeMesh, binary: bool) -> Result<String, VolumeError> {
    check_structure(m)?;
    let a = CellArrays::new(m);
    let n = m.nodes.len();
    let c = m.cell_count();
    let mut out = String::with_capacity(1024 + 64 * n + 64 * c);

    vtk_file_open(&mut out, "UnstructuredGrid");
    out.push_str("  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"");
    push_int(&mut out, n);
    out.push_str("\" NumberOfCells=\"");
    push_int(&mut out, c);
    out.push_str("\">\n");

    out.push_str("      <PointData Scalars=\"GlobalNodeID\">\n");
    let every = Rows::Every(ROW);
    data_array(&mut out, binary, "Int32", "GlobalNodeID", 1, every, &a.global_node_id);
    out.push_str("      </PointData>\n");

    out.push_str("      <CellData Scalars=\"ModelRegionID\">\n");
    data_array(&mut out, binary, "Int32", "ModelRegionID", 1, every, &a.region);
    let gid = &a.global_element_id;
    data_array(&mut out, binary, "Int32", "GlobalElementID", 1, every, gid);
    out.push_str("      </CellData>\n");

    out.push_str("      <Points>\n");
    data_array(&mut out, binary, "Float64", "Points", 3, Rows::Every(3), &a.points);
    out.push_str("      </Points>\n");

    out.push_str("      <Cells>\n");
    let per_cell = Rows::Ends(&a.offsets);
    data_array(&mut out, binary, "Int64", "connectivity", 1, per_cell, &a.connectivity);
    data_array(&mut out, binary, "Int64", "offsets", 1, every, &a.offsets);
    data_array(&mut out, binary, "UInt8", "types", 1, every, &a.types);
    out.push_str("      </Cells>\n");

    out.push_str("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    Ok(out)
}

/// The faces tagged `face_id` as VTK XML PolyData, the layout SimVascular and svMultiPhysics
/// read for a `mesh-surfaces` file: the face set's own points (the volume nodes it uses, in
/// ascending node order), `Polys` (triangles and quads in global face order), `PointData`
/// `GlobalNodeID` (volume node number + 1) and `CellData` `ModelFaceID` (= `face_id`) and
/// `GlobalElementID` (the global number + 1 of the cell that owns the face, see
/// [`super::FaceOwner`]; for an interface face, the cell of the inner region), all `Int32`.
///
/// A quadratic triangle (`Tri6`) is written as its three corners: PolyData holds only linear
/// polygons, and the solvers that read these files identify a face by its corner nodes and its
/// parent element anyway. Its mid-edge nodes are therefore not among the file's points.
///
/// A `face_id` the mesh does not have gives a valid file with no points and no polygons.
///
/// # Errors
///
/// What the structural checks of [`super::validate`] find, or a face without an owner.
pub fn face_vtp(m: &VolumeMesh, face_id: u32, binary: bool) -> Result<String, VolumeError> {
    check_structure(m)?;
    let owners = owners_unchecked(m)?;
    Ok(face_vtp_with(m, &owners, face_id, binary, &mut vec![u32::MAX; m.nodes.len()]))
}

/// [`face_vtp`] for every face id of the mesh, ascending: `(face id, file)`. Finds the owners
/// once for all files, where calling [`face_vtp`] per id would find them once per file.
///
/// # Errors
///
/// As [`face_vtp`].
pub fn face_vtps(m: &VolumeMesh, binary: bool) -> Result<Vec<(u32, String)>, VolumeError> {
    check_structure(m)?;
    let owners = owners_unchecked(m)?;
    Ok(face_vtps_of(m, &owners, binary))
}

/// [`face_vtps`] with the sides [`super::validate_sides`] found, so that a caller that
/// validates the mesh first does not find the owners twice.
///
/// The files read the nodes, the faces and the sides, never the cells, so only those are
/// checked here (the cells were, by whoever found the sides).
///
/// # Errors
///
/// What the structural checks of the nodes and faces find, or [`VolumeError::OwnerCount`]
/// when `sides` are not those of `m`.
pub fn face_vtps_with(m: &VolumeMesh, sides: &FaceSides, binary: bool) -> Result<Vec<(u32, String)>, VolumeError> {
    check_nodes(m)?;
    check_faces(m)?;
    sides.check(m)?;
    let owners: Vec<FaceOwner> = sides.owners().collect();
    Ok(face_vtps_of(m, &owners, binary))
}

/// Every face VTP, with a node-to-point map shared by all of them.
fn face_vtps_of(m: &VolumeMesh, owners: &[FaceOwner], binary: bool) -> Vec<(u32, String)> {
    let mut local = vec![u32::MAX; m.nodes.len()];
    m.face_ids().into_iter().map(|id| (id, face_vtp_with(m, owners, id, binary, &mut local))).collect()
}

/// `local` maps nodes to the file's points: `u32::MAX` for every node on entry and on return.
fn face_vtp_with(m: &VolumeMesh, owners: &[FaceOwner], face_id: u32, binary: bool, local: &mut [u32]) -> String {
    // The selected faces' corners (in global face order) and owners.
    let mut polys: Vec<u32> = Vec::new();
    let mut offsets: Vec<i64> = Vec::new();
    let mut owner_ids: Vec<i32> = Vec::new();
    let mut face = 0;
    for b in &m.faces {
        let k = corner_count(b.kind);
        for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            if id == face_id {
                polys.extend_from_slice(&f[..k]);
                offsets.push(polys.len() as i64);
                owner_ids.push(owners[face].cell as i32 + 1);
            }
            face += 1;
        }
    }
    // The used nodes ascending, by marking them and scanning the marked range (a face tag's
    // nodes are numbered close together): no sort, no search per corner.
    for &v in &polys {
        local[v as usize] = 0;
    }
    let lo = polys.iter().min().map_or(0, |&v| v as usize);
    let hi = polys.iter().max().map_or(0, |&v| v as usize + 1);
    let mut used: Vec<u32> = Vec::new();
    for (v, slot) in local[lo..hi].iter_mut().enumerate().filter(|(_, s)| **s == 0) {
        *slot = used.len() as u32;
        used.push((lo + v) as u32);
    }
    let connectivity: Vec<i64> = polys.iter().map(|&v| i64::from(local[v as usize])).collect();
    for &v in &used {
        local[v as usize] = u32::MAX;
    }
    let points: Vec<f64> = used.iter().flat_map(|&v| m.nodes[v as usize].to_array()).collect();
    let global_node_id: Vec<i32> = used.iter().map(|&v| v as i32 + 1).collect();
    let model_face_id: Vec<i32> = vec![face_id as i32; offsets.len()];

    let mut out = String::with_capacity(1024 + 64 * used.len() + 64 * offsets.len());
    vtk_file_open(&mut out, "PolyData");
    out.push_str("  <PolyData>\n    <Piece NumberOfPoints=\"");
    push_int(&mut out, used.len());
    out.push_str("\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"");
    push_int(&mut out, offsets.len());
    out.push_str("\">\n");

    let every = Rows::Every(ROW);
    out.push_str("      <PointData Scalars=\"GlobalNodeID\">\n");
    data_array(&mut out, binary, "Int32", "GlobalNodeID", 1, every, &global_node_id);
    out.push_str("      </PointData>\n");

    out.push_str("      <CellData Scalars=\"ModelFaceID\">\n");
    data_array(&mut out, binary, "Int32", "ModelFaceID", 1, every, &model_face_id);
    data_array(&mut out, binary, "Int32", "GlobalElementID", 1, every, &owner_ids);
    out.push_str("      </CellData>\n");

    out.push_str("      <Points>\n");
    data_array(&mut out, binary, "Float64", "Points", 3, Rows::Every(3), &points);
    out.push_str("      </Points>\n");

    out.push_str("      <Polys>\n");
    let per_face = Rows::Ends(&offsets);
    data_array(&mut out, binary, "Int64", "connectivity", 1, per_face, &connectivity);
    data_array(&mut out, binary, "Int64", "offsets", 1, every, &offsets);
    out.push_str("      </Polys>\n");

    out.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    out
}

/// Legacy VTK bytes: text keywords, then values as text rows or big-endian binary.
struct Legacy {
    buf: Vec<u8>,
    binary: bool,
}

impl Legacy {
    fn line(&mut self, s: &str) {
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(b'\n');
    }

    /// One data block of `rows` values per line, straight from an iterator (no array of the
    /// values first); in binary followed by a newline, as VTK's own writer ends them.
    fn stream<T: Value>(&mut self, values: impl Iterator<Item = T>, per_row: usize) {
        let mut in_row = 0;
        for x in values {
            if self.binary {
                x.push_be(&mut self.buf);
                continue;
            }
            if in_row > 0 {
                self.buf.push(b' ');
            }
            x.push_text(&mut self.buf);
            in_row += 1;
            if in_row == per_row {
                self.buf.push(b'\n');
                in_row = 0;
            }
        }
        // Binary blocks end with a newline; an ASCII block ends its last, partial row.
        if self.binary || in_row > 0 {
            self.buf.push(b'\n');
        }
    }

    /// `CELLS`: per cell its node count and its nodes in VTK's order, a line per cell.
    /// Requires [`check_structure`]: every id and count fits `i32`.
    fn cells(&mut self, m: &VolumeMesh) {
        let mut row = [0i32; 11];
        for b in &m.cells {
            let perm = vtk_order(b.kind);
            row[0] = perm.len() as i32;
            for cell in b.conn.chunks_exact(b.kind.nodes()) {
                for (slot, &p) in row[1..].iter_mut().zip(perm) {
                    *slot = cell[p] as i32;
                }
                let row = &row[..perm.len() + 1];
                if self.binary {
                    row.iter().for_each(|x| x.push_be(&mut self.buf));
                } else {
                    push_row(&mut self.buf, row);
                }
            }
        }
        if self.binary {
            self.buf.push(b'\n');
        }
    }
}

/// Legacy VTK (`# vtk DataFile Version 3.0`), `DATASET UNSTRUCTURED_GRID`: `POINTS n double`,
/// `CELLS` (count-prefixed connectivity, VTK node order) and `CELL_TYPES` as in [`vtu`], then
/// `CELL_DATA` with `SCALARS ModelRegionID int 1` and a `FIELD` holding the `int` array
/// `GlobalElementID`, and `POINT_DATA` with `SCALARS GlobalNodeID int 1`.
///
/// `binary == true` writes `BINARY`: the keywords stay text, the values are big-endian (as
/// the legacy format requires), `int` 4 bytes and `double` 8, each block followed by a newline.
///
/// # Errors
///
/// What the structural checks of [`super::validate`] find.
pub fn vtk_volume(m: &VolumeMesh, binary: bool) -> Result<Vec<u8>, VolumeError> {
    check_structure(m)?;
    let n = m.nodes.len();
    let c = m.cell_count();
    let mut out = Legacy { buf: Vec::with_capacity(512 + 64 * n + 64 * c), binary };
    out.line("# vtk DataFile Version 3.0");
    out.line("aneumesh volume mesh, units mm");
    out.line(if binary { "BINARY" } else { "ASCII" });
    out.line("DATASET UNSTRUCTURED_GRID");

    out.line(&format!("POINTS {n} double"));
    out.stream(m.nodes.iter().flat_map(|p| p.to_array()), 3);

    // The size counts every integer of the section: per cell its node count and its nodes
    // (VTK's order). Every array is written from the blocks as it is walked: building the
    // `int` arrays first would cost more to allocate and fill than to print.
    let size: usize = m.cells.iter().map(|b| b.region.len() + b.conn.len()).sum();
    out.line(&format!("CELLS {c} {size}"));
    out.cells(m);
    out.line(&format!("CELL_TYPES {c}"));
    let per_cell =
        |f: fn(&CellBlock, u32) -> i32| m.cells.iter().flat_map(move |b| b.region.iter().map(move |&id| f(b, id)));
    out.stream(per_cell(|b, _| i32::from(vtk_type(b.kind))), ROW);

    out.line(&format!("CELL_DATA {c}"));
    out.line("SCALARS ModelRegionID int 1");
    out.line("LOOKUP_TABLE default");
    out.stream(per_cell(|_, id| id as i32), ROW);
    // VTK's legacy reader keeps only the first SCALARS of a section as the active scalars, so
    // the second cell array goes into a FIELD, which it always reads.
    out.line("FIELD FieldData 1");
    out.line(&format!("GlobalElementID 1 {c} int"));
    out.stream(1..=c as i32, ROW);

    out.line(&format!("POINT_DATA {n}"));
    out.line("SCALARS GlobalNodeID int 1");
    out.line("LOOKUP_TABLE default");
    out.stream(1..=n as i32, ROW);
    Ok(out.buf)
}
