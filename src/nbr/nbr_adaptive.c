/* Adaptive skin: per-particle half-skins, the listing of fast particles, and the free-space
 * query of the heap feed that has to respect them.
 *
 * Why. With one skin for every particle, the list must be rebuilt as soon as the fastest
 * particle has moved skin/2. In a bounded heap the fastest particles are the feed stream,
 * falling freely at 1-2 m/s, ten times faster than the flowing layer: they alone set the
 * rebuild interval (every ~12 steps in bench/heap.ini), while a larger skin for everyone
 * would fill every list with pairs that never touch.
 *
 * Algorithm. At each build particle i gets a half-skin h_i = h0 (1 + q_i/16), h0 = skin/2,
 * q_i = 0 unless its speed exceeds fast_v, then q_i = floor(16 (|v_i|/fast_v - 1)) up to
 * qmax. A pair is listed when it is closer than r_i + r_j + h_i + h_j (for two slow particles
 * that is the usual r_i + r_j + skin), a wall when closer than r_i + 2 h_i. The list stays
 * valid while every particle is within h_i of its position at the build: an unlisted pair
 * then still has a gap of at least g_ij - h_i - h_j >= 0 (Verlet's argument with a budget per
 * particle instead of one skin/2). The step's test is |x_i - x0_i|^2 > h_i^2 for any i
 * (src/dem/integrate.c), so a fast particle can fly h_i / h0 times as far between rebuilds.
 *
 * Slow particles list each other as before, through the species grids and stencils, which
 * are sized by the base skin. Fast particles are left out of the grids (nbr_cells.c), so no
 * slow particle lists one; instead each fast particle lists its own pairs: with every grid
 * particle within its reach (a box of cells around it, as wide as r_i + h_i + r_max + h0),
 * and with every fast particle of higher index within reach (the fast list is in cell order,
 * x-major, so the scan stops at the first one beyond reach in x). Each pair is thus listed
 * once, in a deterministic order, with its minimum-image code. The slabs of the force loop are
 * widened to the largest fast cutoff (nbr_stencil.c).
 *
 * References: Verlet, Phys. Rev. 159, 98 (1967); the per-particle skin idea of "neighbor
 * multi" and of adaptive Verlet radii, e.g. Chialvo & Debenedetti, Comput. Phys. Commun. 60,
 * 215 (1990). */
#include <math.h>
#include <string.h>

#include "nbr_internal.h"

void sf_nbr_set_fast(sf_nbr *nb, double fast_v, double hmax_factor) {
  const double f = hmax_factor > 1.0 ? hmax_factor : 1.0;
  nb->fast_v = f > 1.0 && fast_v > 0.0 ? fast_v : 0.0;
  const double qm = floor(16.0 * (f - 1.0));
  nb->qmax = nb->fast_v > 0.0 ? (int)fmin(qm, 255.0) : 0;
  const double h0 = 0.5 * nb->skin;
  nb->lim2[0] = h0 * h0; /* bitwise the (skin/2)^2 of a fixed-skin list */
  for (int q = 1; q < 256; q++) {
    const double h = h0 * (1.0 + q / 16.0);
    nb->lim2[q] = h * h;
  }
}

double sf_nbr_fast_reach(const sf_nbr *nb) {
  return nb->skin * (1.0 + nb->qmax / 16.0);
}

static void fast_grid_geometry(sf_nbr *nb);

/* The fast grid's packed floats for the build's vector scan (sf_nbr_list_fast): x, y, z and
 * r_j + h_j of each slot, so that the scan's cut r_i + h_i + margin + (r_j + h_j) is a
 * fast-fast pair's (the margin covers the one more rounding of the sum). */
static sf_status fast_grid_pack(sf_nbr *nb, const sf_particles *p) {
  SF_CHECK(sf_nbr_grow((void **)&nb->fpos, &nb->fposcap, nb->nfast + 1, 4 * sizeof(float)));
  for (size_t k = 0; k < nb->nfast; k++) {
    const size_t i = (size_t)nb->fg.idx[k];
    float *q = nb->fpos + 4 * k;
    q[0] = (float)p->x[i];
    q[1] = (float)p->y[i];
    q[2] = (float)p->z[i];
    q[3] = (float)(p->r[i] + sf_nbr_half_skin(nb, i));
  }
  nb->fg.pos = nb->fpos;
  return SF_OK;
}

sf_status sf_nbr_half_skins(sf_nbr *nb, const sf_particles *p) {
  const size_t n = p->n;
  SF_CHECK(sf_nbr_grow((void **)&nb->q, &nb->qcap, n + 1, 1));
  nb->nfast = 0;
  nb->nq = n;
  if (nb->fast_v <= 0.0) {
    memset(nb->q, 0, n);
    return SF_OK;
  }
  const sf_grid *g = &nb->g;
  const double rmax = sf_nbr_rmax_all(nb);
  for (int d = 0; d < 3; d++)
    if (g->per[d] && g->L[d] <= 2.0 * (2.0 * rmax + sf_nbr_fast_reach(nb)))
      return SF_ERROR(SF_EINVAL,
                      "adaptive skin: the periodic box is too short along %c (%.6g m) for the fast particles' "
                      "cutoff (2 x %.6g m); lower [run] fast_skin or set it to 1",
                      "xyz"[d], g -> L[d], 2.0 * rmax + sf_nbr_fast_reach(nb));
  const double iv = 1.0 / nb->fast_v;
  size_t nf = 0;
#pragma omp parallel for schedule(static) reduction(+ : nf) if (n >= SF_PAR_MIN)
  for (size_t i = 0; i < n; i++) {
    const double v = sqrt(p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i] + p->vz[i] * p->vz[i]);
    const double u = 16.0 * (v * iv - 1.0);
    const int q = (p->flags[i] & SF_PFLAG_FIXED) || !(u >= 1.0) ? 0 : u >= nb->qmax ? nb->qmax : (int)u;
    nb->q[i] = (uint8_t)q;
    nf += q > 0;
  }
  SF_CHECK(sf_nbr_grow((void **)&nb->fast, &nb->fastcap, nf + 1, sizeof(int32_t)));
  for (size_t i = 0; i < n; i++)
    if (nb->q[i]) nb->fast[nb->nfast++] = (int32_t)i;
  /* placed by their float positions, which become x0 after the build (src/dem/sim.c), so a
   * checkpoint's reader places them the same way */
  fast_grid_geometry(nb);
  SF_CHECK(sf_nbr_fast_grid_fill(nb, p->x, p->y, p->z, NULL, NULL, NULL));
  return fast_grid_pack(nb, p);
}

/* The fast grid's cells: edge about half the largest fast-fast cutoff, over the sort grid's
 * extent (the box along periodic axes). */
static void fast_grid_geometry(sf_nbr *nb) {
  const sf_grid *g = &nb->g;
  sf_sgrid *fg = &nb->fg;
  const double rmax = sf_nbr_rmax_all(nb);
  /* half the largest fast-fast cutoff: the searches take the box of cells within their reach,
   * which smaller cells fit more tightly (a dense feed stream has tens of particles per cell
   * of the full cutoff) */
  double hf = 0.5 * (2.0 * rmax + sf_nbr_fast_reach(nb)) + nb->fmargin;
  /* at most about 8 cells per fast particle: a larger edge is as correct, and a sparse feed
   * stream in a tall box does not allocate a grid of empty cells */
  const double cap = 8.0 * (double)nb->nfast + 64.0;
  for (int it = 0; it < 64; it++) {
    double cells = 1.0;
    for (int d = 0; d < 3; d++) {
      const double ext = g->per[d] ? g->L[d] : g->nc[d] * g->h[d];
      fg->nc[d] = (int)fmax(1.0, fmin(1024.0, floor(ext / hf)));
      fg->h[d] = fmax(ext / fg->nc[d], hf);
      fg->invh[d] = 1.0 / fg->h[d];
      cells *= fg->nc[d];
    }
    if (cells <= cap) break;
    hf *= 1.25;
  }
}

sf_status sf_nbr_grid_fill(const sf_nbr *nb, sf_sgrid *sg, int32_t **idx, size_t *idxcap, const int32_t *list, size_t n,
                           const double *x, const double *y, const double *z, const float *xf, const float *yf,
                           const float *zf) {
  const size_t nc = (size_t)sg->nc[0] * sg->nc[1] * sg->nc[2];
  SF_CHECK(sf_nbr_grow((void **)&sg->start, &sg->startcap, nc + 2, sizeof(int32_t)));
  SF_CHECK(sf_nbr_grow((void **)idx, idxcap, n + 1, sizeof(int32_t)));
  memset(sg->start, 0, (nc + 2) * sizeof(int32_t));
  for (int pass = 0; pass < 2; pass++) {
    for (size_t a = 0; a < n; a++) {
      const size_t i = (size_t)list[a];
      const double pi[3] = {xf ? xf[i] : (float)x[i], yf ? yf[i] : (float)y[i], zf ? zf[i] : (float)z[i]};
      int c[3];
      for (int d = 0; d < 3; d++) c[d] = sf_nbr_cell_of(pi[d], nb->glo[d], sg->invh[d], sg->nc[d]);
      const size_t key = ((size_t)c[0] * sg->nc[1] + c[1]) * sg->nc[2] + c[2];
      if (pass == 0)
        sg->start[key + 2]++;
      else
        (*idx)[sg->start[key + 1]++] = (int32_t)i;
    }
    if (pass == 0)
      for (size_t k = 0; k < nc; k++) sg->start[k + 2] += sg->start[k + 1];
  }
  sg->idx = *idx;
  return SF_OK;
}

sf_status sf_nbr_fast_grid_fill(sf_nbr *nb, const double *x, const double *y, const double *z, const float *xf,
                                const float *yf, const float *zf) {
  return sf_nbr_grid_fill(nb, &nb->fg, &nb->fidx, &nb->fidxcap, nb->fast, nb->nfast, x, y, z, xf, yf, zf);
}

/* Entry of pair (i, j) when j is within cut of i (minimum image), else 0 with *ok = 0. */
static inline uint32_t pair_entry(const sf_nbr *nb, const sf_particles *p, size_t i, int32_t j, double cut, int *ok) {
  const sf_grid *g = &nb->g;
  int w[3];
  const double dx = sf_nbr_min_image_w(p->x[i] - p->x[j], g->per[0], g->L[0], &w[0]);
  const double dy = sf_nbr_min_image_w(p->y[i] - p->y[j], g->per[1], g->L[1], &w[1]);
  const double dz = sf_nbr_min_image_w(p->z[i] - p->z[j], g->per[2], g->L[2], &w[2]);
  *ok = dx * dx + dy * dy + dz * dz < cut * cut;
  return (uint32_t)j | (uint32_t)((w[0] + 1) * 9 + (w[1] + 1) * 3 + (w[2] + 1)) << SF_NBR_CODE_SHIFT;
}

/* Lists into out (room cap, count cnt so far) the particles j of grid sg within
 * r_i + r_j + h_i + h_j of fast particle i, those with j > jmin only; returns the new count. */
typedef struct list_ctx {
  const sf_nbr *nb;
  const sf_particles *p;
  size_t i;
  double ri, hi;
  int64_t jmin;
  uint32_t *out;
  int32_t cap, cnt;
} list_ctx;
static int list_one(void *ctx, size_t j) {
  list_ctx *c = ctx;
  if ((int64_t)j <= c->jmin) return 1;
  int ok;
  const uint32_t e =
      pair_entry(c->nb, c->p, c->i, (int32_t)j, c->ri + c->p->r[j] + c->hi + sf_nbr_half_skin(c->nb, j), &ok);
  if (ok && c->cnt < c->cap) c->out[c->cnt] = e;
  c->cnt += ok;
  return 1;
}

static int32_t list_grid(const sf_nbr *nb, const sf_particles *p, const sf_sgrid *sg, size_t i, double rj_max,
                         int64_t jmin, uint32_t *restrict out, int32_t cap, int32_t cnt) {
  const double xi[3] = {p->x[i], p->y[i], p->z[i]};
  list_ctx c = {nb, p, i, p->r[i], sf_nbr_half_skin(nb, i), jmin, out, cap, cnt};
  const double reach = c.ri + c.hi + rj_max + (jmin < 0 ? 0.5 * nb->skin : 0.5 * sf_nbr_fast_reach(nb)) + nb->fmargin;
  sf_nbr_grid_visit(nb, sg, nb->g.per, xi, reach, list_one, &c);
  return c.cnt;
}

/* The same through the vector scan over the grid's packed floats (sf_nbr_fast_candidates):
 * species grid sg (every particle slow, h_j = h0; packed r_j) with jmin = -1, or the fast grid
 * (packed r_j + h_j, fast_grid_pack) with jmin = i; the candidates are then tested exactly as
 * list_one does, so the entries are list_grid's; list_grid itself when they might not fit. */
static int32_t list_packed(const sf_nbr *nb, const sf_particles *p, const sf_sgrid *sg, size_t i, double rj_max,
                           int64_t jmin, uint32_t *restrict out, int32_t cap, int32_t cnt) {
  const double xi[3] = {p->x[i], p->y[i], p->z[i]};
  const double ri = p->r[i], hi = sf_nbr_half_skin(nb, i), h0 = 0.5 * nb->skin;
  const double hj = jmin < 0 ? h0 : 0.5 * sf_nbr_fast_reach(nb); /* the largest h_j */
  const double reach = ri + hi + rj_max + hj + nb->fmargin;
  int c0[3], c1[3];
  for (int d = 0; d < 3; d++) sf_nbr_cell_range(nb, sg, nb->g.per[d], d, xi[d], reach, &c0[d], &c1[d]);
  const double rs = ri + hi + (jmin < 0 ? h0 : 0.0) + nb->fmargin;
  const int32_t lo_j = jmin < 0 ? 0 : (int32_t)jmin + 1;
  const int32_t m = cnt < cap ? sf_nbr_fast_candidates(p, sg, i, c0, c1, nb->g.L, rs, lo_j, out + cnt, cap - cnt) : -1;
  if (m < 0) return list_grid(nb, p, sg, i, rj_max, jmin, out, cap, cnt);
  const uint32_t *cand = out + cnt;
  int32_t n = cnt;
  for (int32_t c = 0; c < m; c++) {
    const int32_t j = (int32_t)cand[c];
    int ok;
    const uint32_t e = pair_entry(nb, p, i, j, ri + p->r[j] + hi + sf_nbr_half_skin(nb, (size_t)j), &ok);
    out[n] = e; /* n <= cnt + c: never ahead of the candidate read */
    n += ok;
  }
  return n;
}

int32_t sf_nbr_list_fast(const sf_nbr *nb, const sf_particles *p, size_t i, uint32_t *restrict out, int32_t cap) {
  int32_t cnt = 0;
  double rmax = 0.0;
  for (int b = 0; b < nb->g.nspec; b++) {
    rmax = fmax(rmax, nb->rmax[b]);
    if (nb->rmax[b] > 0.0) cnt = list_packed(nb, p, &nb->sg[b], i, nb->rmax[b], -1, out, cap, cnt);
  }
  /* fast partners of higher index, each pair once */
  return list_packed(nb, p, &nb->fg, i, rmax, (int64_t)i, out, cap, cnt);
}

/* 1 when particle j is closer than cut + r_j to the sphere at x (minimum image). */
static inline int within(const sf_particles *p, const sf_nbr_box *box, const double L[3], const double x[3], size_t j,
                         double cut) {
  int w;
  const double dx = sf_nbr_min_image_w(x[0] - p->x[j], box->periodic[0], L[0], &w);
  const double dy = sf_nbr_min_image_w(x[1] - p->y[j], box->periodic[1], L[1], &w);
  const double dz = sf_nbr_min_image_w(x[2] - p->z[j], box->periodic[2], L[2], &w);
  const double c = cut + p->r[j];
  return dx * dx + dy * dy + dz * dz < c * c;
}

int sf_nbr_walls_clear(const sf_wall *walls, int nwalls, const double x[3], double r, double clearance) {
  for (int w = 0; w < nwalls; w++) {
    const sf_wall *wl = &walls[w];
    const double sx = x[0] - wl->p[0], sy = x[1] - wl->p[1], sz = x[2] - wl->p[2];
    const double dist = sx * wl->n[0] + sy * wl->n[1] + sz * wl->n[2];
    if (wl->bounded) {
      const double su = sx * wl->u[0] + sy * wl->u[1] + sz * wl->u[2];
      const double sv = sx * wl->v[0] + sy * wl->v[1] + sz * wl->v[2];
      if (fabs(su) > wl->hu + r + clearance || fabs(sv) > wl->hv + r + clearance) continue;
      if (dist < -r) continue; /* behind a finite wall */
    }
    if (dist < r + clearance) return 0;
  }
  return 1;
}

/* The free-space query's visit: 0 (stop) when particle j, not `self`, is within cut + r_j. */
typedef struct clear_ctx {
  const sf_particles *p;
  const sf_nbr_box *box;
  const double *L, *x;
  double cut;
  size_t self;
} clear_ctx;
static int clear_one(void *ctx, size_t j) {
  const clear_ctx *c = ctx;
  return j == c->self || !within(c->p, c->box, c->L, c->x, j, c->cut);
}

/* 1 when no particle of grid sg whose cell lies within reach of x, other than `self`, is
 * closer than cut + r_j to x (current positions). */
static int grid_clear(const sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, const double L[3],
                      const sf_sgrid *sg, const double x[3], double reach, double cut, size_t self) {
  clear_ctx c = {p, box, L, x, cut, self};
  return sf_nbr_grid_visit(nb, sg, box->periodic, x, reach, clear_one, &c);
}

/* 1 when no particle other than `self` lies within cut + r_j of x: the grid particles, the
 * fast ones (their own grid), those re-listed since the build (their own grid, nbr_relist.c:
 * the build's grids do not reach them) and those added since the build. */
static int nobody_within(const sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, const double x[3], double cut,
                         size_t self) {
  double L[3];
  for (int d = 0; d < 3; d++) L[d] = box->hi[d] - box->lo[d];
  const size_t nb0 = nb ? nb->nbuilt : 0;
  for (size_t j = nb0; j < p->n; j++)
    if (j != self && within(p, box, L, x, j, cut)) return 0;
  if (nb0 == 0) return 1; /* every particle was checked above */
  const double rmax = sf_nbr_rmax_all(nb);
  const double fast_reach = cut + rmax + 0.5 * sf_nbr_fast_reach(nb) + nb->fmargin;
  /* grid particles are within h0 of their place at the build, fast and re-listed ones within
   * h_max; the fast grid first: in a heap's feed zone the falling stream is what blocks most
   * tries */
  if (nb->nfast > 0 && !grid_clear(nb, p, box, L, &nb->fg, x, fast_reach, cut, self)) return 0;
  if (nb->nr > 0 && !grid_clear(nb, p, box, L, &nb->rg, x, fast_reach, cut, self)) return 0;
  for (int b = 0; b < nb->nspec; b++)
    if (nb->rmax[b] > 0.0 &&
        !grid_clear(nb, p, box, L, &nb->sg[b], x, cut + nb->rmax[b] + 0.5 * nb->skin + nb->fmargin, cut, self))
      return 0;
  return 1;
}

int sf_nbr_is_clear(const sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, const sf_wall *walls, int nwalls,
                    const double x[3], double r, double clearance) {
  return sf_nbr_walls_clear(walls, nwalls, x, r, clearance) && nobody_within(nb, p, box, x, r + clearance, (size_t)-1);
}

sf_nbr_box sf_nbr_box_of(const sf_sim *sim) {
  sf_nbr_box box = {.nspecies = sim->nspecies};
  for (int d = 0; d < 3; d++) {
    box.lo[d] = sim->lo[d];
    box.hi[d] = sim->hi[d];
    box.periodic[d] = sim->periodic[d];
  }
  return box;
}

int sf_nbr_added_touch(const sf_sim *sim) {
  const sf_nbr *nb = sim->nbr;
  const sf_particles *p = &sim->p;
  if (!nb || nb->nbuilt >= p->n) return 0;
  const sf_nbr_box box = sf_nbr_box_of(sim);
  for (size_t k = nb->nbuilt; k < p->n; k++) {
    const double x[3] = {p->x[k], p->y[k], p->z[k]};
    if (!sf_nbr_walls_clear(sim->walls, sim->nwalls, x, p->r[k], 0.0) || !nobody_within(nb, p, &box, x, p->r[k], k))
      return 1;
  }
  return 0;
}

int sf_nbr_is_free(const sf_sim *sim, const double x[3], double r, double clearance) {
  const sf_nbr_box box = sf_nbr_box_of(sim);
  return sf_nbr_is_clear(sim->nbr, &sim->p, &box, sim->walls, sim->nwalls, x, r, clearance);
}

sf_nbr_limits sf_nbr_limits_view(const sf_nbr *nb) {
  return (sf_nbr_limits){.n = nb->nq, .q = nb->q, .lim2 = nb->lim2};
}

size_t sf_nbr_nfast(const sf_nbr *nb) {
  return nb->nfast;
}
