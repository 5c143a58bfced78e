//! The part of a volume mesh made of some of its regions ([`VolumeMesh::restrict`]): what a
//! solid-only structural run or one domain of an FSI case reads.
//!
//! Tagged faces are classified by which of their two sides are kept. The side a face's normal
//! points away from is its *owner* (the cell it bounds; for an interface, the inner region,
//! since interfaces are oriented out of the region they enclose). A face is matched to the
//! cells having it by its sorted corner nodes, as `aneumesh_io::volume`'s owner search does,
//! so nothing here depends on floating point.

use crate::volume::{FaceBlock, FaceKind, VolumeMesh};
use crate::CellKind;

/// The local faces of a cell kind by corner index, each counter-clockwise seen from outside.
fn local_faces(kind: CellKind) -> &'static [&'static [usize]] {
    match kind {
        CellKind::Tet4 | CellKind::Tet10 => &[&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[0, 3, 2]],
        CellKind::Hex8 => &[&[0, 3, 2, 1], &[4, 5, 6, 7], &[0, 1, 5, 4], &[1, 2, 6, 5], &[2, 3, 7, 6], &[3, 0, 4, 7]],
        CellKind::Wedge6 => &[&[0, 2, 1], &[3, 4, 5], &[0, 1, 4, 3], &[1, 2, 5, 4], &[2, 0, 3, 5]],
    }
}

/// Corner nodes of a face kind (a `Tri6`'s mid-edge nodes are not corners).
fn corners(kind: FaceKind) -> usize {
    match kind {
        FaceKind::Tri3 | FaceKind::Tri6 => 3,
        FaceKind::Quad4 => 4,
    }
}

/// Sorted corners, padded with `u32::MAX` for triangles: the key that matches a tagged face to
/// the cell faces with the same nodes.
fn key(c: &[u32]) -> [u32; 4] {
    let mut k = [u32::MAX; 4];
    k[..c.len()].copy_from_slice(c);
    k.sort_unstable();
    k
}

/// `true` if `b` is `a` rotated (same orientation); both hold the same node set.
fn same_orientation(a: &[u32], b: &[u32]) -> bool {
    let n = a.len();
    b.iter().position(|&x| x == a[0]).is_some_and(|p| (0..n).all(|i| a[i] == b[(p + i) % n]))
}

/// The face with its orientation reversed: corners 0, 2, 1 (and 0, 3, 2, 1 for quads); a
/// `Tri6`'s mid-edge nodes 01, 12, 20 become those of the edges 02, 21, 10, that is 20, 12, 01.
fn flipped(kind: FaceKind, f: &[u32]) -> Vec<u32> {
    match kind {
        FaceKind::Tri3 => vec![f[0], f[2], f[1]],
        FaceKind::Tri6 => vec![f[0], f[2], f[1], f[5], f[4], f[3]],
        FaceKind::Quad4 => vec![f[0], f[3], f[2], f[1]],
    }
}

/// For every tagged face (global face order): whether a kept cell lies on the side its normal
/// points away from (`.0`) and on the side it points to (`.1`).
fn kept_sides(m: &VolumeMesh, keep: &[u32]) -> Vec<(bool, bool)> {
    let mut faces: Vec<([u32; 4], usize, Vec<u32>)> = Vec::with_capacity(m.face_count());
    for b in &m.faces {
        let k = corners(b.kind);
        for f in b.conn.chunks_exact(b.kind.nodes()) {
            faces.push((key(&f[..k]), faces.len(), f[..k].to_vec()));
        }
    }
    let mut keyed: Vec<([u32; 4], usize)> = faces.iter().map(|(k, i, _)| (*k, *i)).collect();
    keyed.sort_unstable();
    let mut sides = vec![(false, false); faces.len()];
    for b in &m.cells {
        for (c, r) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.region) {
            if !keep.contains(r) {
                continue;
            }
            for local in local_faces(b.kind) {
                let cyc: Vec<u32> = local.iter().map(|&i| c[i]).collect();
                let k = key(&cyc);
                let lo = keyed.partition_point(|e| e.0 < k);
                for &(_, f) in keyed[lo..].iter().take_while(|e| e.0 == k) {
                    if same_orientation(&faces[f].2, &cyc) {
                        sides[f].0 = true;
                    } else {
                        sides[f].1 = true;
                    }
                }
            }
        }
    }
    sides
}

impl VolumeMesh {
    /// The cells of the regions `keep`, on their nodes renumbered compactly in their old order,
    /// and the tagged faces of that part: a face between two kept cells stays as it is, a face
    /// with one kept side becomes a boundary face of the part, oriented outward from it (an
    /// interface whose inner side is dropped is flipped), and a face with no kept side is
    /// dropped. Face tag ids stay. Also returns the old node id of every new node.
    ///
    /// Blocks keep their kinds and order; blocks left empty are dropped.
    pub fn restrict(&self, keep: &[u32]) -> (VolumeMesh, Vec<u32>) {
        let mut used = vec![false; self.nodes.len()];
        let mut cells = Vec::new();
        for b in &self.cells {
            let mut nb = crate::CellBlock { kind: b.kind, conn: Vec::new(), region: Vec::new() };
            for (c, &r) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.region) {
                if keep.contains(&r) {
                    nb.conn.extend_from_slice(c);
                    nb.region.push(r);
                    c.iter().for_each(|&v| used[v as usize] = true);
                }
            }
            if !nb.region.is_empty() {
                cells.push(nb);
            }
        }
        let old_ids: Vec<u32> = (0..self.nodes.len() as u32).filter(|&v| used[v as usize]).collect();
        let mut new_id = vec![u32::MAX; self.nodes.len()];
        for (i, &v) in old_ids.iter().enumerate() {
            new_id[v as usize] = i as u32;
        }
        let renumber = |v: &mut u32| *v = new_id[*v as usize];
        for b in &mut cells {
            b.conn.iter_mut().for_each(renumber);
        }

        let sides = kept_sides(self, keep);
        let mut faces = Vec::new();
        let mut g = 0;
        for b in &self.faces {
            let mut nb = FaceBlock { kind: b.kind, conn: Vec::new(), face_id: Vec::new() };
            for (f, &id) in b.conn.chunks_exact(b.kind.nodes()).zip(&b.face_id) {
                match sides[g] {
                    (true, _) => nb.conn.extend_from_slice(f),
                    (false, true) => nb.conn.extend(flipped(b.kind, f)),
                    (false, false) => {
                        g += 1;
                        continue;
                    }
                }
                nb.face_id.push(id);
                g += 1;
            }
            nb.conn.iter_mut().for_each(renumber);
            if !nb.face_id.is_empty() {
                faces.push(nb);
            }
        }
        let nodes = old_ids.iter().map(|&v| self.nodes[v as usize]).collect();
        (VolumeMesh { nodes, cells, faces }, old_ids)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::tet_volume;
    use crate::{CellBlock, DVec3};

    /// Three regions: region 1 is the tet (0, 1, 2, 3), regions 2 and 3 the tets on its faces
    /// 0-1-3 and 1-2-3 (apexes 4 and 5). Tagged: every boundary face of the union (id 5, 11)
    /// and the two interface faces (id 1), oriented out of region 1.
    fn two_regions(quadratic: bool) -> VolumeMesh {
        let nodes =
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::new(0.5, -1.0, 0.5), DVec3::new(1.0, 1.0, 1.0)];
        let tets = [[0u32, 1, 2, 3], [0, 1, 3, 4], [1, 2, 3, 5]];
        let mut m = VolumeMesh {
            nodes,
            cells: vec![CellBlock { kind: CellKind::Tet4, conn: tets.concat(), region: vec![1, 2, 3] }],
            faces: vec![],
        };
        // Every tet is positive.
        for t in &tets {
            assert!(tet_volume(t.map(|v| m.nodes[v as usize])) > 0.0);
        }
        // Faces counted by sorted corners: a face of one tet is a boundary, of two an interface.
        let mut all: Vec<(Vec<u32>, u32)> = Vec::new();
        for (t, &r) in tets.iter().zip(&[1, 2, 3]) {
            for l in local_faces(CellKind::Tet4) {
                all.push((l.iter().map(|&i| t[i]).collect(), r));
            }
        }
        let mut tri = FaceBlock { kind: FaceKind::Tri3, conn: vec![], face_id: vec![] };
        for (f, r) in &all {
            let twins = all.iter().filter(|(g, _)| key(g) == key(f)).count();
            if twins == 1 {
                tri.conn.extend(f);
                tri.face_id.push(if *r == 1 { 11 } else { 5 });
            } else if *r == 1 {
                tri.conn.extend(f);
                tri.face_id.push(1);
            }
        }
        if quadratic {
            // Tet10 cells and Tri6 faces on one mid-edge node per edge.
            let mut mids: Vec<((u32, u32), u32)> = Vec::new();
            let mut mid = |m: &mut VolumeMesh, a: u32, b: u32| {
                let e = (a.min(b), a.max(b));
                if let Some(&(_, v)) = mids.iter().find(|(x, _)| *x == e) {
                    return v;
                }
                m.nodes.push((m.nodes[a as usize] + m.nodes[b as usize]) / 2.0);
                let v = m.nodes.len() as u32 - 1;
                mids.push((e, v));
                v
            };
            let mut conn = Vec::new();
            for t in &tets {
                conn.extend_from_slice(t);
                for (a, b) in [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)] {
                    conn.push(mid(&mut m, t[a], t[b]));
                }
            }
            m.cells[0] = CellBlock { kind: CellKind::Tet10, conn, region: vec![1, 2, 3] };
            let mut conn = Vec::new();
            for f in tri.conn.chunks_exact(3) {
                conn.extend_from_slice(f);
                for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                    conn.push(mid(&mut m, a, b));
                }
            }
            tri = FaceBlock { kind: FaceKind::Tri6, conn, face_id: tri.face_id };
        }
        m.faces.push(tri);
        m
    }

    /// Directed corner edges of the faces: closed and consistently oriented when each appears
    /// once and its reverse once.
    fn closed(m: &VolumeMesh) -> bool {
        let mut e = Vec::new();
        for b in &m.faces {
            for f in b.conn.chunks_exact(b.kind.nodes()) {
                let k = corners(b.kind);
                for i in 0..k {
                    e.push((f[i], f[(i + 1) % k]));
                }
            }
        }
        e.iter().all(|&(a, b)| {
            e.iter().filter(|&&x| x == (a, b)).count() == 1 && e.iter().filter(|&&x| x == (b, a)).count() == 1
        })
    }

    /// The signed volume enclosed by the faces (divergence theorem on the corner triangles).
    fn enclosed(m: &VolumeMesh) -> f64 {
        let mut v = 0.0;
        for b in &m.faces {
            for f in b.conn.chunks_exact(b.kind.nodes()) {
                let p: Vec<DVec3> = f[..3].iter().map(|&i| m.nodes[i as usize]).collect();
                v += p[0].dot(p[1].cross(p[2])) / 6.0;
            }
        }
        v
    }

    fn cells_volume(m: &VolumeMesh) -> f64 {
        let b = &m.cells[0];
        b.conn.chunks_exact(b.kind.nodes()).map(|c| tet_volume([0, 1, 2, 3].map(|i| m.nodes[c[i] as usize]))).sum()
    }

    #[test]
    fn each_part_is_closed_outward_and_keeps_ids() {
        let m = two_regions(false);
        for keep in [vec![1], vec![2], vec![3]] {
            let (r, old) = m.restrict(&keep);
            assert!(closed(&r), "keep {keep:?}");
            let (enc, vol) = (enclosed(&r), cells_volume(&r));
            assert!(vol > 0.0 && (enc - vol).abs() < 1e-12 * vol.max(1.0), "keep {keep:?}: {enc} vs {vol}");
            assert_eq!(r.region_ids(), keep);
            // Old ids ascend and map every new node to its position.
            assert!(old.windows(2).all(|w| w[0] < w[1]));
            assert!(old.iter().enumerate().all(|(i, &o)| r.nodes[i] == m.nodes[o as usize]));
        }
        let (inner, old) = m.restrict(&[1]);
        assert_eq!(old, vec![0, 1, 2, 3]);
        assert_eq!(inner.face_ids(), vec![1, 11]);
        let (outer, old) = m.restrict(&[2]);
        assert_eq!(old, vec![0, 1, 3, 4]);
        assert_eq!(outer.face_ids(), vec![1, 5]);
        // Both sides kept: the interface 0-1-3 stays as it was, the other one is a boundary.
        let (both, _) = m.restrict(&[1, 2]);
        assert_eq!(both.faces[0].face_id.iter().filter(|&&id| id == 1).count(), 2);
        assert_eq!(m.restrict(&[1, 2, 3]).0, m);
        let (none, old) = m.restrict(&[7]);
        assert!(none.cells.is_empty() && none.faces.is_empty() && old.is_empty());
    }

    #[test]
    fn flipped_tri6_keeps_its_mid_edge_nodes_on_their_edges() {
        let m = two_regions(true);
        let (outer, _) = m.restrict(&[3]);
        let b = &outer.faces[0];
        assert_eq!(b.kind, FaceKind::Tri6);
        assert!(closed(&outer));
        for f in b.conn.chunks_exact(6) {
            let p = |i: usize| outer.nodes[f[i] as usize];
            for (mid, (a, c)) in [(3, (0, 1)), (4, (1, 2)), (5, (2, 0))] {
                assert_eq!(p(mid), (p(a) + p(c)) / 2.0);
            }
        }
        // The interface face (id 1) was flipped: now outward from region 3, the faces enclose it.
        let enc = enclosed(&outer);
        let vol = cells_volume(&outer);
        assert!((enc - vol).abs() < 1e-12, "{enc} vs {vol}");
    }
}
