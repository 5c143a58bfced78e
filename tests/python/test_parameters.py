"""The keyword arguments are exactly the CLI's flags (with `_` for `-`), as the type stubs list
them, and the library accepts every one of them."""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

import aneumesh
from aneumesh import _native
from conftest import DATA, PATIENT, binary

STUB = Path(aneumesh.__file__).with_name("__init__.pyi")
# Flags with no keyword argument: --out is Model.write's folder, --verbose prints a CLI summary.
NOT_KEYWORDS = {"out", "verbose", "help"}
# AneuPy's spelling, accepted beside the flag's.
ALIASES = {"wall_thickness_ILT"}


def cli_flags(mode: str) -> set:
    text = subprocess.run([str(binary()), mode, "--help"], capture_output=True, text=True, check=True).stdout
    flags = {m.replace("-", "_") for m in re.findall(r"^\s+(?:-[a-z], )?--([a-z0-9-]+)", text, re.M)}
    return flags - NOT_KEYWORDS


def stub_params(function: str) -> dict:
    """Parameter name -> annotation source of a function in __init__.pyi."""
    tree = ast.parse(STUB.read_text())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == function)
    args = fn.args.args + fn.args.kwonlyargs
    return {a.arg: ast.unparse(a.annotation) for a in args}


@pytest.mark.parametrize("mode", ["idealized", "sections", "patient", "vmtk", "simvascular"])
def test_stub_keywords_are_the_cli_flags(mode):
    assert set(stub_params(mode)) - ALIASES == cli_flags(mode)


def sample(name: str, annotation: str):
    """A valid value of a parameter, by its annotation."""
    if name == "config":
        return str(DATA / "idealized" / "aneupy_params.json")
    if name in PATIENT:
        return str(PATIENT[name])
    literal = re.search(r"Literal\[['\"]([^'\"]+)", annotation)
    if literal:
        return literal.group(1)
    return {"float": 1.0, "int": 2, "bool": True, "str": "title", "Sequence[str]": ["stl"],
            "Union[bool, Dict[str, float]]": True}[annotation]


@pytest.mark.parametrize("mode", ["idealized", "patient"])
def test_library_accepts_every_keyword(mode):
    params = stub_params(mode)
    base = {k: str(v) for k, v in PATIENT.items()} if mode == "patient" else {}
    for name, annotation in params.items():
        if name in base:
            continue
        fields = {**base, name: sample(name, annotation)}
        if name == "formats":
            fields["volume"] = "tet4"
        # The iliac keywords are the CLI's flat flags; idealized() gathers them into the
        # request's `iliacs` object, and they need iliacs=True as the CLI needs --iliacs.
        if name in aneumesh._ILIAC_KEYS:
            fields = aneumesh._iliacs({**fields, "iliacs": True})
        try:
            _native.Request.from_json(aneumesh._json({"mode": mode, **fields}))
        except ValueError as err:
            assert "unknown field" not in str(err), (name, err)


def test_library_accepts_every_sections_keyword():
    config = str(DATA / "sections" / "aneupy_manual.json")
    for name, annotation in stub_params("sections").items():
        if name == "config":
            continue
        _native.Request.from_json(aneumesh._json({"mode": "sections", "config": config, name: sample(name, annotation)}))


def test_idealized_fields_are_the_librarys():
    """The library's own list of idealized fields (its message for an unknown one) is the
    stub's idealized-only keywords."""
    with pytest.raises(ValueError) as err:
        aneumesh.idealized(no_such_field=1)
    listed = set(re.findall(r"`([A-Za-z_]+)`", str(err.value).split("expected one of", 1)[1]))
    common = set(stub_params("sections")) - {"config"}
    flat = set(aneumesh._ILIAC_KEYS)   # gathered into `iliacs` by idealized() itself
    assert listed == set(stub_params("idealized")) - common - {"config"} - flat
