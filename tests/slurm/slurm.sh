#!/usr/bin/env bash
# segflux sweep --slurm against a real SLURM (issue 15): a throw-away one-node cluster on this
# machine (munged with its own key and socket, slurmctld and slurmd from Debian's slurm-wlm,
# proctrack/linuxproc, task/none, no cgroups, no accounting), three tiny heaps (R = 1.5, 2.2,
# 2.6 at c_inlet = 0.5) submitted with the generated submit.sh (array + collect with
# --dependency=afterany). The R = 2.6 case is made to fail (a corrupt checkpoint): the array task
# fails, collect runs anyway, lists it and aggregates the two others; the checkpoint is removed
# and submit.sh run again: the finished cases return at once, the failed one runs, and collect
# aggregates all three. Every daemon started here is stopped by its PID.
#
# Measured: 372 s (first submission 182 s) on 2 cores shared with other runs (811 s at a busier
# moment), so it is not part of the default test run: it skips
# (exit 77) unless SEGFLUX_TEST_SLURM=1. Run it with
#   SEGFLUX_TEST_SLURM=1 bash tests/slurm/slurm.sh build/segflux .
# (as root or with sudo; scripts/install-deps --slurm installs slurm-wlm and munge if missing).
# Usage: slurm.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
if [ "${SEGFLUX_TEST_SLURM:-0}" != 1 ]; then
  echo "SKIP: set SEGFLUX_TEST_SLURM=1 to run the SLURM test (6-14 minutes; see tests/slurm/slurm.sh)"
  exit 77
fi
if ! command -v slurmctld > /dev/null || ! command -v munged > /dev/null; then
  "$src/scripts/install-deps" --slurm || { echo "SKIP: cannot install slurm-wlm and munge"; exit 77; }
fi
# in /tmp whatever TMPDIR says: munge's and slurm's socket paths must stay short
TMPDIR=/tmp sf_scratch segflux-slurm
chmod 700 "$tmp"
pids=()
stop_daemons() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null; done
  for p in "${pids[@]}"; do
    for _ in $(seq 1 100); do kill -0 "$p" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$p" 2> /dev/null
  done
  pids=()
}
sf_at_exit stop_daemons
t_start=$(date +%s)
host=$(hostname -s)
port=$((20000 + RANDOM % 20000))

# munge: own key, socket, pid and log
dd if=/dev/urandom of="$tmp/munge.key" bs=1024 count=1 status=none
chmod 600 "$tmp/munge.key"
munged -F --force --socket="$tmp/munge.sock" --key-file="$tmp/munge.key" --pid-file="$tmp/munged.pid" \
  --log-file="$tmp/munged.log" --seed-file="$tmp/munged.seed" > /dev/null 2>&1 &
pids+=($!)
for _ in $(seq 1 50); do [ -S "$tmp/munge.sock" ] && break; sleep 0.1; done
check "munged started on its own socket" test -S "$tmp/munge.sock"

# slurm: the node as slurmd sees it (CPUs, memory), one partition
node=$(slurmd -C | head -1 | sed 's/^NodeName=[^ ]*//')
mkdir -p "$tmp/state" "$tmp/spool"
cat > "$tmp/slurm.conf" <<CONF
ClusterName=segflux-test
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge.sock
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmdTimeout=60
NodeName=$host NodeAddr=127.0.0.1$node State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$tmp/slurm.conf
slurmctld -D -i -f "$SLURM_CONF" > "$tmp/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" > "$tmp/slurmd.out" 2>&1 &
pids+=($!)
up=0
for _ in $(seq 1 60); do
  if sinfo -h -o '%T' 2> /dev/null | grep -Eq '^(idle|mixed)'; then up=1; break; fi
  sleep 1
done
check "one-node cluster up (slurmctld, slurmd; node idle)" test $up -eq 1
if [ $up -ne 1 ]; then
  tail -20 "$tmp/slurmctld.log" "$tmp/slurmd.log" "$tmp/slurmctld.out" "$tmp/slurmd.out" 2> /dev/null
  echo "$pass passed, $((fail)) failed"
  exit 1
fi

# the sweep: three tiny heaps (as tests/sweep), two at a time, one thread each
sf_tiny_sweep_base "$tmp/base.ini"
cat > "$tmp/sw.ini" <<CFG
[sweep]
name = slurmtest
base = base.ini
out = $tmp/out
R = 1.5, 2.2, 2.6
c_inlet = 0.5
jobs = 2
threads = 1
slurm_time = 00:30:00
CFG
out=$tmp/out
(cd "$tmp" && "$bin" sweep "$tmp/sw.ini" --slurm > "$tmp/slurm.log" 2>&1)
check "--slurm writes array.sh, collect.sh, submit.sh" test -x "$out/slurm/array.sh" -a -x "$out/slurm/collect.sh" -a -x "$out/slurm/submit.sh"
# the third case will fail: a corrupt checkpoint is resumed and refused
mkdir -p "$out/cases/R2.6_cin0.5"
echo "not a checkpoint" > "$out/cases/R2.6_cin0.5/checkpoint.sfck"

wait_queue() { # wait until no job is left, at most $1 s
  local t0
  t0=$(date +%s)
  while [ $(($(date +%s) - t0)) -lt "$1" ]; do
    [ -z "$(squeue -h -o %i 2> /dev/null)" ] && return 0
    sleep 2
  done
  return 1
}
(cd "$tmp" && "$out/slurm/submit.sh" > "$tmp/submit1.log" 2>&1)
check "submit.sh submits the array and collect" grep -Eq 'submitted array job [0-9]+ \(3 cases\) and collect job [0-9]+' "$tmp/submit1.log"
cat "$tmp/submit1.log"
wait_queue 600
check "first submission finished within 10 minutes" test $? -eq 0
echo "  first submission done after $(($(date +%s) - t_start)) s"
check "two cases done in sweep_status.csv" bash -c "[ \$(grep -c ',done,' '$out/sweep_status.csv') -eq 2 ]"
check "the failing case is failed in sweep_status.csv (collect records the tasks' states)" \
  grep -q ',R2.6_cin0.5,.*,failed,' "$out/sweep_status.csv"
check "finished cases have their CG tables" test -s "$out/cases/R1.5_cin0.5/cg/cg.csv" -a -s "$out/cases/R2.2_cin0.5/cg/cg.csv"
check "collect ran after the failed task (afterany) and aggregated two ratios" \
  bash -c "[ \$(grep -vc '^#' '$out/collect/aggregate/aggregate.csv') -eq 3 ]"
check "collect reported the failed case" grep -q 'left out (not done): R2.6_cin0.5' "$out/slurm/collect.log"
check "the failed task's log names the failure" bash -c "grep -qi 'checkpoint' '$out'/slurm/task-2.log"

# repair and resubmit: the finished cases return at once, the failed one runs
rm -f "$out/cases/R2.6_cin0.5/checkpoint.sfck"
(cd "$tmp" && "$out/slurm/submit.sh" > "$tmp/submit2.log" 2>&1)
wait_queue 600
check "resubmission finished within 10 minutes" test $? -eq 0
check "all three cases done in sweep_status.csv" bash -c "[ \$(grep -c ',done,' '$out/sweep_status.csv') -eq 3 ]"
check "collect aggregated three ratios" bash -c "[ \$(grep -vc '^#' '$out/collect/aggregate/aggregate.csv') -eq 4 ]"
check "Savage-Lun fit over the sweep" test -s "$out/collect/sl_fit/sl_fit.json"
started=("${pids[@]}")
stop_daemons
alive=0
for p in "${started[@]}"; do kill -0 "$p" 2> /dev/null && alive=$((alive + 1)); done
check "every daemon started here (${#started[@]}) is stopped, by PID" test $alive -eq 0
echo "  slurm test: $(($(date +%s) - t_start)) s in all"
[ $fail -eq 0 ] || { echo "--- logs"; tail -n 15 "$tmp/slurmctld.log" "$tmp/slurmd.log"; cat "$out/sweep_status.csv"; }
sf_summary
