#!/usr/bin/env bash
# btf-model's randomized SVD next to scikit-learn's randomized_svd on the same f32 matrix,
# in one run: same k, same oversampling, same power iterations, 2 threads each, best of 3.
#
#   scripts/compare-sklearn.sh            # 59049 × 1764 → 200, oversampling 20, 3 iterations
#   ROWS=8192 COLS=1764 K=200 scripts/compare-sklearn.sh
#
# Settings (environment): ROWS, COLS, K, OVERSAMPLE, ITERATIONS (default: the project's
# default fitter, RandomizedSvdParams::default() = oversampling 20, 3 power iterations),
# NORMALIZER (sklearn's power_iteration_normalizer, default 'auto' = LU for 3 iterations, what
# a Python user gets), RUNS (3), THREADS (2), PYTHON (python3.11).
#
# Creates .venv-sklearn (numpy, scikit-learn, safetensors from PyPI) on first use, builds the
# rsvd_compare example in release, which writes the matrix once to
# target/experiments/sklearn/matrix-ROWSxCOLS.safetensors (reused on later runs), runs both,
# and prints a table that is also written to target/experiments/sklearn/result.md
# (the raw JSON of both sides next to it).
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT"
ROWS="${ROWS:-59049}"
COLS="${COLS:-1764}"
K="${K:-200}"
OVERSAMPLE="${OVERSAMPLE:-20}"
ITERATIONS="${ITERATIONS:-3}"
NORMALIZER="${NORMALIZER:-auto}"
RUNS="${RUNS:-3}"
THREADS="${THREADS:-2}"
PYTHON="${PYTHON:-python3.11}"
VENV="$ROOT/.venv-sklearn"
OUT="$ROOT/target/experiments/sklearn"
MATRIX="$OUT/matrix-${ROWS}x${COLS}.safetensors"
mkdir -p "$OUT"

fail() {
    echo "compare-sklearn: $*" >&2
    exit 1
}

if ! "$VENV/bin/python" -c 'import numpy, sklearn, safetensors, threadpoolctl' 2>/dev/null; then
    command -v "$PYTHON" >/dev/null || fail "needs $PYTHON (set PYTHON=...)"
    echo "compare-sklearn: creating $VENV" >&2
    rm -rf "$VENV"
    "$PYTHON" -m venv "$VENV" || fail "$PYTHON -m venv failed (Debian: apt-get install python3-venv)"
    "$VENV/bin/pip" install -q numpy scikit-learn safetensors || fail "pip install failed"
fi

cargo build --release -p btf-model --example rsvd_compare

export RAYON_NUM_THREADS="$THREADS" OPENBLAS_NUM_THREADS="$THREADS" OMP_NUM_THREADS="$THREADS" \
    MKL_NUM_THREADS="$THREADS"
LOAD_BEFORE="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "compare-sklearn: rust, $ROWS×$COLS → $K (load $LOAD_BEFORE)" >&2
"$ROOT/target/release/examples/rsvd_compare" --rows "$ROWS" --cols "$COLS" --k "$K" \
    --oversample "$OVERSAMPLE" --iterations "$ITERATIONS" --runs "$RUNS" --matrix "$MATRIX" \
    >"$OUT/rust.json"
LOAD_MID="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "compare-sklearn: scikit-learn (load $LOAD_MID)" >&2
"$VENV/bin/python" "$ROOT/scripts/compare-sklearn.py" --matrix "$MATRIX" --k "$K" \
    --oversample "$OVERSAMPLE" --iterations "$ITERATIONS" --normalizer "$NORMALIZER" \
    --runs "$RUNS" --threads "$THREADS" >"$OUT/sklearn.json"
LOAD_AFTER="$(cut -d' ' -f1-3 /proc/loadavg)"

"$VENV/bin/python" - "$OUT/rust.json" "$OUT/sklearn.json" "$LOAD_BEFORE" "$LOAD_MID" \
    "$LOAD_AFTER" <<'EOF' | tee "$OUT/result.md"
import json, platform, sys
rust, skl = (json.load(open(p)) for p in sys.argv[1:3])
loads = sys.argv[3:6]
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
ratio = skl["best_s"] / rust["best_s"]
derr = 100.0 * (rust["projection_error"] / skl["projection_error"] - 1.0)
def fmt(t): return ", ".join(f"{x:.2f}" for x in t)
print(f"# Randomized SVD: btf-model vs scikit-learn\n")
print(f"{rust['rows']} × {rust['cols']} f32 → k = {rust['k']}, oversampling {rust['oversample']}, "
      f"{rust['power_iterations']} power iterations, {skl['threads']} threads each, best of "
      f"{len(rust['times_s'])}.  ")
print(f"Machine: {cpu}, {platform.node()}; load average (1/5/15 min) before / between / after: "
      f"{loads[0]} / {loads[1]} / {loads[2]}.  ")
v = skl["versions"]
print(f"scikit-learn {v['scikit-learn']}, numpy {v['numpy']}, scipy {v['scipy']}, "
      f"python {v['python']}; BLAS {', '.join(str(b.get('internal_api')) + ' ' + str(b.get('version')) for b in skl['blas'])}.\n")
print("| | best time (s) | all runs (s) | ‖A − UUᵀA‖/‖A‖ | normalisation |")
print("|---|---:|---|---:|---|")
print(f"| btf-model `Fitter::RandomizedSvd` | {rust['best_s']:.3f} | {fmt(rust['times_s'])} | "
      f"{rust['projection_error']:.6f} | {rust['normalizer']} |")
print(f"| sklearn `randomized_svd` | {skl['best_s']:.3f} | {fmt(skl['times_s'])} | "
      f"{skl['projection_error']:.6f} | {skl['normalizer']} |")
print(f"\nOptimum (Eckart–Young, from the construction): {rust['optimum_error']:.6f}.  ")
print(f"**Ratio sklearn / btf-model: {ratio:.2f}×** "
      f"({'btf-model faster' if ratio >= 1 else 'sklearn faster'}); "
      f"btf-model's error is {derr:+.3f} % relative to sklearn's.")
EOF
echo "compare-sklearn: written $OUT/result.md" >&2
