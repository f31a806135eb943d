# `segflux sweep --slurm` from a directory whose name holds a quote, $(...), spaces and a
# newline (issue 13 item 2): the scripts must be valid bash, and running them must cd into
# that very directory and hand segflux its own path and the sweep file's as single arguments,
# executing nothing of the name (the old scripts pasted paths into '...' unescaped, so the
# quote ended the word and $(touch INJECTED) ran). A line break in an #SBATCH value is refused.
# Usage: slurm_quote.sh SEGFLUX_BIN SOURCE_DIR
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-reliability-slurm-quote
w="$tmp/it's \$(touch INJECTED) a \`touch INJECTED2\` dir
second line"
mkdir -p "$w" || exit 1
cp "$bin" "$w/segflux"
cat > "$w/base.ini" <<'CFG'
[heap]
mode = size
d_s = 2 mm
d_l = 4.4 mm
W = 20 dl
T = 3 dl
q = 20 cm2/s
c_inlet = 0.5
t_end = 1.0
CFG
printf '[sweep]\nname = q\nbase = base.ini\nout = out\nR = 1.5, 2.2\nc_inlet = 0.5\n' > "$w/sw.ini"
(cd "$w" && ./segflux sweep sw.ini --slurm) > "$tmp/slurm.log" 2>&1
st=$?
check_status "--slurm succeeds in the odd directory" $([ $st -eq 0 ]; echo $?) "status $st: $(cat "$tmp/slurm.log")"
for s in array collect submit; do
  bash -n "$w/out/slurm/$s.sh" 2> "$tmp/n.err"
  check_status "$s.sh is valid bash" $? "$(cat "$tmp/n.err")"
done
for s in array collect; do
  # run the script with exec replaced by a printer of its arguments, after printing the cwd
  sed 's/^exec /pwd; printf "<%s>\\n" /' "$w/out/slurm/$s.sh" > "$tmp/$s-dry.sh"
  got=$(cd "$tmp" && SLURM_ARRAY_TASK_ID=1 bash "$tmp/$s-dry.sh" 2>&1)
  case "$s" in
    array) want="$w
<$w/segflux>
<sweep>
<$w/sw.ini>
<--case>
<1>
<--threads>
<1>" ;;
    collect) want="$w
<$w/segflux>
<sweep>
<collect>
<$w/sw.ini>
<--quiet>" ;;
  esac
  check_status "$s.sh: cd and exec get the paths as single words" $([ "$got" = "$want" ]; echo $?) "got:
$got
expected:
$want"
done
found=$(find "$tmp" -name 'INJECTED*')
check_status "nothing of the directory name was executed" $([ -z "$found" ]; echo $?) "found $found"
printf '[sweep]\nname = q\nbase = base.ini\nout = out\nR = 1.5\nc_inlet = 0.5\nslurm_partition = "a\n#SBATCH --uid=0"\n' > "$w/nl.ini"
err=$(cd "$w" && ./segflux sweep nl.ini --slurm 2>&1 >/dev/null)
st=$?
if [ $st -eq 0 ]; then
  grep -q '^#SBATCH --uid' "$w/out/slurm/array.sh"
  check_status "a line break in an #SBATCH value adds no #SBATCH line" $([ $? -ne 0 ]; echo $?) "$(cat "$w/out/slurm/array.sh")"
else
  case "$err" in *"cannot go into an #SBATCH line"*) r=0 ;; *) r=1 ;; esac
  check_status "a line break in an #SBATCH value is refused" $r "status $st: $err"
fi
sf_summary
