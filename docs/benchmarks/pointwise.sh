#!/usr/bin/env bash
# Section "pointwise" (foundation issue): the pointwise benchmarks, Label
# in-process vs through perceptd, and an end-to-end Oakland run through
# perceptd (train on five files, label and score the two unseen ones; the
# README figure). Markdown on stdout. Run by docs/generate.sh.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
shared="${PERCEPT_SHARED_DATA:-$root/../shared/data}"
out="$(mktemp -d)"
trap 'kill "$(cat "$out/pid" 2>/dev/null)" 2>/dev/null || true; rm -rf "$out"' EXIT

cmake --build "$build" --target percept perceptd percept_bench_pointwise percept_bench_label_rpc >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "pointwise: benchmarks (load average $load) ..." >&2
"$build/tests/bench/percept_bench_pointwise" --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$out/pointwise.json"
# glibc trims the main thread's heap after every large free, so a caller on
# the main thread page-faults its feature buffers back in on every Label
# (about 100 ms per 100 k points here); perceptd's worker threads do not.
# Keep the main heap for the comparison, as perceptd effectively does.
MALLOC_TRIM_THRESHOLD_=4000000000 MALLOC_MMAP_THRESHOLD_=4000000000 \
  "$build/tests/bench/percept_bench_label_rpc" --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$out/label_rpc.json"

echo "pointwise: end to end on Oakland through perceptd ..." >&2
source "$here/perceptd.sh"
map="$root/data/label_maps/oakland5.txt"
oak="$shared/oakland/oakland_part3_"
start=$(date +%s%N)
"${percept[@]}" train --kind pointwise --name oakland --label-map "$map" \
  --data "$oak"{aj,ak,al,am,an}.xyz_label_conf --wait >"$out/train.txt"
train_ms=$(( ($(date +%s%N) - start) / 1000000 ))
"${percept[@]}" eval --model oakland --label-map "$map" --json \
  --data "$oak"{ao,ap}.xyz_label_conf >"$out/eval.json"
"${percept[@]}" label --model oakland --in "${oak}ao.xyz_label_conf" --out "$out/ao.pcd" \
  --png "$root/docs/images/oakland_labeled.png" >/dev/null

/usr/bin/python3 "$here/pointwise.py" --pointwise "$out/pointwise.json" \
  --label-rpc "$out/label_rpc.json" --eval "$out/eval.json" --train-ms "$train_ms" --load "$load"
