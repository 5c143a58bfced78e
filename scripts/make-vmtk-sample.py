"""Writes data/vmtk/centerlines.vtp, the VMTK sample: an aneurysmal aorta's centerline as
vmtkcenterlines writes it (VTK XML PolyData, one polyline, the point array
MaximumInscribedSphereRadius in mm), by VTK's own writer with its default settings (appended,
raw, zlib). Deterministic: run from the repository root with the venv's Python,
    .venv/bin/python scripts/make-vmtk-sample.py
"""
import math
from pathlib import Path

import vtk

N = 61  # points, about 2 mm apart along 120 mm
points = vtk.vtkPoints()
points.SetDataTypeToDouble()
radius = vtk.vtkDoubleArray()
radius.SetName("MaximumInscribedSphereRadius")
line = vtk.vtkPolyLine()
line.GetPointIds().SetNumberOfIds(N)
for i in range(N):
    t = i / (N - 1)
    z = 120.0 * t
    # A gentle bend towards +x and back, as an aorta leans in the sagittal plane.
    x = 6.0 * math.sin(math.pi * t)
    points.InsertNextPoint(x, 0.0, z)
    # Necks of 10 mm, a sac peaking at 20 mm between z = 30 and 90 (smooth, cos^2 bump).
    bump = math.cos(math.pi * (z - 60.0) / 60.0) ** 2 if 30.0 <= z <= 90.0 else 0.0
    radius.InsertNextValue(10.0 + 10.0 * bump)
    line.GetPointIds().SetId(i, i)
lines = vtk.vtkCellArray()
lines.InsertNextCell(line)
poly = vtk.vtkPolyData()
poly.SetPoints(points)
poly.SetLines(lines)
poly.GetPointData().AddArray(radius)
out = Path(__file__).resolve().parent.parent / "data" / "vmtk" / "centerlines.vtp"
out.parent.mkdir(parents=True, exist_ok=True)
w = vtk.vtkXMLPolyDataWriter()
w.SetFileName(str(out))
w.SetInputData(poly)
w.Write()
