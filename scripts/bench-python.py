#!/usr/bin/env python3
"""Times the Python package against the CLI binary on the same cases, side by side.

    .venv/bin/python scripts/bench-python.py                 # 9 repeats of each case
    .venv/bin/python scripts/bench-python.py --repeats 15 --bin target/release/aneumesh

Each case runs round robin, alternating which side goes first: the CLI (`aneumesh ARGS --out
DIR`, the whole process, wall clock) and Python (`aneumesh.idealized(**params).write(DIR)` in
this process, wall clock, the model's release included), into fresh folders on the same disk.
The medians of the repeats are printed with their ratio (Python / CLI; the target is at most
1.05), and the medians of the CPU time (user + system, all threads) of each side, which other
work on the machine disturbs less than the wall clock. The import of the package is timed once, apart. Both sides use the default thread count
(one per core). Needs the package installed (`.venv/bin/pip install ./crates/python`) and the
release binary (`cargo build --release -p aneumesh-cli`).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# (name, CLI arguments, the same request as Python keyword arguments)
CASES = [
    ("default idealized (surfaces, stl/obj/vtk/vtp)", ["idealized"], {}),
    ("idealized, tet4 volume (binary msh + vtu)", ["idealized", "--volume", "tet4", "--binary"],
     {"volume": "tet4", "binary": True}),
]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=9, help="runs of each side per case (default 9)")
    ap.add_argument("--bin", type=Path, default=Path(os.environ.get("ANEUMESH_BIN", ROOT / "target/release/aneumesh")),
                    help="the CLI binary (default $ANEUMESH_BIN or target/release/aneumesh)")
    args = ap.parse_args()
    if not args.bin.is_file():
        sys.exit(f"bench-python: no binary at {args.bin}: cargo build --release -p aneumesh-cli")

    t0 = time.perf_counter()
    import aneumesh
    t_import = time.perf_counter() - t0
    print(f"import aneumesh: {t_import * 1e3:.1f} ms (once per process, not counted below)")
    print(f"{args.repeats} repeats per case, round robin, medians of wall-clock time\n")

    scratch = Path(tempfile.mkdtemp(prefix="bench-python-", dir=ROOT / "target"))
    rows = []
    try:
        for k, (name, cli_args, params) in enumerate(CASES):
            # One warm-up of each side (page cache, allocator, the binary's first load).
            _cli_side(args.bin, cli_args, params, scratch / f"warm-cli-{k}")
            _py_side(args.bin, cli_args, params, scratch / f"warm-py-{k}")
            cli, py = [], []
            for i in range(args.repeats):
                # Alternate which side goes first, so that neither always inherits the other's
                # disk writeback or cache state.
                sides = [_cli_side, _py_side] if i % 2 == 0 else [_py_side, _cli_side]
                for side in sides:
                    out = scratch / f"{side.__name__}-{i}"
                    (cli if side is _cli_side else py).append(side(args.bin, cli_args, params, out))
                    shutil.rmtree(out)
            c, p = statistics.median(w for w, _ in cli), statistics.median(w for w, _ in py)
            cc, pc = statistics.median(u for _, u in cli), statistics.median(u for _, u in py)
            rows.append((name, c, p, cc, pc))
            print(f"{name}\n"
                  f"  CLI    {c:8.3f} s wall (min {min(w for w, _ in cli):.3f}, max {max(w for w, _ in cli):.3f}), "
                  f"{cc:.3f} s CPU\n"
                  f"  Python {p:8.3f} s wall (min {min(w for w, _ in py):.3f}, max {max(w for w, _ in py):.3f}), "
                  f"{pc:.3f} s CPU\n"
                  f"  Python / CLI = {p / c:.3f} wall ({'within' if p <= 1.05 * c else 'OUTSIDE'} the 5% target), "
                  f"{pc / cc:.3f} CPU\n")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    print("| case | CLI [s] | Python [s] | Python / CLI | CPU: CLI [s] | CPU: Python [s] | CPU ratio |")
    print("|---|---|---|---|---|---|---|")
    for name, c, p, cc, pc in rows:
        print(f"| {name} | {c:.3f} | {p:.3f} | {p / c:.3f} | {cc:.3f} | {pc:.3f} | {pc / cc:.3f} |")
    return 0


def _cli_side(binary: Path, cli_args: list, params: dict, out: Path) -> tuple:
    """(wall, CPU) seconds of one CLI process: its user + system time over all its threads."""
    t = time.perf_counter()
    proc = subprocess.Popen([str(binary), *cli_args, "--out", str(out)], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t
    err = proc.stderr.read().decode() if proc.stderr else ""
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        sys.exit(f"bench-python: {binary} {' '.join(cli_args)} exited {proc.returncode}: {err}")
    return wall, usage.ru_utime + usage.ru_stime


def _py_side(binary: Path, cli_args: list, params: dict, out: Path) -> tuple:
    """(wall, CPU) seconds of the call and the write, and the model's release, as a script
    would do them; CPU is this process's user + system time over all its threads."""
    import aneumesh

    r0 = resource.getrusage(resource.RUSAGE_SELF)
    t = time.perf_counter()
    aneumesh.idealized(**params).write(out)
    wall = time.perf_counter() - t
    r1 = resource.getrusage(resource.RUSAGE_SELF)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


if __name__ == "__main__":
    sys.exit(main())
