"""Model.volume_mesh: tet volumes from the numpy arrays against the report, the arrays
against the CLI-format files written by the same build, and meshio / pyvista conversion."""

from __future__ import annotations

import numpy as np
import pytest

import aneumesh
from conftest import rel, run_cli, tet_volumes

# A coarse tet4 case (fast), with an ILT so that every interface kind shows.
PARAMS = dict(edge_length=2.0, wall_thickness_ILT=3.0)


@pytest.fixture(scope="module")
def tet_model():
    return aneumesh.idealized(volume="tet4", wall_layers=1, formats=["msh", "vtu"], binary=True, **PARAMS)


def test_volume_arrays(tet_model):
    vm = tet_model.volume_mesh("tet4")
    assert vm.model is tet_model                       # its own mesh, not a rebuild
    assert vm.points.dtype == np.float64 and vm.points.shape[1] == 3
    assert [b.kind for b in vm.cells] == ["tet4"]
    block = vm.cells[0]
    assert block.connectivity.dtype == np.uint32 and block.connectivity.shape[1] == 4
    assert block.region_ids.shape == (len(block.connectivity),)
    assert set(vm.region_names.values()) == {"lumen", "ilt", "intima", "media", "adventitia"}
    assert {"lumen_wall", "ilt_intima", "outer_wall", "lumen_inlet"} <= set(vm.face_names.values())
    for f in vm.faces:
        assert f.kind == "tri3" and f.connectivity.shape[1] == 3 and f.face_ids.shape == (len(f.connectivity),)


def test_tet_volumes_equal_report(tet_model):
    """Per region, the tets of the numpy arrays are positive and fill the report's volume of
    the region (its closed surface's) and the volume_mesh section's."""
    vm = tet_model.volume_mesh("tet4")
    block = vm.cells[0]
    vol = tet_volumes(vm.points, block.connectivity)
    assert vol.min() > 0
    regions = {r["name"]: r["volume"] for r in tet_model.report["regions"]}
    vm_regions = {r["name"]: r["volume"] for r in tet_model.report["volume_mesh"]["regions"]}
    by_id = {i: float(vol[block.region_ids == i].sum()) for i in np.unique(block.region_ids).tolist()}
    assert {vm.region_names[i] for i in by_id} == set(regions)
    for rid, got in by_id.items():
        name = vm.region_names[rid]
        assert rel(got, regions[name]) < 1e-9, (name, got, regions[name])
        assert rel(got, vm_regions[name]) < 1e-9
    assert vm.region_volumes() == pytest.approx({n: v for n, v in regions.items()}, rel=1e-9)
    # The surfaces of the same build enclose the same volumes.
    for name, s in tet_model.surfaces.items():
        assert rel(s.volume(), regions[name]) < 1e-9


def test_arrays_match_the_written_vtu(tet_model, tmp_path):
    """The arrays are what the build writes: mesh.vtu (binary, exact f64) read by meshio."""
    import meshio

    tet_model.write(tmp_path)
    vm = tet_model.volume_mesh("tet4")
    mesh = meshio.read(tmp_path / "mesh.vtu")
    assert np.array_equal(mesh.points, vm.points)
    assert [c.type for c in mesh.cells] == ["tetra"]
    assert np.array_equal(mesh.cells[0].data, vm.cells[0].connectivity)
    assert np.array_equal(np.ravel(mesh.cell_data["ModelRegionID"][0]), vm.cells[0].region_ids)


def test_meshio_round_trip(tet_model, tmp_path):
    import meshio

    vm = tet_model.volume_mesh("tet4")
    m = vm.to_meshio()
    assert [c.type for c in m.cells] == ["tetra"] + ["triangle"] * len(vm.faces)
    path = tmp_path / "aaa.vtu"
    m.write(path, binary=True)
    back = meshio.read(path)
    assert np.array_equal(back.points, vm.points)
    assert np.array_equal(back.cells[0].data, vm.cells[0].connectivity)
    assert np.array_equal(np.ravel(back.cell_data["ModelRegionID"][0]), vm.cells[0].region_ids)
    faces = np.vstack([c.data for c in back.cells[1:]])
    assert np.array_equal(faces, np.vstack([f.connectivity for f in vm.faces]))
    ids = np.concatenate([np.ravel(a) for a in back.cell_data["ModelFaceID"][1:]])
    assert np.array_equal(ids, np.concatenate([f.face_ids for f in vm.faces]))
    assert np.array_equal(np.ravel(back.point_data["GlobalNodeID"]), np.arange(1, len(vm.points) + 1))
    # Volume only.
    assert [c.type for c in vm.to_meshio(faces=False).cells] == ["tetra"]


def test_pyvista(tet_model):
    import pyvista

    vm = tet_model.volume_mesh("tet4")
    grid = vm.to_pyvista()
    assert isinstance(grid, pyvista.UnstructuredGrid)
    assert grid.n_cells == vm.cell_count and grid.n_points == len(vm.points)
    assert np.array_equal(np.asarray(grid.cell_data["ModelRegionID"]), vm.cells[0].region_ids)
    total = sum(r["volume"] for r in tet_model.report["regions"])
    assert rel(float(grid.volume), total) < 1e-9


SOLID = {"ilt", "intima", "media", "adventitia"}


@pytest.fixture(scope="module")
def solid_model():
    return aneumesh.idealized(volume="tet4", wall_layers=1, volume_regions="solid", formats=["msh", "vtu"],
                              binary=True, **PARAMS)


def cli_volume_report(model, out):
    """The CLI's report.json `volume_mesh` for the model's own request."""
    import json

    run_cli(model.argv, out)
    return json.loads((out / "report.json").read_text())["volume_mesh"]


def test_volume_regions_solid_is_the_written_mesh(solid_model, tmp_path):
    """With volume_regions="solid" the mesh holds the solid regions' cells only, with the node
    and cell counts of the CLI's report for the same request and the arrays of its mesh.vtu."""
    import meshio

    vm = solid_model.volume_mesh("tet4")
    assert vm.model is solid_model                     # its own mesh, not a rebuild
    assert set(vm.region_names.values()) == SOLID
    assert 1 not in np.unique(vm.cells[0].region_ids).tolist()
    assert "lumen_wall" in vm.face_names.values()      # now a boundary of the solid
    assert not {"lumen_inlet", "lumen_outlet"} & set(vm.face_names.values())
    # Every node is used by a kept cell (the lumen's own nodes are gone).
    assert np.array_equal(np.unique(vm.cells[0].connectivity), np.arange(len(vm.points)))
    cli = cli_volume_report(solid_model, tmp_path / "cli")
    assert cli["written"]["regions"] == ["ilt", "intima", "media", "adventitia"]
    assert (len(vm.points), vm.cell_count) == (cli["written"]["nodes"], cli["written"]["cells"])
    assert sum(len(f.face_ids) for f in vm.faces) == cli["written"]["tagged_faces"]
    assert cli["written"]["nodes"] < cli["nodes"] and cli["written"]["cells"] < cli["cells"]
    mesh = meshio.read(tmp_path / "cli" / "mesh.vtu")
    assert np.array_equal(mesh.points, vm.points)
    assert np.array_equal(mesh.cells[0].data, vm.cells[0].connectivity)
    assert np.array_equal(np.ravel(mesh.cell_data["ModelRegionID"][0]), vm.cells[0].region_ids)
    # The kept cells fill each solid region's volume, as in the whole mesh.
    regions = {r["name"]: r["volume"] for r in solid_model.report["regions"]}
    got = vm.region_volumes()
    assert set(got) == SOLID
    for name, v in got.items():
        assert rel(v, regions[name]) < 1e-9, (name, v, regions[name])


def test_volume_regions_option_of_volume_mesh(tet_model, solid_model):
    """volume_mesh(volume_regions=...) on a model of every region builds the selection again:
    the same arrays as the model built with it; "fluid" is the lumen alone."""
    vm = tet_model.volume_mesh("tet4", volume_regions="solid")
    want = solid_model.volume_mesh("tet4")
    assert vm.model is not tet_model
    assert np.array_equal(vm.points, want.points)
    assert np.array_equal(vm.cells[0].connectivity, want.cells[0].connectivity)
    fluid = tet_model.volume_mesh("tet4", volume_regions="fluid")
    assert set(fluid.region_names.values()) == {"lumen"}
    assert rel(fluid.region_volumes()["lumen"], tet_model.report["regions"][0]["volume"]) < 1e-9


def test_default_volume_is_every_region(tet_model, tmp_path):
    """Without volume_regions the mesh is the whole one: the CLI's counts, no written part."""
    vm = tet_model.volume_mesh("tet4")
    cli = cli_volume_report(tet_model, tmp_path / "cli")
    assert "written" not in cli and "written" not in tet_model.report["volume_mesh"]
    assert (len(vm.points), vm.cell_count) == (cli["nodes"], cli["cells"])
    assert set(vm.region_names.values()) == {"lumen"} | SOLID


def test_volume_mesh_of_a_surface_model_builds_again():
    """A surface model's volume_mesh() builds the case again with the volume (cached); its
    model is that build."""
    model = aneumesh.idealized(**PARAMS)
    assert model.report.get("volume_mesh") is None
    vm = model.volume_mesh("tet4", wall_layers=1)
    assert vm.model is not model and vm.model.report["volume_mesh"]["regions"]
    assert model.volume_mesh("tet4", wall_layers=1) is vm
    vol = tet_volumes(vm.points, vm.cells[0].connectivity)
    for r in vm.model.report["regions"]:
        rid = [i for i, n in vm.region_names.items() if n == r["name"]][0]
        assert rel(float(vol[vm.cells[0].region_ids == rid].sum()), r["volume"]) < 1e-9


def test_hex8_kinds():
    vm = aneumesh.idealized(edge_length=2.0).volume_mesh("hex8", wall_layers=1)
    assert {b.kind for b in vm.cells} <= {"hex8", "wedge6"} and "hex8" in {b.kind for b in vm.cells}
    assert {f.kind for f in vm.faces} <= {"tri3", "quad4"}
    assert [b.connectivity.shape[1] for b in vm.cells] == [{"hex8": 8, "wedge6": 6}[b.kind] for b in vm.cells]
    m = vm.to_meshio()
    assert {c.type for c in m.cells} <= {"hexahedron", "wedge", "triangle", "quad"}


def test_optional_import_error(monkeypatch, tet_model):
    """Without meshio (or pyvista), the conversion says how to get it."""
    import sys

    monkeypatch.setitem(sys.modules, "meshio", None)     # `import meshio` now raises ImportError
    monkeypatch.setitem(sys.modules, "pyvista", None)
    vm = tet_model.volume_mesh("tet4")
    with pytest.raises(ImportError, match="pip install meshio"):
        vm.to_meshio()
    with pytest.raises(ImportError, match="pip install pyvista"):
        vm.to_pyvista()
