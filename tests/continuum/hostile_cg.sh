#!/usr/bin/env bash
# Hostile CG tables (issue 13 item 9): `segflux continuum --from` reads CG tables through the
# analysis' reader (src/analysis/an_table.c), the one reader of the segflux-cg 1 format, so each
# table of tests/continuum/hostile-cg/ is refused by `segflux continuum --from` with the message
# listed in expected.txt (file and line), and by `segflux fit` with the same message where the
# requirement is the format's ("both"); good.csv is accepted by both. Usage: hostile_cg.sh BIN SRC
. "$(dirname "$0")/../lib.sh"
sf_init "$@"
dir=$src/tests/continuum/hostile-cg
sf_scratch segflux-continuum-hostile-cg
ini=$src/examples/continuum/heap_size.ini
"$bin" continuum "$ini" --out "$tmp/good" --from "$dir/good.csv" --no-plot --quiet > "$tmp/log" 2>&1
check "good.csv accepted by continuum --from" test $? -eq 0
"$bin" fit "$dir/good.csv" --out "$tmp/goodfit" --no-plot --quiet > "$tmp/logf" 2>&1
check "good.csv accepted by fit" test $? -eq 0
while IFS=$'\t' read -r name who msg; do
  case $name in '#'* | '') continue ;; esac
  "$bin" continuum "$ini" --out "$tmp/o" --from "$dir/$name" --no-plot --quiet > "$tmp/c.log" 2>&1
  rc=$?
  check "$name: continuum --from refuses it (exit $rc) with '$msg'" \
    bash -c "[ $rc -ne 0 ] && grep -qF -- \"\$1\" '$tmp/c.log' && grep -qF '$name' '$tmp/c.log'" _ "$msg"
  if [ "$who" = both ]; then
    "$bin" fit "$dir/$name" --out "$tmp/f" --no-plot --quiet > "$tmp/f.log" 2>&1
    rc=$?
    check "$name: fit refuses it (exit $rc) with the same message" \
      bash -c "[ $rc -ne 0 ] && grep -qF -- \"\$1\" '$tmp/f.log'" _ "$msg"
  fi
done < "$dir/expected.txt"
# the hostile table as a --dem profile is refused too
"$bin" continuum "$ini" --out "$tmp/d" --dem "$dir/flowing-2.csv" --no-plot --quiet > "$tmp/d.log" 2>&1
check "a hostile CG table given as --dem is refused" test $? -ne 0
sf_summary
