//! Core types shared by every aneumesh crate: the triangle mesh, region and face tags, the one
//! place where tolerances live, and the invariant checks run between pipeline stages.
//!
//! Architecture invariant: this crate knows nothing of centerlines, sweeps or files. It is pure
//! data and checks, so every other crate may depend on it and it depends on none of them.

pub mod bounds;
pub mod check;
pub mod intersect;
pub mod mesh;
pub mod names;
pub mod restrict;
pub mod tags;
pub mod tolerance;
pub mod volume;

pub use check::{check_closed_oriented, CheckError, SurfaceStats};
pub use mesh::TriMesh;
pub use names::Named;
pub use tags::{Branch, FaceTag, Region, GMSH_VOLUME_OFFSET, MAX_FACE_ID};
pub use tolerance::Tolerances;
pub use volume::{CellBlock, CellKind, FaceBlock, FaceKind, VolumeMesh};

/// Re-exported so that downstream crates name one vector type.
pub use glam::DVec3;
