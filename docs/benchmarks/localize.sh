#!/usr/bin/env bash
# Section "localize" (issue 9): the cascade paper's Table I on simulated
# laser scans (cascades trained here: stages, trees, training time per
# stage), pose errors and match quality D, time per scan, our detector
# against cv::CascadeClassifier on the same exported cascades, and the
# real-data registration of 3DTK scan001 onto scan000. Markdown on stdout.
# Run by docs/generate.sh.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
data="${PERCEPT_SHARED_DATA:-$root/../shared/data}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

cmake --build "$build" --target percept_localize_eval percept_localize_real >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "localize: training and Table I (load average $load) ..." >&2
"$build/tests/bench/percept_localize_eval" --train 100 --test 20 --stages 18 --features 3000 \
  --save "$out/cascades" >"$out/eval.json" 2>"$out/eval.log"
echo "localize: real scans ..." >&2
"$build/tests/bench/percept_localize_real" "$data" >"$out/real.json" 2>/dev/null
/usr/bin/python3 "$here/localize.py" --eval "$out/eval.json" --real "$out/real.json" --load "$load"
