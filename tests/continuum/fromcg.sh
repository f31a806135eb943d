#!/usr/bin/env bash
# `segflux continuum --from CG.csv`: the kinematics come from a coarse-graining CSV. A synthetic
# CG file with 10 flowing columns of 4 flowing bins (bin_dx 10 mm, bin_dz 5.5 mm) must give
# L = 0.1 m, delta = 0.022 m, and q, alpha, c_inlet from its metadata; its bottom-bin c1 is the
# DEM overlay. Usage: fromcg.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-continuum-fromcg
python3 - "$tmp/cg.csv" <<'PY'
import sys
with open(sys.argv[1], 'w') as f:
    f.write("# segflux-cg 1\n# mode = size\n# q = 0.003\n# c_inlet = 0.4\n# bin_dx = 0.01\n# bin_dz = 0.0055\n"
            "# alpha_deg = 26\n")
    f.write("x,z,c1,c2,u1,u2,w1,w2,u,w,phi,gammadot,wp1,wp2,flowing,samples,n1,n2\n")
    for ix in range(10):
        x = 0.005 + 0.01 * ix
        for iz in range(8):
            z = -0.00275 - 0.0055 * (7 - iz)          # bins from -0.04125 .. -0.00275
            flowing = 1 if iz >= 4 else 0           # the top four bins flow: depth 0.022 m
            c1 = 0.5 - 0.04 * ix if flowing else 0.5
            f.write("%.6g,%.6g,%.6g,%.6g,0,0,0,0,0.1,0,0.6,5,0,0,%d,10,1,1\n" % (x, z, c1, 1 - c1, flowing))
PY
"$bin" continuum "$src/examples/continuum/heap_size.ini" --out "$tmp/out" --from "$tmp/cg.csv" --no-plot > "$tmp/log" 2>&1
check "continuum --from runs" test $? -eq 0
check "L = 0.1 m from the flowing columns" grep -q "L = 0.1 m" "$tmp/log"
check "delta = 0.022 m from the flowing depth" grep -q "delta = 0.022 m" "$tmp/log"
check "q, alpha, c_inlet from the metadata" grep -q "q = 0.003 m^2/s, alpha = 26.00 deg, c_inlet = 0.4" "$tmp/log"
check "DEM deposition overlay from the CG file (10 points)" grep -q "against the DEM deposition (10 points)" "$tmp/log"
"$bin" continuum "$src/examples/continuum/heap_size.ini" --out "$tmp/cmp" --compare --from "$tmp/cg.csv" \
  --dem 0.5="$tmp/cg.csv" --model savage-lun --no-plot > "$tmp/logc" 2>&1
check "--compare with a CG table as the DEM profile and Savage-Lun as the third model" \
  bash -c "grep -Eq '^ +0.5 +savage-lun .* [0-9.]+ +[0-9.]+$' '$tmp/logc' && [ \$(grep -c '^ *0\.[258] ' '$tmp/logc') -eq 9 ]"
printf 'x,z\n1,2\n' > "$tmp/bad.csv"
"$bin" continuum "$src/examples/continuum/heap_size.ini" --out "$tmp/out2" --from "$tmp/bad.csv" --no-plot > "$tmp/log2" 2>&1
check "a file that is not a CG CSV is refused with file and line" bash -c "grep -q 'bad.csv:1: not a segflux-cg table' '$tmp/log2'"
sf_summary
