#!/usr/bin/env bash
# Sweep files read through the one INI layer (issue 13 items 3 and 14), one PASS/FAIL line each,
# all with --dry-run (nothing runs):
#  - a key given twice is refused with both lines;
#  - threads = 2.5 (and jobs = 2.5) is refused, not read as 2;
#  - set names must be plain identifiers: "/../../escape" and names over 63 characters are
#    refused with file and line (they used to write outside the sweep's output, or be
#    truncated so that two sets shared one case directory);
#  - a valid sweep with a set still lists its cases.
# Usage: sweep_config.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-sweep-sweep-config
printf '[heap]\nd_s = 2 mm\nd_l = 4.4 mm\nq = 20 cm2/s\nW = 20 dl\nT = 3 dl\nt_end = 0.1\n' > "$tmp/base.ini"
# refused: name, expected message (grep -E), sweep file text
refused() {
  printf '%s' "$3" > "$tmp/$1.ini"
  "$bin" sweep "$tmp/$1.ini" --dry-run > /dev/null 2> "$tmp/$1.err"
  local st=$?
  check "$1: refused (exit 1)" [ $st -eq 1 ]
  check "$1: message '$2'" grep -Eq "$2" "$tmp/$1.err"
}
head=$'[sweep]\nbase = base.ini\nout = '"$tmp"$'/out\nR = 2\nc_inlet = 0.5\n'
refused dup 'dup.ini:6: \[sweep\] c_inlet: duplicate key \(first given at line 5\)' "$head"$'c_inlet = 0.3\n'
refused threads 'threads.ini:6: \[sweep\] threads: expected an integer in \[1, 1024\], got .2\.5.' "$head"$'threads = 2.5\n'
refused jobs 'jobs.ini:6: \[sweep\] jobs: expected an integer in \[1, 1024\], got .2\.5.' "$head"$'jobs = 2.5\n'
refused escape 'escape.ini:6: \[sweep\] sets: expected set names that are plain identifiers.*got ./\.\./\.\./escape.' \
  "$head"$'sets = /../../escape\n[set./../../escape]\nq = 20 cm2/s\n'
long=$(printf 'a%.0s' $(seq 64))
refused long "long.ini:6: \[sweep\] sets: expected set names that are plain identifiers.*got .$long." \
  "$head"$'sets = '"$long"$'\n[set.'"$long"$']\nq = 20 cm2/s\n'
refused setdup 'setdup.ini:9: \[set.fast\] q: duplicate key' "$head"$'sets = fast\n[set.fast]\nq = 20 cm2/s\nq = 30 cm2/s\n'
printf '%s' "$head"$'sets = fast\n[set.fast]\nq = 30 cm2/s\n' > "$tmp/ok.ini"
"$bin" sweep "$tmp/ok.ini" --dry-run > "$tmp/ok.log" 2>&1
check "a plain set name is accepted" bash -c "[ $? -eq 0 ] && grep -q 'R2_fast_cin0.5' '$tmp/ok.log'"
sf_summary
