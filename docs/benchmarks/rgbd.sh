#!/usr/bin/env bash
# Section "rgbd" (issue 7): the rgbd-mrf paper's Table I (geometric baseline
# and the MRF with 5-fold cross-validation at regularization 1.0 / 0.2 / 0,
# plus the section V improvements) on simulated rooms and on mOSD, the
# stage timings of one 640 x 480 frame, and pictures of every real frame
# (docs/images/rgbd_*.png). Markdown on stdout. Run by docs/generate.sh.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
sim="${RGBD_SIM_FRAMES:-15}"

cmake --build "$build" --target percept percept_bench_rgbd percept_rgbd_render >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
# RGBD_BENCH_JSON: a percept_bench_rgbd --benchmark_format=json run made
# earlier on a quiet machine (its own load average is in its context).
if [ -n "${RGBD_BENCH_JSON:-}" ]; then
  cp "$RGBD_BENCH_JSON" "$out/bench.json"
else
  echo "rgbd: stage benchmarks (load average $load) ..." >&2
  "$build/tests/bench/percept_bench_rgbd" --benchmark_format=json >"$out/bench.json"
fi
echo "rgbd: Table I on $sim simulated rooms and mOSD ..." >&2
"$build/bin/percept" eval rgbd --sim "$sim" --folds 5 --improved --json >"$out/sim.json"
"$build/bin/percept" eval rgbd --sim 0 --folds 5 --mosd "$PERCEPT_SHARED_DATA/mosd" --json \
  >"$out/mosd.json"
echo "rgbd: pictures of the real frames ..." >&2
"$build/tests/bench/percept_rgbd_render" "$root/docs/images" 2>"$out/render.log"

/usr/bin/python3 "$here/rgbd.py" --eval "$out/sim.json" "$out/mosd.json" --bench "$out/bench.json" --load "$load"
