#!/usr/bin/env bash
# Section "kitchen" (issue 8): the kitchen CRF paper's Table IV on simulated
# kitchens (several registered laser scans each), fixtures and hinges, the
# multi-LoD planar decomposition against plain PCL RANSAC on a ~1 M-point
# scan, the whole map's time, and the real scans (tabletop, room). Pictures
# in docs/images/kitchen_*.png. Markdown on stdout. Run by docs/generate.sh.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
shared="${PERCEPT_SHARED_DATA:-$root/../shared/data}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

cmake --build "$build" --target percept_kitchen_eval >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "kitchen: Table IV, fixtures, hinges, speed, real scans (load average $load) ..." >&2
"$build/tests/bench/percept_kitchen_eval" --train 10 --test 5 --images "$root/docs/images" \
  --real "$shared" >"$out/eval.json"
load_after="$(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/python3 "$here/kitchen.py" --eval "$out/eval.json" --load "$load / $load_after"
