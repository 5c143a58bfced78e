//! `aneumesh._native`: the Rust half of the `aneumesh` Python package, a thin layer over the
//! `aneumesh` library and nothing else. It converts requests, results and errors, and leaves
//! every decision to the library: a request is the library's JSON form (the Python package
//! builds it from keyword arguments), a build is the library's `Build`, and the files it writes
//! are the library's, byte for byte the CLI's.
//!
//! Arrays cross as little-endian `bytearray`s (f64 coordinates, u32 indices and tags) that the
//! Python side wraps with `numpy.frombuffer`, without a copy and without a numpy dependency at
//! build time. Every call that builds or writes releases the GIL, so other Python threads run
//! meanwhile and several builds can run at once.
//!
//! Errors map by kind: `Error::Input` to `ValueError`, `Error::Geometry` to
//! `aneumesh.GeometryError` (a `RuntimeError`), `Error::Io` to `OSError`, each with the
//! library's message, which names the field, the value and the limit.

use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyByteArray;
use std::path::PathBuf;

create_exception!(
    aneumesh,
    GeometryError,
    PyRuntimeError,
    "A valid input whose geometry cannot be built: a sweep that would fold where the wall reaches \
a bend's radius of curvature, a layer that would pinch, a boolean that rounding defeats. The \
message says where and why. A RuntimeError, not a ValueError; the CLI exits with 1 on the same \
input."
);

fn py_err(e: aneumesh::Error) -> PyErr {
    match e {
        aneumesh::Error::Input(m) => PyValueError::new_err(m),
        aneumesh::Error::Geometry(m) => GeometryError::new_err(m),
        aneumesh::Error::Io(m) => PyOSError::new_err(m),
    }
}

/// Values that cross to Python as little-endian bytes.
trait Le: Copy {
    const SIZE: usize;
    fn put(self, out: &mut [u8]);
}

impl Le for f64 {
    const SIZE: usize = 8;
    fn put(self, out: &mut [u8]) {
        out.copy_from_slice(&self.to_le_bytes());
    }
}

impl Le for u32 {
    const SIZE: usize = 4;
    fn put(self, out: &mut [u8]) {
        out.copy_from_slice(&self.to_le_bytes());
    }
}

/// A `bytearray` of the `n` `values` (written in place, one pass): writable, so the numpy
/// arrays over it are too.
fn le_bytes<'py, T: Le>(
    py: Python<'py>,
    n: usize,
    values: impl Iterator<Item = T>,
) -> PyResult<Bound<'py, PyByteArray>> {
    PyByteArray::new_with(py, n * T::SIZE, |buf| {
        let mut written = 0;
        for (chunk, v) in buf.chunks_exact_mut(T::SIZE).zip(values) {
            v.put(chunk);
            written += 1;
        }
        debug_assert_eq!(written, n);
        Ok(())
    })
}

/// [`le_bytes`] of a slice of fixed-size arrays, flattened.
fn le_rows<'py, T: Le, const K: usize>(py: Python<'py>, rows: &[[T; K]]) -> PyResult<Bound<'py, PyByteArray>> {
    le_bytes(py, rows.len() * K, rows.iter().flatten().copied())
}

/// [`le_bytes`] of a slice.
fn le_slice<'py, T: Le>(py: Python<'py>, values: &[T]) -> PyResult<Bound<'py, PyByteArray>> {
    le_bytes(py, values.len(), values.iter().copied())
}

/// A request to the library: the mode and its fields, validated. Build one with
/// `Request.from_json`; `with_json` gives a copy with fields set or overridden.
#[pyclass(module = "aneumesh._native", frozen, eq)]
#[derive(Clone, PartialEq)]
struct Request(aneumesh::Request);

#[pymethods]
impl Request {
    /// From the library's JSON form: `{"mode": "idealized" | "sections" | "patient", ...}` with
    /// fields named as the CLI's flags with `_` for `-`. Raises ValueError naming an unknown or
    /// invalid field.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Request> {
        aneumesh::Request::from_json(text).map(Request).map_err(py_err)
    }

    /// The same request with the fields of `text` (a JSON object, without "mode") set or
    /// overridden.
    fn with_json(&self, text: &str) -> PyResult<Request> {
        self.0.with_json(text).map(Request).map_err(py_err)
    }

    /// The CLI's arguments for this request (without `--out`).
    fn to_argv(&self) -> Vec<String> {
        self.0.to_argv()
    }

    fn __repr__(&self) -> String {
        format!("Request({:?})", self.0.to_argv().join(" "))
    }
}

/// One built case: its region surfaces, its volume mesh if it asked for one, its report and
/// the encoded files, all in memory.
#[pyclass(module = "aneumesh._native", frozen)]
struct Build(aneumesh::Build);

/// One region surface: (file stem, region name, vertices f64 x 3, triangles u32 x 3, face
/// tags u32, global node ids u32), each array as little-endian bytes.
type SurfaceParts<'py> = (
    String,
    String,
    Bound<'py, PyByteArray>,
    Bound<'py, PyByteArray>,
    Bound<'py, PyByteArray>,
    Bound<'py, PyByteArray>,
);

/// One block of cells or faces: (kind, nodes per element, connectivity u32, region or face
/// tag id u32 per element).
type BlockParts<'py> = (&'static str, usize, Bound<'py, PyByteArray>, Bound<'py, PyByteArray>);

/// A volume mesh: (node coordinates f64 x 3, cell blocks, face blocks).
type VolumeParts<'py> = (Bound<'py, PyByteArray>, Vec<BlockParts<'py>>, Vec<BlockParts<'py>>);

fn cell_kind(k: aneumesh_core::CellKind) -> &'static str {
    match k {
        aneumesh_core::CellKind::Tet4 => "tet4",
        aneumesh_core::CellKind::Tet10 => "tet10",
        aneumesh_core::CellKind::Hex8 => "hex8",
        aneumesh_core::CellKind::Wedge6 => "wedge6",
    }
}

fn face_kind(k: aneumesh_core::FaceKind) -> &'static str {
    match k {
        aneumesh_core::FaceKind::Tri3 => "tri3",
        aneumesh_core::FaceKind::Tri6 => "tri6",
        aneumesh_core::FaceKind::Quad4 => "quad4",
    }
}

#[pymethods]
impl Build {
    /// The text of report.json, exactly as the CLI writes it.
    fn report_json(&self) -> String {
        self.0.report_json()
    }

    /// The region surfaces in region order, as tuples of (file stem, region, vertices,
    /// triangles, face tags, global node ids), arrays as little-endian bytes.
    fn surfaces<'py>(&self, py: Python<'py>) -> PyResult<Vec<SurfaceParts<'py>>> {
        self.0
            .surfaces()
            .iter()
            .map(|s| {
                Ok((
                    s.name.clone(),
                    s.region.clone(),
                    le_bytes(py, s.mesh.positions.len() * 3, s.mesh.positions.iter().flat_map(|p| p.to_array()))?,
                    le_rows(py, &s.mesh.triangles)?,
                    le_slice(py, &s.mesh.face_ids)?,
                    le_slice(py, &s.global_node_ids)?,
                ))
            })
            .collect()
    }

    /// The volume mesh, if the request asked for one: (nodes, cell blocks, face blocks), each
    /// block (kind, nodes per element, connectivity, region or face tag ids). It is the mesh
    /// the volume files hold: with `volume_regions`, only the selected regions.
    fn volume<'py>(&self, py: Python<'py>) -> PyResult<Option<VolumeParts<'py>>> {
        let Some(vm) = self.0.volume() else { return Ok(None) };
        let nodes = le_bytes(py, vm.nodes.len() * 3, vm.nodes.iter().flat_map(|p| p.to_array()))?;
        let cells = vm
            .cells
            .iter()
            .map(|b| Ok((cell_kind(b.kind), b.kind.nodes(), le_slice(py, &b.conn)?, le_slice(py, &b.region)?)))
            .collect::<PyResult<Vec<_>>>()?;
        let faces = vm
            .faces
            .iter()
            .map(|b| Ok((face_kind(b.kind), b.kind.nodes(), le_slice(py, &b.conn)?, le_slice(py, &b.face_id)?)))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Some((nodes, cells, faces)))
    }

    /// Every file of the run as (name, bytes), as the CLI writes them.
    fn files(&self) -> Vec<(String, &[u8])> {
        self.0.files()
    }

    /// Writes every file into `dir` (created if missing) through the library's atomic writer:
    /// all files or none. Releases the GIL.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| self.0.write(&dir)).map_err(py_err)
    }
}

/// Builds a request (surfaces, and the volume mesh if it asks for one) on the request's
/// `threads` workers, with the GIL released.
#[pyfunction]
fn build(py: Python<'_>, request: &Bound<'_, Request>) -> PyResult<Build> {
    let req = request.get();
    py.detach(|| aneumesh::build(&req.0)).map(Build).map_err(py_err)
}

/// One case of a cohort: (id, index, parameters as (name, value) pairs, request).
type CaseParts = (String, usize, Vec<(String, f64)>, Request);

/// The cases of a cohort spec, in case order.
#[pyfunction]
fn cohort_requests(py: Python<'_>, spec: PathBuf) -> PyResult<Vec<CaseParts>> {
    let cases = py.detach(|| aneumesh::cohort::requests_from_file(&spec)).map_err(py_err)?;
    Ok(cases.into_iter().map(|c| (c.id, c.index, c.params, Request(c.request))).collect())
}

/// The name of a face tag id (`lumen_wall`, `lumen_inlet`, ...), or None for an unknown id.
#[pyfunction]
fn face_tag_name(id: u32) -> Option<String> {
    aneumesh_core::FaceTag::from_id(id).map(|t| t.name())
}

/// The canonical name of a region id (`lumen`, `ilt`, `intima`, ...), or None for an unknown id.
#[pyfunction]
fn region_name(id: u32) -> Option<&'static str> {
    aneumesh_core::Region::from_id(id).map(|r| r.name())
}

/// The native half of the aneumesh package; use the `aneumesh` package, which wraps it.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Request>()?;
    m.add_class::<Build>()?;
    m.add_function(wrap_pyfunction!(build, m)?)?;
    m.add_function(wrap_pyfunction!(cohort_requests, m)?)?;
    m.add_function(wrap_pyfunction!(face_tag_name, m)?)?;
    m.add_function(wrap_pyfunction!(region_name, m)?)?;
    m.add("GeometryError", m.py().get_type::<GeometryError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
