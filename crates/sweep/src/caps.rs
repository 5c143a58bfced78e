//! End caps: disks (the lumen's inlet and outlet) and annuli (each layer's), triangulated with
//! spade's constrained Delaunay triangulation. The cap's boundary rings are the tube's end rings
//! themselves (the same vertex ids), so caps and tubes share every boundary vertex and nested
//! caps share their common rings.
//!
//! Interior points are laid on rings spaced like the boundary's edges, so that cap triangles
//! are close to equilateral instead of the needle fans a boundary-only triangulation of a
//! circle gives. Sections need not be circles: the rings follow the boundaries' radial shape
//! (each interior ring is at a fixed fraction of the local gap between the inner and outer
//! boundary along the ray), and where the gap narrows, as where an eccentric thrombus thins
//! out, the rings that no longer fit are left out there. Where the gap is zero the two
//! boundaries share their vertices, and the annulus is a crescent.

use glam::DVec2;
use spade::handles::{FixedFaceHandle, FixedVertexHandle, InnerTag};
use spade::{ConstrainedDelaunayTriangulation, Point2, PositionInTriangulation, Triangulation};
use std::collections::HashSet;
use std::f64::consts::TAU;

/// A cap to triangulate, in its section plane's coordinates. Ring point j lies at angle
/// 2 pi j / n from the centre, as the sampling grid puts it.
pub struct CapInput<'a> {
    pub center: DVec2,
    /// Outer ring: plane points and their vertex ids, in increasing angle.
    pub outer: (&'a [DVec2], &'a [u32]),
    /// Inner ring for an annulus, `None` for a disk. Where it coincides with the outer ring
    /// (the same vertex id) its point must be the same too.
    pub inner: Option<(&'a [DVec2], &'a [u32])>,
}

/// The triangulated cap: new interior points (to be appended to the vertex pool, ids assigned
/// from `first_new_id` in order) and triangles, counter-clockwise in the plane coordinates.
pub struct CapOutput {
    pub new_points: Vec<DVec2>,
    pub triangles: Vec<[u32; 3]>,
}

/// A ring's distance from the centre at any angle, linear in angle between its points (only
/// interior points are placed with it, so the exact shape between the points is not needed).
fn radial(center: DVec2, pts: &[DVec2]) -> impl Fn(f64) -> f64 + '_ {
    let n = pts.len();
    move |a: f64| {
        let x = a.rem_euclid(TAU) / TAU * n as f64;
        let j = (x.floor() as usize).min(n - 1);
        let f = x - j as f64;
        (1.0 - f) * (pts[j] - center).length() + f * (pts[(j + 1) % n] - center).length()
    }
}

/// The most interior points one cap may get (see [`CapError::TooLarge`]).
pub const MAX_CAP_POINTS: usize = 100_000_000;

/// Why a cap cannot be triangulated.
#[derive(Clone, Debug, PartialEq)]
pub enum CapError {
    /// The outer ring has fewer than three points.
    ///
    /// How to fix: a ring needs at least three points.
    TooFewPoints { points: usize },
    /// A ring's points and vertex ids, or the inner ring and the outer, differ in count.
    ///
    /// How to fix: give one vertex id per point, and both rings the same rays.
    CountMismatch { what: &'static str, expected: usize, got: usize },
    /// A point (of the rings, or the centre) is NaN, infinite or outside the coordinate range
    /// of the triangulation (magnitudes up to about 3e60).
    BadPoint { point: DVec2 },
    /// Every outer point is at the centre, so no edge length follows from the ring.
    ZeroSize,
    /// The cap would get more than `MAX_CAP_POINTS` interior points (rings spaced like the
    /// boundary's edges across a gap many edges wide).
    ///
    /// How to fix: fewer segments around, or a narrower gap.
    TooLarge { points: f64 },
    /// The new points' ids, counted from `first_new_id`, would not fit in `u32`.
    IdOverflow { first_new_id: u32, points: usize },
}

impl std::fmt::Display for CapError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CapError::TooFewPoints { points } => write!(f, "the ring has {points} points; a cap needs at least 3"),
            CapError::CountMismatch { what, expected, got } => {
                write!(f, "{what}: {got} where the outer ring's {expected} points need {expected}")
            }
            CapError::BadPoint { point } => write!(
                f,
                "point ({}, {}) is not finite or outside the range the triangulation can represent",
                point.x, point.y
            ),
            CapError::ZeroSize => write!(f, "every point of the outer ring lies at the centre"),
            CapError::TooLarge { points } => write!(
                f,
                "the cap would need about {points:.3e} interior points, more than the limit of {MAX_CAP_POINTS}; use fewer segments"
            ),
            CapError::IdOverflow { first_new_id, points } => {
                write!(f, "{points} new points numbered from {first_new_id} do not fit in 32-bit vertex ids")
            }
        }
    }
}

impl std::error::Error for CapError {}

/// Checks what `triangulate_cap` relies on: ring lengths and finite points.
fn check_cap(cap: &CapInput) -> Result<(), CapError> {
    let n = cap.outer.0.len();
    if n < 3 {
        return Err(CapError::TooFewPoints { points: n });
    }
    let count =
        |what, got: usize| if got == n { Ok(()) } else { Err(CapError::CountMismatch { what, expected: n, got }) };
    count("outer ring vertex ids", cap.outer.1.len())?;
    if let Some((pts, ids)) = cap.inner {
        count("inner ring points", pts.len())?;
        count("inner ring vertex ids", ids.len())?;
    }
    let inner = cap.inner.map_or(&[][..], |(p, _)| p);
    if let Some(&point) = std::iter::once(&cap.center).chain(cap.outer.0).chain(inner).find(|p| !p.is_finite()) {
        return Err(CapError::BadPoint { point });
    }
    if cap.outer.0.iter().all(|p| *p == cap.center) {
        return Err(CapError::ZeroSize);
    }
    Ok(())
}

/// Triangulates a disk or annulus cap (see the module docs). The interior points are counted
/// before they are made, and a cap of more than `MAX_CAP_POINTS` is refused.
pub fn triangulate_cap(cap: &CapInput, first_new_id: u32) -> Result<CapOutput, CapError> {
    check_cap(cap)?;
    let n = cap.outer.0.len();
    let r_out = radial(cap.center, cap.outer.0);
    let zero = |_: f64| 0.0;
    let r_in: Box<dyn Fn(f64) -> f64 + '_> = match cap.inner {
        Some((pts, _)) => Box::new(radial(cap.center, pts)),
        None => Box::new(zero),
    };
    let angle = |j: usize| TAU * j as f64 / n as f64;
    let mean_outer = (0..n).map(|j| r_out(angle(j))).sum::<f64>() / n as f64;
    let edge = TAU * mean_outer / n as f64;
    // Ring spacing of an equilateral lattice with edge `edge` is edge * sqrt(3) / 2.
    let ring_step = edge * 0.866_025_403_784_438_6;
    // Interior rings that fit in the gap at angle a.
    let fit = |a: f64| ((((r_out(a) - r_in(a)) / ring_step).round() as isize) - 1).max(0) as usize;
    let rings = (0..n).map(|j| fit(angle(j))).max().unwrap_or(0);
    // At least three points a ring: refuse before counting them one ring at a time.
    if rings as f64 * 3.0 > MAX_CAP_POINTS as f64 {
        return Err(CapError::TooLarge { points: rings as f64 * 3.0 });
    }
    // The ring's mean radius sets its point count, so points stay about an edge apart.
    let count_of = |i: usize| {
        let rho = (0..n)
            .map(|j| {
                let a = angle(j);
                r_in(a) + (r_out(a) - r_in(a)) * i as f64 / (fit(a).max(i) + 1) as f64
            })
            .sum::<f64>()
            / n as f64;
        ((TAU * rho / edge).round()).max(3.0)
    };
    let counts: Vec<f64> = (1..=rings).map(count_of).collect();
    let total: f64 = counts.iter().sum();
    if !(total <= MAX_CAP_POINTS as f64) {
        return Err(CapError::TooLarge { points: total });
    }
    // The centre of a disk is one more point.
    let points = total as usize + usize::from(cap.inner.is_none());
    if first_new_id as usize + points > u32::MAX as usize {
        return Err(CapError::IdOverflow { first_new_id, points });
    }
    let mut new_points = Vec::with_capacity(points);
    for (i, &count) in (1..=rings).zip(&counts) {
        let count = count as usize;
        let offset = if i % 2 == 1 { std::f64::consts::PI / count as f64 } else { 0.0 };
        for k in 0..count {
            let a = offset + TAU * k as f64 / count as f64;
            let m = fit(a);
            if i > m {
                continue;
            }
            let r = r_in(a) + (r_out(a) - r_in(a)) * i as f64 / (m + 1) as f64;
            new_points.push(cap.center + r * DVec2::new(a.cos(), a.sin()));
        }
    }
    if cap.inner.is_none() {
        new_points.push(cap.center);
    }

    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> = ConstrainedDelaunayTriangulation::new();
    // Handle index (spade numbers vertices in insertion order) -> pool id.
    let mut ids: Vec<u32> = Vec::new();
    let add_ring = |cdt: &mut Cdt, ids: &mut Vec<u32>, pts: &[DVec2], vids: &[u32]| -> Result<(), CapError> {
        let hs: Vec<FixedVertexHandle> = pts
            .iter()
            .zip(vids)
            .map(|(p, &id)| insert(cdt, ids, *p, id).ok_or(CapError::BadPoint { point: *p }))
            .collect::<Result<_, _>>()?;
        for k in 0..hs.len() {
            cdt.add_constraint(hs[k], hs[(k + 1) % hs.len()]);
        }
        Ok(())
    };
    add_ring(&mut cdt, &mut ids, cap.outer.0, cap.outer.1)?;
    if let Some((pts, vids)) = cap.inner {
        add_ring(&mut cdt, &mut ids, pts, vids)?;
    }
    for (k, p) in new_points.iter().enumerate() {
        insert(&mut cdt, &mut ids, *p, first_new_id + k as u32).ok_or(CapError::BadPoint { point: *p })?;
    }

    // The cap is what lies left of the outer ring and right of the inner one, both running
    // counter-clockwise: left of the outer ring's edges and of the inner ring's reversed. Where
    // the rings share an edge (a layer absent there) it is in the set both ways round, so
    // neither side of it is cap.
    let ring = |r: &[u32]| -> Vec<(u32, u32)> { (0..r.len()).map(|j| (r[j], r[(j + 1) % r.len()])).collect() };
    let mut left: HashSet<(u32, u32)> = ring(cap.outer.1).into_iter().collect();
    if let Some((_, inner)) = cap.inner {
        left.extend(ring(inner).into_iter().map(|(u, v)| (v, u)));
    }
    let triangles = faces_left_of(&cdt, &ids, &left);
    Ok(CapOutput { new_points, triangles })
}

/// A planar region bounded by polygon loops (a cap left by booleans, say), in its plane's
/// coordinates: the boundary may have any shape and any number of holes, and its edges any
/// lengths.
pub struct RegionInput<'a> {
    /// Boundary vertices (and any other vertex that must be kept) and their vertex ids.
    pub points: &'a [DVec2],
    pub ids: &'a [u32],
    /// Boundary edges as indices into `points`, directed so that the region lies on their left
    /// (the outer loop counter-clockwise, holes clockwise).
    pub edges: &'a [[usize; 2]],
    /// Target edge length of the interior triangles.
    pub spacing: f64,
}

/// A lattice point is kept only this many spacings away from every boundary edge, so the
/// triangles between the boundary and the lattice are about as tall as the lattice's own
/// (an equilateral row is 0.87 spacings tall).
const LATTICE_CLEARANCE: f64 = 0.6;

/// Faces whose circumradius exceeds this multiple of their shortest edge are refined: sqrt 2,
/// a minimum angle of 20.7 degrees, which Delaunay refinement reaches without runaway.
const REFINE_RATIO: f64 = std::f64::consts::SQRT_2;

/// Refinement stops after this many rounds, or when the points added reach this multiple of
/// the points before it; a boundary that defeats it keeps the lattice's triangulation there.
const REFINE_ROUNDS: usize = 40;
const REFINE_POINT_FACTOR: usize = 1;

/// Triangulates a planar region with spade's constrained Delaunay triangulation, keeping every
/// boundary vertex and edge (constraint edges, never split) and adding interior points so the
/// triangles are close to equilateral. Returns `None` when the boundary cannot be kept as
/// given (its edges cross in the plane, or a constraint passes through another vertex), and
/// for input it cannot use: ids not one per point, an edge naming a point that does not
/// exist, a spacing that is not a positive length, points that are not finite, or a lattice of
/// more than `MAX_CAP_POINTS` points (a spacing far below the region's size).
///
/// The steps:
/// 1. The boundary alone. Which faces are inside is decided by topology (`faces_left_of`).
/// 2. An equilateral lattice of the given spacing, kept where it is inside and at least
///    `LATTICE_CLEARANCE` spacings from the boundary. Inside the lattice the triangles are
///    equilateral; near the boundary they join it as caps.rs's rings join a ring.
/// 3. Delaunay refinement by off-centres (Üngör, "Off-centers: a new type of Steiner points for
///    computing size-optimal quality-guaranteed Delaunay triangulations", 2004), in rounds: a
///    face whose radius-edge ratio exceeds `REFINE_RATIO` gets the point on its shortest edge's
///    bisector that makes the triangle over that edge just meet the bound, or its circumcentre
///    if that is nearer. This grades the points down to a boundary edge much shorter than the
///    spacing (booleans split a boundary where another solid's edges cross it). Unlike Ruppert's
///    algorithm it never splits a boundary edge, which must stay as it is: a point that would
///    land on an edge, on a vertex, outside the region or next to a vertex is not inserted.
/// 4. The faces left of the boundary edges, by topology again.
pub fn triangulate_region(region: &RegionInput, first_new_id: u32) -> Option<CapOutput> {
    let h = region.spacing;
    if !(h.is_finite() && h > 0.0) || region.points.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let n = region.points.len();
    if region.ids.len() != n || region.edges.iter().flatten().any(|&i| i >= n) {
        return None;
    }
    if n > 0 {
        // The lattice of step 2 (and the edge buckets, one per spacing square) is counted
        // before it is made; the refinement adds at most as many points as there are then.
        let (lo, hi) = bounding_box(region.points);
        let lattice = ((hi.x - lo.x) / h + 1.0) * ((hi.y - lo.y) / (0.866 * h) + 2.0);
        if !(lattice <= MAX_CAP_POINTS as f64) || first_new_id as f64 + 2.0 * (lattice + n as f64) > u32::MAX as f64 {
            return None;
        }
    }
    let mut cdt = Cdt::new();
    let mut ids: Vec<u32> = Vec::new();
    let handles: Vec<FixedVertexHandle> = region
        .points
        .iter()
        .zip(region.ids)
        .map(|(p, &id)| insert(&mut cdt, &mut ids, *p, id))
        .collect::<Option<_>>()?;
    if cdt.num_vertices() != region.points.len() {
        // Two boundary points coincide in the plane.
        return None;
    }
    for &[a, b] in region.edges {
        let added = cdt.try_add_constraint(handles[a], handles[b]);
        if added.len() != 1 {
            return None;
        }
    }
    let left: HashSet<(u32, u32)> = region.edges.iter().map(|&[a, b]| (region.ids[a], region.ids[b])).collect();
    // Faces of boundary vertices only are never created by inserting a point (every new face
    // holds it), so the inside ones, found now, stay the only inside faces without a new point.
    let boundary_inside: HashSet<[u32; 3]> = faces_left_of(&cdt, &ids, &left).into_iter().map(sorted).collect();
    let fixed = region.points.len();
    let inside = |cdt: &Cdt, ids: &[u32], f: FixedFaceHandle<InnerTag>| {
        let v = cdt.face(f).vertices();
        v.iter().any(|v| v.fix().index() >= fixed) || boundary_inside.contains(&sorted(v.map(|v| ids[v.fix().index()])))
    };
    let mut new_points: Vec<DVec2> = Vec::new();
    let mut try_insert = |cdt: &mut Cdt, ids: &mut Vec<u32>, p: DVec2, min_gap: f64| -> bool {
        if !p.is_finite() {
            return false;
        }
        let PositionInTriangulation::OnFace(f) = cdt.locate(Point2::new(p.x, p.y)) else { return false };
        if !inside(cdt, ids, f) {
            return false;
        }
        let near = cdt.face(f).vertices().iter().any(|v| {
            let q = v.position();
            DVec2::new(q.x, q.y).distance(p) < min_gap
        });
        if near {
            return false;
        }
        if insert(cdt, ids, p, first_new_id + new_points.len() as u32).is_none() {
            return false;
        }
        new_points.push(p);
        true
    };

    // Step 2: the lattice, rows sqrt(3)/2 spacings apart, every other row shifted by half.
    let (lo, hi) = bounding_box(region.points);
    let near_boundary = EdgeGrid::new(region, h);
    let row = h * 0.866_025_403_784_438_6;
    let rows = ((hi.y - lo.y) / row).floor() as usize;
    let cols = ((hi.x - lo.x) / h).floor() as usize + 1;
    // Centre the lattice in the bounding box, so a symmetric region gets a symmetric lattice.
    let y0 = lo.y + 0.5 * (hi.y - lo.y - rows as f64 * row);
    let x0 = lo.x + 0.5 * (hi.x - lo.x - (cols as f64 - 0.5) * h);
    for j in 0..=rows {
        let shift = if j % 2 == 1 { 0.5 * h } else { 0.0 };
        for i in 0..cols {
            let p = DVec2::new(x0 + shift + i as f64 * h, y0 + j as f64 * row);
            if !near_boundary.within(region, p, LATTICE_CLEARANCE * h) {
                try_insert(&mut cdt, &mut ids, p, 0.5 * h);
            }
        }
    }

    // Step 3: refinement by off-centres.
    let budget = REFINE_POINT_FACTOR * cdt.num_vertices();
    let mut added = 0;
    for _ in 0..REFINE_ROUNDS {
        let mut candidates = Vec::new();
        for f in cdt.fixed_inner_faces() {
            if !inside(&cdt, &ids, f) {
                continue;
            }
            let p = cdt.face(f).positions().map(|q| DVec2::new(q.x, q.y));
            if let Some(c) = off_centre(p) {
                candidates.push(c);
            }
        }
        let mut any = false;
        for (c, gap) in candidates {
            if added >= budget {
                break;
            }
            if try_insert(&mut cdt, &mut ids, c, gap) {
                added += 1;
                any = true;
            }
        }
        if !any || added >= budget {
            break;
        }
    }

    // Step 4.
    let triangles = faces_left_of(&cdt, &ids, &left);
    // Every boundary edge must be used once, by a face on its left.
    let mut used: HashSet<(u32, u32)> = HashSet::new();
    for t in &triangles {
        for k in 0..3 {
            used.insert((t[k], t[(k + 1) % 3]));
        }
    }
    if !left.iter().all(|e| used.contains(e)) {
        return None;
    }
    Some(CapOutput { new_points, triangles })
}

/// The point to insert for a face whose radius-edge ratio exceeds `REFINE_RATIO`, and the
/// distance it must keep from the vertices of the face it falls in (half the shortest edge, so
/// it does not make a new short edge); `None` for a good face.
fn off_centre(p: [DVec2; 3]) -> Option<(DVec2, f64)> {
    let len = |k: usize| p[k].distance(p[(k + 1) % 3]);
    let k = (0..3).min_by(|&a, &b| len(a).total_cmp(&len(b))).expect("three edges");
    let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
    let l = len(k);
    let (ab, ac) = (b - a, c - a);
    let d = 2.0 * ab.perp_dot(ac);
    if l <= 0.0 || d == 0.0 {
        return None;
    }
    // Circumcentre relative to a.
    let cc = DVec2::new(
        ac.y * ab.length_squared() - ab.y * ac.length_squared(),
        ab.x * ac.length_squared() - ac.x * ab.length_squared(),
    ) / d;
    let radius = cc.length();
    if radius <= REFINE_RATIO * l {
        return None;
    }
    let mid = 0.5 * ab;
    // The unit normal of the shortest edge towards the third corner.
    let mut normal = ab.perp() / l;
    if normal.dot(ac - mid) < 0.0 {
        normal = -normal;
    }
    // The apex over the edge whose triangle has radius-edge ratio exactly REFINE_RATIO.
    let height = (REFINE_RATIO * REFINE_RATIO * l * l - 0.25 * l * l).sqrt() + REFINE_RATIO * l;
    let centre_height = (cc - mid).dot(normal);
    let at = if centre_height <= height { cc } else { mid + height * normal };
    Some((a + at, 0.5 * l))
}

/// Boundary edges bucketed on a square grid, to find the edges near a point.
struct EdgeGrid {
    origin: DVec2,
    cell: f64,
    size: (usize, usize),
    buckets: Vec<Vec<usize>>,
}

impl EdgeGrid {
    fn new(region: &RegionInput, cell: f64) -> EdgeGrid {
        let (lo, hi) = bounding_box(region.points);
        let size = (((hi.x - lo.x) / cell) as usize + 1, ((hi.y - lo.y) / cell) as usize + 1);
        let mut grid = EdgeGrid { origin: lo, cell, size, buckets: vec![Vec::new(); size.0 * size.1] };
        for (e, &[a, b]) in region.edges.iter().enumerate() {
            let (p, q) = (region.points[a], region.points[b]);
            let (i0, j0) = grid.cell_of(p.min(q));
            let (i1, j1) = grid.cell_of(p.max(q));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    grid.buckets[j * size.0 + i].push(e);
                }
            }
        }
        grid
    }

    fn cell_of(&self, p: DVec2) -> (usize, usize) {
        let c = (p - self.origin) / self.cell;
        let clamp = |x: f64, n: usize| (x.max(0.0) as usize).min(n - 1);
        (clamp(c.x, self.size.0), clamp(c.y, self.size.1))
    }

    /// Whether some boundary edge passes within `r` of `p`.
    fn within(&self, region: &RegionInput, p: DVec2, r: f64) -> bool {
        let (i0, j0) = self.cell_of(p - DVec2::splat(r));
        let (i1, j1) = self.cell_of(p + DVec2::splat(r));
        (j0..=j1).any(|j| {
            (i0..=i1).any(|i| {
                self.buckets[j * self.size.0 + i].iter().any(|&e| {
                    let [a, b] = region.edges[e];
                    segment_distance(p, region.points[a], region.points[b]) < r
                })
            })
        })
    }
}

/// The smallest and largest coordinates (infinite, the wrong way round, for no points).
fn bounding_box(points: &[DVec2]) -> (DVec2, DVec2) {
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (lo, hi)
}

fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 { ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + t * ab)
}

fn sorted(mut t: [u32; 3]) -> [u32; 3] {
    t.sort_unstable();
    t
}

/// The faces of `cdt` that lie left of the directed boundary edges `left` (pool ids, as `ids`
/// maps spade's vertex handles), as counter-clockwise pool-id triangles in spade's face order.
///
/// The triangulation covers the convex hull; the region is decided by topology, not by testing
/// points against polygons: spade's faces are counter-clockwise, so a face holding the boundary
/// edge u -> v lies on its left and one holding v -> u on its right. (A centroid test misjudges
/// the slivers between a contour's collinear boundary points.) Faces with no boundary edge take
/// the side of their neighbours across edges that are not boundary edges.
fn faces_left_of(cdt: &Cdt, ids: &[u32], left: &HashSet<(u32, u32)>) -> Vec<[u32; 3]> {
    let id_of = |h: FixedVertexHandle| ids[h.index()];
    let faces: Vec<_> = cdt.fixed_inner_faces().collect();
    // 1 inside, 0 outside, u8::MAX not yet known.
    let mut side = vec![u8::MAX; cdt.all_faces().len()];
    let mut queue = Vec::new();
    for &f in &faces {
        let mut verdict: Option<bool> = None;
        for e in cdt.face(f).adjacent_edges() {
            let (u, v) = (id_of(e.from().fix()), id_of(e.to().fix()));
            let mut judge = |ok: bool| verdict = Some(verdict.unwrap_or(true) && ok);
            if left.contains(&(u, v)) {
                judge(true);
            }
            if left.contains(&(v, u)) {
                judge(false);
            }
        }
        if let Some(inside) = verdict {
            side[f.index()] = inside as u8;
            queue.push(f);
        }
    }
    while let Some(f) = queue.pop() {
        for e in cdt.face(f).adjacent_edges() {
            let (u, v) = (id_of(e.from().fix()), id_of(e.to().fix()));
            if left.contains(&(u, v)) || left.contains(&(v, u)) {
                continue;
            }
            if let Some(g) = e.rev().face().as_inner() {
                if side[g.fix().index()] == u8::MAX {
                    side[g.fix().index()] = side[f.index()];
                    queue.push(g.fix());
                }
            }
        }
    }
    faces.iter().filter(|f| side[f.index()] == 1).map(|&f| cdt.face(f).vertices().map(|v| id_of(v.fix()))).collect()
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// Inserts `p` under pool id `id`; `None` when spade cannot represent it (NaN, infinite, or
/// beyond its coordinate range). A coordinate so small that spade would refuse it (below about
/// 1.8e-43 in magnitude, but not zero) is inserted as zero, which it is at any scale a cap is
/// drawn at; the returned points keep their exact coordinates.
fn insert(cdt: &mut Cdt, ids: &mut Vec<u32>, p: DVec2, id: u32) -> Option<FixedVertexHandle> {
    let snap = |v: f64| if v != 0.0 && v.abs() < spade::MIN_ALLOWED_VALUE { 0.0 } else { v };
    let h = cdt.insert(Point2::new(snap(p.x), snap(p.y))).ok()?;
    let idx = h.index();
    if idx >= ids.len() {
        ids.resize(idx + 1, u32::MAX);
    }
    ids[idx] = id;
    Some(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: usize, r: f64, first: u32) -> (Vec<DVec2>, Vec<u32>) {
        let pts = (0..n)
            .map(|j| {
                let a = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
                DVec2::new(1.0 + r * a.cos(), -2.0 + r * a.sin())
            })
            .collect();
        (pts, (first..first + n as u32).collect())
    }

    fn area(tris: &[[u32; 3]], pos: &dyn Fn(u32) -> DVec2) -> f64 {
        tris.iter()
            .map(|t| {
                let (a, b, c) = (pos(t[0]), pos(t[1]), pos(t[2]));
                0.5 * (b - a).perp_dot(c - a)
            })
            .sum()
    }

    #[test]
    fn disk_covers_the_polygon_ccw_with_good_triangles() {
        let n = 64;
        let (pts, ids) = ring(n, 5.0, 0);
        let cap = CapInput { center: DVec2::new(1.0, -2.0), outer: (&pts, &ids), inner: None };
        let out = triangulate_cap(&cap, n as u32).unwrap();
        let all: Vec<DVec2> = pts.iter().chain(&out.new_points).copied().collect();
        let pos = |i: u32| all[i as usize];
        let polygon_area = 0.5 * n as f64 * 25.0 * (2.0 * std::f64::consts::PI / n as f64).sin();
        let a = area(&out.triangles, &pos);
        assert!((a - polygon_area).abs() < 1e-9 * polygon_area, "{a} vs {polygon_area}");
        for t in &out.triangles {
            let (p, q, r) = (pos(t[0]), pos(t[1]), pos(t[2]));
            let signed = 0.5 * (q - p).perp_dot(r - p);
            assert!(signed > 0.0);
            // Minimum angle above 20 degrees: no needles.
            for (u, v, w) in [(p, q, r), (q, r, p), (r, p, q)] {
                let ang = (v - u).angle_to(w - u).abs().to_degrees();
                assert!(ang > 20.0, "angle {ang}");
            }
        }
        // Every boundary edge is used by exactly one triangle.
        for j in 0..n as u32 {
            let e = (j, (j + 1) % n as u32);
            let uses = out.triangles.iter().filter(|t| (0..3).any(|k| (t[k], t[(k + 1) % 3]) == e)).count();
            assert_eq!(uses, 1);
        }
    }

    #[test]
    fn annulus_area_and_boundary_use() {
        let n = 48;
        let (op, oi) = ring(n, 6.0, 0);
        let (ip, ii) = ring(n, 4.0, n as u32);
        let cap = CapInput { center: DVec2::new(1.0, -2.0), outer: (&op, &oi), inner: Some((&ip, &ii)) };
        let out = triangulate_cap(&cap, 2 * n as u32).unwrap();
        let all: Vec<DVec2> = op.iter().chain(&ip).chain(&out.new_points).copied().collect();
        let pos = |i: u32| all[i as usize];
        let s = (2.0 * std::f64::consts::PI / n as f64).sin();
        let expected = 0.5 * n as f64 * (36.0 - 16.0) * s;
        let a = area(&out.triangles, &pos);
        assert!((a - expected).abs() < 1e-9 * expected);
        // Inner ring edges are used in reverse (the hole is on their left).
        for j in 0..n as u32 {
            let e = (n as u32 + (j + 1) % n as u32, n as u32 + j);
            assert!(out.triangles.iter().any(|t| (0..3).any(|k| (t[k], t[(k + 1) % 3]) == e)));
        }
    }

    /// The quality measure of the solids' cap tests: 4 sqrt(3) area / sum of squared edges.
    fn quality(p: DVec2, q: DVec2, r: DVec2) -> f64 {
        let area = 0.5 * (q - p).perp_dot(r - p);
        4.0 * 3f64.sqrt() * area / ((q - p).length_squared() + (r - q).length_squared() + (p - r).length_squared())
    }

    /// A disk with a hole (n-gons of radii 5 and 2), optionally with some sides split into
    /// collinear pieces down to 1/500 of the spacing, as booleans leave a cap: the triangulation,
    /// all its points and the number of boundary edges.
    fn annulus_region(n: usize, fractions: &[f64]) -> (Vec<DVec2>, Vec<[usize; 2]>, f64, CapOutput) {
        let mut points = Vec::new();
        let mut edges = Vec::new();
        let ring = |r: f64, ccw: bool, points: &mut Vec<DVec2>, edges: &mut Vec<[usize; 2]>| {
            let start = points.len();
            let corner = |j: usize| {
                let a = TAU * j as f64 / n as f64;
                DVec2::new(0.3 + r * a.cos(), -0.7 + r * a.sin())
            };
            for j in 0..n {
                let (a, b) = (corner(j), corner(j + 1));
                points.push(a);
                if j % 3 == 0 {
                    for f in fractions {
                        points.push(a + f * (b - a));
                    }
                }
            }
            let count = points.len() - start;
            for k in 0..count {
                let (a, b) = (start + k, start + (k + 1) % count);
                edges.push(if ccw { [a, b] } else { [b, a] });
            }
        };
        ring(5.0, true, &mut points, &mut edges);
        ring(2.0, false, &mut points, &mut edges);
        let ids: Vec<u32> = (0..points.len() as u32).collect();
        let spacing = TAU * 5.0 / n as f64;
        let region = RegionInput { points: &points, ids: &ids, edges: &edges, spacing };
        let out = triangulate_region(&region, points.len() as u32).expect("a valid region");
        let all: Vec<DVec2> = points.iter().chain(&out.new_points).copied().collect();
        (all, edges, spacing, out)
    }

    /// Every boundary edge is kept once, on its left, and the area is exact, with or without
    /// split sides. Without splits (the solids' caps once their rim splits are removed) no
    /// triangle is worse than the solids' cap threshold and the triangles are about as many as
    /// equilateral ones of the spacing. With splits the graded refinement still leaves slivers
    /// at the shortest pieces (today about 0.005), which is why the solids remove the splits
    /// before they re-triangulate a cap.
    #[test]
    fn region_keeps_its_boundary_and_is_well_shaped_without_splits() {
        let n = 40;
        let s = (TAU / n as f64).sin();
        let expected = 0.5 * n as f64 * (25.0 - 4.0) * s;
        for fractions in [&[][..], &[0.002, 0.31, 0.9977][..]] {
            let (all, edges, spacing, out) = annulus_region(n, fractions);
            let pos = |i: u32| all[i as usize];
            let a = area(&out.triangles, &pos);
            assert!((a - expected).abs() < 1e-12 * expected, "{fractions:?}: {a} vs {expected}");
            for &[a, b] in &edges {
                let e = (a as u32, b as u32);
                let uses = out.triangles.iter().filter(|t| (0..3).any(|k| (t[k], t[(k + 1) % 3]) == e)).count();
                assert_eq!(uses, 1, "{fractions:?}: boundary edge {e:?}");
            }
            let worst = out.triangles.iter().map(|t| quality(pos(t[0]), pos(t[1]), pos(t[2]))).fold(1.0, f64::min);
            assert!(worst > 0.0, "{fractions:?}: minimum quality {worst}");
            if fractions.is_empty() {
                assert!(worst > 0.3, "minimum quality {worst}");
                let equilateral = 0.433 * spacing * spacing;
                assert!(
                    (out.triangles.len() as f64) < 2.0 * expected / equilateral,
                    "{} triangles",
                    out.triangles.len()
                );
            }
        }
    }

    /// Boundary edges that cross in the plane cannot be kept: the region is refused, not
    /// triangulated differently.
    #[test]
    fn region_with_crossing_edges_is_refused() {
        let points = [DVec2::new(0.0, 0.0), DVec2::new(1.0, 1.0), DVec2::new(1.0, 0.0), DVec2::new(0.0, 1.0)];
        let ids = [0, 1, 2, 3];
        let edges = [[0, 1], [1, 2], [2, 3], [3, 0]];
        let region = RegionInput { points: &points, ids: &ids, edges: &edges, spacing: 0.3 };
        assert!(triangulate_region(&region, 4).is_none());
    }

    #[test]
    fn bad_caps_and_regions_are_refused_not_panicked_on() {
        let (pts, ids) = ring(16, 5.0, 0);
        fn disk<'a>(outer: (&'a [DVec2], &'a [u32])) -> CapInput<'a> {
            CapInput { center: DVec2::new(1.0, -2.0), outer, inner: None }
        }
        assert_eq!(triangulate_cap(&disk((&[], &[])), 0).err(), Some(CapError::TooFewPoints { points: 0 }));
        assert!(matches!(triangulate_cap(&disk((&pts, &ids[..3])), 0), Err(CapError::CountMismatch { .. })));
        let mut nan = pts.clone();
        nan[3].x = f64::NAN;
        assert!(matches!(triangulate_cap(&disk((&nan, &ids)), 0), Err(CapError::BadPoint { .. })));
        let mut huge = pts.clone();
        huge[2] = DVec2::new(1e70, 0.0);
        assert!(matches!(triangulate_cap(&disk((&huge, &ids)), 0), Err(CapError::BadPoint { .. })));
        let centre = vec![DVec2::new(1.0, -2.0); 16];
        assert_eq!(triangulate_cap(&disk((&centre, &ids)), 0).err(), Some(CapError::ZeroSize));
        let (ip, ii) = ring(8, 4.0, 16);
        let annulus = CapInput { center: DVec2::new(1.0, -2.0), outer: (&pts, &ids), inner: Some((&ip, &ii)) };
        assert!(matches!(
            triangulate_cap(&annulus, 24),
            Err(CapError::CountMismatch { what: "inner ring points", .. })
        ));
        assert!(matches!(triangulate_cap(&disk((&pts, &ids)), u32::MAX - 3), Err(CapError::IdOverflow { .. })));
        // A tiny but non-zero centre offset is below what spade represents; it is inserted as 0.
        let tiny = CapInput { center: DVec2::new(1e-50, 0.0), ..disk((&pts, &ids)) };
        let (tp, _) = ring(16, 5.0, 0);
        let moved: Vec<DVec2> = tp.iter().map(|p| *p - DVec2::new(1.0, -2.0)).collect();
        assert!(triangulate_cap(&CapInput { outer: (&moved, &ids), ..tiny }, 16).is_ok());

        let edges: Vec<[usize; 2]> = (0..16).map(|k| [k, (k + 1) % 16]).collect();
        let region = |ids: &'static [u32], edges: &[[usize; 2]], spacing: f64| {
            triangulate_region(&RegionInput { points: &pts, ids, edges, spacing }, 16).is_some()
        };
        let ids16: &'static [u32] = &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15];
        assert!(region(ids16, &edges, 1.0));
        assert!(!region(&ids16[..4], &edges, 1.0));
        assert!(!region(ids16, &[[0, 16]], 1.0));
        assert!(!region(ids16, &edges, 0.0));
        // A lattice of about 1e20 points is refused before it is laid.
        assert!(!region(ids16, &edges, 1e-9));
    }
}
