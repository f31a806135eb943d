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
 * model offset fits inside); a second, tighter check (0.2 %) compares with the model's own
 * prediction v_t' = v_t - c mu (v_n + v_n'), omega' = 5 c mu (v_n + v_n') / (2R). */
#include <math.h>
#include <stdio.h>

#include "segflux/dem.h"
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

int main(void) {
  const double R = 1e-3, vn = 0.1, vt = 1.0;
  const double c = positive_impulse_factor(E);
  sf_test_note("positive-part impulse factor c(e = %.2f) = %.6f", E, c);
  const double phases[] = {0.21, 0.68};
  char name[200];
  for (int ph = 0; ph < 2; ph++) {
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
    sf_species sp = {.name = "s", .density = 2500, .diameter = 2 * R};
    sf_sim_add_species(sim, &sp, NULL);
    sf_wall w = {.name = "floor", .p = {0, 0, -0.01}, .n = {0, 0, 1}};
    sf_sim_add_wall(sim, &w, NULL);
    const double gap0 = vn * sim->dt * (5.0 - phases[ph]);
    const double x[3] = {-0.005, 1e-4, -0.01 + R + gap0}, v[3] = {vt, 0, -vn};
    sf_sim_add_particle(sim, 1, 0, x, v, NULL, R, 0);
    SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "%s", sf_error_message());
    int touched = 0, done = 0, maxw = 0;
    for (int k = 0; k < 400 && !done; k++) {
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
    sf_test_note("phase %.2f: v_n' = %.8f (e = %.6f), v_t' = %.8f, omega' = (%.4g, %.8f, %.4g) rad/s, "
                 "lateral v_y' = %.3g",
                 phases[ph], vn1, vn1 / vn, vt1, wx, wy, wz, sim->p.vy[i]);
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

    snprintf(name, sizeof name, "phase %.2f: normal rebound e within 1%%", phases[ph]);
    sf_test_rel(vn1 / vn, E, 0.01, name);
    snprintf(name, sizeof name, "phase %.2f: v_t' = v_t - mu (v_n + v_n') within 1%%", phases[ph]);
    sf_test_rel(vt1, vt - MU * sum_meas, 0.01, name);
    snprintf(name, sizeof name, "phase %.2f: |omega'| = 5 mu (v_n + v_n') / (2R) within 1%%", phases[ph]);
    sf_test_rel(wmag, 5 * MU * sum_meas / (2 * R), 0.01, name);
    snprintf(name, sizeof name, "phase %.2f: spin about +y (n x t), no other components", phases[ph]);
    sf_test(wy > 0 && fabs(wx) < 1e-9 * wmag && fabs(wz) < 1e-9 * wmag, name, "omega = (%g, %g, %g)", wx, wy, wz);
    snprintf(name, sizeof name, "phase %.2f: v_t' = v_t - c mu (v_n + v_n') within 0.2%% (model)", phases[ph]);
    sf_test_rel(vt1, vt - c * MU * sum_meas, 0.002, name);
    snprintf(name, sizeof name, "phase %.2f: |omega'| = 5 c mu (v_n + v_n') / (2R) within 0.2%% (model)", phases[ph]);
    sf_test_rel(wmag, 5 * c * MU * sum_meas / (2 * R), 0.002, name);
    snprintf(name, sizeof name, "phase %.2f: still sliding at separation (v_t' - R omega' > 0)", phases[ph]);
    sf_test(vt1 - R * wy > 0.5, name, "slip velocity %g", vt1 - R * wy);
    sf_sim_destroy(&sim);
  }
  return sf_test_summary();
}
