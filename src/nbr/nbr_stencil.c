/* Stencils of a neighbour rebuild: for every species pair (a, b) the cells of b's grid whose
 * box distance from a's home cell is within r_max,a + r_max,b + skin (LAMMPS' "neighbor multi"
 * idea), and which side lists the pair (phase 3 of src/nbr/nbr.c).
 *
 * Same-species pairs use a half stencil (offsets lexicographically after (0,0,0)) plus the
 * home cell with j > i. A cross-species pair is listed from one side only: the cheaper one,
 * estimated as searchers x stencil cells x (1 + particles per cell of the other grid) -- a
 * rare large species searching a fine grid beats every small particle visiting coarse cells.
 * Each stencil is also stored as z-rows (ox, oy, oz_lo, oz_hi): the cells of a row are
 * consecutive in the x-major cell order, so a row's candidates are one contiguous range of
 * the sorted grid. The slab width is the largest pair cutoff in sort-grid cells.
 *
 * Reference: in 't Veld, Plimpton & Grest, Comput. Phys. Commun. 179, 320 (2008). */
#include <math.h>
#include <stdlib.h>

#include "nbr_internal.h"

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
  /* the same cells as z-rows. A half stencil's first row also takes the home cell
   * (oz_lo = 0), which the list scan lists first. */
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

/* The stencils of the pair (a <= b), and which species searches: *sa lists from its side in
 * the grid of *sb. */
static sf_status pair_stencils(sf_nbr *nb, int a, int b, double cut, const size_t spcount[], int *sa, int *sb) {
  *sa = a;
  *sb = b;
  if (a == b) return make_stencil(nb, a, a, cut, nb->sg[a].h, 1);
  SF_CHECK(make_stencil(nb, a, b, cut, nb->sg[b].h, 0));
  SF_CHECK(make_stencil(nb, b, a, cut, nb->sg[a].h, 0));
  const double ca = (double)nb->sg[a].nc[0] * nb->sg[a].nc[1] * nb->sg[a].nc[2];
  const double cb = (double)nb->sg[b].nc[0] * nb->sg[b].nc[1] * nb->sg[b].nc[2];
  const double cost_ab = (double)spcount[a] * nb->nst[a][b] * (1.0 + (double)spcount[b] / cb);
  const double cost_ba = (double)spcount[b] * nb->nst[b][a] * (1.0 + (double)spcount[a] / ca);
  if (cost_ba < cost_ab) {
    *sa = b;
    *sb = a;
  }
  nb->nst[*sb][*sa] = 0;
  return SF_OK;
}

sf_status sf_nbr_stencils(sf_nbr *nb, const size_t spcount[SF_MAX_SPECIES]) {
  const int ns = nb->nspec;
  const sf_grid *g = &nb->g;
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
      int sa, sb; /* searcher species, grid species */
      SF_CHECK(pair_stencils(nb, a, b, cut, spcount, &sa, &sb));
      nb->search[sa][sb] = 1;
      for (int d = 0; d < 3; d++) {
        const int R = (int)ceil(cut / nb->sg[sb].h[d]);
        if (g->per[d] && nb->sg[sb].nc[d] < 2 * R + 1)
          return SF_ERROR(SF_EINVAL,
                          "periodic box too short along %c: %.6g m, need at least %.6g m for particles of "
                          "radius %.6g and %.6g m with skin %.6g m",
                          "xyz"[d], g -> L[d], (2 * R + 1) * nb -> sg[sb].h[d], nb->rmax[a], nb->rmax[b], nb->skin);
      }
    }
  /* slab width in sort-grid cells: at least the largest pair cutoff, a fast particle's included
   * (two fast particles: r_i + r_j + h_i + h_j, nbr_adaptive.c) */
  const double rmax = sf_nbr_rmax_all(nb);
  if (nb->qmax > 0) cutmax = fmax(cutmax, 2.0 * rmax + sf_nbr_fast_reach(nb) + nb->fmargin);
  nb->reachx = (int)ceil(cutmax / g->h[0]);
  if (nb->reachx < 1) nb->reachx = 1;
  return SF_OK;
}
