/* Cells of a neighbour rebuild: the grids, the sort by cell, the per-species cell lists and
 * the x-slabs (phases 2-3 of src/nbr/nbr.c).
 *
 * Grids: one sort grid covers the box on periodic axes and only the particles' extent on the
 * others (a tall heap box is mostly empty: fewer, fuller cells); its edge is the smallest
 * species' self cutoff 2 r_max + skin, so wide size ratios do not fill every cell with small
 * particles. Each species also has its own grid with edge 2 r_max + skin of that species,
 * which its stencils walk. A grid with more than 8 cells per particle is coarsened by 1.25x.
 * The extent and the largest radius of each species come from one parallel pass (reductions).
 *
 * Sort: keys in parallel (cells in x-major order, so memory order follows space and each
 * x-slab is a contiguous index range), then a serial histogram and a stable counting scatter
 * into the permutation new -> old; particles outside a non-periodic side of the box get the
 * key past the last cell and are dropped. The particle store applies the permutation itself
 * (src/dem/particles.c).
 *
 * Species cell lists: every species grid's particles are counting-sorted by cell into one
 * index array (sidx), with their positions and radii packed as floats (spos) for the list
 * scan; the packed copy lives only during the build and borrows the dead spring array when
 * it is large enough.
 *
 * Slabs: x is cut into nslab slabs at least one stencil reach wide, so a pair's particles lie
 * in the same or adjacent slabs; nslab depends on geometry only, never on the thread count.
 *
 * References: Allen & Tildesley, Computer Simulation of Liquids (linked cells). */
#include <float.h>
#include <math.h>
#include <string.h>

#include "nbr_internal.h"

/* Cell counts of a grid of edge h over the extent Lg, at most 8 cells per particle (the sort
 * grid also caps cells x species below 2^30); returns the edge used. */
static double grid_cells(const double Lg[3], double h, size_t npart, int nspec, int nc[3]) {
  for (;;) {
    size_t ncell = 1;
    for (int d = 0; d < 3; d++) {
      int m = (int)floor(Lg[d] / h);
      if (m < 1) m = 1;
      if (m > 1 << 20) m = 1 << 20;
      nc[d] = m;
      ncell *= (size_t)m;
    }
    if (ncell <= 8 * npart + 4096 && (nspec == 0 || ncell * (size_t)nspec < (1u << 30))) return h;
    h *= 1.25;
  }
}

sf_status sf_nbr_grids(sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, size_t spcount[SF_MAX_SPECIES]) {
  const size_t nold = p->n;
  const int ns = nb->nspec;
  const double *pos[3] = {p->x, p->y, p->z};
  double L[3];
  for (int d = 0; d < 3; d++) L[d] = box->hi[d] - box->lo[d];
  /* in one parallel pass: the largest radius and the count of each species present, and the
   * particles' extent on every axis (min and max are exact in any order; a NaN is skipped, as
   * fmin and fmax skip it) */
  double rm[SF_MAX_SPECIES] = {0.0}, mn3[3] = {INFINITY, INFINITY, INFINITY},
         mx3[3] = {-INFINITY, -INFINITY, -INFINITY};
  size_t cnt[SF_MAX_SPECIES] = {0};
  const double *restrict r = p->r;
  const uint8_t *restrict spc = p->species;
#pragma omp parallel for schedule(static) if (nold >= SF_PAR_MIN) reduction(max : rm[:SF_MAX_SPECIES], mx3[:3]) \
    reduction(min : mn3[:3]) reduction(+ : cnt[:SF_MAX_SPECIES])
  for (size_t i = 0; i < nold; i++) {
    if (r[i] > rm[spc[i]]) rm[spc[i]] = r[i];
    cnt[spc[i]]++;
    for (int d = 0; d < 3; d++) {
      const double v = pos[d][i];
      if (v < mn3[d]) mn3[d] = v;
      if (v > mx3[d]) mx3[d] = v;
    }
  }
  for (int a = 0; a < SF_MAX_SPECIES; a++) {
    nb->rmax[a] = rm[a];
    spcount[a] += cnt[a];
  }
  /* the box on periodic axes, the particles' extent on the others */
  double Lg[3], glo[3];
  for (int d = 0; d < 3; d++) {
    glo[d] = box->lo[d];
    Lg[d] = L[d];
    if (box->periodic[d] || nold == 0) continue;
    double mn = mn3[d], mx = mx3[d];
    mn = fmax(mn, box->lo[d]);
    mx = fmin(mx, box->hi[d]);
    if (!(mx > mn)) mx = mn + 1e-9;
    glo[d] = mn;
    Lg[d] = mx - mn;
  }
  /* rounding of the packed float positions and radii: 4 ulp of the largest coordinate */
  {
    double amax = 0.0;
    for (int d = 0; d < 3; d++) amax = fmax(amax, fmax(fabs(box->lo[d]), fabs(box->hi[d])));
    nb->fmargin = 8.0 * FLT_EPSILON * (amax + 4.0 * (nb->rmax[0] + nb->rmax[ns > 1 ? 1 : 0]));
  }
  double hmin = INFINITY;
  for (int a = 0; a < ns; a++)
    if (nb->rmax[a] > 0.0) hmin = fmin(hmin, 2.0 * nb->rmax[a] + nb->skin);
  if (!isfinite(hmin)) hmin = fmax(Lg[0], fmax(Lg[1], Lg[2]));
  sf_grid *g = &nb->g;
  memset(g, 0, sizeof *g);
  g->nspec = ns;
  hmin = grid_cells(Lg, hmin, nold, ns, g->nc);
  for (int d = 0; d < 3; d++) {
    g->lo[d] = glo[d];
    g->L[d] = L[d];                         /* the box length, for periodic images */
    g->h[d] = fmax(Lg[d] / g->nc[d], hmin); /* a single cell may overhang a thin extent */
    g->invh[d] = 1.0 / g->h[d];
    g->per[d] = box->periodic[d];
    nb->nc[d] = g->nc[d];
    nb->glo[d] = g->lo[d];
  }
  nb->h = g->h[0];
  nb->inv_h = g->invh[0];
  nb->nkeys = (size_t)g->nc[0] * g->nc[1] * g->nc[2];
  /* per-species grids: cell edge 2 r_max + skin of that species */
  for (int b = 0; b < ns; b++) {
    sf_sgrid *sg = &nb->sg[b];
    double hb = nb->rmax[b] > 0.0 ? 2.0 * nb->rmax[b] + nb->skin : fmax(Lg[0], fmax(Lg[1], Lg[2]));
    hb = grid_cells(Lg, hb, nold, 0, sg->nc);
    for (int d = 0; d < 3; d++) {
      sg->h[d] = fmax(Lg[d] / sg->nc[d], hb);
      sg->invh[d] = 1.0 / sg->h[d];
    }
  }
  return SF_OK;
}

sf_status sf_nbr_order_cells(sf_nbr *nb, const sf_particles *p, const sf_nbr_box *box, sf_nbr_order *ord) {
  const size_t nold = p->n, nkeys = nb->nkeys;
  const sf_grid *g = &nb->g;
  const double *pos[3] = {p->x, p->y, p->z};
  {
    const size_t oldcap = nb->pcap;
    SF_CHECK(sf_nbr_grow((void **)&nb->key, &nb->pcap, nold, sizeof(uint32_t)));
    if (nb->pcap != oldcap || !nb->perm) {
      sf_free(nb->perm);
      nb->perm = sf_calloc(nb->pcap, sizeof(int32_t));
      if (!nb->perm) {
        nb->pcap = 0;
        return SF_ERROR(SF_ENOMEM, "out of memory (sort arrays)");
      }
    }
  }
  SF_CHECK(sf_nbr_grow((void **)&nb->cell_start, &nb->keycap, nkeys + 1, sizeof(int32_t)));
  int32_t *cs = nb->cell_start;
  memset(cs, 0, (nkeys + 1) * sizeof(int32_t));
  memset(ord, 0, sizeof *ord);
  /* keys in parallel (lost particles get key nkeys), then the histogram in order */
  uint32_t *restrict key = nb->key;
#pragma omp parallel for schedule(static) if (nold >= SF_PAR_MIN)
  for (size_t i = 0; i < nold; i++) {
    int out = 0;
    for (int d = 0; d < 3; d++) {
      const double v = pos[d][i];
      if (!g->per[d] && (v < box->lo[d] || v > box->hi[d] || !isfinite(v))) out = 1;
    }
    uint32_t k;
    if (out) {
      k = (uint32_t)nkeys;
    } else {
      const int cx = sf_nbr_cell_of(p->x[i], g->lo[0], g->invh[0], g->nc[0]);
      const int cy = sf_nbr_cell_of(p->y[i], g->lo[1], g->invh[1], g->nc[1]);
      const int cz = sf_nbr_cell_of(p->z[i], g->lo[2], g->invh[2], g->nc[2]);
      k = (uint32_t)(((size_t)cx * g->nc[1] + cy) * g->nc[2] + cz);
    }
    key[i] = k;
  }
  for (size_t i = 0; i < nold; i++) {
    const uint32_t k = key[i];
    if (k == nkeys) {
      ord->nlost++;
      ord->lost_species[p->species[i]]++;
    } else {
      cs[k + 1]++;
    }
  }
  for (size_t k = 0; k < nkeys; k++) cs[k + 1] += cs[k];
  /* stable scatter; cs[k] then holds the end of bucket k, shifted back afterwards */
  for (size_t i = 0; i < nold; i++) {
    const uint32_t k = key[i];
    if (k == nkeys) continue;
    nb->perm[cs[k]++] = (int32_t)i;
  }
  for (size_t k = nkeys; k > 0; k--) cs[k] = cs[k - 1];
  cs[0] = 0;
  ord->perm = nb->perm;
  ord->n = nold - ord->nlost;
  return SF_OK;
}

/* The packed positions are needed only while the lists are built. The old springs were
 * copied into the compact table, so the old spring array is dead until the new springs are
 * written after the listing: the packed positions borrow it when it is large enough. */
static sf_status alloc_packed(sf_nbr *nb, size_t n) {
  const size_t slots = n + 1 + SF_NBR_SCAN_SLACK; /* the vector scan's last group reads past the end */
  SF_CHECK(sf_nbr_grow((void **)&nb->sidx, &nb->sidxcap, slots, sizeof(int32_t)));
  if (nb->hist && 3 * nb->entcap * sizeof(sf_spring) >= 4 * slots * sizeof(float)) {
    nb->spos = (float *)nb->hist;
    nb->spos_owned = 0;
  } else {
    nb->spos = sf_calloc(4 * slots, sizeof(float));
    nb->spos_owned = 1;
    if (!nb->spos) return SF_ERROR(SF_ENOMEM, "out of memory (cell lists)");
  }
  return SF_OK;
}

sf_status sf_nbr_species_cells(sf_nbr *nb, const sf_particles *p) {
  const size_t n = p->n;
  const int ns = nb->nspec;
  const sf_grid *g = &nb->g;
  for (int b = 0; b < ns; b++) {
    sf_sgrid *sg = &nb->sg[b];
    const size_t nc = (size_t)sg->nc[0] * sg->nc[1] * sg->nc[2];
    SF_CHECK(sf_nbr_grow((void **)&sg->start, &sg->startcap, nc + 1, sizeof(int32_t)));
    memset(sg->start, 0, (nc + 1) * sizeof(int32_t));
  }
  SF_CHECK(alloc_packed(nb, n));
  uint32_t *ck = nb->key; /* reuse: cell of particle i in its own species grid */
  size_t count[SF_MAX_SPECIES] = {0};
#pragma omp parallel for schedule(static) if (n >= SF_PAR_MIN)
  for (size_t i = 0; i < n; i++) {
    const sf_sgrid *sg = &nb->sg[p->species[i]];
    const int cx = sf_nbr_cell_of(p->x[i], g->lo[0], sg->invh[0], sg->nc[0]);
    const int cy = sf_nbr_cell_of(p->y[i], g->lo[1], sg->invh[1], sg->nc[1]);
    const int cz = sf_nbr_cell_of(p->z[i], g->lo[2], sg->invh[2], sg->nc[2]);
    ck[i] = (uint32_t)(((size_t)cx * sg->nc[1] + cy) * sg->nc[2] + cz);
  }
  const uint8_t *fq = nb->q; /* fast particles (q > 0) stay out of the grids (nbr_adaptive.c) */
  for (size_t i = 0; i < n; i++) {
    if (fq[i]) continue;
    const int b = p->species[i];
    nb->sg[b].start[ck[i] + 1]++;
    count[b]++;
  }
  size_t base = 0;
  for (int b = 0; b < ns; b++) {
    sf_sgrid *sg = &nb->sg[b];
    const size_t nc = (size_t)sg->nc[0] * sg->nc[1] * sg->nc[2];
    for (size_t k = 0; k < nc; k++) sg->start[k + 1] += sg->start[k];
    sg->idx = nb->sidx + base;
    sg->pos = nb->spos + 4 * base;
    base += count[b];
  }
  for (size_t i = 0; i < n; i++) {
    if (fq[i]) continue;
    sf_sgrid *sg = &nb->sg[p->species[i]];
    const int32_t q = sg->start[ck[i]]++;
    sg->idx[q] = (int32_t)i;
    float *ps = sg->pos + 4 * (size_t)q;
    ps[0] = (float)p->x[i];
    ps[1] = (float)p->y[i];
    ps[2] = (float)p->z[i];
    ps[3] = (float)p->r[i];
  }
  for (int b = 0; b < ns; b++) {
    sf_sgrid *sg = &nb->sg[b];
    const size_t nc = (size_t)sg->nc[0] * sg->nc[1] * sg->nc[2];
    for (size_t k = nc; k > 0; k--) sg->start[k] = sg->start[k - 1];
    sg->start[0] = 0;
  }
  return SF_OK;
}

sf_status sf_nbr_slabs_build(sf_nbr *nb, size_t n) {
  const sf_grid *g = &nb->g;
  int nslab = g->nc[0] / nb->reachx;
  if (nslab < 1) nslab = 1;
  if (g->per[0]) nslab = nslab >= 3 ? nslab - nslab % 3 : 1;
  if (nslab + 1 > nb->slabcap) {
    sf_free(nb->slab_start);
    sf_free(nb->wslab_start);
    sf_free(nb->slab_contacts);
    sf_free(nb->slab_wcontacts);
    sf_free(nb->slab_wallf);
    nb->slabcap = nslab + 1;
    nb->slab_start = sf_calloc(nb->slabcap, sizeof(int32_t));
    nb->wslab_start = sf_calloc(nb->slabcap, sizeof(int32_t));
    nb->slab_contacts = sf_calloc(nb->slabcap, sizeof(int64_t));
    nb->slab_wcontacts = sf_calloc(nb->slabcap, sizeof(int64_t));
    nb->slab_wallf = sf_calloc((size_t)nb->slabcap * SF_MAX_WALLS * 3, sizeof(double));
    if (!nb->slab_start || !nb->wslab_start || !nb->slab_contacts || !nb->slab_wcontacts || !nb->slab_wallf) {
      nb->slabcap = 0;
      return SF_ERROR(SF_ENOMEM, "out of memory (slabs)");
    }
  }
  nb->nslab = nslab;
  const size_t cells_per_x = (size_t)g->nc[1] * g->nc[2];
  for (int s = 0; s < nslab; s++) {
    /* first cell column of slab s: smallest ix with ix * nslab / ncx == s */
    const long ix = ((long)s * g->nc[0] + nslab - 1) / nslab;
    nb->slab_start[s] = nb->cell_start[(size_t)ix * cells_per_x];
  }
  nb->slab_start[nslab] = (int32_t)n;
  return SF_OK;
}
