//! The sweep: cross-sections placed along a centerline, interpolated by an exact shape-
//! preserving loft, sampled straight into triangulated layer surfaces that share vertices, and
//! assembled into closed, tagged region solids.
//!
//! Architecture invariant: the sweep knows centerlines (via the `centerline` crate) and mesh
//! types (via `aneumesh-core`), never files or command lines.

pub mod by_descriptors;
pub mod caps;
pub mod cases;
pub mod descriptors;
pub mod error;
pub mod interp;
pub mod loft;
pub mod model;
pub mod nurbs;
mod overlap;
pub mod planes;

pub mod section;

pub use error::SweepError;
pub use interp::{Hermite, Interp};
pub use loft::Loft;
pub use model::{build_model, LayerStack, Model, RegionSurface, Resolution};
pub use section::{Shape, Station};

impl aneumesh_core::Named for cases::RegionSet {
    const FIELD: &'static str = "regions";
    const NAMES: &'static [(&'static str, Self)] = &[
        ("layered", cases::RegionSet::Layered),
        ("wall", cases::RegionSet::Wall),
        ("aneupy", cases::RegionSet::Aneupy),
    ];
}

impl aneumesh_core::Named for Interp {
    const FIELD: &'static str = "interp";
    const NAMES: &'static [(&'static str, Self)] = &[("pchip", Interp::Pchip), ("c2", Interp::C2)];
}
