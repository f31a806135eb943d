#!/usr/bin/env bash
# ParaView opens the coarse-graining VTK file: a small heap-like dump (a sloped lattice with
# a sheared top layer, written here with awk) is coarse-grained by `segflux cg`, and
# check_cg_vtk.py reads cg.vtk with pvpython's legacy VTK reader and compares every cell
# array with cg.csv.
#   bash vtk_paraview.sh SEGFLUX_BIN SOURCE_DIR
# Exit 77 (ctest: skipped) when pvpython is not installed; PVPYTHON=path overrides the search.
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_need_tool pv PVPYTHON pvpython "on Debian 12: apt-get install --no-install-recommends paraview python3-paraview"
sf_scratch segflux-cg-vtk-paraview
cd "$tmp" || exit 1
awk 'BEGIN {
  a = 0.002; t = 0.36; n = 0
  for (i = 0; (i + 0.5) * a < 0.1; i++) for (j = 0; (j + 0.5) * a < 0.008; j++) for (k = 0; ; k++) {
    x = (i + 0.5) * a; z = (k + 0.5) * a; d = 0.06 - t * x - z
    if (d < 0) break
    u = (d < 0.006) ? 10 * (0.006 - d) : 0
    line[n++] = sprintf("%d %d %.9g %.9g %.9g %.6g 0 %.6g %g", n + 1, 1 + (i + k) % 2, x, (j + 0.5) * a, z, u * 0.94, -u * 0.34, (i + k) % 2 ? 0.00095 : 0.0008)
  }
  printf "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ff ff ff\n0 0.1\n0 0.008\n0 0.1\n", n
  print "ITEM: ATOMS id type x y z vx vy vz radius"
  for (q = 0; q < n; q++) print line[q]
}' > heap.dump
if ! "$bin" cg heap.dump --out out --quiet > cg.log 2>&1; then
  cat cg.log
  echo "FAIL: segflux cg on the sample heap"
  exit 1
fi
echo "PASS: segflux cg wrote cg.csv and cg.vtk"
env -u DISPLAY "$pv" --force-offscreen-rendering "$src/tests/cg/check_cg_vtk.py" out
