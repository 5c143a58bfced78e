//! Cross-sections. A station is a place on the centerline (an arc length) with one shape per
//! layer boundary, inside to outside.
//!
//! Every shape is a *radial function* r(theta) about the station's centre: the boundary is the
//! curve centre + r(theta) (cos theta, sin theta) in the section plane, theta measured from
//! the frame's normal towards its binormal. That is what keeps nested layers simple: all
//! boundaries of a model are sampled on the same rays, so a layer's thickness at an angle is a
//! difference of two radii, a layer that vanishes at an angle merges its two vertices there,
//! and the loft can interpolate thickness per angle without layers ever crossing. The price is
//! that a shape must be star-shaped about its centre (every ray meets it once); a contour that
//! is not is refused with the angle where it folds back.
//!
//! It also settles contour alignment, the classic failure of lofting tools (contours with
//! different start points or orientations twist the loft). Vertex j of every ring is at angle
//! 2 pi j / n in the rotation-minimising frame, whatever order the user's points came in, so
//! neighbouring sections are matched along the frame's untwisted rays: no twist is introduced
//! by the parametrisation, and a contour's start point and direction cannot matter.

use glam::DVec2;
use std::f64::consts::{PI, TAU};

/// The shape of one layer boundary in its section plane, about the station's centre.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Circle {
        radius: f64,
    },
    /// Semi-axes `a` (along the direction `rotation`, radians from the frame's normal) and `b`.
    Ellipse {
        a: f64,
        b: f64,
        rotation: f64,
    },
    /// r(theta) = r0 + sum_k cos[k - 1] cos(k theta) + sin[k - 1] sin(k theta): the smoothed
    /// segmentation form SimVascular uses.
    Fourier {
        r0: f64,
        cos: Vec<f64>,
        sin: Vec<f64>,
    },
    /// A closed polyline, normalised by `Shape::contour`: counter-clockwise, starting at the
    /// point of smallest angle, with the angle of every point.
    Contour {
        points: Vec<DVec2>,
        angles: Vec<f64>,
    },
    /// `base` moved outwards along the rays by `by` (negative: inwards). Wall layers over a
    /// non-circular section are radial offsets of it, so their thickness is constant along the
    /// rays (and within (1 - cos) of the angle between ray and normal of it along the normal).
    Offset {
        base: Box<Shape>,
        by: f64,
    },
    /// `base` minus a crescent: depth * cos^2(pi d / width) at angular distance |d| < width / 2
    /// from `angle`, zero beyond. An eccentric thrombus: the lumen is the wall's inner boundary
    /// with this crescent taken off, so the thrombus is `depth` thick at `angle` and thins
    /// smoothly (with zero slope) to nothing at the crescent's tips.
    Crescent {
        base: Box<Shape>,
        depth: f64,
        angle: f64,
        width: f64,
    },
}

/// Angles the numeric shape measures use: enough that the trapezoid rule, exponentially
/// accurate for smooth periodic functions, is exact to round-off for the shapes above.
const MEASURE_ANGLES: usize = 2048;

impl Shape {
    /// A closed polyline contour in the section plane, about the station's centre. Accepts
    /// either orientation, any start point and an optional repeated closing point; refuses a
    /// contour that is not star-shaped about the centre (the error names the point).
    pub fn contour(points: &[DVec2]) -> Result<Shape, String> {
        let mut pts: Vec<DVec2> = points.to_vec();
        if pts.len() > 1 && pts[0] == pts[pts.len() - 1] {
            pts.pop();
        }
        if pts.len() < 3 {
            return Err(format!("{} points: a contour needs at least 3 distinct points", pts.len()));
        }
        if let Some(i) = pts.iter().position(|p| !p.is_finite()) {
            return Err(format!("point {i} = [{}, {}] is not finite", pts[i].x, pts[i].y));
        }
        let area2: f64 = (0..pts.len()).map(|i| pts[i].perp_dot(pts[(i + 1) % pts.len()])).sum();
        if area2 < 0.0 {
            pts.reverse();
        }
        let mut angles: Vec<f64> = Vec::with_capacity(pts.len());
        for (i, p) in pts.iter().enumerate() {
            if p.length() <= 0.0 {
                return Err(format!("point {i} lies on the section centre; the contour must enclose it"));
            }
            angles.push(p.y.atan2(p.x).rem_euclid(TAU));
        }
        let start = (0..pts.len()).min_by(|&a, &b| angles[a].total_cmp(&angles[b])).unwrap();
        pts.rotate_left(start);
        angles.rotate_left(start);
        // Star-shaped about the centre: seen from it, the points turn strictly counter-clockwise
        // and go round exactly once.
        let mut turn = 0.0;
        for i in 0..pts.len() {
            let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
            let cross = p.perp_dot(q);
            if cross <= 0.0 {
                return Err(format!(
                    "the contour is not star-shaped about the section centre: seen from it, point {} at [{}, {}] does not lie counter-clockwise of the point before it. Give a contour that every ray from the centre crosses once (or move the centre)",
                    (i + 1) % pts.len(),
                    q.x,
                    q.y
                ));
            }
            turn += cross.atan2(p.dot(q));
        }
        if (turn - TAU).abs() > 1e-6 {
            return Err(
                "the contour does not go round the section centre exactly once; it must enclose the centre".into()
            );
        }
        Ok(Shape::Contour { points: pts, angles })
    }

    /// Why the shape cannot be used, if it cannot: a `Contour` that is not what
    /// [`Shape::contour`] makes of its points (fewer than three, angles not one per point, or
    /// not normalised), also as the base of an offset or a crescent. The other shapes' numbers
    /// are checked where they are used, by the radii they give.
    pub fn defect(&self) -> Option<String> {
        match self {
            Shape::Contour { points, angles } => match Shape::contour(points) {
                Err(e) => Some(format!("the contour is invalid: {e}")),
                Ok(Shape::Contour { points: p, angles: a }) if &p == points && &a == angles => None,
                Ok(_) => Some(
                    "the contour's points and angles are not normalised; build contours with Shape::contour".into(),
                ),
            },
            Shape::Offset { base, .. } | Shape::Crescent { base, .. } => base.defect(),
            _ => None,
        }
    }

    /// The boundary's distance from the centre along the ray at angle theta (NaN for a
    /// contour with fewer than two points or not one angle per point; see [`Shape::defect`]).
    pub fn radius_at(&self, theta: f64) -> f64 {
        match self {
            Shape::Circle { radius } => *radius,
            Shape::Ellipse { a, b, rotation } => {
                let (s, c) = (theta - rotation).sin_cos();
                a * b / ((b * c).powi(2) + (a * s).powi(2)).sqrt()
            }
            Shape::Fourier { r0, cos, sin } => {
                let mut r = *r0;
                for (k, (&ck, &sk)) in cos.iter().zip(sin.iter()).enumerate() {
                    let (s, c) = ((k + 1) as f64 * theta).sin_cos();
                    r += ck * c + sk * s;
                }
                r
            }
            Shape::Contour { points, angles } => {
                let t = theta.rem_euclid(TAU);
                // The edge whose angular span holds t: after the last point whose angle is at
                // most t (the wrap-around edge when t is before the first angle).
                let n = points.len();
                if n < 2 || angles.len() != n {
                    return f64::NAN;
                }
                let i = match angles.partition_point(|&a| a <= t) {
                    0 => n - 1,
                    k => k - 1,
                };
                let (p, q) = (points[i], points[(i + 1) % n]);
                let u = DVec2::new(t.cos(), t.sin());
                // Ray t u meets the line p + w (q - p) where (t u - p) x (q - p) = 0.
                let d = q - p;
                p.perp_dot(d) / u.perp_dot(d)
            }
            Shape::Offset { base, by } => base.radius_at(theta) + by,
            Shape::Crescent { base, depth, angle, width } => {
                base.radius_at(theta) - depth * crescent(theta, *angle, *width)
            }
        }
    }

    /// Whether the radius is the same at every angle, so that one angle describes the shape.
    pub fn is_circle(&self) -> bool {
        match self {
            Shape::Circle { .. } => true,
            Shape::Offset { base, .. } => base.is_circle(),
            Shape::Crescent { base, depth, .. } => *depth == 0.0 && base.is_circle(),
            Shape::Fourier { cos, sin, .. } => cos.iter().chain(sin).all(|&c| c == 0.0),
            Shape::Ellipse { a, b, .. } => a == b,
            Shape::Contour { .. } => false,
        }
    }

    /// The enclosed area, mm^2 (exact for a circle, ellipse and contour; the converged
    /// trapezoid rule otherwise).
    pub fn area(&self) -> f64 {
        match self {
            Shape::Circle { radius } => PI * radius * radius,
            Shape::Ellipse { a, b, .. } => PI * a * b,
            Shape::Contour { points, .. } => {
                0.5 * (0..points.len()).map(|i| points[i].perp_dot(points[(i + 1) % points.len()])).sum::<f64>()
            }
            _ => {
                let h = TAU / MEASURE_ANGLES as f64;
                0.5 * h * (0..MEASURE_ANGLES).map(|j| self.radius_at(j as f64 * h).powi(2)).sum::<f64>()
            }
        }
    }

    /// The size that a circle of the same area has: what one number says about a section
    /// (the lumen diameter a flow extension's length is measured in, the stations' overall
    /// scale). Equal to the radius for a circle.
    pub fn size(&self) -> f64 {
        match self {
            Shape::Circle { radius } => *radius,
            _ => (self.area() / PI).sqrt(),
        }
    }

    /// Smallest and largest radius over the angles (sampled finely; exact for circles and
    /// at a contour's points).
    pub fn radius_range(&self) -> (f64, f64) {
        if let Shape::Circle { radius } = self {
            return (*radius, *radius);
        }
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut see = |r: f64| {
            lo = lo.min(r);
            hi = hi.max(r);
        };
        for j in 0..MEASURE_ANGLES {
            see(self.radius_at(TAU * j as f64 / MEASURE_ANGLES as f64));
        }
        if let Shape::Contour { points, .. } = self {
            for p in points {
                see(p.length());
            }
        }
        (lo, hi)
    }
}

/// Circles of the given radii, from the lumen outwards (the common case of a section).
pub fn circles(radii: &[f64]) -> Vec<Shape> {
    radii.iter().map(|&radius| Shape::Circle { radius }).collect()
}

/// The crescent's profile, 1 at `angle`, falling as cos^2 to 0 at angular distance width / 2.
pub fn crescent(theta: f64, angle: f64, width: f64) -> f64 {
    let d = (theta - angle + PI).rem_euclid(TAU) - PI;
    if d.abs() >= 0.5 * width {
        0.0
    } else {
        (PI * d / width).cos().powi(2)
    }
}

/// One section of the loft.
#[derive(Clone, Debug, PartialEq)]
pub struct Station {
    /// A label for messages ("station 5", or the user's section name).
    pub name: String,
    /// Arc length along the centerline, mm.
    pub s: f64,
    /// Offset of the section centre from the centerline in the section plane, in the frame's
    /// (normal, binormal) coordinates, mm. AneuPy's x_shift / y_shift.
    pub center: DVec2,
    /// Layer boundaries from the lumen wall outwards; each must enclose the previous one.
    pub boundaries: Vec<Shape>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_radius_and_area() {
        let e = Shape::Ellipse { a: 3.0, b: 2.0, rotation: 0.5 };
        assert!((e.radius_at(0.5) - 3.0).abs() < 1e-12);
        assert!((e.radius_at(0.5 + PI / 2.0) - 2.0).abs() < 1e-12);
        let h = TAU / 4096.0;
        let num = 0.5 * h * (0..4096).map(|j| e.radius_at(j as f64 * h).powi(2)).sum::<f64>();
        assert!((num - e.area()).abs() < 1e-10 * e.area());
    }

    #[test]
    fn contour_is_normalised_and_exact_at_its_points() {
        // A square given clockwise from a corner other than the smallest angle.
        let sq = [DVec2::new(1.0, -1.0), DVec2::new(-1.0, -1.0), DVec2::new(-1.0, 1.0), DVec2::new(1.0, 1.0)];
        let c = Shape::contour(&sq).unwrap();
        let Shape::Contour { points, angles } = &c else { panic!() };
        assert!(angles.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(points[0], DVec2::new(1.0, 1.0));
        for p in &sq {
            assert!((c.radius_at(p.y.atan2(p.x)) - p.length()).abs() < 1e-12);
        }
        // Mid-edge of the right side, and the area.
        assert!((c.radius_at(0.0) - 1.0).abs() < 1e-12);
        assert!((c.area() - 4.0).abs() < 1e-12);
        // The same contour from another start and direction is the same shape.
        let mut other = sq.to_vec();
        other.rotate_left(2);
        other.reverse();
        assert_eq!(Shape::contour(&other).unwrap(), c);
    }

    #[test]
    fn contour_not_star_shaped_is_refused() {
        // A C shape whose mouth folds back past the centre.
        let pts = [
            DVec2::new(2.0, 0.5),
            DVec2::new(-2.0, 2.0),
            DVec2::new(-2.0, -2.0),
            DVec2::new(2.0, -0.5),
            DVec2::new(-1.0, 0.0),
        ];
        let e = Shape::contour(&pts).unwrap_err();
        assert!(e.contains("star-shaped"), "{e}");
    }

    #[test]
    fn hand_made_contours_are_refused_not_evaluated_out_of_range() {
        let empty = Shape::Contour { points: vec![], angles: vec![] };
        assert!(empty.radius_at(1.0).is_nan());
        assert!(empty.defect().unwrap().contains("at least 3"));
        let sq = Shape::contour(&[
            DVec2::new(1.0, 1.0),
            DVec2::new(-1.0, 1.0),
            DVec2::new(-1.0, -1.0),
            DVec2::new(1.0, -1.0),
        ])
        .unwrap();
        assert_eq!(sq.defect(), None);
        let Shape::Contour { points, mut angles } = sq.clone() else { panic!() };
        angles.pop();
        let short = Shape::Contour { points: points.clone(), angles };
        assert!(short.radius_at(0.3).is_nan());
        let wrapped = Shape::Offset { base: Box::new(short), by: 1.0 };
        assert!(wrapped.defect().unwrap().contains("Shape::contour"));
        assert_eq!(Shape::Crescent { base: Box::new(sq), depth: 0.1, angle: 0.0, width: 1.0 }.defect(), None);
    }

    #[test]
    fn crescent_profile() {
        assert_eq!(crescent(1.0, 1.0, 2.0), 1.0);
        assert_eq!(crescent(1.0 + 1.0, 1.0, 2.0), 0.0);
        assert!((crescent(1.5, 1.0, 2.0) - 0.5).abs() < 1e-12);
        // Wraps around the circle.
        assert!((crescent(TAU - 0.25, 0.25, 2.0) - crescent(0.75, 0.25, 2.0)).abs() < 1e-12);
    }
}
