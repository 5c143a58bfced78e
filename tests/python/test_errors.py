"""Errors: bad input is a ValueError naming the field, a geometry that cannot be built an
aneumesh.GeometryError, a file that cannot be read or written an OSError; nothing is written
on a failure."""

from __future__ import annotations

import json
import subprocess

import pytest

import aneumesh
from conftest import DATA, PATIENT, binary


@pytest.mark.parametrize("params, field", [
    ({"radius_dilated": -1}, "radius_dilated"),
    ({"edge_length": 0}, "edge_length"),
    ({"volume": "tet5"}, "volume"),
    ({"regions": "all"}, "regions"),
    ({"radius_dilated": float("nan")}, "radius_dilated"),
    ({"wall_thickness_ILT": float("inf")}, "wall_thickness_ILT"),
])
def test_bad_value_names_the_field(params, field):
    with pytest.raises(ValueError, match=field):
        aneumesh.idealized(**params)


def test_unknown_parameter_names_it():
    with pytest.raises(ValueError, match="radius_dilatd"):
        aneumesh.idealized(radius_dilatd=20)


def test_unjsonable_value_is_a_type_error():
    with pytest.raises(TypeError, match="radius_dilated"):
        aneumesh.idealized(radius_dilated=object())


def test_patient_bad_array_names_the_field():
    with pytest.raises(ValueError, match="centerline"):
        aneumesh.patient([[0, 0, 0]], PATIENT["wall_area"], PATIENT["lumen_area"])


def arch_with_outer_radius(r: float) -> dict:
    """The arch sample with its adventitia moved out to r (its bend's radius of curvature is
    29.647 mm, tests/validate/test_curved.py)."""
    config = json.loads((DATA / "sections" / "arch.json").read_text())
    for station in config["stations"]:
        station["radii"][-1] = r
    return config


def test_geometry_error(tmp_path):
    """A tube whose outer wall reaches past the bend's radius of curvature would fold: a valid
    input that cannot be built, GeometryError (the CLI exits 1 on it)."""
    assert issubclass(aneumesh.GeometryError, RuntimeError)
    assert not issubclass(aneumesh.GeometryError, ValueError)
    assert aneumesh.GeometryError.__module__ == "aneumesh"
    aneumesh.sections(arch_with_outer_radius(29.64), formats=["obj"])
    with pytest.raises(aneumesh.GeometryError, match="fold") as err:
        aneumesh.sections(arch_with_outer_radius(29.655), formats=["obj"])
    assert "29.655" in str(err.value)
    path = tmp_path / "arch.json"
    path.write_text(json.dumps(arch_with_outer_radius(29.655)))
    proc = subprocess.run([str(binary()), "sections", "--config", str(path), "--out", str(tmp_path / "out")],
                          capture_output=True, text=True)
    assert proc.returncode == 1 and str(err.value) in proc.stderr, proc.stderr


def test_missing_file_is_an_os_error():
    with pytest.raises(OSError):
        aneumesh.sections(DATA / "sections" / "no_such_file.json")


def test_unwritable_folder_is_an_os_error(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    model = aneumesh.idealized(edge_length=3, formats=["stl"])
    with pytest.raises(OSError):
        model.write(blocker / "out")


def test_cohort_bad_spec(tmp_path):
    spec = tmp_path / "spec.json"
    spec.write_text('{"mode": "idealized", "count": 3, "parameters": {"radius_dilated": {"uniform": [20, 10]}}}')
    with pytest.raises(ValueError, match="radius_dilated"):
        aneumesh.cohort(spec)
    with pytest.raises(OSError):
        aneumesh.cohort(tmp_path / "missing.json")
