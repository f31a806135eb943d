/* A settled bidisperse bed carries its weight on the floor.
 *
 * 320 spheres (d = 2 mm and 3 mm, rho = 2500, species drawn at random with a fixed seed) start
 * on a simple cubic lattice (spacing 3.2 mm, small random velocities) in a box periodic in x
 * and y (25.6 mm x 25.6 mm) above an infinite floor wall z = 0 (normal +z), g = -9.81 z,
 * tc = 1 ms, e = 0.3, mu = 0.5, dt = tc/40. After settling (kinetic energy, translational
 * plus rotational, below 1e-5 M g d: about 10^4 steps, the last of it slow rolling creep) the
 * force the particles exert on the floor, walls[0].force, averaged over T = 2000 steps, must
 * equal the total weight: -F_z = sum m g within 0.5 %, and F_x, F_y ~ 0.
 *
 * Sign convention (forces.c): walls[w].force accumulates minus the wall's force on each
 * particle, i.e. the force on the wall, so a bed resting on a floor pushes it along -z.
 * Momentum balance over the averaging window: <F_wall,z> = -M g - (P_z(T) - P_z(0))/T, and
 * |P_z| <= sqrt(2 M KE), so residual motion shifts the mean by at most 2 sqrt(2 M KE)/T, which
 * the test evaluates and requires below 0.5 % of M g (0.3 % at KE = 1e-5 M g d) before
 * comparing. Measured deviation: a few 1e-5. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "segflux/dem.h"
#include "sf_test.h"

static uint64_t rng_state = 2024;
static double rng_uniform(void) {
  uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

int main(int argc, char **argv) {
  sf_test_args(argc, argv);
  sf_threads_set(1);
  const double sp = 3.2e-3, g = 9.81;
  const int nx = 8, ny = 8, nz = 5;
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "%s", sf_error_message());
  sim->precision = (sf_precision)sf_test_precision;
  sim->g[0] = sim->g[1] = 0.0;
  sim->g[2] = -g;
  sim->contact.tc = 1e-3;
  sim->contact.e = 0.3;
  sim->contact.mu = 0.5;
  sim->lo[0] = sim->lo[1] = sim->lo[2] = 0.0;
  sim->hi[0] = nx * sp;
  sim->hi[1] = ny * sp;
  sim->hi[2] = 0.03;
  sim->periodic[0] = sim->periodic[1] = 1;
  sf_species small = {.name = "small", .density = 2500, .diameter = 2e-3};
  sf_species large = {.name = "large", .density = 2500, .diameter = 3e-3};
  int is = 0, il = 0;
  sf_sim_add_species(sim, &small, &is);
  sf_sim_add_species(sim, &large, &il);
  sf_wall floor_wall = {.name = "floor", .p = {0, 0, 0}, .n = {0, 0, 1}};
  SF_TEST_REQUIRE(sf_sim_add_wall(sim, &floor_wall, NULL) == SF_OK, "%s", sf_error_message());
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++) {
        const int big = rng_uniform() < 0.5;
        const double x[3] = {(i + 0.5) * sp, (j + 0.5) * sp, 1.7e-3 + k * sp};
        const double v[3] = {0.05 * (rng_uniform() - 0.5), 0.05 * (rng_uniform() - 0.5), 0.05 * (rng_uniform() - 0.5)};
        SF_TEST_REQUIRE(sf_sim_add_particle(sim, 0, big ? il : is, x, v, NULL, big ? 1.5e-3 : 1e-3, 0) == SF_OK, "%s",
                        sf_error_message());
      }
  SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "%s", sf_error_message());
  double M = 0.0, dmean = 0.0;
  for (size_t i = 0; i < sim->p.n; i++) {
    M += sim->p.m[i];
    dmean += 2.0 * sim->p.r[i] / (double)sim->p.n;
  }
  const double W = M * g;
  /* settle: run in chunks until the kinetic energy is tiny */
  const double ke_tol = 1e-5 * M * g * dmean;
  double ke = INFINITY, kr = 0.0;
  int64_t steps = 0;
  while (steps < 30000) {
    SF_TEST_REQUIRE(sf_sim_run(sim, 250) == SF_OK, "%s", sf_error_message());
    steps += 250;
    sf_sim_energy(sim, &ke, &kr);
    if (ke + kr < ke_tol) break;
  }
  sf_test_note("settled after %lld steps (%.3f s): KE = %.3e J = %.3e M g d, %lld particle and %lld wall contacts",
               (long long)steps, sim->time, ke + kr, (ke + kr) / (M * g * dmean), (long long)sim->contacts,
               (long long)sim->wall_contacts);
  sf_test(ke + kr < ke_tol, "bed settled (KE < 1e-5 M g d)", "KE = %.3e M g d after %lld steps",
          (ke + kr) / (M * g * dmean), (long long)steps);
  /* average the floor force over a window T */
  double f[3] = {0, 0, 0}, ke_max = ke;
  const int navg = 2000;
  for (int s = 0; s < navg; s++) {
    SF_TEST_REQUIRE(sf_sim_run(sim, 1) == SF_OK, "%s", sf_error_message());
    for (int d = 0; d < 3; d++) f[d] += sim->walls[0].force[d] / navg;
  }
  sf_sim_energy(sim, &ke, NULL);
  ke_max = fmax(ke_max, ke);
  /* |<F_z> + M g| = |P_z(T) - P_z(0)| / T <= 2 sqrt(2 M KE_max) / T */
  const double bound = 2.0 * sqrt(2.0 * M * ke_max) / (navg * sim->dt) / W;
  sf_test_note("%zu particles, weight M g = %.9e N; floor force <F> = (%.3e, %.3e, %.9e) N over %d steps",
               sim->p.n, W, f[0], f[1], f[2], navg);
  sf_test_note("-F_z / (M g) - 1 = %.3e (momentum bound from the residual KE: %.2e)", -f[2] / W - 1.0, bound);
  sf_test(bound < 0.005, "residual motion cannot shift the mean floor force by 0.5% (momentum bound)",
          "bound %.3e", bound);
  sf_test(sim->p.n == (size_t)(nx * ny * nz) && sim->nlost == 0, "no particle lost", "n = %zu", sim->p.n);
  sf_test(f[2] < 0, "floor is pushed down (force on the wall along -z)", "F_z = %g", f[2]);
  sf_test_rel(-f[2], W, 0.005, "floor normal force equals the weight within 0.5%");
  sf_test(fabs(f[0]) < 1e-3 * W && fabs(f[1]) < 1e-3 * W, "no net tangential floor force (< 1e-3 M g)",
          "F_x = %g, F_y = %g", f[0], f[1]);
  sf_sim_destroy(&sim);
  return sf_test_summary();
}
