#!/usr/bin/env bash
# Section "completion" (issue 5): the amn paper's section-4 experiment on
# simulated facades with occluding trees (percept_completion_eval: amn
# trained on seeds 1-3, tested on 101-103), with the linear-interpolation
# baseline and the stage times. Markdown on stdout. Run by docs/generate.sh.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${PERCEPT_BUILD_DIR:-$root/build}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

cmake --build "$build" --target percept_completion_eval >/dev/null
load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "completion: the section-4 experiment (load average $load) ..." >&2
"$build/tests/bench/percept_completion_eval" >"$out/eval.json"
/usr/bin/python3 "$here/completion.py" --eval "$out/eval.json" --load "$load"
