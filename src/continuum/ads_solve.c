/* Advection–diffusion–segregation solver for the bounded heap (models.md section 6,
 * docs/continuum.md): parameters and their validation, the kinematics, and the finite-volume
 * solver, steady (marching in x) and transient (backward Euler in pseudo-time).
 *
 * Discretisation. Cells of dx = L/nx by dz = delta/nz; c[i*nz + j] is the cell average of
 * the sinking species in column i, row j (j = 0 at the bottom z = -delta). Volume fluxes
 * through the faces are the exact integrals of u and w over each face, so the discrete
 * velocity field is divergence-free to round-off and a uniform c is an exact solution.
 *  - x (advection only; streamwise diffusion is neglected): u >= 0, so the flux through a
 *    face is Qx times the upwind value (first order) or a MUSCL value limited by van Leer
 *    or van Albada (TVD, Sweby form c_i + psi(r)/2 (c_i - c_{i-1}), r the ratio of the
 *    downstream to the upstream difference). The steady problem is then
 *    parabolic in x: each column is a z-problem fed by the column on its left, solved by
 *    marching from x = 0. The TVD limiter, which looks one column downstream, is frozen
 *    from the previous sweep (steady, with Anderson acceleration of the sweeps) or time
 *    level (transient); sweeps repeat until c changes by less than tol. minmod is not
 *    offered: on its r < 1 branch the face value is the mean of c_i and the downstream
 *    c_{i+1}, central differencing, for which any marching iteration is neutral (it stalls,
 *    the "convergence hang-up" of non-differentiable limiters, Venkatakrishnan, AIAA Paper
 *    93-0880); both limiters offered are differentiable for r > 0.
 *  - z (implicit: one tridiagonal Newton solve per column): advection w c, segregation
 *    Phi(c) = -gammadot Ssc c (1-c) h(c) and diffusion. zscheme upwind: w c upwind and
 *    the two-point segregation flux -gammadot Ssc c_above (1 - c_below) H (small particles
 *    come from above, large from below). For h = A + B c, H = h(c_*), c_* = c_below when
 *    B < 0 and c_above otherwise, a monotone flux when A >= 0 and A + B >= 0. For the
 *    tabulated Savage-Lun h (cubic Hermite on 1025 points), H = hd(c_below) + hi(c_above)
 *    with h = hd + hi split into a non-increasing and a non-decreasing part (hi =
 *    int_0^c max(h', 0)), monotone by the same argument and identical to the polynomial
 *    choice when h is monotone. zscheme hybrid:
 *    central values at the faces where the cell Peclet number allows (Spalding's hybrid
 *    rule, checked with the smallest dbar so the switch does not depend on c), upwind
 *    elsewhere, and a second-order outflow value at z = -delta (linear extrapolation from
 *    the two bottom cells, limited smoothly so it stays in [0, 1], see bottom_value). Diffusion with D = C_D gammadot dbar(c)^2 uses the Kirchhoff transform
 *    Psi(c) = int_0^c dbar^2, flux -C_D gammadot (Psi(b) - Psi(a))/dz, monotone for any c.
 *  - Boundaries: c = c_inlet at x = 0; w = 0 and no segregation or diffusion flux at z = 0;
 *    no segregation or diffusion flux at z = -delta, where material leaves at w = -v_r
 *    carrying the deposited concentration c_dep; u = 0 at x = L.
 * Every face flux is computed once and used by both cells, so the sinking-species balance
 * fed = deposited (+ the zero flux at x = L) holds to the Newton tolerance.
 *
 * References: Fan, Schlick, Umbanhowar, Ottino & Lueptow, J. Fluid Mech. 741 (2014) 252
 * (the model and kinematics); Patankar, Numerical Heat Transfer and Fluid Flow (1980)
 * (hybrid scheme, marching of parabolic problems); Sweby, SIAM J. Numer. Anal. 21 (1984)
 * 995 (flux limiters); van Leer, J. Comput. Phys. 14 (1974) 361. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/analysis.h"
#include "segflux/continuum.h"

/* Tabulated segregation-flux shape h(c) for models that are not polynomials (Savage-Lun):
 * values and derivatives at ADS_TAB_N + 1 equally spaced c in [0, 1], cubic Hermite between
 * them, and the split h = hd + hi into a non-increasing part hd and a non-decreasing part
 * hi = int_0^c max(h', 0) that makes the two-point flux monotone (see face_flux). */
#define ADS_TAB_N 1024
typedef struct ads_tab {
  double h[ADS_TAB_N + 1], hp[ADS_TAB_N + 1];   /* h and dh/dc */
  double hi[ADS_TAB_N + 1], hip[ADS_TAB_N + 1]; /* hi and dhi/dc */
} ads_tab;

/* The flux shape f(c) = c (1 - c) h(c): h = A + B c (t == NULL) or the table t. */
typedef struct ads_shape {
  double A, B;
  const ads_tab *t;
} ads_shape;

/* Column problem: cell j has residual
 *   R_j = P_j c_j - S_j + G_{j+1} - G_j
 * with P, S the (frozen) x-advection and time terms and G_f the flux through z-face f
 * (f = 0 bottom, f = nz top). */
typedef struct ads_col {
  int nz;
  const double *P, *S;       /* nz */
  const double *wq;          /* nz+1: w dx (volume flux per unit span), NULL: zero */
  const double *segc;        /* nz+1: -Ssc gammadot dx at interior faces */
  const double *kap;         /* nz+1: K dx/dz at interior faces (K = C_D gammadot or D) */
  const unsigned char *cen;  /* nz+1: central (1) or upwind (0) at interior faces */
  int bottom_extrap;         /* second-order outflow value at the bottom face */
  ads_shape sh;              /* segregation flux shape */
  double p1, p2, p3;         /* Psi(c) = p1 c + p2 c^2 + p3 c^3 */
  int constrained;           /* closed column: last equation is sum_j c_j = mass */
  double mass;
} ads_col;

typedef struct ads_buf {
  double *R, *lo, *di, *up, *d, *ct, *cp, *dp, *al, *be;
} ads_buf;

struct sf_ads_work {
  double *Qx, *Fx;     /* (nx+1)*nz: x-face volume and species fluxes, face i at x = i dx */
  double *wq;          /* nx*(nz+1): w dx at the z-faces of each column */
  double *gz;          /* nx*(nz+1): gammadot at the z-faces of each column */
  double *cold, *psi;  /* nx*nz */
  double *P, *S, *segc, *kap, *xal, *xbe; /* column coefficients */
  unsigned char *cen;
  ads_buf b;
  double psimin;       /* min over c of Psi'(c) */
  double fpmax;        /* max over c in [0,1] of |d/dc c(1-c)h(c)| */
  ads_tab *tab;        /* Savage-Lun: the tabulated h(c); NULL otherwise */
  double p1, p2, p3;
};

void sf_ads_params_default(sf_ads_params *p) {
  memset(p, 0, sizeof *p);
  p->k = log(10.0);
  p->kind = SF_ADS_SIZE;
  p->seg = SF_ADS_SEG_LINEAR;
  p->A_l = NAN;
  p->B_l = NAN;
  sf_sl_params_paper(&p->sl);
  p->C_D = 0.042;
  p->nx = 200;
  p->nz = 50;
  p->xscheme = SF_ADS_X_TVD;
  p->limiter = SF_ADS_LIM_VANLEER;
  p->zscheme = SF_ADS_Z_HYBRID;
  p->mode = SF_ADS_STEADY;
  p->tol = 1e-12;
  p->max_sweeps = 500;
}

sf_status sf_ads_create(sf_ads **out) {
  *out = NULL;
  sf_ads *a = calloc(1, sizeof *a);
  if (!a) return SF_ERROR(SF_ENOMEM, "out of memory");
  sf_ads_params_default(&a->par);
  *out = a;
  return SF_OK;
}

static void buf_free(ads_buf *b) {
  sf_free(b->R);
  sf_free(b->lo);
  sf_free(b->di);
  sf_free(b->up);
  sf_free(b->d);
  sf_free(b->ct);
  sf_free(b->cp);
  sf_free(b->dp);
  sf_free(b->al);
  sf_free(b->be);
  memset(b, 0, sizeof *b);
}

static sf_status buf_alloc(ads_buf *b, int nz) {
  memset(b, 0, sizeof *b);
  double **arr[] = {&b->R, &b->lo, &b->di, &b->up, &b->d, &b->ct, &b->cp, &b->dp, &b->al, &b->be};
  for (size_t k = 0; k < sizeof arr / sizeof arr[0]; k++) {
    *arr[k] = sf_calloc((size_t)nz + 1, sizeof(double));
    if (!*arr[k]) {
      buf_free(b);
      return SF_ERROR(SF_ENOMEM, "out of memory (column work arrays, nz = %d)", nz);
    }
  }
  return SF_OK;
}

static void work_free(struct sf_ads_work *w) {
  if (!w) return;
  sf_free(w->Qx);
  sf_free(w->Fx);
  sf_free(w->wq);
  sf_free(w->gz);
  sf_free(w->cold);
  sf_free(w->psi);
  sf_free(w->P);
  sf_free(w->S);
  sf_free(w->segc);
  sf_free(w->kap);
  sf_free(w->xal);
  sf_free(w->xbe);
  sf_free(w->cen);
  free(w->tab);
  buf_free(&w->b);
  free(w);
}

void sf_ads_destroy(sf_ads **pa) {
  if (!pa || !*pa) return;
  sf_ads *a = *pa;
  work_free(a->w);
  sf_free(a->c);
  sf_free(a->c_dep);
  free(a);
  *pa = NULL;
}

/* ---- segregation flux shape f(c) = c (1 - c)(A + B c) and the diffusion transform ---- */

/* Cubic Hermite interpolation of the table (v, d) at c in [0, 1]; *dv receives the derivative. */
static inline double herm(const double *v, const double *d, double c, double *dv) {
  double t = c * ADS_TAB_N;
  int k = (int)t;
  if (k < 0) k = 0;
  if (k > ADS_TAB_N - 1) k = ADS_TAB_N - 1;
  t -= k;
  const double hstep = 1.0 / ADS_TAB_N, t2 = t * t, t3 = t2 * t;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  *dv = ((6 * t2 - 6 * t) * (v[k] - v[k + 1]) / hstep + (3 * t2 - 4 * t + 1) * d[k] + (3 * t2 - 2 * t) * d[k + 1]);
  return h00 * v[k] + h10 * hstep * d[k] + h01 * v[k + 1] + h11 * hstep * d[k + 1];
}

/* h(c) and h'(c). */
static inline double shape_h(const ads_shape *s, double c, double *hp) {
  if (!s->t) {
    *hp = s->B;
    return s->A + s->B * c;
  }
  return herm(s->t->h, s->t->hp, c, hp);
}

static inline double seg_f(const ads_shape *s, double c) {
  double hp;
  return c * (1.0 - c) * shape_h(s, c, &hp);
}
static inline double seg_fp(const ads_shape *s, double c) {
  double hp;
  const double h = shape_h(s, c, &hp);
  return (1.0 - 2.0 * c) * h + c * (1.0 - c) * hp;
}

static double seg_fpmax(const ads_shape *s) {
  if (!s->t) {
    const double A = s->A, B = s->B;
    double m = fmax(fabs(seg_fp(s, 0.0)), fabs(seg_fp(s, 1.0)));
    if (B != 0.0) {
      const double cs = (B - A) / (3.0 * B);
      if (cs > 0.0 && cs < 1.0) m = fmax(m, fabs(seg_fp(s, cs)));
    }
    return m;
  }
  double m = 0.0;
  for (int k = 0; k <= 4 * ADS_TAB_N; k++) m = fmax(m, fabs(seg_fp(s, (double)k / (4 * ADS_TAB_N))));
  return m;
}

/* Savage-Lun shape: Phi_sink = -gammadot d_s c (1 - c) h(c) with h = scale (w*_s - w*_l),
 * scale = R (eq. 1 with d_l gammadot) or 1 (d_s gammadot); sf_sl_eval gives f = w*_s - w*_l.
 * Refused when the sinking species would rise somewhere (h < 0) or the monotone split fails
 * (hd < 0), which does not happen over the paper's parameter box for R <= 3. */
static double sl_h(const sf_sl_params *p, double R, double c) {
  sf_sl_point pt;
  sf_sl_eval(p, c, R, &pt);
  return (p->scale_ds ? 1.0 : R) * pt.f;
}

static sf_status tab_build(const sf_sl_params *p, double R, ads_tab *t) {
  const int N = ADS_TAB_N;
  const double e = 1e-6;
  for (int k = 0; k <= N; k++) {
    const double c = (double)k / N;
    t->h[k] = sl_h(p, R, c);
    if (k == 0) t->hp[k] = (-3.0 * t->h[0] + 4.0 * sl_h(p, R, e) - sl_h(p, R, 2 * e)) / (2 * e);
    else if (k == N) t->hp[k] = (3.0 * t->h[N] - 4.0 * sl_h(p, R, 1 - e) + sl_h(p, R, 1 - 2 * e)) / (2 * e);
    else t->hp[k] = (sl_h(p, R, c + e) - sl_h(p, R, c - e)) / (2 * e);
    if (!isfinite(t->h[k]) || !isfinite(t->hp[k]))
      return SF_ERROR(SF_EINVAL, "continuum: the Savage-Lun segregation velocity is not finite at c_s = %g (R = %g)", c,
                      R);
    if (t->h[k] < 0.0)
      return SF_ERROR(SF_EINVAL,
                      "continuum: with these Savage-Lun parameters (Ebar %g, M/N %g, k_av %g, k_LT %g) small particles "
                      "rise at c_s = %g, R = %g (w*_s - w*_l = %g < 0); the model needs them to sink",
                      p->Ebar, p->MN, p->kav, p->klt, c, R, t->h[k]);
  }
  /* hi = int_0^c max(h', 0) dc by Simpson's rule per interval (h' at the midpoint by a
   * central difference), hip = max(h', 0) */
  t->hi[0] = 0.0;
  for (int k = 0; k <= N; k++) t->hip[k] = fmax(t->hp[k], 0.0);
  for (int k = 0; k < N; k++) {
    const double cm = (k + 0.5) / N;
    const double hm = fmax((sl_h(p, R, cm + e) - sl_h(p, R, cm - e)) / (2 * e), 0.0);
    t->hi[k + 1] = t->hi[k] + (t->hip[k] + 4.0 * hm + t->hip[k + 1]) / (6.0 * N);
  }
  for (int k = 0; k <= N; k++)
    if (t->h[k] - t->hi[k] < 0.0)
      return SF_ERROR(SF_EINVAL,
                      "continuum: the Savage-Lun segregation velocity for R = %g (Ebar %g, M/N %g, k_av %g) rises and "
                      "falls with c_s so strongly that the monotone flux splitting fails at c_s = %g",
                      R, p->Ebar, p->MN, p->kav, (double)k / N);
  return SF_OK;
}

/* Kirchhoff coefficients of Psi(c) = int_0^c dbar(s)^2 ds (or c for constant D) and the
 * smallest Psi'(c) on [0, 1]. */
static void psi_coeffs(const sf_ads_params *p, double *p1, double *p2, double *p3, double *pmin) {
  if (p->D > 0.0) {
    *p1 = 1.0;
    *p2 = *p3 = 0.0;
    *pmin = 1.0;
  } else if (p->kind == SF_ADS_SIZE) {
    const double e = p->d_s - p->d_l;
    *p1 = p->d_l * p->d_l;
    *p2 = p->d_l * e;
    *p3 = e * e / 3.0;
    *pmin = fmin(p->d_s, p->d_l) * fmin(p->d_s, p->d_l);
  } else {
    *p1 = p->d * p->d;
    *p2 = *p3 = 0.0;
    *pmin = *p1;
  }
}

/* ---- validation ---- */

#define BAD(...) SF_ERROR(SF_EINVAL, __VA_ARGS__)

static sf_status validate(const sf_ads_params *p) {
  if (!(p->L > 0.0) || !isfinite(p->L)) return BAD("continuum: [heap] L must be a length > 0 m (got %g)", p->L);
  if (!(p->delta > 0.0) || !isfinite(p->delta))
    return BAD("continuum: [heap] delta must be a length > 0 m (got %g)", p->delta);
  if (!(p->q > 0.0) || !isfinite(p->q)) return BAD("continuum: [heap] q must be > 0 m^2/s (got %g)", p->q);
  if (!(p->k > 0.0) || !(p->k <= 50.0)) return BAD("continuum: [heap] k must be in (0, 50] (got %g)", p->k);
  if (p->kin == SF_ADS_KIN_MEASURED && !p->kin_cg[0])
    return BAD("continuum: kinematics = measured needs the CG table of the run (--from CG.csv)");
  if (!(p->alpha >= 0.0 && p->alpha < 0.5 * 3.14159265358979323846))
    return BAD("continuum: [heap] alpha must be in [0, 90) degrees (got %g rad)", p->alpha);
  if (p->kind == SF_ADS_SIZE) {
    if (!(p->d_s > 0.0) || !isfinite(p->d_s)) return BAD("continuum: [species] d_s must be > 0 m (got %g)", p->d_s);
    if (!(p->d_l > p->d_s) || !isfinite(p->d_l))
      return BAD("continuum: [species] d_l must be larger than d_s = %g m (got %g)", p->d_s, p->d_l);
  } else if (p->kind == SF_ADS_DENSITY) {
    if (!(p->d > 0.0) || !isfinite(p->d)) return BAD("continuum: [species] d must be > 0 m (got %g)", p->d);
    if (!(p->rho_L > 0.0) || !isfinite(p->rho_L))
      return BAD("continuum: [species] rho_L must be > 0 kg/m^3 (got %g)", p->rho_L);
    if (!(p->rho_H > p->rho_L) || !isfinite(p->rho_H))
      return BAD("continuum: [species] rho_H must be larger than rho_L = %g kg/m^3 (got %g)", p->rho_L, p->rho_H);
  } else {
    return BAD("continuum: unknown species kind %d", (int)p->kind);
  }
  if (!(p->c_inlet >= 0.0 && p->c_inlet <= 1.0))
    return BAD("continuum: [species] c_inlet must be in [0, 1] (got %g)", p->c_inlet);
  switch (p->seg) {
    case SF_ADS_SEG_NONE: break;
    case SF_ADS_SEG_LINEAR:
      if (!(p->C >= 0.0) || !isfinite(p->C)) return BAD("continuum: [segregation] C must be >= 0 (got %g)", p->C);
      if (!(p->S >= 0.0) || !isfinite(p->S)) return BAD("continuum: [segregation] S must be >= 0 m (got %g)", p->S);
      break;
    case SF_ADS_SEG_QUADRATIC:
      if (!isfinite(p->A_l) || !isfinite(p->B_l))
        return BAD("continuum: the quadratic segregation velocity needs A_l and B_l ([segregation] A_l, B_l or fit)");
      if (!(p->A_l >= 0.0) || !(p->A_l + p->B_l >= 0.0))
        return BAD("continuum: [segregation] A_l = %g, B_l = %g: need A_l >= 0 and A_l + B_l >= 0 (the sinking species "
                   "must not rise: A_s = A_l + B_l >= 0)",
                   p->A_l, p->B_l);
      break;
    case SF_ADS_SEG_SL:
      if (p->kind != SF_ADS_SIZE)
        return BAD("continuum: the Savage-Lun segregation velocity is a kinetic-sieving model for size-bidisperse "
                   "mixtures; use linear or quadratic for kind = density");
      if (sf_sl_params_check(&p->sl) != SF_OK) return BAD("continuum: [segregation] %s", sf_error_message());
      break;
    default: return BAD("continuum: unknown segregation model %d", (int)p->seg);
  }
  if (!(p->D >= 0.0) || !isfinite(p->D)) return BAD("continuum: [diffusion] D must be >= 0 m^2/s (got %g)", p->D);
  if (p->D == 0.0 && (!(p->C_D > 0.0) || !isfinite(p->C_D)))
    return BAD("continuum: [diffusion] C_D must be > 0 (got %g)", p->C_D);
  if (p->nx < 2 || p->nx > 1000000) return BAD("continuum: [grid] nx must be an integer in [2, 1000000] (got %d)", p->nx);
  if (p->nz < 2 || p->nz > 100000) return BAD("continuum: [grid] nz must be an integer in [2, 100000] (got %d)", p->nz);
  if ((double)p->nx * (double)p->nz > 5e7)
    return BAD("continuum: [grid] nx * nz = %.0f cells is more than 5e7", (double)p->nx * (double)p->nz);
  if (p->xscheme != SF_ADS_X_UPWIND && p->xscheme != SF_ADS_X_TVD) return BAD("continuum: unknown x scheme");
  if (p->limiter != SF_ADS_LIM_VANLEER && p->limiter != SF_ADS_LIM_VANALBADA) return BAD("continuum: unknown limiter");
  if (p->zscheme != SF_ADS_Z_UPWIND && p->zscheme != SF_ADS_Z_HYBRID) return BAD("continuum: unknown z scheme");
  if (p->mode == SF_ADS_TRANSIENT) {
    if (!(p->dt > 0.0) || !isfinite(p->dt)) return BAD("continuum: [grid] dt must be > 0 s (got %g)", p->dt);
    if (!(p->t_end > 0.0) || !isfinite(p->t_end)) return BAD("continuum: [grid] t_end must be > 0 s (got %g)", p->t_end);
    if (p->t_end / p->dt > 1e8) return BAD("continuum: [grid] t_end/dt = %g steps is more than 1e8", p->t_end / p->dt);
  } else if (p->mode != SF_ADS_STEADY) {
    return BAD("continuum: unknown mode %d", (int)p->mode);
  }
  if (!(p->tol > 0.0)) return BAD("continuum: [grid] tol must be > 0 (got %g)", p->tol);
  if (p->max_sweeps < 1) return BAD("continuum: [grid] max_sweeps must be >= 1 (got %d)", p->max_sweeps);
  return SF_OK;
}

/* Segregation length and shape from the model. */
static void seg_shape(const sf_ads_params *p, double dref, double R, double *Ssc, double *A, double *B, double *Cu) {
  *Cu = 0.0;
  if (p->seg == SF_ADS_SEG_LINEAR) {
    *Cu = p->C > 0.0 ? p->C : (p->kind == SF_ADS_SIZE ? 0.26 : 0.081);
    *Ssc = p->S > 0.0 ? p->S : *Cu * dref * log(R);
    *A = 1.0;
    *B = 0.0;
  } else if (p->seg == SF_ADS_SEG_QUADRATIC) {
    *Ssc = dref;
    *A = p->A_l;
    *B = p->B_l;
  } else if (p->seg == SF_ADS_SEG_SL) {
    *Ssc = dref; /* h(c) is tabulated */
    *A = *B = NAN;
    (void)R;
  } else {
    *Ssc = 0.0;
    *A = 1.0;
    *B = 0.0;
  }
}

sf_status sf_ads_setup(sf_ads *a) {
  const sf_ads_params *p = &a->par;
  SF_CHECK(validate(p));
  work_free(a->w);
  a->w = NULL;
  sf_free(a->c);
  sf_free(a->c_dep);
  a->c = a->c_dep = NULL;
  a->ready = 0;

  const int nx = p->nx, nz = p->nz;
  a->dx = p->L / nx;
  a->dz = p->delta / nz;
  a->v_r = p->q / p->L;
  a->R = p->kind == SF_ADS_SIZE ? p->d_l / p->d_s : p->rho_H / p->rho_L;
  a->dref = p->kind == SF_ADS_SIZE ? p->d_s : p->d;
  seg_shape(p, a->dref, a->R, &a->Ssc, &a->A, &a->B, &a->C_used);

  struct sf_ads_work *w = calloc(1, sizeof *w);
  if (!w) return SF_ERROR(SF_ENOMEM, "out of memory");
  a->w = w;
  const size_t nf = (size_t)(nx + 1) * (size_t)nz, nc = (size_t)nx * (size_t)nz;
  w->Qx = sf_calloc(nf, sizeof(double));
  w->Fx = sf_calloc(nf, sizeof(double));
  const size_t nzf = (size_t)nx * ((size_t)nz + 1);
  w->wq = sf_calloc(nzf, sizeof(double));
  w->gz = sf_calloc(nzf, sizeof(double));
  w->cold = sf_calloc(nc, sizeof(double));
  w->psi = sf_calloc(nc, sizeof(double));
  w->P = sf_calloc((size_t)nz, sizeof(double));
  w->S = sf_calloc((size_t)nz, sizeof(double));
  w->segc = sf_calloc((size_t)nz + 1, sizeof(double));
  w->kap = sf_calloc((size_t)nz + 1, sizeof(double));
  w->xal = sf_calloc((size_t)nz, sizeof(double));
  w->xbe = sf_calloc((size_t)nz, sizeof(double));
  w->cen = sf_calloc((size_t)nz + 1, 1);
  a->c = sf_calloc(nc, sizeof(double));
  a->c_dep = sf_calloc((size_t)nx, sizeof(double));
  if (!w->Qx || !w->Fx || !w->wq || !w->gz || !w->cold || !w->psi || !w->P || !w->S || !w->segc || !w->kap ||
      !w->xal || !w->xbe || !w->cen || !a->c || !a->c_dep)
    return SF_ERROR(SF_ENOMEM, "out of memory (continuum grid %d x %d)", nx, nz);
  SF_CHECK(buf_alloc(&w->b, nz));

  /* Face integrals of the kinematics. E(z) = e^{k z/delta} at the z-faces z_f = -delta + f dz. */
  if (p->kin == SF_ADS_KIN_MEASURED) {
    SF_CHECK(sf_ads_kin_measured(p, w->Qx, w->wq, w->gz, &a->kin));
  } else {
    const double om = -expm1(-p->k); /* 1 - e^{-k} */
    double *E = w->b.ct;              /* scratch, nz+1 */
    for (int f = 0; f <= nz; f++) E[f] = exp(-p->k * (double)(nz - f) / nz);
    for (int i = 0; i <= nx; i++) {
      const double fx = (double)(nx - i) / nx; /* 1 - x_i/L, exactly 0 at x = L */
      for (int j = 0; j < nz; j++) w->Qx[(size_t)i * nz + j] = p->q * fx * (E[j + 1] - E[j]) / om;
    }
    for (int i = 0; i < nx; i++) {
      const double fxc = (nx - i - 0.5) / nx;
      for (int f = 0; f <= nz; f++) {
        w->wq[(size_t)i * (nz + 1) + f] = a->dx * (p->q / p->L) * (E[f] - 1.0) / om;
        w->gz[(size_t)i * (nz + 1) + f] = fxc * (p->k * p->k * p->q / (p->delta * p->delta) * E[f] / om);
      }
    }
  }
  if (p->seg == SF_ADS_SEG_SL) {
    w->tab = malloc(sizeof *w->tab);
    if (!w->tab) return SF_ERROR(SF_ENOMEM, "out of memory");
    SF_CHECK(tab_build(&p->sl, a->R, w->tab));
  }
  const ads_shape sh = {a->A, a->B, w->tab};
  w->fpmax = seg_fpmax(&sh);
  psi_coeffs(p, &w->p1, &w->p2, &w->p3, &w->psimin);

  /* Non-dimensional groups (docs/continuum.md): Lambda with the S of an equivalent linear
   * model at c = 1/2, Pe with D at the mean shear rate k q/(2 delta^2) and dbar(c_inlet). */
  double hp_half;
  const double Seq = p->seg == SF_ADS_SEG_NONE ? 0.0 : a->Ssc * shape_h(&sh, 0.5, &hp_half);
  a->Lambda = Seq * p->L / (p->delta * p->delta);
  const double gbar = p->k * p->q / (2.0 * p->delta * p->delta);
  a->Pe = 2.0 * p->q * p->delta / (sf_ads_diffusivity(a, gbar, p->c_inlet) * p->L);

  for (size_t n = 0; n < nc; n++) a->c[n] = p->c_inlet;
  for (int i = 0; i < nx; i++) a->c_dep[i] = p->c_inlet;
  a->ready = 1;
  return SF_OK;
}

/* ---- kinematics ---- */

double sf_ads_u(const sf_ads *a, double x, double z) {
  const sf_ads_params *p = &a->par;
  return p->k * p->q / p->delta * (1.0 - x / p->L) * exp(p->k * z / p->delta) / -expm1(-p->k);
}

double sf_ads_w(const sf_ads *a, double z) {
  const sf_ads_params *p = &a->par;
  return p->q / p->L * expm1(p->k * z / p->delta) / -expm1(-p->k);
}

double sf_ads_gammadot(const sf_ads *a, double x, double z) { return a->par.k / a->par.delta * sf_ads_u(a, x, z); }

double sf_ads_diffusivity(const sf_ads *a, double gammadot, double c) {
  const sf_ads_params *p = &a->par;
  if (p->D > 0.0) return p->D;
  const double db = p->kind == SF_ADS_SIZE ? c * p->d_s + (1.0 - c) * p->d_l : p->d;
  return p->C_D * gammadot * db * db;
}

void sf_ads_wp(const sf_ads *a, double gammadot, double c, double *wp_sink, double *wp_rise) {
  /* Phi_sink = c wp_sink = -gammadot Ssc c (1-c)(A + B c) = -(1-c) wp_rise. For the
   * quadratic model this is wp_l = d_s gammadot [A_l + B_l (1 - c_l)](1 - c_l) and
   * wp_s = -d_s gammadot [A_s + B_s (1 - c_s)](1 - c_s), A_s = A_l + B_l, B_s = -B_l. */
  const double g = a->par.seg == SF_ADS_SEG_NONE ? 0.0 : gammadot * a->Ssc;
  const ads_shape sh = {a->A, a->B, a->w ? a->w->tab : NULL};
  double hp;
  const double h = shape_h(&sh, c, &hp);
  *wp_sink = -g * (1.0 - c) * h;
  *wp_rise = g * c * h;
}

void sf_ads_cell_kin(const sf_ads *a, int i, int j, double *u, double *w, double *gd) {
  const int nz = a->par.nz;
  const double *Qx = a->w->Qx, *wq = a->w->wq + (size_t)i * (nz + 1), *gz = a->w->gz + (size_t)i * (nz + 1);
  *u = 0.5 * (Qx[(size_t)i * nz + j] + Qx[(size_t)(i + 1) * nz + j]) / a->dz;
  *w = 0.5 * (wq[j] + wq[j + 1]) / a->dx;
  *gd = 0.5 * (gz[j] + gz[j + 1]);
}

/* ---- one column: residual, Jacobian, Newton ---- */

static inline double psi_of(const ads_col *cl, double c) { return c * (cl->p1 + c * (cl->p2 + c * cl->p3)); }
static inline double psi_d(const ads_col *cl, double c) { return cl->p1 + c * (2.0 * cl->p2 + 3.0 * cl->p3 * c); }

/* Flux through interior face f between a (below) and b (above), and its derivatives. */
static inline void face_flux(const ads_col *cl, int f, double a, double b, double *G, double *Ga, double *Gb) {
  const double wq = cl->wq ? cl->wq[f] : 0.0, sc = cl->segc[f], kp = cl->kap[f];
  double g, ga, gb;
  if (cl->cen[f]) {
    const double m = 0.5 * (a + b), fp = seg_fp(&cl->sh, m);
    g = wq * m + sc * seg_f(&cl->sh, m);
    ga = gb = 0.5 * (wq + sc * fp);
  } else {
    if (wq >= 0.0) {
      g = wq * a;
      ga = wq;
      gb = 0.0;
    } else {
      g = wq * b;
      ga = 0.0;
      gb = wq;
    }
    const double A = cl->sh.A, B = cl->sh.B;
    if (cl->sh.t) { /* b (1 - a) H, H = hd(a) + hi(b): monotone since hd' <= 0 <= hi', hd, hi >= 0 */
      const ads_tab *t = cl->sh.t;
      double hpa, hda_p, hib_p;
      const double ha = herm(t->h, t->hp, a, &hpa), hia = herm(t->hi, t->hip, a, &hda_p);
      const double hib = herm(t->hi, t->hip, b, &hib_p);
      hda_p = hpa - hda_p; /* hd' = h' - hi' */
      const double H = ha - hia + hib;
      g += sc * b * (1.0 - a) * H;
      ga += sc * b * (-H + (1.0 - a) * hda_p);
      gb += sc * (1.0 - a) * (H + b * hib_p);
    } else if (B < 0.0) { /* b (1 - a)(A + B a) */
      g += sc * b * (1.0 - a) * (A + B * a);
      ga += sc * b * (B * (1.0 - 2.0 * a) - A);
      gb += sc * (1.0 - a) * (A + B * a);
    } else { /* b (1 - a)(A + B b) */
      g += sc * b * (1.0 - a) * (A + B * b);
      ga += -sc * b * (A + B * b);
      gb += sc * (1.0 - a) * (A + 2.0 * B * b);
    }
  }
  g -= kp * (psi_of(cl, b) - psi_of(cl, a));
  ga += kp * psi_d(cl, a);
  gb -= kp * psi_d(cl, b);
  *G = g;
  *Ga = ga;
  *Gb = gb;
}

/* Outflow value at the bottom face (z = -delta) and its derivatives. zscheme hybrid: the
 * second-order extrapolation c_0 + a, a = (c_0 - c_1)/2, limited towards the bound the
 * profile heads for (1 when a > 0, 0 when a < 0), b = (bound - c_0)/2, by the harmonic
 * form a b/(a + b): that is a - a^2/b + ... (second order where b is O(1)), keeps c_b
 * strictly between c_0 and (c_0 + bound)/2, and keeps dc_b/dc_0 in [1/2, 3/2], so the
 * outflow always depends on c_0 (a hard clip would make the last column, which has no
 * other sink, singular). */
static inline double bottom_value(const ads_col *cl, const double *c, double *d0, double *d1) {
  if (cl->bottom_extrap && cl->nz >= 2) {
    const double a = 0.5 * (c[0] - c[1]);
    if (a == 0.0) {
      *d0 = 1.5;
      *d1 = -0.5;
      return c[0];
    }
    const double b = 0.5 * ((a > 0.0 ? 1.0 : 0.0) - c[0]);
    if (a * b > 0.0) {
      const double s = a + b, ra = b * b / (s * s), rb = a * a / (s * s);
      *d0 = 1.0 + 0.5 * ra - 0.5 * rb;
      *d1 = -0.5 * ra;
      return c[0] + a * b / s;
    }
    /* c_0 at (or by round-off beyond) the bound */
  }
  *d0 = 1.0;
  *d1 = 0.0;
  return c[0];
}

/* Residual and tridiagonal Jacobian at c; returns max_j |R_j / J_jj|. */
static double col_eval(const ads_col *cl, const double *c, ads_buf *b) {
  const int nz = cl->nz;
  double *R = b->R, *lo = b->lo, *di = b->di, *up = b->up;
  for (int j = 0; j < nz; j++) {
    R[j] = cl->P[j] * c[j] - cl->S[j];
    di[j] = cl->P[j];
    lo[j] = up[j] = 0.0;
  }
  /* bottom face: outflow w c_b (w <= 0) */
  const double wb = cl->wq ? cl->wq[0] : 0.0;
  if (wb != 0.0) {
    double d0, d1;
    const double cb = bottom_value(cl, c, &d0, &d1);
    R[0] -= wb * cb;
    di[0] -= wb * d0;
    if (nz > 1) up[0] -= wb * d1;
  }
  for (int f = 1; f < nz; f++) {
    double G, Ga, Gb;
    face_flux(cl, f, c[f - 1], c[f], &G, &Ga, &Gb);
    R[f - 1] += G;
    di[f - 1] += Ga;
    up[f - 1] += Gb;
    R[f] -= G;
    lo[f] -= Ga;
    di[f] -= Gb;
  }
  const double wt = cl->wq ? cl->wq[nz] : 0.0; /* top face: outflow only (zero for the heap) */
  if (wt > 0.0) {
    R[nz - 1] += wt * c[nz - 1];
    di[nz - 1] += wt;
  }
  double rn = 0.0;
  if (cl->constrained) {
    double s = 0.0;
    for (int j = 0; j < nz; j++) s += c[j];
    R[nz - 1] = s - cl->mass;
  }
  for (int j = 0; j < nz; j++) {
    const double dj = (cl->constrained && j == nz - 1) ? 1.0 : di[j];
    const double r = dj != 0.0 ? fabs(R[j] / dj) : fabs(R[j]);
    if (r > rn || isnan(r)) rn = r;
  }
  return rn;
}

/* Solve J d = -R (Thomas; for a constrained column the last row is all ones). */
static sf_status col_linsolve(const ads_col *cl, ads_buf *b) {
  const int nz = cl->nz;
  const int m = cl->constrained ? nz - 1 : nz; /* rows of the tridiagonal part */
  double *cp = b->cp, *dp = b->dp, *d = b->d;
  for (int j = 0; j < m; j++) {
    const double den = b->di[j] - (j > 0 ? b->lo[j] * cp[j - 1] : 0.0);
    if (den == 0.0 || !isfinite(den))
      return SF_ERROR(SF_ENUMERIC, "continuum: singular column matrix (row %d of %d)", j, nz);
    cp[j] = b->up[j] / den;
    dp[j] = (-b->R[j] - (j > 0 ? b->lo[j] * dp[j - 1] : 0.0)) / den;
  }
  if (!cl->constrained) {
    d[nz - 1] = dp[nz - 1];
    for (int j = nz - 2; j >= 0; j--) d[j] = dp[j] - cp[j] * d[j + 1];
    return SF_OK;
  }
  /* d_j = al_j + be_j d_{nz-1}; the last row sum_j d_j = -R_{nz-1} fixes d_{nz-1}. */
  double *al = b->al, *be = b->be;
  al[nz - 1] = 0.0;
  be[nz - 1] = 1.0;
  double sa = 0.0, sb = 1.0;
  for (int j = nz - 2; j >= 0; j--) {
    al[j] = dp[j] - cp[j] * al[j + 1];
    be[j] = -cp[j] * be[j + 1];
    sa += al[j];
    sb += be[j];
  }
  if (sb == 0.0 || !isfinite(sb)) return SF_ERROR(SF_ENUMERIC, "continuum: singular constrained column matrix");
  const double dl = (-b->R[nz - 1] - sa) / sb;
  for (int j = 0; j < nz; j++) d[j] = al[j] + be[j] * dl;
  return SF_OK;
}

/* Damped Newton on one column; c holds the initial guess and returns the solution.
 * col_eval does not touch b->d, so the step survives the backtracking evaluations. */
static sf_status col_newton(const ads_col *cl, double *c, ads_buf *b, long *its) {
  const int nz = cl->nz;
  double rn = col_eval(cl, c, b);
  double prev_step = INFINITY;
  for (int it = 0; it < 100; it++) {
    SF_CHECK(col_linsolve(cl, b));
    double step = 0.0;
    for (int j = 0; j < nz; j++) step = fmax(step, fabs(b->d[j]));
    if (!isfinite(step)) return SF_ERROR(SF_ENUMERIC, "continuum: non-finite Newton step in a column solve");
    memcpy(b->ct, c, (size_t)nz * sizeof(double));
    double lam = 1.0, rt = 0.0;
    for (int bt = 0; bt < 40; bt++) {
      for (int j = 0; j < nz; j++) c[j] = b->ct[j] + lam * b->d[j];
      rt = col_eval(cl, c, b);
      if (rt <= (1.0 - 1e-4 * lam) * rn || rt <= 1e-15 || lam * step < 1e-15) break;
      lam *= 0.5;
    }
    rn = rt;
    (*its)++;
    const double dstep = lam * step;
    if (dstep < 1e-14 || rn <= 1e-16) return SF_OK;
    if (dstep < 1e-11 && dstep > 0.5 * prev_step) return SF_OK; /* stagnated at round-off */
    prev_step = dstep;
  }
  return SF_ERROR(SF_ENUMERIC, "continuum: Newton did not converge in a column solve (scaled residual %.3g)", rn);
}

/* ---- the heap: one march over the columns ---- */

/* psi for column i from field f (frozen limiter; 0 for upwind and the last column). */
static void compute_psi(const sf_ads *a, const double *f, double *psi) {
  const int nx = a->par.nx, nz = a->par.nz;
  const double cin = a->par.c_inlet;
  for (int i = 0; i < nx; i++)
    for (int j = 0; j < nz; j++) {
      double v = 0.0;
      if (a->par.xscheme == SF_ADS_X_TVD && i < nx - 1) {
        const double ci = f[(size_t)i * nz + j];
        const double dm = i > 0 ? ci - f[(size_t)(i - 1) * nz + j] : 2.0 * (ci - cin);
        const double dp = f[(size_t)(i + 1) * nz + j] - ci;
        if (dm * dp > 0.0) {
          if (a->par.limiter == SF_ADS_LIM_VANLEER) v = 2.0 * dp / (dm + dp); /* 2r/(1+r) */
          else v = dp * (dp + dm) / (dp * dp + dm * dm);                     /* (r^2+r)/(r^2+1) */
        }
      }
      psi[(size_t)i * nz + j] = v;
    }
}

/* March columns 0..nx-1. inv_h = 1/dt (0: steady); cn = time level n (transient) or NULL;
 * guess_prev: start each column from the solution of the column on its left. */
static sf_status march(sf_ads *a, double inv_h, const double *cn, int guess_prev) {
  struct sf_ads_work *w = a->w;
  const sf_ads_params *p = &a->par;
  const int nx = p->nx, nz = p->nz;
  const double V = a->dx * a->dz, cin = p->c_inlet;
  ads_col cl = {.nz = nz, .P = w->P, .S = w->S, .wq = NULL, .segc = w->segc, .kap = w->kap, .cen = w->cen,
                .bottom_extrap = p->zscheme == SF_ADS_Z_HYBRID, .sh = {a->A, a->B, w->tab}, .p1 = w->p1, .p2 = w->p2,
                .p3 = w->p3};
  for (int j = 0; j < nz; j++) w->Fx[j] = w->Qx[j] * cin;
  for (int i = 0; i < nx; i++) {
    const double *wqi = w->wq + (size_t)i * (nz + 1), *gzi = w->gz + (size_t)i * (nz + 1);
    cl.wq = wqi;
    for (int f = 1; f < nz; f++) {
      const double g = gzi[f];
      w->segc[f] = p->seg == SF_ADS_SEG_NONE ? 0.0 : -a->Ssc * a->dx * g;
      const double K = p->D > 0.0 ? p->D : p->C_D * g;
      w->kap[f] = K * a->dx / a->dz;
      w->cen[f] = p->zscheme == SF_ADS_Z_HYBRID &&
                  2.0 * w->kap[f] * w->psimin >= fabs(wqi[f]) + fabs(w->segc[f]) * w->fpmax;
    }
    double *ci = a->c + (size_t)i * nz;
    const double *psi = w->psi + (size_t)i * nz;
    const double *Fin = w->Fx + (size_t)i * nz, *Qout = w->Qx + (size_t)(i + 1) * nz;
    for (int j = 0; j < nz; j++) {
      /* outflow face value al c_ij + be (frozen limiter) */
      double al = 1.0, be = 0.0;
      if (psi[j] != 0.0) {
        if (i == 0) {
          al = 1.0 + psi[j];
          be = -psi[j] * cin;
        } else {
          al = 1.0 + 0.5 * psi[j];
          be = -0.5 * psi[j] * a->c[(size_t)(i - 1) * nz + j];
        }
      }
      w->xal[j] = al;
      w->xbe[j] = be;
      w->P[j] = Qout[j] * al + inv_h * V;
      w->S[j] = Fin[j] - Qout[j] * be + (cn ? inv_h * V * cn[(size_t)i * nz + j] : 0.0);
    }
    if (guess_prev) {
      if (i == 0)
        for (int j = 0; j < nz; j++) ci[j] = cin;
      else
        memcpy(ci, ci - nz, (size_t)nz * sizeof(double));
    }
    SF_CHECK(col_newton(&cl, ci, &w->b, &a->newton_its));
    double *Fout = w->Fx + (size_t)(i + 1) * nz;
    for (int j = 0; j < nz; j++) Fout[j] = Qout[j] * (w->xal[j] * ci[j] + w->xbe[j]);
    double d0, d1;
    a->c_dep[i] = bottom_value(&cl, ci, &d0, &d1);
  }
  return SF_OK;
}

static void finish_diagnostics(sf_ads *a) {
  const int nx = a->par.nx, nz = a->par.nz;
  struct sf_ads_work *w = a->w;
  double fed = 0.0, out = 0.0, dep = 0.0, inv = 0.0;
  for (int j = 0; j < nz; j++) {
    fed += w->Fx[j];
    out += w->Fx[(size_t)nx * nz + j];
  }
  for (int i = 0; i < nx; i++) dep += -w->wq[(size_t)i * (nz + 1)] * a->c_dep[i];
  double cmin = 1.0, cmax = 0.0;
  for (size_t n = 0; n < (size_t)nx * nz; n++) {
    inv += a->c[n];
    cmin = fmin(cmin, a->c[n]);
    cmax = fmax(cmax, a->c[n]);
  }
  for (int i = 0; i < nx; i++) {
    cmin = fmin(cmin, a->c_dep[i]);
    cmax = fmax(cmax, a->c_dep[i]);
  }
  a->fed = fed;
  a->out_end = out;
  a->deposited = dep;
  a->inventory = inv * a->dx * a->dz;
  a->c_min = cmin;
  a->c_max = cmax;
}

static double balance_denominator(const sf_ads *a) { return a->fed > 0.0 ? a->fed : a->par.q; }

/* Anderson acceleration (Walker & Ni, SIAM J. Numer. Anal. 49 (2011) 1715) of the TVD
 * sweep map x -> G(x) = march with the limiter frozen at x. The plain iteration converges
 * slowly where the limited face value leans on the downstream column (near extrema of c
 * along x, where the van Leer face value tends to c_{i+1}); mixing the last m sweeps by
 * least squares (modified Gram-Schmidt QR) removes that. The accepted
 * field is always a sweep output G(x), so its species balance is exact. */
#define ADS_AA_M 6

typedef struct ads_aa {
  size_t N;
  int m, h;            /* capacity and columns held */
  double *dF, *dG, *Q; /* m*N each */
  double *fprev, *gprev, *x, *f;
  double R[ADS_AA_M][ADS_AA_M], gam[ADS_AA_M];
} ads_aa;

static void aa_free(ads_aa *aa) {
  sf_free(aa->dF);
  sf_free(aa->dG);
  sf_free(aa->Q);
  sf_free(aa->fprev);
  sf_free(aa->gprev);
  sf_free(aa->x);
  sf_free(aa->f);
}

/* x <- g - dG gamma with gamma = argmin || f - dF gamma ||_2. */
static void aa_mix(ads_aa *aa, const double *g) {
  const size_t N = aa->N;
  int keep[ADS_AA_M], nk = 0;
  for (int c = 0; c < aa->h; c++) {
    double *q = aa->Q + (size_t)nk * N;
    const double *v = aa->dF + (size_t)c * N;
    double n0 = 0.0;
    for (size_t n = 0; n < N; n++) {
      q[n] = v[n];
      n0 += v[n] * v[n];
    }
    for (int r = 0; r < nk; r++) {
      const double *qr = aa->Q + (size_t)r * N;
      double dot = 0.0;
      for (size_t n = 0; n < N; n++) dot += qr[n] * q[n];
      aa->R[r][nk] = dot;
      for (size_t n = 0; n < N; n++) q[n] -= dot * qr[n];
    }
    double nn = 0.0;
    for (size_t n = 0; n < N; n++) nn += q[n] * q[n];
    if (!(nn > 1e-20 * n0) || nn == 0.0) continue; /* (nearly) dependent: drop */
    nn = sqrt(nn);
    for (size_t n = 0; n < N; n++) q[n] /= nn;
    aa->R[nk][nk] = nn;
    keep[nk++] = c;
  }
  double rhs[ADS_AA_M];
  for (int r = 0; r < nk; r++) {
    const double *qr = aa->Q + (size_t)r * N;
    double dot = 0.0;
    for (size_t n = 0; n < N; n++) dot += qr[n] * aa->f[n];
    rhs[r] = dot;
  }
  for (int r = nk - 1; r >= 0; r--) {
    double v = rhs[r];
    for (int c = r + 1; c < nk; c++) v -= aa->R[r][c] * aa->gam[c];
    aa->gam[r] = v / aa->R[r][r];
  }
  memcpy(aa->x, g, N * sizeof(double));
  for (int r = 0; r < nk; r++) {
    const double *dg = aa->dG + (size_t)keep[r] * N;
    const double gm = aa->gam[r];
    for (size_t n = 0; n < N; n++) aa->x[n] -= gm * dg[n];
  }
}

sf_status sf_ads_solve_steady(sf_ads *a) {
  if (!a || !a->ready) return SF_ERROR(SF_EINVAL, "continuum: solve called before setup");
  const double t0 = sf_time_now();
  const sf_ads_params *p = &a->par;
  const size_t N = (size_t)p->nx * p->nz;
  struct sf_ads_work *w = a->w;
  a->newton_its = 0;
  a->sweeps = 0;
  a->last_change = 0.0;
  memset(w->psi, 0, N * sizeof(double));
  /* the first sweep is the upwind solution, marched with each column starting from the
   * solution on its left */
  SF_CHECK(march(a, 0.0, NULL, 1));
  a->sweeps = 1;
  if (p->xscheme == SF_ADS_X_TVD) {
    ads_aa aa = {.N = N};
    aa.m = ADS_AA_M;
    while (aa.m > 0 && (double)aa.m * 3.0 * (double)N * sizeof(double) > 2e9) aa.m--; /* memory cap */
    sf_status st = SF_OK;
    if (aa.m > 0) {
      aa.dF = sf_calloc((size_t)aa.m * N, sizeof(double));
      aa.dG = sf_calloc((size_t)aa.m * N, sizeof(double));
      aa.Q = sf_calloc((size_t)aa.m * N, sizeof(double));
    }
    aa.fprev = sf_calloc(N, sizeof(double));
    aa.gprev = sf_calloc(N, sizeof(double));
    aa.x = sf_calloc(N, sizeof(double));
    aa.f = sf_calloc(N, sizeof(double));
    if ((aa.m > 0 && (!aa.dF || !aa.dG || !aa.Q)) || !aa.fprev || !aa.gprev || !aa.x || !aa.f) {
      aa_free(&aa);
      return SF_ERROR(SF_ENOMEM, "out of memory (TVD acceleration, %zu cells)", N);
    }
    memcpy(aa.x, a->c, N * sizeof(double));
    double best = INFINITY;
    int converged = 0;
    a->last_change = INFINITY;
    for (int k = 0; a->sweeps < p->max_sweeps; k++) {
      compute_psi(a, aa.x, w->psi);
      if ((st = march(a, 0.0, NULL, 0)) != SF_OK) break;
      a->sweeps++;
      double fn = 0.0;
      for (size_t n = 0; n < N; n++) {
        aa.f[n] = a->c[n] - aa.x[n];
        fn = fmax(fn, fabs(aa.f[n]));
      }
      a->last_change = fn;
      if (fn < p->tol) {
        converged = 1;
        break;
      }
      if (fn > 1e3 * best) aa.h = 0; /* the mixing went astray: restart from plain sweeps */
      best = fmin(best, fn);
      if (k > 0 && aa.m > 0) {
        /* ring of the last m differences, oldest first in the column order */
        if (aa.h == aa.m) {
          memmove(aa.dF, aa.dF + N, (size_t)(aa.m - 1) * N * sizeof(double));
          memmove(aa.dG, aa.dG + N, (size_t)(aa.m - 1) * N * sizeof(double));
          aa.h--;
        }
        double *df = aa.dF + (size_t)aa.h * N, *dg = aa.dG + (size_t)aa.h * N;
        for (size_t n = 0; n < N; n++) {
          df[n] = aa.f[n] - aa.fprev[n];
          dg[n] = a->c[n] - aa.gprev[n];
        }
        aa.h++;
      }
      memcpy(aa.fprev, aa.f, N * sizeof(double));
      memcpy(aa.gprev, a->c, N * sizeof(double));
      if (aa.h == 0) memcpy(aa.x, a->c, N * sizeof(double));
      else aa_mix(&aa, a->c);
    }
    aa_free(&aa);
    SF_CHECK(st);
    if (!converged)
      return SF_ERROR(SF_ENUMERIC,
                      "continuum: TVD sweeps did not converge: max change %.3g after %d sweeps (tol %.3g); raise [grid] "
                      "max_sweeps or tol, or use scheme = upwind",
                      a->last_change, a->sweeps, p->tol);
  }
  finish_diagnostics(a);
  a->mass_rel_err = fabs(a->fed - a->deposited - a->out_end) / balance_denominator(a);
  a->steps = 0;
  a->t = 0.0;
  a->solve_seconds = sf_time_now() - t0;
  return SF_OK;
}

sf_status sf_ads_solve_transient(sf_ads *a, sf_ads_step_fn fn, void *ctx) {
  if (!a || !a->ready) return SF_ERROR(SF_EINVAL, "continuum: solve called before setup");
  const double t0 = sf_time_now();
  const sf_ads_params *p = &a->par;
  const size_t nc = (size_t)p->nx * p->nz;
  struct sf_ads_work *w = a->w;
  double *cn = sf_calloc(nc, sizeof(double));
  if (!cn) return SF_ERROR(SF_ENOMEM, "out of memory");
  for (size_t n = 0; n < nc; n++) a->c[n] = p->c_inlet;
  for (int i = 0; i < p->nx; i++) a->c_dep[i] = p->c_inlet;
  a->newton_its = 0;
  a->steps = 0;
  a->t = 0.0;
  a->sweeps = 0;
  finish_diagnostics(a);
  const double inv0 = a->inventory;
  double net = 0.0, fed_total = 0.0, err_abs = 0.0;
  sf_status st = SF_OK;
  while (a->t < p->t_end * (1.0 - 1e-12)) {
    double h = p->dt;
    if (a->t + h > p->t_end) h = p->t_end - a->t;
    memcpy(cn, a->c, nc * sizeof(double));
    compute_psi(a, cn, w->psi);
    st = march(a, 1.0 / h, cn, 0);
    if (st != SF_OK) break;
    double ch = 0.0;
    for (size_t n = 0; n < nc; n++) ch = fmax(ch, fabs(a->c[n] - cn[n]));
    a->last_change = ch;
    const double inv_before = a->inventory;
    finish_diagnostics(a);
    a->steps++;
    a->t += h;
    const double rate = a->fed - a->deposited - a->out_end;
    net += h * rate;
    fed_total += h * a->fed;
    err_abs = fmax(err_abs, fabs(a->inventory - inv_before - h * rate));
    a->mass_rel_err = fabs(a->inventory - inv0 - net) / (fed_total > 0.0 ? fed_total : p->q * a->t);
    if (fn && (st = fn(a, ctx)) != SF_OK) break;
  }
  (void)err_abs;
  sf_free(cn);
  a->solve_seconds = sf_time_now() - t0;
  return st;
}

sf_status sf_ads_solve(sf_ads *a, sf_ads_step_fn fn, void *ctx) {
  if (!a || !a->ready) return SF_ERROR(SF_EINVAL, "continuum: solve called before setup");
  return a->par.mode == SF_ADS_TRANSIENT ? sf_ads_solve_transient(a, fn, ctx) : sf_ads_solve_steady(a);
}

/* ---- closed 1D column under uniform shear ---- */

sf_status sf_ads_column_solve(const sf_ads_params *par, int nz, double h, double gammadot, double c_mean, double dt,
                              long nsteps, double *c) {
  if (nz < 2 || nz > 10000000) return SF_ERROR(SF_EINVAL, "continuum: column nz must be in [2, 1e7] (got %d)", nz);
  if (!(h > 0.0) || !(gammadot >= 0.0) || !(c_mean >= 0.0 && c_mean <= 1.0))
    return SF_ERROR(SF_EINVAL, "continuum: column needs h > 0, gammadot >= 0 and c_mean in [0, 1]");
  if (nsteps < 0 || (nsteps > 0 && !(dt > 0.0)))
    return SF_ERROR(SF_EINVAL, "continuum: column needs nsteps >= 0 and dt > 0 for a transient");
  /* validate the physical part through a throwaway heap parameter set */
  sf_ads_params p = *par;
  p.L = p.delta = p.q = 1.0;
  p.nx = p.nz = 2;
  p.mode = SF_ADS_STEADY;
  SF_CHECK(validate(&p));
  const double dref = p.kind == SF_ADS_SIZE ? p.d_s : p.d;
  const double R = p.kind == SF_ADS_SIZE ? p.d_l / p.d_s : p.rho_H / p.rho_L;
  double Ssc, A, B, Cu;
  seg_shape(&p, dref, R, &Ssc, &A, &B, &Cu);
  double p1, p2, p3, pmin;
  psi_coeffs(&p, &p1, &p2, &p3, &pmin);
  ads_tab *tab = NULL;
  if (p.seg == SF_ADS_SEG_SL) {
    tab = malloc(sizeof *tab);
    if (!tab) return SF_ERROR(SF_ENOMEM, "out of memory");
    const sf_status ts = tab_build(&p.sl, R, tab);
    if (ts != SF_OK) {
      free(tab);
      return ts;
    }
  }
  const ads_shape sh = {A, B, tab};
  const double dz = h / nz, fpmax = seg_fpmax(&sh);
  double *P = sf_calloc((size_t)nz, sizeof(double)), *S = sf_calloc((size_t)nz, sizeof(double));
  double *segc = sf_calloc((size_t)nz + 1, sizeof(double)), *kap = sf_calloc((size_t)nz + 1, sizeof(double));
  unsigned char *cen = sf_calloc((size_t)nz + 1, 1);
  ads_buf b;
  sf_status st = buf_alloc(&b, nz);
  if (st == SF_OK && (!P || !S || !segc || !kap || !cen)) st = SF_ERROR(SF_ENOMEM, "out of memory");
  if (st == SF_OK) {
    const double K = p.D > 0.0 ? p.D : p.C_D * gammadot;
    for (int f = 1; f < nz; f++) {
      segc[f] = p.seg == SF_ADS_SEG_NONE ? 0.0 : -Ssc * gammadot;
      kap[f] = K / dz;
      cen[f] = p.zscheme == SF_ADS_Z_HYBRID && 2.0 * kap[f] * pmin >= fabs(segc[f]) * fpmax;
    }
    ads_col cl = {.nz = nz, .P = P, .S = S, .wq = NULL, .segc = segc, .kap = kap, .cen = cen, .bottom_extrap = 0,
                  .sh = sh, .p1 = p1, .p2 = p2, .p3 = p3};
    long its = 0;
    for (int j = 0; j < nz; j++) c[j] = c_mean;
    if (nsteps == 0) {
      cl.constrained = 1;
      cl.mass = c_mean * nz;
      st = col_newton(&cl, c, &b, &its);
    } else {
      const double Vh = dz / dt;
      for (long s = 0; s < nsteps && st == SF_OK; s++) {
        for (int j = 0; j < nz; j++) {
          P[j] = Vh;
          S[j] = Vh * c[j];
        }
        st = col_newton(&cl, c, &b, &its);
      }
    }
  }
  buf_free(&b);
  sf_free(P);
  sf_free(S);
  sf_free(segc);
  sf_free(kap);
  sf_free(cen);
  free(tab);
  return st;
}
