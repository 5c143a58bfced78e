#!/usr/bin/env python3
"""Cost per element of the non-circular shapes against the circular straight case.

Every case is run several times through the release binary (round robin over the cases); the report's own stage timings
give the surface sampling time (per surface triangle) and the volume meshing time (per tet),
and the wall-clock time of the whole run (start-up, loft, sampling, meshing, encoding and
writing binary MSH) gives the end-to-end cost per tet. Medians are printed; ratios are against
the circular straight case ("circular"), which is what the shapes must not be slower than; the
shaped sections samples are compared with their circular twins (same stations, circles of the
same areas), which share their size and curvature.

Run:   cargo build --release -p aneumesh-cli && python3 scripts/bench-shapes.py [--repeats N] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "data"
CASES = {
    "circular": ["idealized", "--wall-thickness-ilt", "3"],
    "sac ellipse 0.7": ["idealized", "--wall-thickness-ilt", "3", "--sac-ellipticity", "0.7",
                        "--sac-ellipse-angle", "30"],
    "eccentric ILT": ["idealized", "--wall-thickness-ilt", "3", "--ilt-angle", "180",
                      "--ilt-width", "200"],
    "ellipse + eccentric": ["idealized", "--wall-thickness-ilt", "3", "--sac-ellipticity", "0.7",
                            "--ilt-angle", "180", "--ilt-width", "200"],
    "sections: ellipse/fourier": ["sections", "--config", DATA / "sections" / "ellipse.json", "--segments", "152"],
    "sections: contours": ["sections", "--config", DATA / "sections" / "contours.json", "--segments", "128"],
    "sections: arch (circular)": ["sections", "--config", DATA / "sections" / "arch.json"],
}
COMMON = ["--volume", "tet4", "--formats", "msh", "--binary", "--wall-layers", "1"]
# Each shaped sections sample is also run as its circular twin (every shape replaced by the
# circle of the same area, the same stations, centerline and segment count), the per-element
# baseline that shares its size, its grid and its centerline's curvature.
TWINS = {"sections: ellipse/fourier": "sections: ellipse twin (circles)",
         "sections: contours": "sections: contours twin (circles)"}


def area(shape) -> float:
    if isinstance(shape, (int, float)):
        return math.pi * shape ** 2
    if "ellipse" in shape:
        a, b = shape["ellipse"]
        return math.pi * a * b
    if "fourier" in shape:
        f = shape["fourier"]
        return math.pi * (f["r0"] ** 2 + 0.5 * sum(c * c for c in f.get("cos", []) + f.get("sin", [])))
    if "contour" in shape:
        p = shape["contour"]
        return 0.5 * abs(sum(p[i][0] * p[(i + 1) % len(p)][1] - p[(i + 1) % len(p)][0] * p[i][1]
                             for i in range(len(p))))
    raise ValueError(shape)


def circular_twin(config: Path, tmp: Path) -> Path:
    cfg = json.loads(config.read_text())
    for st in cfg["stations"]:
        radii = []
        for shape in st["radii"]:
            if isinstance(shape, dict) and "offset" in shape:
                radii.append(radii[-1] + shape["offset"])
            else:
                radii.append(math.sqrt(area(shape) / math.pi))
        st["radii"] = radii
    out = tmp / f"twin-{config.name}"
    out.write_text(json.dumps(cfg))
    return out


def run_once(binary: Path, args: list) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench-shapes-") as tmp:
        out = Path(tmp) / "out"
        t0 = time.perf_counter()
        subprocess.run([str(binary)] + [str(a) for a in args] + COMMON + ["--out", str(out)],
                       check=True, capture_output=True)
        wall = time.perf_counter() - t0
        r = json.loads((out / "report.json").read_text())
    t = r["timings_ms"]
    tris = sum(x["triangles"] for x in r["regions"])
    cells = r["volume_mesh"]["cells"]
    return {
        "triangles": tris,
        "tets": cells,
        "sampling_ns_per_triangle": 1e6 * t["sampling_and_regions"] / tris,
        "meshing_ns_per_tet": 1e6 * t["volume_mesh"] / cells,
        "end_to_end_ns_per_tet": 1e9 * wall / cells,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--binary", type=Path, default=ROOT / "target" / "release" / "aneumesh")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench-shapes-twins-"))
    cases = dict(CASES)
    for shaped, twin in TWINS.items():
        # The same segment count as the shaped run: per element means on the same grid.
        cases[twin] = ["sections", "--config", circular_twin(Path(CASES[shaped][2]), tmp)] + CASES[shaped][3:]
    # Round robin over the cases, so that whatever else the machine does falls on all alike.
    runs = {name: [] for name in cases}
    for _ in range(a.repeats):
        for name, args in cases.items():
            runs[name].append(run_once(a.binary, args))
    results = {name: {k: statistics.median(r[k] for r in rs) for k in rs[0]} for name, rs in runs.items()}
    base = results["circular"]
    keys = ["sampling_ns_per_triangle", "meshing_ns_per_tet", "end_to_end_ns_per_tet"]
    print(f"{'case':28} {'triangles':>9} {'tets':>9}  {'sample ns/tri':>13} {'mesh ns/tet':>11} "
          f"{'total ns/tet':>12}  ratios to circular")
    baseline = {name: results[name] for name in results}
    for shaped, twin in TWINS.items():
        baseline[shaped] = results[twin]
    for name, r in results.items():
        b = base if name not in TWINS else baseline[name]
        ratios = " ".join(f"{r[k] / b[k]:.2f}" for k in keys)
        if name in TWINS:
            ratios += "  (to its circular twin)"
        print(f"{name:28} {int(r['triangles']):9d} {int(r['tets']):9d}  {r[keys[0]]:13.1f} "
              f"{r[keys[1]]:11.1f} {r[keys[2]]:12.1f}  {ratios}")
    if a.json:
        a.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
