"""Simulation-ready geometry of abdominal aortic aneurysms (AAA), from Python.

The same library as the ``aneumesh`` command-line tool, called in-process: closed, conforming,
tagged layer surfaces of the lumen, thrombus (ILT) and wall layers, and one conforming, tagged
volume mesh of all of them, as numpy arrays, or written to a folder byte for byte as the CLI
writes them. Units are millimetres throughout.

>>> import aneumesh
>>> model = aneumesh.idealized(radius_dilated=20, wall_thickness_ILT=3)
>>> lumen = model.surfaces["lumen"]
>>> lumen.vertices.shape, lumen.triangles.dtype              # (N, 3) float64, (M, 3) uint32
>>> model.report["regions"][0]["volume"]                     # report.json as a dict
>>> vm = model.volume_mesh("tet4", wall_layers=1)            # a conforming tet mesh
>>> vm.to_meshio().write("aaa.vtu")                          # needs meshio
>>> model.write("out/aaa")                                   # the CLI's files, atomically

Parameters are the CLI's flags, spelled with ``_`` for ``-`` (``radius_dilated``,
``wall_thickness_ILT`` or ``wall_thickness_ilt``, ``edge_length``, ``volume="tet4"``,
``formats=["stl", "vtp"]``, ``threads=2``, ...); README.md lists them all with their defaults.

Errors: bad input raises ``ValueError`` with the library's message, which names the field, the
value and the limit; a valid input whose geometry cannot be built (a sweep that would fold at a
bend, a layer that would pinch) raises :class:`GeometryError`; a file that cannot be read or
written raises ``OSError``.

Every build runs on the request's ``threads`` workers (default: one per core) with the GIL
released, and gives the same arrays and files on any thread count.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Dict, Iterator, List, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import GeometryError

__all__ = [
    "GeometryError",
    "Model",
    "Surface",
    "VolumeMesh",
    "CellBlock",
    "FaceBlock",
    "Case",
    "idealized",
    "sections",
    "patient",
    "vmtk",
    "simvascular",
    "cohort",
    "build",
    "__version__",
]

__version__: str = _native.__version__

PathLike = Union[str, "os.PathLike[str]"]

# numpy dtypes of what crosses from Rust: little-endian, whatever the host's order.
_F64 = np.dtype("<f8")
_U32 = np.dtype("<u4")


def _array(buf: bytearray, dtype: np.dtype, cols: int = 0) -> np.ndarray:
    """A numpy view (no copy) of little-endian bytes from the native module; (n, cols) when
    cols is given. Writable: the buffer is a bytearray owned by the array."""
    a = np.frombuffer(buf, dtype=dtype)
    return a.reshape(-1, cols) if cols else a


# --------------------------------------------------------------------------------------------
# Requests: keyword arguments to the library's JSON form


def _jsonable(value: Any, field: str) -> Any:
    """Plain JSON values of an argument: paths to strings, numpy arrays and scalars to lists and
    numbers, tuples to lists. A non-finite number is refused here, naming the field, since JSON
    cannot carry it to the library."""
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist(), field)
    if isinstance(value, np.generic):
        return _jsonable(value.item(), field)
    if isinstance(value, bool) or value is None or isinstance(value, (str, int)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{field} = {value}: must be a finite number")
        return value
    if isinstance(value, dict):
        return {str(k): _jsonable(v, f"{field}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, f"{field}[{i}]") for i, v in enumerate(value)]
    raise TypeError(f"{field}: cannot pass a {type(value).__name__} to aneumesh")


def _json(fields: Dict[str, Any]) -> str:
    return json.dumps({k: _jsonable(v, k) for k, v in fields.items()})


def _request(mode: str, fields: Dict[str, Any]) -> "_native.Request":
    if isinstance(fields.get("formats"), str):      # "stl,vtp", as the CLI's flag takes them
        fields = {**fields, "formats": fields["formats"].split(",")}
    return _native.Request.from_json(_json({"mode": mode, **fields}))


def _readable(path: PathLike) -> PathLike:
    """`path` itself, once it opens for reading. The library reports an input file it cannot
    read as bad input (the CLI exits 2 on it, naming the field); Python raises the OSError of
    the failed open instead (FileNotFoundError, PermissionError, ... with the file name)."""
    with open(path, "rb"):
        pass
    return path


def _path_or_data(value: Any) -> Any:
    """A path (str or os.PathLike), checked to be readable; anything else (an array, nested
    lists) as a nested list of floats."""
    if isinstance(value, (str, os.PathLike)):
        return _readable(value)
    return np.asarray(value, dtype=np.float64).tolist()


# --------------------------------------------------------------------------------------------
# Results


class Surface:
    """One region's closed surface: numpy arrays, shared with the neighbouring regions at
    their interfaces (the same positions and the same global node ids).

    Attributes:
        name: the file stem (``lumen``, ``ilt``, ``intima``, ..., or AneuPy's names with
            ``regions="aneupy"``).
        region: the region (``lumen``, ``ilt``, ``intima``, ``media``, ``adventitia``,
            ``wall``, ``intima_ilt``).
        vertices: (N, 3) float64 positions [mm].
        triangles: (M, 3) uint32 vertex indices, counter-clockwise seen from outside.
        face_tags: (M,) uint32 face tag id per triangle (1 ``lumen_wall``, ..., 10 r + 1
            ``<region>_inlet``, 10 r + 2 ``<region>_outlet``, 300 + 10 r + 1 and + 2
            ``<region>_outlet_left_iliac`` / ``_right_iliac``; :attr:`face_tag_names`).
        global_node_ids: (N,) uint32 id of each vertex in the whole model (1-based, the VTP
            files' ``GlobalNodeID``).
    """

    __slots__ = ("name", "region", "vertices", "triangles", "face_tags", "global_node_ids")

    def __init__(self, name: str, region: str, vertices: np.ndarray, triangles: np.ndarray,
                 face_tags: np.ndarray, global_node_ids: np.ndarray) -> None:
        self.name = name
        self.region = region
        self.vertices = vertices
        self.triangles = triangles
        self.face_tags = face_tags
        self.global_node_ids = global_node_ids

    @property
    def face_tag_names(self) -> Dict[int, str]:
        """The name of each face tag id present (``{1: "lumen_wall", 11: "lumen_inlet", ...}``)."""
        return {int(i): _face_name(int(i)) for i in np.unique(self.face_tags)}

    def volume(self) -> float:
        """The enclosed volume [mm^3] (divergence theorem, positive for outward normals)."""
        p = self.vertices - self.vertices.mean(axis=0)
        a, b, c = (p[self.triangles[:, k]] for k in range(3))
        return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)

    def area(self) -> float:
        """The surface area [mm^2]."""
        a, b, c = (self.vertices[self.triangles[:, k]] for k in range(3))
        return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())

    def to_meshio(self) -> Any:
        """A ``meshio.Mesh`` of triangles with cell data ``ModelFaceID`` and point data
        ``GlobalNodeID`` (needs meshio)."""
        meshio = _optional("meshio", "to_meshio")
        return meshio.Mesh(self.vertices, [("triangle", self.triangles)],
                           cell_data={"ModelFaceID": [self.face_tags]},
                           point_data={"GlobalNodeID": self.global_node_ids})

    def to_pyvista(self) -> Any:
        """A ``pyvista.PolyData`` with cell data ``ModelFaceID`` and point data
        ``GlobalNodeID`` (needs pyvista)."""
        pv = _optional("pyvista", "to_pyvista")
        faces = np.hstack([np.full((len(self.triangles), 1), 3, dtype=np.int64),
                           self.triangles.astype(np.int64)]).ravel()
        poly = pv.PolyData(self.vertices, faces)
        poly.cell_data["ModelFaceID"] = self.face_tags
        poly.point_data["GlobalNodeID"] = self.global_node_ids
        return poly

    def __repr__(self) -> str:
        return (f"Surface({self.name!r}, region={self.region!r}, "
                f"{len(self.vertices)} vertices, {len(self.triangles)} triangles)")


class CellBlock(NamedTuple):
    """Cells of one kind: ``kind`` (``tet4``, ``tet10``, ``hex8``, ``wedge6``), ``connectivity``
    (n, nodes per cell) uint32 node indices, ``region_ids`` (n,) uint32 region id per cell."""
    kind: str
    connectivity: np.ndarray
    region_ids: np.ndarray


class FaceBlock(NamedTuple):
    """Tagged faces of one kind: ``kind`` (``tri3``, ``tri6``, ``quad4``), ``connectivity``
    (n, nodes per face) uint32 node indices, ``face_ids`` (n,) uint32 face tag id per face."""
    kind: str
    connectivity: np.ndarray
    face_ids: np.ndarray


# Cell and face kinds: meshio's names and VTK's cell type ids. The node orderings are the ones
# the library's VTU writer uses (VTK's for tets and hexahedra, mid-edge nodes of tet10 in VTK's
# order; the wedge passes through as the library stores it, which VTK accepts as valid).
_MESHIO = {"tet4": "tetra", "tet10": "tetra10", "hex8": "hexahedron", "wedge6": "wedge",
           "tri3": "triangle", "tri6": "triangle6", "quad4": "quad"}
_VTK_TYPE = {"tet4": 10, "tet10": 24, "hex8": 12, "wedge6": 13, "tri3": 5, "tri6": 22, "quad4": 9}


class VolumeMesh:
    """One conforming volume mesh of every region, with shared nodes on every interface; with
    ``volume_regions`` (``"fluid"``, ``"solid"``, ``"ilt,wall"``) only the selected regions,
    the very mesh the volume files hold (nodes renumbered in their old order, an interface
    whose other side is dropped now a boundary face oriented out of the kept part).

    Attributes:
        points: (N, 3) float64 node positions [mm].
        cells: list of :class:`CellBlock` (kind, connectivity, region_ids).
        faces: list of :class:`FaceBlock` (kind, connectivity, face_ids): the boundary (inlet
            and outlet per region, ``outer_wall``) and the interfaces (``lumen_wall``, ...) as
            tagged interior facets.
        region_names: region id -> name (``{1: "lumen", 3: "intima", ...}``).
        face_names: face tag id -> name (``{1: "lumen_wall", 11: "lumen_inlet", ...}``).
        model: the :class:`Model` this mesh belongs to (its surfaces are the whole mesh's
            boundary and interface faces, its report has the whole mesh's quality in
            ``volume_mesh`` and, with ``volume_regions``, this part's counts in
            ``volume_mesh["written"]``).
    """

    def __init__(self, model: "Model", parts: Tuple[bytearray, list, list]) -> None:
        nodes, cells, faces = parts
        self.model = model
        self.points: np.ndarray = _array(nodes, _F64, 3)
        self.cells: List[CellBlock] = [
            CellBlock(kind, _array(conn, _U32, k), _array(ids, _U32)) for kind, k, conn, ids in cells]
        self.faces: List[FaceBlock] = [
            FaceBlock(kind, _array(conn, _U32, k), _array(ids, _U32)) for kind, k, conn, ids in faces]
        names = {r["id"]: r["name"]
                 for r in (model.report.get("volume_mesh") or {}).get("regions", [])}
        self.region_names: Dict[int, str] = {
            int(i): names.get(int(i), _native.region_name(int(i)) or f"region_{int(i)}")
            for i in self._ids(b.region_ids for b in self.cells)}
        self.face_names: Dict[int, str] = {
            int(i): _face_name(int(i)) for i in self._ids(b.face_ids for b in self.faces)}

    @staticmethod
    def _ids(arrays: Any) -> List[int]:
        arrays = list(arrays)
        return np.unique(np.concatenate(arrays)).tolist() if arrays else []

    @property
    def cell_count(self) -> int:
        return sum(len(b.region_ids) for b in self.cells)

    def region_volumes(self) -> Dict[str, float]:
        """Volume [mm^3] of each region's linear tets (tet4, and tet10 by its corners); other
        kinds raise ValueError."""
        out: Dict[str, float] = {}
        for b in self.cells:
            if b.kind not in ("tet4", "tet10"):
                raise ValueError(f"region_volumes: cells of kind {b.kind} (only tets)")
            p = [self.points[b.connectivity[:, k]] for k in range(4)]
            vol = np.einsum("ij,ij->i", p[1] - p[0], np.cross(p[2] - p[0], p[3] - p[0])) / 6.0
            for rid in np.unique(b.region_ids):
                name = self.region_names[int(rid)]
                out[name] = out.get(name, 0.0) + float(vol[b.region_ids == rid].sum())
        return out

    def to_meshio(self, faces: bool = True) -> Any:
        """A ``meshio.Mesh``: the cells, then (``faces=True``) the tagged faces, with cell data
        ``ModelRegionID`` (0 on faces) and ``ModelFaceID`` (0 on cells), point data
        ``GlobalNodeID`` (1-based, as in mesh.vtu). Needs meshio."""
        meshio = _optional("meshio", "to_meshio")
        blocks = [(b.kind, b.connectivity, b.region_ids, None) for b in self.cells]
        if faces:
            blocks += [(b.kind, b.connectivity, None, b.face_ids) for b in self.faces]
        zeros = lambda n: np.zeros(n, dtype=np.uint32)  # noqa: E731
        return meshio.Mesh(
            self.points,
            [(_MESHIO[kind], conn) for kind, conn, _, _ in blocks],
            cell_data={
                "ModelRegionID": [r if r is not None else zeros(len(c)) for _, c, r, _ in blocks],
                "ModelFaceID": [f if f is not None else zeros(len(c)) for _, c, _, f in blocks],
            },
            point_data={"GlobalNodeID": np.arange(1, len(self.points) + 1, dtype=np.uint32)},
        )

    def to_pyvista(self, faces: bool = False) -> Any:
        """A ``pyvista.UnstructuredGrid`` of the cells (and with ``faces=True`` the tagged
        faces), with cell data ``ModelRegionID`` and ``ModelFaceID`` (0 where not
        applicable) and point data ``GlobalNodeID``. Needs pyvista."""
        pv = _optional("pyvista", "to_pyvista")
        blocks = [(b.kind, b.connectivity, b.region_ids, None) for b in self.cells]
        if faces:
            blocks += [(b.kind, b.connectivity, None, b.face_ids) for b in self.faces]
        cells, types, region, face = [], [], [], []
        for kind, conn, r, f in blocks:
            n, k = conn.shape
            cells.append(np.hstack([np.full((n, 1), k, dtype=np.int64), conn.astype(np.int64)]).ravel())
            types.append(np.full(n, _VTK_TYPE[kind], dtype=np.uint8))
            region.append(r if r is not None else np.zeros(n, dtype=np.uint32))
            face.append(f if f is not None else np.zeros(n, dtype=np.uint32))
        grid = pv.UnstructuredGrid(np.concatenate(cells), np.concatenate(types), self.points)
        grid.cell_data["ModelRegionID"] = np.concatenate(region)
        grid.cell_data["ModelFaceID"] = np.concatenate(face)
        grid.point_data["GlobalNodeID"] = np.arange(1, len(self.points) + 1, dtype=np.uint32)
        return grid

    def __repr__(self) -> str:
        kinds = ", ".join(f"{len(b.region_ids)} {b.kind}" for b in self.cells)
        return f"VolumeMesh({len(self.points)} nodes, {kinds})"


class Model:
    """One built case: its region surfaces, its report, and (when built with ``volume=``) its
    volume mesh, held in memory; nothing is written until :meth:`write`.

    Attributes:
        request: the library request it was built from (``request.to_argv()`` gives the CLI
            arguments that build the same files).
    """

    def __init__(self, built: "_native.Build", request: "_native.Request") -> None:
        self._build = built
        self.request = request
        self._volumes: Dict[str, VolumeMesh] = {}

    @cached_property
    def surfaces(self) -> Dict[str, Surface]:
        """Region file stem -> :class:`Surface`, in region order (lumen first)."""
        out = {}
        for name, region, pos, tris, tags, gids in self._build.surfaces():
            out[name] = Surface(name, region, _array(pos, _F64, 3), _array(tris, _U32, 3),
                                _array(tags, _U32), _array(gids, _U32))
        return out

    @cached_property
    def report(self) -> Dict[str, Any]:
        """report.json as a dict (inputs, resolution, per region volume and area,
        descriptors, thicknesses, warnings, ``volume_mesh`` quality, ``timings_ms``)."""
        return json.loads(self._build.report_json())

    @property
    def argv(self) -> List[str]:
        """The CLI arguments that build this model (add ``--out DIR``)."""
        return list(self.request.to_argv())

    def files(self) -> Dict[str, bytes]:
        """Every file :meth:`write` writes, name -> bytes, as the CLI writes them."""
        return dict(self._build.files())

    def volume_mesh(self, kind: str = "tet4", **options: Any) -> VolumeMesh:
        """The conforming volume mesh of every region, or of the regions ``volume_regions``
        selects: the mesh the volume files hold, as the CLI writes it.

        Args:
            kind: ``tet4``, ``tet10`` or ``hex8`` (hexahedra and wedges).
            **options: the CLI's volume flags: ``wall_layers``, ``ilt_layers``,
                ``bl_first_height``, ``bl_growth``, ``bl_count``, ``volume_regions``
                (``"fluid"``, ``"solid"`` or region names, ``"ilt,wall"``), and any other
                field to override for the mesh (``edge_length``, ...).

        A model built with ``volume=kind`` and no options returns its own mesh. Otherwise the
        case is built again with ``volume=kind`` and the options; the mesh's
        :attr:`VolumeMesh.model` is that build, whose surfaces are the mesh's boundary (a
        volume build keeps rings within three lumen edge lengths of each other, so they can
        differ from this model's surfaces). Meshes are cached per kind and options.
        """
        key = _json({"volume": kind, **options})
        if key in self._volumes:
            return self._volumes[key]
        parts = None if options else self._build.volume()
        if parts is not None and _volume_kind(parts) == kind:
            vm = VolumeMesh(self, parts)
        else:
            request = self.request.with_json(key)
            model = Model(_build_native(request), request)
            parts = model._build.volume()
            assert parts is not None, "a build with volume set has a volume mesh"
            vm = VolumeMesh(model, parts)
        self._volumes[key] = vm
        return vm

    def write(self, directory: PathLike, formats: Optional[Sequence[str]] = None) -> Path:
        """Writes the model's files into ``directory`` (created if missing) through the
        library's atomic writer: all of them or none, the same bytes as the CLI with
        ``--out directory`` (``report.json`` differs only in ``timings_ms``).

        ``formats`` (``["stl", "vtp"]``, ``["msh", "vtu"]``, ...) builds the case again with
        those formats; by default the model's own are written. Raises OSError when the folder
        cannot be written. Returns the folder as a Path.
        """
        if formats is None:
            self._build.write(os.fspath(directory))
        else:
            if isinstance(formats, str):
                formats = formats.split(",")
            request = self.request.with_json(_json({"formats": list(formats)}))
            _build_native(request).write(os.fspath(directory))
        return Path(directory)

    def __repr__(self) -> str:
        regions = ", ".join(self.surfaces)
        return f"Model({self.report.get('mode', '?')}: {regions})"


def _volume_kind(parts: Tuple[bytearray, list, list]) -> str:
    kinds = {kind for kind, _, _, _ in parts[1]}
    if kinds <= {"hex8", "wedge6"}:
        return "hex8"
    return "tet10" if "tet10" in kinds else "tet4"


def _face_name(fid: int) -> str:
    return _native.face_tag_name(fid) or f"face_{fid}"


def _optional(module: str, method: str) -> Any:
    """Imports an optional dependency, or says how to get it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(
            f"{method}() needs the {module} package: pip install {module} "
            f"(or pip install 'aneumesh[{module}]')") from exc


def _build_native(request: "_native.Request") -> "_native.Build":
    return _native.build(request)


# --------------------------------------------------------------------------------------------
# Entry points


def build(request: "_native.Request") -> Model:
    """Builds a library request (as :func:`cohort` cases carry them) into a :class:`Model`."""
    return Model(_build_native(request), request)


def idealized(**params: Any) -> Model:
    """An idealized AAA from AneuPy's nine parameters or shape descriptors.

    Keyword arguments are the CLI's ``aneumesh idealized`` flags with ``_`` for ``-``:
    ``length`` (100), ``radius_nondilated`` (5), ``radius_dilated`` (12),
    ``wall_thickness_intima`` / ``_media`` / ``_adventitia`` (1 each), ``wall_thickness_ILT``
    or ``wall_thickness_ilt`` (0), ``x_shift`` (4), ``y_shift`` (0); ``config`` (the path of
    AneuPy's parameter JSON; arguments override its values); descriptors ``d_max``, ``l_aaa``, ``d_pn``, ``d_dn``,
    ``beta``, ``gamma``, ``chi``; ``sac_ellipticity``, ``sac_ellipse_angle``, ``ilt_angle``,
    ``ilt_width``; ``regions`` (``"layered"``, ``"wall"``, ``"aneupy"``); ``iliacs=True`` to
    end the aorta in the iliac bifurcation, shaped by ``iliac_radius`` (and ``_left`` /
    ``_right``), ``iliac_angle`` (full angle; ``iliac_angle_left`` / ``_right`` from the
    axis), ``iliac_length`` and ``crotch_radius`` (surfaces only for now); and the options
    every mode takes (see :func:`sections`). Lengths in mm, angles in degrees.

    Raises ValueError (bad input, naming the field), GeometryError, or OSError (a config
    file that cannot be read).
    """
    for key in ("config", "config_file"):
        if isinstance(params.get(key), (str, os.PathLike)):
            _readable(params[key])
    return build(_request("idealized", _iliacs(dict(params))))


_ILIAC_KEYS = (
    "iliac_radius", "iliac_radius_left", "iliac_radius_right", "iliac_angle",
    "iliac_angle_left", "iliac_angle_right", "iliac_length", "crotch_radius",
)


def _iliacs(params: Dict[str, Any]) -> Dict[str, Any]:
    """The CLI's flat iliac flags as the request's ``iliacs`` object: ``iliacs=True`` (or a dict
    of the same keys) turns the bifurcation on; an iliac key without it is bad input, as the
    CLI refuses it (it would silently change nothing)."""
    shaped = {k: params.pop(k) for k in _ILIAC_KEYS if k in params}
    flag = params.pop("iliacs", None)
    if isinstance(flag, dict):
        params["iliacs"] = {**flag, **shaped}
    elif flag is True:
        params["iliacs"] = shaped
    elif shaped:
        raise ValueError(f"{next(iter(shaped))}: needs iliacs=True (it shapes the iliac bifurcation)")
    return params


def sections(config: Union[PathLike, Dict[str, Any]], **options: Any) -> Model:
    """Lofts manual cross-sections (or combines lofted solids by expressions).

    Args:
        config: the sections JSON as a dict, or the path of a JSON file (format in the
            README: ``stations`` or ``solids`` + ``regions``, ``frame``, ``interpolation``,
            ``layers``).
        **options: the options of every mode, the CLI's flags with ``_`` for ``-``:
            ``formats`` (list: ``stl``, ``obj``, ``vtk``, ``vtp``; with a volume ``msh``,
            ``msh22``, ``vtu``, ``inp``, ``foam``, ``mesh-complete``; CAD solids of a loft
            ``step``, ``iges``), ``volume`` (``tet4``, ``tet10``, ``hex8``), ``volume_regions``
            (``fluid``, ``solid`` or ``"ilt,wall"``),
            ``wall_layers``, ``ilt_layers``, ``bl_first_height``, ``bl_growth``, ``bl_count``,
            ``binary``, ``stl_ascii``, ``vtp_binary``, ``inp_hex_type`` (``C3D8I``, ``C3D8R``,
            ``C3D8``), ``edge_length``, ``segments``,
            ``chord_tol``, ``extend_inlet``, ``extend_outlet``, ``ilt_cutoff``, ``interp``,
            ``threads``, ``preview``, ``preview_title``.

    Raises ValueError (bad input, naming the field), GeometryError, or OSError (a file that
    cannot be read).
    """
    if isinstance(config, (str, os.PathLike)):
        _readable(config)
    else:
        config = dict(config)
    return build(_request("sections", {"config": config, **options}))


def patient(centerline: Any, wall_area: Any, lumen_area: Any, **options: Any) -> Model:
    """A patient-specific model from a centerline and area profiles.

    Args:
        centerline: (n, 3) points [mm] (a numpy array or nested lists), or the path of a
            file with one ``x, y, z`` per line.
        wall_area: (m, 2) rows of ``length, area`` [mm, mm^2] of the outer wall, or a path.
        lumen_area: the same for the lumen.
        **options: the CLI's ``aneumesh patient`` flags with ``_`` for ``-``: ``normal``
            (``"tangent"`` or ``"z"``), ``wall_thickness``, ``smooth``, ``wall_area_scale``,
            ``lumen_area_scale``, ``ilt_angle``, ``ilt_width``, ``profile_axis``
            (``"arc-length"``, or ``"z"`` for AneuPy's rule: radii read at each centerline
            point's z), and the options of every mode (see :func:`sections`).

    Raises ValueError (bad input, naming the field), GeometryError, or OSError.
    """
    fields = {"centerline": _path_or_data(centerline), "wall_area": _path_or_data(wall_area),
              "lumen_area": _path_or_data(lumen_area), **options}
    return build(_request("patient", fields))


def vmtk(centerlines: Any, **options: Any) -> Model:
    """A vessel from a VMTK centerlines file (``vmtkcenterlines``' VTK XML PolyData) and its
    radius array.

    Args:
        centerlines: the path of the .vtp file (ascii, binary or appended; zlib or not).
        **options: the CLI's ``aneumesh vmtk`` flags with ``_`` for ``-``: ``radius_array``
            (default ``"MaximumInscribedSphereRadius"``), ``radius_scale``, ``line`` (which
            polyline, from 0), ``normal``, ``wall_thickness`` (a wall outside the lumen), and
            the options of every mode (see :func:`sections`).

    Raises ValueError (bad input, naming the field), GeometryError, or OSError.
    """
    return build(_request("vmtk", {"centerlines": _readable(centerlines), **options}))


def simvascular(path: Any = None, segmentations: Any = None, project: Any = None, **options: Any) -> Model:
    """A vessel from a SimVascular path (``.pth``) and its segmentations (``.ctgr``), or from a
    project folder with one vessel (its ``Paths/`` and ``Segmentations/``).

    The centerline is the path's own points; each contour is a section in its own plane, at its
    path point, so the lumen passes through every contour.

    Args:
        path: the ``.pth`` file. segmentations: its ``.ctgr`` file.
        project: a project folder instead of the two files.
        **options: the CLI's ``aneumesh simvascular`` flags with ``_`` for ``-``: ``units``
            (``"mm"``, or ``"cm"``: scaled by 10), ``wall_thickness`` (a wall outside the
            lumen, mm), and the options of every mode (see :func:`sections`).

    Raises ValueError (bad input, naming the file, contour and value), GeometryError, or OSError.
    """
    fields = {k: _readable(v) for k, v in
              (("path", path), ("segmentations", segmentations), ("project", project)) if v is not None}
    return build(_request("simvascular", {**fields, **options}))


@dataclass(frozen=True)
class Case:
    """One case of a cohort: its ``id`` (the folder name the CLI gives it), its ``index`` (0
    based), its ``params`` (every parameter of the case, name -> value, in spec order) and the
    library ``request``; :meth:`build` builds it."""
    id: str
    index: int
    params: Dict[str, float]
    request: "_native.Request"

    def build(self) -> Model:
        """Builds the case into a :class:`Model` (``.write(folder)`` writes its files)."""
        return build(self.request)

    @property
    def argv(self) -> List[str]:
        """The CLI arguments of the single run that builds this case."""
        return list(self.request.to_argv())


def cohort(spec: PathLike) -> Iterator[Case]:
    """The cases of a cohort spec (JSON, format in the README), in case order.

    The spec is read and every case's parameters drawn at once, so a bad spec raises here
    (ValueError naming the field, OSError for a file that cannot be read); the cases are then
    yielded one by one, each built only when its :meth:`Case.build` is called::

        for case in aneumesh.cohort("data/cohort/idealized_lhs.json"):
            try:
                case.build().write(f"out/cohort/{case.id}")
            except aneumesh.GeometryError as err:
                print(case.id, "failed:", err)
    """
    cases = [Case(cid, index, dict(params), request)
             for cid, index, params, request in _native.cohort_requests(os.fspath(_readable(spec)))]
    return iter(cases)
