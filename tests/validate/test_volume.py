"""(v) Volume meshes (--volume tet4|tet10|hex8), checked from the files with independent readers:
meshio for every format, the gmsh Python module for the .msh files, VTK for the face VTPs,
TetGen for the lumen's volume, and numpy for the arithmetic (faces, volumes, angles).

Cases (conftest.VOLUME_CASES) are coarse (--edge-length 2 --segments 32; tet10 with fewer
rings) except the quality contract, which is stated for the default resolution. Node numbers are compared through
positions: meshio renumbers the nodes of a Gmsh 4.1 file in the order of its entity blocks, so
the files agree on the mesh, not necessarily on the order of its nodes.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from conftest import (CORNERS, GMSH_VOLUME_OFFSET, INTERFACE_FACE_IDS, MESHIO_KIND, REGION_IDS,
                      TET10_EDGES, VOLUME_CASES, VolumeData, cell_faces, cell_volumes, corner_jacobians,
                      face_key_rows, match_points, read_obj, rel, row_keys, run, run_ok,
                      sorted_rows, tet_dihedral_angles, tet_radius_ratios, tet_volumes, tetgen)

VOLUME_FILES = ["mesh.msh", "mesh_v22.msh", "mesh.vtu", "mesh.inp", "mesh.vtk"]
FORMAT_CASES = ["tet4", "tet4-binary", "ilt", "ilt-binary", "tet10", "tet10-binary", "hex8",
                "hex8-binary", "hex8-wall-ilt", "aneupy"]
CONFORMITY_CASES = ["tet4", "ilt", "ilt-bl", "layers-cutoff", "tet10", "hex8", "hex8-wall-ilt",
                    "aneupy", "patient"]


def expected_names(case) -> dict:
    """{(dim, id): name} of the physical groups a .msh file of this case must carry."""
    out = {(3, GMSH_VOLUME_OFFSET + r["id"]): r["name"] for r in case.vm["regions"]}
    out.update({(2, fid): case.face_name(fid) for fid in case.vm["face_ids"]})
    return out


def all_cells(data: VolumeData):
    """(kind, conn, region, global index) per kind, in the file's cell order."""
    return [(c.kind, c.conn, c.region, c.index) for c in data.cells.values()]


def faces_of_vtps(case):
    """{face id: (m, 4) padded corners in the volume numbering} from the mesh_<face>.vtp files,
    after checking each file's own arrays against the volume mesh (cached per case)."""
    if "faces_of_vtps" in case._cache:
        return case._cache["faces_of_vtps"]
    vtu = case.vtu
    n_cells = sum(len(c.conn) for c in vtu.cells.values())
    # (owning cell, face corners) of every face of every cell, as one key per row.
    owned = []
    for kind, conn, _, index in all_cells(vtu):
        f, owner = cell_faces(kind, conn)
        owned.append(np.column_stack([index[owner], face_key_rows(f)]))
    owned = row_keys(np.vstack(owned))
    out = {}
    for fid in case.vm["face_ids"]:
        pts, polys, cd, pd = case.face_vtp(fid)
        gid = pd["GlobalNodeID"].astype(np.int64)
        assert gid.min() >= 1 and gid.max() <= len(vtu.points), (fid, gid.min(), gid.max())
        assert np.array_equal(pts, vtu.points[gid - 1]), \
            f"{case.face_name(fid)}.vtp: points differ from the volume nodes they name"
        assert np.all(cd["ModelFaceID"] == fid), (fid, np.unique(cd["ModelFaceID"]))
        corners = np.where(polys < 0, -1, gid[np.maximum(polys, 0)] - 1)
        # GlobalElementID names a cell (1-based) that has this face.
        eid = cd["GlobalElementID"].astype(np.int64) - 1
        assert eid.min() >= 0 and eid.max() < n_cells, (fid, eid.min(), eid.max())
        ok = np.isin(row_keys(np.column_stack([eid, face_key_rows(corners)])), owned)
        assert ok.all(), (f"{case.face_name(fid)}.vtp: {int((~ok).sum())} faces whose "
                          f"GlobalElementID is not a cell with that face, e.g. "
                          f"{corners[~ok][0].tolist()} -> cell {eid[~ok][0] + 1}")
        out[fid] = corners
    case._cache["faces_of_vtps"] = out
    return out


# --------------------------------------------------------------------------------------------
# 1. meshio reads every format with the report's counts and tags


@pytest.mark.parametrize("filename", VOLUME_FILES)
@pytest.mark.parametrize("name", FORMAT_CASES)
def test_meshio_reads_volume_file(volume_cases, name, filename):
    case = volume_cases[name]
    vm = case.vm
    data = case.read(filename)
    assert len(data.points) == vm["nodes"], (len(data.points), vm["nodes"])
    # Cell blocks: kind and count as the report says, and nothing else.
    want = {MESHIO_KIND[b["kind"]]: b["cells"] for b in vm["cell_blocks"]}
    have = {k: len(c.conn) for k, c in data.cells.items()}
    assert have == want, f"{filename}: cells {have}, report {want}"
    assert sum(have.values()) == vm["cells"]
    # Region tags: a count per region id equal to the report's, no other id.
    region = np.concatenate([c.region for c in data.cells.values()])
    ids, counts = np.unique(region, return_counts=True)
    got = dict(zip(ids.tolist(), counts.tolist()))
    want = {r["id"]: r["cells"] for r in vm["regions"]}
    hint = ""
    if filename == "mesh.inp" and 0 in got:
        heads = [line for line in (case.out / filename).read_text().splitlines()
                 if line.upper().startswith("*ELEMENT")]
        hint = ("; region 0 = cells in no element set as meshio reads them (meshio keeps only "
                "the last *ELEMENT block of an ELSET name that two blocks share): " +
                " | ".join(heads))
    assert got == want, f"{filename}: cells per region id {got}, report {want}{hint}"
    # Per-kind region membership as in the report's blocks (tets or hexes and wedges).
    for r in vm["regions"]:
        hexes = sum(int(np.sum(data.cells[k].region == r["id"]))
                    for k in ("hexahedron", "wedge") if k in data.cells)
        assert hexes == r["hexes_and_wedges"], (r["name"], hexes, r["hexes_and_wedges"])
        tets = sum(int(np.sum(data.cells[k].region == r["id"]))
                   for k in ("tetra", "tetra10") if k in data.cells)
        assert tets == r["tets"], (r["name"], tets, r["tets"])

    mesh = data.meshio
    if filename.endswith(".msh"):
        names = {(int(v[1]), int(v[0])): k for k, v in mesh.field_data.items()}
        assert names == expected_names(case), f"{filename}: physical names {names}"
        assert data.faces is not None and len(data.faces) == vm["tagged_faces"]
        assert sorted(np.unique(data.face_tags).tolist()) == sorted(vm["face_ids"])
    elif filename == "mesh.inp":
        sets = {k for k in mesh.cell_sets}
        assert {r["name"] for r in vm["regions"]} <= sets, sets
    else:
        # VTU / legacy VTK: SimVascular's arrays, 1-based, in file order.
        gid = np.asarray(mesh.point_data["GlobalNodeID"]).ravel()
        assert np.array_equal(gid, np.arange(1, len(data.points) + 1)), filename
        eid = np.concatenate([np.asarray(a).ravel() for a in mesh.cell_data["GlobalElementID"]])
        assert np.array_equal(eid, np.arange(1, vm["cells"] + 1)), filename

    # The same mesh as mesh.vtu: the same node positions, and, through them, the same cells
    # with the same node order (in VTK's convention) and the same region.
    ref = case.vtu
    perm = match_points(data.points, ref.points, approx=filename == "mesh.inp")
    for kind, c in data.cells.items():
        r = ref.cells[kind]
        mine = sorted_rows(np.column_stack([perm[c.conn], c.region]))
        theirs = sorted_rows(np.column_stack([r.conn, r.region]))
        assert np.array_equal(mine, theirs), \
            f"{filename}: {kind} cells differ from mesh.vtu's (node order or region)"
    if data.faces is not None:
        vtp = faces_of_vtps(case)
        for fid in vm["face_ids"]:
            mine = face_key_rows(np.where(data.faces < 0, -1,
                                          perm[np.maximum(data.faces, 0)])[data.face_tags == fid])
            theirs = face_key_rows(vtp[fid])
            assert np.array_equal(sorted_rows(mine), sorted_rows(theirs)), \
                f"{filename}: faces of {case.face_name(fid)} differ from its VTP"


@pytest.mark.parametrize("filename", VOLUME_FILES)
@pytest.mark.parametrize("name", ["tet4", "ilt", "tet10", "hex8"])
def test_binary_and_ascii_files_hold_the_same_mesh(volume_cases, name, filename):
    """--binary changes the encoding only: the same nodes bit for bit, the same cells."""
    a, b = volume_cases[name].read(filename), volume_cases[name + "-binary"].read(filename)
    assert np.array_equal(a.points, b.points), f"{filename}: node positions differ"
    assert a.cells.keys() == b.cells.keys()
    for k in a.cells:
        assert np.array_equal(a.cells[k].conn, b.cells[k].conn), (filename, k)
        assert np.array_equal(a.cells[k].region, b.cells[k].region), (filename, k)


# Abaqus face numbering (Abaqus Analysis User's Guide, "three-dimensional solid element
# library"), 1-based corner nodes of each face Sk.
ABAQUS_FACES = {
    "C3D4": [(1, 2, 3), (1, 4, 2), (2, 4, 3), (3, 4, 1)],
    "C3D8": [(1, 2, 3, 4), (5, 8, 7, 6), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 8, 4),
             (4, 8, 5, 1)],
    "C3D6": [(1, 2, 3), (4, 6, 5), (1, 4, 5, 2), (2, 5, 6, 3), (3, 6, 4, 1)],
}
ABAQUS_FACES["C3D10"] = ABAQUS_FACES["C3D4"]
# --inp-hex-type: C3D8I (the default) and C3D8R have C3D8's nodes and faces.
ABAQUS_FACES["C3D8I"] = ABAQUS_FACES["C3D8R"] = ABAQUS_FACES["C3D8"]


def read_inp(path):
    """Own Abaqus reader for what meshio skips: nodes by id, elements by id with their type,
    the element sets (ELSET= on *ELEMENT, accumulated as Abaqus does, and explicit
    *ELSET, ELSET= lists of element ids), and *SURFACE, TYPE=ELEMENT as
    {name: [(element id, face number)]}."""
    nodes, elems, surfaces, elsets = {}, {}, {}, {}
    section, etype, current, elset = None, None, None, None
    pending = []
    for raw in path.read_text().splitlines():
        line = raw.strip()
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            head = [t.strip() for t in line.split(",")]
            kw = head[0].upper()
            opts = {k.strip().upper(): v.strip() for k, _, v in
                    (t.partition("=") for t in head[1:])}
            section = kw
            if kw == "*ELEMENT":
                etype = opts["TYPE"].upper()
                elset = opts.get("ELSET")
                if elset is not None:
                    elsets.setdefault(elset, [])
            elif kw == "*ELSET":
                current = opts["ELSET"]
                elsets.setdefault(current, [])
            elif kw == "*SURFACE":
                assert opts.get("TYPE", "ELEMENT").upper() == "ELEMENT", line
                current = opts["NAME"]
                surfaces[current] = []
            continue
        vals = [t.strip() for t in line.rstrip(",").split(",")]
        if section == "*NODE":
            nodes[int(vals[0])] = [float(v) for v in vals[1:4]]
        elif section == "*ELEMENT":
            pending += vals
            n = {"C3D4": 4, "C3D10": 10, "C3D8": 8, "C3D8I": 8, "C3D8R": 8, "C3D6": 6}[etype]
            if len(pending) >= n + 1:
                elems[int(pending[0])] = (etype, [int(v) for v in pending[1:n + 1]])
                if elset is not None:
                    elsets[elset].append(int(pending[0]))
                pending = []
        elif section == "*ELSET":
            elsets[current] += [int(v) for v in vals]
        elif section == "*SURFACE":
            surfaces[current].append((int(vals[0]), int(vals[1].upper().lstrip("S"))))
    return nodes, elems, surfaces, elsets


@pytest.mark.parametrize("name", ["tet4", "ilt", "tet10", "hex8", "hex8-wall-ilt"])
def test_abaqus_surfaces_are_the_tagged_faces(volume_cases, name):
    """Every *SURFACE, TYPE=ELEMENT names (element, Sk) pairs whose faces, by Abaqus' face
    numbering, are exactly the faces of that tag in the VTPs."""
    case = volume_cases[name]
    nodes, elems, surfaces, elsets = read_inp(case.out / "mesh.inp")
    # Regions by Abaqus' own reading of ELSET= (whatever meshio makes of repeated names).
    assert {k: len(v) for k, v in elsets.items()} == \
        {r["name"]: r["cells"] for r in case.vm["regions"]}, "element sets"
    ids = np.array(sorted(nodes))
    assert np.array_equal(ids, np.arange(1, len(ids) + 1)), "*NODE ids are not 1..n"
    pts = np.array([nodes[i] for i in ids.tolist()])
    perm = match_points(pts, case.vtu.points, approx=True)
    assert len(elems) == case.vm["cells"]
    vtp = faces_of_vtps(case)
    # One surface per tag, and per side of an interface `<tag>_<region>` on that region's
    # elements (an interface tag's faces have cells of two regions).
    region_of = {e: r for r, es in elsets.items() for e in es}
    sides = {}
    for fid in case.vm["face_ids"]:
        tag = case.face_name(fid)
        others = [n for n in surfaces if n.startswith(tag + "_") and n[len(tag) + 1:] in elsets]
        for n in others:
            sides[n] = (fid, n[len(tag) + 1:])
    assert set(surfaces) == {case.face_name(f) for f in case.vm["face_ids"]} | set(sides), sorted(surfaces)
    interfaces = {fid for fid, _ in sides.values()}
    assert interfaces == set(case.vm["face_ids"]) & set(INTERFACE_FACE_IDS), sorted(sides)
    for name, (fid, region) in sides.items():
        assert {region_of[e] for e, _ in surfaces[name]} == {region}, name
    for name, (fid, region) in list(sides.items()) + [(case.face_name(f), (f, None)) for f in case.vm["face_ids"]]:
        rows = []
        for eid, k in surfaces[name]:
            etype, conn = elems[eid]
            face = [perm[conn[i - 1] - 1] for i in ABAQUS_FACES[etype][k - 1]]
            rows.append(face + [-1] * (4 - len(face)))
        mine = sorted_rows(face_key_rows(np.array(rows, dtype=np.int64)))
        theirs = sorted_rows(face_key_rows(vtp[fid]))
        if region is None:
            assert np.array_equal(mine, theirs), \
                f"*SURFACE {name}: {len(mine)} faces, not the VTP's {len(theirs)}"
        else:
            # A side is the part of the tag on one region (lumen_wall's outer side is ilt where
            # there is thrombus, intima elsewhere).
            have = {tuple(r) for r in theirs.tolist()}
            assert all(tuple(r) in have for r in mine.tolist()), f"*SURFACE {name}: faces not of the tag"
    for fid in interfaces:
        tag = case.face_name(fid)
        lines = sum(len(surfaces[n]) for n, (f, _) in sides.items() if f == fid)
        assert lines == 2 * len(surfaces[tag]), f"{tag}: the sides do not cover both sides of every face"


# --------------------------------------------------------------------------------------------
# 2. gmsh opens both .msh files: named physical groups, counts, positive Jacobians




@pytest.mark.parametrize("filename", ["mesh.msh", "mesh_v22.msh"])
@pytest.mark.parametrize("name", ["tet4", "ilt", "tet10", "hex8", "hex8-wall-ilt", "aneupy",
                                  "tet10-binary", "hex8-binary"])
def test_gmsh_opens_volume_mesh(gmsh_api, volume_cases, name, filename):
    check_with_gmsh(gmsh_api, volume_cases[name], filename)


@pytest.mark.parametrize("name", ["tet10-ilt", "tet10-coarse"])
def test_tet10_valid_where_curved(gmsh_api, volume_cases, name):
    """Quadratic tets whose curved mid-edge nodes matter most: the thrombus' knife edge (tets
    far thinner than the sagitta of a curved edge) and a coarse ring of 24 segments on the
    0.5 mm sublayers of the wall. Every element must still have a positive Jacobian: by our
    own corner determinants, and by gmsh."""
    case = volume_cases[name]
    data = case.read("mesh.msh")
    jac = corner_jacobians(data.points, "tetra10", data.cells["tetra10"].conn)
    inverted = jac.min(axis=1) <= 0
    regions = np.unique(data.cells["tetra10"].region[inverted]).tolist()
    assert not inverted.any(), (
        f"{int(inverted.sum())} of {len(jac)} tet10 with a corner Jacobian <= 0, in regions "
        f"{[case.region_names_by_id[r] for r in regions]}")
    check_with_gmsh(gmsh_api, case, "mesh.msh")


def check_with_gmsh(gmsh, case, filename):
    """gmsh opens the file: physical groups named and counted as the report says (faces as
    their VTPs, when the case wrote them), and its own Jacobians positive."""
    gmsh.clear()
    gmsh.open(str(case.out / filename))
    try:
        groups = {(d, t): gmsh.model.getPhysicalName(d, t)
                  for d, t in gmsh.model.getPhysicalGroups()}
        assert groups == expected_names(case), f"{filename}: physical groups {groups}"
        node_tags, _, _ = gmsh.model.mesh.getNodes()
        assert len(node_tags) == case.vm["nodes"]
        face_total = 0
        for (dim, tag), gname in groups.items():
            n = 0
            for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                _, elem_tags, _ = gmsh.model.mesh.getElements(dim, int(ent))
                n += sum(len(e) for e in elem_tags)
            if dim == 3:
                assert n == case.vregion(tag - GMSH_VOLUME_OFFSET)["cells"], (gname, n)
            else:
                if (case.out / "mesh.vtu").is_file():
                    _, polys, _, _ = case.face_vtp(tag)
                    assert n == len(polys), f"{gname}: {n} elements, {len(polys)} in its VTP"
                face_total += n
        assert face_total == case.vm["tagged_faces"]
        # gmsh's own Jacobians, per region: determinants at Gauss points of every 3D element,
        # and the minimum scaled Jacobian (gmsh bounds it over the whole element by Bezier
        # subdivision, not only at points; negative means inverted somewhere).
        seen = set()
        bad = []
        for (dim, tag), gname in groups.items():
            if dim != 3:
                continue
            for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                types, elem_tags, _ = gmsh.model.mesh.getElements(3, int(ent))
                for ty, tags in zip(types, elem_tags):
                    ename = gmsh.model.mesh.getElementProperties(ty)[0]
                    seen.add(ename.split()[0])
                    loc, _ = gmsh.model.mesh.getIntegrationPoints(ty, "Gauss3")
                    _, det, _ = gmsh.model.mesh.getJacobians(ty, loc, int(ent))
                    q = gmsh.model.mesh.getElementQualities(tags, "minSJ")
                    if det.min() <= 0 or q.min() <= 0:
                        where = np.asarray(gmsh.model.mesh.getBarycenters(
                            ty, int(ent), False, False)).reshape(-1, 3)[q <= 0]
                        z = f"z {where[:, 2].min():.2f}..{where[:, 2].max():.2f}" \
                            if len(where) else ""
                        bad.append(f"{gname}: {int((q <= 0).sum())} of {len(q)} {ename} with "
                                   f"min scaled Jacobian <= 0 (lowest {q.min():.3f}; det J at "
                                   f"Gauss points down to {det.min():.3g}) {z}")
        assert not bad, f"{filename}: " + "; ".join(bad)
        want = {{"tet4": "Tetrahedron", "tet10": "Tetrahedron", "hex8": "Hexahedron",
                 "wedge6": "Prism"}[b["kind"]] for b in case.vm["cell_blocks"]}
        assert seen == want, seen
    finally:
        gmsh.clear()


def test_gmsh_jacobian_check_flags_an_inverted_tet(gmsh_api, tmp_path):
    """The check above can fail: gmsh reads a tet as written (it does not reorient), so one
    with two nodes swapped has a negative Jacobian determinant and scaled Jacobian."""
    gmsh = gmsh_api
    path = tmp_path / "inverted.msh"
    path.write_text("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n"
                    "3 0 1 0\n4 0 0 1\n$EndNodes\n$Elements\n2\n1 4 2 1 1 1 2 3 4\n"
                    "2 4 2 1 1 1 3 2 4\n$EndElements\n")
    gmsh.clear()
    gmsh.open(str(path))
    try:
        types, tags, _ = gmsh.model.mesh.getElements(3)
        loc, _ = gmsh.model.mesh.getIntegrationPoints(int(types[0]), "Gauss1")
        _, det, _ = gmsh.model.mesh.getJacobians(int(types[0]), loc)
        assert det[0] > 0 > det[1], det
        q = gmsh.model.mesh.getElementQualities(tags[0], "minSJ")
        assert q[0] > 0 > q[1], q
    finally:
        gmsh.clear()


# --------------------------------------------------------------------------------------------
# 3. Conformity, interfaces, the lumen wall's nodes and the volumes, from mesh.vtu and the VTPs


def assert_conforming(cells, tagged: dict, face_ids) -> None:
    """The face structure of a volume mesh: `cells` as (kind, conn, region, global index),
    `tagged` as {face id: (m, 4) padded corners}. No face of more than two cells; the faces
    of one cell are exactly the boundary-tagged faces (outer wall, inlets, outlets); faces
    between two regions are exactly the interface-tagged faces, each between the regions
    its name says; no face carries two tags."""
    faces, owner_region = [], []
    for kind, conn, region, _ in cells:
        f, o = cell_faces(kind, conn)
        faces.append(f)
        owner_region.append(region[o])
    keys = row_keys(face_key_rows(np.vstack(faces)))
    owner_region = np.concatenate(owner_region)
    uniq, inv, counts = np.unique(keys, return_inverse=True, return_counts=True)
    assert counts.max() <= 2, f"{int((counts > 2).sum())} faces shared by more than 2 cells"

    tag_of = {}
    for fid, corners in tagged.items():
        k = row_keys(face_key_rows(corners))
        assert len(k) == len(np.unique(k)), f"face {fid}: a face listed twice"
        for key in k.tolist():
            assert tag_of.setdefault(key, fid) == fid, f"a face tagged {tag_of[key]} and {fid}"

    once = set(uniq[counts == 1].tolist())
    boundary = {k for k, fid in tag_of.items() if fid not in INTERFACE_FACE_IDS}
    assert once == boundary, (
        f"{len(once - boundary)} boundary faces without a boundary tag, "
        f"{len(boundary - once)} boundary-tagged faces that are not on the boundary")

    # The regions on both sides of each face (-1 where there is no second cell).
    order = np.argsort(inv, kind="stable")
    starts = np.searchsorted(inv[order], np.arange(len(uniq)))
    first = owner_region[order[starts]]
    second = np.where(counts == 2,
                      owner_region[order[np.minimum(starts + 1, len(order) - 1)]], -1)
    between = (counts == 2) & (first != second)
    crossing = set(uniq[between].tolist())
    interface = {k for k, fid in tag_of.items() if fid in INTERFACE_FACE_IDS}
    assert crossing == interface, (
        f"{len(crossing - interface)} untagged faces between regions, "
        f"{len(interface - crossing)} interface-tagged faces inside one region")
    pair_of = {k: frozenset((a, b)) for k, a, b in
               zip(uniq[between].tolist(), first[between].tolist(), second[between].tolist())}
    allowed = {
        1: {frozenset((1, s)) for s in (2, 3, 6, 7)},   # lumen against ilt or the wall
        2: {frozenset((2, 3)), frozenset((2, 7))},
        3: {frozenset((3, 4)), frozenset((7, 4))},
        4: {frozenset((4, 5))},
        6: {frozenset((2, 6))},
    }
    for fid in INTERFACE_FACE_IDS & set(face_ids):
        pairs = {pair_of[k] for k, f in tag_of.items() if f == fid}
        assert pairs and pairs <= allowed[fid], f"face {fid} between regions {pairs}"


@pytest.mark.parametrize("name", CONFORMITY_CASES)
def test_volume_mesh_conforms_and_tags_faces(volume_cases, name):
    case = volume_cases[name]
    vtu = case.vtu
    tagged = faces_of_vtps(case)
    assert sum(len(v) for v in tagged.values()) == case.vm["tagged_faces"]
    assert_conforming(all_cells(vtu), tagged, case.vm["face_ids"])

    # The lumen wall's nodes are the (corner) nodes that lumen cells share with solid cells.
    lumen_nodes, solid_nodes = [], []
    for kind, conn, region, _ in all_cells(vtu):
        corners = conn[:, :CORNERS[kind]]
        lumen_nodes.append(corners[region == 1].ravel())
        solid_nodes.append(corners[region != 1].ravel())
    shared = np.intersect1d(np.concatenate(lumen_nodes), np.concatenate(solid_nodes))
    _, _, _, pd = case.face_vtp(1)
    assert np.array_equal(np.sort(pd["GlobalNodeID"].astype(np.int64) - 1), shared), \
        "lumen_wall VTP GlobalNodeIDs are not the nodes shared by lumen and solid cells"

    # Volumes: every cell positive; per region the sum equals the region surface's volume.
    surface_volume = {REGION_IDS[r["name"]]: r["volume"] for r in case.report["regions"]}
    sums = {}
    for kind, conn, region, _ in all_cells(vtu):
        vol = cell_volumes(vtu.points, kind, conn)
        assert vol.min() > 0, f"{kind}: {int((vol <= 0).sum())} cells of volume <= 0"
        jac = corner_jacobians(vtu.points, kind, conn)
        assert jac.min() > 0, f"{kind}: {int((jac.min(axis=1) <= 0).sum())} inverted corners"
        for rid in np.unique(region).tolist():
            sums[rid] = sums.get(rid, 0.0) + float(vol[region == rid].sum())
    assert sorted(sums) == sorted(surface_volume), (sorted(sums), sorted(surface_volume))
    for r in case.vm["regions"]:
        assert rel(sums[r["id"]], surface_volume[r["id"]]) < 1e-9, \
            (r["name"], sums[r["id"]], surface_volume[r["id"]])
        assert rel(sums[r["id"]], r["volume"]) < 1e-9, (r["name"], sums[r["id"]], r["volume"])
    assert rel(sum(sums.values()), case.vm["total_volume"]) < 1e-9


def test_conformity_check_catches_broken_meshes(volume_cases):
    """assert_conforming and the volume arithmetic can fail: a tet removed leaves untagged
    boundary faces, a tet duplicated makes faces of three cells, a region id changed makes
    untagged faces between regions, an inverted tet has negative volume."""
    case = volume_cases["tet4"]
    vtu = case.vtu
    tagged = faces_of_vtps(case)
    (kind, conn, region, index), = all_cells(vtu)
    mid = len(conn) // 2
    assert_conforming([(kind, conn, region, index)], tagged, case.vm["face_ids"])
    broken = [
        [(kind, np.delete(conn, mid, 0), np.delete(region, mid), np.delete(index, mid))],
        [(kind, np.vstack([conn, conn[mid:mid + 1]]), np.append(region, region[mid]),
          np.append(index, len(conn)))],
        [(kind, conn, np.where(np.arange(len(conn)) == mid, 99, region), index)],
    ]
    for cells in broken:
        with pytest.raises(AssertionError):
            assert_conforming(cells, tagged, case.vm["face_ids"])
    flipped = conn[:1][:, [0, 2, 1, 3]]
    assert cell_volumes(vtu.points, kind, flipped)[0] < 0
    assert corner_jacobians(vtu.points, kind, flipped).max() < 0


# --------------------------------------------------------------------------------------------
# 4. Quadratic tets: mid-edge nodes on the true (swept) surfaces


def tet10_edges_and_mids(vtu: VolumeData):
    """(unique edges (e, 2) sorted, their mid node) of all tetra10, asserting that every edge
    has one mid node and every mid node one edge (neighbouring tets agree)."""
    t = vtu.cells["tetra10"].conn
    ends = np.vstack([t[:, [i, j]] for i, j in TET10_EDGES])
    mids = np.concatenate([t[:, 4 + k] for k in range(6)])
    ends = np.sort(ends, axis=1)
    pairs = np.unique(np.column_stack([ends, mids]), axis=0)
    assert len(np.unique(pairs[:, :2], axis=0)) == len(pairs), \
        "an edge with two different mid nodes (neighbouring tets disagree)"
    assert len(np.unique(pairs[:, 2])) == len(pairs), "a mid node shared by two edges"
    assert not np.isin(pairs[:, 2], t[:, :4]).any(), "a mid node that is also a corner"
    return pairs[:, :2], pairs[:, 2]


@pytest.mark.parametrize("name", ["tet10", "tet10-straight", "tet10-cylinder"])
def test_tet10_mid_nodes_sit_on_their_edges(volume_cases, name):
    """Each mid node lies near its edge's midpoint (within 5% of the edge length: a curved
    edge bows by its sagitta, about L^2 / 8R), which pins VTK's node order; edges that are not
    on a tagged face are straight, with the mid node exactly at the midpoint."""
    case = volume_cases[name]
    vtu = case.vtu
    edges, mids = tet10_edges_and_mids(vtu)
    p = vtu.points
    chord = 0.5 * (p[edges[:, 0]] + p[edges[:, 1]])
    length = np.linalg.norm(p[edges[:, 1]] - p[edges[:, 0]], axis=1)
    off = np.linalg.norm(p[mids] - chord, axis=1)
    assert np.all(off <= 0.05 * length), f"max offset / length {np.max(off / length)}"
    assert np.all(np.linalg.norm(p[mids] - p[edges[:, 0]], axis=1) > 0.25 * length)
    # Only edges of the tagged faces (layer boundaries, caps) may curve; inside, straight.
    msh = case.read("mesh.msh")
    perm = match_points(msh.points, p)
    on_faces = np.isin(mids, perm[msh.face_full["triangle6"][0][:, 3:]].ravel())
    assert on_faces.any() and (off[on_faces] > 1e-6).any(), "no curved edge at all"
    assert np.all(off[~on_faces] <= 1e-12 * (1 + np.abs(chord[~on_faces]).max())), \
        f"{int((off[~on_faces] > 1e-9).sum())} interior mid nodes off their edge's midpoint"


def lumen_wall_mid_nodes(case):
    """(corner a, corner b, mid) of every edge of the lumen wall's faces (from the triangle6
    elements of the lumen_wall group in mesh.msh, mapped to mesh.vtu's numbering)."""
    msh = case.read("mesh.msh")
    perm = match_points(msh.points, case.vtu.points)
    conn, tags = msh.face_full["triangle6"]
    tri = perm[conn[tags == 1]]
    ends = np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    mids = np.concatenate([tri[:, 3], tri[:, 4], tri[:, 5]])
    both = np.unique(np.column_stack([np.sort(ends, axis=1), mids]), axis=0)
    # The same mid nodes as the tets' (the faces are faces of the tets).
    edges, tmids = tet10_edges_and_mids(case.vtu)
    lookup = dict(zip(row_keys(edges).tolist(), tmids.tolist()))
    got = [lookup.get(k) for k in row_keys(both[:, :2]).tolist()]
    assert got == both[:, 2].tolist(), "lumen_wall triangle6 mid nodes differ from the tets'"
    return both[:, 0], both[:, 1], both[:, 2]


def test_tet10_lumen_wall_mid_nodes_are_on_the_curved_surface(volume_cases):
    """x_shift 0: every section is a circle about the z axis, so a point of the lumen wall at
    height z has the lumen radius at z. Corner and mid nodes are on the surface, so a mid
    node's radius lies between its corners' radii (the profile is monotone between rings
    and constant around). On an edge around a ring (both corners at one z) the mid node has
    the corners' radius and sits off the straight chord's midpoint, which is inside by
    R (1 - cos(d / 2)) for an edge turning by d."""
    case = volume_cases["tet10-straight"]
    a, b, m = lumen_wall_mid_nodes(case)
    p = case.vtu.points
    r = np.hypot(p[:, 0], p[:, 1])
    lo = np.minimum(r[a], r[b])
    hi = np.maximum(r[a], r[b])
    assert np.all(r[m] >= lo - 1e-3) and np.all(r[m] <= hi + 1e-3), \
        f"mid radius outside its corners' by {max(np.max(lo - r[m]), np.max(r[m] - hi))}"
    around = np.abs(p[a, 2] - p[b, 2]) < 1e-12
    assert around.sum() > 0.2 * len(a), (around.sum(), len(a))
    a, b, m = a[around], b[around], m[around]
    assert np.max(np.abs(r[m] - r[a])) < 1e-9 and np.max(np.abs(r[a] - r[b])) < 1e-9
    turn = np.abs(np.angle(np.exp(1j * (np.arctan2(p[a, 1], p[a, 0])
                                        - np.arctan2(p[b, 1], p[b, 0])))))
    chord_r = np.hypot(*(0.5 * (p[a, :2] + p[b, :2])).T)
    assert np.allclose(chord_r, r[a] * np.cos(turn / 2), rtol=1e-9)
    gap = r[m] - chord_r
    short = gap < 0.5 * r[a] * (1 - np.cos(turn / 2))
    assert not short.any(), f"{int(short.sum())} mid nodes on the chord, not on the surface"


def test_tet10_mid_nodes_on_a_cylinder_have_its_radius(volume_cases):
    """radius_dilated = radius_nondilated = 5, x_shift 0: a straight tube, every layer
    boundary a cylinder of radius 5, 6, 7, 8. Every mid node of a face on one of those
    surfaces has exactly that radius (1e-9), as have the corners."""
    case = volume_cases["tet10-cylinder"]
    msh = case.read("mesh.msh")
    conn, tags = msh.face_full["triangle6"]
    r = np.hypot(msh.points[:, 0], msh.points[:, 1])
    for fid, radius in ((1, 5.0), (3, 6.0), (4, 7.0), (5, 8.0)):
        nodes = conn[tags == fid]
        assert len(nodes), fid
        err = np.abs(r[nodes] - radius)
        assert err[:, :3].max() < 1e-9, (case.face_name(fid), "corner", err[:, :3].max())
        assert err[:, 3:].max() < 1e-9, (case.face_name(fid), "mid", err[:, 3:].max())
    # Not vacuous: the straight chord between two corners of a face is inside the cylinder.
    chord = 0.5 * (msh.points[conn[tags == 1][:, 0]] + msh.points[conn[tags == 1][:, 1]])
    assert np.max(5.0 - np.hypot(chord[:, 0], chord[:, 1])) > 1e-3


# --------------------------------------------------------------------------------------------
# 5. Quality


def check_quality_against_file(case):
    """Recompute per region, from mesh.vtu, the report's minimum dihedral angle, minimum radius
    ratio, minimum cell volume and the counts below the thresholds."""
    vtu = case.vtu
    th = case.vm["thresholds"]
    tets = vtu.cells["tetra"]
    ang = tet_dihedral_angles(vtu.points, tets.conn).min(axis=1)
    rr = tet_radius_ratios(vtu.points, tets.conn)
    vol = tet_volumes(vtu.points, tets.conn)
    for r in case.vm["regions"]:
        s = tets.region == r["id"]
        assert s.sum() == r["tets"]
        assert abs(ang[s].min() - r["min_dihedral_deg"]) < 1e-9, \
            (r["name"], ang[s].min(), r["min_dihedral_deg"])
        assert abs(rr[s].min() - r["min_radius_ratio"]) < 1e-9, \
            (r["name"], rr[s].min(), r["min_radius_ratio"])
        assert rel(vol[s].min(), r["min_cell_volume"]) < 1e-9
        assert int((ang[s] < th["min_dihedral_deg"]).sum()) == r["tets_below_dihedral"], r
        assert int((rr[s] < th["min_radius_ratio"]).sum()) == r["tets_below_radius_ratio"], r
        # Quantiles of the per-tet minimum angle and of the radius ratio, lower order
        # statistic (numpy's method="lower").
        for key, q, values in (("dihedral_q01_deg", 0.01, ang), ("dihedral_q05_deg", 0.05, ang),
                               ("dihedral_median_deg", 0.5, ang),
                               ("radius_ratio_q01", 0.01, rr), ("radius_ratio_median", 0.5, rr)):
            mine = np.quantile(values[s], q, method="lower")
            assert abs(mine - r[key]) < 1e-9, (r["name"], key, mine, r[key])


def test_quality_at_the_default_resolution(volume_cases):
    """AneuPy's default case at the default resolution: every region's dihedral angles at
    least 10 degrees and no radius ratio below 0.05, as reported and as recomputed."""
    case = volume_cases["default-tet4"]
    th = case.vm["thresholds"]
    assert th["min_dihedral_deg"] == 10 and th["min_radius_ratio"] == 0.05
    for r in case.vm["regions"]:
        assert r["min_dihedral_deg"] >= 10, (r["name"], r["min_dihedral_deg"])
        assert r["min_radius_ratio"] >= 0.05, (r["name"], r["min_radius_ratio"])
        assert r["tets_below_dihedral"] == 0 and r["tets_below_radius_ratio"] == 0, r
    check_quality_against_file(case)


@pytest.mark.parametrize("name", ["tet4", "ilt"])
def test_reported_quality_matches_the_file(volume_cases, name):
    check_quality_against_file(volume_cases[name])


def test_dihedral_arithmetic_on_known_tets():
    """The angle code itself: the regular tet has acos(1/3) everywhere and radius ratio 1; the
    corner tet (0, e1, e2, e3) has three right angles and three of acos(1/sqrt(3))."""
    reg = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=np.float64)
    t = np.array([[0, 1, 2, 3]])
    if tet_volumes(reg, t)[0] < 0:
        t = np.array([[0, 2, 1, 3]])
    assert np.allclose(tet_dihedral_angles(reg, t), np.degrees(np.arccos(1 / 3)), atol=1e-12)
    assert abs(tet_radius_ratios(reg, t)[0] - 1) < 1e-12
    corner = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    ang = np.sort(tet_dihedral_angles(corner, np.array([[0, 1, 2, 3]]))[0])
    assert np.allclose(ang, [54.735610317245346] * 3 + [90] * 3, atol=1e-12)


# --------------------------------------------------------------------------------------------
# 6. Determinism


@pytest.mark.parametrize("name", ["tet4", "ilt-binary", "tet10-binary", "hex8-wall-ilt"])
def test_volume_files_do_not_depend_on_thread_count(tmp_path, name):
    args = VOLUME_CASES[name]
    one = run_ok(args + ["--threads", "1"], tmp_path / "t1")
    two = run_ok(args + ["--threads", "2"], tmp_path / "t2")
    names = sorted(p.name for p in one.out.iterdir())
    assert names == sorted(p.name for p in two.out.iterdir())
    assert "mesh.msh" in names
    differ = [n for n in names if n != "report.json"
              and (one.out / n).read_bytes() != (two.out / n).read_bytes()]
    assert not differ, f"files that depend on the thread count: {differ}"
    r1, r2 = (json.loads((c.out / "report.json").read_text()) for c in (one, two))
    r1.pop("timings_ms", None)
    r2.pop("timings_ms", None)
    assert r1["volume_mesh"] == r2["volume_mesh"]


# --------------------------------------------------------------------------------------------
# 7. Bad volume settings


# The rejections happen before any meshing; a coarse case keeps each run short.
VOLUME_COARSE_ARGS = ["--edge-length", "4", "--segments", "16"]

BAD_VOLUME = [
    ("wall_layers_0", ["--wall-layers", "0"], r"wall[_-]layers"),
    ("ilt_layers_0", ["--wall-thickness-ilt", "3", "--ilt-layers", "0"], r"ilt[_-]layers"),
    ("bl_growth_below_1", ["--bl-first-height", "0.1", "--bl-growth", "0.9"], r"bl[_-]growth"),
    # A growth ratio below 1 is wrong whether or not the boundary layer is switched on.
    ("bl_growth_below_1_alone", ["--bl-growth", "0.9"], r"bl[_-]growth"),
    ("bl_first_height_negative", ["--bl-first-height", "-1"], r"bl[_-]first[_-]height"),
    ("bl_first_height_zero", ["--bl-first-height", "0"], r"bl[_-]first[_-]height"),
    ("bl_count_0", ["--bl-first-height", "0.1", "--bl-count", "0"], r"bl[_-]count"),
    # 1 + 1.5 + ... + 1.5^4 = 13.19 mm of boundary layer in a lumen of radius 5 at the necks.
    ("bl_too_thick", ["--bl-first-height", "1", "--bl-growth", "1.5", "--bl-count", "5"],
     r"bl[_-]"),
    ("ilt_cutoff_negative", ["--wall-thickness-ilt", "3", "--ilt-cutoff", "-1"],
     r"ilt[_-]cutoff"),
]


@pytest.mark.parametrize("extra,pattern",
                         [pytest.param(a, p, id=i) for i, a, p in BAD_VOLUME])
@pytest.mark.parametrize("kind", ["tet4", "hex8"])
def test_bad_volume_settings_are_rejected(tmp_path, kind, extra, pattern):
    out = tmp_path / "out"
    out.mkdir()
    proc = run(["idealized", "--volume", kind, *VOLUME_COARSE_ARGS, *extra, "--out", out])
    assert proc.returncode == 2, \
        f"exit {proc.returncode}, expected 2; stderr:\n{proc.stderr}"
    assert re.search(pattern, proc.stderr, re.IGNORECASE), \
        f"stderr does not name the field ({pattern}):\n{proc.stderr}"
    left = sorted(p.name for p in out.rglob("*"))
    assert not left, f"files written on failure: {left}"


def test_good_boundary_layer_is_accepted_and_thin(tmp_path):
    """The counterpart of the rejections: a boundary layer that fits is meshed, and its first
    row of nodes is at the first height inside the lumen wall (at the z = 0 cap)."""
    case = run_ok(["idealized", "--volume", "tet4", *VOLUME_COARSE_ARGS, "--x-shift", "0",
                   "--bl-first-height", "0.2", "--bl-growth", "1.2", "--bl-count", "3",
                   "--formats", "vtu"], tmp_path / "out")
    import meshio

    p = meshio.read(case.out / "mesh.vtu").points
    ring = p[np.abs(p[:, 2]) < 1e-12]
    r = np.unique(np.round(np.hypot(ring[:, 0], ring[:, 1]), 9))
    inside = r[r < 5.0 - 1e-9]
    # The rows at 5 - 0.2, 5 - 0.2 - 0.24, 5 - 0.2 - 0.24 - 0.288 along each ray.
    for want in (4.8, 4.56, 4.272):
        assert np.min(np.abs(inside - want)) < 1e-6, (want, inside[-6:])


# --------------------------------------------------------------------------------------------
# 8. TetGen fills the lumen's surface with the same volume


@pytest.mark.parametrize("name", ["tet4", "ilt"])
def test_tetgen_lumen_volume_equals_our_lumen_tets(volume_cases, tmp_path, name):
    case = volume_cases[name]
    lumen = case.region_names_by_id[1]
    verts, tris = read_obj(case.out / f"{lumen}.obj")
    rc, output, nodes, elems = tetgen(verts, tris, "tet", tmp_path)
    assert rc == 0, f"TetGen failed (exit {rc}):\n{output[-3000:]}"
    theirs = abs(tet_volumes(nodes, elems).sum())
    tets = case.vtu.cells["tetra"]
    ours = tet_volumes(case.vtu.points, tets.conn[tets.region == 1]).sum()
    assert rel(ours, theirs) < 1e-6, (ours, theirs)


def _triangle_keys(corners: np.ndarray) -> np.ndarray:
    """Sorted, orientation-free keys of triangles given by corner positions (m, 3, 3)."""
    c = np.ascontiguousarray(corners, dtype=np.float64).reshape(-1, 3, 3)
    rows = c.view([("x", float), ("y", float), ("z", float)]).reshape(-1, 3)
    return np.sort(np.sort(rows, axis=1).view(np.dtype((np.void, 72))).ravel())


def _area(corners: np.ndarray) -> float:
    return float(0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0],
                                               corners[:, 2] - corners[:, 0]), axis=1).sum())


@pytest.mark.parametrize("name", ["tet4", "ilt"])
def test_volume_faces_against_the_region_surfaces(volume_cases, name):
    """The surface files written with the volume mesh. Every tube face (lumen wall,
    interfaces, outer wall) is the same triangle, by position, in the region surfaces and in
    the face VTP of the volume mesh: the union over the surfaces that carry the tag is the
    VTP, each interface triangle in two surfaces, the outer wall in one. Caps are meshed anew
    by the volume mesher (the wall's sublayer rows and the lumen core's disk template add
    nodes), so a cap's VTP and the region surface's cap are only checked to have one area."""
    case = volume_cases[name]
    names = case.region_names_by_id
    for fid in case.vm["face_ids"]:
        pts, polys, _, _ = case.face_vtp(fid)
        mine = pts[polys[:, :3]]
        if fid >= 10:
            surf = case.vtp(names[fid // 10])
            theirs = surf.points[surf.tris[surf.cell_data["ModelFaceID"] == fid]]
            assert rel(_area(mine), _area(theirs)) < 1e-9, case.face_name(fid)
            continue
        parts = []
        for region in names.values():
            surf = case.vtp(region)
            parts.append(_triangle_keys(
                surf.points[surf.tris[surf.cell_data["ModelFaceID"] == fid]]))
        theirs, times = np.unique(np.concatenate(parts), return_counts=True)
        assert np.array_equal(_triangle_keys(mine), theirs), \
            f"{case.face_name(fid)}: volume faces differ from the region surfaces'"
        want = 2 if fid in INTERFACE_FACE_IDS else 1
        assert np.all(times == want), f"{case.face_name(fid)}: in {set(times)} surfaces, not {want}"
