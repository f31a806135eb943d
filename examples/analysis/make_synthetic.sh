#!/usr/bin/env bash
# Synthetic coarse-graining tables in the segflux-cg 1 schema (docs/analysis.md), for trying
# `segflux fit` and `segflux sl --fit` without a DEM run.
#
# usage: make_synthetic.sh OUTDIR MODE RATIO A B [SEED] [NBINS] [OUTLIERS]
#   MODE     size or density
#   RATIO    R = d_l/d_s (size) or R_D = rho_h/rho_l (density)
#   A, B     the rising species' quadratic coefficients (the paper: 0.29, -0.22 at R = 2.2)
#   SEED     random seed (default 1); NBINS flowing bins per file (default 600);
#   OUTLIERS fraction of gross outliers, either sign (default 0.03)
# writes OUTDIR/cg_<MODE><RATIO>_c0.2.csv, _c0.5.csv, _c0.8.csv (three inlet concentrations).
#
# Each bin: c_1 uniform in a range set by c_inlet, gammadot uniform in [0.5, 20] 1/s, relative
# velocity v = (w_2 - w_1)/(d_s gammadot) = A + B c_1 + 0.02 sqrt(0.25/c_1 + 0.25/c_2) N(0,1)
# (+- U(1, 2) for outliers), w_p,2 = c_1 v d_s gammadot, w_p,1 = -c_2 v d_s gammadot, so the
# quadratic model holds with A_s = A + B, B_s = -B and c_1 w_p,1 + c_2 w_p,2 = 0 exactly.
# One bin in eleven is outside the flowing layer (flowing = 0, NaN velocities).
set -euo pipefail
if [ $# -lt 5 ]; then
  sed -n '5,12p' "$0" >&2
  exit 2
fi
out=$1 mode=$2 ratio=$3 A=$4 B=$5 seed=${6:-1} nbins=${7:-600} outl=${8:-0.03}
case $mode in size | density) ;; *) echo "make_synthetic.sh: MODE must be size or density" >&2; exit 2 ;; esac
mkdir -p "$out"
k=0
for cin in 0.2 0.5 0.8; do
  f="$out/cg_${mode}${ratio}_c${cin}.csv"
  awk -v mode="$mode" -v ratio="$ratio" -v A="$A" -v B="$B" -v cin="$cin" -v seed="$((seed * 10 + k))" \
    -v nbins="$nbins" -v outl="$outl" '
    function gauss(   u, v) { u = rand(); v = rand(); if (u < 1e-300) u = 1e-300; return sqrt(-2 * log(u)) * cos(6.283185307179586 * v) }
    BEGIN {
      srand(seed)
      dens = mode == "density"
      ds = dens ? 0.003 : 0.002
      R = dens ? 1 : ratio; RD = dens ? ratio : 1
      d2 = ds * R
      print "# segflux-cg 1"
      print "# mode = " mode
      print "# species1 = " (dens ? "heavy" : "small")
      print "# species2 = " (dens ? "light" : "large")
      printf "# d1 = %g\n# d2 = %g\n# rho1 = %g\n# rho2 = 2500\n# d_s = %g\n# R = %g\n# R_D = %g\n", ds, d2, 2500 * RD, ds, R, RD
      printf "# q = 0.004\n# c_inlet = %s\n# bin_dx = %g\n# bin_dz = %g\n# alpha_deg = 24.5\n# frames = 200\n", cin, 3 * d2, 1.25 * d2
      print "# units = SI (m, s, m/s, 1/s)"
      print "x,z,c1,c2,u1,u2,w1,w2,u,w,phi,gammadot,wp1,wp2,flowing,samples,n1,n2"
      lo = cin < 0.35 ? 0.03 : (cin < 0.65 ? 0.25 : 0.55)
      hi = cin < 0.35 ? 0.45 : (cin < 0.65 ? 0.75 : 0.97)
      n = nbins + int(nbins / 10)
      for (i = 0; i < n; i++) {
        x = 0.01 * (i % 50); z = -0.002 * int(i / 50)
        if (i % 11 == 10) { printf "%g,%g,0.5,0.5,nan,nan,nan,nan,0,0,0.6,nan,nan,nan,0,200,10,10\n", x, z; continue }
        c1 = lo + (hi - lo) * rand(); c2 = 1 - c1
        gd = 0.5 + 19.5 * rand()
        v = A + B * c1 + 0.02 * sqrt(0.25 / c1 + 0.25 / c2) * gauss()
        if (rand() < outl) v += (rand() < 0.5 ? -1 : 1) * (1 + rand())
        sc = ds * gd
        wp2 = c1 * v * sc; wp1 = -c2 * v * sc
        w = -0.001 * rand(); u = 0.1 + 0.2 * rand()
        printf "%g,%g,%.9g,%.9g,%g,%g,%.9g,%.9g,%g,%.9g,0.6,%.9g,%.9g,%.9g,1,200,%d,%d\n", x, z, c1, c2, u, u, w + wp1, w + wp2, u, w, gd, wp1, wp2, int(40 * c1 + 0.5), int(40 * c2 + 0.5) + 1
      }
    }' > "$f"
  k=$((k + 1))
done
