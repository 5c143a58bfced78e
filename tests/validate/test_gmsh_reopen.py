"""gmsh reuses mesh.msh (MSH 4.1) as written (issue 13, part 2): physical volume ids apart from
face ids, a consistent entity hierarchy, nodes classified on their lowest-dimensional entity,
so that a region extracted and saved re-reads with matching node counts, `generate(3)` keeps
the mesh, and no reclassifyNodes() is needed. meshio reads the same file."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import GMSH_VOLUME_OFFSET, run_ok

CASES = {"tet4": ["--volume", "tet4"], "tet10": ["--volume", "tet10"]}


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    out = {}
    for name, args in CASES.items():
        d = tmp_path_factory.mktemp(name)
        run_ok(["idealized", *args, "--formats", "msh", "--edge-length", "3"], d)
        out[name] = d / "mesh.msh"
    return out




def element_counts(gmsh) -> dict:
    """{dim: element count} of the current model."""
    out = {}
    for dim in range(4):
        _, tags, _ = gmsh.model.mesh.getElements(dim)
        out[dim] = sum(len(t) for t in tags)
    return out


@pytest.mark.parametrize("name", sorted(CASES))
def test_groups_and_hierarchy(gmsh_api, meshes, name):
    gmsh = gmsh_api
    gmsh.clear()
    gmsh.open(str(meshes[name]))
    try:
        groups = {(d, t): gmsh.model.getPhysicalName(d, t) for d, t in gmsh.model.getPhysicalGroups()}
        face_ids = {t for d, t in groups if d == 2}
        vol_ids = {t for d, t in groups if d == 3}
        assert {n for (d, _), n in groups.items() if d == 3} == {"lumen", "intima", "media", "adventitia"}
        assert {n for (d, _), n in groups.items() if d == 2} >= {"lumen_wall", "outer_wall", "lumen_inlet"}
        assert all(t > GMSH_VOLUME_OFFSET for t in vol_ids), vol_ids
        assert not face_ids & vol_ids, (face_ids, vol_ids)
        assert groups[(3, GMSH_VOLUME_OFFSET + 1)] == "lumen"
        assert groups[(2, 1)] == "lumen_wall"
        # The hierarchy: volumes bounded by surfaces, surfaces by curves, curves by points.
        surfaces = set(gmsh.model.getEntities(2))
        curves = set(gmsh.model.getEntities(1))
        points = set(gmsh.model.getEntities(0))
        assert curves and points
        bounded = set()
        for d, t in gmsh.model.getEntities(3):
            b = gmsh.model.getBoundary([(d, t)], combined=False, oriented=False)
            assert b and set(b) <= surfaces, (t, b)
            bounded |= set(b)
        assert bounded == surfaces, surfaces - bounded
        for s in surfaces:
            b = gmsh.model.getBoundary([s], combined=False, oriented=False)
            assert b and set(b) <= curves, (s, b)
        for c in curves:
            b = gmsh.model.getBoundary([c], combined=False, oriented=False)
            assert set(b) <= points and b, (c, b)
        # The lumen is bounded by the lumen wall with its normal pointing out of the lumen.
        lumen = gmsh.model.getBoundary([(3, 1)], combined=False, oriented=True)
        assert (2, 1) in lumen, lumen
        # Without reclassifyNodes: each surface's nodes (with its boundary) are those of its
        # elements, and each node belongs to exactly one entity.
        for d, t in surfaces:
            tags, _, _ = gmsh.model.mesh.getNodes(d, t, includeBoundary=True)
            _, _, enodes = gmsh.model.mesh.getElements(d, t)
            assert set(tags.tolist()) == set(np.concatenate(enodes).tolist()), (d, t)
        all_tags, _, _ = gmsh.model.mesh.getNodes()
        per_entity = sum(len(gmsh.model.mesh.getNodes(d, t)[0]) for d, t in gmsh.model.getEntities())
        assert per_entity == len(all_tags) == len(set(all_tags.tolist()))
        # A surface's own nodes (no boundary) are of no other surface. An annulus one element
        # thick (the cap of a 1 mm wall layer against 3 mm edges, which gets one element
        # through it) has every node on its two curves and none of its own; gmsh keeps such a
        # mesh (test_generate_3d_keeps_the_mesh).
        seen: set = set()
        for d, t in surfaces:
            own = set(gmsh.model.mesh.getNodes(d, t)[0].tolist())
            assert not own & seen, (d, t)
            seen |= own
    finally:
        gmsh.clear()


@pytest.mark.parametrize("name", sorted(CASES))
def test_generate_3d_keeps_the_mesh(gmsh_api, meshes, name):
    """`generate(3)` (what `gmsh -3` runs) on the opened file: nothing fails, the nodes and the
    surface and volume elements are unchanged (gmsh adds at most one point element per point
    entity, its 0D mesh)."""
    gmsh = gmsh_api
    gmsh.clear()
    gmsh.open(str(meshes[name]))
    try:
        before = element_counts(gmsh)
        nodes = len(gmsh.model.mesh.getNodes()[0])
        gmsh.model.mesh.generate(3)
        after = element_counts(gmsh)
        assert len(gmsh.model.mesh.getNodes()[0]) == nodes
        assert [after[d] for d in (1, 2, 3)] == [before[d] for d in (1, 2, 3)], (before, after)
        assert after[0] <= before[0] + len(gmsh.model.getEntities(0))
    finally:
        gmsh.clear()


@pytest.mark.parametrize("name", sorted(CASES))
def test_extract_a_region_and_save(gmsh_api, meshes, name, tmp_path):
    """Keep only the media's physical group, save with Mesh.SaveAll=0: gmsh re-reads the file
    with the nodes its header announces, exactly those of the media's elements."""
    gmsh = gmsh_api
    gmsh.clear()
    gmsh.open(str(meshes[name]))
    try:
        media = GMSH_VOLUME_OFFSET + 4
        _, _, enodes = gmsh.model.mesh.getElements(3, 4)
        want_nodes = set(np.concatenate(enodes).tolist())
        want_cells = sum(len(t) for t in gmsh.model.mesh.getElements(3, 4)[1])
        keep = [(3, media)]
        gmsh.model.removePhysicalGroups([g for g in gmsh.model.getPhysicalGroups() if g not in keep])
        gmsh.option.setNumber("Mesh.SaveAll", 0)
        path = tmp_path / f"media_{name}.msh"
        gmsh.write(str(path))
        gmsh.clear()
        text = path.read_text()
        head = text.split("$Nodes\n", 1)[1].split("\n", 1)[0].split()
        gmsh.open(str(path))
        tags, _, _ = gmsh.model.mesh.getNodes()
        assert int(head[1]) == len(tags) == len(want_nodes), (head, len(tags), len(want_nodes))
        assert set(tags.tolist()) == want_nodes
        _, etags, _ = gmsh.model.mesh.getElements(3)
        assert sum(len(t) for t in etags) == want_cells
        assert gmsh.model.getPhysicalGroups() == [(3, media)]
    finally:
        gmsh.option.setNumber("Mesh.SaveAll", 1)
        gmsh.clear()


@pytest.mark.parametrize("name", sorted(CASES))
def test_meshio_reads_it(meshes, name):
    import meshio

    m = meshio.read(meshes[name])
    kinds = {b.type for b in m.cells}
    assert kinds <= {"triangle", "triangle6", "tetra", "tetra10"}, kinds
    vols = np.concatenate([np.asarray(p) for b, p in zip(m.cells, m.cell_data["gmsh:physical"])
                           if b.type.startswith("tetra")])
    assert set(np.unique(vols).tolist()) == {GMSH_VOLUME_OFFSET + r for r in (1, 3, 4, 5)}
    assert {v[0] for k, v in m.field_data.items() if v[1] == 3} == \
        {GMSH_VOLUME_OFFSET + r for r in (1, 3, 4, 5)}
