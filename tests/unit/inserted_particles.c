/* Particles inserted between neighbour-list builds (the heap feed: sf_sim_insert_particle does
 * not force a rebuild) have no list entries until the next build. Everything that walks the
 * list must stop at the particles the list covers: here 10 particles are built, then 3000 are
 * inserted (far more than the list arrays' spare capacity), and the health check and the
 * elastic energy must see exactly the built pairs (the sanitizer build turns a read past the
 * list into a failure; before the fix this crashed a sweep case with SIGSEGV), then the next
 * build (in a run: when a displacement exceeds skin/2) brings the new particles into it. */
#include <math.h>

#include "segflux/dem.h"
#include "segflux/nbr.h"
#include "sf_test.h"

int main(void) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "create");
  sim->g[0] = sim->g[1] = sim->g[2] = 0.0;
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = 0.0;
    sim->hi[d] = 0.4;
  }
  sf_species s = {.name = "a", .density = 2500, .diameter = 2e-3};
  int a = 0;
  SF_TEST_REQUIRE(sf_sim_add_species(sim, &s, &a) == SF_OK, "species");
  /* one overlapping pair (overlap 1e-5 m) among 10 particles */
  for (int k = 0; k < 10; k++) {
    const double x[3] = {0.01 + 0.004 * k + (k == 1 ? -0.00201 : 0.0), 0.01, 0.01}, v[3] = {0, 0, 0};
    SF_TEST_REQUIRE(sf_sim_add_particle(sim, k, a, x, v, NULL, 1e-3, 0) == SF_OK, "add");
  }
  SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "setup: %s", sf_error_message());
  const double u0 = sf_sim_elastic_energy(sim);
  for (int k = 0; k < 3000; k++) {
    const double x[3] = {0.01 + 0.005 * (k % 70), 0.05 + 0.005 * ((k / 70) % 40), 0.2 + 0.005 * (k / 2800)};
    const double v[3] = {0, 0, 0};
    SF_TEST_REQUIRE(sf_sim_insert_particle(sim, a, x, v, 1e-3) == SF_OK, "insert: %s", sf_error_message());
  }
  sf_test(sim->p.n == 3010 && sf_nbr_nbuilt(sim->nbr) == 10, "3000 particles inserted after a build of 10", "n %zu built %zu",
          sim->p.n, sf_nbr_nbuilt(sim->nbr));
  sf_test(sf_sim_health(sim, 0.1) == SF_OK, "health check with inserted particles: only the listed pairs", "%s",
          sf_error_message());
  sf_test_rel(sf_sim_elastic_energy(sim), u0, 1e-12, "elastic energy with inserted particles: the listed pairs only");
  SF_TEST_REQUIRE(sf_sim_rebuild(sim) == SF_OK, "build: %s", sf_error_message());
  sf_test(sf_nbr_nbuilt(sim->nbr) == sim->p.n, "the next build lists the inserted particles", "built %zu of %zu",
          sf_nbr_nbuilt(sim->nbr), sim->p.n);
  sf_test(sf_sim_health(sim, 0.1) == SF_OK, "health check after the rebuild", "%s", sf_error_message());
  sf_sim_destroy(&sim);
  return sf_test_summary();
}
