#!/usr/bin/env bash
# Fuzzes the parsers with libFuzzer: every target of fuzz/ (or those named) for
# FUZZ_SECONDS each (default 1800), growing fuzz/corpus/<target>/ and saving any crash,
# hang or out-of-memory input under fuzz/artifacts/<target>/. Needs the nightly toolchain
# and a C++ compiler; installs cargo-fuzz if it is missing. Prints each run's final
# libFuzzer statistics (executions, corpus size) to fuzz/target/stats-<target>.txt.
#
#   scripts/fuzz.sh                 # all targets, 30 minutes each
#   FUZZ_SECONDS=60 scripts/fuzz.sh bonn model
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
seconds=${FUZZ_SECONDS:-1800}
if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked
fi
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(cargo fuzz list)
fi
mkdir -p target
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "artifacts/$t"
    echo "fuzz: $t for ${seconds} s"
    # -timeout: one input taking 10 s is a hang; -rss_limit_mb: the readers' limits are far
    # below 2 GB, so reaching it is a bug.
    cargo +nightly fuzz run "$t" "corpus/$t" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="artifacts/$t/" 2> >(tee "target/log-$t.txt" >&2) || status=$?
    grep -E "stat::|Done|INFO: seed corpus|#[0-9]+.*DONE" "target/log-$t.txt" \
        > "target/stats-$t.txt" || true
    echo "fuzz: $t: $(grep -E 'stat::number_of_executed_units' "target/stats-$t.txt" || echo 'no statistics'), corpus $(ls "corpus/$t" | wc -l) inputs"
    if [ "${status:-0}" -ne 0 ]; then
        echo "fuzz: $t found a failure, saved in fuzz/artifacts/$t/" >&2
        exit "$status"
    fi
done
