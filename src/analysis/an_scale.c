/* A scale study's table and what it says about a value measured at one heap length (issue 14
 * item 5): the demo report's "what the scale study says" uses it.
 *
 * Reading: results/scale-R2.2/table.csv, written by results/scale-R2.2/analyse, is a plain CSV
 * (no quoted fields): a header naming the columns, then one row per heap length W (in d_l) with
 * the number of completed cases of its trio and, per quantity, the value and its standard error
 * (robust-fit covariance). Rows whose W_dl is not a number (the analyse script's
 * "200 (extrapolated)" row) are skipped: the extrapolation is redone here from the rows.
 *
 * Extrapolation: over the rows with all three cases and a finite value, v = a + b x with x = 1/W
 * by weighted least squares (gsl_fit_wlinear, weights 1/se^2; unit weights when an se is
 * missing), the covariance scaled by max(1, chi^2/dof) so that scatter beyond the error bars
 * widens the interval, exactly as analyse's wls_extrapolate. The expected offset of the value at
 * W from the value at W_ref is b (x - x_ref), with standard error |x - x_ref| sqrt(var b): the
 * intercept's error cancels. At least SF_ANALYSIS_SCALE_MIN_W heap lengths are required (two
 * points fix a line and say nothing of its validity). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <gsl/gsl_fit.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/analysis.h"

const char *const sf_analysis_scale_names[SF_SCALE_NQ] = {"S_prime", "A_l", "B_l", "cs_peak"};

#define SCALE_MAX_COLS 128

/* Splits LINE at commas in place; the number of fields (at most SCALE_MAX_COLS). */
static int split(char *line, char *f[SCALE_MAX_COLS]) {
  int n = 0;
  line[strcspn(line, "\r\n")] = 0;
  for (char *s = line; n < SCALE_MAX_COLS;) {
    f[n++] = s;
    char *c = strchr(s, ',');
    if (!c) break;
    *c = 0;
    s = c + 1;
  }
  return n;
}

/* FIELD as a double: "nan" and "" read NaN; 0 when it is not a number. */
static int number(const char *field, double *v) {
  if (!*field) {
    *v = NAN;
    return 1;
  }
  char *end;
  errno = 0;
  *v = strtod(field, &end);
  return end != field && *end == 0 && errno != ERANGE;
}

static int column(char *const *head, int nh, const char *name) {
  for (int k = 0; k < nh; k++)
    if (strcmp(head[k], name) == 0) return k;
  return -1;
}

/* The column indices of W_dl, cases and each quantity's value and se, from the header. */
static sf_status header_columns(const char *path, char *const *head, int nh, int *cW, int *cn, int cv[SF_SCALE_NQ],
                                int cs[SF_SCALE_NQ]) {
  *cW = column(head, nh, "W_dl");
  *cn = column(head, nh, "cases");
  if (*cW < 0 || *cn < 0) return SF_ERROR(SF_EFORMAT, "%s:1: header lacks the column 'W_dl' or 'cases'", path);
  for (int q = 0; q < SF_SCALE_NQ; q++) {
    char se[64];
    snprintf(se, sizeof se, "%s_se", sf_analysis_scale_names[q]);
    cv[q] = column(head, nh, sf_analysis_scale_names[q]);
    cs[q] = column(head, nh, se);
    if (cv[q] < 0 || cs[q] < 0)
      return SF_ERROR(SF_EFORMAT, "%s:1: header lacks the column '%s' or '%s'", path, sf_analysis_scale_names[q], se);
  }
  return SF_OK;
}

/* One data row into t (skipped when W_dl is not a number). */
static sf_status read_row(const char *path, int line, char *const *f, int nf, int cW, int cn, const int *cv,
                          const int *cs, sf_analysis_scale *t) {
  double W, nc;
  if (cW >= nf || !number(f[cW], &W) || !isfinite(W)) return SF_OK;
  if (!(W > 0)) return SF_ERROR(SF_EFORMAT, "%s:%d: W_dl must be > 0, got %g", path, line, W);
  if (t->n >= SF_ANALYSIS_SCALE_MAX_ROWS)
    return SF_ERROR(SF_EFORMAT, "%s:%d: more than %d heap lengths", path, line, SF_ANALYSIS_SCALE_MAX_ROWS);
  if (cn >= nf || !number(f[cn], &nc) || !(nc >= 0) || nc != floor(nc))
    return SF_ERROR(SF_EFORMAT, "%s:%d: 'cases' must be a non-negative integer", path, line);
  const int r = t->n++;
  t->W[r] = W;
  t->cases[r] = (int)nc;
  for (int q = 0; q < SF_SCALE_NQ; q++) {
    if (cv[q] >= nf || cs[q] >= nf || !number(f[cv[q]], &t->v[r][q]) || !number(f[cs[q]], &t->se[r][q]))
      return SF_ERROR(SF_EFORMAT, "%s:%d: '%s' and '%s_se' must be numbers (or nan)", path, line,
                      sf_analysis_scale_names[q], sf_analysis_scale_names[q]);
  }
  return SF_OK;
}

sf_status sf_analysis_scale_read(const char *path, sf_analysis_scale *t) {
  memset(t, 0, sizeof *t);
  FILE *fp = fopen(path, "r");
  if (!fp) return SF_ERROR(SF_EIO, "cannot open scale-study table '%s': %s", path, strerror(errno));
  char *line = NULL, *f[SCALE_MAX_COLS];
  size_t cap = 0;
  int ln = 0, cW = -1, cn = -1, cv[SF_SCALE_NQ], cs[SF_SCALE_NQ];
  char *head = NULL;
  char *hf[SCALE_MAX_COLS];
  int nh = 0;
  sf_status st = SF_OK;
  while (st == SF_OK && getline(&line, &cap, fp) > 0) {
    ln++;
    if (ln == 1) {
      head = strdup(line);
      if (!head) st = SF_ERROR(SF_ENOMEM, "out of memory reading '%s'", path);
      if (st == SF_OK) nh = split(head, hf);
      if (st == SF_OK) st = header_columns(path, hf, nh, &cW, &cn, cv, cs);
      continue;
    }
    const int nf = split(line, f);
    if (nf == 1 && !*f[0]) continue; /* blank line */
    st = read_row(path, ln, f, nf, cW, cn, cv, cs, t);
  }
  if (st == SF_OK && ln == 0) st = SF_ERROR(SF_EFORMAT, "%s: empty file, a header was expected", path);
  free(head);
  free(line);
  fclose(fp);
  return st;
}

/* Weighted fit of v = a + b x over the complete rows; fills e->nW, and when possible the value
 * at x_ref, the offset b (x - x_ref) and their standard errors. */
static void extrapolate(const sf_analysis_scale *t, int q, double x, double x_ref, sf_analysis_scale_est *e) {
  double xs[SF_ANALYSIS_SCALE_MAX_ROWS], ys[SF_ANALYSIS_SCALE_MAX_ROWS], ws[SF_ANALYSIS_SCALE_MAX_ROWS];
  int n = 0, have_se = 1;
  for (int r = 0; r < t->n; r++) {
    if (t->cases[r] < 3 || !isfinite(t->v[r][q])) continue;
    xs[n] = 1.0 / t->W[r];
    ys[n] = t->v[r][q];
    ws[n] = t->se[r][q];
    if (!(isfinite(ws[n]) && ws[n] > 0)) have_se = 0;
    n++;
  }
  e->nW = n;
  if (n < SF_ANALYSIS_SCALE_MIN_W) return;
  for (int k = 0; k < n; k++) ws[k] = have_se ? 1.0 / (ws[k] * ws[k]) : 1.0;
  double a, b, c00, c01, c11, chi2;
  if (gsl_fit_wlinear(xs, 1, ws, 1, ys, 1, (size_t)n, &a, &b, &c00, &c01, &c11, &chi2) != 0 || !isfinite(b)) return;
  const double dof = n - 2;
  const double f = have_se ? fmax(1.0, chi2 / dof) : chi2 / dof;
  e->ok = 1;
  e->at_ref = a + b * x_ref;
  e->at_ref_se = sqrt((c00 + 2 * x_ref * c01 + x_ref * x_ref * c11) * f);
  e->offset = b * (x - x_ref);
  e->offset_se = fabs(x - x_ref) * sqrt(c11 * f);
}

sf_status sf_analysis_scale_offset(const sf_analysis_scale *t, sf_analysis_scale_q q, double W, double W_ref,
                                   sf_analysis_scale_est *e) {
  if ((int)q < 0 || q >= SF_SCALE_NQ) return SF_ERROR(SF_EINVAL, "scale study: no quantity %d", (int)q);
  if (!(W > 0) || !(W_ref > 0)) return SF_ERROR(SF_EINVAL, "scale study: heap lengths must be > 0");
  *e = (sf_analysis_scale_est){
      .row = -1, .at_W = NAN, .at_W_se = NAN, .at_ref = NAN, .at_ref_se = NAN, .offset = NAN, .offset_se = NAN};
  for (int r = 0; r < t->n; r++)
    if (fabs(t->W[r] - W) <= 1e-6 * W) {
      e->row = r;
      e->at_W = t->v[r][q];
      e->at_W_se = t->se[r][q];
    }
  extrapolate(t, (int)q, 1.0 / W, 1.0 / W_ref, e);
  return SF_OK;
}
