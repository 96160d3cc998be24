#!/usr/bin/env bash
# Section "amn" (issue 4): amn against pointwise on the Oakland scans (three
# splits, pooled), an end-to-end run through perceptd, the training-set
# reduction variants, and the amn benchmarks (learning, labeling, inference
# from 10 k to 1 M points, the dlib peer). Markdown on stdout. Run by
# docs/generate.sh; takes about ten minutes on the 2-core machine.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
shared="${PERCEPT_SHARED_DATA:-$root/../shared/data}"
out="$(mktemp -d)"
trap 'kill "$(cat "$out/pid" 2>/dev/null)" 2>/dev/null || true; rm -rf "$out"' EXIT

# PERCEPT_SKIP_BUILD=1 uses the binaries already in $build.
[ -n "${PERCEPT_SKIP_BUILD:-}" ] || cmake --build "$build" --target percept perceptd percept_amn_eval percept_bench_amn >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
eval_bin="$build/tests/bench/percept_amn_eval"
echo "amn: three splits, amn and pointwise (load average $load) ..." >&2
"$eval_bin" --cross-validate >"$out/cv.json"
reduction=()
for variant in "pure subtrees, max_merge 256 (default)=max_merge=256" \
  "pure subtrees, max_merge 0 (the paper's)=max_merge=0" \
  "depth, d_max 14=reduction=depth" "none=reduction=none"; do
  label="${variant%%=*}"
  file="$out/reduction$((${#reduction[@]})).json"
  echo "amn: reduction $label ..." >&2
  "$eval_bin" --no-pointwise --param "${variant#*=}" >"$file"
  reduction+=("$label=$file")
done
echo "amn: benchmarks ..." >&2
"$build/tests/bench/percept_bench_amn" --benchmark_format=json >"$out/bench.json"

echo "amn: end to end on Oakland through perceptd ..." >&2
source "$here/perceptd.sh"
map="$root/data/label_maps/oakland5.txt"
oak="$shared/oakland/oakland_part3_"
start=$(date +%s%N)
"${percept[@]}" train --kind amn --name oakland-amn --label-map "$map" \
  --data "$oak"{aj,ak,al,am,an}.xyz_label_conf --wait >"$out/train.txt"
train_ms=$(( ($(date +%s%N) - start) / 1000000 ))
"${percept[@]}" eval --model oakland-amn --json --data "$oak"{ao,ap}.xyz_label_conf >"$out/eval.json"

/usr/bin/python3 "$here/amn.py" --cross-validate "$out/cv.json" --eval "$out/eval.json" \
  --train-ms "$train_ms" --reduction "${reduction[@]}" --bench "$out/bench.json" --load "$load"
