/* Contact history across neighbour rebuilds (phases 1 and 5 of src/nbr/nbr.c).
 *
 * Before the sort, the tangential springs of the old pair list (entries flagged as touching
 * with a non-zero spring) and of the old wall list are compacted into tables keyed by old
 * particle index: row oi holds (old partner index or wall index, spring). After the new list
 * is built, each new entry (i, j) looks its spring up through the sort permutation, under
 * perm[i] first and else under perm[j] with the sign flipped (the spring of (j, i) is minus
 * that of (i, j)). Counting, filling and carrying run in parallel over fixed ranges, so the
 * result does not depend on the thread count. */
#include <string.h>

#include "nbr_internal.h"

static void htab_free(sf_htab *t) {
  sf_free(t->off);
  sf_free(t->key);
  sf_free(t->h);
  memset(t, 0, sizeof *t);
}

void sf_nbr_history_free(sf_nbr *nb) {
  htab_free(&nb->ht);
  htab_free(&nb->wt);
  nb->have_ht = 0;
}

/* The pair list's table: rows exist for the nvalid particles of the last build; count and
 * fill in parallel (the contact flag, 1 byte, screens out the entries that have no spring). */
static sf_status htab_pairs(sf_htab *t, size_t nold, size_t nvalid, const int32_t *own_off, const uint32_t *keys,
                            const double *hist, const uint8_t *tflag) {
  int32_t *toff = t->off;
#pragma omp parallel for schedule(static) if (nvalid >= SF_PAR_MIN)
  for (size_t i = 0; i < nvalid; i++) {
    int32_t c = 0;
    for (int32_t k = own_off[i]; k < own_off[i + 1]; k++) c += tflag[k] && sf_nbr_hist_nonzero(hist + 3 * k);
    toff[i + 1] = c;
  }
  for (size_t i = 0; i < nold; i++) toff[i + 1] += toff[i];
  const size_t nk = (size_t)toff[nold];
  t->key = sf_calloc(nk, sizeof(int32_t));
  t->h = sf_calloc(3 * nk, sizeof(double));
  if (!t->key || !t->h) return SF_ERROR(SF_ENOMEM, "out of memory (history table)");
#pragma omp parallel for schedule(static) if (nvalid >= SF_PAR_MIN)
  for (size_t i = 0; i < nvalid; i++) {
    int32_t m = toff[i];
    for (int32_t k = own_off[i]; k < own_off[i + 1]; k++) {
      if (!(tflag[k] && sf_nbr_hist_nonzero(hist + 3 * k))) continue;
      t->key[m] = (int32_t)(keys[k] & SF_NBR_INDEX_MASK);
      memcpy(t->h + 3 * m, hist + 3 * k, 3 * sizeof(double));
      m++;
    }
  }
  return SF_OK;
}

/* The wall list's table (short, sorted by particle). */
static sf_status htab_walls(sf_htab *t, size_t nold, size_t nent, const int32_t *own_i, const uint8_t *keys,
                            const double *hist) {
  size_t nk = 0;
  for (size_t k = 0; k < nent; k++)
    if (sf_nbr_hist_nonzero(hist + 3 * k)) nk++;
  t->key = sf_calloc(nk, sizeof(int32_t));
  t->h = sf_calloc(3 * nk, sizeof(double));
  if (!t->key || !t->h) return SF_ERROR(SF_ENOMEM, "out of memory (history table)");
  size_t m = 0, k = 0;
  for (size_t i = 0; i < nold; i++) {
    t->off[i] = (int32_t)m;
    while (k < nent && (size_t)own_i[k] == i) {
      if (sf_nbr_hist_nonzero(hist + 3 * k)) {
        t->key[m] = keys[k];
        memcpy(t->h + 3 * m, hist + 3 * k, 3 * sizeof(double));
        m++;
      }
      k++;
    }
  }
  t->off[nold] = (int32_t)m;
  return SF_OK;
}

sf_status sf_nbr_history_save(sf_nbr *nb, size_t nold) {
  sf_nbr_history_free(nb);
  if (nb->nent == 0 && nb->nw == 0) return SF_OK;
  /* particles added since the last build have no rows */
  const size_t nvalid = nb->nbuilt < nold ? nb->nbuilt : nold;
  nb->ht.off = sf_calloc(nold + 1, sizeof(int32_t));
  sf_status st = nb->ht.off ? htab_pairs(&nb->ht, nold, nvalid, nb->off, nb->jl, nb->hist, nb->tflag)
                            : SF_ERROR(SF_ENOMEM, "out of memory (history table)");
  if (st == SF_OK) {
    nb->wt.off = sf_calloc(nold + 1, sizeof(int32_t));
    st = nb->wt.off ? htab_walls(&nb->wt, nold, nb->nw, nb->wi, nb->ww, nb->wh)
                    : SF_ERROR(SF_ENOMEM, "out of memory (history table)");
  }
  if (st != SF_OK) {
    sf_nbr_history_free(nb);
    return st;
  }
  nb->have_ht = 1;
  return SF_OK;
}

static inline void negate3(double *h) {
  h[0] = -h[0];
  h[1] = -h[1];
  h[2] = -h[2];
}

void sf_nbr_history_carry(sf_nbr *nb, size_t ia, size_t ib) {
  const sf_htab *ht = &nb->ht;
  const int32_t *off = nb->off;
  for (size_t i = ia; i < ib; i++) {
    const int32_t oi = nb->perm[i];
    if (ht->off[oi] == ht->off[oi + 1]) {
      /* i had no springs; a pair can still have been stored under j */
      for (int32_t k = off[i]; k < off[i + 1]; k++) {
        const int32_t oj = nb->perm[nb->jl[k] & SF_NBR_INDEX_MASK];
        double *h = nb->hist + 3 * (size_t)k;
        if (ht->off[oj] != ht->off[oj + 1] && sf_nbr_htab_find(ht, oj, oi, h)) {
          negate3(h);
          nb->tflag[k] = 1;
        }
      }
      continue;
    }
    for (int32_t k = off[i]; k < off[i + 1]; k++) {
      const int32_t oj = nb->perm[nb->jl[k] & SF_NBR_INDEX_MASK];
      double *h = nb->hist + 3 * (size_t)k;
      if (!sf_nbr_htab_find(ht, oi, oj, h) && sf_nbr_htab_find(ht, oj, oi, h)) negate3(h);
    }
  }
  /* a spring implies a contact at the last evaluation (see tflag in nbr_internal.h) */
  for (int32_t k = off[ia]; k < off[ib]; k++) nb->tflag[k] = (uint8_t)sf_nbr_hist_nonzero(nb->hist + 3 * (size_t)k);
}
