"""`--volume-regions`: the volume formats hold only the selected regions. The real tools judge:
CalculiX solves a deck that *INCLUDEs a solid-only mesh.inp and gives material to the ELSETs
present (the whole file would leave the lumen without one: `no material was assigned to
element 1`), with the hoop stress of Lame's solution; Gmsh reads a solid-only MSH with only the
solid physical groups. Selecting every region writes the very bytes of a run without the flag.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np

from conftest import run, run_ok
from test_ccx import LENGTH, A, deck, hoop_errors, read_dat_stresses, read_mesh

CYLINDER = ["idealized", "--length", LENGTH, "--radius-nondilated", A, "--radius-dilated", A,
            "--x-shift", 0, "--regions", "wall", "--segments", 32, "--edge-length", 1.0]


def test_solid_only_inp_runs_in_ccx(tmp_path):
    ccx = shutil.which("ccx")
    assert ccx, "ccx (calculix-ccx) not on PATH; scripts/test.sh installs it"
    out = tmp_path / "solid"
    run_ok(CYLINDER + ["--volume", "tet10", "--formats", "inp", "--volume-regions", "solid"], out)
    nodes, elems, elsets, nsets, _ = read_mesh(out / "mesh.inp")
    assert "lumen" not in elsets and set(elsets) >= {"wall"}
    assert "lumen_inlet" not in nsets and "lumen_wall" in nsets
    # Without the lumen, the lumen wall is a boundary of the wall: its one *SURFACE.
    surfaces = [line for line in (out / "mesh.inp").read_text().splitlines() if line.upper().startswith("*SURFACE")]
    assert any("NAME=lumen_wall," in line.replace(" ", "") for line in surfaces), surfaces
    assert not any("lumen_wall_" in line for line in surfaces), surfaces
    job = deck(nodes, nsets, elsets).replace("lumen_wall_wall, P", "lumen_wall, P")
    (out / "job.inp").write_text(job)
    proc = subprocess.run([ccx, "-i", "job"], cwd=out, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and "*ERROR" not in proc.stdout, proc.stdout[-3000:]
    stresses = read_dat_stresses(out / "job.dat")
    assert set(stresses) == set(elsets["wall"])
    errors = hoop_errors(stresses, elems, nodes)
    print(f"solid-only tet10: {len(errors)} mid-length wall elements, hoop stress within "
          f"{100 * max(errors):.3f}% of Lame (mean {100 * np.mean(errors):.3f}%)")
    assert len(errors) > 50 and max(errors) < 0.03, f"hoop stress {100 * max(errors):.2f}% off Lame's"
    report = json.loads((out / "report.json").read_text())["volume_mesh"]
    assert report["written"]["regions"] == ["wall"]
    assert report["written"]["cells"] == len(elems) < report["cells"]


def test_solid_only_msh_in_gmsh(tmp_path, gmsh_api):
    out = tmp_path / "msh"
    run_ok(["idealized", "--edge-length", 3, "--wall-thickness-ilt", 2, "--volume", "tet4",
            "--formats", "msh", "--volume-regions", "solid"], out)
    gmsh_api.open(str(out / "mesh.msh"))
    names = {gmsh_api.model.getPhysicalName(3, t) for _, t in gmsh_api.model.getPhysicalGroups(3)}
    assert names == {"ilt", "intima", "media", "adventitia"}, names
    surfaces = {gmsh_api.model.getPhysicalName(2, t) for _, t in gmsh_api.model.getPhysicalGroups(2)}
    assert "lumen_wall" in surfaces and not any(s.startswith("lumen_") and s != "lumen_wall" for s in surfaces)
    tags, _, _ = gmsh_api.model.mesh.getNodes()
    report = json.loads((out / "report.json").read_text())["volume_mesh"]["written"]
    assert len(tags) == report["nodes"]
    gmsh_api.clear()


def test_all_regions_write_the_same_bytes(tmp_path):
    args = ["idealized", "--edge-length", 4, "--volume", "tet4", "--formats", "msh,inp,vtu,vtk"]
    a, b = tmp_path / "a", tmp_path / "b"
    run_ok(args, a)
    run_ok(args + ["--volume-regions", "lumen,intima,media,adventitia"], b)
    for f in sorted(p.name for p in a.iterdir()):
        if f != "report.json":
            assert (a / f).read_bytes() == (b / f).read_bytes(), f


def test_unknown_region_is_refused(tmp_path):
    out = tmp_path / "bad"
    proc = run(["idealized", "--edge-length", 4, "--volume", "tet4", "--volume-regions", "lumen,ilt",
                "--out", out])
    assert proc.returncode == 2
    assert 'volume_regions = lumen,ilt: "ilt" is not a region of this model' in proc.stderr, proc.stderr
    assert "lumen, intima, media, adventitia" in proc.stderr
    assert not out.exists()
