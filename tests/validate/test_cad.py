"""CAD export (issue 15): `--formats step,iges` writes each region as one closed B-rep solid and
model.step with every region, read back by OpenCASCADE through gmsh's Python API, and checked by
OpenCASCADE's own shape checker (BRepCheck_Analyzer, through the OCP bindings) with its adaptive
volume integration.

Volumes are checked two ways. OpenCASCADE's own mass properties (`occ.getMass`) integrate
B-spline faces with a fixed Gauss order (a NURBS cylinder of gmsh's own `convertToNURBS` is 9e-3
off): about 2e-5 exact on the exact files (one face per station interval), up to 1.6e-3 on the
contour sample's, so they are checked to 5e-3. The
exact check integrates the divergence theorem over the imported faces as OpenCASCADE evaluates
them (`getValue`, `getDerivative`), composite Gauss in the parameters, with each face's outward
side as OpenCASCADE oriented it in the solid (`getNormal`): to 1e-6 of the report's exact `loft_volume` for exact files, and within
the reported deviation times the area (plus the same 1e-6) for interpolated ones.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import DATA, FIXTURES, run, run_ok

F = DATA / "patient"
CASES = {
    "default": ["idealized"],
    "json": ["idealized", "--config", FIXTURES / "aneupy_idealized.json"],
    "ilt": ["idealized", "--wall-thickness-ilt", "3"],
    "sac-ellipse": ["idealized", "--sac-ellipticity", "0.7", "--sac-ellipse-angle", "30"],
    "eccentric": ["idealized", "--wall-thickness-ilt", "4", "--ilt-angle", "180", "--ilt-width", "200",
                  "--regions", "wall"],
    "arch": ["sections", "--config", DATA / "sections" / "arch.json"],
    # Star-shaped polyline contours and Fourier sections, lofted in sections mode.
    "contours": ["sections", "--config", DATA / "sections" / "contours.json"],
    "patient": ["patient", "--centerline", F / "centerline.txt", "--wall-area", F / "wall_area.txt",
                "--lumen-area", F / "lumen_area.txt", "--wall-thickness", "1.5"],
    "extended": ["idealized", "--extend-inlet", "2", "--extend-outlet", "3"],
}
EXACT = {"default", "json", "ilt", "extended"}
GAUSS = np.polynomial.legendre.leggauss(6)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    store = {}

    def get(name):
        if name not in store:
            out = tmp_path_factory.mktemp(f"cad-{name}") / "out"
            store[name] = run_ok(CASES[name] + ["--formats", "step,iges"], out)
        return store[name]

    return get


def panels(lo, hi, n):
    x, w = GAUSS
    e = np.linspace(lo, hi, n + 1)
    mid, half = (e[:-1] + e[1:]) / 2, (e[1:] - e[:-1]) / 2
    return (mid[:, None] + half[:, None] * x).ravel(), (half[:, None] * w).ravel()


def quadrature_volume(gmsh, vol):
    """The divergence theorem over every face of `vol` as OpenCASCADE evaluates it: (1/3) sum of
    the flux of the position through each face (planes through their boundary curves)."""
    total = 0.0
    for _, face in gmsh.model.getBoundary([(3, vol)], oriented=False):
        face = abs(face)
        (u0, v0), (u1, v1) = gmsh.model.getParametrizationBounds(2, face)
        if gmsh.model.getType(2, face) == "Plane":
            # Flux = (c . n) * area; the area from the boundary curves (1/2 |loop of P x dP|,
            # outer ring minus holes), the normal from one evaluation.
            areas = []
            for _, c in gmsh.model.getBoundary([(2, face)], oriented=False):
                c = abs(c)
                t0, t1 = gmsh.model.getParametrizationBounds(1, c)
                t, w = panels(t0[0], t1[0], 400)
                p = np.array(gmsh.model.getValue(1, c, list(t))).reshape(-1, 3)
                d = np.array(gmsh.model.getDerivative(1, c, list(t))).reshape(-1, 3)
                areas.append(0.5 * np.linalg.norm((np.cross(p, d) * w[:, None]).sum(0)))
                anchor = p[0]
            areas.sort()
            area = areas[-1] - sum(areas[:-1])
            n = np.array(gmsh.model.getNormal(face, [(u0 + u1) / 2, (v0 + v1) / 2]))
            total += float(anchor @ n) * area / 3.0
            continue
        u, wu = panels(u0, u1, max(16, int(np.ceil((u1 - u0) / 0.25))))
        v, wv = panels(v0, v1, 48)
        U, V = np.meshgrid(u, v, indexing="ij")
        par = list(np.stack([U.ravel(), V.ravel()], 1).ravel())
        p = np.array(gmsh.model.getValue(2, face, par)).reshape(-1, 3)
        d = np.array(gmsh.model.getDerivative(2, face, par)).reshape(-1, 6)
        cr = np.cross(d[:, :3], d[:, 3:])
        # The face's outward side in its solid as OpenCASCADE oriented it (the file's same_sense
        # flags): gmsh's normal of a face of a single imported solid is the outward one.
        k = len(p) // 2
        sign = float(np.sign(np.array(gmsh.model.getNormal(face, par[2 * k:2 * k + 2])) @ cr[k]))
        total += sign * float(((p * cr).sum(1) * np.outer(wu, wv).ravel()).sum()) / 3.0
    return total


def surface_area(gmsh, vol):
    return sum(gmsh.model.occ.getMass(2, abs(f)) for _, f in gmsh.model.getBoundary([(3, vol)], oriented=False))


@pytest.mark.parametrize("name", list(CASES))
def test_each_region_is_one_solid_with_the_loft_volume(built, gmsh_api, name):
    gmsh = gmsh_api
    case = built(name)
    for reg in case.report["regions"]:
        assert reg["cad_kind"] == ("exact" if name in EXACT else "interpolated"), reg
        assert 0.0 <= reg["cad_max_deviation_mm"] < 0.1 * case.report["resolution"]["edge_length"], reg
        for ext in ("step", "igs"):
            path = case.out / f"{reg['name']}.{ext}"
            assert f"{reg['name']}.{ext}" in reg["files"]
            gmsh.clear()
            ents = gmsh.model.occ.importShapes(str(path))
            gmsh.model.occ.synchronize()
            vols = [t for d, t in ents if d == 3]
            assert len(vols) == 1, f"{path}: {ents}"
            exact = reg["loft_volume"]
            mass = gmsh.model.occ.getMass(3, vols[0])
            assert abs(mass - exact) <= 5e-3 * exact, f"{path}: getMass {mass} vs {exact}"
            if ext == "step":
                # (IGES caps are trimmed B-spline patches, which this quadrature does not trim.)
                q = quadrature_volume(gmsh, vols[0])
                slack = 1e-6 * exact + reg["cad_max_deviation_mm"] * surface_area(gmsh, vols[0])
                assert abs(q - exact) <= slack, f"{path}: {q} vs {exact} (slack {slack})"
            gmsh.model.mesh.generate(2)
            _, tris, _ = gmsh.model.mesh.getElements(2)
            assert sum(len(t) for t in tris) > 0, f"{path}: no surface mesh"
            gmsh.model.mesh.clear()


@pytest.mark.parametrize("name", ["default", "ilt", "arch"])
def test_model_step_fragments_into_the_regions(built, gmsh_api, name):
    gmsh = gmsh_api
    case = built(name)
    gmsh.clear()
    ents = gmsh.model.occ.importShapes(str(case.out / "model.step"))
    gmsh.model.occ.synchronize()
    vols = [t for d, t in ents if d == 3]
    assert len(vols) == len(case.report["regions"])
    before = sorted(gmsh.model.occ.getMass(3, v) for v in vols)
    faces_before = len(gmsh.model.getEntities(2))
    out, _ = gmsh.model.occ.fragment([(3, v) for v in vols[:1]], [(3, v) for v in vols[1:]])
    gmsh.model.occ.synchronize()
    after_vols = [t for d, t in out if d == 3]
    assert len(after_vols) == len(vols)
    after = sorted(gmsh.model.occ.getMass(3, v) for v in after_vols)
    assert np.allclose(before, after, rtol=1e-9, atol=0), (before, after)
    # Shared interfaces became one face each.
    assert len(gmsh.model.getEntities(2)) < faces_before


def test_same_bytes_on_any_thread_count(tmp_path):
    a = run_ok(["idealized", "--wall-thickness-ilt", "3", "--formats", "step,iges", "--threads", "1"], tmp_path / "a")
    b = run_ok(["idealized", "--wall-thickness-ilt", "3", "--formats", "step,iges", "--threads", "2"], tmp_path / "b")
    for f in sorted(p.name for p in a.out.iterdir() if p.suffix in (".step", ".igs")):
        assert (a.out / f).read_bytes() == (b.out / f).read_bytes(), f


def test_boolean_solids_are_refused(tmp_path):
    out = tmp_path / "out"
    proc = run(["sections", "--config", DATA / "sections" / "aneupy_makecut.json", "--formats", "step", "--out", out])
    assert proc.returncode == 2, proc.stderr
    assert "formats = step" in proc.stderr and "booleans" in proc.stderr, proc.stderr
    assert not out.exists() or not any(out.iterdir())


def occ_read(path):
    """The shape of a STEP or IGES file as OpenCASCADE's own readers (OCP bindings) give it."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.IGESControl import IGESControl_Reader
    from OCP.STEPControl import STEPControl_Reader
    reader = STEPControl_Reader() if path.suffix == ".step" else IGESControl_Reader()
    assert reader.ReadFile(str(path)) == IFSelect_RetDone, path
    reader.TransferRoots()
    return reader.OneShape()


def occ_solids(shape):
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer
    found, e = [], TopExp_Explorer(shape, TopAbs_SOLID)
    while e.More():
        found.append(e.Current())
        e.Next()
    return found


def occ_volume(shape):
    """Volume by OpenCASCADE's adaptive integration (relative error bound 1e-9), trimmed faces
    included, unlike gmsh's getMass with its fixed Gauss order."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, 1e-9)
    return props.Mass()


def occ_area(shape):
    """Surface area by OpenCASCADE's integration of the shape's faces."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, props)
    return props.Mass()


@pytest.mark.parametrize("name", list(CASES))
def test_opencascade_checker_accepts_every_solid(built, name):
    """OpenCASCADE's shape checker (BRepCheck_Analyzer: topology, closed shells, edges on their
    faces within tolerance, self-intersecting wires) accepts every region's STEP and IGES solid
    and model.step, and its adaptive volume of each is the exact loft volume: to 1e-6 for the
    exact files, within the deviation times the area for interpolated ones."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    case = built(name)
    regions = case.report["regions"]
    for reg in regions:
        for ext in ("step", "igs"):
            path = case.out / f"{reg['name']}.{ext}"
            shape = occ_read(path)
            assert BRepCheck_Analyzer(shape).IsValid(), f"{path}: BRepCheck_Analyzer refuses it"
            solids = occ_solids(shape)
            assert len(solids) == 1, f"{path}: {len(solids)} solids"
            exact = reg["loft_volume"]
            slack = 1e-6 * exact + reg["cad_max_deviation_mm"] * occ_area(shape)
            v = occ_volume(shape)
            assert abs(v - exact) <= slack, f"{path}: OpenCASCADE volume {v} vs {exact} (slack {slack})"
    model = occ_read(case.out / "model.step")
    assert BRepCheck_Analyzer(model).IsValid(), "model.step: BRepCheck_Analyzer refuses it"
    solids = occ_solids(model)
    assert len(solids) == len(regions), f"model.step: {len(solids)} solids for {len(regions)} regions"
    # Solids and regions paired by volume; each solid's slack is its region's deviation times
    # the solid's own area, as for the region files.
    got = sorted((occ_volume(s), occ_area(s)) for s in solids)
    for (v, area), r in zip(got, sorted(regions, key=lambda r: r["loft_volume"])):
        w = r["loft_volume"]
        slack = 1e-6 * w + r["cad_max_deviation_mm"] * area
        assert abs(v - w) <= slack, f"model.step: {r['name']}: {v} vs {w} (slack {slack})"
