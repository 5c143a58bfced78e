//! Given section planes: sections that lie in a plane of their own (a segmentation tool's
//! contour plane) rather than perpendicular to the centerline.
//!
//! How a plane is carried between stations. At a station the given plane normal n differs from
//! the centerline tangent t by a rotation; the smallest one turns about t x n by the angle
//! between them, so it does not twist the section about its normal and ray j of the section
//! stays next to ray j of the rotation-minimising frame. That rotation vector has no component
//! along t, so two numbers describe it: its coordinates on the base frame's normal and
//! binormal. Those two numbers are interpolated along the arc length with the loft's own
//! interpolant (smooth planes, exact at the stations), and the frame at any s is the base frame
//! at s turned by the interpolated rotation. A loft whose planes all agree with the base
//! frame has no tilt at all, and its frames are the base frames bit for bit.

use crate::error::SweepError;
use crate::interp::{Hermite, Interp};
use centerline::Frame;
use glam::{DVec2, DVec3};

/// The largest angle a given section plane may make with the plane perpendicular to the
/// centerline: beyond it neighbouring sections would sweep sideways rather than along.
pub const MAX_TILT_DEGREES: f64 = 60.0;

/// Below this angle (radians) a given normal is taken as the base frame's own: round-off, so
/// a normal that states the perpendicular plane gives exactly the untilted loft, while any
/// real tilt (a segmentation's plane 0.05 degrees off the spline's) is honoured.
pub const SAME_PLANE: f64 = 1e-12;

/// The rotation that turns `base`'s tangent onto the unit `normal`, as coordinates on the base
/// frame's (normal, binormal); zero when they agree within `SAME_PLANE`.
pub fn tilt_to(base: &Frame, normal: DVec3) -> DVec2 {
    let axis = base.tangent.cross(normal);
    let angle = axis.length().atan2(base.tangent.dot(normal));
    if angle < SAME_PLANE {
        return DVec2::ZERO;
    }
    let w = axis.normalize() * angle;
    DVec2::new(w.dot(base.normal), w.dot(base.binormal))
}

/// `base` turned by the tilt `w` (coordinates on its normal and binormal): the frame whose
/// tangent is the section plane's normal. The origin stays on the centerline.
pub fn tilted(base: &Frame, w: DVec2) -> Frame {
    let rot = w.x * base.normal + w.y * base.binormal;
    let angle = rot.length();
    if angle == 0.0 {
        return *base;
    }
    let u = rot / angle;
    let (sin, cos) = angle.sin_cos();
    // Rodrigues' formula.
    let turn = |v: DVec3| v * cos + u.cross(v) * sin + u * (u.dot(v) * (1.0 - cos));
    Frame { origin: base.origin, tangent: turn(base.tangent), normal: turn(base.normal), binormal: turn(base.binormal) }
}

/// The tilt of every station's plane and its interpolants along the loft.
#[derive(Clone, Debug)]
pub struct Tilts {
    at_stations: Vec<DVec2>,
    u: Hermite,
    v: Hermite,
}

impl Tilts {
    /// Tilts at stations `s` (names for messages); `None` when every one is zero.
    pub fn new(s: &[f64], names: &[&str], at: Vec<DVec2>, interp: Interp) -> Result<Option<Tilts>, SweepError> {
        if at.len() != s.len() {
            return Err(SweepError::input(
                "stations.normal",
                at.len(),
                format!("give one plane per station ({})", s.len()),
            ));
        }
        for (i, w) in at.iter().enumerate() {
            let deg = w.length().to_degrees();
            if deg.is_nan() || deg > MAX_TILT_DEGREES {
                return Err(SweepError::input(
                    format!("{}.normal", names[i]),
                    format!("{deg:.2} degrees from the centerline's tangent"),
                    format!("a section plane may tilt at most {MAX_TILT_DEGREES} degrees from the plane perpendicular to the centerline"),
                ));
            }
        }
        if at.iter().all(|w| *w == DVec2::ZERO) {
            return Ok(None);
        }
        let u = Hermite::new(s, &at.iter().map(|w| w.x).collect::<Vec<_>>(), interp)?;
        let v = Hermite::new(s, &at.iter().map(|w| w.y).collect::<Vec<_>>(), interp)?;
        Ok(Some(Tilts { at_stations: at, u, v }))
    }

    /// The tilt given at each station.
    pub fn at_stations(&self) -> &[DVec2] {
        &self.at_stations
    }

    /// The interpolated tilt at arc length s.
    pub fn at(&self, s: f64) -> DVec2 {
        DVec2::new(self.u.eval(s), self.v.eval(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> Frame {
        Frame { origin: DVec3::new(1.0, 2.0, 3.0), tangent: DVec3::Z, normal: DVec3::X, binormal: DVec3::Y }
    }

    #[test]
    fn a_tilt_turns_the_tangent_onto_the_normal_without_twist() {
        let n = DVec3::new(0.3, -0.2, 1.0).normalize();
        let f = tilted(&base(), tilt_to(&base(), n));
        assert!((f.tangent - n).length() < 1e-14);
        assert!((f.normal.cross(f.binormal) - f.tangent).length() < 1e-14);
        assert!((f.normal.length() - 1.0).abs() < 1e-14 && f.normal.dot(f.binormal).abs() < 1e-14);
        // The smallest rotation keeps the axis t x n fixed: no twist about the normal.
        let axis = DVec3::Z.cross(n).normalize();
        assert!((axis.dot(f.normal) - axis.dot(DVec3::X)).abs() < 1e-14);
        assert_eq!(f.origin, base().origin);
    }

    #[test]
    fn agreeing_planes_give_no_tilt() {
        assert_eq!(tilt_to(&base(), DVec3::Z), DVec2::ZERO);
        assert_eq!(tilted(&base(), DVec2::ZERO), base());
        let tilts = Tilts::new(&[0.0, 1.0], &["a", "b"], vec![DVec2::ZERO; 2], Interp::Pchip).unwrap();
        assert!(tilts.is_none());
    }

    #[test]
    fn steep_planes_are_refused() {
        let w = tilt_to(&base(), DVec3::new(1.0, 0.0, 0.5).normalize());
        let e = Tilts::new(&[0.0, 1.0], &["a", "b"], vec![DVec2::ZERO, w], Interp::Pchip).unwrap_err();
        assert!(e.to_string().contains("b.normal") && e.to_string().contains("60"), "{e}");
    }
}
