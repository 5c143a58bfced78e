#!/usr/bin/env python3
"""Whole-run time of the default CLI runs, where writing the text formats dominates.

Times `aneumesh idealized` (the default case: four region surfaces in STL, OBJ, VTK, VTP) and
`aneumesh idealized --volume tet4 --formats msh,vtu,inp` (the default 1.3 M-tet volume mesh in
three text formats) with hyperfine when it is installed, else with a round-robin loop of this
script, and prints the medians of the wall-clock time and of the report's `encoding` stage
(every file's bytes, before the atomic write to disk), and of the CPU time (user + system)
the run took, which is what holds when the machine is shared. `--baseline BIN` runs an older binary
the same way, round robin with the new one, for a before/after comparison. The writers' own
speed in MB/s per core is `cargo bench -p aneumesh-io --bench write`.

Run:   cargo build --release -p aneumesh-cli && python3 scripts/bench-write.py [--runs N] [--baseline BIN]
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CASES = {
    "default (surfaces)": ["idealized"],
    "--volume tet4 --formats msh,vtu,inp": ["idealized", "--volume", "tet4", "--formats", "msh,vtu,inp"],
}


def run_once(binary: str, args: list[str], out: Path) -> tuple[float, float, float]:
    """Wall and CPU (user + system) seconds of one run, and the report's encoding milliseconds.
    The CPU time tells what a run costs when the machine is shared and the wall time waits."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run([binary, *args, "--out", str(out)], check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    report = json.loads((out / "report.json").read_text())
    return wall, cpu, report["timings_ms"]["encoding"]


def loop(binaries: dict[str, str], runs: int, tmp: Path) -> None:
    for case, args in CASES.items():
        samples: dict[str, list[tuple[float, float, float]]] = {label: [] for label in binaries}
        for _ in range(runs):
            for label, binary in binaries.items():
                samples[label].append(run_once(binary, args, tmp / "out"))
        for label, s in samples.items():
            wall, cpu, enc = (statistics.median(x[i] for x in s) for i in range(3))
            print(f"{case:<38} {label:<9} wall {wall * 1e3:7.0f} ms  cpu {cpu * 1e3:7.0f} ms  "
                  f"encoding {enc:7.1f} ms  ({runs} runs, medians)")


def hyperfine(binaries: dict[str, str], runs: int, tmp: Path) -> None:
    for case, args in CASES.items():
        commands = []
        for label, binary in binaries.items():
            out = tmp / f"out-{label}"
            commands += ["-n", f"{label}: {case}", " ".join([binary, *args, "--out", str(out)])]
        subprocess.run(["hyperfine", "-N", "--warmup", "1", "--runs", str(runs), *commands], check=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "aneumesh"))
    ap.add_argument("--baseline", help="an older aneumesh binary to compare with")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--no-hyperfine", action="store_true", help="only the round-robin loop")
    a = ap.parse_args()
    binaries = {"new": a.bin}
    if a.baseline:
        binaries = {"baseline": a.baseline, **binaries}
    with tempfile.TemporaryDirectory() as tmp:
        if shutil.which("hyperfine") and not a.no_hyperfine:
            hyperfine(binaries, a.runs, Path(tmp))
        loop(binaries, a.runs, Path(tmp))


if __name__ == "__main__":
    main()
