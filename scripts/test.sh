#!/usr/bin/env bash
# The project's whole test command: `bash scripts/test.sh` from anywhere in the repository.
#
#   1. the pinned Python validators in .venv (scripts/setup-venv.sh; a no-op when up to date);
#   2. hygiene: rustfmt, clippy with warnings as errors (including the rust-version check,
#      clippy::incompatible_msrv), and rustdoc with warnings as errors;
#   3. the release binary target/release/aneumesh;
#   4. the Rust tests of every crate (doc tests included);
#   5. the black-box validation suite tests/validate, which drives that binary and checks its
#      files with manifold3d, TetGen, fTetWild, meshio, VTK, CalculiX (ccx; installed with
#      apt-get install calculix-ccx when missing) and OpenFOAM's checkMesh (installed with
#      apt-get install openfoam when missing);
#   6. the Python package crates/python, built from source into .venv by pip (maturin), and its
#      tests tests/python, which compare it with that binary.
#
# Any failure stops the run with a non-zero exit.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

step() { printf '\n==> %s\n' "$*" >&2; }

step "Python environment (.venv)"
bash scripts/setup-venv.sh

step "cargo fmt --check"
cargo fmt --all --check

step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo doc --no-deps --workspace (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace

step "cargo build --release -p aneumesh-cli"
cargo build --release -p aneumesh-cli

# The Rust tests run in release, not debug. The step before has already compiled every
# dependency with the release profile, so `cargo test --release` only adds the test harnesses of our own
# crates, while a debug `cargo test` would compile the whole dependency tree a second time
# (the larger cost on 2 cores). Release also makes the sweep and property tests, which mesh
# real models, run many times faster.
step "cargo test --workspace --release"
cargo test --workspace --release

# A solver the validators run, installed with apt-get when its command is missing.
need() {
    local cmd="$1" pkg="$2" sudo=""
    command -v "$cmd" >/dev/null 2>&1 && return 0
    if command -v apt-get >/dev/null 2>&1; then
        if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
        export DEBIAN_FRONTEND=noninteractive
        $sudo apt-get install -y -qq "$pkg" >/dev/null 2>&1 \
            || { $sudo apt-get update -qq >/dev/null && $sudo apt-get install -y -qq "$pkg" >/dev/null; }
    fi
    command -v "$cmd" >/dev/null 2>&1 || { echo "$cmd not found and $pkg could not be installed" >&2; exit 1; }
}

step "CalculiX (ccx) for tests/validate/test_ccx.py"
need ccx calculix-ccx

# Debian's openfoam (v1912) puts checkMesh and the other utilities in /usr/bin; they find their
# etc/controlDict through WM_PROJECT_DIR (/usr/share/openfoam), which test_foam.py sets.
step "OpenFOAM (checkMesh) for tests/validate/test_foam.py"
need checkMesh openfoam

step "validation suite (tests/validate)"
export ANEUMESH_BIN="$root/target/release/aneumesh"
.venv/bin/python -m pytest -q -p no:cacheprovider tests/validate

step "Python package (pip install ./crates/python) and its tests (tests/python)"
.venv/bin/pip install --quiet --disable-pip-version-check --no-input --progress-bar off ./crates/python
.venv/bin/python -m pytest -q -p no:cacheprovider tests/python
