"""Model.write() writes the files the CLI writes, byte for byte (report.json apart from its
timings_ms): the default idealized case, a sections sample, the patient sample, and a volume
run."""

from __future__ import annotations

import pytest

import aneumesh
from conftest import DATA, PATIENT, assert_same_files, run_cli

SECTIONS = DATA / "sections" / "ellipse.json"


def test_default_idealized(default_model, tmp_path):
    run_cli(["idealized"], tmp_path / "cli")
    default_model.write(tmp_path / "py")
    assert_same_files(tmp_path / "py", tmp_path / "cli")


def test_sections_sample(tmp_path):
    run_cli(["sections", "--config", SECTIONS], tmp_path / "cli")
    aneumesh.sections(SECTIONS).write(tmp_path / "py")
    assert_same_files(tmp_path / "py", tmp_path / "cli")


def test_sections_solids_sample(tmp_path):
    """The solids-by-expressions form (booleans) goes through the same writer."""
    config = DATA / "sections" / "aneupy_makecut.json"
    run_cli(["sections", "--config", config, "--formats", "stl,vtp"], tmp_path / "cli")
    aneumesh.sections(config, formats=["stl", "vtp"]).write(tmp_path / "py")
    assert_same_files(tmp_path / "py", tmp_path / "cli")


def test_patient_sample(tmp_path):
    run_cli(["patient", "--centerline", PATIENT["centerline"], "--wall-area", PATIENT["wall_area"],
             "--lumen-area", PATIENT["lumen_area"], "--wall-thickness", "1.5"], tmp_path / "cli")
    aneumesh.patient(**PATIENT, wall_thickness=1.5).write(tmp_path / "py")
    assert_same_files(tmp_path / "py", tmp_path / "cli")


def test_simvascular_sample(tmp_path):
    """A SimVascular path and segmentations, in centimetres, with a wall."""
    fixtures = DATA.parent / "crates" / "io" / "tests" / "fixtures" / "simvascular"
    pth, ctgr = fixtures / "bent.pth", fixtures / "bent.ctgr"
    run_cli(["simvascular", "--path", pth, "--segmentations", ctgr, "--units", "cm", "--wall-thickness", "1"],
            tmp_path / "cli")
    aneumesh.simvascular(pth, ctgr, units="cm", wall_thickness=1).write(tmp_path / "py")
    assert_same_files(tmp_path / "py", tmp_path / "cli")


def test_volume_run(tmp_path):
    args = ["idealized", "--wall-thickness-ilt", "2", "--edge-length", "2", "--volume", "tet4",
            "--wall-layers", "1", "--formats", "msh,msh22,vtu,inp,vtk,stl"]
    run_cli(args, tmp_path / "cli")
    model = aneumesh.idealized(wall_thickness_ILT=2, edge_length=2, volume="tet4", wall_layers=1,
                               formats=["msh", "msh22", "vtu", "inp", "vtk", "stl"])
    model.write(tmp_path / "py")
    assert_same_files(tmp_path / "py", tmp_path / "cli")


def test_write_with_formats(default_model, tmp_path):
    """write(dir, formats) writes what the CLI writes with --formats."""
    run_cli(["idealized", "--formats", "stl,vtp"], tmp_path / "cli")
    default_model.write(tmp_path / "py", formats=["stl", "vtp"])
    assert_same_files(tmp_path / "py", tmp_path / "cli")


def test_files_are_the_written_bytes(default_model, tmp_path):
    default_model.write(tmp_path)
    files = default_model.files()
    assert sorted(files) == sorted(p.name for p in tmp_path.iterdir())
    for name, data in files.items():
        assert (tmp_path / name).read_bytes() == data, name


def test_argv_rebuilds_the_same_files(tmp_path):
    """Model.argv is a CLI command line that writes the same files."""
    model = aneumesh.idealized(radius_dilated=15, x_shift=2, edge_length=2, formats=["vtp"])
    argv = model.argv
    if argv and argv[0] == "aneumesh":
        argv = argv[1:]
    run_cli(argv, tmp_path / "cli")
    model.write(tmp_path / "py")
    assert_same_files(tmp_path / "py", tmp_path / "cli")
