//! Closed test solids: boxes, capped polygonal tubes (prisms) and UV spheres, outward oriented.
//! Used by the tests, the benchmark and anyone who needs a quick operand.

use aneumesh_core::TriMesh;
use glam::DVec3;
use std::f64::consts::TAU;

/// The axis-aligned box `[lo, hi]`, 12 triangles, face id `face`.
pub fn cuboid(lo: DVec3, hi: DVec3, face: u32) -> TriMesh {
    let p = |i: usize| {
        DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let positions = (0..8).map(p).collect();
    // Quads as corner bit patterns, counter-clockwise seen from outside.
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let mut m = TriMesh { positions, ..TriMesh::default() };
    for q in quads {
        m.push_triangle([q[0], q[1], q[2]], face);
        m.push_triangle([q[0], q[2], q[3]], face);
    }
    m
}

/// A capped polygonal tube: `n` sides of circumradius `r` about the z axis, from z = `z0` to
/// `z1` in `m` rings of quads; each cap a fan about its centre. Face ids: `face` for the wall,
/// `face + 1` for the bottom cap, `face + 2` for the top. Its volume is exactly that of the
/// prism, n/2 r^2 sin(2 pi / n) (z1 - z0).
pub fn tube(n: usize, m: usize, r: f64, z0: f64, z1: f64, face: u32) -> TriMesh {
    let mut t = TriMesh::new();
    let ring: Vec<(f64, f64)> =
        (0..n).map(|j| (TAU * j as f64 / n as f64).sin_cos()).map(|(s, c)| (r * c, r * s)).collect();
    for i in 0..=m {
        let z = if i == m { z1 } else { z0 + (z1 - z0) * i as f64 / m as f64 };
        for &(x, y) in &ring {
            t.positions.push(DVec3::new(x, y, z));
        }
    }
    let id = |i: usize, j: usize| (i * n + j % n) as u32;
    for i in 0..m {
        for j in 0..n {
            t.push_triangle([id(i, j), id(i, j + 1), id(i + 1, j + 1)], face);
            t.push_triangle([id(i, j), id(i + 1, j + 1), id(i + 1, j)], face);
        }
    }
    let c0 = t.positions.len() as u32;
    t.positions.push(DVec3::new(0.0, 0.0, z0));
    let c1 = c0 + 1;
    t.positions.push(DVec3::new(0.0, 0.0, z1));
    for j in 0..n {
        t.push_triangle([c0, id(0, j + 1), id(0, j)], face + 1);
        t.push_triangle([c1, id(m, j), id(m, j + 1)], face + 2);
    }
    t
}

/// Exact volume of [`tube`].
pub fn tube_volume(n: usize, r: f64, length: f64) -> f64 {
    0.5 * n as f64 * r * r * (TAU / n as f64).sin() * length
}

/// A UV sphere of radius `r` about `c`: `n` segments around, `m` rings from pole to pole.
pub fn sphere(c: DVec3, r: f64, n: usize, m: usize, face: u32) -> TriMesh {
    let mut s = TriMesh::new();
    s.positions.push(c + DVec3::new(0.0, 0.0, -r));
    for i in 1..m {
        let (st, ct) = (std::f64::consts::PI * i as f64 / m as f64).sin_cos();
        for j in 0..n {
            let (sp, cp) = (TAU * j as f64 / n as f64).sin_cos();
            s.positions.push(c + r * DVec3::new(st * cp, st * sp, -ct));
        }
    }
    s.positions.push(c + DVec3::new(0.0, 0.0, r));
    let top = (s.positions.len() - 1) as u32;
    let id = |i: usize, j: usize| (1 + (i - 1) * n + j % n) as u32;
    for j in 0..n {
        s.push_triangle([0, id(1, j + 1), id(1, j)], face);
        s.push_triangle([top, id(m - 1, j), id(m - 1, j + 1)], face);
    }
    for i in 1..m - 1 {
        for j in 0..n {
            s.push_triangle([id(i, j), id(i, j + 1), id(i + 1, j + 1)], face);
            s.push_triangle([id(i, j), id(i + 1, j + 1), id(i + 1, j)], face);
        }
    }
    s
}

/// `m` moved by the rigid motion `x -> rot * x + shift` (every vertex, in f64).
pub fn transformed(m: &TriMesh, rot: glam::DMat3, shift: DVec3) -> TriMesh {
    TriMesh { positions: m.positions.iter().map(|&p| rot * p + shift).collect(), ..m.clone() }
}
