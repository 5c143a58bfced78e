//! Robust booleans of closed triangle meshes: union, difference, intersection, and a plane cut.
//!
//! # The algorithm
//!
//! 1. **Validate** both inputs: finite coordinates, closed, edge- and vertex-manifold, outward
//!    oriented, no zero-area triangles (the checks of `aneumesh_core::check_closed_oriented`,
//!    done on a counting-sorted edge list that also gives the topology, with an exact
//!    collinearity test), and build each one's edge topology (module `prepare`).
//! 2. **Broad phase**: a bounding-volume hierarchy over B's triangles, queried in parallel by
//!    each triangle of A; candidates are sorted so nothing downstream depends on threads.
//! 3. **Narrow phase** (module `narrow`): each candidate pair is decided with orientation
//!    predicates that are exact (the `robust` crate, module `predicates`; [`orient3`] is the one
//!    exported for checking results) except within the snap distance
//!    ([`merge_distance`], that is `aneumesh_core::Tolerances::boolean_snap`, times the inputs' size), where they are zero: a vertex within it of a
//!    plane, an edge line or a vertex of the other input lies on it, and two triangles whose
//!    corners all lie on each other's planes are coplanar. Faces that coincide only up to
//!    rounding (copies rotated or translated together) thus coincide for every decision, as
//!    exactly coincident ones do. Every intersection point is *named* by the
//!    simplices of A and of B whose relative interiors contain it (an edge of A crossing a
//!    triangle of B, two crossing edges, or an existing vertex lying on the other surface), so
//!    adjacent triangles share the very same point; its coordinates are computed once from the
//!    name, in f64. Coplanar pairs (the shared end caps of nested tubes) are decided in 2D in
//!    their common plane and record whether their normals agree.
//! 4. **Retriangulation** (module `retri`): every triangle with points on it is split by spade's
//!    constrained Delaunay triangulation in its dominant-axis projection, with its edges (and the
//!    points on them, in one canonical order) and its intersection segments as constraints.
//! 5. **Classification**: pieces lying on a coplanar triangle of the other input are recognised
//!    from the points' names alone (all three corners in that triangle's closure) and tagged
//!    "on, same" or "on, opposite". The remaining pieces are flood-filled into patches across
//!    edges that are not intersection segments (untouched regions join through the inputs' own
//!    edges, so a whole untouched component is one patch), and each patch is classified once by
//!    the exact winding number of the other surface about one of its own input vertices (a
//!    symbolically perturbed ray, so no tie ever needs an epsilon).
//! 6. **Selection and assembly**: A's pieces outside B and B's pieces outside A for the union;
//!    both insides for the intersection; A's outside and B's inside, reversed, for A - B. A
//!    coincident piece is kept once (A's copy) when normals agree for the union and the
//!    intersection, dropped for the difference, and kept only for the difference when normals
//!    are opposite. Points where the inputs merely touch are split into one copy per fan of
//!    triangles (see [`Boolean`]).
//!
//! Every decision is an exact sign (snapped to zero within the snap distance) or a comparison of
//! names. The one inexact step is rounding constructed points to f64 (a few ulps); the crate's
//! one tolerance, [`merge_distance`], is the snap distance above and also merges a constructed
//! point that rounds that close to another point of the same triangle (exactly coincident ones
//! are merged too), so the 2D retriangulation never sees two points in the wrong order. If rounding still defeats the retriangulation, or the final check of the
//! triangles near the intersection curves fails, the boolean reports [`CsgError::Robustness`]
//! rather than returning a broken mesh.
//!
//! **Architecture invariant:** depends on `aneumesh-core` only; never reads files.
//!
//! # What this crate exports
//!
//! The pipeline's stages are private modules; callers get [`boolean`] and [`cut`] with their
//! types ([`Op`], [`Boolean`], [`Source`], [`CsgError`]), the expression language over named
//! solids ([`expr`]), the clean-up of rims split by booleans of touching solids ([`cleanup`]), the tolerance [`merge_distance`], and
//! the exact predicate [`orient3`] (so a test can check an output corner against its source
//! triangle's plane with the very sign the boolean decides by). [`shapes`] holds test solids for
//! the crate's integration tests and benchmark example; it is not part of the boolean.

mod bvh;
pub mod cleanup;
mod engine;
pub mod expr;
mod narrow;
pub mod nary;
mod predicates;
mod prepare;
mod retri;
pub mod shapes;

pub use engine::merge_distance;
pub use predicates::orient3;

use aneumesh_core::TriMesh;
use glam::DVec3;
use std::fmt;

/// The boolean operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Op {
    /// Points in A or in B.
    Union,
    /// Points in A and not in B (A - B).
    Difference,
    /// Points in A and in B.
    Intersection,
}

impl aneumesh_core::Named for Op {
    const FIELD: &'static str = "op";
    const NAMES: &'static [(&'static str, Self)] =
        &[("union", Op::Union), ("difference", Op::Difference), ("intersection", Op::Intersection)];
}

/// Where an output triangle came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Source {
    /// 0 for A, 1 for B.
    pub input: u8,
    /// Index of the input triangle the output triangle is a piece of.
    pub face: u32,
}

/// A boolean's result.
///
/// The mesh is closed, edge- and vertex-manifold, outward oriented, with no zero-area triangles,
/// and its `face_ids` are those of the input triangles the pieces came from. Where the two
/// inputs only touch (a vertex on a vertex, an edge along an edge) the result keeps the solids
/// separate: the touching point gets one vertex per fan of triangles around it, all with the
/// same coordinates, so each fan is manifold (such copies are the only place where the output's
/// triangles touch without sharing a vertex index). An empty result is an empty mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Boolean {
    pub mesh: TriMesh,
    /// One per output triangle.
    pub provenance: Vec<Source>,
}

/// Why a boolean could not be computed.
#[derive(Clone, Debug, PartialEq)]
pub enum CsgError {
    /// An input is not a valid closed solid boundary.
    ///
    /// How to fix: the message names the input (A, B) and the defect; repair the mesh (close
    /// holes, fix orientation, remove degenerate triangles) or build it with aneumesh.
    Invalid { input: &'static str, problem: String },
    /// Rounded intersection points of the named input could not be triangulated consistently
    /// (`defects` triangles affected). This is a limitation, not a user error.
    ///
    /// How to fix: perturb one input slightly (a rotation by 1e-9 rad) and report the case.
    Robustness { input: &'static str, defects: u32 },
    /// A cut plane with a zero or non-finite normal or origin, or one whose enclosing prism
    /// around the input cannot be built (coordinates too large to carry).
    ///
    /// How to fix: give a finite origin and a non-zero normal.
    BadPlane(String),
    /// An input intersects itself: its triangles `triangles.0` and `triangles.1` cross or touch
    /// other than along what they share (decided by
    /// `aneumesh_core::intersect::find_self_intersections`, exact predicates). Such a surface
    /// bounds some points twice, and no boolean of it is a solid's boundary.
    ///
    /// How to fix: the input is two or more overlapping solids in one file (union them first,
    /// one boolean each), or a surface that folds through itself (rebuild it).
    SelfIntersecting { input: &'static str, triangles: (u32, u32) },
}

impl fmt::Display for CsgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CsgError::Invalid { input, problem } => write!(f, "input {input} is not a closed solid: {problem}"),
            CsgError::Robustness { input, defects } => write!(
                f,
                "{defects} triangles of {} could not be retriangulated consistently after rounding \
                 intersection points; perturb an input slightly and report the case",
                if input.len() == 1 { format!("input {input}") } else { input.to_string() }
            ),
            CsgError::BadPlane(m) => write!(f, "bad cut plane: {m}"),
            CsgError::SelfIntersecting { input, triangles: (i, j) } => {
                write!(f, "input {input} intersects itself: its triangles {i} and {j} cross; {SELF_INTERSECTING_FIX}")
            }
        }
    }
}

impl std::error::Error for CsgError {}

/// How to fix a self-intersecting input, for messages.
pub const SELF_INTERSECTING_FIX: &str = "a boolean needs each input to be the boundary of one solid: \
     an STL holding overlapping solids must be unioned one pair at a time first, and a surface \
     that folds through itself must be rebuilt";

/// The boolean `op` of the solids bounded by `a` and `b` (see [`Boolean`] for what the result
/// guarantees). Inputs must be closed, manifold, outward oriented and free of
/// self-intersections; all of it is checked. Self-intersections are searched with
/// `aneumesh_core::intersect::find_self_intersections` (exact predicates) among the triangles
/// that can reach the result: all of an input for the union, only those whose box meets the
/// other input's box where the op drops what lies outside the other solid (A for the
/// intersection, B for the intersection and the difference); a crossing among the others
/// leaves the result as it would be without it. A self-intersection is
/// [`CsgError::SelfIntersecting`]. An empty mesh is accepted as the empty solid.
pub fn boolean(a: &TriMesh, b: &TriMesh, op: Op) -> Result<Boolean, CsgError> {
    let (pa, pb) = rayon::join(|| prepare::prepare(a, "A"), || prepare::prepare(b, "B"));
    let (pa, pb) = (pa?, pb?);
    // The other solid's box, widened well past the snap band (within it a triangle may count
    // as lying on the other surface): nothing outside it can be kept where the op drops what
    // lies outside the other solid.
    let scale = [a, b]
        .iter()
        .filter_map(|m| m.bounds())
        .map(|(lo, hi)| lo.abs().max(hi.abs()).max_element())
        .fold(f64::MIN_POSITIVE, f64::max);
    let margin = DVec3::splat(4.0 * merge_distance() * scale);
    let check = |m: &TriMesh, which: &'static str, other: &TriMesh, restrict: bool| {
        if !restrict {
            return check_self(m, which, None);
        }
        match other.bounds() {
            Some((lo, hi)) => check_self(m, which, Some((lo - margin, hi + margin))),
            None => Ok(()),
        }
    };
    let (ra, rb) = rayon::join(
        || check(a, "A", b, matches!(op, Op::Intersection)),
        || check(b, "B", a, matches!(op, Op::Intersection | Op::Difference)),
    );
    ra?;
    rb?;
    engine::run(&pa, &pb, op)
}

/// [`boolean`] without the search for self-intersections, for inputs known to have none: the
/// results of booleans (which guarantee it) and solids checked once with
/// [`self_intersection`]. Everything else is validated as by [`boolean`]; an input that does
/// intersect itself gives a result that is not a solid's boundary.
pub fn boolean_trusted(a: &TriMesh, b: &TriMesh, op: Op) -> Result<Boolean, CsgError> {
    let (pa, pb) = rayon::join(|| prepare::prepare(a, "A"), || prepare::prepare(b, "B"));
    let (pa, pb) = (pa?, pb?);
    engine::run(&pa, &pb, op)
}

/// The first pair (in `find_self_intersections`' order) of triangles of `mesh` that intersect
/// each other, among those whose box meets `within` (all when `None`); `None` when there is
/// none. `mesh`'s triangles must refer to existing vertices.
pub fn self_intersection(mesh: &TriMesh, within: Option<(DVec3, DVec3)>) -> Option<(u32, u32)> {
    let Some((lo, hi)) = within else {
        return aneumesh_core::intersect::find_self_intersections(mesh, 1).first().copied();
    };
    let mut sub = TriMesh { positions: mesh.positions.clone(), ..TriMesh::new() };
    let mut index = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let p = tri.map(|v| mesh.positions[v as usize]);
        let (tlo, thi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
        if tlo.cmple(hi).all() && thi.cmpge(lo).all() {
            sub.push_triangle(*tri, 0);
            index.push(t as u32);
        }
    }
    let (i, j) = *aneumesh_core::intersect::find_self_intersections(&sub, 1).first()?;
    Some((index[i as usize], index[j as usize]))
}

fn check_self(mesh: &TriMesh, which: &'static str, within: Option<(DVec3, DVec3)>) -> Result<(), CsgError> {
    match self_intersection(mesh, within) {
        Some(triangles) => Err(CsgError::SelfIntersecting { input: which, triangles }),
        None => Ok(()),
    }
}

/// Cuts `a` by the plane through `origin` with normal `normal`, keeping the part on the side
/// opposite to `normal` (the normal points at what is removed, and is the outward normal of the
/// cap), and caps the cut with a planar triangulation whose triangles carry `cap_face_id`.
///
/// It is the intersection of `a` with a triangular prism whose top face is one large triangle
/// in the plane (so the cap lies in one exact plane, through the triangle's three rounded
/// corners) and which encloses the rest of `a`'s bounding box below the plane.
pub fn cut(a: &TriMesh, origin: DVec3, normal: DVec3, cap_face_id: u32) -> Result<Boolean, CsgError> {
    if !origin.is_finite() || !normal.is_finite() || normal.length_squared() == 0.0 {
        return Err(CsgError::BadPlane(format!("origin {origin:?}, normal {normal:?}")));
    }
    let Some((lo, hi)) = a.bounds() else {
        return Ok(Boolean::default());
    };
    let n = normal.normalize();
    // Every point of a's box lies within `r` of the origin, so a prism of circumradius well
    // above r and depth above r holds all of a below the plane.
    let r = (hi - lo).length() + (0.5 * (lo + hi) - origin).length() + 1.0;
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let big = 4.0 * r;
    let corner = |k: usize| {
        let ang = std::f64::consts::TAU * k as f64 / 3.0;
        origin + big * (ang.cos() * u + ang.sin() * v)
    };
    let top = [corner(0), corner(1), corner(2)];
    if top.iter().any(|p| p.abs().max_element() > 1e3 * prepare::MAX_COORD) {
        return Err(CsgError::BadPlane(format!(
            "the input (box {lo:?} to {hi:?}) is too large or too far from the origin {origin:?} to cut: coordinates reach past {:e} mm",
            prepare::MAX_COORD
        )));
    }
    let bottom = top.map(|p| p - 2.0 * r * n);
    let mut prism = TriMesh::new();
    prism.positions.extend_from_slice(&top);
    prism.positions.extend_from_slice(&bottom);
    // Top counter-clockwise about +n (u, v, n is right-handed), bottom reversed, three sides.
    prism.push_triangle([0, 1, 2], cap_face_id);
    prism.push_triangle([3, 5, 4], cap_face_id);
    for k in 0..3u32 {
        let m = (k + 1) % 3;
        prism.push_triangle([k, 3 + k, 3 + m], cap_face_id);
        prism.push_triangle([k, 3 + m, m], cap_face_id);
    }
    // The prism is this function's own: a defect of it (coordinates too large to build it) is
    // the plane's, and its pieces are the cap.
    let mut out = boolean(a, &prism, Op::Intersection).map_err(|e| match e {
        CsgError::Invalid { input: "B", problem } => CsgError::BadPlane(format!(
            "the prism that carries the cap cannot be built around the input ({problem}); the input's coordinates or its distance from the origin are too large"
        )),
        CsgError::Robustness { input: "B", defects } => CsgError::Robustness { input: "the cut's cap", defects },
        e => e,
    })?;
    // Only the top face can reach a's pieces: the rest of the prism is outside a's box.
    for (s, f) in out.provenance.iter().zip(out.mesh.face_ids.iter_mut()) {
        if s.input == 1 {
            *f = cap_face_id;
        }
    }
    Ok(out)
}
