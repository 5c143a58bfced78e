"""aneumesh.cohort: the cases of a spec, with their parameters, each buildable."""

from __future__ import annotations

import json

import numpy as np

import aneumesh
from conftest import DATA, assert_same_files, rel, run_cli

SPEC = DATA / "cohort" / "idealized_lhs.json"


def test_cases():
    spec = json.loads(SPEC.read_text())
    cases = list(aneumesh.cohort(SPEC))
    assert len(cases) == spec["count"]
    assert [c.index for c in cases] == list(range(len(cases)))
    assert len({c.id for c in cases}) == len(cases)
    for c in cases:
        lo, hi = spec["parameters"]["radius_dilated"]["uniform"]
        assert lo <= c.params["radius_dilated"] <= hi
        assert c.params["length"] == 120


def test_build_a_case():
    case = next(aneumesh.cohort(SPEC))
    model = case.build()
    report = {r["name"]: r["volume"] for r in model.report["regions"]}
    for name, s in model.surfaces.items():
        assert rel(s.volume(), report[name]) < 1e-9
    assert model.report["inputs"]["radius_dilated"] == case.params["radius_dilated"]
