#!/usr/bin/env bash
# Section "localize" (issue 9): the cascade paper's Table I on simulated
# laser scans (cascades trained here: stages, trees, training time per
# stage), pose errors and match quality D, time per scan, our detector
# against cv::CascadeClassifier on the same exported cascades, and the
# real-data registration of 3DTK scan001 onto scan000; then the same through
# perceptd: a cascade model trained by the server from scans it simulates
# (percept train --kind cascade --param sim_scans=N) and scored by percept
# eval localize on captures of the test seeds. LOCALIZE_SIM_SCANS and
# LOCALIZE_TEST_SCANS shrink that part for a quick check. Markdown on stdout.
# Run by docs/generate.sh.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
data="${PERCEPT_SHARED_DATA:-$root/../shared/data}"
out="$(mktemp -d)"
trap '[ -f "$out/pid" ] && kill "$(cat "$out/pid")" 2>/dev/null; rm -rf "$out"' EXIT

[ -n "${PERCEPT_SKIP_BUILD:-}" ] || cmake --build "$build" --target percept_localize_eval percept_localize_real percept_bench_localize percept perceptd >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "localize: training and Table I (load average $load) ..." >&2
# 300 training scans (about 850 chair and 500 other boxes per class, three
# times the paper's 200 positives): on the validation scans 2001-2060, 100
# scans gave joint rates 0.72 / 0.78 / 0.73 / 0.81, 300 gave 0.76 / 0.88 /
# 0.86 / 0.88 (chair, kurt, volksbot, person).
"$build/tests/bench/percept_localize_eval" --train 300 --test 20 --stages 18 --features 3000 \
  --save "$out/cascades" >"$out/eval.json" 2>"$out/eval.log"
echo "localize: the same cascades, detection settings for recall ..." >&2
# Chosen on the validation scans 2001-2060 (docs/BENCHMARKS.md, issue 9 note).
# Mode grouping there, min_neighbors 6: 0.897 / 7, 0.966 / 0, 0.929 / 2,
# 0.879 / 1 (rate / false alarms; area grouping: 0.805 / 5, 0.966 / 0,
# 0.929 / 2, 0.879 / 2).
"$build/tests/bench/percept_localize_eval" --load "$out/cascades" --test 20 --grouping mode \
  --joint-per-window 1 --joint-similar 1 --dense 1 --min-neighbors 6 >"$out/recall.json" \
  2>"$out/recall.log"
"$build/tests/bench/percept_bench_localize" --benchmark_filter=NeuralGas --benchmark_format=json \
  >"$out/gas.json" 2>/dev/null
echo "localize: real scans ..." >&2
"$build/tests/bench/percept_localize_real" "$data" >"$out/real.json" 2>/dev/null
sim_scans="${LOCALIZE_SIM_SCANS:-100}"
test_scans="${LOCALIZE_TEST_SCANS:-20}"
echo "localize: through perceptd ($sim_scans simulated training scans, $test_scans test captures) ..." >&2
source "$here/perceptd.sh"
start=$(date +%s.%N)
"${percept[@]}" train --kind cascade --name objects --param "sim_scans=$sim_scans" --param stages=18 \
  --param features_per_stage=3000 --param min_neighbors=1 --wait >"$out/train.log" 2>&1
train_s=$(echo "$(date +%s.%N) - $start" | bc)
captures=()
for seed in $(seq 1 "$test_scans"); do
  "${percept[@]}" sim localization --seed "$seed" --param fixed_sizes=1 --out "$out/test/$seed" >/dev/null
  captures+=("$out/test/$seed")
done
"${percept[@]}" eval localize --model objects --data "${captures[@]}" --json >"$out/server.json"
/usr/bin/python3 "$here/localize.py" --eval "$out/eval.json" --recall "$out/recall.json" \
  --real "$out/real.json" --gas "$out/gas.json" --load "$load" \
  --server "$out/server.json" --server-train-seconds "$train_s" --server-sim-scans "$sim_scans"
