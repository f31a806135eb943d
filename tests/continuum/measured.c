/* Measured kinematics (`kinematics = measured`, src/continuum/ads_fromcg.c) against the
 * exponential kinematics they must reproduce when the CG table is written from the exponential
 * model itself.
 *
 * The table: the paper's heap (ct_heap: L = 0.88 m, delta = 20 mm, q = 40 cm^2/s, quadratic
 * w_p), CG columns bin_dx = 8.8 mm wide starting at x0 = 5 mm in the CG's x (checks the
 * offset), bins of bin_dz = delta/nb from below the layer to 2 bins above the surface; u the
 * exponential profile at the bin centres, gammadot the backward difference of u between a bin
 * and the one below, as segflux cg forms it (docs/cg.md), flowing where the bin centre is in
 * the layer. Bins above the surface (z > 0) are empty (NaN), as in a real table.
 *
 * Checks:
 *  - L and delta recovered by sf_ads_from_cg (exact by construction, 1e-12 relative);
 *  - the species mass balance of the measured-kinematics solution (fed = deposited, 1e-10, as
 *    the exponential solver: the field built from continuity is divergence-free by
 *    construction) and the rescale factors (1 within the interpolation error: the exponential
 *    flux integrated with the midpoint rule on linear interpolants, < 2 %);
 *  - deposition: mean |c_dep,measured - c_dep,exponential| over the layer. The measured field
 *    differs from the exponential one only by the linear interpolation of u (and of gammadot)
 *    between bin centres, an error bounded by h^2 max|u''|/8 = (k h/delta)^2/8 of u for bins of
 *    height h: 1.3 % for nb = 8 (h = delta/8, k = ln 10), 0.33 % for nb = 16. The deposition
 *    responds to relative changes of u, gammadot at most linearly, with c_dep - c_inlet of order
 *    0.3, so the tolerance is 0.3 x 2 x 1.3 % = 0.008 for nb = 8 and 0.002 for nb = 16, and the
 *    error must fall with the bin size at about second order (ratio > 2.5 for a halved h);
 *  - a table whose u (and gammadot) are 30 % too large gives the same solution after the
 *    mass-consistent rescale (1e-9; scale factors 1/1.3);
 *  - errors: kinematics = measured without a table; a table without u. */
#include "ct_util.h"

#include <math.h>

#include "sf_test.h"

static double u_exp(const sf_ads_params *p, double x, double z) {
  if (x >= p->L) return 0.0;
  return p->k * p->q / p->delta * (1.0 - x / p->L) * exp(p->k * z / p->delta) / -expm1(-p->k);
}

/* Write the CG table of the exponential model with nb bins over delta; u scaled by fac. */
static int write_table(const char *path, const sf_ads_params *p, int nb, double fac, int with_u) {
  FILE *f = fopen(path, "w");
  if (!f) return 0;
  const double x0 = 0.005, bdx = p->L / 100, bdz = p->delta / nb;
  fprintf(f, "# segflux-cg 1\n# mode = size\n# species1 = small\n# species2 = large\n# d_s = 0.002\n# R = 2.2\n");
  fprintf(f, "# q = %.12g\n# c_inlet = 0.5\n# bin_dx = %.12g\n# bin_dz = %.12g\n# alpha_deg = 25\n", p->q, bdx, bdz);
  fprintf(f, "x,z,c1,c2,%sw,phi,gammadot,wp1,wp2,flowing,samples,n1,n2\n", with_u ? "u," : "");
  for (int k = 0; k < 100; k++) {
    const double xs = (k + 0.5) * bdx; /* solver coordinate */
    for (int m = 0; m < nb + 6; m++) {
      const double z = -p->delta - 4 * bdz + (m + 0.5) * bdz;
      if (z > 0) {
        fprintf(f, "%.12g,%.12g,nan,nan,%snan,0,nan,nan,nan,0,0,0,0\n", x0 + xs, z, with_u ? "nan," : "");
        continue;
      }
      const double u = fac * u_exp(p, xs, z), ub = fac * u_exp(p, xs, z - bdz);
      const double gd = m > 0 ? (u - ub) / bdz : NAN;
      const int fl = z > -p->delta && m > 0;
      if (with_u)
        fprintf(f, "%.12g,%.12g,0.5,0.5,%.12g,0,0.6,", x0 + xs, z, u);
      else
        fprintf(f, "%.12g,%.12g,0.5,0.5,0,0.6,", x0 + xs, z);
      if (isfinite(gd))
        fprintf(f, "%.12g,0,0,%d,10,1,1\n", gd, fl);
      else
        fprintf(f, "nan,0,0,%d,10,1,1\n", fl);
    }
  }
  return fclose(f) == 0;
}

static double mean_diff(const sf_ads *a, const sf_ads *b) {
  double s = 0;
  for (int i = 0; i < a->par.nx; i++) s += fabs(a->c_dep[i] - b->c_dep[i]);
  return s / a->par.nx;
}

int main(void) {
  char *dir = ct_tmpdir();
  SF_TEST_REQUIRE(dir != NULL, "temporary directory");
  sf_ads_params p;
  ct_heap(&p, 200, 40);
  p.seg = SF_ADS_SEG_QUADRATIC;
  sf_ads *ref = ct_solve(&p);
  SF_TEST_REQUIRE(ref != NULL, "exponential-kinematics solution");
  double err[2] = {NAN, NAN};
  const int nbs[2] = {8, 16};
  const double tol[2] = {0.008, 0.002};
  for (int t = 0; t < 2; t++) {
    char path[512], name[128];
    snprintf(path, sizeof path, "%s/cg%d.csv", dir, nbs[t]);
    SF_TEST_REQUIRE(write_table(path, &p, nbs[t], 1.0, 1), "write %s", path);
    sf_ads_params m = p;
    m.L = m.delta = NAN;
    SF_TEST_REQUIRE(sf_ads_from_cg(path, &m, NULL) == SF_OK, "from_cg: %s", sf_error_message());
    snprintf(name, sizeof name, "nb = %d: L from the table", nbs[t]);
    sf_test_rel(m.L, p.L, 1e-12, name);
    snprintf(name, sizeof name, "nb = %d: delta from the table", nbs[t]);
    sf_test_rel(m.delta, p.delta, 1e-12, name);
    m.kin = SF_ADS_KIN_MEASURED;
    snprintf(m.kin_cg, sizeof m.kin_cg, "%s", path);
    sf_ads *a = ct_solve(&m);
    SF_TEST_REQUIRE(a != NULL, "measured-kinematics solution");
    snprintf(name, sizeof name, "nb = %d: mass balance with measured kinematics", nbs[t]);
    sf_test(a->mass_rel_err < 1e-10, name, "%.3g", a->mass_rel_err);
    snprintf(name, sizeof name, "nb = %d: flux rescale factors within 2 %% of 1", nbs[t]);
    sf_test(fabs(a->kin.scale_min - 1) < 0.02 && fabs(a->kin.scale_max - 1) < 0.02 && a->kin.fallback_faces == 0, name,
            "%.5f..%.5f, %d fallbacks", a->kin.scale_min, a->kin.scale_max, a->kin.fallback_faces);
    snprintf(name, sizeof name, "nb = %d: x0 of the layer = 5 mm", nbs[t]);
    sf_test_abs(a->kin.x0, 0.005, 1e-12, name);
    err[t] = mean_diff(a, ref);
    snprintf(name, sizeof name, "nb = %d: deposition = exponential solution, mean |dc| < %g", nbs[t], tol[t]);
    sf_test(err[t] < tol[t], name, "%.3g", err[t]);
    sf_test_note("nb = %d: mean |c_dep,measured - c_dep,exp| = %.3g, scale %.5f..%.5f", nbs[t], err[t],
                 a->kin.scale_min, a->kin.scale_max);
    if (t == 0) {
      /* the same table with u and gammadot 30 % too large */
      char p2[512];
      snprintf(p2, sizeof p2, "%s/cg_fast.csv", dir);
      SF_TEST_REQUIRE(write_table(p2, &p, nbs[t], 1.3, 1), "write %s", p2);
      sf_ads_params m2 = m;
      snprintf(m2.kin_cg, sizeof m2.kin_cg, "%s", p2);
      sf_ads *b = ct_solve(&m2);
      SF_TEST_REQUIRE(b != NULL, "solution from the fast table");
      sf_test(mean_diff(a, b) < 1e-9, "u 30 % too large: the rescaled solution is the same", "%.3g", mean_diff(a, b));
      sf_test_rel(b->kin.scale_min, 1 / 1.3 * a->kin.scale_min, 1e-9, "u 30 % too large: scale factor / 1.3");
      sf_ads_destroy(&b);
    }
    sf_ads_destroy(&a);
  }
  sf_test(err[0] / err[1] > 2.5, "halving the bin height reduces the difference at about second order", "ratio %.2f",
          err[0] / err[1]);

  /* errors */
  sf_ads_params e = p;
  e.kin = SF_ADS_KIN_MEASURED;
  e.kin_cg[0] = 0;
  sf_ads *a = NULL;
  SF_TEST_REQUIRE(sf_ads_create(&a) == SF_OK, "create");
  a->par = e;
  sf_error_clear();
  sf_test(sf_ads_setup(a) != SF_OK, "measured kinematics without a table are refused", "setup accepted");
  sf_test_str(sf_error_message(), "needs the CG table", "its message");
  char path[512];
  snprintf(path, sizeof path, "%s/nou.csv", dir);
  SF_TEST_REQUIRE(write_table(path, &p, 8, 1.0, 0), "write %s", path);
  snprintf(a->par.kin_cg, sizeof a->par.kin_cg, "%s", path);
  sf_error_clear();
  sf_test(sf_ads_setup(a) != SF_OK, "a table without u is refused", "setup accepted");
  sf_test_str(sf_error_message(), "need the columns u and gammadot", "its message");
  sf_error_clear();
  sf_ads_destroy(&a);
  sf_ads_destroy(&ref);
  ct_rm_rf(dir);
  return sf_test_summary();
}
