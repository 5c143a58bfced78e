#!/usr/bin/env python3
"""Regenerates the synthetic patient sample in data/patient/ (standard library only).

A gently bent abdominal aorta, 120 mm long, with a sac of 22 mm outer radius at mid-length,
a 1.5 mm wall (pass --wall-thickness 1.5) and a thrombus at least 0.4 mm thick; and a
thinner thrombus (lumen_area_crescent.txt) that fits an eccentric crescent of 240 degrees.
Written in AneuPy's formats: `x,y,z` per line and `length, area` per line.
"""
import math
import os

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "patient")
os.makedirs(here, exist_ok=True)

with open(os.path.join(here, "centerline.txt"), "w") as f:
    for i in range(13):
        z = 10.0 * i
        x = 8.0 * math.sin(math.pi * z / 120.0)
        y = 2.0 * math.sin(2.0 * math.pi * z / 120.0)
        f.write(f"{x:.6f},{y:.6f},{z:.6f}\n")

def g(l, mu, sig):
    return math.exp(-((l - mu) / sig) ** 2)

with open(os.path.join(here, "wall_area.txt"), "w") as fw, open(os.path.join(here, "lumen_area.txt"), "w") as fl:
    # Lengths in the profile's own units (here 0..60, as if in half-millimetre steps): the tool
    # scales the column so its maximum equals the centerline length.
    for i in range(25):
        l = 2.5 * i
        r_out = 10.0 + 12.0 * g(l, 30.0, 9.0)
        r_lumen = r_out - 1.5 - 0.4 - 6.0 * g(l, 31.0, 7.0)
        fw.write(f"{l:.6f},{math.pi * r_out ** 2:.6f}\n")
        fl.write(f"{l:.6f},{math.pi * r_lumen ** 2:.6f}\n")

# A thinner thrombus for the eccentric (crescent) option: half the sac's thrombus area, which a
# crescent of 240 degrees can hold (--ilt-angle A --ilt-width 240 with --wall-thickness 1.5).
with open(os.path.join(here, "lumen_area_crescent.txt"), "w") as fl:
    for i in range(25):
        l = 2.5 * i
        r_out = 10.0 + 12.0 * g(l, 30.0, 9.0)
        r_lumen = r_out - 1.5 - 0.4 - 3.0 * g(l, 31.0, 7.0)
        fl.write(f"{l:.6f},{math.pi * r_lumen ** 2:.6f}\n")
