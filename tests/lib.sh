# Shared preamble of the shell tests (tests/*/*.sh), sourced by each, never run on its own:
#   . "$(dirname "$0")/../lib.sh"
#   sf_init "$@"              # bin, src: the segflux binary and the source dir, both absolute
#   sf_scratch segflux-NAME   # tmp: a fresh scratch directory, removed on exit
#   check "what" COMMAND...   # or check_status "what" STATUS DETAILS, check_logged ...
#   sf_summary                # "N passed, M failed"; the script's last line, so its status
# ctest runs every tests/<label>/*.sh as `bash SCRIPT SEGFLUX_BIN SOURCE_DIR` (cmake/tests.cmake)
# and reads one PASS/FAIL line per check (STYLE.md, Tests); exit 77 means skipped.
set -u
pass=0
fail=0
sf_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
sf_exit_cmds=()

# sf_abspath PATH: PATH made absolute (tests that cd into their scratch directory).
sf_abspath() { echo "$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"; }

# sf_init "$@": bin = the segflux binary ($1), src = the source directory ($2; by default the
# checkout that holds this file), both absolute; a usage line and exit 2 without a binary.
sf_init() {
  if [ $# -lt 1 ]; then
    echo "usage: $(basename "$0") SEGFLUX_BIN SOURCE_DIR" >&2
    exit 2
  fi
  bin=$(sf_abspath "$1")
  src=$(cd "${2:-$sf_root}" && pwd)
}

# sf_at_exit COMMAND: run COMMAND (eval) on exit, before the scratch directory is removed.
sf_at_exit() { sf_exit_cmds+=("$1"); }

sf_on_exit() {
  local c
  for c in ${sf_exit_cmds[@]+"${sf_exit_cmds[@]}"}; do eval "$c"; done
  [ -z "${tmp:-}" ] || rm -rf "$tmp"
}

# sf_scratch NAME: tmp = a new directory ${TMPDIR:-/tmp}/NAME.XXXXXX, removed on exit.
sf_scratch() {
  tmp=$(mktemp -d "${TMPDIR:-/tmp}/$1.XXXXXX") || exit 1
  trap sf_on_exit EXIT
}

# sf_need_tool VAR ENVVAR COMMAND HINT: VAR = $ENVVAR or COMMAND found on PATH; when there is
# none (or it is not executable), print "SKIP: COMMAND not found; HINT" and exit 77.
sf_need_tool() {
  local found
  found=${!2:-$(command -v "$3" || true)}
  if [ -z "$found" ] || [ ! -x "$found" ]; then
    echo "SKIP: $3 not found; $4"
    exit 77
  fi
  printf -v "$1" '%s' "$found"
}

sf_pass() { echo "PASS: $1"; pass=$((pass + 1)); }
sf_fail() { echo "FAIL: $1"; fail=$((fail + 1)); }

# check NAME COMMAND...: PASS when COMMAND succeeds.
check() {
  local name=$1
  shift
  if "$@"; then sf_pass "$name"; else sf_fail "$name"; fi
}

# check_status NAME STATUS DETAILS: PASS when STATUS is 0, else FAIL with DETAILS.
check_status() {
  if [ "$2" -eq 0 ]; then sf_pass "$1"; else sf_fail "$1 ($3)"; fi
}

# check_logged NAME COMMAND...: as check, with COMMAND's output kept in $tmp/last.out and its
# last 20 lines shown, indented, under a FAIL.
check_logged() {
  local name=$1
  shift
  if "$@" > "$tmp/last.out" 2>&1; then
    sf_pass "$name"
  else
    sf_fail "$name"
    sed 's/^/    /' "$tmp/last.out" | tail -20
  fi
}

# sf_fast_heap FILE DIR [HEAP_LINES] [OUTPUT_LINES] [W] [q] [T_END]: the fast bounded heap of
# tests/heap/restart.sh and freeze.sh: soft contacts (t_c = 5 ms, so dt = 0.125 ms), a slow
# feed, a 4-sample surface window (every 0.25 s) and loose steadiness tolerances (steady after
# about 1.25 s of feed). HEAP_LINES end the [heap] section (from line 17 on), OUTPUT_LINES the
# [output] one; W, q and t_end default to 16 dl, 10 cm2/s and 3 (s).
sf_fast_heap() {
  cat > "$1" <<CFG
[heap]
d_s = 2 mm
d_l = 4.4 mm
W = ${5:-16 dl}
T = 3 dl
slope = 20
q = ${6:-10 cm2/s}
c_inlet = 0.3
feed_width = 4 dl
feed_velocity = 0.1
drop = 2 mm
t_end = ${7:-3}
surface_interval = 0.25
steady_tol_x = 100
steady_tol_t = 100
seed = 5
$3
[contact]
tc = 0.005
[run]
max_overlap = 0.6
[output]
dir = $2
thermo_every = 200
cg_interval = 0.05
$4
CFG
}

# sf_tiny_sweep_base FILE: the base configuration of the tiny-heap sweeps (tests/sweep/sweep.sh,
# tests/slurm/slurm.sh): a 20 d_l heap with loose steadiness tolerances, steady after one
# window (about 1.5 s), coarse-grained in situ, a dump every 0.5 s.
sf_tiny_sweep_base() {
  cat > "$1" <<'CFG'
; tiny heap, loose steadiness tolerances: steady after one window (about 1.5 s)
[heap]
mode = size
d_s = 2 mm
d_l = 4.4 mm
W = 20 dl
T = 3 dl
slope = 20
q = 20 cm2/s
c_inlet = 0.5
t_end = 1.7
t_after_steady = 0.2
steady_tol_x = 10
steady_tol_t = 10
seed = 2
[run]
max_overlap = 0.3
[output]
cg_interval = 0.02
dump_interval = 0.5
thermo_every = 4000
CFG
}

# sf_summary: the counts; succeeds when no check failed.
sf_summary() {
  echo "$pass passed, $fail failed"
  [ "$fail" -eq 0 ]
}
