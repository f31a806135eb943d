# Replays the hostile `segflux run` inputs of tests/reliability/corpus/run (issue 13 items 3,
# 10, 11): every NAME.ini must be refused with an exit status in 1..127 (no crash, no hang:
# each run is killed after 60 s), with every "# expect: TEXT" line of the file in the message
# (file and line of the offending key or particle). A run.json left behind must be valid JSON
# (no inf or nan) saying "completed": false, and nothing may be written outside the case's
# directory. Usage: corpus_run.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-reliability-corpus-run
rm -f /tmp/segflux-escape.*
for ini in "$src"/tests/reliability/corpus/run/*.ini; do
  name=$(basename "$ini" .ini)
  work="$tmp/$name/case"
  mkdir -p "$work"
  cp "$src"/tests/reliability/corpus/run/* "$work"/
  err=$(cd "$work" && timeout -s KILL 60 "$bin" run "$name.ini" --quiet 2>&1 >/dev/null)
  st=$?
  check_status "$name: refused without a crash or hang (exit 1..127)" $([ $st -ge 1 ] && [ $st -lt 128 ]; echo $?) "status $st: $err"
  while IFS= read -r want; do
    case "$err" in *"$want"*) r=0 ;; *) r=1 ;; esac
    check_status "$name: message has '$want'" $r "got '$err'"
  done < <(sed -n 's/^# expect: //p' "$ini")
  if [ -f "$work/out/run.json" ]; then
    python3 - "$work/out/run.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]), parse_constant=lambda c: sys.exit("non-finite constant " + c))
sys.exit(0 if d["completed"] is False and "health" in d else "completed is not false")
PY
    check_status "$name: run.json is valid JSON with \"completed\": false" $? "$(cat "$work/out/run.json")"
  fi
  left=$(ls "$tmp/$name" | grep -v '^case$'; ls /tmp/segflux-escape.* 2>/dev/null)
  check_status "$name: nothing written outside the case directory" $([ -z "$left" ]; echo $?) "found: $left"
done
sf_summary
