"""--out is one whole run even when the run is killed: SIGKILL at staggered and random moments
(during the computation, the writing of the staging folder and the swap), SIGTERM and SIGINT;
afterwards the folder holds exactly the old or the new run (file names and sha256, report.json
apart from its timings), and the next run leaves no temporary sibling behind."""

import hashlib
import json
import random
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import binary, run

# The old run: a layered model with a thrombus (ilt.* files the new one does not have).
OLD = ["idealized", "--wall-thickness-ilt", "3", "--formats", "stl,vtp", "--edge-length", "2"]
# The new run: a wall model with a volume mesh, a second or so of work and tens of MB to write.
NEW = ["idealized", "--regions", "wall", "--volume", "tet4", "--edge-length", "2",
       "--formats", "msh,vtu,inp"]


def fingerprint(folder: Path) -> dict:
    files = {}
    for p in sorted(folder.iterdir()):
        assert p.is_file(), f"{p} is not a file"
        if p.name == "report.json":
            rep = json.loads(p.read_text())
            rep.pop("timings_ms", None)
            data = json.dumps(rep, sort_keys=True).encode()
        else:
            data = p.read_bytes()
        files[p.name] = hashlib.sha256(data).hexdigest()
    return files


def siblings(target: Path) -> list:
    return sorted(p.name for p in target.parent.iterdir() if p.name.startswith(target.name + ".aneumesh-"))


@pytest.fixture(scope="module")
def refs(tmp_path_factory):
    root = tmp_path_factory.mktemp("refs")
    for name, args in (("old", OLD), ("new", NEW)):
        proc = run(args + ["--out", root / name])
        assert proc.returncode == 0, proc.stderr
    t0 = time.monotonic()
    proc = run(NEW + ["--out", root / "new2"])
    assert proc.returncode == 0, proc.stderr
    duration = time.monotonic() - t0
    old, new = fingerprint(root / "old"), fingerprint(root / "new")
    assert fingerprint(root / "new2") == new, "the new run is not deterministic"
    assert set(old) != set(new) and any(n.startswith("ilt.") for n in old)
    return root, old, new, duration


def start(out: Path) -> subprocess.Popen:
    cmd = [str(binary())] + NEW + ["--out", str(out)]
    return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)


def check_whole(out: Path, old: dict, new: dict) -> str:
    """The folder is exactly the old or the new run; returns which. A kill between the two
    renames of a swap without atomic exchange may leave it missing with the old run set aside:
    then that sibling is the old run."""
    if out.exists():
        got = fingerprint(out)
        assert got in (old, new), f"a mix of runs: {sorted(got)}"
        return "old" if got == old else "new"
    aside = [p for p in out.parent.iterdir() if p.name.startswith(out.name + ".aneumesh-old-")]
    assert aside, f"{out} is gone and no old run was set aside: {siblings(out)}"
    assert any(fingerprint(p) == old for p in aside)
    return "missing"


def test_sigkill_at_many_moments_leaves_old_or_new(tmp_path, refs):
    root, old, new, duration = refs
    rng = random.Random(14)
    # Staggered over the whole run and past it, plus random ones (the commit's moment varies).
    delays = [duration * f for f in (0.0, 0.1, 0.3, 0.5, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.2)]
    delays += [rng.uniform(0.5, 1.3) * duration for _ in range(8)]
    seen = {}
    for i, delay in enumerate(delays):
        out = tmp_path / f"run{i}"
        shutil.copytree(root / "old", out)
        proc = start(out)
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        state = check_whole(out, old, new)
        seen[state] = seen.get(state, 0) + 1
        # The next run removes what the killed one left and replaces the folder whole.
        again = run(NEW + ["--out", out])
        assert again.returncode == 0, again.stderr
        assert fingerprint(out) == new
        assert siblings(out) == [], f"leftovers after the next run: {siblings(out)}"
    assert seen.get("old", 0) >= 1, seen


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_sigint_remove_the_staging_folder(tmp_path, refs, sig):
    root, old, new, duration = refs
    for i, f in enumerate((0.2, 0.6, 0.9)):
        out = tmp_path / f"run{i}"
        shutil.copytree(root / "old", out)
        proc = start(out)
        time.sleep(duration * f)
        proc.send_signal(sig)
        proc.wait(timeout=60)
        assert proc.returncode in (0, 128 + sig, -sig), proc.returncode
        assert check_whole(out, old, new) in ("old", "new")
        assert siblings(out) == [], f"left behind after {sig.name}: {siblings(out)}"


def test_stale_leftovers_of_dead_writers_are_removed_and_live_ones_kept(tmp_path, refs):
    root, old, new, _ = refs
    out = tmp_path / "out"
    shutil.copytree(root / "old", out)
    # A dead writer's staging folder and set-aside old run (pid 999999999 does not exist), and
    # a name that only looks similar (kept: not of the pattern).
    host = Path("/proc/sys/kernel/hostname").read_text().strip()
    host = "".join(c if c.isalnum() else "_" for c in host)[:64]
    dead = f"{host}-999999999-1"
    (tmp_path / f"out.aneumesh-tmp-{dead}-0").mkdir()
    (tmp_path / f"out.aneumesh-tmp-{dead}-0" / "mesh.msh").write_bytes(b"x" * 1000)
    (tmp_path / f"out.aneumesh-old-{dead}-3").mkdir()
    (tmp_path / "out.aneumesh-notes").write_text("mine")
    proc = run(NEW + ["--out", out])
    assert proc.returncode == 0, proc.stderr
    assert fingerprint(out) == new
    assert siblings(out) == ["out.aneumesh-notes"]


def test_missing_folder_with_an_old_run_set_aside_is_restored(tmp_path, refs):
    """A kill between the two renames of a swap leaves --out missing and the old run beside
    it; the next run restores it before anything else (here the next run fails on bad input,
    so the folder must come back as the old run)."""
    root, old, new, _ = refs
    host = Path("/proc/sys/kernel/hostname").read_text().strip()
    host = "".join(c if c.isalnum() else "_" for c in host)[:64]
    shutil.copytree(root / "old", tmp_path / f"out.aneumesh-old-{host}-999999999-1-7")
    out = tmp_path / "out"
    proc = run(["idealized", "--length", "-1", "--out", out])
    assert proc.returncode == 2
    assert fingerprint(out) == old
    assert siblings(out) == []
