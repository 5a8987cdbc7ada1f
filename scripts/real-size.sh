#!/usr/bin/env bash
# A material the size UBO2014 ships, end to end: 400×400 texels at 151×151 directions as a
# DFMF file, fitted with the paper's 128×128 crop, measured at 1369 pairs (pmap7) and
# reconstructed whole as factors. Prints each step's wall time and peak memory.
#
# scripts/real-size.sh [OUT] (default target/real-size). Steps whose output exists are
# skipped, so an interrupted run resumes. The materials are the built-in wood class: each
# is synthesised at 128×128 texels, stored as a DFMF of 100 components per channel and
# repeated with mirroring to 400×400 (btf-io's mirror_tile example), so the file has the
# real size and a real file's factored layout.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/real-size}"
class=wood
side=400
components=100
mkdir -p "$out/small" "$out/full"
cargo build --release --quiet -p btf-cli
cargo build --release --quiet -p btf-io --example mirror_tile
btf=target/release/btf
log="$out/steps.tsv"
[[ -f "$log" ]] || printf 'step\tseconds\tpeak_MiB\n' >"$log"

# step NAME OUTPUT COMMAND...: runs COMMAND unless OUTPUT exists, recording time and memory.
step() {
    local name="$1" output="$2"
    shift 2
    if [[ -e "$output" ]]; then
        echo "$name: $output exists, skipped" >&2
        return
    fi
    echo "$name …" >&2
    /usr/bin/time -f "%e %M" -o "$out/.time" "$@"
    read -r seconds kib <"$out/.time"
    printf '%s\t%s\t%s\n' "$name" "$seconds" "$((kib / 1024))" | tee -a "$log" >&2
}

for i in $(seq -w 1 12); do
    small="$out/small/$class$i.btf"
    step "synth-$i" "$small" "$btf" synth --class "$class" --index "$((10#$i))" --size 128 \
        --sampling dome151 --components "$components" -o "$small"
    step "tile-$i" "$out/full/$class$i.btf" target/release/examples/mirror_tile "$small" "$side" \
        "$out/full/$class$i.btf"
done
mkdir -p "$out/train"
for i in $(seq -w 1 11); do ln -sf "../full/$class$i.btf" "$out/train/$class$i.btf"; done

step fit "$out/model.safetensors" "$btf" fit --from "$out/train" --crop 136,136,128,128 \
    --kind abrdf --components 128,64,64 --keep 1024 --checkpoints "$out/checkpoints" \
    -o "$out/model.safetensors"
step sample "$out/pmap7.json" "$btf" sample --model "$out/model.safetensors" --strategy pmap7 \
    -o "$out/pmap7.json"
step measure "$out/measured" "$btf" measure "$out/full/${class}12.btf" --samples "$out/pmap7.json" \
    -o "$out/measured"
step reconstruct "$out/reconstructed.btf" "$btf" reconstruct --model "$out/model.safetensors" \
    --samples "$out/pmap7.json" --measurements "$out/measured" --factored --json \
    -o "$out/reconstructed.btf"
# The reconstruction against the truth on two 128×128 crops: the fitted centre and a corner
# the fit never saw. JSON is written to a temporary first, so a stopped run leaves none.
for crop in center:136,136,128,128 corner:0,0,128,128; do
    name="${crop%%:*}"
    step "compare-$name" "$out/compare-$name.json" sh -c "'$btf' compare '$out/full/${class}12.btf' \
        '$out/reconstructed.btf' --crop ${crop#*:} --json >'$out/.compare.json' \
        && mv '$out/.compare.json' '$out/compare-$name.json'"
done
cat "$log"
