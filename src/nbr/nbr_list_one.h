/* The listing of one particle, shared by the scalar, AVX2 and AVX-512 translation units
 * (nbr_scan_scalar.c, nbr_scan_avx2.c, nbr_scan_avx512.c) and instantiated in each with its
 * candidate scan:
 * sf_nbr_list_one_impl is always inlined and calls the scan through a constant function
 * pointer, so each unit compiles one straight loop, as if written out by hand.
 *
 * Particle i (species a) searches the grid of every species b with search[a][b] set: its own
 * (half stencil plus its own cell with j > i) and, for a cross-species pair, the grid chosen in
 * nbr_stencil.c. The stencil is walked as z-rows: a row's cells are consecutive in the x-major
 * cell order, so its candidates are one contiguous range of the sorted grid; a row that
 * crosses a periodic z boundary is split, its lower part first, so the candidates come in the
 * stencil's order, cell by cell. Each range (a span) is tested by the scan when every one of
 * its candidates fits in the buffer, else by the counting loop here (the same entries). A
 * candidate q is listed when |x_i - image - x_q| < r_i + skin + margin + r_q, when q lies
 * outside the home-cell part of the span (q >= own_end) or its particle j > i, and when i and
 * j are not both fixed. Candidates stream through the cells' packed float copies (x, y, z, r),
 * and the margin covers their rounding, so no pair within r_i + r_j + skin is missed (a few
 * just outside it may be listed, which is harmless). */
#ifndef SEGFLUX_NBR_LIST_ONE_H
#define SEGFLUX_NBR_LIST_ONE_H

#include "nbr_internal.h"

/* One span of candidates of particle i: packed slots [k0, k1) of a species grid. */
typedef struct sf_nbr_span {
  const float *pos;   /* packed x, y, z, r of the grid's slots */
  const int32_t *idx; /* particle index of each slot */
  const uint8_t *pf;  /* particle flags */
  int32_t k0, k1;     /* candidates [k0, k1) */
  int32_t own_end;    /* candidates below own_end are in i's own cell: listed only with j > i */
  int32_t lo_j;       /* i + 1 */
  int fixi;           /* i is fixed (SF_PFLAG_FIXED, bit 0) */
  uint32_t tag;       /* image code << SF_NBR_CODE_SHIFT */
  double xs, ys, zs;  /* x_i minus the image shift */
  double rs;          /* r_i + skin + margin */
} sf_nbr_span;

/* A candidate scan: appends the span's neighbours to out (room for all its candidates) in
 * candidate order and returns how many. */
typedef int32_t (*sf_nbr_scan_fn)(const sf_nbr_span *s, uint32_t *restrict out);

/* The scalar scan (branch-free: whether a candidate is a neighbour is unpredictable; write it
 * always and advance the count only when it is). */
static inline int32_t sf_nbr_scan_scalar(const sf_nbr_span *s, uint32_t *restrict out) {
  const float *restrict ps = s->pos + 4 * (size_t)s->k0;
  const int32_t *restrict idx = s->idx;
  const uint8_t *restrict pf = s->pf;
  const double xs = s->xs, ys = s->ys, zs = s->zs, rs = s->rs;
  const int32_t own_end = s->own_end, lo_j = s->lo_j;
  const int fixi = s->fixi;
  const uint32_t tag = s->tag;
  int32_t cnt = 0;
  for (int32_t q = s->k0; q < s->k1; q++, ps += 4) {
    const double dx = xs - ps[0], dy = ys - ps[1], dz = zs - ps[2];
    const double cut = rs + ps[3];
    const int32_t j = idx[q];
    const int ok = (dx * dx + dy * dy + dz * dz < cut * cut) & ((q >= own_end) | (j >= lo_j)) & !(fixi & pf[j]);
    out[cnt] = (uint32_t)j | tag;
    cnt += ok;
  }
  return cnt;
}

/* The counting loop for a span that may not fit: writes while there is room. */
static inline int32_t sf_nbr_scan_count(const sf_nbr_span *s, uint32_t *restrict out, int32_t cnt, int32_t cap) {
  const float *restrict ps = s->pos + 4 * (size_t)s->k0;
  for (int32_t q = s->k0; q < s->k1; q++, ps += 4) {
    const double dx = s->xs - ps[0], dy = s->ys - ps[1], dz = s->zs - ps[2];
    const double cut = s->rs + ps[3];
    if (dx * dx + dy * dy + dz * dz >= cut * cut) continue;
    const int32_t j = s->idx[q];
    if ((q < s->own_end && j < s->lo_j) || (s->fixi & s->pf[j])) continue;
    if (cnt < cap) out[cnt] = (uint32_t)j | s->tag;
    cnt++;
  }
  return cnt;
}

/* The pieces of stencil row s of particle i in grid b: up to three, below 0 (image -1),
 * inside, above ncz - 1 (image +1); returns how many (0 when the row leaves a non-periodic
 * side), with their cell ranges and z images. */
static inline __attribute__((always_inline)) int sf_nbr_row_pieces(const sf_grid *g, const sf_sgrid *sg,
                                                                   const int16_t *rw, const int cc[3], size_t *base,
                                                                   int w[3], int plo[3], int phi[3], int pw[3]) {
  int c[3] = {cc[0] + rw[0], cc[1] + rw[1], 0};
  w[0] = w[1] = w[2] = 0;
  for (int d = 0; d < 2; d++) {
    if (c[d] < 0) {
      if (!g->per[d]) return 0;
      c[d] += sg->nc[d];
      w[d] = -1;
    } else if (c[d] >= sg->nc[d]) {
      if (!g->per[d]) return 0;
      c[d] -= sg->nc[d];
      w[d] = 1;
    }
  }
  const int ncz = sg->nc[2];
  const int za = cc[2] + rw[2], zb = cc[2] + rw[3];
  *base = ((size_t)c[0] * sg->nc[1] + c[1]) * ncz;
  int np = 0;
  if (za < 0 && g->per[2]) {
    plo[np] = za + ncz;
    phi[np] = zb < 0 ? zb + ncz : ncz - 1;
    pw[np++] = -1;
  }
  const int lo = za < 0 ? 0 : za, hi = zb >= ncz ? ncz - 1 : zb;
  if (lo <= hi) {
    plo[np] = lo;
    phi[np] = hi;
    pw[np++] = 0;
  }
  if (zb >= ncz && g->per[2]) {
    plo[np] = za >= ncz ? za - ncz : 0;
    phi[np] = zb - ncz;
    pw[np++] = 1;
  }
  return np;
}

static inline __attribute__((always_inline)) int32_t sf_nbr_list_one_impl(const sf_nbr *nb, const sf_particles *p,
                                                                          size_t i, uint32_t *restrict out, int32_t cap,
                                                                          sf_nbr_scan_fn scan) {
  const sf_grid *g = &nb->g;
  const int a = p->species[i];
  const double xi = p->x[i], yi = p->y[i], zi = p->z[i];
  sf_nbr_span sp;
  sp.pf = p->flags;
  sp.rs = p->r[i] + nb->skin + nb->fmargin;
  sp.lo_j = (int32_t)i + 1;
  sp.fixi = p->flags[i] & SF_PFLAG_FIXED;
  int32_t cnt = 0;
  for (int b = 0; b < g->nspec; b++) {
    if (!nb->search[a][b]) continue;
    const sf_sgrid *sg = &nb->sg[b];
    const int cc[3] = {sf_nbr_cell_of(xi, g->lo[0], sg->invh[0], sg->nc[0]),
                       sf_nbr_cell_of(yi, g->lo[1], sg->invh[1], sg->nc[1]),
                       sf_nbr_cell_of(zi, g->lo[2], sg->invh[2], sg->nc[2])};
    const int16_t *rw = nb->row[a][b];
    const int nrw = nb->nrow[a][b];
    sp.pos = sg->pos;
    sp.idx = sg->idx;
    for (int s = 0; s < nrw; s++) {
      size_t base;
      int w[3], plo[3], phi[3], pw[3];
      const int np = sf_nbr_row_pieces(g, sg, rw + 4 * s, cc, &base, w, plo, phi, pw);
      for (int piece = 0; piece < np; piece++) {
        const int32_t k0 = sg->start[base + plo[piece]], k1 = sg->start[base + phi[piece] + 1];
        if (k0 == k1) continue;
        w[2] = pw[piece];
        /* the home cell: the first cell of the first row of a same-species search */
        sp.own_end = (b == a && s == 0 && pw[piece] == 0 && plo[piece] == cc[2]) ? sg->start[base + cc[2] + 1] : k0;
        const double sx = w[0] * g->L[0], sy = w[1] * g->L[1], sz = w[2] * g->L[2];
        sp.xs = xi - sx;
        sp.ys = yi - sy;
        sp.zs = zi - sz;
        sp.tag = (uint32_t)((w[0] + 1) * 9 + (w[1] + 1) * 3 + (w[2] + 1)) << SF_NBR_CODE_SHIFT;
        sp.k0 = k0;
        sp.k1 = k1;
        if (cnt + (k1 - k0) + SF_NBR_SCAN_SLACK <= cap)
          cnt += scan(&sp, out + cnt);
        else
          cnt = sf_nbr_scan_count(&sp, out, cnt, cap);
      }
    }
  }
  return cnt;
}

/* The candidates of fast particle i (nbr_adaptive.c) in grid sg (a species grid, or the fast
 * grid): the slots of the cells c0..c1 (ranges from sf_nbr_cell_range) in cell order, a z-row's
 * wrapped pieces as sf_nbr_row_slots gives them, whose particle j >= lo_j passes the scan with
 * cut rs plus the slot's packed fourth float. Their particle indices (image bits cleared) go to
 * out and the count is returned; -1 when a piece would not fit in cap. The scan tests the packed
 * floats with the margin, so it keeps a superset of the pairs within r_i + r_j + h_i + h_j: the
 * caller tests each exactly. */
static inline __attribute__((always_inline)) int32_t sf_nbr_fast_candidates_impl(
    const sf_particles *p, const sf_sgrid *sg, size_t i, const int c0[3], const int c1[3], const double L[3], double rs,
    int32_t lo_j, uint32_t *restrict out, int32_t cap, sf_nbr_scan_fn scan) {
  sf_nbr_span sp;
  sp.pos = sg->pos;
  sp.idx = sg->idx;
  sp.pf = p->flags;
  sp.rs = rs;
  sp.lo_j = lo_j;
  sp.fixi = 0; /* a fast particle is never fixed (sf_nbr_half_skins) */
  sp.tag = 0;
  int32_t cnt = 0;
  for (int cx = c0[0]; cx <= c1[0]; cx++) {
    /* x_i minus the shift of the wrapped cell (the image of the cell, not yet of the pair: the
     * caller takes the minimum image) */
    sp.xs = p->x[i] - (cx < 0 ? -1 : cx >= sg->nc[0] ? 1 : 0) * L[0];
    for (int cy = c0[1]; cy <= c1[1]; cy++) {
      sp.ys = p->y[i] - (cy < 0 ? -1 : cy >= sg->nc[1] ? 1 : 0) * L[1];
      int32_t k0[3], k1[3];
      int wz[3];
      const int np = sf_nbr_row_slots(sg, cx, cy, c0[2], c1[2], k0, k1, wz);
      for (int piece = 0; piece < np; piece++) {
        if (k0[piece] == k1[piece]) continue;
        if (cnt + (k1[piece] - k0[piece]) > cap) return -1;
        sp.zs = p->z[i] - wz[piece] * L[2];
        sp.k0 = k0[piece];
        sp.k1 = k1[piece];
        sp.own_end = k1[piece]; /* every candidate must have j >= lo_j */
        cnt += scan(&sp, out + cnt);
      }
    }
  }
  for (int32_t c = 0; c < cnt; c++) out[c] &= SF_NBR_INDEX_MASK;
  return cnt;
}

#endif
