"""`--formats mesh-complete` through a strict reader of the layout svMultiPhysics' FSI cases
read (`mesh/<domain>/mesh-complete.mesh.vtu`, `mesh/<domain>/mesh-surfaces/<face>.vtp`,
`mesh/<domain>/walls_combined.vtp`; quadratic meshes' faces as `.vtu` of 6-node triangles),
with VTK's own XML readers. Every check is made from the files alone: one cell type per
domain, ids 1..n, each face a face of the cell its GlobalElementID names and outward from it,
the surfaces exactly the domain's boundary, the interface on the same coordinates in both
folders, walls_combined the union of the non-cap surfaces, and tet10 mid-nodes the cells'.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from conftest import run, run_ok

BASE = ["idealized", "--edge-length", 5, "--formats", "mesh-complete"]
# Local faces (corner indices, outward) of VTK's tet (10, 24), hexahedron (12) and wedge (13;
# aneumesh's order, which VTK's code treats as positive).
FACES = {
    10: [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
    24: [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
    12: [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]],
    13: [[0, 2, 1], [3, 4, 5], [0, 1, 4, 3], [1, 2, 5, 4], [2, 0, 3, 5]],
}
TET10_EDGES = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]


def _read(path: Path):
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLUnstructuredGridReader

    reader = vtkXMLPolyDataReader() if path.suffix == ".vtp" else vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, f"{path}: VTK error {reader.GetErrorCode()}"
    data = reader.GetOutput()
    assert data.GetNumberOfPoints() > 0 and data.GetNumberOfCells() > 0, f"{path}: empty"
    return data


def _cells(data):
    """Types and the point ids of the cells, as an (n, k) array (one cell size per file)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    arr = data.GetPolys() if hasattr(data, "GetPolys") else data.GetCells()
    types = None if hasattr(data, "GetPolys") else vtk_to_numpy(data.GetCellTypes())
    conn = vtk_to_numpy(arr.GetConnectivityArray())
    offs = vtk_to_numpy(arr.GetOffsetsArray())
    sizes = np.diff(offs)
    assert np.all(sizes == sizes[0]), f"cells of {np.unique(sizes)} nodes in one file"
    return types, conn.reshape(-1, sizes[0])


def _arr(fields, name):
    from vtkmodules.util.numpy_support import vtk_to_numpy

    a = fields.GetArray(name)
    assert a is not None, f"no {name}"
    assert a.GetDataTypeAsString() == "int", f"{name} is {a.GetDataTypeAsString()}, svMultiPhysics reads Int32"
    return vtk_to_numpy(a)


def _points(data):
    from vtkmodules.util.numpy_support import vtk_to_numpy

    return vtk_to_numpy(data.GetPoints().GetData()).astype(np.float64)


def _keys(faces: np.ndarray) -> np.ndarray:
    """Sorted corner tuples as rows (the key that matches a face to a cell face)."""
    return np.sort(faces, axis=1)


def check_domain(folder: Path) -> dict:
    """Reads and checks one domain folder; returns its surfaces {name: (points, faces in
    domain node ids, owners, keys, local faces)}."""
    vol = _read(folder / "mesh-complete.mesh.vtu")
    types, cells = _cells(vol)
    kinds = np.unique(types)
    assert len(kinds) == 1 and kinds[0] in FACES, f"{folder}: cell types {kinds}"
    kind = int(kinds[0])
    pts = _points(vol)
    n, c = len(pts), len(cells)
    assert np.array_equal(_arr(vol.GetPointData(), "GlobalNodeID"), np.arange(1, n + 1))
    assert np.array_equal(_arr(vol.GetCellData(), "GlobalElementID"), np.arange(1, c + 1))
    assert len(_arr(vol.GetCellData(), "ModelRegionID")) == c
    ncorner = {10: 4, 24: 4, 12: 8, 13: 6}[kind]
    centroid = pts[cells[:, :ncorner]].mean(axis=1)

    # The domain's boundary, from the cells alone: faces of exactly one cell (per face size).
    boundary = set()
    for size in sorted({len(f) for f in FACES[kind]}):
        local = [f for f in FACES[kind] if len(f) == size]
        keys = _keys(np.concatenate([cells[:, f] for f in local]))
        uniq, counts = np.unique(keys, axis=0, return_counts=True)
        boundary |= {tuple(k) for k in uniq[counts == 1]}

    quadratic = kind == 24
    ext = ".vtu" if quadratic else ".vtp"
    files = sorted((folder / "mesh-surfaces").iterdir())
    assert files and all(f.suffix == ext for f in files), [f.name for f in files]
    surfaces, covered = {}, []
    for f in files + [folder / f"walls_combined{ext}"]:
        s = _read(f)
        ftypes, faces = _cells(s)
        spts = _points(s)
        gnid = _arr(s.GetPointData(), "GlobalNodeID")
        owner = _arr(s.GetCellData(), "GlobalElementID")
        model_face = _arr(s.GetCellData(), "ModelFaceID")
        assert len(model_face) == len(faces) == len(owner)
        assert gnid.min() >= 1 and gnid.max() <= n, f"{f.name}: GlobalNodeID outside 1..{n}"
        assert np.array_equal(spts, pts[gnid - 1]), f"{f.name}: points differ from the VTU's"
        assert owner.min() >= 1 and owner.max() <= c, f"{f.name}: GlobalElementID outside 1..{c}"
        if quadratic:
            assert np.all(ftypes == 22) and faces.shape[1] == 6, f"{f.name}: types {np.unique(ftypes)}"
        glob = gnid[faces] - 1
        k = 4 if faces.shape[1] == 4 else 3
        corners = glob[:, :k]
        cell = cells[owner - 1]
        # Each corner is a node of the owning cell.
        on = (corners[:, :, None] == cell[:, None, :]).any(axis=2)
        assert on.all(), f"{f.name}: {np.count_nonzero(~on.all(axis=1))} faces not on their cell"
        # Outward: Newell normal against the owning cell's centroid.
        p = pts[corners]
        normal = sum(np.cross(p[:, i], p[:, (i + 1) % k]) for i in range(k))
        out = np.einsum("ij,ij->i", normal, p.mean(axis=1) - centroid[owner - 1])
        assert np.all(out > 0), f"{f.name}: {np.count_nonzero(out <= 0)} faces point into their cell"
        if quadratic:
            # Mid-node j of the face is the cell's mid-edge node of corners j, j + 1.
            pos = np.argmax(corners[:, :, None] == cell[:, None, :4], axis=2)  # local corner index
            table = np.full((4, 4), -1)
            for m, (a, b) in enumerate(TET10_EDGES):
                table[a, b] = table[b, a] = 4 + m
            for j in range(3):
                mid = table[pos[:, j], pos[:, (j + 1) % 3]]
                got = cell[np.arange(len(cell)), mid]
                assert np.array_equal(glob[:, 3 + j], got), f"{f.name}: mid-node {j} is not the cell's"
        keys = [tuple(r) for r in _keys(corners)]
        if f.parent.name == "mesh-surfaces":
            assert len(np.unique(model_face)) == 1, f"{f.name}: several ModelFaceIDs"
            covered += keys
        surfaces[f.stem] = (spts, glob, owner, keys, faces)
    assert len(covered) == len(set(covered)), "a face in two surfaces"
    assert set(covered) == boundary, f"{folder.name}: surfaces {len(covered)} != boundary {len(boundary)}"
    # walls_combined: exactly the surfaces that are not end caps.
    walls = [k for name, s in surfaces.items()
             if name != "walls_combined" and not name.endswith(("_inlet", "_outlet")) for k in s[3]]
    assert sorted(surfaces["walls_combined"][3]) == sorted(walls)
    return surfaces


def _oriented(surface) -> set:
    """A surface's faces as tuples of corner coordinates, rotated to start at the smallest."""
    spts, faces = surface[0], surface[4]
    out = set()
    for f in faces:
        t = [tuple(spts[v]) for v in f[: (3 if len(f) in (3, 6) else 4)]]
        i = t.index(min(t))
        out.add(tuple(t[i:] + t[:i]))
    return out


def check_interface(out: Path):
    fluid = check_domain(out / "mesh" / "fluid")
    solid = check_domain(out / "mesh" / "solid")
    assert "lumen_wall" in fluid and "lumen_wall" in solid
    for name in set(fluid) & set(solid) - {"walls_combined"}:
        fp, sp = fluid[name][0], solid[name][0]
        assert np.array_equal(np.unique(fp, axis=0), np.unique(sp, axis=0)), f"{name}: coordinates differ"
        # The same faces, opposite orientations (each outward from its own domain).
        reversed_solid = set()
        for t in _oriented(solid[name]):
            r = (t[0],) + tuple(reversed(t[1:]))
            i = r.index(min(r))
            reversed_solid.add(r[i:] + r[:i])
        assert _oriented(fluid[name]) == reversed_solid, f"{name}: not the same faces reversed"
    return fluid, solid


@pytest.mark.parametrize("volume", ["tet4", "tet10"])
def test_fsi_folders_with_a_thrombus(tmp_path, volume):
    out = tmp_path / volume
    run_ok(BASE + ["--wall-thickness-ilt", 2, "--volume", volume], out)
    fluid, solid = check_interface(out)
    assert set(fluid) == {"lumen_wall", "lumen_inlet", "lumen_outlet", "walls_combined"}
    assert {"lumen_wall", "outer_wall"} <= set(solid)
    # Faces inside the solid (thrombus against the intima) get no file.
    assert "ilt_intima" not in solid


def test_hex8_domains_are_one_kind_each(tmp_path):
    out = tmp_path / "hex8"
    run_ok(BASE + ["--volume", "hex8", "--regions", "wall"], out)
    check_interface(out)


def test_mixed_kinds_are_refused(tmp_path):
    out = tmp_path / "mixed"
    proc = run(BASE + ["--volume", "hex8", "--bl-first-height", 0.2, "--out", out])
    assert proc.returncode == 2, proc.stderr
    assert "fluid domain has hex8 and wedge6 cells" in proc.stderr and "tet4 or tet10" in proc.stderr, proc.stderr
    assert not out.exists()


def test_cfd_only_writes_the_fluid_folder_alone(tmp_path):
    out = tmp_path / "cfd"
    run_ok(BASE + ["--volume", "tet4", "--volume-regions", "fluid", "--binary"], out)
    assert sorted(p.name for p in (out / "mesh").iterdir()) == ["fluid"]
    check_domain(out / "mesh" / "fluid")
