"""(c) Non-circular sections and eccentric thrombus through the binary, judged by manifold3d,
TetGen, fTetWild and meshio: the ellipse and contour samples (data/sections/ellipse.json,
contours.json), an elliptic idealized sac, an eccentric (crescent) thrombus in idealized and
patient mode.

Every region closed and accepted by manifold3d with the report's volume, the regions tiling
the vessel, free of self-intersections by TetGen's -d check; tet4 volume meshes with positive
conforming tets; the measured descriptors and thicknesses the shapes imply; the crescent
thrombus present only where it is thick; clear errors for impossible shapes; the same bytes
on 1 and 2 threads.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import pytetwild

from conftest import (DATA, VolumeCase, assert_conforming_tet4, assert_valid_case, rel, run,
                      run_ok, signed_volume, tetgen_self_intersections)

PATIENT = ["patient", "--centerline", DATA / "patient" / "centerline.txt",
           "--wall-area", DATA / "patient" / "wall_area.txt",
           "--lumen-area", DATA / "patient" / "lumen_area.txt", "--wall-thickness", "1.5"]
# The same patient with the thinner thrombus that a crescent of 240 degrees can hold.
PATIENT_THIN = PATIENT[:5] + ["--lumen-area", DATA / "patient" / "lumen_area_crescent.txt",
                              "--wall-thickness", "1.5"]
CASES = {
    "ellipse": ["sections", "--config", DATA / "sections" / "ellipse.json"],
    "contours": ["sections", "--config", DATA / "sections" / "contours.json"],
    "sac-ellipse": ["idealized", "--sac-ellipticity", "0.7", "--sac-ellipse-angle", "30",
                    "--wall-thickness-ilt", "3"],
    "eccentric": ["idealized", "--wall-thickness-ilt", "4", "--ilt-angle", "180",
                  "--ilt-width", "200", "--regions", "wall"],
    "patient-eccentric": PATIENT_THIN + ["--ilt-angle", "90", "--ilt-width", "240"],
}
REGIONS = {
    "ellipse": ["lumen", "wall"],
    "contours": ["lumen", "wall"],
    "sac-ellipse": ["lumen", "ilt", "intima", "media", "adventitia"],
    "eccentric": ["lumen", "ilt", "wall"],
    "patient-eccentric": ["lumen", "ilt", "wall"],
}
REGION_PARAMS = [pytest.param(c, r, id=f"{c}-{r}") for c, regs in REGIONS.items() for r in regs]
# Coarse, as the other volume cases.
VOLUME_ARGS = ["--volume", "tet4", "--formats", "vtu", "--edge-length", "2", "--segments", "48"]


@pytest.fixture(scope="module")
def shaped(tmp_path_factory):
    return {name: run_ok(args, tmp_path_factory.mktemp(f"shape-{name}") / "out")
            for name, args in CASES.items()}


@pytest.fixture(scope="module")
def shaped_volume(tmp_path_factory):
    out = {}
    for name in ("ellipse", "eccentric", "patient-eccentric"):
        c = run_ok(CASES[name] + VOLUME_ARGS, tmp_path_factory.mktemp(f"shape-vol-{name}") / "out")
        out[name] = VolumeCase(c.out, c.args, c.proc)
    return out


@pytest.mark.parametrize("case", list(CASES))
def test_regions_are_valid_solids_that_tile_the_vessel(shaped, case):
    c = shaped[case]
    assert c.region_names == REGIONS[case], c.region_names
    assert c.report["warnings"] == [], c.report["warnings"]
    assert_valid_case(c)
    for r in c.region_names:
        info = c.region(r)
        assert abs(info["volume_error_relative"]) < 2e-3, (r, info["volume_error_relative"])


@pytest.mark.parametrize("case,region", REGION_PARAMS)
def test_tetgen_finds_no_self_intersection(shaped, tmp_path, case, region):
    v, t = shaped[case].obj(region)
    problem = tetgen_self_intersections(v, t, tmp_path)
    assert problem is None, f"{case}/{region}: {problem}"


@pytest.mark.parametrize("case", ["ellipse", "eccentric", "patient-eccentric"])
def test_tet4_meshes_conform(shaped_volume, case):
    assert_conforming_tet4(shaped_volume[case])


def test_pytetwild_meshes_a_coarse_eccentric_thrombus(tmp_path):
    c = run_ok(CASES["eccentric"] + ["--edge-length", "3", "--segments", "32", "--formats", "obj"],
               tmp_path / "out")
    verts, tris = c.obj("ilt")
    surface = signed_volume(verts, tris)
    assert rel(surface, c.region("ilt")["volume"]) < 1e-9
    nodes, tets = pytetwild.tetrahedralize(
        np.ascontiguousarray(verts, dtype=np.float64), np.ascontiguousarray(tris, dtype=np.int32),
        edge_length_abs=3.0, num_threads=2, quiet=True)
    nodes, tets = np.asarray(nodes, dtype=np.float64), np.asarray(tets, dtype=np.int64)
    assert len(tets) > 0
    a, b, cc, d = (nodes[tets[:, k]] for k in range(4))
    vols = np.einsum("ij,ij->i", b - a, np.cross(cc - a, d - a)) / 6.0
    assert np.all(np.sign(vols) == np.sign(vols.sum())), "inverted tets"
    # fTetWild remeshes inside an envelope: the thin crescent's volume only roughly.
    assert rel(abs(vols.sum()), surface) < 0.05, (abs(vols.sum()), surface)


def test_ellipse_sample_descriptors(shaped):
    """The widest section is the 22 x 15 mm ellipse with its 1.5 mm wall: D_max is the major
    caliper 2 (22 + 1.5) = 47 mm (to the angular sampling), the necks 2 (10 + 1.5)."""
    d = shaped["ellipse"].report["descriptors"]
    assert rel(d["d_max"], 47.0) < 1e-3, d
    assert rel(d["d_pn"], 23.0) < 1e-12 and rel(d["d_dn"], 23.0) < 1e-12, d
    assert abs(d["d_max_arc_length"] - 50.0) < 1e-9, d


def test_contour_wall_is_its_offset(shaped):
    """Every ring's wall is 2 mm outside the lumen along the rays: the layer's thickness is 2
    on every ray of every ring."""
    layer = shaped["contours"].report["layers"][0]
    assert abs(layer["min_thickness"] - 2.0) < 1e-9 and abs(layer["max_thickness"] - 2.0) < 1e-9, layer


def test_eccentric_thrombus_is_a_crescent(shaped):
    c = shaped["eccentric"]
    ilt = c.region("ilt")
    # It ends before both caps and along its crescent's tips: lumen wall and its outer wall only.
    assert {f["id"] for f in ilt["faces"]} == {1, 6}, ilt["faces"]
    layer = {x["region"]: x for x in c.report["layers"]}["ilt"]
    assert abs(layer["max_thickness"] - 4.0) < 1e-9, layer
    # The ILT's vertices on the lumen wall: where it ends, the two share vertices.
    v_ilt, _ = c.obj("ilt")
    v_lumen, _ = c.obj("lumen")
    shared = {tuple(p) for p in v_ilt.tolist()} & {tuple(p) for p in v_lumen.tolist()}
    assert 0 < len(shared) < len(v_ilt)
    assert c.report["inputs"]["ilt_angle"] == 180.0 and c.report["inputs"]["ilt_width"] == 200.0


def test_patient_crescent_keeps_the_lumen(shaped, tmp_path):
    """An eccentric thrombus changes where the lumen is, not how large: the lumen volume is
    the concentric run's (both from the same measured lumen areas) to the loft's accuracy."""
    concentric = run_ok(PATIENT_THIN + ["--formats", "obj"], tmp_path / "concentric")
    ecc = shaped["patient-eccentric"]
    assert rel(ecc.region("lumen")["loft_volume"], concentric.region("lumen")["loft_volume"]) < 5e-3
    # The wall is the same solid (the exact loft's volume; the grids differ, as the crescent
    # bends the lumen's profile and so the ring spacing).
    assert rel(ecc.region("wall")["loft_volume"], concentric.region("wall")["loft_volume"]) < 1e-9


BAD_SECTIONS = {
    "not star-shaped": ({"contour": [[2, 0.5], [-2, 2], [-2, -2], [2, -0.5], [-1, 0]]}, "star-shaped"),
    "unknown shape": ({"square": 3}, "unknown shape"),
    "bad ellipse": ({"ellipse": [3, -1]}, "semi-axes"),
    "offset lumen": ({"offset": 1}, "lumen"),
}


@pytest.mark.parametrize("what", list(BAD_SECTIONS))
def test_bad_shapes_are_refused_naming_the_field(tmp_path, what):
    shape, needle = BAD_SECTIONS[what]
    cfg = {"stations": [{"name": "a", "origin": [0, 0, 0], "radii": [shape, {"offset": 1}]},
                        {"name": "b", "origin": [0, 0, 30], "radii": [5, 6]}]}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(cfg))
    out = tmp_path / "out"
    proc = run(["sections", "--config", path, "--out", out])
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "a.radii[0]" in proc.stderr and needle in proc.stderr, proc.stderr
    assert not out.exists() or list(out.iterdir()) == []


BAD_FLAGS = {
    "ellipticity 0": (["idealized", "--sac-ellipticity", "0"], "sac_ellipticity"),
    "width without angle": (["idealized", "--wall-thickness-ilt", "2", "--ilt-width", "90"], "ilt_width"),
    "width 400": (["idealized", "--wall-thickness-ilt", "2", "--ilt-angle", "0", "--ilt-width", "400"],
                  "ilt_width"),
    "nan angle": (["idealized", "--wall-thickness-ilt", "2", "--ilt-angle", "nan"], "ilt_angle"),
    "hex8 crescent": (CASES["eccentric"] + ["--volume", "hex8"], "tet4"),
    "crescent too narrow": (PATIENT + ["--ilt-angle", "0", "--ilt-width", "60"], "ilt_width"),
}


@pytest.mark.parametrize("what", list(BAD_FLAGS))
def test_bad_shape_flags_exit_2_and_write_nothing(tmp_path, what):
    args, needle = BAD_FLAGS[what]
    out = tmp_path / "out"
    proc = run(list(args) + ["--out", out])
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert needle in proc.stderr and "panicked" not in proc.stderr, proc.stderr
    assert not out.exists() or list(out.iterdir()) == []


def test_eccentric_output_is_identical_on_1_and_2_threads(tmp_path):
    a = run_ok(CASES["eccentric"] + ["--threads", "1", "--formats", "stl,obj"], tmp_path / "a")
    b = run_ok(CASES["eccentric"] + ["--threads", "2", "--formats", "stl,obj"], tmp_path / "b")
    for f in sorted(p.name for p in a.out.iterdir() if p.suffix in (".stl", ".obj")):
        assert (a.out / f).read_bytes() == (b.out / f).read_bytes(), f


def _contour3d_config(tmp_path, tilt_point: float = 0.0):
    """A straight vessel along (1, 0, 1) / sqrt(2), 60 mm, three stations whose lumen is given
    as a 3D contour (a circle of radius 8 mm around the axis, 360 points, as a segmentation
    exports it) with a 1.5 mm wall offset; `tilt_point` lifts one point off its plane."""
    axis = np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0)
    e1 = np.array([0.0, 1.0, 0.0])
    e2 = np.cross(axis, e1)
    stations = []
    for i, s in enumerate([0.0, 30.0, 60.0]):
        o = s * axis
        t = np.linspace(0, 2 * math.pi, 360, endpoint=False)
        pts = o + 8.0 * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
        if i == 1:
            pts[17] += tilt_point * axis
        stations.append({"name": f"c{i}", "origin": o.tolist(),
                         "radii": [{"contour3d": pts.tolist()}, {"offset": 1.5}]})
    path = tmp_path / f"contour3d_{tilt_point}.json"
    path.write_text(json.dumps({"layers": ["lumen", "wall"], "stations": stations}))
    return path


def test_3d_contours_are_taken_into_their_section_planes(tmp_path):
    c = run_ok(["sections", "--config", _contour3d_config(tmp_path)], tmp_path / "out")
    assert_valid_case(c)
    # The contour is the 8 mm circle around the tilted axis, whatever the frame's orientation:
    # the lumen is that cylinder (its 360-gon resampled on the sweep's rays) and the wall is
    # 1.5 mm on every ray.
    lumen = c.region("lumen")
    assert rel(lumen["volume"], math.pi * 64.0 * 60.0) < 2e-3, lumen["volume"]
    layer = c.report["layers"][0]
    assert abs(layer["min_thickness"] - 1.5) < 1e-9 and abs(layer["max_thickness"] - 1.5) < 1e-9, layer
    v, _ = c.obj("lumen")
    axis = np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0)
    radial = v - np.outer(v @ axis, axis)
    rho = np.linalg.norm(radial, axis=1)
    on_wall = rho > 7.9
    assert abs(rho[on_wall].max() - 8.0) < 1e-9 and rho[on_wall].min() > 8.0 * math.cos(math.pi / 360) - 1e-9


def test_a_3d_contour_off_its_section_plane_is_refused(tmp_path):
    out = tmp_path / "out"
    proc = run(["sections", "--config", _contour3d_config(tmp_path, tilt_point=1.0), "--out", out])
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "c1.radii[0]" in proc.stderr and "point 17" in proc.stderr and "off the section plane" in proc.stderr
    assert not out.exists() or list(out.iterdir()) == []
