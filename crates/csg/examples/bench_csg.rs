//! Times the boolean alone (no file I/O) on the benchmark's two cases, for profiling:
//! `cargo run --release -p csg --example bench_csg [n] [m]` (default 256 x 256).

use csg::shapes::{transformed, tube};
use csg::{boolean, Op};
use glam::{DMat3, DVec3};
use std::time::Instant;

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (n, m) = (args.first().copied().unwrap_or(256), args.get(1).copied().unwrap_or(256));
    let outer = tube(n, m, 10.0, 0.0, 30.0, 1);
    let inner = tube(n, m, 7.0, 0.0, 30.0, 4);
    let a = tube(n, m, 5.0, -20.0, 20.0, 1);
    let b = transformed(
        &tube(n, m, 4.0, -20.0, 20.0, 4),
        DMat3::from_rotation_x(std::f64::consts::FRAC_PI_2),
        DVec3::new(0.5, 0.0, 0.0),
    );
    for (name, x, y, op) in
        [("nested difference", &outer, &inner, Op::Difference), ("crossing union", &a, &b, Op::Union)]
    {
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t = Instant::now();
            let r = boolean(x, y, op).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
            std::hint::black_box(r);
        }
        let r = boolean(x, y, op).unwrap();
        println!(
            "{name}: {} + {} triangles -> {} in {:.1} ms (best of 3)",
            x.triangles.len(),
            y.triangles.len(),
            r.mesh.triangles.len(),
            best * 1e3
        );
    }
}
