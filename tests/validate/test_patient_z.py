"""`--profile-axis z`, AneuPy's patient rule, through the binary: the lumen surface sliced at
each centerline point has the area pi r^2 of AneuPy's formula there (within 0.5%), on
centerlines that go up, down (with horizontal sections, as AneuPy's first sample does) and
obliquely, with a length column that starts below zero and rows out of order; every case is
valid (closed, oriented, manifold3d); and the default arc-length rule reads a descending
centerline from the other end."""

import numpy as np
import pytest

from conftest import assert_valid_case, run_ok

ROWS = np.linspace(-49.8, 100.2, 13)


def area_rows(base: float, bulge: float) -> np.ndarray:
    t = (ROWS - ROWS[0]) / (ROWS[-1] - ROWS[0])
    r = base + bulge * np.sin(np.pi * t) ** 2 + 1.5 * t
    rows = np.column_stack([ROWS, np.pi * r * r])
    return rows[[11, 1, 7, 3, 4, 5, 6, 2, 8, 9, 10, 0, 12]]  # out of order, as AneuPy allows


def aneupy_radius(rows: np.ndarray, spline_length: float, z: np.ndarray) -> np.ndarray:
    """scipy interp1d(..., fill_value="extrapolate") of sqrt(A / pi) on the scaled, sorted
    length column, clamped at 0: written out with numpy."""
    rows = rows[np.argsort(rows[:, 0], kind="stable")]
    x = rows[:, 0] * spline_length / rows[:, 0].max()
    y = np.sqrt(rows[:, 1] / np.pi)
    i = np.clip(np.searchsorted(x, z, side="right"), 1, len(x) - 1)
    return np.maximum(0.0, y[i - 1] + (y[i] - y[i - 1]) * (z - x[i - 1]) / (x[i] - x[i - 1]))


def write_case(tmp_path, points: np.ndarray):
    np.savetxt(tmp_path / "cl.txt", points, delimiter=",")
    np.savetxt(tmp_path / "wall.txt", area_rows(11.0, 8.0), delimiter=",")
    np.savetxt(tmp_path / "lumen.txt", area_rows(9.0, 5.0), delimiter=",")
    return ["patient", "--centerline", tmp_path / "cl.txt", "--wall-area", tmp_path / "wall.txt",
            "--lumen-area", tmp_path / "lumen.txt", "--formats", "stl,obj,vtp"]


def section_area(v: np.ndarray, t: np.ndarray, origin: np.ndarray, n: np.ndarray) -> float:
    """The area of a closed, outward-oriented surface's cross-section by the plane through
    `origin` with unit normal `n`: each triangle the plane crosses gives one segment, turned
    counter-clockwise about n (along n x the triangle's normal, which points out of the
    section), and the segments' shoelace sum is the area."""
    d = (v - origin) @ n
    total = 0.0
    for tri in t:
        p, dd = v[tri], d[tri]
        if dd.min() >= 0 or dd.max() <= 0:
            continue
        pts = []
        for i in range(3):
            a, b = i, (i + 1) % 3
            if (dd[a] < 0) != (dd[b] < 0):
                pts.append(p[a] + (p[b] - p[a]) * (dd[a] / (dd[a] - dd[b])))
        if len(pts) != 2:
            continue
        q0, q1 = pts
        normal = np.cross(p[1] - p[0], p[2] - p[0])
        if np.dot(q1 - q0, np.cross(n, normal)) < 0:
            q0, q1 = q1, q0
        total += 0.5 * np.dot(np.cross(q0 - origin, q1 - origin), n)
    return total


def line(a, b, n=21):
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(a, float) * (1 - t) + np.asarray(b, float) * t


@pytest.mark.parametrize("name, points, normal", [
    ("up", line([0, 0, 0], [0, 0, 100]), "z"),
    ("down", line([0, 0, 100], [0, 0, 0]), "z"),
    ("down_tangent", line([0, 0, 100], [0, 0, 0]), "tangent"),
    ("oblique", line([0, 0, 0], [40, 10, 90]), "tangent"),
])
def test_slices_have_aneupys_area(tmp_path, name, points, normal):
    args = write_case(tmp_path, points) + ["--normal", normal, "--profile-axis", "z"]
    case = run_ok(args, tmp_path / "out")
    assert_valid_case(case)
    length = case.report["loft"]["centerline_length"]
    direction = (points[-1] - points[0]) / np.linalg.norm(points[-1] - points[0])
    v, t = case.obj("lumen")
    want = np.pi * aneupy_radius(area_rows(9.0, 5.0), length, points[:, 2]) ** 2
    # The end points are the caps; every interior point is a station of its own.
    for p, a in zip(points[1:-1], want[1:-1]):
        # Straight lines: the section plane is horizontal for --normal z, normal to the line
        # for --normal tangent.
        n = np.array([0.0, 0.0, 1.0]) if normal == "z" else direction
        # The station's ring lies in the plane itself: cut a hair beside it (the radius moves
        # by its slope times 1e-7 mm there).
        got = section_area(v, t, p + 1e-7 * n, n)
        assert abs(got / a - 1) < 0.005, (name, p, got, a)


def test_the_two_rules_read_a_descending_centerline_from_opposite_ends(tmp_path):
    points = line([0, 0, 100], [0, 0, 0])
    args = write_case(tmp_path, points) + ["--normal", "z"]
    by_z = run_ok(args + ["--profile-axis", "z"], tmp_path / "z").report["profile"]["radii"][0]
    by_s = run_ok(args, tmp_path / "s").report["profile"]["radii"][0]
    # The arc-length rule reads scaled length 0 at the top (arc length 0, z = 100) and the full
    # length at the bottom; the z rule reads the z there, the other way round: mirrored.
    lumen = area_rows(9.0, 5.0)
    top, bottom = aneupy_radius(lumen, 100.0, np.array([100.0, 0.0]))
    assert abs(by_z[0] - top) < 1e-9 and abs(by_z[-1] - bottom) < 1e-9, (by_z[0], top, by_z[-1], bottom)
    assert abs(by_s[0] - bottom) < 1e-9 and abs(by_s[-1] - top) < 1e-9, (by_s[0], bottom, by_s[-1], top)
    assert abs(by_s[0] ** 2 / by_z[0] ** 2 - 1) > 0.1  # tens of percent apart in area
