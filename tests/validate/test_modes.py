"""The other two modes: patient-specific (centerline + area files) and manual sections, on
our own small fixtures and on the sample inputs shipped in data/."""

import json
import math

import numpy as np
import pytest

from conftest import DATA, FIXTURES, assert_valid_case, rel, run_ok

F = FIXTURES


def polyline_length(points):
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def load_csv(path):
    return np.loadtxt(path, delimiter=",", ndmin=2)


def lumen_volume_estimate(centerline, lumen_area, along_z: bool):
    """Integral of the lumen area along the centreline (tangent sections) or along z
    (horizontal sections), with the area file's length column scaled to the centreline."""
    seg = np.linalg.norm(np.diff(centerline, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    lengths = lumen_area[:, 0] * (s[-1] / lumen_area[:, 0].max())
    fine = np.linspace(0.0, s[-1], 4001)
    area = np.interp(fine, lengths, lumen_area[:, 1])
    if along_z:
        z = np.interp(fine, s, centerline[:, 2])
        return float(np.trapezoid(area, z))
    return float(np.trapezoid(area, fine))


@pytest.mark.parametrize("normal", ["tangent", "z"])
def test_patient_fixture(tmp_path, normal):
    args = ["patient", "--centerline", F / "centerline.txt", "--wall-area", F / "wall_area.txt",
            "--lumen-area", F / "lumen_area.txt", "--normal", normal, "--wall-thickness", "1.5"]
    c = run_ok(args, tmp_path / "out")
    assert c.report["mode"] == "patient"
    assert "lumen" in c.region_names
    assert_valid_case(c)
    est = lumen_volume_estimate(load_csv(F / "centerline.txt"), load_csv(F / "lumen_area.txt"),
                                along_z=(normal == "z"))
    lum = c.region("lumen")
    # The loft interpolates the sections smoothly where the estimate is piecewise linear, and
    # the mesh is a polygonal approximation of the loft: both agree with the estimate to a few
    # per cent on this gentle geometry.
    assert rel(lum["loft_volume"], est) < 0.03, (lum["loft_volume"], est)
    assert rel(lum["volume"], lum["loft_volume"]) < 0.02


def test_patient_sample_data(tmp_path):
    """The sample patient inputs in data/patient/ build a valid model."""
    d = DATA / "patient"
    for name in ("centerline.txt", "wall_area.txt", "lumen_area.txt"):
        assert (d / name).is_file(), f"sample input {d / name} is missing"
    c = run_ok(["patient", "--centerline", d / "centerline.txt", "--wall-area",
                d / "wall_area.txt", "--lumen-area", d / "lumen_area.txt"], tmp_path / "out")
    assert_valid_case(c)


def test_sections_sample_data(tmp_path):
    """AneuPy's manual-mode sample in data/sections/ builds a valid model."""
    cfg = DATA / "sections" / "aneupy_manual.json"
    assert cfg.is_file(), f"sample input {cfg} is missing"
    c = run_ok(["sections", "--config", cfg], tmp_path / "out")
    assert c.report["mode"] == "sections"
    assert_valid_case(c)


@pytest.mark.parametrize("regions", ["layered", "wall", "aneupy"])
def test_every_region_mode_is_valid_with_ilt(tmp_path, regions):
    c = run_ok(["idealized", "--regions", regions, "--wall-thickness-ilt", "2",
                "--edge-length", "2"], tmp_path / "out")
    assert_valid_case(c)
    total = sum(r["volume"] for r in c.report["regions"])
    # all modes split the same vessel: the total is the same
    ref = run_ok(["idealized", "--regions", "layered", "--wall-thickness-ilt", "2",
                  "--edge-length", "2", "--formats", "stl"], tmp_path / "ref")
    assert rel(total, sum(r["volume"] for r in ref.report["regions"])) < 1e-9
    assert math.isfinite(total)


@pytest.mark.parametrize("name", ["aneupy_params.json", "ilt.json"])
def test_idealized_sample_data(tmp_path, name):
    """The sample idealized configs in data/idealized/ build valid models."""
    cfg = DATA / "idealized" / name
    assert cfg.is_file(), f"sample input {cfg} is missing"
    c = run_ok(["idealized", "--config", cfg, "--edge-length", "1.5"], tmp_path / "out")
    assert_valid_case(c)


def test_absent_layer_reports_no_thickness(tmp_path):
    """A layer that is absent everywhere (no thrombus) has no thinnest thickness: null, not the
    largest float."""
    run_ok(["idealized", "--wall-thickness-ilt", "0"], tmp_path / "out")
    layers = {lay["region"]: lay for lay in json.loads((tmp_path / "out" / "report.json").read_text())["layers"]}
    assert layers["ilt"]["min_thickness"] is None and layers["ilt"]["present_on_rings"] == 0, layers["ilt"]
    assert abs(layers["media"]["min_thickness"] - 1.0) < 1e-12, layers["media"]
