/* Oblique impact of a sphere (d = 2 mm, rho = 2500) on a frictional infinite plane wall in
 * gross sliding: mu = 0.4, e = 0.8, tc = 1 ms, dt = tc/40, v_n = 0.1 m/s towards the wall,
 * v_t = 1 m/s, no initial spin, no gravity.
 *
 * Rigid-body impulse theory with sliding throughout the contact (the slip velocity falls by
 * 3.5 mu (1+e) v_n = 0.25 m/s < v_t, so it never reverses) gives
 *   v_t' = v_t - mu (1+e) v_n,   |omega'| = 5 mu (1+e) v_n / (2 R),
 * with the spin about n x t (here +y for motion along +x on a floor with normal +z).
 * (1+e) v_n is formed from the measured normal rebound, v_n + v_n'; results are also
 * reported against the nominal e.
 *
 * Model detail: the normal force k delta - gamma v_n is not clipped, so it turns slightly
 * attractive in the last 4.5 % of the contact (dashpot tail) while the Coulomb limit uses
 * max(F_n, 0). The friction impulse is therefore mu * int max(F_n, 0) dt, which for e = 0.8
 * exceeds mu * (normal impulse) by the factor c = 1.0045 (quadrature of the analytic
 * oscillator below). The impulse-theory checks use the requested 1 % tolerance (the 0.45 %
 * model offset fits inside); a second, tighter check compares with the model's own
 * prediction v_t' = v_t - c mu (v_n + v_n'), omega' = 5 c mu (v_n + v_n') / (2R).
 *
 * Wall spring history: a slow (sticking) impact run with a neighbour rebuild forced before
 * every step must give the same rebound as without (1e-12), while zeroing the spring every
 * step (control) changes it measurably.
 *
 * Discretisation: the friction impulse is the sum over steps of mu max(F_n, 0) dt, a
 * rectangle rule whose samples sit at an offset s in [0, 1) of a step after the touch. The
 * dashpot makes F_n jump to gamma_n v_n at the touch, so the sum is off by about
 * (1/2 - s) dt F_n(0+), i.e. a relative error up to (dt / 2tc) (-2 ln e)/(1+e) = 0.31 % at
 * tc/40 (measured over 20 phases: -0.22 % ... +0.27 % on omega'). The model check allows that
 * bound plus 0.05 %; it is run at tc/40 (two phases) and tc/160 (bound 0.08 % + 0.05 %). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "segflux/dem.h"
#include "segflux/nbr.h"
#include "sf_test.h"

#define TC 1e-3
#define E 0.8
#define MU 0.4

/* c = int max(F,0) dt / int F dt over the analytic linear spring-dashpot contact. */
static double positive_impulse_factor(double e) {
  const double z = -log(e), w = 3.14159265358979323846; /* tc = 1 */
  const int n = 200000;
  double jt = 0.0, jp = 0.0;
  for (int k = 0; k < n; k++) {
    const double t = (k + 0.5) / n;
    const double d = exp(-z * t) * sin(w * t) / w;
    const double dd = exp(-z * t) * (cos(w * t) - z / w * sin(w * t));
    const double f = (w * w + z * z) * d + 2.0 * z * dd;
    jt += f;
    jp += f > 0.0 ? f : 0.0;
  }
  return jp / jt;
}

/* A slow oblique impact (v_t = 0.02 m/s << 3.5 mu (1+e) v_n: the contact sticks) run
 * step by step. mode 0: plain; 1: a neighbour rebuild forced before every step; 2: the wall
 * spring zeroed after every step (a control showing that the comparison of 0 and 1 is
 * sensitive to a lost spring). out: v_n', v_t', omega'; returns the number of rebuilds. */
static int64_t run_stick(int mode, double out[5]) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "%s", sf_error_message());
  sim->g[0] = sim->g[1] = sim->g[2] = 0.0;
  sim->contact.tc = TC;
  sim->contact.e = E;
  sim->contact.mu = MU;
  sim->dt = TC / 40;
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = -0.02;
    sim->hi[d] = 0.02;
  }
  sf_species sp = {.name = "s", .density = 2500, .diameter = 2e-3};
  sf_sim_add_species(sim, &sp, NULL);
  sf_wall w = {.name = "floor", .p = {0, 0, -0.01}, .n = {0, 0, 1}};
  sf_sim_add_wall(sim, &w, NULL);
  const double x[3] = {0.001, 1e-4, -0.01 + 1e-3 + 0.1 * sim->dt * 4.6}, v[3] = {0.02, 0.01, -0.1};
  sf_sim_add_particle(sim, 1, 0, x, v, NULL, 1e-3, 0);
  SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "%s", sf_error_message());
  const int64_t nreb0 = sim->nrebuild;
  int touched = 0;
  for (int k = 0; k < 400; k++) {
    if (mode == 1) sim->need_rebuild = 1;
    SF_TEST_REQUIRE(sf_sim_run(sim, 1) == SF_OK, "%s", sf_error_message());
    if (mode == 2)
      for (size_t q = 0; q < 3 * sf_nbr_wall_list(sim->nbr).n; q++) sf_nbr_wall_list(sim->nbr).wh[q] = 0.0;
    if (sim->wall_contacts > 0) touched = 1;
    if (touched && sim->wall_contacts == 0) break;
  }
  sf_sim_run(sim, 3);
  const long i = sf_sim_find(sim, 1);
  const double r[5] = {sim->p.vz[i], sim->p.vx[i], sim->p.wx[i], sim->p.wy[i], sim->p.wz[i]};
  memcpy(out, r, sizeof r);
  const int64_t nreb = sim->nrebuild - nreb0;
  sf_sim_destroy(&sim);
  return nreb;
}

static double max_rel_diff(const double *a, const double *b, int n) {
  double d = 0.0;
  for (int q = 0; q < n; q++) d = fmax(d, fabs(a[q] - b[q]) / fmax(fabs(b[q]), 1e-3));
  return d;
}

int main(void) {
  const double R = 1e-3, vn = 0.1, vt = 1.0;
  const double c = positive_impulse_factor(E);
  sf_test_note("positive-part impulse factor c(e = %.2f) = %.6f", E, c);
  const double phases[] = {0.21, 0.68, 0.68};
  const int dtdiv[] = {40, 40, 160};
  char name[200];
  for (int ph = 0; ph < 3; ph++) {
    sf_sim *sim = NULL;
    SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "%s", sf_error_message());
    sim->g[0] = sim->g[1] = sim->g[2] = 0.0;
    sim->contact.tc = TC;
    sim->contact.e = E;
    sim->contact.mu = MU;
    sim->dt = TC / dtdiv[ph];
    const double tol_model = 0.5 / dtdiv[ph] * (-2.0 * log(E)) / (1.0 + E) + 5e-4;
    for (int d = 0; d < 3; d++) {
      sim->lo[d] = -0.02;
      sim->hi[d] = 0.02;
    }
    sf_species sp = {.name = "s", .density = 2500, .diameter = 2 * R};
    sf_sim_add_species(sim, &sp, NULL);
    sf_wall w = {.name = "floor", .p = {0, 0, -0.01}, .n = {0, 0, 1}};
    sf_sim_add_wall(sim, &w, NULL);
    const double gap0 = vn * sim->dt * (5.0 - phases[ph]);
    const double x[3] = {-0.005, 1e-4, -0.01 + R + gap0}, v[3] = {vt, 0, -vn};
    sf_sim_add_particle(sim, 1, 0, x, v, NULL, R, 0);
    SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "%s", sf_error_message());
    int touched = 0, done = 0, maxw = 0;
    for (int k = 0; k < 20 * dtdiv[ph] && !done; k++) {
      SF_TEST_REQUIRE(sf_sim_run(sim, 1) == SF_OK, "%s", sf_error_message());
      const int nw = (int)sim->wall_contacts;
      if (nw > maxw) maxw = nw;
      if (nw > 0) touched = 1;
      if (touched && nw == 0) done = k;
    }
    SF_TEST_REQUIRE(done, "the contact did not end");
    sf_sim_run(sim, 3);
    const long i = sf_sim_find(sim, 1);
    const double vn1 = sim->p.vz[i], vt1 = sim->p.vx[i];
    const double wx = sim->p.wx[i], wy = sim->p.wy[i], wz = sim->p.wz[i];
    const double wmag = sqrt(wx * wx + wy * wy + wz * wz);
    const double sum_meas = vn + vn1, sum_nom = (1.0 + E) * vn;
    sf_test_note("tc/%d phase %.2f: v_n' = %.8f (e = %.6f), v_t' = %.8f, omega' = (%.4g, %.8f, %.4g) rad/s, "
                 "lateral v_y' = %.3g",
                 dtdiv[ph], phases[ph], vn1, vn1 / vn, vt1, wx, wy, wz, sim->p.vy[i]);
    sf_test_note("  impulse theory (measured e): v_t' = %.8f, |omega'| = %.8f", vt - MU * sum_meas,
                 5 * MU * sum_meas / (2 * R));
    sf_test_note("  impulse theory (nominal e):  v_t' = %.8f, |omega'| = %.8f", vt - MU * sum_nom,
                 5 * MU * sum_nom / (2 * R));
    sf_test_note("  model (c = %.5f):            v_t' = %.8f, |omega'| = %.8f", c, vt - c * MU * sum_meas,
                 5 * c * MU * sum_meas / (2 * R));
    sf_test_note("  rel. dev. from impulse theory (measured e): v_t' %.3e, omega' %.3e; (nominal e): %.3e, %.3e",
                 fabs(vt1 - (vt - MU * sum_meas)) / (vt - MU * sum_meas),
                 fabs(wmag - 5 * MU * sum_meas / (2 * R)) / (5 * MU * sum_meas / (2 * R)),
                 fabs(vt1 - (vt - MU * sum_nom)) / (vt - MU * sum_nom),
                 fabs(wmag - 5 * MU * sum_nom / (2 * R)) / (5 * MU * sum_nom / (2 * R)));

    snprintf(name, sizeof name, "tc/%d phase %.2f: normal rebound e within 1%%", dtdiv[ph], phases[ph]);
    sf_test_rel(vn1 / vn, E, 0.01, name);
    snprintf(name, sizeof name, "tc/%d phase %.2f: v_t' = v_t - mu (v_n + v_n') within 1%%", dtdiv[ph], phases[ph]);
    sf_test_rel(vt1, vt - MU * sum_meas, 0.01, name);
    snprintf(name, sizeof name, "tc/%d phase %.2f: |omega'| = 5 mu (v_n + v_n') / (2R) within 1%%", dtdiv[ph], phases[ph]);
    sf_test_rel(wmag, 5 * MU * sum_meas / (2 * R), 0.01, name);
    snprintf(name, sizeof name, "tc/%d phase %.2f: spin about +y (n x t), no other components", dtdiv[ph], phases[ph]);
    sf_test(wy > 0 && fabs(wx) < 1e-9 * wmag && fabs(wz) < 1e-9 * wmag, name, "omega = (%g, %g, %g)", wx, wy, wz);
    snprintf(name, sizeof name, "tc/%d phase %.2f: v_t' = v_t - c mu (v_n + v_n') within %.2f%% (model)", dtdiv[ph], phases[ph], 100 * tol_model);
    sf_test_rel(vt1, vt - c * MU * sum_meas, tol_model, name);
    snprintf(name, sizeof name, "tc/%d phase %.2f: |omega'| = 5 c mu (v_n + v_n') / (2R) within %.2f%% (model)", dtdiv[ph], phases[ph], 100 * tol_model);
    sf_test_rel(wmag, 5 * c * MU * sum_meas / (2 * R), tol_model, name);
    snprintf(name, sizeof name, "tc/%d phase %.2f: still sliding at separation (v_t' - R omega' > 0)", dtdiv[ph], phases[ph]);
    sf_test(vt1 - R * wy > 0.5, name, "slip velocity %g", vt1 - R * wy);
    sf_sim_destroy(&sim);
  }
  {
    double plain[5], forced[5], lost[5];
    run_stick(0, plain);
    const int64_t nreb = run_stick(1, forced);
    run_stick(2, lost);
    const double d_forced = max_rel_diff(forced, plain, 5), d_lost = max_rel_diff(lost, plain, 5);
    sf_test_note("sticking impact (v_t = 0.02 m/s): v_t' = %.10f, omega' = (%.6f, %.6f); forced rebuilds (%lld): "
                 "max rel. diff %.2e; spring zeroed every step (control): v_t' = %.10f, diff %.2e",
                 plain[1], plain[2], plain[3], (long long)nreb, d_forced, lost[1], d_lost);
    sf_test(nreb >= 40 && d_forced <= 1e-12, "wall spring survives a rebuild before every step (same rebound, 1e-12)",
            "%lld rebuilds, max relative difference %.3e", (long long)nreb, d_forced);
    sf_test(d_lost > 1e-3, "control: losing the wall spring would change the rebound by > 0.1%",
            "difference only %.3e", d_lost);
  }
  return sf_test_summary();
}
