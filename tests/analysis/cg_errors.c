/* Malformed inputs give clear errors: every error path of the CG CSV reader is provoked once and
 * its message checked for the file name, the line and the cause; the tolerated variants (extra
 * and reordered columns, CRLF line ends, NaN outside the flowing layer, NaN skipped on request)
 * are accepted; too few points, and broken fit.json files for the aggregate, are refused. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "segflux/analysis.h"
#include "sf_test.h"

static char tmpdir[256];

static const char *META = "# segflux-cg 1\n# mode = size\n# species1 = small\n# species2 = large\n# d1 = 0.002\n"
                          "# d2 = 0.0044\n# d_s = 0.002\n# R = 2.2\n# c_inlet = 0.5\n";
static const char *HEAD = "x,z,c1,c2,u1,u2,w1,w2,u,w,phi,gammadot,wp1,wp2,flowing,samples,n1,n2\n";

static const char *write_file(const char *name, const char *text) {
  return sf_test_write_file(tmpdir, name, text);
}

/* A row: c1, gammadot, wp1, wp2 as text (so NaN and garbage can be written), flowing. */
static void row(char *buf, size_t n, const char *c1, const char *gd, const char *wp1, const char *wp2, int flowing) {
  const double c = atof(c1);
  char c2[32];
  snprintf(c2, sizeof c2, "%.6g", 1 - c);
  size_t l = strlen(buf);
  snprintf(buf + l, n - l, "0.1,-0.01,%s,%s,0.2,0.2,0,0,0.2,0,0.6,%s,%s,%s,%d,100,10,10\n", c1, c2, gd, wp1, wp2,
           flowing);
}

/* n good flowing rows */
static void good_rows(char *buf, size_t n, int count) {
  for (int k = 0; k < count; k++) {
    char c1[32], wp1[32], wp2[32];
    const double c = 0.1 + 0.8 * k / (count > 1 ? count - 1 : 1);
    snprintf(c1, sizeof c1, "%.6g", c);
    const double v = 0.29 - 0.22 * c;
    snprintf(wp1, sizeof wp1, "%.6g", -(1 - c) * v * 0.002 * 5);
    snprintf(wp2, sizeof wp2, "%.6g", c * v * 0.002 * 5);
    row(buf, n, c1, "5", wp1, wp2, 1);
  }
}

static void expect(const char *name, const char *text, const sf_analysis_opts *o, sf_status want, const char *s1,
                   const char *s2, const char *what) {
  const char *path = write_file(name, text);
  sf_analysis_data *d = NULL;
  SF_TEST_REQUIRE(sf_analysis_data_create(&d) == SF_OK, "create");
  sf_error_clear();
  const sf_status st = sf_analysis_read_cg(d, path, o);
  char label[256];
  snprintf(label, sizeof label, "%s: status %s", what, sf_status_name(want));
  sf_test(st == want, label, "got %s: %s", sf_status_name(st), sf_error_message());
  if (want != SF_OK) {
    char msg[2048];
    snprintf(msg, sizeof msg, "%s", sf_error_message());
    sf_test_note("message: %s", msg);
    snprintf(label, sizeof label, "%s: message names the file", what);
    sf_test_str(msg, name, label);
    if (s1) {
      snprintf(label, sizeof label, "%s: message has '%s'", what, s1);
      sf_test_str(msg, s1, label);
    }
    if (s2) {
      snprintf(label, sizeof label, "%s: message has '%s'", what, s2);
      sf_test_str(msg, s2, label);
    }
    sf_test(d->n == 0 && d->nfiles == 0, "a failed file leaves no points behind", "n %zu files %d", d->n, d->nfiles);
  }
  sf_error_clear();
  sf_analysis_data_destroy(&d);
}

int main(void) {
  snprintf(tmpdir, sizeof tmpdir, "/tmp/segflux_an_err_XXXXXX");
  SF_TEST_REQUIRE(mkdtemp(tmpdir) != NULL, "mkdtemp");
  sf_analysis_opts o;
  sf_analysis_opts_default(&o);
  static char buf[1 << 16];

  /* missing and empty files */
  {
    sf_analysis_data *d = NULL;
    sf_analysis_data_create(&d);
    sf_error_clear();
    const sf_status st = sf_analysis_read_cg(d, "/nonexistent/cg.csv", &o);
    sf_test(st == SF_EIO, "missing file: SF_EIO", "%s", sf_status_name(st));
    sf_test_str(sf_error_message(), "/nonexistent/cg.csv", "missing file: message names it");
    sf_error_clear();
    sf_analysis_data_destroy(&d);
  }
  expect("empty.csv", "", &o, SF_EFORMAT, "empty file", NULL, "empty file");
  expect("blank.csv", "\n  \n\n", &o, SF_EFORMAT, "empty file", NULL, "blank file");
  expect("plain.csv", HEAD, &o, SF_EFORMAT, ":1:", "segflux-cg 1", "no metadata (plain CSV)");
  expect("v2.csv", "# segflux-cg 2\n", &o, SF_EFORMAT, ":1:", "version '2'", "unsupported version");

  /* metadata */
  snprintf(buf, sizeof buf, "# segflux-cg 1\n# d_s = 0.002\n# R = 2\n%s", HEAD);
  good_rows(buf, sizeof buf, 3);
  expect("nomode.csv", buf, &o, SF_EFORMAT, "mode", NULL, "missing mode");
  snprintf(buf, sizeof buf, "# segflux-cg 1\n# mode = size\n# R = 2\n%s", HEAD);
  good_rows(buf, sizeof buf, 3);
  expect("nods.csv", buf, &o, SF_EFORMAT, "d_s", NULL, "missing d_s");
  snprintf(buf, sizeof buf, "# segflux-cg 1\n# mode = size\n# d_s = 0.002\n%s", HEAD);
  good_rows(buf, sizeof buf, 3);
  expect("noR.csv", buf, &o, SF_EFORMAT, "R = d_l/d_s", NULL, "missing R");
  snprintf(buf, sizeof buf, "# segflux-cg 1\n# mode = size\n# d_s = abc\n%s", HEAD);
  expect("badmeta.csv", buf, &o, SF_EFORMAT, ":3:", "not a number", "non-numeric metadata");
  snprintf(buf, sizeof buf, "# segflux-cg 1\n# mode = density\n# species1 = small\n# d_s = 0.003\n# R_D = 2\n%s", HEAD);
  good_rows(buf, sizeof buf, 3);
  expect("species.csv", buf, &o, SF_EFORMAT, "species1 = heavy", NULL, "species inconsistent with mode");
  snprintf(buf, sizeof buf, "# segflux-cg 1\n# mode = sizes\n");
  expect("modeval.csv", buf, &o, SF_EFORMAT, ":2:", "'sizes'", "bad mode value");

  /* header */
  snprintf(buf, sizeof buf, "%s", META);
  expect("nohead.csv", buf, &o, SF_EFORMAT, "no header row", NULL, "no header");
  snprintf(buf, sizeof buf, "%sx,z,c1,c2,u,w,flowing\n", META);
  expect("missing.csv", buf, &o, SF_EFORMAT, ":10:", "wp1, wp2, gammadot", "missing columns");
  snprintf(buf, sizeof buf, "%sx,z,c1,c2,gammadot,wp1,wp2,flowing\n0,0,0.5,0.5,5,-0.001,0.001,1\n", META);
  sf_analysis_opts oc = o;
  oc.weights = SF_ANALYSIS_W_COUNT;
  expect("non.csv", buf, &oc, SF_EFORMAT, "n1/n2", "--weights count", "count weights need n1, n2");
  snprintf(buf, sizeof buf, "%s%s", META, HEAD);
  expect("norows.csv", buf, &o, SF_EFORMAT, "no data rows", NULL, "header without rows");

  /* rows */
  snprintf(buf, sizeof buf, "%s%s", META, HEAD);
  good_rows(buf, sizeof buf, 3);
  row(buf, sizeof buf, "0.4", "5", "-0.001", "nan", 1);
  expect("nan.csv", buf, &o, SF_EFORMAT, "nan.csv:14:", "non-finite wp2", "NaN in wp2 of a flowing bin");
  {
    const char *path = write_file("nan_skip.csv", buf);
    sf_analysis_opts os = o;
    os.skip_nan = 1;
    sf_analysis_data *d = NULL;
    sf_analysis_data_create(&d);
    const sf_status st = sf_analysis_read_cg(d, path, &os);
    sf_test(st == SF_OK && d->files[0].skipped_nan == 1 && d->files[0].kept == 3,
            "--skip-nan drops and counts the NaN bin", "%s: skipped %ld kept %ld", sf_error_message(),
            st == SF_OK ? d->files[0].skipped_nan : -1L, st == SF_OK ? d->files[0].kept : -1L);
    sf_error_clear();
    sf_analysis_data_destroy(&d);
  }
  snprintf(buf, sizeof buf, "%s%s", META, HEAD);
  good_rows(buf, sizeof buf, 3);
  row(buf, sizeof buf, "0.4", "nan", "-0.001", "0.001", 1);
  expect("nangd.csv", buf, &o, SF_EFORMAT, ":14:", "gammadot", "NaN gammadot in a flowing bin");
  snprintf(buf, sizeof buf, "%s%s", META, HEAD);
  good_rows(buf, sizeof buf, 3);
  row(buf, sizeof buf, "0.4", "nan", "nan", "nan", 0);  /* not flowing: NaN is fine */
  row(buf, sizeof buf, "0", "5", "nan", "0", 1);        /* sinking species absent: its NaN is fine */
  expect("nanok.csv", buf, &o, SF_OK, NULL, NULL, "NaN outside the flowing layer or for an absent species");
  snprintf(buf, sizeof buf, "%s%s", META, HEAD);
  good_rows(buf, sizeof buf, 2);
  row(buf, sizeof buf, "abc", "5", "-0.001", "0.001", 1);
  expect("garbage.csv", buf, &o, SF_EFORMAT, "garbage.csv:13:", "column c1: 'abc' is not a number", "non-numeric field");
  snprintf(buf, sizeof buf, "%s%s", META, HEAD);
  good_rows(buf, sizeof buf, 2);
  strcat(buf, "0.1,0.2,0.5\n");
  expect("short.csv", buf, &o, SF_EFORMAT, ":13:", "3 fields, but the header has 18", "short row");
  snprintf(buf, sizeof buf, "%s%s", META, HEAD);
  row(buf, sizeof buf, "0.4", "5", "-0.001", "0.001", 2);
  expect("flowing2.csv", buf, &o, SF_EFORMAT, ":11:", "must be 0 or 1", "flowing not 0/1");
  snprintf(buf, sizeof buf, "%s%s0.1,-0.01,0.4,0.4,0.2,0.2,0,0,0.2,0,0.6,5,-0.001,0.001,1,100,10,10\n", META, HEAD);
  expect("sum.csv", buf, &o, SF_EFORMAT, ":11:", "c1 + c2 = 1", "concentrations not summing to 1");
  snprintf(buf, sizeof buf, "%s%s", META, HEAD);
  row(buf, sizeof buf, "0.4", "0.05", "-0.001", "0.001", 1);
  row(buf, sizeof buf, "0.5", "0.01", "-0.001", "0.001", 1);
  expect("slow.csv", buf, &o, SF_EFORMAT, "no usable flowing-layer bins", "2 with gammadot <= 0.1", "all bins too slow");

  /* tolerated variants: reordered and extra columns, CRLF */
  snprintf(buf, sizeof buf,
           "# segflux-cg 1\r\n# mode = size\r\n# d1 = 0.002\r\n# d2 = 0.005\r\n# note: made by hand\r\n"
           "flowing,extra,wp2,wp1,gammadot,c2,c1\r\n1,7,0.002,-0.002,5,0.5,0.5\r\n1,7,0.001,-0.003,4,0.6,0.4\r\n");
  {
    const char *path = write_file("variant.csv", buf);
    sf_analysis_data *d = NULL;
    sf_analysis_data_create(&d);
    const sf_status st = sf_analysis_read_cg(d, path, &o);
    sf_test(st == SF_OK && d->n == 2 && fabs(d->files[0].R - 2.5) < 1e-12 && fabs(d->files[0].d_s - 0.002) < 1e-15 &&
                fabs(d->y2[1] - 0.001 / (0.002 * 4)) < 1e-12 && isnan(d->files[0].c_inlet),
            "reordered and extra columns, CRLF, R and d_s from d1, d2", "%s", sf_error_message());
    sf_error_clear();
    /* a second file of the other mode is refused */
    snprintf(buf, sizeof buf, "# segflux-cg 1\n# mode = density\n# d_s = 0.003\n# R_D = 3\n%s", HEAD);
    good_rows(buf, sizeof buf, 3);
    const char *p2 = write_file("dmode.csv", buf);
    const sf_status s2 = sf_analysis_read_cg(d, p2, &o);
    sf_test(s2 == SF_EINVAL, "mixing size and density inputs refused", "%s", sf_status_name(s2));
    sf_test_str(sf_error_message(), "differs from the earlier inputs", "mode mismatch message");
    sf_test(d->n == 2 && d->nfiles == 1, "the refused file adds nothing", "n %zu", d->n);
    sf_error_clear();
    sf_analysis_data_destroy(&d);
  }

  /* too few points for the fits */
  snprintf(buf, sizeof buf, "%s%s", META, HEAD);
  good_rows(buf, sizeof buf, 5);
  {
    const char *path = write_file("few.csv", buf);
    sf_analysis_data *d = NULL;
    sf_analysis_data_create(&d);
    SF_TEST_REQUIRE(sf_analysis_read_cg(d, path, &o) == SF_OK, "read few: %s", sf_error_message());
    sf_analysis_quad q;
    sf_error_clear();
    const sf_status st = sf_analysis_fit_quadratic(d, &o, NULL, &q);
    sf_test(st == SF_EINVAL, "quadratic fit of 5 bins refused", "%s", sf_status_name(st));
    sf_test_str(sf_error_message(), "too few points", "too-few message");
    sf_test_str(sf_error_message(), "need at least 8", "too-few message gives the minimum");
    sf_test_str(sf_error_message(), "few.csv", "too-few message names the input");
    sf_error_clear();
    sf_analysis_linear lin;
    const sf_status s2 = sf_analysis_fit_linear(d, &o, &lin);
    sf_test(s2 == SF_OK, "linear fit of 5 bins (10 rows) still possible", "%s", sf_error_message());
    sf_error_clear();
    sf_analysis_data_destroy(&d);
  }

  /* aggregate inputs */
  {
    char dir[512], p[600];
    snprintf(dir, sizeof dir, "%s/fitdir", tmpdir);
    snprintf(p, sizeof p, "mkdir -p '%s'", dir);
    if (system(p) != 0) sf_test_note("mkdir failed");
    const char *dirs[1] = {dir};
    char out[512];
    snprintf(out, sizeof out, "%s/agg", tmpdir);
    sf_error_clear();
    sf_status st = sf_analysis_aggregate(out, dirs, 1, 0);
    sf_test(st == SF_EIO, "aggregate: missing fit.json refused", "%s", sf_status_name(st));
    sf_test_str(sf_error_message(), "fit.json", "aggregate: message names fit.json");
    sf_error_clear();
    write_file("fitdir/fit.json", "{\"mode\": \"size\",\n \"ratio\": 2.2,\n \"quadratic\": {\"A_l\": 0.29,, }}\n");
    st = sf_analysis_aggregate(out, dirs, 1, 0);
    sf_test(st == SF_EFORMAT, "aggregate: invalid JSON refused", "%s", sf_status_name(st));
    sf_test_str(sf_error_message(), "fit.json:3:", "aggregate: JSON error has the line");
    sf_error_clear();
    write_file("fitdir/fit.json", "{\"mode\": \"size\", \"ratio\": 2.2, \"quadratic\": {\"A_l\": 0.29}}\n");
    st = sf_analysis_aggregate(out, dirs, 1, 0);
    sf_test(st == SF_EFORMAT, "aggregate: fit.json without B_l refused", "%s", sf_status_name(st));
    sf_test_str(sf_error_message(), "quadratic.B_l", "aggregate: message names the missing key");
    sf_error_clear();
  }

  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
  if (system(cmd) != 0) sf_test_note("could not remove %s", tmpdir);
  return sf_test_summary();
}
