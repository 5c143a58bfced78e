//! SimVascular's `mesh-complete` layout, one folder per domain, as svMultiPhysics' FSI cases
//! read them (`tests/cases/fsi/pipe_RCR_3d/solver.xml` points `<Mesh_file_path>` at
//! `mesh/fluid/mesh-complete.mesh.vtu` and `<Face_file_path>` at
//! `mesh/fluid/mesh-surfaces/<face>.vtp`, and the same under `mesh/solid/`):
//!
//! ```text
//! mesh/<domain>/mesh-complete.mesh.vtu     the domain's cells, one cell type
//! mesh/<domain>/mesh-surfaces/<face>.vtp   one file per face tag of the domain's boundary
//! mesh/<domain>/walls_combined.vtp         the domain's lateral walls (every face but caps)
//! ```
//!
//! The domain's mesh is [`VolumeMesh::restrict`] to its regions, so its nodes and cells are
//! numbered `1..=n` and `1..=c` on their own (`GlobalNodeID`, `GlobalElementID`, which
//! svMultiPhysics requires to be exactly that in the mesh file), and its boundary faces are
//! oriented out of it: the fluid-solid interface (`lumen_wall`) is in both folders, on the
//! same coordinates, outward from each domain. A face file's `GlobalNodeID` is the domain
//! VTU's node number and its `GlobalElementID` the number of the domain cell owning the face.
//! Faces between two regions of one domain (`ilt_wall`) are inside it and get no file.
//!
//! svMultiPhysics takes a mesh's element type from its first cell, so a domain must have one
//! cell kind ([`MeshCompleteError::MixedKinds`]). PolyData holds only linear polygons, and
//! svMultiPhysics reads a `.vtu` face file by its cell type (22, `VTK_QUADRATIC_TRIANGLE`,
//! is its `TRI6`), so the faces of a quadratic mesh are written as UnstructuredGrid files,
//! `mesh-surfaces/<face>.vtu` and `walls_combined.vtu`, with 6-node triangles.

use super::owner::sides_unchecked;
use super::{check_structure, VolumeError};
use crate::num::push_int;
use crate::vtkdata::{data_array, vtk_file_open, Rows, ROW};
use aneumesh_core::{CellKind, FaceKind, FaceTag, VolumeMesh};
use std::fmt;

/// The folder the domains are written under (`mesh/fluid`, `mesh/solid`), as the examples.
pub const ROOT: &str = "mesh";

/// Why a domain cannot be written.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshCompleteError {
    /// The mesh fails the writers' checks.
    Volume(VolumeError),
    /// The domain has cells of several kinds (hexahedra and wedges): svMultiPhysics reads one
    /// element type per mesh.
    ///
    /// How to fix: mesh with tet4 or tet10.
    MixedKinds { domain: String, kinds: Vec<CellKind> },
    /// A face tag of the domain's boundary mixes face kinds (triangles and quadrilaterals).
    MixedFaceKinds { domain: String, face: String },
}

impl fmt::Display for MeshCompleteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshCompleteError::Volume(e) => e.fmt(f),
            MeshCompleteError::MixedKinds { domain, kinds } => {
                let k: Vec<String> = kinds.iter().map(|k| format!("{k:?}").to_lowercase()).collect();
                write!(
                    f,
                    "the {domain} domain has {} cells, and svMultiPhysics reads one cell type per mesh; use --volume tet4 or tet10",
                    k.join(" and ")
                )
            }
            MeshCompleteError::MixedFaceKinds { domain, face } => write!(
                f,
                "the {domain} domain's face {face} mixes triangles and quadrilaterals, and svMultiPhysics reads one face type per file; use --volume tet4 or tet10"
            ),
        }
    }
}

impl std::error::Error for MeshCompleteError {}

impl From<VolumeError> for MeshCompleteError {
    fn from(e: VolumeError) -> Self {
        MeshCompleteError::Volume(e)
    }
}

/// The cell kinds of a mesh, in block order, each once.
pub fn cell_kinds(m: &VolumeMesh) -> Vec<CellKind> {
    let mut kinds: Vec<CellKind> = Vec::new();
    for b in m.cells.iter().filter(|b| !b.region.is_empty()) {
        if !kinds.contains(&b.kind) {
            kinds.push(b.kind);
        }
    }
    kinds
}

/// One boundary face of a domain: its nodes (domain numbering), owner cell (0-based) and tag.
struct Face<'a> {
    kind: FaceKind,
    nodes: &'a [u32],
    owner: u32,
    id: u32,
}

/// The files of one domain, `(path under the run, bytes)`: the domain is `m` restricted to
/// `regions` and named `domain` (`fluid`, `solid`); `face_name` names face tags. An empty
/// selection gives no files.
///
/// # Errors
///
/// [`MeshCompleteError`]: the writers' structural checks, a face without an owner, several
/// cell kinds in the domain or several face kinds in one tag.
pub fn domain_files(
    m: &VolumeMesh,
    domain: &str,
    regions: &[u32],
    face_name: &dyn Fn(u32) -> String,
    binary: bool,
) -> Result<Vec<(String, Vec<u8>)>, MeshCompleteError> {
    let (d, _) = m.restrict(regions);
    if d.cells.is_empty() {
        return Ok(Vec::new());
    }
    let kinds = cell_kinds(&d);
    if kinds.len() > 1 {
        return Err(MeshCompleteError::MixedKinds { domain: domain.to_string(), kinds });
    }
    check_structure(&d)?;
    let sides = sides_unchecked(&d)?;
    let mut boundary: Vec<Face> = Vec::new();
    let mut g = 0;
    for b in &d.faces {
        for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            let (owner, other) = sides[g];
            if other.is_none() {
                boundary.push(Face { kind: b.kind, nodes: f, owner: owner.cell, id });
            }
            g += 1;
        }
    }
    let quadratic = kinds == [CellKind::Tet10];
    let ext = if quadratic { "vtu" } else { "vtp" };
    let dir = format!("{ROOT}/{domain}");
    let mut files = vec![(format!("{dir}/mesh-complete.mesh.vtu"), super::vtu(&d, binary)?.into_bytes())];
    let mut ids: Vec<u32> = boundary.iter().map(|f| f.id).collect();
    ids.sort_unstable();
    ids.dedup();
    for &id in &ids {
        let faces: Vec<&Face> = boundary.iter().filter(|f| f.id == id).collect();
        if faces.iter().any(|f| f.kind != faces[0].kind) {
            return Err(MeshCompleteError::MixedFaceKinds { domain: domain.to_string(), face: face_name(id) });
        }
        files.push((format!("{dir}/mesh-surfaces/{}.{ext}", face_name(id)), surface(&d, &faces, quadratic, binary)));
    }
    let walls: Vec<&Face> = boundary.iter().filter(|f| is_wall(f.id)).collect();
    if !walls.is_empty() && walls.iter().all(|f| f.kind == walls[0].kind) {
        files.push((format!("{dir}/walls_combined.{ext}"), surface(&d, &walls, quadratic, binary)));
    }
    Ok(files)
}

/// A lateral wall: every tag but the end caps (`<region>_inlet`, `<region>_outlet`), so the
/// fluid's walls are the lumen wall and the solid's its inner and outer surfaces (the
/// extensions' included).
fn is_wall(id: u32) -> bool {
    !FaceTag::from_id(id).is_some_and(FaceTag::is_cap)
}

/// One surface file of a domain's faces: the nodes they use (ascending domain node order),
/// `GlobalNodeID` = domain node + 1, `ModelFaceID` = tag, `GlobalElementID` = owner + 1; a
/// linear PolyData, or for 6-node triangles an UnstructuredGrid of type 22.
fn surface(d: &VolumeMesh, faces: &[&Face], quadratic: bool, binary: bool) -> Vec<u8> {
    let mut used: Vec<u32> = faces.iter().flat_map(|f| f.nodes.iter().copied()).collect();
    used.sort_unstable();
    used.dedup();
    let local = |v: u32| used.binary_search(&v).map_or(-1, |i| i as i64);
    let mut connectivity: Vec<i64> = Vec::new();
    let mut offsets: Vec<i64> = Vec::with_capacity(faces.len());
    for f in faces {
        connectivity.extend(f.nodes.iter().map(|&v| local(v)));
        offsets.push(connectivity.len() as i64);
    }
    let points: Vec<f64> = used.iter().flat_map(|&v| d.nodes[v as usize].to_array()).collect();
    let gnid: Vec<i32> = used.iter().map(|&v| v as i32 + 1).collect();
    let model_face_id: Vec<i32> = faces.iter().map(|f| f.id as i32).collect();
    let geid: Vec<i32> = faces.iter().map(|f| f.owner as i32 + 1).collect();

    let (ty, cells) = if quadratic { ("UnstructuredGrid", "Cells") } else { ("PolyData", "Polys") };
    let mut out = String::with_capacity(1024 + 64 * used.len() + 64 * faces.len());
    vtk_file_open(&mut out, ty);
    out.push_str(&format!("  <{ty}>\n    <Piece NumberOfPoints=\""));
    push_int(&mut out, used.len());
    if quadratic {
        out.push_str("\" NumberOfCells=\"");
    } else {
        out.push_str("\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"");
    }
    push_int(&mut out, faces.len());
    out.push_str("\">\n");
    let every = Rows::Every(ROW);
    out.push_str("      <PointData Scalars=\"GlobalNodeID\">\n");
    data_array(&mut out, binary, "Int32", "GlobalNodeID", 1, every, &gnid);
    out.push_str("      </PointData>\n      <CellData Scalars=\"ModelFaceID\">\n");
    data_array(&mut out, binary, "Int32", "ModelFaceID", 1, every, &model_face_id);
    data_array(&mut out, binary, "Int32", "GlobalElementID", 1, every, &geid);
    out.push_str("      </CellData>\n      <Points>\n");
    data_array(&mut out, binary, "Float64", "Points", 3, Rows::Every(3), &points);
    out.push_str(&format!("      </Points>\n      <{cells}>\n"));
    data_array(&mut out, binary, "Int64", "connectivity", 1, Rows::Ends(&offsets), &connectivity);
    data_array(&mut out, binary, "Int64", "offsets", 1, every, &offsets);
    if quadratic {
        data_array(&mut out, binary, "UInt8", "types", 1, every, &vec![22u8; faces.len()]);
    }
    out.push_str(&format!("      </{cells}>\n    </Piece>\n  </{ty}>\n</VTKFile>\n"));
    out.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use aneumesh_core::{CellBlock, DVec3, FaceBlock};

    /// Two tets on face 0-1-2... region 1 (0, 1, 2, 3) and region 2 (0, 2, 1, 4) below it;
    /// the shared face 0-2-1 is the interface (id 1), oriented out of region 1.
    fn pair(kind: CellKind) -> VolumeMesh {
        let nodes = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::new(0.2, 0.2, -1.0)];
        let conn = vec![0, 1, 2, 3, 0, 2, 1, 4];
        let faces = vec![FaceBlock {
            kind: FaceKind::Tri3,
            conn: vec![0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2, 0, 1, 4, 1, 2, 4, 2, 0, 4],
            face_id: vec![1, 11, 11, 11, 5, 5, 5],
        }];
        let cells = if kind == CellKind::Hex8 {
            // Not a real hex: only the kinds matter for the refusal.
            vec![
                CellBlock { kind: CellKind::Tet4, conn, region: vec![1, 2] },
                CellBlock { kind: CellKind::Hex8, conn: vec![0; 8], region: vec![1] },
            ]
        } else {
            vec![CellBlock { kind, conn, region: vec![1, 2] }]
        };
        VolumeMesh { nodes, cells, faces }
    }

    fn text(files: &[(String, Vec<u8>)], name: &str) -> String {
        let f = files.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("{name} missing"));
        String::from_utf8(f.1.clone()).unwrap()
    }

    #[test]
    fn interface_in_both_domains_outward_from_each() {
        let m = pair(CellKind::Tet4);
        let name = |id: u32| crate::default_face_name(id);
        let fluid = domain_files(&m, "fluid", &[1], &name, false).unwrap();
        let names: Vec<&str> = fluid.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "mesh/fluid/mesh-complete.mesh.vtu",
                "mesh/fluid/mesh-surfaces/lumen_wall.vtp",
                "mesh/fluid/mesh-surfaces/lumen_inlet.vtp",
                "mesh/fluid/walls_combined.vtp"
            ]
        );
        let solid = domain_files(&m, "solid", &[2], &name, false).unwrap();
        let wall_f = text(&fluid, "mesh/fluid/mesh-surfaces/lumen_wall.vtp");
        let wall_s = text(&solid, "mesh/solid/mesh-surfaces/lumen_wall.vtp");
        // The fluid keeps 0-2-1 on its nodes 0, 1, 2; the solid's nodes are 0, 1, 2, 4 and
        // its copy is flipped to 0-1-2, outward from it.
        assert!(wall_f.contains("          0 2 1\n"), "{wall_f}");
        assert!(wall_s.contains("          0 1 2\n"), "{wall_s}");
        // The same points in both.
        let points = |t: &str| t.split("<Points>").nth(1).unwrap().split("</Points>").next().unwrap().to_string();
        assert_eq!(points(&wall_f), points(&wall_s));
        assert!(domain_files(&m, "solid", &[3], &name, false).unwrap().is_empty());
    }

    #[test]
    fn mixed_kinds_are_refused_and_quadratic_faces_are_vtu() {
        let name = |id: u32| crate::default_face_name(id);
        let e = domain_files(&pair(CellKind::Hex8), "fluid", &[1], &name, false).unwrap_err();
        assert!(
            matches!(&e, MeshCompleteError::MixedKinds { kinds, .. } if kinds == &[CellKind::Tet4, CellKind::Hex8])
        );
        assert!(e.to_string().contains("fluid domain has tet4 and hex8 cells"), "{e}");
        // A tet10 domain writes 22-typed UnstructuredGrid faces.
        let mut m = pair(CellKind::Tet4);
        let mut conn = Vec::new();
        for t in m.cells[0].conn.clone().chunks_exact(4) {
            conn.extend_from_slice(t);
            for (a, b) in [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)] {
                m.nodes.push((m.nodes[t[a] as usize] + m.nodes[t[b] as usize]) / 2.0);
                conn.push(m.nodes.len() as u32 - 1);
            }
        }
        m.cells[0] = CellBlock { kind: CellKind::Tet10, conn, region: vec![1, 2] };
        // The lumen's inlet face 0-1-3 of tet 0: mid-edge nodes 01 (5), 13 (9), 30 (8).
        m.faces = vec![FaceBlock { kind: FaceKind::Tri6, conn: vec![0, 1, 3, 5, 9, 8], face_id: vec![11] }];
        let files = domain_files(&m, "fluid", &[1], &name, false).unwrap();
        let inlet = text(&files, "mesh/fluid/mesh-surfaces/lumen_inlet.vtu");
        assert!(inlet.contains("<VTKFile type=\"UnstructuredGrid\"") && inlet.contains("          22\n"), "{inlet}");
        assert!(inlet.contains("          0 1 2 3 5 4\n"), "{inlet}");
    }
}
