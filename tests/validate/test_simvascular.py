"""`aneumesh simvascular`: SimVascular paths (.pth) and segmentations (.ctgr), written here by
svfiles.py, to a lumen (optionally with a wall).

Vessels: a straight one with an aneurysm-like bulge, a bent one (the path on a quarter arc,
every contour in the plane normal to the arc's tangent there) and a tapered one (on an oblique
line, radii shrinking, contour centres a little off the path), each path running past its first
and last contours; the contours are circles, ellipses (rotated too) and wavy curves, with their
points in either direction and starting anywhere. Checked: every case is valid (closed,
oriented, manifold3d, as every mode); the lumen passes through every contour (its slice by the
contour's plane has the contour polygon's area within 0.5%); cm input is the mm model scaled
by 10; the lumen's volume agrees with an independent ruled loft of the same contours; a wall
has the annulus' volume; every bad input exits 2 naming what is wrong and writes nothing; a
project folder with one vessel builds the same bytes as the two files, with two it is refused.
"""

from __future__ import annotations

import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from conftest import assert_valid_case, rel, run, run_ok, signed_volume
from svfiles import write_ctgr, write_pth
from test_patient_z import section_area

# Sampling used by most runs: 96 rays around. The contours have 128 points (256 where an
# analytic volume is compared), so the surface, which samples each contour at 96 ray
# directions from its centre (its vertices on the contour's edges), has the contour polygon's
# area to within the 96-gon's deficit, 1 - sin(2 pi / 96) 96 / (2 pi) = 0.07% for a circle
# (less than 0.2% for the wavy ones): well inside the 0.5% the slices are held to.
SEGMENTS = 96
NPTS = 128
RUN = ["--segments", str(SEGMENTS), "--formats", "stl,obj,vtp"]


# --------------------------------------------------------------------------------------------
# Vessels


@dataclass
class Vessel:
    pos: np.ndarray                 # (M, 3) path points
    tan: np.ndarray                 # (M, 3) unit tangents
    rot: np.ndarray                 # (M, 3) unit in-plane reference directions (parallel transported)
    contours: list = field(default_factory=list)   # svfiles.write_ctgr dicts

    def scaled(self, k: float) -> "Vessel":
        cs = [dict(c, points=c["points"] * k,
                   path_point=dict(c["path_point"], pos=np.asarray(c["path_point"]["pos"]) * k))
              for c in self.contours]
        return Vessel(self.pos * k, self.tan.copy(), self.rot.copy(), cs)

    def write(self, folder: Path, stem="aorta", **kw) -> tuple[Path, Path]:
        folder.mkdir(parents=True, exist_ok=True)
        pth, ctgr = folder / f"{stem}.pth", folder / f"{stem}.ctgr"
        write_pth(pth, self.pos, self.tan, self.rot, name=stem)
        write_ctgr(ctgr, stem, self.contours, **kw)
        return pth, ctgr

    def add_contour(self, i: int, radius, *, n=NPTS, reverse=False, start=0, center=(0.0, 0.0), **extra):
        """A contour at path point i: pos + (cu + r(a) cos a) rot + (cv + r(a) sin a) side,
        a = 2 pi j / n, listed clockwise if `reverse`, starting at point `start`."""
        side = np.cross(self.tan[i], self.rot[i])
        a = 2 * np.pi * np.arange(n) / n
        r = radius(a)
        pts = self.pos[i] + (center[0] + r * np.cos(a))[:, None] * self.rot[i] \
            + (center[1] + r * np.sin(a))[:, None] * side
        if reverse:
            pts = pts[::-1]
        pts = np.roll(pts, -start, axis=0)
        self.contours.append(dict(
            {"id": len(self.contours),
             "path_point": {"id": i, "pos": self.pos[i], "tangent": self.tan[i], "rotation": self.rot[i]},
             "points": pts}, **extra))

    def polygon_area(self, k: int) -> float:
        """The k-th contour polygon's area in its own plane."""
        c = self.contours[k]
        i = c["path_point"]["id"]
        u, v = self.rot[i], np.cross(self.tan[i], self.rot[i])
        p = c["points"] - self.pos[i]
        x, y = p @ u, p @ v
        return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def circle(r):
    return lambda a: np.full_like(a, r)


def ellipse(r, ratio, angle=0.0):
    """The ellipse of area pi r^2 and axis ratio `ratio`, its major axis at `angle`: r(a) in
    polar form about its centre."""
    ea, eb = r / np.sqrt(ratio), r * np.sqrt(ratio)
    return lambda a: 1.0 / np.sqrt((np.cos(a - angle) / ea) ** 2 + (np.sin(a - angle) / eb) ** 2)


def wavy(r, amp=0.06, lobes=5):
    return lambda a: r * (1.0 + amp * np.cos(lobes * a))


def mixed_shape(k: int, r: float):
    """Contour k's shape: circles, ellipses (one rotated) and wavy curves in turn."""
    return [circle(r), ellipse(r, 0.8), wavy(r), ellipse(r, 0.85, np.pi / 6)][k % 4]


def mixed_order(k: int) -> dict:
    """Contour k's point order: every third reversed, the start rotated by 37 k points."""
    return {"reverse": k % 3 == 1, "start": (37 * k) % NPTS}


def straight(r_of_z=lambda z: 8.0 + 3.0 * np.sin(np.pi * z / 100.0) ** 2, shapes=True, dz=5.0):
    """Along z, path points every mm from -10 to 110 mm, contours from z = 0 to 100 every dz."""
    z = np.arange(-10.0, 110.0 + 0.5, 1.0)
    m = len(z)
    pos = np.column_stack([np.zeros(m), np.zeros(m), z])
    ves = Vessel(pos, np.tile([0.0, 0.0, 1.0], (m, 1)), np.tile([1.0, 0.0, 0.0], (m, 1)))
    for k, zc in enumerate(np.arange(0.0, 100.0 + 1e-9, dz)):
        i = int(np.argmin(abs(z - zc)))
        r = r_of_z(zc)
        ves.add_contour(i, mixed_shape(k, r) if shapes else circle(r), **(mixed_order(k) if shapes else {}))
    return ves


def bent():
    """A quarter arc of radius 80 mm in the xz-plane, 91 path points; contours at every 5th
    point from the 5th to the 85th (17 contours, 6.98 mm apart), radius 7 mm with a bulge."""
    R, m = 80.0, 91
    t = (np.pi / 2) * np.arange(m) / (m - 1)
    pos = np.column_stack([R * (1 - np.cos(t)), np.zeros(m), R * np.sin(t)])
    tan = np.column_stack([np.sin(t), np.zeros(m), np.cos(t)])
    rot = np.column_stack([np.cos(t), np.zeros(m), -np.sin(t)])     # parallel transported
    ves = Vessel(pos, tan, rot)
    for k, i in enumerate(range(5, 86, 5)):
        u = (i - 5) / 80.0
        ves.add_contour(i, mixed_shape(k, 7.0 + 2.5 * np.sin(np.pi * u) ** 2), **mixed_order(k))
    return ves


def tapered():
    """On the oblique line through the origin along (1, 2, 6), path points every 0.5 mm over
    90 mm, contours every 5 mm from 5 to 85 mm, radius 10 -> 5 mm, their centres up to 0.6 mm
    off the path."""
    d = np.array([1.0, 2.0, 6.0])
    d /= np.linalg.norm(d)
    ref = np.cross(d, [0.0, 1.0, 0.0])
    ref /= np.linalg.norm(ref)
    s = np.arange(0.0, 90.0 + 1e-9, 0.5)
    m = len(s)
    ves = Vessel(s[:, None] * d, np.tile(d, (m, 1)), np.tile(ref, (m, 1)))
    for k, sc in enumerate(np.arange(5.0, 85.0 + 1e-9, 5.0)):
        i = int(np.argmin(abs(s - sc)))
        u = (sc - 5.0) / 80.0
        ves.add_contour(i, mixed_shape(k, 10.0 - 5.0 * u), center=(0.6 * np.sin(3 * u), 0.4 * np.cos(2 * u)),
                        **mixed_order(k))
    return ves


VESSELS = {"straight": straight, "bent": bent, "tapered": tapered}


# --------------------------------------------------------------------------------------------
# Independent measures


def slice_area(v, t, origin, n) -> float:
    """section_area of the triangles the plane actually crosses (the same result, faster)."""
    d = (v - origin) @ n
    dt = d[t]
    crossing = (dt.min(axis=1) < 0) & (dt.max(axis=1) > 0)
    return section_area(v, t[crossing], origin, n)


def ruled_loft_volume(ves: Vessel, m: int = 256) -> float:
    """The volume of the linear loft of the contours: each contour resampled at m rays from its
    area centroid, at angles 2 pi i / m from its path point's rotation vector counter-clockwise
    about the tangent (one start and one orientation for all, whatever the file's order),
    consecutive rings joined by ruled quads (two triangles each), the ends capped by fans."""
    rings, centres = [], []
    ang = 2 * np.pi * np.arange(m) / m
    dirs = np.column_stack([np.cos(ang), np.sin(ang)])
    for c in ves.contours:
        i = c["path_point"]["id"]
        u, w = ves.rot[i], np.cross(ves.tan[i], ves.rot[i])
        p = c["points"] - ves.pos[i]
        q = np.column_stack([p @ u, p @ w])
        q1 = np.roll(q, -1, axis=0)
        cr = q[:, 0] * q1[:, 1] - q[:, 1] * q1[:, 0]
        area = 0.5 * cr.sum()
        cen = ((q + q1) * cr[:, None]).sum(axis=0) / (6 * area)
        a, b = q - cen, q1 - cen
        # ray t * dir meets edge a + s (b - a): solve [dir, a - b] [t, s] = a for every pair
        e = a - b
        det = dirs[:, None, 0] * e[None, :, 1] - dirs[:, None, 1] * e[None, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            tt = (a[None, :, 0] * e[None, :, 1] - a[None, :, 1] * e[None, :, 0]) / det
            ss = (dirs[:, None, 0] * a[None, :, 1] - dirs[:, None, 1] * a[None, :, 0]) / det
        # (a ray through a vertex meets both its edges, at the same distance)
        ok = (ss >= -1e-9) & (ss <= 1 + 1e-9) & (tt > 0)
        t = np.where(ok, tt, np.inf).min(axis=1)
        assert np.all(np.isfinite(t)) and np.all(np.where(ok, tt, t[:, None]) - t[:, None] < 1e-9), \
            "reference resampling: contour not star-shaped about its centroid"
        xy = cen + t[:, None] * dirs
        rings.append(ves.pos[i] + xy[:, :1] * u + xy[:, 1:] * w)
        centres.append(ves.pos[i] + cen[0] * u + cen[1] * w)
    K = len(rings)
    pts = np.vstack(rings + [np.array(centres[0]), np.array(centres[-1])])
    idx = lambda k, j: k * m + (j % m)  # noqa: E731
    tris = []
    for k in range(K - 1):
        for j in range(m):
            a, b, c, d = idx(k, j), idx(k, j + 1), idx(k + 1, j + 1), idx(k + 1, j)
            tris += [(a, b, c), (a, c, d)]
    c0, c1 = K * m, K * m + 1
    for j in range(m):
        tris.append((c0, idx(0, j + 1), idx(0, j)))
        tris.append((c1, idx(K - 1, j), idx(K - 1, j + 1)))
    return abs(signed_volume(pts, np.asarray(tris)))


def args_for(pth, ctgr, *extra):
    return ["simvascular", "--path", pth, "--segmentations", ctgr, *RUN, *extra]


def assert_refused(proc, out: Path, *needles):
    """Exit 2, no panic, every needle (a regex) in the message, nothing written."""
    msg = proc.stderr
    assert proc.returncode == 2, (proc.returncode, msg)
    assert "panicked" not in msg, msg
    for nd in needles:
        assert re.search(nd, msg, re.IGNORECASE), (nd, msg)
    assert not out.exists() or not any(out.iterdir()), sorted(p.name for p in out.iterdir())


# --------------------------------------------------------------------------------------------
# Builds


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """Each vessel written and built once (in mm)."""
    cache = {}

    def get(name):
        if name not in cache:
            tmp = tmp_path_factory.mktemp(f"sv_{name}")
            ves = VESSELS[name]()
            pth, ctgr = ves.write(tmp / "in")
            cache[name] = (ves, run_ok(args_for(pth, ctgr), tmp / "out"), pth, ctgr)
        return cache[name]

    return get


@pytest.mark.parametrize("name", list(VESSELS))
def test_valid_and_reported(built, name):
    ves, case, pth, ctgr = built(name)
    assert_valid_case(case)
    assert case.region_names == ["lumen"]
    rep = case.report
    assert rep["mode"] == "simvascular"
    inp = rep["inputs"]
    assert inp["units"] == "mm" and inp["scale_to_mm"] == 1 and inp["wall_thickness"] is None, inp
    assert inp["contours"] == len(ves.contours) and inp["path_points"] == len(ves.pos), inp
    assert str(pth) in str(inp["path"]) or Path(inp["path"]).name == pth.name, inp
    assert str(ctgr) in str(inp["segmentations"]) or Path(inp["segmentations"]).name == ctgr.name, inp
    s = np.asarray(rep["loft"]["station_arc_lengths"])
    assert len(s) == len(ves.contours) and np.all(np.diff(s) > 0), s
    # The stations are the contours, at the arc lengths of their path points from the first
    # contour's (the path is cut there): exact on the straight line, the arc's chords (a
    # relative 1 - sinc of 1 degree, 1.3e-5, short of the arc) on the bend.
    ids = [c["path_point"]["id"] for c in ves.contours]
    seg = np.linalg.norm(np.diff(ves.pos, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(seg)])[ids]
    np.testing.assert_allclose(s - s[0], along - along[0], rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("name", list(VESSELS))
def test_lumen_passes_through_every_contour(built, name):
    ves, case, _, _ = built(name)
    v, t = case.obj("lumen")
    K = len(ves.contours)
    for k, c in enumerate(ves.contours):
        i = c["path_point"]["id"]
        n = ves.tan[i]
        # The station's ring lies in the contour's plane itself: cut a hair beside it, into the
        # lumen at the two ends (the caps lie in the end contours' planes).
        eps = {0: 1e-7, K - 1: -1e-7}.get(k, 1e-7)
        got = slice_area(v, t, ves.pos[i] + eps * n, n)
        want = ves.polygon_area(k)
        assert abs(got / want - 1) < 0.005, (name, k, got, want)


@pytest.mark.parametrize("name", list(VESSELS))
def test_path_is_cut_at_the_end_contours(built, name):
    """The lumen lies between the first and last contours' planes (the path runs on past them),
    its caps in them (to round-off)."""
    ves, case, _, _ = built(name)
    v, _ = case.obj("lumen")
    first, last = (ves.contours[j]["path_point"]["id"] for j in (0, -1))
    lo = (v - ves.pos[first]) @ ves.tan[first]
    hi = (v - ves.pos[last]) @ ves.tan[last]
    assert abs(lo.min()) < 1e-9 and abs(hi.max()) < 1e-9, (lo.min(), hi.max())


@pytest.mark.parametrize("name", list(VESSELS))
def test_volume_agrees_with_a_ruled_loft(built, name):
    """The lumen and a linear ruled loft of the same contours (ruled_loft_volume) pass through
    the same rings; between them the smooth loft interpolates the radii with a C1 spline
    where the ruled one joins them linearly. With contours 5-7 mm apart on radii that bulge by
    2.5-3 mm over 100 mm (r'' at most 3 * 2 pi^2 / 100^2 = 0.006 / mm), linear interpolation
    is off by at most h^2 r'' / 8 = 0.04 mm, on average a third of that, about 0.15% of the
    area; the ray sampling (96 rays here, 256 there) adds under 0.2%, the chords of the bend
    (7 mm on a radius of 80) 0.05%. The same stations through the sections mode differ from
    the ruled loft by 0.03-0.1%; 0.5% bounds the sum above with room to spare, while a loft
    that missed a contour, mis-scaled a section or misplaced one along the path would be off
    by a percent or more."""
    ves, case, _, _ = built(name)
    ours = case.region("lumen")["volume"]
    ref = ruled_loft_volume(ves)
    assert rel(ours, ref) < 0.005, (name, ours, ref, rel(ours, ref))
    loft = case.region("lumen").get("loft_volume")
    if loft is not None:
        assert rel(loft, ref) < 0.005, (name, loft, ref)


def test_units_cm(tmp_path):
    """cm input: every coordinate times 10. The same geometry in mm and in cm/10 builds the
    same model; the mm numbers read as cm build it 10 times larger (with the edge length
    scaled too, so the grid is the same: volume 1000 times, 1e-6 relative)."""
    ves = straight()
    mm = run_ok(args_for(*ves.write(tmp_path / "mm")), tmp_path / "out_mm")
    cm_files = ves.scaled(0.1).write(tmp_path / "cm")
    cm = run_ok(args_for(*cm_files, "--units", "cm"), tmp_path / "out_cm")
    assert_valid_case(cm)
    inp = cm.report["inputs"]
    assert inp["units"] == "cm" and inp["scale_to_mm"] == 10, inp
    assert rel(cm.region("lumen")["volume"], mm.region("lumen")["volume"]) < 1e-6
    # The same vertices on the vessel's side, in the same order. The caps' interior points
    # (a 2D mesh of each end section) may come out differently from inputs that differ by
    # round-off (x 0.1 x 10), so only their count and plane are compared.
    a, b = mm.obj("lumen")[0], cm.obj("lumen")[0]
    assert a.shape == b.shape
    side = (a[:, 2] > 1e-6) & (a[:, 2] < 100 - 1e-6)
    assert side.sum() > len(a) // 2 and np.abs(a[side] - b[side]).max() < 1e-9, np.abs(a[side] - b[side]).max()
    assert np.all((b[~side, 2] < 1e-9) | (b[~side, 2] > 100 - 1e-9))
    np.testing.assert_allclose(cm.report["loft"]["station_arc_lengths"],
                               mm.report["loft"]["station_arc_lengths"], rtol=1e-9, atol=1e-9)
    big = run_ok(args_for(*ves.write(tmp_path / "mm_as_cm"), "--units", "cm", "--edge-length", "10"),
                 tmp_path / "out_big")
    ratio = big.region("lumen")["volume"] / mm.region("lumen")["volume"]
    assert abs(ratio / 1000.0 - 1) < 1e-6, ratio
    np.testing.assert_allclose(big.report["loft"]["station_arc_lengths"],
                               10 * np.asarray(mm.report["loft"]["station_arc_lengths"]), rtol=1e-9, atol=1e-9)


def test_wall_thickness(tmp_path):
    """A straight circular vessel, radius 8 mm, 100 mm long, wall 1.5 mm: the wall region has
    the annulus' volume pi ((r + T)^2 - r^2) L, scaled by the 96-gon's area factor
    sin(2 pi / 96) 96 / (2 pi) (the surface's rings are 96-gons); the contours have 256 points,
    whose chords put the lumen's rays at most r (1 - cos(pi / 256)) = 0.0006 mm inside the
    circle, 1e-4 of the wall's volume. Held to 0.1%."""
    r, T, L = 8.0, 1.5, 100.0
    z = np.arange(0.0, L + 1e-9, 1.0)
    m = len(z)
    ves = Vessel(np.column_stack([np.zeros(m), np.zeros(m), z]), np.tile([0.0, 0.0, 1.0], (m, 1)),
                 np.tile([0.0, 1.0, 0.0], (m, 1)))
    for k, i in enumerate(range(0, m, 10)):
        ves.add_contour(i, circle(r), n=256, reverse=k % 2 == 1, start=11 * k)
    case = run_ok(args_for(*ves.write(tmp_path / "in"), "--wall-thickness", str(T)), tmp_path / "out")
    assert_valid_case(case)
    assert case.region_names == ["lumen", "wall"]
    assert case.report["inputs"]["wall_thickness"] == T
    f = np.sin(2 * np.pi / SEGMENTS) * SEGMENTS / (2 * np.pi)
    want_wall = np.pi * ((r + T) ** 2 - r ** 2) * L * f
    want_lumen = np.pi * r * r * L * f
    assert rel(case.region("wall")["volume"], want_wall) < 1e-3, (case.region("wall")["volume"], want_wall)
    assert rel(case.region("lumen")["volume"], want_lumen) < 1e-3, (case.region("lumen")["volume"], want_lumen)


def test_volume_mesh_and_extensions(tmp_path):
    """The common flags work in this mode too: a tet4 mesh of lumen and wall, extended ends."""
    ves = bent()
    pth, ctgr = ves.write(tmp_path / "in")
    proc = run(["simvascular", "--path", pth, "--segmentations", ctgr, "--wall-thickness", "1.5",
                "--volume", "tet4", "--edge-length", "2", "--segments", "32", "--formats", "vtu,stl",
                "--extend-inlet", "1", "--extend-outlet", "1", "--out", tmp_path / "out"])
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "mesh.vtu").is_file() and (tmp_path / "out" / "lumen.stl").is_file()


# --------------------------------------------------------------------------------------------
# Project folders


def test_project_folder_builds_the_same(tmp_path):
    ves = tapered()
    pth, ctgr = ves.write(tmp_path / "files")
    proj = tmp_path / "proj"
    for sub, f in (("Paths", pth), ("Segmentations", ctgr)):
        (proj / sub).mkdir(parents=True)
        shutil.copy(f, proj / sub / f.name)
    a = run_ok(args_for(pth, ctgr), tmp_path / "a")
    b = run_ok(["simvascular", "--project", proj, *RUN], tmp_path / "b")
    assert b.report["mode"] == "simvascular"
    assert b.report["inputs"]["contours"] == len(ves.contours)
    assert (tmp_path / "a" / "lumen.stl").read_bytes() == (tmp_path / "b" / "lumen.stl").read_bytes()


def test_project_folder_with_two_vessels_is_refused(tmp_path):
    proj = tmp_path / "proj"
    for stem, ves in (("aorta", straight()), ("iliac", straight(lambda z: 4.0).scaled(0.5))):
        pth, ctgr = ves.write(tmp_path / stem, stem=stem)
        for sub, f in (("Paths", pth), ("Segmentations", ctgr)):
            (proj / sub).mkdir(parents=True, exist_ok=True)
            shutil.copy(f, proj / sub / f.name)
    out = tmp_path / "out"
    proc = run(["simvascular", "--project", proj, *RUN, "--out", out])
    assert_refused(proc, out, r"one vessel|branch")


# --------------------------------------------------------------------------------------------
# Refusals


def damaged(tmp_path, edit) -> tuple[Path, Path]:
    """A straight vessel whose contours `edit` (a function of the contour list) changes."""
    ves = straight()
    edit(ves)
    return ves.write(tmp_path / "in")


def test_xml_that_does_not_parse(tmp_path):
    pth, ctgr = straight().write(tmp_path / "in")
    for bad, name in ((pth, "broken.pth"), (ctgr, "broken.ctgr")):
        broken = tmp_path / "in" / name
        text = bad.read_text()
        broken.write_text(text[: len(text) // 2])   # cut in the middle of an element
        files = (broken, ctgr) if bad is pth else (pth, broken)
        out = tmp_path / f"out_{name}"
        assert_refused(run([*args_for(*files), "--out", out]), out, re.escape(name))
        broken.write_text(text.replace("<path_point", "<path_point <", 1) if bad is pth
                          else text.replace('closed="true"', 'closed="true', 1))
        assert_refused(run([*args_for(*files), "--out", out]), out, re.escape(name))


def test_contour_on_a_path_point_the_path_does_not_have(tmp_path):
    def edit(ves):
        ves.contours[7]["path_point"] = dict(ves.contours[7]["path_point"], id=999)
    pth, ctgr = damaged(tmp_path, edit)
    out = tmp_path / "out"
    assert_refused(run([*args_for(pth, ctgr), "--out", out]), out, r"contour", r"\b999\b")


def test_contour_whose_path_point_is_off_the_path(tmp_path):
    def edit(ves):
        pp = ves.contours[7]["path_point"]
        ves.contours[7]["path_point"] = dict(pp, pos=np.asarray(pp["pos"]) + [0.0, 0.01, 0.0])
    pth, ctgr = damaged(tmp_path, edit)
    out = tmp_path / "out"
    assert_refused(run([*args_for(pth, ctgr), "--out", out]), out, r"contour", r"\b7\b", r"pos|path point|path_point")


def test_a_tiny_offset_of_the_path_point_is_accepted(tmp_path):
    """1e-5 mm (a float printed with fewer digits) is within the 1e-3 mm tolerance."""
    def edit(ves):
        pp = ves.contours[7]["path_point"]
        ves.contours[7]["path_point"] = dict(pp, pos=np.asarray(pp["pos"]) + [1e-5, 0.0, -1e-5])
    pth, ctgr = damaged(tmp_path, edit)
    run_ok(args_for(pth, ctgr), tmp_path / "out")


def test_open_contour(tmp_path):
    def edit(ves):
        ves.contours[4]["closed"] = False
    pth, ctgr = damaged(tmp_path, edit)
    out = tmp_path / "out"
    assert_refused(run([*args_for(pth, ctgr), "--out", out]), out, r"contour", r"\b4\b", r"closed")


def test_contour_not_star_shaped(tmp_path):
    """A horseshoe (an annular sector of radii 3.5 and 9 mm, open over 70 degrees): its area
    centroid lies 1.5 mm from the arcs' centre, in the hollow, outside the contour."""
    def edit(ves):
        c = ves.contours[5]
        i = c["path_point"]["id"]
        side = np.cross(ves.tan[i], ves.rot[i])
        a = np.linspace(np.radians(35), np.radians(325), 64)
        uv = np.vstack([np.column_stack([9 * np.cos(a), 9 * np.sin(a)]),
                        np.column_stack([3.5 * np.cos(a[::-1]), 3.5 * np.sin(a[::-1])])])
        c["points"] = ves.pos[i] + uv[:, :1] * ves.rot[i] + uv[:, 1:] * side
    pth, ctgr = damaged(tmp_path, edit)
    out = tmp_path / "out"
    assert_refused(run([*args_for(pth, ctgr), "--out", out]), out, r"contour", r"\b5\b", r"star|enclose")


def test_contour_off_its_plane(tmp_path):
    """Points moved along the tangent by up to 5% of the radius as a saddle (cos 2a: off every
    plane, not only its own; the plane allows 2% of the contour's size)."""
    def edit(ves):
        c = ves.contours[6]
        i = c["path_point"]["id"]
        p = c["points"] - ves.pos[i]
        r = np.linalg.norm(p, axis=1).max()
        a = np.arctan2(p @ np.cross(ves.tan[i], ves.rot[i]), p @ ves.rot[i])
        c["points"] = c["points"] + (0.05 * r * np.cos(2 * a))[:, None] * ves.tan[i]
    pth, ctgr = damaged(tmp_path, edit)
    out = tmp_path / "out"
    assert_refused(run([*args_for(pth, ctgr), "--out", out]), out, r"contour", r"\b6\b", r"plane")


def test_contour_slightly_off_its_plane_is_accepted(tmp_path):
    """0.5% of the radius off the plane, within the 2% allowed."""
    def edit(ves):
        c = ves.contours[6]
        i = c["path_point"]["id"]
        p = c["points"] - ves.pos[i]
        a = np.arctan2(p @ np.cross(ves.tan[i], ves.rot[i]), p @ ves.rot[i])
        c["points"] = c["points"] + (0.005 * 9.0 * np.cos(2 * a))[:, None] * ves.tan[i]
    pth, ctgr = damaged(tmp_path, edit)
    run_ok(args_for(pth, ctgr), tmp_path / "out")


@pytest.mark.parametrize("units", ["m", "inch", "MM2", ""])
def test_bad_units(tmp_path, units):
    pth, ctgr = straight().write(tmp_path / "in")
    out = tmp_path / "out"
    assert_refused(run([*args_for(pth, ctgr), "--units", units, "--out", out]), out, r"units|unit")


# --------------------------------------------------------------------------------------------
# The sample


def read_contours(ctgr: Path) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(path point pos, tangent, contour points) of each contour of a .ctgr (ElementTree; the
    file's two top-level elements are parsed wrapped)."""
    import xml.etree.ElementTree as ET

    text = ctgr.read_text()
    text = text[text.index("?>") + 2:] if text.startswith("<?xml") else text
    out = []
    for c in ET.fromstring(f"<f>{text}</f>").iter("contour"):
        pp = c.find("path_point")
        xyz = lambda e: [float(e.get(k)) for k in "xyz"]  # noqa: E731
        out.append((np.array(xyz(pp.find("pos"))), np.array(xyz(pp.find("tangent"))),
                    np.array([xyz(p) for p in c.find("contour_points").iter("point")])))
    return out


def test_sample(tmp_path):
    """data/simvascular: valid, through every contour (the sample's 48-point contours are
    sampled at 96 rays), and the project folder builds the same bytes."""
    sample = Path(__file__).resolve().parents[2] / "data" / "simvascular"
    a = run_ok(args_for(sample / "aorta.pth", sample / "aorta.ctgr"), tmp_path / "a")
    assert_valid_case(a)
    cs = read_contours(sample / "aorta.ctgr")
    assert a.report["inputs"]["contours"] == len(cs) == 15
    v, t = a.obj("lumen")
    for k, (pos, tan, pts) in enumerate(cs):
        n = tan / np.linalg.norm(tan)
        u = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        w = np.cross(n, u)
        x, y = (pts - pos) @ u, (pts - pos) @ w
        want = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        eps = -1e-7 if k == len(cs) - 1 else 1e-7
        got = slice_area(v, t, pos + eps * n, n)
        assert abs(got / want - 1) < 0.005, (k, got, want)
    run_ok(["simvascular", "--project", sample / "project", *RUN], tmp_path / "b")
    assert (tmp_path / "a" / "lumen.stl").read_bytes() == (tmp_path / "b" / "lumen.stl").read_bytes()
