"""Sections with named solids combined by expressions (AneuPy's MakeCut workflow), through the
binary, judged by manifold3d and TetGen: data/sections/aneupy_makecut.json (outer - lumen) and
a three-solid lumen / thrombus / wall model. Every region accepted by manifold3d with the
report's volume and free of self-intersections by TetGen's -d check; the wall has the layered
loft's volume; the lumen wall is the same triangles in both regions; bad expressions exit 2
and write nothing.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import (DATA, LUMEN_WALL, OUTER_WALL, ILT_WALL, assert_valid_case, canonical_triangles,
                      caps, rel, run, run_ok, tetgen_self_intersections)

MAKECUT = DATA / "sections" / "aneupy_makecut.json"


def three_solids(path):
    """Lumen, thrombus and wall as three nested solids, each region written the plain way."""
    def solid(r):
        return [{"origin": [0, 0, z], "radii": [x]} for z, x in zip((0, 50, 100), r)]
    path.write_text(json.dumps({
        "solids": {"lumen": solid((4, 9, 4)), "ilt_outer": solid((4.5, 10.5, 4.5)),
                   "outer": solid((5, 12, 5))},
        "regions": {"lumen": "lumen", "ilt": "ilt_outer - lumen", "wall": "outer - ilt_outer"},
    }))
    return path


@pytest.fixture(scope="module")
def makecut(tmp_path_factory):
    return run_ok(["sections", "--config", MAKECUT], tmp_path_factory.mktemp("makecut") / "out")


@pytest.fixture(scope="module")
def three(tmp_path_factory):
    d = tmp_path_factory.mktemp("three")
    return run_ok(["sections", "--config", three_solids(d / "three.json"), "--edge-length", "2"],
                  d / "out")


def test_makecut_regions_are_valid_solids(makecut):
    assert makecut.region_names == ["lumen", "wall"]
    assert makecut.report["warnings"] == []
    assert_valid_case(makecut)


def test_three_solid_regions_are_valid_and_conforming(three):
    assert three.region_names == ["lumen", "ilt", "wall"]
    assert three.report["warnings"] == []
    assert_valid_case(three)
    assert all(f["conforming"] for f in three.report["interfaces"]), three.report["interfaces"]
    assert {f["face"] for f in three.report["interfaces"]} == {"lumen_wall", "ilt_wall"}


@pytest.mark.parametrize("case,region", [("makecut", "lumen"), ("makecut", "wall"),
                                         ("three", "lumen"), ("three", "ilt"), ("three", "wall")])
def test_tetgen_finds_no_self_intersection(makecut, three, tmp_path, case, region):
    c = {"makecut": makecut, "three": three}[case]
    v, t = c.obj(region)
    problem = tetgen_self_intersections(v, t, tmp_path)
    assert problem is None, problem


def test_tags_follow_the_regions(makecut, three):
    want = [
        (makecut, "lumen", {LUMEN_WALL} | caps(1)),
        (makecut, "wall", {LUMEN_WALL, OUTER_WALL} | caps(6)),
        (three, "lumen", {LUMEN_WALL} | caps(1)),
        (three, "ilt", {LUMEN_WALL, ILT_WALL} | caps(2)),
        (three, "wall", {ILT_WALL, OUTER_WALL} | caps(6)),
    ]
    for c, r, faces in want:
        s = c.vtp(r)
        assert set(np.unique(s.cell_data["ModelFaceID"]).tolist()) == faces, r
        assert {f["id"] for f in c.region(r)["faces"]} == faces, r


def test_lumen_wall_is_shared_exactly(makecut):
    """The same triangles, opposite orientation, in both files: conforming interface."""
    sides = []
    for r, flip in (("lumen", False), ("wall", True)):
        s = makecut.vtp(r)
        t = s.tris[s.cell_data["ModelFaceID"] == LUMEN_WALL]
        sides.append(canonical_triangles(s.points, t[:, ::-1] if flip else t))
    assert len(sides[0]) > 0 and np.array_equal(sides[0], sides[1])
    # GlobalNodeID names the same interface vertex in both files.
    ids = [dict(zip(map(tuple, makecut.vtp(r).points.tolist()),
                    makecut.vtp(r).point_data["GlobalNodeID"].tolist())) for r in ("lumen", "wall")]
    shared = set(ids[0]) & set(ids[1])
    assert shared and all(ids[0][p] == ids[1][p] for p in shared)


def test_wall_has_the_layered_loft_volume(makecut, tmp_path):
    """outer - lumen is the wall of the one two-boundary loft of the same stations."""
    spec = json.loads(MAKECUT.read_text())
    outer, lumen = spec["solids"]["outer"], spec["solids"]["lumen"]
    stations = [{"name": o["name"], "origin": o["origin"], "radii": [l["radii"][0], o["radii"][0]]}
                for o, l in zip(outer, lumen)]
    cfg = tmp_path / "layered.json"
    cfg.write_text(json.dumps({"stations": stations}))
    layered = run_ok(["sections", "--config", cfg], tmp_path / "out")
    for r in ("lumen", "wall"):
        assert rel(makecut.region(r)["volume"], layered.region(r)["volume"]) < 1e-9, r
    vols = {s["name"]: s["volume"] for s in makecut.report["solids"]}
    assert rel(makecut.region("lumen")["volume"] + makecut.region("wall")["volume"],
               vols["outer"]) < 1e-12


@pytest.mark.parametrize("regions,words", [
    ({"wall": "outer - lumn"}, ["regions.wall", "lumn"]),
    ({"wall": "outer - (lumen"}, ["regions.wall", "outer - (lumen"]),
    ({"wall": "outer lumen"}, ["regions.wall", "operator"]),
    ({"wall": "lumen - outer"}, ["regions.wall", "empty"]),
    ({"blood": "lumen"}, ["regions.blood", "unknown region"]),
])
def test_bad_expressions_exit_2_and_write_nothing(tmp_path, regions, words):
    spec = json.loads(MAKECUT.read_text())
    spec["regions"] = regions
    cfg = tmp_path / "bad.json"
    cfg.write_text(json.dumps(spec))
    out = tmp_path / "out"
    proc = run(["sections", "--config", cfg, "--out", out])
    assert proc.returncode == 2, proc.stderr
    for w in words:
        assert w in proc.stderr, (w, proc.stderr)
    assert not out.exists()


def test_volume_mesh_is_refused_with_the_reason(tmp_path):
    out = tmp_path / "out"
    proc = run(["sections", "--config", MAKECUT, "--volume", "tet4", "--out", out])
    assert proc.returncode == 2 and "volume = tet4" in proc.stderr and "booleans" in proc.stderr
    assert not out.exists()


def layered_twin(tmp_path):
    """The sample's two solids as the one two-boundary loft of the same stations."""
    spec = json.loads(MAKECUT.read_text())
    outer, lumen = spec["solids"]["outer"], spec["solids"]["lumen"]
    stations = [{"name": o["name"], "origin": o["origin"], "radii": [l["radii"][0], o["radii"][0]]}
                for o, l in zip(outer, lumen)]
    cfg = tmp_path / "layered.json"
    cfg.write_text(json.dumps({"stations": stations}))
    return cfg


def face_stats(surface, face_id):
    """Triangle count, area and minimum quality (4 sqrt(3) area / sum of squared edges) of
    the triangles of one face."""
    p = surface.points[surface.tris[surface.cell_data["ModelFaceID"] == face_id]]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    sq = sum(np.sum((p[:, (k + 1) % 3] - p[:, k]) ** 2, axis=1) for k in range(3))
    return len(p), area.sum(), (4 * np.sqrt(3) * area / sq).min()


def test_caps_are_well_shaped_like_the_layered_build(makecut, tmp_path):
    """Coplanar end caps: the booleans' rim splits are removed and the caps re-triangulated, so
    each cap has about the layered build's triangle count (within a factor of 2), its area, and
    no triangle of quality 0.3 or less (before: 17,998 triangles per lumen cap, down to 3e-4);
    the lumen wall is the layered build's triangle count again, still shared exactly."""
    layered = run_ok(["sections", "--config", layered_twin(tmp_path)], tmp_path / "out")
    for r, rid in (("lumen", 1), ("wall", 6)):
        got, want = makecut.vtp(r), layered.vtp(r)
        for face in sorted(caps(rid)):
            n, area, q = face_stats(got, face)
            n0, area0, _ = face_stats(want, face)
            assert n0 <= 2 * n and n <= 2 * n0, (r, face, n, n0)
            assert q > 0.3, (r, face, q)
            assert rel(area, area0) < 1e-12, (r, face, area, area0)
        assert face_stats(got, LUMEN_WALL)[0] == face_stats(want, LUMEN_WALL)[0], r
        assert makecut.region(r)["rim_splits_removed"] > 0, r
        assert all(c["retriangulated"] for c in makecut.region(r)["caps"]), r
    assert all(f["conforming"] for f in makecut.report["interfaces"])


def test_same_bytes_on_one_and_two_threads(tmp_path):
    outs = [tmp_path / f"t{n}" for n in (1, 2)]
    for n, out in zip((1, 2), outs):
        run_ok(["sections", "--config", MAKECUT, "--threads", str(n)], out)
    for name in ("lumen", "wall"):
        for ext in ("stl", "obj", "vtk", "vtp"):
            f = f"{name}.{ext}"
            assert (outs[0] / f).read_bytes() == (outs[1] / f).read_bytes(), f
