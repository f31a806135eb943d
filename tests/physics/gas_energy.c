/* Energy bookkeeping of a granular gas: 343 spheres (d = 2 mm) at solid fraction 0.24 in a
 * closed box of six walls, no gravity, Gaussian velocities (sigma 0.6 m/s per component,
 * fixed seed), tc = 0.2 ms (overlaps ~ 5 % of d). The tests run on one thread.
 *
 * Part 1, e = 1, mu = 0 (walls too): the contact law is a pure linear spring, so
 * E = KE_trans + KE_rot + sf_sim_elastic_energy is conserved up to the integrator error.
 * The run lasts until at least 10^4 particle-particle collisions have happened (counted as
 * id pairs that touch now and did not touch at the previous step) and checks
 * |E(t) - E(0)|/E(0) < 1e-4 at every step. Velocity Verlet errors, all O(dt^2):
 *  - on a linear force field it conserves exactly the shadow energy
 *      H = E - (dt^2/8) sum_i |F_i|^2 / m_i,
 *    so E oscillates by ~ (w dt/2)^2 U with w^2 = k/m_eff = (pi^2 + ln^2 e)/tc^2 for every
 *    pair: 1.5e-3 U at tc/40; U reaches 13 % of E here (about 30 contacts at any time);
 *  - each contact entry and exit (the force kink at delta = 0) makes a one-step error of
 *    up to (w dt)^2/4 of the pair's normal energy (seen as +-2e-6 E0 jumps at tc/160, which
 *    cancel to O(dt^3) over a clean binary collision but not in multi-contact events), so
 *    H performs a random walk.
 * Measured (4 seeds, 10^4 collisions): max |E - E0|/E0 = 1.3-2.6e-4 at tc/40 with 216
 * particles (so dt = tc/40 cannot meet 1e-4 in a gas this dense: not an engine fault), and
 * 1.0e-5 ... 2.4e-5 with this set-up at dt = tc/160, which is what the check uses.
 *
 * Part 2, e = 0.9, mu = 0.4, dt = tc/40: E = KE + elastic must not rise. Because of the
 * Verlet oscillation above it need not be strictly monotone sample to sample even though the
 * law only dissipates (near maximum compression the dashpot power gamma v^2 vanishes faster
 * than the oscillation term (w dt/2)^2 dU), so the rise allowed between two samples (every
 * step) is (w dt/2)^2 max(0, dU) plus round-off (1e-12 E0). The shadow energy H (F from the
 * last force evaluation) is also checked to be non-increasing within 1e-9 E0 per step. The
 * number of steps in which E rose at all is reported (0 in practice: the dissipation of the
 * other contacts dominates). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "segflux/dem.h"
#include "segflux/nbr.h"
#include "sf_test.h"

#ifndef NSIDE
#define NSIDE 7
#endif
#define D 2e-3
#define RHO 2500.0
#define SPACING 2.6e-3
#ifndef TC
#define TC 2e-4
#endif
#ifndef SEED
#define SEED 12345
#endif
#ifndef DTDIV1
#define DTDIV1 160
#endif

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double rng_uniform(void) { /* splitmix64 */
  uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}
static double rng_gauss(void) {
  double u1 = rng_uniform(), u2 = rng_uniform();
  if (u1 < 1e-300) u1 = 1e-300;
  return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

static sf_sim *make_gas(double e, double mu, double vsig, int dtdiv) {
  sf_sim *sim = NULL;
  if (sf_sim_create(&sim) != SF_OK) return NULL;
  sim->precision = (sf_precision)sf_test_precision;
  sim->g[0] = sim->g[1] = sim->g[2] = 0.0;
  sim->contact.tc = TC;
  sim->contact.e = e;
  sim->contact.mu = mu;
  sim->dt = TC / dtdiv;
  const double L = NSIDE * SPACING;
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = 0.0;
    sim->hi[d] = L;
  }
  sf_species sp = {.name = "g", .density = RHO, .diameter = D};
  sf_sim_add_species(sim, &sp, NULL);
  for (int d = 0; d < 3; d++)
    for (int s = 0; s < 2; s++) {
      sf_wall w = {.name = "w"};
      w.p[d] = s ? L : 0.0;
      w.n[d] = s ? -1.0 : 1.0;
      sf_sim_add_wall(sim, &w, NULL);
    }
  rng_state = SEED;
  for (int i = 0; i < NSIDE; i++)
    for (int j = 0; j < NSIDE; j++)
      for (int k = 0; k < NSIDE; k++) {
        const double x[3] = {(i + 0.5) * SPACING, (j + 0.5) * SPACING, (k + 0.5) * SPACING};
        const double v[3] = {vsig * rng_gauss(), vsig * rng_gauss(), vsig * rng_gauss()};
        const double w[3] = {0, 0, 0};
        sf_sim_add_particle(sim, 0, 0, x, v, w, 0.5 * D, 0);
      }
  if (sf_sim_setup(sim) != SF_OK) {
    printf("  setup failed: %s\n", sf_error_message());
    sf_sim_destroy(&sim);
    return NULL;
  }
  return sim;
}

static double total_energy(const sf_sim *sim, double *uel) {
  double kt, kr;
  sf_sim_energy(sim, &kt, &kr);
  const double u = sf_sim_elastic_energy(sim);
  if (uel) *uel = u;
  return kt + kr + u;
}

/* (dt^2/8) sum |F|^2/m + |T|^2/I from the last force evaluation */
static double shadow_correction(const sf_sim *sim) {
  const sf_particles *p = &sim->p;
  double s = 0.0;
  for (size_t i = 0; i < p->n; i++)
    s += (p->fx[i] * p->fx[i] + p->fy[i] * p->fy[i] + p->fz[i] * p->fz[i]) * p->invm[i] +
         (p->tx[i] * p->tx[i] + p->ty[i] * p->ty[i] + p->tz[i] * p->tz[i]) * sf_inv_inertia(p->invm[i], p->r[i]);
  return sim->dt * sim->dt / 8.0 * s;
}

/* Touching particle pairs as sorted keys id_lo * 2^32 + id_hi. */
typedef struct pairset {
  uint64_t *k;
  size_t n, cap;
} pairset;

static int cmp_u64(const void *a, const void *b) {
  const uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

static void touching_pairs(const sf_sim *sim, pairset *ps) {
  const sf_particles *p = &sim->p;
  ps->n = 0;
  /* the pair list, then the pairs of the particles re-listed since the build (their owners in
   * li: src/nbr/nbr_relist.c) */
  for (int x = 0; x < 2; x++) {
    const sf_nbr_list nl = x ? sf_nbr_extra_pairs(sim->nbr) : sf_nbr_pairs(sim->nbr);
    size_t row = 0;
    for (size_t k = 0; k < nl.nent; k++) {
      const int32_t i = sf_nbr_owner(&nl, k, &row);
      const uint32_t j = nl.jl[k] & SF_NBR_INDEX_MASK;
      const double *sh = nl.shift[nl.jl[k] >> SF_NBR_CODE_SHIFT];
      const double dx = p->x[i] - p->x[j] - sh[0], dy = p->y[i] - p->y[j] - sh[1], dz = p->z[i] - p->z[j] - sh[2];
      const double rs = p->r[i] + p->r[j];
      if (dx * dx + dy * dy + dz * dz >= rs * rs) continue;
      if (ps->n == ps->cap) {
        ps->cap = ps->cap ? 2 * ps->cap : 256;
        ps->k = realloc(ps->k, ps->cap * sizeof *ps->k);
      }
      const uint64_t a = (uint64_t)p->id[i], b = (uint64_t)p->id[j];
      ps->k[ps->n++] = a < b ? (a << 32 | b) : (b << 32 | a);
    }
  }
  if (ps->n > 1) qsort(ps->k, ps->n, sizeof *ps->k, cmp_u64);
}

/* number of keys of cur not in prev (both sorted) */
static size_t count_new(const pairset *prev, const pairset *cur) {
  size_t i = 0, j = 0, n = 0;
  while (j < cur->n) {
    if (i < prev->n && prev->k[i] < cur->k[j]) i++;
    else if (i < prev->n && prev->k[i] == cur->k[j]) i++, j++;
    else n++, j++;
  }
  return n;
}

int main(int argc, char **argv) {
  sf_test_args(argc, argv);
  sf_threads_set(1);
  const double w2 = 3.14159265358979323846 * 3.14159265358979323846; /* e = 1: (w tc)^2 = pi^2 */
  /* ---- part 1: elastic, frictionless ---- */
  {
    sf_sim *sim = make_gas(1.0, 0.0, 0.6, DTDIV1);
    SF_TEST_REQUIRE(sim, "gas set-up failed");
    const double dt = sim->dt;
    const double E0 = total_energy(sim, NULL);
    const double H0 = E0 - shadow_correction(sim);
    pairset prev = {0}, cur = {0};
    touching_pairs(sim, &prev);
    size_t ncoll = prev.n;
    double maxdev = 0.0, maxhdev = 0.0, umax = 0.0;
    int64_t steps = 0;
    while (ncoll < 10000 && steps < 200000) {
      if (sf_sim_run(sim, 1) != SF_OK) break;
      steps++;
      touching_pairs(sim, &cur);
      ncoll += count_new(&prev, &cur);
      pairset t = prev;
      prev = cur;
      cur = t;
      double u;
      const double E = total_energy(sim, &u);
      const double H = E - shadow_correction(sim);
      maxdev = fmax(maxdev, fabs(E - E0) / E0);
      maxhdev = fmax(maxhdev, fabs(H - H0) / H0);
      umax = fmax(umax, u / E0);
    }
    const double E1 = total_energy(sim, NULL);
    sf_test_note("elastic gas: %zu particles, dt = tc/%.0f, %lld steps, %zu particle-particle collisions, "
                 "%lld rebuilds",
                 sim->p.n, TC / dt, (long long)steps, ncoll, (long long)sim->nrebuild);
    sf_test_note("  max |E - E0|/E0 = %.3e, final %.3e; shadow energy max |H - H0|/H0 = %.3e; max U/E0 = %.3e "
                 "(expected E oscillation ~ (w dt/2)^2 U = %.1e)",
                 maxdev, (E1 - E0) / E0, maxhdev, umax, w2 * dt * dt / (4 * TC * TC) * umax);
    sf_test(ncoll >= 10000, "elastic gas: at least 10^4 collisions", "%zu collisions in %lld steps", ncoll,
            (long long)steps);
    sf_test(maxdev < 1e-4, "elastic gas: |E(t) - E(0)|/E(0) < 1e-4 at every step", "max %.3e", maxdev);
    sf_test(sim->p.n == (size_t)(NSIDE * NSIDE * NSIDE) && sim->nlost == 0, "elastic gas: no particle lost",
            "n = %zu, lost %lld", sim->p.n, (long long)sim->nlost);
    free(prev.k);
    free(cur.k);
    sf_sim_destroy(&sim);
  }
  /* ---- part 2: dissipative ---- */
  {
    const double e = 0.9;
    sf_sim *sim = make_gas(e, 0.4, 0.6, 40);
    SF_TEST_REQUIRE(sim, "gas set-up failed");
    const double dt = sim->dt;
    const double osc = (w2 + log(e) * log(e)) * dt * dt / (4 * TC * TC); /* (w dt/2)^2 */
    double Uprev;
    double Eprev = total_energy(sim, &Uprev);
    const double E0 = Eprev;
    double Hprev = Eprev - shadow_correction(sim);
    double maxrise = 0.0, maxrise_excess = -INFINITY, maxhrise = -INFINITY;
    int nrise = 0;
    const int nsteps = 3000;
    for (int s = 0; s < nsteps; s++) {
      if (sf_sim_run(sim, 1) != SF_OK) break;
      double U;
      const double E = total_energy(sim, &U);
      const double H = E - shadow_correction(sim);
      const double rise = E - Eprev;
      if (rise > 0) nrise++;
      maxrise = fmax(maxrise, rise / E0);
      maxrise_excess = fmax(maxrise_excess, (rise - osc * fmax(0.0, U - Uprev)) / E0);
      maxhrise = fmax(maxhrise, (H - Hprev) / E0);
      Eprev = E;
      Uprev = U;
      Hprev = H;
    }
    const double Ef = total_energy(sim, NULL);
    sf_test_note("dissipative gas (e = %.1f, mu = 0.4): %d steps, E/E0 = %.4f at the end, contacts now %lld", e,
                 nsteps, Ef / E0, (long long)sim->contacts);
    sf_test_note("  E rose in %d of %d steps, largest rise %.3e E0; largest rise beyond (w dt/2)^2 dU+ = %.3e E0; "
                 "largest shadow-energy rise %.3e E0",
                 nrise, nsteps, maxrise, maxrise_excess, maxhrise);
    sf_test(Ef < 0.5 * E0, "dissipative gas: energy is dissipated", "E/E0 = %g", Ef / E0);
    sf_test(maxrise_excess <= 1e-12, "dissipative gas: E never rises beyond the Verlet oscillation (w dt/2)^2 dU+",
            "excess %.3e E0", maxrise_excess);
    sf_test(maxhrise <= 1e-9, "dissipative gas: shadow energy never rises (1e-9 E0)", "max rise %.3e E0", maxhrise);
    sf_sim_destroy(&sim);
  }
  return sf_test_summary();
}
