/* The listing of one particle with the AVX-512 (F, VL) candidate scan, chosen by CMake instead
 * of nbr_scan_scalar.c when the build targets a CPU that has it (SEGFLUX_NATIVE; see
 * CMakeLists.txt). The row walk is in nbr_list_one.h.
 *
 * 8 candidates at a time: the packed floats (x, y, z, r) are transposed to x, y, z, r
 * vectors, widened to double, and go through the same operations in the same order as the
 * scalar loop (so the same pairs are listed); the neighbours are compressed into out in
 * candidate order. A fixed particle i takes the scalar loop (it must also skip fixed j). */
#include <immintrin.h>

#include "nbr_list_one.h"

#if !(defined(__AVX512F__) && defined(__AVX512VL__))
#error "nbr_scan_avx512.c needs AVX-512 F and VL (CMake selects it only then)"
#endif

static inline __attribute__((always_inline)) int32_t scan_avx512(const sf_nbr_span *s, uint32_t *restrict out) {
  const int32_t k0 = s->k0, k1 = s->k1;
  const __m512d xs8 = _mm512_set1_pd(s->xs), ys8 = _mm512_set1_pd(s->ys), zs8 = _mm512_set1_pd(s->zs);
  const __m512d rs8 = _mm512_set1_pd(s->rs);
  const __m512i tx = _mm512_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28, 0, 0, 0, 0, 0, 0, 0, 0);
  const __m512i ty = _mm512_add_epi32(tx, _mm512_set1_epi32(1));
  const __m512i tz = _mm512_add_epi32(tx, _mm512_set1_epi32(2));
  const __m512i tr = _mm512_add_epi32(tx, _mm512_set1_epi32(3));
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i own8 = _mm256_set1_epi32(s->own_end), lo8 = _mm256_set1_epi32(s->lo_j);
  const __m256i tag8 = _mm256_set1_epi32((int)s->tag);
  int32_t cnt = 0;
  for (int32_t q = k0; q < k1; q += 8) {
    const int nleft = k1 - q;
    const __mmask8 m = nleft >= 8 ? (__mmask8)0xff : (__mmask8)((1u << nleft) - 1u);
    const __mmask16 ma = nleft >= 4 ? (__mmask16)0xffff : (__mmask16)((1u << (4 * nleft)) - 1u);
    const __mmask16 mb = nleft >= 8  ? (__mmask16)0xffff
                         : nleft > 4 ? (__mmask16)((1u << (4 * (nleft - 4))) - 1u)
                                     : (__mmask16)0;
    const float *pq = s->pos + 4 * (size_t)q;
    const __m512 A = _mm512_maskz_loadu_ps(ma, pq), B = _mm512_maskz_loadu_ps(mb, pq + 16);
    const __m512d px = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(A, tx, B)));
    const __m512d py = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(A, ty, B)));
    const __m512d pz = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(A, tz, B)));
    const __m512d prr = _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_permutex2var_ps(A, tr, B)));
    const __m512d dx = _mm512_sub_pd(xs8, px), dy = _mm512_sub_pd(ys8, py), dz = _mm512_sub_pd(zs8, pz);
    const __m512d cut = _mm512_add_pd(rs8, prr);
    const __m512d d2 =
        _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __m256i jv = _mm256_maskz_loadu_epi32(m, s->idx + q);
    const __mmask8 notown = _mm256_cmp_epi32_mask(_mm256_add_epi32(_mm256_set1_epi32(q), iota), own8, _MM_CMPINT_NLT);
    const __mmask8 above = _mm256_cmp_epi32_mask(jv, lo8, _MM_CMPINT_NLT);
    const __mmask8 ok =
        (__mmask8)(_mm512_mask_cmp_pd_mask(m, d2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ) & (notown | above));
    _mm256_mask_compressstoreu_epi32(out + cnt, ok, _mm256_or_si256(jv, tag8));
    cnt += __builtin_popcount(ok);
  }
  return cnt;
}

/* A fixed particle i takes the scalar loop (it must also skip fixed j). */
static inline __attribute__((always_inline)) int32_t scan(const sf_nbr_span *s, uint32_t *restrict out) {
  return s->fixi ? sf_nbr_scan_scalar(s, out) : scan_avx512(s, out);
}

int32_t sf_nbr_list_one(const sf_nbr *nb, const sf_particles *p, size_t i, uint32_t *restrict out, int32_t cap) {
  return sf_nbr_list_one_impl(nb, p, i, out, cap, scan);
}

int32_t sf_nbr_fast_candidates(const sf_particles *p, const sf_sgrid *sg, size_t i, const int c0[3], const int c1[3],
                               const double L[3], double rs, int32_t lo_j, uint32_t *restrict out, int32_t cap) {
  return sf_nbr_fast_candidates_impl(p, sg, i, c0, c1, L, rs, lo_j, out, cap, scan);
}
