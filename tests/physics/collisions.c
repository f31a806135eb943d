/* Head-on binary collisions against the analytic linear spring-dashpot (contact_kernel.h).
 *
 * With k_n = m_eff (pi^2 + ln^2 e)/tc^2 and gamma_n = 2 m_eff (-ln e)/tc, and the force not
 * clipped, the overlap is delta(t) = v0/w exp(ln(e) t/tc) sin(w t) with w = pi/tc: the
 * contact lasts exactly tc and the rebound velocity is exactly e v0, whatever the masses.
 *
 * Cases (no gravity, mu = 0.4, tc = 1 ms, e = 0.8): equal spheres d = 2 mm; size ratio 3
 * (2 mm and 6 mm, same density); density ratio 10 (3 mm, 2500 and 25000 kg/m^3); a 2 mm
 * sphere onto an infinite plane wall. Each collision is run step by step at dt = tc/40,
 * tc/80 and tc/160 with three initial gap phases (the first touching step falls at 0.13,
 * 0.47 and 0.81 of a step after the true touch). Measured:
 *   e_meas  = -v_rel,n(after) / v_rel,n(before) (velocities are constant outside contact)
 *   tc_meas = time between the two zero crossings of the gap, each located by linear
 *             interpolation between the steps that bracket it.
 * Before contact the motion is uniform, so the first crossing is exact; the second has an
 * interpolation error ~ a dt^2/(8 v) ~ 0.06 (dt/tc)^2 tc (the dashpot force at delta = 0),
 * 4e-5 tc at tc/40, far below the tolerance.
 * Checks: |e_meas - e|/e < 1 % and |tc_meas - tc|/tc < 3 % at tc/40 (the worst phase), and
 * convergence: each error shrinks by at least 0.55 per halving of dt, unless it is already
 * below 1e-4 (round-off and interpolation floor). With --precision mixed (the single-precision
 * contact law, docs/precision.md) the same checks run, and each collision's e and t_c must
 * also match the double-precision run within 2e-5. */
#include <math.h>
#include <stdio.h>

#include "segflux/dem.h"
#include "sf_test.h"

#define TC 1e-3
#define E 0.8
#define MU 0.4
#define NPHASE 3
#define NDT 3

static const double phases[NPHASE] = {0.13, 0.47, 0.81};
static const int dtdiv[NDT] = {40, 80, 160};

typedef struct ccase {
  const char *name;
  double d1, rho1, d2, rho2; /* d2 = 0: wall */
} ccase;

typedef struct result {
  double e, tc;
  int ok;
} result;

static result collide(const ccase *cc, double dt, double phase) {
  result res = {0, 0, 0};
  sf_sim *sim = NULL;
  if (sf_sim_create(&sim) != SF_OK) return res;
  sim->precision = (sf_precision)sf_test_precision;
  sim->g[0] = sim->g[1] = sim->g[2] = 0.0;
  sim->contact.tc = TC;
  sim->contact.e = E;
  sim->contact.mu = MU;
  sim->dt = dt;
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = -0.02;
    sim->hi[d] = 0.02;
  }
  sf_species s1 = {.name = "a", .density = cc->rho1, .diameter = cc->d1};
  sf_species s2 = {.name = "b", .density = cc->d2 > 0 ? cc->rho2 : cc->rho1, .diameter = cc->d2 > 0 ? cc->d2 : cc->d1};
  int a = 0, b = 0;
  sf_sim_add_species(sim, &s1, &a);
  sf_sim_add_species(sim, &s2, &b);
  const double v0 = 0.2; /* approach speed, m/s: max overlap ~ v0 tc / pi = 64 um */
  const double r1 = 0.5 * cc->d1, r2 = 0.5 * cc->d2;
  /* the first touching sample comes (phase) of a step after the touch, 6 steps in */
  const double gap0 = v0 * dt * (6.0 - phase);
  if (cc->d2 > 0) {
    const double m1 = cc->rho1 * r1 * r1 * r1, m2 = cc->rho2 * r2 * r2 * r2;
    /* centre of mass at rest; the collision axis is x, offset from the grid lines */
    const double x1[3] = {-0.5 * gap0 - r1 + 1.234e-4, 3.1e-4, -2.7e-4};
    const double x2[3] = {0.5 * gap0 + r2 + 1.234e-4, 3.1e-4, -2.7e-4};
    const double v1[3] = {v0 * m2 / (m1 + m2), 0, 0}, v2[3] = {-v0 * m1 / (m1 + m2), 0, 0};
    sf_sim_add_particle(sim, 1, a, x1, v1, NULL, r1, 0);
    sf_sim_add_particle(sim, 2, b, x2, v2, NULL, r2, 0);
  } else {
    sf_wall w = {.name = "plane", .p = {-0.01, 0, 0}, .n = {1, 0, 0}};
    sf_sim_add_wall(sim, &w, NULL); /* inherits sim->contact */
    const double x1[3] = {-0.01 + r1 + gap0, 3.1e-4, -2.7e-4};
    const double v1[3] = {-v0, 0, 0};
    sf_sim_add_particle(sim, 1, a, x1, v1, NULL, r1, 0);
  }
  if (sf_sim_setup(sim) != SF_OK) {
    printf("  setup failed: %s\n", sf_error_message());
    sf_sim_destroy(&sim);
    return res;
  }
  /* gap and normal relative velocity (positive = separating) */
  double gap_prev = 0, t_prev = 0, t_in = -1, t_out = -1, vn_before = 0, vn_after = 0;
  const int nmax = (int)(3.0 * TC / dt) + 20;
  int after = -1;
  for (int k = 0; k <= nmax; k++) {
    if (k > 0 && sf_sim_run(sim, 1) != SF_OK) break;
    const long i = sf_sim_find(sim, 1);
    double gap, vn;
    if (cc->d2 > 0) {
      const long j = sf_sim_find(sim, 2);
      const double dx = sim->p.x[j] - sim->p.x[i], dy = sim->p.y[j] - sim->p.y[i], dz = sim->p.z[j] - sim->p.z[i];
      const double r = sqrt(dx * dx + dy * dy + dz * dz);
      gap = r - sim->p.r[i] - sim->p.r[j];
      vn = ((sim->p.vx[j] - sim->p.vx[i]) * dx + (sim->p.vy[j] - sim->p.vy[i]) * dy +
            (sim->p.vz[j] - sim->p.vz[i]) * dz) / r;
    } else {
      gap = sim->p.x[i] - (-0.01) - sim->p.r[i];
      vn = sim->p.vx[i];
    }
    const double t = sim->time;
    if (k == 0) vn_before = vn;
    if (k > 0 && t_in < 0 && gap_prev > 0 && gap <= 0) t_in = t_prev + (t - t_prev) * gap_prev / (gap_prev - gap);
    if (k > 0 && t_in >= 0 && t_out < 0 && gap_prev <= 0 && gap > 0) {
      t_out = t_prev + (t - t_prev) * gap_prev / (gap_prev - gap);
      after = k + 3;
    }
    if (k == after) {
      vn_after = vn;
      break;
    }
    gap_prev = gap;
    t_prev = t;
  }
  if (t_in >= 0 && t_out >= 0 && after > 0) {
    res.e = -vn_after / vn_before;
    res.tc = t_out - t_in;
    res.ok = 1;
  }
  sf_sim_destroy(&sim);
  return res;
}

/* With the mixed-precision law: the same collision in double precision must give e and t_c
 * within 2e-5 (relative). Single precision rounds each operand to 6e-8; a contact lasts
 * 40-160 steps, so even errors that all add up stay below 160 x 6e-8 = 1e-5. */
static void mixed_vs_double(const ccase *cc, int div, double phase, const result *rm) {
  sf_test_precision = 0;
  const result rd = collide(cc, TC / div, phase);
  sf_test_precision = 1;
  char name[200];
  const double de = fabs(rm->e - rd.e) / rd.e, dt = fabs(rm->tc - rd.tc) / rd.tc;
  snprintf(name, sizeof name,
           "%s: dt = tc/%d phase %.2f: mixed precision gives the e and t_c of double within 2e-5 (%.2e, %.2e)",
           cc->name, div, phase, de, dt);
  sf_test(rd.ok && de < 2e-5 && dt < 2e-5, name, "relative differences %.3e and %.3e", de, dt);
}

int main(int argc, char **argv) {
  sf_test_args(argc, argv);
  const ccase cases[] = {
      {"small-small", 2e-3, 2500, 2e-3, 2500},
      {"small-large", 2e-3, 2500, 6e-3, 2500},
      {"light-heavy", 3e-3, 2500, 3e-3, 25000},
      {"particle-wall", 2e-3, 2500, 0, 0},
  };
  char name[160];
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
    double ee[NDT][NPHASE], et[NDT][NPHASE];
    int allok = 1;
    for (int q = 0; q < NDT; q++)
      for (int ph = 0; ph < NPHASE; ph++) {
        const result r = collide(&cases[c], TC / dtdiv[q], phases[ph]);
        allok &= r.ok;
        if (sf_test_precision && r.ok) mixed_vs_double(&cases[c], dtdiv[q], phases[ph], &r);
        ee[q][ph] = fabs(r.e - E) / E;
        et[q][ph] = fabs(r.tc - TC) / TC;
        sf_test_note("%-13s dt = tc/%-3d phase %.2f: e = %.8f (rel err %.3e), tc = %.8e s (rel err %.3e)",
                     cases[c].name, dtdiv[q], phases[ph], r.e, ee[q][ph], r.tc, et[q][ph]);
      }
    snprintf(name, sizeof name, "%s: collision completed for every dt and phase", cases[c].name);
    sf_test(allok, name, "contact start or end not found");
    if (!allok) continue;
    double emax = 0, tmax = 0;
    for (int ph = 0; ph < NPHASE; ph++) {
      emax = fmax(emax, ee[0][ph]);
      tmax = fmax(tmax, et[0][ph]);
    }
    snprintf(name, sizeof name, "%s: restitution within 1%% at tc/40 (worst %.3e)", cases[c].name, emax);
    sf_test(emax < 0.01, name, "relative error %.4e", emax);
    snprintf(name, sizeof name, "%s: contact time within 3%% at tc/40 (worst %.3e)", cases[c].name, tmax);
    sf_test(tmax < 0.03, name, "relative error %.4e", tmax);
    for (int ph = 0; ph < NPHASE; ph++)
      for (int q = 1; q < NDT; q++) {
        snprintf(name, sizeof name, "%s: phase %.2f: restitution error converges tc/%d -> tc/%d (%.3e -> %.3e)",
                 cases[c].name, phases[ph], dtdiv[q - 1], dtdiv[q], ee[q - 1][ph], ee[q][ph]);
        sf_test(ee[q][ph] <= 0.55 * ee[q - 1][ph] || ee[q][ph] < 1e-4, name, "ratio %.3f > 0.55",
                ee[q][ph] / ee[q - 1][ph]);
        snprintf(name, sizeof name, "%s: phase %.2f: contact time error converges tc/%d -> tc/%d (%.3e -> %.3e)",
                 cases[c].name, phases[ph], dtdiv[q - 1], dtdiv[q], et[q - 1][ph], et[q][ph]);
        sf_test(et[q][ph] <= 0.55 * et[q - 1][ph] || et[q][ph] < 1e-4, name, "ratio %.3f > 0.55",
                et[q][ph] / et[q - 1][ph]);
      }
  }
  return sf_test_summary();
}
