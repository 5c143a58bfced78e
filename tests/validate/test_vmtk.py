"""`aneumesh vmtk`: VMTK centerlines (VTK XML PolyData with a radius point array, written here
by the real VTK in each of its encodings) to a lumen, optionally with a wall: every case valid
(closed, oriented, manifold3d), the lumen sliced at each centerline point has the area
pi (k r)^2 of the array there (within 0.5%), the wall is its thickness outside, and bad inputs
exit 2 naming the field."""

import numpy as np
import pytest
import vtk
from vtk.util.numpy_support import numpy_to_vtk

from conftest import assert_valid_case, run, run_ok
from test_patient_z import section_area


def centerline(n=25):
    """A gently bent vessel with a bulging radius (an aneurysm), z from 0 to 120 mm."""
    t = np.linspace(0.0, 1.0, n)
    pts = np.column_stack([8.0 * np.sin(np.pi * t), 3.0 * t, 120.0 * t])
    radius = 6.0 + 6.0 * np.sin(np.pi * t) ** 2
    return pts, radius


def write_vtp(path, lines, mode="binary", compress=True):
    """Polylines (each a (points, radius) pair) as one PolyData, the way vmtkcenterlines
    writes them, with the cell array CenterlineIds that vmtkbranchextractor adds."""
    points, radii, cells, ids = vtk.vtkPoints(), [], vtk.vtkCellArray(), []
    for k, (p, r) in enumerate(lines):
        first = points.GetNumberOfPoints()
        for q in p:
            points.InsertNextPoint(*q)
        radii.extend(r)
        cells.InsertNextCell(len(p))
        for i in range(len(p)):
            cells.InsertCellPoint(first + i)
        ids.append(k)
    poly = vtk.vtkPolyData()
    poly.SetPoints(points)
    poly.SetLines(cells)
    arr = numpy_to_vtk(np.asarray(radii, dtype=np.float64), deep=True)
    arr.SetName("MaximumInscribedSphereRadius")
    poly.GetPointData().AddArray(arr)
    cid = numpy_to_vtk(np.asarray(ids, dtype=np.int32), deep=True)
    cid.SetName("CenterlineIds")
    poly.GetCellData().AddArray(cid)
    w = vtk.vtkXMLPolyDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(poly)
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary, "appended": w.SetDataModeToAppended}[mode]()
    if not compress:
        w.SetCompressorTypeToNone()
    assert w.Write() == 1
    return path


@pytest.mark.parametrize("mode, compress", [("ascii", False), ("binary", True), ("appended", True), ("appended", False)])
def test_lumen_passes_through_every_radius(tmp_path, mode, compress):
    pts, r = centerline()
    f = write_vtp(tmp_path / "c.vtp", [(pts, r)], mode, compress)
    case = run_ok(["vmtk", "--centerlines", f, "--radius-scale", "1.1", "--formats", "stl,obj,vtp"], tmp_path / "out")
    assert_valid_case(case)
    assert case.region_names == ["lumen"]
    v, t = case.obj("lumen")
    for i in range(1, len(pts) - 1):
        tangent = pts[i + 1] - pts[i - 1]
        # The section plane is normal to the spline's tangent, which the chord through the
        # neighbours approximates; cut exactly at the point and a hair off the ring.
        n = tangent / np.linalg.norm(tangent)
        got = section_area(v, t, pts[i] + 1e-7 * n, n)
        want = np.pi * (1.1 * r[i]) ** 2
        assert abs(got / want - 1) < 0.005, (i, got, want)


def test_wall_and_line_choice(tmp_path):
    pts, r = centerline()
    other = (pts[:10] + [0.0, 30.0, 0.0], np.full(10, 4.0))
    f = write_vtp(tmp_path / "two.vtp", [other, (pts, r)])
    case = run_ok(["vmtk", "--centerlines", f, "--line", "1", "--wall-thickness", "1.5", "--formats", "stl,obj,vtp"],
                  tmp_path / "out")
    assert_valid_case(case)
    assert case.region_names == ["lumen", "wall"]
    assert case.report["inputs"]["lines"] == 2 and case.report["inputs"]["centerline_points"] == len(pts)
    assert any("2 polylines" in w for w in case.report["warnings"])
    thick = {l["region"]: l for l in case.report["layers"]}["wall"]
    assert abs(thick["min_thickness"] - 1.5) < 1e-9 and abs(thick["max_thickness"] - 1.5) < 1e-9


def test_bad_inputs_exit_2_naming_the_field(tmp_path):
    pts, r = centerline()
    f = write_vtp(tmp_path / "c.vtp", [(pts, r)])
    for extra, field in [(["--radius-array", "Radius"], "radius_array"), (["--line", "3"], "line"),
                         (["--radius-scale", "-1"], "radius_scale")]:
        out = tmp_path / f"out_{field}"
        proc = run(["vmtk", "--centerlines", f, *extra, "--out", out])
        assert proc.returncode == 2 and field in proc.stderr and "panicked" not in proc.stderr, proc.stderr
        assert not out.exists()
    junk = tmp_path / "junk.vtp"
    junk.write_bytes(b"<VTKFile type='PolyData'><PolyData><Piece NumberOfPoints='99999999999'")
    proc = run(["vmtk", "--centerlines", junk, "--out", tmp_path / "o"])
    assert proc.returncode == 2 and "centerlines" in proc.stderr and "panicked" not in proc.stderr, proc.stderr
