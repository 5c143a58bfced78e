//! # aneumesh
//!
//! Simulation-ready geometry of abdominal aortic aneurysms: closed, conforming, tagged layer
//! surfaces (lumen, thrombus, wall layers) and one conforming, tagged volume mesh of all of
//! them, from AneuPy's idealized parameters or shape descriptors, manual sections, or a
//! patient's centerline and area profiles. Lengths are in millimetres.
//!
//! This crate is the workspace's API boundary: the command-line tool and the Python package
//! are two thin front ends over it. A [`Request`] (a mode with its inputs, and [`Options`])
//! goes in; a [`Build`] (region surfaces, the optional volume mesh, a typed [`Report`], and
//! every file's bytes) comes out. Nothing here parses arguments, and nothing touches a file
//! except [`Build::write`] and the readers of [`inputs`].
//!
//! ```
//! use aneumesh::{build, ModelRequest, Idealized, Options, Request};
//!
//! // AneuPy's default idealized aneurysm with a 2 mm thrombus, coarse for speed.
//! let idealized = Idealized { wall_thickness_ilt: Some(2.0), ..Idealized::default() };
//! let options = Options { edge_length: 3.0, ..Options::default() };
//! let request = Request { model: ModelRequest::Idealized(idealized), options };
//! let built = build(&request)?;
//!
//! let lumen = &built.surfaces()[0];
//! assert_eq!(lumen.region, "lumen");
//! let report = built.report();
//! let volume = report.regions[0].volume;
//! assert!((volume - report.regions[0].loft_volume.unwrap()).abs() < 0.01 * volume);
//! // The same request as the CLI's arguments.
//! assert_eq!(request.to_argv(), ["idealized", "--wall-thickness-ilt", "2", "--edge-length", "3"]);
//! # Ok::<(), aneumesh::Error>(())
//! ```
#![warn(missing_docs)]

pub mod accuracy;
mod argv;
mod branched;
pub mod budget;
mod cad;
mod cases;
pub mod cohort;
mod encode;
mod error;
pub mod inputs;
mod names;
mod pipeline;
pub mod preview;
mod regions;
pub mod report;
mod request;
mod sections;
pub mod simvascular;
mod solids;
mod wall_layers;

/// Tagged meshes, as the surfaces and the volume mesh hold them.
pub use aneumesh_core::{TriMesh, VolumeMesh};
/// Section orientation of the patient mode.
pub use centerline::FrameMode;
pub use error::{short, short_numbers, Error, Result};
pub use names::Named;
pub use pipeline::{build, build_here, thread_pool, Build, OutDir, RegionSurface, MAX_THREADS};
pub use report::Report;
pub use request::{
    Format, Idealized, IliacsRequest, InpHexType, ModelRequest, Options, Patient, PatientSources, Request, Sections,
    SimVascular, SvSection, Units, Vmtk, VMTK_RADIUS_ARRAY,
};
/// What a patient's area profiles are read against.
pub use sweep::cases::ProfileAxis;
/// Region naming schemes of the idealized mode.
pub use sweep::cases::RegionSet;
/// Interpolation of sections between stations.
pub use sweep::Interp;
/// The element kinds of a volume mesh.
pub use tetmesh::Element;
