//! File formats of aneumesh: the writers that turn a tagged [`TriMesh`] region surface into
//! bytes, and the staging that puts those bytes on disk.
//!
//! # What this crate owns
//!
//! Every file format of the project lives here, and a new one (Gmsh MSH, Abaqus INP, ...)
//! belongs here too. Today: binary and ASCII STL (one solid, or one solid per face tag as
//! snappyHexMesh reads patches), Wavefront OBJ with one group per face tag, legacy VTK and VTK
//! XML PolyData (`.vtp`) with the `ModelFaceID`, `GlobalNodeID` and `GlobalElementID` arrays
//! that SimVascular and svMultiPhysics read (each checked by hand to load in VTK 9.7).
//! One reader goes the other way: [`read_vtp`] reads VMTK centerlines (VTK XML PolyData
//! polylines with point and cell arrays) in every layout VTK's XML writer produces, and
//! [`read_pth`] and [`read_ctgr`] read SimVascular's XML paths (`.pth`) and segmentation contour
//! groups (`.ctgr`), returning the numbers as written (the caller scales them to millimetres).
//!
//! Architecture invariant: this crate and the CLI are the only crates that touch files. The
//! writers themselves are pure functions from a [`Surface`] to bytes, so they can be tested
//! without a file system and their output diffed byte for byte; only [`OutputSet::commit`]
//! and [`RunDir`] perform I/O.
//!
//! # Why atomic staging
//!
//! A run writes several files that only make sense together (one per region, whose interface
//! vertices share `GlobalNodeID`s). If a run failed half-way and left some new files next to
//! some old ones, a pipeline would silently mesh a mix of two models. [`OutputSet`] therefore
//! keeps every file of a run in memory and [`RunDir`] writes them into a fresh staging
//! directory beside the target, then swaps it with the target in one atomic exchange (Linux)
//! or two renames, removing the old run: the target holds exactly the old or the new run,
//! never a mix and never files of an older model. A folder that is not a run of aneumesh is
//! never replaced. Leftovers of killed writers are removed by the next run.
//! [`OutputSet::commit`] is the per-file variant for files added to a shared folder (a
//! cohort's manifests): each file appears old or complete.
//!
//! # Numbers and determinism
//!
//! Text formats print `f64` values with Rust's shortest round-trip formatting (whichever of the
//! `{}` and `{:e}` forms is shorter), which does not depend on the platform's C library or
//! locale: parsing a written number gives back the identical `f64`, and the same mesh gives
//! byte-identical files on every run and machine. Binary STL stores `f32` by definition; it is
//! the only place where coordinates are narrowed, and only at export.

use aneumesh_core::{FaceTag, TriMesh};
use std::fmt;

mod base64;
mod format;
mod num;
mod obj;
mod output;
pub mod read;
mod stl;
pub mod sv_read;
pub mod volume;
mod vtk;
mod vtkdata;
mod vtp_data;
pub mod vtp_read;

pub use format::Format;
pub use obj::obj;
pub use output::{
    abandon_staged, clean_stale_in, is_not_a_run_dir, remove_run, FileNameError, NotARunDir, OutputSet, RunDir,
    RUN_MARKER,
};
pub use stl::{stl_ascii, stl_binary};
pub use sv_read::{read_ctgr, read_pth, ContourGroup, PathPoint, SvContour, SvError, SvPath};
pub use vtk::{vtk_legacy, vtp};
pub use vtp_read::{read_vtp, DataArray, PolyData, VtpError};

/// What a writer needs to know about one region surface.
#[derive(Clone, Copy)]
pub struct Surface<'a> {
    /// Region name, e.g. `"lumen"`: the STL solid name and the OBJ object name.
    pub name: &'a str,
    pub mesh: &'a TriMesh,
    /// One per vertex: 1-based ids in the model-wide vertex pool, so an interface vertex has the
    /// same id in both region files. Written as `GlobalNodeID`.
    pub global_node_ids: &'a [u32],
    /// Face tag id -> name (`"lumen_wall"`, `"lumen_inlet"`, ...); see [`default_face_name`].
    pub face_name: &'a dyn Fn(u32) -> String,
}

/// The name of a face tag id as [`FaceTag::name`] gives it, or `face_<id>` for an id that is
/// not a known tag (so that a writer never fails on a tag added later).
pub fn default_face_name(id: u32) -> String {
    match FaceTag::from_id(id) {
        Some(tag) => tag.name(),
        None => format!("face_{id}"),
    }
}

/// Why a [`Surface`] cannot be written. Every writer checks this first and returns it, so an
/// invalid surface is reported with its cause instead of producing a file some solver rejects
/// (or, worse, silently misreads) later.
#[derive(Clone, Debug, PartialEq)]
pub enum SurfaceError {
    /// The region name is empty or contains whitespace or control characters.
    ///
    /// How to fix: use a single word such as `lumen`; STL and OBJ end a name at whitespace.
    BadName { name: String },
    /// The name a face id maps to is empty or contains whitespace or control characters.
    ///
    /// How to fix: make `face_name` return single words, e.g. via [`default_face_name`].
    BadFaceName { face_id: u32, name: String },
    /// `face_ids` and `triangles` differ in length.
    ///
    /// How to fix: push triangles with `TriMesh::push_triangle`, which keeps them in step.
    FaceIdCount { triangles: usize, face_ids: usize },
    /// `global_node_ids` does not have one entry per vertex.
    ///
    /// How to fix: pass the pool ids of exactly the vertices of this (compacted) mesh.
    GlobalIdCount { vertices: usize, global_node_ids: usize },
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange { triangle: usize, vertex: u32 },
    /// A coordinate is NaN or infinite.
    ///
    /// How to fix: this is an upstream geometry failure; the mesh must be rejected earlier.
    NonFinite { vertex: usize },
    /// A global node id is 0 or does not fit the `Int32` that VTK readers expect.
    ///
    /// How to fix: ids are 1-based positions in the model-wide vertex pool.
    BadGlobalId { vertex: usize, id: u32 },
    /// A face id is 0 or does not fit `Int32` (`ModelFaceID` must be a positive `Int32`).
    BadFaceId { triangle: usize, id: u32 },
    /// More triangles than `GlobalElementID` (`Int32`) or the STL count field (`u32`) hold.
    ///
    /// How to fix: split the surface; no solver input is this large.
    TooManyTriangles { triangles: usize },
}

impl fmt::Display for SurfaceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SurfaceError::BadName { name } => write!(
                f,
                "region name {name:?} is empty or contains whitespace; use a single word such as `lumen`"
            ),
            SurfaceError::BadFaceName { face_id, name } => write!(
                f,
                "face id {face_id} is named {name:?}, which is empty or contains whitespace; face names must be single words"
            ),
            SurfaceError::FaceIdCount { triangles, face_ids } => write!(
                f,
                "{triangles} triangles but {face_ids} face ids; every triangle needs exactly one face tag"
            ),
            SurfaceError::GlobalIdCount { vertices, global_node_ids } => write!(
                f,
                "{vertices} vertices but {global_node_ids} global node ids; pass one pool id per vertex"
            ),
            SurfaceError::IndexOutOfRange { triangle, vertex } => {
                write!(f, "triangle {triangle} refers to vertex {vertex}, which does not exist")
            }
            SurfaceError::NonFinite { vertex } => write!(
                f,
                "vertex {vertex} has a NaN or infinite coordinate; the geometry stage produced an invalid mesh"
            ),
            SurfaceError::BadGlobalId { vertex, id } => write!(
                f,
                "vertex {vertex} has global node id {id}; ids must be 1-based and fit in Int32"
            ),
            SurfaceError::BadFaceId { triangle, id } => write!(
                f,
                "triangle {triangle} has face id {id}; face ids must be positive and fit in Int32"
            ),
            SurfaceError::TooManyTriangles { triangles } => write!(
                f,
                "{triangles} triangles exceed what Int32 element ids can number; split the surface"
            ),
        }
    }
}

impl std::error::Error for SurfaceError {}

/// A name is safe to put after `solid`, `o` or `g`: readers split those lines at whitespace.
fn is_word(name: &str) -> bool {
    !name.is_empty() && !name.chars().any(|c| c.is_whitespace() || c.is_control())
}

impl Surface<'_> {
    /// Checks everything the writers rely on, so that a bad surface is reported with its cause
    /// instead of producing a file some solver rejects (or, worse, silently misreads) later.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        let m = self.mesh;
        if !is_word(self.name) {
            return Err(SurfaceError::BadName { name: self.name.to_string() });
        }
        if m.face_ids.len() != m.triangles.len() {
            return Err(SurfaceError::FaceIdCount { triangles: m.triangles.len(), face_ids: m.face_ids.len() });
        }
        if self.global_node_ids.len() != m.positions.len() {
            return Err(SurfaceError::GlobalIdCount {
                vertices: m.positions.len(),
                global_node_ids: self.global_node_ids.len(),
            });
        }
        // GlobalElementID runs up to the triangle count, so the count itself must fit Int32.
        if m.triangles.len() > i32::MAX as usize {
            return Err(SurfaceError::TooManyTriangles { triangles: m.triangles.len() });
        }
        if let Some(vertex) = m.positions.iter().position(|p| !p.is_finite()) {
            return Err(SurfaceError::NonFinite { vertex });
        }
        let n = m.positions.len();
        for (triangle, t) in m.triangles.iter().enumerate() {
            if let Some(&vertex) = t.iter().find(|&&v| v as usize >= n) {
                return Err(SurfaceError::IndexOutOfRange { triangle, vertex });
            }
        }
        for (vertex, &id) in self.global_node_ids.iter().enumerate() {
            if id == 0 || id > i32::MAX as u32 {
                return Err(SurfaceError::BadGlobalId { vertex, id });
            }
        }
        for (triangle, &id) in m.face_ids.iter().enumerate() {
            if id == 0 || id > i32::MAX as u32 {
                return Err(SurfaceError::BadFaceId { triangle, id });
            }
        }
        for face_id in m.face_id_set() {
            let name = (self.face_name)(face_id);
            if !is_word(&name) {
                return Err(SurfaceError::BadFaceName { face_id, name });
            }
        }
        Ok(())
    }
}

/// The triangles of each face tag, tags in ascending id order and triangles in mesh order
/// within a tag, with the tag's name. Grouped formats (per-face STL solids, OBJ groups) all
/// use this one order so that they agree with each other and never depend on hashing.
pub(crate) fn triangles_by_face(s: &Surface) -> Vec<(u32, String, Vec<usize>)> {
    let mut order: Vec<usize> = (0..s.mesh.triangles.len()).collect();
    // A stable sort keeps mesh order within a tag.
    order.sort_by_key(|&t| s.mesh.face_ids[t]);
    let mut groups: Vec<(u32, String, Vec<usize>)> = Vec::new();
    for t in order {
        let id = s.mesh.face_ids[t];
        match groups.last_mut() {
            Some((last, _, members)) if *last == id => members.push(t),
            _ => groups.push((id, (s.face_name)(id), vec![t])),
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;
    use aneumesh_core::DVec3;

    fn tri() -> TriMesh {
        TriMesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y],
            triangles: vec![[0, 1, 2], [0, 2, 1], [1, 0, 2]],
            face_ids: vec![12, 1, 12],
        }
    }

    #[test]
    fn grouping_is_ascending_and_stable() {
        let m = tri();
        let s = Surface { name: "lumen", mesh: &m, global_node_ids: &[1, 2, 3], face_name: &default_face_name };
        let g = triangles_by_face(&s);
        assert_eq!(g.len(), 2);
        assert_eq!((g[0].0, g[0].1.as_str(), g[0].2.clone()), (1, "lumen_wall", vec![1]));
        assert_eq!((g[1].0, g[1].1.as_str(), g[1].2.clone()), (12, "lumen_outlet", vec![0, 2]));
    }

    #[test]
    fn default_face_name_falls_back_for_unknown_ids() {
        assert_eq!(default_face_name(5), "outer_wall");
        assert_eq!(default_face_name(99), "face_99");
    }

    #[test]
    fn validate_reports_each_defect() {
        let m = tri();
        let ok_names: &dyn Fn(u32) -> String = &default_face_name;
        let s = |name, ids, face_name| Surface { name, mesh: &m, global_node_ids: ids, face_name };
        assert_eq!(s("lumen", &[1, 2, 3], ok_names).validate(), Ok(()));
        assert!(matches!(s("my lumen", &[1, 2, 3], ok_names).validate(), Err(SurfaceError::BadName { .. })));
        assert!(matches!(
            s("lumen", &[1, 2], ok_names).validate(),
            Err(SurfaceError::GlobalIdCount { vertices: 3, global_node_ids: 2 })
        ));
        assert!(matches!(
            s("lumen", &[1, 0, 3], ok_names).validate(),
            Err(SurfaceError::BadGlobalId { vertex: 1, id: 0 })
        ));
        let spaced: &dyn Fn(u32) -> String = &|_| "lumen wall".to_string();
        assert!(matches!(s("lumen", &[1, 2, 3], spaced).validate(), Err(SurfaceError::BadFaceName { face_id: 1, .. })));

        let mut bad = tri();
        bad.positions[2].z = f64::NAN;
        let s2 = Surface { mesh: &bad, ..s("lumen", &[1, 2, 3], ok_names) };
        assert_eq!(s2.validate(), Err(SurfaceError::NonFinite { vertex: 2 }));

        let mut bad = tri();
        bad.triangles[1][2] = 3;
        let s3 = Surface { mesh: &bad, ..s("lumen", &[1, 2, 3], ok_names) };
        assert_eq!(s3.validate(), Err(SurfaceError::IndexOutOfRange { triangle: 1, vertex: 3 }));

        let mut bad = tri();
        bad.face_ids.pop();
        let s4 = Surface { mesh: &bad, ..s("lumen", &[1, 2, 3], ok_names) };
        assert!(matches!(s4.validate(), Err(SurfaceError::FaceIdCount { .. })));
    }

    #[test]
    fn writers_refuse_invalid_surfaces() {
        let mut m = tri();
        m.positions[0].x = f64::INFINITY;
        let s = Surface { name: "lumen", mesh: &m, global_node_ids: &[1, 2, 3], face_name: &default_face_name };
        let e = Err(SurfaceError::NonFinite { vertex: 0 });
        assert_eq!(stl_binary(&s), e);
        assert_eq!(stl_ascii(&s, true).map(|_| ()), e.clone().map(|_: Vec<u8>| ()));
        assert_eq!(obj(&s).map(|_| ()), Err(SurfaceError::NonFinite { vertex: 0 }));
        assert_eq!(vtk_legacy(&s).map(|_| ()), Err(SurfaceError::NonFinite { vertex: 0 }));
        assert_eq!(vtp(&s, true).map(|_| ()), Err(SurfaceError::NonFinite { vertex: 0 }));
    }
}
