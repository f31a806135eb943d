/* Neighbour search for the DEM: linked cells, per-species stencils, a half Verlet list with a
 * skin, contact history carried across rebuilds, and the x-slabs of the race-free force loop.
 * This file holds the state's lifecycle, the two calls of a rebuild and their phases in
 * order, the views the force loop reads, and the free-space query of the heap feed.
 *
 * Algorithm (one rebuild, called when the largest displacement since the last build exceeds
 * skin/2, or when particles were added; the particle store wraps periodic positions first):
 *  sf_nbr_sort
 *  1. The tangential springs of the old list are compacted into small tables indexed by old
 *     particle index (nbr_history.c).
 *  2. Grids from the largest radius of each species present; the sort grid's edge is the
 *     smallest species' self cutoff 2 r_max + skin (nbr_cells.c).
 *  3. Every species pair gets its stencil and a side that lists it (nbr_stencil.c); the
 *     particles are counting-sorted by cell in x-major order, those outside a non-periodic
 *     side of the box dropped (nbr_cells.c). The particle store then applies the permutation.
 *  sf_nbr_build
 *  4. Per-species cell lists with packed float positions, and the x-slabs (nbr_cells.c).
 *  5. The half list in one parallel pass over fixed chunks (nbr_list.c; one particle's row
 *     walk in nbr_list_one.h with the candidate scan of nbr_scan_scalar.c,
 *     nbr_scan_avx2.c or nbr_scan_avx512.c), each spring carried over through the sort
 *     permutation (nbr_history.c).
 *  6. The wall candidate list and its springs (nbr_walls.c).
 * The checkpoint section of this state is nbr_checkpoint.c.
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
  *out = nb;
  return SF_OK;
}

void sf_nbr_set_skin(sf_nbr *nb, double skin) {
  nb->skin = skin;
}

void sf_nbr_destroy(sf_nbr **pnb) {
  if (!pnb || !*pnb) return;
  sf_nbr *nb = *pnb;
  sf_nbr_history_free(nb);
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

/* Bytes held, counting the particle store's permutation scratch of a build (8 per particle,
 * a peak of every rebuild) with the sort arrays. */
size_t sf_nbr_bytes(const sf_nbr *nb) {
  if (!nb) return 0;
  size_t b = nb->keycap * sizeof(int32_t) + nb->pcap * (4 + 4 + 8) + nb->offcap * 4 + nb->sidxcap * 4;
  for (int a = 0; a < SF_MAX_SPECIES; a++) b += nb->sg[a].startcap * 4;
  b += nb->entcap * (4 + 4 + 1 + 24 + 1) + nb->wcap * (4 + 1 + 24);
  for (size_t c = 0; c < nb->nchunkcap; c++) b += nb->chunks[c].cap * 4;
  b += (size_t)nb->slabcap * (8 + 16 + SF_MAX_WALLS * 24);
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
  nb->nspec = box->nspecies;
  size_t spcount[SF_MAX_SPECIES] = {0};
  sf_status st = sf_nbr_grids(nb, p, box, spcount);
  if (st == SF_OK) st = sf_nbr_stencils(nb, spcount);
  if (st == SF_OK) st = sf_nbr_order_cells(nb, p, box, ord);
  if (st != SF_OK) {
    sf_nbr_history_free(nb);
    return st;
  }
  nb->sorted = 1;
  nb->nsorted = ord->n;
  return SF_OK;
}

sf_status sf_nbr_build(sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, const sf_wall *walls, int nwalls) {
  if (!nb->sorted || p->n != nb->nsorted) {
    sf_nbr_history_free(nb);
    return SF_ERROR(SF_EINVAL, "sf_nbr_build: the particles are not in the order of the last sf_nbr_sort");
  }
  nb->sorted = 0;
  const size_t n = p->n;
  sf_status st = sf_nbr_species_cells(nb, p);
  if (st == SF_OK) st = sf_nbr_slabs_build(nb, n);
  if (st == SF_OK) st = sf_nbr_list_build(nb, p);
  if (st == SF_OK) {
    for (int d = 0; d < 27; d++) {
      const int w[3] = {d / 9 - 1, (d / 3) % 3 - 1, d % 3 - 1};
      for (int e = 0; e < 3; e++) nb->shift[d][e] = w[e] * (box->hi[e] - box->lo[e]);
    }
    st = sf_nbr_walls_build(nb, p, walls, nwalls);
  }
  if (st == SF_OK) {
    nb->max_disp2 = 0.0;
    nb->nbuilt = n;
  }
  sf_nbr_history_free(nb);
  return st;
}

sf_nbr_list sf_nbr_pairs(sf_nbr *nb) {
  return (sf_nbr_list){.n = nb->nbuilt,
                       .nent = nb->nent,
                       .off = nb->off,
                       .jl = nb->jl,
                       .li = nb->li,
                       .lp = nb->lp,
                       .hist = nb->hist,
                       .tflag = nb->tflag,
                       .shift = (const double(*)[3])nb->shift};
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
double sf_nbr_max_disp2(const sf_nbr *nb) {
  return nb->max_disp2;
}
void sf_nbr_note_disp2(sf_nbr *nb, double d2) {
  if (d2 > nb->max_disp2) nb->max_disp2 = d2;
}

/* Minimum-image difference along an axis. */
static inline double min_image(double d, int per, double L) {
  return per ? d - L * nearbyint(d / L) : d;
}

int sf_nbr_is_clear(const sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, const sf_wall *walls, int nwalls,
                    const double x[3], double r, double clearance) {
  double L[3];
  for (int d = 0; d < 3; d++) L[d] = box->hi[d] - box->lo[d];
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
  /* particles added since the last build are not in the grids */
  for (size_t j = nb ? nb->nbuilt : 0; j < p->n; j++) {
    const double dx = min_image(x[0] - p->x[j], box->periodic[0], L[0]);
    const double dy = min_image(x[1] - p->y[j], box->periodic[1], L[1]);
    const double dz = min_image(x[2] - p->z[j], box->periodic[2], L[2]);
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
      if (box->periodic[d]) {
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
            const double dx = min_image(x[0] - p->x[j], box->periodic[0], L[0]);
            const double dy = min_image(x[1] - p->y[j], box->periodic[1], L[1]);
            const double dz = min_image(x[2] - p->z[j], box->periodic[2], L[2]);
            const double c = r + p->r[j] + clearance;
            if (dx * dx + dy * dy + dz * dz < c * c) return 0;
          }
        }
  }
  return 1;
}

int sf_nbr_is_free(const sf_sim *sim, const double x[3], double r, double clearance) {
  sf_nbr_box box = {.nspecies = sim->nspecies};
  for (int d = 0; d < 3; d++) {
    box.lo[d] = sim->lo[d];
    box.hi[d] = sim->hi[d];
    box.periodic[d] = sim->periodic[d];
  }
  return sf_nbr_is_clear(sim->nbr, &sim->p, &box, sim->walls, sim->nwalls, x, r, clearance);
}
