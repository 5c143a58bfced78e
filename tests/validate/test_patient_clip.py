"""Patient data whose lumen pokes through the wall: the measured lumen area exceeds the area
inside the wall (outer wall minus wall thickness) over the middle of the vessel. The regions
must come out right without a boolean: the lumen is clipped to the wall's inner surface there
(sharing its vertices), the thrombus exists only where it has thickness, and the report warns
where the clipping happened. Judged by manifold3d and by the geometry itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import assert_valid_case, rel, run_ok

R_OUT, T_WALL, LENGTH = 12.0, 1.0, 100.0


def lumen_radius(x: float) -> float:
    """9 mm at the ends, 12.5 mm at the middle: above the wall's inner 11 mm where
    sin^2(pi x) > 2 / 3.5, x in (0.2728, 0.7272)."""
    return 9.0 + 3.5 * math.sin(math.pi * x) ** 2


@pytest.fixture(scope="module")
def clipped(tmp_path_factory):
    d = tmp_path_factory.mktemp("clip")
    (d / "cl.txt").write_text("".join(f"0,0,{z}\n" for z in np.linspace(0, LENGTH, 11)))
    xs = np.linspace(0, 1, 41)
    (d / "wall.txt").write_text("".join(f"{x},{math.pi * R_OUT ** 2}\n" for x in xs))
    (d / "lumen.txt").write_text("".join(f"{x},{math.pi * lumen_radius(x) ** 2}\n" for x in xs))
    return run_ok(["patient", "--centerline", d / "cl.txt", "--wall-area", d / "wall.txt",
                   "--lumen-area", d / "lumen.txt", "--wall-thickness", str(T_WALL)], d / "out")


def test_report_warns_where_the_lumen_was_clipped(clipped):
    w = [m for m in clipped.report["warnings"] if "clipped" in m]
    assert len(w) == 1, clipped.report["warnings"]
    # The profile rows are 2.5 mm apart; the lumen exceeds 11 mm from x = 0.2728 to 0.7272, so
    # the first clipped station is at 27.5 mm and the last at 72.5 mm, 19 stations.
    nums = [float(t) for t in w[0].replace("(", " ").replace(")", " ").split() if t.replace(".", "", 1).isdigit()]
    assert 19.0 in nums and 27.5 in nums and 72.5 in nums, w


def test_regions_are_valid_and_the_lumen_stays_inside_the_wall(clipped):
    assert clipped.region_names == ["lumen", "ilt", "wall"]
    assert_valid_case(clipped)
    v, _ = clipped.obj("lumen")
    rho = np.hypot(v[:, 0], v[:, 1])
    assert rho.max() <= (R_OUT - T_WALL) * (1 + 1e-12), rho.max()
    # The clipped stretch lies on the wall's inner surface: those vertices are the wall's own.
    wall_v, _ = clipped.obj("wall")
    inner = {tuple(p) for p in wall_v[np.abs(np.hypot(wall_v[:, 0], wall_v[:, 1]) - 11.0) < 1e-9].tolist()}
    on_wall = [tuple(p) for p in v[np.abs(rho - 11.0) < 1e-9].tolist()]
    assert len(on_wall) > 100 and all(p in inner for p in on_wall)


def test_thrombus_only_where_it_has_thickness(clipped):
    ilt = clipped.region("ilt")
    v, t = clipped.obj("ilt")
    # Two pieces, proximal and distal of the clipped stretch, none inside it.
    z = v[:, 2]
    mid = (z > 27.5 + 1e-6) & (z < 72.5 - 1e-6)
    assert not mid.any(), z[mid][:5]
    layer = {x["region"]: x for x in clipped.report["layers"]}["ilt"]
    assert abs(layer["max_thickness"] - 2.0) < 1e-9, layer
    # The wall is untouched: a 1 mm tube of outer radius 12 mm, to the mesh's accuracy.
    wall = clipped.region("wall")["volume"]
    assert rel(wall, math.pi * (R_OUT ** 2 - (R_OUT - T_WALL) ** 2) * LENGTH) < 2e-3
    assert ilt["volume"] > 0
