#!/usr/bin/env bash
# Regenerates docs/BENCHMARKS.md and the README figure from measurements on
# this machine: the benchmarks (tests/bench, Google Benchmark, JSON) and an
# end-to-end pointwise run on the Oakland scans through perceptd (train on
# five files, label and score the two unseen ones). Needs a built tree
# (deploy/test.sh or cmake --build build) and ../shared/data.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
shared="${PERCEPT_SHARED_DATA:-$root/../shared/data}"
export PERCEPT_SHARED_DATA="$shared" PERCEPT_SOURCE_ROOT="$root"
out="$(mktemp -d)"
trap 'kill "$(cat "$out/pid" 2>/dev/null)" 2>/dev/null || true; rm -rf "$out"' EXIT

cmake --build "$build" --target percept perceptd percept_bench_pointwise percept_bench_label_rpc >/dev/null

load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "benchmarks (load average $load) ..." >&2
"$build/tests/bench/percept_bench_pointwise" --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$out/pointwise.json"
# glibc trims the main thread's heap after every large free, so a caller on
# the main thread page-faults its feature buffers back in on every Label
# (about 100 ms per 100 k points here); perceptd's worker threads do not.
# Keep the main heap for the comparison, as perceptd effectively does.
MALLOC_TRIM_THRESHOLD_=4000000000 MALLOC_MMAP_THRESHOLD_=4000000000 \
  "$build/tests/bench/percept_bench_label_rpc" --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$out/label_rpc.json"

echo "end-to-end pointwise on Oakland through perceptd ..." >&2
"$build/bin/perceptd" --listen 127.0.0.1:0 --model-store "$out/models" >"$out/perceptd.log" 2>&1 &
echo $! >"$out/pid"
for _ in $(seq 100); do grep -q "listening on" "$out/perceptd.log" && break; sleep 0.1; done
addr="$(sed -n 's/.*perceptd listening on \([^ ]*\).*/\1/p' "$out/perceptd.log" | head -1)"
percept=("$build/bin/percept" --server "$addr")
map="$root/data/label_maps/oakland5.txt"
oak="$shared/oakland/oakland_part3_"
start=$(date +%s%N)
"${percept[@]}" train --kind pointwise --name oakland --label-map "$map" \
  --data "$oak"{aj,ak,al,am,an}.xyz_label_conf --wait >"$out/train.txt"
echo "$(( ($(date +%s%N) - start) / 1000000 ))" >"$out/train_ms"
"${percept[@]}" eval --model oakland --label-map "$map" --json \
  --data "$oak"{ao,ap}.xyz_label_conf >"$out/eval.json"
"${percept[@]}" label --model oakland --in "${oak}ao.xyz_label_conf" --out "$out/ao.pcd" \
  --png "$root/docs/images/oakland_labeled.png" >/dev/null

/usr/bin/python3 "$root/docs/render_benchmarks.py" --pointwise "$out/pointwise.json" \
  --label-rpc "$out/label_rpc.json" --eval "$out/eval.json" \
  --train-ms "$(cat "$out/train_ms")" --load "$load" >"$root/docs/BENCHMARKS.md"
echo "wrote docs/BENCHMARKS.md and docs/images/oakland_labeled.png" >&2
