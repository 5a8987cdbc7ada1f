#!/usr/bin/env bash
# Creates the Python environment of the model-file interop test (btf-model/tests/python.rs):
# a venv at .venv-py (override with BTF_PY_VENV) holding numpy and safetensors, the two
# packages a Python user needs to read a sparse-btf model file (README, "Model files").
#
# Needs: python3 (with venv) and access to PyPI (binary wheels only, nothing is compiled).
# Idempotent: does nothing if the venv is complete; rebuilds it if a previous run broke off.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
VENV="${BTF_PY_VENV:-$ROOT/.venv-py}"
PYTHON="${PYTHON:-python3}"
MARKER="$VENV/.sparse-btf-ready"
PINS=(numpy==2.2.6 safetensors==0.6.2)
STAMP="${PINS[*]}"

fail() {
    echo "setup-pyenv: $*" >&2
    exit 1
}

exec 9>"${TMPDIR:-/tmp}/sparse-btf-setup-pyenv.lock"
flock 9

if [[ -f "$MARKER" && "$(cat "$MARKER")" == "$STAMP" ]] && "$VENV/bin/python" -c 'import numpy, safetensors' 2>/dev/null; then
    exit 0
fi

command -v "$PYTHON" >/dev/null || fail "needs $PYTHON (set PYTHON=... to choose another interpreter)"
echo "setup-pyenv: creating $VENV" >&2
rm -rf "$VENV"
"$PYTHON" -m venv "$VENV" || fail "$PYTHON -m venv failed (Debian: apt-get install python3-venv)"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --only-binary=:all: "${PINS[@]}" \
    || fail "pip could not install ${PINS[*]} (no network or no wheel for this platform)"
echo "$STAMP" > "$MARKER"
