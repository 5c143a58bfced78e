//! The triangle mesh every stage passes on: f64 positions, `[u32; 3]` triangles and one face
//! tag id per triangle (provenance from the sweep to the file).

use glam::DVec3;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    pub positions: Vec<DVec3>,
    /// Counter-clockwise seen from outside: normals point out of the enclosed solid.
    pub triangles: Vec<[u32; 3]>,
    /// `FaceTag::id()` of each triangle; same length as `triangles`.
    pub face_ids: Vec<u32>,
}

/// Neumaier's compensated sum: the running sum and the round-off it has lost.
#[derive(Default)]
struct Compensated {
    sum: f64,
    lost: f64,
}

impl Compensated {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        self.lost += if self.sum.abs() >= x.abs() { (self.sum - t) + x } else { (x - t) + self.sum };
        self.sum = t;
    }

    fn value(&self) -> f64 {
        self.sum + self.lost
    }
}

impl TriMesh {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn push_triangle(&mut self, tri: [u32; 3], face_id: u32) {
        self.triangles.push(tri);
        self.face_ids.push(face_id);
    }

    /// Signed enclosed volume by the divergence theorem, summed about the centroid of the
    /// vertices to keep round-off independent of where the model sits in space.
    ///
    /// Each term is `a . ((b - a) x (d - a))`, equal to `a . (b x d)`, but its cross product is of
    /// the triangle's own short edges: `b x d` of two long, nearly parallel vectors cancels, and
    /// its round-off (of order eps |b| |d| per term, not eps |term|) grows with the triangle
    /// count past the 1e-12 that callers compare volumes to (a sections wall of 10^6 triangles
    /// at edge length 0.2 did). The terms are summed with Neumaier's compensation for the same
    /// reason: they have both signs and their absolute sum is far larger than the volume.
    pub fn signed_volume(&self) -> f64 {
        let c = self.vertex_centroid();
        let mut sum = Compensated::default();
        for t in &self.triangles {
            let a = self.positions[t[0] as usize] - c;
            let b = self.positions[t[1] as usize] - c;
            let d = self.positions[t[2] as usize] - c;
            sum.add(a.dot((b - a).cross(d - a)));
        }
        sum.value() / 6.0
    }

    pub fn area(&self) -> f64 {
        self.triangles.iter().map(|t| self.triangle_area(t)).sum()
    }

    /// Area of the triangles carrying `face_id`.
    pub fn area_of(&self, face_id: u32) -> f64 {
        self.triangles
            .iter()
            .zip(&self.face_ids)
            .filter(|(_, &f)| f == face_id)
            .map(|(t, _)| self.triangle_area(t))
            .sum()
    }

    pub fn triangle_area(&self, t: &[u32; 3]) -> f64 {
        let a = self.positions[t[0] as usize];
        let b = self.positions[t[1] as usize];
        let c = self.positions[t[2] as usize];
        0.5 * (b - a).cross(c - a).length()
    }

    pub fn vertex_centroid(&self) -> DVec3 {
        if self.positions.is_empty() {
            return DVec3::ZERO;
        }
        self.positions.iter().copied().sum::<DVec3>() / self.positions.len() as f64
    }

    /// Axis-aligned bounding box, `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))))
    }

    /// The sorted, de-duplicated face ids present.
    pub fn face_id_set(&self) -> Vec<u32> {
        let mut ids = self.face_ids.clone();
        ids.sort_unstable();
        ids.dedup();
        ids
    }

    /// A copy holding only the given triangles of a shared vertex pool, with vertices renumbered
    /// in order of first use. Region surfaces are built on one pool (so interfaces share
    /// vertices) and compacted only when written out one region per file.
    pub fn from_pool(pool: &[DVec3], triangles: &[[u32; 3]], face_ids: &[u32]) -> TriMesh {
        let mut map = vec![u32::MAX; pool.len()];
        let mut positions = Vec::new();
        let tris = triangles
            .iter()
            .map(|t| {
                t.map(|v| {
                    let slot = &mut map[v as usize];
                    if *slot == u32::MAX {
                        *slot = positions.len() as u32;
                        positions.push(pool[v as usize]);
                    }
                    *slot
                })
            })
            .collect();
        TriMesh { positions, triangles: tris, face_ids: face_ids.to_vec() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube: 8 vertices, 12 outward triangles.
    pub fn cube() -> TriMesh {
        let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        let positions = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(1., 1., 0.),
            p(0., 1., 0.),
            p(0., 0., 1.),
            p(1., 0., 1.),
            p(1., 1., 1.),
            p(0., 1., 1.),
        ];
        let triangles = vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ];
        let face_ids = vec![1; 12];
        TriMesh { positions, triangles, face_ids }
    }

    #[test]
    fn cube_volume_and_area() {
        let m = cube();
        assert!((m.signed_volume() - 1.0).abs() < 1e-15);
        assert!((m.area() - 6.0).abs() < 1e-15);
    }

    #[test]
    fn from_pool_renumbers_in_first_use_order() {
        let m = cube();
        let sub = TriMesh::from_pool(&m.positions, &m.triangles[2..4], &m.face_ids[2..4]);
        assert_eq!(sub.positions.len(), 4);
        assert_eq!(sub.triangles[0], [0, 1, 2]);
        assert_eq!(sub.positions[0], m.positions[4]);
    }

    /// A cube of side 60 split into `n` x `n` squares per face (two triangles each), turned by
    /// a rotation whose entries are not dyadic so every coordinate is rounded, and moved off
    /// the origin.
    fn fine_box(n: usize, half: DVec3) -> TriMesh {
        let mut m = TriMesh::new();
        let (c, s) = (0.6_f64, 0.8_f64);
        let (c2, s2) = (0.28_f64, 0.96_f64);
        let turn = |p: DVec3| {
            let q = DVec3::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z);
            DVec3::new(q.x, c2 * q.y - s2 * q.z, s2 * q.y + c2 * q.z) + DVec3::new(1000.0, -700.0, 300.0)
        };
        let axes = [DVec3::X, DVec3::Y, DVec3::Z];
        for (k, &normal) in axes.iter().enumerate() {
            let (u, v) = (axes[(k + 1) % 3], axes[(k + 2) % 3]);
            for side in [1.0, -1.0] {
                let base = m.positions.len() as u32;
                for i in 0..=n {
                    for j in 0..=n {
                        let (x, y) = (i as f64 / n as f64 * 2.0 - 1.0, j as f64 / n as f64 * 2.0 - 1.0);
                        m.positions.push(turn((normal * side + u * x + v * y) * half));
                    }
                }
                let id = |i: usize, j: usize| base + (i * (n + 1) + j) as u32;
                for i in 0..n {
                    for j in 0..n {
                        let (a, b, d, e) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                        // u x v = normal: counter-clockwise in (u, v) faces out on the + side.
                        let tris = if side > 0.0 { [[a, b, d], [a, d, e]] } else { [[a, d, b], [a, e, d]] };
                        m.push_triangle(tris[0], 1);
                        m.push_triangle(tris[1], 1);
                    }
                }
            }
        }
        m
    }

    /// The volume of a fine mesh does not depend on which corner each triangle starts at, nor
    /// on the triangles' order, beyond 1e-15 relative: the solids pipeline compares volumes
    /// before and after rewriting triangles to 1e-12. Summing a . (b x d) plainly differed by
    /// 1.1e-14 on this box of 1.1 million triangles, and by more than 1e-12 on a sections wall
    /// of about as many triangles at edge length 0.2 (data/sections/aneupy_makecut.json).
    #[test]
    fn volume_of_a_fine_mesh_is_free_of_summation_noise() {
        let m = fine_box(300, DVec3::new(150.0, 15.0, 15.0));
        let mut shifted = m.clone();
        shifted.triangles.reverse();
        for t in &mut shifted.triangles {
            t.rotate_left(1);
        }
        let (v, w) = (m.signed_volume(), shifted.signed_volume());
        assert!((v - 270_000.0).abs() < 1e-9 * 270_000.0, "{v}");
        assert!((v - w).abs() < 1e-15 * v, "{v} vs {w}: {:.1e}", (v - w) / v);
    }
}
