# Replays the hostile `segflux cg` inputs of tests/reliability/corpus/cg (issue 13 items 8
# and 12; corpus/cg/make_corpus.py wrote them): gzip streams cut at a frame boundary or missing
# their trailer (the old reader returned 0 with fewer frames), a negative mass, a zero radius, a
# 10 m radius (solid fraction > 1) and inverted box bounds must be refused with an exit status
# in 1..127 and a message naming the file (and its line) plus the reason in corpus/cg/expect.txt;
# the valid control ok.lammpstrj.gz must be accepted with the same options.
# Usage: corpus_cg.sh SEGFLUX_BIN SOURCE_DIR
set -u
bin=${1:?usage: corpus_cg.sh SEGFLUX_BIN SOURCE_DIR}
src=${2:?usage: corpus_cg.sh SEGFLUX_BIN SOURCE_DIR}
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
npass=0
nfail=0
check() { # check NAME STATUS DETAILS
  if [ "$2" -eq 0 ]; then echo "PASS: $1"; npass=$((npass + 1)); else echo "FAIL: $1 ($3)"; nfail=$((nfail + 1)); fi
}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/segflux-corpus-cg-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
cd "$src/tests/reliability/corpus/cg" || exit 1
# a fixed surface and nominal diameters, so that a bad radius cannot hide behind a failed fit
opts="--alpha 22 --surface-z0 0.045 --d1 3.6e-3 --d2 4.2e-3 --quiet"
timeout -s KILL 60 "$bin" cg ok.lammpstrj.gz --out "$tmp/ok" $opts > "$tmp/ok.log" 2>&1
st=$?
check "ok.lammpstrj.gz (the control) is accepted" $([ $st -eq 0 ]; echo $?) "status $st: $(cat "$tmp/ok.log")"
while IFS='|' read -r file want; do
  case "$file" in '#'* | '') continue ;; esac
  err=$(timeout -s KILL 60 "$bin" cg "$file" --out "$tmp/$file" $opts 2>&1 >/dev/null)
  st=$?
  check "$file: refused without a crash or hang (exit 1..127)" $([ $st -ge 1 ] && [ $st -lt 128 ]; echo $?) "status $st: $err"
  case "$err" in *"$file:"[0-9]*"$want"*) r=0 ;; *) r=1 ;; esac
  check "$file: the message names the file and says '$want'" $r "got '$err'"
done < expect.txt
echo "$npass passed, $nfail failed"
[ "$nfail" -eq 0 ]
