#!/usr/bin/env bash
# Side by side: the lockstep PI run over Zenoh alone and under tidebench-flood, N pairs
# (docs/hostile-input.md). Run from the repository root after cargo build --release --workspace --bins:
#   N=3 RATE=20000 examples/flood_latency.sh
set -euo pipefail
BIN=${BIN:-target/release}
N=${N:-3}
RATE=${RATE:-20000}
for i in $(seq 1 "$N"); do
  for mode in calm flood; do
    port=$(python3 -c 'import socket;s=socket.socket();s.bind(("127.0.0.1",0));print(s.getsockname()[1])')
    out=$(mktemp -d)
    if [ $mode = flood ]; then
      "$BIN/tidebench-flood" --port "$port" --rate-hz "$RATE" --seed "$i" >"$out/flood.json" 2>/dev/null &
      fp=$!
    fi
    "$BIN/tidebench" run scenarios/paper-sinusoid.toml --transport zenoh --only "PI (Table 3)" \
      --port "$port" --out "$out" >/dev/null 2>&1
    [ $mode = flood ] && wait $fp
    python3 - "$out" "$mode" <<'PY'
import json, sys, os
out, mode = sys.argv[1], sys.argv[2]
c = json.load(open(os.path.join(out, "summary.json")))["controllers"][0]
l = c["link"]; rt = l["round_trip"]
extra = ""
f = os.path.join(out, "flood.json")
if os.path.exists(f) and os.path.getsize(f) > 0:
    fj = json.load(open(f)); extra = f" flood {fj['total']} puts at {fj['achieved_rate_hz']:.0f}/s"
print(f"{mode:5} digest {c['digest'][:16]} p50 {rt['p50_us']:8.1f} p99 {rt['p99_us']:8.1f} max {rt['max_us']:9.1f} us  "
      f"refused {l.get('refused_commands')} malformed {l.get('malformed_commands')}{extra}")
PY
    rm -rf "$out"
  done
done
