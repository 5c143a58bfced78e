//! NURBS curves and tensor-product surfaces in homogeneous form, `(x w, y w, z w, w)`, as the
//! CAD formats store them (Piegl and Tiller, "The NURBS Book", 2nd ed., chapters 2 to 4).

use glam::{DVec3, DVec4};

/// A NURBS curve: `knots.len() == control.len() + degree + 1`, control points homogeneous.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub degree: usize,
    pub knots: Vec<f64>,
    pub control: Vec<DVec4>,
}

/// A tensor-product NURBS surface. Control point (i, j) (i along u, j along v) is
/// `control[i * nv + j]`, homogeneous.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    pub degree_u: usize,
    pub degree_v: usize,
    pub knots_u: Vec<f64>,
    pub knots_v: Vec<f64>,
    pub nu: usize,
    pub nv: usize,
    pub control: Vec<DVec4>,
}

/// The knot span k with `knots[k] <= t < knots[k + 1]`, `p <= k < n` (n control points), the
/// last non-empty one at the right end (Piegl and Tiller, A2.1).
fn span(knots: &[f64], p: usize, n: usize, t: f64) -> usize {
    knots[..n].partition_point(|&x| x <= t).saturating_sub(1).clamp(p, n - 1)
}

/// De Boor's algorithm on homogeneous points: the homogeneous point at t of the curve whose
/// control points are `pts` (clamped into the domain).
fn de_boor(knots: &[f64], p: usize, pts: &[DVec4], t: f64) -> DVec4 {
    let n = pts.len();
    let t = t.clamp(knots[p], knots[n]);
    let k = span(knots, p, n, t);
    // Degrees up to 7 without a heap allocation (the tubes use 1 to 3).
    let mut inline = [DVec4::ZERO; 8];
    let mut heap = Vec::new();
    let d: &mut [DVec4] = if p < 8 {
        &mut inline[..=p]
    } else {
        heap.resize(p + 1, DVec4::ZERO);
        &mut heap
    };
    d.copy_from_slice(&pts[k - p..=k]);
    for r in 1..=p {
        for j in (r..=p).rev() {
            let i = k - p + j;
            let (lo, hi) = (knots[i], knots[i + p + 1 - r]);
            let a = if hi > lo { (t - lo) / (hi - lo) } else { 0.0 };
            d[j] = d[j - 1] * (1.0 - a) + d[j] * a;
        }
    }
    d[p]
}

impl Curve {
    /// The point at parameter t.
    pub fn eval(&self, t: f64) -> DVec3 {
        let h = de_boor(&self.knots, self.degree, &self.control, t);
        h.truncate() / h.w
    }

    /// Whether any weight differs from 1 (the curve is rational).
    pub fn is_rational(&self) -> bool {
        self.control.iter().any(|c| c.w != 1.0)
    }

    /// The parameter domain.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.control.len()])
    }
}

impl Surface {
    /// The point at (u, v).
    pub fn eval(&self, u: f64, v: f64) -> DVec3 {
        // Only the degree_u + 1 rows of u's span contribute: evaluate those in v, then blend
        // them in u on the span's knots.
        let p = self.degree_u;
        let u = u.clamp(self.knots_u[p], self.knots_u[self.nu]);
        let k = span(&self.knots_u, p, self.nu, u);
        let mut column = [DVec4::ZERO; 8];
        if p >= 8 {
            return DVec3::NAN;
        }
        for (c, i) in column.iter_mut().zip(k - p..=k) {
            *c = de_boor(&self.knots_v, self.degree_v, &self.control[i * self.nv..(i + 1) * self.nv], v);
        }
        let h = de_boor(&self.knots_u[k - p..=k + p + 1], p, &column[..=p], u);
        h.truncate() / h.w
    }

    /// Whether any weight differs from 1.
    pub fn is_rational(&self) -> bool {
        self.control.iter().any(|c| c.w != 1.0)
    }

    /// The parameter domains in u and v.
    pub fn domain(&self) -> ((f64, f64), (f64, f64)) {
        ((self.knots_u[self.degree_u], self.knots_u[self.nu]), (self.knots_v[self.degree_v], self.knots_v[self.nv]))
    }

    /// Control point (i, j), homogeneous.
    pub fn at(&self, i: usize, j: usize) -> DVec4 {
        self.control[i * self.nv + j]
    }

    /// The iso-curve v = v0 where v0 is the start of the v domain (the seam of a surface closed
    /// in v): column 0 of the control net, on the u knots (exact because the v basis is clamped).
    pub fn seam(&self) -> Curve {
        Curve {
            degree: self.degree_u,
            knots: self.knots_u.clone(),
            control: (0..self.nu).map(|i| self.at(i, 0)).collect(),
        }
    }

    /// The iso-curve u = u0 (`last` false) or u = u1 (`last` true): the first or last row of
    /// the control net (clamped u basis).
    pub fn end_ring(&self, last: bool) -> Curve {
        let i = if last { self.nu - 1 } else { 0 };
        Curve {
            degree: self.degree_v,
            knots: self.knots_v.clone(),
            control: self.control[i * self.nv..(i + 1) * self.nv].to_vec(),
        }
    }
}

/// Knots as distinct values with multiplicities (how STEP and the writers' checks read them).
pub fn knot_multiplicities(knots: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut values: Vec<f64> = Vec::new();
    let mut mult: Vec<usize> = Vec::new();
    for &k in knots {
        if values.last() == Some(&k) {
            *mult.last_mut().expect("a value was pushed") += 1;
        } else {
            values.push(k);
            mult.push(1);
        }
    }
    (values, mult)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_circle_is_on_the_circle() {
        let w = std::f64::consts::SQRT_2 / 2.0;
        let c = Curve {
            degree: 2,
            knots: vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            control: vec![DVec4::new(1.0, 0.0, 0.0, 1.0), DVec4::new(w, w, 0.0, w), DVec4::new(0.0, 1.0, 0.0, 1.0)],
        };
        for k in 0..=100 {
            let p = c.eval(k as f64 / 100.0);
            assert!((p.length() - 1.0).abs() < 1e-15, "{p}");
        }
        assert!(c.is_rational());
        assert_eq!(knot_multiplicities(&c.knots), (vec![0.0, 1.0], vec![3, 3]));
    }

    #[test]
    fn bilinear_surface_interpolates_its_corners() {
        let s = Surface {
            degree_u: 1,
            degree_v: 1,
            knots_u: vec![0.0, 0.0, 2.0, 2.0],
            knots_v: vec![0.0, 0.0, 1.0, 1.0],
            nu: 2,
            nv: 2,
            control: vec![
                DVec4::new(0.0, 0.0, 0.0, 1.0),
                DVec4::new(0.0, 1.0, 0.0, 1.0),
                DVec4::new(1.0, 0.0, 0.0, 1.0),
                DVec4::new(1.0, 1.0, 1.0, 1.0),
            ],
        };
        assert_eq!(s.eval(2.0, 1.0), DVec3::new(1.0, 1.0, 1.0));
        assert!((s.eval(1.0, 0.5) - DVec3::new(0.5, 0.5, 0.25)).length() < 1e-15);
        assert_eq!(s.seam().eval(2.0), DVec3::new(1.0, 0.0, 0.0));
        assert_eq!(s.end_ring(true).eval(1.0), DVec3::new(1.0, 1.0, 1.0));
    }
}
