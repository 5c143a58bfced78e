"""Limits of `aneumesh boolean` / `cut` and of sections expressions (issue 14, items 2, 5, 6):
self-intersecting inputs are refused, paths are checked before anything is written, an empty
result is a valid STL that reads back, deep expressions exit 2, overlapping regions are refused,
and a union of many solids costs near-linear time.
"""

from __future__ import annotations

import json
import time

import numpy as np

from conftest import run
from test_csg import box, read_ascii_stl, write_stl

from conftest import signed_volume


def two_boxes():
    """One STL holding two overlapping unit boxes: a self-intersecting surface."""
    b1, b2 = box([0, 0, 0], [1, 1, 1]), box([0.5, 0.5, 0.5], [1.5, 1.5, 1.5])
    return np.vstack([b1[0], b2[0]]), np.vstack([b1[1], b2[1] + 8])


def test_self_intersecting_inputs_exit_2_naming_input_and_triangles(tmp_path):
    write_stl(tmp_path / "two.stl", two_boxes())
    write_stl(tmp_path / "c.stl", box([2, 0, 0], [3, 1, 1]))
    out = tmp_path / "u.stl"
    for args, label in [(["two.stl", "c.stl"], "two.stl (A)"), (["c.stl", "two.stl"], "two.stl (B)")]:
        proc = run(["boolean", *[tmp_path / a for a in args], "--op", "union", "-o", out])
        assert proc.returncode == 2, proc.stderr
        assert label in proc.stderr and "intersects itself" in proc.stderr and "triangles" in proc.stderr
        assert not out.exists()
    proc = run(["cut", tmp_path / "two.stl", "--origin", "0,0,0.7", "--normal", "0,0,1", "-o", out])
    assert proc.returncode == 2 and "two.stl (INPUT)" in proc.stderr and "intersects itself" in proc.stderr
    assert "input B" not in proc.stderr and not out.exists()


def test_self_intersection_the_result_cannot_see_is_accepted(tmp_path):
    # The crossing is in the second box, entirely outside the other operand's box: the
    # intersection drops it, so the result is exact (0.2 x 1 x 1).
    write_stl(tmp_path / "two.stl", two_boxes())
    write_stl(tmp_path / "far.stl", box([-1, 0, 0], [0.2, 1, 1]))
    proc = run(["boolean", tmp_path / "two.stl", tmp_path / "far.stl", "--op", "intersection",
                "-o", tmp_path / "i.stl", "--report", tmp_path / "r.json"])
    assert proc.returncode == 0, proc.stderr
    assert abs(json.loads((tmp_path / "r.json").read_text())["output"]["volume"] - 0.2) < 1e-12


def test_bad_report_path_writes_no_stl(tmp_path):
    write_stl(tmp_path / "a.stl", box([0, 0, 0], [1, 1, 1]))
    write_stl(tmp_path / "b.stl", box([0.5, 0, 0], [2, 1, 1]))
    (tmp_path / "afile").write_text("x")
    out = tmp_path / "u.stl"
    proc = run(["boolean", tmp_path / "a.stl", tmp_path / "b.stl", "--op", "union", "-o", out,
                "--report", tmp_path / "afile" / "r.json"])
    assert proc.returncode == 3 and "report" in proc.stderr and not out.exists(), proc.stderr
    proc = run(["boolean", tmp_path / "a.stl", tmp_path / "b.stl", "--op", "union", "-o", out, "--report", out])
    assert proc.returncode == 2 and not out.exists(), proc.stderr
    proc = run(["cut", tmp_path / "a.stl", "--origin", "0,0,0.5", "--normal", "0,0,1", "-o", tmp_path / "afile" / "c.stl"])
    assert proc.returncode == 3 and "out" in proc.stderr, proc.stderr


def test_empty_results_are_valid_stl_that_read_back(tmp_path):
    write_stl(tmp_path / "a.stl", box([0, 0, 0], [1, 1, 1]))
    write_stl(tmp_path / "b.stl", box([5, 0, 0], [6, 1, 1]))
    for binary in (False, True):
        e = tmp_path / f"e{binary}.stl"
        proc = run(["boolean", tmp_path / "a.stl", tmp_path / "b.stl", "--op", "intersection", "-o", e]
                   + (["--binary"] if binary else []))
        assert proc.returncode == 0, proc.stderr
        data = e.read_bytes()
        if binary:
            assert len(data) == 84 and data[80:84] == b"\0\0\0\0"
        else:
            assert data == b"solid empty_no_facets\nendsolid empty_no_facets\n"
        # aneumesh reads it back as the empty solid: the union with it is the other solid.
        proc = run(["boolean", e, tmp_path / "a.stl", "--op", "union", "-o", tmp_path / "back.stl",
                    "--report", tmp_path / "r.json"])
        assert proc.returncode == 0, proc.stderr
        assert abs(json.loads((tmp_path / "r.json").read_text())["output"]["volume"] - 1.0) < 1e-12


def test_coordinates_out_of_range_are_refused_not_a_panic(tmp_path):
    write_stl(tmp_path / "tiny.stl", box([0, 0, 0], [1e-50] * 3))
    write_stl(tmp_path / "huge.stl", box([0, 0, 0], [1e150] * 3))
    for f in ("tiny.stl", "huge.stl"):
        proc = run(["cut", tmp_path / f, "--origin", "0,0,0", "--normal", "0,0,1", "-o", tmp_path / "c.stl"])
        assert proc.returncode == 2, proc.stderr
        assert not proc.stderr.startswith("error: :") and "input B" not in proc.stderr, proc.stderr


def sections(tmp_path, solids, regions, extra=()):
    cfg = tmp_path / "s.json"
    cfg.write_text(json.dumps({"frame": "tangent", "interpolation": "pchip", "solids": solids, "regions": regions}))
    return run(["sections", "--config", cfg, "--out", tmp_path / "out", *extra])


def tube(x, y, r=1.0, z=4.0):
    return [{"origin": [x, y, 0], "radii": [r]}, {"origin": [x, y, z / 2], "radii": [1.2 * r]},
            {"origin": [x, y, z], "radii": [r]}]


def test_deep_parentheses_exit_2(tmp_path):
    expr = "(" * 100_000 + "a" + ")" * 100_000
    proc = sections(tmp_path, {"a": tube(0, 0)}, {"lumen": expr})
    assert proc.returncode == 2 and "parentheses nest more than" in proc.stderr, proc.stderr[-500:]
    assert len(proc.stderr) < 2000
    chain = "a" + " - b" * 5000
    proc = sections(tmp_path, {"a": tube(0, 0), "b": tube(0, 0, 0.5)}, {"wall": chain})
    assert proc.returncode == 2 and "operators deep" in proc.stderr, proc.stderr[-500:]


def test_overlapping_regions_exit_2_naming_both(tmp_path):
    solids = {"outer": tube(0, 0, 2.0, 20.0), "inner": tube(0, 0, 1.5, 20.0)}
    proc = sections(tmp_path, solids, {"lumen": "inner", "wall": "outer"})
    assert proc.returncode == 2, proc.stderr
    assert "regions.lumen" in proc.stderr and "regions.wall" in proc.stderr and "overlap" in proc.stderr
    assert not (tmp_path / "out").exists()
    proc = sections(tmp_path, solids, {"lumen": "inner", "wall": "outer - inner"})
    assert proc.returncode == 0, proc.stderr


def test_union_of_many_disjoint_tubes_is_fast_and_exact(tmp_path):
    n = 200
    solids = {f"s{i}": tube(6.0 * (i % 20) - 57, 6.0 * (i // 20) - 27) for i in range(n)}
    t = time.monotonic()
    proc = sections(tmp_path, solids, {"lumen": " + ".join(solids)}, ["--segments", "16", "--formats", "stl"])
    elapsed = time.monotonic() - t
    assert proc.returncode == 0, proc.stderr
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    total = sum(s["volume"] for s in report["solids"])
    assert abs(report["regions"][0]["volume"] - total) < 1e-9 * total
    # Main's pairwise chain took 11 s of booleans for 200 tubes (quadratic); this is linear.
    assert report["timings_ms"]["booleans"] < 5000, report["timings_ms"]
    assert elapsed < 60
