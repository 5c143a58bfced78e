"""(issue 14, item 1) Sweeps whose distinct parts meet: a centerline that doubles back, sections
whose origins go backwards, a helix of pitch smaller than the tube's diameter. Each is a
geometry that cannot be built: exit 1, a message that names both arc lengths and says how to
fix it, and no file written in --out. A legitimate tight bend (a U-turn whose walls keep a gap)
still builds."""

import json
import math
import re

import pytest

from conftest import run, run_ok

MESSAGE = re.compile(
    r"comes back within [0-9.]+ mm of itself: its parts at arc lengths ([0-9.]+) and ([0-9.]+) mm"
    r" intersect.*must not double back.*coil tighter than the vessel's diameter")


def sections_file(path, origins, radii=(8.0, 10.0)):
    stations = [{"origin": list(o), "radii": list(radii)} for o in origins]
    path.write_text(json.dumps({"stations": stations}))
    return path


def helix(coil, pitch, turns, per_turn):
    n = round(turns * per_turn)
    return [(coil * math.cos(a), coil * math.sin(a), pitch * a / (2 * math.pi))
            for a in (2 * math.pi * i / per_turn for i in range(n + 1))]


DOUBLED_BACK = [(0.0, 0.0, z) for z in (0, 10, 20, 30, 40, 50, 40, 30, 20)]


def patient_args(tmp_path):
    cl = tmp_path / "centerline.txt"
    cl.write_text("".join(f"{x},{y},{z}\n" for x, y, z in DOUBLED_BACK))
    wall, lumen = tmp_path / "wall.txt", tmp_path / "lumen.txt"
    wall.write_text("".join(f"{6 * i},314\n" for i in range(21)))
    lumen.write_text("".join(f"{6 * i},201\n" for i in range(21)))
    return ["patient", "--centerline", cl, "--wall-area", wall, "--lumen-area", lumen]


CASES = {
    "doubled_back_sections": lambda d: ["sections", "--config",
                                        sections_file(d / "s.json", DOUBLED_BACK)],
    "doubled_back_patient": patient_args,
    "origins_backwards": lambda d: ["sections", "--config",
                                    sections_file(d / "s.json", [(0, 0, 0), (0, 0, 50), (0, 0, 20)])],
    "tight_helix": lambda d: ["sections", "--config",
                              sections_file(d / "s.json", helix(25.0, 15.0, 2.0, 12))],
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_overlapping_sweep_is_refused(tmp_path, name):
    inputs = tmp_path / "in"
    inputs.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    proc = run(CASES[name](inputs) + ["--edge-length", "2", "--out", out])
    assert proc.returncode == 1, f"exit {proc.returncode}; stderr:\n{proc.stderr}"
    m = MESSAGE.search(proc.stderr)
    assert m, f"no overlap message:\n{proc.stderr}"
    assert float(m.group(1)) < float(m.group(2)), proc.stderr
    assert "panicked" not in proc.stderr, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == [], "a refused run left files in --out"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "out"]


def test_tight_u_turn_builds(tmp_path):
    """Bend radius 12.5 on a tube of outer radius 10: the legs' walls are 5 mm apart."""
    big = 12.5
    origins = [(big, 0.0, -40.0 + 10.0 * i) for i in range(4)]
    origins += [(big * math.cos(math.pi * i / 12), 0.0, big * math.sin(math.pi * i / 12))
                for i in range(13)]
    origins += [(-big, 0.0, -10.0 * i) for i in range(1, 5)]
    cfg = sections_file(tmp_path / "u.json", origins)
    case = run_ok(["sections", "--config", cfg, "--edge-length", "2", "--formats", "stl"],
                  tmp_path / "out")
    assert any(p.suffix == ".stl" for p in case.out.iterdir())
