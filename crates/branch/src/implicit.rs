//! The lumen of a bifurcation as an implicit function, F < 0 inside, F = 0 on the lumen wall.
//!
//! Each daughter with the aorta is one canal surface ([`Canal`]): the union of balls along a
//! spine that runs up the aorta's axis, turns along a quintic Bezier into the daughter's axis
//! and runs down it, the radius going from the aorta's to the daughter's by a quintic
//! smoothstep. Spine and radius are C2 (the Bezier's end curvature is zero), so each canal's
//! distance function is smooth near its surface, and its gradient is exact (the unit vector
//! from the nearest ball's centre). The two canals coincide up the aorta and part in the
//! crotch, where they are joined by a rolling-ball union of the crotch radius
//! ([`round_union`]): the carina and the grooves in front of and behind it get circular fillets
//! in every plane across them. The offset of a fillet of radius r at distance t has radius
//! r - t, which is why the crotch radius must exceed the wall stack; the turn of each spine
//! is made gentle enough (`Canal::concave_radius`) for the walls on its inner side.

use glam::DVec3;

/// A canal surface: balls along a straight segment `a`..`p0` (radius `r0`), a quintic Bezier
/// `ctrl` from `p0` to `p1` (radius from `r0` to `r1`), and a straight segment `p1`..`b`
/// (radius `r1`).
#[derive(Clone, Debug)]
pub struct Canal {
    pub a: DVec3,
    pub ctrl: [DVec3; 6],
    pub b: DVec3,
    pub r0: f64,
    pub r1: f64,
    /// The Bezier sampled for the coarse search (centre, radius).
    samples: Vec<(DVec3, f64)>,
    /// A ball holding every sample's ball, to skip the curve for far points.
    bound: (DVec3, f64),
}

/// Samples of the Bezier for the coarse search of its nearest ball; the bracket found is then
/// narrowed to round-off by bisection on the distance's derivative.
const SAMPLES: usize = 64;

fn smoothstep(u: f64) -> f64 {
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

impl Canal {
    /// The canal from `a` up the segment to `p0`, turning into the direction `d` at `p1`, down
    /// to `b`. The Bezier's control points are p0, p0 + h t0, p0 + 2 h t0, p1 - 2 h d,
    /// p1 - h d, p1 (t0 = the first segment's direction): three collinear points at each end
    /// make its curvature vanish there, so the spine is C2.
    pub fn new(a: DVec3, p0: DVec3, p1: DVec3, b: DVec3, r0: f64, r1: f64) -> Canal {
        let t0 = (p0 - a).normalize();
        let d = (b - p1).normalize();
        let h = 0.5 * (p1 - p0).length() / 2.0;
        let ctrl = [p0, p0 + h * t0, p0 + 2.0 * h * t0, p1 - 2.0 * h * d, p1 - h * d, p1];
        let mut c = Canal { a, ctrl, b, r0, r1, samples: Vec::new(), bound: (DVec3::ZERO, 0.0) };
        c.samples = (0..SAMPLES).map(|k| c.at(k as f64 / (SAMPLES - 1) as f64)).collect();
        let centre = c.samples.iter().map(|s| s.0).sum::<DVec3>() / SAMPLES as f64;
        let reach = c.samples.iter().map(|s| (s.0 - centre).length() + s.1).fold(0.0, f64::max);
        c.bound = (centre, reach);
        c
    }

    /// The Bezier's point and the radius at parameter u.
    pub fn at(&self, u: f64) -> (DVec3, f64) {
        let v = 1.0 - u;
        let w = [
            v.powi(5),
            5.0 * u * v.powi(4),
            10.0 * u * u * v.powi(3),
            10.0 * u.powi(3) * v * v,
            5.0 * u.powi(4) * v,
            u.powi(5),
        ];
        let p = self.ctrl.iter().zip(w).map(|(c, w)| *c * w).sum();
        (p, self.r0 + (self.r1 - self.r0) * smoothstep(u))
    }

    /// d/du of the Bezier's point and of the radius at u.
    fn derivative(&self, u: f64) -> (DVec3, f64) {
        let v = 1.0 - u;
        let w = [v.powi(4), 4.0 * u * v.powi(3), 6.0 * u * u * v * v, 4.0 * u.powi(3) * v, u.powi(4)];
        let d = (0..5).map(|i| 5.0 * w[i] * (self.ctrl[i + 1] - self.ctrl[i])).sum();
        (d, (self.r1 - self.r0) * 30.0 * u * u * v * v)
    }

    /// d/du of the distance from `p` to the ball at u: zero at the nearest ball. Its root is
    /// found to round-off, where the minimum of the distance itself could only be located to
    /// the square root of it (and the gradient, the direction to the ball's centre, with it).
    fn slope(&self, p: DVec3, u: f64) -> f64 {
        let (c, _) = self.at(u);
        let (dc, dr) = self.derivative(u);
        let w = p - c;
        -w.dot(dc) / w.length() - dr
    }

    /// Signed distance (outside: exact, the distance to the union of balls) and its gradient.
    pub fn eval(&self, p: DVec3) -> (f64, DVec3) {
        let mut best = segment(p, self.a, self.ctrl[0], self.r0);
        let seg = segment(p, self.ctrl[5], self.b, self.r1);
        if seg.0 < best.0 {
            best = seg;
        }
        if (p - self.bound.0).length() - self.bound.1 < best.0 {
            let f = |u: f64| {
                let (c, r) = self.at(u);
                (p - c).length() - r
            };
            let k = (0..SAMPLES)
                .map(|k| (k, (p - self.samples[k].0).length() - self.samples[k].1))
                .fold((0, f64::INFINITY), |m, x| if x.1 < m.1 { x } else { m })
                .0;
            let step = 1.0 / (SAMPLES - 1) as f64;
            let (lo, hi) = ((k as f64 - 1.0).max(0.0) * step, ((k + 1) as f64 * step).min(1.0));
            let (slo, shi) = (self.slope(p, lo), self.slope(p, hi));
            let u = if slo < 0.0 && shi > 0.0 {
                bisect(|u| self.slope(p, u), lo, hi)
            } else if f(lo) <= f(hi) {
                lo
            } else {
                hi
            };
            let (c, r) = self.at(u);
            let l = (p - c).length();
            if l - r < best.0 {
                best = (l - r, (p - c) / l);
            }
        }
        best
    }

    /// The distance to the straight segment's balls alone (the aorta's with `first`, else the
    /// daughter's): what the canal's distance is, bit for bit, where that segment is nearest.
    pub fn straight(&self, p: DVec3, first: bool) -> f64 {
        if first {
            segment(p, self.a, self.ctrl[0], self.r0).0
        } else {
            segment(p, self.ctrl[5], self.b, self.r1).0
        }
    }

    /// The smallest radius of the canal's wall on the inner side of its turn, 1 / curvature
    /// minus the radius, over the Bezier's samples (by differences between neighbours): the
    /// walls offset from the lumen on that side must stay thinner than it.
    pub fn concave_radius(&self) -> f64 {
        let s = &self.samples;
        (1..s.len() - 1)
            .map(|k| {
                let (a, b, c) = (s[k - 1].0, s[k].0, s[k + 1].0);
                // The circle through three points: radius |ab| |bc| |ca| / (4 area).
                let area2 = (b - a).cross(c - a).length();
                let rc = if area2 > 0.0 {
                    (b - a).length() * (c - b).length() * (c - a).length() / (2.0 * area2)
                } else {
                    f64::INFINITY
                };
                rc - s[k].1
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// Distance to the balls of radius r along the segment a..b, and its gradient.
fn segment(p: DVec3, a: DVec3, b: DVec3, r: f64) -> (f64, DVec3) {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    let d = p - (a + t * ab);
    let l = d.length();
    (l - r, if l > 0.0 { d / l } else { ab.any_orthonormal_vector() })
}

/// The rolling-ball union of two canals with radius `r` at `p`, linearised at `p`: the
/// outside (tissue) opened by a ball of radius r, the canals taken as the planes of their
/// distances and gradients there, so a concave corner gets a fillet of radius about r across
/// its edge. With u = r - a, v = r - b and c the cosine between the gradients, the eroded tissue
/// {a >= r, b >= r} is nearest along a face (distance u or v) or at its edge, at
/// sqrt((u^2 + v^2 - 2 c u v) / (1 - c^2)); the value is r minus that distance. Where the
/// nearest is a face the value is the other distance exactly, so a canal away from the corner
/// (or where both coincide) keeps its own distance function bit for bit. The canals' distances
/// and gradients are smooth (C2 spines), so the value is C1. (The exact opening has a crease
/// where the edge of the eroded tissue curves more tightly than r, at the apex of a carina
/// between diverging tubes; the linearised one stays smooth there.)
pub fn round_union(p: DVec3, r: f64, ca: &Canal, cb: &Canal) -> f64 {
    let (a, ga) = ca.eval(p);
    let (b, gb) = cb.eval(p);
    let (u, v) = (r - a, r - b);
    // 1 - c from the difference of the unit normals, accurate where they are nearly parallel
    // (1 - ga . gb would cancel there, and the edge distance divides by it).
    let omc = (0.5 * (ga - gb).length_squared()).min(2.0);
    // Outside both inflated canals, or one surface (both canals up the aorta).
    if (u <= 0.0 && v <= 0.0) || omc <= PARALLEL {
        return a.min(b);
    }
    let c = 1.0 - omc;
    // Nearest on a face: moving by u along a's normal keeps b >= r (or the same for b).
    if u > 0.0 && u * c >= v {
        return a;
    }
    if v > 0.0 && v * c >= u {
        return b;
    }
    // Opposite faces closer than 2 r leave no eroded tissue between them: the distance to the
    // edge grows without bound as c -> -1, held finite here.
    let sin2 = (omc * (2.0 - omc)).max(1e-12);
    let num = (u - v) * (u - v) + 2.0 * u * v * omc;
    r - (num.max(0.0) / sin2).sqrt()
}

/// Normals this close to parallel (1 - cos) belong to one surface: the two canals up the
/// aorta, whose gradients differ by round-off only.
const PARALLEL: f64 = 1e-12;

/// The central-difference step of the gradient, relative to the aorta's radius: the error is
/// about step^2 times the third derivative (1e-12 of the radius), far below what normals need.
const GRADIENT_STEP: f64 = 1e-6;

/// The lumen of a bifurcation: the two canals (aorta with left, aorta with right) and the
/// crotch radius.
#[derive(Clone, Debug)]
pub struct Lumen {
    pub canals: [Canal; 2],
    pub crotch_radius: f64,
    /// A length of the model's size, for the gradient's step.
    pub scale: f64,
    /// How far before and after the point each spine turns.
    pub turn_length: f64,
}

impl Lumen {
    /// F at `p`: the canals joined with the crotch radius at the angle of their gradients.
    pub fn value(&self, p: DVec3) -> f64 {
        round_union(p, self.crotch_radius, &self.canals[0], &self.canals[1])
    }

    /// F and grad F at `p`, the gradient by central differences (the blend's angle varies
    /// with position, so its closed form would need the canals' curvatures).
    pub fn eval(&self, p: DVec3) -> (f64, DVec3) {
        let h = GRADIENT_STEP * self.scale;
        let d = |e: DVec3| (self.value(p + h * e) - self.value(p - h * e)) / (2.0 * h);
        (self.value(p), DVec3::new(d(DVec3::X), d(DVec3::Y), d(DVec3::Z)))
    }

    /// The normal at lumen-wall point `p` when, at every thickness of `levels`, the union is
    /// one canal's own distance along that canal's normal (the canals coinciding up the aorta,
    /// or the face case of the union, which returns the nearer canal's distance bit for bit):
    /// the wall's flow line is then the straight segment along the canal's gradient. `None`
    /// near the crotch.
    pub fn straight_normal(&self, p: DVec3, levels: &[f64]) -> Option<DVec3> {
        let (a, ga) = self.canals[0].eval(p);
        let (b, gb) = self.canals[1].eval(p);
        let (canal, n) = if a <= b { (&self.canals[0], ga) } else { (&self.canals[1], gb) };
        let own = |q: DVec3| {
            let (c, g) = canal.eval(q);
            self.value(q) == c && (g - n).length() <= 1e-12
        };
        (own(p) && levels.iter().all(|&t| own(p + t * n))).then_some(n)
    }

    /// The unit outward normal at `p`.
    pub fn normal(&self, p: DVec3) -> DVec3 {
        self.eval(p).1.normalize_or_zero()
    }

    /// The first point where the ray from `origin` (inside) along unit `dir` leaves the lumen:
    /// marched in steps of `step` up to `reach`, then bisected to round-off. `None` when the
    /// origin is not inside or the ray does not leave within `reach`.
    pub fn exit(&self, origin: DVec3, dir: DVec3, step: f64, reach: f64) -> Option<DVec3> {
        if self.value(origin) >= 0.0 {
            return None;
        }
        let mut lo = 0.0;
        let mut hi = step;
        while self.value(origin + hi * dir) < 0.0 {
            lo = hi;
            hi += step;
            if hi > reach {
                return None;
            }
        }
        Some(origin + bisect(|t| self.value(origin + t * dir), lo, hi) * dir)
    }

    /// Moves `p` onto the surface along the normal at `p`: bracketed along that line, then
    /// bisected, so it cannot jump to another part of the surface further than `reach`.
    pub fn project(&self, p: DVec3, reach: f64) -> Option<DVec3> {
        self.level(p, 0.0, reach)
    }

    /// Moves `p` onto the level set F = `t` along the normal at `p` (as [`Lumen::project`]).
    pub fn level(&self, p: DVec3, t: f64, reach: f64) -> Option<DVec3> {
        let (f, g) = self.eval(p);
        let f = f - t;
        let g = g.normalize_or_zero();
        if f == 0.0 {
            return Some(p);
        }
        // Towards the surface: against the gradient outside, along it inside.
        let dir = if f > 0.0 { -g } else { g };
        let step = f.abs().max(reach * 1e-3);
        let mut lo = 0.0;
        let mut hi = step;
        let same_side = |v: f64| if f > 0.0 { v > 0.0 } else { v < 0.0 };
        while same_side(self.value(p + hi * dir) - t) {
            lo = hi;
            hi += step;
            if hi > reach {
                return None;
            }
        }
        Some(p + bisect(|s| self.value(p + s * dir) - t, lo, hi) * dir)
    }
}

/// The root of `f` in [lo, hi] (f(lo) and f(hi) of opposite signs) to round-off, by regula
/// falsi with the Illinois modification (superlinear, and never leaving the bracket): stops
/// when the bracket no longer shrinks or f is zero, after 200 steps at most.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let (mut flo, mut fhi) = (f(lo), f(hi));
    let mut side = 0i8;
    for _ in 0..200 {
        if flo == 0.0 {
            return lo;
        }
        if fhi == 0.0 {
            return hi;
        }
        let mut x = (lo * fhi - hi * flo) / (fhi - flo);
        // A secant point outside the open bracket (round-off) becomes the midpoint.
        if !(x > lo && x < hi) {
            x = 0.5 * (lo + hi);
            if !(x > lo && x < hi) {
                break;
            }
        }
        let fx = f(x);
        if (fx < 0.0) == (flo < 0.0) {
            lo = x;
            flo = fx;
            if side == -1 {
                fhi *= 0.5;
            }
            side = -1;
        } else {
            hi = x;
            fhi = fx;
            if side == 1 {
                flo *= 0.5;
            }
            side = 1;
        }
    }
    if flo.abs() <= fhi.abs() {
        lo
    } else {
        hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn y_model(rc: f64) -> Lumen {
        let b = DVec3::new(0.0, 0.0, 100.0);
        let (s, c) = 25f64.to_radians().sin_cos();
        let canal = |d: DVec3| {
            Canal::new(DVec3::new(0.0, 0.0, -100.0), b - 10.0 * DVec3::Z, b + 10.0 * d, b + 60.0 * d, 5.0, 3.5)
        };
        Lumen {
            canals: [canal(DVec3::new(s, 0.0, c)), canal(DVec3::new(-s, 0.0, c))],
            crotch_radius: rc,
            scale: 5.0,
            turn_length: 10.0,
        }
    }

    #[test]
    fn far_from_the_junction_the_lumen_is_the_tubes() {
        let m = y_model(4.5);
        assert!(m.value(DVec3::new(5.0, 0.0, 50.0)).abs() < 1e-12);
        let (s, c) = 25f64.to_radians().sin_cos();
        let axis = DVec3::new(0.0, 0.0, 100.0) + 40.0 * DVec3::new(s, 0.0, c);
        assert!(m.value(axis + 3.5 * DVec3::Y).abs() < 1e-12);
        assert!((m.normal(axis + 3.5 * DVec3::Y) - DVec3::Y).length() < 1e-9);
    }

    #[test]
    fn the_canal_is_the_distance_to_its_balls() {
        let m = y_model(4.5);
        let canal = &m.canals[0];
        // Brute force over a fine parameter grid agrees with the search.
        for p in [DVec3::new(3.0, 4.0, 101.0), DVec3::new(-2.0, 1.0, 104.0), DVec3::new(8.0, 0.0, 98.0)] {
            let brute = (0..=20000)
                .map(|k| {
                    let (c, r) = canal.at(k as f64 / 20000.0);
                    (p - c).length() - r
                })
                .fold(f64::INFINITY, f64::min);
            let v = canal.eval(p).0;
            assert!(v <= brute + 1e-9 && v > brute - 1e-6, "{p}: {v} vs {brute}");
        }
        assert!(canal.concave_radius() > 5.0, "{}", canal.concave_radius());
    }

    #[test]
    fn the_fillet_between_two_tubes_is_smooth_and_filled() {
        // Two parallel tubes of radius 1, axes 3 apart: the union is filled between them on the
        // mid-plane (a ball of radius 2 cannot pass between them), each tube keeps its own
        // distance away from the gap, and the value is C1 across the mid-plane.
        let tube = |x: f64| {
            let a = DVec3::new(x, 0.0, -50.0);
            let b = DVec3::new(x, 0.0, 50.0);
            Canal::new(a, DVec3::new(x, 0.0, -10.0), DVec3::new(x, 0.0, 10.0), b, 1.0, 1.0)
        };
        let (ca, cb) = (tube(-1.5), tube(1.5));
        let f = |p: DVec3| round_union(p, 2.0, &ca, &cb);
        assert!(f(DVec3::new(0.0, 0.5, 0.0)) < 0.0);
        assert_eq!(f(DVec3::new(-2.5, 0.0, 0.0)), ca.eval(DVec3::new(-2.5, 0.0, 0.0)).0);
        let h = 1e-5;
        for y in [0.6, 1.0] {
            let slope = |x: f64| (f(DVec3::new(x + h, y, 0.0)) - f(DVec3::new(x - h, y, 0.0))) / (2.0 * h);
            assert!(slope(0.0).abs() < 1e-6 && (slope(1e-3) - slope(-1e-3)).abs() < 1e-2, "{y}");
        }
    }

    #[test]
    fn rays_and_projections_land_on_the_surface() {
        let m = y_model(4.5);
        let b = DVec3::new(0.0, 0.0, 100.0);
        let p = m.exit(b, DVec3::Z, 0.3, 100.0).unwrap();
        assert!(m.value(p).abs() < 1e-9 && p.z > 100.0);
        let q = m.project(DVec3::new(4.0, 1.0, 80.0), 10.0).unwrap();
        let radial = DVec3::new(4.0, 1.0, 0.0).normalize() * 5.0 + DVec3::new(0.0, 0.0, 80.0);
        assert!(m.value(q).abs() < 1e-9 && (q - radial).length() < 1e-9, "{q} {}", m.value(q));
        assert!(m.exit(DVec3::new(50.0, 0.0, 0.0), DVec3::X, 1.0, 10.0).is_none());
    }
}
