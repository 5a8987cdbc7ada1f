#!/usr/bin/env bash
# Creates the Python environment of the btf-extractor interop test (tests/tests/all/interop.rs):
# a venv at .venv-interop (override with BTF_INTEROP_VENV) holding btf-extractor 1.7.0, whose
# C++ extension wraps the free btf.hh DFMF/FMF loader (MIT). btf-extractor ships only as an
# sdist that needs Cython < 0.30 and numpy < 2 at build time, so it is built here without
# build isolation against the pinned versions below.
#
# Needs: python3.11 (with venv and headers) and a C++ compiler, installed with apt-get on
# Debian when missing; access to PyPI.
# Idempotent: does nothing if the venv is complete; rebuilds it if a previous run broke off.
set -euo pipefail
# shellcheck source=scripts/apt.sh
source "$(dirname "$0")/apt.sh"

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
VENV="${BTF_INTEROP_VENV:-$ROOT/.venv-interop}"
PYTHON="${PYTHON:-python3.11}"
MARKER="$VENV/.sparse-btf-ready"
STAMP="btf-extractor==1.7.0 numpy==1.26.4 Cython==0.29.37"

# Versions that build and run together (checked on Debian with python 3.11.7, g++).
BUILD_PINS=(numpy==1.26.4 Cython==0.29.37 setuptools==65.5.0 poetry-core==2.5.0)
RUNTIME_PINS=(imageio==2.38.2 pillow==13.0.0 nptyping==1.4.4 typish==1.9.3 simplejpeg==1.9.0)

fail() {
    echo "setup-interop: $*" >&2
    exit 1
}

# One setup at a time (tests run in parallel, CI may run several test binaries).
exec 9>"${TMPDIR:-/tmp}/sparse-btf-setup-interop.lock"
flock 9

if [[ -f "$MARKER" && "$(cat "$MARKER")" == "$STAMP" ]] && "$VENV/bin/python" -c 'import btf_extractor' 2>/dev/null; then
    exit 0
fi

# A fresh Debian 12 with only Rust lacks the interpreter, its venv and headers, and g++:
# installed here with apt-get when this runs as root or with sudo.
missing=()
if ! command -v "$PYTHON" >/dev/null; then
    missing+=(python3.11 python3.11-venv python3.11-dev)
else
    "$PYTHON" -c 'import ensurepip, venv' 2>/dev/null || missing+=(python3.11-venv)
    "$PYTHON" -c 'import os, sysconfig; raise SystemExit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' \
        || missing+=(python3.11-dev)
fi
command -v c++ >/dev/null || command -v g++ >/dev/null || missing+=(g++)
apt_install setup-interop "${missing[@]}"

command -v "$PYTHON" >/dev/null || fail "needs $PYTHON (set PYTHON=... to use another 3.8–3.11 interpreter)"
command -v c++ >/dev/null || command -v g++ >/dev/null || fail "needs a C++ compiler (Debian: apt-get install g++)"

echo "setup-interop: creating $VENV" >&2
rm -rf "$VENV"
"$PYTHON" -m venv "$VENV" || fail "$PYTHON -m venv failed (Debian: apt-get install python3-venv)"
PIP=("$VENV/bin/python" -m pip --disable-pip-version-check --no-input -q)
"${PIP[@]}" install "${BUILD_PINS[@]}" "${RUNTIME_PINS[@]}" || fail "installing the pinned build/runtime packages from PyPI failed"
"${PIP[@]}" install --no-build-isolation --no-deps btf-extractor==1.7.0 \
    || fail "building btf-extractor 1.7.0 (Cython + C++) failed"
"$VENV/bin/python" -c 'import btf_extractor; from btf_extractor import Ubo2014' \
    || fail "btf_extractor was installed but does not import"
echo "$STAMP" >"$MARKER"
echo "setup-interop: ready ($("$VENV/bin/python" --version), btf-extractor 1.7.0)" >&2
