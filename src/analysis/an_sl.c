/* The Savage-Lun (1988) kinetic-sieving model as written in the paper's section III, eqs. (1)-(3):
 *
 *   w_p,s = d_l gammadot [-1/(1 + eta r^3)] (w*_s - w*_l),  w_p,l = d_l gammadot [eta r^3/(1 + eta r^3)] (w*_s - w*_l)
 *   w*_i  = G [Ebar - E_m + 1 + a_i] exp[-(a_i - E_m)/(Ebar - E_m)],
 *           a_s = (1 + eta) r/(1 + eta r), a_l = (1 + eta)/(1 + eta r)   (diameters over the number-mean diameter)
 *   G     = 4 k_LT^2 (M/N)(1 + eta r) / (pi (1 + eta) [(1 + eta)(1 + eta r^2)/(1 + eta r)^2 + (Ebar^2/k_av)(M/N)])
 *
 * with r = 1/R, eta = number ratio small/large = (c_s/c_l) R^3 and E_m = 2/sqrt(3) - 1. Since
 * eta r^3 = c_s/c_l the bracketed factors of eq. (1) are -(1 - c_s) and (1 - c_l), so
 * w_p,i = +-d_l gammadot (1 - c_i) f with f = w*_s - w*_l, and Phi_s + Phi_l = 0 identically.
 * Evaluation multiplies every ratio through by c_l (1 + eta -> c_l + c_s R^3, 1 + eta r ->
 * c_l + c_s R^2, 1 + eta r^2 -> c_l + c_s R), so c_s = 1 (eta = inf) is finite. Normalised by
 * d_s gammadot, as the DEM data are, eq. (1) carries a factor R = d_l/d_s (scale_ds = 0, the
 * default, as printed); scale_ds = 1 uses d_s gammadot instead (the paper's remark that eq. (1)
 * is eq. (2) of the introduction with f = w*_s - w*_l).
 *
 * Peak: grid of 400 intervals in c_s, then golden-section refinement. Fit: {Ebar, M/N, k_av}
 * (k_LT fixed) by gsl_multifit_nlinear (trust region, Levenberg-Marquardt, finite-difference
 * Jacobian) on unbounded u_k with p_k = lo_k + (hi_k - lo_k)/(1 + exp(-u_k)) (a smooth map onto
 * the bounds), from five starts; covariance sigma^2 (J^T J)^-1 in u mapped by the delta method
 * (dp/du = (hi - lo) s (1 - s)). Optional robustness: iteratively reweighted with bisquare
 * weights on the MAD scale of the residuals.
 *
 * References: Savage & Lun, J. Fluid Mech. 189 (1988) 311; the paper, section III and Fig. 5
 * caption (fitted parameters); ../shared/notes/models.md section 5. */
#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "an_internal.h"

#define SL_PI 3.14159265358979323846

static const double lo_b[3] = {SF_SL_EM, 0.5, 0.466};
static const double hi_b[3] = {1.0, 2.0, 0.765};

void sf_sl_params_paper(sf_sl_params *p) {
  p->Ebar = 0.477;
  p->MN = 0.781;
  p->kav = 0.466;
  p->klt = 1.0;
  p->scale_ds = 0;
}

void sf_sl_params_sl88(sf_sl_params *p) {
  p->Ebar = 0.701;
  p->MN = 0.6;
  p->kav = 0.712;
  p->klt = 1.0;
  p->scale_ds = 0;
}

sf_status sf_sl_params_check(const sf_sl_params *p) {
  if (!(p->Ebar > SF_SL_EM && p->Ebar <= 1.0))
    return SF_ERROR(SF_EINVAL, "Savage-Lun: Ebar = %g outside (E_m, 1] = (%.4f, 1] (the model is singular at E_m)",
                    p->Ebar, SF_SL_EM);
  if (!(p->MN >= 0.5 && p->MN <= 2.0)) return SF_ERROR(SF_EINVAL, "Savage-Lun: M/N = %g outside [0.5, 2]", p->MN);
  if (!(p->kav >= 0.466 && p->kav <= 0.765))
    return SF_ERROR(SF_EINVAL, "Savage-Lun: k_av = %g outside [0.466, 0.765]", p->kav);
  if (!(p->klt > 0 && isfinite(p->klt))) return SF_ERROR(SF_EINVAL, "Savage-Lun: k_LT = %g must be positive", p->klt);
  return SF_OK;
}

void sf_sl_eval(const sf_sl_params *p, double cs, double R, sf_sl_point *o) {
  const double cl = 1.0 - cs, r = 1.0 / R;
  const double D3 = cl + cs * R * R * R; /* c_l (1 + eta) */
  const double D2 = cl + cs * R * R;     /* c_l (1 + eta r) */
  const double D1 = cl + cs * R;         /* c_l (1 + eta r^2) */
  const double a_s = r * D3 / D2, a_l = D3 / D2;
  const double dE = p->Ebar - SF_SL_EM;
  o->eta = cl > 0 ? cs / cl * R * R * R : INFINITY;
  o->G = 4.0 * p->klt * p->klt * p->MN * (D2 / D3) / (SL_PI * (D3 * D1 / (D2 * D2) + p->Ebar * p->Ebar / p->kav * p->MN));
  o->ws_star = o->G * (dE + 1.0 + a_s) * exp(-(a_s - SF_SL_EM) / dE);
  o->wl_star = o->G * (dE + 1.0 + a_l) * exp(-(a_l - SF_SL_EM) / dE);
  o->f = o->ws_star - o->wl_star;
  if (isfinite(o->eta)) {
    const double er3 = o->eta * r * r * r;
    o->fac_s = -1.0 / (1.0 + er3);
    o->fac_l = er3 / (1.0 + er3);
  } else {
    o->fac_s = -0.0;
    o->fac_l = 1.0;
  }
  const double scale = p->scale_ds ? 1.0 : R;
  o->wp_s = -scale * cl * o->f;
  o->wp_l = scale * cs * o->f;
  o->phi_s = cs * o->wp_s;
  o->phi_l = cl * o->wp_l;
}

static double phi_l(const sf_sl_params *p, double c, double R) {
  sf_sl_point pt;
  sf_sl_eval(p, c, R, &pt);
  return pt.phi_l;
}

sf_status sf_sl_peak(const sf_sl_params *p, double R, double *cs_peak, double *phi_max) {
  enum { NG = 400 };
  int kb = 0;
  double best = -INFINITY;
  for (int k = 0; k <= NG; k++) {
    const double v = phi_l(p, (double)k / NG, R);
    if (!isfinite(v)) return SF_ERROR(SF_ENUMERIC, "Savage-Lun flux not finite at c_s = %g, R = %g", (double)k / NG, R);
    if (v > best) {
      best = v;
      kb = k;
    }
  }
  if (!(best > 0.0)) { /* R = 1 or a reversed model: no positive peak */
    *cs_peak = NAN;
    *phi_max = best > 0 ? best : 0.0;
    return SF_OK;
  }
  double a = (double)(kb > 0 ? kb - 1 : 0) / NG, b = (double)(kb < NG ? kb + 1 : NG) / NG;
  const double g = 0.5 * (sqrt(5.0) - 1.0);
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = phi_l(p, x1, R), f2 = phi_l(p, x2, R);
  for (int it = 0; it < 200 && b - a > 1e-12; it++) {
    if (f1 > f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = phi_l(p, x1, R);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = phi_l(p, x2, R);
    }
  }
  *cs_peak = 0.5 * (a + b);
  *phi_max = phi_l(p, *cs_peak, R);
  return SF_OK;
}

sf_status sf_sl_box_scan(const sf_sl_params *p, double R, int ne, int nm, int nk, sf_sl_box *box) {
  if (ne < 1 || nm < 2 || nk < 2) return SF_ERROR(SF_EINVAL, "Savage-Lun box scan needs ne >= 1, nm >= 2, nk >= 2");
  box->cs_peak_min = box->phi_max_min = INFINITY;
  box->cs_peak_max = box->phi_max_max = -INFINITY;
  for (int i = 1; i <= ne; i++)
    for (int j = 0; j < nm; j++)
      for (int k = 0; k < nk; k++) {
        sf_sl_params q = *p;
        q.Ebar = SF_SL_EM + (1.0 - SF_SL_EM) * i / ne;
        q.MN = 0.5 + 1.5 * j / (nm - 1);
        q.kav = 0.466 + (0.765 - 0.466) * k / (nk - 1);
        double c, f;
        SF_CHECK(sf_sl_peak(&q, R, &c, &f));
        if (!isfinite(c)) continue;
        if (c < box->cs_peak_min) {
          box->cs_peak_min = c;
          box->at_cs_min = q;
        }
        if (c > box->cs_peak_max) {
          box->cs_peak_max = c;
          box->at_cs_max = q;
        }
        if (f < box->phi_max_min) {
          box->phi_max_min = f;
          box->at_phi_min = q;
        }
        if (f > box->phi_max_max) {
          box->phi_max_max = f;
          box->at_phi_max = q;
        }
      }
  if (!isfinite(box->cs_peak_min)) box->cs_peak_min = box->cs_peak_max = box->phi_max_min = box->phi_max_max = NAN;
  return SF_OK;
}

/* ---- fit ---- */

typedef struct sl_rows {
  size_t n;
  double *c, *R, *y, *w, *rw; /* c_s, ratio, signed y, data weight, robust weight */
  int *sp;                    /* 0 sinking (small), 1 rising (large) */
  sf_sl_params base;
} sl_rows;

static double map_u(int k, double u) { return lo_b[k] + (hi_b[k] - lo_b[k]) / (1.0 + exp(-u)); }
static double unmap(int k, double v) {
  double s = (v - lo_b[k]) / (hi_b[k] - lo_b[k]);
  s = fmin(fmax(s, 1e-3), 1.0 - 1e-3);
  return log(s / (1.0 - s));
}

static void params_of(const sl_rows *r, const gsl_vector *u, sf_sl_params *p) {
  *p = r->base;
  p->Ebar = map_u(0, gsl_vector_get(u, 0));
  p->MN = map_u(1, gsl_vector_get(u, 1));
  p->kav = map_u(2, gsl_vector_get(u, 2));
}

static int sl_f(const gsl_vector *u, void *ctx, gsl_vector *f) {
  const sl_rows *r = ctx;
  sf_sl_params p;
  params_of(r, u, &p);
  for (size_t i = 0; i < r->n; i++) {
    sf_sl_point pt;
    sf_sl_eval(&p, r->c[i], r->R[i], &pt);
    const double m = r->sp[i] ? pt.wp_l : pt.wp_s;
    gsl_vector_set(f, i, sqrt(r->w[i] * r->rw[i]) * (r->y[i] - m));
  }
  return GSL_SUCCESS;
}

/* One trust-region solve from u0 (in place). */
static int sl_solve(sl_rows *r, gsl_vector *u, double *chisq, int *iters, gsl_matrix *cov_u) {
  gsl_multifit_nlinear_fdf fdf;
  memset(&fdf, 0, sizeof fdf);
  fdf.f = sl_f;
  fdf.df = NULL;
  fdf.fvv = NULL;
  fdf.n = r->n;
  fdf.p = 3;
  fdf.params = r;
  gsl_multifit_nlinear_parameters par = gsl_multifit_nlinear_default_parameters();
  gsl_multifit_nlinear_workspace *w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &par, r->n, 3);
  if (!w) return GSL_ENOMEM;
  int st = gsl_multifit_nlinear_init(u, &fdf, w);
  int info = 0;
  if (st == GSL_SUCCESS) st = gsl_multifit_nlinear_driver(300, 1e-10, 1e-10, 1e-12, NULL, NULL, &info, w);
  const gsl_vector *x = gsl_multifit_nlinear_position(w);
  gsl_vector_memcpy(u, x);
  const gsl_vector *res = gsl_multifit_nlinear_residual(w);
  gsl_blas_ddot(res, res, chisq);
  *iters = (int)gsl_multifit_nlinear_niter(w);
  if (cov_u) {
    gsl_matrix *J = gsl_multifit_nlinear_jac(w);
    if (gsl_multifit_nlinear_covar(J, 0.0, cov_u) != GSL_SUCCESS) gsl_matrix_set_all(cov_u, NAN);
  }
  gsl_multifit_nlinear_free(w);
  return st;
}

static int cmp_d(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Bisquare robust weights from the current residuals (MAD scale); returns the largest change. */
static double reweight(sl_rows *r, const gsl_vector *u, double tune, double *tmp) {
  sf_sl_params p;
  params_of(r, u, &p);
  for (size_t i = 0; i < r->n; i++) {
    sf_sl_point pt;
    sf_sl_eval(&p, r->c[i], r->R[i], &pt);
    const double m = r->sp[i] ? pt.wp_l : pt.wp_s;
    tmp[i] = sqrt(r->w[i]) * (r->y[i] - m);
  }
  double *a = tmp + r->n;
  for (size_t i = 0; i < r->n; i++) a[i] = fabs(tmp[i]);
  qsort(a, r->n, sizeof *a, cmp_d);
  const double med = r->n % 2 ? a[r->n / 2] : 0.5 * (a[r->n / 2 - 1] + a[r->n / 2]);
  const double s = med / 0.6745;
  double change = 0.0;
  for (size_t i = 0; i < r->n; i++) {
    const double z = s > 0 ? tmp[i] / (tune * s) : 0.0;
    const double wnew = fabs(z) < 1.0 ? (1 - z * z) * (1 - z * z) : 0.0;
    change = fmax(change, fabs(wnew - r->rw[i]));
    r->rw[i] = wnew;
  }
  return change;
}

/* The fit's rows: both species' w_p of every bin of d with a positive weight; the sum of the
 * weights. */
static double sl_rows_fill(const sf_analysis_data *d, sl_rows *r) {
  double sumw = 0.0;
  for (size_t i = 0; i < d->n; i++) {
    const double y[2] = {d->y1[i], d->y2[i]}, w[2] = {d->wt1[i], d->wt2[i]};
    for (int k = 0; k < 2; k++) {
      if (!(w[k] > 0) || !isfinite(y[k])) continue;
      r->c[r->n] = d->c1[i];
      r->R[r->n] = d->ratio[i];
      r->y[r->n] = y[k];
      r->w[r->n] = w[k];
      r->rw[r->n] = 1.0;
      r->sp[r->n] = k;
      sumw += w[k];
      r->n++;
    }
  }
  return sumw;
}

/* Covariance and standard errors of the parameters from sigma^2 (J^T J)^-1 of the mapped
 * parameters u (cov_u) through the logistic map's derivative; a parameter on its bound (the
 * map saturated) has no standard error. */
static void sl_fit_errors(sf_sl_fit *fit, size_t n, const gsl_vector *u, const gsl_matrix *cov_u, double chisq) {
  const double sigma2 = n > 3 ? chisq / (double)(n - 3) : NAN;
  double D[3];
  for (int k = 0; k < 3; k++) {
    const double s = 1.0 / (1.0 + exp(-gsl_vector_get(u, (size_t)k)));
    D[k] = (hi_b[k] - lo_b[k]) * s * (1.0 - s);
    fit->at_bound[k] = s < 1e-3 ? -1 : s > 1.0 - 1e-3 ? 1 : 0;
  }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) fit->cov[i][j] = D[i] * D[j] * sigma2 * gsl_matrix_get(cov_u, (size_t)i, (size_t)j);
  double *se[3] = {&fit->se_Ebar, &fit->se_MN, &fit->se_kav};
  for (int k = 0; k < 3; k++) *se[k] = fit->at_bound[k] ? NAN : sqrt(fit->cov[k][k]);
}

sf_status sf_sl_fit_data(const sf_analysis_data *d, const sf_analysis_opts *o, const sf_sl_params *p0, int robust,
                         sf_sl_fit *fit) {
  memset(fit, 0, sizeof *fit);
  if (d->mode != SF_ANALYSIS_SIZE)
    return SF_ERROR(SF_EINVAL, "the Savage-Lun model is a size-segregation model: the inputs are density-bidisperse");
  sl_rows r;
  memset(&r, 0, sizeof r);
  r.base = *p0;
  const size_t cap = 2 * d->n + 1;
  r.c = malloc(cap * sizeof(double));
  r.R = malloc(cap * sizeof(double));
  r.y = malloc(cap * sizeof(double));
  r.w = malloc(cap * sizeof(double));
  r.rw = malloc(cap * sizeof(double));
  r.sp = malloc(cap * sizeof(int));
  double *tmp = malloc(2 * cap * sizeof(double));
  gsl_vector *u = gsl_vector_alloc(3), *ubest = gsl_vector_alloc(3);
  gsl_matrix *cov = gsl_matrix_alloc(3, 3), *covbest = gsl_matrix_alloc(3, 3);
  sf_status st = SF_OK;
  gsl_error_handler_t *old = gsl_set_error_handler_off();
  if (!r.c || !r.R || !r.y || !r.w || !r.rw || !r.sp || !tmp || !u || !ubest || !cov || !covbest) {
    st = SF_ERROR(SF_ENOMEM, "out of memory (Savage-Lun fit of %zu points)", d->n);
    goto done;
  }
  const double sumw = sl_rows_fill(d, &r);
  if (r.n < 2 * SF_ANALYSIS_MIN_POINTS) {
    st = SF_ERROR(SF_EINVAL, "too few points for the Savage-Lun fit: %zu rows, need at least %d", r.n,
                  2 * SF_ANALYSIS_MIN_POINTS);
    goto done;
  }
  static const double starts[5][3] = {
      {0.477, 0.781, 0.466}, {0.701, 0.6, 0.712}, {0.58, 1.25, 0.615}, {0.3, 1.6, 0.5}, {0.9, 0.7, 0.74}};
  double best = INFINITY;
  int best_st = GSL_FAILURE, best_it = 0;
  for (int s = 0; s < 5; s++) {
    for (int k = 0; k < 3; k++) gsl_vector_set(u, (size_t)k, unmap(k, starts[s][k]));
    for (size_t i = 0; i < r.n; i++) r.rw[i] = 1.0;
    double chisq = INFINITY;
    int its = 0, gst = sl_solve(&r, u, &chisq, &its, cov), settled = 1;
    if (robust) {
      settled = 0;
      for (int irls = 0; irls < 30; irls++) {
        const double ch = reweight(&r, u, o->tune, tmp);
        int it2 = 0;
        gst = sl_solve(&r, u, &chisq, &it2, cov);
        its += it2;
        if (ch < 1e-4) {
          settled = 1;
          break;
        }
      }
    }
    fit->starts++;
    if (isfinite(chisq) && chisq < best) {
      best = chisq;
      best_st = gst;
      best_it = its;
      fit->irls_converged = settled;
      gsl_vector_memcpy(ubest, u);
      gsl_matrix_memcpy(covbest, cov);
    }
  }
  if (!isfinite(best)) {
    st = SF_ERROR(SF_ENUMERIC, "Savage-Lun fit failed from every start (%s)", gsl_strerror(best_st));
    goto done;
  }
  params_of(&r, ubest, &fit->p);
  fit->status = best_st;
  fit->iterations = best_it;
  fit->robust = robust;
  fit->n = r.n;
  fit->chisq = best;
  double sw = 0.0;
  if (robust) { /* the weights of the best start are gone: recompute them for the rmse */
    for (size_t i = 0; i < r.n; i++) r.rw[i] = 1.0;
    for (int it = 0; it < 30; it++)
      if (reweight(&r, ubest, o->tune, tmp) < 1e-4) break;
    for (size_t i = 0; i < r.n; i++) sw += r.w[i] * r.rw[i];
  } else {
    sw = sumw;
  }
  fit->rmse = sw > 0 ? sqrt(best / sw) : NAN;
  sl_fit_errors(fit, r.n, ubest, covbest, best);
  sf_an_check_sl(fit);
done:
  gsl_set_error_handler(old);
  free(r.c);
  free(r.R);
  free(r.y);
  free(r.w);
  free(r.rw);
  free(r.sp);
  free(tmp);
  gsl_vector_free(u);
  gsl_vector_free(ubest);
  gsl_matrix_free(cov);
  gsl_matrix_free(covbest);
  return st;
}
