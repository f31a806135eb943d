# Replays the hostile inputs of tests/reliability/corpus (issue 13 item 15; run as: bash
# hostile_inputs.sh SEGFLUX_BIN SOURCE_DIR): every case of corpus/MANIFEST, then a directory
# given as the configuration (run, continuum, sweep), as the particle file and as the
# checkpoint. A refusal must exit with the expected status (never >= 128: no crash), print one
# "segflux CMD: error:" line that names the file and the expected text, and echo no raw
# control byte (ESC sequences of a hostile file are shown escaped, not sent to the terminal).
# Prints one PASS/FAIL line per check and "N passed, M failed".
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
corpus=$src/tests/reliability/corpus
sf_scratch segflux-reliability-hostile-inputs

# expect NAME WANT-STATUS NEEDLE NAMES -- ARGS...: run segflux ARGS in a fresh directory holding
# the corpus; WANT-STATUS is a number or "fail"; NEEDLE (may be empty) must be in stderr, and
# NAMES (the file) too when the run is refused.
expect() {
  local name=$1 want=$2 needle=$3 names=$4
  shift 5
  local d
  d=$(mktemp -d "$tmp/case-XXXXXX")
  cp "$corpus"/*.ini "$d"/
  [ -n "${SETUP:-}" ] && (cd "$d" && eval "$SETUP")
  (cd "$d" && "$bin" "$@" > out.txt 2> err.txt)
  local st=$?
  local err
  err=$(cat "$d/err.txt")
  if [ "$want" = fail ]; then
    [ $st -ge 1 ] && [ $st -lt 128 ]
  else
    [ $st -eq "$want" ]
  fi
  check_status "$name: exit status $want" $? "status $st: $err"
  [ $st -lt 128 ]
  check_status "$name: no crash" $? "status $st"
  if [ -n "$needle" ]; then
    grep -qF -- "$needle" "$d/err.txt"
    check_status "$name: message" $? "got '$err', expected '$needle'"
  fi
  if [ $st -ne 0 ]; then
    grep -qF -- "$names" "$d/err.txt" && grep -q "^segflux [a-z]*: error: " "$d/err.txt"
    check_status "$name: one 'segflux CMD: error:' line naming $names" $? "got '$err'"
    ! LC_ALL=C grep -q "$(printf '[\001-\010\013-\037\177]')" "$d/err.txt"
    check_status "$name: no raw control byte on the terminal" $? "$(od -c "$d/err.txt" | head -5)"
  fi
}

while IFS='|' read -r file args status needle; do
  case "$file" in '#'* | '') continue ;; esac
  # shellcheck disable=SC2086
  set -- ${args//@/$file}
  expect "$file: segflux $args" "$status" "$needle" "$file" -- "$@"
done < "$corpus/MANIFEST"

# a directory where a file is read: named as such, not "no [species] section" or "out of memory"
SETUP='mkdir cfgdir' expect "directory as run CONFIG" 1 "cannot read configuration 'cfgdir': is a directory" cfgdir -- run cfgdir
SETUP='mkdir cfgdir' expect "directory as continuum CONFIG" 1 "cannot read configuration 'cfgdir': is a directory" cfgdir -- continuum cfgdir --out o
SETUP='mkdir cfgdir' expect "directory as SWEEP file" 1 "cannot read configuration 'cfgdir': is a directory" cfgdir -- sweep cfgdir --dry-run
SETUP='mkdir pdir.csv' expect "directory as the particle file" 1 "cannot read particle file 'pdir.csv': is a directory" pdir.csv -- run particle_dir.ini --quiet
SETUP='mkdir -p out/checkpoint.sfck' expect "directory as the checkpoint" 1 "cannot read checkpoint 'out/checkpoint.sfck': is a directory" checkpoint.sfck -- run good.ini --resume --quiet

sf_summary
