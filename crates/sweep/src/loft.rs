//! The loft: stations placed along a centerline and their parameters interpolated in arc
//! length.
//!
//! How nesting is kept. Interpolating every boundary's radius on its own lets nested layers
//! cross between stations (the lumen and the wall of AneuPy's default case do, next to where
//! the thrombus starts, because their slopes differ there). So the loft interpolates the
//! *outermost* boundary's size and then each layer's *thickness*, inwards; a boundary is the
//! outer size minus the thicknesses outside it. Thickness interpolants are shape preserving,
//! so a thickness that is non-negative at the stations is non-negative everywhere and exactly
//! zero between stations where it is zero: layers never cross, a thrombus exists only where it
//! was given, and every station is still reproduced exactly. The outer wall, which carries the
//! measured shape (D_max, the patient's wall area), inherits PCHIP's guarantees directly; a
//! constant-thickness layer is an exact offset of it.
//!
//! Non-circular sections. Every shape is a radial function of the section angle (see
//! `section`), so the same construction runs per angle: at angle theta the outer radius and
//! each thickness are interpolated across the stations' values at theta. A circular loft needs
//! one angle; any other is evaluated on the fixed angles of the sampling grid through an
//! `AngleTable`, one interpolant per angle and boundary, built once per model.

use crate::error::SweepError;
use crate::interp::{Hermite, Interp, InterpError};
use crate::planes::{self, Tilts};
use crate::section::Station;
use centerline::{Centerline, Frame, FrameMode};
use glam::{DVec2, DVec3};

/// The most centerline points one flow extension may add (`Loft::extend`).
pub const MAX_EXTENSION_POINTS: usize = 100_000;

/// The smallest length a model may have where a positive one is required (a radius, the
/// centerline's length, a layer's thickness where it is given), mm. Below a micrometre the
/// surfaces' triangles round to zero area in the f32 STL and their volumes to zero: a value
/// this small is a units error, not a vessel.
pub const MIN_LENGTH: f64 = 1e-3;

/// The largest length or radius a model may have, mm: 10 m. A vessel of a kilometre is an
/// input error (metres given as millimetres, a digit too many), and lengths above this only
/// serve to exhaust memory or overflow coordinates.
pub const MAX_LENGTH: f64 = 1e4;

/// How far from the origin a model may lie, in multiples of its size (its largest outer
/// radius). Binary STL stores f32 coordinates, which keep about 7 significant digits: at 1e5
/// sizes from the origin the f32 spacing is about 1/100 of the size, so a triangle of the
/// mesh's edge length is still resolved; beyond it the STL collapses (and far beyond, the
/// coordinates overflow).
pub const MAX_COORDINATE_RATIO: f64 = 1e5;

/// The stations on their centerline and the interpolants built from them. The fields are
/// private because the interpolants are derived from the stations: a loft is made by
/// `Loft::new` (or `extend`) and read through the accessors named as its fields.
#[derive(Clone, Debug)]
pub struct Loft {
    centerline: Centerline,
    frame_mode: FrameMode,
    interp: Interp,
    stations: Vec<Station>,
    center_u: Hermite,
    center_v: Hermite,
    /// Whether every station's every boundary is a circle, so one angle describes the loft.
    round: bool,
    /// Radius of the outermost boundary at angle 0 (at every angle when round).
    outer: Hermite,
    /// `thickness[j]` is the gap between boundary j and boundary j + 1, at angle 0.
    thickness: Vec<Hermite>,
    /// Arc lengths where the vessel proper starts and ends when flow extensions were added
    /// (see `extend`); surfaces before and after are tagged as extensions.
    vessel: Option<(f64, f64)>,
    /// Section planes given at the stations (see `planes`); `None` when every section is
    /// perpendicular to the centerline (or horizontal).
    tilts: Option<Tilts>,
}

impl Loft {
    /// Validates the stations and builds the interpolants. Stations must be in increasing arc
    /// length, the first at 0 and the last at the centerline's length (within 1e-9 of it).
    pub fn new(
        centerline: Centerline,
        frame_mode: FrameMode,
        stations: Vec<Station>,
        interp: Interp,
    ) -> Result<Loft, SweepError> {
        if stations.len() < 2 {
            return Err(SweepError::input(
                "stations",
                stations.len(),
                "a loft needs at least 2 stations; add sections",
            ));
        }
        let length = centerline.length();
        if !(MIN_LENGTH..=MAX_LENGTH).contains(&length) {
            return Err(SweepError::input(
                "centerline",
                format!("{} mm long", crate::model::short(length)),
                format!("the vessel must be between {MIN_LENGTH} and {MAX_LENGTH} mm long"),
            ));
        }
        let nb = stations[0].boundaries.len();
        if nb == 0 {
            return Err(SweepError::input(
                format!("{}.radii", stations[0].name),
                "[]",
                "each station needs at least one radius (the lumen)",
            ));
        }
        for (i, st) in stations.iter().enumerate() {
            if !st.s.is_finite() || st.s < -1e-9 * length || st.s > length * (1.0 + 1e-9) {
                return Err(SweepError::input(
                    format!("{}.arc_length", st.name),
                    st.s,
                    format!("must lie on the centerline, in [0, {length}] mm"),
                ));
            }
            if i > 0 && st.s <= stations[i - 1].s {
                return Err(SweepError::input(
                    format!("{}.arc_length", st.name),
                    st.s,
                    format!(
                        "stations must be in increasing arc length; the previous station {} is at {} mm",
                        stations[i - 1].name,
                        stations[i - 1].s
                    ),
                ));
            }
            if !st.center.is_finite() {
                return Err(SweepError::input(
                    format!("{}.center", st.name),
                    format!("[{}, {}]", st.center.x, st.center.y),
                    "the section centre must be finite",
                ));
            }
            if st.boundaries.len() != nb {
                return Err(SweepError::input(
                    format!("{}.radii", st.name),
                    st.boundaries.len(),
                    format!("every station needs the same number of layer boundaries ({nb}, as the first)"),
                ));
            }
            check_nesting(st)?;
        }
        check_reach(&centerline, &stations)?;
        let s: Vec<f64> = stations.iter().map(|st| st.s).collect();
        let series = |f: &dyn Fn(&Station) -> f64| -> Vec<f64> { stations.iter().map(f).collect() };
        let center_u = Hermite::new(&s, &series(&|st| st.center.x), interp)?;
        let center_v = Hermite::new(&s, &series(&|st| st.center.y), interp)?;
        let round = stations.iter().all(|st| st.boundaries.iter().all(|b| b.is_circle()));
        let (outer, thickness) = interpolants_at(&stations, interp, 0.0)?;
        Ok(Loft {
            centerline,
            frame_mode,
            interp,
            stations,
            center_u,
            center_v,
            round,
            outer,
            thickness,
            vessel: None,
            tilts: None,
        })
    }

    /// Adds straight flow extensions (as CFD users add to let the inflow develop) of
    /// `inlet` and `outlet` times the lumen diameter at that end. Each continues the
    /// centerline along its end tangent, so the joint is tangent-continuous, and repeats the
    /// end section, so the profile stays exactly constant along it (the shape-preserving
    /// interpolant keeps equal neighbouring stations equal). The centerline is re-interpolated
    /// through the extension points and the original input points, which changes the vessel's
    /// centerline only by the interpolation error near the joints; the stations keep their
    /// relative places along the vessel. Surfaces on the extensions get their own face tags.
    pub fn extend(&self, inlet: f64, outlet: f64) -> Result<Loft, SweepError> {
        for (field, v) in [("extend_inlet", inlet), ("extend_outlet", outlet)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SweepError::input(field, v, "give the extension length in lumen diameters, zero or more"));
            }
        }
        let cl = &self.centerline;
        let l = cl.length();
        let first = &self.stations[0];
        let last = self.stations.last().unwrap();
        let e_in = inlet * 2.0 * first.boundaries[0].size();
        let e_out = outlet * 2.0 * last.boundaries[0].size();
        for (field, v, e) in [("extend_inlet", inlet, e_in), ("extend_outlet", outlet, e_out)] {
            if e + l > MAX_LENGTH {
                return Err(SweepError::input(
                    field,
                    crate::model::short(v),
                    format!(
                        "an extension of {} mm makes the vessel {} mm long, more than the limit of {MAX_LENGTH} mm; give a shorter extension",
                        crate::model::count(e),
                        crate::model::count(e + l)
                    ),
                ));
            }
        }
        let knots = cl.knot_arc_lengths();
        let pts: Vec<glam::DVec3> = knots.iter().map(|&s| cl.point(s)).collect();
        let (t0, t1) = (cl.tangent(0.0), cl.tangent(l));
        // Extension points about one vessel step apart, so the spline stays straight there.
        let step = l / (knots.len().max(2) - 1) as f64;
        // Counted in f64 first: an absurd length would otherwise ask for more points than fit.
        for (field, v, e) in [("extend_inlet", inlet, e_in), ("extend_outlet", outlet, e_out)] {
            let points = (e / step).ceil();
            if points.is_nan() || points > MAX_EXTENSION_POINTS as f64 {
                return Err(SweepError::input(
                    field,
                    crate::model::short(v),
                    format!(
                        "an extension of {} mm needs {} centerline points at the vessel's point spacing ({step} mm), more than the limit of {MAX_EXTENSION_POINTS}; give a shorter extension",
                        crate::model::count(e),
                        crate::model::count(points)
                    ),
                ));
            }
        }
        let m_in = if e_in > 0.0 { (e_in / step).ceil().max(2.0) as usize } else { 0 };
        let m_out = if e_out > 0.0 { (e_out / step).ceil().max(2.0) as usize } else { 0 };
        let mut all = Vec::new();
        for i in (1..=m_in).rev() {
            all.push(pts[0] - t0 * (e_in * i as f64 / m_in as f64));
        }
        all.extend_from_slice(&pts);
        for i in 1..=m_out {
            all.push(pts[pts.len() - 1] + t1 * (e_out * i as f64 / m_out as f64));
        }
        let new_cl = if cl.is_straight() {
            Centerline::straight(all[0], all[all.len() - 1])
        } else {
            Centerline::interpolate(&all)
        }
        .map_err(SweepError::ExtendedCenterline)?;
        let (s0, s1) = if cl.is_straight() {
            (e_in, e_in + l)
        } else {
            let k = new_cl.knot_arc_lengths();
            (k[m_in], k[m_in + pts.len() - 1])
        };
        let scale = (s1 - s0) / l;
        let mut stations = Vec::with_capacity(self.stations.len() + 2);
        if e_in > 0.0 {
            stations.push(Station { name: "inlet extension".into(), s: 0.0, ..first.clone() });
        }
        for st in &self.stations {
            stations.push(Station { s: s0 + st.s * scale, ..st.clone() });
        }
        if e_out > 0.0 {
            stations.push(Station { name: "outlet extension".into(), s: new_cl.length(), ..last.clone() });
        }
        let mut loft = Loft::new(new_cl, self.frame_mode, stations, self.interp)?;
        loft.vessel = Some((s0, s1));
        if let Some(t) = &self.tilts {
            // The end sections are repeated along the extensions, planes included.
            let at = t.at_stations();
            let mut all = Vec::with_capacity(at.len() + 2);
            if e_in > 0.0 {
                all.push(at[0]);
            }
            all.extend_from_slice(at);
            if e_out > 0.0 {
                all.push(at[at.len() - 1]);
            }
            loft = loft.with_tilts(all)?;
        }
        Ok(loft)
    }

    /// The same loft with each station's section in a plane of its own: `at[i]` is station i's
    /// tilt from the perpendicular plane (`planes::tilt_to`). Only sections perpendicular to
    /// the centerline can be tilted.
    pub fn with_tilts(mut self, at: Vec<DVec2>) -> Result<Loft, SweepError> {
        let s: Vec<f64> = self.stations.iter().map(|st| st.s).collect();
        let names: Vec<&str> = self.stations.iter().map(|st| st.name.as_str()).collect();
        let tilts = Tilts::new(&s, &names, at, self.interp)?;
        if tilts.is_some() && self.frame_mode != FrameMode::RotationMinimising {
            return Err(SweepError::input(
                "normal",
                "z",
                "horizontal sections cannot also lie in given planes; use \"frame\": \"tangent\" with the normals",
            ));
        }
        self.tilts = tilts;
        Ok(self)
    }

    /// The section planes' tilts, when they are given.
    pub fn tilts(&self) -> Option<&Tilts> {
        self.tilts.as_ref()
    }

    /// The section frames at arc lengths `s`: the centerline's frames (`frame_mode`), turned
    /// into the given section planes when there are any. Every stage that places a section
    /// point uses these, so surfaces, volumes and meshes see the same planes.
    pub fn frames(&self, s: &[f64]) -> Result<Vec<Frame>, centerline::CenterlineError> {
        let base = self.centerline.frames(s, self.frame_mode)?;
        Ok(match &self.tilts {
            None => base,
            Some(t) => base.iter().zip(s).map(|(f, &si)| planes::tilted(f, t.at(si))).collect(),
        })
    }

    /// The centerline the stations lie on.
    pub fn centerline(&self) -> &Centerline {
        &self.centerline
    }

    /// How sections are oriented: perpendicular to the centerline or horizontal.
    pub fn frame_mode(&self) -> FrameMode {
        self.frame_mode
    }

    /// The interpolant kind of every profile.
    pub fn interp(&self) -> Interp {
        self.interp
    }

    /// The stations, in increasing arc length, as `Loft::new` checked them.
    pub fn stations(&self) -> &[Station] {
        &self.stations
    }

    /// Arc lengths where the vessel proper starts and ends when flow extensions were added
    /// (see `extend`); surfaces before and after are tagged as extensions.
    pub fn vessel(&self) -> Option<(f64, f64)> {
        self.vessel
    }

    pub fn length(&self) -> f64 {
        self.centerline.length()
    }

    pub fn boundary_count(&self) -> usize {
        self.thickness.len() + 1
    }

    /// Section centre offset at arc length s.
    pub fn center(&self, s: f64) -> DVec2 {
        DVec2::new(self.center_u.eval(s), self.center_v.eval(s))
    }

    /// Whether every section is a circle (one angle describes the loft).
    pub fn is_round(&self) -> bool {
        self.round
    }

    /// Radii of all boundaries at s, from the lumen outwards, at angle 0 (at every angle for
    /// a round loft; `table` for other angles).
    pub fn radii(&self, s: f64) -> Vec<f64> {
        stack_radii(&self.outer, &self.thickness, s)
    }

    pub fn radius(&self, s: f64, b: usize) -> f64 {
        self.radii(s)[b]
    }

    /// The loft's interpolants on the angles 2 pi j / n (one angle when round; `n` = 0 is taken
    /// as 1).
    pub fn table(&self, n: usize) -> AngleTable {
        let n = n.max(1);
        if self.round {
            return AngleTable { n, entries: vec![(self.outer.clone(), self.thickness.clone())] };
        }
        // The stations passed `Loft::new` (they are private, so they cannot have changed since),
        // which checks their arc lengths and, on its rays, that every radius is finite; the
        // shapes' radial functions are finite at every angle then.
        let entries = (0..n)
            .map(|j| {
                interpolants_at(&self.stations, self.interp, std::f64::consts::TAU * j as f64 / n as f64)
                    .expect("the stations were checked by Loft::new")
            })
            .collect();
        AngleTable { n, entries }
    }

    /// Maps section-plane coordinates to space with the frame at s.
    pub fn to_space(frame: &Frame, p: DVec2) -> DVec3 {
        frame.origin + p.x * frame.normal + p.y * frame.binormal
    }

    /// Bound on |second derivative| of any boundary radius on station interval i, at any of
    /// the table's angles: how curved the profile is there, which sets the ring spacing a
    /// chordal tolerance needs.
    pub fn profile_curvature_on(&self, table: &AngleTable, i: usize) -> f64 {
        table
            .entries
            .iter()
            .map(|(outer, thickness)| {
                thickness.iter().map(|t| t.abs_second_derivative_on(i)).sum::<f64>() + outer.abs_second_derivative_on(i)
            })
            .fold(0.0, f64::max)
    }

    /// Where the C2 option's thickness had to be clamped to zero: per layer, the first arc
    /// length found, on `samples` steps along and (for a non-round loft) 32 angles around.
    pub fn clamped_thickness(&self, samples: usize) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        // PCHIP keeps every interval within its end values, so a thickness that is not negative
        // at the stations never is between them: nothing to look for.
        if self.interp == Interp::Pchip {
            return out;
        }
        let l = self.length();
        let table = self.table(if self.round { 1 } else { 32 });
        for j in 0..self.thickness.len() {
            let hit = (0..=samples).find(|&k| {
                let s = l * k as f64 / samples as f64;
                table.entries.iter().any(|(_, t)| t[j].eval(s) < 0.0)
            });
            if let Some(k) = hit {
                out.push((j, l * k as f64 / samples as f64));
            }
        }
        out
    }

    /// The interpolants in B-spline form (C1, double interior knots): the outer size, the
    /// thicknesses inwards, and the centre offsets. With the sections' rational circles this is
    /// the NURBS description of the sweep (of a round loft; a non-round one's are at angle 0).
    pub fn profile_hermites(&self) -> Vec<(&'static str, &Hermite)> {
        let mut v: Vec<(&'static str, &Hermite)> =
            vec![("center_u", &self.center_u), ("center_v", &self.center_v), ("outer", &self.outer)];
        for t in &self.thickness {
            v.push(("thickness", t));
        }
        v
    }
}

/// The outer radius and thickness interpolants of the stations' shapes at angle theta.
fn interpolants_at(stations: &[Station], interp: Interp, theta: f64) -> Result<(Hermite, Vec<Hermite>), InterpError> {
    let nb = stations[0].boundaries.len();
    let s: Vec<f64> = stations.iter().map(|st| st.s).collect();
    let r: Vec<Vec<f64>> =
        stations.iter().map(|st| st.boundaries.iter().map(|b| b.radius_at(theta)).collect()).collect();
    let outer = Hermite::new(&s, &r.iter().map(|ri| ri[nb - 1]).collect::<Vec<_>>(), interp)?;
    let thickness = (0..nb - 1)
        .map(|j| Hermite::new(&s, &r.iter().map(|ri| ri[j + 1] - ri[j]).collect::<Vec<_>>(), interp))
        .collect::<Result<_, _>>()?;
    Ok((outer, thickness))
}

/// Boundary radii from the outer radius inwards. The C2 option may ring below zero next to a
/// zero-thickness run; a negative thickness would make layers cross, so it is clamped to zero
/// (and reported by `Loft::clamped_thickness`).
fn stack_radii(outer: &Hermite, thickness: &[Hermite], s: f64) -> Vec<f64> {
    let nb = thickness.len() + 1;
    let mut r = vec![0.0; nb];
    r[nb - 1] = outer.eval(s);
    for j in (0..nb - 1).rev() {
        r[j] = r[j + 1] - thickness[j].eval(s).max(0.0);
    }
    r
}

/// Angles at which station shapes are checked for a positive radius and nesting: fine enough
/// to see a contour's every point between two samples at the sizes of vessels.
const CHECK_ANGLES: usize = 1440;

/// Every boundary of a station must have a positive radius and enclose the one inside it, at
/// every angle (checked on `CHECK_ANGLES` rays and, for contours, at their points).
/// Refuses a model whose coordinates reach beyond `MAX_COORDINATE_RATIO` times its size (the
/// largest outer radius): a section centre or a centerline point too far from the origin for
/// the f32 STL to resolve the model's triangles there.
fn check_reach(centerline: &Centerline, stations: &[Station]) -> Result<(), SweepError> {
    let size = stations.iter().map(|st| st.boundaries[st.boundaries.len() - 1].radius_range().1).fold(0.0, f64::max);
    let limit = MAX_COORDINATE_RATIO * size;
    let rule = |reach: f64| {
        format!(
            "the model would reach {} mm from the origin, more than {MAX_COORDINATE_RATIO:e} times its size (its largest radius, {} mm: {} mm); binary STL keeps f32 coordinates (about 7 digits), which could not resolve its triangles there. Move the model towards the origin",
            crate::model::count(reach),
            crate::model::short(size),
            crate::model::count(limit)
        )
    };
    let far = |p: DVec3| p.abs().max_element();
    let cl_reach = centerline.knot_arc_lengths().iter().map(|&s| far(centerline.point(s))).fold(0.0, f64::max);
    if cl_reach + size > limit {
        return Err(SweepError::input("centerline", "", rule(cl_reach + size)));
    }
    for st in stations {
        let reach = cl_reach + st.center.abs().max_element() + size;
        if reach > limit {
            return Err(SweepError::input(
                format!("{}.center", st.name),
                format!("[{}, {}]", crate::model::short(st.center.x), crate::model::short(st.center.y)),
                rule(reach),
            ));
        }
    }
    Ok(())
}

fn check_nesting(st: &Station) -> Result<(), SweepError> {
    for (b, shape) in st.boundaries.iter().enumerate() {
        if let Some(why) = shape.defect() {
            return Err(SweepError::input(format!("{}.radii[{b}]", st.name), "", why));
        }
    }
    let mut angles: Vec<f64> =
        (0..CHECK_ANGLES).map(|j| std::f64::consts::TAU * j as f64 / CHECK_ANGLES as f64).collect();
    if st.boundaries.iter().all(|b| b.is_circle()) {
        angles.truncate(1);
    }
    for b in &st.boundaries {
        if let crate::section::Shape::Contour { angles: a, .. } = b {
            angles.extend_from_slice(a);
        }
    }
    for &theta in &angles {
        let mut prev = 0.0;
        for (b, shape) in st.boundaries.iter().enumerate() {
            let r = shape.radius_at(theta);
            let at = if shape.is_circle() { String::new() } else { format!(" at angle {:.2} deg", theta.to_degrees()) };
            if !r.is_finite() || r <= 0.0 {
                return Err(SweepError::input(
                    format!("{}.radii[{b}]", st.name),
                    r,
                    format!("the radius{at} must be a positive number of millimetres"),
                ));
            }
            if r < prev {
                return Err(SweepError::input(
                    format!("{}.radii[{b}]", st.name),
                    r,
                    format!("the radius{at} must be at least the radius inside it ({prev}); boundaries are listed from the lumen outwards and each must enclose the one before"),
                ));
            }
            if r > MAX_LENGTH || (b == 0 && r < MIN_LENGTH) {
                return Err(SweepError::input(
                    format!("{}.radii[{b}]", st.name),
                    crate::model::short(r),
                    format!("the radius{at} must be between {MIN_LENGTH} and {MAX_LENGTH} mm"),
                ));
            }
            prev = r;
        }
    }
    Ok(())
}

/// The loft's interpolants on fixed angles: what the sampler and the volume mesher evaluate.
/// A round loft has one entry, used for every angle.
#[derive(Clone, Debug)]
pub struct AngleTable {
    n: usize,
    entries: Vec<(Hermite, Vec<Hermite>)>,
}

impl AngleTable {
    /// The number of angles, 2 pi j / n.
    pub fn angles(&self) -> usize {
        self.n
    }

    /// Radii of all boundaries at arc length s and angle index j.
    pub fn radii(&self, s: f64, j: usize) -> Vec<f64> {
        let (outer, thickness) = &self.entries[if self.entries.len() == 1 { 0 } else { j % self.n }];
        stack_radii(outer, thickness, s)
    }

    /// Whether every angle has the same radii.
    pub fn is_round(&self) -> bool {
        self.entries.len() == 1
    }

    /// Radii of all boundaries at s on every `step`-th angle (`step` = 0 is taken as 1), into
    /// `out` at
    /// `(j / step) * nb + b`. The knot interval is found once for all angles (every entry has
    /// the stations' knots), which is what makes a non-circular loft cost about what a round
    /// one does per vertex.
    pub fn ring(&self, s: f64, step: usize, out: &mut Vec<f64>) {
        let step = step.max(1);
        let nb = self.entries[0].1.len() + 1;
        let count = self.n.div_ceil(step);
        out.clear();
        out.resize(count * nb, 0.0);
        let i = self.entries[0].0.locate(s);
        for a in 0..count {
            let (outer, thickness) = &self.entries[if self.entries.len() == 1 { 0 } else { a * step }];
            let r = &mut out[a * nb..(a + 1) * nb];
            r[nb - 1] = outer.eval_on(i, s);
            for b in (0..nb - 1).rev() {
                r[b] = r[b + 1] - thickness[b].eval_on(i, s).max(0.0);
            }
        }
    }

    /// Radius of the outermost boundary at s on every `step`-th angle (the fold check's; `step`
    /// = 0 is taken as 1).
    pub fn outer_ring(&self, s: f64, step: usize, out: &mut Vec<f64>) {
        let step = step.max(1);
        let count = self.n.div_ceil(step);
        out.clear();
        let i = self.entries[0].0.locate(s);
        out.extend(
            (0..count).map(|a| self.entries[if self.entries.len() == 1 { 0 } else { a * step }].0.eval_on(i, s)),
        );
    }
}
