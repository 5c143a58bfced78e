"""--out is one whole run: a rerun replaces the folder (files of an older model are gone), a
folder that aneumesh did not write is never replaced, an unwritable --out fails before the
computation with the I/O exit code 3, and a cohort rerun leaves exactly its own cases."""

import json
import os

from conftest import run, run_ok

FAST = ["--edge-length", "3", "--formats", "stl"]


def names(folder):
    return sorted(p.name for p in folder.iterdir())


def test_rerun_of_another_model_keeps_no_old_files(tmp_path):
    out = tmp_path / "out"
    run_ok(["idealized", "--wall-thickness-ilt", "3", *FAST], out)
    assert "ilt.stl" in names(out) and "intima.stl" in names(out)
    run_ok(["idealized", "--regions", "wall", *FAST], out)
    assert names(out) == ["lumen.stl", "report.json", "wall.stl"]
    assert names(tmp_path) == ["out"]


def test_foreign_folder_is_refused_before_computing(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("do not delete")
    proc = run(["idealized", *FAST, "--out", out])
    assert proc.returncode == 2, proc.stderr
    assert "not written by aneumesh" in proc.stderr and str(out) in proc.stderr
    assert names(out) == ["thesis.tex"] and names(tmp_path) == ["mine"]


def test_user_file_added_to_a_run_is_never_deleted(tmp_path):
    out = tmp_path / "out"
    run_ok(["idealized", *FAST], out)
    (out / "results.csv").write_text("cfd results")
    proc = run(["idealized", *FAST, "--out", out])
    assert proc.returncode == 2 and "results.csv" in proc.stderr, proc.stderr
    assert (out / "results.csv").read_text() == "cfd results"


def test_empty_folder_and_a_file_in_the_way(tmp_path):
    (tmp_path / "empty").mkdir()
    run_ok(["idealized", *FAST], tmp_path / "empty")
    (tmp_path / "file").write_text("x")
    proc = run(["idealized", *FAST, "--out", tmp_path / "file"])
    assert proc.returncode == 2 and "not a directory" in proc.stderr, proc.stderr


def test_unwritable_out_is_exit_3_before_the_computation(tmp_path):
    # /proc does not take new folders, even as root; an edge length that would take long shows
    # the check comes first.
    proc = run(["idealized", "--edge-length", "0.3", "--out", "/proc/aneumesh-cannot-write"], timeout=20)
    assert proc.returncode == 3, (proc.returncode, proc.stderr)
    assert "/proc" in proc.stderr
    blocker = tmp_path / "blocker"
    blocker.write_text("a file where a folder should be")
    proc = run(["idealized", *FAST, "--out", blocker / "sub"])
    assert proc.returncode == 3, (proc.returncode, proc.stderr)


def test_relative_out_and_dot_segments(tmp_path):
    (tmp_path / "a").mkdir()
    proc = run(["idealized", *FAST, "--out", tmp_path / "a" / ".." / "b"])
    assert proc.returncode == 0, proc.stderr
    assert names(tmp_path) == ["a", "b"]


SPEC = {"mode": "idealized", "design": "sobol",
        "parameters": {"radius_dilated": {"uniform": [10, 14]}},
        "outputs": {"formats": ["stl"], "edge_length": 4}}


def spec(tmp_path, count, name="spec.json", **extra):
    p = tmp_path / name
    p.write_text(json.dumps({**SPEC, "count": count, **extra}))
    return p


def test_cohort_rerun_with_fewer_cases_keeps_only_its_cases(tmp_path):
    out = tmp_path / "c"
    assert run(["cohort", "--spec", spec(tmp_path, 4), "--out", out]).returncode == 0
    assert [n for n in names(out) if n.startswith("case_")] == ["case_1", "case_2", "case_3", "case_4"]
    (out / "notes").mkdir()  # not a case of aneumesh: kept
    proc = run(["cohort", "--spec", spec(tmp_path, 2), "--out", out])
    assert proc.returncode == 0, proc.stderr
    assert names(out) == ["case_1", "case_2", "manifest.csv", "manifest.json", "notes"]


def test_shard_rerun_removes_only_its_own_stale_cases(tmp_path):
    out = tmp_path / "c"
    for k in (1, 2):
        assert run(["cohort", "--spec", spec(tmp_path, 4), "--out", out, "--shard", f"{k}/2"]).returncode == 0
    assert [n for n in names(out) if n.startswith("case_")] == ["case_1", "case_2", "case_3", "case_4"]
    # Shard 1 of 2 again with 2 cases: its case_3 is stale, shard 2's case_2 and case_4 stay.
    proc = run(["cohort", "--spec", spec(tmp_path, 2), "--out", out, "--shard", "1/2"])
    assert proc.returncode == 0, proc.stderr
    assert [n for n in names(out) if n.startswith("case_")] == ["case_1", "case_2", "case_4"]


def test_concurrent_shards_into_one_folder(tmp_path):
    import subprocess
    from conftest import binary
    out = tmp_path / "c"
    s = spec(tmp_path, 6)
    procs = [subprocess.Popen([str(binary()), "cohort", "--spec", str(s), "--out", str(out), "--shard", f"{k}/3"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for k in (1, 2, 3)]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read()
    assert run(["cohort", "merge", "--out", out]).returncode == 0
    rows = json.loads((out / "manifest.json").read_text())["cases"]
    assert len(rows) == 6 and all(r["status"] == "ok" for r in rows)
    assert not [n for n in names(out) if ".aneumesh-" in n]


def test_failed_case_on_rerun_leaves_no_old_folder(tmp_path):
    out = tmp_path / "c"
    ok = {k: v for k, v in SPEC.items() if k not in ("parameters", "design")}
    ok["table"] = "cases.csv"
    (tmp_path / "cases.csv").write_text("id,wall_thickness_ILT\na,1\nb,2\n")
    (tmp_path / "t.json").write_text(json.dumps(ok))
    assert run(["cohort", "--spec", tmp_path / "t.json", "--out", out]).returncode == 0
    (tmp_path / "cases.csv").write_text("id,wall_thickness_ILT\na,1\nb,30\n")
    proc = run(["cohort", "--spec", tmp_path / "t.json", "--out", out])
    assert proc.returncode == 2, proc.stderr
    assert (out / "a").is_dir() and not (out / "b").exists()
