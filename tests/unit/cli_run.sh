# End-to-end checks of `segflux run` (run as: bash cli_run.sh SEGFLUX_BIN SOURCE_DIR):
# a configuration error reaches the user as "segflux run: error: FILE:LINE: [section] key: ..."
# with exit status 1, and a tiny valid run exits 0 and writes its thermo log and dumps.
# Prints one PASS/FAIL line per check and "N passed, M failed".
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-unit-cli-run
cd "$tmp" || exit 1

cat > good.ini <<'EOF'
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
steps = 100
threads = 1
[output]
dir = out
dump = dump.*.lammpstrj
dump_every = 50
thermo_every = 50
EOF

# 1. a configuration error: e out of range on line 7
sed 's/^e = 0.5$/e = 1.5/' good.ini > bad.ini
err=$("$bin" run bad.ini --quiet 2>&1 >/dev/null)
st=$?
check_status "bad e: exit status 1" $([ $st -eq 1 ]; echo $?) "status $st"
want="segflux run: error: bad.ini:7: [contact] e: expected a number in (0, 1], got 1.5"
case "$err" in *"$want"*) r=0 ;; *) r=1 ;; esac
check_status "bad e: message names file, line, section and key" $r "got '$err', expected '$want'"

# 2. a set-up refusal: dt above tc/10
sed 's/^steps = 100$/steps = 100\ndt = 5e-4/' good.ini > dt.ini
err=$("$bin" run dt.ini --quiet 2>&1 >/dev/null)
st=$?
check_status "dt > tc/10: refused with status 1" $([ $st -eq 1 ]; echo $?) "status $st"
case "$err" in *"dt.ini:23: [run] dt: expected at most tc/10"*) r=0 ;; *) r=1 ;; esac
check_status "dt > tc/10: message located at [run] dt" $r "got '$err'"

# 3. usage errors exit 2
"$bin" run >/dev/null 2>&1
st=$?
check_status "run without CONFIG: exit status 2" $([ $st -eq 2 ]; echo $?) "status $st"
"$bin" run good.ini --no-such-option >/dev/null 2>&1
st=$?
check_status "unknown option: exit status 2" $([ $st -eq 2 ]; echo $?) "status $st"

# 4. a valid run
out=$("$bin" run good.ini --quiet 2>&1)
st=$?
check_status "valid run: exit status 0" $([ $st -eq 0 ]; echo $?) "status $st: $out"
[ -s out/thermo.csv ] && head -1 out/thermo.csv | grep -q '^step,'
check_status "valid run: thermo.csv written with a header" $? "$(ls out 2>&1)"
for s in 0 50 100; do
  f=out/dump.$s.lammpstrj
  [ -s "$f" ] && [ "$(sed -n 1p "$f")" = "ITEM: TIME" ] && [ "$(sed -n 4p "$f")" = "$s" ] &&
    [ "$(sed -n 6p "$f")" = "32" ] && [ "$(sed -n 7p "$f")" = "ITEM: BOX BOUNDS pp pp ff" ]
  check_status "valid run: dump at step $s (32 atoms, pp pp ff)" $? "$(head -7 "$f" 2>&1 | tr '\n' '|')"
done
[ -d out ] && ! ls out | grep -q '\.tmp\.'
check_status "valid run: no temporary files left" $? "$(ls out 2>&1)"

sf_summary
