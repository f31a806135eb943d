#!/usr/bin/env bash
# The shear-rate threshold with evidence (docs/analysis.md, "Which bins are used"): fit the same
# CG tables with an absolute threshold gammadot_min = 0.1 ... 5 1/s and with a relative one
# (gammadot <= F x the column's largest gammadot dropped, F = 0.05 ... 0.5, on top of 0.1 1/s),
# and tabulate A_l, B_l, S', c_s,peak, the points kept and the fit status.
# Usage: examples/analysis/threshold.sh SEGFLUX_BIN OUTDIR CG.csv...
# Writes OUTDIR/threshold.csv and OUTDIR/threshold.md (a Markdown table); one fit directory per
# threshold under OUTDIR/fits/. About a second per threshold for demo-scale tables.
set -euo pipefail
bin=$1
out=$2
shift 2
[ $# -ge 1 ] || { echo "usage: $0 SEGFLUX_BIN OUTDIR CG.csv..." >&2; exit 2; }
mkdir -p "$out/fits"
csv="$out/threshold.csv"
echo "kind,threshold,kept,flowing,A_l,se_A_l,B_l,se_B_l,S_prime,se_S_prime,cs_peak,se_cs_peak,status_quadratic,status_linear" > "$csv"
run() { # kind value extra-args...
  local kind=$1 v=$2
  shift 2
  local d="$out/fits/${kind}_$v"
  if "$bin" fit "$@" --out "$d" --no-plot --quiet "${cgs[@]}" 2> "$d.log"; then
    python3 - "$d/fit.json" "$kind" "$v" >> "$csv" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
q, l = j["quadratic"], j["linear"]
kept = sum(i["kept"] for i in j["inputs"]); flowing = sum(i["flowing"] for i in j["inputs"])
f = lambda v: "nan" if v is None else "%.4f" % v
print(",".join([sys.argv[2], sys.argv[3], str(kept), str(flowing), f(q["A_l"]), f(q["se"]["A_l"]), f(q["B_l"]),
                f(q["se"]["B_l"]), f(l["S_prime"]), f(l["S_prime_se"]), f(q["cs_peak"]), f(q["se"]["cs_peak"]),
                q["status"], l["status"]]))
PY
  else
    echo "$kind,$v,0,0,nan,nan,nan,nan,nan,nan,nan,nan,failed,failed" >> "$csv"
  fi
}
cgs=("$@")
for g in 0.1 0.2 0.5 1 2 5; do run abs "$g" --gammadot-min "$g"; done
for r in 0.05 0.1 0.2 0.3 0.5; do run rel "$r" --gammadot-min 0.1 --gammadot-rel "$r"; done
python3 - "$csv" > "$out/threshold.md" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("| threshold | bins kept | A_l | B_l | S' | c_s,peak | status (quad / lin) |")
print("|---|---|---|---|---|---|---|")
for r in rows:
    t = ("γ̇ > %s s⁻¹" % r["threshold"]) if r["kind"] == "abs" else ("γ̇ > %s γ̇_col,max" % r["threshold"])
    pm = lambda a, b: "%s ± %s" % (r[a], r[b]) if r[a] != "nan" else "-"
    print("| %s | %s of %s | %s | %s | %s | %s | %s / %s |" % (t, r["kept"], r["flowing"], pm("A_l", "se_A_l"),
          pm("B_l", "se_B_l"), pm("S_prime", "se_S_prime"), pm("cs_peak", "se_cs_peak"), r["status_quadratic"],
          r["status_linear"]))
PY
cat "$out/threshold.md"
