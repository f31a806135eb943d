# The command line of every subcommand (issue 11 item 4, issue 13 item 13; run as: bash
# cli_options.sh SEGFLUX_BIN SOURCE_DIR):
#   - numbers are parsed with checked conversions and ranges: "--steps abc", "--steps 1e3",
#     "--threads -1", "abc", "99999999999" and the like are refused with exit status 2 and one
#     "segflux CMD: error:" line naming the option (they used to run 0 or 1 steps, or wrap);
#   - usage and parser agree: every option the --help text of a command lists is accepted by
#     its parser (given a value of the right kind it is not an "unknown option"), and an
#     unknown option is refused with status 2;
#   - an option without its value is refused, naming the option.
# Prints one PASS/FAIL line per check and "N passed, M failed".
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
sf_scratch segflux-reliability-cli-options
cd "$tmp" || exit 1
printf '[domain]\nlo = 0 0 0\n' > x.ini

# refused CMD OPTION VALUE [ARGS...]: exit 2, an error line naming the option and the value
refused() {
  local cmd=$1 opt=$2 val=$3
  shift 3
  local err st
  err=$("$bin" "$cmd" "$@" "$opt" "$val" 2>&1 >/dev/null)
  st=$?
  [ $st -eq 2 ] && case "$err" in "segflux $cmd: error: $opt expects "*"got '$val'"*) true ;; *) false ;; esac
  check_status "$cmd $opt '$val': refused with status 2, naming the option" $? "status $st: $err"
}
for v in abc 1e3 -1 1.5 '' ' 5' 99999999999999999999; do refused run --steps "$v" x.ini; done
for v in abc -1 0 99999999999 1.5 4097; do refused run --threads "$v" x.ini; done
for v in abc 0 -2 99999999999; do refused demo --threads "$v"; done
for v in abc -1 1.5 99999999999; do refused demo --realisation "$v"; done
for v in abc 0 99999999999; do refused cg --threads "$v" d.dump --out o; done
for v in abc 0 1e3; do refused cg --every "$v" d.dump --out o; done
for v in abc nan inf 1e999; do refused cg --bin-dx "$v" d.dump --out o; done
for v in abc 0 -1; do refused sweep --jobs "$v" x.ini; done
for v in abc 0 99999999999; do refused sweep --threads "$v" x.ini; done
for v in abc -1; do refused sweep --case "$v" x.ini; done
for v in abc 1 1e9; do refused continuum --nx "$v" x.ini --out o; done
for v in abc 1 9; do refused continuum --levels "$v" x.ini --out o; done
for v in abc 2 1e6; do refused sl --nc "$v" --out o; done
for v in abc -1 inf; do refused fit --gammadot-min "$v" a.csv --out o; done
for v in 0 0.6 abc; do refused fit --bin-width "$v" a.csv --out o; done
for v in heavy ''; do refused fit --weights "$v" a.csv --out o; done
refused demo --scale huge
refused continuum --model magic x.ini --out o
refused continuum --dem 0.3=f.csv x.ini --out o --compare

# an option whose value is missing
for c in run demo cg fit sl continuum sweep; do
  case $c in fit | sl | continuum) opt=--out ;; *) opt=--threads ;; esac
  err=$("$bin" $c $opt 2>&1 >/dev/null)
  st=$?
  [ $st -eq 2 ] && case "$err" in *"segflux $c: error: $opt needs a value"*) true ;; *) false ;; esac
  check_status "$c $opt without its value: status 2, naming it" $? "status $st: $err"
  err=$("$bin" $c --no-such-option 2>&1 >/dev/null)
  st=$?
  [ $st -eq 2 ] && case "$err" in *"segflux $c: error: unknown option '--no-such-option'"*) true ;; *) false ;; esac
  check_status "$c --no-such-option: status 2, unknown option" $? "status $st: $err"
done

# usage and parser agree: each option in the help is known to the parser. A value of the right
# kind follows it ("1", or the first alternative of a|b), so that the only possible complaint
# about the option itself would be "unknown option".
for c in run demo cg fit sl continuum sweep; do
  help=$("$bin" $c --help)
  st=$?
  check_status "$c --help: exit status 0" $([ $st -eq 0 ]; echo $?) "status $st"
  # the option lines and the synopsis (prose may name other commands' options)
  opts=$(printf '%s\n' "$help" | grep -E '^(  --|usage: |       segflux )' | grep -oE -- '--[a-zA-Z][a-zA-Z0-9-]*' |
    sort -u | grep -v -- '^--help$')
  [ -n "$opts" ]
  check_status "$c --help lists options" $? "$help"
  for o in $opts; do
    err=$("$bin" $c "$o" 1 1 2>&1 >/dev/null)
    case "$err" in *"unknown option '$o'"*) r=1 ;; *) r=0 ;; esac
    check_status "$c: $o of the usage is known to the parser" $r "$err"
  done
done
# and the other way: the help of run lists exactly the options run accepts
for o in --resume --threads --steps --quiet; do
  "$bin" run --help | grep -q -- "$o"
  check_status "run --help lists $o" $? "$("$bin" run --help)"
done

sf_summary
