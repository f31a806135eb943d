/* The neighbour list against brute force. Random polydisperse particles (three species of
 * diameters 1, 2 and 3.5 mm, each spread +-20 %, a few fixed) in a periodic box, a walled
 * box and a box periodic in x and y with walls in z: every pair within r_i + r_j + skin
 * (minimum image on periodic axes; fixed-fixed pairs excluded) must be listed exactly once,
 * with the image that gives that distance, and nothing farther than the cutoff plus the
 * float margin may be listed; the wall list must hold exactly the non-fixed particles within
 * r + skin in front of each wall. Checked after the set-up build and again after every
 * particle moved by up to one skin and the list was rebuilt (springs carried over). With the
 * adaptive skin (src/nbr/nbr_adaptive.c) the cutoff is r_i + r_j + h_i + h_j with each
 * particle's half-skin h. A dense gas with fast particles, stepped one step at a time, checks
 * the rebuild criterion itself: no touching pair may be missing from the list. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "segflux/dem.h"
#include "segflux/nbr.h"
#include "sf_test.h"

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double urand(void) { /* xorshift64*, deterministic */
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

static int cmp_u64(const void *a, const void *b) {
  const uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

static double min_image(double d, int per, double L) {
  return per ? d - L * nearbyint(d / L) : d;
}

/* Compare the lists of sim with brute force. */
static void check_lists(const sf_sim *sim, const char *what) {
  const sf_particles *p = &sim->p;
  const size_t n = p->n;
  const sf_nbr_list nl = sf_nbr_pairs(sim->nbr);
  const sf_nbr_limits lim = sf_nbr_limits_view(sim->nbr);
  double *h = malloc((n + 1) * sizeof *h); /* half-skins: skin/2, more for fast particles */
  size_t nfast = 0;
  for (size_t i = 0; i < n; i++) {
    h[i] = sqrt(lim.lim2[i < lim.n ? lim.q[i] : 0]);
    nfast += h[i] > 0.5 * sim->skin;
  }
  double L[3];
  for (int d = 0; d < 3; d++) L[d] = sim->hi[d] - sim->lo[d];
  /* brute force: all pairs within the cutoff */
  size_t nb = 0, cap = 1024;
  uint64_t *bp = malloc(cap * sizeof *bp);
  for (size_t i = 0; i < n; i++)
    for (size_t j = i + 1; j < n; j++) {
      if ((p->flags[i] & SF_PFLAG_FIXED) && (p->flags[j] & SF_PFLAG_FIXED)) continue;
      const double dx = min_image(p->x[i] - p->x[j], sim->periodic[0], L[0]);
      const double dy = min_image(p->y[i] - p->y[j], sim->periodic[1], L[1]);
      const double dz = min_image(p->z[i] - p->z[j], sim->periodic[2], L[2]);
      const double c = p->r[i] + p->r[j] + h[i] + h[j];
      if (dx * dx + dy * dy + dz * dz >= c * c) continue;
      if (nb == cap) bp = realloc(bp, (cap *= 2) * sizeof *bp);
      bp[nb++] = (uint64_t)i << 32 | j;
    }
  /* the list: every entry once, at its image's distance, within the cutoff plus a margin */
  uint64_t *lp = malloc((nl.nent + 1) * sizeof *lp);
  size_t nlisted = 0, far = 0, badimage = 0, fixedpairs = 0;
  sf_test(nl.n == n, "the list covers every particle", "%zu of %zu", nl.n, n);
  for (size_t i = 0; i < nl.n; i++)
    for (int32_t k = nl.off[i]; k < nl.off[i + 1]; k++) {
      const size_t j = nl.jl[k] & SF_NBR_INDEX_MASK;
      const double *sh = nl.shift[nl.jl[k] >> SF_NBR_CODE_SHIFT];
      const double dx = p->x[i] - p->x[j] - sh[0], dy = p->y[i] - p->y[j] - sh[1], dz = p->z[i] - p->z[j] - sh[2];
      const double mx = min_image(p->x[i] - p->x[j], sim->periodic[0], L[0]);
      const double my = min_image(p->y[i] - p->y[j], sim->periodic[1], L[1]);
      const double mz = min_image(p->z[i] - p->z[j], sim->periodic[2], L[2]);
      const double d = sqrt(dx * dx + dy * dy + dz * dz), dm = sqrt(mx * mx + my * my + mz * mz);
      if (d > p->r[i] + p->r[j] + h[i] + h[j] + 1e-6) far++;
      if (fabs(d - dm) > 1e-12) badimage++;
      if ((p->flags[i] & SF_PFLAG_FIXED) && (p->flags[j] & SF_PFLAG_FIXED)) fixedpairs++;
      const size_t a = i < j ? i : j, b = i < j ? j : i;
      lp[nlisted++] = (uint64_t)a << 32 | b;
    }
  qsort(lp, nlisted, sizeof *lp, cmp_u64);
  size_t dup = 0;
  for (size_t k = 1; k < nlisted; k++) dup += lp[k] == lp[k - 1];
  /* every brute-force pair in the (sorted, unique) list */
  size_t missing = 0;
  size_t mclass[3] = {0, 0, 0};
  for (size_t k = 0; k < nb; k++)
    if (!bsearch(&bp[k], lp, nlisted, sizeof *lp, cmp_u64)) {
      missing++;
      const size_t i = bp[k] >> 32, j = bp[k] & 0xffffffffu;
      mclass[(h[i] > 0.5 * sim->skin) + (h[j] > 0.5 * sim->skin)]++;
    }
  if (missing)
    fprintf(stderr, "missing: slow-slow %zu, fast-slow %zu, fast-fast %zu\n", mclass[0], mclass[1], mclass[2]);
  sf_test(nb > 1000, "brute force finds pairs", "%s: %zu", what, nb);
  if (sim->fast_skin > 1.0)
    sf_test(nfast > n / 20 && nfast < n / 2, "the adaptive skin has fast particles", "%s: %zu of %zu", what, nfast, n);
  sf_test(missing == 0, "every pair within r_i + r_j + h_i + h_j is listed", "%s: %zu of %zu missing", what, missing,
          nb);
  sf_test(dup == 0, "no pair is listed twice", "%s: %zu duplicates", what, dup);
  sf_test(far == 0, "no listed pair beyond the cutoff plus the float margin", "%s: %zu", what, far);
  sf_test(badimage == 0, "each entry's image is the minimum image", "%s: %zu", what, badimage);
  sf_test(fixedpairs == 0, "no fixed-fixed pair is listed", "%s: %zu", what, fixedpairs);
  sf_test(missing == 0 && nlisted - dup - nb <= nb / 20, "few extra entries (the float margin)",
          "%s: %zu listed, %zu pairs", what, nlisted, nb);
  free(bp);
  free(lp);
  /* walls: the non-fixed particles within r + 2 h in front of each (infinite) wall */
  const sf_nbr_wlist wl = sf_nbr_wall_list(sim->nbr);
  uint32_t *mask = calloc(n, sizeof *mask);
  size_t nwb = 0, wrong = 0, wdup = 0;
  for (size_t k = 0; k < wl.n; k++) {
    wdup += (mask[wl.wi[k]] >> wl.ww[k]) & 1u;
    mask[wl.wi[k]] |= 1u << wl.ww[k];
  }
  for (size_t i = 0; i < n; i++)
    for (int w = 0; w < sim->nwalls; w++) {
      const sf_wall *wa = &sim->walls[w];
      const double d =
          (p->x[i] - wa->p[0]) * wa->n[0] + (p->y[i] - wa->p[1]) * wa->n[1] + (p->z[i] - wa->p[2]) * wa->n[2];
      const int want = !(p->flags[i] & SF_PFLAG_FIXED) && d < p->r[i] + 2.0 * h[i] && d > -p->r[i];
      nwb += (size_t)want;
      wrong += (size_t)(want != (int)((mask[i] >> w) & 1u));
    }
  free(mask);
  free(h);
  sf_test(sim->nwalls == 0 || nwb > 20, "brute force finds wall candidates", "%s: %zu", what, nwb);
  sf_test(wrong == 0 && wdup == 0 && wl.n == nwb, "the wall list holds exactly the wall candidates, once each",
          "%s: %zu wrong of %zu, %zu twice, %zu listed", what, wrong, nwb, wdup, wl.n);
}

/* periodic: per-axis flags; walls: add the box faces on the non-periodic axes. */
/* Every touching pair is in the list, and every particle touching a wall in the wall list:
 * what the rebuild criterion must keep true between rebuilds. */
static size_t missed_contacts(const sf_sim *sim) {
  const sf_particles *p = &sim->p;
  const sf_nbr_list nl = sf_nbr_pairs(sim->nbr), xl = sf_nbr_extra_pairs(sim->nbr);
  double L[3];
  for (int d = 0; d < 3; d++) L[d] = sim->hi[d] - sim->lo[d];
  size_t missed = 0;
  for (size_t i = 0; i < p->n; i++)
    for (size_t j = i + 1; j < p->n; j++) {
      if ((p->flags[i] & SF_PFLAG_FIXED) && (p->flags[j] & SF_PFLAG_FIXED)) continue;
      const double dx = min_image(p->x[i] - p->x[j], sim->periodic[0], L[0]);
      const double dy = min_image(p->y[i] - p->y[j], sim->periodic[1], L[1]);
      const double dz = min_image(p->z[i] - p->z[j], sim->periodic[2], L[2]);
      const double c = p->r[i] + p->r[j];
      if (dx * dx + dy * dy + dz * dz >= c * c) continue;
      int found = 0;
      for (int32_t k = nl.off[i]; k < nl.off[i + 1] && !found; k++) found = (nl.jl[k] & SF_NBR_INDEX_MASK) == j;
      for (int32_t k = nl.off[j]; k < nl.off[j + 1] && !found; k++) found = (nl.jl[k] & SF_NBR_INDEX_MASK) == i;
      /* or among the pairs of the particles re-listed since the build (src/nbr/nbr_relist.c) */
      for (size_t k = 0; k < xl.nent && !found; k++) {
        const size_t a = (size_t)xl.li[k], b = xl.jl[k] & SF_NBR_INDEX_MASK;
        found = (a == i && b == j) || (a == j && b == i);
      }
      missed += !found;
    }
  /* walls: every particle touching one is its candidate, in the main or the extra list */
  const sf_nbr_wlist wl = sf_nbr_wall_list(sim->nbr), xw = sf_nbr_extra_walls(sim->nbr);
  for (size_t i = 0; i < p->n; i++)
    for (int w = 0; w < sim->nwalls; w++) {
      const sf_wall *wa = &sim->walls[w];
      const double d =
          (p->x[i] - wa->p[0]) * wa->n[0] + (p->y[i] - wa->p[1]) * wa->n[1] + (p->z[i] - wa->p[2]) * wa->n[2];
      if ((p->flags[i] & SF_PFLAG_FIXED) || d >= p->r[i] || i >= sf_nbr_nbuilt(sim->nbr)) continue;
      int found = 0;
      for (size_t k = 0; k < wl.n && !found; k++) found = (size_t)wl.wi[k] == i && wl.ww[k] == w;
      for (size_t k = 0; k < xw.n && !found; k++) found = (size_t)xw.wi[k] == i && xw.ww[k] == w;
      missed += !found;
    }
  return missed;
}

/* A dense gas with a fast fraction: step by step, no contact may be missed between rebuilds
 * (with walls: z bounded by two, so that re-listed particles gain wall candidates too). */
static void run_dynamic(const char *what, double fast_skin, int walls) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "create");
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = 0.0;
    sim->hi[d] = 0.03;
    sim->periodic[d] = !(walls && d == 2);
  }
  sim->g[2] = 0.0;
  sim->max_initial_overlap = 1e9;
  sim->fast_skin = fast_skin;
  for (int side = 0; walls && side < 2; side++) {
    sf_wall w = {.bounded = 0};
    snprintf(w.name, sizeof w.name, "z%s", side ? "hi" : "lo");
    w.p[2] = side ? sim->hi[2] : sim->lo[2];
    w.n[2] = side ? -1.0 : 1.0;
    w.contact = sim->contact;
    SF_TEST_REQUIRE(sf_sim_add_wall(sim, &w, NULL) == SF_OK, "wall: %s", sf_error_message());
  }
  sf_species sp = {.density = 2500, .diameter = 2e-3, .spread = 0.1};
  snprintf(sp.name, sizeof sp.name, "s");
  SF_TEST_REQUIRE(sf_sim_add_species(sim, &sp, NULL) == SF_OK, "species");
  for (size_t k = 0; k < 1200; k++) {
    double x[3], v[3];
    for (int d = 0; d < 3; d++) x[d] = 0.03 * urand();
    const double speed = urand() < 0.3 ? 2.0 * urand() : 0.1 * urand();
    for (int d = 0; d < 3; d++) v[d] = speed * (2.0 * urand() - 1.0);
    SF_TEST_REQUIRE(sf_sim_add_particle(sim, 0, 0, x, v, NULL, 0.5e-3 * (0.9 + 0.2 * urand()), 0) == SF_OK, "add");
  }
  SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "setup: %s", sf_error_message());
  size_t missed = 0;
  for (int s = 0; s < 300; s++) {
    SF_TEST_REQUIRE(sf_sim_run(sim, 1) == SF_OK, "run: %s", sf_error_message());
    missed += missed_contacts(sim);
  }
  sf_test(missed == 0, "no touching pair or wall contact is missing from the lists between rebuilds", "%s: %zu missed",
          what, missed);
  sf_test(sim->causes.relists > 0, "some steps re-listed particles in place", "%s: none", what);
  sf_test(sim->nrebuild > 2, "the lists were rebuilt", "%s: %lld rebuilds", what, (long long)sim->nrebuild);
  printf("# %s: %lld rebuilds, %lld steps re-listed %lld particles in place\n", what, (long long)sim->nrebuild,
         (long long)sim->causes.relists, (long long)sim->causes.relisted);
  sf_sim_destroy(&sim);
}

static void run_case(const char *what, const int periodic[3], size_t n, double fast_skin) {
  sf_sim *sim = NULL;
  SF_TEST_REQUIRE(sf_sim_create(&sim) == SF_OK, "create");
  const double Lbox[3] = {0.06, 0.05, 0.04};
  for (int d = 0; d < 3; d++) {
    sim->lo[d] = -0.01;
    sim->hi[d] = -0.01 + Lbox[d];
    sim->periodic[d] = periodic[d];
  }
  sim->g[2] = 0.0;
  sim->max_initial_overlap = 1e9; /* random positions overlap: only the lists matter here */
  const double diam[3] = {1e-3, 2e-3, 3.5e-3};
  for (int s = 0; s < 3; s++) {
    sf_species sp = {.density = 2500, .diameter = diam[s], .spread = 0.2};
    snprintf(sp.name, sizeof sp.name, "s%d", s);
    SF_TEST_REQUIRE(sf_sim_add_species(sim, &sp, NULL) == SF_OK, "species");
  }
  sim->skin = 0.3e-3;
  sim->fast_skin = fast_skin;
  for (int d = 0; d < 3; d++) {
    if (periodic[d]) continue;
    for (int side = 0; side < 2; side++) {
      sf_wall w = {.bounded = 0};
      snprintf(w.name, sizeof w.name, "%c%s", "xyz"[d], side ? "hi" : "lo");
      w.p[d] = side ? sim->hi[d] : sim->lo[d];
      w.n[d] = side ? -1.0 : 1.0;
      w.contact = sim->contact;
      SF_TEST_REQUIRE(sf_sim_add_wall(sim, &w, NULL) == SF_OK, "wall: %s", sf_error_message());
    }
  }
  for (size_t k = 0; k < n; k++) {
    /* mostly small particles, as in a bidisperse flow */
    const double u = urand();
    const int s = u < 0.7 ? 0 : u < 0.92 ? 1 : 2;
    const double r = 0.5 * diam[s] * (0.8 + 0.4 * urand());
    double x[3];
    for (int d = 0; d < 3; d++) {
      const double margin = periodic[d] ? 0.0 : r;
      x[d] = sim->lo[d] + margin + (Lbox[d] - 2 * margin) * urand();
      /* on periodic axes some start outside the box: the build wraps them */
      if (periodic[d] && urand() < 0.05) x[d] += (urand() < 0.5 ? -1.0 : 1.0) * Lbox[d];
    }
    /* with the adaptive skin, a fifth of the particles fast (up to 40 times the speed at
     * which a particle crosses skin/2 in fast_steps = 40 steps of the default dt) */
    const double vc = 0.5 * sim->skin / (40.0 * sim->contact.tc / 40.0);
    const double speed = fast_skin > 1.0 && urand() < 0.2 ? vc * 40.0 * urand() : 0.0;
    const double v[3] = {speed, -0.5 * speed, 0.3 * speed};
    SF_TEST_REQUIRE(sf_sim_add_particle(sim, 0, s, x, v, NULL, r, urand() < 0.05) == SF_OK, "add: %s",
                    sf_error_message());
  }
  SF_TEST_REQUIRE(sf_sim_setup(sim) == SF_OK, "setup: %s", sf_error_message());
  check_lists(sim, what);
  /* move every particle by up to one skin (inside the box), rebuild, check again */
  sf_particles *p = &sim->p;
  double *pos[3] = {p->x, p->y, p->z};
  for (size_t i = 0; i < p->n; i++)
    for (int d = 0; d < 3; d++) {
      double v = pos[d][i] + sim->skin * (2.0 * urand() - 1.0) / sqrt(3.0);
      if (!periodic[d]) v = fmin(fmax(v, sim->lo[d] + p->r[i]), sim->hi[d] - p->r[i]);
      pos[d][i] = v;
    }
  SF_TEST_REQUIRE(sf_sim_rebuild(sim) == SF_OK, "rebuild: %s", sf_error_message());
  char w2[96];
  snprintf(w2, sizeof w2, "%s, after a rebuild", what);
  check_lists(sim, w2);
  sf_sim_destroy(&sim);
}

int main(void) {
  const int all[3] = {1, 1, 1}, none[3] = {0, 0, 0}, xy[3] = {1, 1, 0};
  run_case("periodic box", all, 6000, 1.0);
  run_case("walled box", none, 6000, 1.0);
  run_case("periodic in x and y, walls in z", xy, 6000, 1.0);
  run_case("walled box, adaptive skin", none, 6000, 4.0);
  run_case("periodic in x and y, walls in z, adaptive skin", xy, 6000, 4.0);
  run_dynamic("dense gas, one skin", 1.0, 0);
  run_dynamic("dense gas, adaptive skin", 4.0, 0);
  run_dynamic("dense gas between two walls, adaptive skin", 4.0, 1);
  return sf_test_summary();
}
