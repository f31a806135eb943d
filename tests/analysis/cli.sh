#!/usr/bin/env bash
# segflux fit / fit --aggregate / sl / sl --fit end to end on synthetic CG tables
# (examples/analysis/make_synthetic.sh), and the command-line error paths.
# usage: bash cli.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-analysis-cli
fails_with() { # fails_with CODE PATTERN COMMAND...: exit status CODE and PATTERN on stderr
  local code=$1 pat=$2
  shift 2
  "$@" > "$tmp/fw.out" 2> "$tmp/fw.err"
  local rc=$?
  [ "$rc" -eq "$code" ] || { echo "exit $rc, expected $code"; cat "$tmp/fw.err"; return 1; }
  grep -q -- "$pat" "$tmp/fw.err" || { echo "stderr lacks '$pat':"; cat "$tmp/fw.err"; return 1; }
}
has_key() { grep -q "\"$2\"" "$1"; }

gen=$src/examples/analysis/make_synthetic.sh
check_logged "make synthetic tables (R = 2.2)" bash "$gen" "$tmp/cg" size 2.2 0.29 -0.22 3 300
check_logged "make synthetic tables (R = 1.6)" bash "$gen" "$tmp/cg" size 1.6 0.17 -0.10 4 300
check_logged "make synthetic tables (R_D = 4)" bash "$gen" "$tmp/cg" density 4 0.10 -0.05 5 300

check_logged "segflux fit (R = 2.2)" "$bin" fit "$tmp"/cg/cg_size2.2_c*.csv --out "$tmp/f22"
cat "$tmp/last.out"
check_logged "fit.json written" test -s "$tmp/f22/fit.json"
for k in R R_D mode linear S_prime S S_ref quadratic A_l B_l A_s B_s se cs_peak phi_max beta kappa mass_conservation; do
  check_logged "fit.json has \"$k\"" has_key "$tmp/f22/fit.json" "$k"
done
check_logged "A_l near 0.29" awk -F'"A_l": ' 'NF > 1 { split($2, a, ","); v = a[1] + 0; found = 1; exit !(v > 0.26 && v < 0.32) } END { if (!found) exit 1 }' "$tmp/f22/fit.json"
for t in points binned binned_sum curves; do check_logged "$t.csv written" test -s "$tmp/f22/$t.csv"; done
if command -v gnuplot > /dev/null; then
  for fig in wp_vs_complement wp_flux_vs_c; do
    check_logged "figure $fig.png" test -s "$tmp/f22/$fig.png"
    check_logged "figure $fig.pdf (or svg)" bash -c "test -s '$tmp/f22/$fig.pdf' || test -s '$tmp/f22/$fig.svg'"
  done
else
  echo "  gnuplot not installed: figure checks skipped"
fi
check_logged "missing gnuplot is a warning, not an error" bash -c "SEGFLUX_GNUPLOT=/nonexistent/gnuplot '$bin' fit '$tmp'/cg/cg_size2.2_c*.csv --out '$tmp/nogp' --quiet 2> '$tmp/nogp.err' && grep -q 'gnuplot not found' '$tmp/nogp.err' && test -s '$tmp/nogp/fit.json' && ! ls '$tmp'/nogp/*.png > /dev/null 2>&1"
check_logged "segflux fit (R = 1.6), --no-plot, --weights count" "$bin" fit "$tmp"/cg/cg_size1.6_c*.csv --out "$tmp/f16" --no-plot --weights count --quiet
check_logged "--no-plot writes no PNG" bash -c "! ls '$tmp'/f16/*.png > /dev/null 2>&1"
check_logged "segflux fit --aggregate" "$bin" fit --aggregate "$tmp/f22" "$tmp/f16" --out "$tmp/agg" --no-plot
check_logged "aggregate.csv has two ratios, sorted" awk -F, 'NR == 2 { a = $1 } NR == 3 { b = $1 } END { exit !(NR == 3 && a == 1.6 && b == 2.2) }' "$tmp/agg/aggregate.csv"
check_logged "segflux fit (density, R_D = 4)" "$bin" fit "$tmp"/cg/cg_density4_c*.csv --out "$tmp/fd" --no-plot --quiet
check_logged "density fit.json mode" grep -q '"mode": "density"' "$tmp/fd/fit.json"
check_logged "segflux sl (grid)" "$bin" sl --out "$tmp/sl" --R-min 1.2 --R-max 2.2 --R-step 0.5 --nc 21 --no-plot
check_logged "sl_grid.csv has 3 x 21 rows" awk -F, 'NF > 5 && NR > 1 { n++ } END { exit !(n == 63) }' "$tmp/sl/sl_grid.csv"
check_logged "sl_peaks.csv has the box ranges" grep -q box_cs_peak_min "$tmp/sl/sl_peaks.csv"
check_logged "segflux sl --fit (two ratios)" "$bin" sl --fit "$tmp"/cg/cg_size2.2_c*.csv "$tmp"/cg/cg_size1.6_c*.csv --out "$tmp/slfit" --no-plot
cat "$tmp/last.out"
check_logged "sl_fit.json global and per-ratio" bash -c "grep -q '\"global\"' '$tmp/slfit/sl_fit.json' && grep -q '\"per_ratio\"' '$tmp/slfit/sl_fit.json'"

# error paths
check_logged "fit without --out: usage error" fails_with 2 "--out DIR is required" "$bin" fit "$tmp/cg/cg_size2.2_c0.5.csv"
check_logged "fit without inputs: usage error" fails_with 2 "no CG.csv inputs" "$bin" fit --out "$tmp/x"
check_logged "fit unknown option" fails_with 2 "unknown option" "$bin" fit --bogus --out "$tmp/x"
check_logged "fit bad --weights" fails_with 2 "unit, count or samples" "$bin" fit a.csv --weights heavy --out "$tmp/x"
check_logged "fit missing file" fails_with 1 "cannot open" "$bin" fit "$tmp/nope.csv" --out "$tmp/x"
check_logged "fit mixed size ratios refused" fails_with 1 "different size ratios" "$bin" fit "$tmp"/cg/cg_size2.2_c0.5.csv "$tmp"/cg/cg_size1.6_c0.5.csv --out "$tmp/x" --no-plot
check_logged "fit mixed modes refused" fails_with 1 "differs from the earlier inputs" "$bin" fit "$tmp"/cg/cg_size2.2_c0.5.csv "$tmp"/cg/cg_density4_c0.5.csv --out "$tmp/x"
head -c 0 /dev/null > "$tmp/empty.csv"
check_logged "fit empty file" fails_with 1 "empty file" "$bin" fit "$tmp/empty.csv" --out "$tmp/x"
check_logged "sl --fit on density data refused" fails_with 1 "size-bidisperse" "$bin" sl --fit "$tmp"/cg/cg_density4_c*.csv --out "$tmp/x" --no-plot
check_logged "sl out-of-bounds Ebar" fails_with 1 "singular" "$bin" sl --Ebar 0.1 --out "$tmp/x" --no-plot
check_logged "sl inputs without --fit" fails_with 2 "without --fit" "$bin" sl a.csv --out "$tmp/x"
check_logged "help lists fit and sl" bash -c "'$bin' help | grep -q '^  fit' && '$bin' help | grep -q '^  sl'"
check_logged "segflux help fit" bash -c "'$bin' help fit | grep -q aggregate"

sf_summary
