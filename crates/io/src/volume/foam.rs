//! OpenFOAM's `constant/polyMesh`, written directly instead of through `gmshToFoam`.
//!
//! OpenFOAM stores a mesh as faces, not cells: `points`, `faces` (each a polygon of point
//! labels), `owner` (the cell each face belongs to) and `neighbour` (the cell on the other
//! side, internal faces only), `boundary` (the patches: runs of boundary faces), and the zones
//! (`cellZones`, `faceZones`: named subsets). Labels are 0-based. The steps, in order:
//!
//! 1. Every face of every cell ([`super::cell_faces`], outward) is keyed by its sorted corners
//!    and the keys sorted, so the faces a mesh shares are neighbours in that order: no floating
//!    point and no hashing, as in [`super::face_owners`]. A key found twice is an internal face
//!    (the two cells must see it in opposite orders, else one is inverted), once a boundary
//!    face, more often a non-conforming mesh (an error).
//! 2. Internal faces: owner = the lower cell number (global cell order), neighbour = the higher,
//!    nodes in the owner's outward order, so the normal points from owner to neighbour as
//!    OpenFOAM requires. They are sorted by (owner, neighbour), OpenFOAM's upper-triangular
//!    order.
//! 3. Boundary faces follow, grouped into one patch per face tag (by tag id; within a patch by
//!    owner). Every boundary face must carry a tag (an untagged one is a mesher bug, refused).
//!    Inlets and outlets are `patch`, every other tag `wall` ([`patch_type`]).
//! 4. A tagged face that is internal (an interface such as `lumen_wall` between lumen and wall)
//!    goes into the face zone of its tag, with `flipMap` true where the face's owner-to-
//!    neighbour normal is opposite to the tagged face's, so the zone is oriented as the tag is:
//!    out of the region it encloses. One cell zone per region, named by the region.
//!
//! ASCII, or with `binary` the four large files in OpenFOAM's binary format. Points are
//! written in metres, the unit every OpenFOAM solver's dictionaries assume (our
//! meshes are in millimetres: each coordinate is divided by 1000). `transformPoints -scale 1000`
//! gives millimetres back. OpenFOAM meshes are linear polyhedra, so quadratic tetrahedra are
//! refused ([`FoamError::Quadratic`]).

use super::owner::cyclic_match;
use super::{cell_faces, check_names, check_structure, corner_count, Names, VolumeError};
use crate::num::{push_f64, push_int};
use aneumesh_core::{CellKind, DVec3, FaceTag, VolumeMesh};
use std::fmt;

/// The files [`foam`] writes, relative to the case folder, in the order it returns them.
pub const FOAM_FILES: [&str; 10] = [
    "constant/polyMesh/points",
    "constant/polyMesh/faces",
    "constant/polyMesh/owner",
    "constant/polyMesh/neighbour",
    "constant/polyMesh/boundary",
    "constant/polyMesh/cellZones",
    "constant/polyMesh/faceZones",
    "system/controlDict",
    "system/fvSchemes",
    "system/fvSolution",
];

/// Why a mesh cannot be written as an OpenFOAM polyMesh.
#[derive(Clone, Debug, PartialEq)]
pub enum FoamError {
    /// What every volume writer checks ([`super::validate`]).
    Volume(VolumeError),
    /// The mesh has cells of a quadratic kind.
    ///
    /// How to fix: OpenFOAM meshes are linear polyhedra; mesh with tet4 or hex8.
    Quadratic { kind: CellKind },
    /// A cell has a face that repeats a node (a degenerate cell).
    ///
    /// How to fix: this is a mesher bug; collapsed cells must be dropped or turned into wedges.
    DegenerateCell { cell: usize },
    /// A face is shared by more than two cells, or two cells see it in the same orientation
    /// (one of them inverted): the mesh does not conform.
    ///
    /// How to fix: this is a mesher bug.
    NonConforming { corners: Vec<u32>, cells: Vec<usize> },
    /// A boundary face (a face of one cell only) carries no face tag, so it has no patch.
    ///
    /// How to fix: this is a mesher bug; every boundary face must be tagged.
    UntaggedBoundary { cell: usize, corners: Vec<u32> },
    /// Two tagged faces have the same corners.
    ///
    /// How to fix: this is a mesher bug; tag every face once.
    DuplicateTaggedFace { face: usize, corners: Vec<u32> },
    /// More faces than OpenFOAM's 32-bit labels number.
    TooLarge { faces: usize },
}

impl fmt::Display for FoamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FoamError::Volume(e) => e.fmt(f),
            FoamError::Quadratic { kind } => write!(
                f,
                "the mesh has {kind:?} cells; OpenFOAM meshes are linear polyhedra (mesh with tet4 or hex8)"
            ),
            FoamError::DegenerateCell { cell } => write!(f, "cell {cell} has a face that repeats a node"),
            FoamError::NonConforming { corners, cells } => write!(
                f,
                "the face with corner nodes {corners:?} is shared by cells {cells:?}, which is not one face between two cells of opposite orientations; the mesh does not conform"
            ),
            FoamError::UntaggedBoundary { cell, corners } => write!(
                f,
                "cell {cell} has a boundary face (corner nodes {corners:?}) without a face tag; every boundary face needs a tag to be in a patch"
            ),
            FoamError::DuplicateTaggedFace { face, corners } => {
                write!(f, "tagged face {face} (corner nodes {corners:?}) repeats an earlier tagged face")
            }
            FoamError::TooLarge { faces } => {
                write!(f, "{faces} faces exceed OpenFOAM's 32-bit labels; coarsen the mesh")
            }
        }
    }
}

impl std::error::Error for FoamError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            FoamError::Volume(e) => Some(e),
            _ => None,
        }
    }
}

impl From<VolumeError> for FoamError {
    fn from(e: VolumeError) -> Self {
        FoamError::Volume(e)
    }
}

/// The OpenFOAM patch type of a face tag: `patch` for inlets and outlets (and tags we do not
/// know), where a CFD set-up puts its inflow and outflow conditions; `wall` for every other
/// surface (the lumen wall, the outer wall, interfaces on the boundary, and the extensions'
/// tube surfaces), which wall functions and `wallDist` recognise.
pub fn patch_type(face_id: u32) -> &'static str {
    match FaceTag::from_id(face_id) {
        Some(t) if !t.is_cap() => "wall",
        _ => "patch",
    }
}

/// Corner nodes of a face padded with `NONE`; sorting puts the padding last.
type Corners = [u32; 4];
const NONE: u32 = u32::MAX;

fn corners_of(c: &Corners) -> Vec<u32> {
    c.iter().copied().filter(|&v| v != NONE).collect()
}

fn key(c: &Corners) -> Corners {
    let mut k = *c;
    k.sort_unstable();
    k
}

/// One face of the polyMesh: nodes in the owner's outward order, owner, neighbour (`None` on
/// the boundary), and the tagged face it is, if any.
#[derive(Clone, Copy, Debug)]
struct Face {
    nodes: Corners,
    owner: u32,
    neighbour: Option<u32>,
    tag: Option<(u32, bool)>,
}

/// The polyMesh's faces in file order: internal faces (upper-triangular), then boundary faces
/// by patch; and the patches as (face id, first face, face count).
struct Faces {
    faces: Vec<Face>,
    internal: usize,
    patches: Vec<(u32, usize, usize)>,
}

/// Step 1: every cell face as (key, cell, outward corners), sorted by key then cell.
fn all_cell_faces(m: &VolumeMesh) -> Result<Vec<(Corners, u32, Corners)>, FoamError> {
    let mut out = Vec::with_capacity(m.cells.iter().map(|b| b.region.len() * cell_faces(b.kind).len()).sum());
    let mut cell = 0u32;
    for b in &m.cells {
        if b.kind == CellKind::Tet10 {
            return Err(FoamError::Quadratic { kind: b.kind });
        }
        for c in b.conn.chunks_exact(b.kind.nodes()) {
            for local in cell_faces(b.kind) {
                let mut f = [NONE; 4];
                for (slot, &i) in f.iter_mut().zip(local.iter()) {
                    *slot = c[i];
                }
                let k = key(&f);
                if k.windows(2).any(|w| w[0] == w[1] && w[0] != NONE) {
                    return Err(FoamError::DegenerateCell { cell: cell as usize });
                }
                out.push((k, cell, f));
            }
            cell += 1;
        }
    }
    out.sort_unstable();
    Ok(out)
}

/// The tagged faces as (key, face id, corners, global face number), sorted by key; a repeated
/// key is refused.
fn tagged_faces(m: &VolumeMesh) -> Result<Vec<(Corners, u32, Corners, usize)>, FoamError> {
    let mut out = Vec::with_capacity(m.face_count());
    for b in &m.faces {
        let k = corner_count(b.kind);
        for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
            let mut c = [NONE; 4];
            c[..k].copy_from_slice(&f[..k]);
            out.push((key(&c), id, c, out.len()));
        }
    }
    out.sort_unstable();
    if let Some(w) = out.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(FoamError::DuplicateTaggedFace { face: w[1].3, corners: corners_of(&w[1].2) });
    }
    Ok(out)
}

/// The tag of a face with key `k`, and whether the tagged face's orientation is opposite to
/// `nodes` (OpenFOAM's `flipMap`).
fn tag_of(tagged: &[(Corners, u32, Corners, usize)], k: &Corners, nodes: &Corners) -> Option<(u32, bool)> {
    let i = tagged.binary_search_by(|t| t.0.cmp(k)).ok()?;
    let (_, id, c, _) = &tagged[i];
    let n = corners_of(c).len();
    Some((*id, cyclic_match(&c[..n], &nodes[..n]) != Some(true)))
}

/// Steps 1 to 3: the faces in file order and the patches.
fn build_faces(m: &VolumeMesh) -> Result<Faces, FoamError> {
    let all = all_cell_faces(m)?;
    let tagged = tagged_faces(m)?;
    let mut internal = Vec::new();
    let mut boundary = Vec::new();
    let mut i = 0;
    while i < all.len() {
        let k = all[i].0;
        let j = i + all[i..].iter().take_while(|e| e.0 == k).count();
        let group = &all[i..j];
        let (_, owner, nodes) = group[0];
        let n = corners_of(&nodes).len();
        let conforming = match group {
            [_] => true,
            [a, b] => a.1 != b.1 && cyclic_match(&a.2[..n], &b.2[..n]) == Some(false),
            _ => false,
        };
        if !conforming {
            return Err(FoamError::NonConforming {
                corners: corners_of(&nodes),
                cells: group.iter().map(|e| e.1 as usize).collect(),
            });
        }
        let tag = tag_of(&tagged, &k, &nodes);
        if let [_, b] = group {
            internal.push(Face { nodes, owner, neighbour: Some(b.1), tag });
        } else if tag.is_none() {
            return Err(FoamError::UntaggedBoundary { cell: owner as usize, corners: corners_of(&nodes) });
        } else {
            boundary.push(Face { nodes, owner, neighbour: None, tag });
        }
        i = j;
    }
    // Keys sort nodes, not cells: order by cells now (the sort is stable, so the key order
    // decides between two faces of the same cells, and the result depends on the mesh alone).
    internal.sort_by_key(|f| (f.owner, f.neighbour));
    boundary.sort_by_key(|f| (f.tag.map(|t| t.0), f.owner));
    let start = internal.len();
    let mut patches: Vec<(u32, usize, usize)> = Vec::new();
    for (i, f) in boundary.iter().enumerate() {
        let id = f.tag.map_or(0, |t| t.0);
        match patches.last_mut() {
            Some(p) if p.0 == id => p.2 += 1,
            _ => patches.push((id, start + i, 1)),
        }
    }
    let mut faces = internal;
    faces.extend(boundary);
    if faces.len() > i32::MAX as usize {
        return Err(FoamError::TooLarge { faces: faces.len() });
    }
    Ok(Faces { faces, internal: start, patches })
}

/// OpenFOAM's file header: `FoamFile` with the format, class and object, and a note. Binary
/// files name their byte layout (`arch`): little-endian, 32-bit labels, 64-bit scalars, what
/// OpenFOAM's default build (Debian's too) reads.
fn header(out: &mut String, class: &str, object: &str, note: Option<&str>, binary: bool) {
    header_in(out, class, MESH, object, note, binary)
}

fn header_in(out: &mut String, class: &str, location: &str, object: &str, note: Option<&str>, binary: bool) {
    out.push_str("/*--------------------------------*- C++ -*----------------------------------*\\\n");
    out.push_str("  Written by aneumesh: OpenFOAM polyMesh\n");
    out.push_str("\\*---------------------------------------------------------------------------*/\n");
    out.push_str("FoamFile\n{\n    version     2.0;\n    format      ");
    out.push_str(if binary { "binary" } else { "ascii" });
    out.push_str(";\n    class       ");
    out.push_str(class);
    out.push_str(";\n");
    if binary {
        out.push_str("    arch        \"LSB;label=32;scalar=64\";\n");
    }
    if let Some(n) = note {
        out.push_str("    note        \"");
        out.push_str(n);
        out.push_str("\";\n");
    }
    out.push_str("    location    \"");
    out.push_str(location);
    out.push_str("\";\n    object      ");
    out.push_str(object);
    out.push_str(";\n}\n\n");
}

const MESH: &str = "constant/polyMesh";

/// A list in OpenFOAM's binary form: the count, then the values' little-endian bytes in
/// parentheses (nothing after the count for an empty list, as OpenFOAM writes it).
fn push_binary_list(out: &mut Vec<u8>, count: usize, bytes: impl Iterator<Item = u8>) {
    out.extend_from_slice(format!("{count}\n").as_bytes());
    if count > 0 {
        out.push(b'(');
        out.extend(bytes);
        out.extend_from_slice(b")\n");
    }
}

fn label_bytes(labels: impl Iterator<Item = u32>) -> impl Iterator<Item = u8> {
    // Labels fit i32 (checked), so their u32 bytes are the i32 bytes.
    labels.flat_map(u32::to_le_bytes)
}

fn points_file(m: &VolumeMesh, binary: bool) -> Vec<u8> {
    let mut out = String::with_capacity(512 + 64 * m.nodes.len());
    header(&mut out, "vectorField", "points", None, binary);
    out.push_str("// Units: metres (aneumesh's millimetres / 1000). For millimetres run\n");
    out.push_str("// transformPoints -scale 1000 (OpenFOAM v1912 and later).\n\n");
    let metres = |p: &DVec3| p.to_array().map(|x| x / 1000.0);
    if binary {
        let mut out = out.into_bytes();
        let xs = m.nodes.iter().flat_map(metres).flat_map(f64::to_le_bytes);
        push_binary_list(&mut out, m.nodes.len(), xs);
        return out;
    }
    push_int(&mut out, m.nodes.len());
    out.push_str("\n(\n");
    for p in &m.nodes {
        out.push('(');
        for (i, x) in metres(p).into_iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            push_f64(&mut out, x);
        }
        out.push_str(")\n");
    }
    out.push_str(")\n");
    out.into_bytes()
}

/// `faces`: a `faceList` in ASCII; in binary a `faceCompactList`, the offsets of each face's
/// first node (one more than there are faces) and then all nodes, as OpenFOAM writes it.
fn faces_file(f: &Faces, binary: bool) -> Vec<u8> {
    let mut out = String::with_capacity(512 + 24 * f.faces.len());
    let sizes = || f.faces.iter().map(|x| corners_of(&x.nodes).len() as u32);
    let nodes = || f.faces.iter().flat_map(|x| corners_of(&x.nodes));
    if binary {
        header(&mut out, "faceCompactList", "faces", None, true);
        let mut out = out.into_bytes();
        let offsets = std::iter::once(0).chain(sizes().scan(0u32, |acc, n| {
            *acc += n;
            Some(*acc)
        }));
        push_binary_list(&mut out, f.faces.len() + 1, label_bytes(offsets));
        let total = sizes().map(|n| n as usize).sum();
        push_binary_list(&mut out, total, label_bytes(nodes()));
        return out;
    }
    header(&mut out, "faceList", "faces", None, false);
    push_int(&mut out, f.faces.len());
    out.push_str("\n(\n");
    for face in &f.faces {
        let c = corners_of(&face.nodes);
        push_int(&mut out, c.len());
        out.push('(');
        for (i, v) in c.iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            push_int(&mut out, *v);
        }
        out.push_str(")\n");
    }
    out.push_str(")\n");
    out.into_bytes()
}

/// A `labelList` file (owner, neighbour).
fn label_file(object: &str, note: &str, labels: impl ExactSizeIterator<Item = u32>, binary: bool) -> Vec<u8> {
    let mut out = String::with_capacity(512 + 8 * labels.len());
    header(&mut out, "labelList", object, Some(note), binary);
    if binary {
        let mut out = out.into_bytes();
        push_binary_list(&mut out, labels.len(), label_bytes(labels));
        return out;
    }
    push_int(&mut out, labels.len());
    out.push_str("\n(\n");
    for l in labels {
        push_int(&mut out, l);
        out.push('\n');
    }
    out.push_str(")\n");
    out.into_bytes()
}

fn boundary_file(f: &Faces, names: &Names) -> String {
    let mut out = String::with_capacity(512 + 160 * f.patches.len());
    header(&mut out, "polyBoundaryMesh", "boundary", None, false);
    push_int(&mut out, f.patches.len());
    out.push_str("\n(\n");
    for &(id, start, count) in &f.patches {
        let t = patch_type(id);
        out.push_str("    ");
        out.push_str(&(names.face)(id));
        out.push_str("\n    {\n        type            ");
        out.push_str(t);
        out.push_str(";\n");
        if t == "wall" {
            out.push_str("        inGroups        List<word> 1(wall);\n");
        }
        out.push_str("        nFaces          ");
        push_int(&mut out, count);
        out.push_str(";\n        startFace       ");
        push_int(&mut out, start);
        out.push_str(";\n    }\n");
    }
    out.push_str(")\n");
    out
}

/// A zones file: `(name, labels, flips)` per zone; `flips` only for face zones.
fn zones_file(class: &str, object: &str, zones: &[Zone]) -> String {
    let mut out = String::with_capacity(512 + zones.iter().map(|z| 12 * z.1.len()).sum::<usize>());
    header(&mut out, class, object, None, false);
    push_int(&mut out, zones.len());
    out.push_str("\n(\n");
    let (kind, list) = if object == "cellZones" { ("cellZone", "cellLabels") } else { ("faceZone", "faceLabels") };
    for (name, labels, flips) in zones {
        out.push_str(name);
        out.push_str("\n{\n    type ");
        out.push_str(kind);
        out.push_str(";\n");
        push_list(&mut out, list, "label", labels.iter().map(|l| l.to_string()));
        if let Some(flips) = flips {
            push_list(&mut out, "flipMap", "bool", flips.iter().map(|&b| if b { "1" } else { "0" }.to_string()));
        }
        out.push_str("}\n");
    }
    out.push_str(")\n");
    out
}

/// A dictionary entry `key List<type> n ( ... );`, ten values a line.
fn push_list(out: &mut String, key: &str, ty: &str, values: impl ExactSizeIterator<Item = String>) {
    out.push_str(key);
    out.push_str(" List<");
    out.push_str(ty);
    out.push_str("> ");
    push_int(out, values.len());
    out.push_str("\n(\n");
    for (i, v) in values.enumerate() {
        out.push_str(&v);
        out.push(if i % 10 == 9 { '\n' } else { ' ' });
    }
    out.push_str("\n)\n;\n");
}

/// A minimal `system/controlDict`, so that `checkMesh -case <folder>` and the other mesh
/// utilities run on the folder as it is; a solver set-up replaces it.
fn control_dict() -> String {
    let mut out = String::new();
    header_in(&mut out, "dictionary", "system", "controlDict", None, false);
    out.push_str("// Enough for checkMesh and the other mesh utilities; a solver set-up replaces it.\n");
    out.push_str("startFrom       startTime;\nstartTime       0;\nstopAt          endTime;\nendTime         1;\n");
    out.push_str("deltaT          1;\nwriteControl    timeStep;\nwriteInterval   1;\nwriteFormat     ascii;\n");
    out
}

/// Minimal `system/fvSchemes` and `system/fvSolution`: checkMesh builds the finite-volume
/// mesh, which reads both; a solver set-up replaces them.
fn fv_schemes() -> String {
    let mut out = String::new();
    header_in(&mut out, "dictionary", "system", "fvSchemes", None, false);
    out.push_str("// Enough for checkMesh; a solver set-up replaces it.\n");
    for (dict, default) in [
        ("ddtSchemes", "steadyState"),
        ("gradSchemes", "Gauss linear"),
        ("divSchemes", "none"),
        ("laplacianSchemes", "Gauss linear corrected"),
        ("interpolationSchemes", "linear"),
        ("snGradSchemes", "corrected"),
    ] {
        out.push_str(dict);
        out.push_str("\n{\n    default         ");
        out.push_str(default);
        out.push_str(";\n}\n");
    }
    out
}

fn fv_solution() -> String {
    let mut out = String::new();
    header_in(&mut out, "dictionary", "system", "fvSolution", None, false);
    out.push_str("// Enough for checkMesh; a solver set-up replaces it.\nsolvers\n{\n}\n");
    out
}

/// A zone: its name, its cell or face labels, and (face zones only) the `flipMap`.
type Zone = (String, Vec<u32>, Option<Vec<bool>>);
type Zones = Vec<Zone>;

/// Step 4: one cell zone per region and one face zone per tag of internal faces, by id.
fn zones(m: &VolumeMesh, f: &Faces, names: &Names) -> (Zones, Zones) {
    let regions: Vec<u32> = m.cells.iter().flat_map(|b| b.region.iter().copied()).collect();
    let cell_zones = m
        .region_ids()
        .into_iter()
        .map(|id| {
            let cells = (0..regions.len() as u32).filter(|&c| regions[c as usize] == id).collect();
            ((names.region)(id), cells, None)
        })
        .collect();
    let mut tagged: Vec<(u32, u32, bool)> = f.faces[..f.internal]
        .iter()
        .enumerate()
        .filter_map(|(i, face)| face.tag.map(|(id, flip)| (id, i as u32, flip)))
        .collect();
    tagged.sort_unstable();
    let mut face_zones: Zones = Vec::new();
    for (id, face, flip) in tagged {
        let name = (names.face)(id);
        match face_zones.last_mut() {
            Some((n, faces, Some(flips))) if *n == name => {
                faces.push(face);
                flips.push(flip);
            }
            _ => face_zones.push((name, vec![face], Some(vec![flip]))),
        }
    }
    (cell_zones, face_zones)
}

/// The OpenFOAM case files of a volume mesh, `(path relative to the case folder, bytes)` in the
/// order of [`FOAM_FILES`]: the polyMesh (see the module docs) and a minimal `system`
/// (`controlDict`, `fvSchemes`, `fvSolution`), so that `checkMesh -case <folder>` runs
/// unaided. The mesh must be linear (tet4, hex8, wedge6) and every boundary face tagged.
/// `binary` writes `points`, `faces`, `owner` and `neighbour` in OpenFOAM's binary format
/// (the rest stays ASCII, as OpenFOAM's own `foamFormatConvert` leaves it).
///
/// # Errors
///
/// What [`super::validate`]'s structure and name checks find, and every [`FoamError`].
pub fn foam(m: &VolumeMesh, names: &Names, binary: bool) -> Result<Vec<(String, Vec<u8>)>, FoamError> {
    check_structure(m)?;
    check_names(m, names)?;
    let f = build_faces(m)?;
    let note = format!(
        "nPoints:{}  nCells:{}  nFaces:{}  nInternalFaces:{}",
        m.nodes.len(),
        m.cell_count(),
        f.faces.len(),
        f.internal
    );
    let (cell_zones, face_zones) = zones(m, &f, names);
    let texts = [
        points_file(m, binary),
        faces_file(&f, binary),
        label_file("owner", &note, f.faces.iter().map(|x| x.owner), binary),
        label_file("neighbour", &note, f.faces[..f.internal].iter().map(|x| x.neighbour.unwrap_or(0)), binary),
        boundary_file(&f, names).into_bytes(),
        zones_file("regIOobject", "cellZones", &cell_zones).into_bytes(),
        zones_file("regIOobject", "faceZones", &face_zones).into_bytes(),
        control_dict().into_bytes(),
        fv_schemes().into_bytes(),
        fv_solution().into_bytes(),
    ];
    Ok(FOAM_FILES.iter().map(|p| p.to_string()).zip(texts).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use aneumesh_core::{CellBlock, DVec3, FaceBlock, FaceKind};

    /// The entries of the first list in an OpenFOAM file (after the header), as text.
    fn list(text: &str) -> Vec<String> {
        let body = &text[text.find("}\n\n").unwrap() + 3..];
        let body: String = body.lines().filter(|l| !l.starts_with("//")).collect::<Vec<_>>().join("\n");
        let mut lines = body.trim_start().lines();
        let n: usize = lines.next().unwrap().trim().parse().unwrap();
        assert_eq!(lines.next(), Some("("));
        let items: Vec<String> = lines.take_while(|l| *l != ")").map(str::to_string).collect();
        assert_eq!(items.len(), n);
        items
    }

    fn numbers(s: &str) -> Vec<f64> {
        s.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
            .filter(|t| !t.is_empty())
            .map(|t| t.parse().unwrap())
            .collect()
    }

    /// The polyMesh as read back from the files: points, faces, owner, neighbour, and the
    /// boundary and zone files' text.
    struct Read {
        points: Vec<DVec3>,
        faces: Vec<Vec<usize>>,
        owner: Vec<usize>,
        neighbour: Vec<usize>,
        boundary: String,
        cell_zones: String,
        face_zones: String,
    }

    fn text(files: &[(String, Vec<u8>)]) -> Vec<(String, String)> {
        files.iter().map(|(n, b)| (n.clone(), String::from_utf8(b.clone()).unwrap())).collect()
    }

    fn read(files: &[(String, Vec<u8>)]) -> Read {
        let files = text(files);
        let get = |name: &str| &files.iter().find(|f| f.0.ends_with(name)).unwrap().1;
        let labels = |name: &str| list(get(name)).iter().map(|l| l.parse().unwrap()).collect();
        Read {
            points: list(get("/points"))
                .iter()
                .map(|l| {
                    let v = numbers(l);
                    DVec3::new(v[0], v[1], v[2])
                })
                .collect(),
            faces: list(get("/faces"))
                .iter()
                .map(|l| {
                    let v: Vec<usize> = numbers(l).into_iter().map(|x| x as usize).collect();
                    assert_eq!(v[0], v.len() - 1, "{l}");
                    v[1..].to_vec()
                })
                .collect(),
            owner: labels("/owner"),
            neighbour: labels("/neighbour"),
            boundary: get("/boundary").clone(),
            cell_zones: get("/cellZones").clone(),
            face_zones: get("/faceZones").clone(),
        }
    }

    /// Newell's area vector (exact for planar polygons).
    fn area(p: &[DVec3], f: &[usize]) -> DVec3 {
        (0..f.len()).map(|i| p[f[i]].cross(p[f[(i + 1) % f.len()]])).sum::<DVec3>() / 2.0
    }

    /// Checks what OpenFOAM requires and returns every cell's volume (divergence theorem over
    /// its faces, each face's centroid times its outward area vector).
    fn check(r: &Read, cells: usize) -> Vec<f64> {
        let internal = r.neighbour.len();
        assert_eq!(r.owner.len(), r.faces.len());
        for i in 0..internal {
            assert!(r.owner[i] < r.neighbour[i], "face {i}: owner {} neighbour {}", r.owner[i], r.neighbour[i]);
            if i > 0 {
                assert!((r.owner[i - 1], r.neighbour[i - 1]) < (r.owner[i], r.neighbour[i]), "upper-triangular order");
            }
        }
        let mut sum = vec![DVec3::ZERO; cells];
        let mut volume = vec![0.0; cells];
        for (i, f) in r.faces.iter().enumerate() {
            let a = area(&r.points, f);
            let c = f.iter().map(|&v| r.points[v]).sum::<DVec3>() / f.len() as f64;
            sum[r.owner[i]] += a;
            volume[r.owner[i]] += c.dot(a) / 3.0;
            if i < internal {
                sum[r.neighbour[i]] -= a;
                volume[r.neighbour[i]] -= c.dot(a) / 3.0;
            }
        }
        for (c, s) in sum.iter().enumerate() {
            assert!(s.length() < 1e-18, "cell {c} is not closed: {s}");
        }
        volume
    }

    fn outward_faces(m: &VolumeMesh, cell: usize) -> Vec<Vec<u32>> {
        let (b, i) = (&m.cells[0], cell);
        let c = &b.conn[i * b.kind.nodes()..(i + 1) * b.kind.nodes()];
        cell_faces(b.kind).iter().map(|f| f.iter().map(|&j| c[j]).collect()).collect()
    }

    /// Two tets on the triangle z = 0: a wall tet below (cell 0, region 6), a lumen tet above
    /// (cell 1, region 1); the shared face tagged `lumen_wall` out of the lumen, the lumen's other
    /// faces `lumen_inlet`, the wall's `outer_wall`.
    fn two_tets() -> VolumeMesh {
        let nodes = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, -DVec3::Z];
        let cells = vec![CellBlock { kind: CellKind::Tet4, conn: vec![0, 2, 1, 4, 0, 1, 2, 3], region: vec![6, 1] }];
        let mut m = VolumeMesh { nodes, cells, faces: vec![] };
        let mut faces = FaceBlock { kind: FaceKind::Tri3, conn: vec![], face_id: vec![] };
        for (cell, id) in [(0, 5), (1, 11)] {
            for f in outward_faces(&m, cell) {
                let mut k = f.clone();
                k.sort();
                if k == [0, 1, 2] {
                    if cell == 1 {
                        faces.conn.extend(&f);
                        faces.face_id.push(1);
                    }
                    continue;
                }
                faces.conn.extend(&f);
                faces.face_id.push(id);
            }
        }
        m.faces.push(faces);
        m
    }

    #[test]
    fn two_tets_one_internal_face_zones_and_patches() {
        let m = two_tets();
        let files = foam(&m, &Names::STANDARD, false).unwrap();
        assert_eq!(files.iter().map(|f| f.0.as_str()).collect::<Vec<_>>(), FOAM_FILES);
        let r = read(&files);
        assert_eq!((r.faces.len(), r.neighbour.len()), (7, 1));
        assert_eq!((r.owner[0], r.neighbour[0]), (0, 1));
        let v = check(&r, 2);
        for x in v {
            assert!((x - 1e-9 / 6.0).abs() < 1e-24, "{x}");
        }
        // Metres: node 1 is 1 mm along x.
        assert_eq!(r.points[1], DVec3::new(0.001, 0.0, 0.0));
        // The internal face's normal points from the wall (owner) into the lumen, against the
        // tag's orientation (out of the lumen): flipped.
        assert!(area(&r.points, &r.faces[0]).z > 0.0);
        assert!(r.face_zones.contains("lumen_wall\n{\n    type faceZone;\nfaceLabels List<label> 1\n(\n0 \n)\n;\nflipMap List<bool> 1\n(\n1 \n)\n;\n}"), "{}", r.face_zones);
        assert!(r.cell_zones.contains("lumen\n{\n    type cellZone;\ncellLabels List<label> 1\n(\n1 \n)"));
        assert!(r.cell_zones.contains("wall\n{\n    type cellZone;\ncellLabels List<label> 1\n(\n0 \n)"));
        // Patches by tag id: outer_wall (5), then lumen_inlet (11); faces by owner.
        let b = &r.boundary;
        let wall = b.find("outer_wall").unwrap();
        let inlet = b.find("lumen_inlet").unwrap();
        assert!(wall < inlet);
        assert!(b[wall..inlet].contains("type            wall;") && b[wall..inlet].contains("nFaces          3;"));
        assert!(b[wall..inlet].contains("startFace       1;"));
        assert!(b[inlet..].contains("type            patch;") && b[inlet..].contains("startFace       4;"));
        assert_eq!(&r.owner[1..], [0, 0, 0, 1, 1, 1]);
    }

    /// A unit hexahedron (cell 0) and a wedge (cell 1) on its +x face, one region, every
    /// boundary face tagged `lumen_wall`.
    fn hex_and_wedge() -> VolumeMesh {
        let v = |x, y, z| DVec3::new(x, y, z);
        let nodes = vec![
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(1., 1., 0.),
            v(0., 1., 0.),
            v(0., 0., 1.),
            v(1., 0., 1.),
            v(1., 1., 1.),
            v(0., 1., 1.),
            v(2., 0.5, 0.),
            v(2., 0.5, 1.),
        ];
        let cells = vec![
            CellBlock { kind: CellKind::Hex8, conn: (0..8).collect(), region: vec![1] },
            CellBlock { kind: CellKind::Wedge6, conn: vec![1, 8, 2, 5, 9, 6], region: vec![1] },
        ];
        let mut m = VolumeMesh { nodes, cells, faces: vec![] };
        let mut tris = FaceBlock { kind: FaceKind::Tri3, conn: vec![], face_id: vec![] };
        let mut quads = FaceBlock { kind: FaceKind::Quad4, conn: vec![], face_id: vec![] };
        for (b, cell) in m.cells.iter().enumerate() {
            let c = &cell.conn;
            for f in cell_faces(cell.kind) {
                let f: Vec<u32> = f.iter().map(|&j| c[j]).collect();
                let mut k = f.clone();
                k.sort();
                if k == [1, 2, 5, 6] {
                    continue;
                }
                let block = if f.len() == 3 { &mut tris } else { &mut quads };
                block.conn.extend(&f);
                block.face_id.push(if b == 0 { 1 } else { 12 });
            }
        }
        m.faces = vec![tris, quads];
        m
    }

    #[test]
    fn hex_and_wedge_are_closed_with_the_right_volumes() {
        let m = hex_and_wedge();
        let files = foam(&m, &Names::STANDARD, false).unwrap();
        let r = read(&files);
        assert_eq!((r.faces.len(), r.neighbour.len()), (6 + 5 - 1, 1));
        assert_eq!(r.faces[0].len(), 4);
        let v = check(&r, 2);
        assert!((v[0] - 1e-9).abs() < 1e-22 && (v[1] - 0.5e-9).abs() < 1e-22, "{v:?}");
        assert!(r.boundary.contains("lumen_wall") && r.boundary.contains("lumen_outlet"));
        assert!(r.face_zones.contains("\n0\n(\n)\n"), "no interfaces, no face zones: {}", r.face_zones);
        // The same mesh gives the same bytes.
        assert_eq!(files, foam(&m, &Names::STANDARD, false).unwrap());
    }

    /// The binary lists of a binary file: each `(count, payload bytes)`.
    fn binary_lists(bytes: &[u8]) -> Vec<(usize, Vec<u8>)> {
        let head = bytes.windows(3).position(|w| w == b"}\n\n").unwrap() + 3;
        let mut rest = &bytes[head..];
        while rest.starts_with(b"//") || rest.starts_with(b"\n") {
            rest = &rest[rest.iter().position(|&b| b == b'\n').unwrap() + 1..];
        }
        let mut lists = Vec::new();
        while !rest.is_empty() {
            let nl = rest.iter().position(|&b| b == b'\n').unwrap();
            let count: usize = std::str::from_utf8(&rest[..nl]).unwrap().parse().unwrap();
            rest = &rest[nl + 1..];
            let width = if lists.is_empty() && bytes.windows(11).any(|w| w == b"vectorField") { 24 } else { 4 };
            if count == 0 {
                lists.push((0, vec![]));
                continue;
            }
            assert_eq!(rest[0], b'(');
            let payload = rest[1..1 + width * count].to_vec();
            assert_eq!(&rest[1 + width * count..3 + width * count], b")\n");
            rest = &rest[3 + width * count..];
            lists.push((count, payload));
        }
        lists
    }

    fn labels(b: &[u8]) -> Vec<usize> {
        b.chunks_exact(4).map(|c| i32::from_le_bytes(c.try_into().unwrap()) as usize).collect()
    }

    #[test]
    fn binary_holds_the_same_mesh() {
        for m in [two_tets(), hex_and_wedge()] {
            let ascii = foam(&m, &Names::STANDARD, false).unwrap();
            let r = read(&ascii);
            let bin = foam(&m, &Names::STANDARD, true).unwrap();
            let file = |name: &str| &bin.iter().find(|f| f.0.ends_with(name)).unwrap().1;
            assert!(String::from_utf8_lossy(file("/points")).contains("format      binary;"));
            let points = binary_lists(file("/points"));
            let xs: Vec<f64> = points[0].1.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
            let want: Vec<f64> = r.points.iter().flat_map(|p| p.to_array()).collect();
            assert_eq!(xs, want);
            let faces = binary_lists(file("/faces"));
            let (offsets, nodes) = (labels(&faces[0].1), labels(&faces[1].1));
            assert_eq!(offsets.len(), r.faces.len() + 1);
            let decoded: Vec<Vec<usize>> = offsets.windows(2).map(|w| nodes[w[0]..w[1]].to_vec()).collect();
            assert_eq!(decoded, r.faces);
            assert_eq!(labels(&binary_lists(file("/owner"))[0].1), r.owner);
            assert_eq!(labels(&binary_lists(file("/neighbour"))[0].1), r.neighbour);
            // The dictionaries are ASCII in both.
            for i in 4..FOAM_FILES.len() {
                assert_eq!(bin[i], ascii[i], "{}", FOAM_FILES[i]);
            }
        }
    }

    #[test]
    fn refusals() {
        // An untagged boundary face.
        let mut m = two_tets();
        let n = m.faces[0].conn.len();
        m.faces[0].conn.truncate(n - 3);
        m.faces[0].face_id.pop();
        assert!(matches!(foam(&m, &Names::STANDARD, false), Err(FoamError::UntaggedBoundary { cell: 1, .. })));
        // Quadratic tets.
        let mut m = two_tets();
        m.cells[0].kind = CellKind::Tet10;
        m.cells[0].conn = [0, 2, 1, 4, 0, 0, 0, 0, 0, 0, 0, 1, 2, 3, 0, 0, 0, 0, 0, 0].to_vec();
        let e = foam(&m, &Names::STANDARD, false).unwrap_err();
        assert_eq!(e, FoamError::Quadratic { kind: CellKind::Tet10 });
        assert!(e.to_string().contains("tet4 or hex8"));
        // A third tet on the shared face.
        let mut m = two_tets();
        m.nodes.push(DVec3::new(0.2, 0.2, 0.5));
        m.cells[0].conn.extend([0, 1, 2, 5]);
        m.cells[0].region.push(1);
        assert!(matches!(foam(&m, &Names::STANDARD, false), Err(FoamError::NonConforming { .. })));
        // An inverted cell sees the shared face in the same order as its neighbour.
        let mut m = two_tets();
        m.cells[0].conn[..4].copy_from_slice(&[0, 1, 2, 4]);
        assert!(matches!(foam(&m, &Names::STANDARD, false), Err(FoamError::NonConforming { .. })));
        // A degenerate cell.
        let mut m = two_tets();
        m.cells[0].conn[3] = 0;
        assert!(matches!(foam(&m, &Names::STANDARD, false), Err(FoamError::DegenerateCell { cell: 0 })));
        // What every writer checks.
        let mut m = two_tets();
        m.nodes[0].x = f64::NAN;
        assert_eq!(foam(&m, &Names::STANDARD, false), Err(FoamError::Volume(VolumeError::NonFinite { node: 0 })));
    }

    #[test]
    fn patch_types() {
        assert_eq!(patch_type(FaceTag::Inlet(aneumesh_core::Region::Lumen).id()), "patch");
        assert_eq!(patch_type(FaceTag::Outlet(aneumesh_core::Region::Wall).id()), "patch");
        assert_eq!(patch_type(FaceTag::LumenWall.id()), "wall");
        assert_eq!(patch_type(FaceTag::OuterWall.on_extension(true).id()), "wall");
    }
}
