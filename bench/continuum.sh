#!/usr/bin/env bash
# Benchmark of the continuum model (issue 6): a 200 x 50 steady solution of the paper's heap
# must take well under a second on one core. Runs `segflux continuum` on
# examples/continuum/heap_size.ini, pinned to one core with one OpenMP thread, for several
# scheme and model choices, REPEAT times each, and prints the median solver time (from
# summary.json, the steady solve alone) and the median wall time of the whole command
# (configuration, solve and every output except the PNGs, i.e. with --no-plot).
#
# usage: bench/continuum.sh [SEGFLUX_BINARY] [REPEAT]
#        (default binary: build/segflux, then build-cont/segflux; REPEAT 5)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${1:-}"
if [[ -z "$bin" ]]; then
  for b in "$here/build/segflux" "$here/build-cont/segflux"; do
    [[ -x "$b" ]] && { bin="$b"; break; }
  done
fi
[[ -x "${bin:-}" ]] || { echo "continuum.sh: no segflux binary (give its path as the first argument)" >&2; exit 2; }
repeat="${2:-5}"
cfg="$here/examples/continuum/heap_size.ini"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
pin=()
command -v taskset > /dev/null 2>&1 && pin=(taskset -c 0)
export OMP_NUM_THREADS=1

median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : 0.5 * (a[NR / 2] + a[NR / 2 + 1])}'; }

# label | sed script applied to a copy of the example
cases=(
  "tvd/vanleer, hybrid, linear|"
  "tvd/vanalbada, hybrid, linear|s/^limiter = vanleer/limiter = vanalbada/"
  "upwind, hybrid, linear|s/^scheme = tvd/scheme = upwind/; /^limiter/d"
  "tvd/vanleer, upwind z, linear|s/^zscheme = hybrid/zscheme = upwind/"
  "tvd/vanleer, hybrid, quadratic|s/^model = linear/model = quadratic/"
)

echo "segflux continuum benchmark: 200 x 50 steady, one core ($(uname -m), $(nproc) cores visible)"
echo "binary: $bin"
printf '%-34s %12s %12s %8s %10s %12s\n' "case" "solve_s" "command_s" "sweeps" "newton" "mass_err"
for c in "${cases[@]}"; do
  label="${c%%|*}"
  extra="${c#*|}"
  conf="$tmp/case.ini"
  sed -e "$extra" "$cfg" > "$conf"
  solve=() wall=()
  for ((r = 0; r < repeat; r++)); do
    t0=$(date +%s.%N)
    "${pin[@]}" "$bin" continuum "$conf" --out "$tmp/out" --nx 200 --nz 50 --no-plot --quiet
    t1=$(date +%s.%N)
    wall+=("$(echo "$t1 - $t0" | bc -l)")
    solve+=("$(sed -n 's/.*"solve_seconds": \([0-9.e+-]*\).*/\1/p' "$tmp/out/summary.json")")
  done
  sw=$(sed -n 's/.*"sweeps": \([0-9]*\).*/\1/p' "$tmp/out/summary.json")
  nw=$(sed -n 's/.*"newton_iterations": \([0-9]*\).*/\1/p' "$tmp/out/summary.json")
  me=$(sed -n 's/.*"mass_rel_err": \([0-9.e+-]*\).*/\1/p' "$tmp/out/summary.json")
  printf '%-34s %12.4f %12.4f %8s %10s %12s\n' "$label" "$(printf '%s\n' "${solve[@]}" | median)" \
    "$(printf '%s\n' "${wall[@]}" | median)" "$sw" "$nw" "$me"
done
