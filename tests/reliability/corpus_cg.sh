# Replays the hostile `segflux cg` inputs of tests/reliability/corpus/cg (issue 13 items 8
# and 12; corpus/cg/make_corpus.py wrote them): gzip streams cut at a frame boundary or missing
# their trailer (the old reader returned 0 with fewer frames), a negative mass, a zero radius, a
# 10 m radius (solid fraction > 1) and inverted box bounds must be refused with an exit status
# in 1..127 and a message naming the file (and its line) plus the reason in corpus/cg/expect.txt;
# the valid control ok.lammpstrj.gz must be accepted with the same options.
# Usage: corpus_cg.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-reliability-corpus-cg
cd "$src/tests/reliability/corpus/cg" || exit 1
# a fixed surface and nominal diameters, so that a bad radius cannot hide behind a failed fit
opts="--alpha 22 --surface-z0 0.045 --d1 3.6e-3 --d2 4.2e-3 --quiet"
timeout -s KILL 60 "$bin" cg ok.lammpstrj.gz --out "$tmp/ok" $opts > "$tmp/ok.log" 2>&1
st=$?
check_status "ok.lammpstrj.gz (the control) is accepted" $([ $st -eq 0 ]; echo $?) "status $st: $(cat "$tmp/ok.log")"
while IFS='|' read -r file want; do
  case "$file" in '#'* | '') continue ;; esac
  err=$(timeout -s KILL 60 "$bin" cg "$file" --out "$tmp/$file" $opts 2>&1 >/dev/null)
  st=$?
  check_status "$file: refused without a crash or hang (exit 1..127)" $([ $st -ge 1 ] && [ $st -lt 128 ]; echo $?) "status $st: $err"
  case "$err" in *"$file:"[0-9]*"$want"*) r=0 ;; *) r=1 ;; esac
  check_status "$file: the message names the file and says '$want'" $r "got '$err'"
done < expect.txt
sf_summary
