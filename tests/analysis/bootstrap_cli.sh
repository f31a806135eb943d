#!/usr/bin/env bash
# `segflux fit --bootstrap N --seed S` end to end on the hostile-cg corpus' good table (a
# time-averaged table: x-column units): fit.json gets the "bootstrap" object with the intervals,
# the summary prints them, the same seed gives the same fit.json, and bad values are usage errors
# (exit 2). Usage: bootstrap_cli.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-analysis-bootstrap-cli
cg=$src/tests/continuum/hostile-cg/good.csv
"$bin" fit "$cg" --out "$tmp/a" --no-plot --bootstrap 40 --seed 7 > "$tmp/a.log" 2>&1
check "fit --bootstrap 40 runs" test $? -eq 0
check "summary prints the intervals" grep -q "bootstrap: 40 of 40 replicates fitted, circular blocks of .* x columns (seed 7)" "$tmp/a.log"
check "fit.json is valid JSON with the bootstrap object" python3 -c "
import json, sys
j = json.load(open('$tmp/a/fit.json'))
b = j['bootstrap']
assert b['replicates'] == 40 and b['seed'] == 7 and b['unit'] == 'x_column' and b['level'] == 0.9
for k in ('A_l', 'B_l', 'A_s', 'B_s', 'cs_peak', 'phi_max', 'S_prime'):
    assert b[k]['lo'] <= b[k]['hi'], k
assert abs(b['A_l']['estimate'] - j['quadratic']['A_l']) < 1e-9
"
"$bin" fit "$cg" --out "$tmp/b" --no-plot --bootstrap 40 --seed 7 > /dev/null 2>&1
check "same seed, same fit.json" cmp -s "$tmp/a/fit.json" "$tmp/b/fit.json"
for bad in "--bootstrap 5" "--bootstrap abc" "--seed -1" "--block 0" "--level 1.5"; do
  "$bin" fit "$cg" --out "$tmp/c" --no-plot $bad > "$tmp/c.log" 2>&1
  check "usage error for $bad (exit 2)" test $? -eq 2
done
sf_summary
