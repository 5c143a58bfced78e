"""The iliac bifurcation from Python: the CLI's flat flags as keyword arguments, the branch
outlet tags on the surfaces, conforming interfaces, and the refusals the CLI makes."""

from __future__ import annotations

import numpy as np
import pytest

import aneumesh
from conftest import rel, signed_volume


@pytest.fixture(scope="module")
def branched():
    return aneumesh.idealized(iliacs=True, iliac_angle=60, formats=["stl"])


def test_outlets_are_tagged_per_branch(branched):
    lumen = branched.surfaces["lumen"]
    names = set(lumen.face_tag_names.values())
    assert {"lumen_wall", "lumen_inlet", "lumen_outlet_left_iliac", "lumen_outlet_right_iliac"} == names
    # The left iliac leaves towards +x: its outlet cap lies at x > 0.
    left = [t for t, n in lumen.face_tag_names.items() if n == "lumen_outlet_left_iliac"][0]
    caps = lumen.vertices[lumen.triangles[lumen.face_tags == left]].reshape(-1, 3)
    assert caps[:, 0].min() > 0


def test_volumes_and_interfaces(branched):
    report = {r["name"]: r for r in branched.report["regions"]}
    for name, s in branched.surfaces.items():
        assert rel(signed_volume(s.vertices, s.triangles), report[name]["volume"]) < 1e-9
    # The lumen wall's vertices are the intima's inner vertices (same global ids, same points).
    lumen, intima = branched.surfaces["lumen"], branched.surfaces["intima"]
    ids = lambda s, tag: np.unique(s.global_node_ids[s.triangles[s.face_tags == tag]])
    assert np.array_equal(ids(lumen, 1), ids(intima, 1))
    bif = branched.report["bifurcation"]
    assert abs(bif["angle_between_deg"] - 60) < 1e-9


def test_refusals():
    with pytest.raises(ValueError, match="iliac_angle: needs iliacs=True"):
        aneumesh.idealized(iliac_angle=60)
    with pytest.raises(ValueError, match="volume = tet4 with iliacs"):
        aneumesh.idealized(iliacs=True, volume="tet4")
    with pytest.raises(ValueError, match="crotch_radius = 2"):
        aneumesh.idealized(iliacs={"crotch_radius": 2.0})
