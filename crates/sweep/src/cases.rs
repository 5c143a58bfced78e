//! The three ways users describe a model, turned into a loft and a layer stack: AneuPy's nine
//! idealized parameters, manual sections, and patient centerline plus area profiles. Input
//! parsing (JSON, text files) is the CLI's; here the inputs are typed and every check that
//! needs domain knowledge is made, naming the user's field.

use crate::error::SweepError;
use crate::interp::{Hermite, Interp};
use crate::loft::{Loft, MAX_COORDINATE_RATIO, MAX_LENGTH, MIN_LENGTH};
use crate::model::LayerStack;
use crate::section::{Shape, Station};
use aneumesh_core::{Region, Tolerances};
use centerline::{Centerline, FrameMode};
use glam::{DVec2, DVec3};

/// AneuPy's idealized parameters, mm. `Default` is AneuPy's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdealizedParams {
    pub length: f64,
    pub radius_nondilated: f64,
    pub radius_dilated: f64,
    pub wall_thickness_intima: f64,
    pub wall_thickness_media: f64,
    pub wall_thickness_adventitia: f64,
    pub wall_thickness_ilt: f64,
    pub x_shift: f64,
    pub y_shift: f64,
}

impl Default for IdealizedParams {
    fn default() -> Self {
        IdealizedParams {
            length: 100.0,
            radius_nondilated: 5.0,
            radius_dilated: 12.0,
            wall_thickness_intima: 1.0,
            wall_thickness_media: 1.0,
            wall_thickness_adventitia: 1.0,
            wall_thickness_ilt: 0.0,
            x_shift: 4.0,
            y_shift: 0.0,
        }
    }
}

/// Which regions to write, for the modes with a full five-boundary stack.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RegionSet {
    /// lumen, ilt, intima, media, adventitia.
    #[default]
    Layered,
    /// lumen, ilt, wall (the three layers merged).
    Wall,
    /// AneuPy's four solids: aneurysm_fluid, aneurysm_intima_ILT, media_solid, adventitia_solid.
    Aneupy,
}

impl RegionSet {
    /// The layer stack over the idealized loft's five boundaries: lumen wall, thrombus/intima
    /// interface, intima/media, media/adventitia, outer wall.
    pub fn stack(self) -> LayerStack {
        use Region::*;
        match self {
            RegionSet::Layered => LayerStack::known(vec![0, 1, 2, 3, 4], vec![Lumen, Ilt, Intima, Media, Adventitia]),
            RegionSet::Wall => LayerStack::known(vec![0, 1, 4], vec![Lumen, Ilt, Wall]),
            RegionSet::Aneupy => LayerStack::known(vec![0, 2, 3, 4], vec![Lumen, IltIntima, Media, Adventitia]),
        }
    }

    /// File stem of a region.
    pub fn file_name(self, r: Region) -> &'static str {
        match self {
            RegionSet::Aneupy => r.aneupy_name(),
            _ => r.name(),
        }
    }
}

/// The name of region id `id` under a naming scheme (for tags in volume files).
pub fn region_name(set: RegionSet, id: u32) -> String {
    Region::from_id(id).map(|r| set.file_name(r).to_string()).unwrap_or_else(|| format!("region_{id}"))
}

/// A positive length in mm, between `MIN_LENGTH` and `MAX_LENGTH` (a smaller or larger one is
/// a units error: see their docs).
fn positive(field: &str, v: f64) -> Result<(), SweepError> {
    if !(v.is_finite() && v > 0.0) {
        Err(SweepError::input(field, v, "must be a positive number of millimetres"))
    } else if !(MIN_LENGTH..=MAX_LENGTH).contains(&v) {
        Err(SweepError::input(
            field,
            crate::model::short(v),
            format!("must be between {MIN_LENGTH} and {MAX_LENGTH} mm"),
        ))
    } else {
        Ok(())
    }
}

/// A thickness in mm: zero (the layer is left out) or a positive length as [`positive`].
fn non_negative(field: &str, v: f64) -> Result<(), SweepError> {
    if !(v.is_finite() && v >= 0.0) {
        Err(SweepError::input(field, v, "must be zero or a positive number of millimetres"))
    } else if v != 0.0 && !(MIN_LENGTH..=MAX_LENGTH).contains(&v) {
        Err(SweepError::input(
            field,
            crate::model::short(v),
            format!("must be 0 (no layer) or between {MIN_LENGTH} and {MAX_LENGTH} mm"),
        ))
    } else {
        Ok(())
    }
}

/// AneuPy's station layout (its Idealized_automatic script): 11 sections evenly spaced along z,
/// plus two extra at 1/3 and 2/3 of the first step and two at 1/2 and 3/4 of the last. The
/// middle section (index 5) has the sac radius, indices 4 and 6 halfway, 3 and 7 the neck
/// radius; 4, 5, 6 are shifted by 1/2, 1, 1/2 of (x_shift, y_shift); the lumen is reduced by the
/// thrombus thickness at 5 and half of it at 4 and 6. Intima, media and adventitia are outward
/// offsets of the non-thrombus radius.
pub fn idealized(p: &IdealizedParams, interp: Interp) -> Result<Loft, SweepError> {
    idealized_shaped(p, &SacShape::default(), interp)
}

/// Beyond AneuPy's circles: an elliptic sac and an eccentric thrombus for the idealized model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SacShape {
    /// Minor over major semi-axis of the widest section (1: circular). The ratio returns to 1
    /// in proportion to the dilation towards the necks, and every section keeps the area of
    /// AneuPy's circle (semi-axes r / sqrt(q) and r sqrt(q)), so radius_dilated stays the
    /// equivalent radius.
    pub ellipticity: f64,
    /// Direction of the major axis, radians from the section frame's normal (x for the
    /// idealized model's straight z axis) towards its binormal (y).
    pub ellipse_angle: f64,
    /// An eccentric thrombus: a crescent centred at this angle (radians, measured like
    /// `ellipse_angle`) and this angular width (radians), `wall_thickness_ILT` thick at its
    /// centre; `None` keeps AneuPy's concentric thrombus.
    pub ilt_crescent: Option<(f64, f64)>,
}

impl Default for SacShape {
    fn default() -> Self {
        SacShape { ellipticity: 1.0, ellipse_angle: 0.0, ilt_crescent: None }
    }
}

impl SacShape {
    pub fn is_default(&self) -> bool {
        *self == SacShape::default()
    }

    pub fn validate(&self) -> Result<(), SweepError> {
        if !(self.ellipticity.is_finite() && self.ellipticity > 0.0 && self.ellipticity <= 1.0) {
            return Err(SweepError::input(
                "sac_ellipticity",
                self.ellipticity,
                "give the minor / major axis ratio of the sac, above 0 and at most 1 (1: circular)",
            ));
        }
        if !self.ellipse_angle.is_finite() {
            return Err(SweepError::input(
                "sac_ellipse_angle",
                self.ellipse_angle.to_degrees(),
                "must be finite (degrees)",
            ));
        }
        if let Some((angle, width)) = self.ilt_crescent {
            if !angle.is_finite() {
                return Err(SweepError::input("ilt_angle", angle.to_degrees(), "must be finite (degrees)"));
            }
            if !(width.is_finite() && width > 0.0 && width <= std::f64::consts::TAU) {
                return Err(SweepError::input(
                    "ilt_width",
                    width.to_degrees(),
                    "the thrombus's angular width must be above 0 and at most 360 degrees",
                ));
            }
        }
        Ok(())
    }
}

/// A circle, or when `by` is non-zero the base offset radially (a circle stays a circle, so
/// a round model stays on the exact round path).
fn offset(base: &Shape, by: f64) -> Shape {
    match base {
        Shape::Circle { radius } => Shape::Circle { radius: radius + by },
        _ => Shape::Offset { base: Box::new(base.clone()), by },
    }
}

/// `idealized` with an optional elliptic sac and eccentric thrombus.
pub fn idealized_shaped(p: &IdealizedParams, shape: &SacShape, interp: Interp) -> Result<Loft, SweepError> {
    shape.validate()?;
    positive("length", p.length)?;
    positive("radius_nondilated", p.radius_nondilated)?;
    positive("radius_dilated", p.radius_dilated)?;
    non_negative("wall_thickness_intima", p.wall_thickness_intima)?;
    non_negative("wall_thickness_media", p.wall_thickness_media)?;
    non_negative("wall_thickness_adventitia", p.wall_thickness_adventitia)?;
    non_negative("wall_thickness_ILT", p.wall_thickness_ilt)?;
    // The model's size: its largest outer radius (an ellipse's major semi-axis is at most
    // r / sqrt(ellipticity) of it, counted in).
    let size = (p.radius_nondilated.max(p.radius_dilated)
        + p.wall_thickness_intima
        + p.wall_thickness_media
        + p.wall_thickness_adventitia)
        / shape.ellipticity.sqrt();
    for (f, v) in [("x_shift", p.x_shift), ("y_shift", p.y_shift)] {
        if !v.is_finite() {
            return Err(SweepError::input(f, v, "must be a finite number of millimetres"));
        }
        if v.abs() + size > MAX_COORDINATE_RATIO * size {
            return Err(SweepError::input(
                f,
                crate::model::short(v),
                format!(
                    "the sac would lie {} mm from the axis, more than {MAX_COORDINATE_RATIO:e} times the model's size (its largest radius, {} mm); binary STL keeps f32 coordinates (about 7 digits), which could not resolve its triangles there. Give a shift of at most {} mm",
                    crate::model::short(v.abs()),
                    crate::model::short(size),
                    crate::model::short((MAX_COORDINATE_RATIO - 1.0) * size)
                ),
            ));
        }
    }
    let mid = 0.5 * (p.radius_nondilated + p.radius_dilated);
    if p.wall_thickness_ilt > p.radius_dilated - MIN_LENGTH || 0.5 * p.wall_thickness_ilt > mid - MIN_LENGTH {
        return Err(SweepError::input(
            "wall_thickness_ILT",
            p.wall_thickness_ilt,
            format!(
                "must be less than radius_dilated ({}) and than twice the mid-ramp radius ({}) by at least {MIN_LENGTH} mm, so the lumen keeps a positive radius",
                p.radius_dilated, 2.0 * mid
            ),
        ));
    }
    let step = p.length / 10.0;
    // (name, z, index of the main section it copies its radius and shift from)
    let mut layout: Vec<(String, f64, usize)> = Vec::new();
    for i in 0..=10usize {
        if i == 10 {
            layout.push(("a10a".into(), 9.0 * step + step / 2.0, 9));
            layout.push(("a10b".into(), 9.0 * step + 3.0 * step / 4.0, 9));
        }
        layout.push((format!("a{i}"), i as f64 * step, i));
        if i == 0 {
            layout.push(("a0a".into(), step / 3.0, 0));
            layout.push(("a0b".into(), 2.0 * step / 3.0, 0));
        }
    }
    let stations = layout
        .into_iter()
        .map(|(name, z, i)| {
            let (r_wall, shift, ilt) = match i {
                4 | 6 => (mid, 0.5, 0.5 * p.wall_thickness_ilt),
                5 => (p.radius_dilated, 1.0, p.wall_thickness_ilt),
                _ => (p.radius_nondilated, 0.0, 0.0),
            };
            // The dilation's share of the sac's, which scales the ellipticity.
            let dilation = if p.radius_dilated > p.radius_nondilated {
                (r_wall - p.radius_nondilated) / (p.radius_dilated - p.radius_nondilated)
            } else {
                0.0
            };
            let q = 1.0 - (1.0 - shape.ellipticity) * dilation;
            let wall = if q < 1.0 {
                Shape::Ellipse { a: r_wall / q.sqrt(), b: r_wall * q.sqrt(), rotation: shape.ellipse_angle }
            } else {
                Shape::Circle { radius: r_wall }
            };
            let lumen = match shape.ilt_crescent {
                Some((angle, width)) if ilt > 0.0 => {
                    Shape::Crescent { base: Box::new(wall.clone()), depth: ilt, angle, width }
                }
                _ => offset(&wall, -ilt),
            };
            let intima = offset(&wall, p.wall_thickness_intima);
            let media = offset(&intima, p.wall_thickness_media);
            let adventitia = offset(&media, p.wall_thickness_adventitia);
            Station {
                name,
                s: z,
                center: DVec2::new(shift * p.x_shift, shift * p.y_shift),
                boundaries: vec![lumen, wall, intima, media, adventitia],
            }
        })
        .collect();
    let cl = Centerline::straight(DVec3::ZERO, DVec3::new(0.0, 0.0, p.length))
        .map_err(|e| SweepError::input("length", p.length, e.to_string()))?;
    Loft::new(cl, FrameMode::RotationMinimising, stations, interp)
}

/// One manual section, as the user gave it.
#[derive(Clone, Debug, PartialEq)]
pub struct SectionInput {
    pub name: String,
    pub origin: DVec3,
    pub normal: Option<DVec3>,
    pub center: DVec2,
    /// Layer boundaries from the lumen wall outwards.
    pub shapes: Vec<Shape>,
}

/// The layers a sections file gets when it does not name them, by number of radii.
pub fn default_layers(radii: usize) -> Vec<Region> {
    use Region::*;
    match radii {
        1 => vec![Lumen],
        2 => vec![Lumen, Wall],
        3 => vec![Lumen, Ilt, Wall],
        4 => vec![Lumen, Intima, Media, Adventitia],
        _ => vec![Lumen, Ilt, Intima, Media, Adventitia],
    }
}

/// Where manual sections lie: the centerline, each station's arc length on it, its section
/// frame (turned into its given plane) and that plane's tilt (`planes::tilt_to`).
pub struct StationPlanes {
    pub centerline: Centerline,
    pub s: Vec<f64>,
    pub frames: Vec<centerline::Frame>,
    pub tilts: Vec<DVec2>,
}

/// How far (as a fraction of its lumen's size) a station's origin may lie from a given
/// centerline: it is placed at the nearest point.
pub const ON_PATH: f64 = 0.05;

/// The centerline and section planes of manual sections: the spline through the origins (a
/// straight line for two), or the given `path` (a polyline's interpolating spline) cut to run
/// from the first origin to the last, each origin placed at its nearest point. A station's
/// section is perpendicular to the centerline (horizontal with `FrameMode::FixedZ`) unless it
/// gives a `normal`, whose plane it then lies in.
pub fn station_planes(
    input: &[SectionInput],
    path: Option<&[DVec3]>,
    frame: FrameMode,
) -> Result<StationPlanes, SweepError> {
    let origins: Vec<DVec3> = input.iter().map(|s| s.origin).collect();
    let through = |pts: &[DVec3], field: &str| {
        if pts.len() == 2 { Centerline::straight(pts[0], pts[1]) } else { Centerline::interpolate(pts) }
            .map_err(|e| SweepError::input(field, "", e.to_string()))
    };
    let (cl, s) = match path {
        None => {
            let cl = through(&origins, "stations.origin")?;
            let s = cl.knot_arc_lengths();
            (cl, s)
        }
        Some(path) => {
            let full = through(path, "centerline")?;
            let along = place_on(&full, input)?;
            let knots = full.knot_arc_lengths();
            let (a, b) = (along[0], along[along.len() - 1]);
            let gap = 1e-6 * full.length();
            let mut pts = vec![full.point(a)];
            pts.extend(knots.iter().zip(path).filter(|(k, _)| **k > a + gap && **k < b - gap).map(|(_, p)| *p));
            pts.push(full.point(b));
            let cl = through(&pts, "centerline")?;
            let mut s = place_on(&cl, input)?;
            let n = s.len();
            (s[0], s[n - 1]) = (0.0, cl.length());
            (cl, s)
        }
    };
    let base = cl.frames(&s, frame).map_err(SweepError::SectionFrames)?;
    let mut frames = Vec::with_capacity(base.len());
    let mut tilts = Vec::with_capacity(base.len());
    for (sec, f) in input.iter().zip(&base) {
        let w = match sec.normal {
            None => DVec2::ZERO,
            Some(nrm) => {
                let len = nrm.length();
                if !(len.is_finite() && len > 0.0) {
                    return Err(SweepError::input(
                        format!("{}.normal", sec.name),
                        format!("{:?}", nrm.to_array()),
                        "must be a non-zero vector",
                    ));
                }
                let w = crate::planes::tilt_to(f, nrm / len);
                if w != DVec2::ZERO && frame == FrameMode::FixedZ {
                    return Err(SweepError::input(
                        format!("{}.normal", sec.name),
                        format!("{:?}", nrm.to_array()),
                        "horizontal sections (\"frame\": \"z\") have normal z; remove \"normal\" or use \"frame\": \"tangent\"",
                    ));
                }
                w
            }
        };
        frames.push(crate::planes::tilted(f, w));
        tilts.push(w);
    }
    Ok(StationPlanes { centerline: cl, s, frames, tilts })
}

/// Each station's arc length on `cl`: the nearest point to its origin, which must lie within
/// `ON_PATH` of its lumen's size.
fn place_on(cl: &Centerline, input: &[SectionInput]) -> Result<Vec<f64>, SweepError> {
    input
        .iter()
        .map(|sec| {
            let (s, d) = cl.closest(sec.origin);
            let limit = ON_PATH * sec.shapes.first().map_or(f64::INFINITY, |b| b.size());
            if d <= limit {
                Ok(s)
            } else {
                Err(SweepError::input(
                    format!("{}.origin", sec.name),
                    format!("{:?}", sec.origin.to_array()),
                    format!("lies {d:.4} mm from the given centerline (allowed {limit:.4} mm, 5% of the lumen's size); put the origin on the centerline"),
                ))
            }
        })
        .collect()
}

/// Manual sections lofted in the order given, on the centerline through their origins; see
/// `sections_on`.
pub fn sections(
    input: &[SectionInput],
    layers: &[Region],
    frame: FrameMode,
    interp: Interp,
) -> Result<(Loft, LayerStack), SweepError> {
    sections_on(input, layers, frame, interp, None)
}

/// Manual sections lofted in the order given: each sits at its origin's arc length on the
/// centerline (`station_planes`: through the origins, or the given `path`), perpendicular to
/// it (or horizontal with `FrameMode::FixedZ`), or in the plane of its given normal.
pub fn sections_on(
    input: &[SectionInput],
    layers: &[Region],
    frame: FrameMode,
    interp: Interp,
    path: Option<&[DVec3]>,
) -> Result<(Loft, LayerStack), SweepError> {
    if input.len() < 2 {
        return Err(SweepError::input("stations", input.len(), "a loft needs at least 2 sections"));
    }
    let nb = input[0].shapes.len();
    if nb == 0 || nb > 5 {
        return Err(SweepError::input(
            format!("{}.radii", input[0].name),
            nb,
            "give 1 to 5 radii, from the lumen wall outwards",
        ));
    }
    if layers.len() != nb || layers[0] != Region::Lumen {
        return Err(SweepError::input(
            "layers",
            layers.iter().map(|r| r.name()).collect::<Vec<_>>().join(", "),
            format!("name one region per radius, starting with lumen ({nb} radii given)"),
        ));
    }
    for sec in input {
        if !sec.origin.is_finite() {
            return Err(SweepError::input(
                format!("{}.origin", sec.name),
                format!("{:?}", sec.origin.to_array()),
                "must be finite",
            ));
        }
    }
    let planes = station_planes(input, path, frame)?;
    let stations = input
        .iter()
        .zip(&planes.s)
        .map(|(sec, &s)| Station { name: sec.name.clone(), s, center: sec.center, boundaries: sec.shapes.clone() })
        .collect();
    let loft = Loft::new(planes.centerline, frame, stations, interp)?.with_tilts(planes.tilts)?;
    let stack = LayerStack::new((0..nb).collect(), layers.to_vec())?;
    Ok((loft, stack))
}

/// Patient data, already parsed: centerline points and (length, area) pairs.
#[derive(Clone, Debug, PartialEq)]
pub struct PatientInput {
    pub centerline: Vec<DVec3>,
    /// Least-squares smoothing with this many control points instead of interpolation.
    pub smoothing: Option<usize>,
    pub wall_area: Vec<(f64, f64)>,
    pub lumen_area: Vec<(f64, f64)>,
    pub frame: FrameMode,
    /// Wall thickness inside the measured outer wall; `None` models lumen and thrombus only
    /// (AneuPy's Lumen and ILT solids).
    pub wall_thickness: Option<f64>,
    /// An eccentric thrombus: (angle, angular width) in radians of the crescent it fills;
    /// `None` makes the lumen a circle concentric with the wall.
    pub ilt_crescent: Option<(f64, f64)>,
    /// What the profiles' length column is read against.
    pub profile_axis: ProfileAxis,
}

/// How a patient's area profiles are placed along the centerline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ProfileAxis {
    /// The length column, scaled so that its maximum is the centerline's length, is arc
    /// length: a station at every row, the radius sqrt(A / pi) interpolated between them by the
    /// loft (aneumesh's default).
    #[default]
    ArcLength,
    /// AneuPy's `Patient_specific.py`: a station at every centerline point, its radius
    /// sqrt(A / pi) at the row length equal to the z coordinate of its centre, the length
    /// column scaled so that its maximum is the centerline's length, rows sorted, linear between
    /// rows and extrapolated linearly beyond them (scipy's `interp1d(..., fill_value=
    /// "extrapolate")`).
    Z,
}

impl aneumesh_core::Named for ProfileAxis {
    const FIELD: &'static str = "profile_axis";
    const NAMES: &'static [(&'static str, Self)] = &[("arc-length", ProfileAxis::ArcLength), ("z", ProfileAxis::Z)];
}

/// The crescent depth whose thrombus has area `ilt_area` inside a wall circle of radius r:
/// the thrombus between r and r - d c(theta), with c the crescent profile of width w, has
/// area r d int(c) - d^2 / 2 int(c^2) = r d w / 2 - 3 w d^2 / 16, solved for the root below r
/// (which exists while the area is below 5 w r^2 / 16, the crescent that reaches the centre).
pub fn crescent_depth(r: f64, ilt_area: f64, width: f64) -> Option<f64> {
    let (a, b, c) = (3.0 * width / 16.0, -0.5 * r * width, ilt_area);
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    // The smaller root, in the cancellation-free form 2c / (-b + sqrt(disc)).
    let d = 2.0 * c / (-b + disc.sqrt());
    (d < r).then_some(d)
}

/// A radius profile mapped onto arc length.
struct Profile {
    s: Vec<f64>,
    r: Vec<f64>,
}

/// Maps a `length, area` table onto the centerline by normalised length (AneuPy's rule: the
/// length column is scaled so its maximum equals the centerline length), radius sqrt(A / pi).
/// Rows are sorted by length, as scipy's interp1d does for AneuPy, because AneuPy's own sample
/// files are not quite monotone; a row before the start is clipped at arc length 0.
fn profile(
    field: &str,
    rows: &[(f64, f64)],
    length: f64,
    tol: &Tolerances,
    warnings: &mut Vec<String>,
) -> Result<Profile, SweepError> {
    at_least_two_rows(field, rows)?;
    for (i, &(l, a)) in rows.iter().enumerate() {
        if !l.is_finite() {
            return Err(SweepError::input(format!("{field} row {}", i + 1), l, "length must be finite"));
        }
        if !(a.is_finite() && a > 0.0) {
            return Err(SweepError::input(
                format!("{field} row {}", i + 1),
                a,
                "area must be a positive number of mm^2",
            ));
        }
    }
    let mut sorted: Vec<(f64, f64)> = rows.to_vec();
    if sorted.windows(2).any(|w| w[1].0 < w[0].0) {
        warnings.push(format!(
            "{field}: length column is not increasing; rows were sorted by length (as AneuPy's interp1d does)"
        ));
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    // Equal lengths: average their areas (a table cannot have two values at one place).
    let mut merged: Vec<(f64, f64, usize)> = Vec::new();
    for (l, a) in sorted {
        match merged.last_mut() {
            Some(m) if m.0 == l => {
                m.1 += a;
                m.2 += 1;
            }
            _ => merged.push((l, a, 1)),
        }
    }
    if merged.len() != rows.len() {
        warnings.push(format!("{field}: rows with equal lengths were averaged"));
    }
    let max = merged.last().unwrap().0;
    if max.is_nan() || max <= 0.0 {
        return Err(SweepError::input(
            field,
            max,
            "the largest length must be positive (it is scaled to the centerline length)",
        ));
    }
    let mut s: Vec<f64> = merged.iter().map(|m| m.0 / max * length).collect();
    let mut r: Vec<f64> = merged.iter().map(|m| (m.1 / m.2 as f64 / std::f64::consts::PI).sqrt()).collect();
    if s[0] > tol.coverage * length {
        return Err(SweepError::input(
            field,
            merged[0].0,
            format!(
                "the profile starts at length {} (arc length {:.3} mm after scaling to the {:.3} mm centerline) and so does not cover the centerline; it must start at 0",
                merged[0].0, s[0], length
            ),
        ));
    }
    // Clip rows before arc length 0, interpolating linearly to 0.
    let first_inside = s.iter().position(|&x| x > 0.0).unwrap();
    if first_inside > 0 {
        let (s0, s1, r0, r1) = (s[first_inside - 1], s[first_inside], r[first_inside - 1], r[first_inside]);
        let r_at_0 = r0 + (r1 - r0) * (0.0 - s0) / (s1 - s0);
        s.drain(..first_inside);
        r.drain(..first_inside);
        s.insert(0, 0.0);
        r.insert(0, r_at_0);
    } else if s[0] > 0.0 {
        warnings.push(format!(
            "{field}: the profile starts at arc length {:.3} mm; its first area is held constant from 0 to there",
            s[0]
        ));
        s.insert(0, 0.0);
        r.insert(0, r[0]);
    }
    *s.last_mut().unwrap() = length;
    Ok(Profile { s, r })
}

/// Station arc lengths, and the (outer, lumen) radii at each.
type StationRadii = (Vec<f64>, Vec<(f64, f64)>);

/// Both rules need at least two rows to interpolate between.
fn at_least_two_rows(field: &str, rows: &[(f64, f64)]) -> Result<(), SweepError> {
    if rows.len() < 2 {
        return Err(SweepError::input(
            field,
            format!("{} rows", rows.len()),
            "an area profile needs at least 2 rows of `length, area`",
        ));
    }
    Ok(())
}

/// Stations at every profile row (the rows of both profiles, merged) and their (outer, lumen)
/// radii, the profiles interpolated by `interp` between their own rows.
fn arc_length_radii(
    p: &PatientInput,
    length: f64,
    interp: Interp,
    tol: &Tolerances,
    warnings: &mut Vec<String>,
) -> Result<StationRadii, SweepError> {
    let wall = profile("wall_area", &p.wall_area, length, tol, warnings)?;
    let lumen = profile("lumen_area", &p.lumen_area, length, tol, warnings)?;
    let mut s: Vec<f64> = wall.s.iter().chain(&lumen.s).copied().collect();
    s.sort_by(f64::total_cmp);
    s.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * length);
    let wall_f = Hermite::new(&wall.s, &wall.r, interp)?;
    let lumen_f = Hermite::new(&lumen.s, &lumen.r, interp)?;
    let radii = s.iter().map(|&si| (wall_f.eval(si), lumen_f.eval(si))).collect();
    Ok((s, radii))
}

/// AneuPy's rule ([`ProfileAxis::Z`]): a station at every centerline point, its radii read at
/// the z coordinate of its centre.
fn z_radii(p: &PatientInput, cl: &Centerline, warnings: &mut Vec<String>) -> Result<StationRadii, SweepError> {
    let length = cl.length();
    let wall = ZProfile::new("wall_area", &p.wall_area, length, warnings)?;
    let lumen = ZProfile::new("lumen_area", &p.lumen_area, length, warnings)?;
    let s = cl.knot_arc_lengths();
    let mut radii = Vec::with_capacity(s.len());
    for (i, &si) in s.iter().enumerate() {
        let z = cl.point(si).z;
        let (outer, inner) = (wall.radius(z), lumen.radius(z));
        for (field, r) in [("wall_area", outer), ("lumen_area", inner)] {
            if r.is_nan() || r <= 0.0 {
                return Err(SweepError::input(
                    field,
                    format!("{r:.4} mm"),
                    format!(
                        "at centerline point {} (z = {z:.3} mm) the radius read at that z is not positive (extrapolated beyond the rows, clamped at 0 as AneuPy does); extend the profile to cover the centerline's z range",
                        i + 1
                    ),
                ));
            }
        }
        radii.push((outer, inner));
    }
    Ok((s, radii))
}

/// One area profile as AneuPy reads it against z: rows sorted by length, the length column
/// scaled by the centerline's length over its largest value, the radius sqrt(A / pi) linear
/// between rows and beyond them, never below 0.
struct ZProfile {
    z: Vec<f64>,
    r: Vec<f64>,
}

impl ZProfile {
    fn new(field: &str, rows: &[(f64, f64)], length: f64, warnings: &mut Vec<String>) -> Result<ZProfile, SweepError> {
        at_least_two_rows(field, rows)?;
        for (i, &(l, a)) in rows.iter().enumerate() {
            if !(l.is_finite() && a.is_finite() && a >= 0.0) {
                return Err(SweepError::input(
                    format!("{field} row {}", i + 1),
                    format!("{l}, {a}"),
                    "length must be finite and area a number of mm^2, zero or more",
                ));
            }
        }
        let mut sorted = rows.to_vec();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        if sorted.windows(2).any(|w| w[1].0 == w[0].0) {
            warnings
                .push(format!("{field}: rows with equal lengths; the first of each is used between its neighbours"));
            sorted.dedup_by(|b, a| a.0 == b.0);
        }
        if sorted.len() < 2 {
            return Err(SweepError::input(
                field,
                "one distinct length",
                "an area profile needs at least 2 distinct lengths",
            ));
        }
        let max = sorted[sorted.len() - 1].0;
        if max.is_nan() || max <= 0.0 {
            return Err(SweepError::input(
                field,
                max,
                "the largest length must be positive (AneuPy scales the column by the centerline length over it)",
            ));
        }
        let scale = length / max;
        Ok(ZProfile {
            z: sorted.iter().map(|r| r.0 * scale).collect(),
            r: sorted.iter().map(|r| (r.1 / std::f64::consts::PI).sqrt()).collect(),
        })
    }

    /// The radius at `z`: linear between the rows, extrapolated linearly from the first two or
    /// the last two rows beyond them, and clamped at 0.
    fn radius(&self, z: f64) -> f64 {
        let n = self.z.len();
        let k = self.z.partition_point(|&x| x <= z).clamp(1, n - 1);
        let (z0, z1, r0, r1) = (self.z[k - 1], self.z[k], self.r[k - 1], self.r[k]);
        (r0 + (r1 - r0) * (z - z0) / (z1 - z0)).max(0.0)
    }
}

/// The station at profile row `i` (arc length `si`) from the wall's outer radius and the
/// lumen area's radius there: the lumen (clipped to the wall's inner radius, in which case the
/// flag is set; a crescent when the thrombus is eccentric), the wall's inner boundary when a
/// thickness is given, and the outer wall.
fn patient_station(p: &PatientInput, i: usize, si: f64, outer: f64, lumen: f64) -> Result<(Station, bool), SweepError> {
    let inner_wall = match p.wall_thickness {
        Some(t) => {
            if t >= outer {
                return Err(SweepError::input(
                    "wall_thickness",
                    t,
                    format!("must be less than the outer wall radius, which is {outer:.3} mm at arc length {si:.3} mm"),
                ));
            }
            outer - t
        }
        None => outer,
    };
    let clipped = lumen > inner_wall;
    let lum = if clipped { inner_wall } else { lumen };
    let lumen_shape = match p.ilt_crescent {
        Some((angle, width)) if lum < inner_wall => {
            let area = std::f64::consts::PI * (inner_wall * inner_wall - lum * lum);
            // Keep a fifth of the wall radius open at the crescent's centre, so the lumen
            // stays a well-shaped section.
            let depth = crescent_depth(inner_wall, area, width).filter(|&d| d <= 0.8 * inner_wall).ok_or_else(|| {
                SweepError::input(
                    "ilt_width",
                    width.to_degrees(),
                    format!(
                        "at arc length {si:.3} mm the thrombus area ({area:.3} mm^2 between the wall radius {inner_wall:.3} mm and the lumen area's radius {lum:.3} mm) does not fit in a crescent of this width leaving a fifth of the radius open; widen the crescent"
                    ),
                )
            })?;
            Shape::Crescent { base: Box::new(Shape::Circle { radius: inner_wall }), depth, angle, width }
        }
        _ => Shape::Circle { radius: lum },
    };
    let mut boundaries = vec![lumen_shape];
    if p.wall_thickness.is_some() {
        boundaries.push(Shape::Circle { radius: inner_wall });
    }
    boundaries.push(Shape::Circle { radius: outer });
    Ok((Station { name: format!("row {}", i + 1), s: si, center: DVec2::ZERO, boundaries }, clipped))
}

/// Patient mode: the measured outer wall (wall area) is the outermost boundary, an optional
/// wall of given thickness lies inside it, and the thrombus fills the space between the wall
/// and the measured lumen. Stations are the union of both profiles' rows.
pub fn patient(
    p: &PatientInput,
    interp: Interp,
    tol: &Tolerances,
    warnings: &mut Vec<String>,
) -> Result<(Loft, LayerStack), SweepError> {
    if p.centerline.len() < 2 {
        return Err(SweepError::input(
            "centerline",
            format!("{} points", p.centerline.len()),
            "a centerline needs at least 2 points",
        ));
    }
    let cl = match p.smoothing {
        Some(n) => Centerline::smoothing(&p.centerline, n),
        None if p.centerline.len() == 2 => Centerline::straight(p.centerline[0], p.centerline[1]),
        None => Centerline::interpolate(&p.centerline),
    }
    .map_err(|e| SweepError::input("centerline", "", e.to_string()))?;
    let length = cl.length();
    if let Some(t) = p.wall_thickness {
        positive("wall_thickness", t)?;
    }
    if p.ilt_crescent.is_some() {
        SacShape { ilt_crescent: p.ilt_crescent, ..SacShape::default() }.validate()?;
    }
    let (s, radii) = match p.profile_axis {
        ProfileAxis::ArcLength => arc_length_radii(p, length, interp, tol, warnings)?,
        ProfileAxis::Z => z_radii(p, &cl, warnings)?,
    };
    let mut clipped = Vec::new();
    let mut stations = Vec::with_capacity(s.len());
    for (i, (&si, &(outer, lumen))) in s.iter().zip(&radii).enumerate() {
        let (station, was_clipped) = patient_station(p, i, si, outer, lumen)?;
        if was_clipped {
            clipped.push(si);
        }
        stations.push(station);
    }
    if !clipped.is_empty() {
        warnings.push(format!(
            "lumen radius exceeds the wall's inner radius at {} stations (arc length {:.3} to {:.3} mm); the lumen was clipped to the wall there, so no thrombus exists at those stations",
            clipped.len(),
            clipped[0],
            clipped[clipped.len() - 1]
        ));
    }
    let loft = Loft::new(cl, p.frame, stations, interp)?;
    let stack = if p.wall_thickness.is_some() {
        LayerStack::known(vec![0, 1, 2], vec![Region::Lumen, Region::Ilt, Region::Wall])
    } else {
        LayerStack::known(vec![0, 1], vec![Region::Lumen, Region::Ilt])
    };
    Ok((loft, stack))
}

/// A vessel given by its centerline and the lumen radius at every centerline point (VMTK's
/// `MaximumInscribedSphereRadius`, already scaled), with an optional wall of constant thickness
/// outside the lumen.
#[derive(Clone, Debug, PartialEq)]
pub struct RadiusInput {
    pub centerline: Vec<DVec3>,
    /// Lumen radius at each centerline point, mm.
    pub radius: Vec<f64>,
    pub frame: FrameMode,
    /// A wall of this thickness outside the lumen; `None` models the lumen alone.
    pub wall_thickness: Option<f64>,
}

/// The loft of a [`RadiusInput`]: a station at every centerline point (the interpolating
/// spline passes through them), the lumen a circle of the point's radius, the wall one
/// thickness outside it.
pub fn centerline_radii(input: &RadiusInput, interp: Interp) -> Result<(Loft, LayerStack), SweepError> {
    let n = input.centerline.len();
    if n < 2 {
        return Err(SweepError::input("centerline", format!("{n} points"), "a centerline needs at least 2 points"));
    }
    if input.radius.len() != n {
        return Err(SweepError::input(
            "radius",
            format!("{} values", input.radius.len()),
            format!("give one radius per centerline point ({n})"),
        ));
    }
    if let Some((i, r)) = input.radius.iter().enumerate().find(|(_, r)| !(r.is_finite() && **r > 0.0)) {
        return Err(SweepError::input(
            format!("radius at point {}", i + 1),
            r,
            "each lumen radius must be a positive number of mm",
        ));
    }
    if let Some(t) = input.wall_thickness {
        positive("wall_thickness", t)?;
    }
    let cl = if n == 2 {
        Centerline::straight(input.centerline[0], input.centerline[1])
    } else {
        Centerline::interpolate(&input.centerline)
    }
    .map_err(|e| SweepError::input("centerline", "", e.to_string()))?;
    let stations = cl
        .knot_arc_lengths()
        .iter()
        .zip(&input.radius)
        .enumerate()
        .map(|(i, (&s, &r))| {
            let mut boundaries = vec![Shape::Circle { radius: r }];
            if let Some(t) = input.wall_thickness {
                boundaries.push(Shape::Circle { radius: r + t });
            }
            Station { name: format!("point {}", i + 1), s, center: DVec2::ZERO, boundaries }
        })
        .collect();
    let loft = Loft::new(cl, input.frame, stations, interp)?;
    let stack = match input.wall_thickness {
        Some(_) => LayerStack::known(vec![0, 1], vec![Region::Lumen, Region::Wall]),
        None => LayerStack::known(vec![0], vec![Region::Lumen]),
    };
    Ok((loft, stack))
}
