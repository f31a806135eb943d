/* Replays every input of the fuzz corpus (fuzz/corpus: the seeds and the inputs that once
 * crashed the dump reader or the coarse-graining behind it) through the same harness as the
 * libFuzzer target, under the normal build (and the sanitizer build of scripts/test). A
 * crash or sanitizer report fails the test; errors from the inputs are expected. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdio.h>

#include "../../fuzz/dumpread_harness.h"
#include "sf_test.h"

int main(void) {
  const char *src = getenv("SEGFLUX_SOURCE_DIR");
  SF_TEST_REQUIRE(src != NULL, "SEGFLUX_SOURCE_DIR is not set");
  char dir[4096];
  snprintf(dir, sizeof dir, "%s/fuzz/corpus", src);
  DIR *d = opendir(dir);
  SF_TEST_REQUIRE(d != NULL, "cannot open %s", dir);
  int n = 0, frames = 0;
  struct dirent *e;
  while ((e = readdir(d))) {
    if (e->d_name[0] == '.') continue;
    char path[8192];
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    FILE *fp = fopen(path, "rb");
    if (!fp) continue;
    fseek(fp, 0, SEEK_END);
    const long len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    uint8_t *buf = malloc(len > 0 ? (size_t)len : 1);
    const size_t got = len > 0 ? fread(buf, 1, (size_t)len, fp) : 0;
    fclose(fp);
    frames += sf_fuzz_dumpread_one(buf, got);
    free(buf);
    n++;
  }
  closedir(d);
  sf_test(n >= 10, "fuzz corpus replayed without a crash", "only %d inputs in %s", n, dir);
  sf_test_note("%d inputs, %d frames read", n, frames);
  return sf_test_summary();
}
