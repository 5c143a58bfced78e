"""OpenFOAM's own `checkMesh` (v1912, Debian's `openfoam` package) reads `--formats foam` as it
is written and reports `Mesh OK.`, with the patches, cell zones and face zones named by the
tags and regions, the cell count of report.json, and its volumes (metres: mm^3 * 1e-9).

The files are also parsed here, independently of aneumesh: every patch's type (`patch` for
inlets and outlets, `wall` otherwise), every face zone's orientation (`flipMap` turns it out
of the inner region), the upper-triangular face order. `splitMeshRegions -cellZones` splits a
mesh into one mesh per region. `--binary` holds the same mesh in OpenFOAM's binary format. scripts/test.sh installs `openfoam` when `checkMesh` is
missing; nothing is skipped here.
"""

from __future__ import annotations

import glob
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import DATA, VOLUME_COARSE, run, run_ok

FOAM_FILES = ["constant/polyMesh/" + f for f in
              ("points", "faces", "owner", "neighbour", "boundary", "cellZones", "faceZones")] \
    + ["system/controlDict", "system/fvSchemes", "system/fvSolution"]

# The region inside each interface tag (a face zone is oriented out of it).
INNER = {"lumen_wall": "lumen", "lumen_wall_inlet_extension": "lumen", "ilt_intima": "ilt", "ilt_wall": "ilt", "intima_media": "intima",
         "media_adventitia": "media"}

LAYERED_CAPS = [f"{r}_{e}" for r in ("intima", "media", "adventitia") for e in ("inlet", "outlet")]

# case: (arguments, patches, cell zones, face zones), the names as this test expects them.
CASES = {
    "tet4": (["idealized", "--volume", "tet4", *VOLUME_COARSE],
             ["outer_wall", "lumen_inlet", "lumen_outlet", *LAYERED_CAPS],
             ["lumen", "intima", "media", "adventitia"],
             ["lumen_wall", "intima_media", "media_adventitia"]),
    "hex8": (["idealized", "--volume", "hex8", *VOLUME_COARSE],
             ["outer_wall", "lumen_inlet", "lumen_outlet", *LAYERED_CAPS],
             ["lumen", "intima", "media", "adventitia"],
             ["lumen_wall", "intima_media", "media_adventitia"]),
    # A thick thrombus that ends before the necks: no ilt caps, the intima meets the lumen there.
    "ilt": (["idealized", "--config", DATA / "idealized" / "ilt.json", "--volume", "tet4",
             *VOLUME_COARSE],
            ["outer_wall", "lumen_inlet", "lumen_outlet", *LAYERED_CAPS],
            ["lumen", "ilt", "intima", "media", "adventitia"],
            ["lumen_wall", "ilt_intima", "intima_media", "media_adventitia"]),
    # A lumen boundary layer under a thrombus.
    "ilt-bl": (["idealized", "--wall-thickness-ilt", "3", "--volume", "tet4",
                "--bl-first-height", "0.1", *VOLUME_COARSE],
               ["outer_wall", "lumen_inlet", "lumen_outlet", *LAYERED_CAPS],
               ["lumen", "ilt", "intima", "media", "adventitia"],
               ["lumen_wall", "ilt_intima", "intima_media", "media_adventitia"]),
    # Hexahedra and wedges, a merged wall over a thrombus, and flow extensions.
    "hex8-wall-ilt": (["idealized", "--regions", "wall", "--wall-thickness-ilt", "3",
                       "--volume", "hex8", "--extend-inlet", "1", *VOLUME_COARSE],
                      ["outer_wall", "lumen_inlet", "lumen_outlet", "wall_inlet", "wall_outlet",
                       "outer_wall_inlet_extension"],
                      ["lumen", "ilt", "wall"],
                      ["lumen_wall", "ilt_wall", "lumen_wall_inlet_extension"]),
}


# --------------------------------------------------------------------------------------------
# Finding OpenFOAM


def _project_dirs() -> list[Path]:
    """Where OpenFOAM installs keep their `etc/controlDict`: Debian's package
    (/usr/share/openfoam), openfoam.com's packages (/usr/lib/openfoam/openfoamNNNN) and
    source builds (/opt, ~/OpenFOAM)."""
    pats = ["/usr/share/openfoam", "/usr/lib/openfoam/openfoam*", "/opt/openfoam*",
            "/opt/OpenFOAM*", os.path.expanduser("~/OpenFOAM/OpenFOAM-*")]
    found = [Path(p) for pat in pats for p in sorted(glob.glob(pat))]
    return [p for p in found if (p / "etc" / "controlDict").is_file()]


@pytest.fixture(scope="session")
def openfoam() -> dict:
    """The environment in which `checkMesh` runs: the caller's when it already works, else
    with WM_PROJECT_DIR pointed at the installation (Debian's binaries are on PATH but need
    it to find etc/controlDict), else what the installation's etc/bashrc sets."""
    env = dict(os.environ)
    dirs = _project_dirs()
    if shutil.which("checkMesh", path=env.get("PATH")):
        project = env.get("WM_PROJECT_DIR")
        if not (project and (Path(project) / "etc" / "controlDict").is_file()) and dirs:
            env["WM_PROJECT_DIR"] = str(dirs[0])
        return env
    for d in dirs:
        proc = subprocess.run(["bash", "-c", f". '{d}/etc/bashrc' >/dev/null 2>&1; env -0"],
                              capture_output=True, timeout=60)
        sourced = dict(kv.split("=", 1) for kv in proc.stdout.decode().split("\0") if "=" in kv)
        if shutil.which("checkMesh", path=sourced.get("PATH")):
            return sourced
    pytest.fail("OpenFOAM's checkMesh not found (on PATH or through an etc/bashrc under "
                "/usr/share/openfoam, /usr/lib/openfoam, /opt); scripts/test.sh installs the "
                "Debian package openfoam")


def foam_tool(env: dict, tool: str, case: Path, *args) -> str:
    proc = subprocess.run([tool, "-case", str(case), *map(str, args)], env=env, capture_output=True,
                          text=True, timeout=900, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, f"{tool} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


# --------------------------------------------------------------------------------------------
# Reading the files (our own parser of OpenFOAM's ASCII lists and dictionaries)


def _body(path: Path) -> str:
    """The file's text after its FoamFile header, comments removed."""
    text = path.read_text()
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    head = re.search(r"FoamFile\s*\{[^}]*\}", text)
    assert head, f"{path}: no FoamFile header"
    assert re.search(r"format\s+ascii;", head.group(0)), f"{path}: not ASCII"
    return text[head.end():]


def read_labels(path: Path) -> np.ndarray:
    body = _body(path)
    m = re.match(r"\s*(\d+)\s*\((.*)\)\s*$", body, flags=re.S)
    assert m, f"{path}: not a list"
    vals = np.array(m.group(2).split(), dtype=np.int64)
    assert len(vals) == int(m.group(1)), path
    return vals


def read_points(path: Path) -> np.ndarray:
    body = _body(path)
    n = int(body.split()[0])
    vals = re.findall(r"\(([^()]*)\)", body[body.index("(") + 1:])
    pts = np.array([v.split() for v in vals], dtype=np.float64)
    assert pts.shape == (n, 3), path
    return pts


def read_faces(path: Path) -> list[list[int]]:
    body = _body(path)
    n = int(body.split()[0])
    faces = [(int(k), [int(v) for v in vs.split()])
             for k, vs in re.findall(r"(\d+)\(([^()]*)\)", body[body.index("(") + 1:])]
    assert len(faces) == n and all(k == len(vs) for k, vs in faces), path
    return [vs for _, vs in faces]


def read_boundary(path: Path) -> list[dict]:
    body = _body(path)
    out = []
    for name, inner in re.findall(r"(\w+)\s*\{([^}]*)\}", body):
        d = dict(re.findall(r"(\w+)\s+([^;]+);", inner))
        out.append({"name": name, "type": d["type"], "nFaces": int(d["nFaces"]),
                    "startFace": int(d["startFace"])})
    assert len(out) == int(body.split()[0]), path
    return out


def read_zones(path: Path, labels: str) -> dict[str, dict]:
    body = _body(path)
    out = {}
    for name, inner in re.findall(r"(\w+)\s*\{([^}]*)\}", body):
        lists = {k: np.array(v.split(), dtype=np.int64)
                 for k, n, v in re.findall(r"(\w+)\s+List<\w+>\s*(\d+)\s*\(([^()]*)\)", inner)}
        assert re.search(r"type\s+\w+Zone;", inner), name
        out[name] = {"labels": lists[labels], "flip": lists.get("flipMap")}
    assert len(out) == int(body.split()[0]), path
    return out


# --------------------------------------------------------------------------------------------
# checkMesh's output


def check_mesh_ok(text: str) -> None:
    assert "\nMesh OK.\n" in text and "***" not in text and "Failed" not in text, text


def check_table(text: str, heading: str, names: list[str]) -> list[list[str]]:
    """The rows of one of checkMesh's tables (`Patch`, `FaceZone`, `CellZone`), which must
    name `names` in this order, as (name, *columns). A long name runs into the next column
    (`outer_wall_inlet_extension160`), so rows are split after the expected name."""
    m = re.search(rf"\n\s+{heading}\s+[^\n]*\n(.*?)\n\s*\n", text, flags=re.S)
    assert m, f"no {heading} table in checkMesh's output:\n{text}"
    rows = [row.strip() for row in m.group(1).splitlines()]
    assert len(rows) == len(names), (rows, names)
    out = []
    for row, name in zip(rows, names):
        rest = row[len(name):]
        assert row.startswith(name) and rest.lstrip()[:1].isdigit(), (row, name)
        out.append([name, *rest.split()])
    return out


def stat(text: str, key: str) -> float:
    m = re.search(rf"{key}\s*[:=]\s*([-+0-9.eE]+)", text)
    assert m, f"{key} not in checkMesh's output:\n{text}"
    return float(m.group(1).rstrip("."))


# --------------------------------------------------------------------------------------------
# Tests


@pytest.fixture(scope="module", params=list(CASES))
def foam_case(request, tmp_path_factory, openfoam):
    args, patches, cell_zones, face_zones = CASES[request.param]
    out = tmp_path_factory.mktemp("foam") / request.param
    case = run_ok([*args, "--formats", "foam"], out)
    log = foam_tool(openfoam, "checkMesh", out)
    return case, log, (patches, cell_zones, face_zones)


def test_check_mesh_says_ok_with_the_names_counts_and_volumes(foam_case):
    case, log, (patches, cell_zones, face_zones) = foam_case
    check_mesh_ok(log)
    check_table(log, "Patch", patches)
    check_table(log, "FaceZone", face_zones)
    zones = check_table(log, "CellZone", cell_zones)
    vm = case.report["volume_mesh"]
    assert int(stat(log, "cells")) == vm["cells"]
    assert int(stat(log, "points")) == vm["nodes"]
    # checkMesh prints 6 significant digits; metres^3 = mm^3 * 1e-9.
    assert stat(log, "Total volume") == pytest.approx(vm["total_volume"] * 1e-9, rel=1e-5)
    want = {r["name"]: r for r in vm["regions"]}
    for name, cells, _points, volume, *_ in zones:
        assert int(cells) == want[name]["cells"], name
        assert float(volume) == pytest.approx(want[name]["volume"] * 1e-9, rel=1e-5), name
    assert sorted(case.report["volume_mesh"]["files"]) == sorted(FOAM_FILES)


def test_files_order_patch_types_and_zone_orientation(foam_case):
    case, _log, (patches, cell_zones, face_zones) = foam_case
    mesh = case.out / "constant" / "polyMesh"
    points = read_points(mesh / "points")
    faces = read_faces(mesh / "faces")
    owner, neighbour = read_labels(mesh / "owner"), read_labels(mesh / "neighbour")
    n_int = len(neighbour)
    # Upper-triangular: owner < neighbour, sorted by (owner, neighbour).
    assert np.all(owner[:n_int] < neighbour)
    key = owner[:n_int].astype(np.int64) * (len(owner) + 1) + neighbour
    assert np.all(np.diff(key) >= 0)
    # Patches: consecutive after the internal faces, inlets and outlets `patch`, others `wall`.
    boundary = read_boundary(mesh / "boundary")
    assert [p["name"] for p in boundary] == patches
    start = n_int
    for p in boundary:
        assert p["startFace"] == start, p
        start += p["nFaces"]
        want = "patch" if re.search(r"_(inlet|outlet)$", p["name"]) else "wall"
        assert p["type"] == want, p
    assert start == len(faces) == len(owner)
    # Cells are in millimetres / 1000: the bounding box is that of the surfaces.
    assert 0.05 < np.ptp(points[:, 2]) < 0.2
    # Cell zones partition the cells; each face zone's back side (owner unless flipped) lies
    # in the region it encloses.
    cz = read_zones(mesh / "cellZones", "cellLabels")
    assert list(cz) == cell_zones
    region = np.full(case.report["volume_mesh"]["cells"], -1)
    for i, name in enumerate(cz):
        assert np.all(region[cz[name]["labels"]] == -1)
        region[cz[name]["labels"]] = i
    assert np.all(region >= 0)
    # Cell centres: the mean of each cell's face centroids (inside a convex cell).
    fc = np.array([points[v].mean(axis=0) for v in faces])
    centre = np.zeros((len(region), 3))
    count = np.zeros(len(region))
    for cells in (owner, neighbour):
        np.add.at(centre, cells, fc[:len(cells)])
        np.add.at(count, cells, 1)
    centre /= count[:, None]
    fz = read_zones(mesh / "faceZones", "faceLabels")
    assert list(fz) == face_zones
    names = list(cz)
    for name, z in fz.items():
        f, flip = z["labels"], z["flip"].astype(bool)
        assert len(f) == len(flip) and np.all(f < n_int), name
        back = np.where(flip, neighbour[f], owner[f])
        front = np.where(flip, owner[f], neighbour[f])
        assert np.all(region[back] == names.index(INNER[name])), name
        assert np.all(region[front] != names.index(INNER[name])), name
        # And the zone's normal (the face's by the right-hand rule, turned where flipped)
        # points from the back cell's centre towards the front cell's.
        tri = np.array([faces[i][:3] for i in f])
        n = np.cross(points[tri[:, 1]] - points[tri[:, 0]], points[tri[:, 2]] - points[tri[:, 0]])
        n[flip] *= -1
        assert np.all(np.einsum("ij,ij->i", n, centre[front] - centre[back]) > 0), name


def test_zones_split_into_region_meshes(tmp_path, openfoam):
    """`splitMeshRegions -cellZones` makes one mesh per region, and each passes checkMesh."""
    out = tmp_path / "split"
    run_ok(["idealized", "--regions", "wall", "--volume", "hex8", *VOLUME_COARSE,
            "--formats", "foam"], out)
    foam_tool(openfoam, "splitMeshRegions", out, "-cellZones", "-overwrite")
    for region in ("lumen", "wall"):
        assert (out / "constant" / region / "polyMesh" / "faces").is_file(), region
        log = foam_tool(openfoam, "checkMesh", out, "-region", region)
        check_mesh_ok(log)
        # The split adds the interface as a patch on each side (named by OpenFOAM).
        table = re.search(r"\n\s+Patch\s+[^\n]*\n(.*?)\n\s*\n", log, flags=re.S).group(1)
        names = [row.split()[0] for row in table.splitlines()]
        assert f"{region}_inlet" in names and f"{region}_outlet" in names, names


@pytest.mark.parametrize("volume", ["tet4", "hex8"])
def test_default_resolution_is_ok(tmp_path, openfoam, volume):
    """The default case as shipped (about 1.4 million tets, or 0.39 million hexahedra and
    wedges)."""
    out = tmp_path / "default"
    case = run_ok(["idealized", "--volume", volume, "--formats", "foam"], out)
    log = foam_tool(openfoam, "checkMesh", out)
    check_mesh_ok(log)
    assert int(stat(log, "cells")) == case.report["volume_mesh"]["cells"]
    assert stat(log, "Total volume") == pytest.approx(
        case.report["volume_mesh"]["total_volume"] * 1e-9, rel=1e-5)


def test_same_bytes_on_any_thread_count_and_runs_replace_each_other(tmp_path):
    coarse = ["--edge-length", "4", "--segments", "16", "--formats", "foam"]
    args = ["idealized", "--volume", "tet4", *coarse]
    a = run_ok([*args, "--threads", "1"], tmp_path / "a")
    b = run_ok([*args, "--threads", "2"], tmp_path / "b")
    for f in FOAM_FILES:
        assert (a.out / f).read_bytes() == (b.out / f).read_bytes(), f
    # A run into an earlier foam run replaces it (its sub-folders are the run's own) ...
    run_ok(["idealized", "--volume", "hex8", *coarse], tmp_path / "a")
    run_ok(["idealized", "--formats", "stl"], tmp_path / "a")
    assert not (tmp_path / "a" / "constant").exists()
    # ... but not when a user added a file to them.
    run_ok(args, tmp_path / "a")
    (tmp_path / "a" / "constant" / "polyMesh" / "mine").write_text("user")
    proc = run([*args, "--out", tmp_path / "a"])
    assert proc.returncode == 2 and "constant" in proc.stderr, proc.stderr


def read_binary(path: Path, dtype: str, per: int = 1) -> list[np.ndarray]:
    """The lists of a binary OpenFOAM file (`arch "LSB;label=32;scalar=64"`): after the
    header, each a count line and, unless empty, the values' bytes in parentheses (`per`
    values of `dtype` per item: 3 for a vector)."""
    data = path.read_bytes()
    head = re.search(rb"FoamFile\s*\{[^}]*\}", data)
    assert b"format      binary;" in head.group(0) and b'"LSB;label=32;scalar=64"' in head.group(0)
    rest = re.sub(rb"^(\s*//[^\n]*\n|\s+)*", b"", data[head.end():], count=1)
    out, width = [], np.dtype(dtype).itemsize * per
    while rest.strip():
        m = re.match(rb"\s*(\d+)\n", rest)
        n = int(m.group(1))
        rest = rest[m.end():]
        if n:
            assert rest[:1] == b"(" and rest[1 + width * n:2 + width * n] == b")", path
            out.append(np.frombuffer(rest[1:1 + width * n], dtype=dtype))
            rest = rest[2 + width * n:]
        else:
            out.append(np.zeros(0, dtype=dtype))
    return out


def test_binary_is_the_same_mesh_and_ok(tmp_path, openfoam):
    """`--binary`: points, faces, owner and neighbour in OpenFOAM's binary format hold the
    ASCII files' mesh exactly, and checkMesh reads them."""
    args = ["idealized", "--wall-thickness-ilt", "3", "--volume", "hex8", "--regions", "wall",
            *VOLUME_COARSE, "--formats", "foam"]
    a = run_ok(args, tmp_path / "ascii").out / "constant" / "polyMesh"
    out = tmp_path / "binary"
    b = run_ok([*args, "--binary"], out).out / "constant" / "polyMesh"
    (points,) = read_binary(b / "points", "<f8", per=3)
    assert np.array_equal(points.reshape(-1, 3), read_points(a / "points"))
    offsets, nodes = read_binary(b / "faces", "<i4")
    assert [list(nodes[i:j]) for i, j in zip(offsets[:-1], offsets[1:])] == read_faces(a / "faces")
    for f in ("owner", "neighbour"):
        (labels,) = read_binary(b / f, "<i4")
        assert np.array_equal(labels, read_labels(a / f)), f
    for f in ("boundary", "cellZones", "faceZones"):
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    log = foam_tool(openfoam, "checkMesh", out)
    check_mesh_ok(log)
    check_table(log, "FaceZone", ["lumen_wall", "ilt_wall"])


def test_tet10_is_refused(tmp_path):
    out = tmp_path / "t10"
    proc = run(["idealized", "--volume", "tet10", "--formats", "msh,foam", "--out", out])
    assert proc.returncode == 2, proc.stderr
    assert "formats = foam" in proc.stderr and "tet10" in proc.stderr and "linear" in proc.stderr
    assert not out.exists()
