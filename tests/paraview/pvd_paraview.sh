#!/usr/bin/env bash
# ParaView reads segflux's VTK output: paraview_write_sample (tests/paraview/write_sample.c,
# built next to the segflux binary) writes a 4-frame run (.pvd + .vtu), walls (.vtp) and an
# empty frame into a temporary directory, and check_vtk.py opens them with pvpython
# (PVDReader, XMLUnstructuredGridReader, XMLPolyDataReader, headless) and compares what
# ParaView sees with the values written.
#   bash pvd_paraview.sh SEGFLUX_BIN SOURCE_DIR
# Exit 77 (ctest: skipped) when pvpython is not installed; PVPYTHON=path overrides the search.
set -u
bin=${1:?usage: pvd_paraview.sh SEGFLUX_BIN SOURCE_DIR}
src=${2:?usage: pvd_paraview.sh SEGFLUX_BIN SOURCE_DIR}
sample="$(dirname "$bin")/paraview_write_sample"

pv=${PVPYTHON:-$(command -v pvpython || true)}
if [ -z "$pv" ] || [ ! -x "$pv" ]; then
  echo "SKIP: pvpython not found; on Debian 12: apt-get install --no-install-recommends paraview python3-paraview"
  exit 77
fi
if [ ! -x "$sample" ]; then
  echo "FAIL: $sample is not built (make paraview_write_sample)"
  exit 1
fi

tmp=$(mktemp -d "${TMPDIR:-/tmp}/sf_pvd.XXXXXX") || exit 1
trap 'rm -rf "$tmp"' EXIT
if ! "$sample" "$tmp" > "$tmp/write.log" 2>&1; then
  cat "$tmp/write.log"
  echo "FAIL: paraview_write_sample could not write the sample"
  exit 1
fi
echo "PASS: sample written by paraview_write_sample"
echo "  $("$pv" --version 2>&1 | head -n 1)"
# pvpython needs no display for readers; keep it away from any X server it might find.
env -u DISPLAY "$pv" --force-offscreen-rendering "$src/tests/paraview/check_vtk.py" "$tmp"
