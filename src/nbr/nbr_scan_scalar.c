/* The listing of one particle with the scalar candidate scan (CMake builds this unit unless
 * the AVX2 one, nbr_scan_avx2.c, or the AVX-512 one, nbr_scan_avx512.c, is chosen). The row
 * walk and the scan are in nbr_list_one.h. */
#include "nbr_list_one.h"

int32_t sf_nbr_list_one(const sf_nbr *nb, const sf_particles *p, size_t i, uint32_t *restrict out, int32_t cap) {
  return sf_nbr_list_one_impl(nb, p, i, out, cap, sf_nbr_scan_scalar);
}

int32_t sf_nbr_fast_candidates(const sf_particles *p, const sf_sgrid *sg, size_t i, const int c0[3], const int c1[3],
                               const double L[3], double rs, int32_t lo_j, uint32_t *restrict out, int32_t cap) {
  return sf_nbr_fast_candidates_impl(p, sg, i, c0, c1, L, rs, lo_j, out, cap, sf_nbr_scan_scalar);
}
