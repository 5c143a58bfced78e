//! CAD export of aneumesh's lofted solids: NURBS tube surfaces in Hermite form (`tube`), closed
//! B-rep solids built from them (`brep`), and their STEP AP214 (`step`) and IGES 5.3 (`iges`)
//! files.
//!
//! Architecture invariant: pure, surfaces in and bytes out; depends on `aneumesh-core` and
//! `glam` only (the library converts the sweep's loft into [`tube::Tube`]s).

pub mod brep;
pub mod iges;
pub mod num;
pub mod nurbs;
pub mod step;
pub mod tube;

pub use brep::{layer_solid, Solid};
pub use tube::{Plane, Tube};
