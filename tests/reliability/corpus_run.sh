# Replays the hostile `segflux run` inputs of tests/reliability/corpus/run (issue 13 items 3,
# 10, 11): every NAME.ini must be refused with an exit status in 1..127 (no crash, no hang:
# each run is killed after 60 s), with every "# expect: TEXT" line of the file in the message
# (file and line of the offending key or particle). A run.json left behind must be valid JSON
# (no inf or nan) saying "completed": false, and nothing may be written outside the case's
# directory. Usage: corpus_run.sh SEGFLUX_BIN SOURCE_DIR
set -u
bin=${1:?usage: corpus_run.sh SEGFLUX_BIN SOURCE_DIR}
src=${2:?usage: corpus_run.sh SEGFLUX_BIN SOURCE_DIR}
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
npass=0
nfail=0
check() { # check NAME STATUS DETAILS
  if [ "$2" -eq 0 ]; then echo "PASS: $1"; npass=$((npass + 1)); else echo "FAIL: $1 ($3)"; nfail=$((nfail + 1)); fi
}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/segflux-corpus-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
rm -f /tmp/segflux-escape.*
for ini in "$src"/tests/reliability/corpus/run/*.ini; do
  name=$(basename "$ini" .ini)
  work="$tmp/$name/case"
  mkdir -p "$work"
  cp "$src"/tests/reliability/corpus/run/* "$work"/
  err=$(cd "$work" && timeout -s KILL 60 "$bin" run "$name.ini" --quiet 2>&1 >/dev/null)
  st=$?
  check "$name: refused without a crash or hang (exit 1..127)" $([ $st -ge 1 ] && [ $st -lt 128 ]; echo $?) "status $st: $err"
  while IFS= read -r want; do
    case "$err" in *"$want"*) r=0 ;; *) r=1 ;; esac
    check "$name: message has '$want'" $r "got '$err'"
  done < <(sed -n 's/^# expect: //p' "$ini")
  if [ -f "$work/out/run.json" ]; then
    python3 - "$work/out/run.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]), parse_constant=lambda c: sys.exit("non-finite constant " + c))
sys.exit(0 if d["completed"] is False and "health" in d else "completed is not false")
PY
    check "$name: run.json is valid JSON with \"completed\": false" $? "$(cat "$work/out/run.json")"
  fi
  left=$(ls "$tmp/$name" | grep -v '^case$'; ls /tmp/segflux-escape.* 2>/dev/null)
  check "$name: nothing written outside the case directory" $([ -z "$left" ]; echo $?) "found: $left"
done
echo "$npass passed, $nfail failed"
[ "$nfail" -eq 0 ]
