//! Branching vessels: the aorto-iliac bifurcation.
//!
//! The aorta is swept as before (`sweep::build_model`, every layer, thrombus and sac shape
//! included) and cut at a ring of its straight, round end (the joint); from there a junction
//! block takes over:
//!
//! 1. The lumen is an implicit surface ([`implicit`]): the aorta's and the daughters'
//!    capsules joined by a round union, tangent-continuous, the carina rounded with the crotch
//!    radius.
//! 2. Its wall is sampled as three structured tubes glued along three arcs ([`tubes`]), with
//!    the aorta's own rays at the joint, so the joint ring's vertices are the sweep's.
//! 3. Every wall boundary is the lumen wall carried along the flow lines of the lumen
//!    function's gradient by the layer stack's thickness at the joint (`walls`):
//!    straight normals wherever one canal alone is near, curving gently through the crotch.
//!    Flow lines do not cross, so layers cannot; every offset triangle is also checked to keep
//!    its orientation.
//! 4. Each region is the aorta's part of it (the sweep's triangles up to the joint) and the
//!    block's tube triangles and outlet caps, on one vertex pool, so interfaces share vertices.
//!
//! Every region is then proved closed and oriented (`check_closed_oriented`) and the outer
//! wall free of self-intersections (exact predicates), or the build fails with a
//! [`BranchError`] that names the value and the limit.

pub mod implicit;
mod splice;
pub mod tubes;
mod walls;

pub use splice::attach;

use aneumesh_core::Region;
use glam::DVec3;

/// The two common iliacs: lumen radius at the origin, angle from the aortic axis (degrees,
/// in the plane of the aorta's section normal, the left one towards +normal), length from the
/// bifurcation point along the axis; left first. The rounding radius at the carina (by default
/// the wall's thickness plus a quarter of the smaller iliac radius).
#[derive(Clone, Debug, PartialEq)]
pub struct Iliacs {
    pub radius: [f64; 2],
    pub angle_deg: [f64; 2],
    pub length: [f64; 2],
    pub crotch_radius: Option<f64>,
}

/// The default crotch radius for a wall of thickness `wall` and iliacs of radii `radius`.
pub fn default_crotch_radius(wall: f64, radius: [f64; 2]) -> f64 {
    wall + 0.25 * radius[0].min(radius[1])
}

/// Angles from the aortic axis the junction accepts, per daughter (degrees).
pub const ANGLE_RANGE: (f64, f64) = (5.0, 80.0);

/// The branched model: one vertex pool and the closed region surfaces on it, lumen first.
#[derive(Clone, Debug)]
pub struct Branched {
    pub positions: Vec<DVec3>,
    pub regions: Vec<BranchedRegion>,
    pub summary: Summary,
}

/// One region's closed surface on the branched pool.
#[derive(Clone, Debug)]
pub struct BranchedRegion {
    pub region: Region,
    pub triangles: Vec<[u32; 3]>,
    pub face_ids: Vec<u32>,
    /// The first of the junction block's triangles: those before it are the aorta's sweep up to
    /// the joint ring.
    pub junction_from: usize,
}

/// What the junction was built with, for the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The bifurcation point (the aorta's axis at its end).
    pub point: DVec3,
    /// The daughters' unit directions, left then right, and the aorta's flow direction.
    pub directions: [DVec3; 2],
    pub aorta_tangent: DVec3,
    /// The iliacs' radii and lengths, left then right.
    pub radii: [f64; 2],
    pub lengths: [f64; 2],
    /// The aorta's arc length at the joint ring, where the junction block starts.
    pub joint_s: f64,
    /// The aorta's lumen radius at the junction.
    pub aorta_radius: f64,
    /// Where each daughter is an exact tube again (arc length from the point).
    pub straight_from: [f64; 2],
    /// Total wall thickness carried into the daughters.
    pub wall_thickness: f64,
    /// The crotch radius used.
    pub crotch_radius: f64,
    /// The spine's length from the aorta's axis to each iliac's (where the turn starts before
    /// the point and ends after it).
    pub turn_length: f64,
    /// Rings of the block's tubes (aorta, left, right).
    pub rings: [usize; 3],
}

/// Why a bifurcation could not be built: bad input (exit 2) or a geometry that cannot be
/// built from valid numbers (exit 1).
#[derive(Clone, Debug, PartialEq)]
pub enum BranchError {
    /// `field` = `value` is outside what the junction can take; `reason` says the limit.
    Input { field: String, value: String, reason: String },
    /// The junction came out invalid (an offset wall folding, surfaces meeting).
    Geometry(String),
}

impl BranchError {
    pub fn is_input(&self) -> bool {
        matches!(self, BranchError::Input { .. })
    }

    fn input(field: &str, value: impl std::fmt::Display, reason: impl Into<String>) -> BranchError {
        BranchError::Input { field: field.into(), value: value.to_string(), reason: reason.into() }
    }
}

impl std::fmt::Display for BranchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BranchError::Input { field, value, reason } => write!(f, "{field} = {value}: {reason}"),
            BranchError::Geometry(m) => write!(f, "the bifurcation cannot be built: {m}"),
        }
    }
}

impl std::error::Error for BranchError {}
