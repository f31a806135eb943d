/* Fit diagnostics: whether a fit converged, whether a parameter ended on a bound, whether its
 * coefficients make a species segregate the wrong way, and how its residuals compare with the
 * quadratic fit's on the same rows (docs/analysis.md, "Fit status").
 *
 * Every fit carries an sf_fit_check: the worst state found (ok < poor < at_bound < unphysical <
 * not_converged) and a reason in words, written to fit.json / sl_fit.json as "status" and
 * "status_reason", printed as a warning by the command and shown next to the numbers in the
 * demo's report. The residual comparison uses all rows of both species with the data weights
 * (plain, no robust weights), so an outlier-dominated rms is balanced by the median |residual|:
 * a model is "poor" when either exceeds SF_FIT_POOR_RATIO times the quadratic fit's. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "an_internal.h"

const char *sf_fit_state_name(sf_fit_state s) {
  switch (s) {
    case SF_FIT_OK:
      return "ok";
    case SF_FIT_POOR:
      return "poor";
    case SF_FIT_AT_BOUND:
      return "at_bound";
    case SF_FIT_UNPHYSICAL:
      return "unphysical";
    case SF_FIT_NOT_CONVERGED:
      return "not_converged";
  }
  return "unknown";
}

void sf_fit_check_add(sf_fit_check *c, sf_fit_state s, const char *fmt, ...) {
  if (s > c->state) c->state = s;
  const size_t l = strlen(c->reason);
  if (l + 3 >= sizeof c->reason) return;
  char *p = c->reason + l;
  size_t room = sizeof c->reason - l;
  if (l > 0) {
    memcpy(p, "; ", 3);
    p += 2;
    room -= 2;
  }
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(p, room, fmt, ap);
  va_end(ap);
}

void sf_fit_check_residuals(sf_fit_check *c, double rms, double mad, double rms_quad, double mad_quad) {
  c->rms = rms;
  c->mad = mad;
  c->rms_quad = rms_quad;
  c->mad_quad = mad_quad;
  c->rms_ratio = rms_quad > 0 ? rms / rms_quad : NAN;
  c->mad_ratio = mad_quad > 0 ? mad / mad_quad : NAN;
  if (c->rms_ratio > SF_FIT_POOR_RATIO || c->mad_ratio > SF_FIT_POOR_RATIO)
    sf_fit_check_add(c, SF_FIT_POOR,
                     "residuals %.2f times (rms %.3g) and %.2f times (median |r| %.3g) the quadratic fit's: the model "
                     "does not describe these data",
                     c->rms_ratio, rms, c->mad_ratio, mad);
}

static int cmp_abs(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

sf_status sf_an_residuals(const sf_analysis_data *d, sf_an_model model, const void *ctx, double *rms, double *mad) {
  double *a = malloc((2 * d->n + 1) * sizeof *a);
  if (!a) return SF_ERROR(SF_ENOMEM, "out of memory");
  size_t m = 0;
  double ss = 0.0, sw = 0.0;
  for (size_t i = 0; i < d->n; i++) {
    double mm[2];
    model(d, i, ctx, mm);
    const double y[2] = {d->y1[i], d->y2[i]}, w[2] = {d->wt1[i], d->wt2[i]};
    for (int k = 0; k < 2; k++) {
      if (!(w[k] > 0) || !isfinite(y[k])) continue;
      const double r = y[k] - mm[k];
      ss += w[k] * r * r;
      sw += w[k];
      a[m++] = fabs(r);
    }
  }
  qsort(a, m, sizeof *a, cmp_abs);
  *rms = sw > 0 ? sqrt(ss / sw) : NAN;
  *mad = m ? (m % 2 ? a[m / 2] : 0.5 * (a[m / 2 - 1] + a[m / 2])) : NAN;
  free(a);
  return SF_OK;
}

/* The quadratic fit's w_p (q != NULL), else the linear fit's, at row i. */
typedef struct fit_models {
  const sf_analysis_quad *q;
  const sf_analysis_linear *lin;
} fit_models;

static void fit_model(const sf_analysis_data *d, size_t i, const void *ctx, double m[2]) {
  const fit_models *fm = ctx;
  const sf_analysis_quad *q = fm->q;
  const sf_analysis_linear *lin = fm->lin;
  const double c = d->c1[i], x1 = 1.0 - c;
  m[0] = lin ? -lin->S_prime * x1 : -(q->A_s * x1 + q->B_s * x1 * x1);
  m[1] = lin ? lin->S_prime * c : q->A_l * c + q->B_l * c * c;
}

sf_status sf_analysis_residuals(const sf_analysis_data *d, const sf_analysis_quad *q, const sf_analysis_linear *lin,
                                double *rms, double *mad) {
  const fit_models fm = {q, lin};
  return sf_an_residuals(d, fit_model, &fm, rms, mad);
}

/* Convergence and sign of the quadratic fits (called at the end of sf_analysis_fit_quadratic). */
void sf_an_check_quadratic(const sf_analysis_data *d, sf_analysis_quad *q) {
  sf_fit_check *c = &q->check;
  memset(c, 0, sizeof *c);
  c->converged = q->rise.converged && q->sink.converged && q->joint.converged;
  const char *nm[3] = {"rising", "sinking", "joint"};
  const sf_analysis_reg *r[3] = {&q->rise, &q->sink, &q->joint};
  for (int k = 0; k < 3; k++)
    if (!r[k]->converged)
      sf_fit_check_add(c, SF_FIT_NOT_CONVERGED, "the bisquare iteration of the %s fit stopped at its limit (%d)", nm[k],
                       r[k]->iterations);
  const char *l = d->mode == SF_ANALYSIS_SIZE ? "l" : "L", *s = d->mode == SF_ANALYSIS_SIZE ? "s" : "H";
  /* w_p,i has the measured sign on all of (0, 1) iff A_i >= 0 and A_i + B_i >= 0 */
  if (q->A_l < 0 || q->A_l + q->B_l < 0)
    sf_fit_check_add(c, SF_FIT_UNPHYSICAL, "A_%s = %.3g, A_%s + B_%s = %.3g: the rising species sinks somewhere", l,
                     q->A_l, l, l, q->A_l + q->B_l);
  if (q->A_s < 0 || q->A_s + q->B_s < 0)
    sf_fit_check_add(c, SF_FIT_UNPHYSICAL, "A_%s = %.3g, A_%s + B_%s = %.3g: the sinking species rises somewhere", s,
                     q->A_s, s, s, q->A_s + q->B_s);
  c->rms_ratio = c->mad_ratio = 1.0;
  if (sf_analysis_residuals(d, q, NULL, &c->rms, &c->mad) == SF_OK) {
    c->rms_quad = c->rms;
    c->mad_quad = c->mad;
  } else {
    sf_error_clear();
    c->rms = c->mad = c->rms_quad = c->mad_quad = NAN;
  }
}

/* Convergence and bounds of a Savage-Lun fit (called at the end of sf_sl_fit_data). */
void sf_an_check_sl(sf_sl_fit *f) {
  sf_fit_check *c = &f->check;
  memset(c, 0, sizeof *c);
  c->converged = f->status == 0 && f->irls_converged;
  if (f->status != 0)
    sf_fit_check_add(c, SF_FIT_NOT_CONVERGED, "the trust-region solver stopped without converging (GSL status %d)",
                     f->status);
  if (!f->irls_converged)
    sf_fit_check_add(c, SF_FIT_NOT_CONVERGED, "the bisquare weights had not settled after 30 rounds");
  static const char *nm[3] = {"Ebar", "M/N", "k_av"};
  static const double lo[3] = {SF_SL_EM, 0.5, 0.466}, hi[3] = {1.0, 2.0, 0.765};
  const double v[3] = {f->p.Ebar, f->p.MN, f->p.kav};
  char which[160] = "";
  for (int k = 0; k < 3; k++) {
    if (!f->at_bound[k]) continue;
    c->n_at_bound++;
    const size_t l = strlen(which);
    snprintf(which + l, sizeof which - l, "%s%s = %.3f at its %s bound %.3g", l ? ", " : "", nm[k], v[k],
             f->at_bound[k] < 0 ? "lower" : "upper", f->at_bound[k] < 0 ? lo[k] : hi[k]);
  }
  if (c->n_at_bound)
    sf_fit_check_add(c, SF_FIT_AT_BOUND, "%s: the best fit lies outside the allowed box, these are its edges", which);
  c->rms = c->mad = c->rms_quad = c->mad_quad = c->rms_ratio = c->mad_ratio = NAN;
}

sf_status sf_analysis_fit_assess(const sf_analysis_data *d, sf_analysis_linear *lin, sf_analysis_quad *q) {
  sf_fit_check *c = &lin->check;
  memset(c, 0, sizeof *c);
  c->converged = lin->reg.converged;
  if (!c->converged)
    sf_fit_check_add(c, SF_FIT_NOT_CONVERGED, "the bisquare iteration stopped at its limit (%d)", lin->reg.iterations);
  if (!(lin->S_prime > 0))
    sf_fit_check_add(c, SF_FIT_UNPHYSICAL, "S' = %.3g: no segregation or the wrong way", lin->S_prime);
  double rms = NAN, mad = NAN;
  SF_CHECK(sf_analysis_residuals(d, NULL, lin, &rms, &mad));
  sf_fit_check_residuals(c, rms, mad, q->check.rms_quad, q->check.mad_quad);
  if (q->check.state != SF_FIT_OK)
    sf_log(SF_LOG_WARN, "quadratic fit: %s: %s", sf_fit_state_name(q->check.state), q->check.reason);
  if (c->state != SF_FIT_OK) sf_log(SF_LOG_WARN, "linear fit: %s: %s", sf_fit_state_name(c->state), c->reason);
  return SF_OK;
}

void sf_an_check_json(FILE *f, const sf_fit_check *c) {
  fprintf(f, "\"status\": \"%s\", \"status_reason\": ", sf_fit_state_name(c->state));
  sf_an_json_str(f, c->reason);
  fprintf(f, ", \"converged\": %s, \"n_at_bound\": %d, \"rms_all\": ", c->converged ? "true" : "false", c->n_at_bound);
  sf_an_json_num(f, c->rms);
  fputs(", \"median_abs_residual_all\": ", f);
  sf_an_json_num(f, c->mad);
  fputs(", \"rms_over_quadratic\": ", f);
  sf_an_json_num(f, c->rms_ratio);
  fputs(", \"median_abs_over_quadratic\": ", f);
  sf_an_json_num(f, c->mad_ratio);
}
