"""Honest exit codes and readable messages (issue 14, item 6): cohorts that fail, merges that
are incomplete or overlap, flags that would be ignored, a capped thread count, and messages
that name the input plainly (BOM, arrays, devices, short numbers)."""

import json
import re

import pytest

from conftest import FIXTURES, run, run_ok

FAST = ["--edge-length", "3", "--formats", "stl"]
SPEC = {"mode": "idealized", "design": "sobol", "count": 3,
        "parameters": {"radius_dilated": {"uniform": [10, 14]}},
        "outputs": {"formats": ["stl"], "edge_length": 4}}


def write(tmp_path, name, obj):
    p = tmp_path / name
    p.write_text(json.dumps(obj))
    return p


def test_cohort_whose_every_case_fails_exits_2_with_a_summary(tmp_path):
    s = write(tmp_path, "s.json", {**SPEC, "parameters": {"wall_thickness_ILT": {"uniform": [30, 40]}}})
    proc = run(["cohort", "--spec", s, "--out", tmp_path / "c"])
    assert proc.returncode == 2, proc.stderr
    assert re.search(r"3 of 3 cases failed \(first: case_1: wall_thickness_ILT", proc.stderr), proc.stderr
    rows = json.loads((tmp_path / "c" / "manifest.json").read_text())["cases"]
    assert [r["status"] for r in rows] == ["failed"] * 3


def test_cohort_with_one_failed_case_is_not_exit_0(tmp_path):
    (tmp_path / "cases.csv").write_text("id,wall_thickness_ILT\nok,1\nbad,30\n")
    spec = {k: v for k, v in SPEC.items() if k not in ("parameters", "count", "design")}
    s = write(tmp_path, "s.json", {**spec, "table": "cases.csv"})
    proc = run(["cohort", "--spec", s, "--out", tmp_path / "c"])
    assert proc.returncode in (1, 2) and "1 of 2 cases failed" in proc.stderr, proc.stderr
    assert (tmp_path / "c" / "ok" / "report.json").is_file()


def test_cohort_with_a_missing_base_centerline_is_exit_2(tmp_path):
    s = write(tmp_path, "s.json", {"mode": "patient", "count": 2,
                                   "base": {"centerline": "nope.txt", "wall_area": "w.txt", "lumen_area": "l.txt"},
                                   "parameters": {"wall_thickness": {"uniform": [1, 2]}}})
    proc = run(["cohort", "--spec", s, "--out", tmp_path / "c"])
    assert proc.returncode == 2 and "nope.txt" in proc.stderr, proc.stderr


def shards(tmp_path):
    out = tmp_path / "c"
    s = write(tmp_path, "s.json", {**SPEC, "count": 4})
    for k in (1, 2):
        assert run(["cohort", "--spec", s, "--out", out, "--shard", f"{k}/2"]).returncode == 0
    return s, out


def test_merge_with_a_missing_shard_is_refused_unless_allowed(tmp_path):
    s, out = shards(tmp_path)
    one = out / "manifest.shard-1-of-2.json"
    proc = run(["cohort", "merge", "--out", out, one])
    assert proc.returncode == 2 and "2 of 4 cases" in proc.stderr and "--allow-missing" in proc.stderr, proc.stderr
    assert not (out / "manifest.json").exists()
    proc = run(["cohort", "merge", "--out", out, one, "--allow-missing"])
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "manifest.json").read_text())["meta"]["missing"] == [1, 3]


def test_merge_refuses_duplicate_and_overlapping_shards(tmp_path):
    s, out = shards(tmp_path)
    one, two = out / "manifest.shard-1-of-2.json", out / "manifest.shard-2-of-2.json"
    proc = run(["cohort", "merge", "--out", out, one, one, two])
    assert proc.returncode == 2 and "shard 1/2" in proc.stderr and "case_1" in proc.stderr, proc.stderr
    assert run(["cohort", "--spec", s, "--out", out, "--shard", "1/4"]).returncode == 0
    proc = run(["cohort", "merge", "--out", out])
    assert proc.returncode == 2 and "overlap" in proc.stderr, proc.stderr


def test_merge_refuses_missing_case_folders(tmp_path):
    import shutil
    s, out = shards(tmp_path)
    shutil.rmtree(out / "case_3")
    proc = run(["cohort", "merge", "--out", out])
    assert proc.returncode == 2 and "case_3" in proc.stderr, proc.stderr
    assert run(["cohort", "merge", "--out", out, "--allow-missing"]).returncode == 0


def test_thread_count_is_capped(tmp_path):
    for args in (["idealized", *FAST], ["cohort", "--spec", write(tmp_path, "s.json", SPEC)]):
        proc = run(args + ["--threads", "100000", "--out", tmp_path / "o"], timeout=30)
        assert proc.returncode == 2 and "at most 1024" in proc.stderr, proc.stderr
    assert not (tmp_path / "o").exists()
    run_ok(["idealized", *FAST, "--threads", "1024"], tmp_path / "o")


@pytest.mark.parametrize("args,needs", [
    (["--bl-count", "3", "--volume", "tet4"], "--bl-first-height"),
    (["--bl-growth", "1.1", "--volume", "tet4"], "--bl-first-height"),
    (["--wall-layers", "3"], "--volume"),
    (["--ilt-layers", "3"], "--volume"),
    (["--bl-first-height", "0.1"], "--volume"),
])
def test_flags_that_would_be_ignored_are_refused(tmp_path, args, needs):
    proc = run(["idealized", *args, "--out", tmp_path / "o"])
    assert proc.returncode == 2 and needs in proc.stderr, proc.stderr
    assert not (tmp_path / "o").exists()


def test_volume_without_a_volume_format_and_cutoff_above_the_thrombus_warn(tmp_path):
    c = run_ok(["idealized", "--volume", "tet4", *FAST, "--verbose"], tmp_path / "v")
    assert "warning: volume = tet4: formats = stl holds no volume format" in c.proc.stderr
    assert any("no volume format" in w for w in c.report["warnings"])
    c = run_ok(["idealized", "--wall-thickness-ilt", "3", "--ilt-cutoff", "5", *FAST, "--verbose"], tmp_path / "x")
    assert "ilt_cutoff = 5 mm is not below the thrombus's largest thickness (3 mm)" in c.proc.stderr
    assert any("ilt_cutoff" in w for w in c.report["warnings"])
    c = run_ok(["idealized", "--wall-thickness-ilt", "3", "--ilt-cutoff", "1", *FAST], tmp_path / "y")
    # At 3 mm the 40 segments around lose more than 0.1% of every region's volume, which the
    # report says (issue 13, part 6); nothing else is warned about.
    volume = [w for w in c.report["warnings"] if "off the exact loft's" in w]
    assert len(volume) == len(c.report["regions"]), c.report["warnings"]
    assert len(c.report["warnings"]) == len(volume), c.report["warnings"]


def test_cohort_spec_wall_layers_without_volume_is_refused(tmp_path):
    s = write(tmp_path, "s.json", {**SPEC, "outputs": {"formats": ["stl"], "wall_layers": 3}})
    proc = run(["cohort", "--spec", s, "--out", tmp_path / "c"])
    assert proc.returncode == 2 and "outputs.wall_layers" in proc.stderr, proc.stderr


def test_utf8_bom_is_accepted(tmp_path):
    cfg = tmp_path / "bom.json"
    cfg.write_bytes(b"\xef\xbb\xbf" + json.dumps({"radius_dilated": 14}).encode())
    c = run_ok(["idealized", "--config", cfg, *FAST], tmp_path / "o")
    plain = tmp_path / "plain.json"
    plain.write_text(json.dumps({"radius_dilated": 14}))
    d = run_ok(["idealized", "--config", plain, *FAST], tmp_path / "p")
    assert (c.out / "lumen.stl").read_bytes() == (d.out / "lumen.stl").read_bytes()


def test_positional_json_array_is_refused(tmp_path):
    cfg = tmp_path / "arr.json"
    cfg.write_text("[100, 5, 12, 1, 1, 1, 0, 4, 0]")
    proc = run(["idealized", "--config", cfg, "--out", tmp_path / "o"])
    assert proc.returncode == 2 and "JSON array" in proc.stderr and "arr.json" in proc.stderr, proc.stderr


def test_devices_and_directories_are_refused_as_inputs(tmp_path):
    proc = run(["patient", "--centerline", "/dev/zero", "--wall-area", FIXTURES / "wall_area.txt",
                "--lumen-area", FIXTURES / "lumen_area.txt", "--out", tmp_path / "o"], timeout=20)
    assert proc.returncode == 2 and "/dev/zero" in proc.stderr and "device" in proc.stderr, proc.stderr
    proc = run(["idealized", "--config", tmp_path, "--out", tmp_path / "o"], timeout=20)
    assert proc.returncode == 2 and "directory" in proc.stderr, proc.stderr


def test_huge_numbers_in_messages_are_short(tmp_path):
    proc = run(["idealized", "--wall-thickness-ilt", "1e300", "--out", tmp_path / "o"])
    assert proc.returncode == 2
    assert "1e300" in proc.stderr and "0" * 30 not in proc.stderr, proc.stderr
    proc = run(["idealized", "--length", "1e300", "--out", tmp_path / "o"])
    assert "0" * 30 not in proc.stderr, proc.stderr
