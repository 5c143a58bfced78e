#!/usr/bin/env python3
"""The cost of importing SimVascular files: `aneumesh simvascular --path P --segmentations S`
against `aneumesh sections --config X.json` with the same stations, where X.json is the
equivalent sections file (the path points as its "centerline", cut to run from the first
contour's path point to the last; per contour a station at its path point, its plane's normal
the path point's tangent, the contour's points as a "contour3d"). Both build the same lumen;
the difference is the reading and placing of the SimVascular input.

Cases: the sample data/simvascular/aorta.{pth,ctgr} (15 contours of 48 points) and a larger
vessel generated here deterministically with tests/validate/svfiles.py (a gently bent path of
401 points, 100 contours of 128 points). Each command runs --repeats times (round robin, each
into a fresh temporary folder, STL only); the median wall-clock time of each is printed side
by side, and the median of the report's own "inputs_and_loft" stage (reading the input and
building the loft, where the two modes differ; the sampling and writing after it are the
same work), which a busy machine disturbs less. Not part of the test suite.

Run:   cargo build --release -p aneumesh-cli && python3 scripts/bench-import.py [--bin PATH] [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "validate"))
import svfiles  # noqa: E402

SAMPLE = ROOT / "data" / "simvascular"
FLAGS = ["--formats", "stl"]


def xyz(e) -> list[float]:
    return [float(e.get(k)) for k in ("x", "y", "z")]


def root(file: Path, tag: str):
    """The <tag> root of a SimVascular file, which has two top-level elements (<format/> and
    the root proper), so is parsed wrapped."""
    text = file.read_text(encoding="utf-8")
    if text.startswith("<?xml"):
        text = text[text.index("?>") + 2:]
    el = ET.fromstring(f"<file>{text}</file>").find(tag)
    if el is None:
        sys.exit(f"{file}: no <{tag}> element")
    return el


def sections_file(pth: Path, ctgr: Path, out: Path) -> tuple[int, int]:
    """Writes the sections file equivalent to the path and segmentation (first timestep);
    returns (contours, contour points)."""
    path = root(pth, "path").find("timestep")
    order = [int(p.get("id")) for p in path.iter("path_point")]
    pos = {int(p.get("id")): xyz(p.find("pos")) for p in path.iter("path_point")}
    stations, npts = [], 0
    group = root(ctgr, "contourgroup").find("timestep")
    contours = group.findall("contour")
    for c in contours:
        pp = c.find("path_point")
        pts = [xyz(p) for p in c.find("contour_points").iter("point")]
        npts += len(pts)
        stations.append({"name": f"contour{c.get('id')}", "origin": xyz(pp.find("pos")),
                         "normal": xyz(pp.find("tangent")), "radii": [{"contour3d": pts}],
                         "_at": order.index(int(pp.get("id")))})
    stations.sort(key=lambda s: s["_at"])
    first, last = stations[0]["_at"], stations[-1]["_at"]
    centerline = [pos[i] for i in order[first:last + 1]]
    for s in stations:
        del s["_at"]
    out.write_text(json.dumps({"centerline": centerline, "stations": stations}))
    return len(contours), npts


def generated(folder: Path, n_contours=100, n_points=128) -> tuple[Path, Path]:
    """A 200 mm vessel on a gently bent path of 401 points (a parallel-transported frame), 100
    contours of 128 points, every 4th path point from the 2nd, radius 9 mm with a 16 mm sac,
    slightly elliptic."""
    m = 4 * (n_contours - 1) + 5
    t = np.linspace(0.0, 1.0, m)
    pos = np.column_stack([15 * np.sin(np.pi * t), 5 * np.sin(2 * np.pi * t), 200 * t])
    d = np.column_stack([15 * np.pi * np.cos(np.pi * t), 10 * np.pi * np.cos(2 * np.pi * t), np.full(m, 200.0)])
    tan = d / np.linalg.norm(d, axis=1, keepdims=True)
    rot = np.zeros_like(tan)
    r = np.array([1.0, 0.0, 0.0]) - tan[0, 0] * tan[0]
    rot[0] = r / np.linalg.norm(r)
    for i in range(1, m):   # projection transport (rotation-minimising to first order)
        r = rot[i - 1] - (rot[i - 1] @ tan[i]) * tan[i]
        rot[i] = r / np.linalg.norm(r)
    contours = []
    for cid, i in enumerate(range(2, 2 + 4 * n_contours, 4)):
        radius = 9.0 + 7.0 * np.exp(-(((t[i] - 0.5) / 0.15) ** 2))
        a = 2 * np.pi * np.arange(n_points) / n_points
        ea, eb = radius / np.sqrt(0.9), radius * np.sqrt(0.9)
        rr = 1.0 / np.sqrt((np.cos(a) / ea) ** 2 + (np.sin(a) / eb) ** 2)
        side = np.cross(tan[i], rot[i])
        pts = pos[i] + (rr * np.cos(a))[:, None] * rot[i] + (rr * np.sin(a))[:, None] * side
        contours.append({"id": cid, "path_point": {"id": i, "pos": pos[i], "tangent": tan[i], "rotation": rot[i]},
                         "points": pts})
    pth, ctgr = folder / "big.pth", folder / "big.ctgr"
    svfiles.write_pth(pth, pos, tan, rot, name="big")
    svfiles.write_ctgr(ctgr, "big", contours)
    return pth, ctgr


def run_once(binary: Path, args: list, tmp: Path) -> tuple[float, float]:
    """(wall-clock seconds, the report's inputs_and_loft stage in seconds) of one run."""
    with tempfile.TemporaryDirectory(prefix="out-", dir=tmp) as out:
        cmd = [str(binary), *map(str, args), *FLAGS, "--out", out]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
        dt = time.perf_counter() - t0
        if proc.returncode != 0:
            sys.exit(f"{' '.join(cmd)} exited {proc.returncode}:\n{proc.stderr}")
        stage = json.loads((Path(out) / "report.json").read_text())["timings_ms"]["inputs_and_loft"] / 1e3
    return dt, stage


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", type=Path, default=ROOT / "target" / "release" / "aneumesh")
    ap.add_argument("--repeats", type=int, default=7)
    a = ap.parse_args()
    if not a.bin.is_file():
        sys.exit(f"no binary at {a.bin}: cargo build --release -p aneumesh-cli, or give --bin")
    with tempfile.TemporaryDirectory(prefix="bench-import-") as tmpdir:
        tmp = Path(tmpdir)
        cases = [("sample aorta", SAMPLE / "aorta.pth", SAMPLE / "aorta.ctgr"),
                 ("generated", *generated(tmp))]
        rows = []
        for label, pth, ctgr in cases:
            cfg = tmp / f"{pth.stem}-sections.json"
            nc, npts = sections_file(pth, ctgr, cfg)
            cmds = {"simvascular": ["simvascular", "--path", pth, "--segmentations", ctgr],
                    "sections": ["sections", "--config", cfg]}
            times = {k: [] for k in cmds}
            for _ in range(a.repeats):
                for k, args in cmds.items():
                    times[k].append(run_once(a.bin, args, tmp))
            med = {k: [statistics.median(x[j] for x in v) for j in (0, 1)] for k, v in times.items()}
            rows.append((f"{label} ({nc} contours, {npts} points)", med["simvascular"], med["sections"]))
    w = max(len(r[0]) for r in rows)
    print(f"medians of {a.repeats} runs each ({' '.join(FLAGS)}), {a.bin}")
    print(f"{'':<{w}}  {'wall time [s]':^30}  {'inputs_and_loft stage [s]':^30}")
    print(f"{'case':<{w}}  {'simvascular':>11}  {'sections':>9}  {'ratio':>6}  {'simvascular':>11}  {'sections':>9}  {'ratio':>6}")
    for label, sv, se in rows:
        print(f"{label:<{w}}  {sv[0]:>11.3f}  {se[0]:>9.3f}  {sv[0] / se[0]:>6.2f}"
              f"  {sv[1]:>11.3f}  {se[1]:>9.3f}  {sv[1] / se[1]:>6.2f}")


if __name__ == "__main__":
    main()
