/* Loading four lanes' values of particle arrays whose lanes belong to at most four consecutive
 * particles, for the AVX2 kernels (forces_scan_avx2.c, forces_eval_avx2.c; included only by
 * them, which CMake compiles with AVX2).
 *
 * The pair scan and the contact law read, per lane, values of the pair's first particle i. In
 * the main list i is nondecreasing (rows follow the particles), and a group of 4 entries or 4
 * touching contacts nearly always lies within the rows of 4 consecutive particles i0 .. i0 + 3.
 * Then one vector load of a[i0 .. i0 + 3] and a lane permutation (vpermps with the float
 * indices 2 d, 2 d + 1 of each lane's offset d = i - i0) give the values of 4 scalar loads and
 * their 3 shuffles in 2 instructions: both kernels were bound by their shuffles. The same
 * values, so the same bits. The caller checks every lane's offset (sf_owners_ok: the extra list
 * of the re-listed particles need not be in owner order) and falls back to scalar loads. */
#ifndef SEGFLUX_FORCES_AVX2_OWNERS_H
#define SEGFLUX_FORCES_AVX2_OWNERS_H

#include <immintrin.h>
#include <stddef.h>
#include <stdint.h>

/* The offsets d = i - i[0] of the lanes of iv, 0 where valid is 0 (lanes that hold no entry). */
static inline __m128i sf_owners_offsets(__m128i iv, __m128i valid) {
  return _mm_and_si128(_mm_sub_epi32(iv, _mm_shuffle_epi32(iv, 0)), valid);
}

/* 1 when every offset is within 0 .. 3 (unsigned: an owner below i[0] fails too) and
 * i0 + 3 < n (the vector load stays within the particles). */
static inline int sf_owners_ok(__m128i d, int32_t i0, size_t n) {
  return _mm_testz_si128(d, _mm_set1_epi32(~3)) && (size_t)i0 + 3 < n;
}

/* The permutation of sf_owners4 for the offsets d. */
static inline __m256i sf_owners_sel(__m128i d) {
  const __m256i d2 = _mm256_slli_epi64(_mm256_cvtepu32_epi64(d), 1);
  return _mm256_or_si256(d2, _mm256_slli_epi64(_mm256_add_epi64(d2, _mm256_set1_epi64x(1)), 32));
}

/* a[i0 + d] per lane, sel = sf_owners_sel(d) */
static inline __m256d sf_owners4(const double *restrict a, int32_t i0, __m256i sel) {
  return _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(_mm256_loadu_pd(a + i0)), sel));
}

#endif
