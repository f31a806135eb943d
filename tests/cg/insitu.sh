#!/usr/bin/env bash
# In-situ coarse-graining during `segflux run` ([output] cg_interval) against `segflux cg` on
# the dumps written at the same steps: the two must agree exactly (same frames, same code).
# One thread per run: ctest runs tests side by side, and OpenMP threads that share a busy core
# slow down many times over (results do not depend on the thread count: tests/physics/threads.c).
# Usage: insitu.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-cg-insitu
# loose steady-state tolerances so the tiny heap is declared steady after one window (1.5 s)
cat > "$tmp/t.ini" <<CFG
[heap]
mode = size
d_s = 2 mm
d_l = 4.4 mm
W = 20 dl
T = 4 dl
slope = 20
q = 20 cm2/s
c_inlet = 0.5
t_end = 1.7
steady_tol_x = 10
steady_tol_t = 10
seed = 5
[run]
max_overlap = 0.3
[output]
dir = $tmp/out
dump_interval = 0.05
dump_start = steady
cg_interval = 0.05
thermo_every = 4000
CFG
"$bin" run "$tmp/t.ini" --threads 1 > "$tmp/run.log" 2>&1
check "heap with in-situ coarse-graining runs" test $? -eq 0
check "in-situ cg.csv written" test -s "$tmp/out/cg/cg.csv"
check "in-situ cg.vtk written" test -s "$tmp/out/cg/cg.vtk"
check "run reports the in-situ frames" grep -q "coarse-grained [1-9][0-9]* frames in situ" "$tmp/run.log"
"$bin" cg "$tmp"/out/dump.*.lammpstrj --out "$tmp/off" --q 20e-4 --c-inlet 0.5 --d1 0.002 --d2 0.0044 \
  --rho1 2500 --rho2 2500 --quiet > "$tmp/cg.log" 2>&1
check "offline segflux cg on the same dumps runs" test $? -eq 0
check "same number of frames" \
  bash -c "[ \"\$(grep '^# frames' '$tmp/out/cg/cg.csv')\" = \"\$(grep '^# frames' '$tmp/off/cg.csv')\" ]"
check "in-situ and offline fields identical (dumps carry 17 digits)" cmp -s "$tmp/out/cg/cg.csv" "$tmp/off/cg.csv"
check "run.json says completed" grep -q '"completed": true' "$tmp/out/run.json"
# interrupted after the averaging began, then resumed: the accumulator is restored from the
# state saved with the checkpoint, so the average is that of the uninterrupted run
sed "s|dir = $tmp/out|dir = $tmp/res|" "$tmp/t.ini" > "$tmp/r.ini"
"$bin" run "$tmp/r.ini" --steps 64000 --threads 1 --quiet > "$tmp/r1.log" 2>&1
check "first part (64000 steps) runs" test $? -eq 0
check "coarse-graining state saved with the checkpoint" test -s "$tmp/res/checkpoint.sfck.cg"
"$bin" run "$tmp/r.ini" --resume --threads 1 --quiet > "$tmp/r2.log" 2>&1
check "resumed run completes" test $? -eq 0
check "no restart warning on resume" bash -c "! grep -q 'restarts at this resume' '$tmp/r2.log'"
check "resumed in-situ average identical to the uninterrupted one" cmp -s "$tmp/out/cg/cg.csv" "$tmp/res/cg/cg.csv"
sf_summary
