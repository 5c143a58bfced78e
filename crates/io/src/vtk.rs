//! VTK: the legacy ASCII format and XML PolyData (`.vtp`).
//!
//! Both carry the arrays SimVascular and svMultiPhysics look for on a boundary surface:
//! `ModelFaceID` (the face tag of each triangle), `GlobalElementID` (1-based triangle number)
//! and `GlobalNodeID` (the vertex's 1-based id in the model-wide pool, equal on both sides of
//! a region interface).

use crate::num::push_int;
use crate::vtkdata::{data_array, push_row, vtk_file_open, Rows, ROW};
use crate::{Surface, SurfaceError};

/// The arrays of one surface, converted once to the types written, so that the ASCII and
/// binary encodings (and the legacy file) are built from the very same values.
struct Arrays {
    points: Vec<f64>,
    connectivity: Vec<i64>,
    offsets: Vec<i64>,
    model_face_id: Vec<i32>,
    global_element_id: Vec<i32>,
    global_node_id: Vec<i32>,
}

impl Arrays {
    /// Requires a validated surface: validation guarantees every id fits `i32`.
    fn new(s: &Surface) -> Arrays {
        let m = s.mesh;
        let to_i32 = |x: u32| i32::try_from(x).expect("validate() bounds ids to Int32");
        Arrays {
            points: m.positions.iter().flat_map(|p| p.to_array()).collect(),
            connectivity: m.triangles.iter().flatten().map(|&v| v as i64).collect(),
            offsets: (1..=m.triangles.len() as i64).map(|t| 3 * t).collect(),
            model_face_id: m.face_ids.iter().map(|&f| to_i32(f)).collect(),
            global_element_id: (1..=m.triangles.len()).map(|t| to_i32(t as u32)).collect(),
            global_node_id: s.global_node_ids.iter().map(|&g| to_i32(g)).collect(),
        }
    }
}

/// Legacy VTK (`# vtk DataFile Version 3.0`), ASCII, `DATASET UNSTRUCTURED_GRID` of
/// triangles: `POINTS n double`, `CELLS` and `CELL_TYPES` (5), then `CELL_DATA` with `SCALARS ModelFaceID int 1` and a `FIELD` holding the
/// `int` array `GlobalElementID`, and `POINT_DATA` with `SCALARS GlobalNodeID int 1`; both
/// scalars with `LOOKUP_TABLE default`.
///
/// Version 3.0 is chosen over 5.1 because every VTK reader since the format's beginning reads
/// it, including the small hand-written parsers in many solver pre-processors.
///
/// # Errors
///
/// What [`Surface::validate`] finds.
pub fn vtk_legacy(s: &Surface) -> Result<String, SurfaceError> {
    s.validate()?;
    let a = Arrays::new(s);
    let n = s.mesh.positions.len();
    let m = s.mesh.triangles.len();
    let mut out = String::with_capacity(256 + 64 * n + 40 * m);

    out.push_str("# vtk DataFile Version 3.0\n");
    // The title line is free text (at most 256 characters); it names the region and the units.
    out.push_str("aneumesh ");
    out.push_str(s.name);
    // UNSTRUCTURED_GRID of triangles (cell type 5) rather than POLYDATA: the same surface for
    // ParaView and VTK, and the only legacy dataset meshio reads.
    out.push_str(" surface, units mm\nASCII\nDATASET UNSTRUCTURED_GRID\n");

    out.push_str("POINTS ");
    push_int(&mut out, n);
    out.push_str(" double\n");
    for p in a.points.chunks_exact(3) {
        push_row(&mut out, p);
    }

    out.push_str("CELLS ");
    push_int(&mut out, m);
    out.push(' ');
    // The size counts every integer of the section: the vertex count plus three indices.
    push_int(&mut out, 4 * m as u64);
    out.push('\n');
    for t in a.connectivity.chunks_exact(3) {
        out.push_str("3 ");
        push_row(&mut out, t);
    }
    out.push_str("CELL_TYPES ");
    push_int(&mut out, m);
    out.push('\n');
    for _ in 0..m {
        out.push_str("5\n");
    }

    out.push_str("CELL_DATA ");
    push_int(&mut out, m);
    out.push('\n');
    push_legacy_scalars(&mut out, "ModelFaceID", &a.model_face_id);
    // VTK's legacy reader keeps only the first SCALARS of a section unless told otherwise, so
    // the second cell array goes into a FIELD, which it always reads.
    out.push_str("FIELD FieldData 1\nGlobalElementID 1 ");
    push_int(&mut out, m);
    out.push_str(" int\n");
    for row in a.global_element_id.chunks(ROW) {
        push_row(&mut out, row);
    }

    out.push_str("POINT_DATA ");
    push_int(&mut out, n);
    out.push('\n');
    push_legacy_scalars(&mut out, "GlobalNodeID", &a.global_node_id);
    Ok(out)
}

fn push_legacy_scalars(out: &mut String, name: &str, values: &[i32]) {
    out.push_str("SCALARS ");
    out.push_str(name);
    out.push_str(" int 1\nLOOKUP_TABLE default\n");
    for row in values.chunks(ROW) {
        push_row(out, row);
    }
}

/// VTK XML PolyData (`VTKFile` version 1.0, `byte_order="LittleEndian"`,
/// `header_type="UInt64"`): `Points` as `Float64`, `Polys` `connectivity` and `offsets` as
/// `Int64`, `CellData` `ModelFaceID` and `GlobalElementID` and `PointData` `GlobalNodeID` as
/// `Int32`.
///
/// `binary == false` writes `format="ascii"`. `binary == true` writes `format="binary"`: each
/// array inline as base64 of an 8-byte little-endian byte count (the `UInt64` header VTK
/// expects before uncompressed data) followed by the little-endian values, header and data in
/// one base64 stream, as VTK's own writer produces it. Binary files are about half the size
/// and are exact as well; ASCII files can be read and diffed.
///
/// # Errors
///
/// What [`Surface::validate`] finds.
pub fn vtp(s: &Surface, binary: bool) -> Result<String, SurfaceError> {
    s.validate()?;
    let a = Arrays::new(s);
    let n = s.mesh.positions.len();
    let m = s.mesh.triangles.len();
    let mut out = String::with_capacity(1024 + 64 * n + 48 * m);
    vtk_file_open(&mut out, "PolyData");
    out.push_str("  <PolyData>\n");
    out.push_str("    <Piece NumberOfPoints=\"");
    push_int(&mut out, n);
    out.push_str("\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"");
    push_int(&mut out, m);
    out.push_str("\">\n");

    out.push_str("      <PointData Scalars=\"GlobalNodeID\">\n");
    data_array(&mut out, binary, "Int32", "GlobalNodeID", 1, Rows::Every(ROW), &a.global_node_id);
    out.push_str("      </PointData>\n");

    out.push_str("      <CellData Scalars=\"ModelFaceID\">\n");
    data_array(&mut out, binary, "Int32", "ModelFaceID", 1, Rows::Every(ROW), &a.model_face_id);
    data_array(&mut out, binary, "Int32", "GlobalElementID", 1, Rows::Every(ROW), &a.global_element_id);
    out.push_str("      </CellData>\n");

    out.push_str("      <Points>\n");
    data_array(&mut out, binary, "Float64", "Points", 3, Rows::Every(3), &a.points);
    out.push_str("      </Points>\n");

    out.push_str("      <Polys>\n");
    // The connectivity is one flat list of vertex ids (VTK reads it as a single-component
    // array); only its ASCII rows follow the triangles.
    data_array(&mut out, binary, "Int64", "connectivity", 1, Rows::Every(3), &a.connectivity);
    data_array(&mut out, binary, "Int64", "offsets", 1, Rows::Every(ROW), &a.offsets);
    out.push_str("      </Polys>\n");

    out.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    Ok(out)
}
