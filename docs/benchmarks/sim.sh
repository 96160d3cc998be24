#!/usr/bin/env bash
# Section "sim" (issue 3): virtual sensors and the scene library - ray
# casting and sensor throughput, the 1 M-ray laser scan, noise statistics
# against the documented options, artefact shares, and one picture per scene
# family (docs/images/sim_<family>.png, drawn by percept render). Markdown on
# stdout. Run by docs/generate.sh; about a minute on the 2-core machine.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

cmake --build "$build" --target percept percept_bench_sim >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "sim: benchmarks (load average $load) ..." >&2
bench="$build/tests/bench/percept_bench_sim"
"$bench" --benchmark_filter='BM_(Cast|Laser|Tof|Kinect|Build)' --benchmark_repetitions=5 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$out/bench.json"
echo "sim: noise statistics and artefacts ..." >&2
"$bench" --benchmark_filter='BM_(Noise|Artefacts)' --benchmark_format=json >"$out/stats.json"

echo "sim: one capture and picture per family ..." >&2
percept="$build/bin/percept"
fine=(--param angular_step_deg=0.25 --param pitch_step_deg=0.25 --param organized=false)
captures=()
for spec in facade:laser tabletop:tof room:kinect kitchen:laser localization:laser tabletop:kinect; do
  family="${spec%%:*}" sensor="${spec#*:}"
  params=()
  [ "$sensor" != laser ] || params=("${fine[@]}")
  dir="$out/${family}_$sensor"
  start=$(date +%s%N)
  "$percept" sim "$family" --sensor "$sensor" --seed 1 --out "$dir" ${params[@]+"${params[@]}"} >/dev/null
  ms=$(( ($(date +%s%N) - start) / 1000000 ))
  png="$root/docs/images/sim_${family}_$sensor.png"
  "$percept" render --in "$dir/cloud.pcd" --out "$png" --label-map "$root/data/label_maps/sim_$family.txt" \
    >/dev/null
  captures+=("$family:$sensor:$dir/ground_truth.json:$ms")
done

/usr/bin/python3 "$here/sim.py" --bench "$out/bench.json" --stats "$out/stats.json" \
  --load "$load" --captures "${captures[@]}"
