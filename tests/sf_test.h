/* Minimal test harness for segflux tests (GSL style): every check prints one line,
 *   PASS: name
 *   FAIL: name (details)
 * and main ends with `return sf_test_summary();`, which prints "N passed, M failed" and
 * returns non-zero when any check failed. Header-only; each test program includes it once. */
#ifndef SF_TEST_H
#define SF_TEST_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SF_TEST_FN static __attribute__((unused))

SF_TEST_FN int sf_test_npass = 0;
SF_TEST_FN int sf_test_nfail = 0;

/* Record one check: ok != 0 passes. name and the optional details are printf formats
 * joined with "|": sf_test(ok, "name", "details %g", x). */
SF_TEST_FN void sf_test(int ok, const char *name, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
SF_TEST_FN void sf_test(int ok, const char *name, const char *fmt, ...) {
  if (ok) {
    sf_test_npass++;
    printf("PASS: %s\n", name);
  } else {
    sf_test_nfail++;
    printf("FAIL: %s (", name);
    va_list ap;
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    printf(")\n");
  }
  fflush(stdout);
}

/* |got - want| <= tol (absolute). */
SF_TEST_FN void sf_test_abs(double got, double want, double tol, const char *name) {
  const int ok = isfinite(got) && fabs(got - want) <= tol;
  sf_test(ok, name, "got %.17g, expected %.17g, |diff| %.3g > tol %.3g", got, want, fabs(got - want), tol);
}

/* |got - want| <= tol |want| (relative). */
SF_TEST_FN void sf_test_rel(double got, double want, double tol, const char *name) {
  const double rel = want != 0.0 ? fabs(got - want) / fabs(want) : fabs(got);
  const int ok = isfinite(got) && rel <= tol;
  sf_test(ok, name, "got %.17g, expected %.17g, relative error %.3g > tol %.3g", got, want, rel, tol);
}

/* haystack contains needle. */
SF_TEST_FN void sf_test_str(const char *haystack, const char *needle, const char *name) {
  const int ok = haystack && needle && strstr(haystack, needle) != NULL;
  sf_test(ok, name, "'%s' does not contain '%s'", haystack ? haystack : "(null)", needle ? needle : "(null)");
}

/* Informational line (not a check). */
SF_TEST_FN void sf_test_note(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
SF_TEST_FN void sf_test_note(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  printf("  ");
  vprintf(fmt, ap);
  va_end(ap);
  printf("\n");
  fflush(stdout);
}

/* Abort the program on a failed precondition (set-up errors that make later checks
 * meaningless): counts as a failure. */
#define SF_TEST_REQUIRE(cond, ...)                    \
  do {                                                \
    if (!(cond)) {                                    \
      sf_test(0, "require " #cond, __VA_ARGS__);      \
      printf("%d passed, %d failed\n", sf_test_npass, sf_test_nfail); \
      exit(1);                                        \
    }                                                 \
  } while (0)

/* Write TEXT to DIR/NAME (a set-up failure aborts the test); the path, in a static buffer that
 * the next call reuses. */
SF_TEST_FN const char *sf_test_write_file(const char *dir, const char *name, const char *text) {
  static char path[1024];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "w");
  SF_TEST_REQUIRE(f != NULL, "cannot write %s", path);
  fputs(text, f);
  fclose(f);
  return path;
}

/* The contact-law precision a physics test runs with: "--precision mixed" on its command line
 * (cmake/tests.cmake registers a _mixed variant of the tests listed there), else double.
 * Returned as the value of sf_sim's precision field (0 double, 1 mixed). */
SF_TEST_FN int sf_test_precision = 0;
SF_TEST_FN void sf_test_args(int argc, char **argv) {
  for (int k = 1; k < argc; k++) {
    if (strcmp(argv[k], "--precision") == 0 && k + 1 < argc && strcmp(argv[k + 1], "mixed") == 0) {
      sf_test_precision = 1;
      k++;
    } else if (strcmp(argv[k], "--precision") == 0 && k + 1 < argc && strcmp(argv[k + 1], "double") == 0) {
      sf_test_precision = 0;
      k++;
    } else {
      fprintf(stderr, "usage: %s [--precision double|mixed]\n", argv[0]);
      exit(2);
    }
  }
  printf("contact law precision: %s\n", sf_test_precision ? "mixed" : "double");
}

SF_TEST_FN int sf_test_summary(void) {
  printf("%d passed, %d failed\n", sf_test_npass, sf_test_nfail);
  fflush(stdout);
  return sf_test_nfail > 0 ? 1 : 0;
}

#endif
