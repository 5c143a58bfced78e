"""Writers for SimVascular's XML project files: paths (``.pth``) and segmentations (``.ctgr``).

The files are laid out as SimVascular 2022+ writes them with tinyxml2: an XML declaration, a
``<format version="1.0"/>`` element, then the ``<path>`` or ``<contourgroup>`` root with one
``<timestep id="0">``, four-space indentation, self-closing coordinate elements, integers in
``%d`` and doubles in tinyxml2's ``%.17g`` (which round-trips every float exactly). Tests use
them to build straight, bent and tapered vessels without SimVascular.

No project imports; only numpy.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["write_pth", "write_ctgr", "fmt"]

_DECL = '<?xml version="1.0" encoding="UTF-8"?>\n<format version="1.0"/>\n'
_IND = "    "


def fmt(x) -> str:
    """A double as tinyxml2 prints it (``%.17g``): parsing it back gives the same float."""
    x = float(x)
    if not np.isfinite(x):
        raise ValueError(f"non-finite coordinate {x!r}")
    return "%.17g" % x


def _vec3(a, what: str, n: int | None = None) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{what} must be an N x 3 array, got shape {a.shape}")
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{what} has {a.shape[0]} rows, expected {n}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} contains NaN or infinity")
    return a


def _xyz(tag: str, v, depth: int, id_: int | None = None) -> str:
    ida = "" if id_ is None else f' id="{int(id_)}"'
    x, y, z = (fmt(c) for c in v)
    return f'{_IND * depth}<{tag}{ida} x="{x}" y="{y}" z="{z}"/>\n'


def _path_point(out: list, pid: int, pos, tangent, rotation, depth: int) -> None:
    out.append(f'{_IND * depth}<path_point id="{int(pid)}">\n')
    out.append(_xyz("pos", pos, depth + 1))
    out.append(_xyz("tangent", tangent, depth + 1))
    out.append(_xyz("rotation", rotation, depth + 1))
    out.append(f"{_IND * depth}</path_point>\n")


def _write(path, text: str) -> None:
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)


def write_pth(path, points, tangents, rotations, name="aorta", *, path_id=1, control_points=None):
    """Writes a SimVascular path file.

    ``points``, ``tangents`` and ``rotations`` are N x 3 arrays (the path points, the unit
    tangents and the in-plane reference directions, perpendicular to the tangents); path point
    ``i`` gets id ``i``. ``control_points`` (M x 3) defaults to every path point, which is how a
    spline through them looks to SimVascular. SimVascular names a path by its file name and
    writes no name attribute; ``name`` is written as a ``name`` attribute on ``<path>`` (which
    SimVascular ignores when reading) so that readers can check it; pass ``name=None`` for
    SimVascular's exact attribute set.
    """
    pts = _vec3(points, "points")
    n = pts.shape[0]
    if n == 0:
        raise ValueError("a path needs at least one point")
    tan = _vec3(tangents, "tangents", n)
    rot = _vec3(rotations, "rotations", n)
    ctrl = pts if control_points is None else _vec3(control_points, "control_points")
    name_attr = "" if name is None else f" name={quoteattr(str(name))}"
    out = [_DECL]
    out.append(
        f'<path id="{int(path_id)}"{name_attr} method="0" calculation_number="{n}" spacing="0" version="1.0" '
        'reslice_size="5" point_2D_display_size="" point_size="">\n'
    )
    out.append(f'{_IND}<timestep id="0">\n')
    out.append(f'{_IND * 2}<path_element method="0" calculation_number="{n}" spacing="0">\n')
    out.append(f"{_IND * 3}<control_points>\n")
    for i, p in enumerate(ctrl):
        out.append(_xyz("point", p, 4, i))
    out.append(f"{_IND * 3}</control_points>\n")
    out.append(f"{_IND * 3}<path_points>\n")
    for i in range(n):
        _path_point(out, i, pts[i], tan[i], rot[i], 4)
    out.append(f"{_IND * 3}</path_points>\n")
    out.append(f"{_IND * 2}</path_element>\n")
    out.append(f"{_IND}</timestep>\n")
    out.append("</path>\n")
    _write(path, "".join(out))


_LOFTING = (
    '<lofting_parameters method="nurbs" sampling="60" sample_per_seg="12" use_linear_sample="1" '
    'linear_multiplier="10" use_fft="0" num_modes="20" u_degree="2" v_degree="2" u_knot_type="derivative" '
    'v_knot_type="average" u_parametric_type="centripetal" v_parametric_type="chord"/>'
)


def write_ctgr(path, path_name, contours, *, path_id=1):
    """Writes a SimVascular segmentation (contour group) file.

    Each contour is a dict ``{"id", "path_point": {"id", "pos", "tangent", "rotation"},
    "points": N x 3}`` with N >= 3: the closed curve's points in order (not repeating the first).
    Optional keys: ``"closed"`` (default True), ``"type"`` (default ``"Polygon"``, written with
    SimVascular's polygon attributes) and ``"control_points"`` (default: the centroid, the first
    point as the scaling point, then every point, SimVascular's polygon layout).
    """
    out = [_DECL]
    out.append(
        f"<contourgroup path_name={quoteattr(str(path_name))} path_id=\"{int(path_id)}\" reslice_size=\"5\" "
        'point_2D_display_size="" point_size="" version="1.0">\n'
    )
    out.append(f'{_IND}<timestep id="0">\n')
    out.append(f"{_IND * 2}{_LOFTING}\n")
    for c in contours:
        pts = _vec3(c["points"], f"contour {c['id']} points")
        if pts.shape[0] < 3:
            raise ValueError(f"contour {c['id']} has {pts.shape[0]} points; a contour needs at least 3")
        pp = c["path_point"]
        ctype = str(c.get("type", "Polygon"))
        closed = "true" if c.get("closed", True) else "false"
        if "control_points" in c:
            ctrl = _vec3(c["control_points"], f"contour {c['id']} control_points")
        else:
            ctrl = np.vstack([pts.mean(axis=0), pts[0], pts])
        out.append(
            f'{_IND * 2}<contour id="{int(c["id"])}" type={quoteattr(ctype)} method="Manual" closed="{closed}" '
            'min_control_number="4" max_control_number="200" subdivision_type="2" subdivision_number="0" '
            'subdivision_spacing="0.078125">\n'
        )
        _path_point(
            out,
            pp["id"],
            np.asarray(pp["pos"], dtype=float).reshape(3),
            np.asarray(pp["tangent"], dtype=float).reshape(3),
            np.asarray(pp["rotation"], dtype=float).reshape(3),
            3,
        )
        out.append(f"{_IND * 3}<control_points>\n")
        for i, p in enumerate(ctrl):
            out.append(_xyz("point", p, 4, i))
        out.append(f"{_IND * 3}</control_points>\n")
        out.append(f"{_IND * 3}<contour_points>\n")
        for i, p in enumerate(pts):
            out.append(_xyz("point", p, 4, i))
        out.append(f"{_IND * 3}</contour_points>\n")
        out.append(f"{_IND * 2}</contour>\n")
    out.append(f"{_IND}</timestep>\n")
    out.append("</contourgroup>\n")
    _write(path, "".join(out))
