//! Conforming, tagged volume meshes of the layered sweep: one mesh of every region, shared
//! nodes on every interface, linear or quadratic tetrahedra or hexahedra, and their quality.
//!
//! Architecture invariant: the mesher reads a `sweep::Model` (the rings, frames and radii of the
//! sampled loft) and the `Loft` itself (for curved quadratic nodes); it never searches for
//! neighbours or intersections, because the structure of the sweep gives them.

pub mod error;
pub mod layers;
pub mod mesher;
pub mod quality;

pub use error::MeshError;
pub use mesher::{estimate_size, ilt_thickness, mesh_volume, BoundaryLayer, Element, MeshSize, VolumeOptions};

impl aneumesh_core::Named for Element {
    const FIELD: &'static str = "volume";
    const NAMES: &'static [(&'static str, Self)] =
        &[("tet4", Element::Tet4), ("tet10", Element::Tet10), ("hex8", Element::Hex8)];
}
