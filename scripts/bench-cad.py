"""How much writing STEP (and IGES) adds to the default idealized case: the report's `encoding`
phase with --formats stl against stl,step and stl,step,iges, the minimum over repeated runs of the
binary (ANEUMESH_BIN, default target/release/aneumesh), one thread.

    .venv/bin/python scripts/bench-cad.py [runs]
"""

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = os.environ.get("ANEUMESH_BIN", str(ROOT / "target" / "release" / "aneumesh"))


def encoding_ms(formats: str, runs: int) -> float:
    best = float("inf")
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "out"
            subprocess.run([BIN, "idealized", "--formats", formats, "--threads", "1", "--out", str(out)],
                           check=True, capture_output=True)
            best = min(best, json.loads((out / "report.json").read_text())["timings_ms"]["encoding"])
    return best


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    base = encoding_ms("stl", runs)
    for formats in ("stl,step", "stl,step,iges"):
        t = encoding_ms(formats, runs)
        print(f"{formats:>14}: encoding {t:.1f} ms, {t - base:+.1f} ms over stl alone ({base:.1f} ms)")


if __name__ == "__main__":
    main()
