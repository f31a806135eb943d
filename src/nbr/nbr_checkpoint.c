/* The neighbour state's section of a checkpoint (src/io/checkpoint.c holds the file: magic,
 * version, CRC). Everything the next force evaluations and the next rebuild's history carry
 * depend on is stored, so a resumed run continues bitwise identically: the counts, the
 * rebuild criterion's largest excess, the image shifts, radii, grid origin and float margin, the slabs, the
 * pair list with springs and contact flags, the wall list with springs, the species cell
 * grids (the heap feed's free-space query walks them), since format 5 the half-skin
 * class of each particle (nbr_adaptive.c; a format-4 file is read with one skin for all), and
 * since format 6 the particles re-listed since the build with their extra pair and wall lists
 * (nbr_relist.c; none in older files). Springs are stored as they are kept, in
 * single precision (sf_spring), since format 7; the doubles of a format 4-6 file are rounded
 * to single as they are read (a resume from such a file is not bitwise the run that wrote it).
 *
 * Format: length-prefixed blocks (a uint64 byte count, then the bytes), in the order written
 * below; reading allocates each array at its stored length and checks every length and index
 * against the particles, species and walls, so a crafted file cannot send the kernels out of
 * bounds. */
#include <math.h>
#include <string.h>

#include "nbr_internal.h"

typedef void (*put_fn)(void *ctx, const void *data, size_t n);

static void put_blk(put_fn put, void *ctx, const void *p, size_t n) {
  const uint64_t len = (uint64_t)n;
  put(ctx, &len, sizeof len);
  put(ctx, p, n);
}

sf_status sf_nbr_write_state(const sf_nbr *nb, void (*put)(void *ctx, const void *data, size_t n), void *ctx) {
  const uint64_t nbi[5] = {nb->nbuilt, (uint64_t)nb->nslab, nb->nent, nb->nw, (uint64_t)nb->nspec};
  put_blk(put, ctx, nbi, sizeof nbi);
  put_blk(put, ctx, &nb->max_excess, sizeof nb->max_excess);
  put_blk(put, ctx, nb->shift, sizeof nb->shift);
  put_blk(put, ctx, nb->rmax, sizeof nb->rmax);
  put_blk(put, ctx, nb->glo, sizeof nb->glo);
  put_blk(put, ctx, &nb->fmargin, sizeof nb->fmargin);
  put_blk(put, ctx, nb->slab_start, ((size_t)nb->nslab + 1) * sizeof(int32_t));
  put_blk(put, ctx, nb->wslab_start, ((size_t)nb->nslab + 1) * sizeof(int32_t));
  put_blk(put, ctx, nb->off, (nb->nbuilt + 1) * sizeof(int32_t));
  put_blk(put, ctx, nb->jl, nb->nent * sizeof(uint32_t));
  put_blk(put, ctx, nb->hist, 3 * nb->nent * sizeof(sf_spring));
  put_blk(put, ctx, nb->tflag, nb->nent);
  put_blk(put, ctx, nb->wi, nb->nw * sizeof(int32_t));
  put_blk(put, ctx, nb->ww, nb->nw);
  put_blk(put, ctx, nb->wh, 3 * nb->nw * sizeof(sf_spring));
  for (int b = 0; b < nb->nspec; b++) {
    const sf_sgrid *sg = &nb->sg[b];
    const size_t nc = (size_t)sg->nc[0] * sg->nc[1] * sg->nc[2];
    put_blk(put, ctx, sg->nc, sizeof sg->nc);
    put_blk(put, ctx, sg->h, sizeof sg->h);
    put_blk(put, ctx, sg->invh, sizeof sg->invh);
    put_blk(put, ctx, sg->start, (nc + 1) * sizeof(int32_t));
    const uint64_t base = sg->idx ? (uint64_t)(sg->idx - nb->sidx) : 0;
    put(ctx, &base, sizeof base);
  }
  put_blk(put, ctx, nb->sidx, nb->nbuilt * sizeof(int32_t));
  put_blk(put, ctx, nb->q, nb->nbuilt);
  put_blk(put, ctx, nb->fg.nc, sizeof nb->fg.nc);
  put_blk(put, ctx, nb->fg.h, sizeof nb->fg.h);
  put_blk(put, ctx, nb->fg.invh, sizeof nb->fg.invh);
  /* format 6: the particles re-listed since the build and their extra lists (nbr_relist.c) */
  const uint64_t nrx[3] = {nb->nr, nb->nx, nb->nxw};
  put_blk(put, ctx, nrx, sizeof nrx);
  const int any = nb->nr > 0; /* the arrays exist */
  static const uint64_t none = 0;
  put_blk(put, ctx, any ? (const void *)nb->rl : &none, nb->nr * sizeof(int32_t));
  put_blk(put, ctx, any ? (const void *)nb->xli : &none, nb->nx * sizeof(int32_t));
  put_blk(put, ctx, any ? (const void *)nb->xjl : &none, nb->nx * sizeof(uint32_t));
  put_blk(put, ctx, any ? (const void *)nb->xhist : &none, 3 * nb->nx * sizeof(sf_spring));
  put_blk(put, ctx, any ? (const void *)nb->xtflag : &none, nb->nx);
  put_blk(put, ctx, any ? (const void *)nb->xwi : &none, nb->nxw * sizeof(int32_t));
  put_blk(put, ctx, any ? (const void *)nb->xww : &none, nb->nxw);
  put_blk(put, ctx, any ? (const void *)nb->xwh : &none, 3 * nb->nxw * sizeof(sf_spring));
  return SF_OK;
}

/* A reader over the checkpoint's bytes: any short or mismatched read marks it bad. */
typedef struct rdr {
  const unsigned char *buf;
  size_t n, pos;
  int bad;
} rdr;

static void rd(rdr *r, void *p, size_t n) {
  if (r->bad || n > r->n - r->pos) {
    r->bad = 1;
    memset(p, 0, n);
    return;
  }
  memcpy(p, r->buf + r->pos, n);
  r->pos += n;
}
static uint64_t rd_u64(rdr *r) {
  uint64_t v = 0;
  rd(r, &v, sizeof v);
  return v;
}
/* A block of exactly n bytes into p. */
static void rd_blk(rdr *r, void *p, size_t n) {
  const uint64_t len = rd_u64(r);
  if (len != n) {
    r->bad = 1;
    return;
  }
  rd(r, p, n);
}
/* A block of unknown length into a new allocation (aligned, zeroed beyond); *len elements. */
static void *rd_alloc(rdr *r, size_t *len, size_t elem, size_t min_elems) {
  const uint64_t n = rd_u64(r);
  if (r->bad || n > r->n - r->pos || (elem && n % elem)) {
    r->bad = 1;
    return NULL;
  }
  size_t cnt = elem ? n / elem : n;
  void *p = sf_calloc(cnt > min_elems ? cnt : min_elems, elem ? elem : 1);
  if (!p) {
    r->bad = 1;
    return NULL;
  }
  rd(r, p, n);
  *len = cnt;
  return p;
}

/* A block of springs (a multiple of 3 components) into a new allocation (at least 3), *len
 * components: single precision since format 7, doubles rounded to single before. */
static sf_spring *rd_springs(rdr *r, unsigned version, size_t *len) {
  if (version >= 7) return rd_alloc(r, len, sizeof(sf_spring), 3);
  double *d = rd_alloc(r, len, sizeof(double), 3);
  sf_spring *s = d ? sf_calloc(*len > 3 ? *len : 3, sizeof(sf_spring)) : NULL;
  if (!s) r->bad = 1;
  for (size_t k = 0; s && k < *len; k++) s[k] = (sf_spring)d[k];
  sf_free(d);
  return s;
}
/* Exactly n3 spring components into dst (see rd_springs). */
static void rd_springs_into(rdr *r, unsigned version, sf_spring *dst, size_t n3) {
  size_t len = 0;
  sf_spring *s = rd_springs(r, version, &len);
  if (!s || len != n3)
    r->bad = 1;
  else
    memcpy(dst, s, n3 * sizeof(sf_spring));
  sf_free(s);
}

#define BAD() return SF_ERROR(SF_EFORMAT, "neighbour state in the checkpoint is damaged or inconsistent")

/* The slabs (and the force loop's per-slab results, not stored). */
static sf_status read_slabs(sf_nbr *nb, rdr *r) {
  size_t len;
  sf_free(nb->slab_start);
  nb->slab_start = NULL;
  sf_free(nb->wslab_start);
  nb->wslab_start = NULL;
  sf_free(nb->slab_contacts);
  nb->slab_contacts = NULL;
  sf_free(nb->slab_wcontacts);
  nb->slab_wcontacts = NULL;
  sf_free(nb->slab_wallf);
  nb->slab_wallf = NULL;
  nb->slabcap = 0;
  nb->slab_start = rd_alloc(r, &len, sizeof(int32_t), 0);
  if (r->bad || len != (size_t)nb->nslab + 1) BAD();
  nb->wslab_start = rd_alloc(r, &len, sizeof(int32_t), 0);
  if (r->bad || len != (size_t)nb->nslab + 1) BAD();
  nb->slabcap = nb->nslab + 1;
  nb->slab_contacts = sf_calloc((size_t)nb->slabcap, sizeof(int64_t));
  nb->slab_wcontacts = sf_calloc((size_t)nb->slabcap, sizeof(int64_t));
  nb->slab_wallf = sf_calloc((size_t)nb->slabcap * SF_MAX_WALLS * 3, sizeof(double));
  if (!nb->slab_contacts || !nb->slab_wcontacts || !nb->slab_wallf) return SF_ERROR(SF_ENOMEM, "out of memory");
  return SF_OK;
}

/* The pair and wall lists with their springs (nent, nw entries). */
static sf_status read_lists(sf_nbr *nb, rdr *r, unsigned version, uint64_t nent, uint64_t nw) {
  size_t len;
  sf_free(nb->off);
  nb->off = NULL;
  nb->offcap = 0;
  nb->off = rd_alloc(r, &len, sizeof(int32_t), 0);
  if (r->bad || len != nb->nbuilt + 1) BAD();
  nb->offcap = len;
  sf_free(nb->jl);
  nb->jl = NULL;
  sf_free(nb->hist);
  nb->hist = NULL;
  sf_free(nb->tflag);
  nb->tflag = NULL;
  nb->nent = nb->entcap = nb->jlcap = 0;
  nb->jl = rd_alloc(r, &len, sizeof(uint32_t), 1);
  if (r->bad || len != nent) BAD();
  nb->hist = rd_springs(r, version, &len);
  if (r->bad || len != 3 * nent) BAD();
  nb->tflag = rd_alloc(r, &len, 1, 1);
  if (r->bad || len != nent) BAD();
  nb->nent = nb->entcap = nb->jlcap = nent;
  sf_free(nb->wi);
  nb->wi = NULL;
  sf_free(nb->ww);
  nb->ww = NULL;
  sf_free(nb->wh);
  nb->wh = NULL;
  nb->nw = nb->wcap = 0;
  nb->wi = rd_alloc(r, &len, sizeof(int32_t), 1);
  if (r->bad || len != nw) BAD();
  nb->ww = rd_alloc(r, &len, 1, 1);
  if (r->bad || len != nw) BAD();
  nb->wh = rd_springs(r, version, &len);
  if (r->bad || len != 3 * nw) BAD();
  nb->nw = nb->wcap = nw;
  return SF_OK;
}

/* The species cell grids and their shared index array. */
static sf_status read_grids(sf_nbr *nb, rdr *r) {
  size_t len;
  uint64_t bases[SF_MAX_SPECIES];
  for (int b = 0; b < nb->nspec; b++) {
    sf_sgrid *sg = &nb->sg[b];
    rd_blk(r, sg->nc, sizeof sg->nc);
    rd_blk(r, sg->h, sizeof sg->h);
    rd_blk(r, sg->invh, sizeof sg->invh);
    sf_free(sg->start);
    sg->start = NULL;
    sg->startcap = 0;
    sg->start = rd_alloc(r, &len, sizeof(int32_t), 0);
    if (r->bad || len != (size_t)sg->nc[0] * sg->nc[1] * sg->nc[2] + 1) BAD();
    sg->startcap = len;
    bases[b] = rd_u64(r);
  }
  sf_free(nb->sidx);
  nb->sidx = NULL;
  nb->sidxcap = 0;
  nb->sidx = rd_alloc(r, &len, sizeof(int32_t), 1);
  if (r->bad || len != nb->nbuilt) BAD();
  nb->sidxcap = len > 0 ? len : 1;
  for (int b = 0; b < nb->nspec; b++) {
    if (bases[b] > nb->nbuilt) BAD();
    nb->sg[b].idx = nb->sidx + bases[b];
  }
  return SF_OK;
}

/* Every stored index within bounds. */
static sf_status validate(const sf_nbr *nb, const sf_particles *p, int nspecies, int nwalls) {
  for (size_t i = 0; i < nb->nbuilt; i++)
    if (nb->off[i + 1] < nb->off[i]) BAD();
  if ((size_t)nb->off[nb->nbuilt] != nb->nent) BAD();
  for (size_t k = 0; k < nb->nent; k++)
    if ((nb->jl[k] & SF_NBR_INDEX_MASK) >= nb->nbuilt || (nb->jl[k] >> SF_NBR_CODE_SHIFT) >= 27) BAD();
  for (size_t k = 0; k < nb->nw; k++)
    if ((size_t)nb->wi[k] >= nb->nbuilt || nb->ww[k] >= nwalls) BAD();
  for (int s = 0; s <= nb->nslab; s++)
    if ((size_t)nb->slab_start[s] > nb->nbuilt || (size_t)nb->wslab_start[s] > nb->nw) BAD();
  for (size_t k = 0; k < nb->nbuilt; k++)
    if ((size_t)nb->sidx[k] >= nb->nbuilt) BAD();
  for (size_t i = 0; i < p->n; i++)
    if (p->species[i] >= nspecies) BAD();
  return SF_OK;
}

/* The half-skin classes q (format 5; format 4 had one skin: every q = 0) and the fast list
 * derived from them. */
static sf_status read_half_skins(sf_nbr *nb, const sf_particles *p, rdr *r, unsigned version) {
  SF_CHECK(sf_nbr_grow((void **)&nb->q, &nb->qcap, nb->nbuilt + 1, 1));
  nb->nq = nb->nbuilt;
  sf_sgrid *fg = &nb->fg;
  if (version >= 5) {
    rd_blk(r, nb->q, nb->nbuilt);
    rd_blk(r, fg->nc, sizeof fg->nc);
    rd_blk(r, fg->h, sizeof fg->h);
    rd_blk(r, fg->invh, sizeof fg->invh);
  } else {
    memset(nb->q, 0, nb->nbuilt);
    for (int d = 0; d < 3; d++) fg->nc[d] = 1, fg->h[d] = fg->invh[d] = 1.0;
  }
  if (r->bad) BAD();
  for (int d = 0; d < 3; d++)
    if (fg->nc[d] < 1 || fg->nc[d] > 1024 || !(fg->invh[d] > 0.0) || !isfinite(fg->invh[d])) BAD();
  size_t nf = 0;
  for (size_t i = 0; i < nb->nbuilt; i++) nf += nb->q[i] > 0;
  SF_CHECK(sf_nbr_grow((void **)&nb->fast, &nb->fastcap, nf + 1, sizeof(int32_t)));
  nb->nfast = 0;
  for (size_t i = 0; i < nb->nbuilt; i++)
    if (nb->q[i]) nb->fast[nb->nfast++] = (int32_t)i;
  return sf_nbr_fast_grid_fill(nb, NULL, NULL, NULL, p->x0, p->y0, p->z0);
}

/* The re-listed particles and their extra lists (format 6; none before), checked against the
 * particles and walls; their species pairs, marks and grid are derived. */
static sf_status read_relisted(sf_nbr *nb, const sf_particles *p, int nwalls, rdr *r, unsigned version) {
  sf_nbr_relist_free(nb);
  if (version < 6) return SF_OK;
  uint64_t nrx[3];
  rd_blk(r, nrx, sizeof nrx);
  if (r->bad || nrx[0] > SF_NBR_RELIST_PARTICLES || nrx[1] > SF_NBR_RELIST_ENTRIES || nrx[2] > SF_NBR_RELIST_WALLS)
    BAD();
  if (nrx[0] == 0 && (nrx[1] || nrx[2])) BAD();
  if (nrx[0] == 0) {
    for (int b = 0; b < 8; b++)
      if (rd_u64(r) != 0) r->bad = 1;
    if (r->bad) BAD();
    return SF_OK;
  }
  SF_CHECK(sf_nbr_relist_alloc(nb));
  const size_t nr = nrx[0], nx = nrx[1], nxw = nrx[2];
  /* read in place, then re-entered in order: the chains come out as they were built */
  rd_blk(r, nb->rl, nr * sizeof(int32_t));
  rd_blk(r, nb->xli, nx * sizeof(int32_t));
  rd_blk(r, nb->xjl, nx * sizeof(uint32_t));
  rd_springs_into(r, version, nb->xhist, 3 * nx);
  rd_blk(r, nb->xtflag, nx);
  rd_blk(r, nb->xwi, nxw * sizeof(int32_t));
  rd_blk(r, nb->xww, nxw);
  rd_springs_into(r, version, nb->xwh, 3 * nxw);
  if (r->bad) BAD();
  for (size_t k = 0; k < nr; k++) {
    const size_t i = (size_t)nb->rl[k];
    if (i >= nb->nbuilt || nb->rslot[i] || !sf_nbr_relist_mark(nb, i)) BAD();
  }
  for (size_t k = 0; k < nx; k++) {
    const size_t i = (size_t)nb->xli[k];
    const uint32_t e = nb->xjl[k], j = e & SF_NBR_INDEX_MASK;
    if (i >= nb->nbuilt || !nb->rslot[i] || j >= nb->nbuilt || (e >> SF_NBR_CODE_SHIFT) >= 27 || nb->xtflag[k] > 1)
      BAD();
    sf_spring h[3];
    memcpy(h, nb->xhist + 3 * k, sizeof h);
    sf_nbr_relist_add_pair(nb, i, e, nb->xtflag[k], h);
  }
  for (size_t k = 0; k < nxw; k++) {
    const size_t i = (size_t)nb->xwi[k];
    if (i >= nb->nbuilt || !nb->rslot[i] || nb->xww[k] >= nwalls) BAD();
    sf_spring h[3];
    memcpy(h, nb->xwh + 3 * k, sizeof h);
    sf_nbr_relist_add_wall(nb, i, nb->xww[k], h);
  }
  nb->xoff[1] = (int32_t)nb->nx;
  return sf_nbr_relist_grid(nb, p);
}

sf_status sf_nbr_read_state(sf_nbr *nb, const sf_particles *p, int nspecies, int nwalls, unsigned version,
                            const void *buf, size_t len, size_t *used) {
  rdr r = {buf, len, 0, 0};
  uint64_t nbi[5];
  rd_blk(&r, nbi, sizeof nbi);
  if (r.bad || nbi[0] > p->n || nbi[4] != (uint64_t)nspecies || nbi[1] < 1 || nbi[1] > (1u << 24)) BAD();
  nb->nbuilt = nbi[0];
  nb->nslab = (int)nbi[1];
  nb->nspec = (int)nbi[4];
  rd_blk(&r, &nb->max_excess, sizeof nb->max_excess);
  if (version < 5) nb->max_excess -= nb->lim2[0]; /* version 4 kept the largest |x - x0|^2 */
  rd_blk(&r, nb->shift, sizeof nb->shift);
  nb->periodic = 1; /* not stored: the force scan decodes every image code until the next build */
  rd_blk(&r, nb->rmax, sizeof nb->rmax);
  rd_blk(&r, nb->glo, sizeof nb->glo);
  rd_blk(&r, &nb->fmargin, sizeof nb->fmargin);
  SF_CHECK(read_slabs(nb, &r));
  SF_CHECK(read_lists(nb, &r, version, nbi[2], nbi[3]));
  SF_CHECK(read_grids(nb, &r));
  SF_CHECK(read_half_skins(nb, p, &r, version));
  SF_CHECK(validate(nb, p, nspecies, nwalls));
  SF_CHECK(read_relisted(nb, p, nwalls, &r, version));
  *used = r.pos;
  return SF_OK;
}
