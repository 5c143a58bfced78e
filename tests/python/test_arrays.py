"""The numpy arrays of Model.surfaces: shapes and dtypes, the volumes they enclose against the
report's, conforming interfaces, and the same arrays on any thread count and from arrays or
files."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import aneumesh
from conftest import PATIENT, rel, signed_volume


def test_surfaces_are_typed_arrays(default_model):
    surfaces = default_model.surfaces
    assert list(surfaces)[0] == "lumen"
    assert set(surfaces) == {"lumen", "intima", "media", "adventitia"}
    for name, s in surfaces.items():
        assert isinstance(s, aneumesh.Surface) and s.name == name
        assert s.vertices.dtype == np.float64 and s.vertices.ndim == 2 and s.vertices.shape[1] == 3
        assert s.triangles.dtype == np.uint32 and s.triangles.shape[1] == 3
        assert s.face_tags.dtype == np.uint32 and s.face_tags.shape == (len(s.triangles),)
        assert s.global_node_ids.dtype == np.uint32 and s.global_node_ids.shape == (len(s.vertices),)
        assert len(s.triangles) > 1000
        assert int(s.triangles.max()) == len(s.vertices) - 1   # every vertex used, no index out of range
        assert np.all(np.isfinite(s.vertices))
        assert s.vertices.flags.writeable


def test_volumes_equal_report(default_model):
    """The volume enclosed by each region's numpy surface is the report's region volume."""
    report = {r["name"]: r for r in default_model.report["regions"]}
    assert set(report) == set(default_model.surfaces)
    for name, s in default_model.surfaces.items():
        v = signed_volume(s.vertices, s.triangles)
        assert v > 0, name
        assert rel(v, report[name]["volume"]) < 1e-9, (name, v, report[name]["volume"])
        assert rel(s.volume(), v) < 1e-12
        assert len(s.triangles) == report[name]["triangles"]
        assert len(s.vertices) == report[name]["vertices"]


def test_face_tags(default_model):
    lumen = default_model.surfaces["lumen"]
    assert lumen.face_tag_names == {1: "lumen_wall", 11: "lumen_inlet", 12: "lumen_outlet"}
    intima = default_model.surfaces["intima"]
    assert set(intima.face_tag_names.values()) == {"lumen_wall", "intima_media", "intima_inlet", "intima_outlet"}


def test_interfaces_share_vertices(default_model):
    """The lumen wall of the lumen and of the intima are the same vertices: the same positions
    and the same global node ids."""
    s = default_model.surfaces
    def wall_nodes(surface):
        ids = np.unique(surface.triangles[surface.face_tags == 1])
        order = np.argsort(surface.global_node_ids[ids])
        return surface.global_node_ids[ids][order], surface.vertices[ids][order]
    gid_l, pos_l = wall_nodes(s["lumen"])
    gid_i, pos_i = wall_nodes(s["intima"])
    assert np.array_equal(gid_l, gid_i)
    assert np.array_equal(pos_l, pos_i)


def test_same_arrays_on_any_thread_count():
    one = aneumesh.idealized(edge_length=2, threads=1)
    two = aneumesh.idealized(edge_length=2, threads=2)
    for name in one.surfaces:
        a, b = one.surfaces[name], two.surfaces[name]
        assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)
        assert np.array_equal(a.face_tags, b.face_tags)


def test_patient_from_arrays_equals_from_files():
    """Arrays (numpy or nested lists) give the surfaces the files give."""
    from_files = aneumesh.patient(**PATIENT, wall_thickness=1.5)
    arrays = {k: np.loadtxt(v, delimiter=",") for k, v in PATIENT.items()}
    from_arrays = aneumesh.patient(arrays["centerline"], arrays["wall_area"].tolist(),
                                   arrays["lumen_area"], wall_thickness=1.5)
    assert list(from_files.surfaces) == list(from_arrays.surfaces)
    for name, a in from_files.surfaces.items():
        b = from_arrays.surfaces[name]
        assert np.array_equal(a.vertices, b.vertices), name
        assert np.array_equal(a.triangles, b.triangles), name
        assert np.array_equal(a.face_tags, b.face_tags), name


def test_sections_from_dict_equals_from_file():
    import json
    from conftest import DATA

    path = DATA / "sections" / "aneupy_manual.json"
    a = aneumesh.sections(path, edge_length=2)
    b = aneumesh.sections(json.loads(path.read_text()), edge_length=2)
    for name in a.surfaces:
        assert np.array_equal(a.surfaces[name].vertices, b.surfaces[name].vertices)


def test_build_releases_the_gil():
    """Another Python thread keeps running while a build runs."""
    done = threading.Event()
    started = threading.Event()
    result = {}

    def work():
        started.set()
        t0 = time.perf_counter()
        result["model"] = aneumesh.idealized(threads=1)
        result["seconds"] = time.perf_counter() - t0
        done.set()

    count = 0
    thread = threading.Thread(target=work)
    thread.start()
    started.wait()
    while not done.is_set():
        count += 1
    thread.join()
    assert "lumen" in result["model"].surfaces
    # With the GIL held for the whole build this loop could only run in the few switch
    # intervals before and after the native call.
    assert result["seconds"] > 0.01 and count > 10_000, (count, result["seconds"])
