"""Shared helpers of the Python package's tests (tests/python): they run against the installed
package (`pip install ./crates/python` into .venv, as scripts/test.sh does) and compare it with
the CLI binary `$ANEUMESH_BIN` (default target/release/aneumesh), as tests/validate does."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent.parent
DATA = ROOT / "data"
PATIENT = {
    "centerline": DATA / "patient" / "centerline.txt",
    "wall_area": DATA / "patient" / "wall_area.txt",
    "lumen_area": DATA / "patient" / "lumen_area.txt",
}


def binary() -> Path:
    path = Path(os.environ.get("ANEUMESH_BIN", ROOT / "target" / "release" / "aneumesh"))
    assert path.is_file(), (
        f"aneumesh binary not found at {path}: build it with `cargo build --release -p aneumesh-cli` "
        "or point ANEUMESH_BIN at it"
    )
    return path


def run_cli(args, out: Path) -> subprocess.CompletedProcess:
    """Runs the binary with `args --out out` and asserts success."""
    cmd = [str(binary())] + [str(a) for a in args] + ["--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, f"{' '.join(cmd)} exited {proc.returncode}\n{proc.stderr}"
    return proc


def rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def report_without_timings(path: Path) -> dict:
    report = json.loads(path.read_text())
    assert "timings_ms" in report, f"{path}: no timings_ms"
    del report["timings_ms"]
    return report


def assert_same_files(a: Path, b: Path) -> None:
    """The two folders hold the same files with the same bytes, except report.json's
    timings_ms (the only part of a run that changes between runs)."""
    names_a = sorted(p.name for p in a.iterdir())
    names_b = sorted(p.name for p in b.iterdir())
    assert names_a == names_b, f"files differ: {names_a} vs {names_b}"
    for name in names_a:
        if name == "report.json":
            assert report_without_timings(a / name) == report_without_timings(b / name), "report.json differs"
        else:
            assert (a / name).read_bytes() == (b / name).read_bytes(), f"{name} differs"


def signed_volume(points: np.ndarray, tris: np.ndarray) -> float:
    """Divergence-theorem volume in f64 about the centroid (positive for outward normals),
    computed here independently of the package's Surface.volume()."""
    p = np.asarray(points, dtype=np.float64)
    p = p - p.mean(axis=0)
    t = np.asarray(tris, dtype=np.int64)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def tet_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    t = np.asarray(tets, dtype=np.int64)
    a, b, c, d = (points[t[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) / 6.0


@pytest.fixture(scope="session")
def default_model():
    """AneuPy's default idealized case, built once."""
    import aneumesh

    return aneumesh.idealized()
