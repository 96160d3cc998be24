#!/usr/bin/env bash
# Three perceptd replicas on one machine without Docker: the compose setup's
# shared model store on loopback. Starts them (ports 50061-50063, store
# polled every second), trains a pointwise model through replica 1, then
# asks each replica directly which version it serves until all three serve
# the new one, and labels a scan through a round-robin channel over all
# three. The replicas keep running (their pids are printed) unless --stop is
# given. Needs a built tree (deploy/test.sh or deploy/quickstart.sh).
# Environment: PERCEPT_BUILD_DIR, PERCEPT_REPLICAS_DIR, PERCEPT_REPLICA_PORT.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
work="${PERCEPT_REPLICAS_DIR:-$root/.replicas}"
port="${PERCEPT_REPLICA_PORT:-50061}"
stop_after=0
[ "${1:-}" = "--stop" ] && stop_after=1
percept="$build/bin/percept"
[ -x "$percept" ] && [ -x "$build/bin/perceptd" ] || {
  echo "replicas.sh: build first (cmake --build $build --target perceptd percept)" >&2
  exit 2
}

step() { printf '\n\033[1m== %s\033[0m\n' "$*"; }
mkdir -p "$work"
for pidfile in "$work"/replica*.pid; do
  [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
done

addresses=()
for r in 1 2 3; do
  addr="127.0.0.1:$((port + r - 1))"
  addresses+=("$addr")
  "$build/bin/perceptd" --listen "$addr" --model-store "$work/store" --data-root "$work" \
    --jobs-dir "$work/jobs$r" --store-poll-s 1 >"$work/replica$r.log" 2>&1 &
  echo $! >"$work/replica$r.pid"
done
cleanup() {
  [ $stop_after -eq 1 ] || return 0
  for r in 1 2 3; do kill "$(cat "$work/replica$r.pid")" 2>/dev/null || true; done
}
trap cleanup EXIT
for addr in "${addresses[@]}"; do
  for _ in $(seq 100); do "$percept" --server "$addr" health >/dev/null 2>&1 && break; sleep 0.1; done
done
step "Three replicas sharing $work/store: ${addresses[*]}"

"$percept" sim demo --seed 1 --out "$work/train.pcd" >/dev/null
"$percept" sim demo --seed 101 --out "$work/test.pcd" >/dev/null
version() {
  { "$percept" --server "$1" models show demo 2>/dev/null || true; } |
    awk '$1 == "version:" {print $2; exit}'
}
before="$(version "${addresses[0]}")"
want=$(( ${before:-0} + 1 ))
step "Training demo (version $want) through replica 1 (${addresses[0]})"
"$percept" --server "${addresses[0]}" train --kind pointwise --name demo \
  --label-map "$root/data/label_maps/oakland5.txt" --data "$work/train.pcd" --wait

step "Which version each replica serves (polled every 0.5 s)"
start=$(date +%s%N)
for r in 1 2 3; do
  addr="${addresses[$((r - 1))]}"
  for _ in $(seq 60); do [ "$(version "$addr")" = "$want" ] && break; sleep 0.5; done
  got="$(version "$addr")"
  ms=$(( ($(date +%s%N) - start) / 1000000 ))
  echo "replica $r ($addr): demo version ${got:-none}, ${ms} ms after the commit"
  [ "$got" = "$want" ] || { echo "replica $r never served version $want" >&2; exit 1; }
done

step "Labeling through a round-robin channel over all three"
target="ipv4:$(IFS=,; echo "${addresses[*]}")"
"$percept" --server "$target" label --model demo --in "$work/test.pcd" --out "$work/labeled.pcd"
if [ $stop_after -eq 0 ]; then
  echo
  echo "replicas keep running: pids $(cat "$work"/replica*.pid | tr '\n' ' ')(stop: deploy/replicas.sh --stop)"
fi
