/* Neighbour search for the DEM: linked cells, per-species stencils, a half Verlet list with a
 * skin, contact history carried across rebuilds, and the x-slabs of the race-free force loop.
 *
 * Algorithm (one rebuild, called when the largest displacement since the last build exceeds
 * skin/2, or when particles were added):
 *  1. The tangential springs of the old list (entries with non-zero history) are compacted
 *     into a small table indexed by old particle index.
 *  2. Positions on periodic axes are wrapped into [lo, hi); particles outside a non-periodic
 *     side of the box are dropped and counted.
 *  3. One cell grid covers the box; its edge is the smallest species' self cutoff
 *     2 r_max + skin, so wide size ratios do not fill every cell with small particles. Every
 *     species pair (a, b) has its own stencil: the cells whose box distance is within
 *     r_max,a + r_max,b + skin (LAMMPS' "neighbor multi" idea). Particles are counting-sorted
 *     by cell, cells in x-major order: memory order follows space, and each
 *     x-slab is a contiguous index range. The keys, the per-species cells and the
 *     permutation of the particle arrays run in parallel; only the histograms are serial.
 *  4. The half list keeps each pair once: same-species pairs through a half stencil (plus the
 *     own cell with j > i), cross-species pairs from one side only (the cheaper one by a cost
 *     estimate). The search walks each stencil as z-rows: the cells of a row are consecutive
 *     in the x-major cell order, so a row's candidates are one contiguous range of the sorted
 *     grid (a row that crosses a periodic z boundary is split); the order of the candidates
 *     is the stencil's, cell by cell. With AVX-512 the candidates of a row are tested 8 at a
 *     time (the same operations as the scalar loop). Each entry packs j and the periodic
 *     image code; the pair's own cutoff r_i + r_j + skin is tested before listing.
 *     Frozen-frozen pairs are never listed. Count and fill passes run in parallel.
 *  5. History is looked up in the compacted table through the sort permutation (the pair may
 *     have been stored under the other particle: then the spring is negated). Each entry also
 *     records its owner i and species pair (li, lp) for the flat vector scan of forces.c.
 *  6. Wall candidates (particles within r + skin of a wall) get their own list and history
 *     (the tests in parallel, the list in particle order).
 *
 * Slabs: x is cut into nslab slabs at least one stencil reach wide, so a pair's particles lie
 * in the same or adjacent slabs; slabs with equal s mod 3 can then be processed concurrently
 * without write conflicts (src/dem/forces.c). nslab depends on geometry only, never on the
 * thread count, which makes forces bitwise independent of the number of threads.
 *
 * References: Allen & Tildesley, Computer Simulation of Liquids (cells, Verlet lists);
 * LAMMPS neighbor multi (in 't Veld et al., Comput. Phys. Commun. 179, 320 (2008)). */
#include "segflux/nbr.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#define SF_NBR_AVX512 1
#endif

/* Compacted contact history keyed by old particle index. */
typedef struct sf_htab {
  int32_t *off; /* nold + 1 */
  int32_t *key; /* old neighbour index, or wall index */
  double *h;    /* 3 per entry */
} sf_htab;

static void htab_free(sf_htab *t) {
  sf_free(t->off);
  sf_free(t->key);
  sf_free(t->h);
  memset(t, 0, sizeof *t);
}

static inline int htab_find(const sf_htab *t, int32_t oi, int32_t key, double *out) {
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

static inline int hist_nonzero(const double *h) { return h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0; }

/* Build the table from a list whose entries for particle i are given by owner(i) ranges:
 * pairs use off/jl, walls use wi (sorted) / ww. */
static sf_status htab_build(sf_htab *t, size_t nold, size_t nvalid, size_t nent, const int32_t *own_off,
                            const int32_t *own_i, const uint32_t *keys_u32, const uint8_t *keys_u8,
                            const double *hist, const uint8_t *tflag) {
  memset(t, 0, sizeof *t);
  t->off = sf_calloc(nold + 1, sizeof(int32_t));
  if (!t->off) return SF_ERROR(SF_ENOMEM, "out of memory (history table)");
  if (own_off) {
    /* pair list: rows exist for the nvalid particles of the last build; count and fill in
     * parallel (the contact flag, 1 byte, screens out the entries that have no spring) */
    int32_t *toff = t->off;
#pragma omp parallel for schedule(static) if (nvalid >= SF_PAR_MIN)
    for (size_t i = 0; i < nvalid; i++) {
      int32_t c = 0;
      for (int32_t k = own_off[i]; k < own_off[i + 1]; k++) c += tflag[k] && hist_nonzero(hist + 3 * k);
      toff[i + 1] = c;
    }
    for (size_t i = 0; i < nold; i++) toff[i + 1] += toff[i];
    const size_t nk = (size_t)toff[nold];
    t->key = sf_calloc(nk, sizeof(int32_t));
    t->h = sf_calloc(3 * nk, sizeof(double));
    if (!t->key || !t->h) {
      htab_free(t);
      return SF_ERROR(SF_ENOMEM, "out of memory (history table)");
    }
#pragma omp parallel for schedule(static) if (nvalid >= SF_PAR_MIN)
    for (size_t i = 0; i < nvalid; i++) {
      int32_t m = toff[i];
      for (int32_t k = own_off[i]; k < own_off[i + 1]; k++) {
        if (!(tflag[k] && hist_nonzero(hist + 3 * k))) continue;
        t->key[m] = (int32_t)(keys_u32[k] & SF_NBR_INDEX_MASK);
        memcpy(t->h + 3 * m, hist + 3 * k, 3 * sizeof(double));
        m++;
      }
    }
    return SF_OK;
  }
  /* wall list (short), sorted by particle */
  size_t nk = 0;
  for (size_t k = 0; k < nent; k++)
    if (hist_nonzero(hist + 3 * k)) nk++;
  t->key = sf_calloc(nk, sizeof(int32_t));
  t->h = sf_calloc(3 * nk, sizeof(double));
  if (!t->key || !t->h) {
    htab_free(t);
    return SF_ERROR(SF_ENOMEM, "out of memory (history table)");
  }
  size_t m = 0, k = 0;
  for (size_t i = 0; i < nold; i++) {
    t->off[i] = (int32_t)m;
    while (k < nent && (size_t)own_i[k] == i) {
      if (hist_nonzero(hist + 3 * k)) {
        t->key[m] = keys_u8[k];
        memcpy(t->h + 3 * m, hist + 3 * k, 3 * sizeof(double));
        m++;
      }
      k++;
    }
  }
  t->off[nold] = (int32_t)m;
  return SF_OK;
}

sf_status sf_nbr_create(sf_nbr **out, double skin) {
  sf_nbr *nb = calloc(1, sizeof *nb);
  if (!nb) return SF_ERROR(SF_ENOMEM, "out of memory");
  nb->skin = skin;
  nb->nslab = 1;
  *out = nb;
  return SF_OK;
}

void sf_nbr_destroy(sf_nbr **pnb) {
  if (!pnb || !*pnb) return;
  sf_nbr *nb = *pnb;
  sf_free(nb->cell_start);
  sf_free(nb->key);
  sf_free(nb->perm);
  sf_free(nb->scratch);
  for (int a = 0; a < SF_MAX_SPECIES; a++)
    for (int b = 0; b < SF_MAX_SPECIES; b++) {
      free(nb->st[a][b]);
      free(nb->row[a][b]);
    }
  sf_free(nb->off);
  sf_free(nb->jl);
  sf_free(nb->li);
  sf_free(nb->lp);
  sf_free(nb->hist);
  sf_free(nb->tflag);
  sf_free(nb->slab_start);
  sf_free(nb->wslab_start);
  sf_free(nb->slab_contacts);
  sf_free(nb->slab_wcontacts);
  sf_free(nb->slab_wallf);
  sf_free(nb->wi);
  sf_free(nb->ww);
  sf_free(nb->wh);
  sf_free(nb->sidx);
  if (nb->spos_owned) sf_free(nb->spos);
  for (size_t c = 0; c < nb->nchunkcap; c++) free(nb->chunks[c].j);
  free(nb->chunks);
  for (int a = 0; a < SF_MAX_SPECIES; a++) sf_free(nb->sg[a].start);
  free(nb);
  *pnb = NULL;
}

size_t sf_nbr_bytes(const sf_nbr *nb) {
  if (!nb) return 0;
  size_t b = nb->keycap * sizeof(int32_t) + nb->pcap * (4 + 4 + 8) + nb->offcap * 4 + nb->sidxcap * 4;
  for (int a = 0; a < SF_MAX_SPECIES; a++) b += nb->sg[a].startcap * 4;
  b += nb->entcap * (4 + 4 + 1 + 24 + 1) + nb->wcap * (4 + 1 + 24);
  for (size_t c = 0; c < nb->nchunkcap; c++) b += nb->chunks[c].cap * 4;
  b += (size_t)nb->slabcap * (8 + 16 + SF_MAX_WALLS * 24);
  return b;
}

static sf_status grow_raw(void **p, size_t *cap, size_t n, size_t size) {
  if (n <= *cap && *p) return SF_OK;
  size_t nc = n + n / 8 + 64;
  void *q = sf_calloc(nc, size);
  if (!q) return SF_ERROR(SF_ENOMEM, "out of memory (neighbour arrays, %zu elements)", nc);
  sf_free(*p);
  *p = q;
  *cap = nc;
  return SF_OK;
}

/* Apply the permutation perm (new -> old) to the first nnew elements of every array, in one
 * parallel region: each array is gathered into the scratch, then copied back (the static
 * schedule gives every thread the same range in both loops and for every array, so only the
 * gathers need a barrier after them). The force and torque accumulators are dead at a build
 * (zeroed by the drift before it, and by the set-up after the first one): they are zeroed,
 * not permuted. */
static void permute_particles(sf_particles *p, const int32_t *restrict perm, size_t nnew, void *scratch) {
  if (nnew == 0) return;
  double *restrict td = scratch;
  int64_t *restrict ti = scratch;
  uint8_t *restrict tb = scratch;
  double *arrs[] = {p->x,  p->y,  p->z,  p->vx, p->vy,   p->vz,  p->wx, p->wy,
                    p->wz, p->px, p->py, p->pz, p->r,    p->m,   p->invm, p->invI};
  double *zero[] = {p->fx, p->fy, p->fz, p->tx, p->ty, p->tz};
  const int na = (int)(sizeof arrs / sizeof arrs[0]);
#pragma omp parallel if (nnew >= SF_PAR_MIN)
  {
    for (int k = 0; k < na; k++) {
      double *restrict a = arrs[k];
#pragma omp for schedule(static)
      for (size_t i = 0; i < nnew; i++) td[i] = a[perm[i]];
#pragma omp for schedule(static) nowait
      for (size_t i = 0; i < nnew; i++) a[i] = td[i];
    }
#pragma omp for schedule(static)
    for (size_t i = 0; i < nnew; i++) ti[i] = p->id[perm[i]];
    /* (a barrier: the bytes below overlap other threads' ranges of ti) */
#pragma omp for schedule(static)
    for (size_t i = 0; i < nnew; i++) p->id[i] = ti[i];
    /* species and flags side by side in the scratch (8 bytes per particle) */
#pragma omp for schedule(static)
    for (size_t i = 0; i < nnew; i++) {
      tb[i] = p->species[perm[i]];
      tb[nnew + i] = p->flags[perm[i]];
    }
#pragma omp for schedule(static) nowait
    for (size_t i = 0; i < nnew; i++) {
      p->species[i] = tb[i];
      p->flags[i] = tb[nnew + i];
    }
    for (int k = 0; k < 6; k++) {
      double *restrict a = zero[k];
#pragma omp for schedule(static) nowait
      for (size_t i = 0; i < nnew; i++) a[i] = 0.0;
    }
  }
}

/* Entry owners and species pairs (li, lp) of the list entries of particles [ia, ib). */
static void fill_owners(sf_nbr *nb, const sf_particles *p, size_t ia, size_t ib) {
  for (size_t i = ia; i < ib; i++) {
    const int spi = SF_MAX_SPECIES * p->species[i];
    for (int32_t k = nb->off[i]; k < nb->off[i + 1]; k++) {
      nb->li[k] = (int32_t)i;
      nb->lp[k] = (uint8_t)(spi + p->species[nb->jl[k] & SF_NBR_INDEX_MASK]);
    }
  }
}

sf_status sf_nbr_fill_owners(sf_sim *sim) {
  sf_nbr *nb = sim->nbr;
  sf_free(nb->li);
  sf_free(nb->lp);
  const size_t cap = nb->entcap > 0 ? nb->entcap : 1;
  nb->li = sf_calloc(cap, sizeof(int32_t));
  nb->lp = sf_calloc(cap, 1);
  if (!nb->li || !nb->lp) return SF_ERROR(SF_ENOMEM, "out of memory (neighbour list, %zu entries)", cap);
  fill_owners(nb, &sim->p, 0, nb->nbuilt);
  return SF_OK;
}

static int cell_of(double x, double lo, double invh, int nc) {
  int c = (int)floor((x - lo) * invh);
  if (c < 0) c = 0;
  if (c >= nc) c = nc - 1;
  return c;
}

/* Stencil of cell offsets for a species pair: cells whose box distance from the home cell is
 * within cut. half: keep only offsets lexicographically after (0,0,0). */
static sf_status make_stencil(sf_nbr *nb, int a, int b, double cut, const double h[3], int half) {
  int R[3];
  for (int d = 0; d < 3; d++) R[d] = (int)ceil(cut / h[d]);
  free(nb->st[a][b]);
  size_t maxn = (size_t)(2 * R[0] + 1) * (2 * R[1] + 1) * (2 * R[2] + 1);
  int16_t *st = malloc(3 * maxn * sizeof(int16_t));
  if (!st) return SF_ERROR(SF_ENOMEM, "out of memory (stencil)");
  int n = 0;
  for (int ox = -R[0]; ox <= R[0]; ox++)
    for (int oy = -R[1]; oy <= R[1]; oy++)
      for (int oz = -R[2]; oz <= R[2]; oz++) {
        if (half && !(ox > 0 || (ox == 0 && (oy > 0 || (oy == 0 && oz > 0))))) continue;
        double gx = (abs(ox) > 0 ? abs(ox) - 1 : 0) * h[0];
        double gy = (abs(oy) > 0 ? abs(oy) - 1 : 0) * h[1];
        double gz = (abs(oz) > 0 ? abs(oz) - 1 : 0) * h[2];
        if (gx * gx + gy * gy + gz * gz > cut * cut) continue;
        st[3 * n] = (int16_t)ox;
        st[3 * n + 1] = (int16_t)oy;
        st[3 * n + 2] = (int16_t)oz;
        n++;
      }
  nb->st[a][b] = st;
  nb->nst[a][b] = n;
  nb->reach[a][b] = R[0];
  /* the same cells as z-rows (ox, oy, oz_lo, oz_hi): cells of a row are consecutive in the
   * x-major cell order, so a row's particles are one range of the sorted grid. A half
   * stencil's first row also takes the home cell (oz_lo = 0), which list_one lists first. */
  free(nb->row[a][b]);
  int16_t *row = malloc(4 * (size_t)(n + 1) * sizeof(int16_t));
  if (!row) return SF_ERROR(SF_ENOMEM, "out of memory (stencil)");
  int nr = 0;
  for (int q = 0; q < n; q++) {
    const int16_t ox = st[3 * q], oy = st[3 * q + 1], oz = st[3 * q + 2];
    if (nr > 0 && row[4 * (nr - 1)] == ox && row[4 * (nr - 1) + 1] == oy && row[4 * (nr - 1) + 3] == oz - 1) {
      row[4 * (nr - 1) + 3] = oz;
      continue;
    }
    row[4 * nr] = ox;
    row[4 * nr + 1] = oy;
    row[4 * nr + 2] = (half && nr == 0) ? 0 : oz; /* half: (0, 0, 1..) starts the stencil */
    row[4 * nr + 3] = oz;
    nr++;
  }
  nb->row[a][b] = row;
  nb->nrow[a][b] = nr;
  return SF_OK;
}

/* Geometry shared by the list passes. */
typedef struct sf_grid {
  int nc[3];
  double lo[3], h[3], invh[3], L[3];
  int per[3];
  int nspec;
} sf_grid;

/* List the neighbours of particle i into out (at most cap entries written); returns the
 * number of neighbours, so a caller whose buffer was too small can grow it and call again. Particle i (species a)
 * searches the grid of every species b with search[a][b] set: its own (half stencil plus its
 * own cell with j > i) and, for a cross-species pair, the grid with the larger cells. */
static int32_t list_one(const sf_sim *sim, const sf_nbr *nb, const sf_grid *g, size_t i,
                        uint32_t *restrict out, int32_t cap) {
  const sf_particles *p = &sim->p;
  const double skin = nb->skin;
  const int a = p->species[i];
  const double xi = p->x[i], yi = p->y[i], zi = p->z[i], ri = p->r[i];
  const int fixi = p->flags[i] & SF_PFLAG_FIXED; /* SF_PFLAG_FIXED is bit 0 */
  const int ns = g->nspec;
  const uint8_t *restrict pf = p->flags;
  int32_t cnt = 0;
  for (int b = 0; b < ns; b++) {
    if (!nb->search[a][b]) continue;
    const sf_sgrid *sg = &nb->sg[b];
    const int cx = cell_of(xi, g->lo[0], sg->invh[0], sg->nc[0]);
    const int cy = cell_of(yi, g->lo[1], sg->invh[1], sg->nc[1]);
    const int cz = cell_of(zi, g->lo[2], sg->invh[2], sg->nc[2]);
    const int16_t *rw = nb->row[a][b];
    const int nrw = nb->nrow[a][b];
    const int ncz = sg->nc[2];
    /* z-rows of the stencil in order (for the same species the first row starts with the
     * home cell, whose candidates count only with j > i); a row that crosses a periodic z
     * boundary is split, its lower part first, so candidates come in the stencil's order */
    for (int s = 0; s < nrw; s++) {
      int c[3] = {cx + rw[4 * s], cy + rw[4 * s + 1], 0}, w[3] = {0, 0, 0}, skip = 0;
      for (int d = 0; d < 2; d++) {
        if (c[d] < 0) {
          if (!g->per[d]) skip = 1;
          c[d] += sg->nc[d];
          w[d] = -1;
        } else if (c[d] >= sg->nc[d]) {
          if (!g->per[d]) skip = 1;
          c[d] -= sg->nc[d];
          w[d] = 1;
        }
      }
      if (skip) continue;
      const int za = cz + rw[4 * s + 2], zb = cz + rw[4 * s + 3];
      const size_t base = ((size_t)c[0] * sg->nc[1] + c[1]) * ncz;
      /* up to three pieces: below 0 (image -1), inside, above ncz - 1 (image +1) */
      int plo[3], phi[3], pw[3], np = 0;
      if (za < 0 && g->per[2]) {
        plo[np] = za + ncz;
        phi[np] = zb < 0 ? zb + ncz : ncz - 1;
        pw[np++] = -1;
      }
      {
        const int lo = za < 0 ? 0 : za, hi = zb >= ncz ? ncz - 1 : zb;
        if (lo <= hi) {
          plo[np] = lo;
          phi[np] = hi;
          pw[np++] = 0;
        }
      }
      if (zb >= ncz && g->per[2]) {
        plo[np] = za >= ncz ? za - ncz : 0;
        phi[np] = zb - ncz;
        pw[np++] = 1;
      }
      for (int piece = 0; piece < np; piece++) {
        const int32_t k0 = sg->start[base + plo[piece]], k1 = sg->start[base + phi[piece] + 1];
        if (k0 == k1) continue;
        w[2] = pw[piece];
        /* the home cell: the first cell of the first row of a same-species search */
        const int32_t own_end =
            (b == a && s == 0 && pw[piece] == 0 && plo[piece] == cz) ? sg->start[base + cz + 1] : k0;
        const double sx = w[0] * g->L[0], sy = w[1] * g->L[1], sz = w[2] * g->L[2];
        const double xs = xi - sx, ys = yi - sy, zs = zi - sz, rs = ri + skin + nb->fmargin;
        const uint32_t code = (uint32_t)((w[0] + 1) * 9 + (w[1] + 1) * 3 + (w[2] + 1));
        const float *restrict ps = sg->pos + 4 * (size_t)k0;
        /* candidates stream through the cells' packed float copies (x, y, z, r), and the
         * cutoff carries a margin for their rounding, so no pair within r_i + r_j + skin is
         * missed (a few more just outside it may be listed, which is harmless) */
        const int32_t lo_j = (int32_t)i + 1; /* home cell: j > i only */
        const uint32_t tag = code << SF_NBR_CODE_SHIFT;
        if (cnt + (k1 - k0) <= cap) {
#ifdef SF_NBR_AVX512
          if (!fixi) {
            /* 8 candidates at a time: the packed floats transposed to x, y, z, r, widened,
             * and the same operations in the same order as the scalar loop (same bits); the
             * neighbours are compressed into out in candidate order */
            const __m512d xs8 = _mm512_set1_pd(xs), ys8 = _mm512_set1_pd(ys), zs8 = _mm512_set1_pd(zs);
            const __m512d rs8 = _mm512_set1_pd(rs);
            const __m512i tx = _mm512_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28, 0, 0, 0, 0, 0, 0, 0, 0);
            const __m512i ty = _mm512_add_epi32(tx, _mm512_set1_epi32(1));
            const __m512i tz = _mm512_add_epi32(tx, _mm512_set1_epi32(2));
            const __m512i tr = _mm512_add_epi32(tx, _mm512_set1_epi32(3));
            const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            const __m256i own8 = _mm256_set1_epi32(own_end), lo8 = _mm256_set1_epi32(lo_j);
            const __m256i tag8 = _mm256_set1_epi32((int)tag);
            for (int32_t q = k0; q < k1; q += 8) {
              const int nleft = k1 - q;
              const __mmask8 m = nleft >= 8 ? (__mmask8)0xff : (__mmask8)((1u << nleft) - 1u);
              const __mmask16 ma = nleft >= 4 ? (__mmask16)0xffff : (__mmask16)((1u << (4 * nleft)) - 1u);
              const __mmask16 mb = nleft >= 8 ? (__mmask16)0xffff
                                   : nleft > 4 ? (__mmask16)((1u << (4 * (nleft - 4))) - 1u)
                                               : (__mmask16)0;
              const float *pq = sg->pos + 4 * (size_t)q;
              const __m512 A = _mm512_maskz_loadu_ps(ma, pq), B = _mm512_maskz_loadu_ps(mb, pq + 16);
              const __m512d px = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(A, tx, B)));
              const __m512d py = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(A, ty, B)));
              const __m512d pz = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(A, tz, B)));
              const __m512d pr = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(A, tr, B)));
              const __m512d dx = _mm512_sub_pd(xs8, px), dy = _mm512_sub_pd(ys8, py), dz = _mm512_sub_pd(zs8, pz);
              const __m512d cut = _mm512_add_pd(rs8, pr);
              const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
              const __m256i jv = _mm256_maskz_loadu_epi32(m, sg->idx + q);
              const __mmask8 notown = _mm256_cmp_epi32_mask(_mm256_add_epi32(_mm256_set1_epi32(q), iota), own8, _MM_CMPINT_NLT);
              const __mmask8 above = _mm256_cmp_epi32_mask(jv, lo8, _MM_CMPINT_NLT);
              const __mmask8 ok = (__mmask8)(_mm512_mask_cmp_pd_mask(m, d2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ) & (notown | above));
              _mm256_mask_compressstoreu_epi32(out + cnt, ok, _mm256_or_si256(jv, tag8));
              cnt += __builtin_popcount(ok);
            }
            continue;
          }
#endif
          /* branch-free: whether a candidate is a neighbour is unpredictable; write it
           * always and advance the count only when it is */
          for (int32_t q = k0; q < k1; q++, ps += 4) {
            const double dx = xs - ps[0], dy = ys - ps[1], dz = zs - ps[2];
            const double cut = rs + ps[3];
            const int32_t j = sg->idx[q];
            const int ok = (dx * dx + dy * dy + dz * dz < cut * cut) & ((q >= own_end) | (j >= lo_j)) & !(fixi & pf[j]);
            out[cnt] = (uint32_t)j | tag;
            cnt += ok;
          }
          continue;
        }
        for (int32_t q = k0; q < k1; q++, ps += 4) {
          const double dx = xs - ps[0], dy = ys - ps[1], dz = zs - ps[2];
          const double cut = rs + ps[3];
          if (dx * dx + dy * dy + dz * dz >= cut * cut) continue;
          const int32_t j = sg->idx[q];
          if ((q < own_end && j < lo_j) || (fixi & pf[j])) continue;
          if (cnt < cap) out[cnt] = (uint32_t)j | tag;
          cnt++;
        }
      }
    }
  }
  return cnt;
}

static int wall_candidate(const sf_sim *sim, const sf_particles *p, size_t i, int w) {
  const sf_wall *wl = &sim->walls[w];
  const double sx = p->x[i] - wl->p[0], sy = p->y[i] - wl->p[1], sz = p->z[i] - wl->p[2];
  const double d = sx * wl->n[0] + sy * wl->n[1] + sz * wl->n[2];
  const double ri = p->r[i], skin = sim->nbr->skin;
  if (d >= ri + skin || d <= -ri) return 0;
  if (wl->bounded) {
    const double su = sx * wl->u[0] + sy * wl->u[1] + sz * wl->u[2];
    const double sv = sx * wl->v[0] + sy * wl->v[1] + sz * wl->v[2];
    if (fabs(su) > wl->hu + skin || fabs(sv) > wl->hv + skin) return 0;
  }
  return 1;
}

sf_status sf_nbr_build(sf_sim *sim) {
  sf_nbr *nb = sim->nbr;
  sf_particles *p = &sim->p;
  const size_t nold = p->n;
  const int ns = sim->nspecies;
  sf_status st = SF_OK;
  if (nold > SF_NBR_MAX_PARTICLES)
    return SF_ERROR(SF_EINVAL, "too many particles (%zu, at most %zu)", nold, SF_NBR_MAX_PARTICLES);

  /* 1. compact the old history; particles added since the last build have no rows */
  sf_htab ht = {0}, wt = {0};
  int have_ht = 0;
  const size_t nb_old = nb->nbuilt < nold ? nb->nbuilt : nold;
  if (nb->nent > 0 || nb->nw > 0) {
    st = htab_build(&ht, nold, nb_old, nb->nent, nb->off, NULL, nb->jl, NULL, nb->hist, nb->tflag);
    if (st == SF_OK) st = htab_build(&wt, nold, nb_old, nb->nw, NULL, nb->wi, NULL, nb->ww, nb->wh, NULL);
    if (st != SF_OK) goto done;
    have_ht = 1;
  }

  /* 2. wrap periodic axes, find particles outside the box */
  double L[3];
  for (int d = 0; d < 3; d++) L[d] = sim->hi[d] - sim->lo[d];
  double *pos[3] = {p->x, p->y, p->z};
  for (int d = 0; d < 3; d++) {
    double *q = pos[d];
    const double lo = sim->lo[d], hi = sim->hi[d], Ld = L[d];
    if (sim->periodic[d]) {
#pragma omp parallel for schedule(static) if (nold >= SF_PAR_MIN)
      for (size_t i = 0; i < nold; i++) {
        double v = q[i];
        if (v < lo || v >= hi) {
          v -= Ld * floor((v - lo) / Ld);
          if (v >= hi) v = lo;
          q[i] = v;
        }
      }
    }
  }

  /* 3. grid from the largest radius of each species present */
  size_t spcount[SF_MAX_SPECIES] = {0};
  for (int a = 0; a < SF_MAX_SPECIES; a++) nb->rmax[a] = 0.0;
  for (size_t i = 0; i < nold; i++) {
    if (p->r[i] > nb->rmax[p->species[i]]) nb->rmax[p->species[i]] = p->r[i];
    spcount[p->species[i]]++;
  }
  /* The grids span the box on periodic axes and only the particles' extent on the others
   * (a tall heap box is mostly empty): fewer, fuller cells. */
  double Lg[3], glo[3];
  for (int d = 0; d < 3; d++) {
    glo[d] = sim->lo[d];
    Lg[d] = L[d];
    if (sim->periodic[d] || nold == 0) continue;
    double mn = INFINITY, mx = -INFINITY;
    const double *q = pos[d];
    for (size_t i = 0; i < nold; i++) {
      mn = fmin(mn, q[i]);
      mx = fmax(mx, q[i]);
    }
    mn = fmax(mn, sim->lo[d]);
    mx = fmin(mx, sim->hi[d]);
    if (!(mx > mn)) mx = mn + 1e-9;
    glo[d] = mn;
    Lg[d] = mx - mn;
  }
  /* rounding of the packed float positions and radii: 4 ulp of the largest coordinate */
  {
    double amax = 0.0;
    for (int d = 0; d < 3; d++) amax = fmax(amax, fmax(fabs(sim->lo[d]), fabs(sim->hi[d])));
    nb->fmargin = 8.0 * FLT_EPSILON * (amax + 4.0 * (nb->rmax[0] + nb->rmax[ns > 1 ? 1 : 0]));
  }
  double hmin = INFINITY;
  for (int a = 0; a < ns; a++)
    if (nb->rmax[a] > 0.0) hmin = fmin(hmin, 2.0 * nb->rmax[a] + nb->skin);
  if (!isfinite(hmin)) hmin = fmax(Lg[0], fmax(Lg[1], Lg[2]));
  sf_grid g;
  memset(&g, 0, sizeof g);
  g.nspec = ns;
  for (;;) {
    size_t ncell = 1;
    for (int d = 0; d < 3; d++) {
      int nc = (int)floor(Lg[d] / hmin);
      if (nc < 1) nc = 1;
      if (nc > 1 << 20) nc = 1 << 20;
      g.nc[d] = nc;
      ncell *= (size_t)nc;
    }
    if (ncell <= 8 * nold + 4096 && ncell * (size_t)ns < (1u << 30)) break;
    hmin *= 1.25;
  }
  for (int d = 0; d < 3; d++) {
    g.lo[d] = glo[d];
    g.L[d] = L[d]; /* the box length, for periodic images */
    g.h[d] = fmax(Lg[d] / g.nc[d], hmin); /* a single cell may overhang a thin extent */
    g.invh[d] = 1.0 / g.h[d];
    g.per[d] = sim->periodic[d];
    nb->nc[d] = g.nc[d];
    nb->glo[d] = g.lo[d];
  }
  nb->h = g.h[0];
  nb->inv_h = g.invh[0];
  nb->nspec = ns;
  const size_t ncell = (size_t)g.nc[0] * g.nc[1] * g.nc[2];
  const size_t nkeys = ncell;
  nb->nkeys = nkeys;

  /* per-species grids: cell edge 2 r_max + skin of that species */
  for (int b = 0; b < ns; b++) {
    sf_sgrid *sg = &nb->sg[b];
    double hb = nb->rmax[b] > 0.0 ? 2.0 * nb->rmax[b] + nb->skin : fmax(Lg[0], fmax(Lg[1], Lg[2]));
    for (;;) {
      size_t nc = 1;
      for (int d = 0; d < 3; d++) {
        int m = (int)floor(Lg[d] / hb);
        if (m < 1) m = 1;
        if (m > 1 << 20) m = 1 << 20;
        sg->nc[d] = m;
        nc *= (size_t)m;
      }
      if (nc <= 8 * nold + 4096) break;
      hb *= 1.25;
    }
    for (int d = 0; d < 3; d++) {
      sg->h[d] = fmax(Lg[d] / sg->nc[d], hb);
      sg->invh[d] = 1.0 / sg->h[d];
    }
  }
  /* who searches whom, stencils and their reach */
  int reachx = 1;
  double cutmax = 0.0;
  for (int a = 0; a < ns; a++)
    for (int b = 0; b < ns; b++) {
      nb->search[a][b] = 0;
      nb->nst[a][b] = 0;
    }
  for (int a = 0; a < ns; a++)
    for (int b = a; b < ns; b++) {
      if (nb->rmax[a] <= 0.0 || nb->rmax[b] <= 0.0) continue;
      const double cut = nb->rmax[a] + nb->rmax[b] + nb->skin;
      cutmax = fmax(cutmax, cut);
      int sa = a, sb = b; /* searcher species, grid species */
      if (a == b) {
        if ((st = make_stencil(nb, a, a, cut, nb->sg[a].h, 1)) != SF_OK) goto done;
      } else {
        /* a cross-species pair is listed from one side only: the cheaper one, estimated as
         * searchers x stencil cells x (1 + particles per cell of the other grid) -- a rare
         * large species searching a fine grid beats every small particle visiting coarse cells */
        if ((st = make_stencil(nb, a, b, cut, nb->sg[b].h, 0)) != SF_OK) goto done;
        if ((st = make_stencil(nb, b, a, cut, nb->sg[a].h, 0)) != SF_OK) goto done;
        const double ca = (double)nb->sg[a].nc[0] * nb->sg[a].nc[1] * nb->sg[a].nc[2];
        const double cb = (double)nb->sg[b].nc[0] * nb->sg[b].nc[1] * nb->sg[b].nc[2];
        const double cost_ab = (double)spcount[a] * nb->nst[a][b] * (1.0 + (double)spcount[b] / cb);
        const double cost_ba = (double)spcount[b] * nb->nst[b][a] * (1.0 + (double)spcount[a] / ca);
        if (cost_ba < cost_ab) {
          sa = b;
          sb = a;
        }
        nb->nst[sb][sa] = 0;
      }
      nb->search[sa][sb] = 1;
      for (int d = 0; d < 3; d++) {
        const int R = (int)ceil(cut / nb->sg[sb].h[d]);
        if (g.per[d] && nb->sg[sb].nc[d] < 2 * R + 1) {
          st = SF_ERROR(SF_EINVAL,
                        "periodic box too short along %c: %.6g m, need at least %.6g m for particles of "
                        "radius %.6g and %.6g m with skin %.6g m",
                        "xyz"[d], L[d], (2 * R + 1) * nb->sg[sb].h[d], nb->rmax[a], nb->rmax[b], nb->skin);
          goto done;
        }
      }
    }
  /* slab width in sort-grid cells: at least the largest pair cutoff */
  reachx = (int)ceil(cutmax / g.h[0]);
  if (reachx < 1) reachx = 1;

  /* sort keys: cells in x-major order; lost particles get key nkeys */
  {
    const size_t oldcap = nb->pcap;
    if ((st = grow_raw((void **)&nb->key, &nb->pcap, nold, sizeof(uint32_t))) != SF_OK) goto done;
    if (nb->pcap != oldcap || !nb->perm) {
      sf_free(nb->perm);
      nb->perm = sf_calloc(nb->pcap, sizeof(int32_t));
      if (!nb->perm) {
        nb->pcap = 0;
        st = SF_ERROR(SF_ENOMEM, "out of memory (sort arrays)");
        goto done;
      }
    }
  }
  if ((st = grow_raw((void **)&nb->cell_start, &nb->keycap, nkeys + 1, sizeof(int32_t))) != SF_OK)
    goto done;
  {
    int32_t *cs = nb->cell_start;
    memset(cs, 0, (nkeys + 1) * sizeof(int32_t));
    size_t nlost = 0;
    /* keys in parallel, then the histogram (and the count of lost particles) in order */
    uint32_t *restrict key = nb->key;
#pragma omp parallel for schedule(static) if (nold >= SF_PAR_MIN)
    for (size_t i = 0; i < nold; i++) {
      int out = 0;
      for (int d = 0; d < 3; d++) {
        const double v = pos[d][i];
        if (!g.per[d] && (v < sim->lo[d] || v > sim->hi[d] || !isfinite(v))) out = 1;
      }
      uint32_t k;
      if (out) {
        k = (uint32_t)nkeys;
      } else {
        const int cx = cell_of(p->x[i], g.lo[0], g.invh[0], g.nc[0]);
        const int cy = cell_of(p->y[i], g.lo[1], g.invh[1], g.nc[1]);
        const int cz = cell_of(p->z[i], g.lo[2], g.invh[2], g.nc[2]);
        k = (uint32_t)(((size_t)cx * g.nc[1] + cy) * g.nc[2] + cz);
      }
      key[i] = k;
    }
    for (size_t i = 0; i < nold; i++) {
      const uint32_t k = key[i];
      if (k == nkeys) {
        nlost++;
        sim->nlost++;
        sim->nlost_species[p->species[i]]++;
      } else {
        cs[k + 1]++;
      }
    }
    for (size_t k = 0; k < nkeys; k++) cs[k + 1] += cs[k];
    /* stable scatter; cs[k] then holds the end of bucket k, shifted back afterwards */
    for (size_t i = 0; i < nold; i++) {
      const uint32_t k = nb->key[i];
      if (k == nkeys) continue;
      nb->perm[cs[k]++] = (int32_t)i;
    }
    for (size_t k = nkeys; k > 0; k--) cs[k] = cs[k - 1];
    cs[0] = 0;
    const size_t nnew = nold - nlost;
    if (nlost > 0)
      sf_log(SF_LOG_WARN, "step %lld: %zu particle(s) left the box and were removed (%lld in all)",
             (long long)sim->step, nlost, (long long)sim->nlost);
    /* the permutation scratch lives only for this (keeps the build's peak memory down) */
    nb->scratch = sf_calloc(nnew > 0 ? nnew : 1, 8);
    if (!nb->scratch) {
      st = SF_ERROR(SF_ENOMEM, "out of memory (sort scratch)");
      goto done;
    }
    permute_particles(p, nb->perm, nnew, nb->scratch);
    sf_free(nb->scratch);
    nb->scratch = NULL;
    p->n = nnew;
  }
  const size_t n = p->n;

  /* per-species cell lists (indices sorted by cell of the species' own grid) */
  for (int b = 0; b < ns; b++) {
    sf_sgrid *sg = &nb->sg[b];
    const size_t nc = (size_t)sg->nc[0] * sg->nc[1] * sg->nc[2];
    if ((st = grow_raw((void **)&sg->start, &sg->startcap, nc + 1, sizeof(int32_t))) != SF_OK) goto done;
    memset(sg->start, 0, (nc + 1) * sizeof(int32_t));
  }
  {
    const size_t oldcap = nb->sidxcap;
    if ((st = grow_raw((void **)&nb->sidx, &nb->sidxcap, n + 1, sizeof(int32_t))) != SF_OK) goto done;
    (void)oldcap;
    /* The packed positions are needed only while the lists are built. The old springs were
     * copied into the compact table, so the old spring array is dead until the new springs
     * are written after the listing: the packed positions borrow it when it is large enough. */
    if (nb->hist && 3 * nb->entcap * sizeof(double) >= 4 * (n + 1) * sizeof(float)) {
      nb->spos = (float *)nb->hist;
      nb->spos_owned = 0;
    } else {
      nb->spos = sf_calloc(4 * (n + 1), sizeof(float));
      nb->spos_owned = 1;
      if (!nb->spos) {
        st = SF_ERROR(SF_ENOMEM, "out of memory (cell lists)");
        goto done;
      }
    }
  }
  {
    uint32_t *ck = nb->key; /* reuse: cell of particle i in its own species grid */
    size_t count[SF_MAX_SPECIES] = {0};
#pragma omp parallel for schedule(static) if (n >= SF_PAR_MIN)
    for (size_t i = 0; i < n; i++) {
      const sf_sgrid *sg = &nb->sg[p->species[i]];
      const int cx = cell_of(p->x[i], g.lo[0], sg->invh[0], sg->nc[0]);
      const int cy = cell_of(p->y[i], g.lo[1], sg->invh[1], sg->nc[1]);
      const int cz = cell_of(p->z[i], g.lo[2], sg->invh[2], sg->nc[2]);
      ck[i] = (uint32_t)(((size_t)cx * sg->nc[1] + cy) * sg->nc[2] + cz);
    }
    for (size_t i = 0; i < n; i++) {
      const int b = p->species[i];
      nb->sg[b].start[ck[i] + 1]++;
      count[b]++;
    }
    size_t base = 0;
    for (int b = 0; b < ns; b++) {
      sf_sgrid *sg = &nb->sg[b];
      const size_t nc = (size_t)sg->nc[0] * sg->nc[1] * sg->nc[2];
      for (size_t k = 0; k < nc; k++) sg->start[k + 1] += sg->start[k];
      sg->idx = nb->sidx + base;
      sg->pos = nb->spos + 4 * base;
      base += count[b];
    }
    for (size_t i = 0; i < n; i++) {
      sf_sgrid *sg = &nb->sg[p->species[i]];
      const int32_t q = sg->start[ck[i]]++;
      sg->idx[q] = (int32_t)i;
      float *ps = sg->pos + 4 * (size_t)q;
      ps[0] = (float)p->x[i];
      ps[1] = (float)p->y[i];
      ps[2] = (float)p->z[i];
      ps[3] = (float)p->r[i];
    }
    for (int b = 0; b < ns; b++) {
      sf_sgrid *sg = &nb->sg[b];
      const size_t nc = (size_t)sg->nc[0] * sg->nc[1] * sg->nc[2];
      for (size_t k = nc; k > 0; k--) sg->start[k] = sg->start[k - 1];
      sg->start[0] = 0;
    }
  }

  /* slabs along x, each at least one stencil reach wide */
  {
    int nslab = g.nc[0] / reachx;
    if (nslab < 1) nslab = 1;
    if (g.per[0]) nslab = nslab >= 3 ? nslab - nslab % 3 : 1;
    if (nslab + 1 > nb->slabcap) {
      sf_free(nb->slab_start);
      sf_free(nb->wslab_start);
      sf_free(nb->slab_contacts);
      sf_free(nb->slab_wcontacts);
      sf_free(nb->slab_wallf);
      nb->slabcap = nslab + 1;
      nb->slab_start = sf_calloc(nb->slabcap, sizeof(int32_t));
      nb->wslab_start = sf_calloc(nb->slabcap, sizeof(int32_t));
      nb->slab_contacts = sf_calloc(nb->slabcap, sizeof(int64_t));
      nb->slab_wcontacts = sf_calloc(nb->slabcap, sizeof(int64_t));
      nb->slab_wallf = sf_calloc((size_t)nb->slabcap * SF_MAX_WALLS * 3, sizeof(double));
      if (!nb->slab_start || !nb->wslab_start || !nb->slab_contacts || !nb->slab_wcontacts ||
          !nb->slab_wallf) {
        nb->slabcap = 0;
        st = SF_ERROR(SF_ENOMEM, "out of memory (slabs)");
        goto done;
      }
    }
    nb->nslab = nslab;
    const size_t cells_per_x = (size_t)g.nc[1] * g.nc[2];
    for (int s = 0; s < nslab; s++) {
      /* first cell column of slab s: smallest ix with ix * nslab / ncx == s */
      const long ix = ((long)s * g.nc[0] + nslab - 1) / nslab;
      nb->slab_start[s] = nb->cell_start[(size_t)ix * cells_per_x];
    }
    nb->slab_start[nslab] = (int32_t)n;
  }

  /* 4-5. half list in one pass: fixed chunks of particles (independent of the thread count)
   * list into their own buffers, then a prefix sum places them and the springs are looked up
   * in the compacted table through the sort permutation. */
  if ((st = grow_raw((void **)&nb->off, &nb->offcap, n + 1, sizeof(int32_t))) != SF_OK) goto done;
  {
    int32_t *off = nb->off;
    off[0] = 0;
    const size_t nchunk = (n + SF_NBR_CHUNK - 1) / SF_NBR_CHUNK;
    if (nchunk > nb->nchunkcap) {
      sf_nbr_chunk *c = realloc(nb->chunks, nchunk * sizeof *c);
      if (!c) {
        st = SF_ERROR(SF_ENOMEM, "out of memory (list chunks)");
        goto done;
      }
      memset(c + nb->nchunkcap, 0, (nchunk - nb->nchunkcap) * sizeof *c);
      nb->chunks = c;
      nb->nchunkcap = nchunk;
    }
    int failed = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(| : failed) if (n >= SF_PAR_MIN)
    for (size_t ch = 0; ch < nchunk; ch++) {
      sf_nbr_chunk *c = &nb->chunks[ch];
      const size_t ia = ch * SF_NBR_CHUNK, ib = ia + SF_NBR_CHUNK < n ? ia + SF_NBR_CHUNK : n;
      size_t used = 0;
      for (size_t i = ia; i < ib && !failed; i++) {
        for (;;) {
          const int32_t room = (int32_t)(c->cap - used);
          const int32_t m = list_one(sim, nb, &g, i, c->j + used, room);
          if (m <= room) {
            off[i + 1] = m;
            used += (size_t)m;
            break;
          }
          size_t nc = (c->cap + (size_t)m) * 5 / 4 + 1024;
          uint32_t *q = realloc(c->j, nc * sizeof(uint32_t));
          if (!q) {
            failed = 1;
            break;
          }
          c->j = q;
          c->cap = nc;
        }
      }
      c->n = used;
    }
    if (failed) {
      st = SF_ERROR(SF_ENOMEM, "out of memory (neighbour list chunks)");
      goto done;
    }
    /* the packed positions are dead from here (they may alias the spring array) */
    if (nb->spos_owned) sf_free(nb->spos);
    nb->spos = NULL;
    nb->spos_owned = 0;
    for (int b = 0; b < ns; b++) nb->sg[b].pos = NULL;
    for (size_t i = 0; i < n; i++) off[i + 1] += off[i];
    const size_t nent = (size_t)off[n];
    if (nent > nb->entcap) {
      size_t cap = nent + nent / 32 + 256;
      sf_free(nb->jl);
      sf_free(nb->li);
      sf_free(nb->lp);
      sf_free(nb->hist);
      sf_free(nb->tflag);
      nb->jl = sf_calloc(cap, sizeof(uint32_t));
      nb->li = sf_calloc(cap, sizeof(int32_t));
      nb->lp = sf_calloc(cap, 1);
      nb->hist = sf_calloc(3 * cap, sizeof(double));
      nb->tflag = sf_calloc(cap, 1);
      if (!nb->jl || !nb->li || !nb->lp || !nb->hist || !nb->tflag) {
        nb->entcap = 0;
        nb->nent = 0;
        st = SF_ERROR(SF_ENOMEM, "out of memory (neighbour list, %zu entries)", cap);
        goto done;
      }
      nb->entcap = cap;
    }
    nb->nent = nent;
#pragma omp parallel for schedule(dynamic, 1) if (n >= SF_PAR_MIN)
    for (size_t ch = 0; ch < nchunk; ch++) {
      const sf_nbr_chunk *c = &nb->chunks[ch];
      const size_t ia = ch * SF_NBR_CHUNK;
      const size_t k0 = (size_t)off[ia];
      if (c->n == 0) continue; /* nothing listed (nb->jl may still be NULL: memcpy(NULL, ..., 0) is UB) */
      memcpy(nb->jl + k0, c->j, c->n * sizeof(uint32_t));
      double *restrict hh = nb->hist + 3 * k0;
      memset(hh, 0, 3 * c->n * sizeof(double));
      memset(nb->tflag + k0, 0, c->n);
      const size_t ib = ia + SF_NBR_CHUNK < n ? ia + SF_NBR_CHUNK : n;
      fill_owners(nb, p, ia, ib);
      if (!have_ht) continue;
      for (size_t i = ia; i < ib; i++) {
        const int32_t oi = nb->perm[i];
        if (ht.off[oi] == ht.off[oi + 1]) {
          /* i had no springs; a pair can still have been stored under j */
          for (int32_t k = off[i]; k < off[i + 1]; k++) {
            const int32_t oj = nb->perm[nb->jl[k] & SF_NBR_INDEX_MASK];
            double *h = nb->hist + 3 * (size_t)k;
            if (ht.off[oj] != ht.off[oj + 1] && htab_find(&ht, oj, oi, h)) {
              h[0] = -h[0];
              h[1] = -h[1];
              h[2] = -h[2];
              nb->tflag[k] = 1;
            }
          }
          continue;
        }
        for (int32_t k = off[i]; k < off[i + 1]; k++) {
          const int32_t oj = nb->perm[nb->jl[k] & SF_NBR_INDEX_MASK];
          double *h = nb->hist + 3 * (size_t)k;
          if (!htab_find(&ht, oi, oj, h) && htab_find(&ht, oj, oi, h)) {
            h[0] = -h[0];
            h[1] = -h[1];
            h[2] = -h[2];
          }
        }
      }
      /* a spring implies a contact at the last evaluation (see tflag in nbr.h) */
      for (size_t k = k0; k < k0 + c->n; k++) nb->tflag[k] = (uint8_t)hist_nonzero(nb->hist + 3 * k);
    }
  }
  for (int d = 0; d < 27; d++) {
    const int w[3] = {d / 9 - 1, (d / 3) % 3 - 1, d % 3 - 1};
    for (int e = 0; e < 3; e++) nb->shift[d][e] = w[e] * L[e];
  }

  /* 6. wall candidates: a bit per wall and particle in parallel (the sort keys are dead
   * now), then the list in particle order */
  {
    size_t nw = 0;
    uint32_t *restrict wbits = nb->key;
#pragma omp parallel for schedule(static) reduction(+ : nw) if (n >= SF_PAR_MIN)
    for (size_t i = 0; i < n; i++) {
      uint32_t bits = 0;
      if (!(p->flags[i] & SF_PFLAG_FIXED))
        for (int w = 0; w < sim->nwalls; w++) bits |= (uint32_t)wall_candidate(sim, p, i, w) << w;
      wbits[i] = bits;
      nw += (size_t)__builtin_popcount(bits);
    }
    if (nw > nb->wcap || !nb->wi) {
      size_t cap = nw + nw / 4 + 64;
      sf_free(nb->wi);
      sf_free(nb->ww);
      sf_free(nb->wh);
      nb->wi = sf_calloc(cap, sizeof(int32_t));
      nb->ww = sf_calloc(cap, 1);
      nb->wh = sf_calloc(3 * cap, sizeof(double));
      if (!nb->wi || !nb->ww || !nb->wh) {
        nb->wcap = 0;
        nb->nw = 0;
        st = SF_ERROR(SF_ENOMEM, "out of memory (wall list)");
        goto done;
      }
      nb->wcap = cap;
    }
    size_t k = 0;
    int s = 0;
    for (size_t i = 0; i < n; i++) {
      while (s < nb->nslab && (size_t)nb->slab_start[s] <= i) nb->wslab_start[s++] = (int32_t)k;
      if (!wbits[i]) continue;
      for (int w = 0; w < sim->nwalls; w++) {
        if (!(wbits[i] >> w & 1u)) continue;
        nb->wi[k] = (int32_t)i;
        nb->ww[k] = (uint8_t)w;
        double *h = nb->wh + 3 * k;
        h[0] = h[1] = h[2] = 0.0;
        if (have_ht) htab_find(&wt, nb->perm[i], w, h);
        k++;
      }
    }
    while (s <= nb->nslab) nb->wslab_start[s++] = (int32_t)k;
    nb->nw = k;
  }

  /* reference positions for the displacement criterion */
#pragma omp parallel for schedule(static) if (n >= SF_PAR_MIN)
  for (size_t i = 0; i < n; i++) {
    p->x0[i] = (float)p->x[i];
    p->y0[i] = (float)p->y[i];
    p->z0[i] = (float)p->z[i];
  }
  nb->max_disp2 = 0.0;
  nb->nbuilt = n;
  sim->nrebuild++;
done:
  htab_free(&ht);
  htab_free(&wt);
  return st;
}

/* Minimum-image difference along an axis. */
static inline double min_image(double d, int per, double L) { return per ? d - L * nearbyint(d / L) : d; }

int sf_nbr_is_free(const sf_sim *sim, const double x[3], double r, double clearance) {
  const sf_particles *p = &sim->p;
  const sf_nbr *nb = sim->nbr;
  double L[3];
  for (int d = 0; d < 3; d++) L[d] = sim->hi[d] - sim->lo[d];
  for (int w = 0; w < sim->nwalls; w++) {
    const sf_wall *wl = &sim->walls[w];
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
  /* particles added since the last build are not in the grids */
  for (size_t j = nb ? nb->nbuilt : 0; j < p->n; j++) {
    const double dx = min_image(x[0] - p->x[j], sim->periodic[0], L[0]);
    const double dy = min_image(x[1] - p->y[j], sim->periodic[1], L[1]);
    const double dz = min_image(x[2] - p->z[j], sim->periodic[2], L[2]);
    const double c = r + p->r[j] + clearance;
    if (dx * dx + dy * dy + dz * dz < c * c) return 0;
  }
  if (!nb || nb->nbuilt == 0) {
    if (!nb)
      for (size_t j = 0; j < p->n; j++) {
        const double dx = x[0] - p->x[j], dy = x[1] - p->y[j], dz = x[2] - p->z[j];
        const double c = r + p->r[j] + clearance;
        if (dx * dx + dy * dy + dz * dz < c * c) return 0;
      }
    return 1;
  }
  for (int b = 0; b < nb->nspec; b++) {
    if (nb->rmax[b] <= 0.0) continue;
    const sf_sgrid *sg = &nb->sg[b];
    /* grid cells were assigned at the last build; particles have moved up to skin/2 since */
    const double reach = r + nb->rmax[b] + clearance + nb->skin;
    int c0[3], c1[3];
    for (int d = 0; d < 3; d++) {
      c0[d] = (int)floor((x[d] - reach - nb->glo[d]) * sg->invh[d]);
      c1[d] = (int)floor((x[d] + reach - nb->glo[d]) * sg->invh[d]);
      if (sim->periodic[d]) {
        if (c1[d] - c0[d] + 1 >= sg->nc[d]) {
          c0[d] = 0;
          c1[d] = sg->nc[d] - 1;
        }
      } else {
        if (c0[d] < 0) c0[d] = 0;
        if (c1[d] >= sg->nc[d]) c1[d] = sg->nc[d] - 1;
      }
    }
    for (int cx = c0[0]; cx <= c1[0]; cx++)
      for (int cy = c0[1]; cy <= c1[1]; cy++)
        for (int cz = c0[2]; cz <= c1[2]; cz++) {
          const int ux = ((cx % sg->nc[0]) + sg->nc[0]) % sg->nc[0];
          const int uy = ((cy % sg->nc[1]) + sg->nc[1]) % sg->nc[1];
          const int uz = ((cz % sg->nc[2]) + sg->nc[2]) % sg->nc[2];
          const size_t key = ((size_t)ux * sg->nc[1] + uy) * sg->nc[2] + uz;
          for (int32_t q = sg->start[key]; q < sg->start[key + 1]; q++) {
            const int32_t j = sg->idx[q];
            const double dx = min_image(x[0] - p->x[j], sim->periodic[0], L[0]);
            const double dy = min_image(x[1] - p->y[j], sim->periodic[1], L[1]);
            const double dz = min_image(x[2] - p->z[j], sim->periodic[2], L[2]);
            const double c = r + p->r[j] + clearance;
            if (dx * dx + dy * dy + dz * dz < c * c) return 0;
          }
        }
  }
  return 1;
}
