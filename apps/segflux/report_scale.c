/* The demo report's "what the scale study says" (issue 14 item 5): next to each fitted value of
 * this run (S', A_l, B_l, c_s,peak), the scale study's value at the same heap length, its
 * extrapolation to the paper's W = 200 d_l and the offset expected at this run's W, read from
 * the study's committed table (results/scale-R2.2/table.csv; sf_analysis_scale_offset does the
 * fit in 1/W). Where the study cannot say (no table, fewer than three complete heap lengths),
 * the report says that instead of a number.
 *
 * The table is looked up as: the --study FILE of `segflux demo`; else
 * results/scale-R2.2/table.csv under the working directory (README's commands run from the
 * clone); else under the source tree the binary was built from (SEGFLUX_SOURCE_DIR). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "report.h"
#include "segflux/analysis.h"

#ifndef SEGFLUX_SOURCE_DIR
#define SEGFLUX_SOURCE_DIR "."
#endif
#define STUDY_REL "results/scale-R2.2/table.csv"
#define W_PAPER 200.0

static const char *const qlabel[SF_SCALE_NQ] = {"linear S′ = S/d_s (c_inlet 0.5)", "A_l", "B_l", "c_s,peak"};
static const char *const qpaper[SF_SCALE_NQ] = {"0.205", "0.29", "−0.22", "0.376"};

const char *sf_report_scale_path(const char *given, char *buf, size_t n) {
  if (given) return given;
  struct stat st;
  if (stat(STUDY_REL, &st) == 0) return STUDY_REL;
  snprintf(buf, n, "%s/%s", SEGFLUX_SOURCE_DIR, STUDY_REL);
  return buf;
}

static void pm(char *b, size_t n, double v, double se) {
  if (!isfinite(v))
    snprintf(b, n, "-");
  else if (isfinite(se))
    snprintf(b, n, "%.3f ± %.3f", v, se);
  else
    snprintf(b, n, "%.3f", v);
}

/* The other heap lengths' values, "W: v ± se; ..." (complete trios only), for the trend. */
static void trend(char *b, size_t n, const sf_analysis_scale *t, int q) {
  size_t k = 0;
  b[0] = 0;
  for (int r = 0; r < t->n && k + 64 < n; r++) {
    if (t->cases[r] < 3) continue;
    k += (size_t)snprintf(b + k, n - k, "%s%g: %.3f", k ? "; " : "", t->W[r], t->v[r][q]);
  }
  if (!k) snprintf(b, n, "none complete");
}

/* The verdict cell of quantity q: the run's value corrected for scale, or why there is none. */
static void verdict(char *b, size_t n, const sf_analysis_scale_est *e, double v, double se) {
  if (!e->ok) {
    snprintf(b, n, "not extrapolated: %d complete heap length(s), %d needed", e->nW, SF_ANALYSIS_SCALE_MIN_W);
    return;
  }
  const double c = v - e->offset, cse = sqrt((isfinite(se) ? se * se : 0) + e->offset_se * e->offset_se);
  const int sig = fabs(e->offset) > 2 * e->offset_se;
  snprintf(b, n, "offset %+.3f ± %.3f (%s); this run corrected: %.3f ± %.3f", e->offset, e->offset_se,
           sig ? "a scale effect beyond 2 se" : "within 2 se of none", c, cse);
}

void sf_report_scale_study(sf_report *r, const char *path, double W_dl, const double v[SF_SCALE_NQ],
                           const double se[SF_SCALE_NQ]) {
  sf_report_h2(r, "5. What the scale study says about these numbers");
  sf_analysis_scale t;
  if (sf_analysis_scale_read(path, &t) != SF_OK) {
    sf_report_p(r,
                "The scale study's table could not be read (%s), so nothing can be said here about how these values "
                "depend on the heap length. Give its path with `segflux demo --study FILE`.",
                sf_error_message());
    printf("segflux demo: no scale-study statement: %s\n", sf_error_message());
    sf_error_clear();
    return;
  }
  sf_report_p(r,
              "The scale study (`%s`, docs/validation.md) ran the same heap trio at several lengths W. For each "
              "value: the study's value at this run's W = %g d_l, the study's values at the lengths with all three "
              "cases, their weighted fit in 1/W evaluated at the paper's W = 200 d_l, and the offset that fit "
              "expects at W = %g d_l (value at W minus value at 200 d_l; standard errors scaled by the fit's "
              "scatter). An offset beyond two standard errors is a scale effect: this run's value minus it is the "
              "estimate for the paper's heap. Without three complete heap lengths no extrapolation is made.",
              path, W_dl, W_dl);
  const char *head[] = {"quantity",
                        "this run",
                        "study at this W",
                        "study, W/d_l: value",
                        "extrapolated to W = 200",
                        "scale effect at this W",
                        "paper"};
  sf_report_table_begin(r, 7, head);
  for (int q = 0; q < SF_SCALE_NQ; q++) {
    sf_analysis_scale_est e;
    if (sf_analysis_scale_offset(&t, (sf_analysis_scale_q)q, W_dl, W_PAPER, &e) != SF_OK) {
      sf_error_clear();
      continue;
    }
    char c[5][256];
    pm(c[0], 256, v[q], se[q]);
    pm(c[1], 256, e.at_W, e.at_W_se);
    if (e.row >= 0 && t.cases[e.row] < 3)
      snprintf(c[1] + strlen(c[1]), 256 - strlen(c[1]), " (provisional: %d of 3 cases)", t.cases[e.row]);
    trend(c[2], 256, &t, q);
    pm(c[3], 256, e.ok ? e.at_ref : NAN, e.at_ref_se);
    verdict(c[4], 256, &e, v[q], se[q]);
    const char *cells[7] = {qlabel[q], c[0], c[1], c[2], c[3], c[4], qpaper[q]};
    sf_report_row(r, cells);
    printf("segflux demo: scale study, %s at W = %g d_l: %s\n", sf_analysis_scale_names[q], W_dl, c[4]);
  }
  sf_report_table_end(r);
}
