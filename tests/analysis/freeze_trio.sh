#!/usr/bin/env bash
# The committed freeze check of a whole trio (results/freeze-check/trio.csv, docs/validation.md
# "Deposit freeze") is what results/freeze-check/compare-trio computes from the committed
# cases, so the table in the docs cannot go stale against the runs behind it: the script is
# rerun on the committed cg.csv files (fits and a seeded bootstrap, a few seconds) and its
# trio.csv must equal the committed one line for line; the frozen runs must have frozen
# particles and the reference runs none. One PASS/FAIL line each.
# Usage: freeze_trio.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-analysis-freeze-trio
command -v python3 > /dev/null || { echo "SKIP: python3 not found"; exit 77; }
ref="$src/results/scale-R2.2/cases"
frz="$src/results/freeze-check"
check "compare-trio runs on the committed cases" \
  "$frz/compare-trio" "$bin" --ref "$ref"/R2.2_W40_cin0.{2,5,8} --freeze "$frz"/W40_cin0.{2,5,8} --out "$tmp/trio"
check "its trio.csv equals the committed one" cmp "$tmp/trio/trio.csv" "$frz/trio.csv"
diff "$tmp/trio/trio.csv" "$frz/trio.csv" | head -6 | sed 's/^/    /'
check "the frozen trio froze particles, the reference none" python3 - "$ref" "$frz" <<'PY'
import json, sys
ref, frz = sys.argv[1], sys.argv[2]
for c in ("0.2", "0.5", "0.8"):
    a = json.load(open("%s/R2.2_W40_cin%s/run.json" % (ref, c)))
    b = json.load(open("%s/W40_cin%s/run.json" % (frz, c)))
    assert (a.get("freeze") or {}).get("frozen", 0) == 0, c
    assert b["freeze"]["frozen"] > 0 and b["completed"], c
PY
sf_summary
