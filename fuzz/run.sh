#!/usr/bin/env bash
# Bounded fuzzing of the dump reader and the coarse-graining it feeds (not a CI test).
#   fuzz/run.sh [SECONDS] [--merge]
# Builds fuzz/fuzz_dumpread.c with clang -fsanitize=fuzzer,address,undefined into
# build-fuzz/, then runs it for SECONDS (default 60) on FUZZ_JOBS workers (default 2) from
# the seed corpus fuzz/corpus with the dictionary fuzz/dump.dict. New interesting inputs go
# to build-fuzz/corpus (not into the repository); with --merge the minimal set of them that adds
# coverage is merged into fuzz/corpus afterwards. A crash stops the run and leaves the input
# in build-fuzz/crash-*: fix the bug, then add the input to fuzz/corpus so that the ctest
# cg_fuzz_corpus replays it from then on. Needs clang with libFuzzer (Debian: apt-get install
# clang). Exits non-zero when the fuzzer found a problem.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
jobs=${FUZZ_JOBS:-2}
merge=0
for a in "$@"; do [ "$a" = "--merge" ] && merge=1; done
command -v clang >/dev/null || { echo "fuzz/run.sh: clang not found (apt-get install clang)"; exit 2; }
out=build-fuzz
mkdir -p "$out/corpus"
clang -std=c17 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -DSF_HAVE_OPENMP=0 \
      -Wno-unknown-pragmas -Iinclude -Isrc \
      fuzz/fuzz_dumpread.c src/io/dumpread.c src/cg/*.c src/core/status.c src/core/util.c \
      -lz -lm -o "$out/fuzz_dumpread"
echo "fuzz/run.sh: fuzzing for ${secs} s ($(ls fuzz/corpus | wc -l) seed inputs)"
rm -f "$out"/fuzz-*.log
set +e
# run inside $out: libFuzzer writes its per-job logs (fuzz-N.log) to the working directory
(cd "$out" && ./fuzz_dumpread corpus ../fuzz/corpus -dict=../fuzz/dump.dict -max_total_time="$secs" -max_len=8192 \
    -rss_limit_mb=2048 -timeout=10 -jobs="$jobs" -workers="$jobs" -artifact_prefix=./ -print_final_stats=1 \
    > fuzz.log 2>&1)
st=$?
set -e
grep -h -E "stat::|Done|ERROR|SUMMARY" "$out"/fuzz.log "$out"/fuzz-*.log 2>/dev/null | sort | uniq -c | sort -rn | head -20 || true
if ls "$out"/crash-* "$out"/leak-* "$out"/timeout-* "$out"/oom-* >/dev/null 2>&1; then
  echo "fuzz/run.sh: FAILED, inputs left in $out/ (crash-*, leak-*, timeout-*, oom-*)"
  exit 1
fi
if [ "$merge" = 1 ]; then
  (cd "$out" && ./fuzz_dumpread -merge=1 ../fuzz/corpus corpus -max_len=8192 > merge.log 2>&1)
  echo "fuzz/run.sh: merged; fuzz/corpus has $(ls fuzz/corpus | wc -l) inputs"
fi
echo "fuzz/run.sh: no crash in ${secs} s (status $st); corpus of this run: $(ls "$out/corpus" | wc -l) inputs"
