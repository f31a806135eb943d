/* Results are bitwise independent of the number of OpenMP threads (forces.c: slab phases
 * with a fixed summation order) and reproducible run to run.
 *
 * A dense bidisperse flow on a binary body-centred cubic packing (cube edge 3.05 mm,
 * 12 x 8 x NZ cells: d = 3 mm on the corners, d = 2 mm at the centres, solid fraction 0.64,
 * gaps 0.05-0.14 mm) with random velocities up to 0.3 m/s per component (fixed seed). The
 * kernels only fork threads for at least SF_PAR_MIN particles (4096), so NZ is chosen to give
 * 10 % more (24 layers, 4608 spheres). A frictional floor, periodic in x and y (36.6 mm x
 * 24.4 mm: 15 neighbour cells along x, 6 slabs, i.e. two per phase), gravity tilted by 25 degrees along x (a chute), tc
 * = 1 ms, e = 0.5, mu = 0.5, 300 steps (thousands of contacts at any time, neighbour rebuilds). Runs: 1 thread, 1
 * thread again, 2 threads, and 3 threads (more than this machine may have: a thread between two others in the force
 * pass's split of the slabs, src/dem/forces.c, and two of the six slabs each). Positions, velocities and angular
 * velocities, compared by id, must be identical bit for bit, and so must the wall force,
 * the contact count and the number of rebuilds; and the same with the kick-drift as a separate
 * pass (sim->fuse = 0) instead of fused into the force pass (forces.c), with 1 and 2 threads. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "segflux/dem.h"
#include "segflux/nbr.h"
#include "sf_test.h"

/* The OpenMP loops only fork for at least SF_PAR_MIN particles (dem.h): use 10 % more. */
#ifndef SF_PAR_MIN
#define SF_PAR_MIN 2000
#endif
#define NX 12
#define NY 8
#define NZ ((SF_PAR_MIN * 11 / 10 + 2 * NX * NY - 1) / (2 * NX * NY))
#define NP (2 * NX * NY * NZ)
#define SP 3.05e-3
#define NSTEPS 300

static uint64_t rng_state;
static double rng_uniform(void) {
  uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

typedef struct state {
  size_t n;
  double *s; /* 9 doubles per id (1-based ids) */
  double wall[3];
  int64_t contacts, rebuilds, fused, relisted;
} state;

static int run(int threads, uint64_t seed, int fuse, state *out) {
  sf_threads_set(threads);
  sf_sim *sim = NULL;
  if (sf_sim_create(&sim) != SF_OK) return 0;
  sim->fuse = fuse;
  sim->precision = (sf_precision)sf_test_precision;
  const double th = 25.0 * 3.14159265358979323846 / 180.0;
  sim->g[0] = 9.81 * sin(th);
  sim->g[1] = 0.0;
  sim->g[2] = -9.81 * cos(th);
  sim->contact.tc = 1e-3;
  sim->contact.e = 0.5;
  sim->contact.mu = 0.5;
  sim->lo[0] = sim->lo[1] = sim->lo[2] = 0.0;
  sim->hi[0] = NX * SP;
  sim->hi[1] = NY * SP;
  sim->hi[2] = NZ * SP + 0.02;
  sim->periodic[0] = sim->periodic[1] = 1;
  sf_species small = {.name = "small", .density = 2500, .diameter = 2e-3};
  sf_species large = {.name = "large", .density = 2500, .diameter = 3e-3};
  sf_sim_add_species(sim, &small, NULL);
  sf_sim_add_species(sim, &large, NULL);
  sf_wall fl = {.name = "floor", .p = {0, 0, 0}, .n = {0, 0, 1}};
  sf_sim_add_wall(sim, &fl, NULL);
  rng_state = seed;
  for (int k = 0; k < NZ; k++)
    for (int j = 0; j < NY; j++)
      for (int i = 0; i < NX; i++)
        for (int big = 1; big >= 0; big--) {
          const double o = big ? 0.0 : 0.5 * SP; /* large on the cube corners, small at the centres */
          const double x[3] = {(i + 0.25) * SP + o, (j + 0.25) * SP + o, 1.55e-3 + k * SP + o};
          double v[3];
          for (int d = 0; d < 3; d++) v[d] = 0.6 * (rng_uniform() - 0.5);
          sf_sim_add_particle(sim, 0, big, x, v, NULL, big ? 1.5e-3 : 1e-3, 0);
        }
  const double t0 = sf_time_now();
  int ok = sf_sim_setup(sim) == SF_OK && sf_sim_run(sim, NSTEPS) == SF_OK;
  const double t1 = sf_time_now();
  if (!ok) printf("  run failed: %s\n", sf_error_message());
  out->n = sim->p.n;
  out->s = calloc(9 * (NP + 1), sizeof(double));
  for (size_t i = 0; i < sim->p.n && ok; i++) {
    const int64_t id = sim->p.id[i];
    if (id < 1 || id > NP) {
      ok = 0;
      break;
    }
    double *s = out->s + 9 * id;
    const sf_particles *p = &sim->p;
    const double v[9] = {p->x[i], p->y[i], p->z[i], p->vx[i], p->vy[i], p->vz[i], p->wx[i], p->wy[i], p->wz[i]};
    memcpy(s, v, sizeof v);
  }
  memcpy(out->wall, sim->walls[0].force, sizeof out->wall);
  out->contacts = sim->contacts;
  out->rebuilds = sim->nrebuild;
  out->fused = sim->fused_steps;
  out->relisted = sim->causes.relisted;
  sf_test_note(
      "%d thread(s)%s: %zu particles, %d steps in %.2f s: %lld contacts, %lld wall contacts, %lld rebuilds, "
      "%lld particles re-listed, %d slabs, %lld steps fused",
      threads, fuse ? "" : " (kick-drift not fused)", sim->p.n, NSTEPS, t1 - t0, (long long)sim->contacts,
      (long long)sim->wall_contacts, (long long)sim->nrebuild, (long long)sim->causes.relisted,
      sf_nbr_slab_view(sim->nbr).n, (long long)sim->fused_steps);
  sf_sim_destroy(&sim);
  return ok;
}

static void compare(const state *a, const state *b, const char *what) {
  char name[160];
  size_t ndiff = 0;
  double maxd = 0.0;
  for (size_t k = 9; k < 9 * (size_t)(NP + 1); k++)
    if (memcmp(&a->s[k], &b->s[k], sizeof(double)) != 0) {
      ndiff++;
      maxd = fmax(maxd, fabs(a->s[k] - b->s[k]));
    }
  snprintf(name, sizeof name, "%s: positions, velocities and spins bitwise identical (by id)", what);
  sf_test(a->n == b->n && ndiff == 0, name, "%zu of %d values differ, max |diff| %.3e (n %zu vs %zu)", ndiff,
          9 * NP, maxd, a->n, b->n);
  snprintf(name, sizeof name, "%s: wall force, contact and rebuild counts identical", what);
  sf_test(memcmp(a->wall, b->wall, sizeof a->wall) == 0 && a->contacts == b->contacts && a->rebuilds == b->rebuilds,
          name, "wall F_z %.17g vs %.17g, contacts %lld vs %lld, rebuilds %lld vs %lld", a->wall[2], b->wall[2],
          (long long)a->contacts, (long long)b->contacts, (long long)a->rebuilds, (long long)b->rebuilds);
}

int main(int argc, char **argv) {
  sf_test_args(argc, argv);
  state s1 = {0}, s1b = {0}, s2 = {0}, s3 = {0}, s1u = {0}, s2u = {0};
  const uint64_t seed = 777;
  SF_TEST_REQUIRE(run(1, seed, 1, &s1), "1-thread run failed");
  SF_TEST_REQUIRE(run(1, seed, 1, &s1b), "second 1-thread run failed");
  SF_TEST_REQUIRE(run(2, seed, 1, &s2), "2-thread run failed");
  SF_TEST_REQUIRE(run(3, seed, 1, &s3), "3-thread run failed");
  SF_TEST_REQUIRE(run(1, seed, 0, &s1u), "1-thread run without fusion failed");
  SF_TEST_REQUIRE(run(2, seed, 0, &s2u), "2-thread run without fusion failed");
  sf_test_note("threads available: %d", sf_threads_get());
  sf_test(s1.contacts > 1000, "the system is dense (> 1000 contacts at the end)", "%lld contacts", (long long)s1.contacts);
  /* the fused pass defers the re-listed particles and their partners: make sure there were some */
  sf_test(s1.relisted > 0, "particles were re-listed in place (their extra pairs defer their kick-drift)",
          "%lld re-listed", (long long)s1.relisted);
  sf_test(
      s1.fused == NSTEPS - 1 && s2.fused == NSTEPS - 1 && s3.fused == NSTEPS - 1 && s1u.fused == 0 && s2u.fused == 0,
      "every step but the first of the call fused when fuse = 1, none when fuse = 0",
      "fused steps %lld, %lld, %lld (fuse = 1), %lld, %lld (fuse = 0) of %d", (long long)s1.fused, (long long)s2.fused,
      (long long)s3.fused, (long long)s1u.fused, (long long)s2u.fused, NSTEPS);
  compare(&s1, &s1b, "same seed twice, 1 thread");
  compare(&s1, &s2, "1 thread vs 2 threads");
  compare(&s1, &s3, "1 thread vs 3 threads");
  compare(&s1, &s1u, "fused vs separate kick-drift, 1 thread");
  compare(&s1, &s2u, "fused (1 thread) vs separate kick-drift (2 threads)");
  free(s1u.s);
  free(s2u.s);
  free(s1.s);
  free(s1b.s);
  free(s2.s);
  free(s3.s);
  return sf_test_summary();
}
