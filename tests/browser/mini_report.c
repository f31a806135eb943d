/* The report in a browser (issue 15): writes a small report with the demo's writer
 * (apps/segflux/report.c, compiled into this test) — headings, text with code and bold, a wide
 * table with a flagged cell and two gnuplot figures of the demo's sizes — and checks it in
 * headless Chromium with tests/browser/check_report.bash (embedded images decode, nothing
 * external, screenshots at 1280 and 390 px in browser-shots/ of the build directory). The demo
 * test (tests/demo/demo.sh) runs the same check on the real report. Exit 77 (skipped) when
 * Chromium or gnuplot is not installed. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../apps/segflux/report.c"
#include "segflux/gnuplot.h"
#include "sf_test.h"

static int figure(const char *dir, const char *name, int w, int h) {
  char path[512];
  snprintf(path, sizeof path, "%s/%s.gp", dir, name);
  FILE *f = fopen(path, "w");
  if (!f) return 0;
  fprintf(f,
          "set terminal pngcairo enhanced size %d,%d font 'Sans,17'\nset output '%s.png'\n"
          "set title \"w_{p,i}/(d_s γ̇)\\n{/*0.7 3 of 186 points outside the frame}\"\n"
          "set xlabel 'c_s'\nset style fill transparent solid 0.25 noborder\n"
          "plot [0:1] x*(1-x)*(0.29-0.22*x) lw 2 title 'quadratic', '+' using 1:(0.9*$1*(1-$1)):(1.1*$1*(1-$1)) with "
          "filledcurves title 'band'\n",
          w, h, name);
  fclose(f);
  int ran = 0;
  return sf_gnuplot_run(dir, strrchr(path, '/') + 1, "figure", &ran) == SF_OK && ran;
}

int main(void) {
  const char *src = getenv("SEGFLUX_SOURCE_DIR");
  char dir[] = "/tmp/segflux_browser_XXXXXX";
  SF_TEST_REQUIRE(src != NULL && mkdtemp(dir) != NULL, "SEGFLUX_SOURCE_DIR and a temporary directory");
  if (!figure(dir, "wide", 1950, 825) || !figure(dir, "narrow", 800, 1350)) {
    printf("SKIP: gnuplot (pngcairo) is not available\n");
    return 77;
  }
  sf_report r;
  SF_TEST_REQUIRE(sf_report_open(&r, dir, "segflux browser check: a small report") == SF_OK, "open");
  sf_report_h2(&r, "1. Text and a table");
  sf_report_p(&r, "Text with `code`, **bold** and <escaped> & \"quoted\" characters, c_s,peak = 0.376.");
  const char *head[] = {"parameter", "robust fit", "plain fit", "paper (global fit)", "a long column heading"};
  sf_report_table_begin(&r, 5, head);
  const char *row1[] = {"M/N", "2.000 ⚠ at_bound", "1.412", "0.781", "-"};
  const char *row2[] = {"c_s,peak of the large-particle flux at R = 2.2", "0.136 ⚠ at_bound", "0.301", "0.302", "-"};
  sf_report_row(&r, row1);
  sf_report_row(&r, row2);
  sf_report_table_end(&r);
  sf_report_p(&r, "**⚠ Robust Savage–Lun fit: at_bound.** M/N = 2.000 at its upper bound 2. This means: ...");
  sf_report_h2(&r, "2. Figures");
  sf_test(sf_report_figure(&r, "wide.png", "A wide figure (13 × 5.5 in at 150 dpi)."), "wide figure embedded", "-");
  sf_test(sf_report_figure(&r, "narrow.png", "A tall figure."), "narrow figure embedded", "-");
  SF_TEST_REQUIRE(sf_report_close(&r) == SF_OK, "close");
  char cmd[1400];
  snprintf(cmd, sizeof cmd, "bash '%s/tests/browser/check_report.bash' '%s/report.html' browser-shots", src, dir);
  const int rc = system(cmd);
  const int code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) sf_test_note("could not remove %s", dir);
  if (code == 77) return 77;
  sf_test(code == 0, "report checked in headless Chromium", "check_report.bash exit %d", code);
  return sf_test_summary();
}
