//! The global overlap check: distinct parts of the sweep must not meet.
//!
//! The fold check (`model::check_fold`, and `PlanesCross` for given planes) is local: it proves
//! that neighbouring sections do not cross, so the sweep is a local embedding, but a centerline
//! that doubles back, sections whose origins go backwards, or a helix coiled tighter than the
//! vessel's diameter pass it and give surfaces that enclose points twice. A local embedding of
//! a ball whose boundary is embedded is an embedding (every point inside the boundary has
//! winding number 1, and each preimage of an orientation-preserving local embedding counts
//! +1), so it suffices to prove that the outer wall (tube and end caps) does not meet itself
//! between ring intervals that share no ring; the inner layers, nested on the same rays, then
//! follow.
//!
//! The steps:
//!
//! 1. Per ring, its centre in space and its reach (the largest distance from the centre to an
//!    outer-wall vertex). Every point of a ring interval's outer triangles lies within
//!    `max(reach)` of the segment between its two ring centres (a triangle's point is a convex
//!    combination of ring points; the same combination of ring centres lies on the segment), so
//!    that capsule holds the interval's surface, and the first and last hold the caps too.
//! 2. Broad phase: the capsules' boxes, sorted and swept along the axis on which the ring
//!    centres spread most (sweep and prune), then the capsule test itself (segment distance
//!    below the sum of the radii). Intervals that share a ring are the fold check's.
//! 3. Neighbours along the vessel always have overlapping capsules (on a straight tube every
//!    interval within a diameter), and they are excluded by a proof rather than by a window of
//!    arc length (a window of pi times the outer radius is not safe where the radius changes: a
//!    thin neck can turn on itself and come back into a wide sac within the sac's window): a
//!    separating axis. The section planes of the rings between the two intervals fan out from
//!    the centres of curvature, so the tangent of a ring between them (the middle one, or
//!    either end) is an axis on which the two intervals' vertices project to disjoint
//!    intervals, on a straight tube as on a bend of up to almost a full turn. First with a
//!    bound per ring (a ring in the plane of normal t and of reach r projects onto axis a
//!    within `r sqrt(1 - (a . t)^2)` of its centre's projection), then with the vertices.
//! 4. What remains is decided exactly: the two intervals' outer triangles (and the cap fans of
//!    the first and last interval) as one small mesh through
//!    [`aneumesh_core::intersect::find_self_intersections`], the predicates the tests use, and
//!    only a pair of triangles from the two parts that meet refuses the model.
//!
//! On a model that does not come back to itself only steps 1 to 3 run, on a few numbers per
//! interval pair: well under a millisecond for the default case.

use crate::error::SweepError;
use crate::loft::Loft;
use aneumesh_core::intersect::find_self_intersections;
use aneumesh_core::TriMesh;
use centerline::Frame;
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// Refuses a sweep whose outer wall meets itself between ring intervals that share no ring.
///
/// `rings` are the rings' arc lengths, `frames` their frames, `centers` the section centres in
/// the frames' planes, `n` the segments around, and `outer(k, j)` the position of the outer
/// wall's vertex at ring k, angle j. `tris(k, j)` gives the two triangles of tube quad (k, j)
/// as (ring, angle) corners, the model's own split, so that the exact test sees the very
/// triangles that will be written.
pub(crate) fn check_overlap(
    rings: &[f64],
    frames: &[Frame],
    centers: &[DVec2],
    n: usize,
    outer: impl Fn(usize, usize) -> DVec3 + Sync,
    tris: impl Fn(usize, usize) -> [[(usize, usize); 3]; 2] + Sync,
) -> Result<(), SweepError> {
    let nr = rings.len();
    // Intervals 0..nr - 1; a pair that shares no ring needs at least three.
    if nr < 4 || n < 3 {
        return Ok(());
    }
    // 1. Ring centres and reaches.
    let c: Vec<DVec3> = frames.iter().zip(centers).map(|(f, p)| Loft::to_space(f, *p)).collect();
    let reach: Vec<f64> =
        (0..nr).into_par_iter().map(|k| (0..n).map(|j| (outer(k, j) - c[k]).length()).fold(0.0, f64::max)).collect();
    // Round-off of positions and frames: far below any gap that matters, far above f64's.
    let scale = c.iter().map(|p| p.abs().max_element()).fold(0.0, f64::max) + reach.iter().cloned().fold(0.0, f64::max);
    let slack = 1e-9 * scale;
    if !slack.is_finite() {
        return Ok(());
    }
    let ni = nr - 1;
    let rho: Vec<f64> = (0..ni).map(|i| reach[i].max(reach[i + 1]) + slack).collect();

    // 2. Broad phase: sweep and prune along the axis of the largest spread of the centres.
    let (lo, hi) = c
        .iter()
        .fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let spread = hi - lo;
    let axis = if spread.x >= spread.y && spread.x >= spread.z {
        0
    } else if spread.y >= spread.z {
        1
    } else {
        2
    };
    let boxes: Vec<(DVec3, DVec3)> = (0..ni)
        .map(|i| (c[i].min(c[i + 1]) - DVec3::splat(rho[i]), c[i].max(c[i + 1]) + DVec3::splat(rho[i])))
        .collect();
    let mut order: Vec<usize> = (0..ni).collect();
    order.sort_unstable_by(|&a, &b| boxes[a].0[axis].total_cmp(&boxes[b].0[axis]).then(a.cmp(&b)));
    let mut candidates: Vec<(usize, usize, f64)> = Vec::new();
    for (p, &i) in order.iter().enumerate() {
        let (ilo, ihi) = boxes[i];
        for &j in &order[p + 1..] {
            let (jlo, jhi) = boxes[j];
            if jlo[axis] > ihi[axis] {
                break;
            }
            let (a, b) = (i.min(j), i.max(j));
            if b < a + 2 || !(ilo.cmple(jhi).all() && jlo.cmple(ihi).all()) {
                continue;
            }
            let d = segment_distance(c[a], c[a + 1], c[b], c[b + 1]);
            if d > rho[a] + rho[b] {
                continue;
            }
            // 3. Neighbours along the vessel: a separating axis.
            if !separated(&c, &reach, frames, a, b, slack, n, &outer) {
                candidates.push((a, b, d));
            }
        }
    }
    if candidates.is_empty() {
        return Ok(());
    }
    // 4. Exactly, in the order of the arc lengths, so the error names the same pair on any
    // number of threads.
    candidates.sort_unstable_by_key(|x| (x.0, x.1));
    let last = ni - 1;
    let hit = candidates.par_iter().find_first(|&&(a, b, _)| parts_meet(a, b, last, n, &c, &outer, &tris));
    match hit {
        None => Ok(()),
        Some(&(a, b, d)) => Err(SweepError::Overlap {
            s0: 0.5 * (rings[a] + rings[a + 1]),
            s1: 0.5 * (rings[b] + rings[b + 1]),
            distance: d,
            radius: reach[a].max(reach[a + 1]).max(reach[b]).max(reach[b + 1]),
        }),
    }
}

/// Whether intervals a < b (rings a, a + 1 and b, b + 1) are separated along the tangent of a
/// ring between them (b's first, a's last or the middle one): by the bound per ring, else by
/// their vertices.
#[allow(clippy::too_many_arguments)]
fn separated(
    c: &[DVec3],
    reach: &[f64],
    frames: &[Frame],
    a: usize,
    b: usize,
    slack: f64,
    n: usize,
    outer: &impl Fn(usize, usize) -> DVec3,
) -> bool {
    let axes = [(a + 1 + b) / 2, a + 1, b];
    let apart = |x: (f64, f64), y: (f64, f64)| x.1 < y.0 || y.1 < x.0;
    // The bound per ring, on each axis.
    let bound = |t: DVec3, k: usize| {
        let along = frames[k].tangent.dot(t);
        let half = reach[k] * (1.0 - along * along).max(0.0).sqrt() + slack;
        let m = c[k].dot(t);
        (m - half, m + half)
    };
    let join = |x: (f64, f64), y: (f64, f64)| (x.0.min(y.0), x.1.max(y.1));
    for &m in &axes {
        let t = frames[m].tangent;
        let pa = join(bound(t, a), bound(t, a + 1));
        let pb = join(bound(t, b), bound(t, b + 1));
        if apart(pa, pb) {
            return true;
        }
    }
    // The vertices themselves (non-round sections reach less far in most directions).
    let project = |t: DVec3, k: usize| {
        (0..n).map(|j| outer(k, j).dot(t)).fold((f64::INFINITY, f64::NEG_INFINITY), |r, x| (r.0.min(x), r.1.max(x)))
    };
    for &m in &axes {
        let t = frames[m].tangent;
        let pa = join(project(t, a), project(t, a + 1));
        let pb = join(project(t, b), project(t, b + 1));
        if apart((pa.0 - slack, pa.1 + slack), (pb.0 - slack, pb.1 + slack)) {
            return true;
        }
    }
    false
}

/// Whether the outer triangles of intervals a < b (with the inlet cap when a is the first
/// interval, the outlet cap when b is the `last`) meet, decided exactly.
fn parts_meet(
    a: usize,
    b: usize,
    last: usize,
    n: usize,
    c: &[DVec3],
    outer: &impl Fn(usize, usize) -> DVec3,
    tris: &impl Fn(usize, usize) -> [[(usize, usize); 3]; 2],
) -> bool {
    // Local vertices: rings a, a + 1, b, b + 1 (n each), then the cap centres.
    let ring_base = |k: usize| -> u32 {
        let slot = if k == a {
            0
        } else if k == a + 1 {
            1
        } else if k == b {
            2
        } else {
            3
        };
        (slot * n) as u32
    };
    let mut mesh = TriMesh::new();
    for k in [a, a + 1, b, b + 1] {
        mesh.positions.extend((0..n).map(|j| outer(k, j)));
    }
    // Which part each triangle belongs to (0: a's, 1: b's).
    let mut part = Vec::new();
    for (p, k) in [(0u8, a), (1u8, b)] {
        for j in 0..n {
            for t in tris(k, j) {
                mesh.push_triangle(t.map(|(kk, jj)| ring_base(kk) + (jj % n) as u32), 0);
                part.push(p);
            }
        }
    }
    // The caps as fans from their centres: the same planar polygon as the cap's triangles
    // (the outer ring is star-shaped about the centre).
    for (p, k, on) in [(0u8, a, a == 0), (1u8, b + 1, b == last)] {
        if !on {
            continue;
        }
        let centre = mesh.positions.len() as u32;
        mesh.positions.push(c[k]);
        for j in 0..n {
            mesh.push_triangle([centre, ring_base(k) + j as u32, ring_base(k) + ((j + 1) % n) as u32], 0);
            part.push(p);
        }
    }
    find_self_intersections(&mesh, usize::MAX).iter().any(|&(s, t)| part[s as usize] != part[t as usize])
}

/// The distance between segments [p0, p1] and [q0, q1] (closest points by the clamped
/// parameters of the two lines, degenerate segments included).
pub(crate) fn segment_distance(p0: DVec3, p1: DVec3, q0: DVec3, q1: DVec3) -> f64 {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.length_squared(), d2.length_squared(), d2.dot(r));
    let (s, t) = if a <= f64::MIN_POSITIVE && e <= f64::MIN_POSITIVE {
        (0.0, 0.0)
    } else if a <= f64::MIN_POSITIVE {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let cc = d1.dot(r);
        if e <= f64::MIN_POSITIVE {
            ((-cc / a).clamp(0.0, 1.0), 0.0)
        } else {
            let bb = d1.dot(d2);
            let denom = a * e - bb * bb;
            let mut s = if denom > 0.0 { ((bb * f - cc * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (bb * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-cc / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((bb - cc) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).length()
}

#[cfg(test)]
mod tests {
    use super::segment_distance;
    use glam::DVec3;

    #[test]
    fn segment_distances() {
        let v = DVec3::new;
        // Crossing at right angles, one above the other.
        assert!((segment_distance(v(-1., 0., 0.), v(1., 0., 0.), v(0., -1., 2.), v(0., 1., 2.)) - 2.0).abs() < 1e-15);
        // Parallel and overlapping.
        assert!((segment_distance(v(0., 0., 0.), v(2., 0., 0.), v(1., 3., 0.), v(5., 3., 0.)) - 3.0).abs() < 1e-15);
        // End to end along one line.
        assert!((segment_distance(v(0., 0., 0.), v(1., 0., 0.), v(3., 0., 0.), v(4., 0., 0.)) - 2.0).abs() < 1e-15);
        // A point and a segment.
        assert!((segment_distance(v(0., 1., 0.), v(0., 1., 0.), v(-1., 0., 0.), v(1., 0., 0.)) - 1.0).abs() < 1e-15);
        // Skew, closest points at the ends.
        let d = segment_distance(v(0., 0., 0.), v(1., 0., 0.), v(2., 1., 0.), v(2., 2., 0.));
        assert!((d - 2f64.sqrt()).abs() < 1e-15, "{d}");
    }
}
