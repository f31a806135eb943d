#!/usr/bin/env bash
# segflux demo end to end at --scale tiny (the pipeline, not the physics: a 20 d_l heap has no
# meaningful fit): every stage runs, the report names the scale and the paper's values and
# embeds its figures, and a second run keeps the finished heaps and redoes only the fast stages.
# Usage: demo.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-demo-demo
"$bin" demo --scale tiny --threads 1 --out "$tmp/d" > "$tmp/run1.log" 2>&1
rc=$?
check "demo --scale tiny exits 0" test $rc -eq 0
[ $rc -eq 0 ] || tail -30 "$tmp/run1.log"
check "five stages announced" bash -c "[ \$(grep -c 'stage [1-5]/5' '$tmp/run1.log') -eq 7 ]"
for k in 0.2 0.5 0.8; do
  check "heap c_inlet $k completed with a CG table" \
    bash -c "grep -q '\"completed\": true' '$tmp/d/heap_cin$k/run.json' && test -s '$tmp/d/heap_cin$k/cg/cg.csv'"
done
check "fit.json, sl_fit.json and the continuum comparison written" \
  test -s "$tmp/d/fit/fit.json" -a -s "$tmp/d/sl_fit/sl_fit.json" -a -s "$tmp/d/continuum/compare_summary.csv"
check "continuum compared three models with the DEM" \
  bash -c "[ \$(grep -c '^0\.[258],\(linear\|quadratic\|savage-lun\),.*,[0-9.]*,[0-9.]*,[0-9.]*$' '$tmp/d/continuum/compare_summary.csv') -eq 9 ]"
check "report.md states the scale" grep -q "W = 20 d_l long and T = 4 d_l wide" "$tmp/d/report.md"
check "report.md quotes the paper's A_l and c_s,peak" bash -c "grep -q '| A_l | [0-9.-]* ± [0-9.]*\( ⚠ [a-z_]*\)\? | 0.29 |' '$tmp/d/report.md' && grep -q '0.35–0.38' '$tmp/d/report.md'"
check "report.md states the flux balance between the species' fits, in standard errors" \
  bash -c "grep -Eq '^\*\*Flux balance\.\*\* .* \(([+-][0-9.]+) σ\) and .* \(([+-][0-9.]+) σ\): (consistent|\*\*inconsistent)' '$tmp/d/report.md'"
check "report.md has the continuum-vs-DEM table" grep -q "| 0.5 | Savage–Lun |" "$tmp/d/report.md"
# the scale-study section reads the committed results/scale-R2.2/table.csv: a row per quantity,
# each with an offset or the reason there is none
check "report.md says what the scale study says of A_l" \
  bash -c "grep -q '## 5. What the scale study says' '$tmp/d/report.md' && grep -Eq '^\| A_l \| .*\| (offset|not extrapolated)' '$tmp/d/report.md'"
check "the demo prints the scale-study verdicts" bash -c "[ \$(grep -c 'segflux demo: scale study, ' '$tmp/run1.log') -eq 4 ]"
if command -v gnuplot > /dev/null; then
  check "report.html embeds its figures" bash -c "[ \$(grep -o 'data:image/png;base64,' '$tmp/d/report.html' | wc -l) -ge 8 ]"
fi
check "report.html refers to no external file" bash -c "! grep -Eq 'src=\"[^d]' '$tmp/d/report.html'"
for k in 0.2 0.5 0.8; do
  check "DEM fields figure for c_inlet $k (DEM above model)" test -s "$tmp/d/fields/fields_cin$k.png"
done
check "fit.json and sl_fit.json carry a fit status" \
  bash -c "grep -q '\"status\": ' '$tmp/d/fit/fit.json' && grep -q '\"status\": ' '$tmp/d/sl_fit/sl_fit.json'"
# the real report in headless Chromium (skipped without it); screenshots kept in the build dir
bash "$2/tests/browser/check_report.bash" "$tmp/d/report.html" demo-report-shots
brc=$?
[ $brc -eq 77 ] || check "demo report checked in headless Chromium" test $brc -eq 0
t0=$(date +%s)
"$bin" demo --scale tiny --threads 1 --out "$tmp/d" --quiet --study "$tmp/no/table.csv" > "$tmp/run2.log" 2>&1
rc=$?
t1=$(date +%s)
check "second run exits 0" test $rc -eq 0
check "second run keeps the three finished heaps" bash -c "[ \$(grep -c 'done earlier, kept' '$tmp/run2.log') -eq 3 ]"
check "a missing --study table: the report says so" \
  bash -c "grep -q 'could not be read (cannot open scale-study table' '$tmp/d/report.md'"
echo "  second run: $((t1 - t0)) s"
"$bin" demo --scale huge > /dev/null 2> "$tmp/bad.err"
check "bad --scale refused (exit 2)" bash -c "[ $? -eq 2 ] && grep -q 'expects demo, reduced, paper or tiny' '$tmp/bad.err'"
sf_summary
