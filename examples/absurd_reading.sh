#!/usr/bin/env bash
# One reading in a flume recording replaced by each of VALUES, and what `tidebench diagnose`
# makes of it: the exit status, the discharge coefficient's recalibrated value and 95 % interval,
# the verdict or the error (docs/diagnosis.md, "Recordings"). The recording is a 300 s run of
# the paper scenario's PI; the reading is probe_inlet_cm of line 1001. Run from the repository
# root after cargo build --release -p tidebench (BIN=another/build/dir for another binary):
#   VALUES="1e308 1e150 1e6 100" examples/absurd_reading.sh
# EXTRA=--gaps-allowed passes that flag to diagnose (the reading becomes a gap).
set -euo pipefail
BIN=${BIN:-target/release}
VALUES=${VALUES:-"1e308 1e150 1e6 100"}
EXTRA=${EXTRA:-}
out=$(mktemp -d)
repo=$(pwd)
sed -e 's/duration_s = 1440.0/duration_s = 300.0/' \
    -e "s#\"../models/#\"$repo/models/#" scenarios/paper-sinusoid.toml >"$out/s.toml"
"$BIN/tidebench" run "$out/s.toml" --out "$out/run" >/dev/null 2>&1 || true
rec="$out/run/recording-pi-table-3.csv"
col=$(head -1 "$rec" | tr ',' '\n' | grep -n '^probe_inlet_cm$' | cut -d: -f1)
map='t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]'
for v in none $VALUES; do
  f="$out/r-$v.csv"
  if [ "$v" = none ]; then cp "$rec" "$f"; else
    awk -F, -v OFS=, -v c="$col" -v V="$v" 'NR==1001{$c=V}1' "$rec" >"$f"; fi
  set +e
  "$BIN/tidebench" diagnose --model models/padova-flume.toml --recording "$f" --columns "$map" \
    --out "$out/d-$v" $EXTRA >"$out/o" 2>"$out/e"
  code=$?
  set -e
  cq=$(grep -E 'discharge_coefficient' "$out/o" | sed -E 's/ +/ /g' || true)
  said=$(grep -E 'verdict:|^error' "$out/o" "$out/e" | head -1 | cut -d: -f2- | cut -c1-160 || true)
  echo "$v: exit $code;${cq:- no Cq line};$said"
done
rm -rf "$out"
