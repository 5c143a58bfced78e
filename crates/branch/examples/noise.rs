use branch::implicit::{round_union, Canal, Lumen};
use glam::DVec3;
fn main() {
    let b = DVec3::new(0.0, 0.0, 100.0);
    let (s, c) = 25f64.to_radians().sin_cos();
    let canal = |d: DVec3| Canal::new(DVec3::new(0.0, 0.0, -100.0), b - 10.0 * DVec3::Z, b + 10.0 * d, b + 60.0 * d, 5.0, 3.5);
    let m = Lumen { canals: [canal(DVec3::new(s, 0.0, c)), canal(DVec3::new(-s, 0.0, c))], crotch_radius: 6.0, scale: 5.0 };
    let p0 = m.exit(DVec3::new(0.0, 0.0, 90.85), DVec3::Y, 0.05, 50.0).unwrap();
    for i in 0..10 {
        let p = p0 + DVec3::new(0.0, 0.0, 2e-2 * i as f64);
        let (a, ga) = m.canals[0].eval(p);
        let (bb, gb) = m.canals[1].eval(p);
        println!("{:.1e} F {:.15} a {:.12} b {:.12} c {:.12} n {:.9}", 1e-4 * i as f64, m.value(p), a, bb, ga.dot(gb), m.normal(p));
        
    }
}
