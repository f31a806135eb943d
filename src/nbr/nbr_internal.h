/* Internal interfaces of src/nbr (not installed): the neighbour state itself, the geometry
 * shared by the phases of a rebuild, the compacted contact history, and the candidate-scan
 * kernel whose scalar, AVX2 and AVX-512 versions are separate translation units chosen by
 * CMake. */
#ifndef SEGFLUX_NBR_INTERNAL_H
#define SEGFLUX_NBR_INTERNAL_H

#include <math.h>
#include <stdint.h>

#include "segflux/nbr.h"

/* Cell grid of one species: cell edge at least 2 r_max + skin of that species. */
typedef struct sf_sgrid {
  int nc[3];
  double h[3], invh[3];
  int32_t *start; /* ncell + 1 offsets into idx */
  size_t startcap;
  int32_t *idx; /* particle indices sorted by cell (points into sf_nbr.sidx) */
  float *pos;   /* their x, y, z, r at the build, packed (points into sf_nbr.spos) */
} sf_sgrid;

/* A chunk of the one-pass build (SF_NBR_CHUNK particles): it lists into its region [start,
 * start + room) of the list's own jl array, or, when that overflows, into a buffer of its
 * own (j, cap; NULL between builds). n: entries listed at the last build. */
#define SF_NBR_CHUNK 2048
typedef struct sf_nbr_chunk {
  size_t start, room, n;
  uint32_t *j;
  size_t cap;
} sf_nbr_chunk;

/* Geometry shared by the phases of one rebuild (the sort grid). */
typedef struct sf_grid {
  int nc[3];
  double lo[3], h[3], invh[3], L[3];
  int per[3];
  int nspec;
} sf_grid;

/* Compacted contact history keyed by old particle index. */
typedef struct sf_htab {
  size_t nold;  /* rows */
  int32_t *off; /* nold + 1 */
  int32_t *key; /* old neighbour index, or wall index */
  sf_spring *h; /* 3 per entry */
  size_t offcap, keycap, hcap; /* kept from rebuild to rebuild (sf_nbr_history_drop) */
} sf_htab;

struct sf_nbr {
  double skin;
  double h, inv_h; /* cell edge, m */
  int nc[3];       /* cells per axis */
  double glo[3];   /* grid origin (box on periodic axes, particle extent on the others) */
  int nspec;
  size_t nkeys, keycap; /* cells x species */
  int32_t *cell_start;  /* nkeys + 1 prefix over keys (cell-major, species-minor) */
  uint32_t *key;        /* per-particle sort key (scratch) */
  int32_t *perm;        /* new index -> old index after the last sort */
  size_t pcap;          /* capacity of key, perm */
  double rmax[SF_MAX_SPECIES];
  int reach[SF_MAX_SPECIES][SF_MAX_SPECIES];
  int search[SF_MAX_SPECIES][SF_MAX_SPECIES]; /* species a lists pairs with b from its side */
  sf_sgrid sg[SF_MAX_SPECIES];
  int32_t *sidx;
  float *spos;    /* 4 floats per particle, in sidx order, during a build only */
  int spos_owned; /* 0 when spos borrows the (dead) spring array */
  double fmargin; /* cutoff margin covering the float rounding of spos */
  size_t sidxcap;
  int nst[SF_MAX_SPECIES][SF_MAX_SPECIES];
  int16_t *st[SF_MAX_SPECIES][SF_MAX_SPECIES]; /* stencil offsets, 3 per cell */
  int nrow[SF_MAX_SPECIES][SF_MAX_SPECIES];
  int16_t *row[SF_MAX_SPECIES][SF_MAX_SPECIES]; /* the stencil as z-rows: ox, oy, oz_lo, oz_hi */
  /* half neighbour list: entries of particle i are off[i] .. off[i+1]-1; each entry packs the
   * neighbour index (low 27 bits) and the periodic image code (high 5 bits); hist holds the
   * tangential spring, 3 doubles per entry. */
  int32_t *off;
  size_t offcap;
  uint32_t *jl;
  size_t jlcap; /* jl's own capacity: the build's chunk regions (nbr_list.c) may need more than entcap */
  sf_spring *hist;
  uint8_t *tflag; /* 1 when the pair touched at the last force evaluation; 0 implies hist = 0,
                   * so the force loop clears a spring only when a contact ends */
  size_t nent, entcap;
  double shift[27][3]; /* image offsets: d = x_i - x_j - shift[code] */
  int periodic;        /* some axis of the last build's box is periodic */
  /* slabs along x: particles [slab_start[s], slab_start[s+1]) */
  int nslab;
  int32_t *slab_start, *wslab_start;
  int slabcap;
  int64_t *slab_contacts, *slab_wcontacts;
  double *slab_wallf; /* nslab x SF_MAX_WALLS x 3 */
  /* wall candidate list, sorted by particle */
  int32_t *wi;
  uint8_t *ww;
  sf_spring *wh;
  size_t nw, wcap;
  sf_nbr_chunk *chunks;
  size_t nchunkcap;
  /* between sf_nbr_sort and sf_nbr_build: the sort grid, the slab width, the old springs */
  sf_grid g;
  int reachx;
  int sorted;     /* sf_nbr_sort succeeded and sf_nbr_build has not consumed it yet */
  size_t nsorted; /* particles kept by that sort */
  int have_ht;    /* ht and wt hold the springs of the previous list */
  int32_t *inv;   /* the carry's inverse sort permutation (kept, as the tables) */
  size_t invcap;
  sf_htab ht, wt;
  /* adaptive skin (nbr_adaptive.c): particle i of the last build may move hq(q[i]) from its
   * position at the build, h(q) = (skin/2)(1 + q/16); q > 0 only for the fast particles
   * (speed above fast_v at the build), which are kept out of the species grids and list their
   * pairs themselves, with cutoff r_i + r_j + h_i + h_j. */
  double fast_v;       /* m/s; 0: adaptive skin off (every q = 0) */
  int qmax;            /* largest q */
  double lim2[256];    /* h(q)^2, m^2 */
  uint8_t *q;          /* nq entries: the particles of the last build (of this one, during a build) */
  size_t nq, qcap;
  int32_t *fast;       /* the fast particles, ascending */
  size_t nfast, fastcap;
  sf_sgrid fg;         /* the fast particles by cell (edge about half the largest fast-fast cutoff), placed
                        * by their float positions of the build (= x0, so a checkpoint rebuilds it) */
  int32_t *fidx;
  size_t fidxcap;
  float *fpos; /* the fast grid's packed x, y, z, r + h per slot at the build (fg.pos) */
  size_t fposcap;
  /* in-place re-listing between builds (nbr_relist.c): the particles re-listed since the
   * build (rl, in the order re-listed; rslot maps a particle to its place), whose x0 and q were renewed, and
   * the pairs and wall candidates they gained, in extra lists evaluated after the slabs */
  int32_t *rl;
  size_t nr;
  int32_t *rslot; /* per particle of the build: 1 + its place in rl, 0 when not re-listed */
  size_t rslotcap;
  int32_t *xhead, *xwhead; /* per place in rl: its last extra pair and wall entry, -1: none */
  int32_t *xnext, *xwnext; /* per extra entry: the previous one of the same owner, -1: none */
  int32_t xoff[2];         /* {0, nx}: the extra pairs as one row of a sf_nbr_list view */
  uint32_t *xjl;
  int32_t *xli;
  uint8_t *xtflag;
  sf_spring *xhist;
  size_t nx;
  int32_t *xwi;
  uint8_t *xww;
  sf_spring *xwh;
  size_t nxw;
  sf_sgrid rg; /* the re-listed particles by their new references, of the fast grid's geometry */
  int32_t *ridx;
  size_t ridxcap;
  /* statistics */
  size_t nbuilt;     /* particles covered by off[] since the last build */
  double max_excess; /* largest |x - x0|^2 - h(q)^2 since the build (updated by integrate); > 0: rebuild */
};

/* The largest particle radius over all species, m. */
static inline double sf_nbr_rmax_all(const sf_nbr *nb) {
  double r = 0.0;
  for (int b = 0; b < nb->nspec; b++) r = fmax(r, nb->rmax[b]);
  return r;
}

/* Half-skin of particle i of the last build (particles added since have q = 0). */
static inline double sf_nbr_half_skin(const sf_nbr *nb, size_t i) {
  return 0.5 * nb->skin * (1.0 + (i < nb->nq ? nb->q[i] : 0) / 16.0);
}

static inline int sf_nbr_cell_of(double x, double lo, double invh, int nc) {
  int c = (int)floor((x - lo) * invh);
  if (c < 0) c = 0;
  if (c >= nc) c = nc - 1;
  return c;
}

/* Minimum-image difference along an axis, with its image w (d = x_i - x_j - w L). */
static inline double sf_nbr_min_image_w(double d, int per, double L, int *w) {
  const double k = per ? nearbyint(d / L) : 0.0;
  *w = k > 0.0 ? 1 : k < 0.0 ? -1 : 0;
  return d - k * L;
}

/* Cell range [c0, c1] of grid sg covering x +- reach along axis d (every cell once when a
 * periodic range would wrap onto itself). */
static inline void sf_nbr_cell_range(const sf_nbr *nb, const sf_sgrid *sg, int per, int d, double x, double reach,
                                     int *c0, int *c1) {
  *c0 = (int)floor((x - reach - nb->glo[d]) * sg->invh[d]);
  *c1 = (int)floor((x + reach - nb->glo[d]) * sg->invh[d]);
  if (per) {
    if (*c1 - *c0 + 1 >= sg->nc[d]) {
      *c0 = 0;
      *c1 = sg->nc[d] - 1;
    }
  } else {
    if (*c0 < 0) *c0 = 0;
    if (*c1 >= sg->nc[d]) *c1 = sg->nc[d] - 1;
  }
}

/* A cell index of a range from cell_range onto the grid (such a range is less than one period
 * past either end). */
static inline int sf_nbr_wrap(int c, int n) {
  return c < 0 ? c + n : c >= n ? c - n : c;
}

/* The slots of grid sg in the cells (cx, cy, c0z..c1z), a range from cell_range: a z-row is
 * contiguous in the x-major cell order, so one range of slots, two where it wraps; wz (when not
 * NULL) gets each range's z image (-1: wrapped from below 0, 0, +1: from above the top). */
static inline int sf_nbr_row_slots(const sf_sgrid *sg, int cx, int cy, int c0z, int c1z, int32_t k0[3], int32_t k1[3],
                                   int wz[3]) {
  const int nz = sg->nc[2];
  const size_t base = ((size_t)sf_nbr_wrap(cx, sg->nc[0]) * sg->nc[1] + sf_nbr_wrap(cy, sg->nc[1])) * nz;
  int n = 0;
  if (c0z < 0) {
    if (wz) wz[n] = -1;
    k0[n] = sg->start[base + c0z + nz];
    k1[n++] = sg->start[base + nz];
    c0z = 0;
  }
  const int hi = c1z < nz ? c1z : nz - 1;
  if (c0z <= hi) {
    if (wz) wz[n] = 0;
    k0[n] = sg->start[base + c0z];
    k1[n++] = sg->start[base + hi + 1];
  }
  if (c1z >= nz) {
    if (wz) wz[n] = 1;
    k0[n] = sg->start[base];
    k1[n++] = sg->start[base + c1z - nz + 1];
  }
  return n;
}

/* Calls visit(ctx, j) for every particle j of grid sg in the cells c0..c1 (ranges from
 * sf_nbr_cell_range), in cell order, while it returns 1; returns 0 when a visit returned 0.
 * Always inlined, so a constant visitor is compiled into the loop. */
static inline __attribute__((always_inline)) int sf_nbr_cells_visit(const sf_sgrid *sg, const int c0[3],
                                                                    const int c1[3], int (*visit)(void *ctx, size_t j),
                                                                    void *ctx) {
  for (int cx = c0[0]; cx <= c1[0]; cx++)
    for (int cy = c0[1]; cy <= c1[1]; cy++) {
      int32_t k0[3], k1[3];
      const int nr = sf_nbr_row_slots(sg, cx, cy, c0[2], c1[2], k0, k1, NULL);
      for (int r = 0; r < nr; r++)
        for (int32_t k = k0[r]; k < k1[r]; k++)
          if (!visit(ctx, (size_t)sg->idx[k])) return 0;
    }
  return 1;
}

/* The same for every particle j of grid sg whose cell lies within reach of x (per: the
 * periodic axes). */
static inline __attribute__((always_inline)) int sf_nbr_grid_visit(const sf_nbr *nb, const sf_sgrid *sg,
                                                                   const int per[3], const double x[3], double reach,
                                                                   int (*visit)(void *ctx, size_t j), void *ctx) {
  int c0[3], c1[3];
  for (int d = 0; d < 3; d++) sf_nbr_cell_range(nb, sg, per[d], d, x[d], reach, &c0[d], &c1[d]);
  return sf_nbr_cells_visit(sg, c0, c1, visit, ctx);
}

/* nbr_adaptive.c: 1 when a sphere of radius r at x keeps `clearance` from every wall. */
int sf_nbr_walls_clear(const sf_wall *walls, int nwalls, const double x[3], double r, double clearance);

/* 1 when particle i (current position) is within r_i + skin in front of wall wl (and, for a
 * bounded wall, within skin of its rectangle): a wall candidate (nbr_walls.c). */
static inline int sf_nbr_wall_candidate(const sf_wall *wl, const sf_particles *p, size_t i, double skin) {
  const double sx = p->x[i] - wl->p[0], sy = p->y[i] - wl->p[1], sz = p->z[i] - wl->p[2];
  const double d = sx * wl->n[0] + sy * wl->n[1] + sz * wl->n[2];
  const double ri = p->r[i];
  if (d >= ri + skin || d <= -ri) return 0;
  if (wl->bounded) {
    const double su = sx * wl->u[0] + sy * wl->u[1] + sz * wl->u[2];
    const double sv = sx * wl->v[0] + sy * wl->v[1] + sz * wl->v[2];
    if (fabs(su) > wl->hu + skin || fabs(sv) > wl->hv + skin) return 0;
  }
  return 1;
}

/* nbr.c: grow an array to at least n elements (contents not kept). */
sf_status sf_nbr_grow(void **p, size_t *cap, size_t n, size_t size);

/* nbr_history.c: compact the springs of the old list (nold particles now, nb->nbuilt listed),
 * look one up, carry them into the new list of n particles (all rows in place, springs and
 * contact flags zeroed) through nb->perm. */
sf_status sf_nbr_history_save(sf_nbr *nb, size_t nold);
void sf_nbr_history_drop(sf_nbr *nb);
void sf_nbr_history_free(sf_nbr *nb);
size_t sf_nbr_history_bytes(const sf_nbr *nb);
sf_status sf_nbr_history_carry(sf_nbr *nb, size_t n);
static inline int sf_nbr_htab_find(const sf_htab *t, int32_t oi, int32_t key, sf_spring *out) {
  for (int32_t k = t->off[oi]; k < t->off[oi + 1]; k++) {
    if (t->key[k] == key) {
      out[0] = t->h[3 * k];
      out[1] = t->h[3 * k + 1];
      out[2] = t->h[3 * k + 2];
      return 1;
    }
  }
  return 0;
}
static inline int sf_nbr_hist_nonzero(const sf_spring *h) {
  return h[0] != 0.0f || h[1] != 0.0f || h[2] != 0.0f;
}

/* nbr_cells.c: the sort grid and per-species grids, the sort permutation, the per-species
 * cell lists with their packed positions, the x-slabs. */
sf_status sf_nbr_grids(sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, size_t spcount[SF_MAX_SPECIES]);
sf_status sf_nbr_order_cells(sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, sf_nbr_order *ord);
sf_status sf_nbr_species_cells(sf_nbr *nb, const sf_particles *p);
sf_status sf_nbr_slabs_build(sf_nbr *nb, size_t n);

/* nbr_stencil.c: who searches whom, the stencils as z-rows, the slab width nb->reachx. */
sf_status sf_nbr_stencils(sf_nbr *nb, const size_t spcount[SF_MAX_SPECIES]);

/* nbr_list.c: the half list with its owners and species pairs, springs carried over. */
sf_status sf_nbr_list_build(sf_nbr *nb, const sf_particles *p);

/* nbr_adaptive.c: the half-skins of a build (q, the fast list, before the species cells) and
 * the listing of one fast particle (same contract as sf_nbr_list_one). */
sf_status sf_nbr_half_skins(sf_nbr *nb, const sf_particles *p);
int32_t sf_nbr_list_fast(const sf_nbr *nb, const sf_particles *p, size_t i, uint32_t *restrict out, int32_t cap);
/* Grid sg's cell lists (its geometry set) of the particles list[0..n), placed by their float
 * positions (xf, or x rounded to float when xf is NULL), into *idx (grown as needed). */
sf_status sf_nbr_grid_fill(const sf_nbr *nb, sf_sgrid *sg, int32_t **idx, size_t *idxcap, const int32_t *list, size_t n,
                           const double *x, const double *y, const double *z, const float *xf, const float *yf,
                           const float *zf);
/* The fast grid's cell lists from float positions (xf, or x rounded to float when xf is NULL);
 * its geometry (fg.nc, h, invh) is set by the build or read from a checkpoint. */
sf_status sf_nbr_fast_grid_fill(sf_nbr *nb, const double *x, const double *y, const double *z, const float *xf,
                                const float *yf, const float *zf);

/* nbr_relist.c: capacities of the re-listing (beyond them the lists are rebuilt), its arrays'
 * allocation and release, and the reset of a build. */
#define SF_NBR_RELIST_PARTICLES 1024
#define SF_NBR_RELIST_ENTRIES 16384
#define SF_NBR_RELIST_WALLS 2048
sf_status sf_nbr_relist_alloc(sf_nbr *nb);
void sf_nbr_relist_free(sf_nbr *nb);
void sf_nbr_relist_reset(sf_nbr *nb);
/* The grid of the re-listed particles (rg) by their references x0, of the fast grid's geometry
 * (one cell without it), for the free-space query (nbr_adaptive.c). */
sf_status sf_nbr_relist_grid(sf_nbr *nb, const sf_particles *p);
/* Particle i joins the re-listed set (no-op when in it); then an extra pair entry (owner i,
 * entry e, species pair lp, contact flag, spring h) or wall entry (wall w, spring h) is
 * appended to its chain. Each returns 0 when its capacity is reached. */
int sf_nbr_relist_mark(sf_nbr *nb, size_t i);
int sf_nbr_relist_add_pair(sf_nbr *nb, size_t i, uint32_t e, uint8_t tflag, const sf_spring h[3]);
int sf_nbr_relist_add_wall(sf_nbr *nb, size_t i, uint8_t w, const sf_spring h[3]);
/* 1 when particle i has been re-listed since the build; its extra pair entries (owner xli = i)
 * are then k = xhead[rslot[i] - 1], xnext[k], ... until -1, its wall entries likewise. */
static inline int sf_nbr_relisted(const sf_nbr *nb, size_t i) {
  return nb->nr > 0 && i < nb->nbuilt && nb->rslot[i] > 0;
}
static inline int32_t sf_nbr_xfirst(const sf_nbr *nb, size_t i) {
  return sf_nbr_relisted(nb, i) ? nb->xhead[nb->rslot[i] - 1] : -1;
}
static inline int32_t sf_nbr_xwfirst(const sf_nbr *nb, size_t i) {
  return sf_nbr_relisted(nb, i) ? nb->xwhead[nb->rslot[i] - 1] : -1;
}

/* nbr_walls.c: the wall candidate list, springs carried over. */
sf_status sf_nbr_walls_build(sf_nbr *nb, const sf_particles *p, const sf_wall *walls, int nwalls);

/* Slots of room a candidate scan may write past a span's candidates (a vector scan's last,
 * masked group stores a whole vector), and slots the packed species grids have past their last
 * particle (that group's loads); sf_nbr_list_one_impl scans a span only with that much room,
 * else takes the counting loop (the same entries). */
#define SF_NBR_SCAN_SLACK 3

/* The listing of one particle i (nbr_list_one.h, instantiated with the scalar candidate scan
 * in nbr_scan_scalar.c, the AVX2 one in nbr_scan_avx2.c or the AVX-512 one in
 * nbr_scan_avx512.c; CMake links one): its neighbours into out (at most cap written); returns
 * the number of neighbours, so a caller whose buffer was too small can grow it and call again.
 * All give the same entries. */
int32_t sf_nbr_list_one(const sf_nbr *nb, const sf_particles *p, size_t i, uint32_t *restrict out, int32_t cap);

/* The candidates of fast particle i in grid sg (nbr_list_one.h, with the same scan as
 * sf_nbr_list_one): the particles j >= lo_j of the cells c0..c1 whose packed floats pass the
 * scan's test with cut rs + (the slot's fourth float), in cell order, into out; -1 when they might not fit in cap. A
 * superset of the pairs within the cut: the caller tests each exactly (nbr_adaptive.c). */
int32_t sf_nbr_fast_candidates(const sf_particles *p, const sf_sgrid *sg, size_t i, const int c0[3], const int c1[3],
                               const double L[3], double rs, int32_t lo_j, uint32_t *restrict out, int32_t cap);

#endif
