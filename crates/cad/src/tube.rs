//! A tube: a surface closed around (in v) whose u direction is a C1 piecewise cubic Hermite
//! interpolant through rows of control points. Each row is the control polygon of the cross
//! section curve at one u knot (homogeneous), each derivative row its rate of change in u. The
//! B-spline form is the one of `sweep::nurbs::NurbsCurve::from_hermite`, applied to whole rows:
//! double interior knots, the Bezier points `row_i + h_i d_i / 3` and `row_{i+1} - h_i d_{i+1} / 3`
//! on interval i. Because the map from (rows, derivative rows) to control points is linear and
//! the cross-section basis does not depend on u, the surface interpolates every row's curve
//! exactly and its u-derivative there is the derivative row's curve.

use crate::nurbs::{Curve, Surface};
use glam::{DVec3, DVec4};

/// The section plane at a u knot, where a cap may close the tube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point of the plane (the centerline point).
    pub origin: DVec3,
    /// The unit normal, pointing towards increasing u.
    pub normal: DVec3,
    /// A unit direction in the plane (the angle's zero).
    pub x_dir: DVec3,
}

/// A tube surface in Hermite form; see the module doc.
#[derive(Clone, Debug, PartialEq)]
pub struct Tube {
    /// Increasing u knots (arc lengths), one per row.
    pub u: Vec<f64>,
    /// The section curves' control polygons at the knots, homogeneous, all of one length.
    pub rows: Vec<Vec<DVec4>>,
    /// Their u-derivatives.
    pub drows: Vec<Vec<DVec4>>,
    /// The section curves' degree and knots (clamped, closed: first and last point equal).
    pub degree_v: usize,
    pub knots_v: Vec<f64>,
    /// The section plane at each knot.
    pub planes: Vec<Plane>,
}

/// Why a [`Tube`] cannot be written.
#[derive(Clone, Debug, PartialEq)]
pub struct TubeError(pub String);

impl std::fmt::Display for TubeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TubeError {}

impl Tube {
    /// Checks the sizes, the knots' order, finiteness and the closure of every row.
    pub fn validate(&self) -> Result<(), TubeError> {
        let n = self.u.len();
        let bad = |why: String| Err(TubeError(why));
        if n < 2 || self.rows.len() != n || self.drows.len() != n || self.planes.len() != n {
            return bad(format!(
                "a tube needs at least 2 knots and one row, derivative row and plane per knot ({n} knots)"
            ));
        }
        if self.u.windows(2).any(|w| w[0] >= w[1]) || self.u.iter().any(|x| !x.is_finite()) {
            return bad("the tube's u knots must be finite and strictly increasing".into());
        }
        let nv = self.rows[0].len();
        if nv < self.degree_v + 1 || self.knots_v.len() != nv + self.degree_v + 1 {
            return bad(format!(
                "{nv} section control points do not fit {} knots of degree {}",
                self.knots_v.len(),
                self.degree_v
            ));
        }
        for (row, drow) in self.rows.iter().zip(&self.drows) {
            if row.len() != nv || drow.len() != nv {
                return bad("every row of a tube needs the same number of control points".into());
            }
            if row.iter().chain(drow).any(|p| !p.is_finite()) || row.iter().any(|p| p.w <= 0.0) {
                return bad("a tube's control points must be finite with positive weights".into());
            }
            if row[0] != row[nv - 1] {
                return bad("a tube's section curves must be closed (first control point equal to the last)".into());
            }
        }
        Ok(())
    }

    /// The surface between knots `a` and `b` (`a < b`, indices into `u`).
    pub fn surface(&self, a: usize, b: usize) -> Surface {
        let nv = self.rows[0].len();
        let mut knots_u = vec![self.u[a]; 4];
        for &x in &self.u[a + 1..b] {
            knots_u.extend([x, x]);
        }
        knots_u.extend([self.u[b]; 4]);
        let mut control: Vec<DVec4> = Vec::with_capacity((2 * (b - a) + 2) * nv);
        control.extend_from_slice(&self.rows[a]);
        for i in a..b {
            let h = self.u[i + 1] - self.u[i];
            control.extend((0..nv).map(|j| self.rows[i][j] + self.drows[i][j] * (h / 3.0)));
            control.extend((0..nv).map(|j| self.rows[i + 1][j] - self.drows[i + 1][j] * (h / 3.0)));
        }
        control.extend_from_slice(&self.rows[b]);
        Surface {
            degree_u: 3,
            degree_v: self.degree_v,
            nu: control.len() / nv,
            nv,
            knots_u,
            knots_v: self.knots_v.clone(),
            control,
        }
    }

    /// The section curve at knot i.
    pub fn ring(&self, i: usize) -> Curve {
        Curve { degree: self.degree_v, knots: self.knots_v.clone(), control: self.rows[i].clone() }
    }
}

/// The full circle as `arcs` rational quadratic arcs (Piegl and Tiller, section 7.5): for each
/// arc of angle `d = 2 pi / arcs`, its start on the circle (weight 1) and the corner of the
/// tangents at its ends, at distance `1 / cos(d / 2)`, with weight `cos(d / 2)`; the last point
/// repeats the first. Entries are (multiple of e1, multiple of e2, weight). More arcs than four
/// describe the same circle; they give an integrator that works span by span (OpenCASCADE's
/// mass properties) more spans.
pub fn circle(arcs: usize) -> Vec<(f64, f64, f64)> {
    let arcs = arcs.max(3);
    let d = std::f64::consts::TAU / arcs as f64;
    let w = (0.5 * d).cos();
    let mut v = Vec::with_capacity(2 * arcs + 1);
    for k in 0..arcs {
        let (a, m) = (k as f64 * d, (k as f64 + 0.5) * d);
        v.push((a.cos(), a.sin(), 1.0));
        v.push((m.cos() / w, m.sin() / w, w));
    }
    v.push((1.0, 0.0, 1.0));
    // The quarter points exactly, so a four-arc circle is the textbook one bit for bit.
    for p in v.iter_mut() {
        for c in [&mut p.0, &mut p.1] {
            if c.abs() < 1e-15 {
                *c = 0.0;
            }
        }
    }
    v
}

/// The knots of [`circle`] with `arcs` arcs: double interior knots at `k / arcs`.
pub fn circle_knots(arcs: usize) -> Vec<f64> {
    let arcs = arcs.max(3);
    let mut k = vec![0.0; 3];
    for i in 1..arcs {
        let x = i as f64 / arcs as f64;
        k.extend([x, x]);
    }
    k.extend([1.0; 3]);
    k
}

/// The closed cubic Hermite curve's knots for `m` equal angle steps on [0, 1]: the knot
/// vector of `from_hermite` on `j / m`.
pub fn hermite_knots(m: usize) -> Vec<f64> {
    let mut k = vec![0.0; 4];
    for j in 1..m {
        let x = j as f64 / m as f64;
        k.extend([x, x]);
    }
    k.extend([1.0; 4]);
    k
}

/// The control polygon (homogeneous, weight 1) of the closed cubic Hermite curve through
/// `p[j]` at `j / m` with derivatives `d[j]` (per unit of that parameter), `j = 0..m`, closed by
/// repeating `p[0]`, `d[0]` at 1: on [`hermite_knots`].
pub fn hermite_row(p: &[DVec3], d: &[DVec3]) -> Vec<DVec4> {
    let m = p.len();
    let h = 1.0 / m as f64;
    let at = |j: usize| (p[j % m], d[j % m]);
    let mut row = Vec::with_capacity(2 * m + 2);
    row.push(p[0].extend(1.0));
    for j in 0..m {
        let ((p0, d0), (p1, d1)) = (at(j), at(j + 1));
        row.push((p0 + d0 * (h / 3.0)).extend(1.0));
        row.push((p1 - d1 * (h / 3.0)).extend(1.0));
    }
    row.push(p[0].extend(1.0));
    row
}

/// The derivative row of [`hermite_row`]: the same linear map applied to the values' and the
/// angle derivatives' u-derivatives, with weight derivative 0.
pub fn hermite_drow(p_u: &[DVec3], d_u: &[DVec3]) -> Vec<DVec4> {
    hermite_row(p_u, d_u).into_iter().map(|c| c.truncate().extend(0.0)).collect()
}

#[cfg(test)]
/// A cylinder of radius 2 along z from 0 to 5 with the circle rows: exact everywhere.
pub(crate) fn tests_cyl() -> Tube {
    tests_cyl_with(4, 3)
}

#[cfg(test)]
pub(crate) fn tests_cyl_with(arcs: usize, rings: usize) -> Tube {
    let c = circle(arcs);
    let row = |z: f64| c.iter().map(|&(a, b, w)| (DVec3::new(2.0 * a, 2.0 * b, z) * w).extend(w)).collect();
    let drow = || c.iter().map(|&(_, _, w)| DVec4::new(0.0, 0.0, w, 0.0)).collect();
    let plane = |z: f64| Plane { origin: DVec3::new(0.0, 0.0, z), normal: DVec3::Z, x_dir: DVec3::X };
    let u: Vec<f64> = (0..rings).map(|i| 5.0 * (i as f64 / (rings - 1) as f64).powf(1.3)).collect();
    Tube {
        rows: u.iter().map(|&z| row(z)).collect(),
        drows: u.iter().map(|_| drow()).collect(),
        degree_v: 2,
        knots_v: circle_knots(arcs),
        planes: u.iter().map(|&z| plane(z)).collect(),
        u,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cylinder() -> Tube {
        tests_cyl()
    }

    #[test]
    fn a_cylinder_tube_is_exact() {
        let t = cylinder();
        t.validate().unwrap();
        let s = t.surface(0, 2);
        assert_eq!(s.nu, 6);
        assert_eq!(s.knots_u[4], 5.0 * 0.5f64.powf(1.3));
        for a in 0..=20 {
            for b in 0..=40 {
                let p = s.eval(5.0 * a as f64 / 20.0, b as f64 / 40.0);
                assert!((p.truncate().length() - 2.0).abs() < 1e-14, "{p}");
                assert!((p.z - 5.0 * a as f64 / 20.0).abs() < 1e-14, "{p}");
            }
        }
        let sub = t.surface(1, 2);
        assert_eq!(sub.domain().0 .1, 5.0);
        assert!((sub.eval(4.0, 0.3) - s.eval(4.0, 0.3)).length() < 1e-14);
    }

    #[test]
    fn an_open_row_is_refused() {
        let mut t = cylinder();
        t.rows[1][8].x += 1e-9;
        assert!(t.validate().unwrap_err().0.contains("closed"));
    }

    #[test]
    fn hermite_rows_interpolate_their_points() {
        let m = 12;
        let p: Vec<DVec3> = (0..m).map(|j| DVec3::new((j as f64).cos(), (j * j) as f64, 1.0)).collect();
        let d: Vec<DVec3> = (0..m).map(|j| DVec3::new(j as f64, -1.0, 0.5)).collect();
        let c = Curve { degree: 3, knots: hermite_knots(m), control: hermite_row(&p, &d) };
        for (j, pj) in p.iter().enumerate() {
            assert!((c.eval(j as f64 / m as f64) - *pj).length() < 1e-12);
        }
        assert!((c.eval(1.0) - p[0]).length() < 1e-12);
    }
}
