#!/usr/bin/env bash
# Builds the libFuzzer targets with clang into build-fuzz/ and runs each:
# first over its kept regression inputs (fuzz/regressions/<target>/, crashes
# found earlier; they must not crash now), then fuzzing for SECONDS (default
# 30) from the seed corpus fuzz/corpus/<target>/ (copied, so runs do not
# grow the repository). A crash leaves crash-* in build-fuzz/fuzz/<target>/:
# fix it, then add the input to fuzz/regressions/<target>/. The run ends by
# naming the failed targets and printing their inputs in base64.
#   fuzz/run.sh [SECONDS]           longer runs: fuzz/run.sh 3600
# PERCEPT_FUZZ_SEED and PERCEPT_FUZZ_RUNS fix the seed and bound the number
# of inputs (CI runs PERCEPT_FUZZ_SEED=1 PERCEPT_FUZZ_RUNS=100000 fuzz/run.sh
# 60). Runs still differ a little between machines and runs, since the
# mutations follow coverage feedback: fuzz longer locally before a merge.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${PERCEPT_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds="${1:-30}"
# -O1 with line tables only: the instrumented build of the whole core is the
# slow part, and ASan's reports still name files and lines.
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
  -DPERCEPT_FUZZ=ON -DPERCEPT_WERROR=OFF -DPERCEPT_BUILD_TESTS=OFF >/dev/null
targets=(cloud_readers cloud_proto model_load)
cmake --build "$build" --target "${targets[@]/#/fuzz_}"
failed=()
for t in "${targets[@]}"; do
  work="$build/fuzz/$t"
  # A repeatable run starts from the committed seed corpus alone.
  if [ -n "${PERCEPT_FUZZ_SEED:-}" ]; then rm -rf "$work/corpus"; fi
  mkdir -p "$work/corpus"
  rm -f "$work"/{crash,timeout,oom,leak}-*
  cp -r "$root/fuzz/corpus/$t/." "$work/corpus/" 2>/dev/null || true
  regressions=("$root/fuzz/regressions/$t"/*)
  if [ -e "${regressions[0]}" ]; then
    echo "fuzz: $t: ${#regressions[@]} regression inputs"
    (cd "$work" && "$build/fuzz/fuzz_$t" -runs=0 "${regressions[@]}") || failed+=("$t (regressions)")
  fi
  echo "fuzz: $t: ${seconds} s"
  (cd "$work" && "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -seed="${PERCEPT_FUZZ_SEED:-0}" -runs="${PERCEPT_FUZZ_RUNS:--1}" corpus) ||
    failed+=("$t")
done
# Repeated at the end, where the tail of a CI log shows it.
if [ ${#failed[@]} -eq 0 ]; then
  echo "fuzz: all targets passed"
  exit 0
fi
printf 'fuzz: FAILED %s\n' "${failed[@]}"
for f in "$build"/fuzz/*/{crash,timeout,oom,leak}-*; do
  [ -e "$f" ] && echo "fuzz: input $f (base64): $(base64 -w0 "$f")"
done
exit 1
