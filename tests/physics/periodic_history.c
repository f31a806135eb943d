/* Tangential contact history survives neighbour rebuilds, re-sorting and the periodic wrap.
 *
 * Two spheres (d = 2 mm, rho = 2500) collide along x with a normal approach speed of 0.2 m/s
 * while sheared tangentially (v_y = +-0.1 m/s, v_z = -+0.05 m/s) and both drifting along +x
 * at 1.5 m/s; mu = 10 (sticking for most of the contact), e = 0.8, tc = 1 ms, dt = tc/200
 * (200 steps in contact), no gravity, box periodic in x, y and z.
 *   periodic: the pair straddles the x boundary (A just below hi, B just above lo, touching
 *             through the boundary); during the contact A crosses hi and is wrapped to the
 *             lo side, so the pair's image code changes and A and B swap places in the
 *             cell-sorted order (the spring must then be read back negated). A rebuild is
 *             forced before every step (sim->need_rebuild = 1).
 *   reference: the same pair with the same relative state in the middle of the box, only the
 *             natural (displacement-triggered) rebuilds.
 * Every step the spring of the pair is read from the neighbour list (oriented A - B) and
 * compared; at the end velocities, angular velocities and the relative position are
 * compared. Everything must agree to round-off: the two runs differ only in the rounding of
 * positions offset by the box length (1e-16 x 1e-2 m on positions, i.e. ~1e-12 relative on an
 * overlap of 1e-5 m) - the tolerance is 1e-8 relative. */
#include <math.h>
#include <stdio.h>

#include "segflux/dem.h"
#include "segflux/nbr.h"
#include "sf_test.h"

#define R 1e-3
#define L 0.012

static sf_sim *make(int straddle) {
  sf_sim *sim = NULL;
  if (sf_sim_create(&sim) != SF_OK) return NULL;
  sim->g[0] = sim->g[1] = sim->g[2] = 0.0;
  sim->contact.tc = 1e-3;
  sim->contact.e = 0.8;
  sim->contact.mu = 10.0;
  sim->dt = 1e-3 / 200;
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = 0.0;
    sim->hi[d] = L;
    sim->periodic[d] = 1;
  }
  sf_species sp = {.name = "s", .density = 2500, .diameter = 2 * R};
  sf_sim_add_species(sim, &sp, NULL);
  const double gap = 1e-7; /* touching after a few steps */
  const double xa = straddle ? L - R - 0.5 * gap : 0.3 * L;
  const double xb = straddle ? R + 0.5 * gap : xa + 2 * R + gap;
  const double y = 0.37 * L, z = 0.61 * L;
  const double va[3] = {1.5 + 0.1, 0.1, -0.05}, vb[3] = {1.5 - 0.1, -0.1, 0.05};
  const double xA[3] = {xa, y, z}, xB[3] = {xb, y, z};
  sf_sim_add_particle(sim, 1, 0, xA, va, NULL, R, 0);
  sf_sim_add_particle(sim, 2, 0, xB, vb, NULL, R, 0);
  if (sf_sim_setup(sim) != SF_OK) {
    printf("  setup failed: %s\n", sf_error_message());
    sf_sim_destroy(&sim);
    return NULL;
  }
  return sim;
}

/* Spring of the pair (1, 2) oriented as particle 1 minus particle 2; returns 0 if the pair
 * is not listed. */
static int pair_spring(const sf_sim *sim, double h[3]) {
  const sf_particles *p = &sim->p;
  const sf_nbr_list nl = sf_nbr_pairs(sim->nbr);
  for (size_t i = 0; i < p->n; i++)
    for (int32_t k = nl.off[i]; k < nl.off[i + 1]; k++) {
      const uint32_t j = nl.jl[k] & SF_NBR_INDEX_MASK;
      if (!((p->id[i] == 1 && p->id[j] == 2) || (p->id[i] == 2 && p->id[j] == 1))) continue;
      const double s = p->id[i] == 1 ? 1.0 : -1.0;
      for (int d = 0; d < 3; d++) h[d] = s * nl.hist[3 * (size_t)k + d];
      return 1;
    }
  return 0;
}

int main(void) {
  sf_threads_set(1);
  sf_sim *per = make(1), *ref = make(0);
  SF_TEST_REQUIRE(per && ref, "set-up failed");
  const int nsteps = 260;
  double maxdiff = 0.0, hmax = 0.0;
  int ncontact = 0, listed = 1, order_swapped = 0, wrapped = 0;
  const long first_a = sf_sim_find(per, 1), first_b = sf_sim_find(per, 2);
  const int a_before_b = first_a < first_b;
  const int64_t rebuilds_ref0 = ref->nrebuild, rebuilds_per0 = per->nrebuild;
  for (int s = 0; s < nsteps; s++) {
    per->need_rebuild = 1;
    SF_TEST_REQUIRE(sf_sim_run(per, 1) == SF_OK, "%s", sf_error_message());
    SF_TEST_REQUIRE(sf_sim_run(ref, 1) == SF_OK, "%s", sf_error_message());
    double hp[3], hr[3];
    const int lp = pair_spring(per, hp), lr = pair_spring(ref, hr);
    if (!lp || !lr) {
      listed = 0;
      continue;
    }
    const double nh = sqrt(hr[0] * hr[0] + hr[1] * hr[1] + hr[2] * hr[2]);
    if (nh > 0) ncontact++;
    hmax = fmax(hmax, nh);
    for (int d = 0; d < 3; d++) maxdiff = fmax(maxdiff, fabs(hp[d] - hr[d]));
    const long ia = sf_sim_find(per, 1), ib = sf_sim_find(per, 2);
    if ((ia < ib) != a_before_b) order_swapped = 1;
    if (per->p.x[ia] < 0.5 * L) wrapped = 1;
  }
  sf_test_note("%d steps, %d with a non-zero spring, max |xi| = %.4e m; rebuilds: periodic %lld, reference %lld",
               nsteps, ncontact, hmax, (long long)(per->nrebuild - rebuilds_per0),
               (long long)(ref->nrebuild - rebuilds_ref0));
  sf_test_note("max |xi_periodic - xi_reference| = %.3e m (%.3e relative)", maxdiff, maxdiff / hmax);
  sf_test(listed, "the pair stays in both neighbour lists", "pair missing from a list");
  sf_test(ncontact > 100, "the contact lasts over 100 steps (and rebuilds)", "%d steps", ncontact);
  sf_test(wrapped, "particle A crossed the periodic boundary and was wrapped", "A never wrapped");
  sf_test(order_swapped, "A and B swapped places in the sorted particle order", "order never changed");
  sf_test(per->nrebuild - rebuilds_per0 >= nsteps, "a rebuild before every step in the periodic run",
          "%lld rebuilds", (long long)(per->nrebuild - rebuilds_per0));
  sf_test(hmax > 1e-6 && maxdiff <= 1e-8 * hmax, "tangential spring identical to round-off at every step",
          "max diff %.3e of %.3e", maxdiff, hmax);
  /* final state */
  double dv = 0, vs = 0, dw = 0, ws = 0, dx = 0;
  for (int64_t id = 1; id <= 2; id++) {
    const long i = sf_sim_find(per, id), j = sf_sim_find(ref, id);
    const double v1[3] = {per->p.vx[i], per->p.vy[i], per->p.vz[i]}, v2[3] = {ref->p.vx[j], ref->p.vy[j], ref->p.vz[j]};
    const double w1[3] = {per->p.wx[i], per->p.wy[i], per->p.wz[i]}, w2[3] = {ref->p.wx[j], ref->p.wy[j], ref->p.wz[j]};
    for (int d = 0; d < 3; d++) {
      dv = fmax(dv, fabs(v1[d] - v2[d]));
      vs = fmax(vs, fabs(v2[d]));
      dw = fmax(dw, fabs(w1[d] - w2[d]));
      ws = fmax(ws, fabs(w2[d]));
    }
    sf_test_note("particle %lld: v = (%.12f, %.12f, %.12f) periodic, (%.12f, %.12f, %.12f) reference", (long long)id,
                 v1[0], v1[1], v1[2], v2[0], v2[1], v2[2]);
    sf_test_note("             w = (%.9f, %.9f, %.9f) periodic, (%.9f, %.9f, %.9f) reference", w1[0], w1[1], w1[2],
                 w2[0], w2[1], w2[2]);
  }
  {
    /* separation vector B - A, minimum image */
    const long a1 = sf_sim_find(per, 1), b1 = sf_sim_find(per, 2), a2 = sf_sim_find(ref, 1), b2 = sf_sim_find(ref, 2);
    const double s1[3] = {per->p.x[b1] - per->p.x[a1], per->p.y[b1] - per->p.y[a1], per->p.z[b1] - per->p.z[a1]};
    const double s2[3] = {ref->p.x[b2] - ref->p.x[a2], ref->p.y[b2] - ref->p.y[a2], ref->p.z[b2] - ref->p.z[a2]};
    for (int d = 0; d < 3; d++) {
      double q = s1[d] - s2[d];
      q -= L * round(q / L);
      dx = fmax(dx, fabs(q));
    }
  }
  sf_test_note("max |dv| = %.3e m/s, max |dw| = %.3e rad/s, relative separation differs by %.3e m", dv, dw, dx);
  sf_test(ws > 1.0, "the shear produced spin", "max |w| = %g rad/s", ws);
  sf_test(dv <= 1e-8 * vs, "velocities agree to round-off", "max diff %.3e of %.3e", dv, vs);
  sf_test(dw <= 1e-8 * ws, "angular velocities agree to round-off", "max diff %.3e of %.3e", dw, ws);
  sf_test(dx <= 1e-12, "relative positions agree to round-off (1e-12 m)", "max diff %.3e m", dx);
  sf_sim_destroy(&per);
  sf_sim_destroy(&ref);
  return sf_test_summary();
}
