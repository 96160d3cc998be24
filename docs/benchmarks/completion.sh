#!/usr/bin/env bash
# Section "completion" (issue 5): the amn paper's section-4 experiment on
# simulated facades with occluding trees (percept_completion_eval: amn
# trained on seeds 1-3, tested on 101-106), with the linear-interpolation
# baseline and the stage times; the sub-class threshold sweep on the
# development seeds 1-6 (never the test seeds); the 100 k-point label +
# complete benchmark (percept_bench_completion); the Oakland smoke test
# (percept_completion_oakland, picture to docs/images/completion_oakland.png).
# Markdown on stdout. Run by docs/generate.sh.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

cmake --build "$build" --target percept_completion_eval percept_bench_completion \
  percept_completion_oakland >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "completion: the section-4 experiment (load average $load) ..." >&2
"$build/tests/bench/percept_completion_eval" >"$out/eval.json"
for t in 0.15 0.2 0.25; do
  echo "completion: development seeds, subclass_threshold=$t ..." >&2
  "$build/tests/bench/percept_completion_eval" --test 1,2,3,4,5,6 \
    --option "subclass_threshold=$t" >"$out/dev_$t.json"
done
bench_load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "completion: label + complete benchmark (load average $bench_load) ..." >&2
"$build/tests/bench/percept_bench_completion" --benchmark_format=json >"$out/bench.json" \
  2>/dev/null
oakland=()
if [[ -n "${PERCEPT_SHARED_DATA:-}" && -f "$PERCEPT_SHARED_DATA/oakland/oakland_part3_ao.xyz_label_conf" ]]; then
  echo "completion: Oakland smoke test ..." >&2
  "$build/tests/bench/percept_completion_oakland" \
    "$PERCEPT_SHARED_DATA/oakland/oakland_part3_ao.xyz_label_conf" "$out/oakland" >/dev/null
  mkdir -p "$root/docs/images"
  cp "$out/oakland/completed.png" "$root/docs/images/completion_oakland.png"
  oakland=(--oakland "$out/oakland/report.json")
fi
/usr/bin/python3 "$here/completion.py" --eval "$out/eval.json" --load "$load" \
  --dev "$out"/dev_*.json --bench "$out/bench.json" --bench-load "$bench_load" "${oakland[@]}"
