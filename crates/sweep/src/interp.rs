//! Interpolants of section parameters across stations, in arc length.
//!
//! Both kinds are piecewise cubic Hermite: on each interval between stations the function is a
//! cubic fixed by the two station values and two slopes. They differ only in how the slopes are
//! chosen, which is what decides overshoot:
//!
//! * `Pchip` (the default) takes Fritsch and Carlson's (1980) monotone slopes, in the
//!   Fritsch-Butland harmonic-mean form used by most libraries: a slope is zero where the data
//!   has a local extremum or a flat neighbour, so equal neighbouring stations give a constant
//!   between them and monotone data a monotone curve. It is C1. On every interval the curve
//!   stays within the range of its two end values.
//! * `C2` takes the slopes of the natural cubic spline: C2 and smoother-looking, but it
//!   overshoots near steps, which is why it is only an option.
//!
//! Both pass through every station value exactly (to round-off), which is the point of the
//! whole design: AneuPy's approximating fit does not.

use std::fmt;

/// Which slopes the Hermite interpolant takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interp {
    #[default]
    Pchip,
    C2,
}

/// Why interpolation data cannot be used. Each message names the offending entry.
#[derive(Clone, Debug, PartialEq)]
pub enum InterpError {
    /// Fewer than two knots.
    ///
    /// How to fix: give at least two stations (or profile rows).
    TooFewKnots { knots: usize },
    /// The values (or slopes) are not one per knot.
    ///
    /// How to fix: pass slices of equal length.
    LengthMismatch { what: &'static str, knots: usize, got: usize },
    /// Knot `index` is not above the knot before it.
    ///
    /// How to fix: sort the knots and remove repeated samples.
    NotIncreasing { index: usize, previous: f64, knot: f64 },
    /// Entry `index` of `what` (knots, values or slopes) is NaN or infinite.
    NonFinite { what: &'static str, index: usize, value: f64 },
}

impl fmt::Display for InterpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InterpError::TooFewKnots { knots } => {
                write!(f, "{knots} knots given; an interpolant needs at least two (two stations or rows)")
            }
            InterpError::LengthMismatch { what, knots, got } => {
                write!(f, "{knots} knots but {got} {what}; give one per knot")
            }
            InterpError::NotIncreasing { index, previous, knot } => write!(
                f,
                "knot {index} = {knot} does not follow knot {} = {previous}: knots must be finite and strictly increasing; remove repeated samples",
                index.saturating_sub(1)
            ),
            InterpError::NonFinite { what, index, value } => {
                write!(f, "{what} {index} is {value}; every entry must be a finite number")
            }
        }
    }
}

impl std::error::Error for InterpError {}

/// Checks knots `x` (at least two, finite, strictly increasing) and the per-knot series that
/// go with them (`(name, values)`: one finite value per knot).
pub fn check_knots(x: &[f64], series: &[(&'static str, &[f64])]) -> Result<(), InterpError> {
    if x.len() < 2 {
        return Err(InterpError::TooFewKnots { knots: x.len() });
    }
    for &(what, v) in series {
        if v.len() != x.len() {
            return Err(InterpError::LengthMismatch { what, knots: x.len(), got: v.len() });
        }
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(InterpError::NonFinite { what: "knot", index, value: x[index] });
    }
    if let Some(i) = x.windows(2).position(|w| w[0] >= w[1]) {
        return Err(InterpError::NotIncreasing { index: i + 1, previous: x[i], knot: x[i + 1] });
    }
    for &(what, v) in series {
        if let Some(index) = v.iter().position(|v| !v.is_finite()) {
            return Err(InterpError::NonFinite { what, index, value: v[index] });
        }
    }
    Ok(())
}

/// A piecewise cubic Hermite function of arc length.
///
/// The fields are what [`Hermite::new`] computed; evaluating a value whose fields were edited
/// into different lengths panics on the indexing (build it with `new`).
#[derive(Clone, Debug, PartialEq)]
pub struct Hermite {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub d: Vec<f64>,
}

impl Hermite {
    /// The interpolant of values `y` at knots `x`: at least two knots, finite and strictly
    /// increasing, one finite value per knot. The sweep checks its stations first, naming the
    /// input field; this check is what keeps any other caller from a panic or a NaN curve.
    pub fn new(x: &[f64], y: &[f64], kind: Interp) -> Result<Hermite, InterpError> {
        check_knots(x, &[("values", y)])?;
        let d = match kind {
            Interp::Pchip => pchip_slopes(x, y),
            Interp::C2 => natural_spline_slopes(x, y),
        };
        Ok(Hermite { x: x.to_vec(), y: y.to_vec(), d })
    }

    fn interval(&self, s: f64) -> usize {
        // Binary search for the interval containing s; s outside the knots uses the end
        // interval (the sweep never asks for that beyond round-off).
        let n = self.x.len();
        match self.x.partition_point(|&xi| xi <= s) {
            0 => 0,
            i if i >= n => n - 2,
            i => i - 1,
        }
    }

    pub fn eval(&self, s: f64) -> f64 {
        self.eval_on(self.interval(s), s)
    }

    /// The knot interval that `eval` uses for s; interpolants on the same knots (one per angle
    /// of a non-circular loft) share it, so it is looked up once for all of them.
    pub fn locate(&self, s: f64) -> usize {
        self.interval(s)
    }

    /// `eval` on a known interval (from `locate` on the same knots).
    pub fn eval_on(&self, i: usize, s: f64) -> f64 {
        let h = self.x[i + 1] - self.x[i];
        let t = (s - self.x[i]) / h;
        let (_, h10, h01, h11) = basis(t);
        // Written as y_i plus increments (h00 = 1 - h01), so that equal neighbouring values
        // with zero slopes give exactly y_i, not y_i to round-off: a constant neck stays
        // bit-for-bit constant.
        self.y[i] + (self.y[i + 1] - self.y[i]) * h01 + h * (h10 * self.d[i] + h11 * self.d[i + 1])
    }

    pub fn derivative(&self, s: f64) -> f64 {
        let i = self.interval(s);
        let h = self.x[i + 1] - self.x[i];
        let t = (s - self.x[i]) / h;
        let dh00 = 6.0 * t * t - 6.0 * t;
        let dh10 = 3.0 * t * t - 4.0 * t + 1.0;
        let dh01 = -dh00;
        let dh11 = 3.0 * t * t - 2.0 * t;
        (dh00 * self.y[i] + dh01 * self.y[i + 1]) / h + dh10 * self.d[i] + dh11 * self.d[i + 1]
    }

    /// Largest |f''| on interval i (the second derivative of a cubic is linear, so its
    /// extremes sit at the interval's ends).
    pub fn abs_second_derivative_on(&self, i: usize) -> f64 {
        let h = self.x[i + 1] - self.x[i];
        let dy = (self.y[i + 1] - self.y[i]) / h;
        let a = (6.0 * dy - 4.0 * self.d[i] - 2.0 * self.d[i + 1]) / h;
        let b = (-6.0 * dy + 2.0 * self.d[i] + 4.0 * self.d[i + 1]) / h;
        a.abs().max(b.abs())
    }
}

fn basis(t: f64) -> (f64, f64, f64, f64) {
    let t2 = t * t;
    let t3 = t2 * t;
    (2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + t, -2.0 * t3 + 3.0 * t2, t3 - t2)
}

/// Fritsch-Carlson monotone slopes: a weighted harmonic mean of the neighbouring secants where
/// they have the same sign, zero otherwise; one-sided three-point ends, limited so the end
/// intervals stay monotone too.
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
    let del: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    if n == 2 {
        return vec![del[0], del[0]];
    }
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        if del[i - 1] * del[i] > 0.0 {
            let w1 = 2.0 * h[i] + h[i - 1];
            let w2 = h[i] + 2.0 * h[i - 1];
            d[i] = (w1 + w2) / (w1 / del[i - 1] + w2 / del[i]);
        }
    }
    d[0] = end_slope(h[0], h[1], del[0], del[1]);
    d[n - 1] = end_slope(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
    d
}

fn end_slope(h0: f64, h1: f64, del0: f64, del1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * del0 - h0 * del1) / (h0 + h1);
    if d * del0 <= 0.0 {
        0.0
    } else if del0 * del1 <= 0.0 && d.abs() > 3.0 * del0.abs() {
        3.0 * del0
    } else {
        d
    }
}

/// Slopes of the natural cubic spline (zero second derivative at both ends), by the
/// tridiagonal system for first derivatives, solved with the Thomas algorithm.
fn natural_spline_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
    let del: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    // Row i: a_i d_{i-1} + b_i d_i + c_i d_{i+1} = r_i.
    let mut a = vec![0.0; n];
    let mut b = vec![0.0; n];
    let mut c = vec![0.0; n];
    let mut r = vec![0.0; n];
    b[0] = 2.0;
    c[0] = 1.0;
    r[0] = 3.0 * del[0];
    for i in 1..n - 1 {
        a[i] = h[i];
        b[i] = 2.0 * (h[i - 1] + h[i]);
        c[i] = h[i - 1];
        r[i] = 3.0 * (h[i] * del[i - 1] + h[i - 1] * del[i]);
    }
    a[n - 1] = 1.0;
    b[n - 1] = 2.0;
    r[n - 1] = 3.0 * del[n - 2];
    for i in 1..n {
        let m = a[i] / b[i - 1];
        b[i] -= m * c[i - 1];
        r[i] -= m * r[i - 1];
    }
    let mut d = vec![0.0; n];
    d[n - 1] = r[n - 1] / b[n - 1];
    for i in (0..n - 1).rev() {
        d[i] = (r[i] - c[i] * d[i + 1]) / b[i];
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AneuPy's manual example lumen: 4.5 mm at 0, 10, 20; its smoothing fit dips to 4.36 mm.
    fn manual_lumen() -> (Vec<f64>, Vec<f64>) {
        (vec![0., 10., 20., 30., 50., 70., 80., 90., 100.], vec![4.5, 4.5, 4.5, 6.7, 10.3, 6.7, 4.5, 4.5, 4.5])
    }

    #[test]
    fn reproduces_every_station() {
        let (x, y) = manual_lumen();
        for kind in [Interp::Pchip, Interp::C2] {
            let f = Hermite::new(&x, &y, kind).unwrap();
            for (xi, yi) in x.iter().zip(&y) {
                assert!((f.eval(*xi) - yi).abs() <= 1e-12 * yi.abs());
            }
        }
    }

    #[test]
    fn pchip_keeps_equal_stations_and_monotone_runs() {
        let (x, y) = manual_lumen();
        let f = Hermite::new(&x, &y, Interp::Pchip).unwrap();
        for k in 0..=2000 {
            let s = 100.0 * k as f64 / 2000.0;
            let v = f.eval(s);
            if s <= 20.0 || s >= 80.0 {
                assert_eq!(v, 4.5, "constant neck changed at s={s}: {v}");
            }
            assert!(v >= 4.5 && v <= 10.3 + 1e-12, "overshoot at s={s}: {v}");
        }
        // Monotone between 20 and 50.
        let mut prev = f.eval(20.0);
        for k in 1..=1000 {
            let v = f.eval(20.0 + 30.0 * k as f64 / 1000.0);
            assert!(v >= prev, "not monotone");
            prev = v;
        }
    }

    #[test]
    fn c2_overshoots_where_pchip_does_not() {
        // The natural spline rings below the neck radius next to the step; this is the
        // documented reason it is not the default.
        let (x, y) = manual_lumen();
        let f = Hermite::new(&x, &y, Interp::C2).unwrap();
        let min = (0..=1000).map(|k| f.eval(0.1 * k as f64)).fold(f64::MAX, f64::min);
        assert!(min < 4.5 - 1e-3, "expected undershoot, min {min}");
    }

    #[test]
    fn derivative_matches_finite_differences_and_is_continuous() {
        let (x, y) = manual_lumen();
        for kind in [Interp::Pchip, Interp::C2] {
            let f = Hermite::new(&x, &y, kind).unwrap();
            for k in 1..200 {
                let s = 0.5 * k as f64 + 0.013;
                let h = 1e-6;
                let fd = (f.eval(s + h) - f.eval(s - h)) / (2.0 * h);
                assert!((fd - f.derivative(s)).abs() < 1e-6);
            }
            for &xi in &x[1..x.len() - 1] {
                let l = f.derivative(xi - 1e-9);
                let r = f.derivative(xi + 1e-9);
                assert!((l - r).abs() < 1e-6, "C1 broken at {xi}");
            }
        }
    }

    #[test]
    fn c2_is_twice_continuously_differentiable() {
        let (x, y) = manual_lumen();
        let f = Hermite::new(&x, &y, Interp::C2).unwrap();
        let h = 1e-4;
        for &xi in &x[1..x.len() - 1] {
            let left = (f.derivative(xi - 1e-9) - f.derivative(xi - h)) / (h - 1e-9);
            let right = (f.derivative(xi + h) - f.derivative(xi + 1e-9)) / (h - 1e-9);
            assert!((left - right).abs() < 1e-2, "C2 broken at {xi}: {left} vs {right}");
        }
    }

    #[test]
    fn bad_knots_are_refused_with_the_entry() {
        let k = Interp::Pchip;
        assert_eq!(Hermite::new(&[1.0], &[1.0], k), Err(InterpError::TooFewKnots { knots: 1 }));
        assert_eq!(
            Hermite::new(&[0.0, 1.0], &[1.0], k),
            Err(InterpError::LengthMismatch { what: "values", knots: 2, got: 1 })
        );
        let e = Hermite::new(&[0.0, 1.0, 1.0], &[0.0; 3], Interp::C2).unwrap_err();
        assert_eq!(e, InterpError::NotIncreasing { index: 2, previous: 1.0, knot: 1.0 });
        assert!(e.to_string().contains("strictly increasing"), "{e}");
        assert!(matches!(
            Hermite::new(&[0.0, f64::NAN], &[0.0; 2], k),
            Err(InterpError::NonFinite { what: "knot", .. })
        ));
        assert!(matches!(
            Hermite::new(&[0.0, 1.0], &[0.0, f64::INFINITY], k),
            Err(InterpError::NonFinite { what: "values", index: 1, .. })
        ));
    }
}
