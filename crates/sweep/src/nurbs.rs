//! Exact NURBS forms of the sweep's curves, so that the swept surface is a NURBS sweep and the
//! tests can prove that the closed-form evaluation the sweep uses equals the NURBS evaluation.
//!
//! Two kinds of curve are needed. The profile curves (radius, centre offset, thickness as
//! functions of arc length) are piecewise cubic Hermite interpolants; [`NurbsCurve::from_hermite`]
//! writes one as a clamped cubic B-spline. The cross-sections are circles;
//! [`NurbsCurve::circle`] writes one as the standard nine-point rational quadratic, and
//! [`NurbsCurve::circle_param_for_angle`] inverts its parametrisation so that a caller can
//! evaluate the NURBS at uniform angles, which is where the sweep places its ring vertices.
//!
//! Control points are homogeneous, `(x w, y w, z w, w)`, as in Piegl and Tiller, "The NURBS
//! Book" (2nd ed., 1997), section 4.2; a scalar curve is stored with y = z = 0 and w = 1.
//!
//! This module depends on `glam`, `std` and the knot checks of [`crate::interp`] only.

use crate::interp::{check_knots, InterpError};
use glam::{DVec3, DVec4};
use std::f64::consts::{FRAC_PI_2, SQRT_2, TAU};

/// A NURBS curve of degree `degree` in homogeneous coordinates `(x w, y w, z w, w)`, or a scalar
/// curve stored with y = z = 0.
///
/// Valid curves have `knots.len() == control.len() + degree + 1`, non-decreasing knots, and a
/// non-empty domain `knots[degree] < knots[control.len()]`; the constructors below make only
/// valid curves.
#[derive(Clone, Debug, PartialEq)]
pub struct NurbsCurve {
    pub degree: usize,
    pub knots: Vec<f64>,
    pub control: Vec<DVec4>,
}

/// Degrees up to this evaluate without a heap allocation (the sweep uses 2 and 3).
const INLINE_DEGREE: usize = 7;

/// Why a [`NurbsCurve`] (its fields set by hand) is not a valid curve.
#[derive(Clone, Debug, PartialEq)]
pub enum CurveError {
    /// A curve of degree p with n control points needs n + p + 1 knots.
    KnotCount { knots: usize, control: usize, degree: usize },
    /// A curve of degree p needs at least p + 1 control points.
    TooFewControlPoints { control: usize, degree: usize },
    /// Knot `index` is not finite or smaller than the knot before it.
    Knot { index: usize },
    /// The domain `[knots[p], knots[n]]` is empty.
    EmptyDomain,
}

impl std::fmt::Display for CurveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CurveError::KnotCount { knots, control, degree } => write!(
                f,
                "{knots} knots for {control} control points of degree {degree}; a NURBS curve of degree p with n control points needs n + p + 1 knots"
            ),
            CurveError::TooFewControlPoints { control, degree } => {
                write!(f, "{control} control points; a curve of degree {degree} needs at least {}", degree + 1)
            }
            CurveError::Knot { index } => {
                write!(f, "knot {index} is not finite or smaller than the one before; knots must be finite and non-decreasing")
            }
            CurveError::EmptyDomain => write!(f, "the curve's parameter domain is empty"),
        }
    }
}

impl std::error::Error for CurveError {}

impl NurbsCurve {
    /// Checks the invariants that evaluation relies on (the constructors below make only valid
    /// curves; fields set by hand may not be).
    pub fn validate(&self) -> Result<(), CurveError> {
        let (p, n) = (self.degree, self.control.len());
        if n < p + 1 {
            return Err(CurveError::TooFewControlPoints { control: n, degree: p });
        }
        if self.knots.len() != n + p + 1 {
            return Err(CurveError::KnotCount { knots: self.knots.len(), control: n, degree: p });
        }
        if let Some(index) =
            (0..self.knots.len()).find(|&i| !self.knots[i].is_finite() || (i > 0 && self.knots[i] < self.knots[i - 1]))
        {
            return Err(CurveError::Knot { index });
        }
        if !(self.knots[p] < self.knots[n]) {
            return Err(CurveError::EmptyDomain);
        }
        Ok(())
    }

    /// The parameter interval `[knots[p], knots[n + 1]]` on which the curve is defined (n + 1
    /// control points, degree p). For the clamped curves built here that is the whole knot range.
    /// NaN at both ends for a curve that [`Self::validate`] refuses.
    pub fn domain(&self) -> (f64, f64) {
        match (self.knots.get(self.degree), self.knots.get(self.control.len())) {
            (Some(&lo), Some(&hi)) if self.validate().is_ok() => (lo, hi),
            _ => (f64::NAN, f64::NAN),
        }
    }

    /// The point at parameter `u`, clamped into [`Self::domain`].
    ///
    /// De Boor's algorithm on the homogeneous control points followed by the division by the
    /// weight (Piegl and Tiller, algorithms A2.1 for the span and A4.1 for the rational point;
    /// de Boor's triangular scheme replaces A4.1's basis-function sum, which it equals). A NaN
    /// parameter gives a NaN point, and so does a curve that [`Self::validate`] refuses.
    pub fn eval(&self, u: f64) -> DVec3 {
        let p = self.degree;
        if self.validate().is_err() {
            return DVec3::NAN;
        }
        let (lo, hi) = (self.knots[p], self.knots[self.control.len()]);
        let u = u.clamp(lo, hi);
        let k = self.find_span(u);
        let mut inline = [DVec4::ZERO; INLINE_DEGREE + 1];
        let mut heap = Vec::new();
        let d: &mut [DVec4] = if p <= INLINE_DEGREE {
            &mut inline[..=p]
        } else {
            heap.resize(p + 1, DVec4::ZERO);
            &mut heap
        };
        // d[j] starts as control point k - p + j, the p + 1 points whose basis functions are
        // non-zero on span k. Round r replaces d[j] (j >= r) by the blend of d[j - 1] and d[j]
        // at the ratio of u within the knot interval [U[i], U[i + p + 1 - r]], i = k - p + j.
        // Those intervals contain the span [U[k], U[k + 1]], which is non-empty, so no
        // denominator is zero.
        d.copy_from_slice(&self.control[k - p..=k]);
        for r in 1..=p {
            for j in (r..=p).rev() {
                let i = k - p + j;
                let (left, right) = (self.knots[i], self.knots[i + p + 1 - r]);
                let alpha = (u - left) / (right - left);
                d[j] = d[j - 1] * (1.0 - alpha) + d[j] * alpha;
            }
        }
        let h = d[p];
        h.truncate() / h.w
    }

    /// The value of a scalar curve (stored with y = z = 0) at `u`.
    pub fn eval_scalar(&self, u: f64) -> f64 {
        self.eval(u).x
    }

    /// The knot span index k with `knots[k] <= u < knots[k + 1]` and `degree <= k <= n`, for `u`
    /// in the domain; at the right end of the domain, the last non-empty span (Piegl and Tiller,
    /// A2.1). Binary search, so O(log n).
    fn find_span(&self, u: f64) -> usize {
        let (p, n) = (self.degree, self.control.len() - 1);
        let u_knots = &self.knots;
        if u >= u_knots[n + 1] {
            // The right end belongs to the last span. A2.1 returns n; stepping back over any
            // empty spans keeps the de Boor denominators non-zero even for a knot vector whose
            // end multiplicity exceeds p + 1.
            let mut k = n;
            while k > p && u_knots[k] >= u_knots[n + 1] {
                k -= 1;
            }
            return k;
        }
        let (mut low, mut high) = (p, n + 1);
        // Invariant: knots[low] <= u < knots[high].
        while high - low > 1 {
            let mid = (low + high) / 2;
            if u < u_knots[mid] {
                high = mid;
            } else {
                low = mid;
            }
        }
        low
    }

    /// The piecewise cubic Hermite interpolant with knots `x`, values `y` and slopes `d` as a
    /// clamped cubic B-spline whose interior knots have multiplicity 2, so that it is C1 by
    /// construction.
    ///
    /// On `[x_i, x_{i+1}]`, with `h = x_{i+1} - x_i`, the Hermite cubic has the Bezier control
    /// values `y_i, y_i + h d_i / 3, y_{i+1} - h d_{i+1} / 3, y_{i+1}`. A double interior knot
    /// leaves one B-spline control point fewer per junction than the piecewise Bezier form has:
    /// the junction value `y_i` is not stored but implied, as the point dividing the two
    /// neighbouring inner Bezier points in the ratio of the two interval lengths (inserting the
    /// knot once more, to multiplicity 3, recovers it). That point is `y_i` exactly because the
    /// two inner points lie on the tangent line through `(x_i, y_i)` at distances proportional to
    /// the interval lengths. So the control values are
    /// `y_0, y_0 + h_0 d_0 / 3, y_1 - h_0 d_1 / 3, y_1 + h_1 d_1 / 3, ..., y_n - h_{n-1} d_n / 3, y_n`,
    /// `2 n + 2` of them for `n` intervals, on the knots `x_0 x4, x_1 x2, ..., x_{n-1} x2, x_n x4`.
    ///
    /// # Errors
    /// If fewer than two knots are given, the three slices differ in length, the knots are not
    /// finite and strictly increasing (repeated arc-length samples must be removed first), or a
    /// value or slope is not finite: the checks of [`crate::Hermite::new`].
    pub fn from_hermite(x: &[f64], y: &[f64], d: &[f64]) -> Result<NurbsCurve, InterpError> {
        check_knots(x, &[("values", y), ("slopes", d)])?;
        let n = x.len() - 1;
        let mut knots = Vec::with_capacity(2 * n + 6);
        knots.extend([x[0]; 4]);
        for &xi in &x[1..n] {
            knots.extend([xi; 2]);
        }
        knots.extend([x[n]; 4]);

        let scalar = |v: f64| DVec4::new(v, 0.0, 0.0, 1.0);
        let mut control = Vec::with_capacity(2 * n + 2);
        control.push(scalar(y[0]));
        for i in 0..n {
            let h = x[i + 1] - x[i];
            control.push(scalar(y[i] + h * d[i] / 3.0));
            control.push(scalar(y[i + 1] - h * d[i + 1] / 3.0));
        }
        control.push(scalar(y[n]));
        Ok(NurbsCurve { degree: 3, knots, control })
    }

    /// The full circle of radius `r` about `center` in the plane spanned by the orthonormal
    /// vectors `e1` and `e2`, starting at `center + r e1` and turning towards `e2`.
    ///
    /// The nine-point rational quadratic of Piegl and Tiller (section 7.5, figure 7.16b): four
    /// quarter arcs, each a rational quadratic Bezier whose middle control point is the corner of
    /// the circumscribed square with weight `cos 45° = sqrt(2)/2`, on the knots
    /// `[0, 0, 0, 1/4, 1/4, 1/2, 1/2, 3/4, 3/4, 1, 1, 1]`. With `e1`, `e2` not orthonormal the
    /// same construction gives an ellipse.
    pub fn circle(center: DVec3, e1: DVec3, e2: DVec3, r: f64) -> NurbsCurve {
        let w = SQRT_2 / 2.0;
        // Directions to the nine control points, as multiples of (e1, e2), and their weights:
        // on-circle points at the quarter angles, square corners between them.
        let dirs: [(f64, f64, f64); 9] = [
            (1.0, 0.0, 1.0),
            (1.0, 1.0, w),
            (0.0, 1.0, 1.0),
            (-1.0, 1.0, w),
            (-1.0, 0.0, 1.0),
            (-1.0, -1.0, w),
            (0.0, -1.0, 1.0),
            (1.0, -1.0, w),
            (1.0, 0.0, 1.0),
        ];
        let control = dirs.iter().map(|&(a, b, wt)| ((center + r * (a * e1 + b * e2)) * wt).extend(wt)).collect();
        let knots = vec![0.0, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.0];
        NurbsCurve { degree: 2, knots, control }
    }

    /// The parameter `u` in `[0, 1)` at which [`Self::circle`] passes through the angle `theta`
    /// (radians, from `e1` towards `e2`; any real angle, reduced modulo a full turn). A NaN or
    /// infinite angle gives NaN.
    ///
    /// Each quarter `q` (u from q/4 to (q+1)/4) is a rational quadratic Bezier with local
    /// parameter s. Written in the quarter's own frame, its point is
    /// `((1-s)^2 + 2 w s (1-s), s^2 + 2 w s (1-s)) / ((1-s)^2 + 2 w s (1-s) + s^2)`, w = sqrt(2)/2.
    /// Asking for angle phi within the quarter means `y cos(phi) = x sin(phi)`, a quadratic in
    /// `k = s / (1 - s)`: `k^2 cos(phi) + 2 w k (cos(phi) - sin(phi)) - sin(phi) = 0`, whose
    /// discriminant simplifies to 8 because `2 w^2 = 1`. Its positive root is
    /// `k = (1 - cos(phi) + sin(phi)) / (sqrt(2) cos(phi))`, and in terms of `t = tan(phi / 2)`
    /// that becomes `s = sqrt(2) t / (1 + (sqrt(2) - 1) t)`, the form used here: it has no
    /// cancellation near phi = 0 and no division by cos(phi) near phi = pi/2.
    pub fn circle_param_for_angle(theta: f64) -> f64 {
        let t = theta.rem_euclid(TAU);
        // rem_euclid may round up to TAU itself for tiny negative angles, hence the min(3) and
        // the clamp: the last quarter then ends at s = 1, u = 1, mapped to 0 below.
        let q = ((t / FRAC_PI_2).floor() as usize).min(3);
        let phi = (t - q as f64 * FRAC_PI_2).clamp(0.0, FRAC_PI_2);
        let half_tan = (0.5 * phi).tan();
        let s = SQRT_2 * half_tan / (1.0 + (SQRT_2 - 1.0) * half_tan);
        let u = (q as f64 + s) / 4.0;
        // u = 1 is the same point as u = 0; keep the documented half-open range.
        if u >= 1.0 {
            0.0
        } else {
            u
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Independent reference: the Cox-de Boor recursion for the basis functions, summed with the
    /// weights (Piegl and Tiller, equations 2.5 and 4.2), not de Boor's triangular scheme.
    fn eval_by_basis(c: &NurbsCurve, u: f64) -> DVec3 {
        fn basis(knots: &[f64], i: usize, p: usize, u: f64, last: bool) -> f64 {
            if p == 0 {
                // Half-open spans, except that the last non-empty span is closed on the right
                // so that the curve is defined at the end of the domain.
                let inside = knots[i] <= u && u < knots[i + 1];
                let at_end = last && u == knots[i + 1] && knots[i] < knots[i + 1];
                return if inside || at_end { 1.0 } else { 0.0 };
            }
            let mut v = 0.0;
            let d1 = knots[i + p] - knots[i];
            if d1 > 0.0 {
                v += (u - knots[i]) / d1 * basis(knots, i, p - 1, u, last);
            }
            let d2 = knots[i + p + 1] - knots[i + 1];
            if d2 > 0.0 {
                v += (knots[i + p + 1] - u) / d2 * basis(knots, i + 1, p - 1, u, last);
            }
            v
        }
        let (_, hi) = c.domain();
        let last = u == hi;
        let mut sum = DVec4::ZERO;
        for (i, &cp) in c.control.iter().enumerate() {
            sum += cp * basis(&c.knots, i, c.degree, u, last);
        }
        sum.truncate() / sum.w
    }

    fn hermite_reference(x: &[f64], y: &[f64], d: &[f64], t: f64) -> f64 {
        let i = (0..x.len() - 1).rfind(|&i| x[i] <= t).unwrap_or(0);
        let h = x[i + 1] - x[i];
        let s = (t - x[i]) / h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        h00 * y[i] + h10 * h * d[i] + h01 * y[i + 1] + h11 * h * d[i + 1]
    }

    /// Non-uniform arc-length knots, radius-like values in millimetres, slopes of both signs.
    fn profile() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let x = vec![0.0, 3.7, 5.1, 12.9, 13.3, 20.0, 41.5];
        let y = vec![10.0, 11.2, 14.8, 21.0, 20.6, 13.1, 9.5];
        let d = vec![0.3, 1.9, 2.4, 0.0, -1.7, -0.6, 0.05];
        (x, y, d)
    }

    #[test]
    fn hermite_nurbs_reproduces_the_hermite_cubic_everywhere() {
        let (x, y, d) = profile();
        let c = NurbsCurve::from_hermite(&x, &y, &d).unwrap();
        assert_eq!(c.degree, 3);
        assert_eq!(c.control.len(), 2 * (x.len() - 1) + 2);
        assert_eq!(c.knots.len(), c.control.len() + 4);
        assert_eq!(c.domain(), (0.0, 41.5));
        let samples = 5000;
        for k in 0..=samples {
            let t = 41.5 * k as f64 / samples as f64;
            let expected = hermite_reference(&x, &y, &d, t);
            let got = c.eval_scalar(t);
            assert!((got - expected).abs() <= 1e-12, "t = {t}: {got} vs {expected}");
            // A scalar curve stays on the x axis.
            assert_eq!(c.eval(t).y, 0.0);
            assert_eq!(c.eval(t).z, 0.0);
        }
        for i in 0..x.len() {
            let got = c.eval_scalar(x[i]);
            assert!((got - y[i]).abs() <= 1e-12, "knot {i}: {got} vs {}", y[i]);
        }
    }

    #[test]
    fn hermite_with_two_knots_is_one_cubic() {
        let c = NurbsCurve::from_hermite(&[2.0, 5.0], &[1.0, -1.0], &[4.0, 4.0]).unwrap();
        assert_eq!(c.knots, vec![2.0, 2.0, 2.0, 2.0, 5.0, 5.0, 5.0, 5.0]);
        assert_eq!(c.control.iter().map(|p| p.x).collect::<Vec<_>>(), vec![1.0, 5.0, -5.0, -1.0]);
        for k in 0..=30 {
            let t = 2.0 + 0.1 * k as f64;
            let e = hermite_reference(&[2.0, 5.0], &[1.0, -1.0], &[4.0, 4.0], t);
            assert!((c.eval_scalar(t) - e).abs() <= 1e-12);
        }
    }

    /// One-sided derivatives at `t` from three samples on each side (second order, so the
    /// truncation error is O(h^2) rather than O(h)).
    fn one_sided_slopes(f: impl Fn(f64) -> f64, t: f64, h: f64) -> (f64, f64) {
        let left = (3.0 * f(t) - 4.0 * f(t - h) + f(t - 2.0 * h)) / (2.0 * h);
        let right = (-3.0 * f(t) + 4.0 * f(t + h) - f(t + 2.0 * h)) / (2.0 * h);
        (left, right)
    }

    #[test]
    fn hermite_nurbs_is_c1_at_interior_knots_with_the_given_slopes() {
        let (x, y, d) = profile();
        let c = NurbsCurve::from_hermite(&x, &y, &d).unwrap();
        let h = 1e-5;
        for i in 1..x.len() - 1 {
            let (left, right) = one_sided_slopes(|t| c.eval_scalar(t), x[i], h);
            assert!((left - d[i]).abs() < 1e-6, "knot {i}: left slope {left} vs {}", d[i]);
            assert!((right - d[i]).abs() < 1e-6, "knot {i}: right slope {right} vs {}", d[i]);
        }
        // The check can fail: on a triple interior knot a cubic is only C0 (each interval its
        // own Bezier cubic, here 0, 1, 1.5, 1 then 1, 0, 0, 0), and the same measurement sees
        // the two one-sided slopes 3 (1 - 1.5) = -1.5 and 3 (0 - 1) = -3.
        let kinked = NurbsCurve {
            degree: 3,
            knots: vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0],
            control: [0.0, 1.0, 1.5, 1.0, 0.0, 0.0, 0.0].iter().map(|&v| DVec4::new(v, 0.0, 0.0, 1.0)).collect(),
        };
        let (left, right) = one_sided_slopes(|t| kinked.eval_scalar(t), 1.0, h);
        assert!((left + 1.5).abs() < 1e-6 && (right + 3.0).abs() < 1e-6, "{left} {right}");
    }

    #[test]
    fn de_boor_agrees_with_the_basis_function_sum() {
        let (x, y, d) = profile();
        let hermite = NurbsCurve::from_hermite(&x, &y, &d).unwrap();
        let circle = NurbsCurve::circle(DVec3::new(1.0, 2.0, 3.0), DVec3::X, DVec3::Y, 4.0);
        // Degree 4 on a non-uniform knot vector with a triple interior knot, rational.
        let quartic = NurbsCurve {
            degree: 4,
            knots: vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 1.1, 1.1, 1.1, 2.0, 2.0, 2.0, 2.0, 2.0],
            control: (0..9)
                .map(|i| {
                    let w = 0.5 + 0.25 * (i % 3) as f64;
                    let p = DVec3::new(i as f64, (i * i) as f64 * 0.1, (i as f64).sin());
                    (p * w).extend(w)
                })
                .collect(),
        };
        for c in [&hermite, &circle, &quartic] {
            let (lo, hi) = c.domain();
            for k in 0..=997 {
                let u = lo + (hi - lo) * k as f64 / 997.0;
                let (a, b) = (c.eval(u), eval_by_basis(c, u));
                assert!((a - b).length() <= 1e-12 * (1.0 + b.length()), "u = {u}: {a} vs {b}");
            }
            for &u in &c.knots {
                let (a, b) = (c.eval(u), eval_by_basis(c, u));
                assert!((a - b).length() <= 1e-12 * (1.0 + b.length()), "knot {u}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn parameters_outside_the_domain_are_clamped() {
        let (x, y, d) = profile();
        let c = NurbsCurve::from_hermite(&x, &y, &d).unwrap();
        assert_eq!(c.eval_scalar(-5.0), c.eval_scalar(0.0));
        assert_eq!(c.eval_scalar(1e9), c.eval_scalar(41.5));
        assert_eq!(c.eval_scalar(41.5), 9.5);
        assert_eq!(c.eval_scalar(0.0), 10.0);
    }

    /// A tilted orthonormal frame, far from the origin, so no coordinate is special.
    fn tilted_circle() -> (DVec3, DVec3, DVec3, f64) {
        let e1 = DVec3::new(1.0, 2.0, 2.0) / 3.0;
        let e2 = DVec3::new(2.0, 1.0, -2.0) / 3.0;
        (DVec3::new(120.0, -45.5, 30.25), e1, e2, 7.25)
    }

    #[test]
    fn circle_points_lie_on_the_circle() {
        let (c, e1, e2, r) = tilted_circle();
        let n = e1.cross(e2);
        let curve = NurbsCurve::circle(c, e1, e2, r);
        assert_eq!(curve.control.len(), 9);
        assert_eq!(curve.knots, vec![0.0, 0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1.0, 1.0, 1.0]);
        for k in 0..=4000 {
            let u = k as f64 / 4000.0;
            let p = curve.eval(u);
            assert!(((p - c).length() - r).abs() <= 1e-12, "u = {u}: radius {}", (p - c).length());
            assert!((p - c).dot(n).abs() <= 1e-12, "u = {u}: off the plane");
        }
        // Closed, and through the quarter points exactly where the knots say.
        assert!((curve.eval(0.0) - curve.eval(1.0)).length() <= 1e-12);
        for (u, dir) in [(0.0, e1), (0.25, e2), (0.5, -e1), (0.75, -e2)] {
            assert!((curve.eval(u) - (c + r * dir)).length() <= 1e-12);
        }
    }

    #[test]
    fn circle_param_for_angle_inverts_the_parametrisation() {
        let (c, e1, e2, r) = tilted_circle();
        let curve = NurbsCurve::circle(c, e1, e2, r);
        let on_circle = |th: f64| c + r * (th.cos() * e1 + th.sin() * e2);
        let mut angles: Vec<f64> = (0..=720).map(|k| TAU * k as f64 / 720.0).collect();
        for q in -4..=8 {
            let b = q as f64 * FRAC_PI_2;
            angles.extend([b, b - 1e-15, b + 1e-15, b - 1e-9, b + 1e-9]);
        }
        angles.extend([-0.3, -7.0, 100.0, 1e-300, -1e-300, 2.0 * TAU + 0.1]);
        for &th in &angles {
            let u = NurbsCurve::circle_param_for_angle(th);
            assert!((0.0..1.0).contains(&u), "theta = {th}: u = {u}");
            let (got, expected) = (curve.eval(u), on_circle(th));
            assert!((got - expected).length() <= 1e-12, "theta = {th}: {got} vs {expected}");
        }
        // Quarter angles land on the double knots exactly.
        for (q, u) in [(0.0, 0.0), (1.0, 0.25), (2.0, 0.5), (3.0, 0.75)] {
            assert_eq!(NurbsCurve::circle_param_for_angle(q * FRAC_PI_2), u);
        }
        // Strictly increasing over one turn: the parametrisation is a bijection.
        let us: Vec<f64> = (0..10_000).map(|k| NurbsCurve::circle_param_for_angle(TAU * k as f64 / 10_000.0)).collect();
        assert!(us.windows(2).all(|w| w[0] < w[1]));
        // The parametrisation is not uniform in angle (which is why this function exists): at
        // 45 degrees u is 1/8, but at 22.5 degrees it is not 1/16.
        assert!((NurbsCurve::circle_param_for_angle(PI / 4.0) - 0.125).abs() <= 1e-15);
        assert!((NurbsCurve::circle_param_for_angle(PI / 8.0) - 0.0625).abs() > 1e-3);
        assert!(NurbsCurve::circle_param_for_angle(f64::NAN).is_nan());
    }

    #[test]
    fn hand_made_invalid_curves_evaluate_to_nan() {
        let (x, y, d) = profile();
        let good = NurbsCurve::from_hermite(&x, &y, &d).unwrap();
        assert_eq!(good.validate(), Ok(()));
        let mut c = good.clone();
        c.knots.pop();
        assert!(matches!(c.validate(), Err(CurveError::KnotCount { .. })));
        assert!(c.eval(1.0).is_nan() && c.domain().0.is_nan());
        let mut c = good.clone();
        c.control.clear();
        assert!(matches!(c.validate(), Err(CurveError::TooFewControlPoints { control: 0, degree: 3 })));
        assert!(c.eval(1.0).is_nan());
        let mut c = good.clone();
        c.knots[5] = f64::NAN;
        assert_eq!(c.validate(), Err(CurveError::Knot { index: 5 }));
        let mut c = good;
        let k = c.knots[0];
        c.knots.fill(k);
        assert_eq!(c.validate(), Err(CurveError::EmptyDomain));
        assert!(c.eval(0.0).is_nan());
    }

    #[test]
    fn hermite_rejects_bad_knots_and_data() {
        let e = NurbsCurve::from_hermite(&[0.0, 1.0, 1.0], &[0.0, 1.0, 2.0], &[0.0; 3]).unwrap_err();
        assert!(e.to_string().contains("strictly increasing"), "{e}");
        assert_eq!(NurbsCurve::from_hermite(&[0.0], &[0.0], &[0.0]), Err(InterpError::TooFewKnots { knots: 1 }));
        assert_eq!(
            NurbsCurve::from_hermite(&[0.0, 1.0], &[0.0, 1.0], &[0.0]),
            Err(InterpError::LengthMismatch { what: "slopes", knots: 2, got: 1 })
        );
        assert!(matches!(
            NurbsCurve::from_hermite(&[0.0, 1.0], &[0.0, 1.0], &[f64::NAN, 0.0]),
            Err(InterpError::NonFinite { what: "slopes", index: 0, .. })
        ));
    }
}
