# One run per output directory and no leftover temporaries (issue 13 items 16 and 1):
#  - while a run holds OUTDIR/.segflux.lock, a second `segflux run` (or `run --resume`, as a
#    rerun sweep starts when its killed parent left the child running) on the same directory is
#    refused with exit 1 and a message naming the directory and the holder's pid;
#  - after the holder is killed with SIGKILL (no clean-up of its own), the lock is free again,
#    and the next run removes the NAME.tmp.PID.N files the killed run left, keeping files that
#    only look similar.
# Usage: run_lock.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-reliability-run-lock
holder=
sf_at_exit '[ -n "$holder" ] && kill -9 $holder 2>/dev/null'
cd "$tmp" || exit 1
cat > run.ini <<'CFG'
[domain]
lo = 0 0 0
hi = 0.012 0.012 0.02
periodic = x y
[contact]
tc = 1e-3
e = 0.5
mu = 0.4
[species.glass]
diameter = 2e-3
density = 2500
[wall.floor]
point = 0 0 0
normal = 0 0 1
[particles]
create = lattice
lo = 0 0 0.001
hi = 0.012 0.012 0.008
spacing = 3e-3
velocity = 0.05
[run]
steps = 100000000
threads = 1
[output]
dir = out
thermo_every = 50
checkpoint_every = -1
CFG

"$bin" run run.ini --quiet > holder.log 2>&1 &
holder=$!
for _ in $(seq 1 100); do # until the holder has its thermo log open (it holds the lock by then)
  ls out/thermo.csv.tmp.* > /dev/null 2>&1 && break
  sleep 0.1
done
ls out/thermo.csv.tmp.* > /dev/null 2>&1
check_status "the first run is writing its log" $? "$(cat holder.log)"

err=$("$bin" run run.ini --quiet --steps 10 2>&1 >/dev/null)
st=$?
check_status "a second run on the same directory is refused (exit 1)" $([ $st -eq 1 ]; echo $?) "status $st: $err"
case "$err" in *"output directory 'out' is in use by another segflux run (pid $holder)"*) r=0 ;; *) r=1 ;; esac
check_status "the message names the directory and the holder's pid" $r "got '$err'"
err=$("$bin" run run.ini --quiet --resume 2>&1 >/dev/null)
st=$?
check_status "a second run --resume is refused too (exit 1)" $([ $st -eq 1 ]; echo $?) "status $st: $err"
kill -0 $holder 2>/dev/null
check_status "the first run goes on" $? "it stopped: $(cat holder.log)"

kill -9 $holder
wait $holder 2>/dev/null
holder=
left=$(ls out/*.tmp.* 2>/dev/null | wc -l)
check_status "the killed run left its temporaries" $([ "$left" -ge 1 ]; echo $?) "$left left"
echo keep > out/notes.tmp.txt
err=$("$bin" run run.ini --steps 100 2>&1 >/dev/null)
st=$?
check_status "after SIGKILL the lock is free: a new run succeeds" $([ $st -eq 0 ]; echo $?) "status $st: $err"
left=$(ls out/*.tmp.[0-9]* 2>/dev/null)
check_status "the new run removed the killed run's temporaries" $([ -z "$left" ]; echo $?) "left: $left"
case "$err" in *"removed "*" temporary file(s) left in out"*) r=0 ;; *) r=1 ;; esac
check_status "it says so" $r "got '$err'"
check_status "files that only look like temporaries are kept" $([ -f out/notes.tmp.txt ]; echo $?) "notes.tmp.txt removed"
sf_summary
