use branch::implicit::{Canal, Lumen};
use glam::DVec3;
fn main() {
    let b = DVec3::new(0.0, 0.0, 100.0);
    let (s, c) = 25f64.to_radians().sin_cos();
    let canal = |d: DVec3| Canal::new(DVec3::new(0.0, 0.0, -100.0), b - 10.0 * DVec3::Z, b + 10.0 * d, b + 60.0 * d, 5.0, 3.5);
    let m = Lumen { canals: [canal(DVec3::new(s, 0.0, c)), canal(DVec3::new(-s, 0.0, c))], crotch_radius: 4.5, scale: 5.0, turn_length: 10.0 };
    for i in 0..12 {
        let p = DVec3::new(0.59, 0.11, 112.0 + 0.5 * i as f64);
        let (f, g) = m.eval(p);
        println!("z {:.2} F {f:.6} g {g:.4} a {:.4} b {:.4}", p.z, m.canals[0].eval(p).0, m.canals[1].eval(p).0);
    }
}
