/* The scale-study table reader and its extrapolation in 1/W (src/analysis/an_scale.c), against
 * values computed here independently:
 *   - rows on an exact line v = a + b/W: the value at W_ref is a + b/W_ref, the offset at W is
 *     b (1/W - 1/W_ref), both to round-off; the standard error of the offset is
 *     |1/W - 1/W_ref| se / sqrt(sum (x - mean x)^2) for equal errors se (chi^2 = 0, so no scaling);
 *   - scattered rows: a, b and var b from the normal equations written out here, var b scaled by
 *     chi^2/dof (> 1 here);
 *   - incomplete trios (cases < 3) and the "200 (extrapolated)" row are left out; with two complete
 *     heap lengths there is no extrapolation (ok = 0) but the value at W is still given;
 *   - malformed tables are refused with the file and the line. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "segflux/analysis.h"
#include "sf_test.h"

static char tmpdir[256];

static const char *write_file(const char *name, const char *text) {
  return sf_test_write_file(tmpdir, name, text);
}

static const char *HEAD = "W_dl,cases,c_inlets,S_prime,S_prime_se,A_l,A_l_se,B_l,B_l_se,cs_peak,cs_peak_se\n";

/* A table whose A_l lies on 0.3 + 8/W with se 0.01 at W = 25, 40, 50 (the other quantities
 * constant), an incomplete W = 75 row far off the line and the extrapolated row. */
static void exact_line(void) {
  char text[2048];
  size_t n = (size_t)snprintf(text, sizeof text, "%s", HEAD);
  const double Ws[3] = {25, 40, 50};
  for (int k = 0; k < 3; k++)
    n += (size_t)snprintf(text + n, sizeof text - n, "%g,3,0.2 0.5 0.8,0.3,0.01,%.17g,0.01,-0.5,0.02,0.35,nan\n", Ws[k],
                          0.3 + 8.0 / Ws[k]);
  n += (size_t)snprintf(text + n, sizeof text - n, "75,2,0.2 0.5,0.3,0.01,9.0,0.01,-0.5,0.02,0.35,0.01\n");
  snprintf(text + n, sizeof text - n, "200 (extrapolated),,,nan,nan,nan,nan,nan,nan,nan,nan\n");
  sf_analysis_scale t;
  SF_TEST_REQUIRE(sf_analysis_scale_read(write_file("exact.csv", text), &t) == SF_OK, "%s", sf_error_message());
  sf_test(t.n == 4, "four numeric rows read (the extrapolated row skipped)", "n = %d", t.n);
  sf_analysis_scale_est e;
  SF_TEST_REQUIRE(sf_analysis_scale_offset(&t, SF_SCALE_A_L, 40, 200, &e) == SF_OK, "%s", sf_error_message());
  sf_test(e.ok && e.nW == 3, "extrapolated over the three complete heap lengths", "ok %d nW %d", e.ok, e.nW);
  sf_test_abs(e.at_W, 0.3 + 8.0 / 40, 1e-15, "value at W = 40 is the table's");
  sf_test_abs(e.at_ref, 0.3 + 8.0 / 200, 1e-12, "value at W = 200 on the exact line");
  sf_test_abs(e.offset, 8.0 * (1.0 / 40 - 1.0 / 200), 1e-12, "offset at W = 40 is b (1/W - 1/200)");
  const double xm = (1.0 / 25 + 1.0 / 40 + 1.0 / 50) / 3;
  const double sxx = pow(1.0 / 25 - xm, 2) + pow(1.0 / 40 - xm, 2) + pow(1.0 / 50 - xm, 2);
  sf_test_rel(e.offset_se, (1.0 / 40 - 1.0 / 200) * 0.01 / sqrt(sxx), 1e-9, "offset se = |dx| se / sqrt(Sxx)");
  SF_TEST_REQUIRE(sf_analysis_scale_offset(&t, SF_SCALE_A_L, 20, 200, &e) == SF_OK, "%s", sf_error_message());
  sf_test(e.row == -1 && isnan(e.at_W) && e.ok, "a heap length the study lacks: no row, still an offset", "row %d",
          e.row);
  SF_TEST_REQUIRE(sf_analysis_scale_offset(&t, SF_SCALE_CS_PEAK, 40, 200, &e) == SF_OK, "%s", sf_error_message());
  sf_test(e.ok && fabs(e.offset) < 1e-12 && fabs(e.at_ref - 0.35) < 1e-12,
          "quantity without errors: unit weights, zero offset for a constant", "offset %g at_ref %g", e.offset,
          e.at_ref);
}

/* Scattered points: the weighted normal equations written out here. */
static void scattered(void) {
  const double W[4] = {25, 40, 50, 75}, y[4] = {0.63, 0.68, 0.52, 0.47}, s[4] = {0.13, 0.05, 0.06, 0.04};
  char text[2048];
  size_t n = (size_t)snprintf(text, sizeof text, "%s", HEAD);
  for (int k = 0; k < 4; k++)
    n += (size_t)snprintf(text + n, sizeof text - n, "%g,3,x,%.17g,%.17g,0,0,0,0,0,0\n", W[k], y[k], s[k]);
  sf_analysis_scale t;
  SF_TEST_REQUIRE(sf_analysis_scale_read(write_file("scatter.csv", text), &t) == SF_OK, "%s", sf_error_message());
  double S = 0, Sx = 0, Sxx = 0, Sy = 0, Sxy = 0;
  for (int k = 0; k < 4; k++) {
    const double w = 1 / (s[k] * s[k]), x = 1 / W[k];
    S += w, Sx += w * x, Sxx += w * x * x, Sy += w * y[k], Sxy += w * x * y[k];
  }
  const double D = S * Sxx - Sx * Sx, b = (S * Sxy - Sx * Sy) / D, a = (Sy - b * Sx) / S;
  double chi2 = 0;
  for (int k = 0; k < 4; k++) chi2 += pow((y[k] - a - b / W[k]) / s[k], 2);
  const double f = fmax(1.0, chi2 / 2), varb = S / D * f;
  sf_analysis_scale_est e;
  SF_TEST_REQUIRE(sf_analysis_scale_offset(&t, SF_SCALE_S_PRIME, 40, 200, &e) == SF_OK, "%s", sf_error_message());
  sf_test(chi2 / 2 > 1, "the scattered set has chi^2/dof > 1 (the scaling is exercised)", "%g", chi2 / 2);
  sf_test_rel(e.at_ref, a + b / 200, 1e-10, "scattered: value at W = 200 from the normal equations");
  sf_test_rel(e.offset, b * (1.0 / 40 - 1.0 / 200), 1e-10, "scattered: offset at W = 40");
  sf_test_rel(e.offset_se, (1.0 / 40 - 1.0 / 200) * sqrt(varb), 1e-10, "scattered: offset se, scaled by chi^2/dof");
}

/* Two complete heap lengths: no extrapolation, the value at W still read. */
static void too_few(void) {
  char text[1024];
  snprintf(text, sizeof text,
           "%s25,3,x,0.33,0.03,0,0,0,0,0,0\n40,3,x,0.31,0.01,0,0,0,0,0,0\n50,1,x,0.2,0.01,0,0,0,0,0,0\n", HEAD);
  sf_analysis_scale t;
  SF_TEST_REQUIRE(sf_analysis_scale_read(write_file("two.csv", text), &t) == SF_OK, "%s", sf_error_message());
  sf_analysis_scale_est e;
  SF_TEST_REQUIRE(sf_analysis_scale_offset(&t, SF_SCALE_S_PRIME, 40, 200, &e) == SF_OK, "%s", sf_error_message());
  sf_test(!e.ok && e.nW == 2 && isnan(e.offset) && fabs(e.at_W - 0.31) < 1e-15,
          "two complete heap lengths: no extrapolation, the value at W given", "ok %d nW %d", e.ok, e.nW);
}

static void refused(const char *name, const char *text, const char *want) {
  sf_analysis_scale t;
  sf_error_clear();
  const sf_status st = sf_analysis_scale_read(write_file(name, text), &t);
  char label[160];
  snprintf(label, sizeof label, "%s refused with '%s'", name, want);
  sf_test(st == SF_EFORMAT, label, "status %d", (int)st);
  snprintf(label, sizeof label, "%s: the message names the file and line", name);
  sf_test_str(sf_error_message(), want, label);
}

int main(void) {
  snprintf(tmpdir, sizeof tmpdir, "/tmp/sf_scale_table_%d", (int)getpid());
  SF_TEST_REQUIRE(mkdir(tmpdir, 0700) == 0, "mkdir %s", tmpdir);
  exact_line();
  scattered();
  too_few();
  refused("nohead.csv", "W,cases\n25,3\n", "nohead.csv:1: header lacks the column 'W_dl' or 'cases'");
  refused("nocol.csv", "W_dl,cases,S_prime,S_prime_se\n25,3,0.3,0.01\n", "lacks the column 'A_l' or 'A_l_se'");
  char bad[512];
  snprintf(bad, sizeof bad, "%s25,3,x,0.3,0.01,0.6,zero,0,0,0,0\n", HEAD);
  refused("badnum.csv", bad, "badnum.csv:2: 'A_l' and 'A_l_se' must be numbers");
  snprintf(bad, sizeof bad, "%s25,2.5,x,0.3,0.01,0.6,0.1,0,0,0,0\n", HEAD);
  refused("badcases.csv", bad, "badcases.csv:2: 'cases' must be a non-negative integer");
  refused("empty.csv", "", "empty file");
  sf_analysis_scale t;
  /* the committed study's table, as the demo report reads it */
  const char *srcdir = getenv("SEGFLUX_SOURCE_DIR");
  if (srcdir) {
    char path[1024];
    snprintf(path, sizeof path, "%s/results/scale-R2.2/table.csv", srcdir);
    sf_error_clear();
    const sf_status st = sf_analysis_scale_read(path, &t);
    sf_test(st == SF_OK && t.n >= 2, "results/scale-R2.2/table.csv reads, with at least two heap lengths", "%s, n %d",
            st == SF_OK ? "ok" : sf_error_message(), t.n);
  }
  sf_test(sf_analysis_scale_read("/nonexistent/table.csv", &t) == SF_EIO, "a missing file is SF_EIO", "%s",
          sf_error_message());
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf %s", tmpdir);
  if (system(cmd) != 0) sf_test_note("could not remove %s", tmpdir);
  return sf_test_summary();
}
