//! Centerline curves for aneumesh: the vessel axis along which the sweep places its sections.
//!
//! This crate owns the curve and everything measured on it: parsing point lists from text
//! ([`text`]), the straight, interpolating and smoothing constructions of [`Centerline`], arc
//! length, tangent and curvature, and the frames (rotation-minimising or AneuPy's horizontal
//! ones) that orient the sections. Units are millimetres; all arithmetic is f64.
//!
//! Architecture invariant: this crate never touches files. Callers read a file and pass its
//! text to [`parse_points`] or [`parse_columns`]; the curve knows nothing of sweeps or meshes.
//!
//! Representation: every centerline is a list of cubic Bezier segments (one per spline span)
//! with a table that maps arc length to (segment, parameter). The table is built once by
//! adaptive Gauss-Legendre quadrature, so arc length is accurate to about 1e-12 relative and a
//! query at arc length s costs a binary search plus a few Newton steps.

use glam::DVec3;
use std::fmt;

mod quad;
mod rmf;
mod spline;
pub mod text;

pub use text::{parse_columns, parse_points, ParseError};

use spline::Bezier;

/// Every tolerance this crate uses, named in one place. The values that the pipeline shares
/// (the duplicate-point step) are the same as in `aneumesh_core::Tolerances`; this crate does not
/// depend on core, so they are repeated here.
pub(crate) struct Tol;

impl Tol {
    /// Consecutive points closer than this times the bounding-box diagonal are duplicates.
    const DUPLICATE: f64 = 1e-9;
    /// Points within this times the bounding-box diagonal of the line through the first and last
    /// point count as collinear; far below any digitising precision, far above round-off.
    const COLLINEAR: f64 = 1e-12;
    /// A requested arc length may lie this fraction of the length outside [0, L] (round-off of
    /// the caller's station arithmetic) and is clamped; beyond it is an error.
    const RANGE: f64 = 1e-9;
    /// Coordinates beyond this (mm, i.e. a million kilometres) are rejected like NaN: they are
    /// certainly a unit or parsing error, and keeping them out means no squared length can
    /// overflow anywhere in the crate.
    const MAX_COORDINATE: f64 = 1e12;
    /// Accept an adaptive quadrature interval when halving it changes its integral by less than
    /// this fraction of its segment's length.
    const QUAD_REL: f64 = 1e-14;
    /// Deepest adaptive subdivision (2^-30 of a segment), a guard for near-cusps only.
    const QUAD_MAX_DEPTH: u32 = 30;
    /// Newton iterations for the inverse of arc length; it converges in 3 to 5.
    const NEWTON_MAX: usize = 60;
    /// Sine of the angle below which the first tangent counts as parallel to X for the choice of
    /// the initial normal.
    const X_PARALLEL: f64 = 1e-3;
    /// At least this many equal arc-length steps for the rotation-minimising frame. The method
    /// is fourth order on smooth pieces (third order across spline knots, where the third
    /// derivative jumps); with L / 4000 the frames on the test helix change by about 1e-14 when
    /// the step is quartered, far inside the 1e-10 agreement the sweep relies on.
    const RMF_MIN_STEPS: usize = 4000;
    /// ...and at least this many steps per segment, so that dense input is resolved too.
    const RMF_STEPS_PER_SEGMENT: usize = 4;
    /// Cap on the steps, to bound the cost for absurdly dense input (a million steps is a few
    /// hundred milliseconds).
    const RMF_MAX_STEPS: usize = 1 << 20;
    /// A frame step whose chord is shorter than this fraction of the grid step is treated as
    /// round-off (see `rmf::step`).
    const RMF_SHORT_CHORD: f64 = 1e-7;
    /// Samples per segment of the dense curvature scan in `max_curvature`.
    const CURVATURE_SAMPLES: usize = 64;
    /// The golden-section search stops when its bracket is this fraction of the length (or of
    /// 1 mm for a shorter curve), or after `GOLDEN_MAX` steps.
    const GOLDEN_REL: f64 = 1e-12;
    const GOLDEN_MAX: usize = 200;
    /// Curvature times length below which the curve counts as locally straight, where the
    /// principal normal is undefined.
    const FLAT: f64 = 1e-12;
}

/// Why a centerline could not be built or queried. Each message names the offending value and
/// says how to fix it.
#[derive(Clone, Debug, PartialEq)]
pub enum CenterlineError {
    /// Fewer points than the construction needs. How to fix: give more points.
    TooFewPoints { got: usize, need: usize },
    /// Point `index` (0-based) has a NaN, infinite or absurdly large coordinate. How to fix:
    /// correct or remove that point.
    NonFinite { index: usize },
    /// Point `index` (0-based) coincides with the point before it (closer than 1e-9 of the
    /// bounding-box diagonal). How to fix: remove one of them.
    DuplicatePoint { index: usize, point: DVec3 },
    /// A smoothing fit needs 4 <= control_points <= points, and points spread so that every
    /// knot span holds enough of them. How to fix: choose a count in that range; fewer control
    /// points smooth more and tolerate uneven spacing.
    BadSmoothing { control_points: usize, points: usize },
    /// An arc length outside [0, length]. How to fix: request stations between 0 and the
    /// centerline's length.
    OutOfRange { s: f64, length: f64 },
}

impl fmt::Display for CenterlineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            CenterlineError::TooFewPoints { got, need } => write!(
                f,
                "the centerline has {got} point{} but needs at least {need}; give at least {need} x, y, z points along the vessel",
                if got == 1 { "" } else { "s" }
            ),
            CenterlineError::NonFinite { index } => write!(
                f,
                "centerline point {} has a coordinate that is NaN, infinite or larger than {:e} mm; correct or remove that point",
                index + 1,
                Tol::MAX_COORDINATE
            ),
            CenterlineError::DuplicatePoint { index, point } => write!(
                f,
                "centerline point {} ({}, {}, {}) repeats point {} (closer than {:e} of the centerline's size); remove one of the two",
                index + 1,
                point.x,
                point.y,
                point.z,
                index,
                Tol::DUPLICATE
            ),
            CenterlineError::BadSmoothing { control_points, points } => {
                if control_points < 4 || control_points > points {
                    write!(
                        f,
                        "smoothing with {control_points} control points is not possible for {points} points: the count must be at least 4 and at most the number of points; choose one in 4..={points} (fewer smooth more)"
                    )
                } else {
                    write!(
                        f,
                        "the points are too unevenly spaced for a smoothing fit with {control_points} control points: some of its {} equal knot spans along the centerline hold too few of the {points} points to fix the curve there; use fewer control points or resample the centerline evenly",
                        control_points - 3
                    )
                }
            }
            CenterlineError::OutOfRange { s, length } => write!(
                f,
                "arc length {s} mm is outside the centerline, which runs from 0 to {length} mm; request stations in that range"
            ),
        }
    }
}

impl std::error::Error for CenterlineError {}

/// An orthonormal frame at a point of the centerline: `binormal = tangent x normal`. Sections
/// are drawn in the (normal, binormal) plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub origin: DVec3,
    pub tangent: DVec3,
    pub normal: DVec3,
    pub binormal: DVec3,
}

/// How [`Centerline::frames`] orients the sections.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FrameMode {
    /// Sections perpendicular to the centerline, with a frame that does not twist about it.
    RotationMinimising,
    /// AneuPy's horizontal sections: tangent +Z, normal +X, binormal +Y everywhere, or, on a
    /// centerline that ends lower than it starts, tangent -Z, normal +X, binormal -Y (so the
    /// frame stays right-handed and the sections are swept in the centerline's direction).
    FixedZ,
}

impl aneumesh_core::Named for FrameMode {
    const FIELD: &'static str = "normal";
    const NAMES: &'static [(&'static str, Self)] =
        &[("tangent", FrameMode::RotationMinimising), ("z", FrameMode::FixedZ)];
}

/// One piece of the arc-length table: on segment `seg`, parameters [u0, u1] cover arc lengths
/// [s0, s0 + len]. The 10-node rule is accurate on the whole piece and hence on any part of it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Leaf {
    seg: usize,
    u0: f64,
    u1: f64,
    s0: f64,
    len: f64,
}

/// A centerline curve parametrised by arc length s in [0, length()], in mm.
#[derive(Clone, Debug, PartialEq)]
pub struct Centerline {
    segs: Vec<Bezier>,
    /// Arc length at the start of each segment, then the total length (segs.len() + 1 values).
    /// For an interpolating spline these are the arc lengths of the input points.
    seg_s: Vec<f64>,
    leaves: Vec<Leaf>,
    length: f64,
    /// Exactly straight: one segment from segs[0][0] to segs[0][3], evaluated in closed form.
    straight: bool,
    /// One arc length per input point: where the curve passes through it (interpolating
    /// constructions) or through its least-squares image (smoothing).
    knots: Vec<f64>,
}

// The sweep samples one centerline from many rayon threads.
const _: fn() = || {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Centerline>();
};

/// Checks the input points: count, finiteness, no consecutive duplicates. Returns the bounding
/// box diagonal.
fn validate(points: &[DVec3], need: usize) -> Result<f64, CenterlineError> {
    if points.len() < need {
        return Err(CenterlineError::TooFewPoints { got: points.len(), need });
    }
    if let Some(index) = points.iter().position(|p| !(p.is_finite() && p.abs().max_element() <= Tol::MAX_COORDINATE)) {
        return Err(CenterlineError::NonFinite { index });
    }
    let lo = points.iter().fold(DVec3::INFINITY, |a, &p| a.min(p));
    let hi = points.iter().fold(DVec3::NEG_INFINITY, |a, &p| a.max(p));
    let diagonal = (hi - lo).length();
    for (i, w) in points.windows(2).enumerate() {
        if w[0] == w[1] || (w[1] - w[0]).length() <= Tol::DUPLICATE * diagonal {
            return Err(CenterlineError::DuplicatePoint { index: i + 1, point: w[1] });
        }
    }
    Ok(diagonal)
}

/// If all points lie on the line from the first to the last and advance monotonically along it
/// (so that the curve through them is that straight segment), their distances from the first.
fn collinear_monotone(points: &[DVec3], diagonal: f64) -> Option<Vec<f64>> {
    let (a, b) = (points[0], points[points.len() - 1]);
    let dir = (b - a).try_normalize()?;
    let mut along = Vec::with_capacity(points.len());
    for &p in points {
        let d = p - a;
        let t = d.dot(dir);
        if (d - dir * t).length() > Tol::COLLINEAR * diagonal || along.last().is_some_and(|&l| t <= l) {
            return None;
        }
        along.push(t);
    }
    Some(along)
}

/// Adaptive subdivision of one segment into arc-length pieces (segment, u0, u1, length).
struct Subdivider<'a> {
    b: &'a Bezier,
    seg: usize,
    tol: f64,
    out: Vec<(usize, f64, f64, f64)>,
}

impl Subdivider<'_> {
    fn speed_integral(&self, a: f64, c: f64) -> f64 {
        quad::integrate(a, c, |u| spline::d1(self.b, u).length())
    }

    /// Splits [a, c] (whose 10-node integral is `whole`) in halves and keeps the halves once
    /// they agree with the whole to `tol`: the halves' error is then far below `tol`, since
    /// the rule's error shrinks by about 2^20 per halving on a smooth integrand.
    fn run(&mut self, a: f64, c: f64, whole: f64, depth: u32) {
        let m = 0.5 * (a + c);
        let left = self.speed_integral(a, m);
        let right = self.speed_integral(m, c);
        if depth >= Tol::QUAD_MAX_DEPTH || (left + right - whole).abs() <= self.tol {
            self.out.push((self.seg, a, m, left));
            self.out.push((self.seg, m, c, right));
        } else {
            self.run(a, m, left, depth + 1);
            self.run(m, c, right, depth + 1);
        }
    }
}

impl Centerline {
    /// Builds the arc-length table. The knots default to the segment ends, which are the input
    /// points of an interpolating spline; other constructions overwrite them.
    fn from_segments(segs: Vec<Bezier>, straight: bool) -> Centerline {
        let mut pieces = Vec::new();
        for (seg, b) in segs.iter().enumerate() {
            let mut sub = Subdivider { b, seg, tol: 0.0, out: pieces };
            let whole = sub.speed_integral(0.0, 1.0);
            sub.tol = Tol::QUAD_REL * whole.max(f64::MIN_POSITIVE);
            sub.run(0.0, 1.0, whole, 0);
            pieces = sub.out;
        }
        // Neumaier's compensated sum keeps the cumulative arc length exact to round-off even
        // for tens of thousands of pieces.
        let (mut sum, mut comp) = (0.0f64, 0.0f64);
        let mut leaves = Vec::with_capacity(pieces.len());
        let mut seg_s = Vec::with_capacity(segs.len() + 1);
        for (seg, u0, u1, len) in pieces {
            let s0 = sum + comp;
            if u0 == 0.0 {
                seg_s.push(s0);
            }
            leaves.push(Leaf { seg, u0, u1, s0, len });
            let t = sum + len;
            comp += if sum.abs() >= len.abs() { (sum - t) + len } else { (len - t) + sum };
            sum = t;
        }
        let length = sum + comp;
        seg_s.push(length);
        let knots = seg_s.clone();
        Centerline { segs, seg_s, leaves, length, straight, knots }
    }

    /// Arc length at parameter u of segment `seg`.
    fn arc_at(&self, seg: usize, u: f64) -> f64 {
        let i = self.leaves.partition_point(|l| l.seg < seg || (l.seg == seg && l.u0 <= u)).saturating_sub(1);
        let leaf = self.leaves[i];
        let b = &self.segs[seg];
        let s = leaf.s0 + quad::integrate(leaf.u0, u, |x| spline::d1(b, x).length());
        s.clamp(0.0, self.length)
    }

    /// Straight segment from a to b (used by idealized mode: a = (0,0,0), b = (0,0,length)).
    pub fn straight(a: DVec3, b: DVec3) -> Result<Centerline, CenterlineError> {
        validate(&[a, b], 2)?;
        Ok(Self::straight_unchecked(a, b, vec![0.0, (b - a).length()]))
    }

    /// The straight segment a -> b through input points at distances `knots` from a.
    fn straight_unchecked(a: DVec3, b: DVec3, mut knots: Vec<f64>) -> Centerline {
        let mut c = Self::from_segments(vec![spline::line(a, b)], true);
        // The closed form is exact; the quadrature agrees to round-off but need not be used.
        c.length = (b - a).length();
        c.seg_s = vec![0.0, c.length];
        c.leaves = vec![Leaf { seg: 0, u0: 0.0, u1: 1.0, s0: 0.0, len: c.length }];
        // The first and last input points are the ends exactly, whatever the round-off of the
        // projections that gave the distances.
        let last = knots.len() - 1;
        knots[0] = 0.0;
        knots[last] = c.length;
        c.knots = knots;
        c
    }

    /// Interpolating C2 cubic spline through all points, chord-length parametrised, with
    /// not-a-knot end conditions (see below). 2 points give a straight segment; 3 or more points
    /// give a spline, except that points which are collinear and advance along their line give
    /// the straight segment from the first to the last, which passes through all of them.
    ///
    /// Not-a-knot rather than natural ends: the natural condition forces zero curvature at the
    /// inlet and outlet, flattening a curved vessel end; not-a-knot lets the end curvature follow
    /// the data (and matches SciPy's and MATLAB's default cubic spline). With exactly 3 points it
    /// is the parabola through them.
    pub fn interpolate(points: &[DVec3]) -> Result<Centerline, CenterlineError> {
        let diagonal = validate(points, 2)?;
        let n = points.len();
        if let Some(along) = collinear_monotone(points, diagonal) {
            return Ok(Self::straight_unchecked(points[0], points[n - 1], along));
        }
        let segs = spline::interpolating(points).map_err(|index| CenterlineError::NonFinite { index })?;
        Ok(Self::from_segments(segs, false))
    }

    /// Least-squares cubic B-spline with `control_points` control points (uniform knots over
    /// the chord-length parameter, clamped, end points interpolated exactly) for noisy data.
    /// Fewer control points smooth more; `control_points == points.len()` nearly interpolates.
    /// Points so unevenly spaced that some knot span holds too few of them to fix the curve
    /// there (the Schoenberg-Whitney condition fails) give [`CenterlineError::BadSmoothing`].
    /// Collinear, advancing points give the straight segment
    /// from the first to the last point.
    pub fn smoothing(points: &[DVec3], control_points: usize) -> Result<Centerline, CenterlineError> {
        let diagonal = validate(points, 4)?;
        let n = points.len();
        if control_points < 4 || control_points > n {
            return Err(CenterlineError::BadSmoothing { control_points, points: n });
        }
        if let Some(along) = collinear_monotone(points, diagonal) {
            return Ok(Self::straight_unchecked(points[0], points[n - 1], along));
        }
        let (segs, sites) = spline::smoothing(points, control_points)
            .ok_or(CenterlineError::BadSmoothing { control_points, points: n })?;
        let mut c = Self::from_segments(segs, false);
        let mut knots: Vec<f64> = sites.iter().map(|&(seg, u)| c.arc_at(seg, u)).collect();
        knots[0] = 0.0;
        knots[n - 1] = c.length;
        c.knots = knots;
        Ok(c)
    }

    /// Arc length in mm.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Number of input points the centerline was built from.
    pub fn input_point_count(&self) -> usize {
        self.knots.len()
    }

    /// One arc length per input point, ascending, first 0 and last `length()`: where the curve
    /// passes through the point for [`Centerline::straight`] and [`Centerline::interpolate`]
    /// (exactly, to round-off), and for [`Centerline::smoothing`] where the curve passes through
    /// the point's least-squares image (the curve point at the data point's chord-length
    /// parameter, which the fit pulls towards it).
    pub fn knot_arc_lengths(&self) -> Vec<f64> {
        self.knots.clone()
    }

    /// Whether the curve ends lower in z than it starts: horizontal sections then face -z.
    pub fn descends(&self) -> bool {
        self.point(self.length).z < self.point(0.0).z
    }

    /// Whether the curve is exactly a straight segment (from [`Centerline::straight`], two
    /// points, or collinear points).
    pub fn is_straight(&self) -> bool {
        self.straight
    }

    /// Segment and parameter at arc length s (clamped to [0, L]; s must not be NaN).
    fn locate(&self, s: f64) -> (usize, f64) {
        let s = s.clamp(0.0, self.length);
        let last = self.segs.len() - 1;
        if s >= self.length {
            return (last, 1.0);
        }
        let leaf = self.leaves[self.leaves.partition_point(|l| l.s0 <= s).saturating_sub(1)];
        let b = &self.segs[leaf.seg];
        let target = s - leaf.s0;
        // Newton's method on g(u) = (arc length from u0 to u) - target, with g' = |C'(u)|,
        // safeguarded by bisection on the bracket [lo, hi] (g is increasing), so that it also
        // converges where |C'| is small.
        let (mut lo, mut hi) = (leaf.u0, leaf.u1);
        let mut u =
            if leaf.len > 0.0 { leaf.u0 + (leaf.u1 - leaf.u0) * (target / leaf.len).clamp(0.0, 1.0) } else { leaf.u0 };
        for _ in 0..Tol::NEWTON_MAX {
            let g = quad::integrate(leaf.u0, u, |x| spline::d1(b, x).length()) - target;
            if g == 0.0 {
                break;
            }
            if g > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let speed = spline::d1(b, u).length();
            let mut next = u - g / speed;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            let done = (next - u).abs() <= 2.0 * f64::EPSILON;
            u = next;
            if done || hi - lo <= 2.0 * f64::EPSILON {
                break;
            }
        }
        (leaf.seg, u)
    }

    /// Unit tangent of segment b at u. At a cusp (C' = 0) the tangent's limit lies along C''
    /// (or C''' if that vanishes too); the chord is the last resort.
    fn unit_tangent(b: &Bezier, u: f64) -> DVec3 {
        spline::d1(b, u)
            .try_normalize()
            .or_else(|| spline::d2(b, u).try_normalize())
            .or_else(|| spline::d3(b).try_normalize())
            .or_else(|| (b[3] - b[0]).try_normalize())
            .unwrap_or(DVec3::Z)
    }

    fn straight_dir(&self) -> DVec3 {
        let b = &self.segs[0];
        (b[3] - b[0]).normalize()
    }

    /// Point and unit tangent at s, sharing one arc-length inversion.
    pub(crate) fn point_tangent(&self, s: f64) -> (DVec3, DVec3) {
        if s.is_nan() {
            return (DVec3::NAN, DVec3::NAN);
        }
        if self.straight {
            return (self.point(s), self.straight_dir());
        }
        let (i, u) = self.locate(s);
        (spline::eval(&self.segs[i], u), Self::unit_tangent(&self.segs[i], u))
    }

    /// The point at arc length s. s is clamped to [0, length()] (callers' round-off); NaN gives
    /// a NaN point. Never panics.
    pub fn point(&self, s: f64) -> DVec3 {
        if s.is_nan() {
            return DVec3::NAN;
        }
        if self.straight {
            let (a, b) = (self.segs[0][0], self.segs[0][3]);
            let s = s.clamp(0.0, self.length);
            // Return the end point exactly rather than a + (b - a) * 1, which can differ by an ulp.
            return if s >= self.length { b } else { a + (b - a) * (s / self.length) };
        }
        let (i, u) = self.locate(s);
        spline::eval(&self.segs[i], u)
    }

    /// Unit tangent at arc length s (clamped like [`Centerline::point`]).
    pub fn tangent(&self, s: f64) -> DVec3 {
        self.point_tangent(s).1
    }

    /// Curvature |C' x C''| / |C'|^3 at arc length s, in 1/mm. Exactly 0 on a straight
    /// centerline; infinite at a cusp, should a wild smoothing fit produce one.
    pub fn curvature(&self, s: f64) -> f64 {
        if s.is_nan() {
            return f64::NAN;
        }
        if self.straight {
            return 0.0;
        }
        let (i, u) = self.locate(s);
        let b = &self.segs[i];
        let (v, a) = (spline::d1(b, u), spline::d2(b, u));
        let speed = v.length();
        if speed == 0.0 {
            return if a == DVec3::ZERO { 0.0 } else { f64::INFINITY };
        }
        v.cross(a).length() / (speed * speed * speed)
    }

    /// Unit principal normal at arc length s, pointing towards the centre of curvature: the part
    /// of C'' perpendicular to C'. Where the curvature is zero (a straight centerline, an
    /// inflection) the principal normal is undefined and some unit vector perpendicular to the
    /// tangent is returned; callers multiply it by the curvature, which is then zero.
    pub fn curvature_normal(&self, s: f64) -> DVec3 {
        if s.is_nan() {
            return DVec3::NAN;
        }
        if self.straight {
            return self.straight_dir().any_orthonormal_vector();
        }
        let (i, u) = self.locate(s);
        let b = &self.segs[i];
        let t = Self::unit_tangent(b, u);
        let v = spline::d1(b, u);
        let a = spline::d2(b, u);
        let perp = a - t * a.dot(t);
        let kappa_l = perp.length() / v.length_squared() * self.length;
        if kappa_l > Tol::FLAT {
            perp.normalize()
        } else {
            t.any_orthonormal_vector()
        }
    }

    /// Frames at the given arc lengths. Any order is accepted (the brief asks for ascending
    /// values; order does not matter here), and values within 1e-9 L outside [0, L] are clamped;
    /// others give [`CenterlineError::OutOfRange`], as does NaN.
    ///
    /// [`FrameMode::RotationMinimising`]: the double reflection method (Wang, Juettler, Zheng,
    /// Liu 2008), integrated from s = 0 on a fixed grid of at least 4000 equal steps (and at least
    /// 4 per segment), independent of the request, with one partial step from the grid to each
    /// requested s. So a frame at a given s is the same, bit for bit, whatever else is requested.
    /// The initial normal is global +X projected onto the plane normal to tangent(0) (+Y if the
    /// tangent is within 1e-3 of parallel to X): a straight centerline along +z gets normal +x
    /// and binormal +y.
    ///
    /// [`FrameMode::FixedZ`]: AneuPy's horizontal sections, tangent +Z, normal +X, binormal +Y
    /// at every point, origin = point(s).
    pub fn frames(&self, s: &[f64], mode: FrameMode) -> Result<Vec<Frame>, CenterlineError> {
        let length = self.length;
        let slack = Tol::RANGE * length;
        let mut clamped = Vec::with_capacity(s.len());
        for &si in s {
            if !(si >= -slack && si <= length + slack) {
                return Err(CenterlineError::OutOfRange { s: si, length });
            }
            clamped.push(si.clamp(0.0, length));
        }
        Ok(match mode {
            FrameMode::FixedZ => {
                let (tangent, binormal) = if self.descends() { (-DVec3::Z, -DVec3::Y) } else { (DVec3::Z, DVec3::Y) };
                clamped
                    .iter()
                    .map(|&si| Frame { origin: self.point(si), tangent, normal: DVec3::X, binormal })
                    .collect()
            }
            FrameMode::RotationMinimising if self.straight => {
                // On a straight line the rotation-minimising frame is constant; compute it in
                // closed form so that it is exact.
                let t = self.straight_dir();
                let n = rmf::initial_normal(t);
                let b = t.cross(n);
                clamped.iter().map(|&si| Frame { origin: self.point(si), tangent: t, normal: n, binormal: b }).collect()
            }
            FrameMode::RotationMinimising => rmf::frames(self, &clamped, self.rmf_steps()),
        })
    }

    fn rmf_steps(&self) -> usize {
        (self.segs.len() * Tol::RMF_STEPS_PER_SEGMENT).clamp(Tol::RMF_MIN_STEPS, Tol::RMF_MAX_STEPS)
    }

    /// The point of the curve closest to `p`, as (arc length, distance): dense samples (64 per
    /// spline segment, evaluated in each segment's own parameter, which is cheap where arc
    /// length is not) pick the nearest, then golden-section search in that parameter on the
    /// sample intervals either side of it refines it, and one arc-length integral converts it.
    /// For placing stations given by their origin on a given centerline, where the origin lies
    /// on the curve or very close to it.
    pub fn closest(&self, p: DVec3) -> (f64, f64) {
        let n = Tol::CURVATURE_SAMPLES;
        let dist = |seg: usize, u: f64| (spline::eval(&self.segs[seg], u) - p).length();
        let mut best = (0, 0.0, dist(0, 0.0));
        for seg in 0..self.segs.len() {
            for j in 1..=n {
                let u = j as f64 / n as f64;
                let d = dist(seg, u);
                if d < best.2 {
                    best = (seg, u, d);
                }
            }
        }
        let step = 1.0 / n as f64;
        let (seg, u0, _) = best;
        // A best sample at a segment's end may have its minimum just inside the next segment.
        let mut found = self.refine_closest(p, seg, u0, step);
        if u0 == 1.0 && seg + 1 < self.segs.len() {
            let next = self.refine_closest(p, seg + 1, 0.0, step);
            if next.2 < found.2 {
                found = next;
            }
        }
        let (seg, u, d) = found;
        let s = if self.straight {
            (spline::eval(&self.segs[0], u) - self.segs[0][0]).length()
        } else {
            self.arc_at(seg, u)
        };
        (s.clamp(0.0, self.length), d)
    }

    /// Golden-section search for the distance's minimum on segment `seg`'s parameters within
    /// `step` of `u0`: (segment, parameter, distance), never worse than at `u0`.
    fn refine_closest(&self, p: DVec3, seg: usize, u0: f64, step: f64) -> (usize, f64, f64) {
        let dist = |u: f64| (spline::eval(&self.segs[seg], u) - p).length();
        let ratio = 0.5 * (5.0f64.sqrt() - 1.0);
        let (mut lo, mut hi) = ((u0 - step).max(0.0), (u0 + step).min(1.0));
        for _ in 0..Tol::GOLDEN_MAX {
            if hi - lo <= Tol::GOLDEN_REL {
                break;
            }
            let (x1, x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
            if dist(x1) < dist(x2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        let mid = 0.5 * (lo + hi);
        if dist(mid) < dist(u0) {
            (seg, mid, dist(mid))
        } else {
            (seg, u0, dist(u0))
        }
    }

    /// The largest curvature on [s0, s1] (either order; clamped to [0, L]) as (s at the maximum,
    /// curvature), for the sweep's fold check. Dense sampling (64 samples per spline segment, so
    /// no bump narrower than a segment is missed), then golden-section refinement on the two
    /// sample intervals around the largest sample. NaN bounds give (NaN, NaN).
    pub fn max_curvature(&self, s0: f64, s1: f64) -> (f64, f64) {
        if s0.is_nan() || s1.is_nan() {
            return (f64::NAN, f64::NAN);
        }
        let a = s0.min(s1).clamp(0.0, self.length);
        let b = s0.max(s1).clamp(0.0, self.length);
        if self.straight {
            return (a, 0.0);
        }
        let mut best = (a, self.curvature(a));
        let mut spacing = 0.0;
        let consider = |s: f64, gap: f64, best: &mut (f64, f64), spacing: &mut f64| {
            let k = self.curvature(s);
            if k > best.1 {
                *best = (s, k);
                *spacing = gap;
            }
        };
        for i in 0..self.segs.len() {
            let lo = self.seg_s[i].max(a);
            let hi = self.seg_s[i + 1].min(b);
            if hi <= lo {
                continue;
            }
            let gap = (hi - lo) / Tol::CURVATURE_SAMPLES as f64;
            for j in 0..=Tol::CURVATURE_SAMPLES {
                let s = if j == Tol::CURVATURE_SAMPLES { hi } else { lo + gap * j as f64 };
                consider(s, gap, &mut best, &mut spacing);
            }
        }
        if spacing == 0.0 {
            return best;
        }
        // Golden-section search for the maximum of a unimodal function on the bracket.
        let ratio = 0.5 * (5.0f64.sqrt() - 1.0);
        let (mut lo, mut hi) = ((best.0 - spacing).max(a), (best.0 + spacing).min(b));
        let mut x1 = hi - ratio * (hi - lo);
        let mut x2 = lo + ratio * (hi - lo);
        let (mut f1, mut f2) = (self.curvature(x1), self.curvature(x2));
        let tol = Tol::GOLDEN_REL * self.length.max(1.0);
        for _ in 0..Tol::GOLDEN_MAX {
            if hi - lo <= tol {
                break;
            }
            if f1 < f2 {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + ratio * (hi - lo);
                f2 = self.curvature(x2);
            } else {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - ratio * (hi - lo);
                f1 = self.curvature(x1);
            }
        }
        for (x, f) in [(x1, f1), (x2, f2)] {
            if f > best.1 {
                best = (x, f);
            }
        }
        best
    }
}

#[cfg(test)]
mod tests;
