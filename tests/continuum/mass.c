/* Species mass balance and boundedness of the heap solution.
 *
 * Steady state: the sinking species fed at x = 0, q c_inlet (computed here from the
 * parameters, not taken from the solver), equals the deposited flux v_r dx sum_i c_dep,i to
 * 1e-10 relative (the requirement is 1e-8; the solver reaches round-off, ~1e-15, because
 * every face flux is shared by its two cells and each column is solved by Newton to
 * round-off). Equivalently the mean deposited concentration equals c_inlet. Checked for
 * linear and quadratic w_p, upwind and TVD (both limiters) in x, the C_D law and a constant
 * D, c_inlet = 0.2 and 0.8, and a density mixture. All concentrations lie in [0, 1].
 *
 * Transient: after every step the inventory change equals the time-integrated fed minus
 * deposited flux (backward Euler conserves exactly), to 1e-10 of the fed volume; and a run
 * to t = 300 s reaches the steady solution to 1e-8. */
#include "ct_util.h"

#include <math.h>

#include "sf_test.h"

static double dep_flux(const sf_ads *a) {
  double s = 0.0;
  for (int i = 0; i < a->par.nx; i++) s += a->c_dep[i];
  return a->par.q / a->par.L * a->dx * s;
}

static int bounded(const sf_ads *a) {
  for (size_t n = 0; n < (size_t)a->par.nx * a->par.nz; n++)
    if (!(a->c[n] >= 0.0 && a->c[n] <= 1.0)) return 0;
  for (int i = 0; i < a->par.nx; i++)
    if (!(a->c_dep[i] >= 0.0 && a->c_dep[i] <= 1.0)) return 0;
  return 1;
}

typedef struct tctx {
  double prev_inv, prev_t, worst, fed_total;
} tctx;

static double inventory(const sf_ads *a) {
  double s = 0.0;
  for (size_t n = 0; n < (size_t)a->par.nx * a->par.nz; n++) s += a->c[n];
  return s * a->dx * a->dz;
}

static sf_status on_step(const sf_ads *a, void *ctx) {
  tctx *t = ctx;
  const double h = a->t - t->prev_t, inv = inventory(a), fed = a->par.q * a->par.c_inlet;
  t->fed_total += h * fed;
  t->worst = fmax(t->worst, fabs(inv - t->prev_inv - h * (fed - dep_flux(a))));
  t->prev_inv = inv;
  t->prev_t = a->t;
  return SF_OK;
}

int main(void) {
  char name[256];
  double worst_seen = 0.0;
  for (int m = 0; m < 2; m++)
    for (int xs = 0; xs < 3; xs++)
      for (int dc = 0; dc < 2; dc++)
        for (int ci = 0; ci < 2; ci++) {
          sf_ads_params p;
          ct_heap(&p, 60, 20);
          p.seg = m ? SF_ADS_SEG_QUADRATIC : SF_ADS_SEG_LINEAR;
          p.xscheme = xs ? SF_ADS_X_TVD : SF_ADS_X_UPWIND;
          p.limiter = xs == 2 ? SF_ADS_LIM_VANALBADA : SF_ADS_LIM_VANLEER;
          if (dc) p.D = 2e-5;
          p.c_inlet = ci ? 0.8 : 0.2;
          snprintf(name, sizeof name, "steady balance fed = deposited to 1e-10 (%s, %s, %s, c_inlet %.1f)",
                   m ? "quadratic" : "linear", xs == 0 ? "upwind" : xs == 1 ? "tvd/vanleer" : "tvd/vanalbada",
                   dc ? "constant D" : "C_D law", p.c_inlet);
          sf_ads *a = ct_solve(&p);
          const double fed = p.q * p.c_inlet;
          const double rel = a ? fabs(fed - dep_flux(a)) / fed : INFINITY;
          worst_seen = fmax(worst_seen, rel);
          sf_test(rel < 1e-10, name, "relative error %.3g", rel);
          snprintf(name, sizeof name, "c in [0, 1] (%s, %s, %s, c_inlet %.1f)", m ? "quadratic" : "linear",
                   xs == 0 ? "upwind" : xs == 1 ? "tvd/vanleer" : "tvd/vanalbada", dc ? "constant D" : "C_D law",
                   p.c_inlet);
          sf_test(a && bounded(a), name, "min %.17g max %.17g", a ? a->c_min : NAN, a ? a->c_max : NAN);
          if (a && m == 0 && xs == 1 && dc == 0) {
            snprintf(name, sizeof name, "solver's own balance agrees (c_inlet %.1f)", p.c_inlet);
            sf_test(a->mass_rel_err < 1e-10 && fabs(a->fed - fed) < 1e-14 * fed, name, "solver says %.3g, fed %.17g",
                    a->mass_rel_err, a->fed);
          }
          sf_ads_destroy(&a);
        }
  sf_test_note("worst steady relative balance error: %.3g", worst_seen);
  {
    sf_ads_params p;
    ct_heap(&p, 60, 20);
    p.kind = SF_ADS_DENSITY;
    p.d = 3e-3;
    p.rho_L = 2500;
    p.rho_H = 7500;
    p.seg = SF_ADS_SEG_QUADRATIC;
    sf_ads *a = ct_solve(&p);
    const double fed = p.q * p.c_inlet;
    const double rel = a ? fabs(fed - dep_flux(a)) / fed : INFINITY;
    sf_test(rel < 1e-10, "steady balance, density mixture (quadratic, tvd)", "relative error %.3g", rel);
    sf_test(a && bounded(a), "c in [0, 1], density mixture", "out of bounds");
    sf_ads_destroy(&a);
  }
  /* transient */
  for (int xs = 0; xs < 2; xs++) {
    sf_ads_params p;
    ct_heap(&p, 50, 20);
    p.seg = SF_ADS_SEG_QUADRATIC;
    p.xscheme = xs ? SF_ADS_X_TVD : SF_ADS_X_UPWIND;
    sf_ads *s = ct_solve(&p);
    p.mode = SF_ADS_TRANSIENT;
    p.dt = 0.5;
    p.t_end = 300.0;
    sf_ads *a = NULL;
    SF_TEST_REQUIRE(s && sf_ads_create(&a) == SF_OK, "create");
    a->par = p;
    SF_TEST_REQUIRE(sf_ads_setup(a) == SF_OK, "%s", sf_error_message());
    tctx t = {inventory(a), 0.0, 0.0, 0.0};
    SF_TEST_REQUIRE(sf_ads_solve_transient(a, on_step, &t) == SF_OK, "%s", sf_error_message());
    snprintf(name, sizeof name, "transient: inventory change = integrated fed - deposited every step (%s)",
             xs ? "tvd" : "upwind");
    sf_test(t.worst < 1e-10 * t.fed_total, name, "worst step imbalance %.3g m^2 (fed volume %.3g)", t.worst,
            t.fed_total);
    snprintf(name, sizeof name, "transient: solver's cumulative balance below 1e-10 (%s)", xs ? "tvd" : "upwind");
    sf_test(a->mass_rel_err < 1e-10, name, "%.3g", a->mass_rel_err);
    double d = 0.0;
    for (size_t n = 0; n < (size_t)p.nx * p.nz; n++) d = fmax(d, fabs(a->c[n] - s->c[n]));
    snprintf(name, sizeof name, "transient to t = 300 s reaches the steady solution (%s)", xs ? "tvd" : "upwind");
    sf_test(d < 1e-8, name, "max |c_transient - c_steady| = %.3g", d);
    snprintf(name, sizeof name, "transient: c in [0, 1] (%s)", xs ? "tvd" : "upwind");
    sf_test(bounded(a), name, "out of bounds");
    sf_test(a->steps == 600, "transient: t_end/dt steps taken", "steps %ld", a->steps);
    sf_ads_destroy(&a);
    sf_ads_destroy(&s);
  }
  return sf_test_summary();
}
