#!/usr/bin/env python3
"""Benchmark: aneumesh's boolean against manifold3d on the same inputs, same machine.

    .venv/bin/python scripts/bench-csg.py [--bin target/release/aneumesh] [--n 256] [--m 256] [--repeat 3]

Cases (issue 4): the difference of two nested n x m tubes with shared coplanar caps (radii 10 and
7 mm, 30 mm long), and the union of two crossing n x m tubes (radii 5 and 4 mm, 40 mm long, at
90 degrees). Inputs are written once as ASCII STL with 17 significant digits and read by both
tools, so both see the same f64 coordinates.

What is timed: for aneumesh, the boolean call itself as its --report gives it (input validation
and topology included; reading and writing files excluded); for manifold3d, the boolean from
two Manifold objects to its evaluated result (Manifold construction from the meshes, which also
validates them, is shown separately). Both run on all cores. The table gives the first run and
the best of --repeat runs; the ratio is ours / manifold3d's boolean.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import manifold3d
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "validate"))
from test_csg import moved, read_ascii_stl, rot_x, tube, write_stl  # noqa: E402


def manifold_of(mesh):
    v, t = mesh
    return manifold3d.Manifold(manifold3d.Mesh64(vert_properties=np.ascontiguousarray(v, dtype=np.float64),
                                                 tri_verts=np.ascontiguousarray(t, dtype=np.uint64)))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "aneumesh"))
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--m", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n, m = args.n, args.m
    cases = [
        ("nested difference", tube(n, m, 10.0, 0.0, 30.0), tube(n, m, 7.0, 0.0, 30.0), "difference"),
        ("crossing union", tube(n, m, 5.0, -20.0, 20.0),
         moved(tube(n, m, 4.0, -20.0, 20.0), rot_x(90), (0.5, 0.0, 0.0)), "union"),
    ]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, a, b, op in cases:
            write_stl(tmp / "a.stl", a)
            write_stl(tmp / "b.stl", b)
            # manifold3d reads the same coordinates back from the files.
            fa, fb = read_ascii_stl(tmp / "a.stl"), read_ascii_stl(tmp / "b.stl")
            ours, vol_ours = [], None
            for _ in range(args.repeat):
                proc = subprocess.run([args.bin, "boolean", tmp / "a.stl", tmp / "b.stl", "--op", op,
                                       "-o", tmp / "out.stl", "--report", tmp / "r.json"],
                                      capture_output=True, text=True)
                if proc.returncode != 0:
                    print(f"{name}: aneumesh failed: {proc.stderr}", file=sys.stderr)
                    return 1
                rep = json.loads((tmp / "r.json").read_text())
                ours.append(rep["time_s"]["boolean"])
                vol_ours, tri_ours = rep["output"]["volume"], rep["output"]["triangles"]
            theirs, construct = [], []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                ma, mb = manifold_of(fa), manifold_of(fb)
                ma.num_tri(), mb.num_tri()
                t1 = time.perf_counter()
                r = ma - mb if op == "difference" else ma + mb
                tri_theirs = r.num_tri()
                t2 = time.perf_counter()
                construct.append(t1 - t0)
                theirs.append(t2 - t1)
                vol_theirs = r.volume()
            rows.append((name, len(a[1]) + len(b[1]), ours, theirs, construct, vol_ours, vol_theirs,
                         tri_ours, tri_theirs))
    print(f"aneumesh boolean vs manifold3d {manifold3d.__version__ if hasattr(manifold3d, '__version__') else ''}"
          f" ({n} x {m} tubes), seconds")
    print(f"{'case':<20}{'input tris':>11}{'ours 1st':>10}{'ours best':>10}{'mf 1st':>9}{'mf best':>9}"
          f"{'mf build':>9}{'ratio 1st':>10}{'ratio best':>11}{'rel vol diff':>13}")
    for name, ntri, ours, theirs, construct, vo, vt, to, tt in rows:
        print(f"{name:<20}{ntri:>11}{ours[0]:>10.3f}{min(ours):>10.3f}{theirs[0]:>9.3f}{min(theirs):>9.3f}"
              f"{min(construct):>9.3f}{ours[0] / theirs[0]:>10.2f}{min(ours) / min(theirs):>11.2f}"
              f"{abs(vo - vt) / vt:>13.1e}")
        print(f"{'':<20}output triangles: ours {to}, manifold3d {tt}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
