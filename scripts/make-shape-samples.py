#!/usr/bin/env python3
"""Regenerates the non-circular section samples in data/sections/ (standard library only).

ellipse.json   a straight 100 mm AAA whose sac sections are ellipses (up to 22 x 15 mm semi-
               axes, major axis 20 degrees from x), circular 10 mm necks, a Fourier-series
               section on the proximal shoulder, and a 1.5 mm wall given as a radial offset.
contours.json  a gently bent vessel described by closed polyline contours, as a segmentation
               exports them: irregular (a few harmonics of noise), 36 to 60 points each, some
               clockwise and each starting at a different point, with a 2 mm wall offset.
               The tool normalises orientation and start point, so the loft does not twist.
"""
import json
import math
import os

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "sections")


def write(name, cfg):
    with open(os.path.join(here, name), "w") as f:
        json.dump(cfg, f, indent=1)
        f.write("\n")


# --- ellipse.json
stations = []
for i, z in enumerate([0.0, 20.0, 32.0, 44.0, 50.0, 56.0, 68.0, 80.0, 100.0]):
    dil = math.sin(math.pi * (z - 20.0) / 60.0) ** 2 if 20.0 <= z <= 80.0 else 0.0
    if z == 32.0:
        lumen = {"fourier": {"r0": 10.0 + 9.0 * dil, "cos": [0.0, 1.6 * dil], "sin": [0.4 * dil, 0.0, 0.3 * dil]}}
    elif dil > 0.0:
        lumen = {"ellipse": [10.0 + 12.0 * dil, 10.0 + 5.0 * dil], "rotation": 20.0}
    else:
        lumen = 10.0
    stations.append({"name": f"e{i}", "origin": [0.0, 0.0, z], "radii": [lumen, {"offset": 1.5}]})
write("ellipse.json", {"frame": "tangent", "layers": ["lumen", "wall"], "stations": stations})

# --- contours.json
stations = []
zs = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0]
for i, z in enumerate(zs):
    x = 6.0 * math.sin(math.pi * z / 90.0)
    r = 10.0 + 7.0 * math.sin(math.pi * z / 90.0) ** 2
    m = 36 + 4 * i
    pts = []
    for k in range(m):
        t = 2.0 * math.pi * k / m
        rr = r * (1.0 + 0.06 * math.cos(2.0 * t + 0.7 * i) + 0.03 * math.sin(3.0 * t - i) + 0.015 * math.cos(5.0 * t))
        pts.append([round(rr * math.cos(t), 4), round(rr * math.sin(t), 4)])
    start = (7 * i) % m
    pts = pts[start:] + pts[:start]
    if i % 2 == 1:
        pts.reverse()
    stations.append({"name": f"c{i}", "origin": [round(x, 6), 0.0, z], "radii": [{"contour": pts}, {"offset": 2.0}]})
write("contours.json", {"frame": "tangent", "layers": ["lumen", "wall"], "stations": stations})
