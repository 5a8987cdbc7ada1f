#!/usr/bin/env bash
# The project's test command (README): every test, doc test and example of the workspace,
# with benches run once each in test mode so they cannot rot.
# Then the README's two commands as a new user runs them, one after the other in one clone
# (scripts/new-user.sh), and the SLURM run (`cargo xtask slurm`). What a test needs from
# outside (btf-extractor for the interop check, SLURM) is installed by scripts/ on first use.
set -euo pipefail
cd "$(dirname "$0")/.."
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-2}" RAYON_NUM_THREADS="${RAYON_NUM_THREADS:-2}"
# Each stage's wall time on stderr, so a slow stage shows in CI's log.
stage() {
    local start=$SECONDS
    "$@"
    echo "test.sh: $* took $((SECONDS - start)) s" >&2
}
stage cargo test --workspace --all-targets
# The binary that build made serves the stages below (building `-p btf-cli` alone would
# resolve other features and profile and compile the tree again).
BTF="$PWD/target/debug/btf"
# The library workflow the README shows, run (the test build above only compiles examples);
# the test profile reuses that build's artifacts.
stage cargo build --quiet --profile test --workspace --example pipeline
stage target/debug/examples/pipeline
stage cargo test --workspace --doc
# What a new user does in one clone: the demo twice (it resumes), then cargo again.
stage ./scripts/new-user.sh
# The sharded fit and the tiled reconstruction on a real one-node SLURM cluster
# (scripts/slurm.sh installs and starts it, the run stops it).
stage cargo xtask slurm --btf "$BTF"
stage env BTF_CLI="$BTF" ./scripts/test-python.sh  # the Python package: its venv, `pip install ./python`, pytest on python/tests
