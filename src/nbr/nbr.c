/* Neighbour search for the DEM: linked cells, per-species stencils, a half Verlet list with a
 * skin, contact history carried across rebuilds, and the x-slabs of the race-free force loop.
 * This file holds the state's lifecycle, the two calls of a rebuild and their phases in
 * order, and the views the force loop reads.
 *
 * Algorithm (one rebuild, called when a particle has moved more than its half-skin since the
 * last build, skin/2 unless it is fast (nbr_adaptive.c), or when particles were added; the
 * particle store wraps periodic positions first):
 *  sf_nbr_sort
 *  1. The tangential springs of the old list are compacted into small tables indexed by old
 *     particle index (nbr_history.c).
 *  2. Grids from the largest radius of each species present; the sort grid's edge is the
 *     smallest species' self cutoff 2 r_max + skin (nbr_cells.c).
 *  3. Every species pair gets its stencil and a side that lists it (nbr_stencil.c); the
 *     particles are counting-sorted by cell in x-major order, those outside a non-periodic
 *     side of the box dropped (nbr_cells.c). The particle store then applies the permutation.
 *  sf_nbr_build
 *  4. The half-skins of the adaptive skin and the fast particles (nbr_adaptive.c); per-species
 *     cell lists of the other particles with packed float positions, and the x-slabs
 *     (nbr_cells.c).
 *  5. The half list in one parallel pass over fixed chunks (nbr_list.c; one particle's row
 *     walk in nbr_list_one.h with the candidate scan of nbr_scan_scalar.c,
 *     nbr_scan_avx2.c or nbr_scan_avx512.c; a fast particle lists its own pairs,
 *     nbr_adaptive.c), each spring carried over through the sort permutation (nbr_history.c).
 *  6. The wall candidate list and its springs (nbr_walls.c).
 * Between builds, a step with few particles beyond their half-skins re-lists those in place
 * (nbr_relist.c: extra pair and wall lists, emptied by the next sort once their springs are in
 * the history tables). The checkpoint section of this state is nbr_checkpoint.c.
 *
 * Slabs: x is cut into nslab slabs at least one stencil reach wide, so a pair's particles lie
 * in the same or adjacent slabs; slabs with equal s mod 3 can then be processed concurrently
 * without write conflicts (src/dem/forces.c). nslab depends on geometry only, never on the
 * thread count, which makes forces bitwise independent of the number of threads.
 *
 * References: Allen & Tildesley, Computer Simulation of Liquids (cells, Verlet lists);
 * LAMMPS neighbor multi (in 't Veld et al., Comput. Phys. Commun. 179, 320 (2008)). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "nbr_internal.h"

sf_status sf_nbr_create(sf_nbr **out, double skin) {
  sf_nbr *nb = calloc(1, sizeof *nb);
  if (!nb) return SF_ERROR(SF_ENOMEM, "out of memory");
  nb->skin = skin;
  nb->nslab = 1;
  nb->max_excess = -HUGE_VAL;
  sf_nbr_set_fast(nb, 0.0, 1.0);
  *out = nb;
  return SF_OK;
}

void sf_nbr_set_skin(sf_nbr *nb, double skin) {
  nb->skin = skin;
  sf_nbr_set_fast(nb, nb->fast_v, 1.0 + nb->qmax / 16.0);
}

void sf_nbr_destroy(sf_nbr **pnb) {
  if (!pnb || !*pnb) return;
  sf_nbr *nb = *pnb;
  sf_nbr_history_free(nb);
  sf_nbr_relist_free(nb);
  sf_free(nb->cell_start);
  sf_free(nb->key);
  sf_free(nb->perm);
  for (int a = 0; a < SF_MAX_SPECIES; a++)
    for (int b = 0; b < SF_MAX_SPECIES; b++) {
      free(nb->st[a][b]);
      free(nb->row[a][b]);
    }
  sf_free(nb->off);
  sf_free(nb->jl);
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
  sf_free(nb->q);
  sf_free(nb->fast);
  sf_free(nb->fidx);
  sf_free(nb->fpos);
  sf_free(nb->fg.start);
  if (nb->spos_owned) sf_free(nb->spos);
  for (size_t c = 0; c < nb->nchunkcap; c++) free(nb->chunks[c].j);
  free(nb->chunks);
  for (int a = 0; a < SF_MAX_SPECIES; a++) sf_free(nb->sg[a].start);
  free(nb);
  *pnb = NULL;
}

/* Bytes held, counting the particle store's permutation scratch of a build (8 per particle,
 * a peak of every rebuild) with the sort arrays. */
size_t sf_nbr_bytes(const sf_nbr *nb) {
  if (!nb) return 0;
  size_t b = nb->keycap * sizeof(int32_t) + nb->pcap * (4 + 4 + 8) + nb->offcap * 4 + nb->sidxcap * 4;
  for (int a = 0; a < SF_MAX_SPECIES; a++) b += nb->sg[a].startcap * 4;
  const size_t sp = 3 * sizeof(sf_spring);
  b += nb->jlcap * 4 + nb->entcap * (sp + 1) + nb->wcap * (4 + 1 + sp);
  b += (size_t)nb->slabcap * (8 + 16 + SF_MAX_WALLS * 24);
  b += nb->qcap + nb->fastcap * 4 + nb->fidxcap * 4 + nb->fposcap * 16 + nb->fg.startcap * 4;
  b += sf_nbr_history_bytes(nb); /* the spring tables of a rebuild, kept between rebuilds */
  if (nb->rl) /* the re-listing's arrays (nbr_relist.c), once used */
    b += SF_NBR_RELIST_PARTICLES * 12 + (SF_NBR_RELIST_ENTRIES + 4) * (4 + 4 + 4 + 1 + sp) +
         SF_NBR_RELIST_WALLS * (4 + 4 + 1 + sp) + nb->rslotcap * 4 + nb->rg.startcap * 4 + nb->ridxcap * 4;
  return b;
}

sf_status sf_nbr_grow(void **p, size_t *cap, size_t n, size_t size) {
  if (n <= *cap && *p) return SF_OK;
  size_t nc = n + n / 8 + 64;
  void *q = sf_calloc(nc, size);
  if (!q) return SF_ERROR(SF_ENOMEM, "out of memory (neighbour arrays, %zu elements)", nc);
  sf_free(*p);
  *p = q;
  *cap = nc;
  return SF_OK;
}

sf_status sf_nbr_sort(sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, sf_nbr_order *ord) {
  const size_t nold = p->n;
  nb->sorted = 0;
  if (nold > SF_NBR_MAX_PARTICLES)
    return SF_ERROR(SF_EINVAL, "too many particles (%zu, at most %zu)", nold, SF_NBR_MAX_PARTICLES);
  if (box->nspecies < 1 || box->nspecies > SF_MAX_SPECIES)
    return SF_ERROR(SF_EINVAL, "neighbour search: %d species (1 to %d)", box->nspecies, SF_MAX_SPECIES);
  SF_CHECK(sf_nbr_history_save(nb, nold));
  sf_nbr_relist_reset(nb); /* the re-listed pairs' springs are in the tables now */
  nb->nspec = box->nspecies;
  size_t spcount[SF_MAX_SPECIES] = {0};
  sf_status st = sf_nbr_grids(nb, p, box, spcount);
  if (st == SF_OK) st = sf_nbr_stencils(nb, spcount);
  if (st == SF_OK) st = sf_nbr_order_cells(nb, p, box, ord);
  if (st != SF_OK) {
    sf_nbr_history_drop(nb);
    return st;
  }
  nb->sorted = 1;
  nb->nsorted = ord->n;
  /* the springs are in the tables now: the old spring array is free until the build */
  ord->scratch = nb->hist && 3 * nb->entcap * sizeof(sf_spring) >= 8 * ord->n ? (void *)nb->hist : NULL;
  return SF_OK;
}

sf_status sf_nbr_build(sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, const sf_wall *walls, int nwalls) {
  if (!nb->sorted || p->n != nb->nsorted) {
    sf_nbr_history_drop(nb);
    return SF_ERROR(SF_EINVAL, "sf_nbr_build: the particles are not in the order of the last sf_nbr_sort");
  }
  nb->sorted = 0;
  const size_t n = p->n;
  sf_status st = sf_nbr_half_skins(nb, p);
  if (st == SF_OK) st = sf_nbr_species_cells(nb, p);
  if (st == SF_OK) st = sf_nbr_slabs_build(nb, n);
  if (st == SF_OK) st = sf_nbr_list_build(nb, p);
  if (st == SF_OK) {
    for (int d = 0; d < 27; d++) {
      const int w[3] = {d / 9 - 1, (d / 3) % 3 - 1, d % 3 - 1};
      for (int e = 0; e < 3; e++) nb->shift[d][e] = w[e] * (box->hi[e] - box->lo[e]);
    }
    nb->periodic = box->periodic[0] || box->periodic[1] || box->periodic[2];
    st = sf_nbr_walls_build(nb, p, walls, nwalls);
  }
  if (st == SF_OK) {
    nb->max_excess = -HUGE_VAL;
    nb->nbuilt = n;
  }
  sf_nbr_history_drop(nb);
  return st;
}

sf_nbr_list sf_nbr_pairs(sf_nbr *nb) {
  return (sf_nbr_list){.n = nb->nbuilt,
                       .nent = nb->nent,
                       .off = nb->off,
                       .jl = nb->jl,
                       .li = NULL, /* the owner of an entry is its row */
                       .hist = nb->hist,
                       .tflag = nb->tflag,
                       .shift = (const double(*)[3])nb->shift,
                       .periodic = nb->periodic};
}

sf_nbr_wlist sf_nbr_wall_list(sf_nbr *nb) {
  return (sf_nbr_wlist){.n = nb->nw, .wi = nb->wi, .ww = nb->ww, .wh = nb->wh};
}

sf_nbr_slabs sf_nbr_slab_view(sf_nbr *nb) {
  return (sf_nbr_slabs){.n = nb->nslab,
                        .start = nb->slab_start,
                        .wstart = nb->wslab_start,
                        .contacts = nb->slab_contacts,
                        .wcontacts = nb->slab_wcontacts,
                        .wallf = nb->slab_wallf};
}

size_t sf_nbr_nbuilt(const sf_nbr *nb) {
  return nb->nbuilt;
}
size_t sf_nbr_entries(const sf_nbr *nb) {
  return nb->nent;
}
int sf_nbr_expired(const sf_nbr *nb) {
  return nb->max_excess > 0.0;
}
void sf_nbr_note_excess(sf_nbr *nb, double e) {
  if (e > nb->max_excess) nb->max_excess = e;
}
