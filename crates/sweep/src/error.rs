//! Errors of the sweep. Two kinds, because a pipeline needs to tell them apart: bad input (the
//! user gave an impossible number: exit 2, [`SweepError::is_input`]) and a geometry that cannot
//! be built from valid-looking numbers (the sweep would fold or a layer would pinch: exit 1).
//! Every geometry failure has its own variant, so a caller can react to one (retry finer, say)
//! without parsing the message; the message itself names the place and says how to fix it.

use crate::caps::CapError;
use crate::interp::{Interp, InterpError};
use aneumesh_core::Region;
use centerline::CenterlineError;
use std::fmt;

#[derive(Clone, Debug, PartialEq)]
pub enum SweepError {
    /// An input value is invalid. `field` names it as the user wrote it, `value` is what was
    /// given, `reason` says what the limit is and how to fix it.
    Input { field: String, value: String, reason: String },
    /// Interpolation knots or values are unusable (too few, not increasing, not finite).
    ///
    /// How to fix: the knots are the stations' arc lengths or a profile's rows; give distinct,
    /// increasing, finite ones. Counts as bad input.
    Interpolation(InterpError),
    /// The centerline could not give frames at the arc lengths the sampling needs.
    ///
    /// How to fix: the cause says which arc length; this follows from the centerline itself.
    Frames(CenterlineError),
    /// The centerline continued by flow extensions could not be built.
    ///
    /// How to fix: the cause names the point; shorter or no extensions avoid it.
    ExtendedCenterline(CenterlineError),
    /// The centerline through manual sections' origins could not give their frames.
    SectionFrames(CenterlineError),
    /// The lumen radius is not positive on some ray: the wall layers inside the outer wall eat
    /// the whole section.
    ///
    /// How to fix: thinner wall layers or a larger radius.
    NonPositiveLumen { radius: f64, s: f64, angle_deg: f64 },
    /// A layer has zero thickness at one grid vertex but not on either side of it (along the
    /// vessel when `along`, else around it), which would pinch its surface into a non-manifold
    /// ring or seam.
    ///
    /// How to fix: give the layer zero thickness over an interval (two neighbouring stations,
    /// or a wider angle) or a small positive thickness.
    Pinch { layer: Region, s: f64, angle_deg: f64, along: bool },
    /// A region whose layer ends part of the way round did not come out closed and oriented
    /// where it thins out; `detail` says which edge or vertex failed.
    ///
    /// How to fix: a wider thrombus, finer segments, or an ILT cut-off.
    RaggedLayer { region: Region, detail: String },
    /// Sections perpendicular to the centerline would overlap on the inner side of a bend: the
    /// outer wall reaches `reach` mm towards the centre of curvature (a section of radius
    /// `radius`) where the radius of curvature is only `radius_of_curvature` mm.
    ///
    /// How to fix: smooth the centerline, reduce the radii, or use horizontal sections.
    Fold { s: f64, reach: f64, radius: f64, radius_of_curvature: f64 },
    /// Horizontal sections on a centerline that does not rise in z at arc length `s`: two
    /// sections would lie in one plane.
    ///
    /// How to fix: use sections perpendicular to the centerline (`--normal tangent`).
    NotRising { s: f64, tangent_z: f64 },
    /// Given section planes that cross inside the vessel: the outer wall of the section at `s1`
    /// reaches `by` mm behind the plane of the section at `s0` (or the other way round).
    ///
    /// How to fix: give planes that turn more slowly along the vessel (contours further apart
    /// or closer to perpendicular to the path).
    PlanesCross { s0: f64, s1: f64, by: f64 },
    /// Two parts of the sweep that are not neighbours along it meet: the outer wall of the ring
    /// interval about arc length `s0` intersects that of the interval about `s1`, whose centres
    /// come within `distance` mm of each other while the outer wall reaches up to `radius` mm
    /// from them.
    ///
    /// How to fix: a centerline that does not double back (origins in order along the vessel)
    /// and does not coil tighter than the vessel's diameter.
    Overlap { s0: f64, s1: f64, distance: f64, radius: f64 },
    /// An end cap could not be triangulated (the outlet's when `outlet`, else the inlet's);
    /// the cause says why.
    ///
    /// How to fix: follows from absurd sizes (coordinates beyond about 1e60 mm, or a cap of more
    /// than `caps::MAX_CAP_POINTS` points); fewer segments or sizes in millimetres avoid it.
    Cap { region: Region, outlet: bool, source: CapError },
    /// The descriptor solve found no sac length whose measured L_AAA matches the request.
    ///
    /// How to fix: a finer edge length.
    LaaaNotMatched { requested: f64, measured: f64 },
    /// A descriptor that the construction makes exact came out different, because the
    /// interpolant overshoots its stations.
    ///
    /// How to fix: use PCHIP interpolation in descriptor mode.
    Overshoot { descriptor: &'static str, measured: f64, requested: f64, interp: Interp },
}

impl SweepError {
    pub fn input(field: impl Into<String>, value: impl fmt::Display, reason: impl Into<String>) -> Self {
        SweepError::Input { field: field.into(), value: value.to_string(), reason: reason.into() }
    }

    /// Whether the error is the user's input (exit code 2) rather than a geometry that cannot
    /// be built from valid input (exit code 1).
    pub fn is_input(&self) -> bool {
        matches!(self, SweepError::Input { .. } | SweepError::Interpolation(_))
    }
}

impl From<InterpError> for SweepError {
    fn from(e: InterpError) -> Self {
        SweepError::Interpolation(e)
    }
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepError::Input { field, value, reason } if value.is_empty() => write!(f, "{field}: {reason}"),
            SweepError::Input { field, value, reason } => write!(f, "{field} = {value}: {reason}"),
            SweepError::Interpolation(e) => write!(f, "interpolation: {e}"),
            SweepError::Frames(e) => write!(f, "centerline frames: {e}"),
            SweepError::ExtendedCenterline(e) => write!(f, "extended centerline: {e}"),
            SweepError::SectionFrames(e) => write!(f, "{e}"),
            SweepError::NonPositiveLumen { radius, s, angle_deg } => write!(
                f,
                "the lumen radius is {radius} mm at arc length {s} mm, angle {angle_deg:.2} deg; it must stay positive (thinner wall layers or a larger radius fix it)"
            ),
            SweepError::Pinch { layer, s, angle_deg, along } => write!(
                f,
                "layer {} has zero thickness at arc length {s} mm, angle {angle_deg:.2} deg, but not on either side {}; it would pinch into a non-manifold surface. Give it zero thickness over an interval (two neighbouring stations, or a wider angle) or a small positive thickness",
                layer.name(),
                if *along { "along the vessel" } else { "around it" }
            ),
            SweepError::RaggedLayer { region, detail } => write!(
                f,
                "region {} is not a closed oriented surface where its layer thins out ({detail}); its zero-thickness pattern is too ragged for the grid. Use a wider thrombus, a finer --segments, or --ilt-cutoff",
                region.name()
            ),
            SweepError::Fold { s, reach, radius, radius_of_curvature } => write!(
                f,
                "the sweep would fold on the inner side of the bend at arc length {s:.3} mm: the outer wall reaches {reach:.3} mm from the centerline (radius {radius:.3} mm) but the radius of curvature there is {radius_of_curvature:.3} mm. Smooth the centerline, reduce the radii, or use --normal z"
            ),
            SweepError::NotRising { s, tangent_z } => write!(
                f,
                "horizontal sections (--normal z) need a centerline that keeps rising or keeps falling in z, but at arc length {s:.3} mm its tangent has z component {tangent_z:.3}; use --normal tangent"
            ),
            SweepError::PlanesCross { s0, s1, by } => write!(
                f,
                "the given section planes cross inside the vessel between arc lengths {s0:.3} and {s1:.3} mm: the outer wall of one section lies {by:.3} mm behind the other's plane. Give contours further apart or closer to perpendicular to the path"
            ),
            SweepError::Overlap { s0, s1, distance, radius } => write!(
                f,
                "the sweep comes back within {distance:.3} mm of itself: its parts at arc lengths {s0:.3} and {s1:.3} mm intersect, where the outer wall reaches {radius:.3} mm from the centerline. The centerline must not double back (give the origins in order along the vessel) or coil tighter than the vessel's diameter"
            ),
            SweepError::Cap { region, outlet, source } => write!(
                f,
                "the {} cap of region {} cannot be triangulated: {source}",
                if *outlet { "outlet" } else { "inlet" },
                region.name()
            ),
            SweepError::LaaaNotMatched { requested, measured } => write!(
                f,
                "could not match l_aaa = {requested} mm: the closest measured L_AAA is {measured} mm at this resolution; a finer edge length helps"
            ),
            SweepError::Overshoot { descriptor, measured, requested, interp } => write!(
                f,
                "the measured {descriptor} is {measured}, not the requested {requested}: the {interp:?} interpolant overshoots its stations; use pchip interpolation in descriptor mode"
            ),
        }
    }
}

impl std::error::Error for SweepError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SweepError::Interpolation(e) => Some(e),
            SweepError::Frames(e) | SweepError::ExtendedCenterline(e) | SweepError::SectionFrames(e) => Some(e),
            SweepError::Cap { source, .. } => Some(source),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error;

    #[test]
    fn input_and_geometry_are_told_apart_and_causes_kept() {
        assert!(SweepError::input("edge_length", -1.0, "must be positive").is_input());
        let e = SweepError::Frames(CenterlineError::OutOfRange { s: 5.0, length: 4.0 });
        assert!(!e.is_input());
        assert!(e.to_string().starts_with("centerline frames: arc length 5 mm"), "{e}");
        assert_eq!(e.source().unwrap().to_string(), CenterlineError::OutOfRange { s: 5.0, length: 4.0 }.to_string());
        let e = SweepError::from(InterpError::TooFewKnots { knots: 1 });
        assert!(e.is_input() && e.source().is_some());
        let fold = SweepError::Fold { s: 1.0, reach: 2.0, radius: 2.0, radius_of_curvature: 1.5 };
        assert!(!fold.is_input() && fold.source().is_none());
        let overlap = SweepError::Overlap { s0: 12.5, s1: 140.25, distance: 3.0, radius: 10.0 };
        assert!(!overlap.is_input() && overlap.source().is_none());
        let m = overlap.to_string();
        assert!(m.contains("arc lengths 12.500 and 140.250 mm") && m.contains("within 3.000 mm"), "{m}");
    }
}
