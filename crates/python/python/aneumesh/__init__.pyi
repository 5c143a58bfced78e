"""Type stubs of the aneumesh package (the implementation and its docstrings are in
__init__.py). Keyword arguments are the CLI's flags with ``_`` for ``-``; lengths in mm, angles
in degrees."""

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Iterator, List, Literal, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._native import Request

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

__version__: str

PathLike = Union[str, os.PathLike[str]]
_F64Array = npt.NDArray[np.float64]
_U32Array = npt.NDArray[np.uint32]

class GeometryError(RuntimeError):
    """A valid input whose geometry cannot be built (a sweep that would fold, a layer that
    would pinch); the CLI exits with 1 on the same input."""

class Surface:
    name: str
    region: str
    vertices: _F64Array
    """(N, 3) float64 positions [mm]."""
    triangles: _U32Array
    """(M, 3) uint32 vertex indices, counter-clockwise seen from outside."""
    face_tags: _U32Array
    """(M,) uint32 face tag id per triangle."""
    global_node_ids: _U32Array
    """(N,) uint32 1-based id of each vertex in the whole model."""
    @property
    def face_tag_names(self) -> Dict[int, str]: ...
    def volume(self) -> float: ...
    def area(self) -> float: ...
    def to_meshio(self) -> Any: ...
    def to_pyvista(self) -> Any: ...

class CellBlock(NamedTuple):
    kind: Literal["tet4", "tet10", "hex8", "wedge6"]
    connectivity: _U32Array
    region_ids: _U32Array

class FaceBlock(NamedTuple):
    kind: Literal["tri3", "tri6", "quad4"]
    connectivity: _U32Array
    face_ids: _U32Array

class VolumeMesh:
    points: _F64Array
    cells: List[CellBlock]
    faces: List[FaceBlock]
    region_names: Dict[int, str]
    face_names: Dict[int, str]
    model: Model
    @property
    def cell_count(self) -> int: ...
    def region_volumes(self) -> Dict[str, float]: ...
    def to_meshio(self, faces: bool = True) -> Any:
        """A meshio.Mesh (needs meshio; ImportError saying how to install it otherwise)."""
    def to_pyvista(self, faces: bool = False) -> Any:
        """A pyvista.UnstructuredGrid (needs pyvista)."""

class Model:
    request: Request
    @property
    def surfaces(self) -> Dict[str, Surface]: ...
    @property
    def report(self) -> Dict[str, Any]: ...
    @property
    def argv(self) -> List[str]: ...
    def files(self) -> Dict[str, bytes]: ...
    def volume_mesh(
        self,
        kind: Literal["tet4", "tet10", "hex8"] = "tet4",
        *,
    wall_layers: int = ...,
    ilt_layers: int = ...,
    bl_first_height: float = ...,
    bl_growth: float = ...,
    bl_count: int = ...,
    volume_regions: str = ...,
    **options: Any,
    ) -> VolumeMesh: ...
    def write(self, directory: PathLike, formats: Optional[Sequence[str]] = None) -> Path: ...

@dataclass(frozen=True)
class Case:
    id: str
    index: int
    params: Dict[str, float]
    request: Request
    def build(self) -> Model: ...
    @property
    def argv(self) -> List[str]: ...

def build(request: Request) -> Model: ...
def idealized(
    *,
    config: PathLike = ...,
    length: float = ...,
    radius_nondilated: float = ...,
    radius_dilated: float = ...,
    wall_thickness_intima: float = ...,
    wall_thickness_media: float = ...,
    wall_thickness_adventitia: float = ...,
    wall_thickness_ILT: float = ...,
    wall_thickness_ilt: float = ...,
    x_shift: float = ...,
    y_shift: float = ...,
    d_max: float = ...,
    l_aaa: float = ...,
    d_pn: float = ...,
    d_dn: float = ...,
    beta: float = ...,
    gamma: float = ...,
    chi: float = ...,
    sac_ellipticity: float = ...,
    sac_ellipse_angle: float = ...,
    ilt_angle: float = ...,
    ilt_width: float = ...,
    regions: Literal["layered", "wall", "aneupy"] = ...,
    iliacs: Union[bool, Dict[str, float]] = ...,
    iliac_radius: float = ...,
    iliac_radius_left: float = ...,
    iliac_radius_right: float = ...,
    iliac_angle: float = ...,
    iliac_angle_left: float = ...,
    iliac_angle_right: float = ...,
    iliac_length: float = ...,
    crotch_radius: float = ...,
    formats: Sequence[str] = ...,
    volume: Literal["tet4", "tet10", "hex8"] = ...,
    volume_regions: str = ...,
    wall_layers: int = ...,
    ilt_layers: int = ...,
    bl_first_height: float = ...,
    bl_growth: float = ...,
    bl_count: int = ...,
    binary: bool = ...,
    stl_ascii: bool = ...,
    vtp_binary: bool = ...,
    inp_hex_type: Literal["C3D8I", "C3D8R", "C3D8"] = ...,
    edge_length: float = ...,
    segments: int = ...,
    chord_tol: float = ...,
    extend_inlet: float = ...,
    extend_outlet: float = ...,
    ilt_cutoff: float = ...,
    interp: Literal["pchip", "c2"] = ...,
    threads: int = ...,
    preview: bool = ...,
    preview_title: str = ...,
) -> Model:
    """An idealized AAA (AneuPy's nine parameters or shape descriptors). Raises ValueError
    naming the field, or GeometryError."""

def sections(
    config: Union[PathLike, Dict[str, Any]],
    *,
    formats: Sequence[str] = ...,
    volume: Literal["tet4", "tet10", "hex8"] = ...,
    volume_regions: str = ...,
    wall_layers: int = ...,
    ilt_layers: int = ...,
    bl_first_height: float = ...,
    bl_growth: float = ...,
    bl_count: int = ...,
    binary: bool = ...,
    stl_ascii: bool = ...,
    vtp_binary: bool = ...,
    inp_hex_type: Literal["C3D8I", "C3D8R", "C3D8"] = ...,
    edge_length: float = ...,
    segments: int = ...,
    chord_tol: float = ...,
    extend_inlet: float = ...,
    extend_outlet: float = ...,
    ilt_cutoff: float = ...,
    interp: Literal["pchip", "c2"] = ...,
    threads: int = ...,
    preview: bool = ...,
    preview_title: str = ...,
) -> Model:
    """Lofts manual sections (a dict or a JSON file). Raises ValueError, GeometryError or
    OSError."""

def patient(
    centerline: Union[PathLike, npt.ArrayLike],
    wall_area: Union[PathLike, npt.ArrayLike],
    lumen_area: Union[PathLike, npt.ArrayLike],
    *,
    normal: Literal["tangent", "z"] = ...,
    wall_thickness: float = ...,
    smooth: int = ...,
    wall_area_scale: float = ...,
    lumen_area_scale: float = ...,
    ilt_angle: float = ...,
    ilt_width: float = ...,
    profile_axis: Literal["arc-length", "z"] = ...,
    formats: Sequence[str] = ...,
    volume: Literal["tet4", "tet10", "hex8"] = ...,
    volume_regions: str = ...,
    wall_layers: int = ...,
    ilt_layers: int = ...,
    bl_first_height: float = ...,
    bl_growth: float = ...,
    bl_count: int = ...,
    binary: bool = ...,
    stl_ascii: bool = ...,
    vtp_binary: bool = ...,
    inp_hex_type: Literal["C3D8I", "C3D8R", "C3D8"] = ...,
    edge_length: float = ...,
    segments: int = ...,
    chord_tol: float = ...,
    extend_inlet: float = ...,
    extend_outlet: float = ...,
    ilt_cutoff: float = ...,
    interp: Literal["pchip", "c2"] = ...,
    threads: int = ...,
    preview: bool = ...,
    preview_title: str = ...,
) -> Model:
    """A patient model from a centerline (n, 3) and (length, area) profiles (m, 2), arrays
    or file paths. Raises ValueError, GeometryError or OSError."""

def vmtk(
    centerlines: PathLike,
    *,
    radius_array: str = ...,
    radius_scale: float = ...,
    line: int = ...,
    normal: Literal["tangent", "z"] = ...,
    wall_thickness: float = ...,
    formats: Sequence[str] = ...,
    volume: Literal["tet4", "tet10", "hex8"] = ...,
    volume_regions: str = ...,
    wall_layers: int = ...,
    ilt_layers: int = ...,
    bl_first_height: float = ...,
    bl_growth: float = ...,
    bl_count: int = ...,
    binary: bool = ...,
    stl_ascii: bool = ...,
    vtp_binary: bool = ...,
    inp_hex_type: Literal["C3D8I", "C3D8R", "C3D8"] = ...,
    edge_length: float = ...,
    segments: int = ...,
    chord_tol: float = ...,
    extend_inlet: float = ...,
    extend_outlet: float = ...,
    ilt_cutoff: float = ...,
    interp: Literal["pchip", "c2"] = ...,
    threads: int = ...,
    preview: bool = ...,
    preview_title: str = ...,
) -> Model:
    """A vessel from a VMTK centerlines file and its radius array. Raises ValueError,
    GeometryError or OSError."""

def simvascular(
    path: Optional[PathLike] = ...,
    segmentations: Optional[PathLike] = ...,
    project: Optional[PathLike] = ...,
    *,
    units: Literal["mm", "cm"] = ...,
    wall_thickness: float = ...,
    formats: Sequence[str] = ...,
    volume: Literal["tet4", "tet10", "hex8"] = ...,
    volume_regions: str = ...,
    wall_layers: int = ...,
    ilt_layers: int = ...,
    bl_first_height: float = ...,
    bl_growth: float = ...,
    bl_count: int = ...,
    binary: bool = ...,
    stl_ascii: bool = ...,
    vtp_binary: bool = ...,
    inp_hex_type: Literal["C3D8I", "C3D8R", "C3D8"] = ...,
    edge_length: float = ...,
    segments: int = ...,
    chord_tol: float = ...,
    extend_inlet: float = ...,
    extend_outlet: float = ...,
    ilt_cutoff: float = ...,
    interp: Literal["pchip", "c2"] = ...,
    threads: int = ...,
    preview: bool = ...,
    preview_title: str = ...,
) -> Model:
    """A vessel from a SimVascular path and its segmentations, or a project folder with one
    vessel. Raises ValueError, GeometryError or OSError."""

def cohort(spec: PathLike) -> Iterator[Case]:
    """The cases of a cohort spec, in case order (each built by Case.build())."""
