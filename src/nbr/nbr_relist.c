/* In-place re-listing: when only a few particles have moved beyond their half-skins since the
 * last build, list those particles' pairs afresh instead of rebuilding every list.
 *
 * Why. In a bounded heap nearly every rebuild is set off by one to three small grains splashed
 * from the feed's landing zone (bench/README.md, session 9), while the other tens of thousands
 * of particles are still well within their budgets; a rebuild sorts, re-grids and re-lists them
 * all.
 *
 * Algorithm. The lists stay valid while every particle i is within h_i of its reference x0_i:
 * an unlisted pair (i, j) then has |x0_i - x0_j| >= r_i + r_j + h_i + h_j (Verlet's argument
 * with a budget per particle, nbr_adaptive.c). For an offender i this renews x0_i = x_i (as a
 * float, as a build does) and its class q_i from its speed (the rule of sf_nbr_half_skins), and
 * lists every j with |x0_i - x0_j| < r_i + r_j + h_i + h_j (minimum image) that is not listed
 * with i yet: the argument then holds again for every pair with i, and the pairs already listed
 * stay listed (a list may hold pairs that never touch). Candidates come from the species and
 * fast grids of the build (their particles are within their budgets of the cells they were put
 * in, so the grid's reach covers them), and from the particles re-listed before, by brute force
 * (they may be anywhere). The new pairs (with zero springs: they were not listed, so they did not
 * touch) go to an extra list in (i, j, image) order; i's wall candidates that are new go to an
 * extra wall list. The force loop evaluates both serially after its slabs (src/dem/forces.c), so
 * results stay independent of the thread count; the next build takes their springs with the
 * others (nbr_history.c), and a checkpoint stores them (nbr_checkpoint.c). Particles added since
 * the build are not listed here: sf_nbr_added_touch watches them, and it checks them against the
 * re-listed particles too (nbr_adaptive.c, nobody_within). When an extra list or the set of
 * re-listed particles is full, or an offender is outside the box (a rebuild wraps or drops
 * it), the caller rebuilds instead.
 *
 * The idea is that of the "partial" or "local" list updates of Verlet-list MD codes; see e.g.
 * Yao, Wang & Cheng, Comput. Phys. Commun. 161, 27 (2004) on skin and update criteria. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "nbr_internal.h"

/* The largest number of new pairs one particle may gain in one re-listing. */
#define RELIST_CAND 512

sf_status sf_nbr_relist_alloc(sf_nbr *nb) {
  if (!nb->rl) {
    const size_t np = SF_NBR_RELIST_PARTICLES, ne = SF_NBR_RELIST_ENTRIES + 4, nw = SF_NBR_RELIST_WALLS;
    nb->rl = sf_calloc(np, sizeof(int32_t));
    nb->xhead = sf_calloc(np, sizeof(int32_t));
    nb->xwhead = sf_calloc(np, sizeof(int32_t));
    nb->xjl = sf_calloc(ne, sizeof(uint32_t));
    nb->xli = sf_calloc(ne, sizeof(int32_t));
    nb->xnext = sf_calloc(ne, sizeof(int32_t));
    nb->xtflag = sf_calloc(ne, 1);
    nb->xhist = sf_calloc(3 * ne, sizeof(sf_spring));
    nb->xwi = sf_calloc(nw, sizeof(int32_t));
    nb->xwnext = sf_calloc(nw, sizeof(int32_t));
    nb->xww = sf_calloc(nw, 1);
    nb->xwh = sf_calloc(3 * nw, sizeof(sf_spring));
    if (!nb->rl || !nb->xhead || !nb->xwhead || !nb->xjl || !nb->xli || !nb->xnext || !nb->xtflag || !nb->xhist ||
        !nb->xwi || !nb->xwnext || !nb->xww || !nb->xwh) {
      sf_nbr_relist_free(nb);
      return SF_ERROR(SF_ENOMEM, "out of memory (re-listing)");
    }
  }
  if (nb->rslotcap < nb->nbuilt + 1) {
    /* zero except for the re-listed particles: keep those */
    int32_t *m = sf_calloc(nb->nbuilt + 1, sizeof(int32_t));
    if (!m) return SF_ERROR(SF_ENOMEM, "out of memory (re-listing)");
    for (size_t r = 0; r < nb->nr; r++) m[nb->rl[r]] = (int32_t)r + 1;
    sf_free(nb->rslot);
    nb->rslot = m;
    nb->rslotcap = nb->nbuilt + 1;
  }
  return SF_OK;
}

sf_status sf_nbr_relist_grid(sf_nbr *nb, const sf_particles *p) {
  sf_sgrid *rg = &nb->rg;
  const int fg_ok = nb->fg.nc[0] >= 1 && nb->fg.nc[1] >= 1 && nb->fg.nc[2] >= 1 && nb->fg.invh[0] > 0.0;
  for (int d = 0; d < 3; d++) {
    rg->nc[d] = fg_ok ? nb->fg.nc[d] : 1;
    rg->h[d] = fg_ok ? nb->fg.h[d] : 1.0;
    rg->invh[d] = fg_ok ? nb->fg.invh[d] : 1.0;
  }
  return sf_nbr_grid_fill(nb, rg, &nb->ridx, &nb->ridxcap, nb->rl, nb->nr, NULL, NULL, NULL, p->x0, p->y0, p->z0);
}

void sf_nbr_relist_free(sf_nbr *nb) {
  sf_free(nb->rg.start);
  sf_free(nb->ridx);
  nb->rg.start = nb->ridx = NULL;
  nb->rg.startcap = nb->ridxcap = 0;
  int32_t **i32[] = {&nb->rl, &nb->rslot, &nb->xhead, &nb->xwhead, &nb->xli, &nb->xnext, &nb->xwi, &nb->xwnext};
  for (size_t k = 0; k < sizeof i32 / sizeof i32[0]; k++) {
    sf_free(*i32[k]);
    *i32[k] = NULL;
  }
  uint8_t **u8[] = {&nb->xtflag, &nb->xww};
  for (size_t k = 0; k < sizeof u8 / sizeof u8[0]; k++) {
    sf_free(*u8[k]);
    *u8[k] = NULL;
  }
  sf_free(nb->xjl);
  sf_free(nb->xhist);
  sf_free(nb->xwh);
  nb->xjl = NULL;
  nb->xhist = nb->xwh = NULL;
  nb->rslotcap = 0;
  nb->nr = nb->nx = nb->nxw = 0;
  nb->xoff[0] = nb->xoff[1] = 0;
}

void sf_nbr_relist_reset(sf_nbr *nb) {
  for (size_t r = 0; r < nb->nr; r++)
    if ((size_t)nb->rl[r] < nb->rslotcap) nb->rslot[nb->rl[r]] = 0;
  nb->nr = nb->nx = nb->nxw = 0;
  nb->xoff[0] = nb->xoff[1] = 0;
}

int sf_nbr_relist_mark(sf_nbr *nb, size_t i) {
  if (nb->rslot[i] > 0) return 1;
  if (nb->nr >= SF_NBR_RELIST_PARTICLES) return 0;
  nb->rl[nb->nr] = (int32_t)i;
  nb->xhead[nb->nr] = nb->xwhead[nb->nr] = -1;
  nb->rslot[i] = (int32_t)++nb->nr;
  return 1;
}

int sf_nbr_relist_add_pair(sf_nbr *nb, size_t i, uint32_t e, uint8_t tflag, const sf_spring h[3]) {
  if (nb->nx >= SF_NBR_RELIST_ENTRIES) return 0;
  const size_t x = nb->nx++;
  const int32_t s = nb->rslot[i] - 1;
  nb->xli[x] = (int32_t)i;
  nb->xjl[x] = e;
  nb->xtflag[x] = tflag;
  memcpy(nb->xhist + 3 * x, h, 3 * sizeof(sf_spring));
  nb->xnext[x] = nb->xhead[s];
  nb->xhead[s] = (int32_t)x;
  nb->xoff[1] = (int32_t)nb->nx;
  return 1;
}

int sf_nbr_relist_add_wall(sf_nbr *nb, size_t i, uint8_t w, const sf_spring h[3]) {
  if (nb->nxw >= SF_NBR_RELIST_WALLS) return 0;
  const size_t x = nb->nxw++;
  const int32_t s = nb->rslot[i] - 1;
  nb->xwi[x] = (int32_t)i;
  nb->xww[x] = w;
  memcpy(nb->xwh + 3 * x, h, 3 * sizeof(sf_spring));
  nb->xwnext[x] = nb->xwhead[s];
  nb->xwhead[s] = (int32_t)x;
  return 1;
}

sf_nbr_list sf_nbr_extra_pairs(sf_nbr *nb) {
  return (sf_nbr_list){.n = 1,
                       .nent = nb->nx,
                       .off = nb->xoff,
                       .jl = nb->xjl,
                       .li = nb->xli,
                       .hist = nb->xhist,
                       .tflag = nb->xtflag,
                       .shift = (const double(*)[3])nb->shift,
                       .periodic = nb->periodic};
}

sf_nbr_wlist sf_nbr_extra_walls(sf_nbr *nb) {
  return (sf_nbr_wlist){.n = nb->nxw, .wi = nb->xwi, .ww = nb->xww, .wh = nb->xwh};
}

size_t sf_nbr_relisted_count(const sf_nbr *nb) {
  return nb->nr;
}

/* The context of one particle's re-listing: its renewed reference and budget, and the new
 * pairs found so far. */
typedef struct relist_ctx {
  const sf_nbr *nb;
  const sf_particles *p;
  const sf_nbr_box *box;
  double L[3];
  size_t i;
  double xi[3], ri, hi;
  uint32_t cand[RELIST_CAND];
  int ncand, full;
} relist_ctx;

/* 1 when entry e (neighbour and image code) is in row a of the main list. */
static int row_has(const sf_nbr *nb, size_t a, uint32_t e) {
  if (a >= nb->nbuilt) return 0;
  for (int32_t k = nb->off[a]; k < nb->off[a + 1]; k++)
    if (nb->jl[k] == e) return 1;
  return 0;
}

/* 1 when pair (i, j) with image code c (d = x_i - x_j - shift[c]) is listed already. */
static int pair_listed(const sf_nbr *nb, size_t i, size_t j, unsigned c) {
  const uint32_t e = (uint32_t)j | (uint32_t)c << SF_NBR_CODE_SHIFT;
  const uint32_t m = (uint32_t)i | (uint32_t)(26u - c) << SF_NBR_CODE_SHIFT; /* (j, i): image -w */
  if (row_has(nb, i, e) || row_has(nb, j, m)) return 1;
  for (int32_t k = sf_nbr_xfirst(nb, i); k >= 0; k = nb->xnext[k])
    if (nb->xjl[k] == e) return 1;
  for (int32_t k = sf_nbr_xfirst(nb, j); k >= 0; k = nb->xnext[k])
    if (nb->xjl[k] == m) return 1;
  return 0;
}

/* Candidate j of particle i: listed when its reference is within r_i + r_j + h_i + h_j. */
static void consider(relist_ctx *c, size_t j) {
  const sf_nbr *nb = c->nb;
  const sf_particles *p = c->p;
  if (j == c->i || j >= nb->nbuilt) return; /* added since the build: sf_nbr_added_touch */
  int w[3];
  const double dx = sf_nbr_min_image_w(c->xi[0] - p->x0[j], c->box->periodic[0], c->L[0], &w[0]);
  const double dy = sf_nbr_min_image_w(c->xi[1] - p->y0[j], c->box->periodic[1], c->L[1], &w[1]);
  const double dz = sf_nbr_min_image_w(c->xi[2] - p->z0[j], c->box->periodic[2], c->L[2], &w[2]);
  const double cut = c->ri + p->r[j] + c->hi + sf_nbr_half_skin(nb, j) + nb->fmargin;
  if (dx * dx + dy * dy + dz * dz >= cut * cut) return;
  const unsigned code = (unsigned)((w[0] + 1) * 9 + (w[1] + 1) * 3 + (w[2] + 1));
  if (pair_listed(nb, c->i, j, code)) return;
  if (c->ncand >= RELIST_CAND) {
    c->full = 1;
    return;
  }
  c->cand[c->ncand++] = (uint32_t)j | (uint32_t)code << SF_NBR_CODE_SHIFT;
}

/* A grid particle j as a candidate (those re-listed are visited by brute force instead). */
static int visit_one(void *ctx, size_t j) {
  relist_ctx *c = ctx;
  if (!c->nb->rslot[j]) consider(c, j);
  return 1;
}

static void visit_grid(relist_ctx *c, const sf_sgrid *sg, double reach) {
  sf_nbr_grid_visit(c->nb, sg, c->box->periodic, c->xi, reach, visit_one, c);
}

static int cmp_u32(const void *a, const void *b) {
  const uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
  return (x > y) - (x < y);
}

/* The new pairs of particle i (into c->cand, sorted by neighbour and image, so the order does
 * not depend on how the grids hold them). */
static void find_pairs(relist_ctx *c) {
  const sf_nbr *nb = c->nb;
  const double rmax = sf_nbr_rmax_all(nb);
  for (int b = 0; b < nb->nspec; b++)
    if (nb->rmax[b] > 0.0 && nb->sg[b].idx)
      visit_grid(c, &nb->sg[b], c->ri + c->hi + nb->rmax[b] + 0.5 * nb->skin + nb->fmargin);
  if (nb->nfast > 0) visit_grid(c, &nb->fg, c->ri + c->hi + rmax + 0.5 * sf_nbr_fast_reach(nb) + nb->fmargin);
  for (size_t r = 0; r < nb->nr; r++) consider(c, (size_t)nb->rl[r]);
  qsort(c->cand, (size_t)c->ncand, sizeof c->cand[0], cmp_u32);
}

/* 1 when wall w is a candidate of particle i already (main list sorted by particle). */
static int wall_listed(const sf_nbr *nb, size_t i, int w) {
  size_t lo = 0, hi = nb->nw;
  while (lo < hi) {
    const size_t mid = lo + (hi - lo) / 2;
    if ((size_t)nb->wi[mid] < i)
      lo = mid + 1;
    else
      hi = mid;
  }
  for (size_t k = lo; k < nb->nw && (size_t)nb->wi[k] == i; k++)
    if (nb->ww[k] == w) return 1;
  for (int32_t k = sf_nbr_xwfirst(nb, i); k >= 0; k = nb->xwnext[k])
    if (nb->xww[k] == w) return 1;
  return 0;
}

/* The half-skin class of particle i from its speed now (the rule of sf_nbr_half_skins). */
static uint8_t speed_class(const sf_nbr *nb, const sf_particles *p, size_t i) {
  if (nb->fast_v <= 0.0) return 0;
  const double v = sqrt(p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i] + p->vz[i] * p->vz[i]);
  const double u = 16.0 * (v * (1.0 / nb->fast_v) - 1.0);
  return (uint8_t)((p->flags[i] & SF_PFLAG_FIXED) || !(u >= 1.0) ? 0 : u >= nb->qmax ? nb->qmax : (int)u);
}

/* Re-list particle i; 0 when an extra list is full (the caller rebuilds). */
static int relist_one(sf_nbr *nb, sf_particles *p, const sf_wall *walls, int nwalls, size_t i, relist_ctx *c) {
  p->x0[i] = (float)p->x[i];
  p->y0[i] = (float)p->y[i];
  p->z0[i] = (float)p->z[i];
  nb->q[i] = speed_class(nb, p, i);
  c->i = i;
  c->xi[0] = p->x0[i];
  c->xi[1] = p->y0[i];
  c->xi[2] = p->z0[i];
  c->ri = p->r[i];
  c->hi = sf_nbr_half_skin(nb, i);
  c->ncand = c->full = 0;
  find_pairs(c);
  if (c->full || !sf_nbr_relist_mark(nb, i)) return 0;
  static const sf_spring zero[3] = {0.0f, 0.0f, 0.0f};
  for (int k = 0; k < c->ncand; k++)
    if (!sf_nbr_relist_add_pair(nb, i, c->cand[k], 0, zero)) return 0;
  for (int w = 0; w < nwalls; w++)
    if (sf_nbr_wall_candidate(&walls[w], p, i, 2.0 * c->hi) && !wall_listed(nb, i, w) &&
        !sf_nbr_relist_add_wall(nb, i, (uint8_t)w, zero))
      return 0;
  return 1;
}

/* 1 when particle i is inside the box on every axis: one outside is wrapped (periodic) or
 * dropped (non-periodic) by a rebuild, so it is not re-listed. */
static int in_box(const sf_nbr_box *box, const sf_particles *p, size_t i) {
  const double x[3] = {p->x[i], p->y[i], p->z[i]};
  for (int d = 0; d < 3; d++)
    if (!(x[d] >= box->lo[d] && x[d] < box->hi[d])) return 0;
  return 1;
}

sf_status sf_nbr_relist(sf_nbr *nb, sf_particles *p, const sf_nbr_box *box, const sf_wall *walls, int nwalls,
                        const int32_t *who, size_t n, int *done) {
  *done = 0;
  if (nb->nbuilt == 0 || nb->nq < nb->nbuilt) return SF_OK;
  SF_CHECK(sf_nbr_relist_alloc(nb));
  relist_ctx *c = malloc(sizeof *c);
  if (!c) return SF_ERROR(SF_ENOMEM, "out of memory (re-listing)");
  c->nb = nb;
  c->p = p;
  c->box = box;
  for (int d = 0; d < 3; d++) c->L[d] = box->hi[d] - box->lo[d];
  int ok = 1;
  for (size_t k = 0; k < n && ok; k++) {
    const size_t i = (size_t)who[k];
    ok = i < nb->nbuilt && !(p->flags[i] & SF_PFLAG_FIXED) && in_box(box, p, i) &&
         relist_one(nb, p, walls, nwalls, i, c);
  }
  free(c);
  if (!ok) return SF_OK; /* the caller rebuilds, which discards what was done */
  SF_CHECK(sf_nbr_relist_grid(nb, p));
  nb->max_excess = -HUGE_VAL; /* every particle is within its budget again */
  *done = 1;
  return SF_OK;
}
