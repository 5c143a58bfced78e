//! Property and fuzz tests: random rigid motions of generated solids and random small solids on
//! a coarse grid (so coplanar, collinear and touching configurations are frequent). Each case is
//! numbered by its seed, printed on failure; failing seeds found while developing are kept as
//! named tests in `regressions.rs`.

mod common;
use common::*;
use csg::shapes::*;
use csg::{boolean, Op};
use glam::{DMat3, DVec3};

/// xorshift64*: a small seeded generator, so every case is reproducible from its seed.
pub struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn rotation(&mut self) -> DMat3 {
        let axis = DVec3::new(self.unit() - 0.5, self.unit() - 0.5, self.unit() - 0.5).normalize();
        DMat3::from_axis_angle(axis, std::f64::consts::TAU * self.unit())
    }
}

/// Runs `f(seed)` and names the seed if it panics.
fn for_seeds(n: u64, base: u64, f: impl Fn(u64) + std::panic::RefUnwindSafe) {
    for k in 0..n {
        let seed = base + k;
        if std::panic::catch_unwind(|| f(seed)).is_err() {
            panic!("failing seed {seed} (base {base}); keep it as a regression test");
        }
    }
}

#[test]
fn random_rigid_motions_of_crossing_tubes_keep_volumes() {
    for_seeds(12, 1000, |seed| {
        let mut rng = Rng(seed * 0x9E37_79B9_7F4A_7C15 + 1);
        let a = tube(16, 4, 5.0, -15.0, 15.0, 1);
        let tilt = DMat3::from_rotation_x(0.3 + 1.2 * rng.unit());
        let b = transformed(&tube(12, 5, 3.5, -15.0, 15.0, 4), tilt, DVec3::new(rng.unit() - 0.5, 0.0, rng.unit()));
        let (u0, d0, i0) = all_ops(&a, &b, &format!("seed {seed} unmoved"));
        // The same pair moved rigidly as one: volumes are invariant.
        let (r, s) = (rng.rotation(), DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 50.0);
        let (u, d, i) = all_ops(&transformed(&a, r, s), &transformed(&b, r, s), &format!("seed {seed} moved"));
        for (x, y, w) in [(u, u0, "union"), (d, d0, "difference"), (i, i0, "intersection")] {
            assert!(rel(x, y) < 1e-9, "seed {seed} {w}: {x} moved vs {y}");
        }
    });
}

#[test]
fn random_spheres_against_boxes_and_tubes() {
    for_seeds(12, 2000, |seed| {
        let mut rng = Rng(seed * 0x9E37_79B9_7F4A_7C15 + 7);
        let r = rng.rotation();
        let a = transformed(&cuboid(DVec3::splat(-3.0), DVec3::splat(3.0), 1), r, DVec3::ZERO);
        let c = DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 6.0 - 3.0;
        let s = sphere(c, 1.0 + 2.0 * rng.unit(), 12, 6, 2);
        all_ops(&a, &s, &format!("seed {seed} box and sphere"));
        let t = transformed(&tube(10, 3, 2.0, -4.0, 4.0, 3), rng.rotation(), c * 0.5);
        all_ops(&t, &s, &format!("seed {seed} tube and sphere"));
    });
}

/// A box with integer corners in 0..=4, not flat.
fn grid_box(rng: &mut Rng) -> (DVec3, DVec3) {
    loop {
        let p = [0; 3].map(|_| rng.below(5) as f64);
        let q = [0; 3].map(|_| rng.below(5) as f64);
        let lo = DVec3::new(p[0].min(q[0]), p[1].min(q[1]), p[2].min(q[2]));
        let hi = DVec3::new(p[0].max(q[0]), p[1].max(q[1]), p[2].max(q[2]));
        if (hi - lo).min_element() > 0.0 {
            return (lo, hi);
        }
    }
}

fn box_volume(lo: DVec3, hi: DVec3) -> f64 {
    let d = (hi - lo).max(DVec3::ZERO);
    d.x * d.y * d.z
}

#[test]
fn fuzz_grid_boxes_match_exact_volumes() {
    // Boxes on a 5-point grid share faces, edges and vertices in every combination.
    for_seeds(400, 0, |seed| {
        let mut rng = Rng(seed * 0x9E37_79B9_7F4A_7C15 + 3);
        let ((la, ha), (lb, hb)) = (grid_box(&mut rng), grid_box(&mut rng));
        let (a, b) = (cuboid(la, ha, 1), cuboid(lb, hb, 2));
        let (u, d, i) = all_ops(&a, &b, &format!("seed {seed} boxes {la} {ha} / {lb} {hb}"));
        let vi = box_volume(la.max(lb), ha.min(hb));
        let (va, vb) = (box_volume(la, ha), box_volume(lb, hb));
        assert!((i - vi).abs() <= 1e-12 * va.max(vb), "seed {seed}: intersection {i} != {vi}");
        assert!((u - (va + vb - vi)).abs() <= 1e-12 * va.max(vb), "seed {seed}: union {u}");
        assert!((d - (va - vi)).abs() <= 1e-12 * va.max(vb), "seed {seed}: difference {d}");
    });
}

#[test]
fn fuzz_grid_boxes_rotated_together_are_exact() {
    // Rotated, faces that were coplanar are coplanar only up to rounding (1e-16 apart, crossing
    // at angles of 1e-16). The boolean snaps such near-coincidences within its one tolerance, so
    // every operation must succeed (no `CsgError::Robustness`), pass every check and give the
    // exact volume to rounding. Seeds 500..560 are the pairs of which 34 were refused before the
    // snapping; seeds 560..760 are also translated far from the origin.
    for_seeds(260, 500, |seed| {
        let mut rng = Rng(seed * 0x9E37_79B9_7F4A_7C15 + 5);
        let ((la, ha), (lb, hb)) = (grid_box(&mut rng), grid_box(&mut rng));
        let r = rng.rotation();
        let shift =
            if seed < 560 { DVec3::ZERO } else { (DVec3::new(rng.unit(), rng.unit(), rng.unit()) - 0.5) * 200.0 };
        let (a, b) = (transformed(&cuboid(la, ha, 1), r, shift), transformed(&cuboid(lb, hb, 2), r, shift));
        let vi = box_volume(la.max(lb), ha.min(hb));
        let (va, vb) = (box_volume(la, ha), box_volume(lb, hb));
        for (op, want) in [(Op::Union, va + vb - vi), (Op::Difference, va - vi), (Op::Intersection, vi)] {
            let out = boolean(&a, &b, op).unwrap_or_else(|e| panic!("seed {seed} {op:?}: {e}"));
            let got = check_output(&out, &a, &b, &format!("seed {seed} {op:?}"));
            assert!((got - want).abs() <= 1e-9 * va.max(vb), "seed {seed} {op:?}: {got} != {want}");
        }
    });
}

/// A positively oriented tetrahedron with corners on a 4-point grid.
fn grid_tetra(rng: &mut Rng) -> aneumesh_core::TriMesh {
    loop {
        let p: Vec<DVec3> =
            (0..4).map(|_| DVec3::new(rng.below(4) as f64, rng.below(4) as f64, rng.below(4) as f64)).collect();
        let vol = (p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0]));
        if vol == 0.0 {
            continue;
        }
        let mut m = aneumesh_core::TriMesh { positions: p, ..Default::default() };
        let (a, b) = if vol > 0.0 { (1, 2) } else { (2, 1) };
        m.push_triangle([0, b, a], 1);
        m.push_triangle([0, a, 3], 2);
        m.push_triangle([0, 3, b], 3);
        m.push_triangle([a, b, 3], 4);
        return m;
    }
}

#[test]
fn fuzz_grid_tetrahedra() {
    for_seeds(600, 0, |seed| {
        let mut rng = Rng(seed * 0x9E37_79B9_7F4A_7C15 + 11);
        let (a, b) = (grid_tetra(&mut rng), grid_tetra(&mut rng));
        all_ops(&a, &b, &format!("seed {seed} tetrahedra {:?} / {:?}", a.positions, b.positions));
    });
}

#[test]
fn fuzz_grid_tetrahedra_moved_together_keep_volumes() {
    // Grid tetrahedra share vertices, edges and faces in every combination; moved rigidly as one
    // they share them only up to rounding, and the volumes must not change.
    for_seeds(300, 5000, |seed| {
        let mut rng = Rng(seed * 0x9E37_79B9_7F4A_7C15 + 13);
        let (a, b) = (grid_tetra(&mut rng), grid_tetra(&mut rng));
        let (u0, d0, i0) = all_ops(&a, &b, &format!("seed {seed} unmoved"));
        let (r, s) = (rng.rotation(), DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 20.0);
        let (u, d, i) = all_ops(&transformed(&a, r, s), &transformed(&b, r, s), &format!("seed {seed} moved"));
        let scale = a.signed_volume().max(b.signed_volume());
        for (x, y, w) in [(u, u0, "union"), (d, d0, "difference"), (i, i0, "intersection")] {
            assert!((x - y).abs() <= 1e-9 * scale, "seed {seed} {w}: {x} moved vs {y}");
        }
    });
}

/// Whether some face of `a` and some face of `b` lie in one plane (exactly): where they overlap
/// the booleans keep one input's piece, so the operands' pieces legitimately differ there.
fn any_coplanar_faces(a: &aneumesh_core::TriMesh, b: &aneumesh_core::TriMesh) -> bool {
    let corners = |m: &aneumesh_core::TriMesh, t: &[u32; 3]| t.map(|v| m.positions[v as usize]);
    a.triangles.iter().any(|ta| {
        let p = corners(a, ta);
        b.triangles.iter().any(|tb| corners(b, tb).iter().all(|&q| csg::orient3(p[0], p[1], p[2], q) == 0))
    })
}

/// A's pieces inside B are the same triangles in A & B and in B - A (the sections' `a & b`
/// and `b - a` regions share them as their interface), so no step may depend on which operand
/// a triangle belongs to. Grid tetrahedra meet edge on edge all the time, at crossings no f64
/// holds; pairs with coplanar faces are left out (there one input's coincident piece is kept).
#[test]
fn operand_order_does_not_change_the_pieces() {
    for_seeds(400, 7000, |seed| {
        let mut rng = Rng(seed * 0x9E37_79B9_7F4A_7C15 + 17);
        let (a, b) = (grid_tetra(&mut rng), grid_tetra(&mut rng));
        if any_coplanar_faces(&a, &b) {
            return;
        }
        let (r, s) = (rng.rotation(), DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 20.0);
        for (a, b) in [(a.clone(), b.clone()), (transformed(&a, r, s), transformed(&b, r, s))] {
            let and = boolean(&a, &b, Op::Intersection).unwrap();
            let minus = boolean(&b, &a, Op::Difference).unwrap();
            assert_eq!(pieces_of(&and, 0), pieces_of(&minus, 1), "seed {seed}: a's pieces in a & b and b - a");
            let swapped = boolean(&b, &a, Op::Intersection).unwrap();
            assert_eq!(pieces_of(&and, 0), pieces_of(&swapped, 1), "seed {seed}: a's pieces in a & b and b & a");
        }
    });
    let mut checked = 0;
    for seed in 7000..7400 {
        let mut rng = Rng(seed * 0x9E37_79B9_7F4A_7C15 + 17);
        checked += usize::from(!any_coplanar_faces(&grid_tetra(&mut rng), &grid_tetra(&mut rng)));
    }
    assert!(checked >= 100, "only {checked} of 400 pairs without coplanar faces");
}

#[test]
fn same_output_on_one_and_two_threads() {
    let a = tube(48, 12, 5.0, -15.0, 15.0, 1);
    let b = transformed(&tube(40, 12, 4.0, -15.0, 15.0, 4), DMat3::from_rotation_y(1.1), DVec3::new(0.3, 0.1, 0.0));
    let outer = tube(32, 6, 10.0, 0.0, 30.0, 1);
    let inner = tube(32, 9, 7.0, 0.0, 30.0, 4);
    for (x, y) in [(&a, &b), (&outer, &inner)] {
        for op in [Op::Union, Op::Difference, Op::Intersection] {
            let run = |threads| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| boolean(x, y, op).unwrap())
            };
            let (one, two) = (run(1), run(2));
            assert!(!one.mesh.triangles.is_empty());
            assert_eq!(one, two, "{op:?}: 1 and 2 threads differ");
        }
    }
}
