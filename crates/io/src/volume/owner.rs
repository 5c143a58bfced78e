//! The owner cell of every tagged face, and the local faces of each cell kind.
//!
//! Step 1 groups the tagged faces by their lowest corner node, their anchor, with a counting
//! sort (a node to face incidence). Step 2 walks the cells in global order; a per-node mark
//! skips every corner that anchors nothing, and each face anchored at one of the cell's corners
//! is compared with the cell's local faces. Step 3 compares the cyclic corner order of a match:
//! the same order means the face is that cell's face seen from outside the cell, so the face
//! normal points away from the cell and the cell owns it; the reverse order means the cell lies
//! on the side the normal points to. Walking cells in global order and keeping the first match
//! makes the result independent of anything but the mesh. No sort of all cell faces, no
//! search: time linear in the cells' corners.

use super::{check_structure, corner_count, VolumeError};
use aneumesh_core::{CellBlock, CellKind, VolumeMesh};

/// The cell a face belongs to (see the module docs of [`crate::volume`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaceOwner {
    /// 0-based cell number in global cell order (`GlobalElementID - 1`).
    pub cell: u32,
    /// 0-based local face of that cell in Abaqus' numbering: the face is Abaqus' `S<side + 1>`
    /// of the element; [`cell_faces`] lists the nodes.
    pub side: u8,
}

/// The faces of a cell kind as local node indices (our node order, see [`CellKind`]), each
/// counter-clockwise seen from outside the cell, listed in Abaqus' face order `S1, S2, ...`.
///
/// Abaqus numbers the faces of its solid elements (Abaqus Analysis User's Guide, "Three-
/// dimensional solid element library", and CalculiX' manual, which follows it) by these node
/// sets, 1-based: tetrahedron (C3D4, C3D10 by corners) S1 = 1-2-3, S2 = 1-4-2, S3 = 2-4-3,
/// S4 = 3-4-1; hexahedron (C3D8) S1 = 1-2-3-4, S2 = 5-8-7-6, S3 = 1-5-6-2, S4 = 2-6-7-3,
/// S5 = 3-7-8-4, S6 = 4-8-5-1; wedge (C3D6) S1 = 1-2-3, S2 = 4-6-5, S3 = 1-4-5-2,
/// S4 = 2-5-6-3, S5 = 3-6-4-1. Abaqus lists them with the normal pointing into the element;
/// the lists here are those reversed. Abaqus' node orders for these elements equal ours
/// (C3D10's mid-edge nodes are VTK's, C3D6 is Gmsh's prism), so the indices apply unchanged.
pub fn cell_faces(kind: CellKind) -> &'static [&'static [usize]] {
    match kind {
        CellKind::Tet4 | CellKind::Tet10 => &[&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[0, 3, 2]],
        CellKind::Hex8 => &[&[0, 3, 2, 1], &[4, 5, 6, 7], &[0, 1, 5, 4], &[1, 2, 6, 5], &[2, 3, 7, 6], &[3, 0, 4, 7]],
        CellKind::Wedge6 => &[&[0, 2, 1], &[3, 4, 5], &[0, 1, 4, 3], &[1, 2, 5, 4], &[2, 0, 3, 5]],
    }
}

/// The owner of every tagged face, in global face order, or the first face that has none.
pub fn face_owners(m: &VolumeMesh) -> Result<Vec<FaceOwner>, VolumeError> {
    check_structure(m)?;
    owners_unchecked(m)
}

/// A face's corners, padded with `NONE` for triangles.
pub(crate) type Corners = [u32; 4];
pub(crate) const NONE: u32 = u32::MAX;

/// `Some(true)` if `b` is `a` rotated, `Some(false)` if it is `a` reversed and rotated, `None`
/// otherwise (a quad with the same corners in a crossed order). Both hold the same node set.
pub(crate) fn cyclic_match(a: &[u32], b: &[u32]) -> Option<bool> {
    let n = a.len();
    let p = b.iter().position(|&x| x == a[0])?;
    if (0..n).all(|i| a[i] == b[(p + i) % n]) {
        Some(true)
    } else if (0..n).all(|i| a[i] == b[(p + n - i) % n]) {
        Some(false)
    } else {
        None
    }
}

/// The corner nodes of a cell kind: the nodes its faces are made of (a `Tet10`'s mid-edge
/// nodes follow its corners).
fn cell_corners(kind: CellKind) -> usize {
    match kind {
        CellKind::Tet4 | CellKind::Tet10 => 4,
        CellKind::Hex8 => 8,
        CellKind::Wedge6 => 6,
    }
}

/// The tagged faces in global face order, grouped by their *anchor*, their lowest corner node
/// (a node to face incidence in CSR form, built by a counting sort): every cell that has a
/// face has its anchor among its corners, so one pass over the cells meets every match.
pub(crate) struct Anchored {
    /// Corners of each face, in global face order.
    pub corners: Vec<Corners>,
    /// Face id of each face, in global face order.
    pub face_ids: Vec<u32>,
    /// The faces anchored at node `v` are `faces[start[v]..start[v + 1]]`, ascending.
    start: Vec<u32>,
    faces: Vec<u32>,
    /// Per node, the cheap test of the cell pass: [`CORNER`] if it is a corner of a face, plus
    /// [`ANCHOR`] if it anchors one.
    mark: Vec<u8>,
}

/// [`Anchored::mark`] of a face corner. A cell's sum of marks counts its face corners in the
/// low bits (at most 8) and its anchors from bit 4 up.
const CORNER: u8 = 1;
/// [`Anchored::mark`] added for an anchor.
const ANCHOR: u8 = 16;

/// Whether a cell whose corners' marks sum to `sum` can hold a tagged face: it needs an anchor
/// and at least three face corners. Most cells of thin layers touch a face at a node or an
/// edge only, and this rejects them without looking at any face.
fn may_hold_a_face(sum: u8) -> bool {
    sum >= ANCHOR && sum % ANCHOR >= 3
}

impl Anchored {
    /// Requires [`check_structure`] to have passed (node indices in range, counts fit `u32`).
    pub(crate) fn new(m: &VolumeMesh) -> Anchored {
        let mut corners: Vec<Corners> = Vec::with_capacity(m.face_count());
        let mut face_ids: Vec<u32> = Vec::with_capacity(m.face_count());
        for b in &m.faces {
            let k = corner_count(b.kind);
            for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
                let mut c = [NONE; 4];
                c[..k].copy_from_slice(&f[..k]);
                corners.push(c);
                face_ids.push(id);
            }
        }
        let anchor = |c: &Corners| *c.iter().min().unwrap_or(&NONE) as usize; // NONE is never least
        let n = m.nodes.len();
        let mut start = vec![0u32; n + 1];
        for c in &corners {
            start[anchor(c) + 1] += 1;
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut faces = vec![0u32; corners.len()];
        for (f, c) in corners.iter().enumerate() {
            let slot = &mut fill[anchor(c)];
            faces[*slot as usize] = f as u32;
            *slot += 1;
        }
        let mut mark: Vec<u8> = (0..n).map(|v| if start[v] != start[v + 1] { ANCHOR } else { 0 }).collect();
        for &v in corners.iter().flatten().filter(|&&v| v != NONE) {
            mark[v as usize] |= CORNER;
        }
        Anchored { corners, face_ids, start, faces, mark }
    }

    fn at(&self, v: u32) -> &[u32] {
        &self.faces[self.start[v as usize] as usize..self.start[v as usize + 1] as usize]
    }
}

/// A tagged face that is a face of a cell: `side` is the cell's local face (see
/// [`cell_faces`]) with the same corner set, `orient` its [`cyclic_match`] with the tagged
/// face (`Some(true)`: the same orientation, the cell owns the face).
#[derive(Clone, Copy)]
pub(crate) struct Match {
    /// 0-based cell number in global cell order.
    pub cell: u32,
    pub region: u32,
    pub side: u8,
    /// The face, in global face order.
    pub face: u32,
    pub orient: Option<bool>,
}

/// Calls `visit` for every (cell, local face, tagged face) with the same corner set, cells in
/// global order (within a cell in no particular order). Linear in the cells' corners plus the
/// cells around the anchors, and free of floating point.
pub(crate) fn for_each_match(m: &VolumeMesh, a: &Anchored, mut visit: impl FnMut(Match)) {
    let mut cell = 0u32;
    for b in &m.cells {
        // A constant corner count lets the compiler unroll the test of every cell.
        match cell_corners(b.kind) {
            4 => block_matches::<4>(b, a, &mut cell, &mut visit),
            6 => block_matches::<6>(b, a, &mut cell, &mut visit),
            _ => block_matches::<8>(b, a, &mut cell, &mut visit),
        }
    }
}

/// [`for_each_match`] over one block whose cells have `NC` corners; `cell` counts on.
fn block_matches<const NC: usize>(b: &CellBlock, a: &Anchored, cell: &mut u32, visit: &mut impl FnMut(Match)) {
    let table = cell_faces(b.kind);
    for (c, &region) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.region) {
        let c: &[u32; NC] = c[..NC].try_into().expect("NC corners");
        // Most cells hold no face: one branch per cell, not per corner.
        if may_hold_a_face(c.iter().fold(0u8, |sum, &v| sum + a.mark[v as usize])) {
            for &v in c {
                for &face in a.at(v) {
                    cell_face_matches(c, table, face, a, |side, orient| {
                        visit(Match { cell: *cell, region, side, face, orient })
                    });
                }
            }
        }
        *cell += 1;
    }
}

/// Calls `found(side, orientation)` for each local face of cell `c` with the corners of `face`.
fn cell_face_matches(c: &[u32], table: &[&[usize]], face: u32, a: &Anchored, mut found: impl FnMut(u8, Option<bool>)) {
    let fc = &a.corners[face as usize];
    let k = if fc[3] == NONE { 3 } else { 4 };
    // The anchor is a corner already; the face needs its other corners too.
    if !fc[..k].iter().all(|x| c.contains(x)) {
        return;
    }
    for (side, local) in table.iter().enumerate().filter(|(_, l)| l.len() == k) {
        if let Some(orient) = side_match(&fc[..k], c, local) {
            found(side as u8, orient);
        }
    }
}

/// `None` unless the cell's local face `local` has the face's corner set; then its
/// [`cyclic_match`].
fn side_match(face: &[u32], cell: &[u32], local: &[usize]) -> Option<Option<bool>> {
    let mut side = [NONE; 4];
    for (slot, &i) in side.iter_mut().zip(local) {
        *slot = cell[i];
    }
    let side = &side[..local.len()];
    if let Some(orient) = cyclic_match(face, side) {
        return Some(Some(orient));
    }
    // Rare: the same corners in a crossed order (or none of the corners' order at all).
    let (mut x, mut y) = ([NONE; 4], [NONE; 4]);
    x[..face.len()].copy_from_slice(face);
    y[..side.len()].copy_from_slice(side);
    x.sort_unstable();
    y.sort_unstable();
    (x == y).then_some(None)
}

/// Both sides of a tagged face: its owner and the cell on the other side, if any.
pub(crate) type Sides = (FaceOwner, Option<FaceOwner>);

/// Requires [`check_structure`] to have passed (node indices in range, counts fit `u32`).
pub(crate) fn owners_unchecked(m: &VolumeMesh) -> Result<Vec<FaceOwner>, VolumeError> {
    Ok(sides_unchecked(m)?.into_iter().map(|(owner, _)| owner).collect())
}

/// Both sides of every tagged face, in global face order: the owner, and the first cell (in
/// global order) on the side the normal points to with its local face, `None` for a boundary
/// face. The other side's face is the same face with the reverse orientation. Requires
/// [`check_structure`] to have passed.
///
/// The first match in global cell order wins, and within a cell the lowest local face, so the
/// result depends on nothing but the mesh.
pub(crate) fn sides_unchecked(m: &VolumeMesh) -> Result<Vec<Sides>, VolumeError> {
    sides_and_crossing(m).map(|(sides, _)| sides)
}

/// [`sides_unchecked`], and whether any cell has a local face with a tagged face's corners in
/// a crossed order (a quad's, never seen in a sound mesh), which the sides leave out.
pub(crate) fn sides_and_crossing(m: &VolumeMesh) -> Result<(Vec<Sides>, bool), VolumeError> {
    let a = Anchored::new(m);
    let mut crossed = false;
    let mut same: Vec<Option<FaceOwner>> = vec![None; a.corners.len()];
    let mut opposite: Vec<Option<FaceOwner>> = vec![None; a.corners.len()];
    for_each_match(m, &a, |x| {
        let slot = match x.orient {
            Some(true) => &mut same[x.face as usize],
            Some(false) => &mut opposite[x.face as usize],
            None => {
                crossed = true;
                return;
            }
        };
        let new = FaceOwner { cell: x.cell, side: x.side };
        // A later match of the same cell may have a lower side (a degenerate cell only).
        if slot.is_none_or(|o| (o.cell, o.side) > (new.cell, new.side)) {
            *slot = Some(new);
        }
    });
    let sides = same
        .into_iter()
        .enumerate()
        .map(|(face, owner)| {
            let owner = owner.ok_or_else(|| match opposite[face] {
                Some(o) => VolumeError::FaceInward { face, face_id: a.face_ids[face], cell: o.cell as usize },
                None => VolumeError::FaceNotOnCell {
                    face,
                    face_id: a.face_ids[face],
                    corners: a.corners[face].iter().copied().filter(|&v| v != NONE).collect(),
                },
            })?;
            Ok((owner, opposite[face]))
        })
        .collect::<Result<_, _>>()?;
    Ok((sides, crossed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use aneumesh_core::DVec3;

    /// Reference cells in our node order, with positive orientation.
    fn reference(kind: CellKind) -> Vec<DVec3> {
        let v = |x, y, z| DVec3::new(x, y, z);
        match kind {
            CellKind::Tet4 | CellKind::Tet10 => {
                vec![v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.), v(0., 0., 1.)]
            }
            CellKind::Hex8 => vec![
                v(0., 0., 0.),
                v(1., 0., 0.),
                v(1., 1., 0.),
                v(0., 1., 0.),
                v(0., 0., 1.),
                v(1., 0., 1.),
                v(1., 1., 1.),
                v(0., 1., 1.),
            ],
            CellKind::Wedge6 => {
                vec![v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.), v(0., 0., 1.), v(1., 0., 1.), v(0., 1., 1.)]
            }
        }
    }

    #[test]
    fn local_faces_point_out_and_cover_the_boundary() {
        for kind in [CellKind::Tet4, CellKind::Hex8, CellKind::Wedge6] {
            let p = reference(kind);
            let centroid = p.iter().sum::<DVec3>() / p.len() as f64;
            let mut edges = Vec::new();
            for f in cell_faces(kind) {
                let q: Vec<DVec3> = f.iter().map(|&i| p[i]).collect();
                // Newell's normal works for triangles and (planar) quads alike.
                let mut n = DVec3::ZERO;
                for i in 0..q.len() {
                    n += q[i].cross(q[(i + 1) % q.len()]);
                }
                let c = q.iter().sum::<DVec3>() / q.len() as f64;
                assert!(n.dot(c - centroid) > 0.0, "{kind:?} face {f:?} points inwards");
                for i in 0..f.len() {
                    edges.push((f[i], f[(i + 1) % f.len()]));
                }
            }
            // Closed and consistently oriented: every directed edge once, its reverse once.
            for &(a, b) in &edges {
                assert_eq!(edges.iter().filter(|&&e| e == (a, b)).count(), 1);
                assert_eq!(edges.iter().filter(|&&e| e == (b, a)).count(), 1);
            }
        }
    }

    #[test]
    fn abaqus_face_node_sets() {
        // The node sets of Abaqus' S1.. in its 1-based numbering, as its manual lists them.
        let expected: [(CellKind, &[&[usize]]); 3] = [
            (CellKind::Tet4, &[&[1, 2, 3], &[1, 4, 2], &[2, 4, 3], &[3, 4, 1]]),
            (
                CellKind::Hex8,
                &[&[1, 2, 3, 4], &[5, 8, 7, 6], &[1, 5, 6, 2], &[2, 6, 7, 3], &[3, 7, 8, 4], &[4, 8, 5, 1]],
            ),
            (CellKind::Wedge6, &[&[1, 2, 3], &[4, 6, 5], &[1, 4, 5, 2], &[2, 5, 6, 3], &[3, 6, 4, 1]]),
        ];
        for (kind, faces) in expected {
            let ours = cell_faces(kind);
            assert_eq!(ours.len(), faces.len());
            for (o, a) in ours.iter().zip(faces) {
                let abaqus: Vec<u32> = a.iter().map(|&i| i as u32 - 1).collect();
                let o: Vec<u32> = o.iter().map(|&i| i as u32).collect();
                // Ours is Abaqus' list reversed (outward instead of inward).
                assert_eq!(cyclic_match(&abaqus, &o), Some(false), "{kind:?}");
            }
        }
    }

    #[test]
    fn cyclic_match_cases() {
        assert_eq!(cyclic_match(&[1, 2, 3], &[3, 1, 2]), Some(true));
        assert_eq!(cyclic_match(&[1, 2, 3], &[2, 1, 3]), Some(false));
        assert_eq!(cyclic_match(&[1, 2, 3, 4], &[3, 4, 1, 2]), Some(true));
        assert_eq!(cyclic_match(&[1, 2, 3, 4], &[4, 3, 2, 1]), Some(false));
        assert_eq!(cyclic_match(&[1, 2, 3, 4], &[1, 3, 2, 4]), None);
    }
}
