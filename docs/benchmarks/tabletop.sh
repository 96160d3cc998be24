#!/usr/bin/env bash
# Section "tabletop" (issue 6): the bln paper's Tables I and II on simulated
# composite-sensor table settings, the mOSD segmentation and boxes-vs-
# cylinders figures on real Kinect data, an end-to-end run through perceptd
# (percept train --kind bln, percept eval tabletop), and the tabletop
# benchmarks. Markdown on stdout. Run by docs/generate.sh.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
out="$(mktemp -d)"
trap 'kill "$(cat "$out/pid" 2>/dev/null)" 2>/dev/null || true; rm -rf "$out"' EXIT

cmake --build "$build" --target percept perceptd percept_tabletop_eval percept_bench_tabletop >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "tabletop: Table I on simulated scenes and the mOSD figures (load average $load) ..." >&2
"$build/tests/bench/percept_tabletop_eval" --train 80 --test 30 --test-objects 12 >"$out/eval.json"
echo "tabletop: benchmarks ..." >&2
"$build/tests/bench/percept_bench_tabletop" --benchmark_format=json >"$out/bench.json"

echo "tabletop: end to end through perceptd ..." >&2
source "$here/perceptd.sh"
train=() test=()
for seed in $(seq 1 20); do
  "${percept[@]}" sim tabletop --sensor tof --seed "$seed" --out "$out/train$seed" >/dev/null
  train+=("$out/train$seed/cloud.pcd")
done
for seed in $(seq 200001 200005); do
  "${percept[@]}" sim tabletop --sensor tof --seed "$seed" --param objects=12 \
    --param touching_probability=0.4 --out "$out/test$seed" >/dev/null
  test+=("$out/test$seed/cloud.pcd")
done
start=$(date +%s%N)
"${percept[@]}" train --kind bln --name tabletop-bln --label-map "$root/data/label_maps/sim_tabletop.txt" \
  --param up=0,0,1 --param categories=box,plate,glass,mug,bottle,silverware \
  --data "${train[@]}" --wait >"$out/train.txt"
train_ms=$(( ($(date +%s%N) - start) / 1000000 ))
"${percept[@]}" eval tabletop --model tabletop-bln --json --data "${test[@]}" >"$out/rpc.json"

/usr/bin/python3 "$here/tabletop.py" --eval "$out/eval.json" --bench "$out/bench.json" \
  --rpc "$out/rpc.json" --train-ms "$train_ms" --load "$load"
