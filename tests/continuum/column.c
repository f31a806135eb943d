/* Closed 1D column under a uniform shear rate with a constant D: the steady profile against
 * the analytic solution, and its observed order of convergence.
 *
 * With no flux through either end the steady flux vanishes everywhere:
 *   Phi - D dc/dz = 0,  Phi = -gammadot Ssc c (1 - c)(A + B c)
 * so dc/dz = -mu c (1 - c)(A + B c), mu = gammadot Ssc / D. Linear w_p (A = 1, B = 0,
 * Ssc = S) gives the logistic profile c = 1/(1 + e^{mu (z - z0)}) = (1 - tanh(mu (z - z0)/2))/2.
 * In general F(c(z)) = mu (z0 - z) with
 *   F(c) = ln(c)/A - ln(1 - c)/(A + B) - B ln(A + B c)/(A (A + B)),
 * solved for c by bisection. Cell averages need no quadrature: dz = -dc/(mu c(1-c)(A+Bc))
 * gives int c dz = -(G(c_top) - G(c_bottom))/(mu (A + B)) with G(c) = ln((A + B c)/(1 - c)).
 * z0 is fixed by the mean concentration (bisection on the total mass).
 *
 * Cases (d_s = 2 mm, d_l = 4.4 mm, h = 20 mm, gammadot = 10/s, D = 1e-5 m^2/s, c_mean = 0.4):
 * linear with S = 0.5 mm (mu h = 10) and quadratic with the paper's A_l = 0.29,
 * B_l = -0.22 (mu h = 40). Grids nz = 20 ... 320. Checks: the error of the cell averages is
 * below 2 % of the concentration range on the finest grid, the observed order between the
 * two finest grids is in [0.85, 1.15] for zscheme = upwind (first order) and [1.8, 2.2] for
 * zscheme = hybrid (central at every face here, since the cell Peclet number is below 2),
 * the mean concentration is conserved to 1e-12, c stays in [0, 1], and a backward-Euler run
 * of 3000 s reaches the same steady profile to 1e-9. */
#include "ct_util.h"

#include <math.h>

#include "sf_test.h"

typedef struct prof {
  double A, B, mu, h, z0;
} prof;

static double F(const prof *p, double c) {
  return log(c) / p->A - log1p(-c) / (p->A + p->B) - p->B * log(p->A + p->B * c) / (p->A * (p->A + p->B));
}
static double G(const prof *p, double c) { return log((p->A + p->B * c) / (1.0 - c)); }

static double c_at(const prof *p, double z) {
  const double t = p->mu * (p->z0 - z);
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 200 && hi - lo > 1e-17; it++) {
    const double m = 0.5 * (lo + hi);
    if (F(p, m) < t) lo = m;
    else hi = m;
  }
  return 0.5 * (lo + hi);
}

static double mean_between(const prof *p, double za, double zb) {
  return (G(p, c_at(p, za)) - G(p, c_at(p, zb))) / (p->mu * (p->A + p->B)) / (zb - za);
}

static void fit_z0(prof *p, double cmean) {
  double lo = -20 * p->h, hi = 21 * p->h;
  for (int it = 0; it < 200; it++) {
    p->z0 = 0.5 * (lo + hi);
    if (mean_between(p, 0.0, p->h) < cmean) lo = p->z0;
    else hi = p->z0;
  }
}

static void run_case(int quad) {
  sf_ads_params par;
  ct_heap(&par, 2, 2);
  par.D = 1e-5;
  const double gd = 10.0, h = 0.02, cmean = 0.4;
  prof pr = {1.0, 0.0, 0.0, h, 0.0};
  if (quad) {
    par.seg = SF_ADS_SEG_QUADRATIC;
    pr.A = par.A_l;
    pr.B = par.B_l;
    pr.mu = gd * par.d_s / par.D;
  } else {
    par.seg = SF_ADS_SEG_LINEAR;
    par.S = 0.5e-3;
    pr.mu = gd * par.S / par.D;
  }
  fit_z0(&pr, cmean);
  const char *mname = quad ? "quadratic" : "linear";
  char name[256];
  static const int nzs[5] = {20, 40, 80, 160, 320};
  for (int zs = 0; zs < 2; zs++) {
    par.zscheme = zs ? SF_ADS_Z_HYBRID : SF_ADS_Z_UPWIND;
    double err[5];
    int ok_mass = 1, ok_bounds = 1;
    for (int l = 0; l < 5; l++) {
      const int nz = nzs[l];
      double *c = malloc((size_t)nz * sizeof *c);
      SF_TEST_REQUIRE(c != NULL, "malloc");
      const sf_status st = sf_ads_column_solve(&par, nz, h, gd, cmean, 0.0, 0, c);
      SF_TEST_REQUIRE(st == SF_OK, "column solve: %s", sf_error_message());
      double e = 0.0, m = 0.0;
      for (int j = 0; j < nz; j++) {
        const double ref = mean_between(&pr, h * j / nz, h * (j + 1) / nz);
        e += fabs(c[j] - ref);
        m += c[j];
        if (!(c[j] >= 0.0 && c[j] <= 1.0)) ok_bounds = 0;
      }
      err[l] = e / nz;
      if (fabs(m / nz - cmean) > 1e-12) ok_mass = 0;
      free(c);
    }
    const double order = log2(err[3] / err[4]);
    sf_test_note("%s, zscheme %s: mean |c - c_exact| = %.3e %.3e %.3e %.3e %.3e (nz 20..320), order %.3f", mname,
                 zs ? "hybrid" : "upwind", err[0], err[1], err[2], err[3], err[4], order);
    snprintf(name, sizeof name, "%s column, zscheme %s: error at nz = 320 below 2e-2", mname, zs ? "hybrid" : "upwind");
    sf_test(err[4] < 2e-2, name, "error %.3g", err[4]);
    snprintf(name, sizeof name, "%s column, zscheme %s: observed order %s", mname, zs ? "hybrid" : "upwind",
             zs ? "in [1.8, 2.2]" : "in [0.85, 1.15]");
    sf_test(zs ? (order >= 1.8 && order <= 2.2) : (order >= 0.85 && order <= 1.15), name, "order %.3f", order);
    snprintf(name, sizeof name, "%s column, zscheme %s: mean concentration conserved to 1e-12", mname,
             zs ? "hybrid" : "upwind");
    sf_test(ok_mass, name, "mass drift");
    snprintf(name, sizeof name, "%s column, zscheme %s: c in [0, 1]", mname, zs ? "hybrid" : "upwind");
    sf_test(ok_bounds, name, "out of bounds");
  }
  /* the transient reaches the steady profile */
  {
    const int nz = 80;
    double *cs = malloc(nz * sizeof *cs), *ct = malloc(nz * sizeof *ct);
    SF_TEST_REQUIRE(cs && ct, "malloc");
    par.zscheme = SF_ADS_Z_HYBRID;
    SF_TEST_REQUIRE(sf_ads_column_solve(&par, nz, h, gd, cmean, 0.0, 0, cs) == SF_OK, "%s", sf_error_message());
    SF_TEST_REQUIRE(sf_ads_column_solve(&par, nz, h, gd, cmean, 1.0, 3000, ct) == SF_OK, "%s", sf_error_message());
    double d = 0.0, m = 0.0;
    for (int j = 0; j < nz; j++) {
      d = fmax(d, fabs(cs[j] - ct[j]));
      m += ct[j];
    }
    snprintf(name, sizeof name, "%s column: backward Euler to t = 3000 s reaches the steady profile", mname);
    sf_test(d < 1e-9, name, "max |c_transient - c_steady| = %.3g", d);
    snprintf(name, sizeof name, "%s column: backward Euler conserves the mean concentration", mname);
    sf_test_abs(m / nz, cmean, 1e-12, name);
    free(cs);
    free(ct);
  }
}

int main(void) {
  run_case(0);
  run_case(1);
  /* bad arguments are refused */
  sf_ads_params par;
  ct_heap(&par, 2, 2);
  double c[4];
  sf_error_clear();
  sf_test(sf_ads_column_solve(&par, 1, 0.02, 10, 0.4, 0, 0, c) == SF_EINVAL, "column with nz = 1 refused", "status");
  sf_test_str(sf_error_message(), "nz must be in [2", "column nz message");
  sf_error_clear();
  sf_test(sf_ads_column_solve(&par, 4, 0.02, 10, 1.4, 0, 0, c) == SF_EINVAL, "column with c_mean = 1.4 refused", "status");
  sf_error_clear();
  return sf_test_summary();
}
