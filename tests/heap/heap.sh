#!/usr/bin/env bash
# Bounded-heap checks (issue 3), one PASS/FAIL line each:
#  - a tiny heap runs; no particle leaves the box; in mixed precision the fused and the separate
#    kick-drift give the same bits;
#  - the fed volume stays within one large-particle volume of q T t at every thermo line, and
#    the fed volume of the sinking species within one large-particle volume of c_inlet times it;
#  - a run stopped part-way (by --steps, and by SIGINT) and resumed is bitwise identical to an
#    uninterrupted one (dumps and thermo);
#  - truncated and corrupted checkpoints are refused with a clear message;
#  - heap configuration errors are refused with file, line, section and key.
# Usage: heap.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-heap-heap

mkcfg() { # dir, t_end or steps, extra lines
  cat > "$tmp/$1.ini" <<CFG
[heap]
mode = size
d_s = 2 mm
d_l = 4.4 mm
W = 20 dl
T = 4 dl
slope = 20
q = 20 cm2/s
c_inlet = 0.3
t_end = 0.25
seed = 3

[run]
max_overlap = 0.3

[output]
dir = $tmp/$1
dump_every = 2000
thermo_every = 500
$2
CFG
}

# 1. tiny heap runs
mkcfg a ""
"$bin" run "$tmp/a.ini" --quiet > "$tmp/a.log" 2>&1
check "tiny heap runs to its end time" test $? -eq 0
check "thermo log written" test -s "$tmp/a/thermo.csv"
check "no particle left the box" awk -F, 'NR>1 && $9 != 0 {bad=1} END {exit bad}' "$tmp/a/thermo.csv"
check "particles were fed" awk -F, 'END {exit !($3 > 300)}' "$tmp/a/thermo.csv"
# largest particle volume: d_l (1 + spread) = 4.84 mm
vl=$(python3 -c 'import math; print(math.pi/6*0.00484**3)')
check "fed volume within one large particle of q T t at every thermo line" \
  awk -F, -v vl="$vl" 'NR>1 { d = $10 - $12; if (d < 0) d = -d; if (d > vl) bad=1 } END {exit bad}' "$tmp/a/thermo.csv"
check "fed concentration within one large particle volume of c_inlet at every thermo line" \
  awk -F, -v vl="$vl" 'NR>1 { d = $11 - 0.3 * $10; if (d < 0) d = -d; if (d > vl) bad=1 } END {exit bad}' "$tmp/a/thermo.csv"

# 1b. the mixed-precision law with the fused kick-drift: the feed grows the particle store past
# the operand rows' capacity, whose reallocation once lost the rows a fused drift had written
# (garbage velocities; particles thrown out of the box). Fused and separate kick-drift must
# give the same bits.
for fu in 0 1; do
  mkcfg "m$fu" ""
  sed -i "s/^max_overlap = 0.3$/max_overlap = 0.3\nprecision = mixed\nfuse = $fu/" "$tmp/m$fu.ini"
  "$bin" run "$tmp/m$fu.ini" --quiet > "$tmp/m$fu.log" 2>&1
  check "mixed precision, fuse = $fu: the tiny heap runs to its end time" test $? -eq 0
done
check "mixed precision: no particle left the box (fused)" awk -F, 'NR>1 && $9 != 0 {bad=1} END {exit bad}' "$tmp/m1/thermo.csv"
same=1
for f in "$tmp"/m0/dump.*.lammpstrj; do cmp -s "$f" "$tmp/m1/$(basename "$f")" || same=0; done
check "mixed precision: fused and separate kick-drift give bitwise the same dumps" test $same -eq 1
check "mixed precision: and the same thermo (all but the PTPS column)" \
  cmp -s <(cut -d, -f1-12 "$tmp/m0/thermo.csv") <(cut -d, -f1-12 "$tmp/m1/thermo.csv")

# 2. resume by --steps: 0..4000 then --resume to 10000, against 0..10000 straight
mkcfg b ""
mkcfg c ""
"$bin" run "$tmp/b.ini" --quiet --steps 10000 > /dev/null 2>&1
"$bin" run "$tmp/c.ini" --quiet --steps 4000 > /dev/null 2>&1
"$bin" run "$tmp/c.ini" --quiet --steps 10000 --resume > "$tmp/c.log" 2>&1
check "resumed run exits 0" test $? -eq 0
same=1
for f in "$tmp"/b/dump.*.lammpstrj; do cmp -s "$f" "$tmp/c/$(basename "$f")" || same=0; done
check "resumed run: every dump bitwise identical to the uninterrupted run" test $same -eq 1
check "resumed run: dump at the end exists" test -f "$tmp/c/dump.10000.lammpstrj"
check "resumed run: thermo identical (all but the PTPS column)" \
  cmp -s <(cut -d, -f1-12 "$tmp/b/thermo.csv") <(cut -d, -f1-12 "$tmp/c/thermo.csv")

# 3. SIGINT writes a checkpoint; resume continues bitwise identically
mkcfg d ""
"$bin" run "$tmp/d.ini" --quiet --steps 10000 > "$tmp/d.log" 2>&1 &
pid=$!
sleep 0.1
kill -INT $pid 2> /dev/null
wait $pid
rc=$?
if [ $rc -eq 0 ]; then
  echo "note: the run finished before SIGINT arrived; resume is still checked"
else
  check "SIGINT: exit status 130" test $rc -eq 130
  check "SIGINT: message names the checkpoint" grep -q "checkpoint written to" "$tmp/d.log"
fi
check "SIGINT: checkpoint exists" test -s "$tmp/d/checkpoint.sfck"
"$bin" run "$tmp/d.ini" --quiet --steps 10000 --resume > /dev/null 2>&1
same=1
for f in "$tmp"/b/dump.*.lammpstrj; do cmp -s "$f" "$tmp/d/$(basename "$f")" || same=0; done
check "SIGINT + resume: every dump bitwise identical to the uninterrupted run" test $same -eq 1

# 3b. checkpoints at every chance (checkpoint_every = 1e-9 s) publish the thermo log each time: the
# published log must stay a clean copy and the run must still match the uninterrupted one
mkcfg f "checkpoint_every = 1e-9"
"$bin" run "$tmp/f.ini" --quiet --steps 10000 > /dev/null 2>&1
check "frequent checkpoints: thermo log is clean CSV" \
  awk -F, 'NR == 1 && $1 != "step" {bad=1} NR > 1 && $1 !~ /^[0-9]+$/ {bad=1} END {exit bad || NR < 3}' "$tmp/f/thermo.csv"
check "frequent checkpoints: thermo identical to the uninterrupted run" \
  cmp -s <(cut -d, -f1-12 "$tmp/b/thermo.csv") <(cut -d, -f1-12 "$tmp/f/thermo.csv")
check "frequent checkpoints: no temporary files left" bash -c "! ls '$tmp/f' | grep -q '\.tmp\.'"

# 4. damaged checkpoints are refused
cp "$tmp/c/checkpoint.sfck" "$tmp/good.sfck"
head -c 5000 "$tmp/good.sfck" > "$tmp/c/checkpoint.sfck"
"$bin" run "$tmp/c.ini" --quiet --steps 12000 --resume > "$tmp/t.log" 2>&1
check "truncated checkpoint: non-zero exit" test $? -ne 0
check "truncated checkpoint: clear message" grep -q "truncated.*refused\|refused" "$tmp/t.log"
python3 - "$tmp/good.sfck" "$tmp/c/checkpoint.sfck" <<'PY'
import sys
b = bytearray(open(sys.argv[1], 'rb').read())
b[len(b) // 2] ^= 0x5A
open(sys.argv[2], 'wb').write(b)
PY
"$bin" run "$tmp/c.ini" --quiet --steps 12000 --resume > "$tmp/x.log" 2>&1
check "corrupted checkpoint: non-zero exit" test $? -ne 0
check "corrupted checkpoint: CRC message" grep -q "corrupt (CRC mismatch): refused" "$tmp/x.log"
rm -f "$tmp/c/checkpoint.sfck"
"$bin" run "$tmp/c.ini" --quiet --resume > "$tmp/m.log" 2>&1
check "missing checkpoint: non-zero exit and message" grep -q "cannot open checkpoint" "$tmp/m.log"

# 5. configuration errors
err() { # name, expected message regex, config body
  printf '%s\n' "$3" > "$tmp/e.ini"
  "$bin" run "$tmp/e.ini" --quiet > "$tmp/e.log" 2>&1
  local rc=$?
  check "config error: $1" bash -c "[ $rc -ne 0 ] && grep -qE -- '$2' '$tmp/e.log'"
}
err "unknown heap key" 'e.ini:3: \[heap\] colour: unknown key' $'[heap]\nq = 40 cm2/s\ncolour = red\nt_end = 1'
err "bad flow-rate unit" 'e.ini:2: \[heap\] q: unknown flow-rate unit' $'[heap]\nq = 40 litres\nt_end = 1'
err "c_inlet above 1" 'e.ini:3: \[heap\] c_inlet: expected a volume concentration in \[0, 1\]' $'[heap]\nq = 40 cm2/s\nc_inlet = 1.5\nt_end = 1'
err "missing end time" '\[heap\] t_end: required key is missing' $'[heap]\nq = 40 cm2/s'
err "missing q" '\[heap\] q: required key is missing' $'[heap]\nt_end = 1'
err "bad length unit" 'e.ini:3: \[heap\] w: unknown length unit' $'[heap]\nq = 40 cm2/s\nW = 20 furlongs\nt_end = 1'
err "species section with heap" '\[species.small\]: not allowed together with \[heap\]' $'[heap]\nq = 40 cm2/s\nt_end = 1\n[species.small]\ndiameter = 0.002\ndensity = 2500'
err "d_l below d_s" '\[heap\] d_l: expected d_l >= d_s' $'[heap]\nq = 40 cm2/s\nd_s = 3 mm\nd_l = 2 mm\nt_end = 1'

sf_summary
