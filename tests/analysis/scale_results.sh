#!/usr/bin/env bash
# The committed scale study (results/scale-R2.2) is consistent with itself, one PASS/FAIL line
# each (the study is not rerun here; issue 14):
#  - table.csv has a row per heap length with at least one finished case (that the demo
#    report's reader accepts it is checked in tests/analysis/scale_table.c);
#  - each row's `cases` and `c_inlets` are exactly the committed finished cases of that W
#    (cases/R2.2_W<W>_cin<c>/run.json with "completed": true and a cg.csv);
#  - each committed finished case's c_inlet and W in its case.ini are those of its name;
#  - no row claims an extrapolation (finite S_prime at W = 200) with fewer than three complete
#    heap lengths;
#  - sensitivity.csv (results/scale-R2.2/sensitivity) covers exactly the complete heap lengths,
#    and its baseline row of each W (the study's own choices) has the table's A_l, B_l, S' and
#    c_s,peak, so neither file is stale against the other.
# Usage: scale_results.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-analysis-scale-results
command -v python3 > /dev/null || { echo "SKIP: python3 not found"; exit 77; }
dir="$src/results/scale-R2.2"
check "table.csv is there" test -s "$dir/table.csv"
python3 - "$dir" > "$tmp/out" 2>&1 <<'PY'
import csv, json, os, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(os.path.join(d, "table.csv"))))
done = {}
for name in sorted(os.listdir(os.path.join(d, "cases"))):
    c = os.path.join(d, "cases", name)
    try:
        j = json.load(open(os.path.join(c, "run.json")))
    except (OSError, ValueError):
        continue
    if not j.get("completed") or not os.path.isfile(os.path.join(c, "cg.csv")):
        continue
    W, cin = name.split("_W")[1].split("_cin")
    ini = open(os.path.join(c, "case.ini")).read().replace(" ", "")
    if ("w=%sdl" % W) not in ini or ("c_inlet=%s" % cin) not in ini:
        print("MISMATCH case.ini of %s" % name)
    done.setdefault(W, []).append(cin)
bad = 0
numeric = [r for r in rows if r["W_dl"].replace(".", "").isdigit()]
for r in numeric:
    W = r["W_dl"]
    want = done.get(W, [])
    if int(r["cases"]) != len(want) or sorted(r["c_inlets"].split()) != sorted(want):
        print("ROW %s: table says %s cases (%s), committed finished cases: %s" % (W, r["cases"], r["c_inlets"], want))
        bad += 1
for W in done:
    if W not in [r["W_dl"] for r in numeric]:
        print("ROW %s missing: committed finished cases %s" % (W, done[W]))
        bad += 1
complete = sum(1 for r in numeric if int(r["cases"]) >= 3)
ext = [r for r in rows if r["W_dl"].startswith("200")]
if ext and ext[0]["S_prime"] not in ("", "nan") and complete < 3:
    print("EXTRAPOLATION with %d complete heap lengths" % complete)
    bad += 1
print("rows %d, complete %d, bad %d" % (len(numeric), complete, bad))
PY
check "the table's rows are the committed finished cases ($(tail -1 "$tmp/out"))" \
  bash -c "grep -q 'bad 0$' '$tmp/out' && ! grep -q MISMATCH '$tmp/out'"
grep -E 'ROW|MISMATCH|EXTRAP' "$tmp/out" | sed 's/^/    /'
python3 - "$dir" > "$tmp/sens" 2>&1 <<'PY'
import csv, os, sys
d = sys.argv[1]
table = {r["W_dl"]: r for r in csv.DictReader(open(os.path.join(d, "table.csv")))
         if r["W_dl"].isdigit() and int(r["cases"]) >= 3}
sens = list(csv.DictReader(open(os.path.join(d, "sensitivity.csv"))))
bad = 0
ws = sorted(set(r["W"] for r in sens), key=int)
if ws != sorted(table, key=int):
    print("W MISMATCH: sensitivity.csv has %s, table.csv's complete trios %s" % (ws, sorted(table, key=int)))
    bad += 1
for w in ws:
    base = next(r for r in sens if r["W"] == w)
    if not base["variant"].startswith("study choices") or w not in table:
        continue
    for k in ("A_l", "B_l", "S_prime", "cs_peak"):
        a, b = float(base[k]), float(table[w][k])
        if abs(a - b) > 1e-4 * max(1.0, abs(b)):
            print("VALUE W = %s %s: sensitivity baseline %g, table %g" % (w, k, a, b))
            bad += 1
print("heap lengths %d, bad %d" % (len(ws), bad))
PY
check "sensitivity.csv matches the table's complete trios ($(tail -1 "$tmp/sens"))" grep -q 'bad 0$' "$tmp/sens"
grep -E 'MISMATCH|VALUE' "$tmp/sens" | sed 's/^/    /'
sf_summary
