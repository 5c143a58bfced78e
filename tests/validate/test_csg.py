"""`aneumesh boolean` and `aneumesh cut` against manifold3d as the oracle.

Inputs are generated here with numpy and written as ASCII STL with 17 significant digits, so both
tools see exactly the same f64 coordinates. For every case the result must: have the volume of
manifold3d's result on the same inputs to 1e-9 relative; be a closed, consistently oriented
2-manifold (our edge check, and manifold3d accepting it as a Manifold with no error); and pass
TetGen's self-intersection diagnosis.
"""

from __future__ import annotations

import json

import manifold3d
import numpy as np
import pytest

from conftest import edge_defects, merge_by_position, rel, run, signed_volume, tetgen_self_intersections

OPS = {"union": manifold3d.OpType.Add, "difference": manifold3d.OpType.Subtract,
       "intersection": manifold3d.OpType.Intersect}


# --------------------------------------------------------------------------------------------
# Generated solids (the same constructions as crates/csg/src/shapes.rs)


def box(lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]]
                  for i in range(8)])
    quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    t = [[q[0], q[1], q[2]] for q in quads] + [[q[0], q[2], q[3]] for q in quads]
    return v, np.array(t)


def tube(n, m, r, z0, z1):
    ang = 2 * np.pi * np.arange(n) / n
    ring = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    zs = [z0 + (z1 - z0) * i / m for i in range(m)] + [z1]
    v = [np.column_stack([ring, np.full(n, z)]) for z in zs]
    v = np.vstack(v + [[[0.0, 0.0, z0], [0.0, 0.0, z1]]])
    idx = lambda i, j: i * n + j % n
    t = []
    for i in range(m):
        for j in range(n):
            t += [[idx(i, j), idx(i, j + 1), idx(i + 1, j + 1)], [idx(i, j), idx(i + 1, j + 1), idx(i + 1, j)]]
    c0, c1 = len(v) - 2, len(v) - 1
    for j in range(n):
        t += [[c0, idx(0, j + 1), idx(0, j)], [c1, idx(m, j), idx(m, j + 1)]]
    return v, np.array(t)


def sphere(c, r, n, m):
    v = [[0.0, 0.0, -r]]
    for i in range(1, m):
        th = np.pi * i / m
        for j in range(n):
            ph = 2 * np.pi * j / n
            v.append([r * np.sin(th) * np.cos(ph), r * np.sin(th) * np.sin(ph), -r * np.cos(th)])
    v.append([0.0, 0.0, r])
    v = np.asarray(v) + np.asarray(c, float)
    top = len(v) - 1
    idx = lambda i, j: 1 + (i - 1) * n + j % n
    t = []
    for j in range(n):
        t += [[0, idx(1, j + 1), idx(1, j)], [top, idx(m - 1, j), idx(m - 1, j + 1)]]
    for i in range(1, m - 1):
        for j in range(n):
            t += [[idx(i, j), idx(i, j + 1), idx(i + 1, j + 1)], [idx(i, j), idx(i + 1, j + 1), idx(i + 1, j)]]
    return v, np.array(t)


def rot_x(deg):
    a = np.radians(deg)
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def moved(mesh, rot=np.eye(3), shift=(0.0, 0.0, 0.0)):
    v, t = mesh
    return v @ np.asarray(rot).T + np.asarray(shift, float), t


# --------------------------------------------------------------------------------------------
# Files


def write_stl(path, mesh):
    v, t = mesh
    lines = ["solid s"]
    for tri in t:
        lines.append("  facet normal 0 0 0\n    outer loop")
        lines += ["      vertex " + " ".join(f"{x:.17g}" for x in v[k]) for k in tri]
        lines.append("    endloop\n  endfacet")
    lines.append("endsolid s\n")
    path.write_text("\n".join(lines))


def read_ascii_stl(path):
    verts = [line.split()[1:4] for line in path.read_text().splitlines() if line.strip().startswith("vertex")]
    corners = np.asarray(verts, dtype=np.float64).reshape(-1, 3, 3)
    return merge_by_position(corners)


def manifold_of(mesh):
    v, t = mesh
    return manifold3d.Manifold(manifold3d.Mesh64(vert_properties=np.ascontiguousarray(v, dtype=np.float64),
                                                 tri_verts=np.ascontiguousarray(t, dtype=np.uint64)))


def check_case(tmp_path, a, b, op, name):
    """Runs the CLI on (a, b, op) and checks the result against manifold3d and TetGen."""
    d = tmp_path / name
    d.mkdir()
    write_stl(d / "a.stl", a)
    write_stl(d / "b.stl", b)
    proc = run(["boolean", d / "a.stl", d / "b.stl", "--op", op, "-o", d / "out.stl", "--report", d / "r.json"])
    assert proc.returncode == 0, f"{name}: exit {proc.returncode}\n{proc.stderr}"
    report = json.loads((d / "r.json").read_text())
    ma, mb = manifold_of(a), manifold_of(b)
    assert ma.status() == manifold3d.Error.NoError and mb.status() == manifold3d.Error.NoError
    oracle = manifold3d.Manifold.batch_boolean([ma, mb], OPS[op]).volume()
    if report["output"]["empty"]:
        assert oracle <= 1e-9 * max(ma.volume(), mb.volume()), f"{name}: we are empty, manifold3d has {oracle}"
        assert (d / "out.stl").exists()
        return 0.0
    v, t = read_ascii_stl(d / "out.stl")
    defect = edge_defects(t)
    assert defect is None, f"{name}: {defect}"
    vol = signed_volume(v, t)
    assert rel(vol, oracle) < 1e-9, f"{name}: volume {vol}, manifold3d {oracle}"
    assert rel(vol, report["output"]["volume"]) < 1e-12
    ours = manifold_of((v, t))
    assert ours.status() == manifold3d.Error.NoError, f"{name}: manifold3d rejects our output: {ours.status()}"
    problem = tetgen_self_intersections(v, t, d / "tetgen")
    assert problem is None, f"{name}: {problem}"
    return vol


# --------------------------------------------------------------------------------------------
# Cases


@pytest.mark.parametrize("deg", [90, 60, 30])
@pytest.mark.parametrize("op", list(OPS))
def test_crossing_tubes(tmp_path, deg, op):
    a = tube(32, 8, 5.0, -20.0, 20.0)
    b = moved(tube(24, 10, 4.0, -20.0, 20.0), rot_x(deg), (0.5, 0.0, 0.0))
    check_case(tmp_path, a, b, op, f"cross{deg}_{op}")


@pytest.mark.parametrize("op", list(OPS))
def test_nested_tubes_with_shared_caps(tmp_path, op):
    outer, inner = tube(32, 6, 10.0, 0.0, 30.0), tube(32, 9, 7.0, 0.0, 30.0)
    vol = check_case(tmp_path, outer, inner, op, f"nested_{op}")
    area = lambda r: 0.5 * 32 * r * r * np.sin(2 * np.pi / 32)
    want = {"union": area(10.0) * 30, "difference": (area(10.0) - area(7.0)) * 30, "intersection": area(7.0) * 30}
    assert rel(vol, want[op]) < 1e-9


def test_nested_inner_minus_outer_is_empty(tmp_path):
    check_case(tmp_path, tube(16, 3, 7.0, 0.0, 30.0), tube(16, 3, 10.0, 0.0, 30.0), "difference", "empty")


@pytest.mark.parametrize("op", list(OPS))
def test_coincident_walls(tmp_path, op):
    check_case(tmp_path, box([0, 0, 0], [2, 2, 2]), box([0.3, 0, 0], [2.3, 2, 2]), op, f"walls_{op}")


@pytest.mark.parametrize("op", list(OPS))
def test_touching_tubes(tmp_path, op):
    # End to end: the caps touch over the thinner tube's cap (opposite normals).
    check_case(tmp_path, tube(24, 4, 5.0, 0.0, 10.0), tube(20, 4, 3.0, 10.0, 25.0), op, f"touch_{op}")


@pytest.mark.parametrize("op", list(OPS))
def test_sphere_on_a_tube(tmp_path, op):
    check_case(tmp_path, tube(32, 4, 5.0, 0.0, 20.0), sphere([0.3, -0.2, 21.5], 3.0, 24, 12), op, f"sphere_{op}")


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_rotations_and_translations(tmp_path, seed):
    rng = np.random.default_rng(seed)
    a = tube(24, 6, 5.0, -15.0, 15.0)
    b = moved(tube(20, 6, 3.5, -15.0, 15.0), rot_x(30 + 60 * rng.random()), (rng.random() - 0.5, 0.0, rng.random()))
    rot, shift = random_rotation(rng), rng.normal(size=3) * 40
    for op in OPS:
        check_case(tmp_path, moved(a, rot, shift), moved(b, rot, shift), op, f"random{seed}_{op}")


def test_cut_keeps_the_side_opposite_the_normal(tmp_path):
    write_stl(tmp_path / "t.stl", tube(32, 5, 10.0, 0.0, 30.0))
    proc = run(["cut", tmp_path / "t.stl", "--origin", "0,0,12", "--normal", "0,0,1", "-o", tmp_path / "c.stl"])
    assert proc.returncode == 0, proc.stderr
    v, t = read_ascii_stl(tmp_path / "c.stl")
    assert edge_defects(t) is None
    want = 0.5 * 32 * 100 * np.sin(2 * np.pi / 32) * 12
    assert rel(signed_volume(v, t), want) < 1e-9
    assert manifold_of((v, t)).status() == manifold3d.Error.NoError


def test_bad_inputs_exit_2_and_write_nothing(tmp_path):
    v, t = box([0, 0, 0], [1, 1, 1])
    write_stl(tmp_path / "a.stl", (v, t))
    write_stl(tmp_path / "open.stl", (v, t[:-1]))
    out = tmp_path / "out.stl"
    proc = run(["boolean", tmp_path / "a.stl", tmp_path / "open.stl", "--op", "union", "-o", out])
    assert proc.returncode == 2 and "open.stl" in proc.stderr and not out.exists(), proc.stderr
    proc = run(["boolean", tmp_path / "a.stl", tmp_path / "missing.stl", "--op", "union", "-o", out])
    assert proc.returncode == 2 and "missing.stl" in proc.stderr and not out.exists()
    proc = run(["cut", tmp_path / "a.stl", "--origin", "0,0", "--normal", "0,0,1", "-o", out])
    assert proc.returncode == 2 and "origin" in proc.stderr and not out.exists()
