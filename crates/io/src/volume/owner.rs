//! The owner cell of every tagged face, and the local faces of each cell kind.
//!
//! Step 1 keys every tagged face by its sorted corner nodes and sorts the keys. Step 2 walks
//! the cells in global order and looks each of their faces up by the same key, binary search in
//! the sorted keys; a cheap per-node mark (is this node a corner of any tagged face?) skips the
//! many interior cell faces before any search. Step 3 compares the cyclic corner order of a
//! match: the same order means the face is that cell's face seen from outside the cell, so the
//! face normal points away from the cell and the cell owns it; the reverse order means the cell
//! lies on the side the normal points to. Walking cells in global order and keeping the first
//! match makes the result independent of anything but the mesh.

use super::{check_structure, corner_count, VolumeError};
use aneumesh_core::{CellKind, VolumeMesh};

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

/// A face's corners, padded with `NONE` for triangles, and its sort key.
type Corners = [u32; 4];
const NONE: u32 = u32::MAX;

fn sorted(c: &Corners) -> Corners {
    let mut k = *c;
    k.sort_unstable(); // the `NONE` padding sorts last
    k
}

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

/// Requires [`check_structure`] to have passed (node indices in range, counts fit `u32`).
pub(crate) fn owners_unchecked(m: &VolumeMesh) -> Result<Vec<FaceOwner>, VolumeError> {
    Ok(sides_unchecked(m)?.into_iter().map(|(owner, _)| owner).collect())
}

/// Both sides of every tagged face, in global face order: the owner, and the first cell (in
/// global order) on the side the normal points to with its local face, `None` for a boundary
/// face. The other side's face is the same face with the reverse orientation. Requires
/// [`check_structure`] to have passed.
pub(crate) fn sides_unchecked(m: &VolumeMesh) -> Result<Vec<(FaceOwner, Option<FaceOwner>)>, VolumeError> {
    // Step 1: corners and keys of the tagged faces.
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
    let mut keyed: Vec<(Corners, u32)> = corners.iter().enumerate().map(|(i, c)| (sorted(c), i as u32)).collect();
    keyed.sort_unstable();
    let mut is_corner = vec![false; m.nodes.len()];
    for c in &corners {
        for &v in c.iter().filter(|&&v| v != NONE) {
            is_corner[v as usize] = true;
        }
    }

    // Step 2 and 3: match the faces of every cell.
    let mut same: Vec<Option<FaceOwner>> = vec![None; corners.len()];
    let mut opposite: Vec<Option<FaceOwner>> = vec![None; corners.len()];
    let mut cell = 0u32;
    for b in &m.cells {
        let table = cell_faces(b.kind);
        for c in b.conn.chunks_exact(b.kind.nodes()) {
            for (side, local) in table.iter().enumerate() {
                if !local.iter().all(|&i| is_corner[c[i] as usize]) {
                    continue;
                }
                let mut cyc = [NONE; 4];
                for (slot, &i) in cyc.iter_mut().zip(local.iter()) {
                    *slot = c[i];
                }
                let key = sorted(&cyc);
                let lo = keyed.partition_point(|e| e.0 < key);
                for &(_, f) in keyed[lo..].iter().take_while(|e| e.0 == key) {
                    let f = f as usize;
                    let n = local.len();
                    match cyclic_match(&corners[f][..n], &cyc[..n]) {
                        Some(true) if same[f].is_none() => same[f] = Some(FaceOwner { cell, side: side as u8 }),
                        Some(false) if opposite[f].is_none() => {
                            opposite[f] = Some(FaceOwner { cell, side: side as u8 })
                        }
                        _ => {}
                    }
                }
            }
            cell += 1;
        }
    }

    same.into_iter()
        .enumerate()
        .map(|(face, owner)| {
            let owner = owner.ok_or_else(|| match opposite[face] {
                Some(o) => VolumeError::FaceInward { face, face_id: face_ids[face], cell: o.cell as usize },
                None => VolumeError::FaceNotOnCell {
                    face,
                    face_id: face_ids[face],
                    corners: corners[face].iter().copied().filter(|&v| v != NONE).collect(),
                },
            })?;
            Ok((owner, opposite[face]))
        })
        .collect()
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
