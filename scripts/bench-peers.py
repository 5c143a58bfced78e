#!/usr/bin/env python3
"""Speed comparison of aneumesh against gmsh and TetGen on AneuPy's default idealized AAA.

Every part builds the same model: the AneuPy default idealized aneurysm (length 100 mm, neck
radius 5, sac radius 12, intima/media/adventitia 1 mm each, no ILT, sac shifted by 4 mm in x)
as four nested regions (lumen, intima, media, adventitia) with conforming interfaces.

surface part (the comparison of the surface pipeline):
  gmsh (its Python API, OpenCASCADE kernel):
    1. one circle per station and per layer boundary (15 stations, 4 boundaries);
    2. `occ.addThruSections(..., makeSolid=True)` lofts each boundary into a solid;
    3. `occ.fragment` (BooleanFragments) splits the nested solids into four disjoint volumes
       whose interfaces are shared surfaces, then `synchronize`;
    4. `mesh.generate(2)` with Mesh.MeshSizeMax = 1, Mesh.MeshSizeMin = 0.5, 2 threads.
    Timed: steps 1-4 (geometry + 2D meshing), in process, best of --gmsh-repeat runs.
  aneumesh: `aneumesh idealized --out DIR --formats stl` (the release binary), timed as the
  wall clock of the whole process (start-up, sweep, meshing, writing binary STL files), best
  of --repeat runs. Its `--edge-length` is searched so that its triangle count is close to
  gmsh's; a second row runs it at the same nominal size as gmsh (1 mm) for reference.

  Triangle counts are reported two ways, because the tools store interfaces differently:
    unique:      every triangle once (an interface between two regions counted once). This
                 is what gmsh's 2D mesh holds.
    per-region:  the sum over regions of the triangles of that region's closed boundary (an
                 interface counted twice). This is what aneumesh's region files hold.
  The triangles-per-second figures and the ratio use the unique counts, the work done.

volume part (conforming tetrahedral meshes of all four regions):
  gmsh: steps 1-3 above, then `mesh.generate(2)` and `mesh.generate(3)` with HXT
  (Mesh.Algorithm3D = 10) at Mesh.MeshSizeMax = --volume-size (default 1.03 mm, about 165k
  tets; MeshSizeMin half of it), and writing a binary MSH 4.1 file. Timed end to end in process
  (geometry + 2D + 3D + write), best of --gmsh-repeat runs. Its minimum dihedral angle is
  computed from the mesh with numpy (the smallest of the 6 dihedral angles of every tet).
  aneumesh: `aneumesh idealized --volume tet4 --binary --formats msh` with --edge-length and
  --segments searched so that its tet count is close to gmsh's, whole-process wall clock, best
  of --repeat runs; its minimum dihedral angle from report.json.

tetgen part: TetGen (PyPI `tetgen`) tetrahedralizes aneumesh's lumen surface (from the
matched run's lumen.obj) with quality switches `pq<ratio>a<max volume>Q`, the volume bound
searched so that its tet count is close to aneumesh's; timed around the tetrahedralize call
alone (no process start-up, no file writing), best of --tetgen-repeat. Compared per tet.

scaling part: aneumesh at about 1e4, 1e5, 1e6 and 1e7 tets (--segments searched, with
--edge-length = 80 / segments, about the circumferential spacing on the sac), whole-process
wall clock (best of --scaling-repeat) and peak resident memory of that process (os.wait4's
ru_maxrss); a least-squares line through log(time) against log(tets) gives the exponent, and
peak RSS / tets the bytes per tet.

Run with the repository's venv:   .venv/bin/python scripts/bench-peers.py [--json FILE|-]
  --parts surface,volume,tetgen,scaling   (default: all four)
"""

from __future__ import annotations

import argparse
import json
import os
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

# The AneuPy default idealized model, written out station by station so that the gmsh model
# does not depend on aneumesh's own parameter code.
LENGTH = 100.0
R_NECK = 5.0
R_SAC = 12.0
LAYERS = (1.0, 1.0, 1.0)  # intima, media, adventitia thickness
X_SHIFT = 4.0
Y_SHIFT = 0.0


def stations():
    """(z, x centre, y centre, lumen radius) of the 15 AneuPy stations, in z order."""
    step = LENGTH / 10.0
    main = []
    for i in range(11):
        r = R_NECK
        fx = 0.0
        if i == 5:
            r, fx = R_SAC, 1.0
        elif i in (4, 6):
            r, fx = 0.5 * (R_NECK + R_SAC), 0.5
        main.append((i * step, fx * X_SHIFT, fx * Y_SHIFT, r))
    extra = [
        (step / 3.0, 0.0, 0.0, R_NECK),
        (2.0 * step / 3.0, 0.0, 0.0, R_NECK),
        (LENGTH - step / 2.0, 0.0, 0.0, R_NECK),
        (LENGTH - step / 4.0, 0.0, 0.0, R_NECK),
    ]
    return sorted(main + extra)


def boundary_offsets():
    """Radial offsets of the four layer boundaries from the lumen wall: 0, +1, +2, +3."""
    out = [0.0]
    for t in LAYERS:
        out.append(out[-1] + t)
    return out


# --------------------------------------------------------------------------------------------
# gmsh


def build_gmsh_geometry(gmsh) -> list:
    """Steps 1-3 of the gmsh side, in the current model: one OCC loft solid per layer boundary
    (a circle per station, ThruSections), then BooleanFragments of the nested solids into
    disjoint volumes with shared interface surfaces, synchronized. Returns the volumes."""
    occ = gmsh.model.occ
    # Steps 1-2: one loft solid per layer boundary.
    solids = []
    for off in boundary_offsets():
        loops = []
        for z, cx, cy, r in stations():
            circle = occ.addCircle(cx, cy, z, r + off)
            loops.append(occ.addCurveLoop([circle]))
        made = occ.addThruSections(loops, makeSolid=True, makeRuled=False)
        solids.append(next(e for e in made if e[0] == 3))
    # Step 3: BooleanFragments of the nested solids -> disjoint volumes, shared interfaces.
    volumes, _ = occ.fragment([solids[0]], solids[1:])
    occ.synchronize()
    return volumes


def run_gmsh(threads: int, size_max: float, size_min: float) -> dict:
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 1)
        gmsh.option.setNumber("General.NumThreads", threads)
        gmsh.model.add("aneupy_default")

        t0 = time.perf_counter()
        volumes = build_gmsh_geometry(gmsh)
        t1 = time.perf_counter()

        # Step 4: surface mesh.
        gmsh.option.setNumber("Mesh.MeshSizeMax", size_max)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size_min)
        gmsh.model.mesh.generate(2)
        t2 = time.perf_counter()

        tri_of_surface = {}
        for _, tag in gmsh.model.getEntities(2):
            types, elems, _ = gmsh.model.mesh.getElements(2, tag)
            n = 0
            for ty, e in zip(types, elems):
                if gmsh.model.mesh.getElementProperties(ty)[0].startswith("Triangle"):
                    n += len(e)
            tri_of_surface[tag] = n
        per_region = 0
        for _, vol in gmsh.model.getEntities(3):
            _, surfaces = gmsh.model.getAdjacencies(3, vol)
            per_region += sum(tri_of_surface[int(s)] for s in surfaces)
        return {
            "volumes": len(volumes),
            "surfaces": len(tri_of_surface),
            "triangles_unique": int(sum(tri_of_surface.values())),
            "triangles_per_region": int(per_region),
            "geometry_s": t1 - t0,
            "mesh_s": t2 - t1,
            "seconds": t2 - t0,
        }
    finally:
        gmsh.finalize()


# --------------------------------------------------------------------------------------------
# aneumesh


def read_stl_triangles(path: Path) -> np.ndarray:
    """Triangle corner positions (n, 3, 3) float32 of a binary or ASCII STL file."""
    data = path.read_bytes()
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if 84 + 50 * n == len(data):
            rec = np.frombuffer(data, dtype=np.uint8, offset=84).reshape(n, 50)
            return rec[:, 12:48].copy().view("<f4").reshape(n, 3, 3)
    verts = [
        [float(v) for v in line.split()[1:4]]
        for line in data.decode("ascii").splitlines()
        if line.strip().startswith("vertex")
    ]
    return np.asarray(verts, dtype=np.float32).reshape(-1, 3, 3)


def unique_triangle_count(stl_files) -> int:
    """Triangles over all region files, an interface shared by two regions counted once."""
    keys = []
    for f in stl_files:
        tri = read_stl_triangles(f)
        # A triangle is the same in both regions up to orientation and rotation of its
        # corners: sort the three corner positions lexicographically.
        corners = tri.view(np.dtype((np.void, 12))).reshape(-1, 3)
        keys.append(np.sort(corners, axis=1))
    allk = np.concatenate(keys).view(np.dtype((np.void, 36))).ravel()
    return int(len(np.unique(allk)))


def run_aneumesh(binary: Path, edge_length: float, threads: int | None) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench-aneumesh-") as tmp:
        out = Path(tmp) / "out"
        cmd = [str(binary), "idealized", "--out", str(out), "--formats", "stl",
               "--edge-length", repr(edge_length)]
        if threads is not None:
            cmd += ["--threads", str(threads)]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        t1 = time.perf_counter()
        if proc.returncode != 0:
            raise SystemExit(f"aneumesh failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stderr}")
        report = json.loads((out / "report.json").read_text())
        stls = sorted(out.glob("*.stl"))
        return {
            "edge_length": edge_length,
            "regions": len(report["regions"]),
            "triangles_per_region": int(sum(r["triangles"] for r in report["regions"])),
            "triangles_unique": unique_triangle_count(stls),
            "seconds": t1 - t0,
            "timings_ms": report.get("timings_ms"),
        }


def match_edge_length(binary: Path, target_unique: int, threads) -> float:
    """The --edge-length whose unique triangle count is closest to gmsh's.

    aneumesh's count is not a smooth function of the edge length (the chordal tolerance sets
    the segments around, the edge length mostly the rings along), so scan a geometric ladder
    of edge lengths from 0.5 to about 10 mm; each run takes a few tens of milliseconds."""
    best = None
    for k in range(33):
        h = round(0.5 * 1.1 ** k, 4)
        n = run_aneumesh(binary, h, threads)["triangles_unique"]
        err = abs(n / target_unique - 1.0)
        if best is None or err < best[1]:
            best = (h, err)
    return best[0]


# --------------------------------------------------------------------------------------------
# Volume meshes: shared arithmetic


def tet_min_dihedral_deg(points: np.ndarray, tets: np.ndarray) -> float:
    """The smallest of the 6 interior dihedral angles over all tets, in degrees. The angle at
    edge (i, j) is pi minus the angle between the normals of the two faces that meet there
    (both outward or both inward, so the tet's orientation does not matter), by atan2."""
    p = np.stack([points[tets[:, k]] for k in range(4)], axis=1)
    faces = [(1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1)]           # face k opposite vertex k
    n = np.stack([np.cross(p[:, j] - p[:, i], p[:, k] - p[:, i]) for i, j, k in faces], axis=1)
    best = np.inf
    for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)):
        k, l = [v for v in range(4) if v not in (i, j)]
        nk, nl = n[:, k], n[:, l]
        ang = np.arctan2(np.linalg.norm(np.cross(nk, nl), axis=1), -np.einsum("ij,ij->i", nk, nl))
        best = min(best, float(ang.min()))
    return float(np.degrees(best))


GNU_TIME = Path("/usr/bin/time")


def run_process(cmd) -> tuple[float, int, subprocess.CompletedProcess]:
    """Run cmd; return (wall seconds, peak resident set size of that process in bytes, the
    completed process).

    The peak RSS comes from GNU time (`/usr/bin/time -f %M`), which forks from its own small
    process: ru_maxrss survives exec, so a child forked or vforked straight from this Python
    process (with gmsh and numpy loaded, some 200 MB) would report at least this process'
    size. Without GNU time, os.wait4's ru_maxrss is used and is then only an upper bound."""
    with tempfile.TemporaryDirectory(prefix="bench-run-") as tmp:
        rss_file = Path(tmp) / "rss"
        wrapped = list(cmd)
        if GNU_TIME.is_file():
            wrapped = [str(GNU_TIME), "-f", "%M", "-o", str(rss_file)] + wrapped
        with open(Path(tmp) / "out", "w+b") as out, open(Path(tmp) / "err", "w+b") as err:
            t0 = time.perf_counter()
            proc = subprocess.Popen(wrapped, stdout=out, stderr=err, stdin=subprocess.DEVNULL)
            _, status, usage = os.wait4(proc.pid, 0)
            t1 = time.perf_counter()
            proc.returncode = os.waitstatus_to_exitcode(status)
            out.seek(0)
            err.seek(0)
            done = subprocess.CompletedProcess(cmd, proc.returncode, out.read().decode(),
                                               err.read().decode())
        # Both in KiB on Linux.
        last = rss_file.read_text().split()[-1:] if rss_file.is_file() else []
        if last and last[0].isdigit():
            rss_kib = int(last[0])
        else:
            rss_kib = int(usage.ru_maxrss)
    return t1 - t0, rss_kib * 1024, done


# Elements through each 1 mm wall layer in the volume comparison: one, as gmsh's own mesh at
# its 1.03 mm size has (the tool's default is 2). --volume-wall-layers changes it.
VOLUME_WALL_LAYERS = 1


def run_aneumesh_volume(binary: Path, edge_length: float, segments: int, threads,
                        formats: str = "msh", keep: Path | None = None) -> dict:
    """One `aneumesh idealized --volume tet4 --binary` run; `keep` names a directory to leave
    the files in (else a temporary one)."""
    with tempfile.TemporaryDirectory(prefix="bench-aneumesh-vol-") as tmp:
        out = keep if keep is not None else Path(tmp) / "out"
        cmd = [str(binary), "idealized", "--volume", "tet4", "--binary", "--formats", formats,
               "--edge-length", repr(edge_length), "--segments", str(segments),
               "--wall-layers", str(VOLUME_WALL_LAYERS), "--out", str(out)]
        if threads is not None:
            cmd += ["--threads", str(threads)]
        seconds, rss, proc = run_process(cmd)
        if proc.returncode != 0:
            raise SystemExit(f"aneumesh failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stderr}")
        report = json.loads((out / "report.json").read_text())
        vm = report["volume_mesh"]
        dihedral = [r["min_dihedral_deg"] for r in vm["regions"]
                    if r["min_dihedral_deg"] is not None]
        return {
            "edge_length": edge_length,
            "segments": segments,
            "tets": int(vm["cells"]),
            "nodes": int(vm["nodes"]),
            "seconds": seconds,
            "peak_rss_bytes": rss,
            "min_dihedral_deg": min(dihedral),
            "min_dihedral_deg_by_region": {r["name"]: r["min_dihedral_deg"] for r in vm["regions"]},
            "msh_bytes": (out / "mesh.msh").stat().st_size if (out / "mesh.msh").exists() else None,
            "timings_ms": report.get("timings_ms"),
        }


def best_aneumesh_volume(binary, edge, segments, threads, repeat, formats="msh") -> dict:
    runs = [run_aneumesh_volume(binary, edge, segments, threads, formats)
            for _ in range(max(1, repeat))]
    best = min(runs, key=lambda r: r["seconds"])
    best = dict(best)
    best["runs_s"] = [r["seconds"] for r in runs]
    best["peak_rss_bytes"] = max(r["peak_rss_bytes"] for r in runs)
    return best


def match_volume_settings(binary: Path, target_tets: int, threads) -> tuple[float, int, int]:
    """(edge length, segments, tets) of the ladder point with the best minimum dihedral angle
    among those within 5% of the target tet count (the closest count if none is). A volume run
    keeps its rings within a few lumen spacings, so the count depends on the segments around
    much more than on the edge length; the ladder covers both (about 40 runs of a tenth of a
    second at the default target)."""
    near, best = None, None
    for edge in (1.2, 1.5, 2.0, 2.5, 3.0):
        for segments in range(28, 57, 4):
            r = run_aneumesh_volume(binary, edge, segments, threads)
            err = abs(r["tets"] / target_tets - 1.0)
            if best is None or err < best[0]:
                best = (err, edge, segments, r["tets"])
            if err <= 0.05 and (near is None or r["min_dihedral_deg"] > near[0]):
                near = (r["min_dihedral_deg"], edge, segments, r["tets"])
    pick = near if near is not None else best
    return pick[1], pick[2], pick[3]


# --------------------------------------------------------------------------------------------
# gmsh volume


def run_gmsh_volume(threads: int, size: float) -> dict:
    """Geometry + 2D + 3D (HXT) + binary MSH 4.1 of the four-region model, timed in process."""
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 1)
        gmsh.option.setNumber("General.NumThreads", threads)
        gmsh.model.add("aneupy_default_volume")
        with tempfile.TemporaryDirectory(prefix="bench-gmsh-vol-") as tmp:
            path = Path(tmp) / "mesh.msh"
            t0 = time.perf_counter()
            volumes = build_gmsh_geometry(gmsh)
            t1 = time.perf_counter()
            gmsh.option.setNumber("Mesh.MeshSizeMax", size)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.5 * size)
            gmsh.option.setNumber("Mesh.Algorithm3D", 10)   # HXT, the parallel Delaunay
            gmsh.model.mesh.generate(2)
            t2 = time.perf_counter()
            gmsh.model.mesh.generate(3)
            t3 = time.perf_counter()
            gmsh.option.setNumber("Mesh.Binary", 1)
            gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
            gmsh.write(str(path))
            t4 = time.perf_counter()
            msh_bytes = path.stat().st_size

        node_tags, coords, _ = gmsh.model.mesh.getNodes()
        points = np.zeros((int(node_tags.max()) + 1, 3))
        points[node_tags.astype(np.int64)] = coords.reshape(-1, 3)
        tet_type = gmsh.model.mesh.getElementType("Tetrahedron", 1)
        _, tet_nodes = gmsh.model.mesh.getElementsByType(tet_type)
        tets = tet_nodes.astype(np.int64).reshape(-1, 4)
        types3, _, _ = gmsh.model.mesh.getElements(3)
        return {
            "size": size,
            "volumes": len(volumes),
            "tets": int(len(tets)),
            "nodes": int(len(node_tags)),
            "other_3d_types": [gmsh.model.mesh.getElementProperties(t)[0] for t in types3
                               if t != tet_type],
            "min_dihedral_deg": tet_min_dihedral_deg(points, tets),
            "geometry_s": t1 - t0,
            "mesh2d_s": t2 - t1,
            "mesh3d_s": t3 - t2,
            "write_s": t4 - t3,
            "seconds": t4 - t0,
            "msh_bytes": msh_bytes,
        }
    finally:
        gmsh.finalize()


# --------------------------------------------------------------------------------------------
# TetGen


class _quiet_stdout:
    """Silence C-level stdout (the tetgen wrapper prints 'parsing switches' / 'success')."""

    def __enter__(self):
        sys.stdout.flush()
        self._saved = os.dup(1)
        self._null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(self._null, 1)

    def __exit__(self, *exc):
        sys.stdout.flush()
        os.dup2(self._saved, 1)
        os.close(self._saved)
        os.close(self._null)


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    verts, faces = [], []
    for line in path.read_text().splitlines():
        if line.startswith("v "):
            verts.append([float(t) for t in line.split()[1:4]])
        elif line.startswith("f "):
            faces.append([int(t.split("/")[0]) - 1 for t in line.split()[1:4]])
    return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int32)


def run_tetgen(verts, tris, target_tets: int, ratio: float, repeat: int) -> dict:
    """TetGen on a closed surface with quality switches `pq<ratio>a<a>Q`, the maximum volume a
    searched (a few rescalings by count) so that the tet count is within 5% of the target,
    then timed best of `repeat`."""
    import tetgen

    p = np.asarray(verts, dtype=np.float64)
    c = p.mean(axis=0)
    a_, b_, d_ = p[tris[:, 0]] - c, p[tris[:, 1]] - c, p[tris[:, 2]] - c
    volume = float(np.einsum("ij,ij->i", a_, np.cross(b_, d_)).sum() / 6.0)

    def once(a):
        tg = tetgen.TetGen(p, tris)
        switches = f"pq{ratio:g}a{a:.6g}Q"
        with _quiet_stdout():
            t0 = time.perf_counter()
            nodes, elems, *_ = tg.tetrahedralize(switches=switches)
            t1 = time.perf_counter()
        return switches, t1 - t0, np.asarray(nodes), np.asarray(elems, dtype=np.int64)

    # A quality mesh holds about 1 / (a * 0.8) tets per unit volume; start there and rescale.
    a = volume / target_tets * 1.25
    for _ in range(6):
        switches, seconds, nodes, elems = once(a)
        err = len(elems) / target_tets - 1.0
        if abs(err) < 0.05:
            break
        a *= len(elems) / target_tets
    runs = [seconds] + [once(a)[1] for _ in range(max(1, repeat) - 1)]
    return {
        "switches": switches,
        "max_volume": a,
        "surface_triangles": int(len(tris)),
        "tets": int(len(elems)),
        "nodes": int(len(nodes)),
        "seconds": min(runs),
        "runs_s": runs,
        "min_dihedral_deg": tet_min_dihedral_deg(nodes, elems),
        "tetgen_version": getattr(tetgen, "__version__", None),
    }


# --------------------------------------------------------------------------------------------
# Scaling


def scaling_settings(binary: Path, target: float, threads, tol: float = 0.15):
    """--segments s with --edge-length 80 / s whose tet count is within tol of the target,
    by a secant search on log(tets) against log(s), from the count model tets ~ s^2.4."""
    def count(s):
        return run_aneumesh_volume(binary, round(80.0 / s, 4), s, threads)["tets"]

    s0 = max(8, int(round(40 * (target / 1.66e5) ** (1 / 2.4))))
    n0 = count(s0)
    slope = 2.4
    best = (abs(np.log(n0 / target)), s0, n0)
    for _ in range(5):
        if abs(n0 / target - 1) < tol:
            break
        s1 = max(8, int(round(s0 * (target / n0) ** (1 / slope))))
        if s1 == s0:
            break
        n1 = count(s1)
        if n1 != n0 and s1 != s0:
            slope = min(3.5, max(1.5, np.log(n1 / n0) / np.log(s1 / s0)))
        s0, n0 = s1, n1
        best = min(best, (abs(np.log(n0 / target)), s0, n0))
    _, s, n = best
    return round(80.0 / s, 4), s, n


def run_scaling(binary: Path, targets, threads, repeat: int, repeat_large: int) -> dict:
    runs = []
    for target in targets:
        edge, segments, _ = scaling_settings(binary, target, threads)
        rep = repeat if target < 5e6 else repeat_large
        r = best_aneumesh_volume(binary, edge, segments, threads, rep)
        r["target_tets"] = target
        r["bytes_per_tet"] = r["peak_rss_bytes"] / r["tets"]
        r["us_per_tet"] = 1e6 * r["seconds"] / r["tets"]
        runs.append(r)
    x = np.log([r["tets"] for r in runs])
    y = np.log([r["seconds"] for r in runs])
    exponent = float(np.polyfit(x, y, 1)[0]) if len(runs) >= 2 else None
    big = [r for r in runs if r["tets"] >= 1e5]
    exponent_big = float(np.polyfit(np.log([r["tets"] for r in big]),
                                    np.log([r["seconds"] for r in big]), 1)[0]) \
        if len(big) >= 2 else None
    return {"runs": runs, "exponent": exponent, "exponent_from_1e5": exponent_big,
            "bytes_per_tet_largest": runs[-1]["bytes_per_tet"] if runs else None}


# --------------------------------------------------------------------------------------------
# Main


PARTS = ("surface", "volume", "tetgen", "scaling")


def surface_part(args, binary, result) -> None:
    gm_runs = [run_gmsh(args.threads, args.size_max, args.size_min)
               for _ in range(max(1, args.gmsh_repeat))]
    gm = min(gm_runs, key=lambda r: r["seconds"])
    gm["runs_s"] = [r["seconds"] for r in gm_runs]
    result["gmsh"] = gm

    if binary is not None:
        h = args.edge_length
        if h is None:
            h = match_edge_length(binary, gm["triangles_unique"], args.threads)

        def best_of(edge):
            runs = [run_aneumesh(binary, edge, args.threads) for _ in range(max(1, args.repeat))]
            best = min(runs, key=lambda r: r["seconds"])
            best["runs_s"] = [r["seconds"] for r in runs]
            return best

        an = best_of(h)
        result["aneumesh"] = an
        # The same nominal size as gmsh's (1 mm), whatever triangle count that gives.
        result["aneumesh_nominal"] = best_of(args.size_max)
        per_tri_gm = gm["seconds"] / gm["triangles_unique"]
        per_tri_an = an["seconds"] / an["triangles_unique"]
        result["per_triangle_time_ratio_gmsh_over_aneumesh"] = per_tri_gm / per_tri_an

    rows = [("gmsh " + str(result["gmsh_version"]), gm)]
    if "aneumesh" in result:
        rows.append((f"aneumesh (--edge-length {result['aneumesh']['edge_length']:g})",
                     result["aneumesh"]))
        rows.append((f"aneumesh (--edge-length {args.size_max:g}, nominal)",
                     result["aneumesh_nominal"]))
    print("== surface meshes (geometry + 2D) ==")
    head = f"{'tool':34} {'triangles':>10} {'per-region':>11} {'seconds':>9} {'triangles/s':>12}"
    print(head)
    print("-" * len(head))
    for name, r in rows:
        print(f"{name:34} {r['triangles_unique']:>10d} {r['triangles_per_region']:>11d} "
              f"{r['seconds']:>9.3f} {r['triangles_unique'] / r['seconds']:>12.0f}")
    print(f"gmsh: geometry {gm['geometry_s']:.3f} s + 2D mesh {gm['mesh_s']:.3f} s "
          f"(best of {len(gm['runs_s'])}); aneumesh: whole process, best of {args.repeat}")
    if "aneumesh" in result:
        print(f"per-triangle time ratio gmsh/aneumesh (matched counts): "
              f"{result['per_triangle_time_ratio_gmsh_over_aneumesh']:.2f}")
    print()


def volume_part(args, binary, result) -> None:
    runs = [run_gmsh_volume(args.threads, args.volume_size)
            for _ in range(max(1, args.gmsh_repeat))]
    gm = dict(min(runs, key=lambda r: r["seconds"]))
    gm["runs_s"] = [r["seconds"] for r in runs]
    vol = {"gmsh": gm}
    result["volume"] = vol
    if binary is not None:
        if args.volume_edge_length is not None and args.volume_segments is not None:
            edge, segments = args.volume_edge_length, args.volume_segments
        else:
            edge, segments, _ = match_volume_settings(binary, gm["tets"], args.threads)
        an = best_aneumesh_volume(binary, edge, segments, args.threads, args.repeat)
        vol["aneumesh"] = an
        vol["end_to_end_ratio_gmsh_over_aneumesh"] = gm["seconds"] / an["seconds"]
        vol["per_tet_ratio_gmsh_over_aneumesh"] = \
            (gm["seconds"] / gm["tets"]) / (an["seconds"] / an["tets"])


def tetgen_part(args, binary, result) -> None:
    vol = result.setdefault("volume", {})
    an = vol.get("aneumesh")
    if an is None:
        edge, segments = args.volume_edge_length or 2.0, args.volume_segments or 40
        an = best_aneumesh_volume(binary, edge, segments, args.threads, args.repeat)
        vol["aneumesh"] = an
    with tempfile.TemporaryDirectory(prefix="bench-tetgen-") as tmp:
        out = Path(tmp) / "out"
        run_aneumesh_volume(binary, an["edge_length"], an["segments"], args.threads,
                            formats="obj", keep=out)
        verts, tris = read_obj(out / "lumen.obj")
    tg = run_tetgen(verts, tris, an["tets"], args.tetgen_ratio, args.tetgen_repeat)
    tg["input"] = (f"aneumesh lumen.obj at --edge-length {an['edge_length']:g} "
                   f"--segments {an['segments']}")
    vol["tetgen"] = tg
    vol["per_tet_ratio_tetgen_over_aneumesh"] = \
        (tg["seconds"] / tg["tets"]) / (an["seconds"] / an["tets"])


def print_volume(result, args) -> None:
    vol = result.get("volume")
    if not vol:
        return
    print(f"== volume meshes (tets, {args.threads} threads) ==")
    head = (f"{'tool':46} {'tets':>9} {'seconds':>8} {'us/tet':>7} {'min dihedral':>13}")
    print(head)
    print("-" * len(head))
    gm, an, tg = vol.get("gmsh"), vol.get("aneumesh"), vol.get("tetgen")
    rows = []
    if gm:
        rows.append((f"gmsh {result.get('gmsh_version')} OCC+HXT, size {gm['size']:g}", gm))
    if an:
        rows.append((f"aneumesh --edge-length {an['edge_length']:g} --segments {an['segments']}",
                     an))
    if tg:
        rows.append((f"TetGen {tg['tetgen_version']} lumen only, {tg['switches']}", tg))
    for name, r in rows:
        print(f"{name:46} {r['tets']:>9d} {r['seconds']:>8.3f} "
              f"{1e6 * r['seconds'] / r['tets']:>7.2f} {r['min_dihedral_deg']:>12.2f}d")
    if gm:
        print(f"gmsh: geometry {gm['geometry_s']:.3f} + 2D {gm['mesh2d_s']:.3f} + 3D "
              f"{gm['mesh3d_s']:.3f} + write {gm['write_s']:.3f} s (best of {len(gm['runs_s'])}: "
              + ", ".join(f"{s:.2f}" for s in gm["runs_s"]) + ")")
    if an:
        print(f"aneumesh: whole process incl. writing binary mesh.msh, best of "
              f"{len(an['runs_s'])}; peak RSS {an['peak_rss_bytes'] / 2**20:.0f} MiB")
    if tg:
        print(f"TetGen: the tetrahedralize call only, best of {len(tg['runs_s'])}, "
              f"on {tg['surface_triangles']} surface triangles")
    if "end_to_end_ratio_gmsh_over_aneumesh" in vol:
        r1, r2 = vol["end_to_end_ratio_gmsh_over_aneumesh"], vol["per_tet_ratio_gmsh_over_aneumesh"]
        print(f"aneumesh vs gmsh end to end: {r1:.1f}x ({r2:.1f}x per tet) "
              f"[target >= 30x: {'met' if min(r1, r2) >= 30 else 'NOT met'}]; min dihedral "
              f"aneumesh {an['min_dihedral_deg']:.2f}, gmsh {gm['min_dihedral_deg']:.2f} deg")
    if "per_tet_ratio_tetgen_over_aneumesh" in vol:
        r = vol["per_tet_ratio_tetgen_over_aneumesh"]
        print(f"time per tet TetGen / aneumesh: {r:.1f}x "
              f"[target >= 3x: {'met' if r >= 3 else 'NOT met'}]")
    print()


def print_scaling(result) -> None:
    sc = result.get("scaling")
    if not sc:
        return
    print("== aneumesh scaling (--volume tet4 --binary --formats msh) ==")
    head = (f"{'target':>8} {'tets':>10} {'edge':>6} {'segs':>5} {'seconds':>8} {'us/tet':>7} "
            f"{'peak RSS MiB':>13} {'bytes/tet':>10} {'min dihedral':>13}")
    print(head)
    print("-" * len(head))
    for r in sc["runs"]:
        print(f"{r['target_tets']:>8.0e} {r['tets']:>10d} {r['edge_length']:>6g} "
              f"{r['segments']:>5d} {r['seconds']:>8.3f} {r['us_per_tet']:>7.3f} "
              f"{r['peak_rss_bytes'] / 2**20:>13.1f} {r['bytes_per_tet']:>10.0f} "
              f"{r['min_dihedral_deg']:>12.2f}d")
    print(f"time ~ tets^{sc['exponent']:.3f} (log-log least squares over all runs"
          + (f"; ^{sc['exponent_from_1e5']:.3f} from 1e5 tets up" if sc["exponent_from_1e5"]
             else "") + f"); peak RSS per tet at the largest: {sc['bytes_per_tet_largest']:.0f} B")
    print()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=os.environ.get("ANEUMESH_BIN",
                                                    str(ROOT / "target/release/aneumesh")),
                    help="aneumesh binary (default: $ANEUMESH_BIN or target/release/aneumesh)")
    ap.add_argument("--parts", default=",".join(PARTS),
                    help="comma separated parts to run: surface, volume, tetgen, scaling "
                         "(default: all)")
    ap.add_argument("--repeat", type=int, default=5, help="aneumesh runs, best taken (5)")
    ap.add_argument("--gmsh-repeat", type=int, default=3, help="gmsh runs, best taken (3)")
    ap.add_argument("--threads", type=int, default=2,
                    help="threads for both tools (gmsh General.NumThreads, aneumesh --threads)")
    ap.add_argument("--size-max", type=float, default=1.0,
                    help="surface part: gmsh Mesh.MeshSizeMax (1.0)")
    ap.add_argument("--size-min", type=float, default=0.5,
                    help="surface part: gmsh Mesh.MeshSizeMin (0.5)")
    ap.add_argument("--edge-length", type=float, default=None,
                    help="surface part: aneumesh --edge-length; default: searched to match gmsh")
    ap.add_argument("--volume-size", type=float, default=1.03,
                    help="volume part: gmsh Mesh.MeshSizeMax (1.03: about 165k tets; "
                         "MeshSizeMin is half)")
    ap.add_argument("--volume-edge-length", type=float, default=None,
                    help="volume part: aneumesh --edge-length (with --volume-segments; "
                         "default: both searched to match gmsh's tet count)")
    ap.add_argument("--volume-segments", type=int, default=None,
                    help="volume part: aneumesh --segments")
    ap.add_argument("--volume-wall-layers", type=int, default=1,
                    help="volume part: aneumesh --wall-layers (1, as gmsh's 1 mm mesh has)")
    ap.add_argument("--tetgen-ratio", type=float, default=1.2,
                    help="tetgen part: radius-edge bound q (1.2)")
    ap.add_argument("--tetgen-repeat", type=int, default=3, help="TetGen runs, best taken (3)")
    ap.add_argument("--scaling-targets", default="1e4,1e5,1e6,1e7",
                    help="scaling part: tet counts to aim at (1e4,1e5,1e6,1e7)")
    ap.add_argument("--scaling-repeat", type=int, default=3,
                    help="scaling part: runs per size, best taken (3; 2 from 5e6 tets up)")
    ap.add_argument("--gmsh-only", action="store_true",
                    help="skip aneumesh (and so the tetgen and scaling parts)")
    ap.add_argument("--json", metavar="FILE", help="also write the numbers as JSON ('-' = stdout)")
    args = ap.parse_args(argv)
    global VOLUME_WALL_LAYERS
    VOLUME_WALL_LAYERS = args.volume_wall_layers

    parts = [p.strip() for p in args.parts.split(",") if p.strip()]
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        ap.error(f"unknown part(s) {unknown}; choose from {', '.join(PARTS)}")

    binary = None
    if not args.gmsh_only:
        binary = Path(args.bin)
        if not binary.is_file():
            print(f"bench-peers: aneumesh binary not found at {binary}; build it with "
                  "`cargo build --release -p aneumesh-cli` or pass --gmsh-only", file=sys.stderr)
            return 1
        parts_needing_gmsh = {"surface", "volume"}
    else:
        parts = [p for p in parts if p in ("surface", "volume")]
        parts_needing_gmsh = set(parts)

    result = {"case": "AneuPy default idealized, layered (lumen, intima, media, adventitia)",
              "threads": args.threads, "parts": parts}
    if parts_needing_gmsh & set(parts):
        import gmsh as _g
        result["gmsh_version"] = getattr(_g, "__version__", None)

    if "surface" in parts:
        surface_part(args, binary, result)
    if "volume" in parts:
        volume_part(args, binary, result)
    if "tetgen" in parts:
        tetgen_part(args, binary, result)
    print_volume(result, args)
    if "scaling" in parts:
        targets = [float(t) for t in args.scaling_targets.split(",") if t.strip()]
        result["scaling"] = run_scaling(binary, targets, args.threads, args.scaling_repeat,
                                        min(2, args.scaling_repeat))
        print_scaling(result)

    if args.json:
        text = json.dumps(result, indent=2)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
