//! Sampling the loft straight into triangles, and assembling closed region surfaces.
//!
//! Every selected layer boundary is sampled on one (arc length, angle) grid: ring k at arc
//! length `rings[k]`, angle j at `2 pi j / segments`. So nested boundaries have their vertices on
//! the same rays, the tube quads of neighbouring layers line up, and an interface is literally
//! the same triangles in both regions it separates. Where a layer's thickness at a ring is zero
//! (a thrombus that ends, a layer the user switched off) its inner and outer ring are the same
//! vertices, so the layer pinches to a knife edge there instead of a zero-volume sliver.
//!
//! The grid contains every station's arc length, so the mesh passes exactly through every given
//! section, not only the loft.

use crate::caps::{triangulate_cap, CapInput};
use crate::error::SweepError;
use crate::loft::{AngleTable, Loft};
use aneumesh_core::{FaceTag, Region, Tolerances, TriMesh};
use centerline::{Frame, FrameMode};
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// How finely to sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    /// Target edge length along and around the vessel, mm.
    pub edge_length: f64,
    /// Segments around, overriding what the edge length and chordal tolerance ask for.
    pub segments: Option<usize>,
    /// Largest distance between a chord and the true surface, mm (around and along).
    pub chord_tol: Option<f64>,
    /// The floor on the segments around at the default 1 mm edge length, unless `segments` is
    /// given: 112 keeps the volume of an inscribed polygon within 0.053% of the circle's
    /// ((2 pi / n)^2 / 6), leaving room for the error along inside the 0.1% users expect of a
    /// default mesh, whatever the size. The floor scales as `min_segments / edge_length` (mm),
    /// between [`MIN_SEGMENTS_AROUND`] and `min_segments`, so the polygon's volume error
    /// grows with the square of the edge length, as the chordal error does, and a coarser edge
    /// length makes a coarser grid (`chord_tol` still asks for more where it is given).
    pub min_segments: usize,
    /// Without an explicit chordal tolerance, the profile chord deviation allowed along the
    /// vessel is this fraction of the edge length.
    pub along_tol_factor: f64,
    /// When set, rings are at most this many times the smallest spacing around the lumen
    /// apart. A volume mesh extrudes the cross-section from ring to ring, and a prism much
    /// taller than its base splits into flat tetrahedra; 3 keeps their dihedral angles well
    /// above 10 degrees.
    pub max_aspect: Option<f64>,
    /// A thrombus thinner than this at a grid vertex is treated as absent there (its surfaces
    /// merge onto the lumen wall, moving the wall's inner surface in by at most this much). 0 keeps every thrombus that has
    /// any thickness; a small positive value trims the tangential knife edge where a thrombus
    /// ends, whose elements are otherwise thin wedges.
    pub ilt_cutoff: f64,
}

impl Default for Resolution {
    fn default() -> Self {
        Resolution {
            edge_length: 1.0,
            segments: None,
            chord_tol: None,
            min_segments: 112,
            along_tol_factor: 0.01,
            max_aspect: None,
            ilt_cutoff: 0.0,
        }
    }
}

/// The fewest segments around the edge length's floor goes down to (an inscribed 16-gon has
/// 2.6% less area than its circle, which the report then warns about).
pub const MIN_SEGMENTS_AROUND: usize = 16;

/// The most segments around a grid may have (given or computed).
pub const MAX_SEGMENTS: usize = 100_000;

/// The most vertices a model may have: the grid's (rings times segments times boundaries) plus
/// an estimate of its caps' interior points. Vertex ids are `u32`, and a model this size is
/// already about 10 GB in memory with its triangles; `build_model` estimates the size from the
/// resolution before it allocates anything and refuses a larger one, naming the field that
/// asks for it.
pub const MAX_VERTICES: usize = 100_000_000;

impl Resolution {
    /// Checks every field on its own: positive lengths, counts in range.
    pub fn validate(&self) -> Result<(), SweepError> {
        if !(self.edge_length.is_finite() && self.edge_length > 0.0) {
            return Err(SweepError::input("edge_length", self.edge_length, "must be a positive length in mm"));
        }
        if let Some(n) = self.segments {
            if !(3..=MAX_SEGMENTS).contains(&n) {
                return Err(SweepError::input("segments", n, "must be between 3 and 100000"));
            }
        }
        if let Some(t) = self.chord_tol {
            if !(t.is_finite() && t > 0.0) {
                return Err(SweepError::input("chord_tol", t, "must be a positive length in mm"));
            }
        }
        if self.min_segments > MAX_SEGMENTS {
            return Err(SweepError::input("min_segments", self.min_segments, "must be at most 100000"));
        }
        if !(self.along_tol_factor.is_finite() && self.along_tol_factor > 0.0) {
            return Err(SweepError::input(
                "along_tol_factor",
                self.along_tol_factor,
                "must be a positive fraction of the edge length",
            ));
        }
        if let Some(a) = self.max_aspect {
            if !(a.is_finite() && a > 0.0) {
                return Err(SweepError::input("max_aspect", a, "must be a positive ratio of ring spacings"));
            }
        }
        if !(self.ilt_cutoff.is_finite() && self.ilt_cutoff >= 0.0) {
            return Err(SweepError::input("ilt_cutoff", self.ilt_cutoff, "must be zero or a positive thickness in mm"));
        }
        Ok(())
    }
}

/// Which loft boundaries become surfaces, and the region between each pair.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerStack {
    boundaries: Vec<usize>,
    regions: Vec<Region>,
}

impl LayerStack {
    /// A stack of `regions[j]` inside selected boundary `boundaries[j]`: checked to have one
    /// region per boundary (at least one), the lumen first and every region once, increasing
    /// indices and a layer order that is a vessel wall. Whether the indices exist in a loft is
    /// checked against the loft by `validate` (and `build_model`).
    pub fn new(boundaries: Vec<usize>, regions: Vec<Region>) -> Result<LayerStack, SweepError> {
        let stack = LayerStack { boundaries, regions };
        stack.check_own()?;
        Ok(stack)
    }

    /// A stack known to be valid (the crate's own fixed stacks).
    pub(crate) fn known(boundaries: Vec<usize>, regions: Vec<Region>) -> LayerStack {
        LayerStack { boundaries, regions }
    }

    /// Indices into the loft's boundaries, increasing.
    pub fn boundaries(&self) -> &[usize] {
        &self.boundaries
    }

    /// `regions[0]` is inside `boundaries[0]` (the lumen); `regions[j]` lies between
    /// `boundaries[j - 1]` and `boundaries[j]`.
    pub fn regions(&self) -> &[Region] {
        &self.regions
    }

    /// Checks the stack against the loft it selects from: what `new` checks, and boundary
    /// indices inside the loft.
    pub fn validate(&self, loft: &Loft) -> Result<(), SweepError> {
        self.check_own()?;
        let lb = loft.boundary_count();
        if let Some(&b) = self.boundaries.iter().find(|&&b| b >= lb) {
            return Err(SweepError::input(
                "stack.boundaries",
                format!("{:?}", self.boundaries),
                format!("boundary {b} does not exist; the loft has {lb} boundaries (0 to {})", lb - 1),
            ));
        }
        Ok(())
    }

    fn check_own(&self) -> Result<(), SweepError> {
        let names = || self.regions.iter().map(|r| r.name()).collect::<Vec<_>>().join(", ");
        if self.boundaries.is_empty() || self.regions.len() != self.boundaries.len() {
            return Err(SweepError::input(
                "layers",
                names(),
                format!(
                    "a layer stack needs one region per selected boundary, at least one ({} regions for {} boundaries)",
                    self.regions.len(),
                    self.boundaries.len()
                ),
            ));
        }
        if self.regions[0] != Region::Lumen {
            return Err(SweepError::input("layers", names(), "the first region must be the lumen"));
        }
        if let Some(i) = (1..self.regions.len()).find(|&i| self.regions[..i].contains(&self.regions[i])) {
            return Err(SweepError::input(
                "layers",
                names(),
                format!("region {} appears twice; name each region once", self.regions[i].name()),
            ));
        }
        if self.boundaries.windows(2).any(|w| w[0] >= w[1]) {
            return Err(SweepError::input(
                "stack.boundaries",
                format!("{:?}", self.boundaries),
                "boundary indices must increase from the lumen outwards",
            ));
        }
        for b in 0..self.boundaries.len() {
            self.boundary_tag(b)?;
        }
        Ok(())
    }

    /// The tag of the surface that selected boundary `b` becomes.
    pub fn boundary_tag(&self, b: usize) -> Result<FaceTag, SweepError> {
        if b == 0 {
            return Ok(FaceTag::LumenWall);
        }
        if b + 1 == self.boundaries.len() {
            return Ok(FaceTag::OuterWall);
        }
        let (Some(&inner), Some(&outer)) = (self.regions.get(b), self.regions.get(b + 1)) else {
            return Err(SweepError::input(
                "layers",
                b,
                format!("the stack has {} regions; there is no boundary {b} between two of them", self.regions.len()),
            ));
        };
        match (inner, outer) {
            (Region::Ilt, Region::Intima) => Ok(FaceTag::IltIntima),
            (Region::Ilt, Region::Wall) => Ok(FaceTag::IltWall),
            (Region::Intima | Region::IltIntima, Region::Media) => Ok(FaceTag::IntimaMedia),
            (Region::Media, Region::Adventitia) => Ok(FaceTag::MediaAdventitia),
            (a, c) => Err(SweepError::input(
                "layers",
                format!("{}, {}", a.name(), c.name()),
                "this layer order is not a vessel wall; use [ilt?, wall] or [ilt?, intima, media, adventitia]",
            )),
        }
    }
}

/// The closed surface of one region, on the model's shared vertex pool.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionSurface {
    pub region: Region,
    pub triangles: Vec<[u32; 3]>,
    pub face_ids: Vec<u32>,
    /// Volume of the exact loft region, by Gauss-Legendre quadrature of the section areas
    /// (independent of the triangulation; what the mesh volume converges to).
    pub loft_volume: f64,
}

/// The sampled model: one vertex pool and the region surfaces on it. The fields are private
/// because they are one structure (the grid's radii and vertex ids index the rings, the
/// segments and the stack; the regions' triangles index the pool): a model is made by
/// `build_model` and read through the accessors named as its fields.
#[derive(Clone, Debug)]
pub struct Model {
    positions: Vec<DVec3>,
    rings: Vec<f64>,
    frames: Vec<Frame>,
    segments: usize,
    ring_centers: Vec<DVec2>,
    stack: LayerStack,
    regions: Vec<RegionSurface>,
    table: AngleTable,
    /// Radius of selected boundary b at ring k and angle j, at `(k * nb + b) * segments + j`.
    radii: Vec<f64>,
    /// Vertex id of selected boundary b at ring k and angle j, same layout. Equal ids mean
    /// the boundaries coincide there.
    vids: Vec<u32>,
}

impl Model {
    /// The vertex pool: the grid's vertices in (ring, boundary, angle) order of first use,
    /// then the caps' interior points.
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// The rings' arc lengths, increasing; every station is one of them.
    pub fn rings(&self) -> &[f64] {
        &self.rings
    }

    /// The section frame at each ring.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Segments around: ring vertex j lies on the ray at angle 2 pi j / segments.
    pub fn segments(&self) -> usize {
        self.segments
    }

    /// Each ring's section centre, in its frame's (normal, binormal) coordinates.
    pub fn ring_centers(&self) -> &[DVec2] {
        &self.ring_centers
    }

    /// The layer stack the model was built for.
    pub fn stack(&self) -> &LayerStack {
        &self.stack
    }

    /// The region surfaces, in stack order, without regions whose layer is absent everywhere.
    pub fn regions(&self) -> &[RegionSurface] {
        &self.regions
    }

    /// The loft's interpolants at 2 `segments` angles: the grid's angles (even indices) and
    /// the angles half-way between them (odd), for exact mid-edge points.
    pub fn table(&self) -> &AngleTable {
        &self.table
    }

    fn at(&self, k: usize, b: usize, j: usize) -> usize {
        (k * self.stack.boundaries.len() + b) * self.segments + j % self.segments
    }

    /// Radius of selected boundary b at ring k, angle index j (the loft's, before merging).
    pub fn radius(&self, k: usize, b: usize, j: usize) -> f64 {
        self.radii[self.at(k, b, j)]
    }

    /// The vertex of selected boundary b at ring k, angle index j (taken modulo `segments`).
    pub fn vid(&self, k: usize, b: usize, j: usize) -> u32 {
        self.vids[self.at(k, b, j)]
    }

    /// Whether boundary b coincides with the boundary inside it at ring k, angle j (the layer
    /// between them is absent there).
    pub fn merged(&self, k: usize, b: usize, j: usize) -> bool {
        b > 0 && self.vid(k, b, j) == self.vid(k, b - 1, j)
    }

    /// Whether every section of the model is a circle about its centre.
    pub fn is_round(&self) -> bool {
        self.table.is_round()
    }

    /// The radius a circle of the same area as boundary b's ring k polygon has (the radius
    /// itself for a round model).
    pub fn equivalent_radius(&self, k: usize, b: usize) -> f64 {
        if self.is_round() {
            return self.radius(k, b, 0);
        }
        // The trapezoid rule on the rays: half the mean squared radius times 2 pi.
        let n = self.segments;
        let mean_sq = (0..n).map(|j| self.radius(k, b, j).powi(2)).sum::<f64>() / n as f64;
        mean_sq.sqrt()
    }

    /// The region's surface as a standalone mesh, with the pool id of each of its vertices.
    pub fn region_mesh(&self, i: usize) -> (TriMesh, Vec<u32>) {
        let r = &self.regions[i];
        let mesh = TriMesh::from_pool(&self.positions, &r.triangles, &r.face_ids);
        let mut pool_ids = vec![0u32; mesh.positions.len()];
        let mut seen = vec![u32::MAX; self.positions.len()];
        let mut next = 0u32;
        for t in &r.triangles {
            for &v in t {
                if seen[v as usize] == u32::MAX {
                    seen[v as usize] = next;
                    pool_ids[next as usize] = v;
                    next += 1;
                }
            }
        }
        (mesh, pool_ids)
    }
}

/// Ring arc lengths: every station, each station interval split evenly into steps no longer
/// than `step[i]` (positive: `grid_size` computes them and checks the count they give).
pub(crate) fn ring_positions(station_s: &[f64], step: &[f64]) -> Vec<f64> {
    let mut rings = vec![station_s[0]];
    for (i, w) in station_s.windows(2).enumerate() {
        let m = ring_steps_on(w[1] - w[0], step[i]) as usize;
        for k in 1..m {
            rings.push(w[0] + (w[1] - w[0]) * k as f64 / m as f64);
        }
        rings.push(w[1]);
    }
    rings
}

/// How many ring intervals a station interval of length `len` is split into, in f64 so the
/// count can be checked before it is used.
fn ring_steps_on(len: f64, step: f64) -> f64 {
    (len / step).ceil().max(1.0)
}

/// A resolution field that decides a grid dimension, for the message that refuses a grid too
/// large: its name, its value and how to ask for less.
#[derive(Clone, Debug)]
struct Cause {
    field: &'static str,
    value: String,
    fix: &'static str,
}

impl Cause {
    fn new(field: &'static str, value: impl std::fmt::Display, fix: &'static str) -> Cause {
        Cause { field, value: value.to_string(), fix }
    }
}

/// Segments around and the field that decided them: the given count, or the most that the
/// edge length, the chordal tolerance and the minimum ask for, rounded up to a multiple of 8.
/// Counted in f64 first, so an absurd request is refused instead of overflowing.
fn segments(r_max: f64, res: &Resolution) -> Result<(usize, Cause), SweepError> {
    if let Some(n) = res.segments {
        return Ok((n, Cause::new("segments", n, "give fewer segments")));
    }
    let by_edge = (2.0 * std::f64::consts::PI * r_max / res.edge_length).ceil();
    let mut want = (by_edge, Cause::new("edge_length", short(res.edge_length), "use a larger edge_length"));
    if let Some(tol) = res.chord_tol {
        // A chord of angle 2 pi / n deviates r (1 - cos(pi / n)) from its arc.
        let c = (1.0 - (tol / r_max).min(1.0)).acos();
        let by_chord = (std::f64::consts::PI / c).ceil();
        if by_chord > want.0 {
            want = (by_chord, Cause::new("chord_tol", short(tol), "use a larger chord_tol"));
        }
    }
    let floor = segments_floor(res);
    if floor as f64 > want.0 {
        want = (floor as f64, Cause::new("min_segments", res.min_segments, "use a smaller min_segments"));
    }
    // The rounding to a multiple of 8 below keeps a count of at most MAX_SEGMENTS (a multiple of
    // 8) within it.
    if want.0.is_nan() || want.0 > MAX_SEGMENTS as f64 {
        let c = want.1;
        return Err(SweepError::input(
            c.field,
            &c.value,
            format!("asks for {} segments around, more than the limit of {MAX_SEGMENTS}; {}", count(want.0), c.fix),
        ));
    }
    let mut n = by_edge as usize;
    if let Some(tol) = res.chord_tol {
        let c = (1.0 - (tol / r_max).min(1.0)).acos();
        n = n.max((std::f64::consts::PI / c).ceil() as usize);
    }
    // A multiple of 8 keeps the grid symmetric about both frame axes.
    Ok((n.max(floor).div_ceil(8) * 8, want.1))
}

/// The volume floor on the segments around: `min_segments` at an edge length of 1 mm and
/// below, `min_segments / edge_length` above it, never below [`MIN_SEGMENTS_AROUND`] (nor a
/// smaller `min_segments`). Validated fields keep the quotient finite and positive.
fn segments_floor(res: &Resolution) -> usize {
    let scaled = (res.min_segments as f64 / res.edge_length.max(1.0)).ceil() as usize;
    scaled.clamp(MIN_SEGMENTS_AROUND.min(res.min_segments), res.min_segments)
}

/// An estimate of the caps' interior points at both ends, for `n` segments: a disk's cap has
/// about n^2 / 10.9 (rings an equilateral edge 2 pi r / n apart, each about an edge between its
/// points), an annulus the share of that its area has in the disk of its outer boundary.
fn cap_points_estimate(loft: &Loft, stack: &LayerStack, n: usize) -> f64 {
    let disk = (n as f64).powi(2) / 10.0;
    let ends = [&loft.stations()[0], &loft.stations()[loft.stations().len() - 1]];
    ends.iter()
        .map(|st| {
            let mut inner = 0.0;
            let mut share = 0.0;
            for &b in &stack.boundaries {
                let r = st.boundaries[b].size();
                share += (1.0 - (inner / r).powi(2)).clamp(0.0, 1.0);
                inner = r;
            }
            disk * share
        })
        .sum()
}

/// A count or length for a message: as it is up to 1e9, else in exponent form (an absurd
/// request asks for numbers of hundreds of digits).
pub fn count(x: f64) -> String {
    if x.abs() < 1e9 {
        format!("{x}")
    } else {
        format!("{x:.3e}")
    }
}

/// A value as the user gave it: plain, or in the exponent form where that is shorter and the
/// plain one long (both exact), so that 1e-300 is not printed with 300 zeros.
pub fn short(x: f64) -> String {
    let (plain, exp) = (format!("{x}"), format!("{x:e}"));
    if plain.len() > 12 && exp.len() < plain.len() {
        exp
    } else {
        plain
    }
}

/// Refuses a model of more than `MAX_VERTICES` vertices (grid and caps), naming the field
/// that asks for the larger dimension. `fewest` says that `rings` is only the least there can
/// be (the count before the ring spacing is known).
fn check_model_size(
    rings: f64,
    n: usize,
    nb: usize,
    caps: f64,
    around: &Cause,
    along: &Cause,
    fewest: bool,
) -> Result<(), SweepError> {
    let grid = rings * (n * nb) as f64;
    let total = grid + caps;
    if total <= MAX_VERTICES as f64 {
        return Ok(());
    }
    let c = if caps >= grid || rings < n as f64 { around } else { along };
    Err(SweepError::input(
        c.field,
        &c.value,
        format!(
            "the model would have {} {total:.3e} vertices ({}{} rings of {n} segments on {nb} boundaries, plus the end caps), more than the limit of {MAX_VERTICES}; {}",
            if fewest { "at least" } else { "about" },
            if fewest { "at least " } else { "" },
            count(rings),
            c.fix
        ),
    ))
}

/// Segments around, the ring step along each station interval, and the loft's interpolants
/// at twice that many angles, from the resolution and the loft's size and profile curvature.
///
/// Checks `res` and `stack` (against `loft`) first, and refuses a grid larger than
/// `MAX_SEGMENTS` around or `MAX_VERTICES` in all, estimated before anything of that size
/// is allocated; the error names the resolution field that asks for it.
pub fn grid_size(
    loft: &Loft,
    stack: &LayerStack,
    res: &Resolution,
) -> Result<(usize, Vec<f64>, AngleTable), SweepError> {
    grid_plan(loft, stack, res).map(|(n, steps, table, _)| (n, steps, table))
}

/// The size of the grid `build_model` would sample, and the resolution fields that decide
/// it, for a memory estimate before anything of that size is allocated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSize {
    /// Segments around.
    pub segments: usize,
    /// Rings along (one at every station and the steps between).
    pub rings: usize,
    /// Selected boundaries (each a ring of `segments` vertices per ring).
    pub boundaries: usize,
    /// Estimated interior points of both end caps.
    pub cap_points: f64,
    /// The resolution field that decided the segments around, and the one that decided the
    /// most rings on one station interval (`edge_length`, `segments`, `chord_tol`,
    /// `min_segments`, `max_aspect`, `along_tol_factor`).
    pub around: &'static str,
    pub along: &'static str,
}

impl GridSize {
    /// Grid vertices (rings x segments x boundaries) plus the caps' interior points.
    pub fn vertices(&self) -> f64 {
        (self.rings * self.segments * self.boundaries) as f64 + self.cap_points
    }
}

/// [`grid_size`]'s checks, returning the grid's [`GridSize`].
pub fn grid_estimate(loft: &Loft, stack: &LayerStack, res: &Resolution) -> Result<GridSize, SweepError> {
    grid_plan(loft, stack, res).map(|(.., size)| size)
}

fn grid_plan(
    loft: &Loft,
    stack: &LayerStack,
    res: &Resolution,
) -> Result<(usize, Vec<f64>, AngleTable, GridSize), SweepError> {
    res.validate()?;
    stack.validate(loft)?;
    let outer = stack.boundaries[stack.boundaries.len() - 1];
    let r_max = loft.stations().iter().map(|st| st.boundaries[outer].radius_range().1).fold(0.0, f64::max);
    let (n, around) = segments(r_max, res)?;
    let nb = stack.boundaries.len();
    let caps = cap_points_estimate(loft, stack, n);
    // Before the table (2 n interpolants per boundary): the fewest rings there can be, one per
    // station.
    let fewest = Cause::new("segments", n, "give fewer segments");
    check_model_size(loft.stations().len() as f64, n, nb, caps, &around, &fewest, true)?;
    let table = loft.table(2 * n);
    // Along the vessel a chord of length h over a profile of curvature k deviates k h^2 / 8
    // from it. Where the profile bends (the shoulders of the sac) rings are packed closer, so
    // the volume error along is as small as around, instead of paying for fine rings on the
    // straight necks too.
    let tol = res.chord_tol.unwrap_or(res.along_tol_factor * res.edge_length);
    let curved = match res.chord_tol {
        Some(t) => Cause::new("chord_tol", short(t), "use a larger chord_tol"),
        None => Cause::new("along_tol_factor", short(res.along_tol_factor), "use a larger along_tol_factor"),
    };
    let mut h_max = res.edge_length;
    let mut straight = Cause::new("edge_length", short(res.edge_length), "use a larger edge_length");
    if let Some(a) = res.max_aspect {
        let inner = stack.boundaries[0];
        let r_min =
            loft.stations().iter().map(|st| st.boundaries[inner].radius_range().0).fold(f64::INFINITY, f64::min);
        let by_aspect = a * 2.0 * std::f64::consts::PI * r_min / n as f64;
        if by_aspect < h_max {
            straight = Cause::new("max_aspect", short(a), "use a larger max_aspect");
        }
        h_max = h_max.min(by_aspect);
    }
    // On a bend the outer wall's along-chords also deviate, by about kappa (1 + r kappa) h^2 / 8
    // (the wall's own radius of curvature along is 1 / kappa - r on the inside and the
    // chord sags (rho + r)(h / rho)^2 / 8 on the outside), so the centerline's curvature adds
    // to the profile's.
    let r_out = r_max;
    let mut rings = 1.0;
    let mut most = (0.0, &straight);
    let steps = (0..loft.stations().len() - 1)
        .map(|i| {
            let (a, b) = (loft.stations()[i].s, loft.stations()[i + 1].s);
            let kappa = loft.centerline().max_curvature(a, b).1;
            let k = loft.profile_curvature_on(&table, i) + kappa * (1.0 + r_out * kappa);
            // h_max.min(sqrt(8 tol / k)), keeping which of the two bounds it is.
            let (h, cause) = if k > 0.0 && (8.0 * tol / k).sqrt() < h_max {
                ((8.0 * tol / k).sqrt(), &curved)
            } else {
                (h_max, &straight)
            };
            let m = ring_steps_on(b - a, h);
            rings += m;
            if m > most.0 {
                most = (m, cause);
            }
            h
        })
        .collect();
    check_model_size(rings, n, nb, caps, &around, most.1, false)?;
    let size = GridSize {
        segments: n,
        rings: rings as usize,
        boundaries: nb,
        cap_points: caps,
        around: around.field,
        along: most.1.field,
    };
    Ok((n, steps, table, size))
}

/// Samples the loft and assembles the region surfaces of `stack`.
///
/// The steps, each a function below: (1) the grid's size and its rings, one at every station;
/// (2) the rings' frames, with the fold check on finer samples; (3) every selected boundary's
/// radius on the grid, checked for a positive lumen and for pinches; (4) vertex ids, merged
/// where a layer is absent, and positions, then the check that distinct parts of the sweep do
/// not meet (`overlap`); (5) the exact loft's region volumes; (6) each region's tube triangles
/// and end caps; (7) the proof that regions whose layer ends part of the way round are closed.
pub fn build_model(loft: &Loft, stack: &LayerStack, res: &Resolution, tol: &Tolerances) -> Result<Model, SweepError> {
    // 1. Checks the resolution and the stack, and refuses a grid too large to allocate.
    let (n, steps, table) = grid_size(loft, stack, res)?;
    let tags: Vec<FaceTag> = (0..stack.boundaries.len()).map(|b| stack.boundary_tag(b)).collect::<Result<_, _>>()?;
    let station_s: Vec<f64> = loft.stations().iter().map(|s| s.s).collect();
    let rings = ring_positions(&station_s, &steps);
    // 2.
    let frames = ring_frames(loft, stack, &table, &rings, tol)?;
    // 3.
    let radii = sample_radii(loft, stack, &table, &rings, n);
    let cos_sin = rays(n);
    let ring_centers: Vec<DVec2> = rings.iter().map(|&s| loft.center(s)).collect();
    let (vids, positions) = {
        let grid = Grid::new(stack, res, tol, n, &rings, &radii);
        grid.check_lumen(tol)?;
        grid.check_pinches(stack)?;
        // 4.
        let (vids, owner) = grid.vertex_ids();
        let positions = grid.place(&owner, &frames, &ring_centers, &cos_sin);
        (vids, positions)
    };
    // 4b. Distinct parts of the sweep must not meet (`overlap`), on the outer wall as written.
    let (nb, outer) = (stack.boundaries.len(), stack.boundaries.len() - 1);
    let outer_at = |k: usize, j: usize| positions[vids[(k * nb + outer) * n + j] as usize];
    crate::overlap::check_overlap(&rings, &frames, &ring_centers, n, outer_at, |k, j| quad_tris(k, j, n))?;
    // 5. On a straight centerline the integrand is a polynomial of degree at most 9 between
    // stations (squares and cubes of cubic interpolants), which five-point Gauss-Legendre
    // integrates exactly per station interval; a bend's sweep rate is not polynomial, so there
    // the quadrature follows the rings, as it does where the C2 option clamps a thickness.
    let volumes = if loft.centerline().is_straight() && loft.interp() == crate::interp::Interp::Pchip {
        loft_region_volumes(loft, stack, &table, &station_s)?
    } else {
        loft_region_volumes(loft, stack, &table, &rings)?
    };
    let mut model = Model {
        positions,
        rings,
        frames,
        segments: n,
        ring_centers,
        stack: stack.clone(),
        regions: Vec::new(),
        table,
        radii,
        vids,
    };
    // 6. The caps' interior points are numbered after the grid's vertices, in region order.
    let mut cap_points: Vec<DVec3> = Vec::new();
    let mut regions: Vec<RegionSurface> = Vec::new();
    for (ri, &region) in stack.regions.iter().enumerate() {
        let (mut triangles, mut face_ids) = tube_triangles(&model, loft, &tags, ri);
        end_caps(&model, ri, &cos_sin, &mut cap_points, &mut triangles, &mut face_ids)?;
        regions.push(RegionSurface { region, triangles, face_ids, loft_volume: volumes[ri] });
    }
    model.positions.extend(cap_points);
    // Regions whose layer has zero thickness everywhere (a layer switched off) have no
    // surface; they are left out rather than written as empty files.
    regions.retain(|r| !r.triangles.is_empty());
    model.regions = regions;
    // 7.
    check_where_layers_end(&model)?;
    Ok(model)
}

/// The grid's rays, (cos, sin) of 2 pi j / n.
fn rays(n: usize) -> Vec<DVec2> {
    (0..n)
        .map(|j| {
            let a = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
            DVec2::new(a.cos(), a.sin())
        })
        .collect()
}

/// Step 2: the frames at the rings, after the fold check. The frames are computed on a 4x
/// refined list: the refined samples serve the fold check, which must see the curvature
/// between rings too, and every 4th is a ring frame.
fn ring_frames(
    loft: &Loft,
    stack: &LayerStack,
    table: &AngleTable,
    rings: &[f64],
    tol: &Tolerances,
) -> Result<Vec<Frame>, SweepError> {
    const SUB: usize = 4;
    let mut fine = Vec::with_capacity(rings.len() * SUB);
    for w in rings.windows(2) {
        for i in 0..SUB {
            fine.push(w[0] + (w[1] - w[0]) * i as f64 / SUB as f64);
        }
    }
    fine.push(rings[rings.len() - 1]);
    let fine_frames = loft.frames(&fine).map_err(SweepError::Frames)?;
    check_fold(loft, stack, table, &fine, &fine_frames, tol)?;
    if loft.frame_mode() == FrameMode::RotationMinimising {
        // The samples above can straddle a curvature peak; check the peak of every ring
        // interval too, where the centerline itself says it is.
        let peaks: Vec<f64> = rings.windows(2).map(|w| loft.centerline().max_curvature(w[0], w[1]).0).collect();
        let peak_frames = loft.frames(&peaks).map_err(SweepError::Frames)?;
        check_fold(loft, stack, table, &peaks, &peak_frames, tol)?;
    }
    if loft.tilts().is_some() {
        check_planes(loft, stack, table, &fine, &fine_frames, tol)?;
    }
    let frames: Vec<Frame> = fine_frames.iter().step_by(SUB).cloned().collect();
    debug_assert_eq!(frames.len(), rings.len());
    Ok(frames)
}

/// Step 3: the radius of every selected boundary at every grid vertex, at
/// `(k * nb + b) * n + j` (`Model`'s layout). Rings are independent and evaluated in parallel,
/// then copied in ring order; a round loft evaluates one angle per ring.
fn sample_radii(loft: &Loft, stack: &LayerStack, table: &AngleTable, rings: &[f64], n: usize) -> Vec<f64> {
    let nb = stack.boundaries.len();
    let nr = rings.len();
    let mut radii = vec![0.0; nr * nb * n];
    let per_ring: Vec<Vec<f64>> = (0..nr)
        .into_par_iter()
        .map(|k| {
            let mut out = vec![0.0; nb * n];
            let lb = loft.boundary_count();
            let mut all = Vec::new();
            // The grid's angles are the table's even ones.
            table.ring(rings[k], 2, &mut all);
            for j in 0..if table.is_round() { 1 } else { n } {
                for (b, &sb) in stack.boundaries.iter().enumerate() {
                    out[b * n + j] = all[j * lb + sb];
                }
            }
            if table.is_round() {
                for b in 0..nb {
                    let r = out[b * n];
                    out[b * n..(b + 1) * n].fill(r);
                }
            }
            out
        })
        .collect();
    for (k, ring) in per_ring.into_iter().enumerate() {
        radii[k * nb * n..(k + 1) * nb * n].copy_from_slice(&ring);
    }
    radii
}

/// The sampled radii (laid out as `Model`'s) with the thickness at or below which each layer
/// counts as absent at a grid vertex: the zero-thickness tolerance, or the ILT cut-off for the
/// thrombus.
struct Grid<'a> {
    n: usize,
    nb: usize,
    rings: &'a [f64],
    radii: &'a [f64],
    limit: Vec<f64>,
}

impl<'a> Grid<'a> {
    fn new(
        stack: &LayerStack,
        res: &Resolution,
        tol: &Tolerances,
        n: usize,
        rings: &'a [f64],
        radii: &'a [f64],
    ) -> Self {
        let limit = stack
            .regions
            .iter()
            .map(|&r| if r == Region::Ilt { tol.zero_thickness.max(res.ilt_cutoff) } else { tol.zero_thickness })
            .collect();
        Grid { n, nb: stack.boundaries.len(), rings, radii, limit }
    }

    fn radius(&self, k: usize, b: usize, j: usize) -> f64 {
        self.radii[(k * self.nb + b) * self.n + j % self.n]
    }

    /// Whether layer b (between boundaries b - 1 and b) is absent at ring k, angle j.
    fn zero(&self, k: usize, b: usize, j: usize) -> bool {
        self.radius(k, b, j) - self.radius(k, b - 1, j) <= self.limit[b]
    }

    /// The lumen must keep a positive radius on every ray.
    fn check_lumen(&self, tol: &Tolerances) -> Result<(), SweepError> {
        for k in 0..self.rings.len() {
            for j in 0..self.n {
                // Not above the tolerance, NaN included.
                if self.radius(k, 0, j).partial_cmp(&tol.zero_thickness) != Some(std::cmp::Ordering::Greater) {
                    return Err(SweepError::NonPositiveLumen {
                        radius: self.radius(k, 0, j),
                        s: self.rings[k],
                        angle_deg: angle_deg(j, self.n),
                    });
                }
            }
        }
        Ok(())
    }

    /// A layer that is absent at one grid vertex but present on both sides of it, along the
    /// vessel or around it, would pinch its surface into a non-manifold ring or seam; refuse
    /// rather than write an invalid solid.
    fn check_pinches(&self, stack: &LayerStack) -> Result<(), SweepError> {
        let (n, nr) = (self.n, self.rings.len());
        for b in 1..self.nb {
            for k in 0..nr {
                for j in 0..n {
                    if !self.zero(k, b, j) {
                        continue;
                    }
                    let along = k > 0 && k + 1 < nr && !self.zero(k - 1, b, j) && !self.zero(k + 1, b, j);
                    let around = n > 2 && !self.zero(k, b, (j + n - 1) % n) && !self.zero(k, b, (j + 1) % n);
                    if along || around {
                        return Err(SweepError::Pinch {
                            layer: stack.regions[b],
                            s: self.rings[k],
                            angle_deg: angle_deg(j, n),
                            along,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Step 4: vertex ids in `Model`'s layout, and the (ring, boundary, angle) of each id's
    /// owner. A boundary that coincides with the one inside it at a grid vertex reuses that
    /// vertex, which keeps the position of the innermost boundary sharing it: a thrombus under
    /// the cut-off leaves the lumen (the CFD domain) exact and moves the wall's inner surface
    /// in by at most the cut-off. (Moving the lumen out instead puts a step into the lumen
    /// wall, whose tets then lose about 8 degrees of minimum dihedral angle; the wall's tets, a
    /// layer thicker than the step, absorb it with no loss.)
    fn vertex_ids(&self) -> (Vec<u32>, Vec<(u32, u32, u32)>) {
        let (n, nb) = (self.n, self.nb);
        let at = |k: usize, b: usize, j: usize| (k * nb + b) * n + j;
        let mut vids = vec![0u32; self.rings.len() * nb * n];
        let mut next = 0u32;
        let mut owner: Vec<(u32, u32, u32)> = Vec::new();
        for k in 0..self.rings.len() {
            for b in 0..nb {
                for j in 0..n {
                    vids[at(k, b, j)] = if b > 0 && self.zero(k, b, j) {
                        vids[at(k, b - 1, j)]
                    } else {
                        owner.push((k as u32, b as u32, j as u32));
                        next += 1;
                        next - 1
                    };
                }
            }
        }
        (vids, owner)
    }

    /// Step 4: each vertex on the ray of its angle at its owner's radius, mapped to space.
    /// Vertices are independent: placed in parallel, in id order, so the result is the same on
    /// any number of threads.
    fn place(&self, owner: &[(u32, u32, u32)], frames: &[Frame], centers: &[DVec2], cos_sin: &[DVec2]) -> Vec<DVec3> {
        owner
            .par_iter()
            .map(|&(k, b, j)| {
                let (k, b, j) = (k as usize, b as usize, j as usize);
                Loft::to_space(&frames[k], centers[k] + self.radius(k, b, j) * cos_sin[j])
            })
            .collect()
    }
}

/// The two triangles of tube quad (k, j) as grid corners (ring, angle). The diagonal runs
/// from the lower angle index at ring k to the higher at ring k + 1: (k, j)-(k + 1, j + 1),
/// except across the seam (j = n - 1 to 0) where index 0 is the lower. One rule, by vertex
/// index, for every quad of every layer: a volume mesher that splits prisms by the same rule
/// gets exactly these faces, and a rule by a total order can never make the cyclic diagonals
/// that stop a prism from splitting into three tetrahedra. Outward orientation.
pub(crate) fn quad_tris(k: usize, j: usize, n: usize) -> [[(usize, usize); 3]; 2] {
    let (a, bb, c, d) = ((k, j), (k, j + 1), (k + 1, j + 1), (k + 1, j));
    if j + 1 == n {
        [[a, bb, d], [bb, c, d]]
    } else {
        [[a, bb, c], [a, c, d]]
    }
}

/// Step 6: the tube triangles of region `ri` (the stack's index), with their face tags: its
/// outer boundary's, and for a layer its inner boundary's too, reversed, except where the
/// layer is absent (inner and outer triangle coincide).
fn tube_triangles(model: &Model, loft: &Loft, tags: &[FaceTag], ri: usize) -> (Vec<[u32; 3]>, Vec<u32>) {
    let n = model.segments;
    let tri_ids = |b: usize, t: &[(usize, usize); 3]| t.map(|(k, j)| model.vid(k, b, j));
    // Tag of boundary b's triangle t: the innermost boundary whose vertices coincide with b's
    // at all three corners, because coincident triangles are one surface and carry one tag.
    let tri_tag = |b: usize, t: &[(usize, usize); 3], k: usize| {
        let ids = tri_ids(b, t);
        let mut lo = b;
        while lo > 0 && tri_ids(lo - 1, t) == ids {
            lo -= 1;
        }
        extension_tag(loft, tags[lo], model.rings[k], model.rings[k + 1]).id()
    };
    let mut tris = Vec::new();
    let mut ids = Vec::new();
    let (lo, hi) = if ri == 0 { (None, 0) } else { (Some(ri - 1), ri) };
    for k in 0..model.rings.len() - 1 {
        for j in 0..n {
            for t in quad_tris(k, j, n) {
                let outer = tri_ids(hi, &t);
                if let Some(lo) = lo {
                    let inner = tri_ids(lo, &t);
                    // Coincident inner and outer triangles: the layer is absent here.
                    if inner == outer {
                        continue;
                    }
                    tris.push([inner[0], inner[2], inner[1]]);
                    ids.push(tri_tag(lo, &t, k));
                }
                tris.push(outer);
                ids.push(tri_tag(hi, &t, k));
            }
        }
    }
    (tris, ids)
}

/// Step 6: the inlet and outlet caps of region `ri`, appended to its triangles (a disk for the
/// lumen, an annulus, or a crescent where the rings share vertices; none where the layer is
/// absent all round). Their interior points go to `cap_points`, numbered after the model's
/// vertices and the points already there.
fn end_caps(
    model: &Model,
    ri: usize,
    cos_sin: &[DVec2],
    cap_points: &mut Vec<DVec3>,
    tris: &mut Vec<[u32; 3]>,
    ids: &mut Vec<u32>,
) -> Result<(), SweepError> {
    let n = model.segments;
    let region = model.stack.regions[ri];
    let (lo, hi) = if ri == 0 { (None, 0) } else { (Some(ri - 1), ri) };
    // Where a vertex lies in its section plane: on the ray of its angle, at the radius of the
    // boundary that owns it (the innermost of those that share it).
    let plane_point = |k: usize, b: usize, j: usize| {
        let mut owner = b;
        while model.merged(k, owner, j) {
            owner -= 1;
        }
        model.ring_centers[k] + model.radius(k, owner, j) * cos_sin[j % n]
    };
    let last = model.rings.len() - 1;
    for (end, tag) in [(0usize, FaceTag::Inlet(region)), (last, FaceTag::Outlet(region))] {
        if lo.is_some() && (0..n).all(|j| model.merged(end, hi, j)) {
            continue;
        }
        let outer_ring: Vec<u32> = (0..n).map(|j| model.vid(end, hi, j)).collect();
        let inner_ring: Option<Vec<u32>> = lo.map(|lo| (0..n).map(|j| model.vid(end, lo, j)).collect());
        let outer_pts: Vec<DVec2> = (0..n).map(|j| plane_point(end, hi, j)).collect();
        let inner_pts: Option<Vec<DVec2>> = lo.map(|lo| (0..n).map(|j| plane_point(end, lo, j)).collect());
        let first_new = (model.positions.len() + cap_points.len()) as u32;
        let cap = triangulate_cap(
            &CapInput {
                center: model.ring_centers[end],
                outer: (&outer_pts, &outer_ring),
                inner: inner_pts.as_deref().zip(inner_ring.as_deref()),
            },
            first_new,
        )
        .map_err(|source| SweepError::Cap { region, outlet: end != 0, source })?;
        cap_points.extend(cap.new_points.iter().map(|p| Loft::to_space(&model.frames[end], *p)));
        // Plane triangles are counter-clockwise about the frame's tangent; the inlet faces
        // backwards (outward is -tangent), the outlet forwards.
        for t in cap.triangles {
            tris.push(if end == 0 { [t[0], t[2], t[1]] } else { t });
            ids.push(tag.id());
        }
    }
    Ok(())
}

/// Step 7. A layer that ends part of the way round (an eccentric thrombus) has a boundary that
/// the grid draws vertex by vertex; the pinch check keeps it manifold for the patterns a smooth
/// thickness makes, and this check proves it for the one at hand. Away from merged vertices a
/// region's surface is two parallel grids joined by caps, closed by construction, so only the
/// triangles at merged vertices need checking (all of every region's in debug builds, as a
/// test of that claim).
fn check_where_layers_end(model: &Model) -> Result<(), SweepError> {
    let (n, nr) = (model.segments, model.rings.len());
    let stack = &model.stack;
    // A layer absent on some rays of a ring but not on all of them.
    let partial = |ri: usize| {
        ri > 0
            && (0..nr).any(|k| {
                let z = (0..n).filter(|&j| model.merged(k, ri, j)).count();
                z > 0 && z < n
            })
    };
    for (i, surface) in model.regions.iter().enumerate() {
        let region = surface.region;
        let fail = |detail: String| SweepError::RaggedLayer { region, detail };
        if cfg!(debug_assertions) {
            let (mesh, _) = model.region_mesh(i);
            aneumesh_core::check_closed_oriented(&mesh).map_err(|e| fail(e.to_string()))?;
        }
        if let Some(ri) = stack.regions.iter().position(|r| *r == region).filter(|&ri| partial(ri)) {
            let mut merged = vec![false; model.positions.len()];
            for k in 0..nr {
                for j in 0..n {
                    if model.merged(k, ri, j) {
                        merged[model.vid(k, ri, j) as usize] = true;
                    }
                }
            }
            check_around(&surface.triangles, &merged).map_err(fail)?;
        }
    }
    Ok(())
}

/// Closed, consistently oriented and vertex-manifold at the flagged vertices: every edge with a
/// flagged end is used exactly twice, in opposite directions, and the triangles around each
/// flagged vertex form a single fan (their far edges one cycle).
fn check_around(triangles: &[[u32; 3]], flagged: &[bool]) -> Result<(), String> {
    let mut edges: Vec<(u32, u32, bool)> = Vec::new();
    let mut links: Vec<(u32, u32, u32)> = Vec::new();
    for t in triangles {
        if !t.iter().any(|&v| flagged[v as usize]) {
            continue;
        }
        for c in 0..3 {
            let (a, b) = (t[c], t[(c + 1) % 3]);
            if flagged[a as usize] || flagged[b as usize] {
                edges.push((a.min(b), a.max(b), a < b));
            }
            if flagged[a as usize] {
                // Seen from a, the triangle's far edge runs b -> the third corner.
                links.push((a, b, t[(c + 2) % 3]));
            }
        }
    }
    edges.sort_unstable();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i;
        while j < edges.len() && (edges[j].0, edges[j].1) == (edges[i].0, edges[i].1) {
            j += 1;
        }
        if j - i != 2 || edges[i].2 == edges[i + 1].2 {
            return Err(format!(
                "edge {}-{} is used {} times, or twice in one direction",
                edges[i].0,
                edges[i].1,
                j - i
            ));
        }
        i = j;
    }
    links.sort_unstable();
    let mut i = 0;
    while i < links.len() {
        let mut j = i;
        while j < links.len() && links[j].0 == links[i].0 {
            j += 1;
        }
        // The far edges around one vertex: with every edge used twice each start is unique,
        // so following them from the first must come back after all of them.
        let fan = &links[i..j];
        let next = |v: u32| fan.binary_search_by(|l| l.1.cmp(&v)).ok().map(|p| fan[p].2);
        let mut v = fan[0].2;
        let mut steps = 1;
        while v != fan[0].1 {
            v = next(v).ok_or_else(|| format!("the triangles around vertex {} do not close", fan[0].0))?;
            steps += 1;
            if steps > fan.len() {
                break;
            }
        }
        if steps != fan.len() {
            return Err(format!("the triangles around vertex {} form more than one fan", fan[0].0));
        }
        i = j;
    }
    Ok(())
}

fn angle_deg(j: usize, n: usize) -> f64 {
    360.0 * j as f64 / n as f64
}

/// The tag of a tube surface on the ring interval [s0, s1]: its own, or its extension tag on a
/// flow extension (the vessel's ends are rings, so an interval is wholly on one side).
pub fn extension_tag(loft: &Loft, tag: FaceTag, s0: f64, s1: f64) -> FaceTag {
    match loft.vessel() {
        Some((a, _)) if 0.5 * (s0 + s1) < a => tag.on_extension(true),
        Some((_, b)) if 0.5 * (s0 + s1) > b => tag.on_extension(false),
        _ => tag,
    }
}

/// Refuses a sweep that would fold on itself: with sections perpendicular to the centerline,
/// neighbouring section planes meet on the inner side of a bend at the centre of curvature,
/// so every point of a section must stay closer to the centerline, along the curvature normal,
/// than the radius of curvature. With horizontal sections the planes never meet but the
/// centerline must rise in z, or two sections would lie in one plane.
fn check_fold(
    loft: &Loft,
    stack: &LayerStack,
    table: &AngleTable,
    s: &[f64],
    frames: &[Frame],
    tol: &Tolerances,
) -> Result<(), SweepError> {
    let outer = *stack.boundaries.last().unwrap();
    let rays = grid_rays(table);
    for (k, f) in frames.iter().enumerate() {
        match loft.frame_mode() {
            FrameMode::FixedZ => {
                // Horizontal sections sweep along the frame's +z or -z (the centerline's overall
                // direction); the centerline must keep going that way.
                let t = loft.centerline().tangent(s[k]);
                if t.dot(f.tangent) <= tol.fold_margin {
                    return Err(SweepError::NotRising { s: s[k], tangent_z: t.z });
                }
            }
            FrameMode::RotationMinimising => {
                let kappa = loft.centerline().curvature(s[k]);
                if kappa <= 0.0 {
                    continue;
                }
                let nc = loft.centerline().curvature_normal(s[k]);
                let c = loft.center(s[k]);
                let (nu, nv) = (nc.dot(f.normal), nc.dot(f.binormal));
                // The farthest reach of the outer wall towards the centre of curvature. A circle
                // reaches its radius (the curvature normal lies in the section plane); another
                // shape reaches farthest on one of the table's rays.
                let (reach, r) = if table.is_round() {
                    let r = loft.radius(s[k], outer);
                    (c.x * nu + c.y * nv + r, r)
                } else {
                    outer_radii(loft, stack, table, s[k])
                        .into_iter()
                        .zip(&rays)
                        .map(|(r, ray)| (c.x * nu + c.y * nv + r * (ray.x * nu + ray.y * nv), r))
                        .fold((f64::NEG_INFINITY, 0.0), |a, b| if b.0 > a.0 { b } else { a })
                };
                if kappa * reach >= 1.0 - tol.fold_margin {
                    return Err(SweepError::Fold { s: s[k], reach, radius: r, radius_of_curvature: 1.0 / kappa });
                }
            }
        }
    }
    Ok(())
}

/// Refuses given section planes that cross inside the vessel: of two neighbouring samples
/// (four per ring interval), every outer-wall point of each must lie strictly on its own side
/// of the other's plane. Tilted planes can meet anywhere, not only towards a centre of
/// curvature, so the test is direct rather than through the curvature.
fn check_planes(
    loft: &Loft,
    stack: &LayerStack,
    table: &AngleTable,
    s: &[f64],
    frames: &[Frame],
    tol: &Tolerances,
) -> Result<(), SweepError> {
    let rings: Vec<Vec<DVec3>> = s
        .par_iter()
        .zip(frames)
        .map(|(&si, f)| outer_points(loft, stack, table, si).into_iter().map(|p| Loft::to_space(f, p)).collect())
        .collect();
    for k in 1..s.len() {
        let (a, b) = (&frames[k - 1], &frames[k]);
        let margin = tol.fold_margin * (s[k] - s[k - 1]);
        let behind_a = rings[k].iter().map(|p| (*p - a.origin).dot(a.tangent)).fold(f64::INFINITY, f64::min);
        let ahead_b = rings[k - 1].iter().map(|p| (*p - b.origin).dot(b.tangent)).fold(f64::NEG_INFINITY, f64::max);
        if behind_a <= margin || ahead_b >= -margin {
            let by = (-behind_a).max(ahead_b).max(0.0);
            return Err(SweepError::PlanesCross { s0: s[k - 1], s1: s[k], by });
        }
    }
    Ok(())
}

/// The grid's own rays (the table's even angles), as unit vectors in the section plane.
fn grid_rays(table: &AngleTable) -> Vec<DVec2> {
    let m = table.angles() / 2;
    (0..m)
        .map(|j| {
            let a = std::f64::consts::TAU * j as f64 / m as f64;
            DVec2::new(a.cos(), a.sin())
        })
        .collect()
}

/// The outer wall's radius at s on each of the grid's rays (the same on all for a round loft).
fn outer_radii(loft: &Loft, stack: &LayerStack, table: &AngleTable, s: f64) -> Vec<f64> {
    let outer = *stack.boundaries.last().unwrap();
    let lb = loft.boundary_count();
    let m = table.angles() / 2;
    let mut ring = Vec::new();
    if table.is_round() {
        ring = vec![loft.radius(s, outer); m];
    } else if outer + 1 == lb {
        table.outer_ring(s, 2, &mut ring);
    } else {
        table.ring(s, 2, &mut ring);
        ring = (0..m).map(|j| ring[j * lb + outer]).collect();
    }
    ring
}

/// The outer wall's points in the section plane at s, on the grid's rays.
fn outer_points(loft: &Loft, stack: &LayerStack, table: &AngleTable, s: f64) -> Vec<DVec2> {
    let c = loft.center(s);
    outer_radii(loft, stack, table, s).into_iter().zip(grid_rays(table)).map(|(r, ray)| c + r * ray).collect()
}

/// Volumes of the regions of the exact loft: the solid inside boundary b has volume
/// integral of A_b(s) w(s) ds, where A_b is the section area and w the rate at which section
/// planes sweep volume: 1 - kappa (m_b . n_c) / A_b for sections perpendicular to a curved
/// centerline, with m_b the section's first moment about the centerline (c A_b for a circle of
/// centre offset c), and dz/ds for horizontal sections (Cavalieri). Five-point Gauss-Legendre
/// per ring interval along; around, a circle's area is exact and another shape's area and
/// moment, integrals of r^2 / 2 and r^3 / 3 (cos, sin) over the angle, take the trapezoid rule
/// on the table's angles, which converges exponentially for smooth periodic integrands.
fn loft_region_volumes(
    loft: &Loft,
    stack: &LayerStack,
    table: &AngleTable,
    rings: &[f64],
) -> Result<Vec<f64>, SweepError> {
    let (s, w) = gauss_points(rings);
    let frames = loft.frames(&s).map_err(SweepError::Frames)?;
    let dn = match loft.tilts() {
        Some(_) => Some(normal_rates(loft, &s)?),
        None => None,
    };
    let nb = stack.boundaries.len();
    // The grid's rays (the table's even angles): the trapezoid rule on them is already far
    // inside the mesh's own chordal error.
    let cs = grid_rays(table);
    // Per quadrature point, each region's share, summed into the region volumes in point
    // order (so the sums do not depend on the thread count).
    let parts: Vec<Vec<f64>> = (0..s.len())
        .into_par_iter()
        .map(|i| {
            let (area, moment) = section_moments(loft, stack, table, &cs, s[i]);
            let rate = SweepRate::at(loft, &frames[i], s[i], dn.as_ref().map(|d| d[i]));
            (0..nb)
                .map(|ri| {
                    let (a, mo) = if ri == 0 {
                        (area[0], moment[0])
                    } else {
                        (area[ri] - area[ri - 1], moment[ri] - moment[ri - 1])
                    };
                    w[i] * (a * rate.dz - rate.kappa_dot(mo))
                })
                .collect()
        })
        .collect();
    let mut v = vec![0.0; nb];
    for p in parts {
        for (ri, x) in p.into_iter().enumerate() {
            v[ri] += x;
        }
    }
    Ok(v)
}

/// The section plane normal's derivative N' at each s, by central differences of the frames
/// (all in one call, so the rotation-minimising frame is integrated once): its error, h^2 times
/// the third derivative, is far below the quadrature's.
fn normal_rates(loft: &Loft, s: &[f64]) -> Result<Vec<DVec3>, SweepError> {
    let h = 1e-5 * loft.length();
    let ends: Vec<f64> = s.iter().flat_map(|&si| [(si - h).max(0.0), (si + h).min(loft.length())]).collect();
    let f = loft.frames(&ends).map_err(SweepError::Frames)?;
    Ok((0..s.len()).map(|i| (f[2 * i + 1].tangent - f[2 * i].tangent) / (ends[2 * i + 1] - ends[2 * i])).collect())
}

/// Five-point Gauss-Legendre points and weights on every ring interval.
fn gauss_points(rings: &[f64]) -> (Vec<f64>, Vec<f64>) {
    const GX: [f64; 5] =
        [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
    const GW: [f64; 5] = [
        0.236_926_885_056_189,
        0.478_628_670_499_366,
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
    ];
    let mut s = Vec::with_capacity(rings.len() * 5);
    let mut w = Vec::with_capacity(rings.len() * 5);
    for iv in rings.windows(2) {
        let (m, h) = (0.5 * (iv[0] + iv[1]), 0.5 * (iv[1] - iv[0]));
        for i in 0..5 {
            s.push(m + h * GX[i]);
            w.push(h * GW[i]);
        }
    }
    (s, w)
}

/// Each selected boundary's section area at arc length `si` and its first moment about the
/// centerline point: exact for circles, by the trapezoid rule on the rays `cs` otherwise.
fn section_moments(
    loft: &Loft,
    stack: &LayerStack,
    table: &AngleTable,
    cs: &[DVec2],
    si: f64,
) -> (Vec<f64>, Vec<DVec2>) {
    let nb = stack.boundaries.len();
    let lb = loft.boundary_count();
    let c = loft.center(si);
    let mut area = vec![0.0; nb];
    let mut moment = vec![DVec2::ZERO; nb];
    if table.is_round() {
        let radii = table.radii(si, 0);
        for b in 0..nb {
            area[b] = std::f64::consts::PI * radii[stack.boundaries[b]].powi(2);
            moment[b] = c * area[b];
        }
    } else {
        let mut ring = Vec::new();
        let h = std::f64::consts::TAU / cs.len() as f64;
        table.ring(si, 2, &mut ring);
        for (j, u) in cs.iter().enumerate() {
            for b in 0..nb {
                let r = ring[j * lb + stack.boundaries[b]];
                area[b] += 0.5 * h * r * r;
                moment[b] += (h * r * r * r / 3.0) * *u;
            }
        }
        for b in 0..nb {
            moment[b] += c * area[b];
        }
    }
    (area, moment)
}

/// The rate at which section planes sweep volume at one arc length: a section of area A and
/// first moment m sweeps A dz - kappa (m . n_c) per unit arc length.
struct SweepRate {
    /// dz/ds for horizontal sections, 1 for perpendicular ones.
    dz: f64,
    /// The curvature and the curvature normal in the section frame's (normal, binormal)
    /// coordinates, for perpendicular sections on a bend.
    bend: Option<(f64, DVec2)>,
}

impl SweepRate {
    /// `dn` is the plane normal's derivative, given for sections in given planes.
    fn at(loft: &Loft, frame: &Frame, si: f64, dn: Option<DVec3>) -> SweepRate {
        if let Some(dn) = dn {
            return SweepRate::tilted(loft, frame, si, dn);
        }
        match loft.frame_mode() {
            FrameMode::FixedZ => {
                let down = if loft.centerline().descends() { -1.0 } else { 1.0 };
                SweepRate { dz: down * loft.centerline().tangent(si).z, bend: None }
            }
            FrameMode::RotationMinimising => {
                let kappa = loft.centerline().curvature(si);
                let bend = (kappa > 0.0).then(|| {
                    let nc = loft.centerline().curvature_normal(si);
                    (kappa, DVec2::new(nc.dot(frame.normal), nc.dot(frame.binormal)))
                });
                SweepRate { dz: 1.0, bend }
            }
        }
    }

    /// Sections in given planes: a point (u, v) of the section at s moves at
    /// t + u e1' + v e2' (t the centerline's tangent, e1, e2 the plane's axes), so the plane of
    /// normal N sweeps A (t . N) + m_u (e1' . N) + m_v (e2' . N) per unit arc length, and
    /// e' . N = -e . N' (`normal_rates`).
    fn tilted(loft: &Loft, frame: &Frame, si: f64, dn: DVec3) -> SweepRate {
        SweepRate {
            dz: loft.centerline().tangent(si).dot(frame.tangent),
            bend: Some((1.0, DVec2::new(frame.normal.dot(dn), frame.binormal.dot(dn)))),
        }
    }

    fn kappa_dot(&self, mb: DVec2) -> f64 {
        match self.bend {
            Some((kappa, n)) => kappa * (mb.x * n.x + mb.y * n.y),
            None => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::check_around;

    const TET: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];

    #[test]
    fn check_around_accepts_a_closed_solid_and_finds_defects() {
        let all = vec![true; 7];
        assert!(check_around(&TET, &all).is_ok());
        // A hole: one triangle missing.
        assert!(check_around(&TET[..3], &all).unwrap_err().contains("used 1 times"));
        // Two tetrahedra sharing only vertex 0: closed edges, but two fans at 0.
        let mut bowtie: Vec<[u32; 3]> = TET.to_vec();
        bowtie.extend(TET.iter().map(|t| t.map(|v| if v == 0 { 0 } else { v + 3 })));
        let e = check_around(&bowtie, &all).unwrap_err();
        assert!(e.contains("more than one fan"), "{e}");
        // Only flagged vertices are looked at: unflagged, the hole is not seen.
        let mut none = vec![false; 7];
        assert!(check_around(&TET[..3], &none).is_ok());
        none[0] = true;
        assert!(check_around(&bowtie, &none).is_err());
    }
}
