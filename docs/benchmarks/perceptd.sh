# Sourced by section scripts: starts perceptd on a free loopback port with a
# store under $out and sets $addr and the percept command array. Needs
# $build and $out; the section's EXIT trap kills "$(cat "$out/pid")".
"$build/bin/perceptd" --listen 127.0.0.1:0 --model-store "$out/models" >"$out/perceptd.log" 2>&1 &
echo $! >"$out/pid"
for _ in $(seq 100); do grep -q "listening on" "$out/perceptd.log" && break; sleep 0.1; done
addr="$(sed -n 's/.*perceptd listening on \([^ ]*\).*/\1/p' "$out/perceptd.log" | head -1)"
percept=("$build/bin/percept" --server "$addr")
