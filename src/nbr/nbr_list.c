/* The half Verlet list of a neighbour rebuild (phases 4-5 of src/nbr/nbr.c).
 *
 * The list keeps each pair once: same-species pairs through a half stencil plus the own cell
 * with j > i, cross-species pairs from one side only (src/nbr/nbr_stencil.c). Particle i walks
 * each stencil it searches as z-rows; a row's candidates are one contiguous range of the
 * sorted grid, split where it crosses a periodic z boundary (its lower part first), so the
 * candidates come in the stencil's order, cell by cell (sf_nbr_list_one: nbr_list_one.h with
 * the candidate scan of nbr_scan_scalar.c, of nbr_scan_avx2.c 4 candidates at a time or of
 * nbr_scan_avx512.c 8 at a time, the same entries). Each entry packs j and the periodic image
 * code; the pair's own cutoff r_i + r_j + skin (plus the margin for the packed floats'
 * rounding) is tested before listing. Frozen-frozen pairs are never listed. A fast particle
 * of the adaptive skin lists all its pairs itself (sf_nbr_list_fast, nbr_adaptive.c), with
 * its own larger cutoff.
 *
 * One pass: fixed chunks of SF_NBR_CHUNK particles (independent of the thread count) list
 * into their own growable buffers in parallel; a prefix sum places them in the list, and the
 * springs are carried over chunk by chunk (nbr_history.c). Each entry also records its owner
 * i and species pair (li, lp) for the flat vector scan of the force loop. */
#include <stdlib.h>
#include <string.h>

#include "nbr_internal.h"

void sf_nbr_list_owners(sf_nbr *nb, const sf_particles *p, size_t ia, size_t ib) {
  for (size_t i = ia; i < ib; i++) {
    const int spi = SF_MAX_SPECIES * p->species[i];
    for (int32_t k = nb->off[i]; k < nb->off[i + 1]; k++) {
      nb->li[k] = (int32_t)i;
      nb->lp[k] = (uint8_t)(spi + p->species[nb->jl[k] & SF_NBR_INDEX_MASK]);
    }
  }
}

/* Chunk buffers for n particles. */
static sf_status chunks_reserve(sf_nbr *nb, size_t nchunk) {
  if (nchunk <= nb->nchunkcap) return SF_OK;
  sf_nbr_chunk *c = realloc(nb->chunks, nchunk * sizeof *c);
  if (!c) return SF_ERROR(SF_ENOMEM, "out of memory (list chunks)");
  memset(c + nb->nchunkcap, 0, (nchunk - nb->nchunkcap) * sizeof *c);
  nb->chunks = c;
  nb->nchunkcap = nchunk;
  return SF_OK;
}

/* List every chunk into its own buffer (off[i + 1] = the count of particle i); 1 when a
 * buffer could not grow. */
static int list_chunks(sf_nbr *nb, const sf_particles *p, size_t n, size_t nchunk) {
  int32_t *off = nb->off;
  int failed = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(| : failed) if (n >= SF_PAR_MIN)
  for (size_t ch = 0; ch < nchunk; ch++) {
    sf_nbr_chunk *c = &nb->chunks[ch];
    const size_t ia = ch * SF_NBR_CHUNK, ib = ia + SF_NBR_CHUNK < n ? ia + SF_NBR_CHUNK : n;
    size_t used = 0;
    for (size_t i = ia; i < ib && !failed; i++) {
      for (;;) {
        const int32_t room = (int32_t)(c->cap - used);
        const int32_t m =
            nb->q[i] ? sf_nbr_list_fast(nb, p, i, c->j + used, room) : sf_nbr_list_one(nb, p, i, c->j + used, room);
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
  return failed;
}

/* Room for nent entries in the list arrays (contents not kept). */
static sf_status entries_reserve(sf_nbr *nb, size_t nent) {
  if (nent <= nb->entcap) return SF_OK;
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
    return SF_ERROR(SF_ENOMEM, "out of memory (neighbour list, %zu entries)", cap);
  }
  nb->entcap = cap;
  return SF_OK;
}

sf_status sf_nbr_list_build(sf_nbr *nb, const sf_particles *p) {
  const size_t n = p->n;
  SF_CHECK(sf_nbr_grow((void **)&nb->off, &nb->offcap, n + 1, sizeof(int32_t)));
  int32_t *off = nb->off;
  off[0] = 0;
  const size_t nchunk = (n + SF_NBR_CHUNK - 1) / SF_NBR_CHUNK;
  SF_CHECK(chunks_reserve(nb, nchunk));
  const int failed = list_chunks(nb, p, n, nchunk);
  /* the packed positions are dead from here (they may alias the spring array) */
  if (nb->spos_owned) sf_free(nb->spos);
  nb->spos = NULL;
  nb->spos_owned = 0;
  for (int b = 0; b < nb->nspec; b++) nb->sg[b].pos = NULL;
  if (failed) return SF_ERROR(SF_ENOMEM, "out of memory (neighbour list chunks)");
  for (size_t i = 0; i < n; i++) off[i + 1] += off[i];
  const size_t nent = (size_t)off[n];
  SF_CHECK(entries_reserve(nb, nent));
  nb->nent = nent;
#pragma omp parallel for schedule(dynamic, 1) if (n >= SF_PAR_MIN)
  for (size_t ch = 0; ch < nchunk; ch++) {
    const sf_nbr_chunk *c = &nb->chunks[ch];
    const size_t ia = ch * SF_NBR_CHUNK;
    const size_t k0 = (size_t)off[ia];
    if (c->n == 0) continue; /* nothing listed (nb->jl may still be NULL: memcpy(NULL, ..., 0) is UB) */
    memcpy(nb->jl + k0, c->j, c->n * sizeof(uint32_t));
    memset(nb->hist + 3 * k0, 0, 3 * c->n * sizeof(double));
    memset(nb->tflag + k0, 0, c->n);
    const size_t ib = ia + SF_NBR_CHUNK < n ? ia + SF_NBR_CHUNK : n;
    sf_nbr_list_owners(nb, p, ia, ib);
  }
  if (nb->have_ht) SF_CHECK(sf_nbr_history_carry(nb, n));
  return SF_OK;
}
