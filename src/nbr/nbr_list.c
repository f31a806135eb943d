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
 * One pass: fixed chunks of SF_NBR_CHUNK particles (independent of the thread count) list in
 * parallel, each into its own region of the list's array, sized from what the chunk listed at
 * the last build (the old list is dead by then: its springs are in the tables of
 * nbr_history.c); a prefix sum gives the offsets and one pass moves the regions' entries to
 * the front, in order. A chunk that outgrows its region continues in a buffer of its own
 * (rare; the result is the same). Regions instead of a second, persistent copy of the list in
 * per-chunk buffers save about 4 bytes per list entry of resident memory. The springs are
 * carried afterwards (nbr_history.c). An entry stores its partner and image code only: its
 * owner is its row, its species pair follows from the two particles. */
#include <stdlib.h>
#include <string.h>

#include "nbr_internal.h"

/* Chunk records for nchunk chunks (the new ones with no count of a last build). */
static sf_status chunks_reserve(sf_nbr *nb, size_t nchunk) {
  if (nchunk <= nb->nchunkcap) return SF_OK;
  sf_nbr_chunk *c = realloc(nb->chunks, nchunk * sizeof *c);
  if (!c) return SF_ERROR(SF_ENOMEM, "out of memory (list chunks)");
  memset(c + nb->nchunkcap, 0, (nchunk - nb->nchunkcap) * sizeof *c);
  nb->chunks = c;
  nb->nchunkcap = nchunk;
  return SF_OK;
}

/* Each chunk's region in jl: room for what it listed at the last build, or for the last
 * build's mean entries per particle, whichever is more, plus 1/16 and 64 entries (the first
 * build has no counts: its chunks spill, and jl gets the size of the list); jl sized to hold them all. Its contents are
 * dead here: the springs' tables hold the old pairs. sf_calloc touches every page it gives, so each slot of spare room
 * is resident memory: a chunk that outgrows its region spills (list_chunks), which is rare
 * and costs one copy. */
static sf_status chunk_regions(sf_nbr *nb, size_t n, size_t nchunk) {
  const double mean = nb->nbuilt > 0 ? (double)nb->nent / (double)nb->nbuilt : 0.0;
  size_t start = 0;
  for (size_t ch = 0; ch < nchunk; ch++) {
    sf_nbr_chunk *c = &nb->chunks[ch];
    const size_t np = ch * SF_NBR_CHUNK + SF_NBR_CHUNK < n ? SF_NBR_CHUNK : n - ch * SF_NBR_CHUNK;
    const size_t est = (size_t)(mean * (double)np) > c->n ? (size_t)(mean * (double)np) : c->n;
    c->start = start;
    c->room = est + est / 16 + 64;
    start += c->room;
  }
  if (nb->jl && start <= nb->jlcap && nb->jlcap <= start + start / 4) return SF_OK;
  /* grown, or shrunk when a quarter would be spare (the first build's guess, a heap that
   * emptied) */
  const size_t cap = start + start / 16 + 64;
  sf_free(nb->jl); /* first: the old and the new array are never resident together */
  nb->jl = sf_calloc(cap, sizeof(uint32_t));
  nb->jlcap = nb->jl ? cap : 0;
  return nb->jl ? SF_OK : SF_ERROR(SF_ENOMEM, "out of memory (neighbour list, %zu entries)", cap);
}

/* List every chunk into its region (off[i + 1] = the count of particle i). A chunk whose
 * region is full goes on in a buffer of its own (c->j); 1 when such a buffer could not grow. */
static int list_chunks(sf_nbr *nb, const sf_particles *p, size_t n, size_t nchunk) {
  int32_t *off = nb->off;
  int failed = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(| : failed) if (n >= SF_PAR_MIN)
  for (size_t ch = 0; ch < nchunk; ch++) {
    sf_nbr_chunk *c = &nb->chunks[ch];
    const size_t ia = ch * SF_NBR_CHUNK, ib = ia + SF_NBR_CHUNK < n ? ia + SF_NBR_CHUNK : n;
    uint32_t *buf = nb->jl + c->start;
    size_t cap = c->room, used = 0;
    int own = 0;
    for (size_t i = ia; i < ib && !failed; i++) {
      for (;;) {
        const int32_t room = (int32_t)(cap - used);
        const int32_t m =
            nb->q[i] ? sf_nbr_list_fast(nb, p, i, buf + used, room) : sf_nbr_list_one(nb, p, i, buf + used, room);
        if (m <= room) {
          off[i + 1] = m;
          used += (size_t)m;
          break;
        }
        const size_t nc = (cap + (size_t)m) * 5 / 4 + 1024;
        uint32_t *q = own ? realloc(buf, nc * sizeof(uint32_t)) : malloc(nc * sizeof(uint32_t));
        if (!q) {
          failed = 1;
          break;
        }
        if (!own) memcpy(q, buf, used * sizeof(uint32_t));
        buf = q;
        cap = nc;
        own = 1;
      }
    }
    c->n = used;
    c->j = own ? buf : NULL;
    c->cap = own ? cap : 0;
  }
  return failed;
}

/* The chunks' buffers of their own freed (NULL between builds). */
static void chunks_release(sf_nbr *nb, size_t nchunk) {
  for (size_t ch = 0; ch < nchunk; ch++) {
    free(nb->chunks[ch].j);
    nb->chunks[ch].j = NULL;
    nb->chunks[ch].cap = 0;
  }
}

/* The chunks' entries moved to the front of jl in chunk order: to the left within jl when
 * every chunk kept to its region (a chunk starts at or after where its entries go); else all
 * through buffers of their own first. */
static sf_status chunks_gather(sf_nbr *nb, size_t nchunk, size_t nent) {
  int spilled = 0;
  for (size_t ch = 0; ch < nchunk; ch++) spilled |= nb->chunks[ch].j != NULL;
  if (!spilled) {
    for (size_t ch = 0; ch < nchunk; ch++) {
      const sf_nbr_chunk *c = &nb->chunks[ch];
      const size_t k0 = (size_t)nb->off[ch * SF_NBR_CHUNK];
      if (c->n > 0 && k0 != c->start) memmove(nb->jl + k0, nb->jl + c->start, c->n * sizeof(uint32_t));
    }
    return SF_OK;
  }
  sf_status st = SF_OK;
  for (size_t ch = 0; ch < nchunk && st == SF_OK; ch++) {
    sf_nbr_chunk *c = &nb->chunks[ch];
    if (c->j || c->n == 0) continue;
    c->j = malloc(c->n * sizeof(uint32_t));
    if (!c->j)
      st = SF_ERROR(SF_ENOMEM, "out of memory (neighbour list chunks)");
    else
      memcpy(c->j, nb->jl + c->start, c->n * sizeof(uint32_t));
  }
  if (st == SF_OK) st = sf_nbr_grow((void **)&nb->jl, &nb->jlcap, nent > 0 ? nent : 1, sizeof(uint32_t));
  for (size_t ch = 0; ch < nchunk && st == SF_OK; ch++) {
    const sf_nbr_chunk *c = &nb->chunks[ch];
    if (c->j) memcpy(nb->jl + nb->off[ch * SF_NBR_CHUNK], c->j, c->n * sizeof(uint32_t));
  }
  chunks_release(nb, nchunk);
  return st;
}

/* Room for nent entries in the springs and contact flags (contents not kept). */
static sf_status entries_reserve(sf_nbr *nb, size_t nent) {
  if (nent <= nb->entcap && nb->hist) return SF_OK;
  size_t cap = nent + nent / 32 + 256;
  sf_free(nb->hist);
  sf_free(nb->tflag);
  nb->hist = sf_calloc(3 * cap, sizeof(sf_spring));
  nb->tflag = sf_calloc(cap, 1);
  if (!nb->hist || !nb->tflag) {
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
  SF_CHECK(chunk_regions(nb, n, nchunk));
  const int failed = list_chunks(nb, p, n, nchunk);
  /* the packed positions are dead from here (they may alias the spring array) */
  if (nb->spos_owned) sf_free(nb->spos);
  nb->spos = NULL;
  nb->spos_owned = 0;
  for (int b = 0; b < nb->nspec; b++) nb->sg[b].pos = NULL;
  for (size_t i = 0; i < n; i++) off[i + 1] += off[i];
  const size_t nent = (size_t)off[n];
  sf_status st = failed ? SF_ERROR(SF_ENOMEM, "out of memory (neighbour list chunks)") : SF_OK;
  if (st == SF_OK) st = chunks_gather(nb, nchunk, nent);
  if (st == SF_OK) st = entries_reserve(nb, nent);
  if (st != SF_OK) {
    chunks_release(nb, nchunk);
    nb->nent = 0;
    return st;
  }
  nb->nent = nent;
#pragma omp parallel for schedule(dynamic, 1) if (n >= SF_PAR_MIN)
  for (size_t ch = 0; ch < nchunk; ch++) {
    const size_t ia = ch * SF_NBR_CHUNK;
    const size_t k0 = (size_t)off[ia], kn = nb->chunks[ch].n;
    if (kn == 0) continue; /* nothing listed (the arrays may still be NULL: memset(NULL, 0, 0) is UB) */
    memset(nb->hist + 3 * k0, 0, 3 * kn * sizeof(sf_spring));
    memset(nb->tflag + k0, 0, kn);
  }
  if (nb->have_ht) SF_CHECK(sf_nbr_history_carry(nb, n));
  return SF_OK;
}
