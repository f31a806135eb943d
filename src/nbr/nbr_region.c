/* Free-space queries inside one small region, many times over one step: the heap feed's
 * placement tries (src/heap/feed.c), which are mostly blocked by the dense falling stream.
 *
 * Why. The feed of bench/heap.ini tries about 220 random points per step (13 M in its first
 * 1.5 s) to place 0.34 particles; each try asked the neighbour grids of the last build
 * (nobody_within in nbr_adaptive.c) with a reach that covers every particle's displacement
 * budget, so it visited some hundred particles, serially while the other threads waited: a
 * tenth of the run on 2 threads in the young heap.
 *
 * Algorithm. Once per step, before the tries, the particles that could block any point of
 * the region's box B (a particle j blocks a sphere of cut c at x when |x - x_j| < c + r_j,
 * current positions, c <= cutmax) are gathered from the same grids, with the same reaches,
 * that nobody_within searches: per axis, x_j within [B_lo - cutmax - r_j, B_hi + cutmax + r_j].
 * They are binned by their current positions into a local grid of edge cutmax + r_max over B
 * (counting sort), so a query looks at the 27 cells around x, its own cell first, and stops at
 * the first blocker. Particles inserted after the gather (this step's placements) are tested
 * one by one. The answer is the same boolean as sf_nbr_is_free's, so runs are bitwise the
 * same; a query outside B, with a larger cut, in a box with a periodic axis, or before any
 * build, is passed to sf_nbr_is_free.
 *
 * References: the cell method of Allen & Tildesley, Computer Simulation of Liquids (2nd ed.,
 * 2017), s. 5.3. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "nbr_internal.h"
#include "segflux/dem.h"

struct sf_nbr_region {
  int valid;           /* the gather of this step is usable */
  double lo[3], hi[3]; /* the query points' box */
  double cutmax;
  double glo[3], h, invh;
  int nc[3];
  size_t n0;      /* particles at the gather: later ones are tested one by one */
  size_t n, cap;  /* candidates */
  int32_t *cand;  /* gathered (unsorted) */
  double *pos;    /* x, y, z, r per candidate in cell order */
  int32_t *start; /* cells + 1 */
  size_t startcap;
  int32_t *cell; /* cell of each gathered candidate (scratch) */
  size_t cellcap, poscap;
};

sf_status sf_nbr_region_create(sf_nbr_region **out) {
  *out = calloc(1, sizeof **out);
  if (!*out) return SF_ERROR(SF_ENOMEM, "out of memory");
  return SF_OK;
}

void sf_nbr_region_destroy(sf_nbr_region **prg) {
  if (!prg || !*prg) return;
  sf_nbr_region *rg = *prg;
  free(rg->cand);
  sf_free(rg->pos);
  sf_free(rg->start);
  sf_free(rg->cell);
  free(rg);
  *prg = NULL;
}

/* The gather's visit: keep j when its current position is within cutmax + r_j of the box. */
typedef struct gather_ctx {
  sf_nbr_region *rg;
  const sf_particles *p;
  sf_status st;
} gather_ctx;
static int gather_one(void *ctx, size_t j) {
  gather_ctx *c = ctx;
  sf_nbr_region *rg = c->rg;
  const sf_particles *p = c->p;
  const double m = rg->cutmax + p->r[j];
  const double xj[3] = {p->x[j], p->y[j], p->z[j]};
  for (int d = 0; d < 3; d++)
    if (xj[d] <= rg->lo[d] - m || xj[d] >= rg->hi[d] + m) return 1;
  if (rg->n == rg->cap) { /* grow, keeping the candidates so far */
    const size_t cap = 2 * rg->cap + 256;
    int32_t *q = realloc(rg->cand, cap * sizeof *q);
    if (!q) {
      c->st = SF_ERROR(SF_ENOMEM, "out of memory (feed region, %zu candidates)", cap);
      return 0;
    }
    rg->cand = q;
    rg->cap = cap;
  }
  rg->cand[rg->n++] = (int32_t)j;
  return 1;
}

/* Calls the gather for grid sg over the cells within reach of the box. */
static void gather_grid(const sf_nbr *nb, const sf_sgrid *sg, sf_nbr_region *rg, double reach, gather_ctx *c) {
  int c0[3], c1[3];
  for (int d = 0; d < 3; d++)
    sf_nbr_cell_range(nb, sg, 0, d, 0.5 * (rg->lo[d] + rg->hi[d]), 0.5 * (rg->hi[d] - rg->lo[d]) + reach, &c0[d],
                      &c1[d]);
  sf_nbr_cells_visit(sg, c0, c1, gather_one, c);
}

/* The candidates by cell of the local grid (counting sort), their positions and radii. */
static sf_status bin_candidates(sf_nbr_region *rg, const sf_particles *p) {
  for (int d = 0; d < 3; d++) {
    rg->glo[d] = rg->lo[d] - rg->h;
    rg->nc[d] = (int)ceil((rg->hi[d] - rg->lo[d] + 2.0 * rg->h) * rg->invh) + 1;
  }
  const size_t ncell = (size_t)rg->nc[0] * (size_t)rg->nc[1] * (size_t)rg->nc[2];
  SF_CHECK(sf_nbr_grow((void **)&rg->start, &rg->startcap, ncell + 1, sizeof *rg->start));
  SF_CHECK(sf_nbr_grow((void **)&rg->cell, &rg->cellcap, rg->n + 1, sizeof *rg->cell));
  SF_CHECK(sf_nbr_grow((void **)&rg->pos, &rg->poscap, 4 * (rg->n + 1), sizeof *rg->pos));
  memset(rg->start, 0, (ncell + 1) * sizeof *rg->start);
  for (size_t k = 0; k < rg->n; k++) {
    const int32_t j = rg->cand[k];
    const int cx = sf_nbr_cell_of(p->x[j], rg->glo[0], rg->invh, rg->nc[0]);
    const int cy = sf_nbr_cell_of(p->y[j], rg->glo[1], rg->invh, rg->nc[1]);
    const int cz = sf_nbr_cell_of(p->z[j], rg->glo[2], rg->invh, rg->nc[2]);
    rg->cell[k] = (int32_t)(((size_t)cx * rg->nc[1] + cy) * rg->nc[2] + cz);
    rg->start[rg->cell[k] + 1]++;
  }
  for (size_t c = 0; c < ncell; c++) rg->start[c + 1] += rg->start[c];
  for (size_t k = 0; k < rg->n; k++) {
    const int32_t j = rg->cand[k];
    const int32_t s = rg->start[rg->cell[k]]++;
    double *q = rg->pos + 4 * (size_t)s;
    q[0] = p->x[j];
    q[1] = p->y[j];
    q[2] = p->z[j];
    q[3] = p->r[j];
  }
  for (size_t c = ncell; c > 0; c--) rg->start[c] = rg->start[c - 1];
  rg->start[0] = 0;
  return SF_OK;
}

sf_status sf_nbr_region_setup(sf_nbr_region *rg, const sf_sim *sim, const double lo[3], const double hi[3],
                              double cutmax) {
  const sf_nbr *nb = sim->nbr;
  const sf_particles *p = &sim->p;
  rg->valid = 0;
  if (!nb || nb->nbuilt == 0 || sim->periodic[0] || sim->periodic[1] || sim->periodic[2]) return SF_OK;
  memcpy(rg->lo, lo, sizeof rg->lo);
  memcpy(rg->hi, hi, sizeof rg->hi);
  rg->cutmax = cutmax;
  rg->n = 0;
  rg->n0 = p->n;
  gather_ctx c = {rg, p, SF_OK};
  /* the particles added since the build, then the grids with nobody_within's reaches */
  for (size_t j = nb->nbuilt; j < p->n && c.st == SF_OK; j++) gather_one(&c, j);
  const double rmax = sf_nbr_rmax_all(nb);
  const double fast_reach = cutmax + rmax + 0.5 * sf_nbr_fast_reach(nb) + nb->fmargin;
  if (c.st == SF_OK && nb->nfast > 0) gather_grid(nb, &nb->fg, rg, fast_reach, &c);
  if (c.st == SF_OK && nb->nr > 0) gather_grid(nb, &nb->rg, rg, fast_reach, &c);
  for (int b = 0; b < nb->nspec && c.st == SF_OK; b++)
    if (nb->rmax[b] > 0.0) gather_grid(nb, &nb->sg[b], rg, cutmax + nb->rmax[b] + 0.5 * nb->skin + nb->fmargin, &c);
  SF_CHECK(c.st);
  double rc = 0.0; /* the largest radius among the candidates */
  for (size_t k = 0; k < rg->n; k++) rc = fmax(rc, p->r[rg->cand[k]]);
  rg->h = fmax(cutmax + rc, 1e-12) * (1.0 + 1e-6); /* a blocker within cutmax + r_j lies in a next cell */
  rg->invh = 1.0 / rg->h;
  SF_CHECK(bin_candidates(rg, p));
  rg->valid = 1;
  return SF_OK;
}

/* 1 when the sphere (xj, rj) is closer than cut + rj to x: the arithmetic of `within` in
 * nbr_adaptive.c on a non-periodic box, so the answers are the same bits. */
static inline int blocks(const double x[3], double cut, double xj, double yj, double zj, double rj) {
  const double dx = x[0] - xj, dy = x[1] - yj, dz = x[2] - zj;
  const double m = cut + rj;
  return dx * dx + dy * dy + dz * dz < m * m;
}

/* 1 when no candidate of cell c is within cut + r of x. */
static inline int cell_clear(const sf_nbr_region *rg, size_t c, const double x[3], double cut) {
  for (int32_t k = rg->start[c]; k < rg->start[c + 1]; k++) {
    const double *q = rg->pos + 4 * (size_t)k;
    if (blocks(x, cut, q[0], q[1], q[2], q[3])) return 0;
  }
  return 1;
}

int sf_nbr_region_is_free(const sf_nbr_region *rg, const sf_sim *sim, const double x[3], double r, double clearance) {
  const double cut = r + clearance;
  int inside = rg->valid && cut <= rg->cutmax;
  for (int d = 0; d < 3 && inside; d++) inside = x[d] >= rg->lo[d] && x[d] <= rg->hi[d];
  if (!inside) return sf_nbr_is_free(sim, x, r, clearance);
  if (!sf_nbr_walls_clear(sim->walls, sim->nwalls, x, r, clearance)) return 0;
  const sf_particles *p = &sim->p;
  for (size_t j = rg->n0; j < p->n; j++) /* placed since the gather */
    if (blocks(x, cut, p->x[j], p->y[j], p->z[j], p->r[j])) return 0;
  int c[3];
  for (int d = 0; d < 3; d++) c[d] = sf_nbr_cell_of(x[d], rg->glo[d], rg->invh, rg->nc[d]);
  const int ny = rg->nc[1], nz = rg->nc[2];
  if (!cell_clear(rg, ((size_t)c[0] * ny + c[1]) * nz + c[2], x, cut)) return 0;
  for (int ax = c[0] - 1; ax <= c[0] + 1; ax++)
    for (int ay = c[1] - 1; ay <= c[1] + 1; ay++)
      for (int az = c[2] - 1; az <= c[2] + 1; az++) {
        if (ax < 0 || ay < 0 || az < 0 || ax >= rg->nc[0] || ay >= ny || az >= nz) continue;
        if (ax == c[0] && ay == c[1] && az == c[2]) continue;
        if (!cell_clear(rg, ((size_t)ax * ny + ay) * nz + az, x, cut)) return 0;
      }
  return 1;
}
