//! Bench harness for the surface pipeline (`cargo bench -p sweep`): builds the AneuPy default
//! case (all regions) at several resolutions and prints the median time, triangle count and
//! time per triangle. A plain harness (no criterion) keeps the build light on 2 cores; the
//! side-by-side comparison with gmsh is `scripts/bench-peers`.

use aneumesh_core::Tolerances;
use std::time::Instant;
use sweep::cases::{self, IdealizedParams, RegionSet};
use sweep::{build_model, Interp, Resolution};

fn main() {
    let p = IdealizedParams::default();
    println!("{:>8} {:>10} {:>12} {:>14}", "edge_mm", "triangles", "median_ms", "ns_per_tri");
    for h in [2.0, 1.0, 0.5, 0.25] {
        let mut times = Vec::new();
        let mut tris = 0;
        for _ in 0..7 {
            let t = Instant::now();
            let loft = cases::idealized(&p, Interp::Pchip).unwrap();
            let m = build_model(
                &loft,
                &RegionSet::Layered.stack(),
                &Resolution { edge_length: h, ..Default::default() },
                &Tolerances::default(),
            )
            .unwrap();
            times.push(t.elapsed().as_secs_f64());
            tris = m.regions().iter().map(|r| r.triangles.len()).sum::<usize>();
        }
        times.sort_by(f64::total_cmp);
        let med = times[times.len() / 2];
        println!("{:>8} {:>10} {:>12.2} {:>14.1}", h, tris, med * 1e3, med * 1e9 / tris as f64);
    }
}
