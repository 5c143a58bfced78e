//! Step 3 of the crate docs: the wall boundaries along the flow lines of the lumen function's
//! gradient. Each lumen vertex is carried along its flow line (dx/ds = grad F / |grad F|) by
//! the arc length of each boundary's thickness. The flow lines of a smooth field do not cross,
//! so two boundaries cannot meet and the offset triangles keep their orientation where
//! straight normal offsets would fold (where the walls are thicker than the lumen's concave
//! radius, on the web between the daughters); and the distance travelled is the thickness
//! itself, where the blend's level sets crowd (its gradient exceeds 1 there, so a level set
//! F = t would be up to a fifth thinner; along the flow lines it is within a tenth). Where F is one canal's own distance the flow line is
//! the straight normal, and the vertex moves along it exactly.

use crate::implicit::Lumen;
use glam::DVec3;
use rayon::prelude::*;

/// Flow steps (classical Runge-Kutta) per crotch radius of thickness, and at least this many
/// per boundary: each step crosses a small part of the fillet's curvature.
const STEPS_PER_RADIUS: f64 = 4.0;
const MIN_STEPS: usize = 2;

/// Every point carried to each thickness of `levels` (increasing, positive), as
/// `out[i * levels.len() + l]`; a point with a known exact normal (a straight iliac's circle)
/// moves along it.
pub fn offsets(lumen: &Lumen, points: &[DVec3], exact: &[Option<DVec3>], levels: &[f64]) -> Vec<DVec3> {
    points
        .par_iter()
        .zip(exact)
        .flat_map_iter(|(&p, n)| match n {
            Some(n) => levels.iter().map(|&t| p + t * *n).collect(),
            None => carry(lumen, p, levels),
        })
        .collect()
}

/// One point carried to every thickness.
fn carry(lumen: &Lumen, p: DVec3, levels: &[f64]) -> Vec<DVec3> {
    if let Some(n) = lumen.straight_normal(p, levels) {
        return levels.iter().map(|&t| p + t * n).collect();
    }
    let mut out = Vec::with_capacity(levels.len());
    let (mut x, mut s) = (p, 0.0);
    for &t in levels {
        let m = (((t - s) / lumen.crotch_radius) * STEPS_PER_RADIUS).ceil().max(MIN_STEPS as f64) as usize;
        let h = (t - s) / m as f64;
        for _ in 0..m {
            let k1 = lumen.normal(x);
            let k2 = lumen.normal(x + 0.5 * h * k1);
            let k3 = lumen.normal(x + 0.5 * h * k2);
            let k4 = lumen.normal(x + h * k3);
            x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        s = t;
        out.push(x);
    }
    out
}
