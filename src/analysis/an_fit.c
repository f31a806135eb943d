/* Segregation-velocity fits: averages in bins of 1 - c_i, the linear model of Fan et al. (2014)
 * and the quadratic model of the paper (eq. WPoly), the cubic flux and its peak.
 *
 * Algorithm. Every point gives one row per species present: x = 1 - c_i and the magnitude
 * |w_p,i| / (d_s gammadot) with the sign convention of the paper (rising species +, sinking
 * species -, so the sinking magnitude is -y_1). Fits are linear least squares without intercept
 * with bisquare robust weights (gsl_multifit_robust, gsl_multifit_robust_bisquare, tuning
 * constant 4.685; the paper used MATLAB's equivalent), rows scaled by sqrt(data weight):
 *   linear     y = S' x                 (c_inlet = 0.5 inputs only, both species together)
 *   quadratic  y = A x + B x^2          (all inputs, each species separately)
 *   joint      rising rows [x, x^2], sinking rows [x, x (1 - x)]: the quadratic with mass
 *              conservation A_s = A_l + B_l, B_s = -B_l imposed (c_l w_p,l + c_s w_p,s = 0).
 * The flux of the rising species as a function of c = c_1 is Phi(c) = c (1 - c)(A_l + B_l c);
 * its maximiser is the root in [0, 1] of Phi'(c) = A + 2 (B - A) c - 3 B c^2 (closed form,
 * gsl_poly_solve_quadratic); standard errors of c_peak, Phi_max and kappa follow by the delta
 * method from the covariance of (A_l, B_l).
 *
 * References: the paper, section II.B (eqs. 5, 8, WPoly, cubicFlux, mass conservation);
 * Gajjar & Gray (2014) for beta and kappa; GSL manual "Robust linear regression". */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit.h>
#include <gsl/gsl_poly.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "an_internal.h"

/* ---- bins ---- */

void sf_analysis_bins_free(sf_analysis_bins *b) {
  for (int k = 0; k < 2; k++) {
    free(b->n[k]);
    free(b->omc[k]);
    free(b->y[k]);
    free(b->y_sem[k]);
    free(b->phi[k]);
    free(b->phi_sem[k]);
  }
  free(b->nsum);
  free(b->c1sum);
  free(b->sum);
  free(b->sum_sem);
  memset(b, 0, sizeof *b);
}

static int bin_of(double v, double width, int nb) {
  int k = (int)floor(v / width);
  if (k < 0) k = 0;
  if (k >= nb) k = nb - 1;
  return k;
}

sf_status sf_analysis_bins_compute(const sf_analysis_data *d, double width, sf_analysis_bins *b) {
  memset(b, 0, sizeof *b);
  if (!(width >= 1.0 / SF_ANALYSIS_MAX_BINS && width <= 0.5))
    return SF_ERROR(SF_EINVAL, "bin width %g outside [%g, 0.5]", width, 1.0 / SF_ANALYSIS_MAX_BINS);
  const int nb = (int)ceil(1.0 / width - 1e-9);
  b->nb = nb;
  b->width = width;
  const size_t nbz = (size_t)nb;
  int ok = 1;
  for (int k = 0; k < 2; k++) {
    ok &= (b->n[k] = calloc(nbz, sizeof(long))) != NULL;
    ok &= (b->omc[k] = calloc(nbz, sizeof(double))) != NULL;
    ok &= (b->y[k] = calloc(nbz, sizeof(double))) != NULL;
    ok &= (b->y_sem[k] = calloc(nbz, sizeof(double))) != NULL;
    ok &= (b->phi[k] = calloc(nbz, sizeof(double))) != NULL;
    ok &= (b->phi_sem[k] = calloc(nbz, sizeof(double))) != NULL;
  }
  ok &= (b->nsum = calloc(nbz, sizeof(long))) != NULL;
  ok &= (b->c1sum = calloc(nbz, sizeof(double))) != NULL;
  ok &= (b->sum = calloc(nbz, sizeof(double))) != NULL;
  ok &= (b->sum_sem = calloc(nbz, sizeof(double))) != NULL;
  if (!ok) {
    sf_analysis_bins_free(b);
    return SF_ERROR(SF_ENOMEM, "out of memory");
  }
  /* sums first (y_sem and phi_sem hold sums of squares until the end) */
  for (size_t i = 0; i < d->n; i++) {
    const double c1 = d->c1[i];
    const double c[2] = {c1, 1.0 - c1}, y[2] = {d->y1[i], d->y2[i]}, w[2] = {d->wt1[i], d->wt2[i]};
    for (int k = 0; k < 2; k++) {
      if (!(w[k] > 0) || !isfinite(y[k])) continue;
      const double omc = 1.0 - c[k];
      const int j = bin_of(omc, width, nb);
      const double phi = c[k] * y[k];
      b->n[k][j]++;
      b->omc[k][j] += omc;
      b->y[k][j] += y[k];
      b->y_sem[k][j] += y[k] * y[k];
      b->phi[k][j] += phi;
      b->phi_sem[k][j] += phi * phi;
    }
    if (w[0] > 0 && w[1] > 0 && isfinite(y[0]) && isfinite(y[1])) {
      const int j = bin_of(c1, width, nb);
      const double s = c[0] * y[0] + c[1] * y[1];
      b->nsum[j]++;
      b->c1sum[j] += c1;
      b->sum[j] += s;
      b->sum_sem[j] += s * s;
    }
  }
  for (int j = 0; j < nb; j++) {
    for (int k = 0; k < 2; k++) {
      const long n = b->n[k][j];
      if (n == 0) {
        b->omc[k][j] = b->y[k][j] = b->phi[k][j] = b->y_sem[k][j] = b->phi_sem[k][j] = NAN;
        continue;
      }
      const double m = b->y[k][j] / (double)n, mp = b->phi[k][j] / (double)n;
      const double vy = n > 1 ? fmax(0.0, (b->y_sem[k][j] - (double)n * m * m) / (double)(n - 1)) : NAN;
      const double vp = n > 1 ? fmax(0.0, (b->phi_sem[k][j] - (double)n * mp * mp) / (double)(n - 1)) : NAN;
      b->omc[k][j] /= (double)n;
      b->y[k][j] = m;
      b->phi[k][j] = mp;
      b->y_sem[k][j] = sqrt(vy / (double)n);
      b->phi_sem[k][j] = sqrt(vp / (double)n);
    }
    const long n = b->nsum[j];
    if (n == 0) {
      b->c1sum[j] = b->sum[j] = b->sum_sem[j] = NAN;
    } else {
      const double m = b->sum[j] / (double)n;
      const double v = n > 1 ? fmax(0.0, (b->sum_sem[j] - (double)n * m * m) / (double)(n - 1)) : NAN;
      b->c1sum[j] /= (double)n;
      b->sum[j] = m;
      b->sum_sem[j] = sqrt(v / (double)n);
    }
  }
  return SF_OK;
}

/* ---- regression ---- */

static sf_status run_robust(const gsl_multifit_robust_type *T, const gsl_matrix *X, const gsl_vector *y, double tune,
                            gsl_vector *c, gsl_matrix *cov, gsl_multifit_robust_workspace **wout, int *gslst) {
  const size_t n = X->size1, p = X->size2;
  gsl_multifit_robust_workspace *w = gsl_multifit_robust_alloc(T, n, p);
  if (!w) return SF_ERROR(SF_ENOMEM, "out of memory (robust regression workspace)");
  if (T != gsl_multifit_robust_ols && tune > 0) gsl_multifit_robust_tune(tune, w);
  gsl_multifit_robust_maxiter(200, w);
  *gslst = gsl_multifit_robust(X, y, c, cov, w);
  *wout = w;
  if (*gslst != GSL_SUCCESS && *gslst != GSL_EMAXITER) {
    const sf_status st = SF_ERROR(SF_ENUMERIC, "%s regression of %zu points failed: %s", gsl_multifit_robust_name(w), n,
                                  gsl_strerror(*gslst));
    gsl_multifit_robust_free(w);
    *wout = NULL;
    return st;
  }
  return SF_OK;
}

sf_status sf_analysis_regress(const double *X, const double *y, const double *wt, size_t n, int p, double tune,
                              sf_analysis_reg *out) {
  memset(out, 0, sizeof *out);
  out->p = p;
  out->n = n;
  for (int k = 0; k < 3; k++) out->c[k] = out->se[k] = out->ols_c[k] = out->ols_se[k] = NAN;
  if (p < 1 || p > 3) return SF_ERROR(SF_EINVAL, "regression with %d coefficients (1 to 3 supported)", p);
  if (n <= (size_t)p) return SF_ERROR(SF_EINVAL, "regression needs more than %d points, got %zu", p, n);
  gsl_error_handler_t *old = gsl_set_error_handler_off();
  sf_status st = SF_OK;
  gsl_matrix *Xm = gsl_matrix_alloc(n, (size_t)p);
  gsl_vector *yv = gsl_vector_alloc(n), *c = gsl_vector_alloc((size_t)p);
  gsl_matrix *cov = gsl_matrix_alloc((size_t)p, (size_t)p);
  gsl_multifit_robust_workspace *w = NULL;
  if (!Xm || !yv || !c || !cov) {
    st = SF_ERROR(SF_ENOMEM, "out of memory (regression of %zu points)", n);
    goto done;
  }
  double sw = 0.0;
  for (size_t i = 0; i < n; i++) {
    const double s = wt ? sqrt(wt[i]) : 1.0;
    sw += wt ? wt[i] : 1.0;
    for (int k = 0; k < p; k++) gsl_matrix_set(Xm, i, (size_t)k, s * X[i * (size_t)p + (size_t)k]);
    gsl_vector_set(yv, i, s * y[i]);
  }
  /* ordinary least squares first, for comparison */
  int gst;
  st = run_robust(gsl_multifit_robust_ols, Xm, yv, 0.0, c, cov, &w, &gst);
  if (st != SF_OK) goto done;
  for (int k = 0; k < p; k++) {
    out->ols_c[k] = gsl_vector_get(c, (size_t)k);
    out->ols_se[k] = sqrt(gsl_matrix_get(cov, (size_t)k, (size_t)k));
  }
  gsl_multifit_robust_free(w);
  w = NULL;
  st = run_robust(gsl_multifit_robust_bisquare, Xm, yv, tune, c, cov, &w, &gst);
  if (st != SF_OK) goto done;
  out->converged = gst == GSL_SUCCESS;
  {
    const gsl_multifit_robust_stats s = gsl_multifit_robust_statistics(w);
    out->sigma = s.sigma;
    out->rsq = s.Rsq;
    out->iterations = (int)s.numit;
    double ss = 0.0;
    for (size_t i = 0; i < n; i++) {
      if (gsl_vector_get(s.weights, i) < 0.5) out->downweighted++;
      const double r = gsl_vector_get(s.r, i); /* scaled by sqrt(w): r^2 = w (y - Xc)^2 */
      ss += r * r;
    }
    out->rmse = sw > 0 ? sqrt(ss / sw) : NAN;
  }
  for (int k = 0; k < p; k++) {
    out->c[k] = gsl_vector_get(c, (size_t)k);
    for (int m = 0; m < p; m++) out->cov[k][m] = gsl_matrix_get(cov, (size_t)k, (size_t)m);
    out->se[k] = sqrt(out->cov[k][k]);
  }
  for (int k = 0; k < p; k++)
    if (!isfinite(out->c[k])) {
      st = SF_ERROR(SF_ENUMERIC, "robust regression of %zu points gave a non-finite coefficient", n);
      break;
    }
done:
  if (w) gsl_multifit_robust_free(w);
  gsl_matrix_free(Xm);
  gsl_vector_free(yv);
  gsl_vector_free(c);
  gsl_matrix_free(cov);
  gsl_set_error_handler(old);
  return st;
}

/* ---- linear and quadratic fits ---- */

/* Rows of one fit: design matrix (n x p), magnitudes, weights. */
typedef struct rows {
  size_t n, cap;
  int p;
  double *X, *y, *w;
} rows;

static sf_status rows_add(rows *r, const double *x, double y, double w) {
  if (r->n == r->cap) {
    size_t nc = r->cap ? 2 * r->cap : 256;
    double *X = realloc(r->X, nc * (size_t)r->p * sizeof(double));
    if (X) r->X = X;
    double *yy = realloc(r->y, nc * sizeof(double));
    if (yy) r->y = yy;
    double *ww = realloc(r->w, nc * sizeof(double));
    if (ww) r->w = ww;
    if (!X || !yy || !ww) return SF_ERROR(SF_ENOMEM, "out of memory");
    r->cap = nc;
  }
  for (int k = 0; k < r->p; k++) r->X[r->n * (size_t)r->p + (size_t)k] = x[k];
  r->y[r->n] = y;
  r->w[r->n] = w;
  r->n++;
  return SF_OK;
}

static void rows_free(rows *r) {
  free(r->X);
  free(r->y);
  free(r->w);
  memset(r, 0, sizeof *r);
}

static const char *species_name(const sf_analysis_data *d, int k) {
  if (d->mode == SF_ANALYSIS_SIZE) return k == 0 ? "small (sinking)" : "large (rising)";
  return k == 0 ? "heavy (sinking)" : "light (rising)";
}

/* Describe the inputs for "too few points" messages. */
static void inputs_text(const sf_analysis_data *d, char *buf, size_t n) {
  size_t l = 0;
  for (int f = 0; f < d->nfiles; f++)
    for (const char *s = f ? ", " : "", *t = d->files[f].path; *s || *t; (*s ? s++ : t++))
      if (l + 1 < n) buf[l++] = *s ? *s : *t;
  buf[l] = 0;
}

static sf_status too_few(const sf_analysis_data *d, const char *what, size_t got, size_t need) {
  char in[512];
  inputs_text(d, in, sizeof in);
  return SF_ERROR(SF_EINVAL, "too few points for the %s: %zu usable flowing bins, need at least %zu (inputs: %s)", what,
                  got, need, in);
}

static double mean_ds(const sf_analysis_data *d, const int *use_file) {
  double s = 0.0, w = 0.0;
  for (int f = 0; f < d->nfiles; f++)
    if (!use_file || use_file[f]) {
      s += d->files[f].d_s * (double)d->files[f].kept;
      w += (double)d->files[f].kept;
    }
  return w > 0 ? s / w : NAN;
}

static double mean_ratio(const sf_analysis_data *d) {
  double s = 0.0, w = 0.0;
  for (int f = 0; f < d->nfiles; f++) {
    s += (d->mode == SF_ANALYSIS_SIZE ? d->files[f].R : d->files[f].R_D) * (double)d->files[f].kept;
    w += (double)d->files[f].kept;
  }
  return w > 0 ? s / w : NAN;
}

sf_status sf_analysis_fit_linear(const sf_analysis_data *d, const sf_analysis_opts *o, sf_analysis_linear *lin) {
  memset(lin, 0, sizeof *lin);
  int *use = calloc((size_t)(d->nfiles > 0 ? d->nfiles : 1), sizeof *use);
  if (!use) return SF_ERROR(SF_ENOMEM, "out of memory");
  int nuse = 0;
  for (int f = 0; f < d->nfiles; f++) {
    use[f] = o->linear_all || fabs(d->files[f].c_inlet - 0.5) < 1e-6;
    nuse += use[f];
  }
  lin->all = o->linear_all;
  if (nuse == 0) {
    sf_log(SF_LOG_WARN, "no input has c_inlet = 0.5: the linear fit uses all inputs");
    for (int f = 0; f < d->nfiles; f++) use[f] = 1;
    lin->all = 1;
  }
  rows both = {.p = 1}, one[2] = {{.p = 1}, {.p = 1}};
  sf_status st = SF_OK;
  for (size_t i = 0; i < d->n && st == SF_OK; i++) {
    if (!use[d->file[i]]) continue;
    const double c1 = d->c1[i];
    if (d->wt1[i] > 0 && isfinite(d->y1[i])) {
      const double x = 1.0 - c1;
      st = rows_add(&both, &x, -d->y1[i], d->wt1[i]);
      if (st == SF_OK) st = rows_add(&one[0], &x, -d->y1[i], d->wt1[i]);
    }
    if (st == SF_OK && d->wt2[i] > 0 && isfinite(d->y2[i])) {
      const double x = c1;
      st = rows_add(&both, &x, d->y2[i], d->wt2[i]);
      if (st == SF_OK) st = rows_add(&one[1], &x, d->y2[i], d->wt2[i]);
    }
  }
  if (st == SF_OK && both.n < SF_ANALYSIS_MIN_POINTS) st = too_few(d, "linear fit", both.n, SF_ANALYSIS_MIN_POINTS);
  if (st == SF_OK) st = sf_analysis_regress(both.X, both.y, both.w, both.n, 1, o->tune, &lin->reg);
  if (st == SF_OK) {
    lin->n = both.n;
    lin->S_prime = lin->reg.c[0];
    lin->S_prime_se = lin->reg.se[0];
    lin->S_prime_sink = lin->S_prime_sink_se = lin->S_prime_rise = lin->S_prime_rise_se = NAN;
    for (int k = 0; k < 2 && st == SF_OK; k++) {
      if (one[k].n <= 2) continue;
      sf_analysis_reg r;
      st = sf_analysis_regress(one[k].X, one[k].y, one[k].w, one[k].n, 1, o->tune, &r);
      if (st != SF_OK) break;
      if (k == 0) {
        lin->S_prime_sink = r.c[0];
        lin->S_prime_sink_se = r.se[0];
      } else {
        lin->S_prime_rise = r.c[0];
        lin->S_prime_rise_se = r.se[0];
      }
    }
  }
  if (st == SF_OK) {
    const double ds = mean_ds(d, use), ratio = mean_ratio(d);
    lin->S = lin->S_prime * ds;
    lin->S_se = lin->S_prime_se * ds;
    lin->C_ref = d->mode == SF_ANALYSIS_SIZE ? SF_ANALYSIS_C_SIZE : SF_ANALYSIS_C_DENSITY;
    lin->S_ref = lin->C_ref * ds * log(ratio);
    lin->C = ratio > 1.0 ? lin->S_prime / log(ratio) : NAN;
  }
  rows_free(&both);
  rows_free(&one[0]);
  rows_free(&one[1]);
  free(use);
  return st;
}

void sf_analysis_flux_peak(double A, double B, double *c_peak, double *phi_max) {
  double r[2];
  const int nr = gsl_poly_solve_quadratic(-3.0 * B, 2.0 * (B - A), A, &r[0], &r[1]);
  double best_c = 0.5, best = 0.5 * 0.5 * (A + 0.5 * B);
  int have = 0;
  double abs_c = best_c, abs_best = fabs(best);
  for (int k = 0; k < nr; k++) {
    const double c = r[k];
    if (!(c >= 0.0 && c <= 1.0)) continue;
    const double phi = c * (1.0 - c) * (A + B * c);
    if (!have || phi > best) {
      best = phi;
      best_c = c;
    }
    if (!have || fabs(phi) > abs_best) {
      abs_best = fabs(phi);
      abs_c = c;
    }
    have = 1;
  }
  if (!have) { /* Phi identically zero (A = B = 0) */
    *c_peak = 0.5;
    *phi_max = 0.0;
    return;
  }
  if (best > 0.0) {
    *c_peak = best_c;
    *phi_max = best;
  } else {
    *c_peak = abs_c;
    *phi_max = abs_c * (1.0 - abs_c) * (A + B * abs_c);
  }
}

/* Delta-method standard error of g(A, B) from the 2 x 2 covariance. */
static double delta_se(double (*g)(double, double), double A, double B, const sf_analysis_reg *r) {
  const double(*cov)[3] = r->cov;
  const double hA = 1e-6 * fmax(1.0, fabs(A)), hB = 1e-6 * fmax(1.0, fabs(B));
  const double gA = (g(A + hA, B) - g(A - hA, B)) / (2 * hA);
  const double gB = (g(A, B + hB) - g(A, B - hB)) / (2 * hB);
  const double v = gA * gA * cov[0][0] + 2 * gA * gB * cov[0][1] + gB * gB * cov[1][1];
  return v >= 0 ? sqrt(v) : NAN;
}

static double g_cpeak(double A, double B) {
  double c, p;
  sf_analysis_flux_peak(A, B, &c, &p);
  return c;
}
static double g_phimax(double A, double B) {
  double c, p;
  sf_analysis_flux_peak(A, B, &c, &p);
  return p;
}
static double g_kappa(double A, double B) { return -B / A; }

sf_status sf_analysis_fit_quadratic(const sf_analysis_data *d, const sf_analysis_opts *o, const sf_analysis_bins *b,
                                    sf_analysis_quad *q) {
  memset(q, 0, sizeof *q);
  rows sp[2] = {{.p = 2}, {.p = 2}}, joint = {.p = 2};
  sf_status st = SF_OK;
  for (size_t i = 0; i < d->n && st == SF_OK; i++) {
    const double c1 = d->c1[i];
    if (d->wt1[i] > 0 && isfinite(d->y1[i])) {
      const double x = 1.0 - c1;
      const double r[2] = {x, x * x}, rj[2] = {x, x * (1.0 - x)};
      st = rows_add(&sp[0], r, -d->y1[i], d->wt1[i]);
      if (st == SF_OK) st = rows_add(&joint, rj, -d->y1[i], d->wt1[i]);
    }
    if (st == SF_OK && d->wt2[i] > 0 && isfinite(d->y2[i])) {
      const double x = c1;
      const double r[2] = {x, x * x};
      st = rows_add(&sp[1], r, d->y2[i], d->wt2[i]);
      if (st == SF_OK) st = rows_add(&joint, r, d->y2[i], d->wt2[i]);
    }
  }
  for (int k = 0; k < 2 && st == SF_OK; k++)
    if (sp[k].n < SF_ANALYSIS_MIN_POINTS) {
      char what[96];
      snprintf(what, sizeof what, "quadratic fit of the %s species", species_name(d, k));
      st = too_few(d, what, sp[k].n, SF_ANALYSIS_MIN_POINTS);
    }
  if (st == SF_OK) st = sf_analysis_regress(sp[0].X, sp[0].y, sp[0].w, sp[0].n, 2, o->tune, &q->sink);
  if (st == SF_OK) st = sf_analysis_regress(sp[1].X, sp[1].y, sp[1].w, sp[1].n, 2, o->tune, &q->rise);
  if (st == SF_OK) st = sf_analysis_regress(joint.X, joint.y, joint.w, joint.n, 2, o->tune, &q->joint);
  rows_free(&sp[0]);
  rows_free(&sp[1]);
  rows_free(&joint);
  if (st != SF_OK) return st;

  q->A_l = q->rise.c[0];
  q->B_l = q->rise.c[1];
  q->A_s = q->sink.c[0];
  q->B_s = q->sink.c[1];
  q->A_s_pred = q->A_l + q->B_l;
  q->B_s_pred = -q->B_l;
  const double var_pred = q->rise.cov[0][0] + q->rise.cov[1][1] + 2 * q->rise.cov[0][1];
  q->dA = q->A_s - q->A_s_pred;
  q->dB = q->B_s - q->B_s_pred;
  q->dA_se = sqrt(q->sink.cov[0][0] + fmax(var_pred, 0.0));
  q->dB_se = sqrt(q->sink.cov[1][1] + q->rise.cov[1][1]);
  sf_analysis_flux_peak(q->A_l, q->B_l, &q->cs_peak, &q->phi_max);
  q->cs_peak_se = delta_se(g_cpeak, q->A_l, q->B_l, &q->rise);
  q->phi_max_se = delta_se(g_phimax, q->A_l, q->B_l, &q->rise);
  q->phi_half = 0.25 * (q->A_l + 0.5 * q->B_l);
  /* the sinking species' flux c_s (1 - c_s)[A_s + B_s (1 - c_s)] = c (1 - c)[(A_s + B_s) - B_s c] */
  sf_analysis_flux_peak(q->A_s + q->B_s, -q->B_s, &q->cs_peak_sink, &q->phi_max_sink);
  q->beta = q->A_l;
  q->kappa = q->A_l != 0.0 ? -q->B_l / q->A_l : NAN;
  q->kappa_se = q->A_l != 0.0 ? delta_se(g_kappa, q->A_l, q->B_l, &q->rise) : NAN;
  q->sum_max_abs = q->sum_rms = NAN;
  if (b) {
    double mx = 0.0, ss = 0.0;
    int nb = 0;
    for (int j = 0; j < b->nb; j++)
      if (b->nsum[j] > 0) {
        mx = fmax(mx, fabs(b->sum[j]));
        ss += b->sum[j] * b->sum[j];
        nb++;
      }
    if (nb > 0) {
      q->sum_max_abs = mx;
      q->sum_rms = sqrt(ss / nb);
    }
  }
  sf_an_check_quadratic(d, q);
  return SF_OK;
}
