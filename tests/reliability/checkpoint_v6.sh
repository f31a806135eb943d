#!/usr/bin/env bash
# A checkpoint of an older format resumes (src/io/checkpoint.c reads formats 4 to 7): the
# format-6 checkpoint of a small heap at t = 0.3 s (tests/reliability/data: written by session
# 12's f530804, make-ckpt-v6.sh there says how), resumed by this binary to t = 0.35 s (400
# steps), must end where the old binary's own resume ended (its dump of step 2800, kept next to
# it): the same particles, positions within 1e-7 m, velocities within 1e-4 m/s, spins within
# 0.05 rad/s. Not bit for bit: format 6 stores the tangential springs in double and this binary
# keeps them as floats (docs/precision.md), so the two runs part by rounding; measured 2026-12-18,
# 1.9e-9 m, 5.4e-7 m/s and 4.3e-4 rad/s after the 400 steps. The tolerances are 50-100 times
# that, and orders of magnitude below what a block read at the wrong place gives (velocities of
# 0.1 m/s and more, or a refused file).
# Usage: checkpoint_v6.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-ckpt-v6
data=$src/tests/reliability/data
mkdir -p "$tmp/out"
gzip -dc "$data/ckpt-v6.sfck.gz" > "$tmp/out/checkpoint.sfck"
gzip -dc "$data/ckpt-v6-t0.35.lammpstrj.gz" > "$tmp/ref.lammpstrj"
sed -e "s#@DIR@#$tmp/out#" -e "s#@T_END@#0.35#" "$data/ckpt-v6.ini.in" > "$tmp/c.ini"
# the fixture is what it claims: the magic line, then format 6 as a little-endian uint32
ver=$(od -An -tu4 -j13 -N4 "$tmp/out/checkpoint.sfck" | tr -d ' ')
check_status "the fixture is a format-6 checkpoint" "$([ "$ver" = 6 ] && echo 0 || echo 1)" "format $ver"
OMP_NUM_THREADS=1 "$bin" run "$tmp/c.ini" --resume --quiet > "$tmp/run.log" 2>&1
st=$?
check_status "resuming the format-6 checkpoint exits 0" $st "status $st: $(tail -2 "$tmp/run.log")"
check "the resumed run wrote its dump of step 2800" test -s "$tmp/out/dump.2800.lammpstrj"
# max |difference| per quantity over the particles, matched by id; "ids" when the sets differ
cmp_dumps() {
  awk 'FNR == 1 { f++ } /^ITEM: ATOMS/ { on[f] = 1; next } /^ITEM:/ { on[f] = 0 }
       on[f] && NF >= 11 {
         if (f == 1) { for (c = 3; c <= 11; c++) a[$1, c] = $c; n1++; ids[$1] = 1 }
         else { n2++; if (!($1 in ids)) bad = 1
                for (c = 3; c <= 11; c++) { d = $c - a[$1, c]; if (d < 0) d = -d; k = c < 6 ? 1 : (c < 9 ? 2 : 3); if (d > m[k]) m[k] = d } } }
       END { if (bad || n1 != n2 || n1 == 0) { print "ids", n1, n2; exit 1 }
             printf "%d %.3g %.3g %.3g\n", n1, m[1], m[2], m[3]
             exit !(m[1] <= 1e-7 && m[2] <= 1e-4 && m[3] <= 0.05) }' "$1" "$2"
}
if [ -s "$tmp/out/dump.2800.lammpstrj" ]; then
  res=$(cmp_dumps "$tmp/ref.lammpstrj" "$tmp/out/dump.2800.lammpstrj")
  check_status "ends where the old binary's resume ended (particles, max |dx| m, |dv| m/s, |dw| rad/s: $res)" $? "$res"
fi
sf_summary
