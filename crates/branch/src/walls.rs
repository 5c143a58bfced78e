//! Step 3 of the crate docs: the wall boundaries as level sets of the lumen's function. The
//! boundary at thickness t is {F = t}: the round union of the canals inflated by t with the
//! crotch radius less t, so boundaries at different thicknesses can never cross. Each lumen
//! vertex is carried to every level along the gradient flow of F (dx/ds = grad F / |grad F|^2,
//! F rising at unit rate): flow lines do not cross either, so the offset triangles keep their
//! orientation where plain normal offsets would fold (where the walls are thicker than the
//! lumen's concave radius, on the web between the daughters). Where F is one canal's own
//! distance the flow line is the straight normal, and the vertex moves along it exactly.

use crate::implicit::Lumen;
use glam::DVec3;
use rayon::prelude::*;

/// Flow steps per crotch radius of thickness (each a midpoint step), and at least this many
/// per level, so a step crosses a small part of the fillet's curvature.
const STEPS_PER_RADIUS: f64 = 6.0;
const MIN_STEPS: usize = 4;

/// Every point carried to each level of `levels` (increasing, positive), as
/// `out[i * levels.len() + l]`.
pub fn offsets(lumen: &Lumen, points: &[DVec3], levels: &[f64]) -> Vec<DVec3> {
    points.par_iter().flat_map_iter(|&p| carry(lumen, p, levels)).collect()
}

/// One point carried to every level.
fn carry(lumen: &Lumen, p: DVec3, levels: &[f64]) -> Vec<DVec3> {
    if let Some(n) = lumen.straight_normal(p, levels) {
        return levels.iter().map(|&t| p + t * n).collect();
    }
    let mut out = Vec::with_capacity(levels.len());
    let (mut x, mut f) = (p, 0.0);
    for &t in levels {
        let m = (((t - f) / lumen.crotch_radius) * STEPS_PER_RADIUS).ceil().max(MIN_STEPS as f64) as usize;
        let h = (t - f) / m as f64;
        for _ in 0..m {
            let mid = x + 0.5 * h * flow(lumen, x);
            x += h * flow(lumen, mid);
        }
        // Back onto the level exactly, along the normal there.
        x = lumen.level(x, t, lumen.crotch_radius).unwrap_or(x);
        f = t;
        out.push(x);
    }
    out
}

/// The flow's velocity: grad F / |grad F|^2.
fn flow(lumen: &Lumen, x: DVec3) -> DVec3 {
    let g = lumen.eval(x).1;
    g / g.length_squared().max(1e-300)
}
