#!/usr/bin/env bash
# The whole analysis chain on synthetic data (docs/analysis.md): CG tables for ten size ratios
# and five density ratios, one `segflux fit` per ratio, the aggregates, the Savage-Lun fit and
# the Savage-Lun grid. The synthetic A(R), B(R) saturate as in the paper's Fig. 6
# (A -> 0.30, B -> -0.23 above R ~ 2.4); density ratios follow weaker, growing coefficients.
#
# usage: examples/analysis/run.sh [SEGFLUX_BIN] [OUTDIR]   (defaults: build/segflux, out/analysis-example)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-$here/../../build/segflux}
out=${2:-$here/../../out/analysis-example}
mkdir -p "$out"
fits=()
sl_inputs=()
for R in 1.2 1.4 1.6 1.8 2.0 2.2 2.4 2.6 2.8 3.0; do
  read -r A B < <(awk -v R="$R" 'BEGIN { s = 1 - exp(-(R - 1) / 0.5); printf "%.4f %.4f\n", 0.30 * s, -0.23 * s }')
  "$here/make_synthetic.sh" "$out/cg" size "$R" "$A" "$B" "${R/./}" 600
  "$bin" fit "$out"/cg/cg_size"${R}"_c*.csv --out "$out/fit_R$R" --quiet
  fits+=("$out/fit_R$R")
  sl_inputs+=("$out"/cg/cg_size"${R}"_c*.csv)
done
"$bin" fit --aggregate "${fits[@]}" --out "$out/aggregate_size"
dfits=()
for RD in 2 4 6 8 10; do
  read -r A B < <(awk -v R="$RD" 'BEGIN { s = log(R) / log(10); printf "%.4f %.4f\n", 0.16 * s, -0.10 * s }')
  "$here/make_synthetic.sh" "$out/cg" density "$RD" "$A" "$B" "$RD" 600
  "$bin" fit "$out"/cg/cg_density"${RD}"_c*.csv --out "$out/fit_RD$RD" --quiet
  dfits+=("$out/fit_RD$RD")
done
"$bin" fit --aggregate "${dfits[@]}" --out "$out/aggregate_density"
"$bin" sl --fit "${sl_inputs[@]}" --out "$out/sl_fit" --robust
"$bin" sl --out "$out/sl_paper"
echo "example outputs in $out"
