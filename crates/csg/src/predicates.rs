//! Exact predicates: the only place in the crate where geometric signs are taken.
//!
//! Every decision of the boolean (which side of a plane a vertex lies on, whether an edge passes
//! through a triangle, inside or outside) is the sign of `robust::orient3d` or `robust::orient2d`,
//! or a comparison of input coordinates. Those are exact for any finite input whose products do
//! not overflow or underflow, which for coordinates in millimetres (|x| between 1e-100 and 1e100)
//! is always so. Constructed points (where an edge crosses a triangle) are never fed back into a
//! decision about the inputs; they only carry coordinates to the output.

use glam::DVec3;
use robust::{Coord, Coord3D};

fn c3(p: DVec3) -> Coord3D<f64> {
    Coord3D { x: p.x, y: p.y, z: p.z }
}

/// `robust::orient3d(a, b, c, d)`: positive when `d` lies below the plane of `a b c`, that is on
/// the side opposite to the normal `(b - a) x (c - a)`; zero exactly when the four are coplanar.
/// Its magnitude is six times the signed volume of the tetrahedron to within a few ulps, which is
/// what makes it usable as a plane distance when constructing crossing points.
pub fn orient3_value(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    robust::orient3d(c3(a), c3(b), c3(c), c3(d))
}

/// The exact sign (-1, 0, 1) of `robust::orient3d(a, b, c, d)` (see `orient3_value`): 1 when
/// `d` lies below the plane of `a b c`, that is on the side opposite to the normal
/// `(b - a) x (c - a)`; 0 exactly when the four points are coplanar.
pub fn orient3(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> i8 {
    sign(orient3_value(a, b, c, d))
}

/// The two coordinates left after dropping `axis`, in the cyclic order (y, z), (z, x), (x, y), so
/// that a triangle whose normal has a positive `axis` component is counter-clockwise in 2D.
pub fn project(p: DVec3, axis: usize) -> (f64, f64) {
    match axis {
        0 => (p.y, p.z),
        1 => (p.z, p.x),
        _ => (p.x, p.y),
    }
}

/// `robust::orient2d` of the projections: positive when counter-clockwise.
pub fn orient2_value(a: DVec3, b: DVec3, c: DVec3, axis: usize) -> f64 {
    let c2 = |p: DVec3| {
        let (x, y) = project(p, axis);
        Coord { x, y }
    };
    robust::orient2d(c2(a), c2(b), c2(c))
}

/// Sign of [`orient2_value`].
pub fn orient2(a: DVec3, b: DVec3, c: DVec3, axis: usize) -> i8 {
    sign(orient2_value(a, b, c, axis))
}

/// The sign of `orient3`-like determinant whose true value is within `err` of `fast`, snapped to
/// zero when the true value is at most `thr` in magnitude. `exact` computes the value exactly in
/// sign (the `robust` adaptive predicate) and is called only when the interval `fast +- err`
/// straddles the threshold, so the decision is "is the true value within `thr`", not "is the
/// rounded value", and the sign outside the band is the exact sign.
pub fn snapped_sign(fast: f64, err: f64, thr: f64, exact: impl FnOnce() -> f64) -> i8 {
    let m = fast.abs();
    if m + err <= thr {
        0
    } else if m - err > thr {
        sign(fast)
    } else {
        let v = exact();
        if v.abs() <= thr {
            0
        } else {
            sign(v)
        }
    }
}

/// Which side of the line through `a` and `b` the point `x` lies on, in the projection along
/// `axis`, for a point known to lie (within the snap distance) in a plane that the projection
/// keeps non-degenerate: zero when `x` is within `tol` of the line in 3D, else the exact sign of
/// `orient2`. The snap is decided on the 3D distance, so it does not depend on which triangle's
/// projection asks; the endpoints are taken in a canonical (lexicographic) order so both
/// directions of an edge give the same decision, with the sign flipped.
pub fn line_side(a: DVec3, b: DVec3, x: DVec3, axis: usize, tol: f64) -> i8 {
    let lex = |p: DVec3, q: DVec3| {
        p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y)).then(p.z.total_cmp(&q.z)) == std::cmp::Ordering::Less
    };
    if !lex(a, b) && a != b {
        return -line_side(b, a, x, axis, tol);
    }
    let e = b - a;
    // |e x (x - a)| is |e| times the distance of x from the line; its rounding error (a few ulps
    // of |e| |x - a|) is far below tol |e| for any point within the inputs' bounding box.
    let c = e.cross(x - a);
    if c.length_squared() <= tol * tol * e.length_squared() {
        return 0;
    }
    orient2(a, b, x, axis)
}

pub fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// The sign of the orientation of the projected points `a`, `b` and `q + (0, e, e^2)` in the
/// (y, z) plane, for an infinitesimal `e > 0` (simulation of simplicity, Edelsbrunner and Mücke
/// 1990). It is never zero when `a` and `b` project to distinct points, so a ray from `q` along
/// +x perturbed this way never passes exactly through an edge or a vertex, and the two triangles
/// sharing an edge always see the same answer for it with opposite signs.
pub fn orient_yz_perturbed(a: DVec3, b: DVec3, q: DVec3) -> i8 {
    let s = orient2(a, b, q, 0);
    if s != 0 {
        return s;
    }
    // orient2d((a.y, a.z), (b.y, b.z), (q.y + e, q.z + e^2)) expanded in powers of e: the
    // coefficient of e is a.z - b.z, that of e^2 is b.y - a.y; the e^3 terms cancel.
    let s1 = sign(a.z - b.z);
    if s1 != 0 {
        return s1;
    }
    sign(b.y - a.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conventions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        // Below the plane of the counter-clockwise triangle (normal +z) is positive.
        assert_eq!(orient3(a, b, c, -DVec3::Z), 1);
        assert_eq!(orient3(a, b, c, DVec3::Z), -1);
        assert_eq!(orient3(a, b, c, DVec3::new(0.3, 0.3, 0.0)), 0);
        // Projections keep a normal with positive component counter-clockwise.
        for axis in 0..3 {
            let mut e = [DVec3::X, DVec3::Y, DVec3::Z];
            e.rotate_left(axis + 1);
            assert_eq!(orient2(DVec3::ZERO, e[0], e[1], axis), 1, "axis {axis}");
        }
    }

    #[test]
    fn perturbed_orientation_is_antisymmetric_and_never_zero() {
        let p = [DVec3::new(0., 0., 0.), DVec3::new(0., 1., 0.), DVec3::new(0., 1., 1.), DVec3::new(0., 0., 1.)];
        for &a in &p {
            for &b in &p {
                if a == b {
                    continue;
                }
                for &q in &p {
                    let s = orient_yz_perturbed(a, b, q);
                    assert_ne!(s, 0);
                    assert_eq!(s, -orient_yz_perturbed(b, a, q));
                }
            }
        }
    }
}
