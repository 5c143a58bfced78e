//! Prints the lumen's profile and principal curvatures along the front (x = 0) of a Y model.
use branch::implicit::{Canal, Lumen};
use glam::DVec3;
fn main() {
    let b = DVec3::new(0.0, 0.0, 100.0);
    let (s, c) = 25f64.to_radians().sin_cos();
    let rc: f64 = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(4.5);
    let l: f64 = std::env::args().nth(2).map(|a| a.parse().unwrap()).unwrap_or(10.0);
    let canal = |d: DVec3| Canal::new(DVec3::new(0.0, 0.0, -100.0), b - l * DVec3::Z, b + l * d, b + 60.0 * d, 5.0, 3.5);
    let m = Lumen { canals: [canal(DVec3::new(s, 0.0, c)), canal(DVec3::new(-s, 0.0, c))], crotch_radius: rc, scale: 5.0, turn_length: 10.0 };
    println!("concave radius of the turn {:.3}", m.canals[0].concave_radius());
    for i in 0..60 {
        let z = 88.0 + 0.5 * i as f64;
        let o = DVec3::new(0.0, 0.0, z);
        let y = if m.value(o) < 0.0 { m.exit(o, DVec3::Y, 0.05, 50.0).map(|p| p.y).unwrap_or(f64::NAN) } else { f64::NAN };
        let x = if m.value(o) < 0.0 { m.exit(o, DVec3::X, 0.05, 50.0).map(|p| p.x).unwrap_or(f64::NAN) } else { f64::NAN };
        let ky = if y.is_finite() { curv(&m, DVec3::new(0.0, y, z)) } else { (f64::NAN, f64::NAN) };
        let kx = if x.is_finite() { curv(&m, DVec3::new(x, 0.0, z)) } else { (f64::NAN, f64::NAN) };
        println!("z {z:6.2}  front y {y:7.4} k {:7.4} {:7.4}   side x {x:7.4} k {:7.4} {:7.4}", ky.0, ky.1, kx.0, kx.1);
    }
}

/// Principal curvatures at a surface point (positive convex), from differences of normals.
fn curv(m: &Lumen, p: DVec3) -> (f64, f64) {
    let h = 1e-3;
    let n = m.normal(p);
    let t1 = n.any_orthonormal_vector();
    let t2 = n.cross(t1);
    let dn = |t: DVec3| (m.normal(p + h * t) - m.normal(p - h * t)) / (2.0 * h);
    let (a, b, c, d) = (dn(t1).dot(t1), dn(t2).dot(t1), dn(t1).dot(t2), dn(t2).dot(t2));
    let tr = a + d;
    let disc = ((tr * tr / 4.0) - (a * d - b * c)).max(0.0).sqrt();
    (tr / 2.0 - disc, tr / 2.0 + disc)
}
