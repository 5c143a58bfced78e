"""CalculiX (`ccx`) solves a deck that only *INCLUDEs mesh.inp and names its sets: a straight
thick-walled cylinder under internal pressure, whose hoop stress is Lame's,

    sigma_theta(r) = p a^2 / (b^2 - a^2) (1 + b^2 / r^2).

The wall carries the load (`*DSLOAD` on the wall side of the interface, `lumen_wall_wall`);
the lumen, which the INP holds too, gets a material a million times softer. The ends are
fixed axially through the face tags' node sets (plane strain, so Lame's solution is exact),
and two nodes per end stop the rigid-body motions in the section plane.

scripts/test.sh installs calculix-ccx when `ccx` is missing; nothing is skipped here.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import run_ok

A, T, LENGTH, P = 5.0, 3.0, 20.0, 0.1  # lumen radius, wall thickness (3 layers of 1 mm) [mm], MPa
B = A + T


def lame_hoop(r):
    return P * A**2 / (B**2 - A**2) * (1.0 + B**2 / r**2)


def read_mesh(path: Path):
    """Nodes {id: xyz}, elements {id: (type, nodes)}, ELSETs and NSETs {name: [ids]}, and the
    raw text of every *NODE real."""
    nodes, elems, elsets, nsets, reals = {}, {}, {}, {}, []
    section = etype = current = None
    for line in path.read_text().splitlines():
        if line.startswith("*"):
            head = [t.strip() for t in line.split(",")]
            section = head[0].upper()
            opts = {k.strip().upper(): v.strip() for k, _, v in (t.partition("=") for t in head[1:])}
            if section == "*ELEMENT":
                etype = opts["TYPE"]
            elif section == "*ELSET":
                current = elsets.setdefault(opts["ELSET"], [])
            elif section == "*NSET":
                current = nsets.setdefault(opts["NSET"], [])
            continue
        vals = [t.strip() for t in line.split(",")]
        if section == "*NODE":
            reals += vals[1:]
            nodes[int(vals[0])] = np.array([float(v) for v in vals[1:4]])
        elif section == "*ELEMENT":
            elems[int(vals[0])] = (etype, [int(v) for v in vals[1:]])
        elif section in ("*ELSET", "*NSET"):
            current += [int(v) for v in vals]
    return nodes, elems, elsets, nsets, reals


CORNERS = {"C3D4": 4, "C3D10": 4, "C3D8": 8, "C3D8I": 8, "C3D8R": 8, "C3D6": 6}


def deck(nodes, nsets, elsets) -> str:
    lines = ["*INCLUDE, INPUT=mesh.inp"]
    # In-plane rigid-body motions: at each end the node on +x (y fixed) and on +y (x fixed).
    for end in ("wall_inlet", "wall_outlet"):
        ids = nsets[end]
        on_x = max(ids, key=lambda i: nodes[i][0] - abs(nodes[i][1]))
        on_y = max(ids, key=lambda i: nodes[i][1] - abs(nodes[i][0]))
        lines += [f"*NSET, NSET=pin_y_{end}", str(on_x), f"*NSET, NSET=pin_x_{end}", str(on_y)]
    lines += ["*MATERIAL, NAME=tissue", "*ELASTIC", "1.0, 0.45",
              "*SOLID SECTION, ELSET=wall, MATERIAL=tissue"]
    if "lumen" in elsets:
        lines += ["*MATERIAL, NAME=soft", "*ELASTIC", "1e-6, 0.3",
                  "*SOLID SECTION, ELSET=lumen, MATERIAL=soft"]
    lines.append("*BOUNDARY")
    for s in nsets:
        if s.endswith("_inlet") or s.endswith("_outlet"):
            lines.append(f"{s}, 3, 3, 0.")
    for end in ("wall_inlet", "wall_outlet"):
        lines += [f"pin_y_{end}, 2, 2, 0.", f"pin_x_{end}, 1, 1, 0."]
    lines += ["*STEP", "*STATIC", "*DSLOAD", f"lumen_wall_wall, P, {P}",
              "*EL PRINT, ELSET=wall", "S", "*END STEP"]
    return "\n".join(lines) + "\n"


def hoop_errors(stresses, elems, nodes) -> list:
    """Relative errors of each mid-length element's mean hoop stress against Lame's (elements
    within 3 mm of the middle, away from the constrained ends)."""
    errors = []
    for e, s in stresses.items():
        etype, conn = elems[e]
        c = np.mean([nodes[i] for i in conn[:CORNERS[etype]]], axis=0)
        if abs(c[2] - LENGTH / 2) > 3.0:
            continue
        sxx, syy, _, sxy, _, _ = np.mean(s, axis=0)
        r = float(np.hypot(c[0], c[1]))
        ct, st = c[0] / r, c[1] / r
        hoop = sxx * st * st + syy * ct * ct - 2.0 * sxy * st * ct
        errors.append(abs(hoop / lame_hoop(r) - 1.0))
    return errors


def read_dat_stresses(path: Path) -> dict:
    """{element: [6 stress components per integration point]} from *EL PRINT S."""
    out: dict = {}
    on = False
    for line in path.read_text().splitlines():
        if line.strip().startswith("stresses"):
            on = True
            continue
        v = line.split()
        if on and len(v) == 8:
            out.setdefault(int(v[0]), []).append([float(x) for x in v[2:]])
    return out


@pytest.mark.parametrize("volume", ["tet10", "hex8"])
def test_ccx_hoop_stress_is_lame(tmp_path, volume):
    ccx = shutil.which("ccx")
    assert ccx, "ccx (calculix-ccx) not on PATH; scripts/test.sh installs it"
    out = tmp_path / volume
    run_ok(["idealized", "--length", LENGTH, "--radius-nondilated", A, "--radius-dilated", A,
            "--x-shift", 0, "--regions", "wall", "--volume", volume, "--formats", "inp",
            "--segments", 32, "--edge-length", 1.0], out)
    nodes, elems, elsets, nsets, reals = read_mesh(out / "mesh.inp")
    assert all(len(x) <= 20 for x in reals), max(reals, key=len)
    for s in ("wall_inlet", "wall_outlet", "lumen_wall"):
        assert nsets.get(s), f"no *NSET {s}"
    (out / "job.inp").write_text(deck(nodes, nsets, elsets))
    proc = subprocess.run([ccx, "-i", "job"], cwd=out, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and "*ERROR" not in proc.stdout, proc.stdout[-3000:]
    stresses = read_dat_stresses(out / "job.dat")
    assert set(stresses) == set(elsets["wall"]), "stresses of every wall element"
    errors = hoop_errors(stresses, elems, nodes)
    assert len(errors) > 50
    worst = max(errors)
    print(f"{volume}: {len(errors)} mid-length wall elements, hoop stress within "
          f"{100 * worst:.3f}% of Lame (mean {100 * np.mean(errors):.3f}%)")
    assert worst < 0.03, f"hoop stress {100 * worst:.2f}% off Lame's"
