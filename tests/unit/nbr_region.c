/* The feed's free-space snapshot (sf_nbr_region, src/nbr/nbr_region.c) against the query it
 * replaces (sf_nbr_is_free) and against brute force. A dense gas with a fast fraction in a
 * box walled on all six faces is stepped (the lists rebuilt and particles re-listed in place
 * between builds, so every grid the query searches is in use); every 10 steps a region is set
 * up over a sub-box and 3000 random spheres (radius and clearance of the feed's kind, centres
 * inside the sub-box, some outside it, some with a cut above the region's) must get the same
 * answer from both, and the answer of a brute-force test over all particles and walls; then
 * particles are inserted into free spots and the queries repeated, so that the particles
 * placed after the set-up are seen too. Both answers must occur, or the test proves nothing. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "segflux/dem.h"
#include "segflux/nbr.h"
#include "sf_test.h"

static uint64_t rng_state = 0x2545f4914f6cdd1dull;
static double urand(void) { /* xorshift64*, deterministic */
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

/* 1 when the sphere keeps `clearance` from every particle and wall (all of them, directly). */
static int brute_free(const sf_sim *sim, const double x[3], double r, double clearance) {
  const sf_particles *p = &sim->p;
  for (size_t j = 0; j < p->n; j++) {
    const double dx = x[0] - p->x[j], dy = x[1] - p->y[j], dz = x[2] - p->z[j], m = r + clearance + p->r[j];
    if (dx * dx + dy * dy + dz * dz < m * m) return 0;
  }
  for (int w = 0; w < sim->nwalls; w++) {
    const sf_wall *wl = &sim->walls[w];
    const double d = (x[0] - wl->p[0]) * wl->n[0] + (x[1] - wl->p[1]) * wl->n[1] + (x[2] - wl->p[2]) * wl->n[2];
    if (d < r + clearance) return 0;
  }
  return 1;
}

static sf_sim *make_gas(void) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "create");
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = 0.0;
    sim->hi[d] = 0.03;
  }
  sim->g[2] = 0.0;
  sim->max_initial_overlap = 1e9;
  sim->fast_skin = 4.0;
  for (int d = 0; d < 3; d++)
    for (int side = 0; side < 2; side++) {
      sf_wall w = {.bounded = 0};
      snprintf(w.name, sizeof w.name, "%c%s", "xyz"[d], side ? "hi" : "lo");
      w.p[d] = side ? sim->hi[d] : sim->lo[d];
      w.n[d] = side ? -1.0 : 1.0;
      w.contact = sim->contact;
      SF_TEST_REQUIRE(sf_sim_add_wall(sim, &w, NULL) == SF_OK, "wall: %s", sf_error_message());
    }
  sf_species sp = {.density = 2500, .diameter = 2e-3, .spread = 0.1};
  snprintf(sp.name, sizeof sp.name, "s");
  SF_TEST_REQUIRE(sf_sim_add_species(sim, &sp, NULL) == SF_OK, "species");
  for (size_t k = 0; k < 1200; k++) {
    double x[3], v[3];
    for (int d = 0; d < 3; d++) x[d] = 0.001 + 0.028 * urand();
    const double speed = urand() < 0.3 ? 2.0 * urand() : 0.1 * urand();
    for (int d = 0; d < 3; d++) v[d] = speed * (2.0 * urand() - 1.0);
    SF_TEST_REQUIRE(sf_sim_add_particle(sim, 0, 0, x, v, NULL, 0.5e-3 * (0.9 + 0.2 * urand()), 0) == SF_OK, "add");
  }
  SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "setup: %s", sf_error_message());
  return sim;
}

int main(void) {
  sf_sim *sim = make_gas();
  sf_nbr_region *rg = NULL;
  SF_TEST_REQUIRE(sf_nbr_region_create(&rg) == SF_OK, "region");
  const double clearance = 0.25 * sim->skin, rmax = 0.55e-3;
  size_t nq = 0, differ = 0, wrong = 0, nfree = 0, ninserted = 0;
  for (int s = 1; s <= 200; s++) {
    SF_TEST_REQUIRE(sf_sim_run(sim, 1) == SF_OK, "run: %s", sf_error_message());
    if (s % 10) continue;
    double lo[3], hi[3];
    for (int d = 0; d < 3; d++) {
      lo[d] = 0.03 * 0.4 * urand();
      hi[d] = lo[d] + 0.005 + 0.012 * urand();
    }
    SF_TEST_REQUIRE(sf_nbr_region_setup(rg, sim, lo, hi, rmax + clearance) == SF_OK, "region setup: %s",
                    sf_error_message());
    for (int pass = 0; pass < 2; pass++) {
      for (int q = 0; q < 1500; q++) {
        double x[3];
        for (int d = 0; d < 3; d++) x[d] = lo[d] - 0.001 + (hi[d] - lo[d] + 0.002) * urand();
        const double r = (q % 50 == 0 ? 1.2 : 0.45 + 0.55 * urand()) * rmax; /* some above the cut */
        const int a = sf_nbr_region_is_free(rg, sim, x, r, clearance), b = sf_nbr_is_free(sim, x, r, clearance);
        const int c = brute_free(sim, x, r, clearance);
        differ += a != b;
        wrong += a != c;
        nfree += a;
        nq++;
        if (pass == 0 && a && ninserted < 400 && q % 3 == 0) { /* placed after the set-up */
          const double v[3] = {0.0, 0.0, -0.5};
          SF_TEST_REQUIRE(sf_sim_insert_particle(sim, 0, x, v, r) == SF_OK, "insert: %s", sf_error_message());
          ninserted++;
        }
      }
    }
  }
  sf_test(differ == 0, "the region's answers are those of sf_nbr_is_free", "%zu of %zu differ", differ, nq);
  sf_test(wrong == 0, "the region's answers are those of brute force", "%zu of %zu differ", wrong, nq);
  sf_test(nfree > nq / 20 && nfree < nq - nq / 20, "both answers occur", "%zu free of %zu", nfree, nq);
  sf_test(ninserted > 50, "particles were placed after set-ups", "%zu", ninserted);
  sf_test(sim->causes.relists > 0 && sim->nrebuild > 1, "the gas was re-listed in place and rebuilt",
          "%lld steps re-listed, %lld rebuilds", (long long)sim->causes.relists, (long long)sim->nrebuild);
  printf("# %zu queries, %zu free, %zu inserted, %lld rebuilds, %lld steps re-listed\n", nq, nfree, ninserted,
         (long long)sim->nrebuild, (long long)sim->causes.relists);
  sf_nbr_region_destroy(&rg);
  sf_sim_destroy(&sim);
  return sf_test_summary();
}
