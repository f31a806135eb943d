#!/usr/bin/env bash
# How ckpt-v6.sfck.gz and ckpt-v6-t0.35.lammpstrj.gz were made (2026-12-18), for the record:
# with a segflux binary that writes checkpoint format 6 (session 12's f530804, the last before
# format 7's single-precision springs), run ckpt-v6.ini.in to t = 0.3 s (2400 steps, 277
# particles; the checkpoint is written at the end), then resume that binary to t = 0.35 s and
# keep its dump of step 2800.  Usage: make-ckpt-v6.sh OLD_SEGFLUX_BIN
set -eu
old=$1
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cfg() { sed -e "s#@DIR@#$tmp/out#" -e "s#@T_END@#$1#" "$here/ckpt-v6.ini.in" > "$tmp/c.ini"; }
cfg 0.3
OMP_NUM_THREADS=1 "$old" run "$tmp/c.ini" --quiet
gzip -9 -n -c "$tmp/out/checkpoint.sfck" > "$here/ckpt-v6.sfck.gz"
cfg 0.35
OMP_NUM_THREADS=1 "$old" run "$tmp/c.ini" --resume --quiet
gzip -9 -n -c "$tmp/out/dump.2800.lammpstrj" > "$here/ckpt-v6-t0.35.lammpstrj.gz"
