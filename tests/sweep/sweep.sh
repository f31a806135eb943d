#!/usr/bin/env bash
# segflux sweep end to end on three tiny heaps (R = 1.5, 2.2, 2.6 at c_inlet = 0.5, two at a
# time): the sweep is interrupted (SIGINT) while cases run, resumes them from their checkpoints
# and finishes; a case whose checkpoint is corrupt fails, is reported with its log, and the
# others go on; collect aggregates the finished ratios; --dry-run, status, --slurm and --case.
# Usage: sweep.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-sweep-sweep
sf_at_exit 'kill $(jobs -p) 2>/dev/null'
sf_tiny_sweep_base "$tmp/base.ini"
cat > "$tmp/sw.ini" <<CFG
[sweep]
name = tiny
base = base.ini
out = $tmp/out
R = 1.5, 2.2, 2.6
c_inlet = 0.5
jobs = 2
threads = 1
CFG
out=$tmp/out
"$bin" sweep "$tmp/sw.ini" --dry-run > "$tmp/dry.log" 2>&1
check "dry run lists three cases" bash -c "grep -c '_cin0.5 ' '$tmp/dry.log' | grep -qx 3"
check "dry run gives a cost estimate" grep -q "particle-steps in all" "$tmp/dry.log"
check "case configuration written with the ratio's d_l" grep -Eq "^d_l *= 0.0052 m" "$out/cases/R2.6_cin0.5/case.ini"

# the third case gets a corrupt checkpoint: it will be resumed and fail
echo "not a checkpoint" > "$out/cases/R2.6_cin0.5/checkpoint.sfck"

# interrupt the sweep while the first two cases run
"$bin" sweep "$tmp/sw.ini" > "$tmp/run1.log" 2>&1 &
pid=$!
# (the dump at t = 0.5 s of 1.7 s, step 20000, shows that both are well under way; thermo.csv
# only appears at the end or at a checkpoint: it is written to a temporary file until then)
for _ in $(seq 1 3000); do
  n=$(ls "$out"/cases/R1.5_cin0.5/dump.20000.lammpstrj "$out"/cases/R2.2_cin0.5/dump.20000.lammpstrj 2>/dev/null | wc -l)
  [ "$n" -eq 2 ] && break
  sleep 0.05
done
kill -INT $pid
wait $pid
rc=$?
check "interrupted sweep exits 130" test $rc -eq 130
check "interrupted sweep says how to resume" grep -q "run the same command to resume" "$tmp/run1.log"
check "running cases wrote checkpoints" test -s "$out/cases/R1.5_cin0.5/checkpoint.sfck" -a -s "$out/cases/R2.2_cin0.5/checkpoint.sfck"
# (the corrupt one counts as interrupted too: it has a checkpoint)
check "status file marks them interrupted" bash -c "grep -c ',interrupted,' '$out/sweep_status.csv' | grep -qx 3"

# a case whose directory another process holds (its lock) is busy: listed so, skipped by a
# sweep (no FAILED marker under the run that holds it), refused by --case
if command -v flock > /dev/null && command -v pkill > /dev/null; then
  flock "$out/cases/R1.5_cin0.5/.segflux.lock" sleep 60 &
  holder=$!
  for _ in $(seq 1 100); do "$bin" sweep status "$tmp/sw.ini" 2>&1 | grep -q 'R1.5_cin0.5 *busy' && break; sleep 0.05; done
  "$bin" sweep status "$tmp/sw.ini" > "$tmp/busy.log" 2>&1
  check "a locked case is listed busy" grep -q 'R1.5_cin0.5 *busy' "$tmp/busy.log"
  "$bin" sweep "$tmp/sw.ini" --case 0 > /dev/null 2> "$tmp/busy.err"
  check "--case on a busy case exits 1 and names it" bash -c "[ $? -eq 1 ] && grep -q 'R1.5_cin0.5) is busy' '$tmp/busy.err'"
  check "--case on a busy case leaves no FAILED marker" test ! -e "$out/cases/R1.5_cin0.5/FAILED"
  pkill -P "$holder" 2>/dev/null # the sleep holds the lock too (flock(1) forks it)
  kill "$holder" 2>/dev/null
  wait "$holder" 2>/dev/null
  # the killed sleep (which holds the lock) exits asynchronously: give it up to 5 s
  for _ in $(seq 1 100); do
    "$bin" sweep status "$tmp/sw.ini" > "$tmp/busy2.log" 2>&1
    grep -q 'R1.5_cin0.5 *interrupted' "$tmp/busy2.log" && break
    sleep 0.05
  done
  check "released, it is interrupted again" grep -q 'R1.5_cin0.5 *interrupted' "$tmp/busy2.log"
else
  echo "SKIP: flock(1) or pkill(1) not found (util-linux, procps): busy-case checks"
fi

# resume: the two finish, the corrupt one fails and is reported, the sweep exits 1
"$bin" sweep "$tmp/sw.ini" > "$tmp/run2.log" 2> "$tmp/run2.err"
rc=$?
check "resumed sweep reports the failure (exit 1)" test $rc -eq 1
check "interrupted cases were resumed" bash -c "grep -c 'resumed' '$tmp/run2.log' | grep -qx 3"
check "the failing case is named with its log" bash -c "grep -q 'FAILED R2.6_cin0.5' '$tmp/run2.log' && grep -q 'R2.6_cin0.5' '$tmp/run2.err'"
check "the others went on and finished" bash -c "grep -c ',done,' '$out/sweep_status.csv' | grep -qx 2"
check "a finished case has its CG table" test -s "$out/cases/R2.2_cin0.5/cg/cg.csv"
check "resumed case: the in-situ average was restored, not restarted" \
  bash -c "! grep -q 'restarts at this resume' '$out/cases/R2.2_cin0.5/log.txt'"
"$bin" sweep status "$tmp/sw.ini" > "$tmp/status.log" 2>&1
check "status lists done and failed" bash -c "grep -q 'R1.5_cin0.5 *done' '$tmp/status.log' && grep -q 'R2.6_cin0.5 *failed' '$tmp/status.log'"

# collect without the failed case
"$bin" sweep collect "$tmp/sw.ini" --no-plot > "$tmp/col1.log" 2> "$tmp/col1.err"
check "collect runs with a case missing" test $? -eq 0
check "collect lists the case it left out" grep -q "left out (not done): R2.6_cin0.5" "$tmp/col1.err"
check "aggregate over two ratios" bash -c "[ \$(grep -vc '^#' '$out/collect/aggregate/aggregate.csv') -eq 3 ]"

# repair the failing case and rerun: only it runs
rm -f "$out/cases/R2.6_cin0.5/checkpoint.sfck"
"$bin" sweep "$tmp/sw.ini" > "$tmp/run3.log" 2>&1
check "rerun after the repair exits 0" test $? -eq 0
check "finished cases are skipped" bash -c "grep -q '(2 done earlier)' '$tmp/run3.log' && [ \$(grep -c 'start ' '$tmp/run3.log') -eq 1 ]"
"$bin" sweep collect "$tmp/sw.ini" --no-plot --quiet > "$tmp/col2.log" 2>&1
check "collect over three ratios" bash -c "[ \$(grep -vc '^#' '$out/collect/aggregate/aggregate.csv') -eq 4 ]"
check "Savage-Lun fit over the sweep" test -s "$out/collect/sl_fit/sl_fit.json"

# SLURM scripts and single cases
"$bin" sweep "$tmp/sw.ini" --slurm > "$tmp/slurm.log" 2>&1
check "--slurm writes the scripts" test -x "$out/slurm/array.sh" -a -x "$out/slurm/collect.sh" -a -x "$out/slurm/submit.sh"
check "array script has one task per case" grep -q "#SBATCH --array=0-2%2" "$out/slurm/array.sh"
check "SLURM scripts are valid bash" bash -c "bash -n '$out/slurm/array.sh' && bash -n '$out/slurm/collect.sh' && bash -n '$out/slurm/submit.sh'"
"$bin" sweep "$tmp/sw.ini" --case 1 > "$tmp/case1.log" 2>&1
check "--case on a finished case returns at once" bash -c "grep -q 'is done' '$tmp/case1.log'"
"$bin" sweep "$tmp/sw.ini" --case 7 > /dev/null 2> "$tmp/case7.err"
check "--case out of range is refused (exit 2)" bash -c "[ $? -eq 2 ] && grep -q 'out of range' '$tmp/case7.err'"

# bad sweep files
printf '[sweep]\nbase = base.ini\nR = 1.5, x\nc_inlet = 0.5\n' > "$tmp/bad1.ini"
"$bin" sweep "$tmp/bad1.ini" --dry-run > /dev/null 2> "$tmp/bad1.err"
check "bad ratio list refused with file and line" bash -c "[ $? -eq 1 ] && grep -q 'bad1.ini:3: \[sweep\] R:' '$tmp/bad1.err'"
printf '[sweep]\nbase = base.ini\nR = 2\nc_inlet = 0.5\ncolour = red\n' > "$tmp/bad2.ini"
"$bin" sweep "$tmp/bad2.ini" --dry-run > /dev/null 2> "$tmp/bad2.err"
check "unknown key refused" bash -c "[ $? -eq 1 ] && grep -q 'colour' '$tmp/bad2.err'"
printf '[sweep]\nbase = nothere.ini\nR = 2\nc_inlet = 0.5\n' > "$tmp/bad3.ini"
"$bin" sweep "$tmp/bad3.ini" --dry-run > /dev/null 2> "$tmp/bad3.err"
check "missing base refused" bash -c "[ $? -eq 1 ] && grep -q 'cannot read' '$tmp/bad3.err'"
sf_summary
