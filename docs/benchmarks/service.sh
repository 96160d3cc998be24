#!/usr/bin/env bash
# Section "service" (issue 10): Label of 10 k / 100 k / 1 M points
# in-process, through perceptd and the loopback transport floor
# (percept_bench_service); the load test (16 clients, p50/p99, throughput,
# resident memory); a 10 M-point cloud uploaded and labeled by upload_id with
# the server's peak resident memory (percept_large_cloud). Markdown on
# stdout. Run by docs/generate.sh. PERCEPT_LOAD_SECONDS (default 60) and
# PERCEPT_LARGE_POINTS (default 10000000) shorten the runs.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

cmake --build "$build" --target perceptd percept_bench_service percept_load percept_large_cloud \
  >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "service: Label in-process / through perceptd / transport floor (load $load) ..." >&2
# As in the pointwise section: glibc's main-heap trimming off, which
# perceptd's worker threads never pay (docs/benchmarks/pointwise.sh).
MALLOC_TRIM_THRESHOLD_=4000000000 MALLOC_MMAP_THRESHOLD_=4000000000 \
  "$build/tests/bench/percept_bench_service" --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$out/service.json"
echo "service: load test ..." >&2
"$build/tests/bench/percept_load" "$build/bin/perceptd" --clients 16 \
  --seconds "${PERCEPT_LOAD_SECONDS:-60}" | head -1 >"$out/load.json"
echo "service: large cloud ..." >&2
"$build/tests/bench/percept_large_cloud" "$build/bin/perceptd" \
  "${PERCEPT_LARGE_POINTS:-10000000}" >"$out/large.json"
/usr/bin/python3 "$here/service.py" --service "$out/service.json" --load-test "$out/load.json" \
  --large "$out/large.json" --load "$load"
