"""(c) Strongly curved centerlines: the aortic-arch sample (data/sections/arch.json, a half circle
of 30 mm radius of curvature, a 12 mm lumen and three wall layers) and the S sample
(data/sections/s_curve.json, two opposite 40 mm bends with a thrombus that ends before both
caps), run through the binary and judged by manifold3d, TetGen and meshio.

Surfaces: every region a closed 2-manifold of the report's volume (OBJ in f64 and STL in f32),
free of self-intersections by TetGen's -d check, the regions tiling the vessel without
overlap; the arch's volumes are Pappus's; the end sections lie on their stations' circles in
planes perpendicular to the centerline. Volume: tet4 meshes read by meshio with positive tets
that conform and fill the surfaces' volumes. The fold check: an outer wall just inside the
bend's radius of curvature builds, one just outside it is refused with its numbers.
"""

from __future__ import annotations

import json
import math

import manifold3d
import numpy as np
import pytest

from conftest import (DATA, VolumeCase, assert_conforming_tet4, edge_defects,
                      merge_by_position, read_stl, rel, run, run_ok, signed_volume,
                      tetgen_self_intersections)

SAMPLES = {
    "arch": DATA / "sections" / "arch.json",
    "s_curve": DATA / "sections" / "s_curve.json",
}
REGIONS = {
    "arch": ["lumen", "intima", "media", "adventitia"],
    "s_curve": ["lumen", "ilt", "wall"],
}
REGION_PARAMS = [pytest.param(c, r, id=f"{c}-{r}") for c, regs in REGIONS.items() for r in regs]
# Coarse around as well as along, as the other volume cases: the 112 segments of the
# default would make the S's tet mesh close to a million cells.
VOLUME_ARGS = ["--volume", "tet4", "--formats", "vtu", "--edge-length", "2", "--segments", "32"]
# The arch's centerline is the cubic spline through its 25 stations; its largest curvature is
# at both ends, where the radius of curvature is 29.6474 mm (1/kappa_max of the spline).
ARCH_RHO = 29.6474


@pytest.fixture(scope="module")
def curved(tmp_path_factory):
    """The two samples' surfaces (stl, obj), each run once."""
    out = {}
    for name, config in SAMPLES.items():
        d = tmp_path_factory.mktemp(f"curved-{name}") / "out"
        out[name] = run_ok(["sections", "--config", config, "--formats", "stl,obj"], d)
    return out


@pytest.fixture(scope="module")
def curved_volume(tmp_path_factory):
    out = {}
    for name, config in SAMPLES.items():
        d = tmp_path_factory.mktemp(f"curved-vol-{name}") / "out"
        c = run_ok(["sections", "--config", config, *VOLUME_ARGS], d)
        out[name] = VolumeCase(c.out, c.args, c.proc)
    return out


def manifold64(v: np.ndarray, t: np.ndarray) -> manifold3d.Manifold:
    return manifold3d.Manifold(manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(v, dtype=np.float64),
        tri_verts=np.ascontiguousarray(t, dtype=np.uint64)))


def test_samples_have_the_expected_regions(curved):
    for name, regs in REGIONS.items():
        assert curved[name].region_names == regs, (name, curved[name].region_names)
        assert curved[name].report["warnings"] == [], (name, curved[name].report["warnings"])


@pytest.mark.parametrize("case,region", REGION_PARAMS)
def test_obj_is_a_closed_manifold_solid_of_the_report_volume(curved, case, region):
    c = curved[case]
    info = c.region(region)
    v, t = c.obj(region)
    assert len(v) == info["vertices"] and len(t) == info["triangles"]
    defect = edge_defects(t)
    assert defect is None, f"{case}/{region}: {defect}"
    vol = signed_volume(v, t)
    assert vol > 0 and rel(vol, info["volume"]) < 1e-9, (vol, info["volume"])
    m = manifold64(v, t)
    assert m.status() == manifold3d.Error.NoError, m.status()
    assert len(m.decompose()) == 1
    assert rel(m.volume(), info["volume"]) < 1e-6, (m.volume(), info["volume"])


@pytest.mark.parametrize("case,region", REGION_PARAMS)
def test_stl_merges_into_the_same_solid(curved, case, region):
    c = curved[case]
    info = c.region(region)
    verts, tris = merge_by_position(read_stl(c.path(region, "stl")))
    assert len(verts) == info["vertices"], "positions that differ in f64 collapsed in f32"
    assert edge_defects(tris) is None
    m = manifold3d.Manifold(manifold3d.Mesh(
        vert_properties=np.ascontiguousarray(verts, dtype=np.float32),
        tri_verts=np.ascontiguousarray(tris, dtype=np.uint32)))
    assert m.status() == manifold3d.Error.NoError, m.status()
    assert rel(m.volume(), info["volume"]) < 2e-6, (m.volume(), info["volume"])


@pytest.mark.parametrize("case,region", REGION_PARAMS)
def test_tetgen_finds_no_self_intersection(curved, tmp_path, case, region):
    v, t = curved[case].obj(region)
    problem = tetgen_self_intersections(v, t, tmp_path)
    assert problem is None, f"{case}/{region}: {problem}"


@pytest.mark.parametrize("case", list(REGIONS))
def test_regions_tile_the_vessel(curved, case):
    """The union of the regions is one genus-0 solid of the summed volume: no overlap on the
    inner side of the bends, no gap."""
    c = curved[case]
    solids = [manifold64(*c.obj(r)) for r in c.region_names]
    union = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add)
    assert union.status() == manifold3d.Error.NoError
    total = sum(c.region(r)["volume"] for r in c.region_names)
    assert rel(union.volume(), total) < 1e-6, (union.volume(), total)
    assert len(union.decompose()) == 1 and union.genus() == 0


def test_arch_volumes_match_pappus(curved):
    """A section whose centroid is on the centerline sweeps its area times the centerline's
    length. The spline through the stations is within 1e-7 of the half circle of radius 30,
    so the torus section's lumen is pi 12^2 30 pi: the exact loft to 1e-6, the mesh to 0.1%."""
    c = curved["arch"]
    length = c.report["loft"]["centerline_length"]
    assert rel(length, 30 * math.pi) < 1e-7, length
    radii = [0.0, 12.0, 12.5, 13.0, 13.5]
    for i, name in enumerate(REGIONS["arch"]):
        info = c.region(name)
        pappus = math.pi * (radii[i + 1] ** 2 - radii[i] ** 2) * 30 * math.pi
        assert rel(info["loft_volume"], pappus) < 1e-6, (name, info["loft_volume"], pappus)
        assert rel(info["volume"], pappus) < 1e-3, (name, info["volume"], pappus)


def rim(points: np.ndarray, origin, radius: float) -> np.ndarray:
    """The vertices of a region on the circle of a station: exactly `radius` from its origin."""
    d = np.linalg.norm(points - np.asarray(origin, dtype=np.float64), axis=1)
    return points[np.abs(d - radius) <= 1e-9 * radius]


@pytest.mark.parametrize("case", list(REGIONS))
def test_end_sections_are_the_stations_circles_perpendicular_to_the_centerline(curved, case):
    """At both ends the lumen wall and the outer wall each have one ring of vertices on the
    station's circle, in one plane perpendicular to the centerline there (the samples start
    along +z; the arch ends along -z, the S along +z; up to the spline's end conditions)."""
    c = curved[case]
    stations = json.loads(SAMPLES[case].read_text())["stations"]
    segments = c.report["resolution"]["segments"]
    end_tangent = (0.0, 0.0, -1.0) if case == "arch" else (0.0, 0.0, 1.0)
    for st, tangent in ((stations[0], (0.0, 0.0, 1.0)), (stations[-1], end_tangent)):
        for region, radius in (("lumen", st["radii"][0]), (REGIONS[case][-1], st["radii"][-1])):
            v, _ = c.obj(region)
            ring = rim(v, st["origin"], radius)
            assert len(ring) == segments, \
                f"{case}/{region}: {len(ring)} vertices on the circle of station {st['name']}"
            _, sv, vt = np.linalg.svd(ring - np.asarray(st["origin"]), full_matrices=False)
            assert sv[-1] < 1e-9 * sv[0], f"{case}/{region}: section not planar ({sv})"
            assert abs(vt[-1] @ np.asarray(tangent)) > 0.999, (case, region, vt[-1])


def test_s_curve_thrombus_ends_before_the_caps(curved):
    c = curved["s_curve"]
    ilt = c.region("ilt")
    assert {f["id"] for f in ilt["faces"]} == {1, 6}, ilt["faces"]   # lumen_wall, ilt_wall
    layer = {x["region"]: x for x in c.report["layers"]}["ilt"]
    assert abs(layer["max_thickness"] - 1.0) < 1e-9, layer
    # Where the thrombus is absent the lumen is the full 9 mm circle: both lumen caps are
    # the same polygon, the 9 mm one (the ILT-free inlet and outlet).
    caps = {f["id"]: f["area"] for f in c.region("lumen")["faces"]}
    n = c.report["resolution"]["segments"]
    polygon = 0.5 * n * 81.0 * math.sin(2 * math.pi / n)
    assert rel(caps[11], polygon) < 1e-9 and rel(caps[12], polygon) < 1e-9, (caps, polygon)


def arch_with_outer_radius(tmp_path, r: float):
    cfg = json.loads(SAMPLES["arch"].read_text())
    for st in cfg["stations"]:
        st["radii"][-1] = r
    path = tmp_path / f"arch_{r}.json"
    path.write_text(json.dumps(cfg))
    return path


def test_fold_check_fires_at_the_radius_of_curvature(tmp_path):
    """Only the adventitia moved onto the bend's radius of curvature (29.647 mm): 0.025%
    inside it builds, 0.025% outside it exits 1 naming the fold, the arc length where it
    folds (an end, where the curvature is largest), the radius and the radius of curvature,
    and writes nothing."""
    inside = tmp_path / "inside"
    run_ok(["sections", "--config", arch_with_outer_radius(tmp_path, 29.64), "--formats", "obj"],
           inside)
    out = tmp_path / "outside"
    out.mkdir()
    proc = run(["sections", "--config", arch_with_outer_radius(tmp_path, 29.655),
                "--formats", "obj", "--out", out])
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    msg = proc.stderr
    assert "fold" in msg and "panicked" not in msg, msg
    assert "arc length 0.000" in msg or "arc length 94.248" in msg, msg
    assert "29.655" in msg and f"{ARCH_RHO:.3f}" in msg, msg
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("case", list(REGIONS))
def test_tet4_mesh_reads_with_positive_conforming_tets(curved_volume, case):
    assert_conforming_tet4(curved_volume[case])