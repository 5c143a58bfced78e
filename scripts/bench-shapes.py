#!/usr/bin/env python3
"""Cost per element of the non-circular shapes against the circular straight case.

Every case is run several times through the release binary (round robin over the cases); the report's own stage timings
give the surface sampling time (per surface triangle) and the volume meshing time (per tet),
and the wall-clock time of the whole run (start-up, loft, sampling, meshing, encoding and
writing binary MSH) gives the end-to-end cost per tet. Medians are printed; ratios are against
the circular straight case ("circular"), which is what the shapes must not be slower than.

Run:   cargo build --release -p aneumesh && python3 scripts/bench-shapes.py [--repeats N] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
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
    "sections: ellipse/fourier": ["sections", "--config", DATA / "sections" / "ellipse.json"],
    "sections: contours": ["sections", "--config", DATA / "sections" / "contours.json"],
    "sections: arch (circular)": ["sections", "--config", DATA / "sections" / "arch.json"],
}
COMMON = ["--volume", "tet4", "--formats", "msh", "--binary", "--wall-layers", "1"]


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
    # Round robin over the cases, so that whatever else the machine does falls on all alike.
    runs = {name: [] for name in CASES}
    for _ in range(a.repeats):
        for name, args in CASES.items():
            runs[name].append(run_once(a.binary, args))
    results = {name: {k: statistics.median(r[k] for r in rs) for k in rs[0]} for name, rs in runs.items()}
    base = results["circular"]
    keys = ["sampling_ns_per_triangle", "meshing_ns_per_tet", "end_to_end_ns_per_tet"]
    print(f"{'case':28} {'triangles':>9} {'tets':>9}  {'sample ns/tri':>13} {'mesh ns/tet':>11} "
          f"{'total ns/tet':>12}  ratios to circular")
    for name, r in results.items():
        ratios = " ".join(f"{r[k] / base[k]:.2f}" for k in keys)
        print(f"{name:28} {int(r['triangles']):9d} {int(r['tets']):9d}  {r[keys[0]]:13.1f} "
              f"{r[keys[1]]:11.1f} {r[keys[2]]:12.1f}  {ratios}")
    if a.json:
        a.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
