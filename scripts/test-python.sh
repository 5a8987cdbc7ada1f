#!/usr/bin/env bash
# The Python package's tests (python/tests, pytest), as the README's test command runs them:
# a venv at .venv-python (override with BTF_PYTHON_VENV) holding maturin, numpy, pytest,
# matplotlib, tqdm and OpenEXR's bindings from PyPI; the package installed into it with the
# README's command (`pip install ./python`: maturin builds the extension, a workspace member,
# in release mode in the workspace's target/, so a second run rebuilds nothing); and
# the `btf` binary the tests compare against (BTF_CLI, else `cargo build -p btf-cli`).
#
# Needs: python3.11 or another python3 >= 3.9 with venv (PYTHON=... to choose), installed
# with apt-get on Debian when missing; access to PyPI. Arguments go to pytest.
# Idempotent: the venv is made once and rebuilt only if a previous setup broke off.
set -euo pipefail
# shellcheck source=scripts/apt.sh
source "$(dirname "$0")/apt.sh"

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
VENV="${BTF_PYTHON_VENV:-$ROOT/.venv-python}"
PYTHON="${PYTHON:-python3.11}"
MARKER="$VENV/.sparse-btf-ready"
# Lower bounds only: the package supports numpy 1.24 to 2.x; tests run on the newest.
PINS=("maturin>=1.9.4,<2" "numpy>=1.24" "pytest>=7.4" "matplotlib>=3.7" "tqdm>=4.66" "openexr>=3.2")
STAMP="${PINS[*]}"

fail() {
    echo "test-python: $*" >&2
    exit 1
}

# One setup at a time (two checkouts' test runs may share a machine).
exec 9>"${TMPDIR:-/tmp}/sparse-btf-test-python.lock"
flock 9

new_enough() { "$1" -c 'import sys; sys.exit(sys.version_info < (3, 9))' 2>/dev/null; }

if ! [[ -f "$MARKER" && "$(cat "$MARKER")" == "$STAMP" ]] \
    || ! "$VENV/bin/python" -c 'import numpy, pytest, matplotlib, tqdm, OpenEXR' 2>/dev/null; then
    if ! command -v "$PYTHON" >/dev/null && command -v python3 >/dev/null && new_enough python3; then
        PYTHON=python3
    fi
    # A fresh Debian 12 with only Rust lacks an interpreter with venv (as scripts/setup-interop.sh).
    missing=()
    if ! command -v "$PYTHON" >/dev/null; then
        missing+=(python3.11 python3.11-venv)
        PYTHON=python3.11
    elif ! "$PYTHON" -c 'import ensurepip, venv' 2>/dev/null; then
        missing+=("$(basename "$PYTHON")-venv")
    fi
    apt_install test-python "${missing[@]}"
    command -v "$PYTHON" >/dev/null || fail "needs $PYTHON (set PYTHON=... to another python3 >= 3.9)"
    new_enough "$PYTHON" || fail "$PYTHON is older than 3.9"

    echo "test-python: creating $VENV" >&2
    rm -rf "$VENV"
    "$PYTHON" -m venv "$VENV" || fail "$PYTHON -m venv failed (Debian: apt-get install python3-venv)"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "${PINS[@]}" \
        || fail "pip could not install ${PINS[*]} from PyPI"
    echo "$STAMP" >"$MARKER"
fi

cd "$ROOT"
# The tests compare with the `btf` binary: the one the test command's workspace build made
# (BTF_CLI), else a build of it.
if [[ -z "${BTF_CLI:-}" ]]; then
    cargo build --quiet -p btf-cli
    BTF_CLI="$ROOT/target/debug/btf"
fi
[[ -x "$BTF_CLI" ]] || fail "BTF_CLI=$BTF_CLI is not an executable"
echo "test-python: pip install ./python" >&2
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check ./python \
    || fail "pip install ./python failed"
export PYTHONDONTWRITEBYTECODE=1 BTF_CLI
"$VENV/bin/python" -m pytest -p no:cacheprovider python/tests "$@"
