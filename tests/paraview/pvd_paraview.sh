#!/usr/bin/env bash
# ParaView reads segflux's VTK output: paraview_write_sample (tests/paraview/write_sample.c,
# built next to the segflux binary) writes a 4-frame run (.pvd + .vtu), walls (.vtp) and an
# empty frame into a temporary directory, and check_vtk.py opens them with pvpython
# (PVDReader, XMLUnstructuredGridReader, XMLPolyDataReader, headless) and compares what
# ParaView sees with the values written.
#   bash pvd_paraview.sh SEGFLUX_BIN SOURCE_DIR
# Exit 77 (ctest: skipped) when pvpython is not installed; PVPYTHON=path overrides the search.
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sample="$(dirname "$bin")/paraview_write_sample"

sf_need_tool pv PVPYTHON pvpython "on Debian 12: apt-get install --no-install-recommends paraview python3-paraview"
if [ ! -x "$sample" ]; then
  echo "FAIL: $sample is not built (make paraview_write_sample)"
  exit 1
fi

sf_scratch segflux-paraview-pvd-paraview
if ! "$sample" "$tmp" > "$tmp/write.log" 2>&1; then
  cat "$tmp/write.log"
  echo "FAIL: paraview_write_sample could not write the sample"
  exit 1
fi
echo "PASS: sample written by paraview_write_sample"
echo "  $("$pv" --version 2>&1 | head -n 1)"
# pvpython needs no display for readers; keep it away from any X server it might find.
env -u DISPLAY "$pv" --force-offscreen-rendering "$src/tests/paraview/check_vtk.py" "$tmp"
