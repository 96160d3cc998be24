#!/usr/bin/env bash
# percept's quick start, end to end on a fresh Debian 12 machine:
#   installs the Debian packages, builds (Release), starts perceptd with a
#   local model store, trains a pointwise model on the Oakland laser scans in
#   ../shared/data/oakland (or, where that folder is absent, on synthetic
#   "demo street" scenes that percept generates itself), labels an unseen
#   scan (PCD + PNG) and prints the accuracy table on unseen data.
# perceptd keeps running afterwards (its address and pid are printed) unless
# --stop is given.
# Environment: PERCEPT_ADDR (default 127.0.0.1:50051), PERCEPT_SHARED_DATA,
# PERCEPT_BUILD_DIR, PERCEPT_QUICKSTART_DIR.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
work="${PERCEPT_QUICKSTART_DIR:-$root/.quickstart}"
addr="${PERCEPT_ADDR:-127.0.0.1:50051}"
shared="${PERCEPT_SHARED_DATA:-$root/../shared/data}"
stop_after=0
[ "${1:-}" = "--stop" ] && stop_after=1

step() { printf '\n\033[1m== %s\033[0m\n' "$*"; }

step "Installing Debian packages (deploy/install-deps.sh)"
bash "$root/deploy/install-deps.sh"

step "Building (Release) into $build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j"$(nproc)" --target perceptd percept
percept="$build/bin/percept"

mkdir -p "$work"
if [ -f "$work/perceptd.pid" ] && kill -0 "$(cat "$work/perceptd.pid")" 2>/dev/null; then
  step "Stopping the perceptd of an earlier quick start"
  kill "$(cat "$work/perceptd.pid")"
  while kill -0 "$(cat "$work/perceptd.pid")" 2>/dev/null; do sleep 0.2; done
fi

step "Starting perceptd on $addr (model store $work/models)"
"$build/bin/perceptd" --listen "$addr" --model-store "$work/models" --data-root "$work" \
  >"$work/perceptd.log" 2>&1 &
echo $! >"$work/perceptd.pid"
cleanup() { [ $stop_after -eq 1 ] && kill "$(cat "$work/perceptd.pid")" 2>/dev/null || true; }
trap cleanup EXIT
for _ in $(seq 100); do "$percept" --server "$addr" health >/dev/null 2>&1 && break; sleep 0.1; done
"$percept" --server "$addr" health

label_map="$root/data/label_maps/oakland5.txt"
if [ -d "$shared/oakland" ]; then
  step "Data: real Oakland laser scans from $shared/oakland"
  train=("$shared"/oakland/oakland_part3_{aj,ak,al,am,an}.xyz_label_conf)
  test=("$shared"/oakland/oakland_part3_{ao,ap}.xyz_label_conf)
else
  step "Data: ../shared/data is absent; generating synthetic demo street scenes"
  for seed in 1 2 3 101; do
    "$percept" sim demo --seed "$seed" --out "$work/demo_street_$seed.pcd"
  done
  train=("$work"/demo_street_{1,2,3}.pcd)
  test=("$work/demo_street_101.pcd")
fi

step "Training a pointwise model on ${#train[@]} files"
"$percept" --server "$addr" train --kind pointwise --name quickstart-pointwise \
  --label-map "$label_map" --data "${train[@]}" --wait

step "Labeling an unseen scan: $(basename "${test[0]}")"
"$percept" --server "$addr" label --model quickstart-pointwise --in "${test[0]}" \
  --out "$work/labeled.pcd" --png "$work/labeled.png"
echo "wrote $work/labeled.pcd and $work/labeled.png"

step "Accuracy on ${#test[@]} unseen files"
"$percept" --server "$addr" eval --model quickstart-pointwise --label-map "$label_map" \
  --data "${test[@]}"

if [ $stop_after -eq 0 ]; then
  step "perceptd keeps running at $addr (pid $(cat "$work/perceptd.pid")); try: $percept models list"
fi
