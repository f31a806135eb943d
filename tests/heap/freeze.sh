#!/usr/bin/env bash
# The heap's opt-in deposit freeze ([heap] freeze_depth, src/heap/freeze.c), one PASS/FAIL line
# each:
#  - a heap with the freeze runs, fixes particles, and says how many in run.json and its summary;
#  - a frozen particle never moves again: every particle at rest and deeper than freeze_depth
#    below the highest point of the heap in an early dump (so certainly frozen or base) has the
#    same position, bit for bit, in the last dump, and none of them is in the upper part;
#  - no particle above the freeze depth is fixed: in the last dump, every particle at rest lies
#    more than freeze_depth below the heap's top or on the base (its first layer);
#  - the run is bitwise independent of the thread count (1 and 2) and of a stop and resume
#    (thermo log, in-situ CG table);
#  - freeze_depth and freeze_speed out of range are refused naming file, line and key.
# The heap is restart.sh's fast one (tests/lib.sh sf_fast_heap: t_c = 5 ms), run to t = 2 s.
# Usage: freeze.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-heap-freeze
mkcfg() { # name, extra [heap] lines
  sf_fast_heap "$tmp/$1.ini" "$tmp/$1" "$2" "dump_every = 4000" "16 dl" "10 cm2/s" 2
}
thermo() { cut -d, -f1-12 "$1"; }
fz="freeze_depth = 3 dl"

mkcfg a "$fz"
"$bin" run "$tmp/a.ini" --quiet --threads 1 > "$tmp/a.log" 2>&1
check "heap with the freeze exits 0" test $? -eq 0
n=$(sed -n 's/.*"frozen": \([0-9]*\).*/\1/p' "$tmp/a/run.json")
check "run.json counts the frozen particles (got '$n', > 0)" test "${n:-0}" -gt 0

# positions: an early dump (t = 1.5 s) against the last one (t = 2 s), matched by id (columns:
# id type x y z vx vy vz ...)
first=$(ls "$tmp"/a/dump.12000.lammpstrj* 2> /dev/null | head -1)
last=$(ls "$tmp"/a/dump.16000.lammpstrj* 2> /dev/null | head -1)
check "dumps at t = 1.5 s and t = 2 s written" test -s "$first" -a -s "$last"
# depth 3 d_l = 0.0132 m below the highest particle top of that dump
atrest() { # dump -> "id x y z" of particles at rest whose top is deeper than 0.0132 m below the heap's top
  awk 'NR > 9 { id[NR] = $1; x[NR] = $3; y[NR] = $4; z[NR] = $5; r[NR] = $12; v[NR] = ($6 == 0 && $7 == 0 && $8 == 0);
                if ($5 + $12 > top && $8 > -0.05) top = $5 + $12 }
       END { for (k in id) if (v[k] && z[k] + r[k] < top - 0.0132) print id[k], x[k], y[k], z[k] }' "$1" | LC_ALL=C sort -k1,1
}
atrest "$first" > "$tmp/rest1"
atrest "$last" > "$tmp/rest2"
awk 'NR > 9 { print $1, $3, $4, $5 }' "$last" | LC_ALL=C sort -k1,1 > "$tmp/all2"
check "particles at rest deep in the heap at t = 1.5 s: some ($(wc -l < "$tmp/rest1"))" test -s "$tmp/rest1"
LC_ALL=C join <(cut -d' ' -f1-4 "$tmp/rest1") "$tmp/all2" > "$tmp/joined"
check "each of them is found by id in the last dump ($(wc -l < "$tmp/joined") of $(wc -l < "$tmp/rest1"))" \
  test "$(wc -l < "$tmp/joined")" -eq "$(wc -l < "$tmp/rest1")"
moved=$(awk '$2 != $5 || $3 != $6 || $4 != $7 { bad++ } END { print bad + 0 }' "$tmp/joined")
check "each of them is at the same place, bit for bit, at t = 2 s ($moved moved)" test "$moved" -eq 0
# every particle at rest at the end is deeper than the freeze depth below the top, or in the
# base layer (within 1.5 d_s of the sloped base z = (W - x) tan 20 deg, W = 16 d_l)
top=$(awk 'NR > 9 && $8 > -0.05 && $5 + $12 > t { t = $5 + $12 } END { print t }' "$last")
awk 'NR > 9 && $6 == 0 && $7 == 0 && $8 == 0' "$last" > "$tmp/fixed2"
near=$(awk -v top="$top" '{ zb = (0.0704 - $3) * 0.36397023426620234; if (!($5 + $12 < top - 0.0132 || $5 - zb < 0.003)) bad++ }
                         END { print bad + 0 }' "$tmp/fixed2")
check "no fixed particle near the surface ($near of $(wc -l < "$tmp/fixed2") fixed ones)" \
  bash -c "[ $near -eq 0 ] && [ $(wc -l < "$tmp/fixed2") -gt $n ]"

# threads and restarts
mkcfg b "$fz"
"$bin" run "$tmp/b.ini" --threads 2 > "$tmp/b.log" 2>&1
check "the summary says how many were frozen" grep -q "deposit freeze: $n particle(s) fixed deeper than 0.0132 m" "$tmp/b.log"
check "2 threads: thermo log identical to 1 thread (but PTPS)" cmp -s <(thermo "$tmp/a/thermo.csv") <(thermo "$tmp/b/thermo.csv")
check "2 threads: in-situ CG table identical" cmp -s "$tmp/a/cg/cg.csv" "$tmp/b/cg/cg.csv"
mkcfg c "$fz"
"$bin" run "$tmp/c.ini" --quiet --threads 1 --steps 13000 > /dev/null 2>&1
"$bin" run "$tmp/c.ini" --quiet --threads 1 --resume > "$tmp/c2.log" 2>&1
check "stopped at t = 1.6 s and resumed: exits 0" test $? -eq 0
check "stopped and resumed: thermo log identical" cmp -s <(thermo "$tmp/a/thermo.csv") <(thermo "$tmp/c/thermo.csv")
check "stopped and resumed: in-situ CG table and frozen count identical" \
  bash -c "cmp -s '$tmp/a/cg/cg.csv' '$tmp/c/cg/cg.csv' && grep -q '\"frozen\": $n}' '$tmp/c/run.json'"

# bad values
mkcfg d "freeze_depth = -1 dl"
"$bin" run "$tmp/d.ini" --quiet > "$tmp/d.log" 2>&1
check "freeze_depth = -1 dl refused naming the file, line and key" \
  bash -c "[ $? -ne 0 ] && grep -q 'd.ini:17: \[heap\] freeze_depth' '$tmp/d.log'"
mkcfg e "freeze_speed = 0"
"$bin" run "$tmp/e.ini" --quiet > "$tmp/e.log" 2>&1
check "freeze_speed = 0 refused naming the file, line and key" \
  bash -c "[ $? -ne 0 ] && grep -q 'e.ini:17: \[heap\] freeze_speed' '$tmp/e.log'"
sf_summary
