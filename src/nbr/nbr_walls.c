/* The wall candidate list of a neighbour rebuild (phase 6 of src/nbr/nbr.c): every particle
 * within r + skin in front of a wall (and, for a bounded wall, within skin of its rectangle)
 * is a candidate; fixed particles never are. The tests run in parallel into a bit per wall
 * and particle (in the dead sort keys), the list is then written in particle order with the
 * slab boundaries of the force loop, and each entry's spring is carried over through the
 * sort permutation. */
#include <math.h>

#include "nbr_internal.h"

/* Room for nw wall entries (contents not kept). */
static sf_status walls_reserve(sf_nbr *nb, size_t nw) {
  if (nw <= nb->wcap && nb->wi) return SF_OK;
  size_t cap = nw + nw / 4 + 64;
  sf_free(nb->wi);
  sf_free(nb->ww);
  sf_free(nb->wh);
  nb->wi = sf_calloc(cap, sizeof(int32_t));
  nb->ww = sf_calloc(cap, 1);
  nb->wh = sf_calloc(3 * cap, sizeof(sf_spring));
  if (!nb->wi || !nb->ww || !nb->wh) {
    nb->wcap = 0;
    nb->nw = 0;
    return SF_ERROR(SF_ENOMEM, "out of memory (wall list)");
  }
  nb->wcap = cap;
  return SF_OK;
}

sf_status sf_nbr_walls_build(sf_nbr *nb, const sf_particles *p, const sf_wall *walls, int nwalls) {
  const size_t n = p->n;
  const double skin = nb->skin;
  size_t nw = 0;
  uint32_t *restrict wbits = nb->key;
#pragma omp parallel for schedule(static) reduction(+ : nw) if (n >= SF_PAR_MIN)
  for (size_t i = 0; i < n; i++) {
    uint32_t bits = 0;
    if (!(p->flags[i] & SF_PFLAG_FIXED))
      for (int w = 0; w < nwalls; w++)
        bits |= (uint32_t)sf_nbr_wall_candidate(&walls[w], p, i, skin * (1.0 + nb->q[i] / 16.0)) << w;
    wbits[i] = bits;
    nw += (size_t)__builtin_popcount(bits);
  }
  SF_CHECK(walls_reserve(nb, nw));
  size_t k = 0;
  int s = 0;
  for (size_t i = 0; i < n; i++) {
    while (s < nb->nslab && (size_t)nb->slab_start[s] <= i) nb->wslab_start[s++] = (int32_t)k;
    if (!wbits[i]) continue;
    for (int w = 0; w < nwalls; w++) {
      if (!(wbits[i] >> w & 1u)) continue;
      nb->wi[k] = (int32_t)i;
      nb->ww[k] = (uint8_t)w;
      sf_spring *h = nb->wh + 3 * k;
      h[0] = h[1] = h[2] = 0.0f;
      if (nb->have_ht) sf_nbr_htab_find(&nb->wt, nb->perm[i], w, h);
      k++;
    }
  }
  while (s <= nb->nslab) nb->wslab_start[s++] = (int32_t)k;
  nb->nw = k;
  return SF_OK;
}
