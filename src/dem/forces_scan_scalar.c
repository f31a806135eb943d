/* The pair scan of the force loop, scalar version (CMake builds this one unless the AVX2
 * version, forces_scan_avx2.c, or the AVX-512 one, forces_scan_avx512.c, is chosen; contract
 * in forces_internal.h). Branch-free: every
 * entry is written into the batch and the batch count advances only when the pair touches. */
#include "forces_internal.h"

int64_t sf_forces_scan(sf_sim *sim, const sf_nbr_list *nl, int32_t k0, int32_t k1, const int32_t *restrict own,
                       sf_cbatch *restrict b) {
  const sf_particles *p = &sim->p;
  const double *restrict x = p->x, *restrict y = p->y, *restrict z = p->z, *restrict r = p->r;
  const uint32_t *restrict jl = nl->jl;
  const double(*restrict shift)[3] = nl->shift;
  sf_spring *restrict hist = nl->hist;
  uint8_t *restrict tflag = nl->tflag;
  int64_t ncontact = 0;
  /* flat over the entries, each with its owner */
  for (int32_t k = k0; k < k1; k++) {
    const int32_t i = own[k - k0];
    const uint32_t e = jl[k];
    const uint32_t j = e & SF_NBR_INDEX_MASK;
    const double *sh = shift[e >> SF_NBR_CODE_SHIFT];
    const double dx = x[i] - x[j] - sh[0], dy = y[i] - y[j] - sh[1], dz = z[i] - z[j] - sh[2];
    const double rs = r[i] + r[j];
    const double r2 = dx * dx + dy * dy + dz * dz;
    const int touch = r2 < rs * rs;
    if (tflag[k] & !touch) { /* the contact ended: clear its spring (rare, predictable) */
      sf_spring *h = hist + 3 * (size_t)k;
      h[0] = h[1] = h[2] = 0.0f;
    }
    tflag[k] = (uint8_t)touch;
    const int c = b->n;
    b->i[c] = i;
    b->j[c] = (int32_t)j;
    b->k[c] = k;
    b->dx[c] = dx;
    b->dy[c] = dy;
    b->dz[c] = dz;
    b->r2[c] = r2;
    b->n = c + touch;
    ncontact += touch;
    if (b->n == SF_BATCH) sf_forces_flush(sim, b);
  }
  return ncontact;
}
