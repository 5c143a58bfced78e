#!/usr/bin/env python3
"""Writes the SimVascular sample: an aneurysm-like abdominal aorta as a path (.pth) and a
segmentation (.ctgr), written by tests/validate/svfiles.py as SimVascular 2022+ lays them out.

    data/simvascular/aorta.pth                      the path: 49 points, ~138 mm, gently curved
    data/simvascular/aorta.ctgr                     15 contours of 48 points, path_name "aorta"
    data/simvascular/project/Paths/aorta.pth        the same two files as a SimVascular
    data/simvascular/project/Segmentations/aorta.ctgr   project folder (aneumesh simvascular --project)

The path is p(t) = (10 sin(pi t), 6 t (1 - t) - 2 t, 135 t), t in [0, 1], sampled at 49 equal
steps of t; each path point carries the unit tangent p'(t) / |p'(t)| and a rotation vector
carried along by the double-reflection rotation-minimising frame (SimVascular's reference
direction), starting from the x axis made perpendicular to the first tangent. The contours sit
at path points 3, 6, ..., 45 (the path runs on 3 steps past each end contour): slightly
elliptic curves (axis ratio 0.9, the major axis turning by 40 degrees along) of equivalent
radius r(t) = 10 + 10 exp(-((t - 0.52) / 0.16)^2) mm, a sac bulging to ~20 mm, in the plane
normal to the tangent about the path point, listed counter-clockwise about the tangent from
the major axis; each contour's control points are its centre, its first point (SimVascular's
scaling point) and every 6th of its points. The vessel, first to last contour, is ~120 mm
long. Coordinates are rounded to multiples of 2^-9 mm (0.002 mm; binary fractions, so %.17g
prints them in a few digits and the files stay small); tangents and rotations are written
exact. Deterministic: no randomness, the same bytes every run.

Run from anywhere:   python3 scripts/make-simvascular-sample.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "validate"))
import svfiles  # noqa: E402

OUT = ROOT / "data" / "simvascular"
NAME = "aorta"
N_PATH = 49
CONTOUR_AT = list(range(3, N_PATH - 3, 3))      # 15 path points: 3, 6, ..., 45
N_CONTOUR = 48
Q = 2.0 ** -9                                     # coordinate grid [mm]


def q(a):
    return np.round(np.asarray(a) / Q) * Q


def path():
    t = np.linspace(0.0, 1.0, N_PATH)
    pos = np.column_stack([10 * np.sin(np.pi * t), 6 * t * (1 - t) - 2 * t, 135 * t])
    d = np.column_stack([10 * np.pi * np.cos(np.pi * t), 6 - 12 * t - 2, np.full_like(t, 135.0)])
    tan = d / np.linalg.norm(d, axis=1, keepdims=True)
    pos = q(pos)
    # Double-reflection rotation-minimising frame (Wang et al. 2008) along the points.
    rot = np.zeros_like(tan)
    r0 = np.array([1.0, 0.0, 0.0]) - tan[0, 0] * tan[0]
    rot[0] = r0 / np.linalg.norm(r0)
    for i in range(N_PATH - 1):
        v1 = pos[i + 1] - pos[i]
        c1 = v1 @ v1
        rl = rot[i] - (2 / c1) * (v1 @ rot[i]) * v1
        tl = tan[i] - (2 / c1) * (v1 @ tan[i]) * v1
        v2 = tan[i + 1] - tl
        c2 = v2 @ v2
        r = rl - (2 / c2) * (v2 @ rl) * v2 if c2 > 0 else rl
        r -= (r @ tan[i + 1]) * tan[i + 1]
        rot[i + 1] = r / np.linalg.norm(r)
    return t, pos, tan, rot


def contours(t, pos, tan, rot):
    out = []
    for cid, i in enumerate(CONTOUR_AT):
        radius = 10.0 + 10.0 * np.exp(-(((t[i] - 0.52) / 0.16) ** 2))
        ratio, axis = 0.9, np.radians(40.0) * t[i]
        ea, eb = radius / np.sqrt(ratio), radius * np.sqrt(ratio)
        a = axis + 2 * np.pi * np.arange(N_CONTOUR) / N_CONTOUR
        r = 1.0 / np.sqrt((np.cos(a - axis) / ea) ** 2 + (np.sin(a - axis) / eb) ** 2)
        side = np.cross(tan[i], rot[i])
        pts = q(pos[i] + (r * np.cos(a))[:, None] * rot[i] + (r * np.sin(a))[:, None] * side)
        # SimVascular's polygon layout: the centre, the scaling point, then the points the user
        # placed (here every 6th of the curve's); the contour points are the curve itself.
        control = np.vstack([pos[i], pts[0], pts[::6]])
        out.append({"id": cid, "path_point": {"id": i, "pos": pos[i], "tangent": tan[i], "rotation": rot[i]},
                    "points": pts, "control_points": control})
    return out


def main():
    t, pos, tan, rot = path()
    cs = contours(t, pos, tan, rot)
    control = pos[::6]                       # a spline's handful of control points
    for pth, ctgr in [(OUT / f"{NAME}.pth", OUT / f"{NAME}.ctgr"),
                      (OUT / "project" / "Paths" / f"{NAME}.pth",
                       OUT / "project" / "Segmentations" / f"{NAME}.ctgr")]:
        pth.parent.mkdir(parents=True, exist_ok=True)
        ctgr.parent.mkdir(parents=True, exist_ok=True)
        svfiles.write_pth(pth, pos, tan, rot, name=NAME, control_points=control)
        svfiles.write_ctgr(ctgr, NAME, cs)
        print(f"wrote {pth.relative_to(ROOT)} and {ctgr.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
