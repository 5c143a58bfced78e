#!/usr/bin/env bash
# Create (if missing) the repository's Python environment `.venv` and install the pinned
# validation tools into it: pytest, numpy, manifold3d, tetgen, pytetwild, meshio, trimesh, gmsh,
# and OpenCASCADE's bindings (OCP).
#
#   bash scripts/setup-venv.sh           # validation suite (also all scripts/bench-peers.py uses)
#   bash scripts/setup-venv.sh --bench   # plus requirements-bench.txt (no extra pins today)
#
# Idempotent: a stamp file inside .venv records the hash of the requirement files that were
# installed, so a second run with unchanged pins does no pip work at all. Every run ends by
# importing each package, so a wheel that installed but cannot load on this machine fails here
# and not halfway through the test suite.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
venv="$root/.venv"
python="${PYTHON:-python3}"

bench=0
for arg in "$@"; do
    case "$arg" in
        --bench) bench=1 ;;
        -h|--help)
            sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
            exit 0
            ;;
        *)
            echo "setup-venv.sh: unknown argument '$arg' (expected --bench)" >&2
            exit 2
            ;;
    esac
done

reqs=("$here/requirements-validate.txt" "$here/requirements-validate-nodeps.txt")
if [[ $bench -eq 1 ]]; then
    reqs+=("$here/requirements-bench.txt")
fi

if [[ ! -x "$venv/bin/python" ]]; then
    echo "setup-venv: creating $venv" >&2
    "$python" -m venv "$venv"
fi

# One stamp per requirement file, so that adding --bench later installs only gmsh.
install() {
    local force="$1" req name sum stamp
    for req in "${reqs[@]}"; do
        name="$(basename "$req" .txt)"
        sum="$(sha256sum "$req" | cut -c1-16)"
        stamp="$venv/.stamp-$name-$sum"
        if [[ -f "$stamp" && "$force" -eq 0 ]]; then
            continue
        fi
        echo "setup-venv: installing $(basename "$req")" >&2
        rm -f "$venv"/.stamp-"$name"-*
        local deps=()
        # A *-nodeps file pins packages whose own metadata conflicts with our pins (see it).
        if [[ "$name" == *-nodeps ]]; then deps=(--no-deps); fi
        "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
            --no-input --progress-bar off "${deps[@]}" -r "$req"
        touch "$stamp"
    done
}

# Import check: every validator must load, or the suite would fail confusingly later.
mods="numpy pytest manifold3d tetgen pytetwild meshio trimesh gmsh vtkmodules.vtkIOXML vtkmodules.vtkIOLegacy OCP.BRepCheck"
check() {
    "$venv/bin/python" - $mods <<'PY'
import importlib
import sys

failed = []
for name in sys.argv[1:]:
    try:
        importlib.import_module(name)
    except Exception as exc:  # report every broken import, not only the first
        failed.append(f"{name}: {type(exc).__name__}: {exc}")
if failed:
    print("setup-venv: these packages do not import:", *failed, sep="\n  ", file=sys.stderr)
    sys.exit(1)
PY
}

install 0
if ! check; then
    # A stamp says installed but something does not import (a package removed or broken by
    # hand): reinstall once over the same pins, then fail for real.
    echo "setup-venv: reinstalling the pinned packages" >&2
    install 1
    check
fi
