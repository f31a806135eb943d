/* libFuzzer target for the dump reader (src/io/dumpread.c) and the coarse-graining it feeds
 * (src/cg). Built and run by fuzz/run.sh (clang -fsanitize=fuzzer,address,undefined); the
 * seed corpus is fuzz/corpus, the dictionary fuzz/dump.dict. Inputs that once failed are
 * kept in fuzz/corpus too and replayed by the ctest cg_fuzz_corpus under the normal build. */
#include "dumpread_harness.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  (void)sf_fuzz_dumpread_one(data, size);
  return 0;
}
