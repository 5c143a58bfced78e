//! The volume mesh every volume stage passes on: f64 nodes, cells in blocks of one kind with a
//! region id per cell, and tagged faces (boundaries and interfaces) in blocks of one kind with
//! a face tag id per face. Blocks keep connectivity flat (`nodes_per_cell * count` u32s), which
//! is what every solver format wants and costs 16 bytes per linear tet.

use glam::DVec3;

/// Cell kinds, with node orderings as VTK and Gmsh define them (they agree for these kinds
/// except for the quadratic tet, see `Tet10`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CellKind {
    /// Linear tetrahedron: nodes 0, 1, 2 counter-clockwise seen from node 3 (positive volume
    /// (p1 - p0) x (p2 - p0) . (p3 - p0) > 0).
    Tet4,
    /// Quadratic tetrahedron: corners as Tet4, then mid-edge nodes in VTK order
    /// (01, 12, 02, 03, 13, 23). Gmsh's order swaps the last two (01, 12, 02, 03, 23, 13);
    /// writers convert.
    Tet10,
    /// Trilinear hexahedron: bottom face 0-1-2-3 counter-clockwise seen from the top face
    /// 4-5-6-7, node i + 4 above node i (VTK and Gmsh order).
    Hex8,
    /// Linear wedge (triangular prism): bottom 0-1-2, top 3-4-5, node i + 3 above node i, bottom
    /// counter-clockwise seen from the top (Gmsh order). VTK's documentation draws its wedge the
    /// other way round, but VTK itself (9.7: vtkCellValidator, face normals, volume sign)
    /// accepts this order as valid, so writers pass it through unchanged.
    Wedge6,
}

impl CellKind {
    pub fn nodes(self) -> usize {
        match self {
            CellKind::Tet4 => 4,
            CellKind::Tet10 => 10,
            CellKind::Hex8 => 8,
            CellKind::Wedge6 => 6,
        }
    }
}

/// Face kinds of tagged faces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FaceKind {
    /// Linear triangle, counter-clockwise seen from outside the region it bounds (for an
    /// interface: seen from the outer region).
    Tri3,
    /// Quadratic triangle: corners, then mid-edge nodes 01, 12, 20.
    Tri6,
    /// Bilinear quadrilateral, counter-clockwise seen from outside.
    Quad4,
}

impl FaceKind {
    pub fn nodes(self) -> usize {
        match self {
            FaceKind::Tri3 => 3,
            FaceKind::Tri6 => 6,
            FaceKind::Quad4 => 4,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct CellBlock {
    pub kind: CellKind,
    /// `kind.nodes()` node ids per cell.
    pub conn: Vec<u32>,
    /// `Region::id()` per cell.
    pub region: Vec<u32>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct FaceBlock {
    pub kind: FaceKind,
    pub conn: Vec<u32>,
    /// `FaceTag::id()` per face.
    pub face_id: Vec<u32>,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct VolumeMesh {
    pub nodes: Vec<DVec3>,
    pub cells: Vec<CellBlock>,
    pub faces: Vec<FaceBlock>,
}

impl VolumeMesh {
    pub fn cell_count(&self) -> usize {
        self.cells.iter().map(|b| b.region.len()).sum()
    }

    pub fn face_count(&self) -> usize {
        self.faces.iter().map(|b| b.face_id.len()).sum()
    }

    /// Sorted, de-duplicated region ids present.
    pub fn region_ids(&self) -> Vec<u32> {
        distinct_sorted(self.cells.iter().map(|b| &b.region[..]))
    }

    /// Sorted, de-duplicated face tag ids present.
    pub fn face_ids(&self) -> Vec<u32> {
        distinct_sorted(self.faces.iter().map(|b| &b.face_id[..]))
    }
}

/// The distinct values of the id lists `blocks`, ascending. A mesh has millions of cells but
/// a handful of ids, so they are inserted into a short sorted list rather than all sorted, and
/// a run of one id is skipped 64 ids at a time (a comparison the compiler vectorizes): the
/// writers ask for them several times per file.
fn distinct_sorted<'a>(blocks: impl Iterator<Item = &'a [u32]>) -> Vec<u32> {
    let mut v: Vec<u32> = Vec::new();
    for ids in blocks {
        let mut rest = ids;
        while let Some(&id) = rest.first() {
            if let Err(i) = v.binary_search(&id) {
                v.insert(i, id);
            }
            let mut run = 0;
            while let Some(chunk) = rest.get(run..run + 64) {
                if !chunk.iter().fold(true, |all, &x| all & (x == id)) {
                    break;
                }
                run += 64;
            }
            run += rest[run..].iter().take_while(|&&x| x == id).count();
            rest = &rest[run..];
        }
    }
    v
}

/// Signed volume of a linear tet.
pub fn tet_volume(p: [DVec3; 4]) -> f64 {
    (p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]) / 6.0
}

#[cfg(test)]
mod tests {
    use super::distinct_sorted;

    #[test]
    fn distinct_ids_equal_sort_and_dedup() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for len in [0usize, 1, 2, 7, 64, 100, 5000, 20_000] {
            let ids: Vec<u32> = (0..len)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    // A few distinct values.
                    (state % 7) as u32 + u32::from(state % 5 == 0) * 1000
                })
                .collect();
            // Runs of equal ids of every length about the 64 skipped at once, as cell blocks
            // hold them.
            let runs: Vec<u32> = ids.iter().enumerate().flat_map(|(i, &id)| std::iter::repeat_n(id, i % 131)).collect();
            for ids in [ids, runs] {
                let mut expected = ids.clone();
                expected.sort_unstable();
                expected.dedup();
                assert_eq!(distinct_sorted([&ids[..]].into_iter()), expected);
                let (a, b) = ids.split_at(ids.len() / 3);
                assert_eq!(distinct_sorted([a, b, &[][..]].into_iter()), expected);
            }
        }
        assert_eq!(distinct_sorted([&[3, 3, 1, 1][..], &[2, 3]].into_iter()), vec![1, 2, 3]);
    }
}
