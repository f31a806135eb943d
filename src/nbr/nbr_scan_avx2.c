/* The listing of one particle with the AVX2 candidate scan, chosen by CMake instead of
 * nbr_scan_scalar.c when the build targets a CPU with AVX2 and BMI2 but no AVX-512
 * (SEGFLUX_NATIVE; see CMakeLists.txt). The row walk is in nbr_list_one.h.
 *
 * 4 candidates at a time: their packed floats (x, y, z, r) are transposed to x, y, z, r
 * vectors (_MM_TRANSPOSE4_PS), widened to double, and go through the same operations in the
 * same order as the scalar loop (no FMA: CMake compiles the kernels with -ffp-contract=off),
 * so the same pairs are listed. AVX2 has no compress: the 4-bit movemask of the test indexes
 * a 16-entry table of lane permutations (vpermilps) that moves the neighbours to the front,
 * and the whole vector is stored at out + cnt, in candidate order (a full group of 4 writes
 * at most up to its own last candidate's slot, within the room the scan is given). The last
 * 1 to 3 candidates of a span are one more group with the lanes past the span masked off when
 * listing a particle's pairs (its store may reach SF_NBR_SCAN_SLACK slots past the span's room,
 * which sf_nbr_list_one_impl leaves), the scalar loop for the fast particles' candidates; a
 * fixed particle i takes the scalar loop (it must also skip fixed j). */
#include <immintrin.h>

#include "nbr_list_one.h"

#if !defined(__AVX2__)
#error "nbr_scan_avx2.c needs AVX2 (CMake selects it only then)"
#endif

/* compress4[m]: for the 4-bit mask m, the lanes set in m in increasing order, then zeros */
static const int32_t compress4[16][4] __attribute__((aligned(16))) = {
    {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {2, 0, 0, 0}, {0, 2, 0, 0}, {1, 2, 0, 0}, {0, 1, 2, 0},
    {3, 0, 0, 0}, {0, 3, 0, 0}, {1, 3, 0, 0}, {0, 1, 3, 0}, {2, 3, 0, 0}, {0, 2, 3, 0}, {1, 2, 3, 0}, {0, 1, 2, 3}};

/* The 4 candidates q .. q + 3 of a span, those set in lanes (a mask of the valid ones) that
 * pass appended at out + cnt (a whole vector stored); returns the new count. */
static inline __attribute__((always_inline)) int32_t group4(const sf_nbr_span *s, uint32_t *restrict out, int32_t cnt,
                                                            int32_t q, unsigned lanes, __m256d xs4, __m256d ys4,
                                                            __m256d zs4, __m256d rs4) {
  const __m128i iota = _mm_setr_epi32(0, 1, 2, 3);
  const float *pq = s->pos + 4 * (size_t)q;
  __m128 px = _mm_loadu_ps(pq), py = _mm_loadu_ps(pq + 4), pz = _mm_loadu_ps(pq + 8), prr = _mm_loadu_ps(pq + 12);
  _MM_TRANSPOSE4_PS(px, py, pz, prr);
  const __m256d dx = _mm256_sub_pd(xs4, _mm256_cvtps_pd(px)), dy = _mm256_sub_pd(ys4, _mm256_cvtps_pd(py));
  const __m256d dz = _mm256_sub_pd(zs4, _mm256_cvtps_pd(pz));
  const __m256d cut = _mm256_add_pd(rs4, _mm256_cvtps_pd(prr));
  const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
  const __m128i jv = _mm_loadu_si128((const __m128i *)(s->idx + q));
  /* dropped: q < own_end and j < lo_j (i's own cell, j <= i) */
  const __m128i own = _mm_and_si128(_mm_cmpgt_epi32(_mm_set1_epi32(s->own_end), _mm_add_epi32(_mm_set1_epi32(q), iota)),
                                    _mm_cmpgt_epi32(_mm_set1_epi32(s->lo_j), jv));
  const unsigned ok = (unsigned)_mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(cut, cut), _CMP_LT_OQ)) &
                      ~(unsigned)_mm_movemask_ps(_mm_castsi128_ps(own)) & lanes;
  const __m128i sel = _mm_load_si128((const __m128i *)compress4[ok]);
  _mm_storeu_si128((__m128i *)(out + cnt), _mm_castps_si128(_mm_permutevar_ps(
                                               _mm_castsi128_ps(_mm_or_si128(jv, _mm_set1_epi32((int)s->tag))), sel)));
  return cnt + __builtin_popcount(ok);
}

/* vec_tail: the last 1 to 3 candidates as one more masked group (it reads up to 3 slots past
 * the span, which the packed arrays have, and stores a whole vector, for which the caller
 * leaves SF_NBR_SCAN_SLACK slots of room: sf_nbr_list_one); else the scalar loop. */
static inline __attribute__((always_inline)) int32_t scan_avx2(const sf_nbr_span *s, uint32_t *restrict out,
                                                               const int vec_tail) {
  const int32_t k0 = s->k0, k1 = s->k1;
  const __m256d xs4 = _mm256_set1_pd(s->xs), ys4 = _mm256_set1_pd(s->ys), zs4 = _mm256_set1_pd(s->zs);
  const __m256d rs4 = _mm256_set1_pd(s->rs);
  int32_t cnt = 0, q = k0;
  for (; q + 4 <= k1; q += 4) cnt = group4(s, out, cnt, q, 0xfu, xs4, ys4, zs4, rs4);
  if (q < k1) { /* the last candidates */
    if (vec_tail) {
      cnt = group4(s, out, cnt, q, (1u << (k1 - q)) - 1u, xs4, ys4, zs4, rs4);
    } else {
      sf_nbr_span t = *s;
      t.k0 = q;
      cnt += sf_nbr_scan_scalar(&t, out + cnt);
    }
  }
  return cnt;
}

/* A fixed particle i takes the scalar loop (it must also skip fixed j). */
static inline __attribute__((always_inline)) int32_t scan(const sf_nbr_span *s, uint32_t *restrict out) {
  return s->fixi ? sf_nbr_scan_scalar(s, out) : scan_avx2(s, out, 0);
}
static inline __attribute__((always_inline)) int32_t scan_tail(const sf_nbr_span *s, uint32_t *restrict out) {
  return s->fixi ? sf_nbr_scan_scalar(s, out) : scan_avx2(s, out, 1);
}

int32_t sf_nbr_list_one(const sf_nbr *nb, const sf_particles *p, size_t i, uint32_t *restrict out, int32_t cap) {
  return sf_nbr_list_one_impl(nb, p, i, out, cap, scan_tail);
}

int32_t sf_nbr_fast_candidates(const sf_particles *p, const sf_sgrid *sg, size_t i, const int c0[3], const int c1[3],
                               const double L[3], double rs, int32_t lo_j, uint32_t *restrict out, int32_t cap) {
  return sf_nbr_fast_candidates_impl(p, sg, i, c0, c1, L, rs, lo_j, out, cap, scan);
}
