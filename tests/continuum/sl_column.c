/* The Savage-Lun segregation velocity in the continuum solver: a closed 1D column under a
 * uniform shear rate with a constant D against an independent solution, plus the heap's
 * species balance and bounds with this w_p.
 *
 * At steady state the flux vanishes: dc/dz = -mu c (1 - c) h(c), mu = gammadot d_s / D,
 * h(c) = R (w*_s - w*_l) from the paper's eqs. 1-3 (sf_sl_eval, exactly, not the solver's
 * tabulated h). In the logit u = ln(c/(1 - c)) this is du/dz = -mu h(c(u)), a smooth
 * non-stiff ODE, integrated with GSL's rk8pd (gsl_odeiv2) together with M' = c, so cell
 * averages are (M(z_{j+1}) - M(z_j))/dz; the bottom value u(0) is found by bisection on the
 * total mass. Case: R = 2.2 (d_s = 2 mm), the paper's global fit (Ebar 0.477, M/N 0.781,
 * k_av 0.466), gammadot = 10/s, D = 1e-5 m^2/s, h = 20 mm (mu h = 40, h from 0.84 to 0.12),
 * c_mean = 0.4; nz = 20 ... 320. Checks: error on the finest grid below 2e-2, observed order
 * in [0.85, 1.15] (upwind) and [1.8, 2.2] (hybrid: central at every face here), mean conserved
 * to 1e-12, c in [0, 1]. The tabulation (cubic Hermite on 1025 points) is far below these
 * errors (its own error is O(1e-12)).
 * Heap: the paper's R = 2.2 heap with Savage-Lun w_p, c_inlet 0.2, 0.5, 0.8: deposited equals
 * fed to 1e-8, c in [0, 1], and the deposition is segregated the right way (small first). */
#include "ct_util.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>

#include "sf_test.h"

typedef struct ode_ctx {
  sf_sl_params sl;
  double R, mu;
} ode_ctx;

static double h_exact(const ode_ctx *o, double c) {
  sf_sl_point pt;
  sf_sl_eval(&o->sl, c, o->R, &pt);
  return (o->sl.scale_ds ? 1.0 : o->R) * pt.f;
}

static int rhs(double z, const double y[], double f[], void *params) {
  (void)z;
  const ode_ctx *o = params;
  const double c = 1.0 / (1.0 + exp(-y[0]));
  f[0] = -o->mu * h_exact(o, c);
  f[1] = c;
  return GSL_SUCCESS;
}

/* Cell averages on nz cells of [0, h] for bottom logit u0; returns the mean. */
static double profile(ode_ctx *o, double u0, double h, int nz, double *cell) {
  gsl_odeiv2_system sys = {rhs, NULL, 2, o};
  gsl_odeiv2_driver *d = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-6 * h, 1e-13, 1e-13);
  double y[2] = {u0, 0.0}, z = 0.0, mprev = 0.0;
  for (int j = 0; j < nz; j++) {
    const double zt = h * (j + 1) / nz;
    if (gsl_odeiv2_driver_apply(d, &z, zt, y) != GSL_SUCCESS) break;
    if (cell) cell[j] = (y[1] - mprev) / (h / nz);
    mprev = y[1];
  }
  gsl_odeiv2_driver_free(d);
  return y[1] / h;
}

int main(void) {
  sf_ads_params par;
  ct_heap(&par, 2, 2);
  par.seg = SF_ADS_SEG_SL;
  par.D = 1e-5;
  const double gd = 10.0, h = 0.02, cmean = 0.4;
  ode_ctx o = {.sl = par.sl, .R = par.d_l / par.d_s, .mu = gd * par.d_s / par.D};
  sf_test_note("Savage-Lun h(c) = R (w*_s - w*_l): h(0) = %.4f, h(0.5) = %.4f, h(1) = %.4f; mu h = %.1f",
               h_exact(&o, 0.0), h_exact(&o, 0.5), h_exact(&o, 1.0), o.mu * h);
  double lo = -60.0, hi = 60.0;
  for (int it = 0; it < 100; it++) {
    const double m = 0.5 * (lo + hi);
    if (profile(&o, m, h, 1, NULL) < cmean) lo = m;
    else hi = m;
  }
  const double u0 = 0.5 * (lo + hi);
  static const int nzs[5] = {20, 40, 80, 160, 320};
  char name[256];
  for (int zs = 0; zs < 2; zs++) {
    par.zscheme = zs ? SF_ADS_Z_HYBRID : SF_ADS_Z_UPWIND;
    double err[5];
    int ok_mass = 1, ok_bounds = 1;
    for (int l = 0; l < 5; l++) {
      const int nz = nzs[l];
      double *c = malloc((size_t)nz * sizeof *c), *ref = malloc((size_t)nz * sizeof *ref);
      SF_TEST_REQUIRE(c && ref, "malloc");
      SF_TEST_REQUIRE(sf_ads_column_solve(&par, nz, h, gd, cmean, 0.0, 0, c) == SF_OK, "column: %s",
                      sf_error_message());
      profile(&o, u0, h, nz, ref);
      double e = 0.0, m = 0.0;
      for (int j = 0; j < nz; j++) {
        e += fabs(c[j] - ref[j]);
        m += c[j];
        if (!(c[j] >= 0.0 && c[j] <= 1.0)) ok_bounds = 0;
      }
      err[l] = e / nz;
      if (fabs(m / nz - cmean) > 1e-12) ok_mass = 0;
      if (l == 4 && zs) sf_test_note("hybrid nz = 320: c bottom %.6f (exact %.6f), top %.6f (exact %.6f)", c[0], ref[0],
                                     c[nz - 1], ref[nz - 1]);
      free(c);
      free(ref);
    }
    const double order = log2(err[3] / err[4]);
    sf_test_note("Savage-Lun, zscheme %s: mean |c - c_exact| = %.3e %.3e %.3e %.3e %.3e (nz 20..320), order %.3f",
                 zs ? "hybrid" : "upwind", err[0], err[1], err[2], err[3], err[4], order);
    snprintf(name, sizeof name, "Savage-Lun column, zscheme %s: error at nz = 320 below 2e-2", zs ? "hybrid" : "upwind");
    sf_test(err[4] < 2e-2, name, "error %.3g", err[4]);
    snprintf(name, sizeof name, "Savage-Lun column, zscheme %s: observed order %s", zs ? "hybrid" : "upwind",
             zs ? "in [1.8, 2.2]" : "in [0.85, 1.15]");
    sf_test(zs ? (order >= 1.8 && order <= 2.2) : (order >= 0.85 && order <= 1.15), name, "order %.3f", order);
    snprintf(name, sizeof name, "Savage-Lun column, zscheme %s: mean conserved to 1e-12, c in [0, 1]",
             zs ? "hybrid" : "upwind");
    sf_test(ok_mass && ok_bounds, name, "mass %d bounds %d", ok_mass, ok_bounds);
  }

  /* the heap with Savage-Lun w_p */
  static const double cins[3] = {0.2, 0.5, 0.8};
  for (int k = 0; k < 3; k++) {
    sf_ads_params hp;
    ct_heap(&hp, 200, 50);
    hp.seg = SF_ADS_SEG_SL;
    hp.c_inlet = cins[k];
    sf_ads *a = ct_solve(&hp);
    SF_TEST_REQUIRE(a != NULL, "heap solve with Savage-Lun, c_inlet %.1f", cins[k]);
    sf_test_note("heap, Savage-Lun, c_inlet %.1f: %d sweeps, %.3f s, balance %.2e, c_dep %.3f (x = 0) .. %.3f (x = L), "
                 "c in [%.3g, %.3g]",
                 cins[k], a->sweeps, a->solve_seconds, a->mass_rel_err, a->c_dep[0], a->c_dep[hp.nx - 1], a->c_min,
                 a->c_max);
    snprintf(name, sizeof name, "heap, Savage-Lun, c_inlet %.1f: deposited = fed to 1e-8", cins[k]);
    sf_test(a->mass_rel_err < 1e-8, name, "relative error %.3g", a->mass_rel_err);
    snprintf(name, sizeof name, "heap, Savage-Lun, c_inlet %.1f: c in [0, 1]", cins[k]);
    sf_test(a->c_min >= 0.0 && a->c_max <= 1.0, name, "[%g, %g]", a->c_min, a->c_max);
    snprintf(name, sizeof name, "heap, Savage-Lun, c_inlet %.1f: small particles deposit first", cins[k]);
    sf_test(a->c_dep[0] > cins[k] && a->c_dep[hp.nx - 1] < cins[k], name, "c_dep %g .. %g", a->c_dep[0],
            a->c_dep[hp.nx - 1]);
    sf_ads_destroy(&a);
  }
  /* a density mixture with Savage-Lun is refused: tests/continuum/config.c */
  return sf_test_summary();
}
