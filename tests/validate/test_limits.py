"""Limits (issue 14, items 2 and 3): absurd sizes, counts and coordinates are refused with exit 2
before anything large is allocated, with a message naming the field, and nothing written.

Every command runs under an address-space limit (RLIMIT_AS, 4 GB) and a timeout, so a
regression aborts or times out quickly instead of exhausting the machine; the limit is also the
run's memory budget (aneumesh reads it from /proc/self/limits), which is what refuses the runs
that are merely too large.
"""

import json
import re
import resource

import pytest

from conftest import binary

import subprocess

LIMIT = 4 * 1024**3


def limited():
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT, LIMIT))


def run_limited(args, timeout=60):
    cmd = [str(binary())] + [str(a) for a in args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL, preexec_fn=limited)


def manual_sections(tmp_path, change):
    """The AneuPy manual sections sample with `change(stations)` applied, as a file."""
    from conftest import DATA
    d = json.loads((DATA / "sections" / "aneupy_manual.json").read_text())
    change(d["stations"])
    path = tmp_path / "sections.json"
    path.write_text(json.dumps(d))
    return path


def set_center(stations, c):
    stations[4]["center"] = c


def scale_all(stations, f):
    for s in stations:
        s["radii"] = [r * f for r in s["radii"]]
        s["origin"] = [o * f for o in s["origin"]]


CASES = [
    # (id, args, regex the message must match)
    # Panics and aborts before (exit 101 / 134).
    ("intima_1e300", ["idealized", "--wall-thickness-intima", "1e300"], r"wall_thickness_intima"),
    ("intima_1e20", ["idealized", "--wall-thickness-intima", "1e20"], r"wall_thickness_intima"),
    ("media_1e300", ["idealized", "--wall-thickness-media", "1e300"], r"wall_thickness_media"),
    ("media_1e20", ["idealized", "--wall-thickness-media", "1e20"], r"wall_thickness_media"),
    ("adventitia_1e300", ["idealized", "--wall-thickness-adventitia", "1e300"],
     r"wall_thickness_adventitia"),
    ("adventitia_1e20", ["idealized", "--wall-thickness-adventitia", "1e20"],
     r"wall_thickness_adventitia"),
    ("radius_dilated_1e6", ["idealized", "--radius-dilated", "1e6"], r"radius_dilated"),
    ("edge_length_1e-4", ["idealized", "--edge-length", "1e-4"], r"edge_length"),
    ("length_1e6", ["idealized", "--length", "1e6"], r"\blength"),
    ("segments_100000", ["idealized", "--segments", "100000"], r"segments"),
    ("wall_layers_10000", ["idealized", "--volume", "tet4", "--wall-layers", "10000"],
     r"wall_layers"),
    ("extend_inlet_1e300", ["idealized", "--extend-inlet", "1e300"], r"extend_inlet"),
    ("extend_outlet_1e4", ["idealized", "--extend-outlet", "1e4"], r"extend_outlet"),
    ("tet4_edge_0.2", ["idealized", "--volume", "tet4", "--edge-length", "0.2"],
     r"edge_length = 0\.2: the run would need about [0-9.]+ GB .*budget of [0-9.]+ GB"),
    ("ilt_layers_100000", ["idealized", "--volume", "tet4", "--ilt-layers", "100000"],
     r"ilt_layers"),
    # Garbage accepted before (exit 0) or the wrong code (exit 1).
    ("x_shift_1e300", ["idealized", "--x-shift", "1e300"], r"x_shift.*f32"),
    ("x_shift_1e13", ["idealized", "--x-shift", "1e13"], r"x_shift.*f32"),
    ("y_shift_1e13", ["idealized", "--y-shift", "-1e13"], r"y_shift"),
    ("length_1e-6", ["idealized", "--length", "1e-6"], r"\blength.*0\.001"),
    ("length_1e-10", ["idealized", "--length", "1e-10"], r"\blength.*0\.001"),
    ("radius_nondilated_1e-6", ["idealized", "--radius-nondilated", "1e-6"],
     r"radius_nondilated.*0\.001"),
    ("radius_dilated_1e-300", ["idealized", "--radius-dilated", "1e-300"], r"radius_dilated"),
    ("intima_1e-8", ["idealized", "--wall-thickness-intima", "1e-8"], r"wall_thickness_intima"),
    ("d_max_1e6", ["idealized", "--d-max", "1e6"], r"d_max"),
]


def check_refused(proc, out, pattern):
    assert proc.returncode == 2, f"exit {proc.returncode}; stderr:\n{proc.stderr}"
    assert re.search(pattern, proc.stderr), f"message does not match {pattern!r}:\n{proc.stderr}"
    assert "panicked" not in proc.stderr and "memory allocation" not in proc.stderr
    assert not out.exists() or not any(out.iterdir()), f"files written: {list(out.iterdir())}"


@pytest.mark.parametrize("args,pattern", [pytest.param(a, p, id=i) for i, a, p in CASES])
def test_refused_before_allocating(tmp_path, args, pattern):
    out = tmp_path / "out"
    proc = run_limited(list(args) + ["--out", out])
    check_refused(proc, out, pattern)


SECTIONS = [
    ("center_1e300", lambda st: set_center(st, [1e300, 0]), r"a3\.center.*f32"),
    ("center_1e13", lambda st: set_center(st, [0, 1e13]), r"a3\.center.*f32"),
    ("tiny_1e-7", lambda st: scale_all(st, 1e-7), r"centerline.*0\.001"),
    ("huge_1e5", lambda st: scale_all(st, 1e5), r"radii|centerline"),
]


@pytest.mark.parametrize("change,pattern", [pytest.param(c, p, id=i) for i, c, p in SECTIONS])
def test_sections_refused(tmp_path, change, pattern):
    path = manual_sections(tmp_path, change)
    out = tmp_path / "out"
    proc = run_limited(["sections", "--config", path, "--out", out])
    check_refused(proc, out, pattern)


def test_budget_follows_the_address_space_limit(tmp_path):
    """A run the 4 GB limit cannot hold is refused naming the estimate and the limit, while the
    same run with a larger edge length fits and succeeds."""
    out = tmp_path / "big"
    proc = run_limited(["idealized", "--volume", "tet10", "--edge-length", "0.5", "--out", out])
    check_refused(proc, out, r"edge_length = 0\.5: .*ulimit -v")
    ok = run_limited(["idealized", "--volume", "tet4", "--out", tmp_path / "ok"])
    assert ok.returncode == 0, ok.stderr


def test_solids_budget_follows_the_address_space_limit(tmp_path):
    """Sections with solids (booleans) are checked against the budget too, before any solid is
    lofted: at edge length 0.1 the two solids of AneuPy's MakeCut sample would need about
    8 GB (measured 5 kB per lofted vertex); the sample itself fits and succeeds."""
    from conftest import DATA
    config = DATA / "sections" / "aneupy_makecut.json"
    out = tmp_path / "big"
    proc = run_limited(["sections", "--config", config, "--edge-length", "0.1", "--out", out])
    check_refused(proc, out, r"edge_length = 0\.1: .*lofted vertices in 2 solids.*ulimit -v")
    ok = run_limited(["sections", "--config", config, "--out", tmp_path / "ok"])
    assert ok.returncode == 0, ok.stderr


def test_descriptor_solve_is_checked_before_it_samples(tmp_path):
    """A sac by descriptors is solved by sampling the model several times; the budget is checked
    on the solve's first loft, so a run far beyond it is refused at once (it took a minute of
    sampling before), and the same request at the default edge length succeeds."""
    out = tmp_path / "big"
    args = ["idealized", "--d-max", "50", "--l-aaa", "70"]
    proc = run_limited(args + ["--edge-length", "0.05", "--out", out], timeout=10)
    check_refused(proc, out, r"edge_length = 0\.05: .*surface vertices.*ulimit -v")
    ok = run_limited(args + ["--out", tmp_path / "ok"])
    assert ok.returncode == 0, ok.stderr


def test_ilt_layers_beyond_the_grading_are_clamped(tmp_path):
    """More elements through the thrombus than the grading uses build the same mesh as the
    graded count: clamped, with a warning in the report."""
    base = ["idealized", "--volume", "tet4", "--wall-thickness-ilt", "3", "--formats", "msh"]
    many = run_limited(base + ["--ilt-layers", "1000", "--out", tmp_path / "many"], timeout=120)
    assert many.returncode == 0, many.stderr
    few = run_limited(base + ["--ilt-layers", "3", "--out", tmp_path / "few"], timeout=120)
    assert few.returncode == 0, few.stderr
    assert (tmp_path / "many" / "mesh.msh").read_bytes() == (tmp_path / "few" / "mesh.msh").read_bytes()
    warnings = json.loads((tmp_path / "many" / "report.json").read_text())["warnings"]
    assert any(w.startswith("ilt_layers = 1000") for w in warnings), warnings


def test_limits_themselves_are_accepted(tmp_path):
    """The bounds are not tighter than they say: a shift of 1e4 model sizes is fine."""
    proc = run_limited(["idealized", "--x-shift", "1e5", "--formats", "stl", "--out", tmp_path / "o"])
    assert proc.returncode == 0, proc.stderr
