"""Shared helpers for the validation suite: run the aneumesh binary, read what it wrote in every
format, and the mesh arithmetic the tests share (merging, volumes, edges, rings).

The suite treats the binary as a black box: it only runs `$ANEUMESH_BIN` (default
target/release/aneumesh) and reads its files with independent readers (our own STL and OBJ
parsers, meshio for legacy VTK, VTK's own XML reader for VTP) and independent validators
(manifold3d, TetGen, fTetWild). Nothing is skipped: a missing binary or validator fails.
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
FIXTURES = HERE / "fixtures"
DATA = ROOT / "data"
FORMATS = ("stl", "obj", "vtk", "vtp")

# Face ids of the contract (crates/core/src/tags.rs).
LUMEN_WALL, ILT_INTIMA, INTIMA_MEDIA, MEDIA_ADVENTITIA, OUTER_WALL, ILT_WALL = 1, 2, 3, 4, 5, 6
# Gmsh physical volume id = GMSH_VOLUME_OFFSET + region id (crates/core/src/tags.rs), so that
# no physical volume shares its number with a face id.
GMSH_VOLUME_OFFSET = 1000

REGION_IDS = {
    "lumen": 1, "ilt": 2, "intima": 3, "media": 4, "adventitia": 5, "wall": 6,
    # AneuPy names (--regions aneupy)
    "aneurysm_fluid": 1, "aneurysm_intima_ILT": 7, "media_solid": 4, "adventitia_solid": 5,
}


def caps(region_id: int) -> set[int]:
    """The inlet and outlet face ids of a region: 10*rid + 1 and 10*rid + 2."""
    return {10 * region_id + 1, 10 * region_id + 2}


# --------------------------------------------------------------------------------------------
# Running the binary


def binary() -> Path:
    path = Path(os.environ.get("ANEUMESH_BIN", ROOT / "target" / "release" / "aneumesh"))
    assert path.is_file(), (
        f"aneumesh binary not found at {path}: build it with `cargo build --release -p aneumesh-cli` "
        "or point ANEUMESH_BIN at it"
    )
    return path


def run(args, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run the binary with `args` (strings or paths); never raises on a non-zero exit."""
    cmd = [str(binary())] + [str(a) for a in args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


def run_ok(args, out: Path) -> "Case":
    """Run `args --out out`, assert success, and return the case it wrote."""
    proc = run(list(args) + ["--out", out])
    assert proc.returncode == 0, (
        f"aneumesh {' '.join(map(str, args))} exited {proc.returncode}\n"
        f"stderr:\n{proc.stderr}\nstdout:\n{proc.stdout}"
    )
    return Case(Path(out), list(map(str, args)), proc)


def snapshot(case: "Case") -> dict:
    """Every file of a run by name: its bytes, and report.json as data without its timings
    (the only part that changes between runs), for comparing runs."""
    files = {}
    for p in sorted(case.out.iterdir()):
        if p.name == "report.json":
            rep = json.loads(p.read_text())
            rep.pop("timings_ms", None)
            files[p.name] = rep
        else:
            files[p.name] = p.read_bytes()
    return files


# --------------------------------------------------------------------------------------------
# Readers


def read_stl(path: Path) -> np.ndarray:
    """Triangle corners (n, 3, 3) float32 of a binary or ASCII STL (own reader)."""
    data = Path(path).read_bytes()
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if 84 + 50 * n == len(data):
            rec = np.frombuffer(data, dtype=np.uint8, offset=84).reshape(n, 50)
            return rec[:, 12:48].copy().view("<f4").reshape(n, 3, 3)
    text = data.decode("ascii")
    assert text.lstrip().startswith("solid"), f"{path}: neither binary nor ASCII STL"
    verts = [line.split()[1:4] for line in text.splitlines()
             if line.strip().startswith("vertex")]
    assert len(verts) % 3 == 0, f"{path}: ASCII STL with {len(verts)} vertex lines"
    return np.asarray(verts, dtype=np.float64).astype(np.float32).reshape(-1, 3, 3)


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (f64) and triangles of an OBJ file (own reader; `f a/b/c` and negatives ok)."""
    verts, faces = [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith("v "):
                verts.append(line.split()[1:4])
            elif line.startswith("f "):
                idx = [int(tok.split("/")[0]) for tok in line.split()[1:]]
                assert len(idx) == 3, f"{path}: non-triangle face {line.strip()!r}"
                faces.append([i - 1 if i > 0 else len(verts) + i for i in idx])
    return np.asarray(verts, dtype=np.float64).reshape(-1, 3), \
        np.asarray(faces, dtype=np.int64).reshape(-1, 3)


@dataclass
class Surface:
    """A triangle surface with its per-cell and per-point arrays, as read from one file."""
    points: np.ndarray             # (n, 3) float64
    tris: np.ndarray               # (m, 3) int64
    cell_data: dict = field(default_factory=dict)
    point_data: dict = field(default_factory=dict)


def _flat(a: np.ndarray) -> np.ndarray:
    """One-component arrays as 1-D, whichever shape the reader gave them."""
    return a.ravel() if a.ndim == 1 or (a.ndim == 2 and a.shape[1] == 1) else a


def read_vtk_legacy_meshio(path: Path) -> Surface:
    """Legacy .vtk through meshio, a reader independent of VTK. meshio 5.3 reads the
    UNSTRUCTURED_GRID dataset type only (not POLYDATA)."""
    import meshio

    mesh = meshio.read(path)
    tris = [c.data for c in mesh.cells if c.type == "triangle"]
    others = [c.type for c in mesh.cells if c.type != "triangle"]
    assert not others, f"{path}: non-triangle cells {others}"
    cd = {name: _flat(np.concatenate([np.asarray(b) for b in blocks]))
          for name, blocks in mesh.cell_data.items()}
    pd_ = {name: _flat(np.asarray(a)) for name, a in mesh.point_data.items()}
    return Surface(np.asarray(mesh.points, dtype=np.float64),
                   np.concatenate(tris).astype(np.int64), cd, pd_)


def read_vtk_legacy(path: Path) -> Surface:
    """Legacy .vtk (POLYDATA or UNSTRUCTURED_GRID of triangles) through VTK's own reader."""
    from vtkmodules.vtkIOLegacy import vtkDataSetReader

    reader = vtkDataSetReader()
    reader.SetFileName(str(path))
    reader.ReadAllScalarsOn()
    reader.ReadAllFieldsOn()
    reader.Update()
    assert reader.GetErrorCode() == 0, f"{path}: VTK reader error {reader.GetErrorCode()}"
    data = reader.GetOutput()
    assert data is not None and data.GetNumberOfPoints() > 0, f"{path}: VTK read no points"
    return _surface_from_vtk(data, path)


def read_vtp(path: Path) -> Surface:
    """VTP through VTK's own XML reader (meshio has no VTP reader)."""
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, f"{path}: VTK reader error {reader.GetErrorCode()}"
    poly = reader.GetOutput()
    assert poly.GetNumberOfPoints() > 0, f"{path}: VTK read no points"
    return _surface_from_vtk(poly, path)


def _surface_from_vtk(data, path) -> Surface:
    """Points, triangles and arrays of a vtkPolyData (polygons only) or vtkUnstructuredGrid
    (triangles only)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    pts = vtk_to_numpy(data.GetPoints().GetData()).astype(np.float64)
    if data.IsA("vtkPolyData"):
        assert data.GetNumberOfVerts() == 0 and data.GetNumberOfLines() == 0 \
            and data.GetNumberOfStrips() == 0, f"{path}: cells other than polygons"
        cells = data.GetPolys()
    else:
        assert data.IsA("vtkUnstructuredGrid"), f"{path}: dataset {data.GetClassName()}"
        # GetCellTypes() returns the cell types array since VTK 9.6 (GetCellTypesArray is
        # deprecated there).
        types = vtk_to_numpy(data.GetCellTypes())
        assert np.all(types == 5), f"{path}: cell types other than VTK_TRIANGLE"
        cells = data.GetCells()
    offsets = vtk_to_numpy(cells.GetOffsetsArray())
    conn = vtk_to_numpy(cells.GetConnectivityArray())
    assert np.all(np.diff(offsets) == 3), f"{path}: non-triangle polygons"
    tris = conn.reshape(-1, 3).astype(np.int64)

    def arrays(fields):
        out = {}
        for i in range(fields.GetNumberOfArrays()):
            arr = fields.GetArray(i)
            if arr is not None:
                out[arr.GetName()] = _flat(vtk_to_numpy(arr))
        return out

    return Surface(pts, tris, arrays(data.GetCellData()), arrays(data.GetPointData()))


# --------------------------------------------------------------------------------------------
# Mesh arithmetic


def merge_by_position(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangle soup (n, 3, 3) -> unique vertices and (n, 3) index triangles (exact match)."""
    flat = np.ascontiguousarray(corners.reshape(-1, 3))
    uniq, inv = np.unique(flat, axis=0, return_inverse=True)
    return uniq, inv.reshape(-1, 3).astype(np.int64)


def signed_volume(points: np.ndarray, tris: np.ndarray) -> float:
    """Divergence-theorem volume in f64, about the centroid (positive for outward normals)."""
    p = np.asarray(points, dtype=np.float64)
    c = p.mean(axis=0)
    a, b, d = p[tris[:, 0]] - c, p[tris[:, 1]] - c, p[tris[:, 2]] - c
    return float(np.einsum("ij,ij->i", a, np.cross(b, d)).sum() / 6.0)


def surface_area(points: np.ndarray, tris: np.ndarray) -> float:
    p = np.asarray(points, dtype=np.float64)
    a, b, d = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    return float(0.5 * np.linalg.norm(np.cross(b - a, d - a), axis=1).sum())


def edge_defects(tris: np.ndarray) -> str | None:
    """None if every directed edge appears once and its reverse once (a closed, consistently
    oriented 2-manifold edge structure); otherwise a description of the first defects."""
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    if np.any(e[:, 0] == e[:, 1]):
        return "degenerate triangle (repeated vertex)"
    directed, counts = np.unique(e, axis=0, return_counts=True)
    if np.any(counts > 1):
        return f"{int((counts > 1).sum())} directed edges used twice (bad orientation or " \
               f"non-manifold), e.g. {directed[counts > 1][:3].tolist()}"
    key = directed[:, 0] * (tris.max() + 1) + directed[:, 1]
    rkey = directed[:, 1] * (tris.max() + 1) + directed[:, 0]
    missing = ~np.isin(rkey, key)
    if np.any(missing):
        return f"{int(missing.sum())} boundary (unmatched) edges, e.g. {directed[missing][:3].tolist()}"
    return None


def components(n_points: int, tris: np.ndarray) -> np.ndarray:
    """Connected-component label per triangle (through shared vertices)."""
    parent = np.arange(n_points)

    def find(x):
        root = x
        while parent[root] != root:
            root = parent[root]
        while parent[x] != root:
            parent[x], x = root, parent[x]
        return root

    for a, b, c in tris:
        ra, rb, rc = find(a), find(b), find(c)
        parent[rb] = ra
        parent[find(rc)] = ra
    roots = np.array([find(t[0]) for t in tris])
    _, labels = np.unique(roots, return_inverse=True)
    return labels


def canonical_triangles(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Position-based, orientation-preserving canonical form of a triangle list: each triangle
    as its 9 coordinates rotated so the lexicographically smallest corner comes first, rows
    sorted. Two files hold the same oriented triangles iff these arrays are equal."""
    corners = np.asarray(points, dtype=np.float64)[tris]            # (m, 3, 3)
    # index of the lexicographically smallest (x, y, z) corner of each triangle
    first = np.zeros(len(tris), dtype=np.int64)
    for k in (1, 2):
        a, b = corners[np.arange(len(tris)), first], corners[:, k]
        less = (b[:, 0] < a[:, 0]) | ((b[:, 0] == a[:, 0]) & (
            (b[:, 1] < a[:, 1]) | ((b[:, 1] == a[:, 1]) & (b[:, 2] < a[:, 2]))))
        first = np.where(less, k, first)
    idx = (first[:, None] + np.arange(3)[None, :]) % 3
    rot = np.take_along_axis(corners, idx[:, :, None], axis=1).reshape(-1, 9)
    return rot[np.lexsort(rot.T[::-1])]


def rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


# --------------------------------------------------------------------------------------------
# One run of the binary and everything it wrote


@dataclass
class Case:
    out: Path
    args: list
    proc: subprocess.CompletedProcess

    @cached_property
    def report(self) -> dict:
        path = self.out / "report.json"
        assert path.is_file(), f"{path} missing"
        return json.loads(path.read_text())

    @property
    def region_names(self) -> list[str]:
        return [r["name"] for r in self.report["regions"]]

    def region(self, name: str) -> dict:
        for r in self.report["regions"]:
            if r["name"] == name:
                return r
        raise AssertionError(f"region {name!r} not in report (has {self.region_names})")

    def path(self, name: str, ext: str) -> Path:
        return self.out / f"{name}.{ext}"

    def stl(self, name: str) -> np.ndarray:
        return read_stl(self.path(name, "stl"))

    def obj(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        key = ("obj", name)
        if key not in self._cache:
            self._cache[key] = read_obj(self.path(name, "obj"))
        return self._cache[key]

    def vtp(self, name: str) -> Surface:
        key = ("vtp", name)
        if key not in self._cache:
            self._cache[key] = read_vtp(self.path(name, "vtp"))
        return self._cache[key]

    def vtk(self, name: str) -> Surface:
        key = ("vtk", name)
        if key not in self._cache:
            self._cache[key] = read_vtk_legacy(self.path(name, "vtk"))
        return self._cache[key]

    def __post_init__(self):
        self._cache = {}


# The cases most tests look at, each run once per session (lazily) into its own directory.
CASES = {
    # AneuPy defaults, layered wall, no ILT.
    "default": ["idealized"],
    # A thrombus in the sac: the ILT region exists between the stations 3 and 7.
    "ilt": ["idealized", "--wall-thickness-ilt", "3"],
    # Merged wall, with a thrombus so that ilt_wall (6) appears.
    "wall": ["idealized", "--regions", "wall", "--wall-thickness-ilt", "3"],
    # AneuPy's own region split and file names.
    "aneupy": ["idealized", "--regions", "aneupy"],
    # AneuPy's sample JSON as is.
    "json": ["idealized", "--config", FIXTURES / "aneupy_idealized.json"],
}

# Expected regions and the ModelFaceID set of each, per case.
EXPECTED_FACES = {
    "default": {
        "lumen": {LUMEN_WALL} | caps(1),
        "intima": {LUMEN_WALL, INTIMA_MEDIA} | caps(3),
        "media": {INTIMA_MEDIA, MEDIA_ADVENTITIA} | caps(4),
        "adventitia": {MEDIA_ADVENTITIA, OUTER_WALL} | caps(5),
    },
    "ilt": {
        "lumen": {LUMEN_WALL} | caps(1),
        # The thrombus pinches to nothing at z = 30 and z = 70, so it has no end caps.
        "ilt": {LUMEN_WALL, ILT_INTIMA},
        "intima": {LUMEN_WALL, ILT_INTIMA, INTIMA_MEDIA} | caps(3),
        "media": {INTIMA_MEDIA, MEDIA_ADVENTITIA} | caps(4),
        "adventitia": {MEDIA_ADVENTITIA, OUTER_WALL} | caps(5),
    },
    "wall": {
        "lumen": {LUMEN_WALL} | caps(1),
        "ilt": {LUMEN_WALL, ILT_WALL},
        "wall": {LUMEN_WALL, ILT_WALL, OUTER_WALL} | caps(6),
    },
    "aneupy": {
        "aneurysm_fluid": {LUMEN_WALL} | caps(1),
        "aneurysm_intima_ILT": {LUMEN_WALL, INTIMA_MEDIA} | caps(7),
        "media_solid": {INTIMA_MEDIA, MEDIA_ADVENTITIA} | caps(4),
        "adventitia_solid": {MEDIA_ADVENTITIA, OUTER_WALL} | caps(5),
    },
}
EXPECTED_FACES["json"] = EXPECTED_FACES["default"]


class CaseStore:
    def __init__(self, factory):
        self._factory = factory
        self._cases = {}

    def __getitem__(self, name: str) -> Case:
        if name not in self._cases:
            out = self._factory.mktemp(f"case-{name}") / "out"
            self._cases[name] = run_ok(CASES[name], out)
        return self._cases[name]


@pytest.fixture(scope="session")
def cases(tmp_path_factory) -> CaseStore:
    return CaseStore(tmp_path_factory)


@pytest.fixture(scope="session")
def default_case(cases) -> Case:
    return cases["default"]


def region_params():
    """(case, region) pairs of every expected region file, for parametrize."""
    return [pytest.param(c, r, id=f"{c}-{r}") for c, regs in EXPECTED_FACES.items()
            for r in regs]


# --------------------------------------------------------------------------------------------
# TetGen runs in a child process: on some inputs (exactly intersecting segments) the library
# aborts the whole process (malloc assertion) instead of raising, which would take pytest down.

TETGEN_WORKER = HERE / "tetgen_worker.py"


def tetgen(points: np.ndarray, tris: np.ndarray, mode: str, workdir: Path, timeout=300):
    """mode 'tet': tetrahedralize with the surface kept ('pYQ'); returns (rc, output, nodes,
    elems). mode 'check': TetGen's -d self-intersection diagnosis; returns (rc, output)."""
    workdir.mkdir(parents=True, exist_ok=True)
    src = workdir / "surface.npz"
    dst = workdir / "tets.npz"
    np.savez(src, points=np.asarray(points, np.float64), tris=np.asarray(tris, np.int32))
    proc = subprocess.run([sys.executable, str(TETGEN_WORKER), mode, str(src), str(dst)],
                          capture_output=True, text=True, cwd=workdir, timeout=timeout)
    output = proc.stdout + proc.stderr
    if mode == "tet":
        if proc.returncode == 0:
            with np.load(dst) as z:
                return proc.returncode, output, z["nodes"], z["elems"]
        return proc.returncode, output, None, None
    return proc.returncode, output


def tetgen_self_intersections(points, tris, workdir: Path) -> str | None:
    """None if TetGen's -d diagnosis finds the surface correct, else its explanation."""
    rc, output = tetgen(points, tris, "check", workdir)
    if rc == 0 and "The input surface mesh is correct." in output:
        return None
    return f"TetGen -d exit {rc}:\n" + output[-3000:]


def assert_valid_case(case: Case) -> None:
    """The checks every run must pass whatever its mode: each region closed, oriented and
    accepted by manifold3d with the report's volume; GlobalNodeIDs one per position across
    files; the regions' union without overlaps."""
    import manifold3d

    assert case.region_names, "no regions"
    solids = []
    pos_of_id = {}
    for r in case.region_names:
        info = case.region(r)
        v, t = case.obj(r)
        assert len(v) == info["vertices"] and len(t) == info["triangles"], r
        defect = edge_defects(t)
        assert defect is None, f"{r}: {defect}"
        vol = signed_volume(v, t)
        assert vol > 0 and rel(vol, info["volume"]) < 1e-9, (r, vol, info["volume"])
        m = manifold3d.Manifold(manifold3d.Mesh64(
            vert_properties=np.ascontiguousarray(v, dtype=np.float64),
            tri_verts=np.ascontiguousarray(t, dtype=np.uint64)))
        assert m.status() == manifold3d.Error.NoError, (r, m.status())
        solids.append(m)
        s = case.vtp(r)
        gid = s.point_data["GlobalNodeID"]
        assert len(np.unique(gid)) == len(gid)
        for i, p in zip(gid.tolist(), map(tuple, s.points.tolist())):
            assert pos_of_id.setdefault(i, p) == p, f"GlobalNodeID {i} names two positions"
    union = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add)
    total = sum(case.region(r)["volume"] for r in case.region_names)
    assert rel(union.volume(), total) < 1e-6, ("regions overlap", union.volume(), total)


# --------------------------------------------------------------------------------------------
# Volume meshes (--volume tet4|tet10|hex8): the cases, independent readers and the numpy
# arithmetic of tets, hexahedra and wedges that tests/validate/test_volume*.py share.
#
# Node orderings, stated once. meshio hands every cell type over in VTK's ordering except the
# wedge, which its Gmsh and Abaqus readers pass through unchanged. VTK's wedge has the
# triangle (0, 1, 2) facing away from (3, 4, 5) by the right-hand rule; Gmsh's prism and
# Abaqus' C3D6 have it facing towards (3, 4, 5). So a wedge read from .msh or .inp is turned
# into VTK's ordering by swapping nodes 1, 2 and 4, 5 (WEDGE_GMSH_TO_VTK). Tet10 mid-edge
# nodes in VTK's order sit on the edges (0,1) (1,2) (0,2) (0,3) (1,3) (2,3) (TET10_EDGES);
# meshio converts Gmsh's order (which swaps the last two) itself.

# Coarse, so that reading every format stays well under a second per file.
VOLUME_COARSE = ["--edge-length", "2", "--segments", "32"]
# Quadratic tets have 7 times the nodes of linear ones: fewer rings. Not fewer segments: at 24
# the curved mid-edge nodes of the thin wall tets invert some of them (the "tet10-coarse" case).
VOLUME_COARSE_TET10 = ["--edge-length", "3", "--segments", "32"]
VOLUME_FORMATS = "msh,msh22,vtu,inp,vtk"
MESHIO_KIND = {"tet4": "tetra", "tet10": "tetra10", "hex8": "hexahedron", "wedge6": "wedge"}
VOLUME_KINDS = set(MESHIO_KIND.values())
FACE_KINDS = {"triangle", "triangle6", "quad", "quad8", "quad9"}
WEDGE_GMSH_TO_VTK = [0, 2, 1, 3, 5, 4]
TET10_EDGES = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]
FIXED_FACE_NAMES = {1: "lumen_wall", 2: "ilt_intima", 3: "intima_media", 4: "media_adventitia",
                    5: "outer_wall", 6: "ilt_wall"}
INTERFACE_FACE_IDS = {1, 2, 3, 4, 6}
CANONICAL_REGION_NAMES = {1: "lumen", 2: "ilt", 3: "intima", 4: "media", 5: "adventitia",
                          6: "wall", 7: "intima_ilt"}

# Corner-node faces of each cell kind, in VTK's ordering, each listed with its right-hand
# normal pointing out of a positively oriented cell.
CELL_FACES = {
    "tetra": [(1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1)],
    "hexahedron": [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6),
                   (3, 0, 4, 7)],
    "wedge": [(0, 1, 2), (3, 5, 4), (0, 3, 4, 1), (1, 4, 5, 2), (2, 5, 3, 0)],
}
CELL_FACES["tetra10"] = CELL_FACES["tetra"]
CORNERS = {"tetra": 4, "tetra10": 4, "hexahedron": 8, "wedge": 6}

VOLUME_CASES = {
    # AneuPy's default geometry, coarse, in every volume format and the surface formats.
    "tet4": ["idealized", "--volume", "tet4", *VOLUME_COARSE,
             "--formats", VOLUME_FORMATS + ",stl,obj,vtp"],
    "tet4-binary": ["idealized", "--volume", "tet4", "--binary", *VOLUME_COARSE,
                    "--formats", VOLUME_FORMATS],
    # A thrombus (knife edges where it ends, the ilt_intima interface).
    "ilt": ["idealized", "--wall-thickness-ilt", "3", "--volume", "tet4", *VOLUME_COARSE,
            "--formats", VOLUME_FORMATS + ",obj,vtp"],
    "ilt-binary": ["idealized", "--wall-thickness-ilt", "3", "--volume", "tet4", "--binary",
                   *VOLUME_COARSE, "--formats", VOLUME_FORMATS],
    "tet10": ["idealized", "--volume", "tet10", *VOLUME_COARSE_TET10,
              "--formats", VOLUME_FORMATS],
    "tet10-binary": ["idealized", "--volume", "tet10", "--binary", *VOLUME_COARSE_TET10,
                     "--formats", VOLUME_FORMATS],
    "hex8": ["idealized", "--volume", "hex8", *VOLUME_COARSE, "--formats", VOLUME_FORMATS],
    "hex8-binary": ["idealized", "--volume", "hex8", "--binary", *VOLUME_COARSE,
                    "--formats", VOLUME_FORMATS],
    # Merged wall with a thrombus (ilt_wall, face 6), as hexahedra and wedges.
    "hex8-wall-ilt": ["idealized", "--regions", "wall", "--wall-thickness-ilt", "3",
                      "--volume", "hex8", *VOLUME_COARSE, "--formats", VOLUME_FORMATS],
    # AneuPy's region split (aneurysm_intima_ILT, region 7).
    "aneupy": ["idealized", "--regions", "aneupy", "--volume", "tet4", *VOLUME_COARSE,
               "--formats", VOLUME_FORMATS],
    # A lumen boundary layer under a thrombus.
    "ilt-bl": ["idealized", "--wall-thickness-ilt", "3", "--volume", "tet4",
               "--bl-first-height", "0.1", *VOLUME_COARSE, "--formats", "msh,vtu"],
    # More elements through the wall and the thrombus, and a thrombus cut off where it is
    # thinner than 1 mm (its rows collapse onto the lumen wall there).
    "layers-cutoff": ["idealized", "--wall-thickness-ilt", "3", "--volume", "tet4",
                      "--wall-layers", "3", "--ilt-layers", "4", "--ilt-cutoff", "1",
                      *VOLUME_COARSE, "--formats", "msh,vtu"],
    # A curved patient centerline: thrombus and wall, inlets and outlets on tilted planes.
    "patient": ["patient", "--centerline", DATA / "patient" / "centerline.txt",
                "--wall-area", DATA / "patient" / "wall_area.txt",
                "--lumen-area", DATA / "patient" / "lumen_area.txt", "--wall-thickness", "1.5",
                "--volume", "tet4", *VOLUME_COARSE, "--formats", "msh,vtu"],
    # Quadratic tets on a straight axis (x_shift 0): every section is a circle about z.
    "tet10-straight": ["idealized", "--x-shift", "0", "--volume", "tet10",
                       *VOLUME_COARSE_TET10, "--formats", "msh,vtu"],
    # A straight cylinder (no sac): every layer boundary a cylinder of radius 5, 6, 7, 8.
    "tet10-cylinder": ["idealized", "--radius-dilated", "5", "--x-shift", "0",
                       "--volume", "tet10", *VOLUME_COARSE_TET10, "--formats", "msh,vtu"],
    # Quadratic tets with a thrombus: where it ends it is a knife edge of very thin tets.
    "tet10-ilt": ["idealized", "--wall-thickness-ilt", "3", "--volume", "tet10", "--binary",
                  *VOLUME_COARSE, "--formats", "msh"],
    # Quadratic tets, coarse around (24 segments): curved edges of 3 mm on the thin wall layers.
    "tet10-coarse": ["idealized", "--volume", "tet10", "--binary", "--edge-length", "3",
                     "--segments", "24", "--formats", "msh"],
    # The default resolution (about 1.4 million tets), for the quality contract.
    "default-tet4": ["idealized", "--volume", "tet4", "--binary", "--formats", "vtu"],
}


@dataclass
class Cells:
    """Cells of one meshio kind, in VTK's node ordering, with a region id per cell and their
    index in the file's whole cell list (0-based)."""
    kind: str
    conn: np.ndarray
    region: np.ndarray
    index: np.ndarray


@dataclass
class VolumeData:
    """One volume file as read: points, cells grouped by kind, and (where the format has them)
    tagged faces as padded corner lists (-1 for the fourth corner of a triangle)."""
    points: np.ndarray
    cells: dict                                     # kind -> Cells
    faces: np.ndarray | None = None                 # (m, 4) corner nodes, -1 padded
    face_tags: np.ndarray | None = None             # (m,) face id
    face_full: dict = field(default_factory=dict)   # meshio face kind -> (conn, tags)
    meshio: object = None

    def all_region(self) -> np.ndarray:
        order = np.concatenate([c.index for c in self.cells.values()])
        reg = np.concatenate([c.region for c in self.cells.values()])
        out = np.empty(len(order), dtype=np.int64)
        out[order] = reg
        return out


def _meshio_volume(path: Path, region_key: str) -> VolumeData:
    """A volume file through meshio; region ids from cell data `region_key` (gmsh:physical or
    ModelRegionID) or, for Abaqus, from the element sets named like the regions."""
    import meshio

    mesh = meshio.read(path)
    is_gmsh_like = path.suffix in (".msh", ".inp")
    cells, faces, ftags, full = {}, [], [], {}
    start = 0
    set_region = None
    if region_key == "cell_sets":
        # block index -> region id per cell, from the *ELSET / ELSET= names
        set_region = [np.zeros(len(b.data), dtype=np.int64) for b in mesh.cells]
        for name, per_block in mesh.cell_sets.items():
            if name not in REGION_IDS:
                continue
            for bi, idx in enumerate(per_block):
                set_region[bi][np.asarray(idx, dtype=np.int64)] = REGION_IDS[name]
    for bi, block in enumerate(mesh.cells):
        data = np.asarray(block.data, dtype=np.int64)
        n = len(data)
        if region_key == "cell_sets":
            tags = set_region[bi]
        else:
            tags = _flat(np.asarray(mesh.cell_data[region_key][bi])).astype(np.int64)
        if block.type in VOLUME_KINDS:
            if path.suffix == ".msh":
                # Physical volumes are numbered GMSH_VOLUME_OFFSET + region id.
                tags = tags - GMSH_VOLUME_OFFSET
            if block.type == "wedge" and is_gmsh_like:
                data = data[:, WEDGE_GMSH_TO_VTK]
            idx = np.arange(start, start + n)
            if block.type in cells:
                c = cells[block.type]
                cells[block.type] = Cells(block.type, np.vstack([c.conn, data]),
                                          np.concatenate([c.region, tags]),
                                          np.concatenate([c.index, idx]))
            else:
                cells[block.type] = Cells(block.type, data, tags, idx)
            start += n
        elif block.type in FACE_KINDS:
            k = 3 if block.type.startswith("triangle") else 4
            pad = np.full((n, 4), -1, dtype=np.int64)
            pad[:, :k] = data[:, :k]
            faces.append(pad)
            ftags.append(tags)
            prev = full.get(block.type)
            full[block.type] = (data, tags) if prev is None else \
                (np.vstack([prev[0], data]), np.concatenate([prev[1], tags]))
        else:
            raise AssertionError(f"{path}: unexpected cell type {block.type}")
    return VolumeData(np.asarray(mesh.points, dtype=np.float64), cells,
                      np.vstack(faces) if faces else None,
                      np.concatenate(ftags) if ftags else None, full, mesh)


def read_vtp_polys(path: Path):
    """A face VTP through VTK's XML reader, polygons of 3 or 4 corners: (points, (m, 4)
    corners padded with -1, cell arrays, point arrays)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, f"{path}: VTK reader error {reader.GetErrorCode()}"
    poly = reader.GetOutput()
    assert poly.GetNumberOfPolys() > 0, f"{path}: no polygons"
    assert poly.GetNumberOfVerts() == 0 and poly.GetNumberOfLines() == 0 \
        and poly.GetNumberOfStrips() == 0, f"{path}: cells other than polygons"
    cells = poly.GetPolys()
    offsets = vtk_to_numpy(cells.GetOffsetsArray()).astype(np.int64)
    conn = vtk_to_numpy(cells.GetConnectivityArray()).astype(np.int64)
    sizes = np.diff(offsets)
    assert set(np.unique(sizes).tolist()) <= {3, 4}, f"{path}: polygons of sizes {set(sizes)}"
    pad = np.full((len(sizes), 4), -1, dtype=np.int64)
    for k in (3, 4):
        rows = np.nonzero(sizes == k)[0]
        if len(rows):
            pad[rows, :k] = conn[offsets[rows][:, None] + np.arange(k)[None, :]]

    def arrays(fields):
        return {fields.GetArray(i).GetName(): _flat(vtk_to_numpy(fields.GetArray(i)))
                for i in range(fields.GetNumberOfArrays()) if fields.GetArray(i) is not None}

    pts = vtk_to_numpy(poly.GetPoints().GetData()).astype(np.float64)
    return pts, pad, arrays(poly.GetCellData()), arrays(poly.GetPointData())


class VolumeCase(Case):
    """A --volume run: its report's volume_mesh section and each volume file, read once."""

    @property
    def vm(self) -> dict:
        return self.report["volume_mesh"]

    def vregion(self, rid: int) -> dict:
        for r in self.vm["regions"]:
            if r["id"] == rid:
                return r
        raise AssertionError(f"region id {rid} not in volume_mesh ({self.vm['regions']})")

    @property
    def region_names_by_id(self) -> dict:
        return {r["id"]: r["name"] for r in self.vm["regions"]}

    def face_name(self, fid: int) -> str:
        if fid in FIXED_FACE_NAMES:
            return FIXED_FACE_NAMES[fid]
        # Cap tags are named by the region's fixed id, whatever --regions calls the region
        # (aneupy's media_solid has media_inlet), as in the surface files' tags.
        rid, end = divmod(fid, 10)
        return CANONICAL_REGION_NAMES[rid] + {1: "_inlet", 2: "_outlet"}[end]

    def read(self, filename: str) -> VolumeData:
        key = ("volume", filename)
        if key not in self._cache:
            path = self.out / filename
            assert path.is_file(), f"{path} missing (files: {sorted(os.listdir(self.out))})"
            region_key = {".msh": "gmsh:physical", ".vtu": "ModelRegionID",
                          ".vtk": "ModelRegionID", ".inp": "cell_sets"}[path.suffix]
            self._cache[key] = _meshio_volume(path, region_key)
        return self._cache[key]

    @property
    def vtu(self) -> VolumeData:
        """mesh.vtu, the reference numbering: node i has GlobalNodeID i + 1."""
        return self.read("mesh.vtu")

    def face_vtp(self, fid: int):
        key = ("face-vtp", fid)
        if key not in self._cache:
            self._cache[key] = read_vtp_polys(self.out / f"mesh_{self.face_name(fid)}.vtp")
        return self._cache[key]


class VolumeCaseStore(CaseStore):
    def __getitem__(self, name: str) -> VolumeCase:
        if name not in self._cases:
            out = self._factory.mktemp(f"vcase-{name}") / "out"
            case = run_ok(VOLUME_CASES[name], out)
            self._cases[name] = VolumeCase(case.out, case.args, case.proc)
        return self._cases[name]


@pytest.fixture(scope="session")
def volume_cases(tmp_path_factory) -> VolumeCaseStore:
    return VolumeCaseStore(tmp_path_factory)


def match_points(a: np.ndarray, b: np.ndarray, approx: bool = False) -> np.ndarray:
    """perm with a[i] == b[perm[i]] exactly, for two lists of the same distinct points (as two
    files number the same nodes); asserts that they are the same set. `approx` for Abaqus INP,
    whose 20-character reals keep 13 or more digits where the shortest round trip is longer
    (rounding noise about zero): points are then ordered on a 1e-9 mm grid and must agree to
    1e-12 relative to the coordinate (or 1e-12 mm)."""
    assert a.shape == b.shape, (a.shape, b.shape)
    ka, kb = (np.round(a, 9), np.round(b, 9)) if approx else (a, b)
    oa = np.lexsort(ka.T[::-1])
    ob = np.lexsort(kb.T[::-1])
    if approx:
        gap = np.abs(a[oa] - b[ob]) / np.maximum(1.0, np.abs(b[ob]))
        assert gap.max(initial=0.0) <= 1e-12, "the two files do not hold the same node positions"
    else:
        assert np.array_equal(a[oa], b[ob]), "the two files do not hold the same node positions"
    sb = b[ob]
    assert not np.any(np.all(sb[1:] == sb[:-1], axis=1)), "two nodes at the same position"
    perm = np.empty(len(a), dtype=np.int64)
    perm[oa] = ob
    return perm


def sorted_rows(a: np.ndarray) -> np.ndarray:
    """Rows of an integer array in lexicographic order (for order-free comparison)."""
    a = np.asarray(a)
    return a[np.lexsort(a.T[::-1])] if len(a) else a


def row_keys(a: np.ndarray) -> np.ndarray:
    """One hashable void scalar per row of an int64 array (fast unique / isin on rows)."""
    a = np.ascontiguousarray(a, dtype=np.int64)
    return a.view(np.dtype((np.void, a.dtype.itemsize * a.shape[1]))).ravel()


def tet_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volumes of tets (corner nodes 0-3): positive for right-handed (VTK) order."""
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) / 6.0


def tet_dihedral_angles(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """(m, 6) interior dihedral angles in degrees at the edges (0,1) (0,2) (0,3) (1,2) (1,3)
    (2,3): the angle at edge (i, j) is pi minus the angle between the outward normals of the
    two faces that meet there, by atan2 (accurate near 0 and pi)."""
    p = np.stack([points[tets[:, k]] for k in range(4)], axis=1)
    n = np.stack([np.cross(p[:, j] - p[:, i], p[:, k] - p[:, i])
                  for i, j, k in CELL_FACES["tetra"]], axis=1)   # outward, opposite vertex v
    out = []
    for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)):
        k, l = [v for v in range(4) if v not in (i, j)]
        nk, nl = n[:, k], n[:, l]
        out.append(np.degrees(np.arctan2(np.linalg.norm(np.cross(nk, nl), axis=1),
                                         -np.einsum("ij,ij->i", nk, nl))))
    return np.stack(out, axis=1)


def tet_radius_ratios(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """3 * inradius / circumradius (1 for the regular tet, 0 for a flat one)."""
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    vol = tet_volumes(points, tets)
    area = sum(0.5 * np.linalg.norm(np.cross(q - p, r - p), axis=1)
               for p, q, r in ((b, c, d), (a, d, c), (a, b, d), (a, c, b)))
    r_in = 3.0 * vol / area
    u, v, w = b - a, c - a, d - a
    num = (np.einsum("ij,ij->i", u, u)[:, None] * np.cross(v, w)
           + np.einsum("ij,ij->i", v, v)[:, None] * np.cross(w, u)
           + np.einsum("ij,ij->i", w, w)[:, None] * np.cross(u, v))
    r_out = np.linalg.norm(num, axis=1) / (12.0 * vol)
    return 3.0 * r_in / r_out


def corner_jacobians(points: np.ndarray, kind: str, conn: np.ndarray) -> np.ndarray:
    """(m, corners) Jacobian determinants at the corners, all positive for a valid cell (a
    necessary condition): for hexahedra and wedges (VTK ordering) the triple products of the
    three edges leaving each corner, right-handed; for tets 6 x the signed volume; for tet10
    the determinant of the quadratic map at each corner."""
    if kind == "tetra":
        return np.repeat(6.0 * tet_volumes(points, conn)[:, None], 4, axis=1)
    if kind == "tetra10":
        # det J of the quadratic map at each corner c: along the edge to corner o the
        # tangent is 4 m(c, o) - 3 x(c) - x(o) (x(o) - x(c) when the mid node m is the
        # midpoint). A curved edge that bows further than the tet is thick turns it negative.
        mid = {}
        for k, (i, j) in enumerate(TET10_EDGES):
            mid[(i, j)] = mid[(j, i)] = 4 + k
        out = []
        for c, order in ((0, (1, 2, 3)), (1, (2, 0, 3)), (2, (0, 1, 3)), (3, (0, 2, 1))):
            t = [4 * points[conn[:, mid[(c, o)]]] - 3 * points[conn[:, c]] - points[conn[:, o]]
                 for o in order]
            out.append(np.einsum("ij,ij->i", t[0], np.cross(t[1], t[2])))
        return np.stack(out, axis=1)
    if kind == "hexahedron":
        # (corner, its three neighbours in right-handed order)
        nbr = [(0, 1, 3, 4), (1, 2, 0, 5), (2, 3, 1, 6), (3, 0, 2, 7),
               (4, 7, 5, 0), (5, 4, 6, 1), (6, 5, 7, 2), (7, 6, 4, 3)]
    elif kind == "wedge":
        # VTK wedge: (0, 1, 2) faces away from (3, 4, 5), so 0 -> 2 -> 1 turns about +top.
        nbr = [(0, 2, 1, 3), (1, 0, 2, 4), (2, 1, 0, 5),
               (3, 4, 5, 0), (4, 5, 3, 1), (5, 3, 4, 2)]
    else:
        raise AssertionError(kind)
    out = []
    for c, i, j, k in nbr:
        o = points[conn[:, c]]
        out.append(np.einsum("ij,ij->i", points[conn[:, i]] - o,
                             np.cross(points[conn[:, j]] - o, points[conn[:, k]] - o)))
    return np.stack(out, axis=1)


def cell_faces(kind: str, conn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All corner faces of cells of one kind: ((m * faces, 4) corners padded with -1, the
    index of the owning cell within `conn`)."""
    rows, owner = [], []
    for f in CELL_FACES[kind]:
        pad = np.full((len(conn), 4), -1, dtype=np.int64)
        pad[:, :len(f)] = conn[:, list(f)]
        rows.append(pad)
        owner.append(np.arange(len(conn)))
    return np.vstack(rows), np.concatenate(owner)


def face_key_rows(faces: np.ndarray) -> np.ndarray:
    """Orientation-free keys of padded faces: corners sorted, -1 padding last."""
    big = np.where(faces < 0, np.iinfo(np.int64).max, faces)
    s = np.sort(big, axis=1)
    return np.where(s == np.iinfo(np.int64).max, -1, s)


_HEX_REF = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                     [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], dtype=np.float64)


def cell_volumes(points: np.ndarray, kind: str, conn: np.ndarray) -> np.ndarray:
    """Exact volumes of linear cells in VTK ordering (the integral of det J of the isoparametric
    map): tets by the triple product (tet10 by its corners, the volume of the straight-sided
    tet); hexahedra by 2x2x2 Gauss points and wedges by 3 triangle x 2 line points, both exact
    for the polynomial det J of a trilinear / linear-bilinear map."""
    if kind in ("tetra", "tetra10"):
        return tet_volumes(points, conn[:, :4])
    g = np.array([-1.0, 1.0]) / np.sqrt(3.0)
    if kind == "hexahedron":
        p = points[conn]                                      # (m, 8, 3)
        vol = np.zeros(len(conn))
        x = _HEX_REF
        for a in g:
            for b in g:
                for c in g:
                    q = (a, b, c)
                    dn = np.stack([x[:, 0] * (1 + x[:, 1] * q[1]) * (1 + x[:, 2] * q[2]),
                                   x[:, 1] * (1 + x[:, 0] * q[0]) * (1 + x[:, 2] * q[2]),
                                   x[:, 2] * (1 + x[:, 0] * q[0]) * (1 + x[:, 1] * q[1])],
                                  axis=1) / 8.0
                    vol += np.linalg.det(np.einsum("mia,ib->mab", p, dn))
        return vol
    if kind == "wedge":
        # To Gmsh's prism order, whose bottom triangle (0, 1, 2) turns about +t.
        p = points[conn[:, WEDGE_GMSH_TO_VTK]]
        vol = np.zeros(len(conn))
        dl = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
        for r, s in ((1 / 6, 1 / 6), (2 / 3, 1 / 6), (1 / 6, 2 / 3)):
            lam = (1 - r - s, r, s)
            for t in g:
                dn = np.zeros((6, 3))
                for i in range(3):
                    dn[i, :2] = dl[i] * (1 - t) / 2
                    dn[i + 3, :2] = dl[i] * (1 + t) / 2
                    dn[i, 2] = -lam[i] / 2
                    dn[i + 3, 2] = lam[i] / 2
                vol += np.linalg.det(np.einsum("mia,ib->mab", p, dn)) / 6.0
        return vol
    raise AssertionError(kind)


def assert_conforming_tet4(c: "VolumeCase") -> None:
    """A tet4 run's mesh.vtu read by meshio: positive tets that fill each region's report
    volume, no face in more than two tets, and the faces of one tet exactly the faces of the
    boundary-tagged VTPs (outer wall, inlets, outlets)."""
    vtu = c.vtu
    assert set(vtu.cells) == {"tetra"}, set(vtu.cells)
    tets = vtu.cells["tetra"]
    vol = tet_volumes(vtu.points, tets.conn)
    assert vol.min() > 0, f"{int((vol <= 0).sum())} tets of volume <= 0"
    # Per region the tets fill the report's volume of the region (the closed surface's).
    want = {REGION_IDS[r["name"]]: r["volume"] for r in c.report["regions"]}
    assert sorted(np.unique(tets.region).tolist()) == sorted(want)
    for rid, v in want.items():
        got = float(vol[tets.region == rid].sum())
        assert rel(got, v) < 1e-9, (rid, got, v)
        assert rel(got, c.vregion(rid)["volume"]) < 1e-9
    # Conformity: no face in more than two tets; faces of one tet are exactly the faces of the
    # boundary-tagged VTPs (outer wall, inlets, outlets).
    faces, _ = cell_faces("tetra", tets.conn)
    keys, counts = np.unique(row_keys(face_key_rows(faces)), return_counts=True)
    assert counts.max() <= 2, f"{int((counts > 2).sum())} faces in more than two tets"
    boundary = []
    for fid in c.vm["face_ids"]:
        if fid in INTERFACE_FACE_IDS:
            continue
        _, polys, cd, pd = c.face_vtp(fid)
        assert np.all(cd["ModelFaceID"] == fid)
        gid = pd["GlobalNodeID"].astype(np.int64)
        boundary.append(np.where(polys < 0, -1, gid[np.maximum(polys, 0)] - 1))
    tagged = np.unique(row_keys(face_key_rows(np.vstack(boundary))))
    once = keys[counts == 1]
    assert len(once) == len(tagged) and np.all(np.isin(once, tagged)), \
        f"{len(once)} faces in one tet, {len(tagged)} boundary-tagged faces"


@pytest.fixture(scope="module")
def gmsh_api():
    """The gmsh API, initialised once per test module and quiet."""
    import gmsh

    gmsh.initialize(interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.Verbosity", 1)
    yield gmsh
    gmsh.finalize()
