/* Contact history across neighbour rebuilds (phases 1 and 5 of src/nbr/nbr.c).
 *
 * Before the sort, the tangential springs of the old pair list (entries flagged as touching
 * with a non-zero spring) and of the old wall list are compacted into tables keyed by old
 * particle index: row oi holds (old partner index or wall index, spring). After the new list
 * is built, each old spring (oi, oj) goes to the new entry of its pair through the inverse of
 * the sort permutation: row inv[oi] is searched for inv[oj], else row inv[oj] for inv[oi] with
 * the sign flipped (the spring of (j, i) is minus that of (i, j)). Each pair is listed once in
 * either list, so this gives the same springs as looking every new entry up in the table,
 * while it visits only the old touching pairs (about 2.3 per particle in a heap, against 5
 * list entries; the step of a grown heap got about 2 % faster). Wall springs are looked up per
 * new wall entry
 * (nbr_walls.c). The extra pairs and wall entries of particles re-listed since the build
 * (nbr_relist.c) join their owners' rows. Counting, filling and carrying run in parallel over
 * fixed ranges, each entry written at most once, so the result does not depend on the thread
 * count. */
#include <string.h>

#include "nbr_internal.h"

static void htab_free(sf_htab *t) {
  sf_free(t->off);
  sf_free(t->key);
  sf_free(t->h);
  memset(t, 0, sizeof *t);
}

/* The tables' arrays stay allocated from one rebuild to the next: allocating them afresh each
 * time (posix_memalign, then a memset of new pages) cost the serial part of a rebuild its page
 * faults, 2-6 % of the master thread's samples in the bench heap on 2 threads (session 12). */
void sf_nbr_history_drop(sf_nbr *nb) {
  nb->ht.nold = nb->wt.nold = 0;
  nb->have_ht = 0;
}

void sf_nbr_history_free(sf_nbr *nb) {
  htab_free(&nb->ht);
  htab_free(&nb->wt);
  sf_free(nb->inv);
  nb->inv = NULL;
  nb->invcap = 0;
  nb->have_ht = 0;
}

size_t sf_nbr_history_bytes(const sf_nbr *nb) {
  return (nb->ht.offcap + nb->wt.offcap + nb->ht.keycap + nb->wt.keycap + nb->invcap) * sizeof(int32_t) +
         (nb->ht.hcap + nb->wt.hcap) * sizeof(sf_spring);
}

/* Room for nold rows (zeroed, as the counts below expect) and nk springs. */
static sf_status htab_rows(sf_htab *t, size_t nold) {
  SF_CHECK(sf_nbr_grow((void **)&t->off, &t->offcap, nold + 1, sizeof(int32_t)));
  memset(t->off, 0, (nold + 1) * sizeof(int32_t));
  t->nold = nold;
  return SF_OK;
}
static sf_status htab_springs(sf_htab *t, size_t nk) {
  SF_CHECK(sf_nbr_grow((void **)&t->key, &t->keycap, nk, sizeof(int32_t)));
  return sf_nbr_grow((void **)&t->h, &t->hcap, 3 * nk, sizeof(sf_spring));
}

/* The pair list's table: rows exist for the nvalid particles of the last build; count and
 * fill in parallel (the contact flag, 1 byte, screens out the entries that have no spring). */
static inline int has_spring(const uint8_t *tflag, const sf_spring *hist, size_t k) {
  return tflag[k] && sf_nbr_hist_nonzero(hist + 3 * k);
}

/* The springs of the extra pairs owned by re-listed particle i (nbr_relist.c), appended to
 * row i after its main entries when key is not NULL; returns how many. */
static int32_t extra_springs(const sf_nbr *nb, size_t i, int32_t *key, sf_spring *h) {
  int32_t m = 0;
  for (int32_t k = sf_nbr_xfirst(nb, i); k >= 0; k = nb->xnext[k]) {
    if (!has_spring(nb->xtflag, nb->xhist, (size_t)k)) continue;
    if (key) {
      key[m] = (int32_t)(nb->xjl[k] & SF_NBR_INDEX_MASK);
      memcpy(h + 3 * m, nb->xhist + 3 * k, 3 * sizeof(sf_spring));
    }
    m++;
  }
  return m;
}

static sf_status htab_pairs(const sf_nbr *nb, sf_htab *t, size_t nold, size_t nvalid) {
  const int32_t *own_off = nb->off;
  const uint32_t *keys = nb->jl;
  const sf_spring *hist = nb->hist;
  const uint8_t *tflag = nb->tflag;
  int32_t *toff = t->off;
#pragma omp parallel for schedule(static) if (nvalid >= SF_PAR_MIN)
  for (size_t i = 0; i < nvalid; i++) {
    int32_t c = 0;
    for (int32_t k = own_off[i]; k < own_off[i + 1]; k++) c += has_spring(tflag, hist, (size_t)k);
    toff[i + 1] = c + extra_springs(nb, i, NULL, NULL);
  }
  for (size_t i = 0; i < nold; i++) toff[i + 1] += toff[i];
  SF_CHECK(htab_springs(t, (size_t)toff[nold]));
#pragma omp parallel for schedule(static) if (nvalid >= SF_PAR_MIN)
  for (size_t i = 0; i < nvalid; i++) {
    int32_t m = toff[i];
    for (int32_t k = own_off[i]; k < own_off[i + 1]; k++) {
      if (!has_spring(tflag, hist, (size_t)k)) continue;
      t->key[m] = (int32_t)(keys[k] & SF_NBR_INDEX_MASK);
      memcpy(t->h + 3 * m, hist + 3 * k, 3 * sizeof(sf_spring));
      m++;
    }
    extra_springs(nb, i, t->key + m, t->h + 3 * (size_t)m);
  }
  return SF_OK;
}

/* The wall list's table (short, sorted by particle), with the extra wall entries of the
 * re-listed particles after each one's main entries. */
static sf_status htab_walls(const sf_nbr *nb, sf_htab *t, size_t nold) {
  const size_t nent = nb->nw;
  const int32_t *own_i = nb->wi;
  const uint8_t *keys = nb->ww;
  const sf_spring *hist = nb->wh;
  size_t nk = 0;
  for (size_t k = 0; k < nent; k++)
    if (sf_nbr_hist_nonzero(hist + 3 * k)) nk++;
  for (size_t k = 0; k < nb->nxw; k++)
    if (sf_nbr_hist_nonzero(nb->xwh + 3 * k)) nk++;
  SF_CHECK(htab_springs(t, nk));
  size_t m = 0, k = 0;
  for (size_t i = 0; i < nold; i++) {
    t->off[i] = (int32_t)m;
    while (k < nent && (size_t)own_i[k] == i) {
      if (sf_nbr_hist_nonzero(hist + 3 * k)) {
        t->key[m] = keys[k];
        memcpy(t->h + 3 * m, hist + 3 * k, 3 * sizeof(sf_spring));
        m++;
      }
      k++;
    }
    for (int32_t x = sf_nbr_xwfirst(nb, i); x >= 0; x = nb->xwnext[x])
      if (sf_nbr_hist_nonzero(nb->xwh + 3 * x)) {
        t->key[m] = nb->xww[x];
        memcpy(t->h + 3 * m, nb->xwh + 3 * x, 3 * sizeof(sf_spring));
        m++;
      }
  }
  t->off[nold] = (int32_t)m;
  return SF_OK;
}

sf_status sf_nbr_history_save(sf_nbr *nb, size_t nold) {
  sf_nbr_history_drop(nb);
  if (nb->nent == 0 && nb->nw == 0 && nb->nx == 0 && nb->nxw == 0) return SF_OK;
  /* particles added since the last build have no rows */
  const size_t nvalid = nb->nbuilt < nold ? nb->nbuilt : nold;
  sf_status st = htab_rows(&nb->ht, nold);
  if (st == SF_OK) st = htab_pairs(nb, &nb->ht, nold, nvalid);
  if (st == SF_OK) st = htab_rows(&nb->wt, nold);
  if (st == SF_OK) st = htab_walls(nb, &nb->wt, nold);
  if (st != SF_OK) {
    sf_nbr_history_drop(nb);
    return st;
  }
  nb->have_ht = 1;
  return SF_OK;
}

/* The new entry of pair (a, b) in row a (its index), or -1. */
static inline int32_t row_find(const sf_nbr *nb, int32_t a, int32_t b) {
  for (int32_t k = nb->off[a]; k < nb->off[a + 1]; k++)
    if ((int32_t)(nb->jl[k] & SF_NBR_INDEX_MASK) == b) return k;
  return -1;
}

sf_status sf_nbr_history_carry(sf_nbr *nb, size_t n) {
  const sf_htab *ht = &nb->ht;
  const size_t nold = ht->nold;
  SF_CHECK(sf_nbr_grow((void **)&nb->inv, &nb->invcap, nold > 0 ? nold : 1, sizeof(int32_t)));
  int32_t *inv = nb->inv;
  for (size_t o = 0; o < nold; o++) inv[o] = -1; /* dropped by the sort */
  for (size_t i = 0; i < n; i++) inv[nb->perm[i]] = (int32_t)i;
#pragma omp parallel for schedule(static) if (nold >= SF_PAR_MIN)
  for (size_t oi = 0; oi < nold; oi++) {
    const int32_t a = inv[oi];
    if (a < 0) continue;
    for (int32_t m = ht->off[oi]; m < ht->off[oi + 1]; m++) {
      const int32_t b = inv[ht->key[m]];
      if (b < 0) continue;
      const sf_spring *src = ht->h + 3 * (size_t)m;
      int32_t k = row_find(nb, a, b);
      const int flip = k < 0; /* the spring of (j, i) is minus that of (i, j) */
      if (k < 0) k = row_find(nb, b, a);
      if (k < 0) continue; /* not listed any more (cannot touch: it had moved apart) */
      sf_spring *h = nb->hist + 3 * (size_t)k;
      for (int d = 0; d < 3; d++) h[d] = flip ? -src[d] : src[d];
      nb->tflag[k] = 1; /* a spring implies a contact at the last evaluation (tflag in nbr_internal.h) */
    }
  }
  return SF_OK;
}
