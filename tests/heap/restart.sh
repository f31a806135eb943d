#!/usr/bin/env bash
# Restart and faults of a heap run (issue 13 items 4-7), one PASS/FAIL line each:
#  4. a run stopped after its steady state and resumed ends where the uninterrupted run does
#     (same last step, thermo log, in-situ CG table) instead of running on to t_end;
#  5. with SEGFLUX_FAULT=kill-after-checkpoint:N the run kills itself right after a checkpoint
#     is renamed; the thermo log published before it is not behind the checkpoint, so the
#     resumed run's log equals the uninterrupted one (no lost row);
#  6. a resume with a changed physical configuration (W, q) is refused naming the keys, before
#     anything is restored; a changed run length (t_end) is not; --resume-force resumes anyway
#     (with a changed q: a changed W no longer fits the saved state and is refused regardless);
#  7. two identical runs, checkpointing at every chance, write byte-identical checkpoints.
# The heap is made fast (tests/lib.sh sf_fast_heap): soft contacts (t_c = 5 ms, so dt = 0.125 ms),
# a slow feed, a 4-sample surface window and loose steadiness tolerances (steady after about
# 1.25 s of feed).
# Usage: restart.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-heap-restart
mkcfg() { # name, extra [output] lines, W, q
  sf_fast_heap "$tmp/$1.ini" "$tmp/$1" "t_after_steady = 0.25" "$2" "${3:-16 dl}" "${4:-10 cm2/s}"
}
thermo() { cut -d, -f1-12 "$1"; }

# the uninterrupted run
mkcfg a ""
"$bin" run "$tmp/a.ini" --quiet > "$tmp/a.log" 2>&1
check "uninterrupted run exits 0" test $? -eq 0
check "uninterrupted run reached steady state" grep -q '"steady": true' "$tmp/a/run.json"
last=$(tail -1 "$tmp/a/thermo.csv" | cut -d, -f1)
tsteady=$(sed -n 's/.*"t_steady": \([0-9.e+-]*\).*/\1/p' "$tmp/a/run.json")
# the step of a thermo line after the steady state (t_steady + 0.1 s) and before the end
stop=$(awk -v t="$tsteady" 'BEGIN { s = int((t + 0.1) / 0.000125); print s - s % 200 }')
check "uninterrupted run ended t_after_steady after the steady state, before t_end" \
  bash -c "[ $last -lt 24000 ] && [ $stop -lt $last ]"
# the rebuild causes of run.json account for every rebuild of the run but the set-up's one
nreb=$(tail -1 "$tmp/a/thermo.csv" | cut -d, -f8)
ncause=$(sed -n 's/.*"rebuild_causes": {"skin_few": \([0-9]*\), "skin_many": \([0-9]*\), "added": \([0-9]*\), "requested": \([0-9]*\)}.*/\1 + \2 + \3 + \4/p' "$tmp/a/run.json")
check "run.json's rebuild causes add up to the thermo log's rebuilds less the set-up's ($nreb - 1 = $ncause)" \
  test "$((nreb - 1))" = "$((${ncause:-0} + 0))"

# 4. stop after the steady state, resume
mkcfg b ""
"$bin" run "$tmp/b.ini" --quiet --steps "$stop" > "$tmp/b1.log" 2>&1
check "first part stopped after the steady state" grep -q '"steady": true' "$tmp/b/run.json"
"$bin" run "$tmp/b.ini" --quiet --resume > "$tmp/b2.log" 2>&1
check "resumed run exits 0" test $? -eq 0
check "resumed run ends at the uninterrupted run's last step ($last)" \
  test "$(tail -1 "$tmp/b/thermo.csv" | cut -d, -f1)" = "$last"
check "resumed run: thermo log identical (but PTPS)" cmp -s <(thermo "$tmp/a/thermo.csv") <(thermo "$tmp/b/thermo.csv")
check "resumed run: in-situ CG table identical" cmp -s "$tmp/a/cg/cg.csv" "$tmp/b/cg/cg.csv"

# 5. killed right after a checkpoint: no thermo row lost
mkcfg k "checkpoint_every = 1e-9"
SEGFLUX_FAULT=kill-after-checkpoint:7 "$bin" run "$tmp/k.ini" --quiet > "$tmp/k1.log" 2>&1
check "fault hook: the run was killed after its 7th checkpoint (exit 137)" test $? -eq 137
check "fault hook: the checkpoint and the published thermo log exist" \
  bash -c "[ -s '$tmp/k/checkpoint.sfck' ] && [ -s '$tmp/k/thermo.csv' ]"
"$bin" run "$tmp/k.ini" --quiet --resume > "$tmp/k2.log" 2>&1
check "killed + resumed run exits 0" test $? -eq 0
check "killed + resumed run: thermo log identical to the uninterrupted one (no lost row)" \
  cmp -s <(thermo "$tmp/a/thermo.csv") <(thermo "$tmp/k/thermo.csv")

# 6. a changed configuration is refused on resume, naming the keys
mkcfg c "" && "$bin" run "$tmp/c.ini" --quiet --steps 400 > /dev/null 2>&1
cp "$tmp/c.ini" "$tmp/c0.ini"
mkcfg c "" "18 dl" "12 cm2/s"
"$bin" run "$tmp/c.ini" --quiet --resume > "$tmp/c2.log" 2>&1
check "changed W and q: resume refused" test $? -ne 0
check "changed W and q: the message names both keys and their values" \
  bash -c "grep -q \"\[heap\] w (was '16 dl', now '18 dl')\" '$tmp/c2.log' && grep -q \"\[heap\] q (was '10 cm2/s', now '12 cm2/s')\" '$tmp/c2.log' && grep -q -- '--resume-force' '$tmp/c2.log'"
cp "$tmp/c0.ini" "$tmp/c.ini" && sed -i 's/^t_end = 3/t_end = 4/' "$tmp/c.ini"
"$bin" run "$tmp/c.ini" --quiet --steps 200 --resume > "$tmp/c3.log" 2>&1
check "changed t_end only: resume accepted" test $? -eq 0
mkcfg c "" "16 dl" "12 cm2/s"
"$bin" run "$tmp/c.ini" --quiet --steps 200 --resume-force > "$tmp/c4.log" 2>&1
check "--resume-force: resumes with a changed q and a warning naming it" \
  bash -c "[ $? -eq 0 ] && grep -q \"\[heap\] q (was '10 cm2/s', now '12 cm2/s')\" '$tmp/c4.log'"

# 7. identical runs, identical checkpoints (with periodic checkpoints, which used to store the
# wall-clock seconds spent so far)
mkcfg p "checkpoint_every = 1e-9" && mkcfg q "checkpoint_every = 1e-9"
sed -i "s#^dir = .*#dir = $tmp/pq1#" "$tmp/p.ini"
sed -i "s#^dir = .*#dir = $tmp/pq2#" "$tmp/q.ini"
"$bin" run "$tmp/p.ini" --quiet --steps 600 > /dev/null 2>&1
sleep 1
"$bin" run "$tmp/q.ini" --quiet --steps 600 > /dev/null 2>&1
check "two identical runs: byte-identical checkpoints" cmp "$tmp/pq1/checkpoint.sfck" "$tmp/pq2/checkpoint.sfck"
sf_summary
