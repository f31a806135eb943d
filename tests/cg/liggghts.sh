#!/usr/bin/env bash
# A dump written by LIGGGHTS (Debian's liggghts) is read by `segflux cg`:
# tests/cg/data/in.cg.lig drops 5 spheres (3 of type 1, d 2 mm; 2 of type 2, d 4.4 mm) with
# vx = 0.1 m/s in a box and writes "dump custom ... id type x y z vx vy vz radius" every 200
# steps (4 frames; LIGGGHTS ends each line with a space and writes no ITEM: TIME). With a
# fixed flat surface (--alpha 0) and a grid covering the box, every particle lies in the bins,
# so the mean particle counts over all bins are 3 and 2, every non-empty bin has u = 0.1 m/s
# (no contacts: the particles only fall) and d1, d2 are the diameters LIGGGHTS was given.
#   bash liggghts.sh SEGFLUX_BIN SOURCE_DIR
# Exit 77 (ctest: skipped) when liggghts is not installed; LIGGGHTS=path overrides the search.
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_need_tool lig LIGGGHTS liggghts "on Debian 12: apt-get install liggghts"
sf_scratch segflux-cg-liggghts
cp "$src/tests/cg/data/in.cg.lig" "$tmp/"
cd "$tmp" || exit 1
timeout 120 "$lig" -in in.cg.lig -log none -screen none > lig.out 2>&1
st=$?
check_status "liggghts ran the tiny input" $st "status $st: $(tail -n 3 lig.out)"
nitems=$(grep -c '^ITEM: ATOMS' dump.cg.lig 2>/dev/null || echo 0)
check_status "liggghts wrote 4 frames" $([ "$nitems" -eq 4 ]; echo $?) "$nitems frames"
"$bin" cg dump.cg.lig --out out --alpha 0 --surface-z0 0.04 --bin-dx 0.01 --bin-dz 0.005 --grid-x 0 0.06 \
  --grid-z -0.04 0.005 --y-range 0 0.012 > cg.out 2>&1
st=$?
check_status "segflux cg reads the LIGGGHTS dump" $st "status $st: $(cat cg.out)"
csv=out/cg.csv
check_status "frames = 4" $(grep -qx '# frames = 4' $csv; echo $?) "$(grep frames $csv)"
check_status "d1 = 2 mm, d2 = 4.4 mm from the radius column" \
  $(grep -qx '# d1 = 0.002' $csv && grep -qx '# d2 = 0.0044' $csv; echo $?) "$(grep -E '^# d[12]' $csv)"
sums=$(awk -F, '!/^#/ && !/^x,/ { n1 += $17; n2 += $18 } END { printf "%.12f %.12f", n1, n2 }' $csv)
check_status "mean counts over the bins: 3 of type 1, 2 of type 2" \
  $(awk -v s="$sums" 'BEGIN { split(s, a, " "); exit !(a[1] > 3 - 1e-9 && a[1] < 3 + 1e-9 && a[2] > 2 - 1e-9 && a[2] < 2 + 1e-9) }'; echo $?) "$sums"
bad=$(awk -F, '!/^#/ && !/^x,/ && $16 > 0 && ($9 < 0.1 - 1e-9 || $9 > 0.1 + 1e-9) { n++ } END { print n + 0 }' $csv)
check_status "u = 0.1 m/s in every bin with particles" $([ "$bad" -eq 0 ]; echo $?) "$bad bins differ"
sf_summary
